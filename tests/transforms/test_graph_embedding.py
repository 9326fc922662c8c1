import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.sensors import Field, Sensor, default_sensors
from ksaven.transforms import GraphEmbedding
from ksaven.world import World


def make_gen(scored="all"):
    torch.manual_seed(0)
    return GraphEncoderNetwork.from_graph(KnowledgeGraph.from_tables(), load_node_embeddings(), scored=scored)


class RandomScores(Sensor):
    """Stands in for the vision classifier (issue 6): scores drawn from each episode's generator."""

    fields = (Field(keys.VISION_SCORES, (45,), np.float32, low=0.0, high=1.0),)

    def observe(self, task, rows):
        return {keys.VISION_SCORES: np.stack([task.rng[r].random(45, dtype=np.float32) for r in rows])}


@pytest.mark.parametrize("batch", [(), (2,), (2, 4)])
def test_without_an_env(batch):
    t = GraphEmbedding(make_gen())
    td = TensorDict({keys.VISION_SCORES: torch.rand(*batch, 45)}, batch_size=batch)
    out = t(td)
    assert out[keys.VISION_GEN].shape == (*batch, 64)
    torch.testing.assert_close(out[keys.VISION_GEN], t.gen(td[keys.VISION_SCORES])[1])


def test_frozen_even_in_train_mode():
    t = GraphEmbedding(make_gen())
    t.train()
    assert not t.gen.training and not any(p.requires_grad for p in t.gen.parameters())
    out = t(TensorDict({keys.VISION_SCORES: torch.rand(3, 45, requires_grad=True)}, batch_size=[3]))
    assert not out[keys.VISION_GEN].requires_grad


@pytest.mark.parametrize("num_envs", [1, 3])
def test_in_an_env_and_a_compose(num_envs):
    env = SemanticAudioVisualNavEnv(
        num_envs, world=World(num_houses=6, cache_dir=None), sensors=default_sensors() + [RandomScores()]
    )
    env = TransformedEnv(env, Compose(GraphEmbedding(make_gen())))
    check_env_specs(env)
    td = env.reset()
    assert td[keys.VISION_GEN].shape == (num_envs, 64)
    assert env.observation_spec[keys.VISION_GEN].shape == (num_envs, 64)


def test_inside_a_model_and_a_replay_buffer():
    t = GraphEmbedding(make_gen())
    head = TensorDictModule(torch.nn.Linear(64, 4), in_keys=[keys.VISION_GEN], out_keys=["logits"])
    td = TensorDict({keys.VISION_SCORES: torch.rand(6, 45)}, batch_size=[6])
    assert head(t(td))["logits"].shape == (6, 4)
    rb = ReplayBuffer(storage=LazyTensorStorage(10), transform=GraphEmbedding(make_gen()), batch_size=4)
    rb.extend(TensorDict({keys.VISION_SCORES: torch.rand(8, 45)}, batch_size=[8]))
    assert rb.sample()[keys.VISION_GEN].shape == (4, 64)
