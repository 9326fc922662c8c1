"""``KnowledgeGraph``: the scene prior as an undirected weighted graph over 45 namespaced vertices.

Vertices are ``ontology.VERTEX_IDS``: the 21 objects then the 24 regions (``object:toilet`` and
``region:toilet`` are different vertices). Edges are of three kinds, named by ConceptNet relations:
object-object and region-region are ``LocatedNear``, object-region is ``AtLocation``.

:meth:`KnowledgeGraph.from_tables` is the paper's graph: the symmetrised union of its appendix tables
(344 undirected edges; ``outdoor`` and ``stairs`` are in no table and keep only their self-loops in Ã).
The GENs use :meth:`KnowledgeGraph.normalized_adjacency`, Ã = D̃^-1/2 (A + I) D̃^-1/2 (Kipf and Welling).

Examples:
    >>> from ksaven.kg import KnowledgeGraph
    >>> graph = KnowledgeGraph.from_tables()
    >>> graph.num_vertices, graph.num_edges
    (45, 344)
    >>> graph.normalized_adjacency().shape
    torch.Size([45, 45])
    >>> graph.neighbors("object:gym_equipment")
    ['object:chair', 'object:picture', 'region:workout/gym/exercise']
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from ksaven import ontology

LOCATED_NEAR = "LocatedNear"
AT_LOCATION = "AtLocation"
USED_FOR = "UsedFor"


def normalize_adjacency(adjacency: torch.Tensor) -> torch.Tensor:
    """Ã = D̃^-1/2 (A + I) D̃^-1/2 for a symmetric adjacency [V, V] (weights are used as given)."""
    a = adjacency + torch.eye(adjacency.shape[-1], dtype=adjacency.dtype, device=adjacency.device)
    d = a.sum(-1).rsqrt()
    return d[:, None] * a * d[None, :]


def relation_of(u: str, v: str) -> str:
    """The ConceptNet relation of an edge between two vertex ids."""
    kinds = {ontology.parse_id(u)[0], ontology.parse_id(v)[0]}
    return AT_LOCATION if len(kinds) == 2 else LOCATED_NEAR


@dataclasses.dataclass(frozen=True, eq=False)
class KnowledgeGraph:
    """An undirected graph with edge weights.

    Attributes:
        vertices: the vertex ids, in the order of the matrices' rows.
        weights: float32 [V, V], symmetric, 0 where there is no edge and on the diagonal.
    """

    vertices: tuple[str, ...]
    weights: np.ndarray

    def __post_init__(self):
        w = np.asarray(self.weights, dtype=np.float32)
        if w.shape != (len(self.vertices), len(self.vertices)):
            raise ValueError(f"weights have shape {w.shape}, expected ({len(self.vertices)}, {len(self.vertices)})")
        if not np.allclose(w, w.T):
            raise ValueError("weights must be symmetric: the knowledge graph is undirected")
        if np.any(np.diag(w) != 0) or np.any(w < 0):
            raise ValueError("weights must be non-negative with a zero diagonal (self-loops come from Ã's + I)")
        for v in self.vertices:
            ontology.parse_id(v)
        object.__setattr__(self, "weights", w)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_edges(cls, edges, vertices=ontology.VERTEX_IDS) -> KnowledgeGraph:
        """A graph from ``(u, v, weight)`` triples of vertex ids (an edge listed twice keeps its larger weight)."""
        index = {v: i for i, v in enumerate(vertices)}
        weights = np.zeros((len(vertices), len(vertices)), dtype=np.float32)
        for u, v, w in edges:
            if u not in index or v not in index:
                raise ValueError(f"edge ({u!r}, {v!r}) names a vertex not in the graph")
            if u == v:
                raise ValueError(f"self-loop on {u!r}: the graph has none (Ã adds them)")
            i, j = index[u], index[v]
            weights[i, j] = weights[j, i] = max(weights[i, j], float(w))
        return cls(tuple(vertices), weights)

    @classmethod
    def from_tables(cls, tables: ontology.KnowledgeTables | None = None) -> KnowledgeGraph:
        """The paper's graph: the symmetrised union of the four table relations, every weight 1."""
        t = ontology.knowledge_tables() if tables is None else tables
        o, r = ontology.object_id, ontology.region_id
        edges = [(o(a), o(b), 1.0) for a, bs in t.object_objects.items() for b in bs]
        edges += [(o(a), r(b), 1.0) for a, bs in t.object_regions.items() for b in bs]
        edges += [(o(b), r(a), 1.0) for a, bs in t.region_objects.items() for b in bs]
        edges += [(r(a), r(b), 1.0) for a, bs in t.region_regions.items() for b in bs]
        return cls.from_edges(edges)

    # ------------------------------------------------------------------ views
    @property
    def num_vertices(self) -> int:
        return len(self.vertices)

    @property
    def num_edges(self) -> int:
        return int(np.count_nonzero(np.triu(self.weights, 1)))

    def index(self, vertex: str) -> int:
        try:
            return self.vertices.index(vertex)
        except ValueError:
            raise ValueError(f"vertex {vertex!r} is not in the graph") from None

    def edges(self) -> list[tuple[str, str, float]]:
        """``(u, v, weight)`` with u before v in vertex order."""
        rows, cols = np.nonzero(np.triu(self.weights, 1))
        return [(self.vertices[i], self.vertices[j], float(self.weights[i, j])) for i, j in zip(rows, cols)]

    def edge_set(self) -> set[frozenset[str]]:
        return {frozenset((u, v)) for u, v, _ in self.edges()}

    def neighbors(self, vertex: str) -> list[str]:
        i = self.index(vertex)
        return sorted(self.vertices[j] for j in np.nonzero(self.weights[i])[0])

    def adjacency(self, weighted: bool = False) -> torch.Tensor:
        """float32 [V, V]: A, binary unless ``weighted``."""
        a = torch.from_numpy(self.weights.copy())
        return a if weighted else (a > 0).to(torch.float32)

    def normalized_adjacency(self, weighted: bool = False) -> torch.Tensor:
        """float32 [V, V]: Ã = D̃^-1/2 (A + I) D̃^-1/2, with the binary A unless ``weighted``."""
        return normalize_adjacency(self.adjacency(weighted))

    def permuted(self, order) -> KnowledgeGraph:
        """The same graph with its vertices in ``order`` (a permutation of indices)."""
        order = np.asarray(order)
        return KnowledgeGraph(tuple(self.vertices[i] for i in order), self.weights[np.ix_(order, order)])

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, KnowledgeGraph)
            and self.vertices == other.vertices
            and np.array_equal(self.weights, other.weights)
        )

    def __repr__(self) -> str:
        return f"KnowledgeGraph({self.num_vertices} vertices, {self.num_edges} edges)"


def edge_precision_recall(found: KnowledgeGraph, reference: KnowledgeGraph) -> tuple[float, float]:
    """Precision and recall of ``found``'s edges against ``reference``'s (weights ignored)."""
    a, b = found.edge_set(), reference.edge_set()
    precision = len(a & b) / len(a) if a else 0.0
    recall = len(a & b) / len(b) if b else 0.0
    return precision, recall
