import pytest
import torch
from torch.utils.data import TensorDataset

from ksaven.checkpoints import CheckpointError, load_checkpoint, save_checkpoint
from ksaven.pretrain.loop import TrainConfig, fit


def problem(seed=0):
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(96, 6, generator=g)
    y = (x[:, 0] + 0.5 * x[:, 1] > 0).long()
    return TensorDataset(x[:64], y[:64]), TensorDataset(x[64:], y[64:])


def model():
    torch.manual_seed(0)
    return torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.ReLU(), torch.nn.Linear(16, 2))


def accuracy(outputs, targets):
    return {"accuracy": (outputs.argmax(-1) == targets).float().mean().item()}


def run(directory, epochs, resume=False, net=None):
    train, val = problem()
    config = TrainConfig(lr=1e-2, batch_size=16, epochs=epochs, patience=10, logger="csv")
    return fit(
        net or model(),
        torch.nn.functional.cross_entropy,
        train,
        val,
        config=config,
        directory=directory,
        kind="toy",
        model_config={"hidden": 16},
        run_config={"lr": 1e-2},
        metrics_fn=accuracy,
        resume=resume,
        progress=False,
    )


def test_training_learns_and_writes_checkpoints_and_logs(tmp_path):
    result = run(tmp_path, epochs=6)
    assert (
        result.history[-1]["val/accuracy"] > 0.8 and result.history[-1]["train/loss"] < result.history[0]["train/loss"]
    )
    best = load_checkpoint(tmp_path / "best.pt", "toy")
    assert best["config"] == {"lr": 1e-2} and best["model_config"] == {"hidden": 16}
    assert any(tmp_path.rglob("*.csv")) or any(tmp_path.rglob("val*"))


def test_a_resumed_run_reproduces_the_uninterrupted_runs_next_epoch(tmp_path):
    full = run(tmp_path / "full", epochs=4)
    run(tmp_path / "cut", epochs=2)  # interrupted after two epochs
    resumed = run(tmp_path / "cut", epochs=4, resume=True, net=model())
    assert [h["epoch"] for h in resumed.history] == [0, 1, 2, 3]
    for a, b in zip(full.history, resumed.history):
        assert a["train/loss"] == pytest.approx(b["train/loss"], rel=1e-6)
        assert a["val/loss"] == pytest.approx(b["val/loss"], rel=1e-6)


def test_early_stopping(tmp_path):
    train, val = problem()
    config = TrainConfig(lr=0.0, batch_size=16, epochs=20, patience=2, logger="")  # lr 0: never improves
    result = fit(
        model(),
        torch.nn.functional.cross_entropy,
        train,
        val,
        config=config,
        directory=tmp_path,
        kind="toy",
        model_config={},
        progress=False,
    )
    assert result.stopped_early and len(result.history) == 3


def test_checkpoint_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.pt does not exist"):
        load_checkpoint(tmp_path / "nope.pt")
    (tmp_path / "junk.pt").write_bytes(b"junk")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "junk.pt")
    save_checkpoint(tmp_path / "a.pt", {"model": {}}, kind="audio_classifier")
    with pytest.raises(CheckpointError, match="holds a 'audio_classifier' checkpoint, expected 'vision_classifier'"):
        load_checkpoint(tmp_path / "a.pt", "vision_classifier")
    torch.save({"x": 1}, tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match="not a ksaven checkpoint"):
        load_checkpoint(tmp_path / "foreign.pt")


def test_a_resumed_run_logs_each_epoch_once(tmp_path):
    run(tmp_path / "full", epochs=4)
    run(tmp_path / "cut", epochs=2)
    logs = sorted((tmp_path / "cut").rglob("*.csv"))
    with logs[0].open("a") as f:  # a kill after epoch 2 was logged, before its checkpoint
        f.write("2,0.123\n")
    run(tmp_path / "cut", epochs=4, resume=True, net=model())
    for path in logs:
        steps = [line.split(",")[0] for line in path.read_text().splitlines()]
        assert steps == ["0", "1", "2", "3"], (path, steps)
    with pytest.raises(ValueError, match="already holds a run"):
        run(tmp_path / "cut", epochs=4)


def test_fit_puts_back_the_callers_thread_count(tmp_path):
    before = torch.get_num_threads()
    train, val = problem()
    fit(
        model(),
        torch.nn.functional.cross_entropy,
        train,
        val,
        directory=tmp_path,
        kind="toy",
        model_config={},
        config=TrainConfig(epochs=1, batch_size=16, logger="", threads=before + 1),
        progress=False,
    )
    assert torch.get_num_threads() == before
