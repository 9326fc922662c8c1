"""The vision classifier: RGB 128 x 128 -> 45 sigmoid scores (21 objects, then 24 regions), and its report.

Data
    The filtered vision data set (``ksaven.pretrain.vision_dataset``) of the protocol's houses (``strict``:
    seen; ``paper``: all), built into ``<data_dir>/vision_<protocol>.npz`` when missing (rendering the views
    it needs into the view cache), and the same for the unseen houses as the test set
    (``<data_dir>/vision_unseen.npz``). Seeing an object is not hearing it: all 21 objects are targets under
    either protocol. Validation (for early stopping) holds out ``val_share`` of the training houses, drawn
    with ``split_seed``, so validation views come from houses the network did not train on. Images are
    normalised by the per-channel mean and std of the training images (stored in the checkpoint, so
    ``ClassifierScores`` applies the same).

Training
    Binary cross-entropy on the 45 logits, Adam, early stopping on the validation loss
    (``ksaven.pretrain.loop.fit``); a label is predicted when its probability reaches ``threshold`` (0.5,
    the paper's choice from its grid search).

Report (``report.md``, ``report.json``, ``hamming.png``)
    On the test set: exact-match ratio of the objects and of the regions (the paper: 0.48 and 0.68), the
    Hamming loss of each class, and two baselines without an image: always the training set's most frequent
    label set (for the EMR), and always negative (for the Hamming loss, which is then the class's positive
    rate). Per class, it counts the true and false positives and the training and test views (and houses)
    that show the class: few houses teach the rare regions. Under ``paper`` the unseen houses are also
    training houses, as in the paper's random split.

On a SoundSpaces root (``data.world=soundspaces:ROOT``)
    The training set is the views of the scenes the root's ``train`` episodes use and the test set those of its
    ``test`` split's scenes (``val``'s where it has no ``test``), labelled from each scene's Matterport3D ``.house``
    file (``scene_datasets/mp3d/{scene}/{scene}.house``; :mod:`ksaven.soundspaces.labels`); without one the
    classifier cannot be trained there and the error names the missing file. The sets are built into
    ``<data_dir>/vision_soundspaces_<split>.npz``; ``protocol`` does not choose scenes there.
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

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict
from ksaven.modules.resnet import resnet18
from ksaven.plots import pyplot, save_figure
from ksaven.pretrain import metrics
from ksaven.pretrain.loop import TrainConfig, fit, predict
from ksaven.pretrain.vision_dataset import VisionDataset, build_root_vision_dataset, build_vision_dataset
from ksaven.soundspaces.world import SoundSpacesWorld, open_data
from ksaven.world import World

NUM_LABELS = ontology.NUM_OBJECTS + ontology.NUM_REGIONS


@dataclasses.dataclass
class VisionDataConfig:
    protocol: str = "strict"  # strict: seen houses; paper: all houses
    val_share: float = 0.1  # share of the training houses held out for validation
    split_seed: int = 0  # draws the validation houses
    augment: bool = True  # training views flipped left-right, shifted by up to `shift` pixels, colours jittered
    shift: int = 8
    jitter: float = 0.2  # colour jitter: each channel scaled by up to ±jitter, brightness moved by up to ±jitter/2
    world_seed: int = 0
    num_houses: int = ontology.NUM_HOUSES
    world: str = ""  # "": ksaven's houses; soundspaces:ROOT: a root whose scenes have .house files (labels)


@dataclasses.dataclass
class VisionModelConfig:
    width: int = 16  # first-stage channels of the ResNet-18 (64 in the paper's)
    stem: str = "image"
    threshold: float = 0.5  # a label is predicted at this probability (the paper's grid search: 0.5)
    weights: str = ""  # an optional state-dict file to start from, e.g. torchvision's resnet18 weights


@dataclasses.dataclass
class VisionPretrainConfig:
    """The ``pretrain_vision`` recipe (``ksaven/configs/pretrain_vision.yaml`` mirrors these defaults)."""

    out_dir: str = "ksaven_runs/pretrain_vision"
    data_dir: str = "ksaven_runs/data"  # where vision_<protocol>.npz and vision_unseen.npz are (or go)
    data: VisionDataConfig = dataclasses.field(default_factory=VisionDataConfig)
    model: VisionModelConfig = dataclasses.field(default_factory=VisionModelConfig)
    train: TrainConfig = dataclasses.field(default_factory=lambda: TrainConfig(epochs=16, patience=3, batch_size=64))


class ViewSet(Dataset):
    """``(rgb float32 [3, 128, 128] normalised, targets float32 [45])`` for the rows ``index`` of a data set.

    ``augment`` flips a view left-right with probability 0.5, shifts it by up to ``shift`` pixels (edges
    replicated) and jitters its colours (:func:`augment_view`): none changes which objects and regions are
    in view, and the colour jitter keeps the network from recognising a house by its paint rather than a
    room by its contents. Draws come from torch's generator, so a seeded run (and its resume) draws the same.
    """

    def __init__(
        self,
        data: VisionDataset,
        index=None,
        mean=None,
        std=None,
        *,
        augment: bool = False,
        shift: int = 0,
        jitter: float = 0.0,
    ):
        self.data = data
        self.augment, self.shift, self.jitter = bool(augment), int(shift), float(jitter)
        self.index = np.arange(len(data)) if index is None else np.asarray(index)
        self.mean = torch.tensor(mean if mean is not None else [0.0] * 3, dtype=torch.float32).reshape(3, 1, 1)
        self.std = torch.tensor(std if std is not None else [1.0] * 3, dtype=torch.float32).reshape(3, 1, 1)

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int):
        row = int(self.index[i])
        x = torch.from_numpy(np.asarray(self.data.rgb[row])).float().div_(255.0)
        if self.augment:
            x = augment_view(x, self.shift, self.jitter)
        return (x - self.mean) / self.std, torch.from_numpy(self.data.targets[row].astype(np.float32))

    def targets(self) -> torch.Tensor:
        return torch.from_numpy(self.data.targets[self.index].astype(np.int64))


def augment_view(x: torch.Tensor, shift: int, jitter: float = 0.0) -> torch.Tensor:
    """``x [3, H, W]`` in [0, 1] flipped left-right with probability 0.5, shifted by up to ``shift`` pixels each
    way, and, if ``jitter``, each channel scaled by a factor in [1 - jitter, 1 + jitter] and all moved by up to
    ``jitter / 2`` (then clipped to [0, 1])."""
    draws = torch.randint(0, 2 * shift + 1, (2,)) if shift else torch.zeros(2, dtype=torch.long)
    if torch.rand(()) < 0.5:
        x = x.flip(-1)
    if jitter:
        gains = 1 + jitter * (2 * torch.rand(3, 1, 1) - 1)
        x = (x * gains + jitter * (torch.rand(()) - 0.5)).clamp_(0, 1)
    if shift:
        h, w = x.shape[-2:]
        padded = torch.nn.functional.pad(x[None], (shift, shift, shift, shift), mode="replicate")[0]
        x = padded[:, draws[0] : draws[0] + h, draws[1] : draws[1] + w]
    return x


def channel_stats(rgb: np.ndarray, limit: int = 2048) -> tuple[list[float], list[float]]:
    """Per-channel mean and std (in [0, 1] units) of up to ``limit`` images, evenly spaced."""
    rows = np.linspace(0, len(rgb) - 1, num=min(limit, len(rgb))).astype(int)
    x = rgb[rows].astype(np.float64) / 255.0
    return x.mean(axis=(0, 2, 3)).tolist(), np.maximum(x.std(axis=(0, 2, 3)), 1e-3).tolist()


def split_houses(houses: np.ndarray, share: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Row indices ``(train, val)``: ``share`` of the distinct houses (at least one) go to validation."""
    if not 0.0 < share < 1.0:
        raise ValueError(f"data.val_share={share} must lie strictly between 0 and 1")
    distinct = np.unique(houses)
    if len(distinct) < 2:
        raise ValueError(f"the training set has {len(distinct)} house(s); validation needs at least 2")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x7A1]))
    count = min(len(distinct) - 1, max(1, round(share * len(distinct))))
    val = rng.choice(distinct, size=count, replace=False)
    held = np.isin(houses, val)
    return np.nonzero(~held)[0], np.nonzero(held)[0]


def emr_metrics(logits: torch.Tensor, targets: torch.Tensor, threshold: float = 0.5) -> dict[str, float]:
    """Exact-match ratios of objects and regions of ``logits [N, 45]`` against ``targets [N, 45]``."""
    predicted = torch.sigmoid(logits) >= threshold
    k = ontology.NUM_OBJECTS
    return {
        "emr_objects": metrics.exact_match(predicted[:, :k], targets[:, :k]),
        "emr_regions": metrics.exact_match(predicted[:, k:], targets[:, k:]),
    }


def _by_kind(values) -> dict[str, dict[str, float]]:
    """``values [45]`` as ``{"objects": {name: v}, "regions": {name: v}}``: kept apart because ``toilet`` is
    both an object and a region."""
    values = [v.item() if hasattr(v, "item") else v for v in values]
    k = ontology.NUM_OBJECTS
    return {"objects": dict(zip(ontology.OBJECTS, values[:k])), "regions": dict(zip(ontology.REGIONS, values[k:]))}


def _support(targets: torch.Tensor, houses) -> tuple[list[int], list[int]]:
    """Per class, the views that show it and the distinct houses they come from (0 houses without ``houses``)."""
    targets = torch.as_tensor(targets).bool()
    views = targets.sum(0).tolist()
    if houses is None:
        return views, [0] * targets.shape[1]
    houses = torch.as_tensor(np.asarray(houses)).reshape(-1)
    return views, [int(torch.unique(houses[targets[:, j]]).numel()) for j in range(targets.shape[1])]


def vision_report(
    probabilities: torch.Tensor,
    targets: torch.Tensor,
    train_targets: torch.Tensor,
    threshold: float = 0.5,
    *,
    train_houses=None,
    test_houses=None,
) -> dict:
    """EMR and per-class Hamming loss of the test predictions, beside the two baselines without images.

    Per class (under ``"objects"`` and ``"regions"``: ``toilet`` is both) it also counts the true and false
    positives (a class beats always-negative exactly when it has more true than false positives) and the
    views and houses that show the class in training and in the test set (``train_houses``/``test_houses``:
    the house of each row), so a reader sees which classes the data hardly teaches.
    """
    k = ontology.NUM_OBJECTS
    targets = targets.to(torch.int64)
    predicted = (probabilities >= threshold).to(torch.int64)
    frequent_objects = metrics.most_frequent_label_set(train_targets[:, :k])
    frequent_regions = metrics.most_frequent_label_set(train_targets[:, k:])
    hamming = metrics.hamming_loss(predicted, targets)
    negative = metrics.hamming_loss(torch.zeros_like(targets), targets)
    train_views, train_house_counts = _support(train_targets, train_houses)
    test_views, test_house_counts = _support(targets, test_houses)
    report = {
        "test_images": len(targets),
        "threshold": threshold,
        "emr_objects": metrics.exact_match(predicted[:, :k], targets[:, :k]),
        "emr_regions": metrics.exact_match(predicted[:, k:], targets[:, k:]),
        "baseline_emr_objects": metrics.exact_match(frequent_objects.expand(len(targets), -1), targets[:, :k]),
        "baseline_emr_regions": metrics.exact_match(frequent_regions.expand(len(targets), -1), targets[:, k:]),
        "baseline_label_sets": {
            "objects": [o for o, v in zip(ontology.OBJECTS, frequent_objects.tolist()) if v],
            "regions": [r for r, v in zip(ontology.REGIONS, frequent_regions.tolist()) if v],
        },
        "hamming": _by_kind(hamming),
        "hamming_all_negative": _by_kind(negative),
        "true_positives": _by_kind((predicted & targets).sum(0)),
        "false_positives": _by_kind((predicted & (1 - targets)).sum(0)),
        "train_views": _by_kind(train_views),
        "train_houses": _by_kind(train_house_counts),
        "test_views": _by_kind(test_views),
        "test_houses": _by_kind(test_house_counts),
        "mean_hamming_objects": hamming[:k].mean().item(),
        "mean_hamming_regions": hamming[k:].mean().item(),
    }
    # a region no test image shows has an all-negative loss of 0, which nothing can go below: not checked
    loss, base = report["hamming"]["regions"], report["hamming_all_negative"]["regions"]
    shown = [r for r in ontology.REGIONS if base[r] > 0]
    report["regions_below_all_negative"] = [r for r in shown if loss[r] < base[r]]
    report["regions_shown"] = shown
    return report


def plot_hamming(report: dict, path: str | os.PathLike) -> Path:
    """A PNG: per-class Hamming loss beside the all-negative baseline, objects and regions; then, per region the
    test views show, true minus false positives (above 0 exactly when the region beats always-negative), each
    labelled with the training houses that show it."""
    plt = pyplot()

    fig, axes = plt.subplots(3, 1, figsize=(11, 10.5))
    for ax, names, title in ((axes[0], ontology.OBJECTS, "objects"), (axes[1], ontology.REGIONS, "regions")):
        x = np.arange(len(names))
        ax.bar(x - 0.2, [report["hamming"][title][n] for n in names], 0.4, label="classifier")
        ax.bar(
            x + 0.2, [report["hamming_all_negative"][title][n] for n in names], 0.4, label="always negative", alpha=0.6
        )
        ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
        ax.set_ylabel("Hamming loss")
        ax.set_title(
            f"{title}: EMR {report[f'emr_{title}']:.2f} (most frequent label set: {report[f'baseline_emr_{title}']:.2f})"
        )
        ax.legend(fontsize=8)
    shown = report["regions_shown"]
    margin = [report["true_positives"]["regions"][r] - report["false_positives"]["regions"][r] for r in shown]
    x = np.arange(len(shown))
    axes[2].bar(x, margin, color=["tab:green" if m > 0 else "tab:red" for m in margin])
    axes[2].axhline(0, color="black", lw=0.8)
    ties = [i for i, m in enumerate(margin) if m == 0]  # no bar: as many false as true positives, often none
    axes[2].scatter(ties, [0] * len(ties), color="tab:gray", zorder=3, s=18, label="tie (often: never predicted)")
    if ties:
        axes[2].legend(fontsize=8)
    axes[2].set_xticks(
        x, [f"{r} ({report['train_houses']['regions'][r]})" for r in shown], rotation=60, ha="right", fontsize=8
    )
    axes[2].set_ylabel("true - false positives")
    axes[2].set_title(
        f"regions the test views show: {len(report['regions_below_all_negative'])} of {len(shown)} beat "
        "always-negative (green); in brackets, the training houses that show each"
    )
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def _markdown(report: dict, seconds: float, protocol: str, test_set: str = "unseen houses") -> str:
    lines = [
        f"# Vision classifier ({protocol} protocol)",
        "",
        f"{report['test_images']} test views of {test_set}, threshold {report['threshold']}; time {seconds:.0f} s",
        "",
        "| | objects | regions |",
        "|---|---|---|",
        f"| EMR | **{report['emr_objects']:.3f}** | **{report['emr_regions']:.3f}** |",
        f"| EMR, most frequent label set | {report['baseline_emr_objects']:.3f} | {report['baseline_emr_regions']:.3f} |",
        "| EMR, paper | 0.48 | 0.68 |",
        f"| mean Hamming loss | {report['mean_hamming_objects']:.4f} | {report['mean_hamming_regions']:.4f} |",
        "| mean Hamming loss, paper | 0.0411 | 0.0176 |",
        "",
    ]
    for kind, names in (("objects", ontology.OBJECTS), ("regions", ontology.REGIONS)):
        lines += [
            "",
            f"| {kind[:-1]} | Hamming loss | always negative | true / false positives | training views (houses) "
            "| test views (houses) |",
            "|---|---|---|---|---|---|",
        ]
        for n in names:
            loss, base = report["hamming"][kind][n], report["hamming_all_negative"][kind][n]
            mark = " **below**" if loss < base else ""
            counts = {
                c: report[c][kind][n]
                for c in (
                    "true_positives",
                    "false_positives",
                    "train_views",
                    "train_houses",
                    "test_views",
                    "test_houses",
                )
            }
            lines.append(
                f"| {n} | {loss:.4f}{mark} | {base:.4f} | {counts['true_positives']} / {counts['false_positives']} | "
                f"{counts['train_views']} ({counts['train_houses']}) | {counts['test_views']} ({counts['test_houses']}) |"
            )
    shown, below = report["regions_shown"], report["regions_below_all_negative"]
    lines += [
        "",
        f"Regions below always-negative: {len(below)} of the {len(shown)} the test views show. A class goes "
        "below exactly when it has more true than false positives.",
    ]
    return "\n".join(lines) + "\n"


def load_or_build(world, protocol: str, houses: str | None, path: Path, progress: bool) -> VisionDataset:
    """The data set at ``path``, built (and saved) first when it does not exist. On a SoundSpaces root ``houses``
    is the episode split whose scenes it holds."""
    if path.exists():
        data = VisionDataset.load(path)
        expected = houses or ontology.protocol(protocol)["houses"]
        if (
            data.meta.get("house_split", ontology.protocol(data.meta["protocol"])["houses"]) != expected
            or data.meta["world"] != world.describe()
        ):
            raise ValueError(
                f"{path} holds views of {data.meta.get('house_split')} houses of {data.meta['world']}, "
                f"not {expected} houses of {world.describe()}; delete it or choose another data_dir"
            )
        return data

    if isinstance(world, SoundSpacesWorld):
        data = build_root_vision_dataset(world, houses, protocol, progress=progress)
    else:
        data = build_vision_dataset(world, protocol, houses=houses, progress=progress)
    data.save(path)
    return data


def root_splits(world: SoundSpacesWorld) -> tuple[str, str]:
    """``(train, test)`` episode splits of a root whose scenes the vision sets hold, every scene's ``.house`` file
    checked first: a missing one is named, with why it is needed."""
    splits = world.splits
    if "train" not in splits:
        raise ValueError(
            f"the SoundSpaces root {world.layout.data} has no train split (it holds {', '.join(splits) or 'none'}); "
            "the vision classifier trains on the scenes of its train episodes"
        )
    test = "test" if "test" in splits else "val" if "val" in splits else "train"
    for split in sorted({"train", test}):
        for index in world.split_scenes(split):
            path = world.layout.house_file(world.house_id(index))
            if not path.is_file():
                raise FileNotFoundError(
                    f"{path} is missing: the vision classifier cannot be trained on the SoundSpaces root "
                    f"{world.layout.data} without it, because the cached observations carry no object or region "
                    f"labels and ksaven derives them from each scene's Matterport3D .house file (its "
                    f"house_segmentations/{world.house_id(index)}.house, placed there); add it, or train the "
                    "classifier on ksaven's houses (data.world='') and use that checkpoint on the root"
                )
    return "train", test


def train_vision_classifier(config: VisionPretrainConfig, *, resume: bool | str = False, progress: bool = True) -> dict:
    """Build the data sets if needed, train, and report (see the module docstring). Returns the report."""
    start = time.perf_counter()
    if not 0.0 < config.model.threshold < 1.0:
        raise ValueError(f"model.threshold={config.model.threshold} must lie strictly between 0 and 1")
    out, data_dir = Path(config.out_dir), Path(config.data_dir)
    if config.data.world:
        world = open_data(config.data.world)
        train_split, test_split = root_splits(world)
        train_data = load_or_build(
            world, config.data.protocol, train_split, data_dir / f"vision_soundspaces_{train_split}.npz", progress
        )
        test_data = load_or_build(
            world, config.data.protocol, test_split, data_dir / f"vision_soundspaces_{test_split}.npz", progress
        )
        test_set_name = f"the scenes of the root's {test_split} split"
    else:
        world = World(config.data.world_seed, config.data.num_houses)
        train_data = load_or_build(
            world, config.data.protocol, None, data_dir / f"vision_{config.data.protocol}.npz", progress
        )
        test_data = load_or_build(world, config.data.protocol, "unseen", data_dir / "vision_unseen.npz", progress)
        test_set_name = "unseen houses"
    train_rows, val_rows = split_houses(train_data.house, config.data.val_share, config.data.split_seed)
    mean, std = channel_stats(train_data.rgb[train_rows])
    train_set = ViewSet(
        train_data,
        train_rows,
        mean,
        std,
        augment=config.data.augment,
        shift=config.data.shift,
        jitter=config.data.jitter,
    )
    val_set = ViewSet(train_data, val_rows, mean, std)
    test_set = ViewSet(test_data, None, mean, std)
    model_config = {
        "in_channels": 3,
        "num_outputs": NUM_LABELS,
        "width": config.model.width,
        "stem": config.model.stem,
        "output": "sigmoid",
        "channels": 3,
        "mean": mean,
        "std": std,
        "threshold": config.model.threshold,
    }
    torch.manual_seed(config.train.seed)
    net = resnet18(
        3, NUM_LABELS, width=config.model.width, stem=config.model.stem, weights=config.model.weights or None
    )
    threshold = config.model.threshold
    result = fit(
        net,
        lambda o, t: torch.nn.functional.binary_cross_entropy_with_logits(o, t.float()),
        train_set,
        val_set,
        config=config.train,
        directory=out,
        kind="vision_classifier",
        model_config=model_config,
        run_config=config_dict(config),
        metrics_fn=lambda o, t: emr_metrics(o, t, threshold),
        resume=resume,
        progress=progress,
    )
    net.load_state_dict(load_checkpoint(out / "best.pt", "vision_classifier")["model"])
    probabilities, _ = predict(net, test_set, torch.sigmoid, batch_size=256)
    report = vision_report(
        probabilities,
        test_set.targets(),
        train_set.targets(),
        threshold,
        train_houses=train_data.house[train_rows],
        test_houses=test_data.house,
    )
    seconds = time.perf_counter() - start
    report.update(
        best_epoch=result.best_epoch,
        epochs_run=len(result.history),
        seconds=seconds,
        train_images=len(train_set),
        val_images=len(val_set),
        protocol=config.data.protocol,
        checkpoint=str(out / "best.pt"),
    )
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.md").write_text(_markdown(report, seconds, config.data.protocol, test_set_name))
    plot_hamming(report, out / "hamming.png")
    return report
