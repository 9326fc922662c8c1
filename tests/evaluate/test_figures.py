"""Learning curves from training logs."""

import numpy as np
import pytest

from ksaven import cli
from ksaven.evaluate.figures import learning_curves, read_scalar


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


def test_success_by_distance_from_an_evaluation_folder(tmp_path, small_world, test_episodes):
    from ksaven.evaluate import evaluate, make_agent
    from ksaven.evaluate.figures import read_evaluation, success_by_distance

    for name in ("random", "oracle"):
        evaluate(make_agent(name), test_episodes["SH/HS"], world=small_world, num_envs=8, progress=False,
                 jsonl=tmp_path / "res" / name / "sh_hs.jsonl", tag={"agent": name})  # fmt: skip
    table = read_evaluation(tmp_path / "res")
    assert sorted(table) == ["oracle", "random"] and len(table["oracle"]["SH/HS"]) == 40
    out = success_by_distance(table, tmp_path / "d.png")
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert cli.main(["render", "difficulty", str(tmp_path / "res")]) == 0
    assert (tmp_path / "res" / "success_by_distance.png").exists()
    with pytest.raises(FileNotFoundError, match="no per-episode results"):
        read_evaluation(tmp_path / "empty")
