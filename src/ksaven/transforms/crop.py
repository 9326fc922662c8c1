"""``CentreCrop`` and ``AreaResize``: shrink image observations to what a policy encoder reads.

The SMT agents' vision encoder reads 64 x 64 RGB-D (SAVi's input): by default the whole 128 x 128 frame averaged
down (``AreaResize``, as SAVi's ``ResizeCenterCropper`` treats a square frame), or its central 64 x 64
(``CentreCrop``); the vision classifier reads the whole frame. Placed after the classifier in an env pipeline,
either shrinks the frames before rollouts store them: rgb and depth then take a quarter of the memory, and the
policy computes what it computed on the full frames (its own ``fit_view`` of a 64 x 64 input is the input; a
resized rgb is rounded back to uint8, the dtype the env gives).

Written here rather than using TorchRL's ``CenterCrop`` and ``Resize`` because those call torchvision, which
ksaven does not depend on; the maths is ``ksaven.modules.encoders.centre_crop`` and ``area_resize``, what the
encoder does itself.

Examples:
    >>> import torch
    >>> from tensordict import TensorDict
    >>> td = TensorDict({keys.RGB: torch.zeros(2, 3, 128, 128, dtype=torch.uint8)}, batch_size=[2])
    >>> CentreCrop(64, in_keys=[keys.RGB])(td.clone())[keys.RGB].shape
    torch.Size([2, 3, 64, 64])
    >>> out = AreaResize(64, in_keys=[keys.RGB])(td.clone())[keys.RGB]
    >>> out.shape, out.dtype
    (torch.Size([2, 3, 64, 64]), torch.uint8)
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, Composite, TensorSpec
from torchrl.envs.transforms import ObservationTransform

from ksaven import keys
from ksaven.modules.encoders import CROP, area_resize, centre_crop
from ksaven.transforms.arguments import in_place_keys


class CentreCrop(ObservationTransform):
    """Crop ``in_keys`` (images ``[..., C, H, W]``, default rgb and depth) to their central ``size`` x ``size``
    window, written to ``out_keys`` (default: in place), on steps and resets, with the specs cropped to match."""

    def __init__(
        self,
        size: int = CROP,
        in_keys: NestedKey | Sequence[NestedKey] | None = None,
        out_keys: NestedKey | Sequence[NestedKey] | None = None,
    ):
        if size < 1:
            raise ValueError(f"size={size}; an image needs at least one pixel")
        in_keys, out_keys = in_place_keys(type(self).__name__, in_keys or [keys.RGB, keys.DEPTH], out_keys)
        super().__init__(in_keys=in_keys, out_keys=out_keys)
        self.size = int(size)

    def _shrink(self, image: torch.Tensor) -> torch.Tensor:
        return centre_crop(image, self.size).contiguous()

    def _apply_transform(self, image: torch.Tensor) -> torch.Tensor:
        return self._shrink(image)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        for key_in, key_out in zip(self.in_keys, self.out_keys):
            observation_spec[key_out] = self._shrink_spec(observation_spec[key_in], key_in)
        return observation_spec

    def _shrink_spec(self, spec: TensorSpec, key: NestedKey) -> TensorSpec:
        if len(spec.shape) < 2 or min(spec.shape[-2:]) < self.size:
            raise ValueError(
                f"{key!r} has spec shape {list(spec.shape)}: cannot shrink it to {self.size} x "
                f"{self.size}; pass a smaller size or the keys of images"
            )
        if isinstance(spec, Bounded):
            low, high = (self._shrink(x) for x in (spec.space.low, spec.space.high))
            return Bounded(low=low, high=high, shape=low.shape, dtype=spec.dtype, device=spec.device)
        out = spec.clone()
        out.shape = torch.Size([*spec.shape[:-2], self.size, self.size])
        return out

    def __repr__(self) -> str:
        return f"{type(self).__name__}(size={self.size}, in_keys={self.in_keys}, out_keys={self.out_keys})"


class AreaResize(CentreCrop):
    """Average ``in_keys`` (images ``[..., C, H, W]``) down to ``size`` x ``size`` (area interpolation), on
    steps and resets, keeping each key's dtype (integer images are rounded), with the specs to match."""

    def _shrink(self, image: torch.Tensor) -> torch.Tensor:
        out = area_resize(image, self.size)
        if not image.is_floating_point():
            out = out.round_()
        return out.to(image.dtype).contiguous()
