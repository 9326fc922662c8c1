import os
import subprocess
import sys

import pytest

from ksaven import cli
from ksaven.cache import CACHE_ENV


@pytest.fixture
def run(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(CACHE_ENV, os.environ[CACHE_ENV])  # main() may set it; restore afterwards
    monkeypatch.chdir(tmp_path)

    def _run(*argv):
        code = cli.main(["--help"] if not argv else list(argv))
        out = capsys.readouterr()
        return code, out.out, out.err

    return _run


def test_houses_episodes_and_evaluate(run, tmp_path):
    cache = ["--cache", str(tmp_path / "cache"), "--num-houses", "10", "--quiet"]
    code, out, _ = run("houses", "build", *cache)
    assert code == 0 and "10 houses" in out
    code, out, _ = run("episodes", "build", *cache, "--num-episodes", "12")
    assert code == 0 and out.count("12 episodes") == 5
    code, out, _ = run(
        "evaluate", *cache, "--num-episodes", "12", "--agent", "oracle", "--split", "UH/US", "--out", "res"
    )
    assert code == 0
    assert "| oracle | 100.0 | 100.0 | 100.0 | 0.00 |" in out
    assert (tmp_path / "res" / "oracle" / "uh_us.jsonl").read_text().count("\n") == 12
    for suffix in ("md", "csv", "tex"):
        assert (tmp_path / "res" / f"table.{suffix}").exists()


def test_bad_values_are_named(run, tmp_path):
    cache = ["--cache", str(tmp_path / "cache"), "--num-houses", "5", "--quiet"]
    code, _, err = run("evaluate", *cache, "--agent", "greedy", "--num-episodes", "3", "--split", "SH/HS")
    assert code == 2 and "unknown agent 'greedy'; expected one of ('random', 'oracle')" in err
    code, _, err = run("evaluate", *cache, "--split", "SH/XX")
    assert code == 2 and "unknown split 'SH/XX'" in err
    code, _, err = run("episodes", "build", *cache, "--object-split", "mine")
    assert code == 2 and "unknown object split 'mine'" in err


def test_splits_command_runs_as_a_program():
    out = subprocess.run([sys.executable, "-m", "ksaven.cli", "splits"], capture_output=True, text=True, check=True)
    assert "houses unseen (17): 4, 6, 8" in out.stdout and "unheard = cushion, stool" in out.stdout


def test_kg_commands(run, tmp_path):
    cache = ["--cache", str(tmp_path / "cache"), "--num-houses", "10", "--quiet"]
    code, out, _ = run("kg", "build", *cache, "--houses", "all", "--out", "kg")
    assert code == 0 and "object threshold" in out and "against the reference graph: edge precision" in out
    assert (tmp_path / "kg" / "kg_built.csv").exists() and (tmp_path / "kg" / "kg_built.jsonl").exists()
    code, out, _ = run("kg", "export", "--out", "kg")
    assert code == 0 and (tmp_path / "kg" / "kg_paper.jsonl").read_text().count("\n") == 346  # 344 + 2 UsedFor
    code, out, _ = run("kg", "plot", "--out", "plots")
    assert code == 0 and sorted(p.name for p in (tmp_path / "plots").glob("*.png")) == [
        "kg_adjacency_isomap.png",
        "kg_embeddings_isomap.png",
        "kg_graph.png",
    ]
    code, _, err = run("kg", "build", *cache, "--houses", "kitchen")
    assert code == 2 and "unknown house split 'kitchen'" in err
    code, _, err = run("kg", "build", "--csv", str(tmp_path / "none.csv"))
    assert code == 2 and "none.csv does not exist" in err


def test_pretrain_reads_overrides_and_names_bad_ones(run):
    code, out, _ = run("pretrain", "audio", "--print-config", "train.epochs=3", "data.protocol=paper")
    assert code == 0 and "  epochs: 3\n" in out and "  protocol: paper\n" in out  # YAML, as --config reads
    code, _, err = run("pretrain", "vision", "--print-config", "model.depth=3")
    assert code == 2 and "depth" in err
    code, _, err = run("pretrain", "audio", "train.epochs")
    assert code == 2 and "key=value" in err


def test_train_stage1_names_a_missing_checkpoint(run, tmp_path):
    code, out, _ = run("train", "stage1", "--print-config", "variant=audiogoal")
    assert code == 0 and "\nvariant: audiogoal\n" in out
    code, _, err = run("train", "stage1", f"audio_checkpoint={tmp_path}/none.pt", "--quiet")
    assert code == 2 and "audio_checkpoint=" in err and "pretrain_audio.py" in err


def test_train_stage2_names_a_missing_stage1_checkpoint(run, tmp_path):
    code, _, err = run("train", "stage2", f"stage1_checkpoint={tmp_path}/none.pt", "--quiet")
    assert code == 2 and "recipes/stage1.py" in err


@pytest.mark.parametrize(
    "command, where",
    [
        (("train", "stage1"), ""),
        (("train", "stage0"), ""),
        (("pretrain", "audio"), "  "),
        (("pretrain", "vision"), "  "),
    ],
)
def test_the_world_is_spelled_the_same_on_every_recipe(run, command, where):
    import yaml

    code, out, _ = run(*command, "--print-config", "--num-houses", "12", "--world-seed", "3")
    assert code == 0 and f"\n{where}num_houses: 12\n" in out and f"\n{where}world_seed: 3\n" in out
    loaded = yaml.safe_load(out)
    world = loaded["data"] if where else loaded
    assert (world["num_houses"], world["world_seed"]) == (12, 3)
    code, out, _ = run(*command, "--print-config", "--num-houses", "12", f"{'data.' if where else ''}num_houses=7")
    assert code == 0 and f"\n{where}num_houses: 7\n" in out  # a key=value override wins over the flag


def test_world_flags_on_the_world_commands(run, tmp_path):
    code, out, _ = run("houses", "build", "--num-houses", "2", "--world-seed", "5", "--quiet")
    assert code == 0
    assert cli.build_parser().parse_args(["houses", "build", "--seed", "4"]).world_seed == 4  # the old spelling


def test_quickstart_flags_reach_its_config(monkeypatch):
    configs = []
    monkeypatch.setattr(cli, "run_quickstart", lambda config, progress: configs.append(config))
    for argv in (["quickstart", "--stage0-teacher-faces-goal", "--stage0-epochs", "6"], ["quickstart"]):
        args = cli.build_parser().parse_args(argv)
        assert args.func(args) == 0
    assert configs[0].stage0_teacher_faces_goal and configs[0].stage0_epochs == 6
    assert not configs[1].stage0_teacher_faces_goal and configs[1].stage0_epochs == 0
