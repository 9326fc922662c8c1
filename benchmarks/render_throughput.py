"""Views rendered per second (pybullet TinyRenderer) and cached views served per second, on one core.

Renders every view of a small, a medium and a large house of the default world, then serves views from
the cache through the env. Targets: a 250-node house's 1000 views in under 10 s; env with cached vision
over 10,000 steps/s at N = 32.

    python benchmarks/render_throughput.py
"""

from __future__ import annotations

import tempfile
import time

import torch

from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.runtime import tune_allocator
from ksaven.sensors import CategorySensor, EpisodeIdSensor, GoalSensor, PoseSensor
from ksaven.sensors.scene import HouseScene
from ksaven.sensors.vision import ViewCache, VisionSensor
from ksaven.world import World


def main() -> None:
    tune_allocator()
    torch.set_num_threads(1)
    world = World(num_houses=20)
    houses = sorted((world.house(i) for i in range(20)), key=lambda h: h.nav.num_nodes)
    for name, house in (("small", houses[0]), ("medium", houses[len(houses) // 2]), ("large", houses[-1])):
        start = time.perf_counter()
        with HouseScene(house) as scene:
            built = time.perf_counter() - start
            scene.render_all()
        total = time.perf_counter() - start
        views = 4 * house.nav.num_nodes
        print(
            f"{name:>6} house ({house.nav.num_nodes} nodes, {len(house.objects)} objects): scene {built:.2f} s, "
            f"{views} views in {total:.1f} s -> {views / (total - built):,.0f} views/s"
        )
    with tempfile.TemporaryDirectory() as root:
        cache = ViewCache(root)
        small = World(num_houses=6)
        for i in range(6):
            cache.views(small.house(i))
        sensors = [PoseSensor(), CategorySensor(), EpisodeIdSensor(), GoalSensor(), VisionSensor(cache)]
        env = SemanticAudioVisualNavEnv(32, world=small, sensors=sensors)
        td = env.reset()
        actions = torch.randint(1, 4, (600, 32))
        for i in range(50):
            _, td = env.step_and_maybe_reset(td.set("action", actions[i]))
        start = time.perf_counter()
        for i in range(50, 600):
            _, td = env.step_and_maybe_reset(td.set("action", actions[i]))
        rate = 550 * 32 / (time.perf_counter() - start)
        print(f"env with cached vision (rgb + depth), N = 32: {rate:,.0f} steps/s")


if __name__ == "__main__":
    main()
