import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from ksaven.checkpoints import CheckpointError, load_checkpoint, save_checkpoint
from ksaven.files import FileFormatError
from ksaven.pretrain import audio
from ksaven.pretrain.audio import AudioDataConfig
from ksaven.pretrain.locator import (
    LocatorModelConfig,
    LocatorPretrainConfig,
    LocatorSet,
    locator_metrics,
    train_locator,
)
from ksaven.pretrain.loop import TrainConfig
from ksaven.train.parameters import parameter_groups
from ksaven.train.policy import build_network

pytestmark = pytest.mark.filterwarnings("ignore:audio set")
TINY = AudioDataConfig(train=24, val=8, test=8, unheard=0, shard_size=8, workers=0, num_houses=10, seed=1)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("locator")
    config = LocatorPretrainConfig(
        out_dir=str(root / "run"),
        data=TINY,
        model=LocatorModelConfig(width=4),
        train=TrainConfig(epochs=1, batch_size=8, logger=""),
    )
    return config, train_locator(config, progress=False)


def test_targets_are_the_objects_offset_in_the_receivers_frame_and_the_drr(trained):
    from ksaven.world import World

    config, _ = trained
    world = World(num_houses=10)
    data = LocatorSet(f"{config.out_dir}/data", "train")
    info, targets = data.spectrograms.info, data.targets.numpy()
    for (house, obj, node, heading, *_), target in zip(info, targets):
        h = world.house(int(house))
        offset = h.objects[int(obj)].center[:2] - h.nav.positions[int(node)]
        # heading 0 faces +x and heading 1 +y (ksaven.world.navigation.HEADING_ANGLES): ahead, left
        frame = {0: offset, 1: (offset[1], -offset[0]), 2: -offset, 3: (-offset[1], offset[0])}[int(heading)]
        np.testing.assert_allclose(target[:2], frame, atol=1e-5)
    assert ((targets[:, 2] > 0) & (targets[:, 2] <= 1)).all()  # every sample sounds: the DRR is that of a real path


def test_training_reports_and_writes_a_checkpoint_an_agent_loads_frozen(trained):
    config, report = trained
    assert {"val", "test", "best_epoch", "seconds"} <= set(report)
    assert {"mse", "mse_zero", "r2", "corr_ahead", "corr_left", "drr_mse"} <= set(report["val"])
    for name in ("best.pt", "last.pt", "report.md", "report.json", "locator.png"):
        assert Path(config.out_dir, name).exists(), name
    path = f"{config.out_dir}/best.pt"
    state = load_checkpoint(path, "location_predictor")
    net = build_network("savi", d_model=16, heads=2, location_width=4, locator_checkpoint=path)
    for name, value in net.locator.state_dict().items():
        torch.testing.assert_close(value, state["model"][name])
    assert not any(p.requires_grad for p in net.locator.parameters())
    assert parameter_groups(net)["locator"] == [] and parameter_groups(net)["policy"]


def test_bad_locator_checkpoints_name_the_setting_and_the_fix(trained, tmp_path):
    config, _ = trained
    path = f"{config.out_dir}/best.pt"
    with pytest.raises(ValueError, match="model.location_width"):
        build_network("savi", d_model=16, heads=2, location_width=8, locator_checkpoint=path)
    with pytest.raises(FileNotFoundError, match="ksaven pretrain locator"):
        build_network("savi", d_model=16, heads=2, location_width=4, locator_checkpoint=str(tmp_path / "none.pt"))
    other = save_checkpoint(tmp_path / "audio.pt", {"model": {}, "model_config": {}}, "audio_classifier")
    with pytest.raises(CheckpointError, match="location_predictor"):
        build_network("savi", d_model=16, heads=2, location_width=4, locator_checkpoint=str(other))


def test_a_set_made_before_targets_is_refused_with_the_fix(tmp_path):
    data = dataclasses.replace(TINY, train=8, val=8, test=0)
    root = audio.generate_audio_data(data, tmp_path / "data", progress=False)
    shard = root / "train" / "shard_00000"  # as an older ksaven left it: no targets, and no digest of them
    (shard / "targets.npy").unlink()
    digests = json.loads((shard / "digests.json").read_text())
    (shard / "digests.json").write_text(json.dumps({k: v for k, v in digests.items() if k != "targets.npy"}))
    with pytest.raises(FileFormatError, match="delete"):
        LocatorSet(root, "train")


def test_metrics_score_a_perfect_and_a_zero_prediction():
    target = torch.tensor([[1.0, 2.0, 0.5], [-3.0, 0.0, 0.2], [2.0, -1.0, 0.1]])
    perfect = locator_metrics(target.clone(), target)
    assert perfect["mse"] == 0 and perfect["r2"] == 1 and perfect["drr_mse"] == 0
    zero = locator_metrics(torch.zeros_like(target), target)
    assert zero["mse"] == pytest.approx(zero["mse_zero"]) and zero["r2"] < 0
