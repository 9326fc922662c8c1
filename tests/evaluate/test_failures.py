"""Where episodes fail: the classifier, what the evaluator records for it, old result lines, and the tables."""

import json

import numpy as np
import pytest
import torch

from ksaven import keys
from ksaven.evaluate import EpisodeResult, evaluate, make_agent, read_results
from ksaven.evaluate.failures import (
    CATEGORIES,
    NEAR,
    UNKNOWN,
    classify_failure,
    format_failures,
    summarize_failures,
)
from ksaven.sensors import EpisodeIdSensor, OracleSensor, PoseSensor
from ksaven.world.navigation import STOP, TURN_LEFT


def _result(success=0.0, closest=None, reached=None, stopped=None, num_actions=10, duration=20, **kwargs):
    return EpisodeResult(
        episode_id=kwargs.pop("episode_id", 0),
        split="SH/HS",
        scene_id="house_000",
        object_category="chair",
        success=success,
        spl=success,
        sna=success,
        distance_to_goal=5.0,
        sws=0.0,
        num_actions=num_actions,
        path_length=3.0,
        geodesic_distance=6.0,
        num_action_optimal=8,
        sound_duration=duration,
        path=[0],
        min_distance_to_goal=closest,
        reached_goal=reached,
        stopped=stopped,
        **kwargs,
    )


def test_each_category_and_the_precedence():
    assert classify_failure(1.0, 0.0, True, True) == "success"
    assert classify_failure(1.0, None, None, None) == "success"  # a success needs nothing else
    # stood on a viewpoint and did not succeed: whatever else holds
    assert classify_failure(0.0, 0.0, True, True) == "reached_no_stop"
    assert classify_failure(0.0, 0.0, True, False) == "reached_no_stop"
    assert classify_failure(0.0, 0.0, True, None) == "reached_no_stop"
    assert classify_failure(0.0, NEAR + 1.0, True, True) == "reached_no_stop"  # before never_near, even so
    assert classify_failure(0.0, NEAR + 1.0, False, True) == "never_near"
    assert classify_failure(0.0, NEAR + 1.0, False, False) == "never_near"
    assert classify_failure(0.0, NEAR + 1.0, False, None) == "never_near"
    assert classify_failure(0.0, NEAR, False, True) == "stopped_elsewhere"  # within NEAR includes NEAR itself
    assert classify_failure(0.0, 1.0, False, False) == "out_of_steps"
    assert classify_failure(0.0, 1.0, False, True, near=0.5) == "never_near"
    # what a decision needs and lacks: unknown, never a guess
    assert classify_failure(0.0, 1.0, None, True) == UNKNOWN
    assert classify_failure(0.0, None, False, True) == UNKNOWN
    assert classify_failure(0.0, 1.0, False, None) == UNKNOWN
    assert NEAR == 3.0 and len(set(CATEGORIES)) == 5
    # a result classifies itself from its fields
    assert _result(closest=2.0, reached=False, stopped=False).failure == "out_of_steps"
    assert _result(closest=2.0, reached=False, stopped=True).failure == "stopped_elsewhere"
    assert _result(success=1.0, closest=0.0, reached=True, stopped=True).failure == "success"


def test_shares_per_group_sum_to_a_hundred_and_split_by_sound_at_the_end():
    # sound ended when num_actions - 1 >= duration (as SWS counts): 20 actions with duration 19 ended, 19 did not
    on = [
        _result(closest=9.0, reached=False, stopped=True, num_actions=19, duration=19),
        _result(closest=1.0, reached=False, stopped=True, num_actions=19, duration=19),
    ]
    ended = [
        _result(success=1.0, closest=0.0, reached=True, stopped=True, num_actions=20, duration=19),
        _result(closest=1.0, reached=False, stopped=False, num_actions=20, duration=19),
        _result(closest=0.0, reached=True, stopped=False, num_actions=20, duration=19),
        _result(closest=1.0, reached=None, stopped=None, num_actions=20, duration=19),
    ]
    s = summarize_failures(on + ended)
    assert s["all"]["n"] == 6 and s["sound on"]["n"] == 2 and s["sound ended"]["n"] == 4 and s["runs"] == 1
    assert s["sound on"]["never_near"] == 50.0 and s["sound on"]["stopped_elsewhere"] == 50.0
    assert [s["sound ended"][c] for c in (*CATEGORIES, UNKNOWN)] == [25.0, 0.0, 25.0, 0.0, 25.0, 25.0]
    for group in ("all", "sound on", "sound ended"):
        assert sum(s[group][c] for c in (*CATEGORIES, UNKNOWN)) == pytest.approx(100.0)
    assert s["all"]["success"] == pytest.approx(100 / 6)
    only_ended = summarize_failures([ended, ended])  # two runs, pooled
    assert only_ended["runs"] == 2 and only_ended["all"]["n"] == 8 and only_ended["sound on"]["n"] == 0
    assert only_ended["sound on"]["success"] is None  # no episode: no share
    text = format_failures({"agent": {"SH/HS": s}})
    assert text.splitlines()[0] == (
        "| Method | Split | Episodes | n | success | never_near | reached_no_stop | "
        "stopped_elsewhere | out_of_steps | unknown |"
    )
    assert "| agent | SH/HS | sound ended | 4 | 25.0 | 0.0 | 25.0 | 0.0 | 25.0 | 25.0 |" in text
    compact = format_failures({"agent": {"SH/HS": only_ended}}, compact=True)
    assert "| agent | SH/HS | 25.0 (-/25.0) |" in compact
    known = summarize_failures(on)
    assert "unknown" not in format_failures({"agent": {"SH/HS": known}})  # the column only where needed
    with pytest.raises(ValueError, match="no episode results"):
        summarize_failures([])


class _Fixed:
    """Takes one action always (a plain callable agent with the cheapest sensors)."""

    sensors = (EpisodeIdSensor,)

    def __init__(self, action: int):
        self.action = action

    def __call__(self, td):
        shape = td.get(keys.EPISODE_ID).shape[:-1]
        return td.set(keys.ACTION, torch.full(shape, self.action, dtype=torch.int64))


class _OracleUntil:
    """Follows the oracle's plan until step ``cut[episode]`` (None: to the end), then takes ``then`` forever;
    its Stop on a viewpoint becomes ``then`` too, so it reaches the goal without succeeding."""

    sensors = (PoseSensor, EpisodeIdSensor, OracleSensor)

    def __init__(self, cut: dict[int, int | None], then: int):
        self.cut, self.then = cut, then

    def __call__(self, td):
        episode = td.get(keys.EPISODE_ID).reshape(-1).tolist()
        t = td.get(keys.POSE)[..., 3].reshape(-1).long().tolist()
        action = td.get(keys.ORACLE_ACTION).clone().reshape(-1)
        for row, (e, step) in enumerate(zip(episode, t)):
            cut = self.cut[e]
            if (cut is not None and step >= cut) or int(action[row]) == STOP:
                action[row] = self.then
        return td.set(keys.ACTION, action.reshape(td.get(keys.ORACLE_ACTION).shape))


def _goal_distance(world, episode):
    return world.house(episode.house).nav.distance_to(np.array(episode.view_points))


def test_oracle_succeeds_and_the_random_walk_records_its_closest_approach(small_world, test_episodes):
    episodes = test_episodes["SH/HS"]
    oracle = evaluate(make_agent("oracle"), episodes, world=small_world, num_envs=8, progress=False)
    assert {r.failure for r in oracle} == {"success"}
    assert all(r.reached_goal and r.stopped and r.min_distance_to_goal == 0.0 for r in oracle)
    assert summarize_failures(oracle)["all"]["success"] == 100.0

    walk = evaluate(make_agent("random", seed=3), episodes, world=small_world, num_envs=8, progress=False)
    shares = summarize_failures(walk)["all"]
    assert sum(shares[c] for c in CATEGORIES) == pytest.approx(100.0) and shares[UNKNOWN] == 0.0
    assert len({r.failure for r in walk}) >= 2  # it fails in more than one way
    for episode, r in zip(episodes, walk):
        distance = _goal_distance(small_world, episode)
        assert r.min_distance_to_goal == pytest.approx(float(distance[r.path].min()))
        assert r.min_distance_to_goal <= r.geodesic_distance and r.min_distance_to_goal <= r.distance_to_goal
        assert r.reached_goal == any(node in episode.view_points for node in r.path)
        assert r.stopped == (r.num_actions < 500 or r.success > 0)
        assert r.failure == classify_failure(r.success, r.min_distance_to_goal, r.reached_goal, r.stopped)


def test_an_agent_that_stops_at_once_and_one_that_never_stops(small_world, test_episodes):
    episodes = test_episodes["UH/HS"]
    stops = evaluate(_Fixed(STOP), episodes, world=small_world, num_envs=8, progress=False)
    assert all(r.stopped and r.num_actions == 1 for r in stops)
    assert all(r.min_distance_to_goal == r.geodesic_distance for r in stops)  # it never left the start
    assert {r.failure for r in stops} <= {"never_near", "stopped_elsewhere"}

    turns = evaluate(_Fixed(TURN_LEFT), episodes, world=small_world, num_envs=8, max_steps=12, progress=False)
    assert all(not r.stopped and r.num_actions == 12 for r in turns)
    assert {r.failure for r in turns} <= {"out_of_steps", "never_near"}


def test_the_evaluator_tells_every_kind_of_failure_apart(small_world, test_episodes):
    """The oracle's plan cut short where it first comes within NEAR, then Stop (stopped_elsewhere) or turning
    until the steps run out (out_of_steps); the whole plan without its Stop (reached_no_stop)."""
    episodes = test_episodes["SH/US"]
    oracle = evaluate(make_agent("oracle"), episodes, world=small_world, num_envs=8, progress=False)
    cut = {}
    for episode, r in zip(episodes, oracle):
        distance = _goal_distance(small_world, episode)
        cut[episode.episode_id] = next(t for t, node in enumerate(r.path) if distance[node] <= NEAR)
    limit = max(r.num_actions for r in oracle) + 5
    stop_near = evaluate(
        _OracleUntil(cut, STOP), episodes, world=small_world, num_envs=8, max_steps=limit, progress=False
    )
    assert {r.failure for r in stop_near} == {"stopped_elsewhere"}
    assert all(0.0 < r.min_distance_to_goal <= NEAR and r.stopped for r in stop_near)
    turn_near = evaluate(
        _OracleUntil(cut, TURN_LEFT), episodes, world=small_world, num_envs=8, max_steps=limit, progress=False
    )
    assert {r.failure for r in turn_near} == {"out_of_steps"}
    assert all(r.num_actions == limit and not r.stopped for r in turn_near)
    no_stop = evaluate(
        _OracleUntil(dict.fromkeys(cut), TURN_LEFT),
        episodes,
        world=small_world,
        num_envs=8,
        max_steps=limit,
        progress=False,
    )
    assert {r.failure for r in no_stop} == {"reached_no_stop"}
    assert all(r.reached_goal and r.distance_to_goal == 0.0 and r.success == 0.0 for r in no_stop)


NEW_FIELDS = ("min_distance_to_goal", "reached_goal", "stopped", "failure")


def test_old_result_lines_load_and_are_filled_in_on_resume(tmp_path, small_world, test_episodes):
    episodes = test_episodes["UH/US"]
    path = tmp_path / "old.jsonl"
    # a short step limit, so that some episodes end at it: from an old line, Stop on the last step or not is unknown
    fresh = evaluate(
        make_agent("random", seed=1), episodes, world=small_world, num_envs=8, jsonl=path, max_steps=40, progress=False
    )
    old = []
    for line in path.read_text().splitlines():
        record = json.loads(line)
        assert set(NEW_FIELDS) <= set(record)
        old.append(json.dumps({k: v for k, v in record.items() if k not in NEW_FIELDS}))
    path.write_text("\n".join(old) + "\n")  # as a run before this change wrote it

    loaded = read_results(path)
    assert len(loaded) == len(fresh)  # nothing dropped as a broken line
    for r, f in zip(loaded, fresh):
        assert (r.min_distance_to_goal, r.reached_goal, r.stopped) == (None, None, None)
        assert r.failure == ("success" if f.success else UNKNOWN)

    resumed = evaluate(
        make_agent("random", seed=1), episodes, world=small_world, num_envs=8, jsonl=path, max_steps=40, progress=False
    )
    assert path.read_text().splitlines() == old  # nothing ran again
    assert any(f.num_actions == 40 and not f.success for f in fresh) and any(f.num_actions < 40 for f in fresh)
    for r, f in zip(resumed, fresh):
        assert (r.min_distance_to_goal, r.reached_goal) == (f.min_distance_to_goal, f.reached_goal)
        if f.num_actions < 40 or f.success:
            assert r == f
        else:  # a Stop on the last allowed step and a truncation read the same from an old line
            assert r.stopped is None
            assert r.failure == (UNKNOWN if f.failure in ("stopped_elsewhere", "out_of_steps") else f.failure)


def test_evaluate_agents_writes_and_prints_the_failures(tmp_path, small_world, capsys):
    from ksaven.evaluate.recipe import evaluate_agents, print_evaluation
    from ksaven.evaluate.tables import format_table

    evaluation = evaluate_agents(
        ["random", "oracle"],
        world=small_world,
        out=tmp_path,
        splits=["SH/HS", "UH/US"],
        num_episodes=6,
        num_envs=6,
        agent_seeds=[0, 1],
        progress=False,
    )
    assert (tmp_path / "table.md").read_text() == format_table(evaluation.table, "markdown") + "\n"  # unchanged
    for agent in ("random", "oracle"):
        for split in ("SH/HS", "UH/US"):
            expected = summarize_failures(evaluation.results[agent, split])
            assert evaluation.failures[agent][split] == expected and expected["all"]["n"] == 12  # 2 seeds pooled
    assert evaluation.failures["oracle"]["UH/US"]["all"]["success"] == 100.0
    saved = json.loads((tmp_path / "table.json").read_text())
    assert saved["failures"] == json.loads(json.dumps(evaluation.failures))
    assert saved["table"]["oracle"]["SH/HS"]["SR"] == 100.0  # the summaries as before
    text = (tmp_path / "failures.md").read_text()
    assert "| Method | Split | Episodes | n | success | never_near |" in text
    assert "| oracle | UH/US | all | 12 | 100.0 | 0.0 | 0.0 | 0.0 | 0.0 |" in text
    assert text.count("| random | SH/HS |") == 3 and "pools their episodes" in text
    houses = (tmp_path / "houses.md").read_text()
    for split in ("SH/HS", "UH/US"):
        block = houses.split(f"### {split}")[1].split("###")[0]
        rows = [line.split(" | ") for line in block.splitlines() if line.startswith("| house_")]
        assert rows and sum(int(row[1]) for row in rows) == 12  # every episode of both seeds, in its house
        assert all(row[-1] == "100.0 |" for row in rows)  # the oracle succeeds in every house
    print_evaluation(evaluation)
    out = capsys.readouterr().out
    assert "Where episodes fail" in out and "| oracle | SH/HS | 100.0 (" in out
    assert out.index("| Method | SH/HS SR") < out.index("Where episodes fail")
