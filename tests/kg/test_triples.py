import numpy as np
import pytest

from ksaven.kg import KnowledgeGraph
from ksaven.kg.builder import build_graph, counts_from_houses
from ksaven.kg.triples import Triple, graph_from_triples, graph_triples, read_triples, write_triples
from ksaven.world import World


@pytest.mark.parametrize("suffix", [".csv", ".jsonl"])
def test_triples_round_trip(tmp_path, suffix):
    houses = World(num_houses=12, cache_dir=None).build(progress=False)
    for graph in (KnowledgeGraph.from_tables(), build_graph(counts_from_houses(houses)).graph):
        triples = graph_triples(graph)
        back = read_triples(write_triples(triples, tmp_path / f"g{suffix}"))
        assert back == triples
        rebuilt = graph_from_triples(back)
        assert rebuilt == graph and np.array_equal(rebuilt.weights, graph.weights)


def test_relations_and_used_for():
    triples = graph_triples(KnowledgeGraph.from_tables())
    relations = {t.relation for t in triples}
    assert relations == {"LocatedNear", "AtLocation", "UsedFor"}
    assert Triple("object:bathtub", "AtLocation", "region:bathroom") in triples
    assert (
        Triple("object:bathtub", "LocatedNear", "object:towel") in triples
        or Triple("object:towel", "LocatedNear", "object:bathtub") in triples
    )
    assert all(t.head.startswith("object:") for t in triples if t.relation == "AtLocation")
    used = {(t.head, t.tail) for t in triples if t.relation == "UsedFor"}
    assert used == {("object:gym_equipment", "activity:workout"), ("object:gym_equipment", "activity:exercise")}


def test_bad_triples_name_the_line(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("head,relation,tail,weight\nobject:chair,AtLocation,object:table,1\n")
    with pytest.raises(ValueError, match="t.csv:2: object:chair and object:table can only be joined by LocatedNear"):
        read_triples(path)
    path.write_text("head,relation,tail,weight\nobject:chair,IsA,region:kitchen,1\n")
    with pytest.raises(ValueError, match="unknown relation 'IsA'"):
        read_triples(path)
    (tmp_path / "t.jsonl").write_text('{"head": "object:chair"}\n')
    with pytest.raises(ValueError, match="t.jsonl:1 is not a triple"):
        read_triples(tmp_path / "t.jsonl")
    with pytest.raises(ValueError, match="use a .csv or .jsonl suffix"):
        write_triples([], tmp_path / "t.txt")


def test_load_graph_reads_the_paper_or_a_triples_file_and_names_bad_ones(tmp_path):
    from ksaven.kg.triples import load_graph

    paper = KnowledgeGraph.from_tables()
    assert load_graph("paper") == paper
    fewer = graph_triples(paper)[::2]
    assert load_graph(write_triples(fewer, tmp_path / "half.jsonl")) == graph_from_triples(fewer) != paper
    with pytest.raises(FileNotFoundError, match="knowledge_graph=.*missing.csv.*kg build"):
        load_graph(tmp_path / "missing.csv")
    (tmp_path / "graph.txt").write_text("x")
    with pytest.raises(ValueError, match=r"\.csv or \.jsonl"):
        load_graph(tmp_path / "graph.txt")
