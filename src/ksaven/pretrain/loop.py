"""A plain PyTorch supervised training loop: Adam, epochs, early stopping on validation, logs, exact resume.

Used by the audio and vision classifiers. Each epoch shuffles with a generator seeded by ``(seed, epoch)``,
trains, evaluates on the validation set, logs ``train/loss``, ``val/loss`` and the validation metrics
through a TorchRL logger (CSV by default, TensorBoard when installed), and writes ``last.pt`` — and
``best.pt`` when the validation loss improved — holding weights, optimiser state, the epoch, the history,
the random states and the resolved config. ``resume=True`` continues from ``last.pt`` exactly: the next
epoch's loss is the one an uninterrupted run gets. Training stops after ``patience`` epochs without
improvement.

Data loading: ``num_workers`` worker processes each run one torch thread, and the main process keeps the
remaining cores, so 2 cores are not oversubscribed.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import random
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset
from tqdm.auto import tqdm

from ksaven.checkpoints import load_checkpoint, save_checkpoint
from ksaven.config import check_logger
from ksaven.run_directory import check_resumed_config, claim_run_directory, trim_logs


@dataclasses.dataclass
class TrainConfig:
    """Optimisation settings of a pretraining run."""

    lr: float = 1e-3  # Adam's learning rate (the paper's, for the pretrained networks)
    weight_decay: float = 0.0  # Adam's L2 penalty
    batch_size: int = 128  # samples per gradient step
    epochs: int = 10  # at most this many passes over the training set
    patience: int = 3  # stop after this many epochs without a better validation loss
    seed: int = 0  # seeds the weights and every epoch's order
    num_workers: int = 0  # data-loading processes (each with one thread)
    threads: int | None = None  # main-process torch threads (None: $OMP_NUM_THREADS, else the cores workers leave)
    logger: str = "csv"  # TorchRL's get_logger: "csv", "tensorboard", "wandb", "mlflow"; "" or "none": no logger


@dataclasses.dataclass
class FitResult:
    history: list[dict]  # one dict per epoch: epoch, train/loss, val/loss, val metrics
    best_epoch: int
    best_val_loss: float
    stopped_early: bool
    directory: Path


def _worker_init(_: int) -> None:
    torch.set_num_threads(1)


def _generator_state() -> dict:
    state = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "numpy": [state[0], state[1].tolist(), *state[2:]],
        "python": list(random.getstate()[1]),
    }


def _set_generator_state(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    kind, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((kind, np.array(keys, dtype=np.uint32), pos, has_gauss, cached))
    random.setstate((3, tuple(state["python"]), None))


def make_logger(kind: str, directory: Path, name: str):
    """TorchRL's logger of that ``kind`` (``torchrl.record.loggers.get_logger``: csv, tensorboard, wandb, mlflow)
    writing under ``directory`` as experiment ``name``; None for ``""`` or ``"none"``. torchrl is imported here,
    not with the module, because its import takes seconds and sets the process's multiprocessing start method
    to ``spawn``, which importing the pretraining modules (as ``ksaven pretrain`` does before it reads its
    arguments) should not do."""
    from torchrl.record.loggers import get_logger

    check_logger(kind)
    if kind in ("", "none"):
        return None
    return get_logger(kind, logger_name=str(directory), experiment_name=name)


def _caller_threads(fit_fn):
    """Run ``fit_fn`` with ``config.threads`` torch threads (default ``$OMP_NUM_THREADS``, else the cores the data
    workers leave), then put the caller's count back, so later work in the process is not oversubscribed."""

    @functools.wraps(fit_fn)
    def wrapper(*args, config: TrainConfig, **kwargs):
        threads = torch.get_num_threads()
        default = os.environ.get("OMP_NUM_THREADS") or max(1, (os.cpu_count() or 1) - max(0, int(config.num_workers)))
        torch.set_num_threads(int(config.threads or default))
        try:
            return fit_fn(*args, config=config, **kwargs)
        finally:
            torch.set_num_threads(threads)

    return wrapper


@_caller_threads
def fit(
    model: torch.nn.Module,
    loss_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    train_set: Dataset,
    val_set: Dataset,
    *,
    config: TrainConfig,
    directory: str | os.PathLike,
    kind: str,
    model_config: dict,
    run_config: dict | None = None,
    metrics_fn: Callable[[torch.Tensor, torch.Tensor], dict[str, float]] | None = None,
    resume: bool | str = False,
    progress: bool = True,
) -> FitResult:
    """Train ``model`` on ``train_set`` ((input, target) pairs), early-stopping on ``val_set``.

    Args:
        loss_fn: ``loss(outputs, targets) -> scalar``.
        directory: where ``last.pt``, ``best.pt`` and the logs go.
        kind: the checkpoint's kind (``audio_classifier``, ``vision_classifier``).
        model_config: what rebuilds the model (stored in the checkpoints).
        run_config: the resolved config of the run (stored in the checkpoints).
        metrics_fn: ``metrics(val_outputs, val_targets) -> {name: value}``, logged each epoch.
        resume: continue from ``directory/last.pt`` (see :func:`ksaven.run_directory.claim_run_directory`).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    workers = max(0, int(config.num_workers))
    torch.manual_seed(config.seed)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    history: list[dict] = []
    start, best_val, best_epoch, bad = 0, math.inf, -1, 0
    if claim_run_directory(directory, resume):
        state = load_checkpoint(directory / "last.pt", kind)
        if state["model_config"] != model_config:
            raise ValueError(
                f"{directory / 'last.pt'} was made for the model {state['model_config']}, not {model_config}"
            )
        check_resumed_config(state.get("config"), run_config, directory / "last.pt")
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        history, best_val, best_epoch, bad = (
            state["history"],
            state["best_val_loss"],
            state["best_epoch"],
            state["bad_epochs"],
        )
        start = state["epoch"] + 1
        trim_logs(directory / "logs", state["epoch"])  # what was logged after the checkpoint is logged again
        _set_generator_state(state["generators"])
    logger = make_logger(config.logger, directory, "logs")
    val_loader = DataLoader(
        val_set, batch_size=config.batch_size, shuffle=False, num_workers=workers, worker_init_fn=_worker_init
    )
    stopped = False
    for epoch in range(start, config.epochs):
        if bad >= config.patience:
            stopped = True
            break
        order = torch.Generator().manual_seed(config.seed * 100_003 + epoch)
        train_loader = DataLoader(
            train_set,
            batch_size=config.batch_size,
            shuffle=True,
            generator=order,
            num_workers=workers,
            worker_init_fn=_worker_init,
        )
        model.train()
        total, count = 0.0, 0
        for inputs, targets in tqdm(
            train_loader, desc=f"epoch {epoch}", unit="batch", disable=not progress, leave=False
        ):
            optimizer.zero_grad(set_to_none=True)
            loss = loss_fn(model(inputs), targets)
            loss.backward()
            optimizer.step()
            total += loss.item() * len(inputs)
            count += len(inputs)
        val_loss, outputs, targets = evaluate_loss(model, loss_fn, val_loader)
        record = {"epoch": epoch, "train/loss": total / max(count, 1), "val/loss": val_loss}
        if metrics_fn is not None:
            record.update({f"val/{k}": float(v) for k, v in metrics_fn(outputs, targets).items()})
        history.append(record)
        if logger is not None:
            for name, value in record.items():
                if name != "epoch":
                    logger.log_scalar(name, value, step=epoch)
        improved = val_loss < best_val
        if improved:
            best_val, best_epoch, bad = val_loss, epoch, 0
        else:
            bad += 1
        payload = {
            "model": model.state_dict(),
            "optimizer": optimizer.state_dict(),
            "epoch": epoch,
            "history": history,
            "best_val_loss": best_val,
            "best_epoch": best_epoch,
            "bad_epochs": bad,
            "generators": _generator_state(),
            "model_config": model_config,
            "config": run_config or {},
        }
        if improved:  # best first: a kill between the two leaves last.pt behind, and its resume redoes this epoch
            save_checkpoint(directory / "best.pt", payload, kind)
        save_checkpoint(directory / "last.pt", payload, kind)
    else:
        stopped = bad >= config.patience
    return FitResult(history, best_epoch, best_val, stopped, directory)


@torch.no_grad()
def evaluate_loss(model, loss_fn, loader) -> tuple[float, torch.Tensor, torch.Tensor]:
    """Mean loss over a loader, and all outputs and targets (for metrics)."""
    model.eval()
    outputs, targets, total, count = [], [], 0.0, 0
    for x, y in loader:
        out = model(x)
        total += loss_fn(out, y).item() * len(x)
        count += len(x)
        outputs.append(out)
        targets.append(y)
    if not outputs:
        return math.nan, torch.zeros(0), torch.zeros(0)
    return total / count, torch.cat(outputs), torch.cat(targets)


@torch.no_grad()
def predict(model, dataset: Dataset, activation: Callable[[torch.Tensor], torch.Tensor], batch_size: int = 512):
    """``activation(model(x))`` over ``dataset`` in eval mode, and its targets: ``(outputs, targets)``."""
    model.eval()
    outputs, targets = [], []
    for x, y in DataLoader(dataset, batch_size=batch_size):
        outputs.append(activation(model(x)))
        targets.append(torch.as_tensor(y))
    return torch.cat(outputs), torch.cat(targets)
