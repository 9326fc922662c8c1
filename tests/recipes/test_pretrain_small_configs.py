"""The issue's checks on the small recipe configs, trained for real (minutes each: marked slow, out of CI).

Run with ``python -m pytest -m slow tests/recipes/test_pretrain_small_configs.py``. The views and houses
are rendered into this session's cache, so the vision check renders the whole default world first.
"""

import dataclasses

import pytest

from ksaven.pretrain.audio import AudioPretrainConfig, train_audio_classifier
from ksaven.pretrain.vision import VisionPretrainConfig, train_vision_classifier

pytestmark = pytest.mark.slow


def test_small_audio_config_hears_unseen_houses_and_places_unheard_sounds_in_their_family(tmp_path):
    config = dataclasses.replace(AudioPretrainConfig(), out_dir=str(tmp_path / "audio"))
    report = train_audio_classifier(config, progress=False)
    assert report["test_accuracy"] >= 0.80
    assert report["unheard_family_mass"] >= 0.5


def test_small_vision_config_beats_the_baselines(tmp_path):
    config = dataclasses.replace(
        VisionPretrainConfig(), out_dir=str(tmp_path / "vision"), data_dir=str(tmp_path / "data")
    )
    report = train_vision_classifier(config, progress=False)
    assert report["emr_objects"] > report["baseline_emr_objects"]
    assert report["emr_regions"] > report["baseline_emr_regions"]
    assert report["regions_below_all_negative"] == report["regions_shown"]
