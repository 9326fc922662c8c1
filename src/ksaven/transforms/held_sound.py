"""``HoldLastSound``: while the sound is off, the policy hears the last second that sounded, and where it was.

Once a goal falls silent, a memory of one entry (stage 0 and stage 1) keeps only the location belief, the
predictor's estimate carried by the agent's motion. This transform keeps the cue itself: while ``silent`` the
spectrogram is the last one that sounded, and ``heard_offset`` says where the agent heard it from its pose
now, so a policy can read the held sound as it reads a live one and correct it for how far it has moved and
turned since (a scene memory holds the same entry, with its pose, for 150 steps in SAVi's stage 2).
``heard_pose`` (the pose of the last sounding step) is an observation, and the previous step's values are read
from the tensordict, so resetting one sub-env touches only its rows, as for ``ScoreBelief``.

:func:`heard_offset` is the pure maths. Put the transform after everything that must hear the live sound
(the classifier's scores and their belief, which hold on ``silent`` themselves; the location predictor runs
on the steps that sound only).

Examples:
    >>> import torch
    >>> heard = torch.tensor([0.0, 0.0, 0.0, 3.0])  # heard at the start, facing ahead, step 3
    >>> now = torch.tensor([2.0, 0.0, torch.pi / 2, 8.0])  # 2 m on, turned left, step 8
    >>> (heard_offset(heard, now).round(decimals=3) + 0.0).tolist()  # 2 m to the left, turned 90°, 5 steps ago
    [0.0, 2.0, 0.0, 1.0, 0.5]
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from ksaven import keys
from ksaven.modules.location import reexpress
from ksaven.modules.variants import HEARD_FEATURES
from ksaven.transforms.arguments import key_list

STEPS_SCALE = 10.0  # steps since the sound was heard, divided by this, keeps the feature near the others' scale


def heard_offset(heard_pose: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
    """Where ``heard_pose`` [..., 4] (x, y, heading, t in the episode-start frame) lies seen from ``pose``
    [..., 4]: [..., HEARD_FEATURES] = (ahead, left) metres in the agent's frame now, cos and sin of the heading turned
    since, and the steps since divided by :data:`STEPS_SCALE`."""
    place = reexpress(heard_pose.new_zeros(*heard_pose.shape[:-1], 2), heard_pose, pose)  # the heard frame's origin
    turned = pose[..., 2] - heard_pose[..., 2]
    since = (pose[..., 3] - heard_pose[..., 3]) / STEPS_SCALE
    return torch.cat([place, torch.stack([torch.cos(turned), torch.sin(turned), since], dim=-1)], dim=-1).float()


class HoldLastSound(Transform):
    """Args:
        in_keys: ``[spectrogram, silent, pose]`` (default ``keys.SPECTROGRAM, keys.SILENT, keys.POSE``).
        out_keys: ``[spectrogram, heard_pose, heard_offset]``: the held spectrogram (written over the live one
            by default), the pose of the last sounding step, and :func:`heard_offset` of it
            (default ``keys.SPECTROGRAM, keys.HEARD_POSE, keys.HEARD_OFFSET``).

    An episode's first observation counts as heard (its pose is the heard pose), silent or not.
    """

    def __init__(self, in_keys: Sequence[NestedKey] | None = None, out_keys: Sequence[NestedKey] | None = None):
        name = type(self).__name__
        super().__init__(
            in_keys=key_list(name, "in_keys", in_keys, [None] * 3, [keys.SPECTROGRAM, keys.SILENT, keys.POSE]),
            out_keys=key_list(
                name, "out_keys", out_keys, [None] * 3, [keys.SPECTROGRAM, keys.HEARD_POSE, keys.HEARD_OFFSET]
            ),
        )

    def _write(self, target: TensorDictBase, spectrogram: torch.Tensor, heard: torch.Tensor) -> TensorDictBase:
        target.set(self.out_keys[0], spectrogram)
        target.set(self.out_keys[1], heard)
        return target.set(self.out_keys[2], heard_offset(heard, target.get(self.in_keys[2])))

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        pose = tensordict_reset.get(self.in_keys[2])
        return self._write(tensordict_reset, tensordict_reset.get(self.in_keys[0]), pose.clone().float())

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        silent = next_tensordict.get(self.in_keys[1]).bool()  # [..., 1]
        live = next_tensordict.get(self.in_keys[0])
        held = tensordict.get(self.out_keys[0])
        spectrogram = torch.where(silent.reshape(*silent.shape, *([1] * (live.dim() - silent.dim()))), held, live)
        pose = next_tensordict.get(self.in_keys[2]).float()
        heard = torch.where(silent, tensordict.get(self.out_keys[1]), pose)
        return self._write(next_tensordict, spectrogram, heard)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        raise RuntimeError(
            f"{type(self).__name__} carries state from step to step: use it in an env (TransformedEnv), or call "
            "heard_offset from ksaven.transforms.held_sound on your own tensors"
        )

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        pose = observation_spec[self.in_keys[2]]
        batch = pose.shape[:-1]
        observation_spec[self.out_keys[1]] = Unbounded(shape=pose.shape, dtype=torch.float32, device=pose.device)
        observation_spec[self.out_keys[2]] = Unbounded(
            shape=(*batch, HEARD_FEATURES), dtype=torch.float32, device=pose.device
        )
        return observation_spec
