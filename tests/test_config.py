"""Recipe configs: shipped by name, printed as YAML that reads back, written to run folders, loggers checked."""

import argparse
from importlib.metadata import version
from pathlib import Path

import pytest

from ksaven import cli, config
from ksaven.config import (
    config_yaml,
    load_config,
    recipe_main,
    resolve_config,
    run_recipe,
    shipped_configs,
    write_run_config,
)
from ksaven.evaluate.recipe import EvaluateConfig
from ksaven.experiments import ExperimentsConfig
from ksaven.pretrain.audio import AudioPretrainConfig
from ksaven.pretrain.locator import LocatorPretrainConfig
from ksaven.pretrain.vision import VisionPretrainConfig
from ksaven.train.stage0 import Stage0Config
from ksaven.train.stage1 import Stage1Config
from ksaven.train.stage2 import Stage2Config

SCHEMAS = {
    "pretrain_audio": AudioPretrainConfig,
    "pretrain_vision": VisionPretrainConfig,
    "pretrain_locator": LocatorPretrainConfig,
    "stage0": Stage0Config,
    "stage1": Stage1Config,
    "stage2": Stage2Config,
    "evaluate": EvaluateConfig,
    "experiments": ExperimentsConfig,
}


def _recipe(stem: str) -> str:
    return next(r for r in sorted(SCHEMAS, key=len, reverse=True) if stem == r or stem.startswith(r + "_"))


def test_every_shipped_config_belongs_to_a_recipe():
    stems = set(shipped_configs())
    assert {"stage1", "stage1_paper", "stage2_paper", "pretrain_audio_full", "experiments_paper"} <= stems
    assert all(stem == _recipe(stem) or stem.startswith(_recipe(stem) + "_") for stem in stems)


@pytest.mark.parametrize("stem", sorted(shipped_configs()))
def test_a_shipped_config_printed_as_yaml_reads_back_the_same(stem, tmp_path):
    schema = SCHEMAS[_recipe(stem)]
    loaded = load_config(schema, stem, ["out_dir='runs/a b: c'"])  # a string YAML would misread unquoted
    (tmp_path / "printed.yaml").write_text(config_yaml(loaded))
    assert load_config(schema, tmp_path / "printed.yaml") == loaded


def test_names_resolve_to_the_shipped_files_and_paths_still_work(tmp_path):
    paper = shipped_configs()["stage1_paper"]
    assert paper.parent.name == "configs" and paper.parent.parent.name == "ksaven"
    assert resolve_config("paper", "stage1") == resolve_config("stage1_paper") == paper
    assert resolve_config("stage1", "stage1") == shipped_configs()["stage1"]
    assert resolve_config(str(paper)) == paper and resolve_config(None) is None
    assert resolve_config("mine.yaml") == Path("mine.yaml") and resolve_config("runs/a") == Path("runs/a")  # paths
    with pytest.raises(
        ValueError,
        match=r"unknown config 'papr' for stage1; the shipped ones are stage1, paper; or "
        r"give the path of a YAML file",
    ):
        resolve_config("papr", "stage1")
    with pytest.raises(ValueError, match="unknown config 'full' for stage1"):  # pretrain_audio's, not stage 1's
        load_config(Stage1Config, "full", recipe="stage1")
    with pytest.raises(FileNotFoundError, match="none.yaml does not exist"):
        load_config(Stage1Config, tmp_path / "none.yaml")


def test_the_cli_and_a_recipe_take_a_name_and_print_yaml_that_reads_back(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # names do not depend on the working directory
    assert cli.main(["train", "stage1", "--config", "paper", "--print-config", "num_envs=3"]) == 0
    (tmp_path / "printed.yaml").write_text(capsys.readouterr().out)
    printed = load_config(Stage1Config, "printed.yaml")
    assert printed == load_config(Stage1Config, "stage1_paper", ["num_envs=3"]) and printed.model.d_model == 256
    assert (
        recipe_main(
            Stage2Config, None, description="", default_config="stage2", argv=["--config", "paper", "--print-config"]
        )
        == 0
    )
    (tmp_path / "stage2.yaml").write_text(capsys.readouterr().out)
    assert load_config(Stage2Config, "stage2.yaml") == load_config(Stage2Config, "stage2_paper")
    assert cli.main(["pretrain", "audio", "--config", "stage1"]) == 2
    assert (
        "unknown config 'stage1' for pretrain_audio; the shipped ones are pretrain_audio, full"
        in capsys.readouterr().err
    )


def test_ksaven_version(capsys):
    with pytest.raises(SystemExit) as exit:
        cli.main(["--version"])
    assert exit.value.code == 0 and capsys.readouterr().out == f"ksaven {version('ksaven')}\n"


@pytest.mark.parametrize("schema", [Stage0Config, Stage1Config, Stage2Config])
def test_a_training_run_folder_gets_its_config_yaml_from_the_main_process_only(schema, tmp_path, monkeypatch):
    resolved = load_config(schema, overrides=[f"out_dir={tmp_path}/run", "world_seed=3"])
    monkeypatch.setenv("RANK", "1")
    assert write_run_config(resolved) is None and not (tmp_path / "run").exists()
    monkeypatch.setenv("RANK", "0")
    assert write_run_config(resolved) == tmp_path / "run" / "config.yaml"
    assert load_config(schema, tmp_path / "run" / "config.yaml") == resolved


def test_a_refused_training_run_leaves_no_folder(tmp_path):
    """The stages write config.yaml after their own checks (a tiny run's folder has it: tests/recipes)."""
    from ksaven.train.stage1 import run_stage1

    config = load_config(Stage1Config, overrides=[f"out_dir={tmp_path}/run", f"audio_checkpoint={tmp_path}/none.pt"])
    with pytest.raises(FileNotFoundError, match="audio_checkpoint"):
        run_stage1(config, progress=False)
    assert not (tmp_path / "run").exists()


def test_print_config_writes_nothing(tmp_path, capsys):
    resolved = load_config(Stage1Config, overrides=[f"out_dir={tmp_path}/run"])
    assert run_recipe(None, resolved, argparse.Namespace(print_config=True)) == 0
    assert capsys.readouterr().out == config_yaml(resolved) and not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "schema, field",
    [
        (Stage1Config, "ppo.logger"),
        (Stage2Config, "imitation.logger"),
        (Stage0Config, "imitation.logger"),
        (AudioPretrainConfig, "train.logger"),
    ],
)
def test_an_unknown_logger_fails_when_the_config_loads(schema, field, tmp_path):
    with pytest.raises(
        ValueError,
        match=rf"{field}='tensorbord' is not a logger; choose one of 'csv', 'tensorboard', "
        r"'wandb', 'mlflow'",
    ):
        load_config(schema, overrides=[f"{field}=tensorbord"])
    (tmp_path / "c.yaml").write_text(f"{field.split('.')[0]}:\n  logger: comet\n")
    with pytest.raises(ValueError, match=f"bad config for {schema.__name__}: {field}='comet'"):
        load_config(schema, tmp_path / "c.yaml")
    for off in ("''", "none", "csv"):
        load_config(schema, overrides=[f"{field}={off}"])


def test_a_logger_whose_package_is_missing_is_named(monkeypatch):
    monkeypatch.setattr(config.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(ValueError, match=r"ppo.logger='wandb' needs the wandb package: pip install wandb"):
        load_config(Stage1Config, overrides=["ppo.logger=wandb"])
    monkeypatch.setattr(config.importlib.util, "find_spec", lambda name: object())
    assert load_config(Stage1Config, overrides=["ppo.logger=mlflow"]).ppo.logger == "mlflow"


def test_make_logger_is_torchrls(tmp_path):
    from torchrl.record.loggers import CSVLogger

    from ksaven.pretrain.loop import make_logger

    logger = make_logger("csv", tmp_path, "logs")
    assert isinstance(logger, CSVLogger)
    logger.log_scalar("train/loss", 0.5, step=1)
    assert (tmp_path / "logs" / "scalars" / "train" / "loss.csv").read_text().strip() == "1,0.5"
    assert make_logger("", tmp_path, "logs") is None and make_logger("none", tmp_path, "logs") is None
    with pytest.raises(ValueError, match="'neptune' is not a logger"):
        make_logger("neptune", tmp_path, "logs")


@pytest.mark.parametrize(
    "schema, override, message",
    [
        (Stage1Config, "ppo.checkpoint_every=0", "ppo.checkpoint_every=0 must be at least 1"),
        (Stage1Config, "ppo.minibatches=0", "ppo.minibatches=0 must be at least 1"),
        (Stage1Config, "ppo.frames_per_batch=0", "ppo.frames_per_batch=0 must be at least 1"),
        (Stage1Config, "num_envs=0", "num_envs=0 must be at least 1"),
        (Stage1Config, "ppo.total_frames=-5", "ppo.total_frames=-5 must be at least 1"),
        (Stage1Config, "ppo.lr=-0.001", "ppo.lr=-0.001 must be >= 0"),
        (Stage1Config, "ppo.max_grad_norm=0", "ppo.max_grad_norm=0.0 must be > 0"),
        (Stage1Config, "world_seed=-1", "world_seed=-1 must be >= 0"),
        (Stage1Config, "ppo.gamma=1.5", "ppo.gamma=1.5 must lie in"),
        (Stage0Config, "imitation.batch_size=0", "imitation.batch_size=0 must be at least 1"),
        (AudioPretrainConfig, "data.num_houses=0", "data.num_houses=0 must be at least 1"),
        (VisionPretrainConfig, "train.lr=-1", "train.lr=-1.0 must be >= 0"),
        (EvaluateConfig, "num_episodes=0", "num_episodes=0 must be at least 1"),
    ],
)
def test_a_value_outside_its_domain_is_named_when_the_config_loads(schema, override, message):
    with pytest.raises(ValueError, match=f"bad config for {schema.__name__}: {message}"):
        load_config(schema, None, [override])


@pytest.mark.parametrize(
    "text, message", [("- 1\n- 2\n", "holds a list; a config is a mapping"), ("ppo: {lr: [\n", ":2 is not valid YAML")]
)
def test_a_yaml_file_that_is_not_a_config_is_named(tmp_path, text, message):
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(ValueError, match=message):
        load_config(Stage1Config, tmp_path / "bad.yaml")
