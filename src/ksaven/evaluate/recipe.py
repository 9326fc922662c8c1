"""Evaluation as a recipe config and one call, shared by ``ksaven evaluate`` and ``recipes/evaluate.py``.

:func:`evaluate_agents` runs agents (``random``, ``oracle`` or training checkpoints) on episode sets of the
test splits, for one or several agent seeds, and writes under ``out``:

* ``<agent>/<split>.jsonl`` per-episode results (with several seeds, ``<agent>/seed<k>/<split>.jsonl``; for the
  ``k``-th checkpoint of an agent given as ``LABEL=PATH1,PATH2,...``, ``<LABEL>/train<k>/...``), which a rerun
  resumes from: finished episodes are not run again;
* ``table.md``, ``table.csv``, ``table.tex``: a row per agent, a column group per split, each cell ``mean [95%
  interval]`` (over episodes for one run; over runs and episodes, a two-level bootstrap, for several: agent
  seeds, or the checkpoints of ``LABEL=PATH1,PATH2,...``, one per training seed, or both);
* ``table.json``: the same summaries as data, each seed's own summary included, and under ``"failures"`` the
  failure shares of each row and split (:func:`ksaven.evaluate.failures.summarize_failures`);
* ``failures.md``: where episodes fail, a row per agent, split and sound group (all episodes, those that ended
  while the goal still sounded, those that ended after): the share (%) in each failure category;
* ``houses.md``: each row's SR house by house, a table per split (:mod:`ksaven.evaluate.houses`);
* ``comparison.md``, for each ``compare`` pair ``(a, b)``: the paired difference ``a - b`` on the same episodes
  per split, with its interval.

``EvaluateConfig`` is what ``recipes/evaluate.py`` reads (``ksaven/configs/evaluate.yaml`` mirrors its
defaults); :func:`run_evaluate` runs one.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path

from tqdm.auto import tqdm

from ksaven import ontology
from ksaven.config import dump_config
from ksaven.evaluate.agents import REFERENCE_AGENTS, make_agent
from ksaven.evaluate.evaluator import evaluate
from ksaven.evaluate.failures import FAILURES_NOTE, format_failures, summarize_failures
from ksaven.evaluate.houses import HOUSES_NOTE, format_houses, summarize_houses
from ksaven.evaluate.tables import compare as paired
from ksaven.evaluate.tables import format_table, summarize, summarize_seeds
from ksaven.evaluate.trained import load_trained_agent
from ksaven.runtime import WORKERS
from ksaven.soundspaces.world import make_world
from ksaven.workers import check_workers, run_jobs
from ksaven.world import load_or_build_episode_set
from ksaven.world.episodes import check_split, default_splits


@dataclasses.dataclass
class EvaluateConfig:
    out_dir: str = "ksaven_runs/evaluate"
    agents: list[str] = dataclasses.field(default_factory=lambda: ["random", "oracle"])  # or checkpoints (last.pt)
    splits: list[str] = dataclasses.field(default_factory=lambda: list(ontology.TEST_SPLITS))
    num_episodes: int = 1000  # per split
    num_envs: int = 32  # episodes run at once
    agent_seeds: list[int] = dataclasses.field(default_factory=lambda: [0])  # several: rows aggregate over seeds
    greedy: bool = False  # trained agents take their most probable action (default: sampled)
    temperature: float = 1.0  # trained agents sample from softmax(logits / temperature) (1: their own distribution)
    audio_checkpoint: str | None = None  # trained agents' classifiers (default: the ones their training used)
    vision_checkpoint: str | None = None
    world_seed: int = 0
    num_houses: int = ontology.NUM_HOUSES
    data: str = ""  # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces root (splits: its own, e.g. [val])
    episode_seed: int = 0
    object_split: str = "default"
    compare: list[str] = dataclasses.field(default_factory=list)  # two of `agents`: their paired difference
    workers: int = WORKERS  # processes playing the (agent, split, seed) runs at once (1: in this process)


@dataclasses.dataclass
class Evaluation:
    """What :func:`evaluate_agents` wrote: ``table`` ``{row: {split: summary}}``, ``comparison`` ``{"a - b":
    {split: difference}}``, ``results`` ``{(agent, split): [results of each run]}`` (runs: each training run
    of the agent, then each agent seed), ``training_runs`` ``{row: [checkpoint, ...]}`` for the agents given as
    ``LABEL=PATH1,PATH2,...``, ``failures`` ``{row: {split: failure shares}}`` (the runs pooled, see
    :func:`ksaven.evaluate.failures.summarize_failures`)."""

    table: dict[str, dict[str, dict]]
    comparison: dict[str, dict[str, dict]]
    results: dict[tuple[str, str], list[list]]
    seeds: list[int]
    out: Path
    training_runs: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    failures: dict[str, dict[str, dict]] = dataclasses.field(default_factory=dict)


MUTE = "mute:"  # an agent name's prefix: the checkpoint's agent with its audio zeroed


@dataclasses.dataclass
class _Run:
    """One agent (a checkpoint of ``member``, acting with ``seed``) on one split: where its results go."""

    member: str
    seed: int
    row: str
    tag: dict
    jsonl: Path
    description: str  # the progress bar's label


def load_agent(
    name: str,
    *,
    seed: int = 0,
    greedy: bool = False,
    temperature: float = 1.0,
    audio_checkpoint: str | None = None,
    vision_checkpoint: str | None = None,
):
    """(agent, table row, output folder, resume tag) for ``random``, ``oracle`` or a training checkpoint.

    ``LABEL=PATH`` names a checkpoint's row and folder ``LABEL`` (default: its variant and stage), so runs of
    one variant (the two protocols, ``families=shuffled``, other seeds) sit side by side in one table.
    ``mute:PATH`` is the checkpoint's agent hearing nothing (its audio zeroed; row "..., audio zeroed")."""
    label, sep, path = name.partition("=")
    if sep:
        if not label.strip() or "/" in label:
            raise ValueError(
                f"agent {name!r}: the label before '=' must be non-empty and have no '/' (it names a "
                "table row and a folder)"
            )
        agent, _, _, info = load_agent(
            path,
            seed=seed,
            greedy=greedy,
            temperature=temperature,
            audio_checkpoint=audio_checkpoint,
            vision_checkpoint=vision_checkpoint,
        )
        return agent, label.strip(), label.strip().replace(" ", "_"), info
    if name in REFERENCE_AGENTS:
        return make_agent(name, seed=seed), name, name, {"agent": name, "agent_seed": seed}
    mute, checkpoint = name.startswith(MUTE), name.removeprefix(MUTE)
    if not (checkpoint.endswith(".pt") or Path(checkpoint).is_file()):
        raise ValueError(
            f"unknown agent {name!r}; expected one of {tuple(REFERENCE_AGENTS)} or a checkpoint file "
            f"(the last.pt of recipes/stage1.py or stage2.py), or mute:<checkpoint>"
        )

    agent = load_trained_agent(
        checkpoint,
        greedy=greedy,
        temperature=temperature,
        seed=seed,
        audio_checkpoint=audio_checkpoint,
        vision_checkpoint=vision_checkpoint,
        mute=mute,
    )
    info = agent.info
    # how it acts and hears, as the row says it and as its folder is named
    tags = [("greedy", "greedy")] if greedy else []
    tags += [(f"temperature {temperature:g}", f"t{temperature:g}")] if not greedy and temperature != 1.0 else []
    tags += [("audio zeroed", "mute")] if mute else []
    row = f"{info['variant']} (stage {info['stage']}" + "".join(f", {r}" for r, _ in tags) + ")"
    folder = f"{info['variant']}-stage{info['stage']}" + "".join(f"-{f}" for _, f in tags)
    return agent, row, folder, info


def training_runs(name: str) -> list[str]:
    """The agents of one table row: ``[name]``, or for ``LABEL=PATH1,PATH2,...`` (checkpoints of one agent from
    several training seeds) ``["LABEL=PATH1", "LABEL=PATH2", ...]``, whose results the row aggregates.

    Examples:
        >>> training_runs("ksaven=runs/s0/last.pt,runs/s1/last.pt")
        ['ksaven=runs/s0/last.pt', 'ksaven=runs/s1/last.pt']
        >>> training_runs("random")
        ['random']
    """
    label, sep, paths = name.partition("=")
    if not sep or "," not in paths:
        if "," in name:
            raise ValueError(
                f"agent {name!r}: checkpoints of several training seeds need a label naming their row: "
                f"LABEL=PATH1,PATH2 (e.g. 'ksaven={name}')"
            )
        return [name]
    parts = [p.strip() for p in paths.split(",")]
    if not all(parts):
        raise ValueError(f"agent {name!r}: an empty checkpoint between commas; give LABEL=PATH1,PATH2,...")
    repeated = sorted({p for p in parts if parts.count(p) > 1})
    if repeated:
        raise ValueError(f"agent {name!r}: {repeated} given more than once; each training seed's checkpoint once")
    return [f"{label}={p}" for p in parts]


def _seed_list(agent_seeds) -> list[int]:
    seeds = [int(s) for s in agent_seeds] or [0]
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    if repeated:
        raise ValueError(f"agent seed{'s' * (len(repeated) > 1)} {repeated} given more than once")
    return seeds


def _pairs(compare, agents: list[str]) -> list[tuple[str, str]]:
    """The ``compare`` pairs as agent names; an agent given as ``LABEL=PATH`` may be named by its label."""
    labels = {a.partition("=")[0].strip(): a for a in agents if "=" in a}
    pairs = [tuple(a if a in agents else labels.get(a, a) for a in pair) for pair in compare]
    for pair in pairs:
        if len(pair) != 2:
            raise ValueError(f"compare takes two agents, got {list(pair)}")
        missing = [a for a in pair if a not in agents]
        if missing:
            raise ValueError(
                f"compare: {missing} {'is' if len(missing) == 1 else 'are'} not among the evaluated "
                f"agents {agents}; add {'it' if len(missing) == 1 else 'them'} to the agents"
            )
        if pair[0] == pair[1]:
            raise ValueError(f"compare: {pair[0]!r} against itself; name two agents")
    return pairs


def _episode_counts(num_episodes: int | Mapping[str, int], splits: list[str]) -> dict[str, int]:
    if isinstance(num_episodes, Mapping):
        missing = [s for s in splits if s not in num_episodes]
        if missing:
            raise ValueError(
                f"num_episodes names no count for {', '.join(missing)}; give one for every split "
                f"evaluated ({', '.join(splits)}) or a single count"
            )
        counts = {s: num_episodes[s] for s in splits}
    else:
        counts = dict.fromkeys(splits, num_episodes)
    for split, n in counts.items():
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ValueError(f"num_episodes for {split} is {n!r}; expected a positive integer")
    return counts


def evaluate_agents(
    agents: list[str],
    *,
    world,
    out,
    splits=None,
    num_episodes: int | Mapping[str, int] = 1000,
    object_split: str = "default",
    episode_seed: int = 0,
    num_envs: int = 32,
    agent_seeds=(0,),
    greedy: bool = False,
    temperature: float = 1.0,
    audio_checkpoint: str | None = None,
    vision_checkpoint: str | None = None,
    compare=(),
    workers: int = 1,
    progress: bool = True,
) -> Evaluation:
    """Evaluate ``agents`` on ``splits`` (default: the four test splits; a SoundSpaces root's: all its splits) for each of ``agent_seeds``; writes the
    per-episode results, the tables and the comparisons under ``out`` (see the module docstring) and resumes
    from the results already there. ``num_episodes`` is per split: one count for all, or ``{split: count}``
    with every split named. ``compare`` holds pairs of ``agents``. ``greedy`` and ``temperature`` are how trained
    agents act (:class:`ksaven.evaluate.trained.TrainedAgent`); random and the oracle are unaffected.
    ``workers`` > 1 plays the (agent, split, seed) runs in that many processes at once (:mod:`ksaven.workers`):
    the same episodes and actions, so the same results (to float rounding in the networks)."""
    agents = list(agents)
    splits = [check_split(world, split) for split in splits or default_splits(world)]
    counts = _episode_counts(num_episodes, splits)
    seeds = _seed_list(agent_seeds)
    pairs = _pairs(compare, agents)  # every check before anything runs
    members = {name: training_runs(name) for name in agents}
    world.build(progress=progress)
    out = Path(out)
    options = dict(
        greedy=greedy, temperature=temperature, audio_checkpoint=audio_checkpoint, vision_checkpoint=vision_checkpoint
    )
    described: dict[tuple[str, int], tuple[str, str, dict]] = {}  # (member, seed): its row, folder and tag
    plan = []  # (split, name, runs): every agent loaded and checked before anything runs
    for split in splits:
        for name in agents:
            grouped = len(members[name]) > 1
            runs = []
            for k, member in enumerate(members[name]):
                for seed in seeds:
                    if (member, seed) not in described:
                        described[member, seed] = load_agent(member, seed=seed, **options)[1:]
                    row, folder, tag = described[member, seed]
                    directory = out / folder / f"train{k}" if grouped else out / folder
                    directory = directory / f"seed{seed}" if len(seeds) > 1 else directory
                    runs.append(
                        _Run(
                            member=member,
                            seed=seed,
                            row=row,
                            tag=tag,
                            jsonl=directory / f"{split.lower().replace('/', '_')}.jsonl",
                            description=(
                                f"{row} {split}{f' run {k}' if grouped else ''}{f' seed {seed}' * (len(seeds) > 1)}"
                            ),
                        )
                    )
            kinds = {(run.tag.get("variant", run.tag.get("agent")), run.tag.get("stage")) for run in runs}
            if len(kinds) > 1:
                found = ", ".join(f"{v} stage {s}" for v, s in sorted(kinds, key=str))
                raise ValueError(
                    f"agent {name!r}: its checkpoints are of {found}; a row over training seeds "
                    "takes checkpoints of one variant and stage (give the others rows of their own)"
                )
            plan.append((split, name, runs))
    episode_sets = {
        split: load_or_build_episode_set(
            world, split, num_episodes=counts[split], object_split=object_split, seed=episode_seed
        )
        for split in splits
    }
    if check_workers(workers) > 1:
        _evaluate_in_workers(plan, episode_sets, world, workers, num_envs, options, progress)
    table: dict[str, dict] = {}
    failures: dict[str, dict] = {}
    houses: dict[str, dict] = {}
    rows: dict[str, str] = {}
    results: dict[tuple[str, str], list[list]] = {}
    for split, name, runs in plan:
        done = []
        for run in runs:  # after the workers, each resumes from their results: nothing is left to run
            agent = load_agent(run.member, seed=run.seed, **options)[0]
            done.append(
                evaluate(
                    agent,
                    episode_sets[split],
                    world=world,
                    num_envs=num_envs,
                    progress=progress,
                    tag=run.tag,
                    jsonl=run.jsonl,
                    description=run.description,
                )
            )
        rows[name] = runs[0].row
        results[name, split] = done
        table.setdefault(rows[name], {})[split] = (
            summarize_seeds(done) if len(done) > 1 else summarize(done[0], intervals=True)
        )
        failures.setdefault(rows[name], {})[split] = summarize_failures(done)
        houses.setdefault(rows[name], {})[split] = summarize_houses(done)
    comparison: dict[str, dict] = {}
    for a, b in pairs:
        label = f"{rows[a]} - {rows[b]}"
        for split in splits:
            difference = paired(results[a, split], results[b, split], names=(rows[a], rows[b]))
            comparison.setdefault(label, {})[split] = difference
    out.mkdir(parents=True, exist_ok=True)
    for fmt, suffix in (("markdown", "md"), ("csv", "csv"), ("latex", "tex")):
        (out / f"table.{suffix}").write_text(format_table(table, fmt) + "\n")
    groups = {rows[name]: [m.partition("=")[2] for m in runs] for name, runs in members.items() if len(runs) > 1}
    (out / "table.json").write_text(
        json.dumps({"agent_seeds": seeds, "training_runs": groups, "table": table, "failures": failures}, indent=1)
        + "\n"
    )
    (out / "failures.md").write_text(_failures_text(failures, seeds, groups) + "\n")
    (out / "houses.md").write_text(f"{HOUSES_NOTE}\n\n{format_houses(houses)}\n")
    if comparison:
        (out / "comparison.md").write_text(_comparison_text(comparison, seeds, groups) + "\n")
    return Evaluation(table, comparison, results, seeds, out, groups, failures)


def _evaluate_job(*, world, episodes, options: dict, num_envs: int, run: _Run) -> int:
    """A worker's run: the agent loaded in its own process, its results appended to ``run.jsonl``."""
    agent = load_agent(run.member, seed=run.seed, **options)[0]
    evaluate(agent, episodes, world=world, num_envs=num_envs, progress=False, tag=run.tag, jsonl=run.jsonl)
    return len(episodes)


def _lines(path: Path) -> int:
    """Complete result lines in a JSONL file so far (0 before it exists)."""
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _evaluate_in_workers(plan, episode_sets, world, workers: int, num_envs: int, options: dict, progress: bool):
    """Every run of ``plan`` in ``workers`` processes, the longest (most episodes, trained agents) first; one
    bar over all their episodes, read from the JSONL files they write."""
    jobs, cost, files = [], [], []
    for split, _, runs in plan:
        episodes = episode_sets[split]
        for run in runs:
            jobs.append(
                (_evaluate_job, dict(world=world, episodes=episodes, options=options, num_envs=num_envs, run=run))
            )
            cost.append(len(episodes) * (1 if run.member in REFERENCE_AGENTS else 10))
            files.append(run.jsonl)
    total = sum(len(episode_sets[split]) * len(runs) for split, _, runs in plan)
    bar = tqdm(total=total, desc=f"evaluation ({workers} processes)", unit="ep", disable=not progress, leave=False)
    try:
        run_jobs(jobs, workers, cost=cost, bar=bar, poll=lambda: sum(_lines(f) for f in files))
    finally:
        bar.close()


def _seeds_note(seeds: list[int], groups: dict | None = None) -> str:
    """What a row of several runs is the mean of, or '' when every row is one run."""
    notes = []
    if len(seeds) > 1:
        notes.append(f"Each row is the mean over agent seeds {', '.join(map(str, seeds))} of each seed's mean")
    for row, paths in (groups or {}).items():
        notes.append(
            f"'{row}' is the mean over its {len(paths)} training runs ({', '.join(paths)})"
            + (", each with every agent seed" if len(seeds) > 1 else "")
        )
    if not notes:
        return ""
    return "; ".join(notes) + "; the 95% interval resamples the runs and the episodes (a two-level bootstrap)."


def _comparison_text(comparison: dict, seeds: list[int], groups: dict | None = None) -> str:
    text = (
        "Paired differences, first agent minus second, on the same episodes: mean [95% bootstrap interval]; "
        "SR, SPL, SNA and SWS in percentage points, DTG in metres."
    )
    note = _seeds_note(seeds, groups)
    if note:
        text += " " + note.replace("Each row", "Each agent")
    return f"{text}\n\n{format_table(comparison, 'markdown')}"


def _failures_text(failures: dict, seeds: list[int], groups: dict | None = None) -> str:
    several = len(seeds) > 1 or bool(groups)
    pooled = " A row of several runs pools their episodes (n counts them all)." if several else ""
    return f"{FAILURES_NOTE}{pooled}\n\n{format_failures(failures)}"


def print_evaluation(evaluation: Evaluation) -> None:
    """The table (and comparisons) of an evaluation, where its episodes fail, and where its files are."""
    print(format_table(evaluation.table, "markdown"))
    note = _seeds_note(evaluation.seeds, evaluation.training_runs)
    if note:
        print(f"\n{note}")
    if evaluation.failures:
        print("\nWhere episodes fail, % of episodes: all (sound on/sound ended at the end); see failures.md")
        print(format_failures(evaluation.failures, compact=True))
    if evaluation.comparison:
        print(f"\n{_comparison_text(evaluation.comparison, evaluation.seeds, evaluation.training_runs)}")
    print(f"\nper-episode results and tables: {evaluation.out.resolve()}")


def run_evaluate(config: EvaluateConfig, *, resume: bool = False, progress: bool = True) -> Evaluation:
    """Run ``config`` (see the module docstring). Results already under ``config.out_dir`` are always resumed
    from, as by ``ksaven evaluate``; ``resume`` is accepted for the recipes' common command line."""
    if config.compare and len(config.compare) != 2:
        raise ValueError(f"compare takes two of the agents, or none ([]), got {config.compare}")
    world = make_world(config.data, config.world_seed, config.num_houses)
    evaluation = evaluate_agents(
        config.agents,
        world=world,
        out=config.out_dir,
        splits=config.splits,
        num_episodes=config.num_episodes,
        object_split=config.object_split,
        episode_seed=config.episode_seed,
        num_envs=config.num_envs,
        agent_seeds=config.agent_seeds,
        greedy=config.greedy,
        temperature=config.temperature,
        audio_checkpoint=config.audio_checkpoint,
        vision_checkpoint=config.vision_checkpoint,
        compare=[config.compare] if config.compare else [],
        workers=config.workers,
        progress=progress,
    )
    dump_config(config, Path(config.out_dir) / "config.yaml")
    return evaluation
