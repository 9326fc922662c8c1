"""``ksaven quickstart``: the whole pipeline at a small, stated scale, each step reusing what is already built.

    world (houses, episode sets)  ->  views  ->  knowledge graph  ->  audio classifier  ->  vision classifier
      ->  stage 0 (imitation of the oracle), stage 1 and stage 2 of each variant (``savi``, ``ksaven``)
      ->  evaluation of random, oracle and the
      trained agents on the four test splits  ->  table with 95% intervals, figures

The quickstart is a small experiment grid (:mod:`ksaven.experiments`), one cell per variant, laid out under one
folder: its classifier and stage configs come from the builders the grid uses (:mod:`ksaven.pipelines.configs`,
the recipes' small configs with the quickstart's world and frame budgets, :func:`step_configs`), and the same
loop trains them (:mod:`ksaven.pipelines.runner`); the views, the knowledge graph's triples, the one evaluation
of every agent together and the figures are its own steps. Every step writes under ``out_dir`` what its recipe
writes on its own (``recipes/pretrain_*.py``, ``recipes/stage0.py``, ``stage1.py``, ``stage2.py``,
``ksaven evaluate``). A step whose output is complete is skipped (a pretraining's ``report.md``, a training
run's frame count in ``last.pt``); an interrupted one resumes (pretraining and training from ``last.pt``,
evaluation from its per-episode JSONL).

At the default scale (:class:`QuickstartConfig`) the agents train on tens of thousands of frames, where the
paper trains on 300 M: the table says how far that gets (docs/results.md has what it reached, and how long it
took).

``ksaven --help`` builds the quickstart's options from :class:`QuickstartConfig`, so this module is imported at
every start of the command line, and is kept light for it: the code of the steps (the world, views, knowledge
graph, pretraining, training and evaluation: torch, torchrl, scipy) is imported inside the functions that run it.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from ksaven import ontology
from ksaven.progress import StepTimer
from ksaven.runtime import WORKERS

#: The variants the quickstart trains, in table order.
VARIANTS = ("savi", "ksaven")
STAGE_NAMES = ("stage 0, the oracle imitated", "stage 1 of PPO", "stage 2 of PPO")


@dataclasses.dataclass
class QuickstartConfig:
    """The quickstart's scale. Each field is a ``ksaven quickstart`` option of the same name."""

    out_dir: str = "ksaven_runs/quickstart"
    world_seed: int = 0  # the world's
    #: 20 seen, 4 unseen: 10 training houses taught those houses more than the task (docs/learning.md,
    #: "Unseen houses"), and the 4 unseen houses make the UH splits more than two houses' luck
    num_houses: int = 24
    num_episodes: int = 100  # per test split, but SH/HS
    #: SH/HS, the split of the learning check: at 100 episodes the 95% interval of an SR near 10% is about 12
    #: points wide (binomial arithmetic), too wide to tell trained agents apart; at 1000, about 4
    sh_hs_episodes: int = 1000
    variants: tuple[str, ...] = VARIANTS
    audio_spectrograms: int = 4000  # the audio classifier's training set (val, test, unheard: a quarter each)
    audio_epochs: int = 4
    vision_epochs: int = 6
    #: stage 0, the oracle imitated (DAgger; not in the paper): at this budget it teaches far more than PPO's
    #: reward, and PPO after it lost what it had learned (docs/learning.md), so the quickstart's agents are
    #: stage 0's and the PPO stages are options (0: skipped). 4 rounds of 12,800 (recipes/stage0.py: of 8,000):
    #: chosen on the val episodes, within the 30-minute budget (docs/learning.md)
    stage0_frames: int = 51_200
    #: stage 0's passes over its frames after each round; 0: ``ImitationConfig.epochs``, recipes/stage0.py's
    stage0_epochs: int = 0
    #: stage 0's teacher plans to a heading that sees the goal, so its Stops are in view
    #: (``ImitationConfig.teacher_faces_goal``)
    stage0_teacher_faces_goal: bool = False
    stage1_frames: int = 0
    stage2_frames: int = 0
    #: stage 2's scene memory (the paper: 150; the small config: 16): at this scale 16 entries cost SAVi much of
    #: its stage-1 success and 8 kept it (docs/training.md)
    memory_size: int = 8
    num_envs: int = 16  # training envs
    frames_per_batch: int = 1600  # frames a PPO update trains on (100 steps of the 16 envs)
    eval_envs: int = 32  # evaluation episodes run at once
    agent_seed: int = 0
    #: the trained agents sample from softmax(logits / temperature), not SAVi's 1: at 1 the imitating student
    #: wanders off the way its argmax would keep, at 0 (greedy) it loops; chosen on the val episodes
    #: (docs/learning.md)
    temperature: float = 0.5
    #: processes that train the agents side by side, then play the evaluation's (agent, split) runs, each with
    #: its share of the torch threads (1: one after another in this process)
    workers: int = WORKERS
    train: bool = True  # False: only random and oracle (the world and the evaluation; seconds)


def episode_counts(config: QuickstartConfig) -> dict[str, int]:
    """Episodes of each test split the quickstart evaluates."""
    return {split: config.sh_hs_episodes if split == "SH/HS" else config.num_episodes for split in ontology.TEST_SPLITS}


def step_configs(config: QuickstartConfig) -> dict:
    """The recipe configs of each step: ``pretrain_audio``, ``pretrain_vision`` and ``(variant, stage)`` for the
    stages given frames (:mod:`ksaven.pipelines.configs` builds each). The builders are imported here, not with
    the module, because they import torch, kept off ``ksaven --help``."""
    from ksaven.pipelines.configs import audio_pretrain_config, stage_configs, vision_pretrain_config
    from ksaven.train.stage1 import SMALL_CURRICULUM, SMALL_PPO

    root = Path(config.out_dir)
    world = dict(world_seed=config.world_seed, num_houses=config.num_houses)
    out = {
        "pretrain_audio": audio_pretrain_config(
            root / "pretrain_audio",
            spectrograms=config.audio_spectrograms,
            epochs=config.audio_epochs,
            patience=2,
            **world,
        ),
        "pretrain_vision": vision_pretrain_config(
            root / "pretrain_vision", root / "data", epochs=config.vision_epochs, patience=3, **world
        ),
    }
    checkpoints = dict(
        audio_checkpoint=str(Path(out["pretrain_audio"].out_dir) / "best.pt"),
        vision_checkpoint=str(Path(out["pretrain_vision"].out_dir) / "best.pt"),
    )
    for variant in config.variants:
        stages = stage_configs(
            root / variant,
            variant,
            {0: config.stage0_frames, 1: config.stage1_frames, 2: config.stage2_frames},
            num_envs=config.num_envs,
            frames_per_batch=config.frames_per_batch,
            memory_size=config.memory_size,
            ppo=dict(eval_every=0, checkpoint_every=5),  # the quickstart evaluates at the end, on the test splits
            stage1_ppo={**SMALL_PPO, "curriculum": SMALL_CURRICULUM},
            imitation=_imitation_overrides(config),
            **checkpoints,
            **world,
        )
        out.update({(variant, stage): step for stage, step in stages.items()})
    return out


def _imitation_overrides(config: QuickstartConfig) -> dict:
    """Stage 0's settings the quickstart sets; the rest are recipes/stage0.py's."""
    out = {"teacher_faces_goal": config.stage0_teacher_faces_goal}  # this field decides, both ways
    if config.stage0_epochs:
        out["epochs"] = config.stage0_epochs
    return out


def run_quickstart(config: QuickstartConfig, *, progress: bool = True) -> dict:
    """Run the quickstart (see the module docstring); returns ``{"table": ..., "out_dir": ..., "seconds": ...}``,
    or, when a training run was stopped (SIGTERM, Ctrl-C), ``{"interrupted": why, ...}`` without a table: rerun
    to continue. The steps' code is imported here, not with the module, because it imports torch, kept off
    ``ksaven --help``."""
    from ksaven.pipelines.runner import pretrain_classifiers, train_cells
    from ksaven.workers import check_workers
    from ksaven.world import World, load_or_build_episode_set

    check_workers(config.workers)
    for v in config.variants:
        if v not in VARIANTS:
            raise ValueError(f"variants: {v!r} is not one the quickstart trains; choose from {VARIANTS}")
    root = Path(config.out_dir)
    if config.train and not (config.stage0_frames or config.stage1_frames):
        raise ValueError("stage0_frames and stage1_frames are both 0: stage 2 starts from a stage 0 or a stage 1")
    frames = (config.stage0_frames, config.stage1_frames, config.stage2_frames)
    stages = tuple(s for s, n in enumerate(frames) if n)
    side_by_side = config.workers > 1 and len(config.variants) > 1  # the agents train in one step
    steps = StepTimer(3 + (4 + (1 if side_by_side else len(config.variants)) if config.train else 0))
    world = World(seed=config.world_seed, num_houses=config.num_houses)
    seen, unseen = world.house_indices("seen"), world.house_indices("unseen")
    print(
        f"ksaven quickstart: {config.num_houses} houses of world seed {config.world_seed} ({len(seen)} seen, "
        f"{len(unseen)} unseen), {config.sh_hs_episodes} episodes of SH/HS and {config.num_episodes} of each other "
        "test split"
        + (
            f", {' and '.join(config.variants)} trained for {' + '.join(f'{frames[s]:,}' for s in stages)} frames "
            f"({' + '.join(STAGE_NAMES[s] for s in stages)}); the paper trains for 300 M of PPO"
            if config.train
            else ", random and oracle agents"
        )
        + f"; everything goes to {root.resolve()}"
    )

    steps.start("houses and episode sets")
    world.build(progress=progress)
    counts = episode_counts(config)
    for split in ("val", *ontology.TEST_SPLITS):
        load_or_build_episode_set(world, split, num_episodes=counts.get(split, config.num_episodes))
    steps.done(f"{len(seen) + len(unseen)} houses in {world.directory}")
    agents = ["random", "oracle"]
    if config.train:
        configs = step_configs(config)
        steps.start("views (pybullet renders, cached per house)")
        from ksaven.sensors.vision import ViewCache

        views = ViewCache()
        count = sum(4 * views.views(world.house(i)).num_nodes for i in (*seen, *unseen))
        steps.done(f"{count:,} views in {views.root}")

        steps.start("knowledge graph (the paper's object-region tables, shipped)")
        from ksaven.kg import KnowledgeGraph
        from ksaven.kg.triples import graph_triples, write_triples

        graph = KnowledgeGraph.from_tables()
        triples = graph_triples(graph)
        for suffix in ("csv", "jsonl"):
            write_triples(triples, root / "kg" / f"kg_paper.{suffix}")
        steps.done(f"{len(triples)} triples -> {root / 'kg'}")

        classifiers = {
            f"{recipe.removeprefix('pretrain_')} classifier (recipes/{recipe}.py)": configs[recipe]
            for recipe in ("pretrain_audio", "pretrain_vision")
        }
        pretrain_classifiers(classifiers, steps, progress=progress)
        planned = ", then ".join(f"stage {s} (recipes/stage{s}.py) for {frames[s]:,} frames" for s in stages)
        cells = {variant: f"{variant}: {planned} -> {root / variant}" for variant in config.variants}
        trained = train_cells(configs, cells, steps, progress=progress, workers=config.workers)
        if trained.interrupted:
            return {
                "interrupted": trained.interrupted,
                "out_dir": str(root),
                "seconds": time.perf_counter() - steps.started,
            }
        agents += [str(Path(configs[v, stages[-1]].out_dir) / "last.pt") for v in config.variants]  # the last stage

    steps.start("evaluation on the four test splits")
    from ksaven.evaluate.recipe import evaluate_agents, print_evaluation

    evaluation = evaluate_agents(
        agents,
        world=world,
        out=root / "evaluation",
        num_episodes=counts,
        num_envs=config.eval_envs,
        agent_seeds=[config.agent_seed],
        temperature=config.temperature,
        workers=config.workers,
        progress=progress,
    )
    print_evaluation(evaluation)
    table = evaluation.table
    steps.done()

    steps.start("figures")
    from ksaven.evaluate.figures import learning_curves, read_evaluation, success_by_distance, trajectories

    results = read_evaluation(root / "evaluation")
    figures = [success_by_distance(results, root / "evaluation" / "success_by_distance.png")]
    shown = (
        [a for a in results if a not in ("random", "oracle")] if config.train else None
    )  # the trained agents beside the oracle
    figures.append(
        trajectories(
            results,
            world,
            load_or_build_episode_set(world, "SH/HS", num_episodes=counts["SH/HS"]),
            root / "evaluation" / "trajectories_sh_hs.png",
            split="SH/HS",
            agents=shown,
        )
    )
    if config.train:
        runs = [root / v / f"stage{s}" for v in config.variants for s in stages]
        figures.append(
            learning_curves(
                runs, root / "learning_curves.png", labels=[f"{v} stage {s}" for v in config.variants for s in stages]
            )
        )
    for path in figures:
        print(f"    {path}")
    steps.done()
    seconds = time.perf_counter() - steps.started
    print(
        f"\nksaven quickstart finished in {seconds / 60:.1f} min; results, tables (markdown, CSV, LaTeX), "
        f"figures and checkpoints are under {root.resolve()}"
    )
    return {"table": table, "out_dir": str(root), "seconds": seconds}
