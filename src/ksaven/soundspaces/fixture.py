"""A tiny SoundSpaces 1 data root in the exact on-disk formats, for tests, examples and benchmarks.

:func:`write_fixture` writes, under ``root/data``: two mp3d scenes on 4 x 3 grids of nodes 1 m apart (one edge
removed, two ``points.txt`` rows outside the graph, node ids not starting at 0), each with two goal objects (a chair
and a sofa) and their view points, binaural RIRs of a few hundred samples (lengths differing between files) for every
node, source and azimuth the episodes can hear, four sounds (a 1 s float clip at 16 kHz and a 3.2 s int16 clip at
22.05 kHz among them) and a distractor, both writers' observation pickles (``scene_a``: the old writer's plain dicts
of RGBA and depth in metres, 128 x 128; ``scene_b``: habitat ``Observations`` of RGB and depth in [0, 1], 64 x 64),
and the ``train``, ``val`` and ``test`` splits as ``{split}.json.gz`` with ``content/{scene}.json.gz`` (one ``val`` episode
a scene with a distractor). ``info.num_action`` is written as the moves of a shortest path only (a count that leaves out
turns and Stop), ``info.geodesic_distance`` as its length.

Views encode where they were taken: the red channel is the node's id, green the angle / 90, blue 7; depth is
``(node id + 1) / 20`` of the 10 m range (metres in ``scene_a``'s raw writer).
"""

from __future__ import annotations

import contextlib
import gzip
import json
import math
import pickle
import sys
import types
from collections import deque
from pathlib import Path

import numpy as np
import scipy.io.wavfile

GRID = (4, 3)  # columns (x), rows (-z)
ORIGIN = (1.25, 0.0, -0.75)  # habitat (x, y, z) of node (0, 0): decimals the position key must round
ID_OFFSET = 2  # points.txt rows 0 and 1 lie outside the graph (SoundSpaces drops small components)
REMOVED_EDGE = ((1, 0), (1, 1))  # (column, row) pairs with no edge between them
SCENES = {"scene_a": {"chair": (0, 0), "sofa": (3, 2)}, "scene_b": {"chair": (0, 1), "sofa": (2, 2)}}
STARTS = [((3, 2), 0), ((0, 2), 90), ((2, 1), 180), ((3, 0), 270)]
DISTRACTOR = "telephone.wav"


def _node_id(col: int, row: int) -> int:
    return ID_OFFSET + row * GRID[0] + col


def _point(col: int, row: int) -> tuple[float, float, float]:
    return (ORIGIN[0] + col, ORIGIN[1], ORIGIN[2] - row)


def _cells() -> list[tuple[int, int]]:
    return [(c, r) for r in range(GRID[1]) for c in range(GRID[0])]


def _edges() -> list[tuple[tuple[int, int], tuple[int, int]]]:
    out = []
    for c, r in _cells():
        for dc, dr in ((1, 0), (0, 1)):
            other = (c + dc, r + dr)
            if other[0] < GRID[0] and other[1] < GRID[1] and {(c, r), other} != set(REMOVED_EDGE):
                out.append(((c, r), other))
    return out


def _hops(source: tuple[int, int]) -> dict[tuple[int, int], int]:
    """Breadth-first hops over the grid's edges from ``source``."""
    around: dict = {}
    for a, b in _edges():
        around.setdefault(a, []).append(b)
        around.setdefault(b, []).append(a)
    out, queue = {source: 0}, deque([source])
    while queue:
        cell = queue.popleft()
        for nxt in around.get(cell, ()):
            if nxt not in out:
                out[nxt] = out[cell] + 1
                queue.append(nxt)
    return out


def _view_points(cell: tuple[int, int]) -> list[tuple[int, int]]:
    """The object's node and its grid neighbours within 1 m."""
    c, r = cell
    near = [(c + dc, r + dr) for dc, dr in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1))]
    return [p for p in near if 0 <= p[0] < GRID[0] and 0 <= p[1] < GRID[1]]


def _write_json_gz(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with gzip.open(path, "wt", encoding="utf-8") as f:
        json.dump(data, f)


def _write_graph(path: Path) -> None:
    """``graph.pkl`` as SoundSpaces' metadata script writes it: a ``networkx.Graph`` pickled with its views cached.

    networkx is imported only when a graph file is written (torch depends on it): the reader never needs it."""
    import networkx

    graph = networkx.Graph()
    for c, r in _cells():
        graph.add_node(_node_id(c, r), point=tuple(np.float64(v) for v in _point(c, r)))
    for a, b in _edges():
        graph.add_edge(_node_id(*a), _node_id(*b))
    _ = graph.nodes, graph.edges, graph.adj  # networkx caches these views in the graph's __dict__, as in real files
    path.write_bytes(pickle.dumps(graph, protocol=4))


def _write_points(path: Path) -> None:
    rows = [(0, 40.0, 40.0, 1.5), (1, 41.0, 40.0, 1.5)]  # outside the graph
    for c, r in _cells():
        x, y, z = _point(c, r)
        rows.append((_node_id(c, r), x, -z, y + 1.5))  # mesh frame: habitat (x, y, z) = (X, Z - 1.5, -Y)
    path.write_text("".join(f"{i}\t{x:.6f}\t{y:.6f}\t{z:.6f}\n" for i, x, y, z in rows))


def write_grid_scene(root, scene: str = "big", cols: int = 50, rows: int = 40, dataset: str = "mp3d") -> Path:
    """A scene of ``cols`` x ``rows`` nodes 1 m apart, every neighbour joined (2,000 nodes by default), written
    as ``points.txt`` and ``graph.pkl`` under ``<root>/metadata/<dataset>/<scene>`` (no RIRs, views or episodes):
    the size check of reading a scene. Returns the scene's folder.

    networkx is imported only when a graph file is written (torch depends on it): the reader never needs it."""
    import networkx

    folder = Path(root) / "metadata" / dataset / scene
    folder.mkdir(parents=True, exist_ok=True)
    graph = networkx.Graph()
    lines = []
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            graph.add_node(i, point=(float(c), 0.0, -float(r)))
            lines.append(f"{i}\t{c:.6f}\t{r:.6f}\t1.500000\n")  # mesh frame: habitat (x, y, z) = (X, Z - 1.5, -Y)
            if c:
                graph.add_edge(i, i - 1)
            if r:
                graph.add_edge(i, i - cols)
    _ = graph.nodes, graph.adj  # networkx caches these views in the graph's __dict__, as in real files
    (folder / "points.txt").write_text("".join(lines))
    (folder / "graph.pkl").write_bytes(pickle.dumps(graph))
    return folder


def _rir(rng: np.random.Generator, distance: float) -> np.ndarray:
    """float32 [L, 2]: a direct sound after ``distance`` / c, then a decaying tail; L varies between files."""
    length = int(rng.integers(160, 480))
    t = np.arange(length)
    delay = min(length - 1, int(distance / 343.0 * 16000))
    rir = 0.05 * rng.standard_normal((length, 2)) * np.exp(-t / 60.0)[:, None]
    rir[delay, 0] += 0.8 / (1.0 + distance)
    rir[min(length - 1, delay + 3), 1] += 0.6 / (1.0 + distance)
    return rir.astype(np.float32)


def _write_rirs(folder: Path, sources: list[tuple[int, int]], seed: int) -> None:
    rng = np.random.default_rng(seed)
    for az in (0, 90, 180, 270):
        (folder / str(az)).mkdir(parents=True, exist_ok=True)
        for s in sources:
            for r in _cells():
                distance = math.dist(_point(*r), _point(*s))
                scipy.io.wavfile.write(
                    folder / str(az) / f"{_node_id(*r)}_{_node_id(*s)}.wav", 16000, _rir(rng, distance)
                )


def _write_sounds(sounds: Path) -> None:
    rng = np.random.default_rng(5)
    t = np.arange(16000) / 16000
    for split in ("train", "val", "test"):
        folder = sounds / "semantic_splits" / split
        folder.mkdir(parents=True, exist_ok=True)
        chair = (0.3 * np.sin(2 * np.pi * 440 * t) + 0.05 * rng.standard_normal(16000)).astype(np.float32)
        scipy.io.wavfile.write(folder / "chair.wav", 16000, chair)
        n = int(3.2 * 22050)
        sofa = 0.25 * np.sin(2 * np.pi * 230 * np.arange(n) / 22050) * (1 + 0.5 * np.sin(np.arange(n) / 3000))
        scipy.io.wavfile.write(folder / "sofa.wav", 22050, (sofa * 32767).astype(np.int16))
    folder = sounds / "1s_all_distractor"
    folder.mkdir(parents=True, exist_ok=True)
    scipy.io.wavfile.write(folder / DISTRACTOR, 16000, (0.2 * np.sign(np.sin(2 * np.pi * 900 * t))).astype(np.float32))


@contextlib.contextmanager
def _habitat_observations():
    """A stand-in ``habitat.core.simulator.Observations`` (a dict subclass, as habitat's), importable while pickling
    so the file names habitat's class exactly as the current SoundSpaces writer's does."""
    names = ("habitat", "habitat.core", "habitat.core.simulator")
    saved = {name: sys.modules.get(name) for name in names}
    observations = type("Observations", (dict,), {"__module__": "habitat.core.simulator"})
    for name in names:
        sys.modules[name] = types.ModuleType(name)
    sys.modules["habitat.core.simulator"].Observations = observations
    try:
        yield observations
    finally:
        for name, module in saved.items():
            if module is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = module


def view_colour(node_id: int, angle: int) -> tuple[int, int, int]:
    """The fixture's rgb of every pixel of node ``node_id``'s view at ``angle``."""
    return (node_id, angle // 90, 7)


def _write_observations(path: Path, raw: bool, size: int) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {}
    with _habitat_observations() as observations:
        for c, r in _cells():
            node = _node_id(c, r)
            for angle in (0, 90, 180, 270):
                rgb = np.empty((size, size, 4 if raw else 3), dtype=np.uint8)
                rgb[..., :3] = view_colour(node, angle)
                if raw:
                    rgb[..., 3] = 255
                    depth = np.full((size, size), (node + 1) / 20 * 10.0, dtype=np.float32)  # metres
                    data[node, angle] = {"rgb": rgb, "depth": depth}
                else:
                    depth = np.full((size, size, 1), (node + 1) / 20, dtype=np.float32)
                    data[node, angle] = observations(rgb=rgb, depth=depth)
        path.write_bytes(pickle.dumps(data, protocol=4))


def _quaternion(angle: int) -> list[float]:
    half = math.radians(angle) / 2
    return [0.0, math.sin(half), 0.0, math.cos(half)]


def _episodes(scene: str, split: str, first_id: int) -> list[dict]:
    out = []
    objects = SCENES[scene]
    for k, (start, angle) in enumerate(STARTS):
        category = ("chair", "sofa")[k % 2]
        goal = objects[category]
        view_points = _view_points(goal)
        hops = _hops(start)
        moves = min(hops[v] for v in view_points)
        episode = {
            "episode_id": str(first_id + k),
            "scene_id": f"{scene}/{scene}.glb",
            "start_position": list(_point(*start)),
            "start_rotation": _quaternion(angle),
            "info": {"geodesic_distance": float(moves), "num_action": moves},
            "goals": [
                {
                    "position": list(_point(*goal)),
                    "radius": 1e-5,
                    "object_id": 10 + k % 2,
                    "object_name": f"{category}_{10 + k % 2}",
                    "object_category": category,
                    "room_id": 0,
                    "room_name": "living room",
                    "view_points": [list(_point(*v)) for v in view_points],
                }
            ],
            "object_category": category,
            "sound_id": f"{split}/{category}.wav",
            "offset": 0,
            "duration": 3 + k,
        }
        if split == "val" and k == 1:
            episode["distractor_sound_id"] = DISTRACTOR
            episode["distractor_position_index"] = _node_id(*objects["chair"])
        out.append(episode)
    return out[:2] if split == "val" else out


def write_fixture(root, dataset: str = "mp3d") -> Path:
    """Write the fixture root (see the module docstring) under ``root``; returns ``root/data``."""
    data = Path(root) / "data"
    for index, scene in enumerate(SCENES):
        metadata = data / "metadata" / dataset / scene
        metadata.mkdir(parents=True, exist_ok=True)
        _write_points(metadata / "points.txt")
        _write_graph(metadata / "graph.pkl")
        _write_rirs(data / "binaural_rirs" / dataset / scene, list(SCENES[scene].values()), seed=index)
        (data / "scene_datasets" / dataset / scene).mkdir(parents=True, exist_ok=True)
        raw = scene == "scene_a"
        _write_observations(data / "scene_observations" / dataset / f"{scene}.pkl", raw=raw, size=128 if raw else 64)
    _write_sounds(data / "sounds")
    for split in ("train", "val", "test"):
        folder = data / "datasets" / "semantic_audionav" / dataset / "v1" / split
        _write_json_gz(folder / f"{split}.json.gz", {"episodes": []})
        for index, scene in enumerate(SCENES):
            _write_json_gz(folder / "content" / f"{scene}.json.gz", {"episodes": _episodes(scene, split, 10 * index)})
    return data
