import heapq

import numpy as np
import pytest

from ksaven.world.house import generate_house
from ksaven.world.navigation import (
    MOVE_COST,
    MOVE_FORWARD,
    NUM_HEADINGS,
    STOP,
    TURN_LEFT,
    TURN_RIGHT,
    NavGraph,
    optimal_actions,
    plan_actions,
    plan_counts,
    take_actions,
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


def test_cost_to_go_with_goal_headings_ends_facing_an_allowed_heading(house):
    nav = house.nav
    goals = np.array([0, nav.num_nodes // 2])
    allowed = np.zeros((2, 4), dtype=bool)
    allowed[0, 2] = allowed[1, 1] = True
    plain, facing = nav.cost_to_go(goals), nav.cost_to_go(goals, allowed)
    assert (facing[goals[0]] == [2, 1, 0, 1]).all()  # at a goal node: the turns to its allowed heading
    assert (facing >= plain).all()
    moves = np.array([plan_counts(c)[0] for c in facing[:, 0]])
    np.testing.assert_array_equal(moves, nav.distance_to(goals))  # still a shortest path in metres
    for start in range(0, nav.num_nodes, 11):
        node, h = np.array([start]), np.array([3])
        for _ in range(int(facing[start, 3]) + 1):
            a = plan_actions(facing[None], nav.neighbors[None], node, h)
            if a[0] == STOP:
                break
            node, h, _ = take_actions(nav.neighbors[None], node, h, a)
        assert a[0] == STOP
        i = int(np.nonzero(goals == node[0])[0][0])
        assert allowed[i, h[0]]


def test_cost_to_go_refuses_goal_headings_of_the_wrong_shape(house):
    with pytest.raises(ValueError, match="goal nodes x headings"):
        house.nav.cost_to_go(np.array([0, 1]), np.ones((3, 4), dtype=bool))
    with pytest.raises(ValueError, match="at least one heading"):
        house.nav.cost_to_go(np.array([0, 1]), np.array([[True] * 4, [False] * 4]))


def test_optimal_actions_are_the_actions_whose_successor_is_one_step_cheaper(house):
    nav = house.nav
    goals = np.array([1, nav.num_nodes - 2])
    cost = nav.cost_to_go(goals)
    node, heading = np.repeat(np.arange(nav.num_nodes), 4), np.tile(np.arange(4), nav.num_nodes)
    costs, neighbors = cost[None].repeat(len(node), 0), nav.neighbors[None].repeat(len(node), 0)  # one agent a state
    optimal = optimal_actions(costs, neighbors, node, heading)
    np.testing.assert_array_equal(optimal[:, STOP], np.isin(node, goals))
    assert optimal.any(axis=1).all()
    for i in range(0, len(node), 5):
        n, h, here = node[i], heading[i], cost[node[i], heading[i]]
        if here == 0:
            continue
        ahead = nav.neighbors[n, h]
        expected = [False, bool(ahead >= 0 and cost[ahead, h] + MOVE_COST + 1 == here)]
        expected += [bool(cost[n, (h + 1) % 4] + 1 == here), bool(cost[n, (h - 1) % 4] + 1 == here)]
        assert optimal[i].tolist() == expected
    assert (optimal.sum(axis=1) > 1).any()  # the plan breaks ties
    plan = plan_actions(costs, neighbors, node, heading)
    assert optimal[np.arange(len(node)), plan].all()
