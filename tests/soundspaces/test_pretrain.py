"""The classifiers on a SoundSpaces root: audio sets drawn from its sounds and RIRs (and a tiny run); vision without\n.house files refused, naming the file (tests/soundspaces/test_house_labels.py trains it where they are)."""

import numpy as np
import pytest

from ksaven import ontology
from ksaven.pretrain import audio
from ksaven.pretrain.audio import AudioDataConfig, AudioModelConfig, AudioPretrainConfig, SpectrogramSet
from ksaven.pretrain.loop import TrainConfig
from ksaven.soundspaces.samples import SoundSpacesAudioSamples


def _data(root, **overrides):
    # seeded-1 leaves the chair unheard and the sofa heard: the fixture's two objects fill every set
    fields = dict(train=16, val=8, test=8, unheard=8, shard_size=8, workers=0, object_split="seeded-1")
    return AudioDataConfig(world=f"soundspaces:{root}", **{**fields, **overrides})


def test_sets_draw_from_the_splits_of_their_names(ss_root, tmp_path):
    directory = audio.generate_audio_data(_data(ss_root), tmp_path / "data", progress=False)
    for name, category in (("train", "sofa"), ("val", "sofa"), ("test", "sofa"), ("unheard", "chair")):
        labels = SpectrogramSet(directory, name).labels
        assert set(labels.tolist()) == {ontology.OBJECTS.index(category)}, name
    samples = SoundSpacesAudioSamples(f"soundspaces:{ss_root}", "train", ("sofa",), seed=0, set_code=1)
    info = np.array([samples.draw(i) for i in range(4)])
    assert info.tolist() == [list(samples.draw(i)) for i in range(4)]  # seeded by the index alone
    heard, targets = samples.render(info)
    assert (
        heard.shape == (4, 2, 16000) and np.abs(heard).max() > 0 and ((targets[:, 2] > 0) & (targets[:, 2] <= 1)).all()
    )


def test_a_tiny_audio_classifier_trains_on_a_root(ss_root, tmp_path):
    config = AudioPretrainConfig(
        out_dir=str(tmp_path / "run"),
        data=_data(ss_root),
        model=AudioModelConfig(width=4),
        train=TrainConfig(epochs=1, batch_size=8, logger=""),
    )
    report = audio.train_audio_classifier(config, progress=False)
    assert "test_accuracy" in report and (tmp_path / "run" / "best.pt").exists()


def test_bad_world_options_are_named(ss_root, tmp_path):
    with pytest.raises(ValueError, match="data.world='habitat:x'"):
        audio.generate_audio_data(AudioDataConfig(world="habitat:x"), tmp_path)
    with pytest.raises(ValueError, match="families must be 'default'"):
        audio.generate_audio_data(_data(ss_root, families="shuffled"), tmp_path)


def test_the_vision_classifier_names_the_missing_house_file(ss_root, tmp_path):
    from ksaven.pretrain.vision import VisionDataConfig, VisionPretrainConfig, train_vision_classifier

    config = VisionPretrainConfig(out_dir=str(tmp_path), data=VisionDataConfig(world=f"soundspaces:{ss_root}"))
    missing = ss_root / "scene_datasets" / "mp3d" / "scene_a" / "scene_a.house"  # the fixture writes no .house
    with pytest.raises(FileNotFoundError, match=f"{missing} is missing: the vision classifier cannot be trained"):
        train_vision_classifier(config, progress=False)
