"""Time to build the default world from nothing: 85 houses, the val set and 4 x 1000 test episodes.

Builds into a fresh temporary cache (nothing reused) and prints the time of each part and their total.
Target: under a minute on one core.

    python benchmarks/world_build.py [--houses 85] [--episodes 1000]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from ksaven import ontology
from ksaven.world import World, load_or_build_episode_set


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--houses", type=int, default=ontology.NUM_HOUSES)
    parser.add_argument("--episodes", type=int, default=1000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        world = World(num_houses=args.houses, cache_dir=cache)
        start = time.perf_counter()
        houses = world.build(progress=False)
        for house in houses:  # the derived data episode sampling needs: grid, geodesics, viewpoints
            house.goal_objects()
            _ = house.nav.geodesic  # a lazy property: computed here
        t_houses = time.perf_counter() - start
        nodes = np.array([h.nav.num_nodes for h in houses])
        print(f"houses: {len(houses)} ({nodes.min()}-{nodes.max()} nodes, mean {nodes.mean():.0f}) in {t_houses:.1f} s")
        total = t_houses
        for split in ontology.FILE_SPLITS:
            start = time.perf_counter()
            episodes = load_or_build_episode_set(world, split, num_episodes=args.episodes)
            elapsed = time.perf_counter() - start
            total += elapsed
            print(f"{split:>6}: {len(episodes)} episodes in {elapsed:.1f} s")
        print(f"total: {total:.1f} s")


if __name__ == "__main__":
    main()
