"""The loop of a pipeline: each classifier pretrained unless it is done, then, cell by cell, each stage trained
unless its ``last.pt`` holds the frames asked and the cell handed to its evaluation.

A *cell* is whatever keys a pipeline's stage configs (``configs[cell, stage]``, stage 0, 1 or 2): a variant in the
quickstart, a (variant, seed, protocol, families) in the grid. A classifier whose ``report.md`` exists is kept; a
stage whose ``last.pt`` holds fewer frames than asked resumes from it; a training run stopped early (SIGTERM,
Ctrl-C) ends the loop, to be continued by running the pipeline again.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from collections.abc import Callable, Hashable
from pathlib import Path

from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict
from ksaven.pipelines.configs import STAGES
from ksaven.pretrain import pretrain_unless_done
from ksaven.progress import StepTimer
from ksaven.train.ppo import print_summary
from ksaven.train.stage0 import run_stage0
from ksaven.train.stage1 import run_stage1
from ksaven.train.stage2 import run_stage2

#: What trains each stage's config.
STAGE_RUNS = {0: run_stage0, 1: run_stage1, 2: run_stage2}


def stage_frames(config, stage: int) -> int:
    """The frames stage ``stage``'s ``config`` asks for (stage 0's imitation, stage 1's or 2's PPO)."""
    return (config.imitation if stage == 0 else config.ppo).total_frames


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


def train_cells(
    configs: dict,
    cells: dict[Hashable, str],
    steps: StepTimer,
    *,
    progress: bool = True,
    evaluate: Callable[[Hashable, dict[int, int]], list[str]] | None = None,
) -> Trained:
    """One step per cell (``{cell: its progress line}``): each of its stages (``configs[cell, stage]``, in stage
    order) trained unless its ``last.pt`` holds the frames asked, the summary of each run printed; then
    ``evaluate(cell, {stage: frames})``, which returns what it did, for the step's closing line. A training run
    stopped early ends the loop (see :class:`Trained`)."""
    trained = Trained()
    for cell, text in cells.items():
        steps.start(text)
        did = []
        for stage in (s for s in STAGES if (cell, s) in configs):
            config = configs[cell, stage]
            frames, total = trained_frames(Path(config.out_dir) / "last.pt"), stage_frames(config, stage)
            if frames >= total:
                did.append(f"stage {stage} already trained ({frames:,} frames)")
            else:
                summary = STAGE_RUNS[stage](config, resume="auto", progress=progress)
                print_summary(summary)
                frames = int(summary["frames"])
                if summary.get("interrupted"):
                    steps.done(
                        f"stage {stage} stopped at {frames:,} frames ({summary['interrupted']}); "
                        "rerun the same command to continue"
                    )
                    trained.interrupted = summary["interrupted"]
                    return trained
                did.append(f"stage {stage} trained to {frames:,} frames")
            trained.frames[cell, stage] = frames
        if evaluate is not None:
            did += evaluate(cell, {s: trained.frames[cell, s] for s in STAGES if (cell, s) in trained.frames})
        steps.done("; ".join(did))
    return trained
