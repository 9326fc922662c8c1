import heapq

import numpy as np
import pytest

from ksaven.world.house import generate_house
from ksaven.world.navigation import (
    MOVE_FORWARD,
    NUM_HEADINGS,
    STOP,
    TURN_LEFT,
    TURN_RIGHT,
    NavGraph,
    plan_actions,
    plan_counts,
)


@pytest.fixture(scope="module", params=[3, 8])
def house(request):
    return generate_house(request.param, f"h{request.param}")


def test_moves_are_symmetric_and_respect_walls(house):
    nav = house.nav
    doors = {frozenset(((d[0], d[1]), (d[2], d[3]))) for d in house.doors}
    for node in range(nav.num_nodes):
        for h in range(NUM_HEADINGS):
            other = nav.neighbors[node, h]
            if other < 0:
                continue
            assert nav.neighbors[other, (h + 2) % NUM_HEADINGS] == node
            a, b = tuple(nav.cells[node]), tuple(nav.cells[other])
            same_room = house.room_map[a[1], a[0]] == house.room_map[b[1], b[0]]
            assert same_room or frozenset((a, b)) in doors


def test_geodesics_are_symmetric_integer_distances(house):
    g = house.nav.geodesic
    np.testing.assert_array_equal(g, g.T)
    assert np.isfinite(g).all() and (g == np.round(g)).all()
    assert house.nav.num_components() == 1


def _brute_force_plan_costs(nav: NavGraph, goals) -> dict:
    """Lexicographic (moves, turns) to the goal set from every state, by Dijkstra on tuples."""
    best = {}
    heap = [((0, 0), g, h) for g in goals for h in range(NUM_HEADINGS)]
    while heap:
        cost, node, h = heapq.heappop(heap)
        if (node, h) in best:
            continue
        best[node, h] = cost
        moves, turns = cost
        for prev_h in ((h - 1) % 4, (h + 1) % 4):  # turning from prev_h reached h
            heapq.heappush(heap, ((moves, turns + 1), node, prev_h))
        back = nav.neighbors[node, (h + 2) % 4]  # moving forward from `back` at heading h reached node
        if back >= 0:
            heapq.heappush(heap, ((moves + 1, turns), back, h))
    return best


def test_cost_to_go_is_the_lexicographic_optimum(house):
    nav = house.nav
    rng = np.random.default_rng(0)
    for _ in range(3):
        goals = rng.choice(nav.num_nodes, size=3, replace=False)
        cost = nav.cost_to_go(goals)
        brute = _brute_force_plan_costs(nav, goals)
        for (node, h), expected in brute.items():
            assert plan_counts(cost[node, h]) == expected
        # moves equal geodesic distance to the nearest goal
        moves = np.array([plan_counts(c)[0] for c in cost[:, 0]])
        np.testing.assert_array_equal(moves, nav.distance_to(goals))


def test_following_plan_actions_takes_exactly_the_planned_actions(house):
    nav = house.nav
    goals = np.array([0, nav.num_nodes // 2])
    cost = nav.cost_to_go(goals)[None]
    neighbors = nav.neighbors[None]
    for start in range(0, nav.num_nodes, 7):
        node, h = start, 1
        moves, turns = plan_counts(cost[0, node, h])
        for _ in range(moves + turns):
            a = int(plan_actions(cost, neighbors, np.array([node]), np.array([h]))[0])
            assert a != STOP
            if a == MOVE_FORWARD:
                node = nav.neighbors[node, h]
            else:
                h = (h + (1 if a == TURN_LEFT else -1)) % 4
                assert a in (TURN_LEFT, TURN_RIGHT)
        assert node in goals
        assert plan_actions(cost, neighbors, np.array([node]), np.array([h]))[0] == STOP


def test_the_motion_rule_moves_ahead_stays_at_walls_and_turns_by_quarters():
    from ksaven.world.navigation import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT, take_actions

    # two agents in a 2-node corridor: node 0's heading 0 leads to node 1, every other way is a wall
    neighbors = np.full((2, 2, 4), -1, dtype=np.int64)
    neighbors[:, 0, 0] = 1
    node, heading = np.array([0, 0]), np.array([0, 1])
    node, heading, moved = take_actions(neighbors, node, heading, np.array([MOVE_FORWARD, MOVE_FORWARD]))
    assert node.tolist() == [1, 0] and moved.tolist() == [True, False] and heading.tolist() == [0, 1]
    node, heading, moved = take_actions(neighbors, node, heading, np.array([TURN_RIGHT, TURN_LEFT]))
    assert heading.tolist() == [3, 2] and not moved.any()
    assert take_actions(neighbors, node, heading, np.array([STOP, STOP]))[0].tolist() == node.tolist()
