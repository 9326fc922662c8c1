import dataclasses

import numpy as np
import pytest
import torch

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.pretrain import audio
from ksaven.pretrain.audio import AudioDataConfig, AudioModelConfig, AudioPretrainConfig, SpectrogramSet
from ksaven.pretrain.loop import TrainConfig

pytestmark = pytest.mark.filterwarnings("ignore:audio set")
TINY = AudioDataConfig(train=24, val=8, test=8, unheard=8, shard_size=8, workers=0, num_houses=10)


def read(directory, name):
    s = SpectrogramSet(directory, name)
    return np.stack([s.raw(i) for i in range(len(s))]), s.labels, s.info


def test_set_plans_follow_the_protocol():
    split = ontology.object_split("default")
    assert audio.set_plan("train", "strict") == ("seen", split.heard, "train")
    assert audio.set_plan("val", "paper") == ("all", ontology.OBJECTS, "val")
    assert audio.set_plan("test", "paper") == ("unseen", split.heard, "test")
    assert audio.set_plan("unheard", "strict") == ("unseen", split.unheard, "test")
    with pytest.raises(ValueError, match="unknown audio set"):
        audio.set_plan("dev", "strict")


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    return audio.generate_audio_data(TINY, tmp_path_factory.mktemp("audio") / "data", progress=False)


def test_generated_sets_hold_what_the_plan_allows(tiny_data):
    from ksaven.world import World

    world = World(num_houses=10)
    heard = {ontology.OBJECTS.index(o) for o in ontology.object_split("default").heard}
    for name, count in (("train", 24), ("val", 8), ("test", 8), ("unheard", 8)):
        x, labels, info = read(tiny_data, name)
        assert x.shape == (count, 3, 65, 26) and x.dtype == np.float16 and np.isfinite(x).all()
        assert (np.abs(x[:, :2]).sum(axis=(1, 2, 3)) > 0).all()  # every sample sounds
        houses, clips = set(info[:, 0]), set(info[:, 4])
        house_split, _, use = audio.set_plan(name, "strict")
        assert houses <= set(world.house_indices(house_split))
        assert clips <= set(ontology.clip_indices(use))
        assert (set(labels) <= heard) == (name != "unheard")
        for h, obj, *_, category in info:  # the label is the sounding instance's category
            assert world.house(int(h)).objects[int(obj)].category == ontology.OBJECTS[category]


def test_generation_is_seeded_resumable_and_independent_of_workers(tiny_data, tmp_path):
    again = audio.generate_audio_data(dataclasses.replace(TINY, workers=2), tmp_path / "b", progress=False)
    for name in audio.SETS:
        for a, b in zip(read(tiny_data, name), read(again, name)):
            np.testing.assert_array_equal(a, b)
    # an interrupted run: one shard missing, a stale temporary folder left behind
    import shutil

    shutil.rmtree(again / "train" / "shard_00001")
    (again / "train" / ".shard_00001.tmp123").mkdir()
    audio.generate_audio_data(TINY, again, progress=False)
    np.testing.assert_array_equal(read(tiny_data, "train")[0], read(again, "train")[0])
    other = audio.generate_audio_data(dataclasses.replace(TINY, seed=1, train=8), tmp_path / "c", progress=False)
    assert not np.array_equal(read(other, "train")[1], read(tiny_data, "train")[1][:8]) or not np.array_equal(
        read(other, "train")[2], read(tiny_data, "train")[2][:8]
    )


def test_a_folder_of_another_config_is_refused(tiny_data):
    with pytest.raises(ValueError, match="another data config.*seed"):
        audio.generate_audio_data(dataclasses.replace(TINY, seed=5), tiny_data, progress=False)
    with pytest.raises(ValueError, match="data.train=-1"):
        audio.generate_audio_data(dataclasses.replace(TINY, train=-1), tiny_data, progress=False)


def test_spectrogram_set_normalises_and_selects_channels(tiny_data):
    full = SpectrogramSet(tiny_data, "train")
    mean, std = full.channel_stats()
    normed = SpectrogramSet(tiny_data, "train", 2, mean[:2], std[:2])
    x, y = normed[3]
    assert x.shape == (2, 65, 26) and x.dtype == torch.float32 and y == full.labels[3]
    raw = torch.from_numpy(full.raw(3)[:2].astype(np.float32))
    torch.testing.assert_close(x, (raw - torch.tensor(mean[:2]).view(2, 1, 1)) / torch.tensor(std[:2]).view(2, 1, 1))
    with pytest.raises(ValueError, match="channels=4"):
        SpectrogramSet(tiny_data, "train", 4)
    with pytest.raises(FileNotFoundError, match="no 'dev' spectrograms"):
        SpectrogramSet(tiny_data, "dev")


def test_report_scores_family_mass_only_where_the_family_was_heard():
    k = ontology.NUM_OBJECTS
    index = ontology.OBJECTS.index
    test = (torch.eye(k)[[index("sink"), index("chair")]], torch.tensor([index("sink"), index("toilet")]))
    probs = torch.zeros(3, k)
    probs[0, index("sink")] = 0.8  # bathtub heard as mostly sink: water
    probs[0, index("chair")] = 0.2
    probs[1, index("bed")] = 0.4  # cushion: 0.4 on fabric
    probs[1, index("sofa")] = 0.6
    probs[2, index("sink")] = 1.0  # tv_monitor: electronic has no heard member, scored apart
    unheard = (probs, torch.tensor([index("bathtub"), index("cushion"), index("tv_monitor")]))
    report = audio.audio_report(test, unheard)
    assert report["test_accuracy"] == 0.5
    assert report["per_class_accuracy"] == {"sink": 1.0, "toilet": 0.0}
    assert report["unheard_family_mass"] == pytest.approx(0.6)
    assert report["unheard_family_mass_per_object"]["tv_monitor"] == 0.0
    assert report["unheard_heard_relatives"]["tv_monitor"] == []
    assert np.array(report["confusion"]).sum() == 5


def test_training_writes_a_checkpoint_the_transform_loads(tmp_path, tiny_data):
    from tensordict import TensorDict

    from ksaven import keys
    from ksaven.transforms import ClassifierScores

    config = AudioPretrainConfig(
        out_dir=str(tmp_path / "run"),
        data_dir=str(tiny_data),
        data=TINY,
        model=AudioModelConfig(channels=2, width=4),
        train=TrainConfig(epochs=1, batch_size=8, logger=""),
    )
    report = audio.train_audio_classifier(config, progress=False)
    assert {"test_accuracy", "unheard_family_mass", "confusion", "seconds"} <= set(report)
    for name in ("best.pt", "last.pt", "report.md", "report.json", "confusion.png"):
        assert (tmp_path / "run" / name).exists()
    state = load_checkpoint(tmp_path / "run" / "best.pt", "audio_classifier")
    assert state["config"]["model"]["channels"] == 2 and state["model_config"]["in_channels"] == 2
    scores = ClassifierScores(tmp_path / "run" / "best.pt", keys.SPECTROGRAM, keys.AUDIO_SCORES)
    x = torch.from_numpy(SpectrogramSet(tiny_data, "test").raw(0).astype(np.float32))
    out = scores(TensorDict({keys.SPECTROGRAM: x}, batch_size=()))[keys.AUDIO_SCORES]
    # the transform normalises as training did: its scores are the network's on the normalised input
    mean = torch.tensor(state["model_config"]["mean"]).view(2, 1, 1)
    std = torch.tensor(state["model_config"]["std"]).view(2, 1, 1)
    expected = torch.softmax(scores.net(((x[:2] - mean) / std)[None]), -1)[0]
    torch.testing.assert_close(out, expected)
