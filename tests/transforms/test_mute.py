"""MuteAudio: the control of an agent that hears nothing."""

import torch
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.sensors import AudioSensor, EpisodeIdSensor, GoalSensor, PoseSensor
from ksaven.train.env import agent_transforms
from ksaven.transforms import BinauralSpectrogram, MuteAudio
from ksaven.world import World


def _env(*transforms):
    sensors = [PoseSensor(), EpisodeIdSensor(), AudioSensor(), GoalSensor()]
    return TransformedEnv(
        SemanticAudioVisualNavEnv(3, world=World(num_houses=6), sensors=sensors), Compose(*transforms)
    )


def _rollout(env):
    torch.manual_seed(0)  # the random actions
    env.set_seed(0)  # the episodes
    return env.rollout(6)


def test_a_muted_env_hears_silence_on_resets_and_steps_and_keeps_its_specs():
    heard = _rollout(_env(BinauralSpectrogram()))
    assert heard[keys.AUDIO].abs().amax() > 0 and not heard[keys.SILENT].all()  # so the check below can fail
    env = _env(MuteAudio(), BinauralSpectrogram())
    check_env_specs(env, seed=0)
    muted = _rollout(env)
    for td in (muted, muted[keys.NEXT]):
        assert td[keys.AUDIO].abs().amax() == 0 and td[keys.SPECTROGRAM].abs().amax() == 0 and td[keys.SILENT].all()
    torch.testing.assert_close(muted[keys.NEXT, keys.DRR], heard[keys.NEXT, keys.DRR])  # privileged: untouched


def test_the_agent_pipeline_mutes_before_anything_reads_the_audio(fake_checkpoints):
    transforms = agent_transforms(2, audio_checkpoint=fake_checkpoints[0], mute=True)
    assert isinstance(transforms[0], MuteAudio) and isinstance(transforms[1], BinauralSpectrogram)
    assert not any(isinstance(t, MuteAudio) for t in agent_transforms(2, audio_checkpoint=fake_checkpoints[0]))
