"""recipes/experiments.py: its YAML mirrors the dataclass, a tiny grid trains every cell's stages, evaluates them
and writes the tables, a second run retrains nothing, the settings and tables of a larger grid, and bad values
(and a grid that does not fit the runs already there) are refused before anything runs."""

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ksaven.config import config_dict, load_config
from ksaven.evaluate import EpisodeResult
from ksaven.experiments import (
    Cell,
    ExperimentsConfig,
    cells,
    check_config,
    experiment_tables,
    grid_configs,
    run_experiments,
    settings,
)
from ksaven.train.stage1 import AgentModelConfig

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
TINY = dict(
    variants=["savi", "audiogoal"],
    num_houses=6,
    audio_spectrograms=48,
    audio_epochs=1,
    audio_width=4,
    audio_workers=0,
    stage1_frames=48,
    stage2_frames=24,
    num_envs=4,
    frames_per_batch=24,
    memory_size=4,
    splits=["UH/US"],
    num_episodes=3,
    eval_envs=3,
    model=AgentModelConfig(d_model=16, heads=2, location_width=4, hidden=16),
)


def test_the_default_yaml_is_the_dataclass_defaults():
    loaded = load_config(ExperimentsConfig, "experiments")
    assert config_dict(loaded) == config_dict(ExperimentsConfig())
    paper = load_config(ExperimentsConfig, "experiments_paper")
    assert paper.stage1_frames + paper.stage2_frames == 300_000_000 and paper.memory_size == 150
    assert (paper.model.d_model, paper.num_episodes, paper.num_houses, paper.audio_width) == (256, 1000, 85, 64)
    assert (paper.epochs, paper.minibatches, paper.lr, paper.curriculum) == (2, 2, 2.5e-4, [])  # SAVi's PPO


@pytest.mark.slow  # minutes on 2 cores: the grid composes the stage and evaluation recipes tested on their own
def test_a_tiny_grid_trains_evaluates_tabulates_and_a_second_run_retrains_nothing(tmp_path, capsys):
    from ksaven.checkpoints import load_checkpoint

    root = tmp_path / "grid"
    config = ExperimentsConfig(out_dir=str(root), **TINY)
    out = run_experiments(config, progress=False)
    printed = capsys.readouterr().out
    assert out["cells"] == 2 and "[cell 1/2] audiogoal seed 0 (strict protocol, default sounds)" in printed
    cell = root / "cells" / "strict-default"
    for variant, stage, frames in (("savi", 1, 48), ("savi", 2, 24), ("audiogoal", 1, 72)):  # the GRU: 48 + 24
        state = load_checkpoint(cell / variant / "seed0" / f"stage{stage}" / "last.pt", "ppo")
        assert (state["variant"], state["stage"], state["frames"]) == (variant, stage, frames)
    assert not (cell / "audiogoal" / "seed0" / "stage2").exists()
    trained = {
        stage: load_checkpoint(cell / "savi" / "seed0" / f"stage{stage}" / "last.pt", "ppo")["config"]["ppo"]
        for stage in (1, 2)
    }
    assert trained[1]["curriculum"] == [[0.25, 6.0], [0.5, 10.0]] and trained[2]["curriculum"] == []
    assert (trained[1]["epochs"], trained[1]["minibatches"], trained[1]["lr"]) == (4, 4, 5e-4)  # the small PPO
    assert (trained[2]["epochs"], trained[2]["minibatches"], trained[2]["lr"]) == (2, 2, 2.5e-4)  # SAVi's
    assert (root / "classifiers" / "audio-strict-default" / "report.md").exists()
    assert not (root / "classifiers" / "vision-strict").exists()  # no variant here has GEN^v
    for stage in (1, 2):  # savi's stage 1 is evaluated too, for the stages table
        assert (cell / "savi" / "seed0" / "evaluation" / f"stage{stage}" / "uh_us.jsonl").read_text().count("\n") == 3

    tables = out["tables"]
    assert list(tables) == ["table1", "stages"]  # no ablation variant, one protocol, one families
    assert list(tables["table1"]) == ["Random", "AudioGoal", "SAVi", "Oracle (reference)"]
    assert tables["table1"]["Oracle (reference)"]["UH/US"]["SR"] == 100.0
    assert all(row["UH/US"]["n"] == 3 and "SR low" in row["UH/US"] for row in tables["table1"].values())
    assert list(tables["stages"]) == ["SAVi stage 1", "SAVi stage 2"]
    for name in tables:
        for suffix in ("md", "csv", "tex"):
            assert (root / "tables" / f"{name}.{suffix}").exists()
    assert "| SAVi |" in (root / "tables" / "table1.md").read_text()
    assert "## Table 1" in (root / "tables" / "tables.md").read_text()
    assert json.loads((root / "tables" / "tables.json").read_text())["tables"]["table1"]["SAVi"]["UH/US"]["n"] == 3

    stamps = {p: p.stat().st_mtime_ns for p in root.rglob("*.pt")}
    again = run_experiments(config, progress=False)
    assert {p: p.stat().st_mtime_ns for p in root.rglob("*.pt")} == stamps  # nothing retrained
    assert capsys.readouterr().out.count("already trained") == 1 + 3  # the classifier, savi's 2 stages, audiogoal's
    assert again["tables"] == tables  # the evaluations are read back from their JSONL

    # more frames: the stages resume from their checkpoints and the evaluations of the old ones are run again
    longer = run_experiments(dataclasses.replace(config, stage2_frames=48), progress=False)
    printed = capsys.readouterr().out
    assert "stage 1 already trained (48 frames); stage 2 trained to 48 frames" in printed  # savi
    assert "stage 1 trained to 96 frames" in printed  # audiogoal: 48 + 48
    assert printed.count("results of an earlier checkpoint dropped") == 2
    savi = cell / "savi" / "seed0"
    assert (savi / "stage1" / "last.pt").stat().st_mtime_ns == stamps[savi / "stage1" / "last.pt"]
    assert json.loads((savi / "evaluation" / "stage2" / "uh_us.jsonl.meta.json").read_text())["tag"]["frames"] == 48
    assert longer["tables"]["stages"]["SAVi stage 1"] == tables["stages"]["SAVi stage 1"]
    stamps = {p: p.stat().st_mtime_ns for p in root.rglob("*.pt")}
    config = dataclasses.replace(config, stage2_frames=48)

    # a grid that does not fit what is there is refused before anything runs
    with pytest.raises(ValueError, match=r"trained with another config .*'model.d_model': \(16, 32\)"):
        run_experiments(
            dataclasses.replace(config, model=AgentModelConfig(d_model=32, heads=2, location_width=4, hidden=16)),
            progress=False,
        )
    with pytest.raises(ValueError, match="stage 1 has 48 frames and is asked for 96, but its stage 2"):
        run_experiments(dataclasses.replace(config, stage1_frames=96), progress=False)
    assert {p: p.stat().st_mtime_ns for p in root.rglob("*.pt")} == stamps


def test_settings_cells_and_step_configs_of_a_larger_grid(tmp_path):
    config = ExperimentsConfig(
        out_dir=str(tmp_path),
        variants=["ksaven", "audiogoal"],
        seeds=[0, 1],
        protocols=["strict", "paper"],
        families=["default", "shuffled"],
    )
    assert settings(config) == [("strict", "default"), ("paper", "default"), ("strict", "shuffled")]
    grid = cells(config)
    assert len(grid) == 3 * 2 * 2 and grid[0] == Cell("audiogoal", 0, "strict", "default")  # the paper's order
    configs = grid_configs(config)
    shuffled = configs[Cell("ksaven", 1, "strict", "shuffled"), 2]
    assert (shuffled.families, shuffled.ppo.seed, shuffled.ppo.total_frames) == ("shuffled", 1, 38_400)
    assert shuffled.audio_checkpoint == str(tmp_path / "classifiers" / "audio-strict-shuffled" / "best.pt")
    assert shuffled.vision_checkpoint == str(tmp_path / "classifiers" / "vision-strict" / "best.pt")
    cell = tmp_path / "cells" / "strict-shuffled" / "ksaven" / "seed1"
    assert shuffled.stage1_checkpoint == str(cell / "stage1" / "last.pt") and shuffled.out_dir == str(cell / "stage2")
    paper = configs[Cell("audiogoal", 0, "paper", "default"), 1]
    assert paper.audio_checkpoint.endswith("audio-paper-default/best.pt") and paper.ppo.total_frames == 32_000 + 38_400
    assert (Cell("audiogoal", 0, "paper", "default"), 2) not in configs
    assert configs["pretrain_audio", "strict", "shuffled"].data.families == "shuffled"
    assert (
        configs["pretrain_vision", "paper"].data.protocol == "paper"
        and ("pretrain_audio", "paper", "shuffled") not in configs
    )


def _results(success: float, n: int = 4) -> list:
    return [
        EpisodeResult(
            episode_id=i,
            split="UH/US",
            scene_id="house_004",
            object_category="chair",
            success=success,
            spl=success,
            sna=success,
            distance_to_goal=1.0 - success,
            sws=success,
            num_actions=5,
            path_length=2.0,
            geodesic_distance=2.0,
            num_action_optimal=4,
            sound_duration=10,
            path=[0],
        )
        for i in range(n)
    ]


def test_the_tables_of_several_seeds_protocols_and_families():
    config = ExperimentsConfig(
        variants=["ksaven", "ksaven-gen-b", "savi"],
        seeds=[0, 1],
        protocols=["strict", "paper"],
        families=["default", "shuffled"],
        splits=["UH/US"],
    )
    results = {(cell, stage): {"UH/US": _results(float(cell.seed))} for cell in cells(config) for stage in cell.stages}
    reference = {"random": {"UH/US": {"SR": 1.0}}, "oracle": {"UH/US": {"SR": 100.0}}}
    tables = experiment_tables(config, results, reference)
    assert list(tables) == ["table1", "table2", "stages", "protocols", "families"]
    assert list(tables["table1"]) == ["Random", "SAVi", "K-SAVEN (full)", "Oracle (reference)"]
    assert list(tables["table2"]) == ["K-SAVEN only-GEN^b", "K-SAVEN (full)"]
    assert list(tables["protocols"])[:2] == ["SAVi (strict)", "SAVi (paper)"]
    assert list(tables["families"])[-2:] == ["K-SAVEN (full) (default sounds)", "K-SAVEN (full) (shuffled sounds)"]
    row = tables["table1"]["SAVi"]["UH/US"]
    assert row["seeds"] == 2 and row["SR"] == 50.0 and [s["SR"] for s in row["per seed"]] == [0.0, 100.0]


def test_bad_values_are_refused_before_anything_runs(tmp_path):
    for change, message in (
        (dict(variants=["k-saven"]), r"unknown variant 'k-saven'; choose from \('audiogoal'"),
        (dict(variants=["random"]), "random is not trained"),
        (dict(protocols=["loose"]), r"unknown protocol 'loose'; choose from \('strict', 'paper'\)"),
        (dict(families=["mixed"]), "unknown sound families 'mixed'; choose from"),
        (dict(seeds=[0, 0]), r"seeds: \[0\] given more than once"),
        (dict(seeds=[]), "seeds"),
        (dict(splits=["XX/YY"]), "XX/YY"),
        (dict(memory_size=1), "memory_size=1"),
        (dict(num_houses=3), "num_houses=3"),
        (dict(device="tpu"), "device='tpu'"),
        (dict(model=AgentModelConfig(d_model=10, heads=4)), "multiple of model.heads"),
    ):
        config = ExperimentsConfig(out_dir=str(tmp_path / "grid"), **{**TINY, **change})
        with pytest.raises(ValueError, match=message):
            check_config(config)
        with pytest.raises(ValueError, match=message):
            run_experiments(config, progress=False)
        assert not (tmp_path / "grid").exists()
    run = subprocess.run(
        [sys.executable, str(RECIPES / "experiments.py"), "variants=[savi,k-saven]", "out_dir=grid"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=os.environ.copy(),
        timeout=600,
    )
    assert run.returncode == 2 and "unknown variant 'k-saven'" in run.stderr and "Traceback" not in run.stderr
    assert not (tmp_path / "grid").exists()
