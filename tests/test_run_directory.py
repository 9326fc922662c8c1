"""Run folders are never overwritten by accident, ``--resume`` needs a checkpoint, and resumed logs have no
duplicate rows."""

import pytest
import torch

from ksaven import cli
from ksaven.run_directory import RunDirectoryError, claim_run_directory, holds_run, rerun_command, trim_logs


def a_run(directory):
    (directory / "logs" / "scalars").mkdir(parents=True)
    (directory / "logs" / "scalars" / "loss.csv").write_text("8,1.0\n16,0.5\n24,0.25\n")
    (directory / "last.pt").write_bytes(b"weights")
    (directory / "notes.txt").write_text("mine")
    return directory


def test_a_new_folder_starts_and_a_held_one_is_refused_with_the_ways_out(tmp_path):
    assert claim_run_directory(tmp_path / "new") is False and not holds_run(tmp_path / "new")
    run = a_run(tmp_path / "run")
    with pytest.raises(RunDirectoryError, match=r"already holds a run \(last.pt\).*--resume.*out_dir=.*--overwrite"):
        claim_run_directory(run)
    assert (run / "last.pt").read_bytes() == b"weights"
    (run / "last.pt").unlink()
    with pytest.raises(RunDirectoryError, match=r"holds a run \(logs\)"):  # a run killed before its first checkpoint
        claim_run_directory(run)


def test_resume_needs_a_checkpoint_and_auto_takes_either(tmp_path):
    with pytest.raises(RunDirectoryError, match="last.pt does not exist, so there is nothing to resume"):
        claim_run_directory(tmp_path / "typo", resume=True)
    run = a_run(tmp_path / "run")
    assert claim_run_directory(run, resume=True) is True
    assert claim_run_directory(run, resume="auto") is True
    assert claim_run_directory(tmp_path / "other", resume="auto") is False
    with pytest.raises(ValueError, match="resume='yes'"):
        claim_run_directory(run, resume="yes")


def test_overwrite_removes_only_what_a_run_writes(tmp_path):
    run = a_run(tmp_path / "run")
    with pytest.raises(RunDirectoryError, match="contradict"):
        claim_run_directory(run, resume=True, overwrite=True)
    assert claim_run_directory(run, overwrite=True) is False
    assert not (run / "last.pt").exists() and not (run / "logs").exists()
    assert (run / "notes.txt").read_text() == "mine"


def test_an_out_dir_that_is_a_file_is_named(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(RunDirectoryError, match="is a file"):
        claim_run_directory(tmp_path / "f")


def test_trim_logs_drops_the_rows_after_the_checkpoint(tmp_path):
    run = a_run(tmp_path)
    assert trim_logs(run / "logs", 16) == 1
    assert (run / "logs" / "scalars" / "loss.csv").read_text() == "8,1.0\n16,0.5\n"


def test_the_rerun_command_adds_and_drops_flags(monkeypatch):
    monkeypatch.setattr("sys.argv", ["/usr/bin/ksaven", "train", "stage1", "out_dir=a b", "--overwrite"])
    assert rerun_command("--resume", drop=("--overwrite",)) == "ksaven train stage1 'out_dir=a b' --resume"


@pytest.fixture
def recipe_run(tmp_path, monkeypatch, capsys, fake_checkpoints):
    monkeypatch.chdir(tmp_path)
    audio, vision = fake_checkpoints

    def _run(*argv):
        code = cli.main(
            ["train", "stage1", f"audio_checkpoint={audio}", f"vision_checkpoint={vision}", *argv, "--quiet"]
        )
        return code, capsys.readouterr().err

    return _run


def test_the_cli_refuses_before_touching_a_run(recipe_run, tmp_path):
    run = a_run(tmp_path / "run")
    code, err = recipe_run(f"out_dir={run}", "num_houses=6")
    assert code == 2 and "already holds a run" in err and "--resume" in err
    assert (run / "last.pt").read_bytes() == b"weights" and not (run / "config.yaml").exists()
    code, err = recipe_run(f"out_dir={tmp_path}/typo", "num_houses=6", "--resume")
    assert code == 2 and "nothing to resume" in err and not (tmp_path / "typo").exists()


def test_an_out_dir_that_cannot_be_written_is_named_before_any_work(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    with pytest.raises(RunDirectoryError, match="cannot be written"):
        claim_run_directory(tmp_path / "file" / "run")  # under a file
    import shutil

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda _: usage._replace(free=2**20))
    with pytest.raises(RunDirectoryError, match="1 MiB free"):
        claim_run_directory(tmp_path / "full")


def test_a_resume_under_other_settings_names_them(tmp_path):
    from ksaven.pretrain.loop import TrainConfig, fit
    from tests.pretrain.test_loop import model, problem

    train, val = problem()

    def run(epochs, lr, **kwargs):
        config = TrainConfig(lr=lr, batch_size=16, epochs=epochs, logger="")
        return fit(
            model(),
            torch.nn.functional.cross_entropy,
            train,
            val,
            config=config,
            directory=tmp_path,
            kind="toy",
            model_config={"hidden": 16},
            run_config={"train": {"lr": lr, "epochs": epochs}},
            progress=False,
            **kwargs,
        )

    run(1, 1e-2)
    before = (tmp_path / "last.pt").read_bytes()
    with pytest.raises(RunDirectoryError, match=r"trained with other settings: train.lr=0.01 \(now 0.001\)"):
        run(2, 1e-3, resume=True)
    assert (tmp_path / "last.pt").read_bytes() == before
    assert len(run(2, 1e-2, resume=True).history) == 2  # more epochs is a resume, not another run


def test_swapped_classifier_checkpoints_are_named(recipe_run, fake_checkpoints, tmp_path):
    audio, vision = fake_checkpoints
    code, err = recipe_run(f"out_dir={tmp_path}/r", f"audio_checkpoint={vision}", f"vision_checkpoint={audio}")
    assert code == 2 and f"audio_checkpoint={vision} holds a 'vision_classifier' checkpoint" in err and "swapped" in err


def test_resume_of_a_run_killed_before_its_first_checkpoint_says_to_start_again(tmp_path, monkeypatch):
    run = a_run(tmp_path / "run")
    (run / "last.pt").unlink()
    monkeypatch.setattr("sys.argv", ["ksaven", "train", "stage1", "--resume"])
    with pytest.raises(RunDirectoryError, match=r"logs but no last.pt.*`ksaven train stage1 --overwrite`"):
        claim_run_directory(run, resume=True)


def test_a_setting_added_since_the_run_resumes_only_at_the_value_it_trained_with():
    from ksaven.run_directory import check_resumed_config

    before = {"model": {"d_model": 64}, "ppo": {"lr": 1e-3}}  # a config written before gen_init and value_detached
    same = {"model": {"d_model": 64, "gen_init": "torch"}, "ppo": {"lr": 1e-3, "value_detached": False}}
    check_resumed_config(before, same, "last.pt")
    with pytest.raises(RunDirectoryError, match=r"model.gen_init=torch \(now glorot\)"):
        check_resumed_config(before, {**same, "model": {"d_model": 64, "gen_init": "glorot"}}, "last.pt")
    with pytest.raises(RunDirectoryError, match=r"ppo.value_detached=False \(now True\)"):
        check_resumed_config(before, {**same, "ppo": {"lr": 1e-3, "value_detached": True}}, "last.pt")
