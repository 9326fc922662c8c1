"""Env steps per second of ``SemanticAudioVisualNavEnv`` for N = 1, 8, 32, on one core, per sensor set.

Runs the TorchRL stepping loop collectors use (``step_and_maybe_reset``) with random actions and prints
steps/s (env steps, i.e. N per batched step): with the pose, category, episode-id and privileged goal
sensors (target: over 20,000 steps/s at N = 32), with cached vision added (target: over 10,000), then
with hearing too (the default env).
``benchmarks/audio_throughput.py`` breaks the hearing cost down.

    python benchmarks/env_throughput.py [--steps 2000] [--houses 12]
"""

from __future__ import annotations

import argparse
import time

import torch

from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.runtime import tune_allocator
from ksaven.sensors import CategorySensor, EpisodeIdSensor, GoalSensor, PoseSensor, default_sensors
from ksaven.sensors.vision import ViewCache, VisionSensor
from ksaven.world import World


def steps_per_second(env: SemanticAudioVisualNavEnv, batched_steps: int, seed: int = 0) -> float:
    gen = torch.Generator().manual_seed(seed)
    actions = torch.randint(0, 4, (batched_steps, *env.batch_size), generator=gen)
    # Stop only rarely, as a policy would: map action 0 to MoveForward 9 times out of 10
    actions[(actions == 0) & (torch.rand(actions.shape, generator=gen) < 0.9)] = 1
    td = env.reset()
    for i in range(50):  # warm-up: houses loaded, caches filled
        td.set("action", actions[i])
        _, td = env.step_and_maybe_reset(td)
    start = time.perf_counter()
    for i in range(batched_steps):
        td.set("action", actions[i])
        _, td = env.step_and_maybe_reset(td)
    return batched_steps * env.batch_size[0] / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="batched steps per measurement")
    parser.add_argument("--houses", type=int, default=12, help="houses in the world used")
    args = parser.parse_args()
    tune_allocator()
    torch.set_num_threads(1)
    world = World(num_houses=args.houses)
    world.build(progress=False)
    print(f"{'sensors':<32}{'N':>4}{'steps/s':>12}")
    base = (PoseSensor, CategorySensor, EpisodeIdSensor, GoalSensor)
    for i in range(args.houses):  # render views beforehand: this measures serving them, not rendering
        ViewCache().views(world.house(i))
    sets = {
        "pose, category, id, goal": lambda: [cls() for cls in base],
        "+ vision (cached views)": lambda: [cls() for cls in base] + [VisionSensor()],
        "+ vision + audio (default env)": default_sensors,
    }
    for name, sensors in sets.items():
        for n in (1, 8, 32):
            env = SemanticAudioVisualNavEnv(num_envs=n, world=world, sensors=sensors())
            rate = steps_per_second(env, args.steps if n > 1 else args.steps * 4)
            print(f"{name:<32}{n:>4}{rate:>12,.0f}")


if __name__ == "__main__":
    main()
