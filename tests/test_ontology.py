import re
from pathlib import Path

import pytest

from ksaven import ontology

FIXTURE = Path(__file__).parent / "fixtures" / "paper_kg_tables.tex"


def _latex_rows(table: str) -> dict[str, tuple[list[str], list[str]]]:
    """Rows ``name & a, b & c, d \\\\`` of one tabular, parsed independently of the package's loader."""
    rows = {}
    for line in table.splitlines():
        match = re.fullmatch(r"\s*([^&]+?)\s*&(.*)&(.*?)\\\\\s*", line)
        if match and "textbf" not in line:
            name, objects, regions = (g.replace(r"\_", "_") for g in match.groups())
            rows[name] = ([x.strip() for x in objects.split(",")], [x.strip() for x in regions.split(",")])
    return rows


@pytest.fixture(scope="module")
def latex_tables():
    object_table, region_table = FIXTURE.read_text().split(r"\end{table*}")[:2]
    return _latex_rows(object_table), _latex_rows(region_table)


def test_category_counts_and_order():
    assert len(ontology.OBJECTS) == 21 and len(set(ontology.OBJECTS)) == 21
    assert len(ontology.REGIONS) == 24 and len(set(ontology.REGIONS)) == 24
    assert ontology.OBJECTS[0] == "chair" and ontology.OBJECTS[20] == "clothes"  # SAVi's index order
    assert {"outdoor", "stairs", "living room", "entryway/foyer/lobby"} <= set(ontology.REGIONS)


def test_namespaced_ids_distinguish_object_and_region_toilet():
    assert ontology.object_id("toilet") != ontology.region_id("toilet")
    assert len(ontology.VERTEX_IDS) == 45 and len(set(ontology.VERTEX_IDS)) == 45
    assert ontology.parse_id("region:living room") == ("region", "living room")
    with pytest.raises(ValueError, match="bad vertex id"):
        ontology.parse_id("toilet")
    with pytest.raises(ValueError, match="unknown object category 'piano'"):
        ontology.object_id("piano")


def test_tables_match_the_papers_latex_rows(latex_tables):
    objects, regions = latex_tables
    tables = ontology.knowledge_tables()
    assert len(objects) == 21 and len(regions) == 22
    for name, (near, where) in objects.items():
        assert list(tables.object_objects[name]) == near, name
        assert list(tables.object_regions[name]) == where, name
    for name, (holds, like) in regions.items():
        assert list(tables.region_objects[name]) == holds, name
        assert list(tables.region_regions[name]) == like, name
    assert set(tables.object_objects) == set(objects) and set(tables.region_objects) == set(regions)


def test_tables_name_22_regions_outdoor_and_stairs_in_none():
    tables = ontology.knowledge_tables()
    named = set(tables.region_objects) | {r for rs in tables.object_regions.values() for r in rs}
    named |= {r for rs in tables.region_regions.values() for r in rs}
    assert named == set(ontology.REGIONS) - {"outdoor", "stairs"}
    assert tables.object_regions["gym_equipment"] == ("workout/gym/exercise",)
    assert len(tables.object_regions["picture"]) == 20


def test_house_splits_default_world():
    seen, unseen = ontology.house_split("seen"), ontology.house_split("unseen")
    assert len(seen) == 68 and len(unseen) == 17 and not set(seen) & set(unseen)
    assert sorted(seen + unseen) == list(range(85))
    assert ontology.house_split("unseen", 10) == (4, 9)
    with pytest.raises(ValueError, match="unknown house split 'test'"):
        ontology.house_split("test")


def test_object_splits():
    names = ontology.OBJECT_SPLIT_NAMES
    assert len(names) >= 3
    unheard_sets = set()
    for name in names:
        split = ontology.object_split(name)
        assert len(split.heard) == 16 and len(split.unheard) == 5
        assert set(split.heard) | set(split.unheard) == set(ontology.OBJECTS)
        unheard_sets.add(split.unheard)
    assert len(unheard_sets) == len(names)  # the splits differ
    assert ontology.object_split("seeded-1") == ontology.object_split("seeded-1")
    with pytest.raises(ValueError, match="unknown object split 'seeded-x'"):
        ontology.object_split("seeded-x")


def test_clip_splits_are_disjoint_and_cover_every_clip():
    clips = [set(ontology.clip_indices(u)) for u in ("train", "val", "test")]
    assert not (clips[0] & clips[1] or clips[0] & clips[2] or clips[1] & clips[2])
    assert set.union(*clips) == set(range(ontology.CLIPS_PER_CATEGORY))
    with pytest.raises(ValueError, match="unknown clip split"):
        ontology.clip_indices("dev")


def test_episode_splits():
    assert ontology.TEST_SPLITS == ("SH/HS", "SH/US", "UH/HS", "UH/US")
    uh_us = ontology.episode_split("UH/US")
    assert (uh_us.houses, uh_us.objects, uh_us.clips) == ("unseen", "unheard", "test")
    train = ontology.episode_split("train")
    assert (train.houses, train.objects, train.clips) == ("seen", "heard", "train")
    assert ontology.split_file_name("SH/US") == "sh_us"
    with pytest.raises(ValueError, match="unknown split 'SH/XX'"):
        ontology.episode_split("SH/XX")


def test_the_tables_are_consistent_with_each_other():
    """Both tables list the same object-region pairs; object-object pairs are exactly the pairs listed
    together in some region's row; each region's neighbours are the regions sharing the largest share of
    its objects. The builder in ksaven.kg relies on these three facts."""
    t = ontology.knowledge_tables()
    by_region = {(o, r) for r, objs in t.region_objects.items() for o in objs}
    by_object = {(o, r) for o, regions in t.object_regions.items() for r in regions}
    assert by_region == by_object and len(by_region) == 131
    together = {frozenset((a, b)) for objs in t.region_objects.values() for a in objs for b in objs if a != b}
    near = {frozenset((a, b)) for a, bs in t.object_objects.items() for b in bs}
    assert together == near and len(near) == 127
    held = {r: set(objs) for r, objs in t.region_objects.items()}
    for a, likes in t.region_regions.items():
        share = {b: len(held[a] & held[b]) / len(held[a]) for b in held if b != a}
        assert set(likes) == {b for b, v in share.items() if v == max(share.values())}, a
