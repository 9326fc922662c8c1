"""An independent writer of SoundSpaces 1 data roots, to test ksaven's reader against somebody else's reading.

Written only from ``shared/SOUNDSPACES_FORMAT.md`` and facebookresearch/sound-spaces' own code (287184f), never
from ``ksaven.soundspaces`` (neither its reader nor its fixture), so that a misreading the reader shares with
ksaven's own fixture shows up here. Where sound-spaces has code that writes or reads a file, this follows it:

- ``metadata/mp3d/{scene}/points.txt`` and ``graph.pkl``: ``scripts/generate_matterport3d_metadata.py`` —
  points read back as ``soundspaces/utils.py`` ``load_metadata`` reads them (tab-separated, habitat point
  ``(X, Z - 1.5, -Y)``), ``generate_graph`` (nodes for navigable points, carrying ``point``; an edge for
  ``0.1 < |a - b| < 1.01`` whose geodesic is under 1.3 m), its ``visualize`` calls (they leave networkx' cached
  views in the pickle), ``adjust_graph`` (components under 10 nodes dropped), ``pickle.dump``. The navmesh is a
  stand-in: a point is navigable unless it is listed as blocked, and a wall segment cuts a straight path.
- ``scene_observations/mp3d/{scene}.pkl``: ``scripts/cache_observations.py``, keyed ``(node, angle)`` for every
  graph node and angle 0, 90, 180, 270. One scene holds what today's script pickles (habitat's ``Observations``,
  a dict subclass: rgb ``(H, W, 3)`` uint8, depth ``(H, W, 1)`` in [0, 1]), the other what the script wrote before
  habitat-lab's sensors were applied (a plain dict of raw habitat-sim output: RGBA ``(H, W, 4)``, depth ``(H, W)``
  in metres), pickled as the released files were (protocol 3, numpy 1's module names).
- ``datasets/semantic_audionav/mp3d/v1/{split}/{split}.json.gz`` (``{"episodes": []}``) and
  ``content/{scene}.json.gz``: the fields of ``SemanticAudioGoalNavEpisode`` and ``SemanticAudioGoal``
  (``soundspaces/tasks/semantic_audionav_task.py``), view points as plain ``[x, y, z]`` (how
  ``semantic_audionav_dataset.py`` deserialises them), floats to 5 significant digits (habitat's
  ``DatasetFloatJSONEncoder``), ``start_rotation`` as ``quat_from_angle_axis(θ, +Y)``'s ``[x, y, z, w]``,
  ``info.geodesic_distance`` as the simulator's ``geodesic_distance`` to the nearest view point and
  ``info.num_action`` as its ``compute_oracle_actions`` (with Stop) along ``nx.shortest_path`` to it.
- ``binaural_rirs/mp3d/{scene}/{az}/{r}_{s}.wav``: float32 ``(N, 2)`` at 16 kHz, ``az = (-θ) mod 360``, for every
  graph node as receiver and every episode's source and distractor node; lengths vary, and one file is empty
  (the simulator hears 1 s of zeros through it).
- ``sounds/semantic_splits/{split}/{category}.wav`` and ``sounds/1s_all_distractor/``: int16 and float32 files,
  mono and stereo, at 16, 22.05 and 44.1 kHz, one second and longer (``librosa.load`` reads every one of them).
- ``scene_datasets/mp3d/{scene}/{scene}.house``: Matterport3D's semantics (regions, categories, object boxes) in
  niessner/Matterport's ASCII layout (``data_organization.md``), in the folder the dataset loader insists on.

The two scenes are small but not trivial: ``twin_rooms`` is two rooms joined by one door, a bed's cells and a
closet off the navmesh (the closet is a component of three nodes that ``adjust_graph`` drops) and the points
shuffled, so node ids are neither contiguous nor in grid order; ``l_corridor`` is an L of three regions
separated by walls, its points written by ``np.savetxt``'s default format. Splits: ``train`` and ``val``, and
``val_distractor`` with the distractor fields. One episode has two goals of its category, the source being the
farther one.

Run it: ``python tests/soundspaces/independent_root.py OUT`` writes ``OUT/data`` and prints what it wrote.
"""

from __future__ import annotations

import contextlib
import gzip
import json
import math
import pickle
import sys
import types
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import numpy as np
import scipy.io.wavfile

DATASET = "mp3d"
RIR_RATE = 16000
GRID_SIZE = 1.0
ANGLES = (0, 90, 180, 270)
#: sound-spaces' mp3d_utils.MPCAT40_CATEGORY_INDICES with mpcat40.tsv's names (niessner/Matterport metadata).
MPCAT40 = {
    "chair": 3,
    "table": 5,
    "picture": 6,
    "cushion": 8,
    "sofa": 10,
    "bed": 11,
    "plant": 14,
    "sink": 15,
    "toilet": 18,
    "tv_monitor": 22,
    "lighting": 28,
}


@dataclass(frozen=True)
class Region:
    """A room: Matterport's region label code, its name as sound-spaces' episodes spell it, a box in the mesh frame."""

    label: str
    name: str
    lo: tuple[float, float]
    hi: tuple[float, float]


@dataclass(frozen=True)
class Thing:
    """An object: mpcat40 category, oriented box (centre, first axis in the floor plane, radii) in the mesh frame."""

    category: str
    region: int
    centre: tuple[float, float, float]
    angle: float  # the box's first axis, in degrees counter-clockwise from mesh +X
    radii: tuple[float, float, float]
    raw_name: str = ""


@dataclass(frozen=True)
class Episode:
    """One episode: start cell and angle, the goal objects (the first one sounds), the clip and the duration."""

    episode_id: str
    split: str
    start: tuple[int, int]
    angle: int
    goals: tuple[int, ...]
    sound_id: str
    duration: int
    offset: int = 0
    distractor: tuple[str, tuple[int, int]] | None = None


@dataclass
class SceneSpec:
    """A scene on a 1 m grid of cells ``(col, row)`` at mesh ``(x0 + col, y0 + row)``, floor at ``floor``."""

    name: str
    x0: float
    y0: float
    floor: float
    cols: int
    rows: int
    blocked: tuple[tuple[int, int], ...]  # points of points.txt off the navmesh
    extra: tuple[tuple[float, float], ...]  # points beyond the grid (a closet)
    walls: tuple[tuple[tuple[float, float], tuple[float, float]], ...]  # segments in cell coordinates
    regions: tuple[Region, ...]
    things: tuple[Thing, ...]
    episodes: tuple[Episode, ...]
    savetxt: bool = False  # points.txt by np.savetxt's default format instead of "%d\t%.6f..."
    raw_observations: bool = False  # the older cache_observations writer
    resolution: int = 64
    empty_rir: tuple[str, tuple[int, int]] | None = None  # (episode id, cell): its start's RIR file is empty
    cells: dict = field(default_factory=dict)


def _scenes() -> tuple[SceneSpec, SceneSpec]:
    twin = SceneSpec(
        name="twin_rooms",
        x0=-2.37,
        y0=4.81,
        floor=0.07,
        cols=7,
        rows=4,
        blocked=((0, 3), (1, 3)),  # under the bed
        extra=((9.0, 0.0), (10.0, 0.0), (9.0, 1.0)),  # a closet apart from the rest
        walls=(((3.5, -0.5), (3.5, 0.5)), ((3.5, 1.5), (3.5, 3.9))),  # the door is at row 1
        regions=(
            Region("b", "bedroom", (-0.5, -0.5), (3.5, 3.9)),
            Region("l", "living room", (3.5, -0.5), (6.5, 3.9)),
            Region("c", "closet", (8.5, -0.5), (10.5, 1.5)),
        ),
        things=(
            Thing("bed", 0, (0.5, 3.0, 0.3), 0.0, (1.0, 0.45, 0.3)),
            Thing("chair", 0, (2.5, 2.5, 0.45), 30.0, (0.25, 0.25, 0.45)),
            Thing("chair", 1, (5.5, 0.5, 0.45), 0.0, (0.25, 0.25, 0.45)),
            Thing("sofa", 1, (5.0, 3.5, 0.4), 0.0, (0.9, 0.3, 0.4), raw_name="couch"),
            Thing("tv_monitor", 1, (6.45, 1.5, 1.2), 90.0, (0.5, 0.05, 0.3), raw_name="tv"),
            Thing("picture", 0, (-0.45, 1.0, 1.5), 90.0, (0.4, 0.03, 0.3)),
            Thing("lighting", 1, (4.5, 2.0, 2.4), 0.0, (0.2, 0.2, 0.1), raw_name="lamp"),
        ),
        episodes=(
            # two chairs: the sounding one (goals[0]) behind the door, the nearer one in the start's room
            Episode("11", "train", (6, 3), 90, (1, 2), "train/chair.wav", 7),
            Episode("4", "train", (0, 0), 270, (3,), "train/sofa.wav", 12, offset=3),
            Episode("23", "val", (6, 0), 180, (0,), "val/bed.wav", 9),
            Episode("5", "val", (1, 1), 0, (4,), "val/tv_monitor.wav", 20),
            Episode("8", "val_distractor", (0, 1), 90, (2, 1), "val/chair.wav", 6, distractor=("fan.wav", (0, 0))),
        ),
        resolution=64,
    )
    corridor = SceneSpec(
        name="l_corridor",
        x0=10.13,
        y0=-7.62,
        floor=-1.23,
        cols=6,
        rows=5,
        blocked=((3, 3), (4, 3), (5, 3), (3, 4), (4, 4), (5, 4)),  # outside the L
        extra=(),
        walls=(((-0.5, 1.5), (1.5, 1.5)), ((2.5, 1.5), (2.5, 4.5))),  # kitchen | bathroom, bathroom | hallway
        regions=(
            Region("k", "kitchen", (-0.5, -0.5), (5.5, 1.5)),
            Region("a", "bathroom", (-0.5, 1.5), (2.5, 4.5)),
            Region("h", "hallway", (2.5, 1.5), (5.5, 2.5)),
        ),
        things=(
            Thing("toilet", 1, (0.5, 4.35, 0.4), 0.0, (0.2, 0.3, 0.4)),
            Thing("sink", 1, (2.3, 3.5, 0.85), 90.0, (0.3, 0.2, 0.1)),
            Thing("table", 0, (3.5, 0.5, 0.4), 45.0, (0.4, 0.3, 0.4)),
            Thing("chair", 0, (4.5, 0.5, 0.45), 0.0, (0.25, 0.25, 0.45)),
            Thing("plant", 2, (5.4, 2.4, 0.5), 0.0, (0.1, 0.1, 0.5)),
        ),
        episodes=(
            Episode("2", "train", (5, 2), 270, (0,), "train/toilet.wav", 30),
            Episode("17", "train", (0, 4), 180, (2,), "train/table.wav", 5),
            Episode("31", "val", (0, 0), 90, (1,), "val/sink.wav", 15),
            Episode("3", "val", (1, 3), 0, (3,), "val/chair.wav", 8),
            Episode("40", "val_distractor", (2, 4), 270, (2,), "val/bed.wav", 10, distractor=("telephone.wav", (4, 2))),
        ),
        savetxt=True,
        raw_observations=True,
        resolution=128,
        empty_rir=("3", (1, 3)),
    )
    return twin, corridor


#: The clips: file under sounds/, rate, seconds, channels, dtype.
CLIPS = {
    "semantic_splits/train/chair.wav": (16000, 1.0, 1, "int16"),
    "semantic_splits/train/sofa.wav": (16000, 3.5, 1, "float32"),
    "semantic_splits/train/toilet.wav": (16000, 1.0, 2, "int16"),
    "semantic_splits/train/table.wav": (22050, 2.0, 1, "int16"),
    "semantic_splits/val/bed.wav": (16000, 1.0, 1, "float32"),
    "semantic_splits/val/tv_monitor.wav": (44100, 1.0, 1, "float32"),
    "semantic_splits/val/sink.wav": (16000, 1.0, 1, "int16"),
    "semantic_splits/val/chair.wav": (16000, 2.0, 1, "int16"),
    "1s_all_distractor/fan.wav": (16000, 1.0, 1, "int16"),
    "1s_all_distractor/telephone.wav": (16000, 1.0, 1, "float32"),
}


# ---------------------------------------------------------------------------------------------------- metadata


def load_metadata(folder: Path) -> tuple[list[tuple], nx.Graph | None]:
    """sound-spaces' ``soundspaces/utils.py`` ``load_metadata`` for mp3d: habitat points and the pickled graph."""
    data = np.loadtxt(folder / "points.txt", delimiter="\t")
    points = list(zip(data[:, 1], data[:, 3] - 1.5, -data[:, 2]))
    graph_file = folder / "graph.pkl"
    if not graph_file.exists():
        return points, None
    with open(graph_file, "rb") as f:
        return points, pickle.load(f)


def _crosses(p, q, wall) -> bool:
    """Whether the segments p-q and wall intersect (the stand-in navmesh's only obstacle test)."""
    (ax, ay), (bx, by) = wall

    def side(ox, oy, px, py, qx, qy):
        return (px - ox) * (qy - oy) - (py - oy) * (qx - ox)

    d1, d2 = side(ax, ay, bx, by, *p), side(ax, ay, bx, by, *q)
    d3, d4 = side(*p, *q, ax, ay), side(*p, *q, bx, by)
    return d1 * d2 < 0 and d3 * d4 < 0


def _cells(spec: SceneSpec) -> list[tuple[float, float]]:
    grid = [(float(c), float(r)) for r in range(spec.rows) for c in range(spec.cols)]
    return grid + list(spec.extra)


def write_points(spec: SceneSpec, folder: Path, rng: np.random.Generator) -> None:
    """points.txt: every point (navigable or not), shuffled, as index, X, Y, Z (ear height 1.5 m above the floor)."""
    cells = _cells(spec)
    order = rng.permutation(len(cells))
    spec.cells = {cells[k]: row for row, k in enumerate(order)}
    rows = [(row, spec.x0 + cells[k][0], spec.y0 + cells[k][1], spec.floor + 1.5) for row, k in enumerate(order)]
    folder.mkdir(parents=True, exist_ok=True)
    if spec.savetxt:
        np.savetxt(folder / "points.txt", np.array(rows, dtype=np.float64), delimiter="\t")
    else:
        (folder / "points.txt").write_text("".join(f"{i}\t{x:.6f}\t{y:.6f}\t{z:.6f}\n" for i, x, y, z in rows))


def generate_graph(spec: SceneSpec, points: list[tuple]) -> nx.Graph:
    """``generate_graph`` of generate_matterport3d_metadata.py, the navmesh replaced by the scene's walls."""
    cell_of = {row: cell for cell, row in spec.cells.items()}
    blocked = {spec.cells[c] for c in spec.blocked}
    navigable_idx = [i for i in range(len(points)) if i not in blocked]
    graph = nx.Graph()
    for idx in navigable_idx:
        graph.add_node(idx, point=points[idx])
    for a_idx, a_loc in enumerate(points):
        if a_idx not in navigable_idx:
            continue
        for b_idx, b_loc in enumerate(points):
            if b_idx not in navigable_idx or a_idx == b_idx:
                continue
            euclidean_distance = np.linalg.norm(np.array(a_loc) - np.array(b_loc))
            if 0.1 < euclidean_distance < 1.01:
                a, b = cell_of[a_idx], cell_of[b_idx]
                geodesic = math.inf if any(_crosses(a, b, w) for w in spec.walls) else euclidean_distance
                if geodesic < 1.3:
                    graph.add_edge(a_idx, b_idx)
    return graph


def adjust_graph(graph: nx.Graph) -> None:
    """``adjust_graph``: drop the connected components of fewer than 10 nodes."""
    subgraphs = [graph.subgraph(c) for c in nx.connected_components(graph)]
    nodes_to_remove, edges_to_remove = [], []
    for subgraph in subgraphs:
        if len(subgraph.nodes) < 10:
            nodes_to_remove += subgraph.nodes
            edges_to_remove += subgraph.edges
    graph.remove_nodes_from(nodes_to_remove)
    graph.remove_edges_from(edges_to_remove)


def _touch_views(graph: nx.Graph) -> None:
    """What ``visualize`` reads of the graph (it plots nothing here): ``graph.nodes()``, ``graph.edges()``."""
    for node in graph.nodes():
        graph.nodes[node]["point"]
    for _ in graph.edges():
        pass


def _numpy1_pickle(obj) -> bytes:
    """``pickle.dumps`` as the released files were written: protocol 3 and numpy 1's module names."""
    data = pickle.dumps(obj, protocol=3)
    return data.replace(b"cnumpy._core.multiarray\n", b"cnumpy.core.multiarray\n")


def write_metadata(spec: SceneSpec, data: Path, rng: np.random.Generator) -> nx.Graph:
    folder = data / "metadata" / DATASET / spec.name
    write_points(spec, folder, rng)
    points, _ = load_metadata(folder)
    graph = generate_graph(spec, points)
    _touch_views(graph)
    adjust_graph(graph)
    _touch_views(graph)
    if spec.raw_observations:  # released metadata: networkx 2's Graph state, numpy 1 pickles
        state = {k: v for k, v in vars(graph).items() if k in ("graph", "_node", "_adj")}
        old = nx.Graph()
        vars(old).clear()
        vars(old).update(state)
        (folder / "graph.pkl").write_bytes(_numpy1_pickle(old))
    else:
        with open(folder / "graph.pkl", "wb") as fo:
            pickle.dump(graph, fo)
    return graph


# ---------------------------------------------------------------------------------------------------- poses


def position_encoding(position) -> str:
    """The simulator's ``position_encoding``: how a position is matched to a node."""
    return "{:.2f}_{:.2f}_{:.2f}".format(*position)


def rotation_angle(rotation) -> int:
    """The simulator's decoding of ``start_rotation`` ``[x, y, z, w]``: the rounded angle of its rotation."""
    w = min(1.0, max(-1.0, float(rotation[3])))
    return int(np.around(np.rad2deg(2 * math.acos(w)))) % 360


def quat_from_angle_axis_y(angle: int) -> list[float]:
    """habitat-sim's ``quat_from_angle_axis(deg2rad(angle), [0, 1, 0])`` as habitat's coefficients ``[x, y, z, w]``."""
    half = math.radians(angle) / 2
    return [0.0, math.sin(half), 0.0, math.cos(half)]


def orientation(angle: int) -> int:
    """``get_orientation``: the direction of travel ``atan2(dz, dx)`` in degrees for rotation angle ``angle``."""
    return (270 - angle) % 360


def direction(graph: nx.Graph, a: int, b: int) -> int:
    p1, p2 = graph.nodes[a]["point"], graph.nodes[b]["point"]
    return int(np.around(np.rad2deg(np.arctan2(p2[2] - p1[2], p2[0] - p1[0])))) % 360


def oracle_actions(graph: nx.Graph, start: int, end: int, angle: int) -> list[int]:
    """``compute_oracle_actions`` (STOP 0, FORWARD 1, LEFT 2, RIGHT 3) along ``nx.shortest_path``, Stop included."""
    path = nx.shortest_path(graph, source=start, target=end)
    actions, facing = [], orientation(angle)
    for prev_node, next_node in zip(path[:-1], path[1:]):
        turn = (direction(graph, prev_node, next_node) - facing) % 360
        if turn == 270:
            facing, actions = (facing - 90) % 360, actions + [2]
        elif turn == 90:
            facing, actions = (facing + 90) % 360, actions + [3]
        elif turn == 180:
            facing, actions = (facing - 180) % 360, actions + [3, 3]
        actions.append(1)
    return actions + [0]


# ---------------------------------------------------------------------------------------------------- episodes


def _mesh(spec: SceneSpec, cell) -> np.ndarray:
    return np.array([spec.x0 + cell[0], spec.y0 + cell[1]])


def _footprint_distance(spec: SceneSpec, thing: Thing, xy: np.ndarray) -> float:
    """Distance in the floor plane from a mesh point to the object's box."""
    a = math.radians(thing.angle)
    a0, a1 = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    v = xy - _mesh(spec, thing.centre[:2])
    outside = np.maximum(np.abs([v @ a0, v @ a1]) - np.array(thing.radii[:2]), 0.0)
    return float(np.hypot(*outside))


def _region_of(spec: SceneSpec, cell) -> int:
    return next(i for i, r in enumerate(spec.regions) if r.lo[0] <= cell[0] < r.hi[0] and r.lo[1] <= cell[1] < r.hi[1])


def _round5(value):
    """habitat's ``DatasetFloatJSONEncoder`` keeps five significant digits of a float."""
    if isinstance(value, float):
        return float(format(value, "#.5g"))
    if isinstance(value, list | tuple):
        return [_round5(v) for v in value]
    if isinstance(value, dict):
        return {k: _round5(v) for k, v in value.items()}
    return value


def goal_record(spec: SceneSpec, graph: nx.Graph, k: int) -> dict:
    """A ``SemanticAudioGoal``: the object's node, its view points (nodes of its room within 1 m of its box)."""
    thing = spec.things[k]
    nodes = [(cell, row) for cell, row in spec.cells.items() if row in graph]
    centre = _mesh(spec, thing.centre[:2])
    source = min(nodes, key=lambda cr: float(np.linalg.norm(_mesh(spec, cr[0]) - centre)))[1]
    views = [
        row
        for cell, row in nodes
        if _region_of(spec, cell) == thing.region and _footprint_distance(spec, thing, _mesh(spec, cell)) <= 1.0
    ]
    assert views, f"{spec.name}: object {k} has no view point"
    return {
        "position": [float(v) for v in graph.nodes[source]["point"]],
        "radius": None,
        "object_id": k,
        "object_name": f"{thing.category}_{k}",
        "object_category": thing.category,
        "room_id": str(thing.region),
        "room_name": spec.regions[thing.region].name,
        "view_points": [[float(v) for v in graph.nodes[n]["point"]] for n in views],
    }


def episode_record(spec: SceneSpec, graph: nx.Graph, ep: Episode) -> dict:
    goals = [goal_record(spec, graph, k) for k in ep.goals]
    start = spec.cells[ep.start]
    assert start in graph, f"{spec.name}: episode {ep.episode_id} starts off the graph"
    index = {position_encoding(graph.nodes[n]["point"]): n for n in graph.nodes()}
    view_nodes = [index[position_encoding(p)] for g in goals for p in g["view_points"]]
    hops = [nx.shortest_path_length(graph, start, n) for n in view_nodes]
    nearest = view_nodes[int(np.argmin(hops))]
    record = {
        "episode_id": ep.episode_id,
        "scene_id": f"{spec.name}/{spec.name}.glb",
        "start_position": [float(v) for v in graph.nodes[start]["point"]],
        "start_rotation": quat_from_angle_axis_y(ep.angle),
        "info": {
            "geodesic_distance": min(hops) * GRID_SIZE,
            "num_action": len(oracle_actions(graph, start, nearest, ep.angle)),
        },
        "goals": goals,
        "start_room": None,
        "shortest_paths": None,
        "object_category": spec.things[ep.goals[0]].category,
        "sound_id": ep.sound_id,
        "offset": ep.offset,
        "duration": ep.duration,
    }
    if ep.distractor is not None:
        record["distractor_sound_id"] = ep.distractor[0]
        record["distractor_position_index"] = spec.cells[ep.distractor[1]]
    return _round5(record)


def _write_json_gz(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with gzip.open(path, "wt") as f:
        f.write(json.dumps(data))


def write_episodes(specs, graphs, data: Path) -> dict[str, list[dict]]:
    splits: dict[str, dict[str, list[dict]]] = {}
    for spec, graph in zip(specs, graphs):
        for ep in spec.episodes:
            splits.setdefault(ep.split, {}).setdefault(spec.name, []).append(episode_record(spec, graph, ep))
    base = data / "datasets" / "semantic_audionav" / DATASET / "v1"
    for split, scenes in splits.items():
        _write_json_gz(base / split / f"{split}.json.gz", {"episodes": []})
        for scene, episodes in scenes.items():
            _write_json_gz(base / split / "content" / f"{scene}.json.gz", {"episodes": episodes})
    return {split: [e for eps in scenes.values() for e in eps] for split, scenes in splits.items()}


# ---------------------------------------------------------------------------------------------------- audio


def _rir(rng: np.random.Generator, distance: float, az: int, left_first: bool) -> np.ndarray:
    """A plausible binaural RIR, float32 (N, 2): a direct path delayed by distance, the ears apart, a noisy tail."""
    n = int(rng.integers(300, 1400))
    delay = 5 + int(distance / 343.0 * RIR_RATE)
    itd = int(round(8 * math.sin(math.radians(az + 37))))
    rir = np.zeros((n, 2), np.float32)
    tail = rng.standard_normal((n, 2)) * np.exp(-np.arange(n) / (n / 5))[:, None] * 0.05
    rir += tail.astype(np.float32)
    gain = 1.0 / (1.0 + distance)
    near, far = (0, 1) if left_first else (1, 0)
    rir[min(delay, n - 1), near] += gain
    rir[min(delay + abs(itd), n - 1), far] += 0.6 * gain
    return rir


def write_rirs(spec: SceneSpec, graph: nx.Graph, data: Path, rng: np.random.Generator) -> int:
    """Every graph node as receiver, for each episode's source and distractor node, at the four azimuths."""
    sources = set()
    for ep in spec.episodes:
        record = goal_record(spec, graph, ep.goals[0])
        index = {position_encoding(graph.nodes[n]["point"]): n for n in graph.nodes()}
        sources.add(index[position_encoding(record["position"])])
        if ep.distractor is not None:
            sources.add(spec.cells[ep.distractor[1]])
    empty = None
    if spec.empty_rir is not None:
        ep = next(e for e in spec.episodes if e.episode_id == spec.empty_rir[0])
        record = goal_record(spec, graph, ep.goals[0])
        index = {position_encoding(graph.nodes[n]["point"]): n for n in graph.nodes()}
        empty = ((-ep.angle) % 360, spec.cells[spec.empty_rir[1]], index[position_encoding(record["position"])])
    count = 0
    for az in ANGLES:
        folder = data / "binaural_rirs" / DATASET / spec.name / str(az)
        folder.mkdir(parents=True, exist_ok=True)
        for r in sorted(graph.nodes()):
            for s in sorted(sources):
                p, q = np.array(graph.nodes[r]["point"]), np.array(graph.nodes[s]["point"])
                rir = _rir(rng, float(np.linalg.norm(p - q)), az, left_first=(r + s + az // 90) % 2 == 0)
                if (az, r, s) == empty:
                    rir = np.zeros((0, 2), np.float32)
                scipy.io.wavfile.write(folder / f"{r}_{s}.wav", RIR_RATE, rir)
                count += 1
    return count


def write_sounds(data: Path, rng: np.random.Generator) -> None:
    for name, (rate, seconds, channels, dtype) in CLIPS.items():
        n = int(round(rate * seconds))
        t = np.arange(n) / rate
        tone = np.sin(2 * np.pi * (180 + 40 * len(name) % 300) * t) * np.exp(-((t % 1.0) * 2))
        wave = 0.4 * tone[:, None] + 0.1 * rng.standard_normal((n, channels))
        wave = wave[:, 0] if channels == 1 else wave
        wave = (wave * 32767).astype(np.int16) if dtype == "int16" else wave.astype(np.float32)
        path = data / "sounds" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        scipy.io.wavfile.write(path, rate, wave)


# ---------------------------------------------------------------------------------------------------- views


def view_rgb(node: int, angle: int, size: int) -> np.ndarray:
    """What the camera sees at (node, angle): red = node id, green = angle / 90 * 80, blue grows down the image."""
    rgb = np.empty((size, size, 3), np.uint8)
    rgb[..., 0] = node % 256
    rgb[..., 1] = angle // 90 * 80
    rgb[..., 2] = (np.arange(size) * 255 // (size - 1))[:, None]
    return rgb


def view_depth_metres(node: int, angle: int, size: int) -> np.ndarray:
    """Depth in metres at (node, angle); the lower right quarter lies beyond habitat's 10 m maximum."""
    depth = np.full((size, size), 0.5 + 0.25 * (node % 8) + 0.5 * (angle // 90), np.float32)
    depth[size // 2 :, size // 2 :] = 12.0
    return depth


@contextlib.contextmanager
def _habitat_observations():
    """A stand-in for ``habitat.core.simulator.Observations`` (a dict subclass), registered under habitat's name
    so that it pickles exactly as habitat's own does; removed again afterwards."""
    names = ("habitat", "habitat.core", "habitat.core.simulator")
    saved = {n: sys.modules.get(n) for n in names}
    modules = {n: types.ModuleType(n) for n in names}
    observations = type("Observations", (dict,), {"__module__": "habitat.core.simulator"})
    modules["habitat.core.simulator"].Observations = observations
    sys.modules.update(modules)
    try:
        yield observations
    finally:
        for n, m in saved.items():
            if m is None:
                sys.modules.pop(n, None)
            else:
                sys.modules[n] = m


def write_observations(spec: SceneSpec, graph: nx.Graph, data: Path) -> None:
    folder = data / "scene_observations" / DATASET
    folder.mkdir(parents=True, exist_ok=True)
    size = spec.resolution
    if spec.raw_observations:
        scene_obs = {}
        for node in graph.nodes():
            for angle in ANGLES:
                rgba = np.concatenate([view_rgb(node, angle, size), np.full((size, size, 1), 255, np.uint8)], -1)
                scene_obs[(node, angle)] = {"rgb": rgba, "depth": view_depth_metres(node, angle, size)}
        (folder / f"{spec.name}.pkl").write_bytes(_numpy1_pickle(scene_obs))
        return
    with _habitat_observations() as observations:
        scene_obs = {}
        for node in graph.nodes():
            for angle in ANGLES:
                depth = np.clip(view_depth_metres(node, angle, size), 0.0, 10.0) / 10.0
                obs = observations(rgb=view_rgb(node, angle, size), depth=depth[..., None])
                scene_obs[(node, angle)] = obs
        with open(folder / f"{spec.name}.pkl", "wb") as fo:
            pickle.dump(scene_obs, fo)


# ---------------------------------------------------------------------------------------------------- .house


def _fields(*values) -> str:
    return " ".join(f"{v:.6f}" if isinstance(v, float) else str(v) for v in values)


def write_house(spec: SceneSpec, data: Path) -> Path:
    """``scene_datasets/mp3d/{scene}/{scene}.house`` in niessner/Matterport's ASCII layout (data_organization.md,
    mpview's ``ReadAsciiFile`` order: H, L, R, P, S, V, P, I, C, O, E), in the mesh frame (Z up, floor at the
    nodes' height). Each region has a floor surface of four counter-clockwise vertices, except ``twin_rooms``'
    closet (its extent is then its box); besides the scene's things there are a wall and a floor object (which
    label nothing) and an unlabelled box (category -1)."""
    x0, y0, z = spec.x0, spec.y0, spec.floor
    top = z + 2.6
    structure = [
        Thing("wall", 0, (spec.cols / 2 - 0.5, -0.55, 1.3), 0.0, (spec.cols / 2, 0.05, 1.3)),
        Thing("floor", 0, (spec.cols / 2 - 0.5, 1.0, -0.02), 0.0, (spec.cols / 2, 1.5, 0.02)),
        Thing("", 0, (0.0, 0.0, 2.0), 0.0, (0.1, 0.1, 0.1)),
    ]
    things = list(spec.things) + structure
    names = sorted({t.category for t in things if t.category})
    mpcat40 = {**MPCAT40, "wall": 1, "floor": 2}
    surfaces = [k for k, r in enumerate(spec.regions) if r.label != "c"]
    lines = ["ASCII 1.1"]
    xs = [x0 + r.lo[0] for r in spec.regions] + [x0 + r.hi[0] for r in spec.regions]
    ys = [y0 + r.lo[1] for r in spec.regions] + [y0 + r.hi[1] for r in spec.regions]
    box = (min(xs), min(ys), z, max(xs), max(ys), top)
    counts = (0, 0, 4 * len(surfaces), len(surfaces), len(things), len(things), len(names), len(spec.regions), 1, 1)
    lines.append(_fields("H", spec.name, "-", *counts, 0, 0, 0, 0, 0, *map(float, box), 0, 0, 0, 0, 0))
    centre = ((box[0] + box[3]) / 2, (box[1] + box[4]) / 2, z)
    lines.append(_fields("L", 0, len(spec.regions), "-", *centre, *map(float, box), 0, 0, 0, 0, 0))
    for k, r in enumerate(spec.regions):
        lo, hi = (x0 + r.lo[0], y0 + r.lo[1], z), (x0 + r.hi[0], y0 + r.hi[1], top)
        mid = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, z)
        lines.append(_fields("R", k, 0, 0, 0, r.label, *mid, *lo, *hi, 2.6, 0, 0, 0, 0))
    lines.append(_fields("P", 0, 0, 1, "-", x0 + 3.5, y0 + 0.5, z, x0 + 3.5, y0 + 1.5, z + 2.0, 0, 0, 0, 0))
    for s, k in enumerate(surfaces):
        r = spec.regions[k]
        lo, hi = (x0 + r.lo[0], y0 + r.lo[1], z), (x0 + r.hi[0], y0 + r.hi[1], z)
        mid = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, z)
        lines.append(_fields("S", s, k, 0, "floor", *mid, 0.0, 0.0, 1.0, *lo, *hi, 0, 0, 0, 0, 0))
    v = 0
    for s, k in enumerate(surfaces):
        r = spec.regions[k]
        for cx, cy in ((r.lo[0], r.lo[1]), (r.hi[0], r.lo[1]), (r.hi[0], r.hi[1]), (r.lo[0], r.hi[1])):
            lines.append(_fields("V", v, s, "-", x0 + cx, y0 + cy, z, 0.0, 0.0, 1.0, 0, 0, 0))
            v += 1
    index = {name: i for i, name in enumerate(names)}
    for name in names:
        raw = next((t.raw_name for t in things if t.category == name and t.raw_name), name)
        lines.append(_fields("C", index[name], 100 + mpcat40[name], raw, mpcat40[name], name, 0, 0, 0, 0, 0))
    for k, t in enumerate(things):
        a = math.radians(t.angle)
        axes = (math.cos(a), math.sin(a), 0.0, -math.sin(a), math.cos(a), 0.0)
        centre = (x0 + t.centre[0], y0 + t.centre[1], z + t.centre[2])
        category = index[t.category] if t.category else -1
        lines.append(_fields("O", k, t.region, category, *centre, *axes, *map(float, t.radii), *[0] * 8))
    for k, t in enumerate(things):
        centre = (x0 + t.centre[0], y0 + t.centre[1], z + t.centre[2])
        lo = tuple(c - r for c, r in zip(centre, t.radii))
        hi = tuple(c + r for c, r in zip(centre, t.radii))
        lines.append(_fields("E", k, k, 1000 + k, 0.5, *centre, *lo, *hi, 0, 0, 0, 0, 0))
    path = data / "scene_datasets" / DATASET / spec.name / f"{spec.name}.house"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


# ---------------------------------------------------------------------------------------------------- the root


def write_root(root: Path, seed: int = 0) -> Path:
    """Write the two scenes' root under ``root/data`` and return that folder (the same seed writes the same contents)."""
    rng = np.random.default_rng(seed)
    data = Path(root) / "data"
    specs = _scenes()
    graphs = []
    for spec in specs:
        graphs.append(write_metadata(spec, data, rng))
        write_house(spec, data)
        write_observations(spec, graphs[-1], data)
        write_rirs(spec, graphs[-1], data, rng)
    write_episodes(specs, graphs, data)
    write_sounds(data, rng)
    return data


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python tests/soundspaces/independent_root.py OUT")
    out = write_root(Path(sys.argv[1]))
    for path in sorted(out.glob("datasets/semantic_audionav/mp3d/v1/*/content/*.json.gz")):
        with gzip.open(path, "rt") as f:
            episodes = json.load(f)["episodes"]
        print(path.relative_to(out), len(episodes), "episodes")
    for path in sorted(out.glob("metadata/mp3d/*/graph.pkl")):
        _, graph = load_metadata(path.parent)
        print(path.relative_to(out), graph.number_of_nodes(), "nodes", graph.number_of_edges(), "edges")
    print(sum(1 for _ in out.glob("binaural_rirs/**/*.wav")), "RIR files")
