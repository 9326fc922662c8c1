"""2-D pictures of the knowledge graph: classical MDS, ISOMAP, the force layout and the PNG writers."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

from ksaven.kg import KnowledgeGraph, plot
from ksaven.kg.embeddings import NodeEmbeddings, load_node_embeddings
from ksaven.kg.layout import classical_mds, force_layout, isomap, knn_graph

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def graph() -> KnowledgeGraph:
    return KnowledgeGraph.from_tables()


def pairwise(points: np.ndarray) -> np.ndarray:
    return np.linalg.norm(points[:, None] - points[None], axis=-1)


def assert_png(path) -> None:
    assert path.exists() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == PNG_SIGNATURE


def test_docstring_examples():
    result = doctest.testmod(plot, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_classical_mds_recovers_points_up_to_rotation(dim):
    rng = np.random.default_rng(dim)
    points = rng.normal(size=(12, dim)) @ rng.normal(size=(dim, 5))  # a dim-flat in 5-d
    coords = classical_mds(pairwise(points), dim=dim)
    assert coords.shape == (12, dim)
    np.testing.assert_allclose(pairwise(coords), pairwise(points), atol=1e-8)
    np.testing.assert_allclose(coords.mean(axis=0), 0.0, atol=1e-9)


def test_classical_mds_of_a_line_is_the_line():
    t = np.array([0.0, 1.0, 3.0, 7.0])
    coords = classical_mds(np.abs(t[:, None] - t[None]), dim=1)[:, 0]
    np.testing.assert_allclose(np.abs(coords - coords[0]), t, atol=1e-9)


def test_classical_mds_rejects_bad_distances():
    with pytest.raises(ValueError, match="square"):
        classical_mds(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        classical_mds(np.array([[0.0, np.inf], [np.inf, 0.0]]))
    with pytest.raises(ValueError, match="symmetric"):
        classical_mds(np.array([[0.0, 1.0], [2.0, 0.0]]))


def test_isomap_unrolls_a_curve_to_its_arc_length():
    t = np.linspace(0.0, np.pi, 30)
    arc = np.stack([np.cos(t), np.sin(t)], axis=1)  # a half circle: its geodesics are arc lengths
    line = isomap(arc, n_neighbors=1, dim=1)[:, 0]  # 1-NN pieces, joined at their closest pairs
    np.testing.assert_allclose(np.abs(line - line[0]), t * np.linalg.norm(arc[1] - arc[0]) / t[1], rtol=1e-6)


def test_isomap_joins_disconnected_clusters():
    rng = np.random.default_rng(0)
    clusters = np.concatenate([rng.normal(size=(5, 3)), rng.normal(size=(5, 3)) + 100, rng.normal(size=(5, 3)) - 100])
    graph = knn_graph(clusters, n_neighbors=3)
    cluster = np.repeat(np.arange(3), 5)
    bridges = np.triu(np.isfinite(graph), 1) & (cluster[:, None] != cluster[None])
    assert bridges.sum() == 2  # three 3-NN components, joined by two closest pairs
    coords = isomap(clusters, n_neighbors=3)
    assert coords.shape == (15, 2) and np.isfinite(coords).all()
    assert pairwise(coords)[0, 5] > 50  # the clusters stay apart


def test_isomap_on_the_shipped_embeddings_and_the_adjacency_rows(graph):
    vectors = load_node_embeddings().vectors
    for features in (vectors, graph.adjacency().numpy()):
        coords = isomap(features, n_neighbors=6)
        assert coords.shape == (45, 2) and np.isfinite(coords).all()
        assert np.ptp(coords, axis=0).min() > 0


def test_isomap_handles_duplicates_and_large_k():
    points = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    coords = isomap(points, n_neighbors=10)
    assert coords.shape == (4, 2) and np.isfinite(coords).all()
    assert np.allclose(coords[0], coords[1], atol=1e-6)


def test_force_layout_separates_vertices_and_sets_isolated_ones_apart(graph):
    layout = force_layout(graph.weights)
    assert layout.shape == (45, 2) and np.isfinite(layout).all()
    isolated = [graph.index("region:outdoor"), graph.index("region:stairs")]
    assert np.all(layout[isolated, 1] < 0) and np.all(np.delete(layout, isolated, axis=0) >= 0)
    distances = pairwise(layout) + np.eye(45)
    assert distances.min() > 0.01  # no two vertices on one spot
    np.testing.assert_array_equal(layout, force_layout(graph.weights))  # deterministic


def test_each_plot_writes_a_png(graph, tmp_path):
    table = load_node_embeddings()
    assert_png(plot.plot_embedding_isomap(table, tmp_path / "a" / "emb.png", dpi=60))
    assert_png(plot.plot_adjacency_isomap(graph, tmp_path / "adj.png", dpi=60))
    path = plot.plot_graph(graph, tmp_path / "b" / "c" / "graph.png", dpi=60)
    assert path == tmp_path / "b" / "c" / "graph.png"
    assert_png(path)


def test_plot_all_writes_the_three_figures_at_full_size(graph, tmp_path):
    table = load_node_embeddings()
    shuffled = NodeEmbeddings(table.vertices[::-1], table.vectors[::-1], source="reversed")
    paths = plot.plot_all(graph, shuffled, tmp_path / "figures")
    assert [p.name for p in paths] == ["kg_embeddings_isomap.png", "kg_adjacency_isomap.png", "kg_graph.png"]
    for path in paths:
        assert_png(path)
        width, height = np.frombuffer(path.read_bytes()[16:24], dtype=">u4")
        assert width >= 1500 and height >= 1200  # 13 x 10.5 inches at 150 dpi, less the trimmed margins


def test_plot_all_names_a_vertex_the_embeddings_lack(graph, tmp_path):
    partial = NodeEmbeddings(("object:chair",), np.ones((1, 3)), source="partial")
    with pytest.raises(ValueError, match="object:table"):
        plot.plot_all(graph, partial, tmp_path)
