"""The loop of a pipeline: each classifier pretrained unless it is done, then, cell by cell, each stage trained
unless its ``last.pt`` holds the frames asked and the cell handed to its evaluation.

A *cell* is whatever keys a pipeline's stage configs (``configs[cell, stage]``, stage 0, 1 or 2): a variant in the
quickstart, a (variant, seed, protocol, families) in the grid. A classifier whose ``report.md`` exists is kept; a
stage whose ``last.pt`` holds fewer frames than asked resumes from it; a training run stopped early (SIGTERM,
Ctrl-C) ends the loop, to be continued by running the pipeline again. With ``workers`` > 1 the cells train side by
side in processes of their own (:func:`train_side_by_side`).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from collections.abc import Callable, Hashable
from pathlib import Path

from tqdm.auto import tqdm

from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict
from ksaven.pipelines.configs import STAGES
from ksaven.pretrain import pretrain_unless_done
from ksaven.progress import StepTimer
from ksaven.train.imitation import round_frames
from ksaven.train.ppo import print_summary
from ksaven.train.stage0 import run_stage0
from ksaven.train.stage1 import run_stage1
from ksaven.train.stage2 import run_stage2
from ksaven.workers import check_workers, run_jobs

#: What trains each stage's config.
STAGE_RUNS = {0: run_stage0, 1: run_stage1, 2: run_stage2}


def stage_frames(config, stage: int) -> int:
    """The frames stage ``stage``'s ``config`` trains: stage 0's imitation (whole batches in each round,
    :func:`ksaven.train.imitation.round_frames`), stage 1's or 2's PPO."""
    if stage == 0:
        return round_frames(config.imitation) * len(config.imitation.teacher)
    return config.ppo.total_frames


def trained_frames(path: str | Path) -> int:
    """The frames the training checkpoint ``path`` holds; 0 when there is none."""
    return int(load_checkpoint(path, "ppo")["frames"]) if Path(path).exists() else 0


#: Config keys a stage's checkpoint may differ in from the run a pipeline asks for: its paths (the pipeline's
#: folder may be moved) and what only changes how long the run trains or how it is logged.
FREE_KEYS = {
    "out_dir",
    "audio_checkpoint",
    "vision_checkpoint",
    "init_checkpoint",
    "stage1_checkpoint",
    "ppo.total_frames",
    "ppo.checkpoint_every",
    "ppo.eval_every",
    "ppo.eval_episodes",
    "ppo.logger",
    "ppo.device",
    "imitation.total_frames",
    "imitation.logger",
    "imitation.device",
}


def _flat(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def check_same_run(config, path: Path, state: dict) -> None:
    """Refuse to continue (or reuse) the checkpoint ``path`` (its ``state``) when it was trained with another
    config than ``config`` in a key outside :data:`FREE_KEYS`."""
    have, want = _flat(state.get("config") or {}), _flat(config_dict(config))
    differ = {k: (have[k], v) for k, v in want.items() if k not in FREE_KEYS and k in have and have[k] != v}
    if differ:
        raise ValueError(
            f"{path} was trained with another config than this run asks for (differs in {differ}, as "
            "(there, asked)); choose another out_dir, or delete that run to train it again"
        )


def drop_stale_evaluation(folder: Path, checkpoint: Path, frames: int) -> bool:
    """Delete ``folder`` (an agent's per-episode results) when they are of another checkpoint than
    ``checkpoint`` at ``frames``; True when it did."""
    for meta in folder.glob("*.meta.json"):
        tag = json.loads(meta.read_text()).get("tag", {})
        if tag.get("frames") != frames or tag.get("checkpoint") != str(checkpoint):
            shutil.rmtree(folder)
            return True
    return False


def pretrain_classifiers(classifiers: dict[str, object], steps: StepTimer, *, progress: bool = True) -> None:
    """One step per classifier (``{its progress line: its pretraining config}``): pretrained, resuming from its
    ``last.pt``, unless its ``report.md`` exists."""
    for text, config in classifiers.items():
        steps.start(f"{text} -> {config.out_dir}")
        steps.done("trained" if pretrain_unless_done(config, progress=progress) else "already trained")


@dataclasses.dataclass
class Trained:
    """What :func:`train_cells` left: the frames of each ``(cell, stage)`` it reached and, when a training run was
    stopped early, why (``interrupted``; "" when none was)."""

    frames: dict = dataclasses.field(default_factory=dict)
    interrupted: str = ""


@dataclasses.dataclass
class CellRun:
    """What :func:`train_stages` did for one cell: a phrase per stage (``did``), the frames each stage reached,
    the summaries of the stages it trained, and why a run stopped early ("" when none did)."""

    did: list[str] = dataclasses.field(default_factory=list)
    frames: dict[int, int] = dataclasses.field(default_factory=dict)
    summaries: list[dict] = dataclasses.field(default_factory=list)
    interrupted: str = ""


def train_stages(
    stages: dict[int, object], *, progress: bool = True, report: Callable | None = print_summary
) -> CellRun:
    """A cell's stages (``{stage: config}``, in stage order), each trained unless its ``last.pt`` holds the
    frames asked; ``report`` gets each summary as its stage ends. A run stopped early ends the cell."""
    out = CellRun()
    for stage, config in stages.items():
        frames, total = trained_frames(Path(config.out_dir) / "last.pt"), stage_frames(config, stage)
        if frames >= total:
            out.did.append(f"stage {stage} already trained ({frames:,} frames)")
        else:
            summary = STAGE_RUNS[stage](config, resume="auto", progress=progress)
            out.summaries.append(summary)
            if report is not None:
                report(summary)
            frames = int(summary["frames"])
            if summary.get("interrupted"):
                out.did.append(
                    f"stage {stage} stopped at {frames:,} frames ({summary['interrupted']}); "
                    "rerun the same command to continue"
                )
                out.interrupted = summary["interrupted"]
                return out
            out.did.append(f"stage {stage} trained to {frames:,} frames")
        out.frames[stage] = frames
    return out


def logged_frames(config) -> int:
    """The frames a stage's run has logged so far: the last row of its CSV logger's per-batch collection time
    (``<out_dir>/logs/scalars/time/collect_s.csv``, step = frames); 0 without one (another logger, not started)."""
    try:
        lines = (Path(config.out_dir) / "logs" / "scalars" / "time" / "collect_s.csv").read_text().splitlines()
        return int(float(lines[-1].split(",")[0])) if lines else 0
    except (FileNotFoundError, ValueError, IndexError):
        return 0


def _stages_of(configs: dict, cell: Hashable) -> dict[int, object]:
    return {s: configs[cell, s] for s in STAGES if (cell, s) in configs}


def train_cells(
    configs: dict,
    cells: dict[Hashable, str],
    steps: StepTimer,
    *,
    progress: bool = True,
    evaluate: Callable[[Hashable, dict[int, int]], list[str]] | None = None,
    workers: int = 1,
) -> Trained:
    """One step per cell (``{cell: its progress line}``): each of its stages (``configs[cell, stage]``, in stage
    order) trained unless its ``last.pt`` holds the frames asked, the summary of each run printed; then
    ``evaluate(cell, {stage: frames})``, which returns what it did, for the step's closing line. A training run
    stopped early ends the loop (see :class:`Trained`). With ``workers`` > 1 (and several cells) the cells
    train side by side in that many processes (:mod:`ksaven.workers`), as one step: :func:`train_side_by_side`."""
    if check_workers(workers) > 1 and len(cells) > 1:
        return train_side_by_side(configs, cells, steps, workers, progress=progress, evaluate=evaluate)
    trained = Trained()
    for cell, text in cells.items():
        steps.start(text)
        run = train_stages(_stages_of(configs, cell), progress=progress)
        trained.frames.update({(cell, s): f for s, f in run.frames.items()})
        if run.interrupted:
            steps.done("; ".join(run.did))
            trained.interrupted = run.interrupted
            return trained
        did = run.did + (evaluate(cell, run.frames) if evaluate is not None else [])
        steps.done("; ".join(did))
    return trained


def _train_job(stages: dict[int, object]) -> CellRun:
    """A worker's cell: no bar of its own (the parent's follows every cell's logs) and no printing."""
    return train_stages(stages, progress=False, report=None)


def train_side_by_side(
    configs: dict,
    cells: dict[Hashable, str],
    steps: StepTimer,
    workers: int,
    *,
    progress: bool = True,
    evaluate: Callable[[Hashable, dict[int, int]], list[str]] | None = None,
) -> Trained:
    """The cells of :func:`train_cells` in ``workers`` processes at once, as one step: a bar over all their
    frames (read from their CSV logs, :func:`logged_frames`), then each cell's summaries and closing line, then
    ``evaluate`` of each cell that finished."""
    stages = {cell: _stages_of(configs, cell) for cell in cells}
    steps.start(f"side by side in {min(workers, len(cells))} processes:\n    " + "\n    ".join(cells.values()))
    start = {(cell, s): trained_frames(Path(c.out_dir) / "last.pt") for cell in cells for s, c in stages[cell].items()}
    total = {(cell, s): stage_frames(c, s) for cell in cells for s, c in stages[cell].items()}

    def poll() -> int:
        return sum(min(total[key], max(start[key], logged_frames(stages[key[0]][key[1]]))) for key in total)

    bar = tqdm(total=sum(total.values()), initial=poll(), unit="frame", desc="training", disable=not progress)
    try:
        runs = run_jobs(
            [(_train_job, dict(stages=stages[cell])) for cell in cells],
            workers,
            cost=[sum(total[cell, s] - start[cell, s] for s in stages[cell]) for cell in cells],
            bar=bar,
            poll=poll,
        )
    finally:
        bar.close()
    trained, lines = Trained(), []
    for cell, run in zip(cells, runs, strict=True):
        for summary in run.summaries:
            print_summary(summary)
        trained.frames.update({(cell, s): f for s, f in run.frames.items()})
        trained.interrupted = trained.interrupted or run.interrupted
        did = run.did + (evaluate(cell, run.frames) if evaluate is not None and not run.interrupted else [])
        name = cell if isinstance(cell, str) else ", ".join(map(str, cell))
        lines.append(f"{name}: {'; '.join(did)}")
    print("\n".join(f"    {line}" for line in lines))
    steps.done()
    return trained
