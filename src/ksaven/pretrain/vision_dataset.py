"""The vision classifier's data set, built from rendered views as the paper's appendix describes.

One image per node and heading of the houses the protocol allows (``strict``: seen houses; ``paper``: all),
with multi-label targets for the 21 objects and 24 regions read from the label maps, kept or dropped by
the appendix's filters, in order:

1. drop an image if 75% or more of its pixels are black;
2. drop it if none of the 21 objects is in it;
3. drop it if its most frequent object covers less than 3% of the pixels;
4. drop a label whose pixel share is below 0.18 (objects) or 0.2 (regions) of the share of the image's most
   frequent label of its kind.

Seeing an object is not hearing it: the targets cover all 21 objects under either protocol. The set is one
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
    removed = dict.fromkeys(FILTERS, 0)
    rgb, targets, house_ids, nodes, headings = [], [], [], [], []
    total = 0
    for index in tqdm(houses, desc="vision data", unit="house", disable=not progress, leave=False):
        views = cache.views(world.house(index))
        labels = views.labels()
        for node in range(views.num_nodes):
            for heading in range(4):
                total += 1
                image = views.rgb[node, heading]
                if (image.max(axis=0) == 0).mean() >= BLACK_SHARE:
                    removed[FILTERS[0]] += 1
                    continue
                target, dropped = label_targets(labels["objects"][node, heading], labels["regions"][node, heading])
                if dropped:
                    removed[dropped] += 1
                    continue
                rgb.append(np.asarray(image))
                targets.append(target)
                house_ids.append(index)
                nodes.append(node)
                headings.append(heading)
    meta = {
        "protocol": protocol,
        "house_split": split,
        "world": world.describe(),
        "houses": list(houses),
        "views": total,
        "kept": len(targets),
        "removed": removed,
    }
    shape = (0, 3, 128, 128)
    return VisionDataset(
        rgb=np.stack(rgb) if rgb else np.zeros(shape, dtype=np.uint8),
        targets=np.stack(targets) if targets else np.zeros((0, 45), dtype=np.uint8),
        house=np.array(house_ids, dtype=np.int64),
        node=np.array(nodes, dtype=np.int64),
        heading=np.array(headings, dtype=np.int64),
        meta=meta,
    )
