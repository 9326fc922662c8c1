"""recipes/evaluate.py as a user runs it: its YAML mirrors the dataclass, it aggregates seeds, compares two agents,
resumes, names bad values, and gives the tables ``ksaven evaluate`` gives."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ksaven.config import config_dict, load_config
from ksaven.evaluate.recipe import EvaluateConfig

RECIPES = Path(__file__).resolve().parents[2] / "recipes"
TINY = ["num_houses=10", "num_episodes=4", "splits=[UH/US]", "num_envs=4"]


def recipe(*args, cwd):
    return subprocess.run(
        [sys.executable, str(RECIPES / "evaluate.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=os.environ.copy(),
        timeout=600,
    )


def test_the_default_yaml_is_the_dataclass_defaults():
    loaded = load_config(EvaluateConfig, "evaluate")
    assert config_dict(loaded) == config_dict(EvaluateConfig())


def test_seeds_and_a_comparison_resume_and_match_the_command_line(tmp_path, monkeypatch, capsys):
    args = [*TINY, "agent_seeds=[0,1]", "compare=[random,oracle]", "out_dir=run", "--quiet"]
    first = recipe(*args, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    run = tmp_path / "run"
    for agent in ("random", "oracle"):
        for seed in (0, 1):
            assert (run / agent / f"seed{seed}" / "uh_us.jsonl").read_text().count("\n") == 4
    table = json.loads((run / "table.json").read_text())
    assert table["agent_seeds"] == [0, 1] and table["table"]["oracle"]["UH/US"]["SR"] == 100.0
    assert [s["n"] for s in table["table"]["random"]["UH/US"]["per seed"]] == [4, 4]
    assert "| random - oracle | -" in (run / "comparison.md").read_text()
    assert "agent_seeds:\n- 0\n- 1" in (run / "config.yaml").read_text()

    jsonl = run / "random" / "seed1" / "uh_us.jsonl"  # an interrupted run: its last episode is missing
    jsonl.write_text("".join(jsonl.read_text().splitlines(keepends=True)[:3]))
    resumed = recipe(*args, cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    assert jsonl.read_text().count("\n") == 4 and resumed.stdout == first.stdout

    from ksaven import cli

    monkeypatch.chdir(tmp_path)
    argv = [
        "evaluate",
        "--num-houses",
        "10",
        "--num-episodes",
        "4",
        "--split",
        "UH/US",
        "--num-envs",
        "4",
        "--quiet",
        "--agent-seed",
        "0",
        "--agent-seed",
        "1",
        "--compare",
        "random",
        "oracle",
        "--out",
        "cli",
    ]
    assert cli.main(argv) == 0
    capsys.readouterr()
    for name in ("table.md", "comparison.md"):
        assert (tmp_path / "cli" / name).read_text() == (run / name).read_text()

    from ksaven.evaluate.figures import read_evaluation

    seeds = read_evaluation(run)  # the figures read each seed's results as an agent of its own
    assert sorted(seeds) == ["oracle/seed0", "oracle/seed1", "random/seed0", "random/seed1"]
    assert [len(seeds[a]["UH/US"]) for a in sorted(seeds)] == [4, 4, 4, 4]


def test_bad_keys_and_comparisons_are_named_without_a_traceback(tmp_path):
    run = recipe("num_episode=4", cwd=tmp_path)
    assert run.returncode == 2 and "num_episode" in run.stderr and "Traceback" not in run.stderr
    assert "valid keys: out_dir, agents," in run.stderr
    run = recipe(*TINY, "compare=[random,savi]", f"out_dir={tmp_path}/a", cwd=tmp_path)
    assert run.returncode == 2 and "['savi'] is not among the evaluated agents" in run.stderr
    assert "Traceback" not in run.stderr and not (tmp_path / "a").exists()  # refused before anything ran
    run = recipe(*TINY, "compare=[random]", cwd=tmp_path)
    assert run.returncode == 2 and "compare takes two of the agents" in run.stderr


def test_a_comparison_may_name_a_checkpoint_by_its_label():
    from ksaven.evaluate.recipe import _pairs

    agents = ["random", "near=runs/a/last.pt"]
    assert _pairs([["near", "random"]], agents) == [("near=runs/a/last.pt", "random")]
    assert _pairs([["near=runs/a/last.pt", "random"]], agents) == [("near=runs/a/last.pt", "random")]
    with pytest.raises(ValueError, match=r"\['far'\] is not among the evaluated agents"):
        _pairs([["far", "random"]], agents)
