"""The navigation grid of a house: free nodes 1 m apart, four headings, geodesics and shortest plans.

Node ``n`` is the centre of a free cell; heading ``h`` points along ``HEADING_VECTORS[h]`` (0 = +x, 1 = +y,
2 = -x, 3 = -y), so TurnLeft is ``h + 1`` and TurnRight ``h - 1`` (mod 4). MoveForward goes to the
neighbour the agent faces when the edge exists (same room, or through a door).

Plans live in (node, heading) space: a turn costs one action, a move one action and one metre. The plan
behind n* walks a *shortest path* (fewest metres) to a nearest viewpoint and, among those, takes the fewest
turns; it is found by Dijkstra (scipy.sparse.csgraph) with the lexicographic cost
``(MOVE_COST + 1) * moves + turns``.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra, shortest_path

HEADING_VECTORS = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=np.int64)
HEADING_ANGLES = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])
NUM_HEADINGS = 4
STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT = 0, 1, 2, 3
ACTION_NAMES = ("Stop", "MoveForward", "TurnLeft", "TurnRight")
NUM_ACTIONS = len(ACTION_NAMES)
#: Weight of one move against one turn in the lexicographic plan cost; larger than any plan's turn count.
MOVE_COST = 1 << 16


def open_boundaries(room_map: np.ndarray, doors, outside_open: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Which cell boundaries can be crossed.

    Returns ``open_x`` bool [H, W-1] (between ``(x, y)`` and ``(x+1, y)``) and ``open_y`` bool [H-1, W]
    (between ``(x, y)`` and ``(x, y+1)``): open inside a room and through doors. With ``outside_open``,
    boundaries between two outside cells are open too (sight lines may pass outside; walking may not).
    """
    same_x = (room_map[:, 1:] == room_map[:, :-1]) & (room_map[:, 1:] >= 0)
    same_y = (room_map[1:, :] == room_map[:-1, :]) & (room_map[1:, :] >= 0)
    if outside_open:
        same_x |= (room_map[:, 1:] < 0) & (room_map[:, :-1] < 0)
        same_y |= (room_map[1:, :] < 0) & (room_map[:-1, :] < 0)
    for ax, ay, bx, by in doors:
        if ay == by:
            same_x[ay, min(ax, bx)] = True
        else:
            same_y[min(ay, by), ax] = True
    return same_x, same_y


class NavGraph:
    """Free nodes of a house grid and the moves between them.

    Args:
        room_map: int [H, W], the room of each cell, -1 outside.
        doors: open boundaries ``(ax, ay, bx, by)`` between rooms.
        blocked: bool [H, W], cells whose centre an object covers.

    Attributes:
        cells: int64 [N, 2], the (x, y) cell of each node, in row-major order.
        positions: float32 [N, 2], node centres in metres.
        node_index: int64 [H, W], the node of each cell, -1 where none.
        neighbors: int64 [N, 4], the node reached by moving forward at each heading, -1 for a wall.
    """

    def __init__(self, room_map: np.ndarray, doors, blocked: np.ndarray):
        free = (room_map >= 0) & ~blocked
        ys, xs = np.nonzero(free)
        self.cells = np.stack([xs, ys], axis=1).astype(np.int64)
        self.positions = (self.cells + 0.5).astype(np.float32)
        self.node_index = np.full(room_map.shape, -1, dtype=np.int64)
        self.node_index[ys, xs] = np.arange(len(xs))
        open_x, open_y = open_boundaries(room_map, doors)
        height, width = room_map.shape
        self.neighbors = np.full((len(xs), NUM_HEADINGS), -1, dtype=np.int64)
        for h, (dx, dy) in enumerate(HEADING_VECTORS):
            nx, ny = xs + dx, ys + dy
            inside = (nx >= 0) & (nx < width) & (ny >= 0) & (ny < height)
            target = np.full(len(xs), -1, dtype=np.int64)
            target[inside] = self.node_index[ny[inside], nx[inside]]
            if dx:
                crossing = np.zeros(len(xs), dtype=bool)
                bx = np.minimum(xs, nx)[inside]
                crossing[inside] = open_x[ys[inside], np.clip(bx, 0, width - 2)]
            else:
                crossing = np.zeros(len(xs), dtype=bool)
                by = np.minimum(ys, ny)[inside]
                crossing[inside] = open_y[np.clip(by, 0, height - 2), xs[inside]]
            self.neighbors[:, h] = np.where(crossing, target, -1)

    @property
    def num_nodes(self) -> int:
        return len(self.cells)

    def adjacency(self) -> csr_matrix:
        """Symmetric node adjacency (one entry per edge direction)."""
        src, heading = np.nonzero(self.neighbors >= 0)
        dst = self.neighbors[src, heading]
        return csr_matrix((np.ones(len(src)), (src, dst)), shape=(self.num_nodes, self.num_nodes))

    def num_components(self) -> int:
        return int(connected_components(self.adjacency(), directed=False)[0]) if self.num_nodes else 0

    @functools.cached_property
    def geodesic(self) -> np.ndarray:
        """float32 [N, N]: shortest-path distances in metres (inf between components)."""
        return shortest_path(self.adjacency(), method="D", unweighted=True).astype(np.float32)

    def distance_to(self, goal_nodes: np.ndarray) -> np.ndarray:
        """float32 [N]: geodesic distance from every node to the nearest of ``goal_nodes``."""
        return self.geodesic[:, np.asarray(goal_nodes)].min(axis=1)

    @functools.cached_property
    def _reverse_state_graph(self) -> csr_matrix:
        """(node, heading) transitions with lexicographic costs, edges reversed (for cost-to-go)."""
        n = self.num_nodes
        node, heading = np.meshgrid(np.arange(n), np.arange(NUM_HEADINGS), indexing="ij")
        state = node * NUM_HEADINGS + heading
        left = node * NUM_HEADINGS + (heading + 1) % NUM_HEADINGS
        right = node * NUM_HEADINGS + (heading - 1) % NUM_HEADINGS
        movable = self.neighbors >= 0
        forward = self.neighbors[movable] * NUM_HEADINGS + heading[movable]
        src = np.concatenate([state.ravel(), state.ravel(), state[movable]])
        dst = np.concatenate([left.ravel(), right.ravel(), forward])
        cost = np.concatenate([np.ones(2 * n * NUM_HEADINGS), np.full(len(forward), MOVE_COST + 1.0)])
        return csr_matrix((cost, (dst, src)), shape=(n * NUM_HEADINGS, n * NUM_HEADINGS))

    def cost_to_go(self, goal_nodes: np.ndarray, goal_headings: np.ndarray | None = None) -> np.ndarray:
        """int64 [N, 4]: cost ``(MOVE_COST + 1) * moves + turns`` of the best plan to any goal node.

        A move costs ``MOVE_COST + 1`` and a turn 1, so fewer moves always wins and, among shortest paths,
        fewer turns; :func:`plan_counts` decodes a cost into ``(moves, turns)``. Unreachable states get -1.
        ``goal_headings`` (bool [V, 4], optional) makes only those headings of each goal node goal states, so
        the plan ends facing one of them (a goal node's other headings cost the turns to one).
        """
        goals = np.asarray(goal_nodes, dtype=np.int64)
        states = goals[:, None] * NUM_HEADINGS + np.arange(NUM_HEADINGS)
        if goal_headings is not None:
            allowed = np.asarray(goal_headings, dtype=bool)
            if allowed.shape != states.shape:
                raise ValueError(
                    f"goal_headings has shape {allowed.shape}; expected {states.shape} (goal nodes x headings)"
                )
            if not allowed.any(axis=1).all():
                raise ValueError("goal_headings: every goal node needs at least one heading")
            states = states[allowed]
        sources = states.ravel()
        dist = dijkstra(self._reverse_state_graph, directed=True, indices=sources, min_only=True)
        out = np.where(np.isfinite(dist), dist, -1).astype(np.int64)
        return out.reshape(self.num_nodes, NUM_HEADINGS)


def optimal_actions(cost_to_go: np.ndarray, neighbors: np.ndarray, node: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Which actions begin an optimal plan, for a batch of agents each in its own graph.

    Args:
        cost_to_go: int64 [B, N, 4], from :meth:`NavGraph.cost_to_go` (padded graphs are fine).
        neighbors: int64 [B, N, 4], each agent's :attr:`NavGraph.neighbors`.
        node, heading: int64 [B].

    Returns bool [B, NUM_ACTIONS], indexed by action: Stop alone where the cost is 0 (a goal state); otherwise
    each of MoveForward, TurnLeft, TurnRight whose own cost plus its successor's equals the current cost (on a
    grid, several often do). Nothing where no plan exists.
    """
    b = np.arange(len(node))
    here = cost_to_go[b, node, heading]
    ahead = neighbors[b, node, heading]
    out = np.zeros((len(node), NUM_ACTIONS), dtype=bool)
    moving = here > 0
    out[:, STOP] = here == 0
    forward_cost = cost_to_go[b, np.maximum(ahead, 0), heading] + MOVE_COST + 1
    out[:, MOVE_FORWARD] = moving & (ahead >= 0) & (forward_cost == here)
    out[:, TURN_LEFT] = moving & (cost_to_go[b, node, (heading + 1) % NUM_HEADINGS] + 1 == here)
    out[:, TURN_RIGHT] = moving & (cost_to_go[b, node, (heading - 1) % NUM_HEADINGS] + 1 == here)
    return out


def plan_actions(cost_to_go: np.ndarray, neighbors: np.ndarray, node: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """The next action of an optimal plan, for a batch of agents each in its own graph (arguments as
    :func:`optimal_actions`).

    Returns int64 [B]: Stop where the cost is 0 (on a goal node); otherwise the first of MoveForward,
    TurnLeft, TurnRight that begins an optimal plan (TurnRight where none does).
    """
    return first_optimal(optimal_actions(cost_to_go, neighbors, node, heading))


def first_optimal(optimal: np.ndarray) -> np.ndarray:
    """int64 [B]: the plan's choice among :func:`optimal_actions`' ``[B, NUM_ACTIONS]``: the first by action
    index (Stop, then MoveForward, TurnLeft, TurnRight), TurnRight where there is none."""
    return np.where(optimal.any(axis=1), optimal.argmax(axis=1), TURN_RIGHT).astype(np.int64)


def take_actions(
    neighbors: np.ndarray, node: np.ndarray, heading: np.ndarray, actions: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The task's motion rule for a batch of agents each in its own graph: MoveForward goes to the neighbour
    ahead (stays where there is none), the turns change the heading by 90 degrees, Stop changes nothing.

    Args: ``neighbors`` int64 [B, N, 4]; ``node``, ``heading``, ``actions`` int64 [B].
    Returns ``(node, heading, moved)`` [B] after the actions (``moved``: the agent changed node).
    """
    ahead = neighbors[np.arange(len(node)), node, heading]
    moved = (actions == MOVE_FORWARD) & (ahead >= 0)
    heading = (heading + (actions == TURN_LEFT) - (actions == TURN_RIGHT)) % NUM_HEADINGS
    return np.where(moved, ahead, node), heading, moved


def plan_counts(cost: int) -> tuple[int, int]:
    """``(moves, turns)`` of a plan with lexicographic ``cost`` (see :meth:`NavGraph.cost_to_go`)."""
    moves, rest = divmod(int(cost), MOVE_COST + 1)
    return moves, rest
