import json

import numpy as np
import pytest

from ksaven import ontology
from ksaven.evaluate import evaluate, format_table, make_agent, read_results, summarize
from ksaven.evaluate.agents import RandomWalkAgent, counter_uniform
from ksaven.world import World, load_or_build_episode_set
from ksaven.world.navigation import HEADING_VECTORS


@pytest.mark.parametrize("split", ontology.TEST_SPLITS)
def test_oracle_is_perfect_on_every_split(small_world, test_episodes, split):
    results = evaluate(make_agent("oracle"), test_episodes[split], world=small_world, num_envs=8, progress=False)
    summary = summarize(results)
    assert (summary["SR"], summary["SPL"], summary["SNA"], summary["DTG"]) == (100.0, 100.0, 100.0, 0.0)
    assert [r.num_actions for r in results] == [ep.num_action for ep in test_episodes[split]]


def _metrics_by_hand(world, episode, path):
    """Success, SPL, SNA, DTG, SWS of a recorded trajectory, recomputed from the episode alone."""
    nav = world.house(episode.house).nav
    end = path[-1]
    success = float(end in episode.view_points and len(path) - 1 < 500)  # random walk always ends by Stop
    walked = sum(a != b for a, b in zip(path, path[1:]))
    for a, b in zip(path, path[1:]):
        assert a == b or np.abs(nav.cells[a] - nav.cells[b]).sum() == 1  # every move is one grid step
    d0, n_star = episode.geodesic_distance, episode.num_action
    n = len(path) - 1
    dtg = float(nav.distance_to(np.array(episode.view_points))[end])
    return {
        "success": success,
        "spl": success * d0 / max(d0, walked),
        "sna": success * n_star / max(n_star, n),
        "distance_to_goal": dtg,
        "sws": success * float(n - 1 >= episode.duration),
        "path_length": float(walked),
        "num_actions": n,
    }


def test_metrics_equal_those_computed_by_hand_on_recorded_trajectories(small_world, test_episodes):
    episodes = test_episodes["UH/HS"]
    results = evaluate(RandomWalkAgent(seed=2), episodes, world=small_world, num_envs=6, progress=False)
    assert sum(r.success for r in results) > 0 and sum(r.success for r in results) < len(results)
    for episode, result in zip(episodes, results):
        expected = _metrics_by_hand(small_world, episode, result.path)
        got = {k: getattr(result, k) for k in expected}
        assert got == pytest.approx(expected, abs=1e-5), episode.episode_id


def test_random_walk_stops_for_itself_on_a_viewpoint_and_otherwise_moves_as_the_paper_says():
    u = counter_uniform(0, np.arange(200_000) // 500, np.arange(200_000) % 500)
    assert abs((u < 0.01).mean() - 0.01) < 0.002
    assert abs(((u >= 0.01) & (u < 0.34)).mean() - 0.33) < 0.005
    assert np.array_equal(u, counter_uniform(0, np.arange(200_000) // 500, np.arange(200_000) % 500))
    assert not np.array_equal(u, counter_uniform(1, np.arange(200_000) // 500, np.arange(200_000) % 500))
    assert HEADING_VECTORS.shape == (4, 2)


@pytest.mark.slow  # minutes on 2 cores: 8,000 episodes of the 85-house world
def test_reference_agents_on_the_default_world():
    """On the 1000 episodes of each test split of the default world, the oracle is perfect and the random
    walk's SR lies in [3%, 9%] (the paper's random baseline: 4.7 / 6.8 / 6.2 / 5.6)."""
    world = World()
    for split in ontology.TEST_SPLITS:
        episodes = load_or_build_episode_set(world, split)
        assert len(episodes) == 1000
        oracle = summarize(evaluate(make_agent("oracle"), episodes, world=world, num_envs=32, progress=False))
        assert (oracle["SR"], oracle["SPL"], oracle["SNA"]) == (100.0, 100.0, 100.0), split
        sr = summarize(evaluate(make_agent("random"), episodes, world=world, num_envs=32, progress=False))["SR"]
        assert 3.0 <= sr <= 9.0, (split, sr)


def test_interrupted_evaluation_resumes_without_running_an_episode_twice(tmp_path, small_world, test_episodes):
    episodes = test_episodes["SH/US"]
    agent = RandomWalkAgent(seed=5)
    path = tmp_path / "results.jsonl"
    full = evaluate(agent, episodes, world=small_world, num_envs=4, jsonl=path, progress=False)
    lines = [r.to_json() for r in full[:13]]  # as if interrupted after 13 episodes, in the middle of a line
    path.write_text("\n".join(lines) + "\n" + full[13].to_json()[:40])  # cut off mid-line
    resumed = evaluate(agent, episodes, world=small_world, num_envs=4, jsonl=path, progress=False)
    assert resumed == full
    ids = [json.loads(line)["episode_id"] for line in path.read_text().splitlines()[:13]]
    stored = read_results(path)
    assert sorted(r.episode_id for r in stored) == sorted(ep.episode_id for ep in episodes)
    assert ids == [r.episode_id for r in full[:13]]


def test_tables_in_the_papers_layout():
    summary = {"SR": 5.0, "SPL": 2.0, "SNA": 1.0, "DTG": 9.5, "SWS": 4.0, "n": 10}
    table = {"random": {s: summary for s in ontology.TEST_SPLITS}, "oracle": {"SH/HS": summary}}
    markdown = format_table(table, "markdown")
    assert markdown.count("| Method |") == 2  # two blocks of two splits, as in the paper
    assert "| random | 5.0 | 2.0 | 1.0 | 9.50 | 4.0 |" in markdown
    csv = format_table(table, "csv").splitlines()
    assert csv[0].startswith("method,SH/HS SR,SH/HS SPL") and len(csv) == 3
    latex = format_table(table, "latex")
    assert "\\multicolumn{5}{c}{UH/US}" in latex and latex.strip().endswith("\\end{tabular}")
    with pytest.raises(ValueError, match="unknown table format 'html'"):
        format_table(table, "html")
    with pytest.raises(ValueError, match="unknown agent 'greedy'"):
        make_agent("greedy")


def test_resuming_into_results_of_another_evaluation_is_refused(tmp_path, small_world, test_episodes):
    path = tmp_path / "r.jsonl"
    evaluate(
        make_agent("oracle"),
        test_episodes["SH/HS"],
        world=small_world,
        jsonl=path,
        progress=False,
        tag={"agent": "oracle"},
    )
    with pytest.raises(ValueError, match="holds results of another evaluation"):
        evaluate(
            make_agent("random"),
            test_episodes["SH/HS"],
            world=small_world,
            jsonl=path,
            progress=False,
            tag={"agent": "random"},
        )
    with pytest.raises(ValueError, match="holds results of another evaluation"):
        evaluate(
            make_agent("oracle"),
            test_episodes["UH/US"],
            world=small_world,
            jsonl=path,
            progress=False,
            tag={"agent": "oracle"},
        )


def test_tables_show_bootstrap_intervals(small_world, test_episodes):
    results = evaluate(make_agent("random"), test_episodes["SH/HS"], world=small_world, num_envs=8, progress=False)
    s = summarize(results, intervals=True)
    for c in ("SR", "SPL", "SNA", "DTG", "SWS"):
        assert s[f"{c} low"] <= s[c] <= s[f"{c} high"]
    assert s["DTG low"] < s["DTG high"]  # distances always spread
    markdown = format_table({"random": {"SH/HS": s}}, "markdown")
    assert f"{s['DTG']:.2f} [{s['DTG low']:.2f}, {s['DTG high']:.2f}]" in markdown
    csv = format_table({"random": {"SH/HS": s}}, "csv").splitlines()
    assert csv[0].endswith("SH/HS SWS low,SH/HS SWS high") and csv[1].split(",")[4] == f"{s['DTG']:.2f}"


def test_episode_counts_per_split_must_name_every_split_and_be_positive(tmp_path, small_world):
    from ksaven.evaluate.recipe import evaluate_agents

    def run(num_episodes):
        evaluate_agents(
            ["random"],
            world=small_world,
            out=tmp_path,
            splits=["SH/HS", "UH/US"],
            num_episodes=num_episodes,
            progress=False,
        )

    with pytest.raises(ValueError, match="no count for UH/US"):
        run({"SH/HS": 2})
    with pytest.raises(ValueError, match="num_episodes for SH/HS is 0"):
        run({"SH/HS": 0, "UH/US": 2})
    assert not any(tmp_path.iterdir())  # refused before anything ran
    run({"SH/HS": 3, "UH/US": 2})
    lengths = {p.name: len(p.read_text().splitlines()) for p in (tmp_path / "random").glob("*.jsonl")}
    assert lengths == {"sh_hs.jsonl": 3, "uh_us.jsonl": 2}
