"""The vision classifier's data set, built from rendered views as the paper's appendix describes.

One image per node and heading of the houses the protocol allows (``strict``: seen houses; ``paper``: all),
with multi-label targets for the 21 objects and 24 regions read from the label maps, kept or dropped by
the appendix's filters, in order:

1. drop an image if 75% or more of its pixels are black;
2. drop it if none of the 21 objects is in it;
3. drop it if its most frequent object covers less than 3% of the pixels;
4. drop a label whose pixel share is below 0.18 (objects) or 0.2 (regions) of the share of the image's most
   frequent label of its kind.

Seeing an object is not hearing it: the targets cover all 21 objects under either protocol. On a SoundSpaces root
(:func:`build_root_vision_dataset`) the views are its cached observations and the label maps come from the scenes'
``.house`` files (:mod:`ksaven.soundspaces.labels`), through the same filters. The set is one
compressed ``.npz``: ``rgb`` uint8 [M, 3, 128, 128], ``targets`` uint8 [M, 45] (objects, then regions),
``house``, ``node``, ``heading`` int [M], and ``meta`` (JSON: protocol, world, the count each filter
removed).
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ksaven import keys, ontology
from ksaven.sensors.vision import ViewCache
from ksaven.soundspaces.labels import scene_label_maps
from ksaven.world.world import World

BLACK_SHARE = 0.75  # filter 1
MIN_TOP_OBJECT_SHARE = 0.03  # filter 3
OBJECT_LABEL_RATIO = 0.18  # filter 4, objects
REGION_LABEL_RATIO = 0.2  # filter 4, regions
FILTERS = ("mostly black", "no object", "top object under 3%")


@dataclasses.dataclass
class VisionDataset:
    rgb: np.ndarray  # uint8 [M, 3, 128, 128]
    targets: np.ndarray  # uint8 [M, 45]
    house: np.ndarray
    node: np.ndarray
    heading: np.ndarray
    meta: dict

    def __len__(self) -> int:
        return len(self.targets)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the set (compressed npz), through a temporary file renamed into place."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp.npz")
        np.savez_compressed(
            tmp,
            rgb=self.rgb,
            targets=self.targets,
            house=self.house,
            node=self.node,
            heading=self.heading,
            meta=np.array(json.dumps(self.meta)),
        )
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> VisionDataset:
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"vision data set {path} does not exist; build it with `ksaven dataset vision`")
        with np.load(path) as f:
            return cls(f[keys.RGB], f["targets"], f["house"], f["node"], f["heading"], json.loads(str(f["meta"])))


def label_targets(objects: np.ndarray, regions: np.ndarray) -> tuple[np.ndarray, str | None]:
    """Targets uint8 [45] of one view from its label maps [H, W], or None and the filter that drops it.

    ``objects``/``regions`` hold category indices per pixel, -1 where none (as the view cache stores them).
    """
    pixels = objects.size
    object_counts = np.bincount(objects[objects >= 0].ravel(), minlength=ontology.NUM_OBJECTS)
    if object_counts.sum() == 0:
        return None, FILTERS[1]
    if object_counts.max() < MIN_TOP_OBJECT_SHARE * pixels:
        return None, FILTERS[2]
    region_counts = np.bincount(regions[regions >= 0].ravel(), minlength=ontology.NUM_REGIONS)
    targets = np.zeros(ontology.NUM_OBJECTS + ontology.NUM_REGIONS, dtype=np.uint8)
    targets[: ontology.NUM_OBJECTS] = object_counts >= OBJECT_LABEL_RATIO * object_counts.max()
    targets[: ontology.NUM_OBJECTS] &= object_counts > 0
    if region_counts.sum():
        targets[ontology.NUM_OBJECTS :] = (region_counts >= REGION_LABEL_RATIO * region_counts.max()) & (
            region_counts > 0
        )
    return targets, None


def build_vision_dataset(
    world: World,
    protocol: str = "strict",
    *,
    houses: str | None = None,
    cache: ViewCache | None = None,
    progress: bool = True,
) -> VisionDataset:
    """Views of the protocol's houses through the appendix's filters (see the module docstring).

    ``houses`` (``seen``, ``unseen`` or ``all``) replaces the protocol's houses: ``unseen`` gives the test set.
    """
    split = ontology.protocol(protocol)["houses"] if houses is None else houses
    houses = world.house_indices(split)
    cache = ViewCache() if cache is None else cache
    collected = _Collected()
    for index in tqdm(houses, desc="vision data", unit="house", disable=not progress, leave=False):
        views = cache.views(world.house(index))
        collected.add(index, views.rgb, views.labels())
    return collected.dataset({"protocol": protocol, "house_split": split, "world": world.describe()}, houses)


def build_root_vision_dataset(world, split: str, protocol: str = "strict", *, progress: bool = True) -> VisionDataset:
    """Views of the scenes that a SoundSpaces root's episode split ``split`` uses, labelled from their ``.house``
    files (:func:`ksaven.soundspaces.labels.scene_label_maps`; a missing one is named), through the same filters.
    ``house`` is the scene's index in the root; ``meta["house_split"]`` is ``split``."""
    houses = world.split_scenes(split)
    collected = _Collected()
    for index in tqdm(houses, desc="vision data", unit="scene", disable=not progress, leave=False):
        scene = world.house(index)
        collected.add(index, scene.views().rgb, scene_label_maps(scene))
    return collected.dataset({"protocol": protocol, "house_split": split, "world": world.describe()}, houses)


class _Collected:
    """The views kept so far through the filters, and the count each filter removed."""

    def __init__(self):
        self.removed = dict.fromkeys(FILTERS, 0)
        self.total = 0
        self.rgb, self.targets, self.house, self.node, self.heading = [], [], [], [], []

    def add(self, index: int, rgb: np.ndarray, labels: dict[str, np.ndarray]) -> None:
        """Filter the views ``rgb`` [N, 4, 3, H, W] of house ``index`` by their label maps [N, 4, h, w]."""
        for node in range(rgb.shape[0]):
            for heading in range(4):
                self.total += 1
                image = rgb[node, heading]
                if (image.max(axis=0) == 0).mean() >= BLACK_SHARE:
                    self.removed[FILTERS[0]] += 1
                    continue
                target, dropped = label_targets(labels["objects"][node, heading], labels["regions"][node, heading])
                if dropped:
                    self.removed[dropped] += 1
                    continue
                self.rgb.append(np.asarray(image))
                self.targets.append(target)
                self.house.append(index)
                self.node.append(node)
                self.heading.append(heading)

    def dataset(self, meta: dict, houses) -> VisionDataset:
        meta = {**meta, "houses": list(houses), "views": self.total, "kept": len(self.targets), "removed": self.removed}
        return VisionDataset(
            rgb=np.stack(self.rgb) if self.rgb else np.zeros((0, 3, 128, 128), dtype=np.uint8),
            targets=np.stack(self.targets) if self.targets else np.zeros((0, 45), dtype=np.uint8),
            house=np.array(self.house, dtype=np.int64),
            node=np.array(self.node, dtype=np.int64),
            heading=np.array(self.heading, dtype=np.int64),
            meta=meta,
        )
