"""The audio classifier: spectrogram data sets made in the simulator, a ResNet-18 trained on them, its report.

Data
    Sample ``i`` of a set is drawn from ``SeedSequence([seed, set code, i])`` alone: a category uniformly
    from the set's categories, then a house of the set's houses that has one, an instance of it (a goal
    object, as episodes use), a receiver node and heading, a clip of the set's clip split and a second of
    that clip. What the receiver hears there is rendered by ``AudioSensor.render`` (the env's own acoustics)
    and turned into ``[3, 65, 26]`` (log-mel left, right, GCC-PHAT) by ``binaural_spectrogram``, the
    transform's function. The sets, under protocol ``strict`` (``paper``):

    ========== ============================= =================================== ===========
    set        houses                        objects                             clips
    ========== ============================= =================================== ===========
    train      seen (all)                    heard (all 21)                      train
    val        seen (all)                    heard (all 21)                      val
    test       unseen                        heard                               test
    unheard    unseen                        unheard                             test
    ========== ============================= =================================== ===========

    With ``data.world=soundspaces:ROOT`` the samples are a SoundSpaces root's instead
    (:mod:`ksaven.soundspaces.samples`): each set draws from the root's episode split of its name (``unheard``:
    ``test``), its scenes, sources and sounds, and hears them through the root's RIR files.

    Under ``strict`` the five unheard outputs are never a target, so the ``unheard`` set measures where the
    probability of a never-heard sound goes (:func:`~ksaven.pretrain.metrics.family_mass`).

Storage
    ``<data_dir>/<set>/shard_XXXXX/`` holds ``spectrograms.npy`` float16 [n, 3, 65, 26] (10 KB a sample),
    ``labels.npy`` int64 [n] (the object's index in ``ontology.OBJECTS``), ``info.npy`` int32 [n, 7] (house,
    object instance, node, heading, clip, second, label), ``targets.npy`` float32 [n, 3] (the object's centre
    in the receiver's frame, metres ahead and left, as the privileged ``goal_rel``, and the DRR: what
    ``ksaven.pretrain.locator`` trains on) and ``digests.json`` (their BLAKE2b digests, checked
    on every read: a damaged shard is made again), written to a temporary folder and renamed into place, so an interrupted generation resumes
    at the first missing shard; the sets are read through memory maps, so a set larger than memory trains
    as well. ``<data_dir>/data.json`` names the data config; reusing the folder with another one is an
    error. Shards are made by ``workers`` processes (spawned, so a script that calls this needs the
    ``if __name__ == "__main__":`` guard) of one torch thread each; the samples are the same bits whatever
    the number of workers.

Training and report
    :func:`train_audio_classifier` generates (or resumes) the data, trains with ``ksaven.pretrain.loop.fit``
    (cross-entropy, Adam, early stopping on ``val``) and evaluates ``best.pt`` on ``test`` and ``unheard``:
    accuracy overall and per class, the confusion matrix (``confusion.png``), and the mean family mass of
    unheard sounds, written to ``report.json`` and ``report.md``.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import json
import multiprocessing
import os
import shutil
import time
import warnings
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset
from tqdm.auto import tqdm

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict
from ksaven.files import FileFormatError, check_digests, file_digest
from ksaven.modules.resnet import resnet18
from ksaven.plots import pyplot, save_figure
from ksaven.pretrain import metrics
from ksaven.pretrain.loop import TrainConfig, fit, predict
from ksaven.sensors.audio import AudioSensor
from ksaven.sensors.sounds import SoundLibrary, family_assignment
from ksaven.sensors.state import to_frame
from ksaven.soundspaces.samples import SoundSpacesAudioSamples
from ksaven.soundspaces.world import parse_data
from ksaven.world import World

SETS = ("train", "val", "test", "unheard")
_SET_CODE = {name: i + 1 for i, name in enumerate(SETS)}
SHAPE = (3, 65, 26)
DATA_VERSION = 1  # of the stored layout and of what a sample holds; another version is refused
_INFO = ("house", "object", "node", "heading", "clip", "second", "label")  # columns of info.npy


@dataclasses.dataclass
class AudioDataConfig:
    """What the spectrogram sets hold (the paper: 1.2 M train, 0.3 M test)."""

    protocol: str = "strict"  # strict: seen houses, heard objects; paper: all houses, all objects
    object_split: str = "default"  # which objects are unheard (ontology.object_split)
    families: str = "default"  # sound families: default or shuffled (the control)
    train: int = 16_000  # spectrograms per set
    val: int = 2_000
    test: int = 4_000
    unheard: int = 2_000
    shard_size: int = 2_000  # samples per stored shard (the unit of resuming)
    workers: int = 2  # generating processes (0: in this process)
    seed: int = 0  # seeds every sample
    world_seed: int = 0  # the world the houses come from
    num_houses: int = ontology.NUM_HOUSES
    world: str = ""  # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces root's sounds and RIRs (set = its split)


@dataclasses.dataclass
class AudioModelConfig:
    channels: int = 3  # 3: log-mel left, right and GCC-PHAT; 2: log-mel only
    width: int = 32  # first-stage channels of the ResNet-18 (64 in the paper's)
    stem: str = "image"  # image: 7x7/2 + max-pool; small: 3x3/1 (4x the compute on 65 x 26)
    weights: str = ""  # an optional state-dict file to start from (no ImageNet weights ship)


@dataclasses.dataclass
class AudioPretrainConfig:
    """The ``pretrain_audio`` recipe (``ksaven/configs/pretrain_audio.yaml`` mirrors these defaults)."""

    out_dir: str = "ksaven_runs/pretrain_audio"  # checkpoints, logs and the report
    data_dir: str = ""  # where the spectrograms go ("": <out_dir>/data)
    data: AudioDataConfig = dataclasses.field(default_factory=AudioDataConfig)
    model: AudioModelConfig = dataclasses.field(default_factory=AudioModelConfig)
    train: TrainConfig = dataclasses.field(default_factory=lambda: TrainConfig(epochs=8, patience=2))


# --------------------------------------------------------------------------------------------- sampling
def set_plan(name: str, protocol: str, object_split: str = "default") -> tuple[str, tuple[str, ...], str]:
    """(house split, categories, clip use) of set ``name`` under ``protocol``."""
    if name not in SETS:
        raise ValueError(f"unknown audio set {name!r}; expected one of {SETS}")
    plan = ontology.protocol(protocol)
    split = ontology.object_split(object_split)
    trained = split.heard if plan["objects"] == "heard" else ontology.OBJECTS
    return {
        "train": (plan["houses"], trained, "train"),
        "val": (plan["houses"], trained, "val"),
        "test": ("unseen", split.heard, "test"),
        "unheard": ("unseen", split.unheard, "test"),
    }[name]


def _check(data: AudioDataConfig) -> None:
    ontology.protocol(data.protocol)
    ontology.object_split(data.object_split)
    for name in (*SETS, "shard_size"):
        if getattr(data, name) < (1 if name == "shard_size" else 0):
            raise ValueError(
                f"data.{name}={getattr(data, name)} must be {'positive' if name == 'shard_size' else '>= 0'}"
            )
    if data.workers < 0:
        raise ValueError(f"data.workers={data.workers} must be >= 0 (0 generates in this process)")
    if data.world and (parse_data(data.world) is None or data.families != "default"):
        raise ValueError(
            f"data.world={data.world!r}, data.families={data.families!r}: the world is '' (ksaven's houses) or "
            f"soundspaces:ROOT, whose own sounds play (families must be 'default' there)"
        )


class _Generator:
    """Renders the samples of one set (in a worker process or in this one)."""

    def __init__(self, data: AudioDataConfig, name: str):
        self.data, self.name = data, name
        self.world = World(data.world_seed, data.num_houses)
        self.sounds = SoundLibrary(families=data.families)
        house_split, categories, use = set_plan(name, data.protocol, data.object_split)
        self.clips = ontology.clip_indices(use)
        self.houses = self.world.house_indices(house_split)
        self.instances: dict[str, list[tuple[int, int]]] = {}  # category -> [(house, object)]
        for h in self.houses:
            house = self.world.house(h)
            for obj in house.goal_objects(categories):
                self.instances.setdefault(house.objects[obj].category, []).append((h, obj))
        self.categories = tuple(c for c in categories if c in self.instances)
        missing = sorted(set(categories) - set(self.categories))
        if not self.categories:
            raise ValueError(f"no house of split {house_split!r} has any of {categories}: set {name!r} is empty")
        if missing:
            warnings.warn(f"audio set {name!r}: no {house_split} house has {missing}; they are left out", stacklevel=2)

    def draw(self, index: int) -> tuple[int, ...]:
        rng = np.random.default_rng(np.random.SeedSequence([self.data.seed, _SET_CODE[self.name], index]))
        category = self.categories[rng.integers(len(self.categories))]
        options = self.instances[category]
        house_index, obj = options[rng.integers(len(options))]
        house = self.world.house(house_index)
        node = int(rng.integers(house.nav.num_nodes))
        heading = int(rng.integers(4))
        clip = int(self.clips[rng.integers(len(self.clips))])
        second = int(rng.integers(self.sounds.clip_seconds(category, clip)))
        return house_index, obj, node, heading, clip, second, ontology.OBJECTS.index(category)

    def render(self, info: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(audio float32 [n, 2, 16000], targets float32 [n, 3]: the object's (ahead, left) offset and the DRR)
        of the samples ``info`` [n, 7] (rows of :meth:`draw`)."""
        sensor = self._sensor
        audio, ratio = sensor.render_many(
            [
                (int(h), self.world.house(int(h)), int(o), int(n), int(d), ontology.OBJECTS[c], int(k), int(s))
                for h, o, n, d, k, s, c in info
            ]
        )
        targets = np.empty((len(info), 3), dtype=np.float32)
        targets[:, 2] = ratio
        for row, (h, o, n, d, *_) in enumerate(info):
            house = self.world.house(int(h))
            offset = house.objects[int(o)].center[:2] - house.nav.positions[int(n)]
            targets[row, :2] = to_frame(offset[None], np.array([int(d)]))[0]
        return audio, targets

    def begin_shard(self) -> None:
        """A fresh sensor for each shard, so its caches stay bounded by the shard."""
        self._sensor = AudioSensor(self.sounds)


def make_shard_arrays(generator, start: int, stop: int) -> dict[str, np.ndarray]:
    """The arrays of samples ``start`` to ``stop`` of ``generator`` (a ``_Generator`` or, on a SoundSpaces root,
    :class:`~ksaven.soundspaces.samples.SoundSpacesAudioSamples`; see the module docstring's Storage). The
    spectrogram function is imported here, only when a shard is made, because its package (``ksaven.transforms``)
    imports torchrl, whose import takes seconds and sets the multiprocessing start method, which importing this
    module (as ``ksaven pretrain`` does before it reads its arguments) should not do."""
    from ksaven.transforms.functional import binaural_spectrogram

    generator.begin_shard()
    info = np.array([generator.draw(i) for i in range(start, stop)], dtype=np.int32).reshape(-1, len(_INFO))
    spectrogram = np.empty((len(info), *SHAPE), dtype=np.float16)
    targets = np.empty((len(info), 3), dtype=np.float32)
    for block in range(0, len(info), 64):
        audio, targets[block : block + 64] = generator.render(info[block : block + 64])
        spectrogram[block : block + 64] = binaural_spectrogram(torch.from_numpy(audio))[0].numpy()
    return {"spectrograms": spectrogram, "labels": info[:, -1].astype(np.int64), "info": info, "targets": targets}


def _generator(data: AudioDataConfig, name: str):
    """Set ``name``'s sample source: ksaven's houses, or the SoundSpaces root ``data.world`` names (its split of the
    set's name; ``unheard`` draws from ``test``)."""
    if not data.world:
        return _Generator(data, name)
    _, categories, _ = set_plan(name, data.protocol, data.object_split)
    split = "test" if name == "unheard" else name
    return SoundSpacesAudioSamples(data.world, split, categories, data.seed, _SET_CODE[name])


_WORKER: dict[str, object] = {}


def _worker_init() -> None:
    torch.set_num_threads(1)


def _make_shard(data: AudioDataConfig, name: str, start: int, stop: int, directory: str) -> int:
    key = json.dumps([name, config_dict(data)], sort_keys=True)
    if key not in _WORKER:
        _WORKER.clear()
        _WORKER[key] = _generator(data, name)
    arrays = make_shard_arrays(_WORKER[key], start, stop)
    final = Path(directory)
    tmp = final.with_name(f".{final.name}.tmp{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for field, array in arrays.items():
        np.save(tmp / f"{field}.npy", array)
    digests = {f"{field}.npy": file_digest(tmp / f"{field}.npy") for field in arrays}
    (tmp / "digests.json").write_text(json.dumps(digests, indent=1))  # before info.npy counts: see _shard_ok
    try:
        os.replace(tmp, final)
    except OSError:  # another process finished the same shard first
        shutil.rmtree(tmp, ignore_errors=True)
    return stop - start


def _shard_ok(shard: Path) -> bool:
    """Whether ``shard`` is complete and its files match their digests; a damaged one is removed (with a
    warning) so that it is made again."""
    if not (shard / "info.npy").exists():
        return False
    try:
        check_digests(shard, json.loads((shard / "digests.json").read_text()))
        return True
    except FileNotFoundError:  # a shard written before digests is trusted
        return True
    except (ValueError, OSError) as exc:
        warnings.warn(f"making {shard} again: {exc}", stacklevel=3)
        shutil.rmtree(shard, ignore_errors=True)
        return False


def _shard_ranges(total: int, size: int) -> list[tuple[int, int]]:
    return [(start, min(start + size, total)) for start in range(0, total, size)]


def _shard_dir(root: Path, name: str, index: int) -> Path:
    return root / name / f"shard_{index:05d}"


def generate_audio_data(data: AudioDataConfig, directory: str | os.PathLike, *, progress: bool = True) -> Path:
    """Make (or finish making) every set of ``data`` under ``directory``; returns ``directory``."""
    _check(data)
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    stamp = root / "data.json"
    wanted = {"version": DATA_VERSION, **config_dict(data)}
    comparable = {k: v for k, v in wanted.items() if k != "workers"}
    if stamp.exists():
        have = {k: v for k, v in json.loads(stamp.read_text()).items() if k != "workers"}
        if have != comparable:
            diff = {k: (have.get(k), v) for k, v in comparable.items() if have.get(k) != v}
            raise ValueError(
                f"{root} holds spectrograms of another data config (differs in {diff}, as (there, asked)); "
                f"choose another data_dir or delete {root}"
            )
    else:
        stamp.write_text(json.dumps(wanted, indent=1))
    jobs = []
    for name in SETS:
        for i, (start, stop) in enumerate(_shard_ranges(getattr(data, name), data.shard_size)):
            if not _shard_ok(_shard_dir(root, name, i)):
                jobs.append((name, start, stop, str(_shard_dir(root, name, i))))
    if not jobs:
        return root
    bar = tqdm(
        total=sum(stop - start for _, start, stop, _ in jobs),
        desc="spectrograms",
        unit="sample",
        disable=not progress,
        smoothing=0.05,
    )
    if data.workers == 0:  # one thread, as in a worker: the samples are the same bits either way
        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            for job in jobs:
                bar.update(_make_shard(data, *job))
        finally:
            torch.set_num_threads(threads)
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(data.workers, mp_context=context, initializer=_worker_init) as pool:
            futures = [pool.submit(_make_shard, data, *job) for job in jobs]
            for future in concurrent.futures.as_completed(futures):
                bar.update(future.result())
    bar.close()
    return root


# ---------------------------------------------------------------------------------------------- data set
class SpectrogramSet(Dataset):
    """One generated set: ``(spectrogram float32 [channels, 65, 26], label)`` pairs, normalised per channel.

    Args:
        directory: the data folder; name: the set.
        channels: 3 (log-mel left, right, GCC-PHAT) or 2 (log-mel only).
        mean, std: per-channel normalisation (None: none).
    """

    def __init__(self, directory: str | os.PathLike, name: str, channels: int = 3, mean=None, std=None):
        if channels not in (2, 3):
            raise ValueError(f"channels={channels}; expected 3 (with GCC-PHAT) or 2 (log-mel only)")
        shards = sorted((Path(directory) / name).glob("shard_*"))
        if not shards:
            raise FileNotFoundError(f"no {name!r} spectrograms under {directory}; run generate_audio_data first")
        for shard in shards:
            if (shard / "digests.json").exists():
                try:
                    check_digests(shard, json.loads((shard / "digests.json").read_text()))
                except ValueError as exc:
                    raise FileFormatError(
                        f"{exc}; run generate_audio_data (or the pretrain_audio recipe) again and "
                        f"it makes the damaged shard anew"
                    ) from exc
        self.channels = channels
        self.spectrograms = [np.load(s / "spectrograms.npy", mmap_mode="r") for s in shards]
        self.labels = np.concatenate([np.load(s / "labels.npy") for s in shards])
        self.info = np.concatenate([np.load(s / "info.npy") for s in shards])
        self.offsets = np.cumsum([0] + [len(s) for s in self.spectrograms])
        self.mean = None if mean is None else torch.tensor(mean, dtype=torch.float32).reshape(-1, 1, 1)
        self.std = None if std is None else torch.tensor(std, dtype=torch.float32).reshape(-1, 1, 1)

    def __len__(self) -> int:
        return int(self.offsets[-1])

    def raw(self, index: int) -> np.ndarray:
        shard = int(np.searchsorted(self.offsets, index, side="right") - 1)
        return self.spectrograms[shard][index - self.offsets[shard], : self.channels]

    def __getitem__(self, index: int):
        x = torch.from_numpy(np.asarray(self.raw(index), dtype=np.float32))
        if self.mean is not None:
            x = (x - self.mean) / self.std
        return x, int(self.labels[index])

    def channel_stats(self, limit: int = 4096) -> tuple[list[float], list[float]]:
        """Per-channel mean and std over (the first ``limit``) samples."""
        x = np.stack([self.raw(i) for i in range(min(limit, len(self)))]).astype(np.float64)
        return x.mean(axis=(0, 2, 3)).tolist(), np.maximum(x.std(axis=(0, 2, 3)), 1e-6).tolist()


# ------------------------------------------------------------------------------------------------ report
def audio_report(
    test: tuple[torch.Tensor, torch.Tensor],
    unheard: tuple[torch.Tensor, torch.Tensor],
    *,
    families: str = "default",
    object_split: str = "default",
) -> dict:
    """Accuracy overall and per class on ``test``, the confusion matrix of both sets, and the family mass
    of the ``unheard`` sounds (overall, and per unheard object)."""
    assignment = family_assignment(families)
    names = sorted(set(assignment.values()))
    family_of = torch.tensor([names.index(assignment[o]) for o in ontology.OBJECTS])
    probs = torch.cat([test[0], unheard[0]])
    targets = torch.cat([test[1], unheard[1]])
    confusion = metrics.confusion_matrix(probs.argmax(-1), targets, ontology.NUM_OBJECTS)
    per_class = metrics.per_class_accuracy(metrics.confusion_matrix(test[0].argmax(-1), test[1], ontology.NUM_OBJECTS))
    split = ontology.object_split(object_split)
    heard = set(split.heard)
    report = {
        "test_accuracy": metrics.accuracy(test[0], test[1]),
        "test_samples": len(test[1]),
        "per_class_accuracy": {o: float(a) for o, a in zip(ontology.OBJECTS, per_class.tolist()) if not np.isnan(a)},
        "confusion": confusion.tolist(),
        "unheard_samples": len(unheard[1]),
    }
    if len(unheard[1]):
        mass = metrics.family_mass(unheard[0], unheard[1], family_of)
        per_object, relatives = {}, {}
        for o in split.unheard:
            rows = unheard[1] == ontology.OBJECTS.index(o)
            if rows.any():
                per_object[o] = mass[rows].mean().item()
            relatives[o] = [c for c in ontology.OBJECTS if assignment[c] == assignment[o] and c in heard]
        # an unheard object whose family has no heard member (tv_monitor, alone in ``electronic``) cannot
        # be placed in its family by a classifier that never outputs it: scored apart, not in the mean
        scored = torch.tensor([bool(relatives[ontology.OBJECTS[t]]) for t in unheard[1].tolist()])
        report["unheard_family_mass"] = mass[scored].mean().item() if scored.any() else float("nan")
        report["unheard_family_mass_per_object"] = per_object
        report["unheard_heard_relatives"] = relatives
        report["unheard_accuracy"] = metrics.accuracy(unheard[0], unheard[1])
    return report


def plot_confusion(confusion, path: str | os.PathLike, title: str = "audio classifier") -> Path:
    """A row-normalised confusion matrix as a PNG (rows: true object, columns: predicted)."""
    plt = pyplot()

    counts = np.asarray(confusion, dtype=np.float64)
    shares = counts / np.maximum(counts.sum(1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(8.5, 7.5))
    image = ax.imshow(shares, cmap="viridis", vmin=0, vmax=1)
    ax.set_xticks(range(len(ontology.OBJECTS)), ontology.OBJECTS, rotation=90, fontsize=8)
    ax.set_yticks(range(len(ontology.OBJECTS)), ontology.OBJECTS, fontsize=8)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true (test and unheard sets)")
    ax.set_title(title)
    fig.colorbar(image, ax=ax, fraction=0.046, label="share of the true object's samples")
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def _markdown(report: dict, seconds: float) -> str:
    lines = [
        "# Audio classifier",
        "",
        f"test accuracy (heard objects, unseen houses, test clips): **{100 * report['test_accuracy']:.1f}%** "
        f"on {report['test_samples']} spectrograms (paper: 97.3%)",
    ]
    if "unheard_family_mass" in report:
        lines.append(
            f"unheard objects: mean probability on the sound's family {report['unheard_family_mass']:.2f} "
            f"(objects with a heard relative), accuracy {100 * report['unheard_accuracy']:.1f}%"
        )
    lines += ["", f"time: {seconds:.0f} s", "", "| object | test accuracy |", "|---|---|"]
    lines += [f"| {o} | {100 * a:.1f}% |" for o, a in report["per_class_accuracy"].items()]
    if report.get("unheard_family_mass_per_object"):
        lines += ["", "| unheard object | family mass | heard relatives |", "|---|---|---|"]
        for o, m in report["unheard_family_mass_per_object"].items():
            lines.append(f"| {o} | {m:.2f} | {', '.join(report['unheard_heard_relatives'][o]) or '(none)'} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------- training
def train_audio_classifier(config: AudioPretrainConfig, *, resume: bool | str = False, progress: bool = True) -> dict:
    """Generate the data, train, and report (see the module docstring). Returns the report."""
    start = time.perf_counter()
    out = Path(config.out_dir)
    data_dir = Path(config.data_dir) if config.data_dir else out / "data"
    if config.model.channels not in (2, 3):
        raise ValueError(f"model.channels={config.model.channels}; expected 3 (with GCC-PHAT) or 2 (log-mel only)")
    generate_audio_data(config.data, data_dir, progress=progress)
    channels = config.model.channels
    mean, std = SpectrogramSet(data_dir, "train", channels).channel_stats()
    sets = {name: SpectrogramSet(data_dir, name, channels, mean, std) for name in SETS}
    model_config = {
        "in_channels": channels,
        "num_outputs": ontology.NUM_OBJECTS,
        "width": config.model.width,
        "stem": config.model.stem,
        "output": "softmax",
        "channels": channels,
        "mean": mean,
        "std": std,
    }
    torch.manual_seed(config.train.seed)
    net = resnet18(
        channels,
        ontology.NUM_OBJECTS,
        width=config.model.width,
        stem=config.model.stem,
        weights=config.model.weights or None,
    )
    result = fit(
        net,
        torch.nn.functional.cross_entropy,
        sets["train"],
        sets["val"],
        config=config.train,
        directory=out,
        kind="audio_classifier",
        model_config=model_config,
        run_config=config_dict(config),
        metrics_fn=lambda o, t: {"accuracy": metrics.accuracy(o, t)},
        resume=resume,
        progress=progress,
    )

    net.load_state_dict(load_checkpoint(out / "best.pt", "audio_classifier")["model"])
    softmax = functools.partial(torch.softmax, dim=-1)
    report = audio_report(
        predict(net, sets["test"], softmax),
        predict(net, sets["unheard"], softmax),
        families=config.data.families,
        object_split=config.data.object_split,
    )
    seconds = time.perf_counter() - start
    report.update(
        best_epoch=result.best_epoch,
        epochs_run=len(result.history),
        seconds=seconds,
        protocol=config.data.protocol,
        checkpoint=str(out / "best.pt"),
    )
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.md").write_text(_markdown(report, seconds))
    plot_confusion(report["confusion"], out / "confusion.png", f"audio classifier ({config.data.protocol})")
    return report
