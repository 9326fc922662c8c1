import pytest
import torch

from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.entries import BeliefQueryEncoder, MemoryEntryEncoder
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.variants import VARIANTS, variant


@pytest.fixture(scope="module")
def gens():
    graph, embeddings = KnowledgeGraph.from_tables(), load_node_embeddings()
    return (
        GraphEncoderNetwork.from_graph(graph, embeddings, scored="all"),
        GraphEncoderNetwork.from_graph(graph, embeddings, scored="objects"),
    )


def inputs(batch=(3,)):
    return dict(
        rgb=torch.randint(0, 256, (*batch, 3, 128, 128), dtype=torch.uint8),
        depth=torch.rand(*batch, 1, 128, 128),
        spectrogram=torch.randn(*batch, 3, 65, 26),
        pose=torch.randn(*batch, 4),
        prev_action=torch.randint(0, 5, batch),
        vision_scores=torch.rand(*batch, 45),
        category=torch.eye(21)[torch.randint(0, 21, batch)],
    )


def test_the_paper_rows_and_table_3_sizes():
    assert set(VARIANTS) == {
        "random",
        "audiogoal",
        "audioobjectgoal",
        "savi",
        "ksaven-gen-b",
        "ksaven-gen-v",
        "ksaven-both-gens",
        "ksaven-both-gens-drr-delta",
        "ksaven",
    }
    assert (variant("ksaven").entry_dim, variant("ksaven").query_dim) == (274, 87)
    assert (variant("savi").entry_dim, variant("savi").query_dim) == (210, 23)
    # the appendix: the "only GEN" and "both GENs" ablations train no DRR head
    assert not any(variant(n).drr_head for n in ("ksaven-gen-b", "ksaven-gen-v", "ksaven-both-gens", "savi"))
    assert variant("ksaven").drr_head and variant("ksaven").delta == 0.5
    assert [n for n, v in VARIANTS.items() if v.category] == ["audioobjectgoal"]
    with pytest.raises(ValueError, match="unknown variant 'k-saven'"):
        variant("k-saven")


@pytest.mark.parametrize("name", [n for n, v in VARIANTS.items() if v.policy != "random"])
def test_entries_and_queries_have_the_variants_sizes(name, gens):
    spec = variant(name)
    entry = MemoryEntryEncoder(spec, gens[0] if spec.gen_v else None)
    assert entry(**inputs()).shape == (3, spec.entry_dim)
    if spec.policy == "smt":
        query = BeliefQueryEncoder(spec, gens[1] if spec.gen_b else None)
        out = query(audio_belief=torch.softmax(torch.randn(3, 21), -1), location=torch.randn(3, 2))
        assert out.shape == (3, spec.query_dim)


def test_entries_read_what_the_variant_needs_and_nothing_else(gens):
    with pytest.raises(ValueError, match="needs GEN\\^v"):
        MemoryEntryEncoder(variant("ksaven"))
    with pytest.raises(ValueError, match="has no GEN\\^b"):
        BeliefQueryEncoder(variant("savi"), gens[1])
    entry = MemoryEntryEncoder(variant("ksaven"), gens[0])
    x = inputs()
    with pytest.raises(ValueError, match="vision_scores"):
        entry(**{**x, "vision_scores": None})
    savi = MemoryEntryEncoder(variant("savi")).eval()
    base = savi(**x)
    # SAVi reads neither the vision scores nor the category
    torch.testing.assert_close(savi(**{**x, "vision_scores": None, "category": None}), base)
    # the entry's layout: [vision 128 | audio 64 | pose 2 | action 16]
    torch.testing.assert_close(base[:, 192:194], x["pose"][:, :2])
    full = MemoryEntryEncoder(variant("ksaven"), gens[0]).eval()
    changed = full(**{**x, "vision_scores": torch.rand(3, 45)})
    assert not torch.allclose(changed[:, 128:192], full(**x)[:, 128:192])
