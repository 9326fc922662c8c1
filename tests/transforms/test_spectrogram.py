"""``BinauralSpectrogram`` as a TorchRL transform, tested like TorchRL's own transforms: without an env,
with nested keys, in a Compose, in single and parallel envs (``check_env_specs``), inside a model and on
replay-buffer samples."""

import doctest
import functools

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.data import Categorical, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, ExcludeTransform, ParallelEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

import ksaven.transforms.spectrogram
from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.sensors import AudioSensor, Field, Sensor, default_sensors
from ksaven.transforms.functional import binaural_spectrogram
from ksaven.transforms.spectrogram import BinauralSpectrogram
from ksaven.world import World

SHAPE = (3, 65, 26)


class FakeAudio(Sensor):
    """Stands in for the acoustics (a later issue): from each episode's generator, a binaural tone in noise
    with a random interaural delay, or silence half of the time."""

    fields = (Field(keys.AUDIO, (2, 16000), np.float32),)

    def observe(self, task, rows):
        return {keys.AUDIO: np.stack([self.sound(task.rng[r]) for r in rows])}

    @staticmethod
    def sound(rng):
        if rng.random() < 0.5:
            return np.zeros((2, 16000), np.float32)
        t = np.arange(16000 + 64) / 16000
        mono = rng.uniform(0.05, 0.5) * np.sin(2 * np.pi * rng.uniform(200, 4000) * t)
        mono = mono + 0.01 * rng.standard_normal(t.shape)
        delay = int(rng.integers(-10, 11))
        return np.stack([mono[32 : 32 + 16000], mono[32 - delay : 32 - delay + 16000]]).astype(np.float32)


def make_env(num_envs=1, exclude_audio=False):
    """Module-level so ParallelEnv can pickle it (spawn)."""
    env = SemanticAudioVisualNavEnv(
        num_envs,
        world=World(num_houses=6, cache_dir=None),
        sensors=[s for s in default_sensors() if not isinstance(s, AudioSensor)] + [FakeAudio()],
    )
    transform = Compose(BinauralSpectrogram(), *([ExcludeTransform(keys.AUDIO)] if exclude_audio else []))
    return TransformedEnv(env, transform)


def audio_batch(*batch, silent_rows=()):
    audio = torch.randn(*batch, 2, 16000) * 0.1
    flat = audio.view(-1, 2, 16000)
    for row in silent_rows:
        flat[row] = 0
    return audio


def test_docstring_examples():
    result = doctest.testmod(ksaven.transforms.spectrogram, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("batch", [(), (2,), (2, 4)])
def test_without_an_env(batch):
    audio = audio_batch(*batch, silent_rows=(0,))
    out = BinauralSpectrogram()(TensorDict({keys.AUDIO: audio}, batch_size=batch))
    assert out[keys.SPECTROGRAM].shape == (*batch, *SHAPE) and out[keys.SPECTROGRAM].dtype == torch.float32
    assert out[keys.SILENT].shape == (*batch, 1) and out[keys.SILENT].dtype == torch.bool
    spectrogram, silent = binaural_spectrogram(audio)
    torch.testing.assert_close(out[keys.SPECTROGRAM], spectrogram)
    assert torch.equal(out[keys.SILENT], silent) and out[keys.SILENT].view(-1)[0]
    assert keys.AUDIO in out.keys()  # the raw audio stays; ExcludeTransform drops it


def test_nested_and_renamed_keys():
    t = BinauralSpectrogram(
        in_keys=[("agent", keys.AUDIO)], out_keys=[("agent", keys.SPECTROGRAM), ("agent", "heard_nothing")]
    )
    td = TensorDict({"agent": TensorDict({keys.AUDIO: audio_batch(3, silent_rows=(1,))}, [3])}, [3])
    out = t(td)
    assert out["agent", keys.SPECTROGRAM].shape == (3, *SHAPE)
    assert out["agent", "heard_nothing"].view(-1).tolist() == [False, True, False]
    spec = t.transform_observation_spec(
        Composite(agent=Composite({keys.AUDIO: Unbounded((3, 2, 16000))}, shape=(3,)), shape=(3,))
    )
    assert spec["agent", keys.SPECTROGRAM].shape == (3, *SHAPE)
    assert spec["agent", "heard_nothing"].shape == (3, 1)


def test_in_a_compose_with_another_transform():
    t = Compose(BinauralSpectrogram(), ExcludeTransform(keys.AUDIO))
    out = t(TensorDict({keys.AUDIO: audio_batch(2, 4)}, batch_size=[2, 4]))
    assert set(out.keys()) == {keys.SPECTROGRAM, keys.SILENT}
    assert out[keys.SPECTROGRAM].shape == (2, 4, *SHAPE)


def test_non_default_parameters_give_the_spec_shape():
    t = BinauralSpectrogram(num_samples=8000, hop_length=80, n_mels=33, max_lag=16, time_pool=2)
    assert t.shape == (3, 33, 51)
    spec = t.transform_observation_spec(Composite({keys.AUDIO: Unbounded((4, 2, 8000))}, shape=(4,)))
    out = t(TensorDict({keys.AUDIO: torch.randn(4, 2, 8000)}, batch_size=[4]))
    assert spec[keys.SPECTROGRAM].shape == out[keys.SPECTROGRAM].shape == (4, 3, 33, 51)


def test_observation_spec_and_its_errors():
    t = BinauralSpectrogram()
    spec = t.transform_observation_spec(Composite({keys.AUDIO: Unbounded((5, 2, 16000))}, shape=(5,)))
    assert isinstance(spec[keys.SPECTROGRAM], Unbounded) and spec[keys.SPECTROGRAM].shape == (5, *SHAPE)
    assert spec[keys.SPECTROGRAM].dtype == torch.float32
    assert isinstance(spec[keys.SILENT], Categorical) and spec[keys.SILENT].dtype == torch.bool
    assert spec[keys.SILENT].shape == (5, 1)
    out = t(TensorDict({keys.AUDIO: audio_batch(5)}, batch_size=[5]))
    assert spec[keys.SPECTROGRAM].is_in(out[keys.SPECTROGRAM]) and spec[keys.SILENT].is_in(out[keys.SILENT])
    with pytest.raises(ValueError, match=r"spec shape \[5, 1, 16000\].*\[\.\.\., 2, 16000\]"):
        t.transform_observation_spec(Composite({keys.AUDIO: Unbounded((5, 1, 16000))}, shape=(5,)))


def test_wrong_audio_shape_and_missing_key():
    t = BinauralSpectrogram()
    with pytest.raises(ValueError, match=r"\[4, 2, 8000\]; expected \[\.\.\., 2, 16000\]"):
        t(TensorDict({keys.AUDIO: torch.zeros(4, 2, 8000)}, batch_size=[4]))
    with pytest.raises(KeyError, match="no 'audio'"):
        t(TensorDict({keys.POSE: torch.zeros(4, 4)}, batch_size=[4]))


def test_buffers_move_with_the_module_and_are_not_saved():
    t = BinauralSpectrogram()
    assert {name for name, _ in t.named_buffers()} == {"window", "mel_fbanks"}
    assert "window" not in t.state_dict() and "mel_fbanks" not in t.state_dict()
    t = t.to(torch.float64)
    assert t.window.dtype == torch.float64
    out = t(TensorDict({keys.AUDIO: audio_batch(2).double()}, batch_size=[2]))
    assert out[keys.SPECTROGRAM].dtype == torch.float32  # as the spec says, whatever the buffers' dtype
    moved = BinauralSpectrogram().to("meta")
    assert moved.window.device.type == "meta" and moved.mel_fbanks.device.type == "meta"


@pytest.mark.parametrize("num_envs", [1, 3])
def test_in_an_env(num_envs):
    env = make_env(num_envs)
    check_env_specs(env)
    assert env.observation_spec[keys.SPECTROGRAM].shape == (num_envs, *SHAPE)
    assert env.observation_spec[keys.SILENT].shape == (num_envs, 1)
    td = env.reset()
    assert td[keys.SPECTROGRAM].shape == (num_envs, *SHAPE)
    rollout = env.rollout(12, break_when_any_done=False)
    audio, silent = rollout["next", keys.AUDIO], rollout["next", keys.SILENT]
    assert torch.equal(silent.squeeze(-1), (audio == 0).flatten(-2).all(-1))
    assert silent.any() and not silent.all()  # FakeAudio is silent about half of the time
    torch.testing.assert_close(rollout["next", keys.SPECTROGRAM], binaural_spectrogram(audio)[0])


def test_a_partial_reset_computes_only_the_reset_rows():
    env = make_env(4)
    td = env.reset()
    for _ in range(3):
        td = env.step(td.set(keys.ACTION, torch.full((4,), 2)))["next"].exclude(keys.REWARD, keys.DONE)
    before = td.clone()
    mask = torch.tensor([[False], [True], [False], [True]])
    after = env.reset(td.clone().set(keys.RESET, mask))
    torch.testing.assert_close(after[keys.SPECTROGRAM][[0, 2]], before[keys.SPECTROGRAM][[0, 2]])
    torch.testing.assert_close(after[keys.SPECTROGRAM], binaural_spectrogram(after[keys.AUDIO])[0])
    assert torch.equal(after[keys.SILENT], (after[keys.AUDIO] == 0).flatten(-2).all(-1, keepdim=True))
    # called directly, the rows not reset are left zero (EnvBase keeps their old values)
    t = BinauralSpectrogram()
    audio = audio_batch(4)
    audio[3] = 0  # a reset row that is silent
    out = t._reset(TensorDict({keys.RESET: mask}, [4]), TensorDict({keys.AUDIO: audio}, [4]))
    assert (out[keys.SPECTROGRAM][[0, 2]] == 0).all() and not out[keys.SILENT][[0, 2]].any()
    torch.testing.assert_close(out[keys.SPECTROGRAM][[1, 3]], binaural_spectrogram(audio[[1, 3]])[0])
    assert out[keys.SILENT][[1, 3]].flatten().tolist() == [False, True]


def test_excluding_the_audio_after_it():
    env = make_env(2, exclude_audio=True)
    check_env_specs(env)
    assert keys.AUDIO not in env.observation_spec.keys() and keys.AUDIO not in env.reset().keys()


def test_in_a_parallel_env():
    env = ParallelEnv(2, functools.partial(make_env, 2), mp_start_method="spawn")
    try:
        check_env_specs(env)
        assert env.reset()[keys.SPECTROGRAM].shape == (2, 2, *SHAPE)
    finally:
        env.close()


def test_inside_a_model():
    t = BinauralSpectrogram()
    head = TensorDictModule(
        torch.nn.Sequential(torch.nn.Flatten(-3), torch.nn.Linear(3 * 65 * 26, 4)),
        in_keys=[keys.SPECTROGRAM],
        out_keys=["logits"],
    )
    out = head(t(TensorDict({keys.AUDIO: audio_batch(6)}, batch_size=[6])))
    assert out["logits"].shape == (6, 4)


def test_on_replay_buffer_samples():
    rb = ReplayBuffer(storage=LazyTensorStorage(10), transform=BinauralSpectrogram(), batch_size=4)
    rb.extend(TensorDict({keys.AUDIO: audio_batch(8, silent_rows=range(8))}, batch_size=[8]))
    sample = rb.sample()
    assert sample[keys.SPECTROGRAM].shape == (4, *SHAPE)
    assert sample[keys.SILENT].all() and (sample[keys.SPECTROGRAM] == 0).all()
