from collections import deque

import numpy as np
import pytest

from ksaven.world.floorplan import HALLWAY, generate_floorplan


def _plans(n, start=0):
    return [generate_floorplan(np.random.default_rng(seed)) for seed in range(start, start + n)]


@pytest.fixture(scope="module")
def plans():
    return _plans(300)


def _door_graph(plan):
    links = {i: set() for i in range(len(plan.rooms))}
    for ax, ay, bx, by in plan.doors:
        a, b = int(plan.room_map[ay, ax]), int(plan.room_map[by, bx])
        links[a].add(b)
        links[b].add(a)
    return links


def test_rooms_tile_the_room_map_without_overlap(plans):
    for plan in plans[:50]:
        expected = np.full(plan.room_map.shape, -1)
        for i, r in enumerate(plan.rooms):
            assert (expected[r.y0 : r.y1, r.x0 : r.x1] == -1).all(), "rooms overlap"
            expected[r.y0 : r.y1, r.x0 : r.x1] = i
        np.testing.assert_array_equal(plan.room_map, expected)


def test_doors_join_adjacent_cells_of_different_rooms(plans):
    for plan in plans:
        for ax, ay, bx, by in plan.doors:
            assert abs(ax - bx) + abs(ay - by) == 1
            assert plan.room_map[ay, ax] >= 0 and plan.room_map[by, bx] >= 0
            assert plan.room_map[ay, ax] != plan.room_map[by, bx]


def test_every_room_is_reachable_through_doors(plans):
    for plan in plans:
        links = _door_graph(plan)
        seen, queue = {0}, deque([0])
        while queue:
            for j in links[queue.popleft()] - seen:
                seen.add(j)
                queue.append(j)
        assert len(seen) == len(plan.rooms)


def test_houses_are_like_homes(plans):
    kitchen_by_dining = dining = bath_on_hall = baths_with_hall = 0
    for plan in plans:
        regions = [r.region for r in plan.rooms]
        assert "living room" in regions and "kitchen" in regions and "bedroom" in regions
        assert "bathroom" in regions or "toilet" in regions
        links = _door_graph(plan)
        for i, region in enumerate(regions):
            if region == "dining room":
                dining += 1
                kitchen_by_dining += any(regions[j] == "kitchen" for j in links[i])
            if region == "bathroom" and HALLWAY in regions:
                baths_with_hall += 1
                bath_on_hall += any(regions[j] == HALLWAY for j in links[i])
    assert dining > 50 and kitchen_by_dining / dining > 0.9
    assert baths_with_hall > 50 and bath_on_hall / baths_with_hall > 0.6  # the rest are en-suite


def test_sizes_and_shapes_vary(plans):
    areas = np.array([(p.room_map >= 0).sum() for p in plans])
    assert areas.min() >= 40 and areas.max() <= 320
    assert (areas < 90).mean() > 0.2 and (areas > 160).mean() > 0.1
    l_shaped = np.mean([(p.room_map < 0).any() for p in plans])
    assert l_shaped > 0.3  # many footprints are not full rectangles
    regions = [r.region for p in plans for r in p.rooms]
    assert regions.count("outdoor") >= 3 and regions.count("stairs") >= 3


def test_same_seed_same_plan_and_bad_size_class():
    a, b = (generate_floorplan(np.random.default_rng(11)) for _ in range(2))
    assert a.rooms == b.rooms and a.doors == b.doors
    with pytest.raises(ValueError, match="unknown size class 'huge'"):
        generate_floorplan(np.random.default_rng(0), "huge")
