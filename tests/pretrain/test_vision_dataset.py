import numpy as np
import pytest

from ksaven import ontology
from ksaven.pretrain.vision_dataset import VisionDataset, build_vision_dataset, label_targets
from ksaven.sensors.vision import ViewCache
from ksaven.world import World


def maps(object_pixels: dict[int, int], region_pixels: dict[int, int], size: int = 100):
    """Label maps [10, 10] with the given pixel counts per category (the rest -1)."""
    objects = np.full(size, -1, dtype=np.int16)
    regions = np.full(size, -1, dtype=np.int16)
    i = 0
    for category, count in object_pixels.items():
        objects[i : i + count] = category
        i += count
    i = 0
    for region, count in region_pixels.items():
        regions[i : i + count] = region
        i += count
    return objects.reshape(10, 10), regions.reshape(10, 10)


def test_the_appendix_filters():
    assert label_targets(*maps({}, {3: 100}))[1] == "no object"
    assert label_targets(*maps({4: 2}, {3: 100}))[1] == "top object under 3%"
    targets, dropped = label_targets(*maps({4: 50, 7: 10, 9: 8}, {3: 80, 5: 17, 6: 15}))
    assert dropped is None
    kept_objects = set(np.nonzero(targets[: ontology.NUM_OBJECTS])[0])
    kept_regions = set(np.nonzero(targets[ontology.NUM_OBJECTS :])[0])
    assert kept_objects == {4, 7}  # 8 / 50 = 0.16 < 0.18: dropped; 10 / 50 = 0.2 kept
    assert kept_regions == {3, 5}  # 15 / 80 = 0.19 < 0.2: dropped


def test_build_save_and_load(tmp_path):
    world = World(num_houses=5, cache_dir=None)  # houses 0-3 are seen; the builder renders what it needs
    dataset = build_vision_dataset(world, "strict", cache=ViewCache(tmp_path / "views"), progress=False)
    meta = dataset.meta
    assert set(dataset.house.tolist()) <= set(world.house_indices("seen"))
    assert meta["views"] == sum(4 * world.house(i).nav.num_nodes for i in world.house_indices("seen"))
    assert meta["kept"] + sum(meta["removed"].values()) == meta["views"] and meta["kept"] > 0
    assert dataset.rgb.shape == (len(dataset), 3, 128, 128) and dataset.targets.shape == (len(dataset), 45)
    assert dataset.targets[:, : ontology.NUM_OBJECTS].sum(1).min() >= 1  # every kept image shows an object
    loaded = VisionDataset.load(dataset.save(tmp_path / "vision.npz"))
    np.testing.assert_array_equal(loaded.targets, dataset.targets) and loaded.meta == meta
    with pytest.raises(ValueError, match="unknown protocol 'loose'"):
        build_vision_dataset(world, "loose", cache=ViewCache(tmp_path / "views"), progress=False)
