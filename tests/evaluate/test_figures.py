"""Learning curves from training logs."""

import numpy as np
import pytest

from ksaven import cli
from ksaven.checkpoints import save_checkpoint
from ksaven.evaluate.figures import learning_curves, read_scalar, start_frames


def _log(run, name, rows):
    path = run / "logs" / "scalars" / f"{name}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{f},{v}\n" for f, v in rows))


def test_scalars_are_read_in_frame_order_and_a_resumed_run_overwrites_repeated_frames(tmp_path):
    _log(tmp_path, "train/reward", [(100, 0.1), (200, 0.2), (300, 0.3), (200, 0.25), (300, 0.35), (400, "0.4")])
    frames, values = read_scalar(tmp_path, "train/reward")
    assert frames.tolist() == [100, 200, 300, 400] and np.allclose(values, [0.1, 0.25, 0.35, 0.4])
    assert len(read_scalar(tmp_path, "eval/success")[0]) == 0


def test_curves_are_drawn_for_several_runs_and_a_folder_without_logs_is_named(tmp_path):
    for run in ("a", "b"):
        for name in ("train/reward", "train/success", "train/loss_location", "train/entropy", "eval/success"):
            _log(tmp_path / run, name, [(i * 100, np.sin(i)) for i in range(12)])
    out = learning_curves([tmp_path / "a", tmp_path / "b"], tmp_path / "fig" / "curves.png")
    assert out.exists() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(FileNotFoundError, match="no training logs"):
        learning_curves([tmp_path / "nothing"], tmp_path / "x.png")
    assert cli.main(["render", "curves", str(tmp_path / "a"), "--out", str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").exists()


def test_the_phases_of_a_curriculum_are_read_from_its_logged_cap(tmp_path):
    from ksaven.evaluate.figures import curriculum_phases

    _log(tmp_path, "train/max_start_distance", [(100, 6.0), (200, 6.0), (300, 10.0), (400, 10.0), (500, 10.0)])
    assert curriculum_phases(tmp_path) == [(100.0, 200.0, 6.0), (300.0, 500.0, 10.0)]
    assert curriculum_phases(tmp_path / "none") == []
    _log(tmp_path, "train/reward", [(i * 100, 0.1) for i in range(1, 8)])
    assert learning_curves([tmp_path], tmp_path / "curves.png").exists()


def test_a_stage2_run_is_drawn_from_where_its_stage1_checkpoint_ended(tmp_path, monkeypatch):
    import matplotlib.axes

    stage1, stage2 = tmp_path / "stage1", tmp_path / "stage2"
    save_checkpoint(stage1 / "last.pt", {"frames": 3200, "config": {}}, "ppo")
    save_checkpoint(
        stage2 / "last.pt", {"frames": 800, "config": {"stage1_checkpoint": str(stage1 / "last.pt")}}, "ppo"
    )
    for run in (stage1, stage2):
        _log(run, "train/reward", [(i * 400, 0.1 * i) for i in range(1, 3)])
    assert (start_frames(stage1), start_frames(stage2), start_frames(tmp_path / "no_run")) == (0, 3200, 0)
    drawn = {}
    plot = matplotlib.axes.Axes.plot
    monkeypatch.setattr(
        matplotlib.axes.Axes,
        "plot",
        lambda self, x, *a, label=None, **k: drawn.setdefault(label, list(x)) and plot(self, x, *a, label=label, **k),
    )
    learning_curves([stage1, stage2], tmp_path / "curves.png", labels=["one", "two"])
    assert drawn["one"] == [400, 800] and drawn["two"] == [3600, 4000]
    drawn.clear()
    learning_curves([stage2], tmp_path / "curves.png", labels=["two"], continued=False)
    assert drawn["two"] == [400, 800]
    (stage1 / "last.pt").unlink()  # the stage-1 checkpoint is gone: drawn from 0
    assert start_frames(stage2) == 0


def test_success_by_distance_from_an_evaluation_folder(tmp_path, small_world, test_episodes):
    from ksaven.evaluate import evaluate, make_agent
    from ksaven.evaluate.figures import read_evaluation, success_by_distance

    for name in ("random", "oracle"):
        evaluate(
            make_agent(name),
            test_episodes["SH/HS"],
            world=small_world,
            num_envs=8,
            progress=False,
            jsonl=tmp_path / "res" / name / "sh_hs.jsonl",
            tag={"agent": name},
        )
    table = read_evaluation(tmp_path / "res")
    assert sorted(table) == ["oracle", "random"] and len(table["oracle"]["SH/HS"]) == 40
    out = success_by_distance(table, tmp_path / "d.png")
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert cli.main(["render", "difficulty", str(tmp_path / "res")]) == 0
    assert (tmp_path / "res" / "success_by_distance.png").exists()
    with pytest.raises(FileNotFoundError, match="no per-episode results"):
        read_evaluation(tmp_path / "empty")


@pytest.fixture(scope="module")
def sh_hs_results(tmp_path_factory, small_world, test_episodes):
    """A `ksaven evaluate`-style folder: random and oracle on the small world's 40 SH/HS episodes."""
    from ksaven.evaluate import evaluate, make_agent

    res = tmp_path_factory.mktemp("trajectories") / "res"
    for name in ("random", "oracle"):
        evaluate(
            make_agent(name),
            test_episodes["SH/HS"],
            world=small_world,
            num_envs=8,
            progress=False,
            jsonl=res / name / "sh_hs.jsonl",
            tag={"agent": name},
        )
    return res


def test_trajectories_draw_the_paths_of_the_results(sh_hs_results, small_world, test_episodes):
    import dataclasses

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ksaven.evaluate.evaluator import read_results
    from ksaven.evaluate.figures import (
        draw_trajectory,
        oracle_path,
        read_evaluation,
        select_trajectories,
        sound_stop_node,
    )

    walked = {
        name: {r.episode_id: r for r in read_results(sh_hs_results / name / "sh_hs.jsonl")}
        for name in ("random", "oracle")
    }
    table = read_evaluation(sh_hs_results)
    panels = select_trajectories(table, small_world, test_episodes, split="SH/HS", episode_ids=[3, 7, 12])
    assert [p.episode.episode_id for p in panels] == [3, 7, 12]
    for panel in panels:
        i, house = panel.episode.episode_id, small_world.house(panel.episode.house)
        assert list(panel.results) == ["random"] and panel.results["random"].path == walked["random"][i].path
        assert not panel.oracle_planned and panel.oracle_path == walked["oracle"][i].path
        # without the oracle's results its path is planned, and it is the one the oracle walked
        assert oracle_path(house, panel.episode) == walked["oracle"][i].path
        fig, ax = plt.subplots()
        lines = draw_trajectory(ax, house, panel)
        for name in ("random", "oracle"):
            drawn = lines[name].get_xydata()
            assert np.allclose(drawn, house.nav.positions[walked[name][i].path]) and len(drawn) > 1
        assert lines["oracle"].get_linestyle() == "--" and lines["random"].get_linestyle() == "-"
        stopped = [c.get_offsets() for c in ax.collections if c.get_label() == "sound stopped"]
        r = walked["random"][i]
        expected = [house.nav.positions[r.path[r.sound_duration]]] if len(r.path) > r.sound_duration else []
        assert np.allclose(np.reshape(stopped, (-1, 2)), np.reshape(expected, (-1, 2)))
        plt.close(fig)
    r = walked["random"][3]
    assert len(r.path) > r.sound_duration and sound_stop_node(r) == r.path[r.sound_duration]
    assert sound_stop_node(dataclasses.replace(r, sound_duration=len(r.path))) is None  # ended while it sounded
    without_oracle = {"random": table["random"]}
    default = select_trajectories(without_oracle, small_world, test_episodes["SH/HS"])
    assert [p.episode.episode_id for p in default] == [0, 1, 2, 3] and all(p.oracle_planned for p in default)
    assert [p.oracle_path for p in default] == [walked["oracle"][i].path for i in range(4)]


def test_trajectory_figure_from_the_function_and_the_command_line(sh_hs_results, small_world, test_episodes, capsys):
    from ksaven.evaluate.figures import read_evaluation, trajectories

    table = read_evaluation(sh_hs_results)
    out = trajectories(
        table,
        small_world,
        test_episodes,
        sh_hs_results.parent / "t.png",
        split="SH/HS",
        episode_ids=[5],
        agents=["random", "oracle"],
    )
    assert out.read_bytes()[:4] == b"\x89PNG"
    # the command line rebuilds the same world and episode set from the evaluation's options
    argv = ["render", "trajectories", str(sh_hs_results), "--num-houses", "10", "--num-episodes", "40", "--quiet"]
    assert cli.main([*argv, "--split", "SH/HS", "--episode", "3", "--episode", "7"]) == 0
    assert (sh_hs_results / "trajectories_sh_hs.png").read_bytes()[:4] == b"\x89PNG"
    assert cli.main([*argv, "--episode", "99"]) == 2
    assert "episode 99 is not in the results of random on SH/HS; they hold 40 episodes, ids 0..39" in (
        capsys.readouterr().err
    )
    assert cli.main([*argv, "--split", "UH/US"]) == 2
    assert "no results of UH/US; the results hold SH/HS" in capsys.readouterr().err


def test_trajectories_name_what_is_missing_or_mismatched(sh_hs_results, small_world, test_episodes):
    import dataclasses

    from ksaven.evaluate.figures import read_evaluation, select_trajectories

    table = read_evaluation(sh_hs_results)
    missing = r"episode 40 is not in the results of random on SH/HS; they hold 40 episodes, ids 0\.\.39"
    with pytest.raises(ValueError, match=missing):
        select_trajectories(table, small_world, test_episodes, split="SH/HS", episode_ids=[40])
    with pytest.raises(ValueError, match="no results of SH/US; the results hold SH/HS"):
        select_trajectories(table, small_world, test_episodes, split="SH/US")
    with pytest.raises(ValueError, match="no results of greedy on SH/HS; the results hold oracle, random there"):
        select_trajectories(table, small_world, test_episodes, split="SH/HS", agents=["greedy"])
    short = dataclasses.replace(test_episodes["SH/HS"], episodes=test_episodes["SH/HS"].episodes[:5])
    with pytest.raises(ValueError, match=r"episode 7 is not in the episode set of SH/HS \(5 episodes, ids 0\.\.4\)"):
        select_trajectories(table, small_world, short, episode_ids=[7])
    moved = [dataclasses.replace(r, scene_id="house_009") for r in table["random"]["SH/HS"]]
    with pytest.raises(ValueError, match="pass the world and episode options the evaluation used"):
        select_trajectories({"random": {"SH/HS": moved}}, small_world, test_episodes, episode_ids=[2])
