"""A SoundSpaces scene's navigation graph from ``points.txt`` and ``graph.pkl``, and SoundSpaces' pose conventions.

* ``points.txt``: tab- (or space- or comma-) separated rows ``index X Y Z`` (or ``X Y Z``) in the mesh frame (Z up,
  ear height); row ``i`` is node ``i``; habitat's point is ``(X, Z - 1.5, -Y)`` (``1.5528907`` for Replica).
* ``graph.pkl``: a pickled ``networkx.Graph`` (read by :mod:`ksaven.soundspaces.unpickle`, no networkx needed)
  whose nodes are row indices with the attribute ``point``, habitat's (x, y, z) at floor height.
* Positions map to nodes by the key ``'%.2f_%.2f_%.2f'`` of the graph's points, as SoundSpaces'
  ``position_encoding`` (``-0.00`` is read as ``0.00``, so a writer's sign of zero does not matter).
* Angle ``θ`` in {0, 90, 180, 270} turns counter-clockwise about +Y: 0 faces -Z, 90 faces -X. ksaven's heading
  ``h = θ / 90`` (TurnLeft adds one, as in SoundSpaces). MoveForward goes to the graph neighbour at
  ``atan2(dz, dx) = (270 - θ) mod 360`` degrees (the first such in the graph's adjacency order), else stays.
* ksaven's plane frame (x, y, z up) is habitat's ``(-z, -x, y)``, so heading 0 faces +x and 1 faces +y, as in
  ksaven's houses.
* The RIR folder's azimuth is ``(-θ) mod 360``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np

from ksaven.files import FileFormatError
from ksaven.soundspaces.unpickle import PickledRecord, load_pickle
from ksaven.world.navigation import NUM_HEADINGS

MESH_TO_FLOOR = {"mp3d": 1.5, "replica": 1.5528907}  # ear height above the floor subtracted from points.txt's Z


def position_key(position) -> str:
    """SoundSpaces' ``position_encoding``: ``'%.2f_%.2f_%.2f'`` of (x, y, z), with ``-0.00`` read as ``0.00``.

    Examples:
        >>> position_key([1.004, -0.001, -2.5])
        '1.00_0.00_-2.50'
    """
    return "_".join("0.00" if (s := f"{float(v):.2f}") == "-0.00" else s for v in position)


def rir_azimuth(heading) -> np.ndarray:
    """The RIR folder's azimuth at ksaven heading ``heading`` (angle ``θ = 90 h``): ``(-θ) mod 360``."""
    return (-90 * np.asarray(heading, dtype=np.int64)) % 360


def angle_of(heading) -> np.ndarray:
    """SoundSpaces' angle ``θ`` (degrees) of ksaven heading ``heading``: ``90 h``, as the observation keys use it."""
    return 90 * np.asarray(heading, dtype=np.int64) % 360


def heading_from_rotation(rotation) -> int | None:
    """ksaven's heading of a habitat ``start_rotation`` quaternion ``[x, y, z, w]``: its rotation angle rounded to
    degrees, mod 360, over 90 (the axis' sign ignored, as SoundSpaces decodes it); None when that angle is not a
    multiple of 90."""
    q = np.asarray(rotation, dtype=np.float64).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) == 0:
        return None
    w = float(np.clip(q[3] / np.linalg.norm(q), -1.0, 1.0))
    angle = int(round(math.degrees(2 * math.acos(w)))) % 360
    return angle // 90 if angle % 90 == 0 else None


def to_plane(points: np.ndarray) -> np.ndarray:
    """float [..., 2]: habitat points [..., 3] in ksaven's plane frame, ``(-z, -x)``."""
    points = np.asarray(points, dtype=np.float64)
    return np.stack([-points[..., 2], -points[..., 0]], axis=-1)


@dataclasses.dataclass
class SceneGraph:
    """A scene's graph with nodes renumbered 0..N-1 in the order of their SoundSpaces ids.

    Attributes:
        node_ids: int64 [N], the SoundSpaces node (``points.txt`` row) of each node: RIR file names use it.
        points: float64 [N, 3], habitat's point of each node.
        edges: int64 [E, 2], each edge once, in the graph's adjacency order.
        neighbors: int64 [N, 4], the node MoveForward reaches at each heading, -1 where it collides.
        keys: ``{position_key: node}``.
        num_points: rows of ``points.txt``.
    """

    node_ids: np.ndarray
    points: np.ndarray
    edges: np.ndarray
    neighbors: np.ndarray
    keys: dict[str, int]
    num_points: int

    def node_of(self, position) -> int | None:
        """The node at ``position`` (habitat's x, y, z), matched by :func:`position_key`; None if none."""
        return self.keys.get(position_key(position))


def read_points(path: str | os.PathLike, dataset: str = "mp3d") -> np.ndarray:
    """float64 [P, 3]: habitat's point of each row of ``points.txt``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing")
    try:  # tabs (SoundSpaces), spaces or commas between the numbers
        table = np.loadtxt(path.read_text().replace(",", " ").splitlines(), dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise FileFormatError(f"{path} is not a table of 'index X Y Z' rows: {exc}") from exc
    if table.shape[1] not in (3, 4):
        raise FileFormatError(
            f"{path} has {table.shape[1]} columns per row; expected 4 (index, X, Y, Z) or 3 (X, Y, Z)"
        )
    x, y, z = table[:, -3:].T  # the row is the node: a leading index column, int or float, is not needed
    return np.stack([x, z - MESH_TO_FLOOR[dataset], -y], axis=1)


def _graph_tables(graph, path: Path) -> tuple[dict, dict]:
    """(node attributes, adjacency) of an unpickled ``networkx.Graph`` (networkx 2/3 ``_node``/``_adj``, 1.x
    ``node``/``adj``)."""
    if not isinstance(graph, PickledRecord):
        raise FileFormatError(f"{path} holds a {type(graph).__name__}, not a networkx.Graph")
    state = graph.state
    nodes = state.get("_node", state.get("node"))
    adjacency = state.get("_adj", state.get("adj"))
    if not isinstance(nodes, dict) or not isinstance(adjacency, dict):
        raise FileFormatError(f"{path}: the pickled graph has no node or adjacency table (fields {sorted(state)})")
    return nodes, adjacency


def read_graph(points_path, graph_path, dataset: str = "mp3d") -> SceneGraph:
    """The :class:`SceneGraph` of a scene's ``points.txt`` and ``graph.pkl`` (see the module docstring)."""
    graph_path = Path(graph_path)
    rows = read_points(points_path, dataset)
    nodes, adjacency = _graph_tables(load_pickle(graph_path), graph_path)
    try:
        ids = np.array(sorted(int(n) for n in nodes), dtype=np.int64)
    except (TypeError, ValueError) as exc:
        raise FileFormatError(f"{graph_path}: graph nodes must be integer row indices of points.txt ({exc})") from exc
    if len(ids) == 0:
        raise FileFormatError(f"{graph_path} holds a graph without nodes")
    if ids[0] < 0 or ids[-1] >= len(rows):
        raise FileFormatError(
            f"{graph_path} has node {ids[-1] if ids[-1] >= len(rows) else ids[0]}, outside the {len(rows)} rows of "
            f"{points_path}"
        )
    dense = {int(n): i for i, n in enumerate(ids)}
    points = rows[ids].copy()
    for n, attributes in nodes.items():
        point = attributes.get("point") if isinstance(attributes, dict) else None
        if point is not None:
            point = np.asarray(point, dtype=np.float64).reshape(-1)
            if point.shape != (3,):
                raise FileFormatError(f"{graph_path}: node {n}'s point {point.tolist()} is not (x, y, z)")
            points[dense[int(n)]] = point
    directed = [(dense[int(a)], dense[int(b)]) for a, around in adjacency.items() for b in around if int(a) != int(b)]
    pairs = np.array(directed, dtype=np.int64).reshape(-1, 2)
    edges = pairs[pairs[:, 0] < pairs[:, 1]]
    return SceneGraph(
        node_ids=ids,
        points=points,
        edges=edges,
        neighbors=forward_neighbors(points, pairs),
        keys={position_key(p): i for i, p in enumerate(points)},
        num_points=len(rows),
    )


def forward_neighbors(points: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """int64 [N, 4]: for each node and heading, the first neighbour (in ``pairs`` order, [M, 2] directed) whose
    direction ``round(atan2(dz, dx))`` mod 360 equals ``(270 - 90 h) mod 360``; -1 where none."""
    out = np.full((len(points), NUM_HEADINGS), -1, dtype=np.int64)
    if len(pairs) == 0:
        return out
    d = points[pairs[:, 1]] - points[pairs[:, 0]]
    direction = np.rint(np.degrees(np.arctan2(d[:, 2], d[:, 0]))).astype(np.int64) % 360
    angle = (270 - direction) % 360
    ok = angle % 90 == 0
    slot = pairs[ok, 0] * NUM_HEADINGS + angle[ok] // 90
    _, first = np.unique(slot, return_index=True)  # SoundSpaces takes the first matching neighbour
    out.reshape(-1)[slot[first]] = pairs[ok][first, 1]
    return out
