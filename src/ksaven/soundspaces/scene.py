"""``SoundSpacesScene``: one SoundSpaces scene with the surface the task and the sensors read from a ksaven house.

That surface is ``house_id``, ``nav`` (a :class:`~ksaven.world.navigation.NavGraph`: ``num_nodes``, ``neighbors``
[N, 4], ``positions`` [N, 2] in metres, ``distance_to``, ``cost_to_go``) and ``objects[i].center``. For a scene,
``nav`` is :class:`SoundSpacesGraph`, whose distances are hops on ``graph.pkl``'s edges times SoundSpaces'
``GRID_SIZE`` of 1 m (its ``geodesic_distance``) and whose moves are the forward neighbours of
:mod:`ksaven.soundspaces.metadata`; ``objects[k]`` is the sound source standing at node ``k`` (SoundSpaces sounds
the goal from its node ``goals[0].position``; an episode's ``goal_object`` is that node). The views are read from
``scene_observations/{scene}.pkl`` when first asked for.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ksaven.soundspaces.layout import Layout
from ksaven.soundspaces.metadata import SceneGraph, read_graph, to_plane
from ksaven.soundspaces.observations import SceneViews, read_views
from ksaven.world.navigation import NavGraph

GRID_SIZE = 1.0  # metres per graph hop (SoundSpaces' GRID_SIZE)
EAR_HEIGHT = 1.5  # metres above the node: points.txt's rows are at ear height


class SoundSpacesGraph(NavGraph):
    """A :class:`NavGraph` over a SoundSpaces scene graph (see the module docstring).

    Args:
        graph: the scene graph read from ``points.txt`` and ``graph.pkl``.
    """

    def __init__(self, graph: SceneGraph):  # the grid constructor does not apply: nodes come from the graph
        self.graph = graph
        self.neighbors = graph.neighbors
        self.positions = to_plane(graph.points).astype(np.float32)
        self.cells = np.zeros((len(graph.node_ids), 2), dtype=np.int64)  # no grid cells; kept for NavGraph's shape

    @property
    def num_nodes(self) -> int:
        return len(self.graph.node_ids)

    @functools.cached_property
    def _graph_adjacency(self) -> csr_matrix:
        a, b = self.graph.edges.T
        n = self.num_nodes
        return csr_matrix((np.ones(2 * len(a)), (np.r_[a, b], np.r_[b, a])), shape=(n, n))

    def adjacency(self) -> csr_matrix:
        """Symmetric adjacency of ``graph.pkl``'s edges (SoundSpaces' geodesics walk them all)."""
        return self._graph_adjacency

    def distance_to(self, goal_nodes: np.ndarray) -> np.ndarray:
        """float32 [N]: hops times ``GRID_SIZE`` from every node to the nearest of ``goal_nodes`` (inf if none)."""
        goals = np.unique(np.asarray(goal_nodes, dtype=np.int64))
        hops = dijkstra(self._graph_adjacency, directed=False, indices=goals, unweighted=True, min_only=True)
        return (hops * GRID_SIZE).astype(np.float32)


@dataclasses.dataclass(frozen=True)
class SoundSource:
    """The sound source at a node: ``center`` (x, y, z) in ksaven's frame, z up, at ear height above the node."""

    node: int
    center: tuple[float, float, float]


class _SourcesAtNodes:
    """``objects[k]``: the :class:`SoundSource` at node ``k`` (a sequence of ``num_nodes`` sources)."""

    def __init__(self, positions: np.ndarray, height: float):
        self._positions, self._height = positions, height

    def __len__(self) -> int:
        return len(self._positions)

    def __getitem__(self, k: int) -> SoundSource:
        x, y = self._positions[int(k)]
        return SoundSource(int(k), (float(x), float(y), self._height))


class SoundSpacesScene:
    """One scene of a SoundSpaces root (see the module docstring); metadata read on construction, views lazily.

    Args:
        layout: the root's paths.
        scene: the scene's name (its metadata folder).
    """

    def __init__(self, layout: Layout, scene: str):
        self.layout, self.house_id = layout, scene
        self.graph = read_graph(layout.points_file(scene), layout.graph_file(scene), layout.dataset)
        self.nav = SoundSpacesGraph(self.graph)
        self.objects = _SourcesAtNodes(self.nav.positions, EAR_HEIGHT)
        self._views: SceneViews | None = None

    def __repr__(self) -> str:
        return f"SoundSpacesScene({self.house_id!r}, {self.nav.num_nodes} nodes)"

    @property
    def node_ids(self) -> np.ndarray:
        """int64 [N]: the SoundSpaces node id of each node (RIR file names and observation keys use them)."""
        return self.graph.node_ids

    @functools.cached_property
    def content_hash(self) -> str:
        """sha256 naming the scene's observation file (its absolute path, size and modification time), what tables
        computed from its views are keyed by: a rewritten file is never served another's."""
        path = self.layout.observations_file(self.house_id).resolve()
        stat = path.stat() if path.exists() else None
        ident = f"{path}|{stat.st_size}|{stat.st_mtime_ns}" if stat else f"{path}|missing"
        return hashlib.sha256(ident.encode()).hexdigest()

    def views(self) -> SceneViews:
        """The scene's cached observations, read from ``scene_observations/{scene}.pkl`` on first use."""
        if self._views is None:
            self._views = read_views(self.layout.observations_file(self.house_id), self.graph.node_ids)
        return self._views
