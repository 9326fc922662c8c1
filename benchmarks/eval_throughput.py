"""Evaluation episodes per second: the random walk, and a K-SAVEN network behind its full env pipeline.

Runs ``ksaven.evaluate.evaluate`` on SH/HS episodes of the default world with ``--envs`` episodes at once.
K-SAVEN is an untrained network at the small config's size (d_model 64) with untrained classifier
checkpoints standing in for the pretrained ones: the cost per step is a trained agent's; its episodes are
as long as its policy makes them (``--max-steps`` caps them, 500 as in the paper), so the steps/s figure is
the one to compare across agents.

    python benchmarks/eval_throughput.py [--episodes 64] [--envs 16] [--max-steps 500] [--d-model 64]
                                         [--checkpoint ksaven_runs/stage1/last.pt]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch

from ksaven.evaluate import evaluate, make_agent
from ksaven.evaluate.trained import TrainedAgent
from ksaven.runtime import tune_allocator
from ksaven.sensors.vision import ViewCache
from ksaven.train.policy import build_network
from ksaven.world import World, load_or_build_episode_set


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--max-steps", type=int, default=500)
    parser.add_argument("--d-model", type=int, default=64)
    parser.add_argument(
        "--checkpoint",
        default=None,
        help="a trained agent's last.pt to time as well (its episodes are as long as a trained policy makes them)",
    )
    parser.add_argument("--audio-checkpoint", default=None, help="the classifier the checkpoint trained with")
    parser.add_argument("--vision-checkpoint", default=None)
    args = parser.parse_args()
    tune_allocator()
    torch.manual_seed(0)
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from train_throughput import checkpoints

    world = World()
    world.build(progress=False)
    episodes = load_or_build_episode_set(world, "SH/HS", num_episodes=args.episodes)
    cache = ViewCache()
    for index in sorted({int(ep.scene_id.removeprefix("house_")) for ep in episodes}):  # views rendered first
        cache.views(world.house(index))
    print(
        f"{args.episodes} SH/HS episodes, {args.envs} at once, at most {args.max_steps} steps, "
        f"{torch.get_num_threads()} threads"
    )
    with tempfile.TemporaryDirectory() as tmp:
        audio, vision = checkpoints(Path(tmp))
        agents = {
            "random": make_agent("random"),
            "ksaven": TrainedAgent(
                build_network("ksaven", d_model=args.d_model, heads=4), audio_checkpoint=audio, vision_checkpoint=vision
            ),
        }
        if args.checkpoint:
            from ksaven.evaluate.trained import load_trained_agent

            agents["checkpoint"] = load_trained_agent(
                args.checkpoint, audio_checkpoint=args.audio_checkpoint, vision_checkpoint=args.vision_checkpoint
            )
        for name, agent in agents.items():
            start = time.perf_counter()
            results = evaluate(
                agent, episodes, world=world, num_envs=args.envs, max_steps=args.max_steps, progress=False
            )
            seconds = time.perf_counter() - start
            steps = sum(r.num_actions for r in results)
            print(
                f"  {name:>10}: {len(results) / seconds:6.2f} episodes/s, {steps / seconds:7.0f} steps/s "
                f"({steps / len(results):.0f} steps an episode, {seconds:.1f} s)"
            )


if __name__ == "__main__":
    main()
