"""The pretraining recipes as a user runs them: their YAML mirrors the dataclasses, they run, they resume."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ksaven.config import config_dict, load_config
from ksaven.pretrain.audio import AudioPretrainConfig
from ksaven.pretrain.vision import VisionPretrainConfig

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
TINY_AUDIO = ["data.train=24", "data.val=8", "data.test=8", "data.unheard=8", "data.shard_size=8", "data.workers=0",
              "data.num_houses=10", "model.width=4", "train.batch_size=8", "train.patience=5"]  # fmt: skip


@pytest.mark.parametrize("name, schema", [("pretrain_audio", AudioPretrainConfig), ("pretrain_vision", VisionPretrainConfig)])
def test_the_default_yaml_is_the_dataclass_defaults(name, schema):
    assert config_dict(load_config(schema, name)) == config_dict(schema())
    full = load_config(schema, f"{name}_full")  # every key of the full config exists
    assert full.model.width == 64


def recipe(name, *args, cwd):
    return subprocess.run([sys.executable, str(RECIPES / f"{name}.py"), *args], capture_output=True, text=True,
                          cwd=cwd, env=os.environ.copy(), timeout=600)  # fmt: skip


def test_a_bad_value_is_named_without_a_traceback(tmp_path):
    run = recipe("pretrain_audio", "data.protocol=loose", f"out_dir={tmp_path}/a", cwd=tmp_path)
    assert run.returncode == 2 and "unknown protocol 'loose'" in run.stderr and "Traceback" not in run.stderr
    run = recipe("pretrain_audio", "train.epochs=many", cwd=tmp_path)
    assert run.returncode == 2 and "epochs" in run.stderr and "Traceback" not in run.stderr


def test_the_audio_recipe_runs_and_resumes_exactly(tmp_path):
    first = recipe("pretrain_audio", *TINY_AUDIO, "train.epochs=1", f"out_dir={tmp_path}/r", "--quiet", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "test accuracy" in first.stdout and (tmp_path / "r" / "config.yaml").exists()
    resumed = recipe("pretrain_audio", *TINY_AUDIO, "train.epochs=2", f"out_dir={tmp_path}/r", "--resume", "--quiet",
                     cwd=tmp_path)  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    straight = recipe("pretrain_audio", *TINY_AUDIO, "train.epochs=2", f"out_dir={tmp_path}/s",
                      f"data_dir={tmp_path}/r/data", "--quiet", cwd=tmp_path)  # fmt: skip
    assert straight.returncode == 0, straight.stderr
    import torch

    history = torch.load(tmp_path / "r" / "last.pt", weights_only=True)["history"]
    expected = torch.load(tmp_path / "s" / "last.pt", weights_only=True)["history"]
    assert len(history) == 2
    assert history[1]["train/loss"] == pytest.approx(expected[1]["train/loss"], rel=1e-5)
    assert json.loads((tmp_path / "r" / "report.json").read_text())["epochs_run"] == 2
