"""The pretraining recipes as a user runs them: their YAML mirrors the dataclasses, they run, they resume."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ksaven.config import config_dict, load_config
from ksaven.pretrain.audio import AudioPretrainConfig
from ksaven.pretrain.locator import LocatorPretrainConfig
from ksaven.pretrain.vision import VisionPretrainConfig

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
TINY_AUDIO = [
    "data.train=24",
    "data.val=8",
    "data.test=8",
    "data.unheard=8",
    "data.shard_size=8",
    "data.workers=0",
    "data.num_houses=10",
    "model.width=4",
    "train.batch_size=8",
    "train.patience=5",
]


@pytest.mark.parametrize(
    "name, schema", [("pretrain_audio", AudioPretrainConfig), ("pretrain_vision", VisionPretrainConfig)]
)
def test_the_default_yaml_is_the_dataclass_defaults(name, schema):
    assert config_dict(load_config(schema, name)) == config_dict(schema())
    full = load_config(schema, f"{name}_full")  # every key of the full config exists
    assert full.model.width == 64


def test_the_locator_yaml_is_the_dataclass_defaults():
    assert config_dict(load_config(LocatorPretrainConfig, "pretrain_locator")) == config_dict(LocatorPretrainConfig())


def recipe(name, *args, cwd):
    return subprocess.run(
        [sys.executable, str(RECIPES / f"{name}.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=os.environ.copy(),
        timeout=600,
    )


def test_a_bad_value_is_named_without_a_traceback(tmp_path):
    run = recipe("pretrain_audio", "data.protocol=loose", f"out_dir={tmp_path}/a", cwd=tmp_path)
    assert run.returncode == 2 and "unknown protocol 'loose'" in run.stderr and "Traceback" not in run.stderr
    run = recipe("pretrain_audio", "train.epochs=many", cwd=tmp_path)
    assert run.returncode == 2 and "epochs" in run.stderr and "Traceback" not in run.stderr


def test_the_audio_recipe_runs_and_resumes_exactly(tmp_path):
    first = recipe("pretrain_audio", *TINY_AUDIO, "train.epochs=1", f"out_dir={tmp_path}/r", "--quiet", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "test accuracy" in first.stdout and (tmp_path / "r" / "config.yaml").exists()
    resumed = recipe(
        "pretrain_audio", *TINY_AUDIO, "train.epochs=2", f"out_dir={tmp_path}/r", "--resume", "--quiet", cwd=tmp_path
    )
    assert resumed.returncode == 0, resumed.stderr
    straight = recipe(
        "pretrain_audio",
        *TINY_AUDIO,
        "train.epochs=2",
        f"out_dir={tmp_path}/s",
        f"data_dir={tmp_path}/r/data",
        "--quiet",
        cwd=tmp_path,
    )
    assert straight.returncode == 0, straight.stderr
    import torch

    history = torch.load(tmp_path / "r" / "last.pt", weights_only=True)["history"]
    expected = torch.load(tmp_path / "s" / "last.pt", weights_only=True)["history"]
    assert len(history) == 2
    assert history[1]["train/loss"] == pytest.approx(expected[1]["train/loss"], rel=1e-5)
    assert json.loads((tmp_path / "r" / "report.json").read_text())["epochs_run"] == 2


def test_the_locator_from_the_command_line_trains_an_agents_frozen_predictor(tmp_path, fake_checkpoints, capsys):
    """``ksaven pretrain locator``, then a stage-0 run with ``model.locator_checkpoint``: the agent's predictor
    is the pretrained one, unchanged by training, and the agent loads without the file (its weights carry it)."""
    import torch

    from ksaven import cli
    from ksaven.checkpoints import load_checkpoint
    from ksaven.evaluate.trained import load_trained_agent
    from ksaven.train.stage0 import Stage0Config, run_stage0

    tiny = [a for a in TINY_AUDIO if not a.startswith(("data.unheard", "data.num_houses"))]
    code = cli.main(
        [
            "pretrain",
            "locator",
            *tiny,
            "data.unheard=0",
            "train.epochs=1",
            f"out_dir={tmp_path}/loc",
            "--num-houses",
            "6",
            "--quiet",
        ]
    )
    assert code == 0 and "Location predictor" in capsys.readouterr().out
    pretrained = load_checkpoint(tmp_path / "loc" / "best.pt", "location_predictor")["model"]
    audio, vision = fake_checkpoints
    config = load_config(
        Stage0Config,
        "stage0",
        [
            f"out_dir={tmp_path}/s0",
            f"audio_checkpoint={audio}",
            f"vision_checkpoint={vision}",
            "variant=savi",
            "num_envs=2",
            "num_houses=6",
            "max_steps=12",
            "model.d_model=16",
            "model.location_width=4",
            f"model.locator_checkpoint={tmp_path}/loc/best.pt",
            "imitation.total_frames=48",
            "imitation.frames_per_batch=24",
            "imitation.teacher=[1.0,0.0]",
            "imitation.batch_size=16",
            "imitation.logger=''",
        ],
    )
    run_stage0(config, progress=False)
    trained = load_checkpoint(tmp_path / "s0" / "last.pt", "ppo")["model"]
    for name, value in pretrained.items():
        torch.testing.assert_close(trained[f"locator.{name}"], value)
    (tmp_path / "loc" / "best.pt").unlink()
    agent = load_trained_agent(tmp_path / "s0" / "last.pt")
    torch.testing.assert_close(agent.net.locator.state_dict()["net.fc.weight"], pretrained["net.fc.weight"])
