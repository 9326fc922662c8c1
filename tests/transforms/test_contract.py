"""The contract every ksaven transform keeps, after TorchRL's own (``test/transforms/_transforms_common.py``
upstream): on a foreign env with nested keys (not ksaven's), alone and in a ``SerialEnv``, inside and on top
of a ``ParallelEnv``, without an env, in a ``Compose``, on a replay buffer's data, through ``clone()`` and
``.to(...)``. ``ScoreBelief`` carries state from step to step, so off an env it refuses with a message.
"""

from __future__ import annotations

import functools

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, EnvBase, ParallelEnv, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.transforms import (
    AreaResize,
    BinauralSpectrogram,
    CentreCrop,
    ClassifierScores,
    GraphEmbedding,
    MuteAudio,
    ScoreBelief,
)

A = "agent"  # every key of the foreign env is nested under it
AUDIO, RGB, DEPTH, SCORES, QUIET = (A, "ears"), (A, "camera"), (A, "range"), (A, "probs"), (A, "quiet")


class ForeignEnv(EnvBase):
    """Not ksaven's env: its own nested key names, random observations from its own generator."""

    def __init__(self, seed: int = 0):
        super().__init__(batch_size=())
        self.observation_spec = Composite(
            {
                A: Composite(
                    {
                        "ears": Bounded(-1.0, 1.0, (2, 16000), dtype=torch.float32),
                        "camera": Bounded(0, 255, (3, 128, 128), dtype=torch.uint8),
                        "range": Bounded(0.0, 1.0, (1, 128, 128), dtype=torch.float32),
                        "probs": Bounded(0.0, 1.0, (45,), dtype=torch.float32),
                        "quiet": Categorical(2, (1,), dtype=torch.bool),
                    }
                )
            }
        )
        self.action_spec = Categorical(4, ())
        self.reward_spec = Unbounded((1,))
        self._set_seed(seed)

    def _observe(self) -> TensorDict:
        g = self.rng
        quiet = bool(torch.rand((), generator=g) < 0.3)
        ears = torch.zeros(2, 16000) if quiet else (torch.rand(2, 16000, generator=g) - 0.5) * 0.2
        obs = TensorDict(
            {
                "ears": ears,
                "camera": torch.randint(0, 256, (3, 128, 128), dtype=torch.uint8, generator=g),
                "range": torch.rand(1, 128, 128, generator=g),
                "probs": torch.rand(45, generator=g),
                "quiet": torch.tensor([quiet]),
            }
        )
        return TensorDict({A: obs})

    def _reset(self, tensordict=None):
        out = self._observe()
        out.update({"done": torch.tensor([False]), "terminated": torch.tensor([False])})
        return out

    def _step(self, tensordict):
        out = self._observe()
        out.update({"reward": torch.zeros(1), "done": torch.tensor([False]), "terminated": torch.tensor([False])})
        return out

    def _set_seed(self, seed):
        self.rng = torch.Generator().manual_seed(int(seed or 0))


def make_gen():
    torch.manual_seed(0)
    return GraphEncoderNetwork.from_graph(KnowledgeGraph.from_tables(), load_node_embeddings())


# Module-level factories so ParallelEnv can pickle them (spawn); each returns (transform, the keys it writes).
def spectrogram(_):
    return BinauralSpectrogram(in_keys=[AUDIO], out_keys=[(A, "spec"), (A, "silent")])


def classifier(checkpoint):
    return ClassifierScores(checkpoint, in_keys=[RGB], out_keys=[(A, "vision_scores")])


def belief(_):
    return ScoreBelief(in_keys=[SCORES, QUIET], out_keys=[(A, "belief")])


def graph_embedding(_):
    return GraphEmbedding(make_gen(), in_keys=[SCORES], out_keys=[(A, "gen")])


def mute(_):
    return MuteAudio(in_keys=[AUDIO], out_keys=[(A, "muted")])


def crop(_):
    return CentreCrop(64, in_keys=[RGB, DEPTH], out_keys=[(A, "rgb64"), (A, "depth64")])


def resize(_):
    return AreaResize(64, in_keys=[RGB, DEPTH], out_keys=[(A, "rgb64"), (A, "depth64")])


FACTORIES = [spectrogram, classifier, belief, graph_embedding, mute, crop, resize]
STATEFUL = {belief}


@pytest.fixture(scope="module")
def vision_checkpoint(fake_checkpoints):
    return fake_checkpoints[1]


def make_env(factory, checkpoint, seed=0):
    return TransformedEnv(ForeignEnv(seed), factory(checkpoint))


def make_all(checkpoint):
    """Every transform at once: their keys do not collide, and each reads only the env's own keys."""
    return Compose(*(f(checkpoint) for f in FACTORIES))


def check_outputs(transform, data):
    for key in transform.out_keys:
        assert key in data.keys(True, True), (type(transform).__name__, key)
        assert torch.isfinite(data[key].float()).all()


@pytest.mark.parametrize("factory", FACTORIES, ids=lambda f: f.__name__)
def test_single_env(factory, vision_checkpoint):
    env = make_env(factory, vision_checkpoint)
    check_env_specs(env)
    data = env.rollout(3)
    check_outputs(env.transform, data)
    check_outputs(env.transform, data["next"])
    for key in env.transform.out_keys:
        assert env.observation_spec[key].is_in(data["next", key][0]), key


@pytest.mark.parametrize("factory", FACTORIES, ids=lambda f: f.__name__)
def test_serial_env_and_on_top_of_one(factory, vision_checkpoint):
    inside = SerialEnv(2, [functools.partial(make_env, factory, vision_checkpoint, seed) for seed in (0, 1)])
    check_env_specs(inside)
    check_outputs(factory(vision_checkpoint), inside.rollout(2)["next"])
    outside = TransformedEnv(
        SerialEnv(2, [functools.partial(ForeignEnv, s) for s in (0, 1)]), factory(vision_checkpoint)
    )
    check_env_specs(outside)
    check_outputs(outside.transform, outside.rollout(2)["next"])


def test_every_transform_inside_and_on_top_of_a_parallel_env(vision_checkpoint):
    # One pair of ParallelEnvs for all transforms: spawning workers is the slow part.
    inside = ParallelEnv(
        2, functools.partial(TransformedEnv, ForeignEnv(), make_all(vision_checkpoint)), mp_start_method="spawn"
    )
    try:
        check_env_specs(inside)
        check_outputs(make_all(vision_checkpoint), inside.rollout(2)["next"])
    finally:
        inside.close()
    outside = TransformedEnv(ParallelEnv(2, ForeignEnv, mp_start_method="spawn"), make_all(vision_checkpoint))
    try:
        check_env_specs(outside)
        check_outputs(outside.transform, outside.rollout(2)["next"])
    finally:
        outside.close()


@pytest.mark.parametrize("factory", FACTORIES, ids=lambda f: f.__name__)
def test_without_an_env_and_in_a_compose(factory, vision_checkpoint):
    data = ForeignEnv().reset().expand(2, 3).clone()
    for transform in (factory(vision_checkpoint), Compose(factory(vision_checkpoint))):
        if factory in STATEFUL:
            with pytest.raises(RuntimeError, match="in an env"):
                transform(data.clone())
            continue
        check_outputs(factory(vision_checkpoint), transform(data.clone()))


@pytest.mark.parametrize("factory", FACTORIES, ids=lambda f: f.__name__)
def test_on_a_replay_buffers_samples(factory, vision_checkpoint):
    buffer = ReplayBuffer(storage=LazyTensorStorage(8), transform=factory(vision_checkpoint), batch_size=4)
    buffer.extend(ForeignEnv().rollout(6))
    if factory in STATEFUL:
        with pytest.raises(RuntimeError, match="in an env"):
            buffer.sample()
        return
    check_outputs(buffer.transform[0], buffer.sample())


@pytest.mark.parametrize("factory", FACTORIES, ids=lambda f: f.__name__)
def test_clone_and_to_give_the_same_outputs(factory, vision_checkpoint):
    original = make_env(factory, vision_checkpoint)
    copies = [original.transform.clone(), factory(vision_checkpoint).to("cpu")]
    expected = original.rollout(3)
    for transform in copies:
        assert transform.in_keys == original.transform.in_keys and transform.out_keys == original.transform.out_keys
        env = TransformedEnv(ForeignEnv(), transform)
        got = env.rollout(3)
        for key in original.transform.out_keys:
            torch.testing.assert_close(got["next", key], expected["next", key])


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: BinauralSpectrogram(in_keys=[AUDIO, RGB]), "needs 1 key"),
        (lambda: BinauralSpectrogram(in_keys=[AUDIO], in_key=AUDIO), "not both"),
        (lambda: ScoreBelief(in_keys=[SCORES]), "needs 2 key"),
        (lambda: CentreCrop(64, in_keys=[RGB, DEPTH], out_keys=[RGB]), "match in number"),
        (lambda: ClassifierScores("unused.pt"), "in_keys= is required"),
    ],
)
def test_bad_keys_name_the_transform_and_the_fix(make, message):
    with pytest.raises((TypeError, ValueError), match=message):
        make()


def test_single_key_aliases_still_work(vision_checkpoint):
    assert BinauralSpectrogram(in_key=AUDIO, silent_key=QUIET).out_keys[1] == QUIET
    assert ScoreBelief(in_key=SCORES).in_keys[0] == SCORES
    assert ClassifierScores(vision_checkpoint, RGB, (A, "s")).in_keys == [RGB]
    assert MuteAudio(in_key=AUDIO).out_keys == [AUDIO]
