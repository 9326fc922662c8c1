"""``MuteAudio``: the agent hears nothing — the waveform zeroed before any transform reads it.

The control for what an agent gets from its ears: the same trained network on the same episodes, with every
sound replaced by silence. Placed first in a pipeline, the spectrogram is then all zeros and ``silent`` is
True on every step, so the beliefs the policy reads stay at their priors (``ksaven evaluate --agent
mute:PATH``). The privileged ``drr`` and ``sound_on`` are left as they are: losses and metrics read them,
never the policy.

Examples:
    >>> import torch
    >>> from tensordict import TensorDict
    >>> td = TensorDict({keys.AUDIO: torch.randn(2, 2, 16000)}, batch_size=[2])
    >>> MuteAudio()(td)[keys.AUDIO].abs().max().item()
    0.0
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.envs.transforms import ObservationTransform

from ksaven import keys


class MuteAudio(ObservationTransform):
    """Replace ``in_key`` (the binaural waveform) by zeros of the same shape, on steps and resets; specs unchanged."""

    def __init__(self, in_key: NestedKey = keys.AUDIO):
        super().__init__(in_keys=[in_key], out_keys=[in_key])

    def _apply_transform(self, audio: torch.Tensor) -> torch.Tensor:
        return torch.zeros_like(audio)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)
