"""Success house by house: the summary pools runs per house, and the table has a row per house of each split."""

import dataclasses

import pytest

from ksaven.evaluate.houses import format_houses, summarize_houses
from tests.evaluate.test_failures import _result


def _in(house, success):
    return dataclasses.replace(_result(success=success), scene_id=house)


def test_houses_are_counted_apart_and_runs_pooled():
    run0 = [_in("house_009", 1.0), _in("house_004", 0.0), _in("house_004", 1.0)]
    run1 = [_in("house_009", 0.0), _in("house_004", 0.0), _in("house_004", 0.0)]
    assert summarize_houses(run0) == {"house_004": {"n": 2, "success": 50.0}, "house_009": {"n": 1, "success": 100.0}}
    pooled = summarize_houses([run0, run1])
    assert pooled == {"house_004": {"n": 4, "success": 25.0}, "house_009": {"n": 2, "success": 50.0}}
    assert list(pooled) == ["house_004", "house_009"]  # name order, whatever order the episodes came in
    with pytest.raises(ValueError, match="no episode results"):
        summarize_houses([])


def test_the_table_has_a_block_per_split_and_a_dash_where_an_agent_has_no_episode():
    a = {"SH/HS": summarize_houses([_in("house_000", 1.0)]), "UH/HS": summarize_houses([_in("house_004", 0.0)])}
    b = {"UH/HS": summarize_houses([_in("house_004", 1.0), _in("house_009", 1.0)])}
    text = format_houses({"random": a, "savi": b})
    assert text.index("### SH/HS") < text.index("### UH/HS")
    sh_hs, uh_hs = text.split("### UH/HS")
    assert "| house_000 | 1 | 100.0 |" in sh_hs and "savi" not in sh_hs  # savi has no SH/HS episode
    assert "| House | Episodes | random SR | savi SR |" in uh_hs
    assert "| house_004 | 1 | 0.0 | 100.0 |" in uh_hs and "| house_009 | 1 | - | 100.0 |" in uh_hs
