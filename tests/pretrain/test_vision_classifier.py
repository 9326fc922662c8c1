import numpy as np
import pytest
import torch

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.pretrain import vision
from ksaven.pretrain.loop import TrainConfig
from ksaven.pretrain.vision import VisionDataConfig, VisionModelConfig, VisionPretrainConfig
from ksaven.pretrain.vision_dataset import VisionDataset

K = ontology.NUM_OBJECTS


def fake_set(world, houses, split, per_house=32, seed=0):
    """Views whose colour says which labels they hold: learnable, without rendering."""
    rng = np.random.default_rng(seed)
    n = per_house * len(houses)
    targets = np.zeros((n, 45), dtype=np.uint8)
    targets[np.arange(n), rng.integers(0, 3, n)] = 1  # one of three objects
    targets[np.arange(n), K + rng.integers(0, 2, n)] = 1  # one of two regions
    rgb = rng.integers(0, 40, (n, 3, 128, 128)).astype(np.uint8)
    rgb[:, 0] += (180 * targets[:, 0:1, None]).astype(np.uint8)
    rgb[:, 1] += (180 * targets[:, 1:2, None]).astype(np.uint8)
    rgb[:, 2] += (180 * targets[:, K : K + 1, None]).astype(np.uint8)
    meta = {"protocol": "strict", "house_split": split, "world": world.describe(), "views": n, "kept": n, "removed": {}}
    return VisionDataset(rgb, targets, np.repeat(np.array(houses), per_house), np.zeros(n, int), np.zeros(n, int), meta)


def test_validation_houses_are_held_out_whole():
    houses = np.repeat(np.arange(10), 5)
    train, val = vision.split_houses(houses, 0.2, seed=0)
    assert len(set(houses[val])) == 2 and not set(houses[val]) & set(houses[train])
    assert sorted(np.concatenate([train, val])) == list(range(50))
    with pytest.raises(ValueError, match="val_share=1.5"):
        vision.split_houses(houses, 1.5, 0)
    with pytest.raises(ValueError, match="1 house"):
        vision.split_houses(np.zeros(4, int), 0.5, 0)


def test_report_compares_with_the_two_baselines():
    targets = torch.zeros(4, 45, dtype=torch.int64)
    targets[:, 0] = 1  # every view: object 0 ...
    targets[:2, 1] = 1  # ... and object 1 in half of them
    targets[:, K + 3] = 1  # region 3
    train_targets = targets.clone()
    train_targets[:, 1] = 0  # most frequent training set: {object 0}, {region 3}
    probabilities = targets.float() * 0.9
    probabilities[3, K + 3] = 0.2  # one region missed
    report = vision.vision_report(
        probabilities, targets, train_targets, train_houses=[7, 7, 8, 9], test_houses=[1, 1, 1, 2]
    )
    assert report["emr_objects"] == 1.0 and report["emr_regions"] == 0.75
    assert report["baseline_emr_objects"] == 0.5 and report["baseline_emr_regions"] == 1.0
    assert report["baseline_label_sets"] == {"objects": [ontology.OBJECTS[0]], "regions": [ontology.REGIONS[3]]}
    region = ontology.REGIONS[3]
    assert report["hamming"]["regions"][region] == 0.25 and report["hamming_all_negative"]["regions"][region] == 1.0
    assert report["hamming_all_negative"]["objects"][ontology.OBJECTS[1]] == 0.5
    assert report["regions_shown"] == [region] and report["regions_below_all_negative"] == [region]
    assert report["true_positives"]["regions"][region] == 3 and report["false_positives"]["regions"][region] == 0
    assert report["train_views"]["objects"][ontology.OBJECTS[1]] == 0 and report["train_houses"]["regions"][region] == 3
    assert report["test_views"]["objects"][ontology.OBJECTS[1]] == 2
    assert report["test_houses"]["objects"][ontology.OBJECTS[1]] == 1


def test_report_keeps_the_toilet_object_and_the_toilet_region_apart():
    """``toilet`` names an object and a region: each keeps its own figures (one overwrote the other once)."""
    obj, reg = ontology.OBJECTS.index("toilet"), K + ontology.REGIONS.index("toilet")
    targets = torch.zeros(4, 45, dtype=torch.int64)
    targets[:, obj] = 1  # every view shows a toilet, none the toilet region
    probabilities = torch.zeros(4, 45)
    probabilities[:, reg] = 0.9  # the region predicted in every view, the object in none
    probabilities[0, obj] = 0.9
    report = vision.vision_report(probabilities, targets, targets)
    assert report["hamming"]["objects"]["toilet"] == 0.75 and report["hamming"]["regions"]["toilet"] == 1.0
    assert report["false_positives"]["regions"]["toilet"] == 4 and report["true_positives"]["objects"]["toilet"] == 1
    assert report["train_houses"]["objects"]["toilet"] == 0  # no houses given
    text = vision._markdown(report, 1.0, "strict")
    assert "| toilet | 0.7500 **below** | 1.0000 | 1 / 0 | 4 (0) | 4 (0) |" in text
    assert "| toilet | 1.0000 | 0.0000 | 0 / 4 | 0 (0) | 0 (0) |" in text


@pytest.mark.slow  # minutes on 2 cores: a learning check; the quickstart test trains the same code for an epoch
def test_training_on_a_learnable_set_beats_the_baselines_and_loads_as_a_transform(tmp_path):
    from tensordict import TensorDict

    from ksaven import keys
    from ksaven.transforms import ClassifierScores
    from ksaven.world import World

    world = World(num_houses=10, cache_dir=None)
    data_dir = tmp_path / "data"
    fake_set(world, world.house_indices("seen"), "seen").save(data_dir / "vision_strict.npz")
    fake_set(world, world.house_indices("unseen"), "unseen", seed=1).save(data_dir / "vision_unseen.npz")
    config = VisionPretrainConfig(
        out_dir=str(tmp_path / "run"),
        data_dir=str(data_dir),
        data=VisionDataConfig(num_houses=10, val_share=0.25),
        model=VisionModelConfig(width=4),
        train=TrainConfig(epochs=4, batch_size=16, lr=3e-3, logger="", num_workers=2),  # 2 loading processes
    )
    report = vision.train_vision_classifier(config, progress=False)
    assert report["train_images"] == 192 and report["val_images"] == 64 and report["test_images"] == 64
    assert report["emr_objects"] > report["baseline_emr_objects"]
    for name in ("best.pt", "last.pt", "report.md", "report.json", "hamming.png"):
        assert (tmp_path / "run" / name).exists()
    assert "| EMR, paper | 0.48 | 0.68 |" in (tmp_path / "run" / "report.md").read_text()
    state = load_checkpoint(tmp_path / "run" / "best.pt", "vision_classifier")
    assert state["model_config"]["num_outputs"] == 45 and len(state["model_config"]["mean"]) == 3
    scores = ClassifierScores(tmp_path / "run" / "best.pt", keys.RGB, keys.VISION_SCORES)
    rgb = torch.from_numpy(VisionDataset.load(data_dir / "vision_unseen.npz").rgb[:2])
    out = scores(TensorDict({keys.RGB: rgb}, batch_size=(2,)))[keys.VISION_SCORES]
    assert out.shape == (2, 45) and ((out >= 0) & (out <= 1)).all()


def test_a_data_set_of_other_houses_is_refused(tmp_path):
    from ksaven.world import World

    world = World(num_houses=10, cache_dir=None)
    fake_set(world, [0, 1], "unseen").save(tmp_path / "vision_strict.npz")
    with pytest.raises(ValueError, match="holds views of unseen houses"):
        vision.load_or_build(world, "strict", None, tmp_path / "vision_strict.npz", progress=False)
    config = VisionPretrainConfig(data=VisionDataConfig(num_houses=10), model=VisionModelConfig(threshold=1.0))
    with pytest.raises(ValueError, match="model.threshold=1.0"):
        vision.train_vision_classifier(config, progress=False)


def test_augmentation_flips_and_shifts_without_changing_content():
    torch.manual_seed(0)
    x = torch.rand(3, 16, 16)
    seen_flip = seen_shift = False
    for _ in range(20):
        y = vision.augment_view(x, 2)
        assert y.shape == x.shape
        seen_flip |= torch.equal(vision.augment_view(x, 0), x.flip(-1))
        # a shifted view is a window of the edge-padded view (flipped or not)
        padded = torch.nn.functional.pad(x[None], (2, 2, 2, 2), mode="replicate")[0]
        windows = [padded[:, i : i + 16, j : j + 16] for i in range(5) for j in range(5)]
        windows += [w.flip(-1) for w in windows]
        assert any(torch.equal(y, w) for w in windows)
        seen_shift |= not torch.equal(y, x) and not torch.equal(y, x.flip(-1))
    assert seen_flip and seen_shift
