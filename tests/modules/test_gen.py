import numpy as np
import pytest
import torch

from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.gen import GraphEncoderNetwork

GRAPH = KnowledgeGraph.from_tables()
EMBEDDINGS = load_node_embeddings()


def make(scored="all", graph=GRAPH, seed=0, init="torch"):
    torch.manual_seed(seed)
    return GraphEncoderNetwork.from_graph(graph, EMBEDDINGS, scored=scored, init=init)


@pytest.mark.parametrize("batch", [(), (2,), (2, 4)])
@pytest.mark.parametrize("scored, width", [("all", 45), ("objects", 21)])
def test_shapes(batch, scored, width):
    vertices, pooled = make(scored)(torch.rand(*batch, width))
    assert vertices.shape == (*batch, 45, 64) and pooled.shape == (*batch, 64)
    torch.testing.assert_close(pooled, vertices.mean(-2))


def test_matches_the_layer_rule_written_out():
    gen = make("objects")
    scores = torch.rand(3, 21)
    a = GRAPH.normalized_adjacency()
    x = torch.cat([gen.node_features.expand(3, -1, -1), torch.cat([scores, torch.zeros(3, 24)], -1)[..., None]], -1)
    w0 = torch.cat([gen.embed.weight.T, gen.score[None]], 0)  # [E + 1, F]: the layer-0 matrix W^(0)
    h = torch.relu(a @ x @ w0)
    for layer in gen.layers:
        h = torch.relu(a @ h @ layer.weight.T)
    torch.testing.assert_close(gen(scores)[0], h, rtol=1e-4, atol=1e-5)
    assert gen.node_features.shape == (45, EMBEDDINGS.dim)


def test_gradient_reaches_every_weight():
    gen = make("all")
    _, pooled = gen(torch.rand(5, 45))
    pooled.square().sum().backward()
    for name, p in gen.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


def test_permuting_vertices_permutes_outputs():
    order = np.random.default_rng(1).permutation(45)
    gen, permuted = make("all", GRAPH, seed=3), make("all", GRAPH.permuted(order), seed=3)
    permuted.load_state_dict(
        {**gen.state_dict(), "adjacency": permuted.adjacency, "node_features": permuted.node_features}
    )
    scores = torch.rand(4, 45)
    vertices, pooled = gen(scores)
    p_vertices, p_pooled = permuted(scores[:, order])
    torch.testing.assert_close(p_vertices, vertices[:, order])
    torch.testing.assert_close(p_pooled, pooled)


def test_scores_reach_the_output_and_bad_widths_are_named():
    gen = make("objects")
    a, b = gen(torch.zeros(21))[1], gen(torch.ones(21))[1]
    assert not torch.allclose(a, b)
    with pytest.raises(ValueError, match="expected 21 scores in the last dimension \\(scored='objects'\\)"):
        gen(torch.rand(2, 45))
    with pytest.raises(ValueError, match="node_features must be \\[45, E\\]"):
        GraphEncoderNetwork(GRAPH.normalized_adjacency(), torch.rand(44, 8))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_graph_vector_varies_with_the_scores_several_times_more_under_glorot(seed):
    """A softmax belief over the 21 objects puts a few hundredths on each vertex: under torch's default the score
    moves the pooled vector by about 1% of its size; Kipf's init with the score's row widened moves it several
    times more, and for the vision's multi-label scores more still."""
    generator = torch.Generator().manual_seed(seed)
    beliefs = torch.softmax(3 * torch.randn(512, 21, generator=generator), -1)
    views = torch.rand(512, 45, generator=generator) ** 3

    def variation(gen, scores):
        with torch.no_grad():
            pooled = gen.pooled(scores)
        return float(pooled.std(0).norm() / pooled.mean(0).norm())

    old, new = make("objects", seed=seed), make("objects", seed=seed, init="glorot")
    assert variation(old, beliefs) < 0.02 < 0.04 < variation(new, beliefs)
    assert variation(make("all", seed=seed, init="glorot"), views) > 0.08
    with pytest.raises(ValueError, match="init must be one of \\('torch', 'glorot'\\)"):
        GraphEncoderNetwork.from_graph(GRAPH, EMBEDDINGS, init="xavier")
