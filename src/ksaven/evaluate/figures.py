"""Figures of training runs: learning curves from the logs ``ksaven.train`` writes.

``learning_curves([run_dir, ...])`` reads each run's TorchRL CSV logs (``<run>/logs/scalars/<group>/<name>.csv``,
one ``frames,value`` row per update) and draws reward, success (training episodes and the periodic val
evaluation), the location loss and the policy's entropy against frames, one line per run, into a PNG
(matplotlib's Agg backend: no display needed). A resumed run's rows continue the same files; rows are
ordered by frame and a frame logged twice keeps its last value.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

#: (panel title, [(log group/name, line label)]) of the learning-curve figure.
PANELS = (
    ("reward per step", [("train/reward", "train")]),
    ("success rate", [("train/success", "train episodes"), ("eval/success", "val evaluation")]),
    ("location loss (m²)", [("train/loss_location", "train")]),
    ("policy entropy (nats)", [("train/entropy", "train")]),
)


def read_scalar(run: str | os.PathLike, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(frames, values) of scalar ``name`` (e.g. ``"train/reward"``) in ``run``'s CSV logs; empty if absent."""
    path = Path(run) / "logs" / "scalars" / f"{name}.csv"
    if not path.exists():
        return np.zeros(0), np.zeros(0)
    rows: dict[float, float] = {}
    with path.open() as f:
        for row in csv.reader(f):
            if len(row) >= 2:
                try:
                    rows[float(row[0])] = float(row[1])
                except ValueError:
                    continue  # a header or a line cut short
    frames = np.array(sorted(rows))
    return frames, np.array([rows[x] for x in frames])


def _smooth(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or len(values) < window:
        return values
    kernel = np.ones(window) / window
    padded = np.concatenate([np.full(window - 1, values[0]), values])
    return np.convolve(padded, kernel, mode="valid")


def learning_curves(runs, out: str | os.PathLike, *, labels=None, smooth: int = 5) -> Path:
    """Draw the learning curves of ``runs`` (training output folders) into the PNG ``out``; training scalars
    are smoothed over ``smooth`` updates. Returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [Path(r) for r in runs]
    missing = [str(r) for r in runs if not (r / "logs" / "scalars").is_dir()]
    if missing:
        raise FileNotFoundError(f"no training logs (logs/scalars/) in {', '.join(missing)}; pass the out_dir of a "
                                "recipes/stage1.py or stage2.py run with ppo.logger=csv")  # fmt: skip
    labels = list(labels) if labels is not None else [r.name for r in runs]
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.4), constrained_layout=True)
    for ax, (title, series) in zip(axes, PANELS):
        for run, label, color in zip(runs, labels, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 4):
            for (name, kind), style in zip(series, ("-", "o--")):
                frames, values = read_scalar(run, name)
                if len(frames) == 0:
                    continue
                y = values if name.startswith("eval/") else _smooth(values, smooth)
                ax.plot(frames, y, style, color=color, label=f"{label} ({kind})" if len(series) > 1 else label,
                        markersize=3)  # fmt: skip
        ax.set_title(title)
        ax.set_xlabel("frames")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
