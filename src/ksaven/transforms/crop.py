"""``CentreCrop``: keep the central window of image observations (the part a policy encoder reads).

The SMT agents' vision encoder sees the central 64 x 64 of the 128 x 128 RGB-D frames (SAVi's input); the
vision classifier reads the whole frame. Placed after the classifier in an env pipeline, this transform
drops the border before rollouts store the frames: rgb and depth then take a quarter of the memory, and the
policy computes exactly what it computed on the full frames (its own crop of a 64 x 64 input is the input).

Written here rather than using TorchRL's ``CenterCrop`` because that one calls torchvision, which ksaven does
not depend on; the maths is ``ksaven.modules.encoders.centre_crop``, the same slice the encoder takes.

Examples:
    >>> import torch
    >>> from tensordict import TensorDict
    >>> td = TensorDict({keys.RGB: torch.zeros(2, 3, 128, 128, dtype=torch.uint8)}, batch_size=[2])
    >>> CentreCrop(64, in_keys=[keys.RGB])(td)[keys.RGB].shape
    torch.Size([2, 3, 64, 64])
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, Composite, TensorSpec
from torchrl.envs.transforms import ObservationTransform

from ksaven import keys
from ksaven.modules.encoders import CROP, centre_crop


class CentreCrop(ObservationTransform):
    """Crop ``in_keys`` (images ``[..., C, H, W]``) to their central ``size`` x ``size`` window, on steps and
    resets, with the specs cropped to match."""

    def __init__(self, size: int = CROP, in_keys: Sequence[NestedKey] = (keys.RGB, keys.DEPTH)):
        if size < 1:
            raise ValueError(f"size={size}; a crop needs at least one pixel")
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        self.size = int(size)

    def _apply_transform(self, image: torch.Tensor) -> torch.Tensor:
        return centre_crop(image, self.size).contiguous()

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for key in self.in_keys:
            observation_spec[key] = self._crop_spec(observation_spec[key], key)
        return observation_spec

    def _crop_spec(self, spec: TensorSpec, key: NestedKey) -> TensorSpec:
        if len(spec.shape) < 2 or min(spec.shape[-2:]) < self.size:
            raise ValueError(f"{key!r} has spec shape {list(spec.shape)}: cannot crop {self.size} x {self.size} "
                             f"from it; pass a smaller size or the keys of images")  # fmt: skip
        if isinstance(spec, Bounded):
            low, high = (centre_crop(x, self.size).contiguous() for x in (spec.space.low, spec.space.high))
            return Bounded(low=low, high=high, shape=low.shape, dtype=spec.dtype, device=spec.device)
        out = spec.clone()
        out.shape = torch.Size([*spec.shape[:-2], self.size, self.size])
        return out

    def __repr__(self) -> str:
        return f"{type(self).__name__}(size={self.size}, in_keys={self.in_keys})"
