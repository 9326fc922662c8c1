"""Several seeds in one summary (a two-level bootstrap) and the paired comparison of two agents."""

import dataclasses

import numpy as np
import pytest

from ksaven.evaluate import EpisodeResult, format_table, mean_interval, summarize
from ksaven.evaluate.stats import mean_interval_over_seeds, paired_difference_over_seeds
from ksaven.evaluate.tables import COLUMNS, compare, summarize_seeds


def _results(success, split="SH/HS", ids=None, dtg=None):
    """EpisodeResults with the given successes (SPL, SNA, SWS follow them) and distances to the goal."""
    ids = range(len(success)) if ids is None else ids
    dtg = [0.0 if s else 3.0 + i % 5 for i, s in enumerate(success)] if dtg is None else dtg
    return [
        EpisodeResult(
            episode_id=int(i),
            split=split,
            scene_id=f"house_{i % 7:03d}",
            object_category="chair",
            success=float(s),
            spl=0.8 * s,
            sna=0.6 * s,
            distance_to_goal=float(d),
            sws=0.5 * s,
            num_actions=10,
            path_length=5.0,
            geodesic_distance=4.0,
            num_action_optimal=6,
            sound_duration=20,
            path=[0],
        )
        for i, s, d in zip(ids, success, dtg)
    ]


def _random_results(p, n=200, seed=0, **kwargs):
    return _results((np.random.default_rng(seed).random(n) < p).astype(float), **kwargs)


def test_a_seed_that_always_fails_and_one_that_always_succeeds_average_to_fifty():
    summary = summarize_seeds([_results([0.0] * 20), _results([1.0] * 20)])
    assert summary["SR"] == 50.0 and summary["SR low"] <= 50.0 <= summary["SR high"]
    assert (summary["SR low"], summary["SR high"]) == (0.0, 100.0)  # two seeds: the interval spans them
    assert summary["seeds"] == 2 and summary["n"] == 40
    assert [s["SR"] for s in summary["per seed"]] == [0.0, 100.0]
    assert "| 50.0 [0.0, 100.0] |" in format_table({"agent": {"SH/HS": summary}})


def test_identical_seeds_give_the_single_seed_summary():
    run = _random_results(0.3)
    single = summarize(run, intervals=True)
    assert {k: v for k, v in summarize_seeds([run]).items() if k not in ("seeds", "per seed")} == single  # exactly
    three = summarize_seeds([run, run, run])
    for c in COLUMNS:
        assert three[c] == pytest.approx(single[c])
        assert three[f"{c} low"] == pytest.approx(single[f"{c} low"], abs=0.03 * max(1.0, single[c]))
        assert three[f"{c} high"] == pytest.approx(single[f"{c} high"], abs=0.03 * max(1.0, single[c]))


def test_seed_summaries_are_seeded_and_disagreeing_seeds_widen_the_interval():
    runs = [_random_results(0.3, seed=k) for k in range(3)]
    assert summarize_seeds(runs) == summarize_seeds(runs)  # the same seeds, the same numbers
    agree = summarize_seeds(runs)
    disagree = summarize_seeds([_random_results(p, seed=k) for k, p in enumerate((0.1, 0.3, 0.6))])
    assert disagree["SR high"] - disagree["SR low"] > 2 * (agree["SR high"] - agree["SR low"])
    assert agree["SR"] == pytest.approx(np.mean([summarize(r)["SR"] for r in runs]))


def test_seeds_on_other_episodes_are_resampled_within_each_seed():
    first, second = _random_results(0.3, seed=0), _random_results(0.3, seed=1, ids=range(1000, 1200))
    summary = summarize_seeds([first, second])  # no common episodes: nested, not an error
    assert summary["SR low"] < summary["SR"] < summary["SR high"]
    shuffled = summarize_seeds([first, second[::-1]])
    assert shuffled["SR"] == summary["SR"]
    same_order = summarize_seeds([_random_results(0.3, seed=0), _random_results(0.3, seed=1)])
    reordered = summarize_seeds([_random_results(0.3, seed=0), _random_results(0.3, seed=1)[::-1]])
    assert reordered == same_order  # common episodes are matched by id, not by position


def test_the_two_level_interval_over_seeds():
    assert mean_interval_over_seeds([[0.0, 1.0, 1.0, 0.0, 1.0]]) == mean_interval([0.0, 1.0, 1.0, 0.0, 1.0])
    assert mean_interval_over_seeds([[2.0] * 3, [2.0] * 5]) == (2.0, 2.0, 2.0)
    weighted = mean_interval_over_seeds([[1.0] * 2, [0.0] * 8])  # seeds weigh the same, not their episodes
    assert weighted.mean == 0.5
    with pytest.raises(ValueError, match="one sequence of values per seed"):
        mean_interval_over_seeds([0.0, 1.0])
    with pytest.raises(ValueError, match="same_episodes"):
        mean_interval_over_seeds([[0.0, 1.0], [1.0]], same_episodes=True)


def test_comparing_an_agent_with_itself_gives_zero():
    run = _random_results(0.4)
    difference = compare(run, run[::-1])  # matched by episode id, in any order
    assert all(difference[k] == 0.0 for c in COLUMNS for k in (c, f"{c} low", f"{c} high"))
    assert difference["n"] == len(run)
    seeds = [run, _random_results(0.4, seed=1)]
    assert compare(seeds, seeds)["SR"] == 0.0
    assert compare(seeds, seeds) == compare(seeds, seeds)  # seeded


def test_comparison_of_two_agents_pairs_their_episodes():
    good, bad = _random_results(0.9, seed=3), _random_results(0.2, seed=4)
    difference = compare(good, bad)
    assert difference["SR"] == pytest.approx(summarize(good)["SR"] - summarize(bad)["SR"])
    assert difference["SR low"] > 50 and difference["DTG high"] < 0
    over_seeds = compare([good, _random_results(0.9, seed=5)], bad)
    assert over_seeds["SR low"] > 50
    assert paired_difference_over_seeds([[1.0, 0.0]], [[0.0, 0.0]]).mean == 0.5
    assert "| a - b | " in format_table({"a - b": {"SH/HS": difference}})


def test_comparing_other_episodes_is_an_error_that_names_them():
    a = _results([1.0, 0.0, 1.0, 1.0])
    with pytest.raises(
        ValueError,
        match=r"random and oracle ran different episodes: 1 only in random \(SH/HS 3\); "
        r"1 only in oracle \(SH/HS 9\)",
    ):
        compare(a, _results([1.0, 0.0, 1.0, 1.0], ids=[0, 1, 2, 9]), names=("random", "oracle"))
    with pytest.raises(ValueError, match=r"only in the second agent \(UH/US 0, UH/US 1"):
        compare(a, _results([1.0] * 4, split="UH/US"))
    other = [dataclasses.replace(r, scene_id="house_050") if r.episode_id == 2 else r for r in a]
    with pytest.raises(ValueError, match="episode SH/HS 2 is house_002 chair in the first agent, house_050 chair"):
        compare(a, other)
    with pytest.raises(ValueError, match="more than once"):
        compare(a, a + a[:1])
    with pytest.raises(ValueError, match=r"the first agent \(seed 0\) and the first agent \(seed 1\) ran different"):
        compare([a, a[:3]], a)


def test_the_stats_examples_run():
    import doctest

    from ksaven.evaluate import stats

    result = doctest.testmod(stats)
    assert result.attempted >= 6 and result.failed == 0
