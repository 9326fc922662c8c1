"""Pretraining of the perception modules: data sets, the supervised loop, the audio and vision classifiers and
the location predictor.

:func:`run_pretraining` is what ``recipes/pretrain_audio.py``, ``pretrain_vision.py``, ``pretrain_locator.py`` and
``ksaven pretrain audio|vision|locator`` run: write the resolved config, train, print the report.
"""

from __future__ import annotations

from pathlib import Path

from ksaven.config import start_run


def run_pretraining(config, *, resume: bool | str = False, progress: bool = True, overwrite: bool = False) -> dict:
    """Train what a config is for (an ``AudioPretrainConfig``, ``VisionPretrainConfig`` or ``LocatorPretrainConfig``); ``resume``
    and ``overwrite`` as :func:`ksaven.run_directory.claim_run_directory` reads them. The trainers are imported
    here, not with the package, because they import torch: ``ksaven``'s command line and the quickstart import
    this package at start-up, and ``ksaven --help`` is kept free of torch."""
    from ksaven.pretrain.audio import AudioPretrainConfig, train_audio_classifier
    from ksaven.pretrain.locator import LocatorPretrainConfig, train_locator
    from ksaven.pretrain.vision import VisionPretrainConfig, train_vision_classifier

    trainers = {
        AudioPretrainConfig: train_audio_classifier,
        VisionPretrainConfig: train_vision_classifier,
        LocatorPretrainConfig: train_locator,
    }
    if type(config) not in trainers:
        raise TypeError(
            f"no pretraining for a {type(config).__name__}; expected one of {[t.__name__ for t in trainers]}"
        )

    resume = start_run(config, resume, overwrite)
    report = trainers[type(config)](config, resume=resume, progress=progress)
    print((Path(config.out_dir) / "report.md").read_text())
    print(f"checkpoint: {report['checkpoint']}")
    return report


def pretrain_unless_done(config, *, progress: bool = True) -> bool:
    """:func:`run_pretraining` of ``config`` (resuming from its ``last.pt``) unless its ``out_dir`` already holds the
    ``report.md`` a finished run writes last; True when it trained."""
    if (Path(config.out_dir) / "report.md").exists():
        return False
    run_pretraining(config, resume="auto", progress=progress)
    return True
