"""ksaven.pipelines.runner: a stage whose last.pt holds its frames is not trained again, one that does not is,
the evaluation hears each cell's frames, a stopped run ends the loop, and a checkpoint of another config is refused."""

import pytest

from ksaven.checkpoints import save_checkpoint
from ksaven.pipelines import runner
from ksaven.pipelines.configs import stage_configs
from ksaven.progress import StepTimer

STAGES = dict(
    audio_checkpoint="a.pt",
    vision_checkpoint="",
    world_seed=0,
    num_houses=6,
    num_envs=4,
    frames_per_batch=24,
    memory_size=4,
    ppo=dict(eval_every=0),
    stage1_ppo={},
)


def _trained(path, frames: int, config=None) -> None:
    save_checkpoint(path, {"frames": frames, "config": config or {}}, "ppo")


def test_trained_stages_are_kept_the_others_trained_and_the_cells_evaluated(tmp_path, monkeypatch, capsys):
    configs = {}
    for cell in ("savi", "ksaven"):
        configs.update(
            {(cell, s): c for s, c in stage_configs(tmp_path / cell, cell, {0: 96, 1: 48}, **STAGES).items()}
        )
    _trained(tmp_path / "savi" / "stage0" / "last.pt", 96)
    _trained(tmp_path / "savi" / "stage1" / "last.pt", 48)
    _trained(tmp_path / "ksaven" / "stage0" / "last.pt", 30)  # shorter than asked: trains on
    runs = []

    def fake(stage):
        def run(config, *, resume, progress):
            runs.append((config.out_dir, resume))
            return {"frames": runner.stage_frames(config, stage)}

        return run

    for stage in (0, 1):
        monkeypatch.setitem(runner.STAGE_RUNS, stage, fake(stage))
    heard = []
    trained = runner.train_cells(
        configs,
        {"savi": "savi cell", "ksaven": "ksaven cell"},
        StepTimer(),
        evaluate=lambda cell, frames: heard.append((cell, frames)) or ["evaluated"],
    )
    assert runs == [(str(tmp_path / "ksaven" / "stage0"), "auto"), (str(tmp_path / "ksaven" / "stage1"), "auto")]
    assert heard == [("savi", {0: 96, 1: 48}), ("ksaven", {0: 96, 1: 48})] and not trained.interrupted
    printed = capsys.readouterr().out
    assert "stage 0 already trained (96 frames); stage 1 already trained (48 frames); evaluated" in printed
    assert "stage 0 trained to 96 frames; stage 1 trained to 48 frames; evaluated" in printed


def test_a_stopped_run_ends_the_loop(tmp_path, monkeypatch, capsys):
    configs = {("savi", s): c for s, c in stage_configs(tmp_path, "savi", {1: 48, 2: 24}, **STAGES).items()}
    monkeypatch.setitem(runner.STAGE_RUNS, 1, lambda config, **_: {"frames": 24, "interrupted": "SIGTERM"})
    monkeypatch.setitem(runner.STAGE_RUNS, 2, lambda config, **_: pytest.fail("stage 2 ran after stage 1 stopped"))
    trained = runner.train_cells(configs, {"savi": "savi"}, StepTimer(), evaluate=lambda *_: pytest.fail("evaluated"))
    assert trained.interrupted == "SIGTERM" and trained.frames == {}
    assert "stage 1 stopped at 24 frames (SIGTERM); rerun the same command to continue" in capsys.readouterr().out


def test_a_checkpoint_of_another_config_is_refused_but_not_for_free_keys(tmp_path):
    config = stage_configs(tmp_path, "savi", {1: 48}, **STAGES)[1]
    path = tmp_path / "stage1" / "last.pt"
    same = {"out_dir": "elsewhere", "ppo": {"total_frames": 10, "epochs": config.ppo.epochs}}
    runner.check_same_run(config, path, {"config": same})
    other = {"ppo": {"epochs": config.ppo.epochs + 1}}
    with pytest.raises(ValueError, match=r"differs in \{'ppo.epochs': \(3, 2\)\}"):
        runner.check_same_run(config, path, {"config": other})
    assert runner.trained_frames(tmp_path / "none.pt") == 0
    _trained(path, 48)
    assert runner.trained_frames(path) == 48
