"""``make_agent_env``: the env pipeline a learning agent sees, built from plain values.

    SemanticAudioVisualNavEnv (default sensors: pose, category, episode id, rgb + depth, audio, privileged goal)
      -> BinauralSpectrogram            audio -> spectrogram, silent
      -> ExcludeTransform(audio)        the raw waveform (128 KB a frame) stays out of rollouts
      -> ClassifierScores (audio)       spectrogram -> audio_scores      (a checkpoint of recipes/pretrain_audio.py)
      -> ScoreBelief                    audio_scores -> audio_belief
      -> ClassifierScores (vision)      rgb -> vision_scores              (only when ``vision_checkpoint`` is given)
      -> InitTracker + TensorDictPrimer the policy's state keys (``ksaven.train.policy.policy_primers``)

It lives in ``train`` (not ``envs``) because it adds the policy's state primers: imports run envs -> train.
"""

from __future__ import annotations

import os

from torchrl.envs import Compose, ExcludeTransform, TransformedEnv

from ksaven import keys
from ksaven.envs.nav_env import SemanticAudioVisualNavEnv
from ksaven.sensors import default_sensors
from ksaven.train.policy import policy_primers
from ksaven.transforms import BinauralSpectrogram, ClassifierScores, ScoreBelief
from ksaven.world import World


def make_agent_env(
    num_envs: int,
    *,
    audio_checkpoint: str | os.PathLike,
    vision_checkpoint: str | os.PathLike | None = None,
    world: World | None = None,
    episodes=None,
    seed: int = 0,
    max_steps: int = 500,
    recurrent_size: int = 0,
    memory: tuple[int, int] | None = None,
) -> TransformedEnv:
    """The pipeline above for ``num_envs`` episode slots (training episodes unless ``episodes`` names a split);
    ``recurrent_size`` primes the GRU state of the seq2seq baselines, ``memory = (S, E)`` the stage-2 memory."""
    base = SemanticAudioVisualNavEnv(num_envs, world=world, episodes=episodes, seed=seed, sensors=default_sensors(),
                                     max_steps=max_steps)  # fmt: skip
    transforms = [
        BinauralSpectrogram(),
        ExcludeTransform(keys.AUDIO),
        ClassifierScores(audio_checkpoint, keys.SPECTROGRAM, keys.AUDIO_SCORES),
        ScoreBelief(),
    ]
    if vision_checkpoint is not None:
        transforms.append(ClassifierScores(vision_checkpoint, keys.RGB, keys.VISION_SCORES))
    transforms.append(policy_primers(num_envs, recurrent_size, memory))
    return TransformedEnv(base, Compose(*transforms))
