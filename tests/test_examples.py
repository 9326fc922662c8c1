"""The Examples blocks in docstrings run, and say what they do."""

import doctest
import importlib

import pytest

MODULES = [
    "ksaven.ontology",
    "ksaven.world.house",
    "ksaven.world.world",
    "ksaven.world.episodes",
    "ksaven.envs.nav_env",
    "ksaven.evaluate.agents",
    "ksaven.evaluate.evaluator",
    "ksaven.kg.graph",
    "ksaven.kg.builder",
    "ksaven.kg.triples",
    "ksaven.modules.gen",
    "ksaven.transforms.graph_embedding",
    "ksaven.sensors.acoustics",
    "ksaven.sensors.audio",
    "ksaven.config",
    "ksaven.modules.resnet",
    "ksaven.transforms.belief",
    "ksaven.pretrain.metrics",
    "ksaven.modules.encoders",
    "ksaven.modules.location",
    "ksaven.modules.smt",
    "ksaven.modules.variants",
    "ksaven.modules.entries",
    "ksaven.modules.actor_critic",
    "ksaven.train.policy",
    "ksaven.modules.seq2seq",
    "ksaven.checkpoints",
]  # kg.embeddings, kg.plot, sensors.sounds and the spectrogram modules run theirs in their own tests


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
