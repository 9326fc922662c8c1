"""The location predictor trained offline: the agents' ``LocationPredictor`` on many generated spectrograms.

Trained with an agent, the predictor sees only the sounding frames of its episodes (a few thousand at a
laptop's budget) and learns those episodes rather than the sound; the spectrograms it needs cost far less
to generate than to collect (no policy, no views, batched acoustics: the audio classifier's generator). This
module trains the same network on ``data.train`` of them, against what each receiver hears the object from
(``targets.npy`` of ``ksaven.pretrain.audio``'s shards: the object's centre in the receiver's frame, metres
ahead and left, and the DRR), with the agents' losses (MSE of the offset, MSE of the DRR), Adam and early
stopping on ``val`` (``ksaven.pretrain.loop.fit``). Agents load ``best.pt`` frozen through
``model.locator_checkpoint`` (``ksaven.train.policy.load_locator``).

The report (``report.json``, ``report.md``, ``locator.png``) gives, on ``val`` (seen houses) and ``test``
(unseen houses): the offset's MSE against predicting zero, R² against predicting the mean, the correlation
of each coordinate and the DRR's MSE.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict
from ksaven.files import FileFormatError
from ksaven.modules.location import LocationPredictor
from ksaven.plots import pyplot, save_figure
from ksaven.pretrain.audio import AudioDataConfig, SpectrogramSet, generate_audio_data
from ksaven.pretrain.loop import TrainConfig, fit, predict

KIND = "location_predictor"


def _default_data() -> AudioDataConfig:
    return AudioDataConfig(train=40_000, val=2_000, test=2_000, unheard=0, seed=1)


@dataclasses.dataclass
class LocatorModelConfig:
    width: int = 16  # the agents' model.location_width
    ears: str = "mid-side"  # the agents' model.ears


@dataclasses.dataclass
class LocatorPretrainConfig:
    """The ``pretrain_locator`` recipe (``ksaven/configs/pretrain_locator.yaml`` mirrors these defaults)."""

    out_dir: str = "ksaven_runs/pretrain_locator"  # checkpoints, logs and the report
    data_dir: str = ""  # where the spectrograms go ("": <out_dir>/data)
    #: the audio classifier's generator with other draws (seed 1): the spectrograms of uniformly drawn
    #: receivers and sounding objects of the seen houses (train, val) and the unseen ones (test)
    data: AudioDataConfig = dataclasses.field(default_factory=_default_data)
    model: LocatorModelConfig = dataclasses.field(default_factory=LocatorModelConfig)
    train: TrainConfig = dataclasses.field(default_factory=lambda: TrainConfig(epochs=6, patience=2))


class LocatorSet(Dataset):
    """``(spectrogram float32 [3, 65, 26] as the env gives it, target float32 [3])`` of one generated set; the
    target is (metres ahead, metres left, DRR)."""

    def __init__(self, directory: str | os.PathLike, name: str):
        shards = sorted((Path(directory) / name).glob("shard_*"))
        missing = [s for s in shards if not (s / "targets.npy").exists()]
        if missing:
            raise FileFormatError(
                f"{missing[0]} has no targets.npy (made by an older ksaven): delete {directory} "
                f"and run again to make the spectrograms with their targets"
            )
        self.spectrograms = SpectrogramSet(directory, name)
        self.targets = torch.from_numpy(np.concatenate([np.load(s / "targets.npy") for s in shards]))

    def __len__(self) -> int:
        return len(self.spectrograms)

    def __getitem__(self, index: int):
        return torch.from_numpy(np.asarray(self.spectrograms.raw(index), dtype=np.float32)), self.targets[index]


class JoinedLocator(LocationPredictor):
    """``LocationPredictor`` whose output is one tensor [..., 3] (offset, DRR), as the supervised loop wants;
    its ``state_dict`` is the predictor's."""

    def forward(self, spectrogram: torch.Tensor) -> torch.Tensor:
        return torch.cat(super().forward(spectrogram), dim=-1)


def locator_loss(output: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The agents' auxiliary losses (``ksaven.train.update.auxiliary_losses``): MSE of the offset plus MSE of the DRR."""
    return torch.nn.functional.mse_loss(output[..., :2], target[..., :2]) + torch.nn.functional.mse_loss(
        output[..., 2], target[..., 2]
    )


def locator_metrics(output: torch.Tensor, target: torch.Tensor) -> dict[str, float]:
    """The offset's MSE (m², summed over both coordinates), that of predicting zero, R² against predicting the
    mean, each coordinate's correlation, and the DRR's MSE."""
    error = ((output[:, :2] - target[:, :2]) ** 2).sum(-1).mean()
    spread = ((target[:, :2] - target[:, :2].mean(0)) ** 2).sum(-1).mean()
    corr = [float(torch.corrcoef(torch.stack([output[:, i], target[:, i]]))[0, 1]) for i in range(2)]
    return {
        "mse": float(error),
        "mse_zero": float((target[:, :2] ** 2).sum(-1).mean()),
        "r2": float(1 - error / spread),
        "corr_ahead": corr[0],
        "corr_left": corr[1],
        "drr_mse": float(((output[:, 2] - target[:, 2]) ** 2).mean()),
    }


def plot_locator(outputs: dict[str, tuple[torch.Tensor, torch.Tensor]], path: str | os.PathLike) -> Path:
    """Predicted against true offset, ahead and left, for each set (one panel per set and coordinate)."""
    plt = pyplot()

    fig, axes = plt.subplots(len(outputs), 2, figsize=(8, 3.6 * len(outputs)), squeeze=False)
    for row, (name, (out, target)) in enumerate(outputs.items()):
        for col, label in enumerate(("ahead", "left")):
            ax = axes[row, col]
            ax.scatter(target[:, col], out[:, col], s=3, alpha=0.3)
            lim = float(target[:, col].abs().max())
            ax.plot([-lim, lim], [-lim, lim], color="grey", lw=1)
            ax.set_xlabel(f"true offset {label} (m)")
            ax.set_ylabel("predicted (m)")
            ax.set_title(f"{name}: {label}")
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)


def _markdown(report: dict) -> str:
    lines = [
        "# Location predictor",
        "",
        f"{report['train_samples']} training spectrograms, best epoch "
        f"{report['best_epoch'] + 1}, {report['seconds']:.0f} s",
        "",
        "| set | offset MSE (m²) | predicting zero | R² | correlation ahead / left | DRR MSE |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, label in (("val", "val (seen houses)"), ("test", "test (unseen houses)")):
        if name not in report:
            continue
        m = report[name]
        lines.append(
            f"| {label} | {m['mse']:.1f} | {m['mse_zero']:.1f} | {m['r2']:.3f} | "
            f"{m['corr_ahead']:.2f} / {m['corr_left']:.2f} | {m['drr_mse']:.4f} |"
        )
    return "\n".join(lines) + "\n"


def train_locator(config: LocatorPretrainConfig, *, resume: bool | str = False, progress: bool = True) -> dict:
    """Generate the data, train, and report (see the module docstring). Returns the report."""
    start = time.perf_counter()
    out = Path(config.out_dir)
    data_dir = Path(config.data_dir) if config.data_dir else out / "data"
    if config.data.train < 1 or config.data.val < 1:
        raise ValueError(f"data.train={config.data.train} and data.val={config.data.val} must be >= 1")
    generate_audio_data(config.data, data_dir, progress=progress)
    sets = {name: LocatorSet(data_dir, name) for name in ("train", "val", "test") if getattr(config.data, name)}
    model_config = {"width": config.model.width, "ears": config.model.ears}
    torch.manual_seed(config.train.seed)
    net = JoinedLocator(config.model.width, ears=config.model.ears)
    result = fit(
        net,
        locator_loss,
        sets["train"],
        sets["val"],
        config=config.train,
        directory=out,
        kind=KIND,
        model_config=model_config,
        run_config=config_dict(config),
        metrics_fn=locator_metrics,
        resume=resume,
        progress=progress,
    )
    net.load_state_dict(load_checkpoint(out / "best.pt", KIND)["model"])
    outputs = {name: predict(net, s, lambda x: x) for name, s in sets.items() if name != "train"}
    report = {name: locator_metrics(*outputs[name]) for name in outputs}
    report.update(
        train_samples=len(sets["train"]),
        best_epoch=result.best_epoch,
        epochs_run=len(result.history),
        seconds=time.perf_counter() - start,
        checkpoint=str(out / "best.pt"),
    )
    plot_locator(outputs, out / "locator.png")
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.md").write_text(_markdown(report))
    return report
