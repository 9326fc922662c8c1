"""The policy's observation encoders: vision f_e^v (RGB-D -> 128), audio f_e^b (spectrogram -> 64), and the
previous-action embedding (16), as in SAVi and the paper's Table 3.

``VisionEncoder`` reads rgb [..., 3, 128, 128] (uint8 or float in [0, 1]) and depth [..., 1, 128, 128] at
64 x 64, SAVi's input size: by default the whole view averaged down 2 x 2 (``view="resize"``, as SAVi's
``ResizeCenterCropper(64, 64)`` does to a square frame), or its central 64 x 64 (``view="crop"``, about 53° of
the 90° camera, where a goal seen near the edge of the view is lost); a 64 x 64 input (an env that already
shrank it, ``ksaven.transforms``) is read as it is. It encodes the 4 channels with either
``kind="cnn"`` — habitat's SimpleCNN (8x8/4, 4x4/2, 3x3/1 convolutions, 32-64-32 channels, then a linear
layer), cheap enough for CPU runs — or ``kind="resnet"``, a ResNet-18 of ``width`` channels
(``ksaven.modules.resnet``, with group norm: inside a policy a sample must not depend on its batch), SAVi's
choice. ``AudioEncoder`` is the same SimpleCNN on the spectrogram
[..., 3, 65, 26] (kernels sized for its height and width, as habitat's audio CNN does). ``ActionEmbedding``
embeds the previous action, with a fifth index for "no action yet" at an episode's start.

How the audio networks read the two ears (``ears``, also the location predictor's): ``"mid-side"`` (the
default) first re-expresses the left and right log-mel channels as their mean and their difference times
:data:`SIDE_GAIN` (:func:`mid_side`; GCC-PHAT unchanged), ``"left-right"`` reads them as they are (the
paper's input). The map is linear and invertible, so both read the same
information and the first convolution could learn either; what differs is how fast PPO finds the direction
of the sound. The interaural level difference is small beside the level itself (per bin, the ears' difference
has 0.15 of an ear's spread; a frame's mean difference 0.05 of its mean level's), so with the ears as they are
a fresh network's features are almost all level. Measured at the quickstart's scale (K-SAVEN, 12 houses,
32k frames of stage 1 with its curriculum, 16 envs, one torch thread), ears as they are -> mid and side:
the training episodes' success over updates 6-20, 2.6% -> 9.5%, 2.1% -> 3.5% and 1.0% -> 4.8% (training
seeds 0, 1, 2); on the 100 SH/HS episodes of the quickstart, SR 6% -> 13%, 5% -> 4% and 5% -> 11%, distance
to goal at the end 9.29 -> 8.33 m, 9.03 -> 8.50 m and 9.73 -> 8.11 m (the random walk: SR 6%, 9.99 m).

All take any leading batch dims and return ``[..., out]``.

Examples:
    >>> import torch
    >>> VisionEncoder()(torch.zeros(2, 3, 3, 128, 128, dtype=torch.uint8), torch.zeros(2, 3, 1, 128, 128)).shape
    torch.Size([2, 3, 128])
    >>> AudioEncoder()(torch.zeros(5, 3, 65, 26)).shape
    torch.Size([5, 64])
    >>> ActionEmbedding()(torch.tensor([0, 3, START_ACTION])).shape
    torch.Size([3, 16])
"""

from __future__ import annotations

import torch
from torch import nn

from ksaven.modules.resnet import resnet18

CROP = 64  # the side of the view the vision encoder reads
#: How the vision encoder shrinks a frame to CROP x CROP: the whole view averaged down, or its centre.
VIEWS = ("resize", "crop")
NUM_ACTIONS = 4
START_ACTION = NUM_ACTIONS  # the "previous action" at an episode's first step
ENCODERS = ("cnn", "resnet")
EARS = ("mid-side", "left-right")  # how the audio networks read the two ears (see the module docstring)
#: The side channel's gain: an ear's log-mel channel over the ears' difference, in spread per bin (0.955 and
#: 0.146 over 4,400 sounding frames of the quickstart's world), so that mid and side start on a par.
SIDE_GAIN = 7.0


def centre_crop(x: torch.Tensor, size: int = CROP) -> torch.Tensor:
    """The central ``size`` x ``size`` window of ``x [..., H, W]``."""
    h, w = x.shape[-2:]
    if h < size or w < size:
        raise ValueError(f"cannot crop {size} x {size} from an input of shape {list(x.shape)}")
    top, left = (h - size) // 2, (w - size) // 2
    return x[..., top : top + size, left : left + size]


def area_resize(x: torch.Tensor, size: int = CROP) -> torch.Tensor:
    """``x [..., H, W]`` averaged down to ``size`` x ``size`` (area interpolation: each output pixel the mean of
    the input pixels it covers; a plain 2 x 2 mean from 128 to 64), as float; uint8 stays on its 0-255 scale."""
    h, w = x.shape[-2:]
    if h < size or w < size:
        raise ValueError(f"cannot shrink an input of shape {list(x.shape)} to {size} x {size}")
    batch = x.shape[:-2]
    flat = x.reshape(-1, 1, h, w).float()
    return torch.nn.functional.interpolate(flat, size=(size, size), mode="area").reshape(*batch, size, size)


def fit_view(x: torch.Tensor, view: str = "resize", size: int = CROP) -> torch.Tensor:
    """``x [..., H, W]`` as the vision encoder reads it: ``size`` x ``size``, by :func:`area_resize`
    (``view="resize"``) or :func:`centre_crop` (``"crop"``); an input already that size is returned as it is."""
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; expected one of {VIEWS}")
    if tuple(x.shape[-2:]) == (size, size):
        return x
    return area_resize(x, size) if view == "resize" else centre_crop(x, size)


def mid_side(spectrogram: torch.Tensor, gain: float | torch.Tensor = SIDE_GAIN) -> torch.Tensor:
    """[..., C, F, T] (left, right, then GCC-PHAT if C = 3) -> (mean of the ears, ``gain`` x left minus right,
    the rest unchanged)."""
    if spectrogram.dim() < 3 or spectrogram.shape[-3] < 2:
        raise ValueError(
            f"expected a spectrogram [..., C >= 2 (left, right, ...), F, T], got {list(spectrogram.shape)}"
        )
    left, right, rest = spectrogram[..., :1, :, :], spectrogram[..., 1:2, :, :], spectrogram[..., 2:, :, :]
    return torch.cat([(left + right) / 2, gain * (left - right), rest], dim=-3)


class EarChannels(nn.Module):
    """The ears as the audio networks read them: :func:`mid_side` (``"mid-side"``) or as they are
    (``"left-right"``). The gain is a (persistent, fixed) buffer, so a checkpoint of one reading does not load
    into a network of the other."""

    def __init__(self, ears: str = "mid-side"):
        super().__init__()
        if ears not in EARS:
            raise ValueError(f"unknown ears {ears!r}; expected one of {EARS}")
        self.ears = ears
        if ears == "mid-side":
            self.register_buffer("side_gain", torch.tensor(SIDE_GAIN))

    def forward(self, spectrogram: torch.Tensor) -> torch.Tensor:
        spectrogram = spectrogram.float()
        return mid_side(spectrogram, self.side_gain) if self.ears == "mid-side" else spectrogram

    def extra_repr(self) -> str:
        return self.ears


def init_heads(actor: nn.Linear, critic: nn.Linear) -> None:
    """habitat's head initialisation (its ``CategoricalNet`` and ``CriticHead``, which SAVi uses): orthogonal
    weights, gain 0.01 for the actor (a near-uniform first policy) and 1 for the critic, zero biases."""
    nn.init.orthogonal_(actor.weight, gain=0.01)
    nn.init.orthogonal_(critic.weight, gain=1.0)
    nn.init.zeros_(actor.bias)
    nn.init.zeros_(critic.bias)


def _conv_out(size: int, kernel: int, stride: int) -> int:
    return (size - kernel) // stride + 1


class SimpleCNN(nn.Module):
    """habitat's SimpleCNN: three convolutions (32, 64, 32 channels) with ReLU, flattened, a linear layer, ReLU.

    Kernels and strides are (8, 4), (4, 2), (3, 1), shrunk where the input is too small for them. It computes
    in channels-last memory format, as the ResNet does: on RGB-D 64 x 64, forward + backward of a PPO minibatch
    of 400 took 0.7x the time (2-core VM here).
    """

    def __init__(self, in_channels: int, height: int, width: int, out_features: int):
        super().__init__()
        layers, shape, channels = [], [height, width], in_channels
        for out, kernel, stride in ((32, 8, 4), (64, 4, 2), (32, 3, 1)):
            ks = [min(kernel, s) for s in shape]
            st = [stride if s >= kernel else 1 for s in shape]
            layers += [nn.Conv2d(channels, out, kernel_size=tuple(ks), stride=tuple(st)), nn.ReLU(inplace=True)]
            shape = [_conv_out(s, k, t) for s, k, t in zip(shape, ks, st)]
            channels = out
        self.cnn = nn.Sequential(
            *layers, nn.Flatten(), nn.Linear(channels * shape[0] * shape[1], out_features), nn.ReLU(True)
        )
        self.in_shape = (in_channels, height, width)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if tuple(x.shape[-3:]) != self.in_shape:
            raise ValueError(f"expected input [..., {', '.join(map(str, self.in_shape))}], got {list(x.shape)}")
        batch = x.shape[:-3]
        x = x.reshape(-1, *self.in_shape).contiguous(memory_format=torch.channels_last)
        return self.cnn(x).reshape(*batch, -1)


def _backbone(kind: str, in_channels: int, height: int, width_px: int, out: int, width: int) -> nn.Module:
    if kind not in ENCODERS:
        raise ValueError(f"unknown encoder kind {kind!r}; expected one of {ENCODERS}")
    if kind == "cnn":
        return SimpleCNN(in_channels, height, width_px, out)
    net = resnet18(in_channels, out, width=width, stem="small", norm="group")
    return nn.Sequential(net, nn.ReLU())


def _flat(module: nn.Module, x: torch.Tensor) -> torch.Tensor:
    batch = x.shape[:-3]
    return module(x.reshape(-1, *x.shape[-3:])).reshape(*batch, -1)


class VisionEncoder(nn.Module):
    """f_e^v: rgb + depth -> [..., out] (128). ``kind`` is ``cnn`` or ``resnet`` (of ``width`` channels);
    ``view`` how a larger frame becomes 64 x 64 (:func:`fit_view`: ``resize`` or ``crop``)."""

    def __init__(self, out_features: int = 128, kind: str = "cnn", width: int = 32, view: str = "resize"):
        super().__init__()
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r}; expected one of {VIEWS}")
        self.net = _backbone(kind, 4, CROP, CROP, out_features, width)
        self.out_features, self.view = out_features, view

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        scale = 255.0 if rgb.dtype == torch.uint8 else 1.0
        x = torch.cat([fit_view(rgb, self.view).float() / scale, fit_view(depth.float(), self.view)], dim=-3)
        return _flat(self.net, x)

    def extra_repr(self) -> str:
        return f"view={self.view}"


class AudioEncoder(nn.Module):
    """f_e^b: spectrogram [..., 3, 65, 26] -> [..., out] (64), reading the ears as ``ears`` says."""

    def __init__(
        self,
        out_features: int = 64,
        kind: str = "cnn",
        width: int = 16,
        in_channels: int = 3,
        height: int = 65,
        width_px: int = 26,
        ears: str = "mid-side",
    ):
        super().__init__()
        self.ears = EarChannels(ears)
        self.net = _backbone(kind, in_channels, height, width_px, out_features, width)
        self.out_features = out_features

    def forward(self, spectrogram: torch.Tensor) -> torch.Tensor:
        return _flat(self.net, self.ears(spectrogram))


class ActionEmbedding(nn.Embedding):
    """The previous action (0-3, or :data:`START_ACTION` at an episode's start) -> [..., 16]."""

    def __init__(self, out_features: int = 16):
        super().__init__(NUM_ACTIONS + 1, out_features)
        self.out_features = out_features

    def forward(self, action: torch.Tensor) -> torch.Tensor:
        action = action.long()
        if action.numel() and (action.min() < 0 or action.max() > START_ACTION):
            raise ValueError(
                f"previous actions must lie in 0..{START_ACTION} ({START_ACTION} = none yet), got "
                f"{action.min().item()}..{action.max().item()}"
            )
        return super().forward(action)

    def previous(self, prev_action: torch.Tensor, is_init: torch.Tensor) -> torch.Tensor:
        """The embedding of the action before this step: :data:`START_ACTION` where ``is_init`` [..., 1]."""
        return self(previous_action(prev_action, is_init))


def previous_action(prev_action: torch.Tensor, is_init: torch.Tensor) -> torch.Tensor:
    """``prev_action`` [...], with :data:`START_ACTION` where ``is_init`` [..., 1]: at an episode's first step the
    carried state still holds the action that ended the episode before."""
    return torch.where(is_init.bool().squeeze(-1), torch.full_like(prev_action, START_ACTION), prev_action.long())
