"""Placing the knowledge graph's vertices in the plane: classical MDS, ISOMAP and a force layout, pure numpy and
scipy (no drawing), for the pictures of :mod:`ksaven.kg.plot`.

:func:`force_layout` is written here rather than taken from networkx's ``spring_layout`` because it starts from
the ISOMAP of the adjacency rows (so the same graph always gets the same picture, with no random start) and sets
the vertices with no edges in a row of their own.

Examples:
    >>> import numpy as np
    >>> from ksaven.kg import KnowledgeGraph
    >>> from ksaven.kg.embeddings import load_node_embeddings
    >>> isomap(load_node_embeddings().vectors).shape
    (45, 2)
    >>> coords = isomap(KnowledgeGraph.from_tables().adjacency().numpy(), n_neighbors=6)
    >>> coords.shape, bool(np.isfinite(coords).all())
    ((45, 2), True)
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, shortest_path


def classical_mds(distances: np.ndarray, dim: int = 2) -> np.ndarray:
    """Classical (Torgerson) multidimensional scaling.

    Double-centres the squared distances, B = -1/2 J D² J with J = I - 11ᵀ/N, and returns the top ``dim``
    eigenvectors of B scaled by the square roots of their eigenvalues (negative eigenvalues count as 0).
    Each axis's sign is fixed so that its largest-magnitude coordinate is positive.

    Args:
        distances: float [N, N], symmetric, finite, zero diagonal.
        dim: the output dimension.

    Returns:
        float64 [N, dim], centred at the origin; pairwise distances match ``distances`` when the points are
        Euclidean in ``dim`` dimensions.

    Examples:
        >>> points = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
        >>> d = np.linalg.norm(points[:, None] - points[None], axis=-1)
        >>> y = classical_mds(d)
        >>> y.shape, np.allclose(np.linalg.norm(y[:, None] - y[None], axis=-1), d)
        ((3, 2), True)
    """
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise ValueError(f"distances have shape {d.shape}, expected a square [N, N] matrix")
    if not np.all(np.isfinite(d)):
        raise ValueError("distances must be finite (join disconnected parts before scaling)")
    if not np.allclose(d, d.T):
        raise ValueError("distances must be symmetric")
    if not 1 <= dim <= d.shape[0]:
        raise ValueError(f"dim={dim} must be between 1 and the number of points, {d.shape[0]}")
    n = d.shape[0]
    centering = np.eye(n) - np.full((n, n), 1.0 / n)
    b = -0.5 * centering @ (d**2) @ centering
    eigenvalues, eigenvectors = np.linalg.eigh((b + b.T) / 2)
    top = np.argsort(eigenvalues)[::-1][:dim]
    coords = eigenvectors[:, top] * np.sqrt(np.clip(eigenvalues[top], 0.0, None))
    signs = np.sign(coords[np.abs(coords).argmax(axis=0), np.arange(dim)])
    return coords * np.where(signs == 0, 1.0, signs)


def knn_graph(features: np.ndarray, n_neighbors: int) -> np.ndarray:
    """float64 [N, N]: the symmetric k-nearest-neighbour graph, Euclidean edge lengths, inf for no edge.

    If the graph has several components, they are joined one edge at a time by the closest pair of points
    between the first component and any other (so the graph is always connected, with no inf geodesics).
    Coincident points are joined by an edge of length 1e-9 × the largest distance (0 would read as no edge).

    Args:
        features: float [N, D].
        n_neighbors: k; more than N - 1 means every other point.

    Examples:
        >>> two_pairs = np.array([[0.0], [1.0], [10.0], [11.0]])
        >>> knn_graph(two_pairs, n_neighbors=1)
        array([[inf,  1., inf, inf],
               [ 1., inf,  9., inf],
               [inf,  9., inf,  1.],
               [inf, inf,  1., inf]])
    """
    x = np.asarray(features, dtype=np.float64)
    n = x.shape[0]
    distances = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    distances = np.maximum(distances, 1e-9 * max(distances.max(), 1.0))
    np.fill_diagonal(distances, np.inf)
    k = min(n_neighbors, n - 1)
    nearest = np.argsort(distances, axis=1, kind="stable")[:, :k]
    graph = np.full((n, n), np.inf)
    rows = np.repeat(np.arange(n), k)
    graph[rows, nearest.ravel()] = distances[rows, nearest.ravel()]
    graph = np.minimum(graph, graph.T)
    while True:
        count, labels = connected_components(np.isfinite(graph), directed=False)
        if count == 1:
            return graph
        inside, outside = labels == labels[0], labels != labels[0]
        between = np.where(inside[:, None] & outside[None, :], distances, np.inf)
        i, j = np.unravel_index(np.argmin(between), between.shape)
        graph[i, j] = graph[j, i] = distances[i, j]


def isomap(features: np.ndarray, n_neighbors: int = 6, dim: int = 2) -> np.ndarray:
    """ISOMAP (Tenenbaum et al., 2000): classical MDS of geodesic distances on a k-nearest-neighbour graph.

    The graph joins each point to its ``n_neighbors`` nearest (Euclidean) and is made symmetric. A
    disconnected graph is joined by the closest pair between components, one edge at a time, so every
    geodesic is finite (see :func:`knn_graph`); the output never holds inf or NaN.

    Args:
        features: float [N, D], one row per point (node embeddings, adjacency rows).
        n_neighbors: k; more than N - 1 means every other point.
        dim: the output dimension.

    Returns:
        float64 [N, dim].

    Examples:
        >>> t = np.linspace(0, 3 * np.pi, 40)
        >>> spiral = np.stack([t * np.cos(t), t * np.sin(t)], axis=1)
        >>> line = isomap(spiral, n_neighbors=2, dim=1)[:, 0]
        >>> line.shape, bool(np.all(np.diff(line) > 0) or np.all(np.diff(line) < 0))
        ((40,), True)
    """
    x = np.asarray(features, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ValueError(f"features have shape {x.shape}, expected [N, D] with N >= 2")
    if not np.all(np.isfinite(x)):
        raise ValueError("features must be finite")
    if n_neighbors < 1:
        raise ValueError(f"n_neighbors={n_neighbors} must be at least 1")
    graph = knn_graph(x, n_neighbors)
    rows, cols = np.nonzero(np.isfinite(graph))
    edges = csr_matrix((graph[rows, cols], (rows, cols)), shape=graph.shape)  # sparse keeps tiny edges
    geodesics = shortest_path(edges, method="D", directed=False)
    return classical_mds(geodesics, dim=dim)


def force_layout(weights: np.ndarray, iterations: int = 500) -> np.ndarray:
    """float64 [N, 2]: a deterministic Fruchterman-Reingold layout of a graph, in [0, 1] x [-0.1, 1].

    The vertices with edges start from the ISOMAP of their adjacency rows and take ``iterations`` cooling
    steps of spring attraction along edges, repulsion between all pairs and a weak pull to the centre;
    they fill the unit square. Vertices with no edges are set in a row below it, at y = -0.1.

    Args:
        weights: float [N, N], symmetric, non-zero where there is an edge.

    Examples:
        >>> from ksaven.kg import KnowledgeGraph
        >>> graph = KnowledgeGraph.from_tables()
        >>> layout = force_layout(graph.weights)
        >>> layout.shape, layout[graph.index("region:stairs"), 1]
        ((45, 2), np.float64(-0.1))
    """
    adjacency = (np.asarray(weights) > 0).astype(np.float64)
    linked = adjacency.sum(axis=1) > 0
    layout = np.zeros((adjacency.shape[0], 2))
    isolated = np.nonzero(~linked)[0]
    layout[isolated] = np.stack(
        [np.linspace(0.0, 0.15 * (len(isolated) - 1), len(isolated)), np.full(len(isolated), -0.1)], axis=1
    )
    a = adjacency[np.ix_(linked, linked)]
    n = a.shape[0]
    if n < 3:
        layout[linked] = np.stack([np.linspace(0.0, 1.0, n), np.full(n, 0.5)], axis=1)
        return layout
    pos = isomap(a, n_neighbors=6)
    pos = pos / max(np.abs(pos).max(), 1e-9) * 0.5
    turn = np.arange(n) * 2.399963  # golden angle: vertices with equal rows start apart, not on one spot
    pos += 1e-3 * np.stack([np.cos(turn), np.sin(turn)], axis=1)
    k = np.sqrt(1.0 / n)
    for step in range(iterations):
        delta = pos[:, None, :] - pos[None, :, :]
        dist = np.maximum(np.linalg.norm(delta, axis=-1), 1e-3)
        force = k**2 / dist - a * dist**2 / k
        np.fill_diagonal(force, 0.0)
        move = (delta / dist[..., None] * force[..., None]).sum(axis=1) - 0.3 * k * pos
        length = np.maximum(np.linalg.norm(move, axis=-1, keepdims=True), 1e-9)
        pos = pos + move / length * np.minimum(length, 0.05 * (1.0 - step / iterations) + 1e-4)
    pos -= pos.min(axis=0)
    layout[linked] = pos / max(pos.max(), 1e-9)
    return layout
