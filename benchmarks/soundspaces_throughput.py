"""Env steps per second on a SoundSpaces-format root against ksaven's own env, and the cost of reading a big scene.

Prints three figures: steps/s of ``SemanticAudioVisualNavEnv`` with N envs (32 by default) and its default sensors
over ksaven's houses (cached views, procedural audio), the same over the SoundSpaces fixture root
(``ksaven.soundspaces.fixture``: views from its observation pickles, audio convolved from its RIR files), and the
seconds to read a synthetic 2,000-node scene (points.txt and graph.pkl) and plan an episode on it, without reading
any RIR. Both envs run the TorchRL stepping loop collectors use, with the same random actions.

    python benchmarks/soundspaces_throughput.py [--steps 300] [--envs 32] [--houses 4]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.runtime import tune_allocator
from ksaven.sensors.vision import ViewCache
from ksaven.soundspaces import Layout, SoundSpacesScene, SoundSpacesWorld, write_fixture
from ksaven.soundspaces.fixture import write_grid_scene
from ksaven.world import World


def steps_per_second(env: SemanticAudioVisualNavEnv, batched_steps: int, seed: int = 0) -> float:
    gen = torch.Generator().manual_seed(seed)
    actions = torch.randint(0, 4, (batched_steps + 50, *env.batch_size), generator=gen)
    actions[(actions == 0) & (torch.rand(actions.shape, generator=gen) < 0.9)] = 1  # Stop only rarely
    td = env.reset()
    for i in range(50):  # warm-up: scenes read, caches filled
        td.set(keys.ACTION, actions[i])
        _, td = env.step_and_maybe_reset(td)
    start = time.perf_counter()
    for i in range(50, 50 + batched_steps):
        td.set(keys.ACTION, actions[i])
        _, td = env.step_and_maybe_reset(td)
    return batched_steps * env.batch_size[0] / (time.perf_counter() - start)


def big_scene_seconds(folder: Path, cols: int = 50, rows: int = 40) -> float:
    """Write a cols x rows grid scene (2,000 nodes by default), then time reading it and planning one episode."""
    write_grid_scene(folder / "data", "big", cols, rows)
    start = time.perf_counter()
    scene = SoundSpacesScene(Layout(folder), "big")
    goals = np.array([scene.nav.num_nodes - 1])
    scene.nav.distance_to(goals), scene.nav.cost_to_go(goals)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="batched steps per measurement")
    parser.add_argument("--envs", type=int, default=32, help="envs stepped together")
    parser.add_argument("--houses", type=int, default=4, help="ksaven houses in the baseline's world")
    args = parser.parse_args()
    tune_allocator()
    torch.set_num_threads(1)
    world = World(num_houses=args.houses)
    world.build(progress=False)
    for i in range(args.houses):  # render views beforehand: this measures serving them, not rendering
        ViewCache().views(world.house(i))
    with tempfile.TemporaryDirectory() as tmp:
        root = write_fixture(Path(tmp) / "root")
        envs = {
            "ksaven houses (default sensors)": SemanticAudioVisualNavEnv(args.envs, world=world),
            "SoundSpaces fixture (default sensors)": SemanticAudioVisualNavEnv(args.envs, world=SoundSpacesWorld(root)),
        }
        rates = {name: steps_per_second(env, args.steps) for name, env in envs.items()}
        seconds = big_scene_seconds(Path(tmp) / "big")
    print(f"{'env':<40}{'N':>4}{'steps/s':>12}")
    for name, rate in rates.items():
        print(f"{name:<40}{args.envs:>4}{rate:>12,.0f}")
    ratio = rates["SoundSpaces fixture (default sensors)"] / rates["ksaven houses (default sensors)"]
    print(f"SoundSpaces / ksaven steps/s: {ratio:.2f}")
    print(f"2,000-node scene: read and one episode planned in {seconds:.2f} s (no RIR read)")


if __name__ == "__main__":
    main()
