"""The experiment grid behind the paper's tables: variants x training seeds x settings, each cell trained and
evaluated, resumable, at a scale the config sets (``recipes/experiments.py`` runs it).

    classifiers   the audio classifier of each (protocol, sound families) and the vision classifier of each
                  protocol (only when a variant has GEN^v), trained once and shared by the cells
    references    random and oracle, evaluated once (neither listens nor looks)
    cells         for each setting, variant and training seed: stage 1, then stage 2 (the SMT variants), then an
                  evaluation of the final checkpoint on ``splits`` (and, in the main setting, of the SMT
                  variants' stage-1 checkpoint too, for the ``stages`` table)
    tables        <out_dir>/tables/: table1, table2, stages, protocols, families (markdown, CSV, LaTeX), all of
                  them in tables.md and as data in tables.json

The classifier and stage configs are built by :mod:`ksaven.pipelines.configs` and trained by the loop of
:mod:`ksaven.pipelines.runner`, both shared with the quickstart (a grid of one cell per variant).

A *setting* is a (protocol, families) pair. The first protocol and the first families are the *main* setting,
which tables 1, 2 and stages report; each further protocol is trained with the first families and each
further families with the first protocol, so the ``protocols`` and ``families`` tables hold each variant
under each value of one factor, the other at its main value (the cross of both, which no table reads, is not
trained). ``protocol`` is what the classifiers train on (``strict``: seen houses and heard objects; ``paper``:
all houses and objects, as the paper); ``families=shuffled`` is the sound-family control: the env plays the
shuffled sounds and the agents hear them through an audio classifier trained on them.

The GRU baselines (``audiogoal``, ``audioobjectgoal``) have no stage 2: they train one run of stage 1 for the
frames of both stages together (the same budget as the SMT agents), and that checkpoint is evaluated. Each
table row is one variant's mean [95% interval] per split: with one training seed, over its episodes
(:func:`~ksaven.evaluate.tables.summarize`); with several, the mean over seeds with a two-level bootstrap
(:func:`~ksaven.evaluate.tables.summarize_seeds`). A training seed seeds the initial weights, the training
episodes and the evaluated agent's sampled actions; the evaluation episodes are the same for every cell.

Layout under ``out_dir``::

    config.yaml                                   the grid's resolved config
    classifiers/audio-<protocol>-<families>/      recipes/pretrain_audio.py's outputs (best.pt, report.md, data/)
    classifiers/vision-<protocol>/                recipes/pretrain_vision.py's outputs; views in classifiers/vision_data
    references/                                   random and oracle (ksaven evaluate's layout)
    cells/<protocol>-<families>/<variant>/seed<k>/stage1/, stage2/   last.pt and logs of each stage
    cells/<protocol>-<families>/<variant>/seed<k>/evaluation/        stage1/, stage2/ per-episode JSONL, table.*
    tables/

Resuming: a rerun (with the same or an extended grid) skips what is finished and resumes what is not: a
classifier whose ``report.md`` exists is kept; a stage whose ``last.pt`` holds its frames is kept, a shorter
one resumes from it (more frames asked: it trains on); an evaluation resumes from its JSONL and is run afresh
when its checkpoint has changed since. Before anything runs every value is checked, and so is every existing
checkpoint against the run the grid would make (another model, memory or PPO setting is refused, naming the
difference), as is a stage 1 asked to train on after its stage 2 was trained from it.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import time
from pathlib import Path

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.config import dump_config
from ksaven.evaluate.recipe import evaluate_agents
from ksaven.evaluate.tables import format_table, summarize, summarize_seeds
from ksaven.modules.encoders import EARS, ENCODERS, VIEWS
from ksaven.modules.entries import check_heard
from ksaven.modules.variants import VARIANTS
from ksaven.pipelines.configs import audio_pretrain_config, stage_configs, vision_pretrain_config
from ksaven.pipelines.runner import check_same_run, drop_stale_evaluation, pretrain_classifiers, train_cells
from ksaven.progress import StepTimer
from ksaven.quickstart import QuickstartConfig as _Quickstart
from ksaven.sensors.sounds import FAMILY_MODES
from ksaven.train.ppo import training_device
from ksaven.train.stage1 import SMALL_CURRICULUM, SMALL_PPO, AgentModelConfig
from ksaven.world import World

#: The variants a grid can train, in the paper's order (random has no network: it is a reference row).
TRAINABLE: tuple[str, ...] = tuple(name for name, spec in VARIANTS.items() if spec.policy != "random")
#: The rows of the paper's Table 1 (main comparison) and Table 2 (ablations), in its order.
TABLE1: tuple[str, ...] = ("random", "audiogoal", "audioobjectgoal", "savi", "ksaven")
TABLE2: tuple[str, ...] = ("ksaven-gen-b", "ksaven-gen-v", "ksaven-both-gens", "ksaven-both-gens-drr-delta", "ksaven")
PROTOCOLS: tuple[str, ...] = tuple(ontology.PROTOCOLS)
FAMILIES: tuple[str, ...] = FAMILY_MODES
ORACLE_ROW = "Oracle (reference)"


@dataclasses.dataclass
class ExperimentsConfig:
    """The grid and its scale (``ksaven/configs/experiments.yaml`` mirrors these defaults, a laptop-sized
    grid whose cells take the quickstart's settings from ``QuickstartConfig`` but its world;
    ``experiments_paper.yaml`` is the paper's scale, for GPUs)."""

    out_dir: str = "ksaven_runs/experiments"
    variants: list[str] = dataclasses.field(default_factory=lambda: list(TRAINABLE))  # Tables 1 and 2
    seeds: list[int] = dataclasses.field(default_factory=lambda: [0])  # training seeds: rows aggregate over them
    protocols: list[str] = dataclasses.field(default_factory=lambda: ["strict"])  # the first is the main one
    families: list[str] = dataclasses.field(default_factory=lambda: ["default"])  # default, shuffled (the control)
    world_seed: int = 0
    #: the paper: 85 (every fifth house of a smaller world is unseen); 12, the quickstart's earlier world: a grid
    #: has many cells, and its PPO stages were measured there (docs/training.md)
    num_houses: int = 12
    # the classifiers (recipes/pretrain_audio.py, recipes/pretrain_vision.py)
    # training spectrograms; the val, test and unheard sets a quarter of it each
    audio_spectrograms: int = _Quickstart.audio_spectrograms
    audio_epochs: int = _Quickstart.audio_epochs
    audio_width: int = 32  # first-stage channels of the ResNet-18 (the paper's: 64)
    audio_workers: int = 2  # processes generating spectrograms (0: in this one)
    vision_epochs: int = _Quickstart.vision_epochs
    vision_width: int = 16
    classifier_patience: int = 3  # epochs without a better validation loss before a classifier stops
    # the agents (recipes/stage1.py, recipes/stage2.py)
    # the paper's two PPO stages at a laptop's scale (the quickstart's agents are stage 0's imitation instead)
    stage1_frames: int = 32_000
    stage2_frames: int = 38_400  # the GRU baselines train stage 1 for stage1_frames + stage2_frames
    frames_per_batch: int = _Quickstart.frames_per_batch  # frames a PPO update trains on
    # stage 1's PPO: the small config's (ksaven.train.stage1.SMALL_PPO); stage 2 keeps SAVi's (2 epochs of 2
    # minibatches at 2.5e-4), as recipes/stage2.py does
    epochs: int = SMALL_PPO["epochs"]
    minibatches: int = SMALL_PPO["minibatches"]
    lr: float = SMALL_PPO["lr"]
    #: stage 1's start-distance curriculum ([until, max_geodesic] pairs, ksaven.train.curriculum); [] for none
    curriculum: list[list[float]] = dataclasses.field(default_factory=lambda: [list(s) for s in SMALL_CURRICULUM])
    num_envs: int = _Quickstart.num_envs  # training envs
    memory_size: int = _Quickstart.memory_size  # stage 2's scene memory (the paper: 150)
    max_steps: int = 500  # actions before a training episode is truncated
    checkpoint_every: int = 5  # PPO updates between checkpoints (and one at the end)
    device: str = "cpu"  # where the networks train: cpu or cuda (the env steps on the CPU)
    model: AgentModelConfig = dataclasses.field(default_factory=AgentModelConfig)
    # the evaluation
    splits: list[str] = dataclasses.field(default_factory=lambda: list(ontology.TEST_SPLITS))
    num_episodes: int = _Quickstart.num_episodes  # per split (the paper: 1000)
    eval_envs: int = _Quickstart.eval_envs  # evaluation episodes run at once


@dataclasses.dataclass(frozen=True)
class Cell:
    """One run of the grid: a variant, a training seed and a setting."""

    variant: str
    seed: int
    protocol: str
    families: str

    @property
    def setting(self) -> str:
        return f"{self.protocol}-{self.families}"

    @property
    def stages(self) -> tuple[int, ...]:
        return (1, 2) if VARIANTS[self.variant].policy == "smt" else (1,)

    def directory(self, root: str | Path) -> Path:
        return Path(root) / "cells" / self.setting / self.variant / f"seed{self.seed}"

    def __str__(self) -> str:
        return f"{self.variant} seed {self.seed} ({self.protocol} protocol, {self.families} sounds)"


# ------------------------------------------------------------------------------------------------ the grid
def _choices(name: str, what: str, values, valid: tuple[str, ...], note: str = "") -> None:
    if not values:
        raise ValueError(f"{name}: none given; choose from {valid}")
    for value in values:
        if value not in valid:
            raise ValueError(f"{name}: unknown {what} {value!r}; choose from {valid}{note}")
    _distinct(name, values)


def _distinct(name: str, values) -> None:
    twice = sorted({v for v in values if list(values).count(v) > 1}, key=str)
    if twice:
        raise ValueError(f"{name}: {twice} given more than once")


def check_config(config: ExperimentsConfig) -> None:
    """Every value of ``config``, before anything runs: a ValueError names the first bad one."""
    note = "; random is not trained: it (and the oracle) is a reference row of table1, evaluated once"
    _choices("variants", "variant", config.variants, TRAINABLE, note if "random" in config.variants else "")
    _choices("protocols", "protocol", config.protocols, PROTOCOLS)
    _choices("families", "sound families", config.families, FAMILIES)
    if not config.seeds:
        raise ValueError("seeds: none given; e.g. seeds=[0] or seeds=[0,1,2]")
    if any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in config.seeds):
        raise ValueError(f"seeds={config.seeds}: training seeds are non-negative integers")
    _distinct("seeds", config.seeds)
    if not config.splits:
        raise ValueError(f"splits: none given; choose from {ontology.TEST_SPLITS}")
    for split in config.splits:
        ontology.episode_split(split)
    _distinct("splits", config.splits)
    unseen = ontology.house_split("unseen", config.num_houses) if config.num_houses >= 1 else ()
    if not unseen:
        raise ValueError(
            f"num_houses={config.num_houses}: the test splits need unseen houses (every fifth house "
            "of a world other than the paper's 85): at least 5"
        )
    minimum = {
        "audio_spectrograms": 1,
        "audio_epochs": 1,
        "audio_width": 1,
        "audio_workers": 0,
        "vision_epochs": 1,
        "vision_width": 1,
        "classifier_patience": 1,
        "stage1_frames": 1,
        "stage2_frames": 1,
        "frames_per_batch": 1,
        "num_envs": 1,
        "memory_size": 2,
        "max_steps": 1,
        "checkpoint_every": 1,
        "num_episodes": 1,
        "eval_envs": 1,
    }
    for name, low in minimum.items():
        if getattr(config, name) < low:
            raise ValueError(
                f"{name}={getattr(config, name)} must be at least {low}"
                + (" (stage 2's memory; the paper: 150)" if name == "memory_size" else "")
            )
    try:
        training_device(config.device)
    except ValueError as exc:  # named by the grid's key
        raise ValueError(str(exc).replace("ppo.device", "device")) from None
    model = config.model
    for name in ("d_model", "heads", "encoder_layers", "decoder_layers", "location_width", "hidden"):
        if getattr(model, name) < 1:
            raise ValueError(f"model.{name}={getattr(model, name)} must be at least 1")
    if model.d_model % model.heads:
        raise ValueError(f"model.d_model={model.d_model} must be a multiple of model.heads={model.heads}")
    for name in ("vision_kind", "audio_kind"):
        if getattr(model, name) not in ENCODERS:
            raise ValueError(f"model.{name}={getattr(model, name)!r}; expected one of {ENCODERS}")
    if model.ears not in EARS:
        raise ValueError(f"model.ears={model.ears!r}; expected one of {EARS}")
    if model.view not in VIEWS:
        raise ValueError(f"model.view={model.view!r}; expected one of {VIEWS}")
    check_heard(model.heard)


def settings(config: ExperimentsConfig) -> list[tuple[str, str]]:
    """The grid's (protocol, families) pairs, the main one first (see the module docstring)."""
    main_protocol, main_families = config.protocols[0], config.families[0]
    out = [(p, main_families) for p in config.protocols]
    return out + [(main_protocol, f) for f in config.families[1:]]


def cells(config: ExperimentsConfig) -> list[Cell]:
    """The grid's cells, setting by setting (the main one first), variants in the paper's order."""
    variants = [v for v in TRAINABLE if v in config.variants]
    return [Cell(v, s, p, f) for p, f in settings(config) for v in variants for s in config.seeds]


def _needs_vision(config: ExperimentsConfig) -> bool:
    return any(VARIANTS[v].gen_v for v in config.variants)


def grid_configs(config: ExperimentsConfig) -> dict:
    """The recipe config of every step: ``("pretrain_audio", protocol, families)`` an ``AudioPretrainConfig``,
    ``("pretrain_vision", protocol)`` a ``VisionPretrainConfig`` (when a variant has GEN^v), ``(cell, stage)`` a
    ``Stage1Config`` or ``Stage2Config`` (:mod:`ksaven.pipelines.configs` builds each)."""
    root = Path(config.out_dir)
    classifiers = root / "classifiers"
    world = dict(world_seed=config.world_seed, num_houses=config.num_houses)
    out: dict = {}
    for protocol, families in settings(config):
        out["pretrain_audio", protocol, families] = audio_pretrain_config(
            classifiers / f"audio-{protocol}-{families}",
            spectrograms=config.audio_spectrograms,
            epochs=config.audio_epochs,
            patience=config.classifier_patience,
            protocol=protocol,
            families=families,
            workers=config.audio_workers,
            width=config.audio_width,
            **world,
        )
        if _needs_vision(config) and ("pretrain_vision", protocol) not in out:
            out["pretrain_vision", protocol] = vision_pretrain_config(
                classifiers / f"vision-{protocol}",
                classifiers / "vision_data",
                epochs=config.vision_epochs,
                patience=config.classifier_patience,
                protocol=protocol,
                width=config.vision_width,
                **world,
            )
    for cell in cells(config):
        smt = VARIANTS[cell.variant].policy == "smt"
        vision = out["pretrain_vision", cell.protocol] if VARIANTS[cell.variant].gen_v else None
        stages = stage_configs(
            cell.directory(root),
            cell.variant,
            {1: config.stage1_frames + (0 if smt else config.stage2_frames), 2: config.stage2_frames if smt else 0},
            audio_checkpoint=str(Path(out["pretrain_audio", cell.protocol, cell.families].out_dir) / "best.pt"),
            vision_checkpoint=str(Path(vision.out_dir) / "best.pt") if vision else "",
            num_envs=config.num_envs,
            frames_per_batch=config.frames_per_batch,
            memory_size=config.memory_size,
            ppo=dict(eval_every=0, checkpoint_every=config.checkpoint_every, seed=cell.seed, device=config.device),
            stage1_ppo=dict(
                epochs=config.epochs, minibatches=config.minibatches, lr=config.lr, curriculum=config.curriculum
            ),
            model=config.model,
            max_steps=config.max_steps,
            families=cell.families,
            **world,
        )
        out.update({(cell, stage): step for stage, step in stages.items()})
    return out


# ------------------------------------------------------------------------------------------------ checks
def _check_existing_runs(config: ExperimentsConfig, configs: dict) -> None:
    """Every checkpoint already under the grid's ``out_dir`` checked against the step that would continue it: a
    ValueError names the first of another variant, stage or config, and a stage 1 asked for more frames after
    its stage 2 was trained from it."""
    have = {}
    for cell in cells(config):
        for stage in cell.stages:
            step = configs[cell, stage]
            path = Path(step.out_dir) / "last.pt"
            if not path.exists():
                have[cell, stage] = 0
                continue
            state = load_checkpoint(path, "ppo")
            if (state.get("variant"), int(state.get("stage", 1))) != (cell.variant, stage):
                raise ValueError(
                    f"{path} is a stage-{state.get('stage', 1)} {state.get('variant')!r} run, not stage "
                    f"{stage} of {cell.variant!r}; choose another out_dir"
                )
            check_same_run(step, path, state)
            have[cell, stage] = int(state["frames"])
        if 2 in cell.stages and have[cell, 2] and have[cell, 1] < configs[cell, 1].ppo.total_frames:
            raise ValueError(
                f"{cell}: stage 1 has {have[cell, 1]:,} frames and is asked for "
                f"{configs[cell, 1].ppo.total_frames:,}, but its stage 2 ({configs[cell, 2].out_dir}) "
                "was already trained from it; keep stage1_frames, or delete that stage 2 to train it "
                "again"
            )


# ------------------------------------------------------------------------------------------------ running
def _evaluate_cell(
    cell: Cell, frames: dict[int, int], *, config: ExperimentsConfig, configs: dict, results: dict, evaluation: dict
) -> list[str]:
    """Evaluate ``cell``'s final checkpoint (and, in the main setting, each of its stages) on the grid's splits,
    dropping results of an earlier checkpoint first; its results go to ``results[cell, stage]``. Returns what
    it did, for the cell's progress line."""
    directory, did = cell.directory(config.out_dir), []
    evaluated = cell.stages if (cell.protocol, cell.families) == settings(config)[0] else cell.stages[-1:]
    agents = {}
    for stage in evaluated:
        checkpoint = Path(configs[cell, stage].out_dir) / "last.pt"
        if drop_stale_evaluation(directory / "evaluation" / f"stage{stage}", checkpoint, frames[stage]):
            did.append(f"stage {stage}'s results of an earlier checkpoint dropped")
        agents[stage] = f"stage{stage}={checkpoint}"
    done = evaluate_agents(list(agents.values()), out=directory / "evaluation", agent_seeds=[cell.seed], **evaluation)
    for stage, name in agents.items():
        results[cell, stage] = {split: done.results[name, split][0] for split in config.splits}
    did.append(f"evaluated stage{'s 1 and 2' if len(agents) > 1 else ' ' + str(evaluated[-1])}")
    return did


def run_experiments(config: ExperimentsConfig, *, resume: bool = False, progress: bool = True) -> dict:
    """Train and evaluate the grid of ``config`` and write its tables (see the module docstring).

    What is finished is always reused and what is not resumed, as by ``ksaven evaluate``; ``resume`` is
    accepted for the recipes' common command line. ``progress`` shows the steps' progress bars (the line per
    step is printed either way). Returns ``{"tables": {name: {row: {split: summary}}}, "out_dir", "seconds",
    "cells"}``, or, when a training run was stopped (SIGTERM, Ctrl-C), ``{"interrupted": why, ...}`` without
    tables: rerun to continue.
    """
    check_config(config)
    configs = grid_configs(config)
    grid = cells(config)
    _check_existing_runs(config, configs)  # every check before anything runs
    root = Path(config.out_dir)
    steps = StepTimer()
    classifiers = [k for k in configs if k[0] in ("pretrain_audio", "pretrain_vision")]
    print(
        f"ksaven experiments: {len(grid)} cells ({len(set(c.variant for c in grid))} variants x "
        f"{len(config.seeds)} seed{'s' * (len(config.seeds) > 1)} x {len(settings(config))} setting"
        f"{'s' * (len(settings(config)) > 1)}: {', '.join(f'{p}/{f}' for p, f in settings(config))}), "
        f"{config.stage1_frames:,} + {config.stage2_frames:,} frames each (stage 1 + stage 2), "
        f"{len(classifiers)} classifier{'s' * (len(classifiers) != 1)}, {config.num_episodes} episodes on each of "
        f"{len(config.splits)} split{'s' * (len(config.splits) > 1)}, {config.num_houses} houses; "
        f"everything goes to {root.resolve()}",
        flush=True,
    )
    dump_config(config, root / "config.yaml")
    world = World(seed=config.world_seed, num_houses=config.num_houses)
    world.build(progress=progress)

    what = {
        "pretrain_audio": "audio classifier ({} protocol, {} sounds)",
        "pretrain_vision": "vision classifier ({} protocol)",
    }
    pretrain_classifiers(
        {
            f"[classifier {i}/{len(classifiers)}] {what[key[0]].format(*key[1:])}": configs[key]
            for i, key in enumerate(classifiers, 1)
        },
        steps,
        progress=progress,
    )

    evaluation = dict(
        world=world,
        splits=config.splits,
        num_episodes=config.num_episodes,
        num_envs=config.eval_envs,
        progress=progress,
    )
    steps.start(f"[references] random and oracle on {', '.join(config.splits)} -> {root / 'references'}")
    references = evaluate_agents(["random", "oracle"], out=root / "references", agent_seeds=[0], **evaluation).table
    steps.done("evaluated")

    results: dict = {}  # (cell, stage) -> {split: [EpisodeResult]}
    trained = train_cells(
        configs,
        {cell: f"[cell {i}/{len(grid)}] {cell} -> {cell.directory(root)}" for i, cell in enumerate(grid, 1)},
        steps,
        progress=progress,
        evaluate=functools.partial(
            _evaluate_cell, config=config, configs=configs, results=results, evaluation=evaluation
        ),
    )
    if trained.interrupted:
        return {
            "interrupted": trained.interrupted,
            "out_dir": str(root),
            "cells": len(grid),
            "seconds": time.perf_counter() - steps.started,
        }

    tables = experiment_tables(config, results, references)
    write_tables(config, tables, root / "tables")
    seconds = time.perf_counter() - steps.started
    print(
        f"\nksaven experiments finished in {seconds / 60:.1f} min; tables (markdown, CSV, LaTeX) under "
        f"{(root / 'tables').resolve()}",
        flush=True,
    )
    return {"tables": tables, "out_dir": str(root), "seconds": seconds, "cells": len(grid)}


# ------------------------------------------------------------------------------------------------ tables
def _row(runs: list[list]) -> dict:
    return summarize_seeds(runs) if len(runs) > 1 else summarize(runs[0], intervals=True)


def experiment_tables(config: ExperimentsConfig, results: dict, references: dict) -> dict[str, dict]:
    """The tables of the grid from its cells' ``results`` (``{(cell, stage): {split: results}}``) and the
    ``references`` table (rows ``random`` and ``oracle``): ``{name: {row: {split: summary}}}``."""
    variants = [v for v in TRAINABLE if v in config.variants]
    (protocol, families), seeds = settings(config)[0], config.seeds

    def row(variant: str, stage: int | None = None, protocol: str = protocol, families: str = families) -> dict:
        stage = stage or max(Cell(variant, 0, protocol, families).stages)
        return {
            split: _row([results[Cell(variant, s, protocol, families), stage][split] for s in seeds])
            for split in config.splits
        }

    tables: dict[str, dict] = {}
    table1 = {VARIANTS["random"].row: references["random"]}
    table1.update({VARIANTS[v].row: row(v) for v in TABLE1 if v in variants})
    table1[ORACLE_ROW] = references["oracle"]
    tables["table1"] = table1
    if any(v in variants for v in TABLE2):
        tables["table2"] = {VARIANTS[v].row: row(v) for v in TABLE2 if v in variants}
    smt = [v for v in variants if VARIANTS[v].policy == "smt"]
    if smt:
        tables["stages"] = {f"{VARIANTS[v].row} stage {s}": row(v, s) for v in smt for s in (1, 2)}
    if len(config.protocols) > 1:
        tables["protocols"] = {
            f"{VARIANTS[v].row} ({p})": row(v, protocol=p) for v in variants for p in config.protocols
        }
    if len(config.families) > 1:
        tables["families"] = {
            f"{VARIANTS[v].row} ({f} sounds)": row(v, families=f) for v in variants for f in config.families
        }
    return tables


_TITLES = {
    "table1": "Table 1: the main comparison (the final checkpoint of each agent)",
    "table2": "Table 2: the ablations of K-SAVEN",
    "stages": "Stage 1 against stage 2 (each SMT variant's two checkpoints)",
    "protocols": "The classifiers' protocols side by side",
    "families": "Default and shuffled sound families side by side (the control)",
}


def _note(config: ExperimentsConfig, name: str) -> str:
    protocol, families = settings(config)[0]
    seeds = config.seeds
    interval = (
        f"the mean over training seeds {', '.join(map(str, seeds))} of each seed's mean; the 95% interval "
        "resamples seeds and episodes (a two-level bootstrap)"
        if len(seeds) > 1
        else f"the mean over episodes (training seed {seeds[0]}) with its 95% bootstrap interval"
    )
    setting = {"protocols": f"{families} sounds", "families": f"{protocol} protocol"}.get(
        name, f"{protocol} protocol, {families} sounds"
    )
    return (
        f"{config.num_episodes} episodes per split; each cell is {interval}; {setting}; SR, SPL, SNA, SWS in "
        "percent, DTG in metres. Random and the oracle are evaluated once (they neither listen nor look); "
        "the GRU baselines are their stage-1 run, the SMT agents their stage 2 unless a row says "
        "otherwise."
    )


def write_tables(config: ExperimentsConfig, tables: dict[str, dict], directory: str | Path) -> Path:
    """``<name>.md``, ``.csv``, ``.tex`` of each table, all of them in ``tables.md`` (titles and notes) and
    ``tables.json``, under ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    sections = []
    for name, table in tables.items():
        for fmt, suffix in (("markdown", "md"), ("csv", "csv"), ("latex", "tex")):
            (directory / f"{name}.{suffix}").write_text(format_table(table, fmt) + "\n")
        sections.append(f"## {_TITLES[name]}\n\n{_note(config, name)}\n\n{format_table(table, 'markdown')}")
    (directory / "tables.md").write_text("# ksaven experiments\n\n" + "\n\n".join(sections) + "\n")
    (directory / "tables.json").write_text(
        json.dumps({"seeds": config.seeds, "settings": settings(config), "tables": tables}, indent=1) + "\n"
    )
    return directory


def print_tables(result: dict) -> None:
    """What ``recipes/experiments.py`` prints at the end: the tables, or how to continue a stopped run."""
    if "interrupted" in result:
        print(f"stopped ({result['interrupted']}): rerun the same command to continue")
        return
    print((Path(result["out_dir"]) / "tables" / "tables.md").read_text())
