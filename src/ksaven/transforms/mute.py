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

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Composite
from torchrl.envs.transforms import ObservationTransform

from ksaven import keys
from ksaven.transforms.arguments import in_place_keys


class MuteAudio(ObservationTransform):
    """Replace ``in_keys`` (binaural waveforms, default ``keys.AUDIO``) by zeros of the same shape, written to
    ``out_keys`` (default: in place), on steps and resets; a new out key gets a copy of its input's spec.
    ``in_key=`` is an alias of a one-key ``in_keys``."""

    def __init__(
        self,
        in_keys: NestedKey | Sequence[NestedKey] | None = None,
        out_keys: NestedKey | Sequence[NestedKey] | None = None,
        *,
        in_key: NestedKey | None = None,
    ):
        name = type(self).__name__
        if in_key is not None:
            if in_keys is not None:
                raise TypeError(f"{name}: pass in_keys= or in_key=, not both")
            in_keys = in_key
        in_keys, out_keys = in_place_keys(name, keys.AUDIO if in_keys is None else in_keys, out_keys)
        super().__init__(in_keys=in_keys, out_keys=out_keys)

    def _apply_transform(self, audio: torch.Tensor) -> torch.Tensor:
        return torch.zeros_like(audio)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for key_in, key_out in zip(self.in_keys, self.out_keys):
            if key_out != key_in:
                observation_spec[key_out] = observation_spec[key_in].clone()
        return observation_spec
