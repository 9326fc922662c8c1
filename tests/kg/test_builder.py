import numpy as np
import pytest

from ksaven import ontology
from ksaven.kg import KnowledgeGraph, edge_precision_recall
from ksaven.kg.builder import (
    CooccurrenceCounts,
    build_graph,
    counts_from_csv,
    counts_from_houses,
    joined_objects,
    relative_frequencies,
    write_annotations_csv,
)
from ksaven.world import World

PAPER = KnowledgeGraph.from_tables()


@pytest.fixture(scope="module")
def faithful_houses():
    """Houses with no objects placed against the priors, enough for the rare regions to show up."""
    return World(seed=0, num_houses=200, against_prior_share=0.0, cache_dir=None).build(progress=False)


def _table_counts():
    counts = np.zeros((ontology.NUM_REGIONS, ontology.NUM_OBJECTS), dtype=np.int64)
    for region, objects in ontology.knowledge_tables().region_objects.items():
        for obj in objects:
            counts[ontology.REGION_INDEX[region], ontology.OBJECT_INDEX[obj]] = 1
    return CooccurrenceCounts(counts, np.ones(ontology.NUM_REGIONS, dtype=np.int64), source="the paper's region rows")


def test_the_construction_rebuilds_the_papers_graph_from_its_own_rows():
    built = build_graph(_table_counts())
    assert built.graph.edge_set() == PAPER.edge_set()
    assert set(built.unmentioned) == {"region:outdoor", "region:stairs"} and not built.unjoined


def test_counts_of_faithful_houses_recover_the_papers_graph(faithful_houses):
    built = build_graph(counts_from_houses(faithful_houses))
    precision, recall = edge_precision_recall(built.graph, PAPER)
    assert precision >= 0.9 and recall >= 0.9, built.report(PAPER)
    assert "region:outdoor" in built.unmentioned  # no table places objects there


def test_thresholds_are_maximal(faithful_houses):
    counts = counts_from_houses(faithful_houses[:80])
    built = build_graph(counts)
    freq = relative_frequencies(counts.counts)
    counted = np.nonzero(freq.max(axis=0) > 0)[0]

    def everyone_joined(threshold):
        members = set().union(*(set(s.tolist()) for s in joined_objects(freq, threshold)))
        return set(counted.tolist()) <= members

    assert everyone_joined(built.object_threshold)
    assert not everyone_joined(np.nextafter(built.object_threshold, np.inf))
    shares = {r: set(objs) for r, objs in built.joined.items()}
    for region, threshold in built.region_thresholds.items():
        best = max(len(shares[region] & shares[b]) / len(shares[region]) for b in shares if b != region)
        assert best == threshold  # any higher leaves the region with no neighbour


def test_csv_annotations_give_the_same_counts(tmp_path, faithful_houses):
    houses = faithful_houses[:20]
    path = write_annotations_csv(houses, tmp_path / "annotations.csv")
    with path.open("a") as f:
        f.write("scan_x,3,living room,door\nscan_x,3,garage,chair\n")  # names outside the ontology
    from_csv = counts_from_csv(path)
    from_houses = counts_from_houses(houses)
    np.testing.assert_array_equal(from_csv.counts, from_houses.counts)
    assert from_csv.skipped == {"door": 1, "garage": 1}
    instances = counts_from_csv(path, unit="instances")
    assert instances.counts.sum() == sum(len(h.objects) for h in houses)


def test_bad_counts_inputs(tmp_path):
    with pytest.raises(FileNotFoundError, match="annotation CSV .*nope.csv does not exist"):
        counts_from_csv(tmp_path / "nope.csv")
    (tmp_path / "bad.csv").write_text("scene,object\na,chair\n")
    with pytest.raises(ValueError, match="lacks the columns \\['scene_id', 'region_id', 'region'\\]"):
        counts_from_csv(tmp_path / "bad.csv")
    with pytest.raises(ValueError, match="unknown count unit 'meters'"):
        counts_from_houses([], unit="meters")
    with pytest.raises(ValueError, match="fewer than two objects"):
        build_graph(CooccurrenceCounts(np.zeros((24, 21), dtype=np.int64), np.zeros(24, dtype=np.int64)))
