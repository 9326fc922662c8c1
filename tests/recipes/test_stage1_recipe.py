"""recipes/stage1.py as a user runs it: its YAML mirrors the dataclass, missing checkpoints are named, it trains."""

import os
import subprocess
import sys
from pathlib import Path

from ksaven.config import config_dict, load_config
from ksaven.train.stage1 import Stage1Config

RECIPES = Path(__file__).resolve().parents[2] / "recipes"


def recipe(*args, cwd):
    return subprocess.run(
        [sys.executable, str(RECIPES / "stage1.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=os.environ.copy(),
        timeout=600,
    )


def test_the_default_yamls_are_the_dataclass_defaults():
    from ksaven.train.stage2 import Stage2Config

    assert config_dict(load_config(Stage1Config, "stage1")) == config_dict(Stage1Config())
    assert load_config(Stage1Config, "stage1_paper").model.d_model == 256
    assert config_dict(load_config(Stage2Config, "stage2")) == config_dict(Stage2Config())
    assert load_config(Stage2Config, "stage2_paper").memory_size == 150
    for schema, name in ((Stage1Config, "stage1_paper"), (Stage2Config, "stage2_paper")):  # SAVi's PPO
        ppo = load_config(schema, name).ppo
        assert (ppo.epochs, ppo.minibatches, ppo.lr, ppo.curriculum) == (2, 2, 2.5e-4, []), name
    assert Stage1Config().ppo.curriculum and not Stage2Config().ppo.curriculum
    assert (Stage2Config().ppo.epochs, Stage2Config().ppo.lr) == (2, 2.5e-4)  # stage 2 fine-tunes with SAVi's PPO


def test_stage2_without_a_stage1_checkpoint_is_named(tmp_path):
    run = subprocess.run(
        [sys.executable, str(RECIPES / "stage2.py"), f"stage1_checkpoint={tmp_path}/none.pt"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=os.environ.copy(),
        timeout=600,
    )
    assert run.returncode == 2 and "recipes/stage1.py" in run.stderr and "Traceback" not in run.stderr


def test_missing_checkpoints_and_bad_variants_are_named(tmp_path):
    run = recipe(f"out_dir={tmp_path}/a", cwd=tmp_path)
    assert run.returncode == 2 and "pretrain_audio.py" in run.stderr and "Traceback" not in run.stderr
    run = recipe("variant=k-saven", cwd=tmp_path)
    assert run.returncode == 2 and "unknown variant 'k-saven'" in run.stderr


def test_a_tiny_stage1_run_trains_and_checkpoints(tmp_path, fake_checkpoints):
    audio, vision = fake_checkpoints
    run = recipe(
        f"out_dir={tmp_path}/run",
        f"audio_checkpoint={audio}",
        f"vision_checkpoint={vision}",
        "num_envs=2",
        "num_houses=6",
        "max_steps=8",
        "model.d_model=16",
        "model.location_width=4",
        "ppo.total_frames=16",
        "ppo.frames_per_batch=16",
        "ppo.logger=''",
        "--quiet",
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert "'frames': 16" in run.stdout and (tmp_path / "run" / "last.pt").exists()
    written = load_config(Stage1Config, tmp_path / "run" / "config.yaml")  # the run folder has its config
    assert (written.out_dir, written.num_envs, written.ppo.total_frames) == (f"{tmp_path}/run", 2, 16)


def test_a_shipped_config_by_name_from_any_folder_prints_yaml_that_reads_back(tmp_path):
    run = recipe("--config", "paper", "--print-config", "num_envs=3", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    (tmp_path / "printed.yaml").write_text(run.stdout)
    assert load_config(Stage1Config, tmp_path / "printed.yaml") == load_config(
        Stage1Config, "stage1_paper", ["num_envs=3"]
    )
    run = recipe("--config", "papr", cwd=tmp_path)
    assert run.returncode == 2 and "unknown config 'papr' for stage1; the shipped ones are stage1, paper" in run.stderr
