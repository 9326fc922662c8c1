"""Shared fixtures. Every test session gets its own cache root, so nothing is read from or written to
the user's ~/.cache/ksaven, and worker processes (ParallelEnv) see the same root through the env var."""

from __future__ import annotations

import os

if os.environ.get("PYTEST_XDIST_WORKER"):
    # `pytest -n N` runs N test processes, one per core: one thread each (recipes' subprocesses inherit it), or
    # their torch thread pools oversubscribe the cores and the heavy tests run several times slower.
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest
import torch

from ksaven.cache import CACHE_ENV

if os.environ.get("PYTEST_XDIST_WORKER"):
    torch.set_num_threads(int(os.environ["OMP_NUM_THREADS"]))


@pytest.fixture(scope="session", autouse=True)
def _isolated_cache(tmp_path_factory):
    root = tmp_path_factory.mktemp("ksaven-cache")
    old = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(root)
    yield root
    if old is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = old


@pytest.fixture(scope="session")
def small_world():
    """Ten houses (two unseen: 4 and 9), kept in memory."""
    from ksaven.world import World

    return World(num_houses=10, cache_dir=None)


@pytest.fixture(scope="session")
def test_episodes(small_world):
    """Forty episodes of each test split of the small world."""
    from ksaven import ontology
    from ksaven.world import build_episode_set

    return {s: build_episode_set(small_world, s, num_episodes=40) for s in ontology.TEST_SPLITS}


@pytest.fixture(scope="session")
def fake_checkpoints(tmp_path_factory):
    """(audio, vision) classifier checkpoints of tiny untrained ResNets, in the recipes' format."""
    import torch

    from ksaven.checkpoints import save_checkpoint
    from ksaven.modules.resnet import resnet18

    root = tmp_path_factory.mktemp("fake-classifiers")
    paths = []
    for kind, outputs, stem, output in (
        ("audio_classifier", 21, "small", "softmax"),
        ("vision_classifier", 45, "image", "sigmoid"),
    ):
        torch.manual_seed(0)
        net = resnet18(3, outputs, width=4, stem=stem)
        config = {"in_channels": 3, "num_outputs": outputs, "width": 4, "stem": stem, "output": output}
        if kind == "audio_classifier":  # the input statistics pretrain/audio.py stores, roughly as it finds them
            config.update(mean=[8.9, 8.9, 0.001], std=[5.0, 5.0, 0.04])
        paths.append(
            save_checkpoint(root / f"{kind}.pt", {"model": net.state_dict(), "model_config": config}, kind=kind)
        )
    return tuple(paths)
