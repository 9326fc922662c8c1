"""The quickstart's two agents one after another in this process, against side by side in two (``ksaven.workers``).

Evaluation: each agent's stage-0 checkpoint from a finished ``ksaven quickstart`` at the quickstart's temperature
on ``--episodes`` SH/HS episodes, 32 at once. Training: stage 0 of each agent for ``--frames`` frames with the
quickstart's config and classifiers, into a temporary folder. Each is timed one agent after the other with all
of this process's torch threads, then both at once in ``--workers`` processes sharing them, and the figures are
printed with the speed-up. Run it from the folder the quickstart ran in (its checkpoints name their classifiers
by relative paths), alone on the machine.

    python benchmarks/side_by_side.py [--quickstart ksaven_runs/quickstart] [--episodes 96] [--frames 6400]
                                      [--workers 2] [--skip-training]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import torch

from ksaven.evaluate.evaluator import evaluate
from ksaven.evaluate.recipe import load_agent
from ksaven.quickstart import VARIANTS, QuickstartConfig, step_configs
from ksaven.runtime import tune_allocator
from ksaven.train.stage0 import run_stage0
from ksaven.workers import run_jobs, threads_per_worker
from ksaven.world import World, load_or_build_episode_set


def _evaluate(checkpoint: str, episodes, world, temperature: float) -> tuple[int, float]:
    agent = load_agent(checkpoint, temperature=temperature)[0]
    start = time.perf_counter()
    results = evaluate(agent, episodes, world=world, num_envs=32, progress=False)
    return sum(r.num_actions for r in results), time.perf_counter() - start


def _train(config) -> tuple[int, float]:
    start = time.perf_counter()
    summary = run_stage0(config, progress=False)
    return int(summary["frames"]), time.perf_counter() - start


def _timed(name: str, one_jobs: list, side_jobs: list, workers: int, unit: str) -> None:
    """``one_jobs`` one after another here, then ``side_jobs`` (the same work) in ``workers`` processes."""
    one = [job(**kwargs) for job, kwargs in one_jobs]
    start = time.perf_counter()
    both = run_jobs(side_jobs, workers)
    side = time.perf_counter() - start
    after = sum(s for _, s in one)
    for variant, (count, seconds), (_, alone) in zip(VARIANTS, one, both, strict=True):
        print(
            f"  {name} {variant:>6}: {count:,} {unit}; alone {seconds:6.1f} s ({count / seconds:5.0f} {unit}/s), "
            f"side by side {alone:6.1f} s ({count / alone:5.0f} {unit}/s)"
        )
    total = sum(c for c, _ in one)
    print(
        f"  {name} both:   one after another {after:6.1f} s ({total / after:5.0f} {unit}/s); side by side "
        f"{side:6.1f} s with start-up ({total / side:5.0f} {unit}/s): {after / side:.2f}x"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quickstart", default="ksaven_runs/quickstart", help="a finished quickstart's folder")
    parser.add_argument("--episodes", type=int, default=96)
    parser.add_argument("--frames", type=int, default=6400, help="stage-0 frames per agent (4 rounds)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip-training", action="store_true")
    args = parser.parse_args()
    tune_allocator()
    root = Path(args.quickstart)
    quickstart = QuickstartConfig(out_dir=str(root))
    checkpoints = [root / v / "stage0" / "last.pt" for v in VARIANTS]
    for path in checkpoints:
        if not path.exists():
            raise SystemExit(f"{path} does not exist: run `ksaven quickstart` first, or give its --quickstart folder")
    world = World(seed=quickstart.world_seed, num_houses=quickstart.num_houses)
    world.build(progress=False)
    episodes = load_or_build_episode_set(world, "SH/HS", num_episodes=args.episodes)
    print(
        f"{args.episodes} SH/HS episodes per agent, {torch.get_num_threads()} torch threads here; side by side "
        f"{args.workers} processes of {threads_per_worker(args.workers)}"
    )
    jobs = [
        (_evaluate, dict(checkpoint=str(p), episodes=episodes, world=world, temperature=quickstart.temperature))
        for p in checkpoints
    ]
    _timed("evaluation", jobs, jobs, args.workers, "steps")
    if args.skip_training:
        return
    with tempfile.TemporaryDirectory() as tmp:
        configs = step_configs(dataclasses.replace(quickstart, out_dir=tmp, stage0_frames=args.frames))
        classifiers = dict(
            audio_checkpoint=str(root / "pretrain_audio" / "best.pt"),
            vision_checkpoint=str(root / "pretrain_vision" / "best.pt"),
        )
        stage0 = [dataclasses.replace(configs[v, 0], **classifiers) for v in VARIANTS]
        again = [dataclasses.replace(c, out_dir=f"{c.out_dir}-side") for c in stage0]  # a fresh run each time
        one = [(_train, dict(config=c)) for c in stage0]
        jobs = [(_train, dict(config=c)) for c in again]
        print(f"stage 0, {args.frames:,} frames per agent")
        _timed("training", one, jobs, args.workers, "frames")


if __name__ == "__main__":
    main()
