import numpy as np
import pytest
import torch

from ksaven import ontology
from ksaven.kg import KnowledgeGraph, normalize_adjacency


def test_the_papers_graph_is_the_symmetrised_union_of_the_tables():
    graph = KnowledgeGraph.from_tables()
    t = ontology.knowledge_tables()
    o, r = ontology.object_id, ontology.region_id
    expected = set()
    for a, bs in t.object_objects.items():
        expected |= {frozenset((o(a), o(b))) for b in bs}
    for a, bs in t.object_regions.items():
        expected |= {frozenset((o(a), r(b))) for b in bs}
    for a, bs in t.region_objects.items():
        expected |= {frozenset((r(a), o(b))) for b in bs}
    for a, bs in t.region_regions.items():
        expected |= {frozenset((r(a), r(b))) for b in bs}
    assert graph.edge_set() == expected and graph.num_edges == len(expected) == 344
    assert graph.vertices == ontology.VERTEX_IDS and graph.num_vertices == 45
    assert graph.neighbors("region:outdoor") == [] and graph.neighbors("region:stairs") == []
    # the region table lists 80 of its 92 pairs one way only; the graph has each of them both ways
    assert "region:closet" in graph.neighbors("region:bathroom")
    assert "object:toilet" in graph.neighbors("region:toilet")


def test_normalized_adjacency():
    graph = KnowledgeGraph.from_tables()
    a = graph.adjacency()
    norm = graph.normalized_adjacency()
    degree = a.sum(1) + 1
    expected = (a + torch.eye(45)) / torch.sqrt(degree[:, None] * degree[None, :])
    torch.testing.assert_close(norm, expected)
    assert torch.allclose(norm, norm.T)
    i = graph.index("region:outdoor")
    assert norm[i, i] == 1.0 and norm[i].sum() == 1.0  # only its self-loop
    torch.testing.assert_close(normalize_adjacency(torch.zeros(3, 3)), torch.eye(3))


def test_permuting_vertices_permutes_the_matrices():
    graph = KnowledgeGraph.from_tables()
    order = np.random.default_rng(0).permutation(45)
    permuted = graph.permuted(order)
    torch.testing.assert_close(permuted.normalized_adjacency(), graph.normalized_adjacency()[order][:, order])
    assert permuted.edge_set() == graph.edge_set()


def test_bad_graphs_are_refused():
    with pytest.raises(ValueError, match="symmetric"):
        KnowledgeGraph(("object:chair", "object:table"), np.array([[0, 1], [0, 0]]))
    with pytest.raises(ValueError, match="self-loop"):
        KnowledgeGraph.from_edges([("object:chair", "object:chair", 1.0)])
    with pytest.raises(ValueError, match="names a vertex not in the graph"):
        KnowledgeGraph.from_edges([("object:chair", "object:piano", 1.0)])
    with pytest.raises(ValueError, match="is not in the graph"):
        KnowledgeGraph.from_tables().index("object:piano")
