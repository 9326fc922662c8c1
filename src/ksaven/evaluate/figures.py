"""Figures of training runs and evaluations: learning curves from the logs ``ksaven.train`` writes, and
success by episode difficulty from the evaluator's per-episode results.

``learning_curves([run_dir, ...])`` reads each run's TorchRL CSV logs (``<run>/logs/scalars/<group>/<name>.csv``,
one ``frames,value`` row per update) and draws reward, success (training episodes and the periodic val
evaluation), the location loss and the policy's entropy against frames, one line per run, into a PNG
(matplotlib's Agg backend: no display needed). A resumed run's rows continue the same files; rows are
ordered by frame and a frame logged twice keeps its last value.

``success_by_distance(table, out)`` bins episodes by their geodesic distance to the goal and draws each
agent's success rate per bin with its 95% bootstrap interval, one panel per split.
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


#: Geodesic-distance bin edges (metres) of the success-by-difficulty figure; episodes start over 4 m away.
DISTANCE_BINS = (4.0, 6.0, 8.0, 10.0, 12.0, 15.0, float("inf"))


def success_by_distance(table: dict[str, dict[str, list]], out: str | os.PathLike, *,
                        bins: tuple[float, ...] = DISTANCE_BINS) -> Path:  # fmt: skip
    """Success rate by the episodes' geodesic distance to the goal, one panel per split and one line per agent,
    with 95% bootstrap intervals, into the PNG ``out``. ``table`` is ``{agent: {split: [EpisodeResult]}}``
    (e.g. read back from ``ksaven evaluate``'s JSONL with :func:`read_evaluation`). Returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ksaven import ontology
    from ksaven.evaluate.stats import mean_interval

    present = {s for by_split in table.values() for s in by_split}
    splits = [s for s in ontology.TEST_SPLITS if s in present] + sorted(present - set(ontology.TEST_SPLITS))
    if not splits:
        raise ValueError("no episode results to draw")
    edges = np.asarray(bins, dtype=float)
    labels = [f"{lo:.0f}–{hi:.0f}" if np.isfinite(hi) else f"> {lo:.0f}" for lo, hi in zip(edges[:-1], edges[1:])]
    fig, axes = plt.subplots(1, len(splits), figsize=(3.8 * len(splits), 3.4), sharey=True, constrained_layout=True,
                             squeeze=False)  # fmt: skip
    for ax, split in zip(axes[0], splits):
        for k, (agent, by_split) in enumerate(table.items()):
            results = by_split.get(split)
            if not results:
                continue
            distance = np.array([r.geodesic_distance for r in results])
            success = np.array([r.success for r in results]) * 100.0
            x, y, low, high = [], [], [], []
            for i in range(len(labels)):
                chosen = success[(distance >= edges[i]) & (distance < edges[i + 1])]
                if len(chosen):
                    ci = mean_interval(chosen)
                    x.append(i + 0.08 * (k - (len(table) - 1) / 2))
                    y.append(ci.mean)
                    low.append(ci.mean - ci.low)
                    high.append(ci.high - ci.mean)
            ax.errorbar(x, y, yerr=[low, high], marker="o", capsize=3, label=agent)
        ax.set_xticks(range(len(labels)), labels, rotation=30)
        ax.set_title(split)
        ax.set_xlabel("geodesic distance to the goal (m)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate (%)")
    axes[0][-1].legend(fontsize=7)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def read_evaluation(directory: str | os.PathLike) -> dict[str, dict[str, list]]:
    """``{agent: {split: [EpisodeResult]}}`` from an output folder of ``ksaven evaluate`` (``<agent>/<split>.jsonl``)."""
    from ksaven import ontology
    from ksaven.evaluate.evaluator import read_results

    directory = Path(directory)
    names = {ontology.split_file_name(s): s for s in ontology.EPISODE_SPLITS}
    table: dict[str, dict[str, list]] = {}
    for path in sorted(directory.glob("*/*.jsonl")):
        split = names.get(path.stem)
        results = read_results(path)
        if split is not None and results:
            table.setdefault(path.parent.name, {})[split] = results
    if not table:
        raise FileNotFoundError(f"no per-episode results (<agent>/<split>.jsonl) in {directory}; pass the --out "
                                "folder of a `ksaven evaluate` run")  # fmt: skip
    return table
