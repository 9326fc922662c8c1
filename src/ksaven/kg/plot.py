"""The paper's 2-D pictures of the knowledge graph: ISOMAP of the node embeddings and of the adjacency
rows (its figure "2d_embeddings", a and b), and the graph itself, placed by :mod:`ksaven.kg.layout`.

The ``plot_*`` functions draw with matplotlib's Agg backend (no display needed), write a PNG and return its path;
they import matplotlib only when they draw (:func:`ksaven.plots.pyplot` first, which selects that backend).
Objects and regions are drawn in two colours and labelled with their category names; each label is placed where
it covers no other label and no marker, and vertices drawn on one spot share a label.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ksaven import ontology
from ksaven.kg.embeddings import NodeEmbeddings, load_node_embeddings
from ksaven.kg.graph import AT_LOCATION, LOCATED_NEAR, KnowledgeGraph, relation_of
from ksaven.kg.layout import force_layout, isomap
from ksaven.plots import pyplot, save_figure

OBJECT_COLOR = "tab:orange"
REGION_COLOR = "tab:blue"
EDGE_COLORS = {LOCATED_NEAR: "0.55", AT_LOCATION: "tab:green"}
FIGURE_SIZE = (13.0, 10.5)
MARKER_AREA = 70.0  # points², of a region square; object circles are smaller
DPI = 150
FILE_NAMES = ("kg_embeddings_isomap.png", "kg_adjacency_isomap.png", "kg_graph.png")


def _place_labels(sizes: np.ndarray, anchors: np.ndarray, marker: float, bounds: np.ndarray) -> np.ndarray:
    """float [N, 2]: label centres (display pixels) whose boxes overlap no other label and no marker.

    Greedy: the most crowded vertex first, each label takes the first free spot among above, below, right,
    left and the diagonals of its marker, at growing distance; a spot that leaves ``bounds`` (x0, y0, x1,
    y1) is skipped while another is free.

    Args:
        sizes: [N, 2] label widths and heights (with padding); anchors: [N, 2] marker centres;
        marker: marker half-size.
    """
    n = len(anchors)
    half = sizes / 2 + 1.5
    crowding = (np.linalg.norm(anchors[:, None] - anchors[None], axis=-1) < 4 * half[:, 1:].max()).sum(axis=1)
    directions = np.array([[0, 1], [0, -1], [1, 0], [-1, 0], [1, 1], [-1, 1], [1, -1], [-1, -1]], dtype=float)
    placed = np.zeros(n, dtype=bool)
    centers = anchors.copy()
    for i in np.argsort(-crowding, kind="stable"):
        best = None
        for step in range(60):
            gap = marker + 1.0 + step * half[i, 1]
            candidates = anchors[i] + directions * (half[i] + gap)
            candidates[:2, 0] = anchors[i, 0]
            candidates[2:4, 1] = anchors[i, 1]
            near_label = np.abs(candidates[:, None] - centers[placed][None]) < half[i] + half[placed][None]
            label_hit = near_label.all(-1).any(1)
            marker_hit = (np.abs(candidates[:, None] - anchors[None]) < half[i] + marker).all(-1).any(1)
            inside = ((candidates - half[i] >= bounds[:2]) & (candidates + half[i] <= bounds[2:])).all(-1)
            free = ~label_hit & ~marker_hit
            if (free & inside).any():
                best = candidates[np.argmax(free & inside)]
                break
            if best is None and free.any():
                best = candidates[np.argmax(free)]
        centers[i] = anchors[i] + [0.0, half[i, 1] + marker] if best is None else best
        placed[i] = True
    return centers


def _coincident_groups(points: np.ndarray, radius: float) -> list[list[int]]:
    """Indices of ``points`` [N, 2] grouped so that each group's points lie within ``radius`` of its first."""
    groups: list[list[int]] = []
    for i, point in enumerate(points):
        group = next((g for g in groups if np.linalg.norm(points[g[0]] - point) < radius), None)
        if group is None:
            groups.append([i])
        else:
            group.append(i)
    return groups


def _group_label(vertices) -> str:
    """One label for vertices drawn on one spot: ``toilet (object, region)``, or ``outdoor, stairs``."""
    parts = [ontology.parse_id(v) for v in vertices]
    names = [name.replace("_", " ") for _, name in parts]
    if len(parts) > 1 and len(set(names)) == 1:
        return f"{names[0]} ({', '.join(namespace for namespace, _ in parts)})"
    return ", ".join(names)


def _draw_vertices(ax, vertices, coords: np.ndarray) -> None:
    """Scatter objects and regions in their colours, label each with its category name, add the legend.

    Labels sit next to their markers, placed so none covers another label or marker (with a thin leader
    line when one had to move away). Vertices drawn on the same spot share one label.
    """
    namespaces = np.array([ontology.parse_id(v)[0] for v in vertices])
    colors = np.where(namespaces == ontology.OBJECT_NAMESPACE, OBJECT_COLOR, REGION_COLOR)
    for namespace, color, marker, area in (  # circles over the larger squares: both show where they coincide
        (ontology.REGION_NAMESPACE, REGION_COLOR, "s", MARKER_AREA),
        (ontology.OBJECT_NAMESPACE, OBJECT_COLOR, "o", 0.6 * MARKER_AREA),
    ):
        chosen = namespaces == namespace
        ax.scatter(
            *coords[chosen].T,
            s=area,
            c=color,
            marker=marker,
            edgecolors="white",
            linewidths=0.8,
            zorder=5,
            label=f"{namespace} ({int(chosen.sum())})",
        )
    span = np.ptp(coords, axis=0).max() or 1.0
    ax.set_xlim(coords[:, 0].min() - 0.1 * span, coords[:, 0].max() + 0.1 * span)
    ax.set_ylim(coords[:, 1].min() - 0.06 * span, coords[:, 1].max() + 0.08 * span)
    renderer = ax.figure.canvas.get_renderer()
    marker = np.sqrt(MARKER_AREA) / 2 * ax.figure.dpi / 72
    anchors = ax.transData.transform(coords)
    groups = _coincident_groups(anchors, radius=marker)
    texts = []
    for group in groups:
        edge = colors[group[0]] if len(set(colors[group])) == 1 else "0.3"
        texts.append(
            ax.text(
                *coords[group[0]],
                _group_label([vertices[i] for i in group]),
                fontsize=9,
                ha="center",
                va="center",
                zorder=4,
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec=edge, lw=0.7, alpha=0.9),
            )
        )
    sizes = np.array([[b.width, b.height] for b in (t.get_window_extent(renderer) for t in texts)])
    firsts = [g[0] for g in groups]
    centers = _place_labels(sizes, anchors[firsts], marker, ax.get_window_extent(renderer).extents)
    to_data = ax.transData.inverted()
    for text, center, anchor, size in zip(texts, centers, anchors[firsts], sizes):
        text.set_position(to_data.transform(center))
        if np.any(np.abs(center - anchor) > size / 2 + 2.5 * marker):
            ax.plot(*to_data.transform(np.stack([anchor, center])).T, color="0.45", lw=0.6, zorder=3)
    ax.legend(loc="best", fontsize=10, framealpha=0.9)


def plot_points(vertices, coords: np.ndarray, path: str | Path, title: str, dpi: int = DPI) -> Path:
    """Write a labelled scatter of 2-D vertex coordinates to a PNG and return its path.

    Args:
        vertices: V vertex ids; coords: float [V, 2]; path: the PNG (parent folders are created);
        title: the figure's title; dpi: resolution of the 13 x 10.5 inch figure.

    Examples:
        >>> import tempfile
        >>> out = plot_points(["object:sink", "region:kitchen"], np.eye(2), Path(tempfile.mkdtemp()) / "p.png", "two")
        >>> out.suffix
        '.png'
    """
    plt = pyplot()
    figure, ax = plt.subplots(figsize=FIGURE_SIZE, dpi=dpi)
    _draw_vertices(ax, vertices, np.asarray(coords, dtype=np.float64))
    ax.set_title(title, fontsize=12)
    ax.set_xticks([])
    ax.set_yticks([])
    return save_figure(figure, path, dpi=dpi, bbox_inches="tight")


def plot_embedding_isomap(embeddings: NodeEmbeddings, path: str | Path, n_neighbors: int = 6, dpi: int = DPI) -> Path:
    """ISOMAP of the node embeddings (the paper's figure "2d_embeddings", a), written as a PNG.

    Args:
        embeddings: the vectors [V, D] to scatter, e.g. :func:`~ksaven.kg.embeddings.load_node_embeddings`.
        path: the PNG to write (parent folders are created).
        n_neighbors: ISOMAP's k.
        dpi: resolution; the figure is 13 x 10.5 inches.

    Returns:
        ``path``, as a Path.

    Examples:
        >>> import tempfile
        >>> from ksaven.kg.embeddings import load_node_embeddings
        >>> out = plot_embedding_isomap(load_node_embeddings(), Path(tempfile.mkdtemp()) / "a.png", dpi=40)
        >>> out.read_bytes()[:8]
        b'\\x89PNG\\r\\n\\x1a\\n'
    """
    coords = isomap(embeddings.vectors, n_neighbors=n_neighbors)
    title = f"Node embeddings, ISOMAP (k={n_neighbors}) of {embeddings.dim}-d vectors\n{embeddings.source}"
    return plot_points(embeddings.vertices, coords, path, title, dpi=dpi)


def plot_adjacency_isomap(graph: KnowledgeGraph, path: str | Path, n_neighbors: int = 6, dpi: int = DPI) -> Path:
    """ISOMAP of the rows of the binary adjacency matrix (the paper's figure "2d_embeddings", b), as a PNG.

    Each vertex is its row of A [V, V]: vertices with the same neighbours land together. Vertices with no
    edges (``region:outdoor`` and ``region:stairs`` in the paper's graph) share the zero row.

    Args:
        graph: the knowledge graph, e.g. ``KnowledgeGraph.from_tables()``.
        path: the PNG to write (parent folders are created).
        n_neighbors: ISOMAP's k.
        dpi: resolution; the figure is 13 x 10.5 inches.

    Returns:
        ``path``, as a Path.

    Examples:
        >>> import tempfile
        >>> out = plot_adjacency_isomap(KnowledgeGraph.from_tables(), Path(tempfile.mkdtemp()) / "b.png", dpi=40)
        >>> out.stat().st_size > 0
        True
    """
    coords = isomap(graph.adjacency().numpy(), n_neighbors=n_neighbors)
    title = f"Adjacency rows, ISOMAP (k={n_neighbors}): {graph.num_vertices} vertices, {graph.num_edges} edges"
    return plot_points(graph.vertices, coords, path, title, dpi=dpi)


def plot_graph(graph: KnowledgeGraph, path: str | Path, dpi: int = DPI) -> Path:
    """The knowledge graph drawn with a force layout (:func:`force_layout`), written as a PNG.

    Objects and regions are two colours; ``LocatedNear`` edges (object-object, region-region) are grey and
    ``AtLocation`` edges (object-region) green. Vertices with no edges sit in a row below the rest, named
    in the title.

    Args:
        graph: the knowledge graph, e.g. ``KnowledgeGraph.from_tables()``.
        path: the PNG to write (parent folders are created).
        dpi: resolution; the figure is 13 x 10.5 inches.

    Returns:
        ``path``, as a Path.

    Examples:
        >>> import tempfile
        >>> out = plot_graph(KnowledgeGraph.from_tables(), Path(tempfile.mkdtemp()) / "sub" / "g.png", dpi=40)
        >>> out.name, out.exists()
        ('g.png', True)
    """
    plt = pyplot()
    from matplotlib.collections import LineCollection

    coords = force_layout(graph.weights)
    figure, ax = plt.subplots(figsize=FIGURE_SIZE, dpi=dpi)
    index = {v: i for i, v in enumerate(graph.vertices)}
    edges = graph.edges()
    for relation, color in EDGE_COLORS.items():
        segments = [coords[[index[u], index[v]]] for u, v, _ in edges if relation_of(u, v) == relation]
        ax.add_collection(LineCollection(segments, colors=color, linewidths=0.6, alpha=0.4, zorder=1))
        ax.plot([], [], color=color, lw=1.5, label=f"{relation} edge ({len(segments)})")
    _draw_vertices(ax, graph.vertices, coords)
    isolated = [ontology.parse_id(graph.vertices[i])[1] for i in np.nonzero(graph.weights.sum(axis=1) == 0)[0]]
    note = f"; no edges, bottom row: {', '.join(isolated)}" if isolated else ""
    ax.set_title(
        f"Knowledge graph: {graph.num_vertices} vertices, {graph.num_edges} edges (force layout{note})", fontsize=12
    )
    ax.set_xticks([])
    ax.set_yticks([])
    return save_figure(figure, path, dpi=dpi, bbox_inches="tight")


def plot_all(
    graph: KnowledgeGraph | None, embeddings: NodeEmbeddings | None, out_dir: str | Path, dpi: int = DPI
) -> list[Path]:
    """Write the three figures into ``out_dir``: ``kg_embeddings_isomap.png``, ``kg_adjacency_isomap.png``
    and ``kg_graph.png``.

    Args:
        graph: the knowledge graph; ``None`` is the paper's, ``KnowledgeGraph.from_tables()``.
        embeddings: the node embeddings; ``None`` is the shipped table, ``load_node_embeddings()``. Rows are
            taken in ``graph.vertices`` order.
        out_dir: the folder to write into (created if missing).
        dpi: resolution of the 13 x 10.5 inch figures.

    Returns:
        The three paths, in that order.

    Examples:
        >>> import tempfile
        >>> [p.name for p in plot_all(None, None, tempfile.mkdtemp(), dpi=40)]
        ['kg_embeddings_isomap.png', 'kg_adjacency_isomap.png', 'kg_graph.png']
    """
    graph = KnowledgeGraph.from_tables() if graph is None else graph
    embeddings = load_node_embeddings() if embeddings is None else embeddings
    ordered = NodeEmbeddings(graph.vertices, embeddings.for_vertices(graph.vertices), source=embeddings.source)
    out = Path(out_dir)
    return [
        plot_embedding_isomap(ordered, out / FILE_NAMES[0], dpi=dpi),
        plot_adjacency_isomap(graph, out / FILE_NAMES[1], dpi=dpi),
        plot_graph(graph, out / FILE_NAMES[2], dpi=dpi),
    ]
