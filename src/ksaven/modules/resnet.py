"""ResNet-18 (BasicBlock, [2, 2, 2, 2]) with configurable input channels, width and stem, written once.

The paper's classifiers are ResNet-18s pre-trained on ImageNet. No ImageNet weights can be downloaded
here, so ksaven trains from scratch; a user who has weights (for instance torchvision's
``resnet18-f37072fd.pth``, whose parameter names this module shares) passes them with ``weights=``:
matching tensors are loaded, the first convolution is averaged over colour channels when the input has
another number of channels, and what does not fit (the classifier head) is reported.

``stem="image"`` is the ImageNet stem (7x7 stride 2, then max-pooling) for 128 x 128 views;
``stem="small"`` is one 3x3 stride-1 convolution, for small inputs such as 65 x 26 spectrograms. The
location predictor uses a narrow variant (``width=16``).

The network computes in channels-last memory format (its input is converted; the weights stay as they are)
except while a batch-norm network trains: oneDNN then convolves without reordering every activation, which on
the 2-core VM here made the location predictor's forward + backward on a PPO minibatch of 400 spectrograms
1.2-1.3x faster and its inference on 16 about 1.3x. The outputs are the same function, up to float rounding.
A training batch-norm network stays in contiguous format because in this torch build (2.14, CPU) its
channels-last gradients came out up to 8% off the float64 ones (contiguous: 2e-5; group norm either way:
1e-5); the 1x1 stride-2 projections always run contiguous, since the weight gradient of a channels-last one
crashed for some channel counts (3 or 4 channels in, 32 x 32).

Examples:
    >>> import torch
    >>> net = resnet18(in_channels=3, num_outputs=21, width=32, stem="small")
    >>> net(torch.zeros(4, 3, 65, 26)).shape
    torch.Size([4, 21])
    >>> resnet18(in_channels=3, num_outputs=None, width=16)(torch.zeros(2, 3, 128, 128)).shape  # features
    torch.Size([2, 128])
"""

from __future__ import annotations

import os
import warnings
from copy import deepcopy

import torch
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval

STEMS = ("image", "small")
NORMS = ("batch", "group")


def _norm(kind: str, channels: int) -> nn.Module:
    # group norm (8 channels a group, at most 32 groups) computes each sample alone: what an RL policy needs,
    # since a batch-norm in training mode makes a sample's output depend on the rest of its batch
    return nn.BatchNorm2d(channels) if kind == "batch" else nn.GroupNorm(max(1, min(32, channels // 8)), channels)


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with batch norm and a residual connection (a 1x1 projection when the shape changes)."""

    def __init__(self, in_planes: int, planes: int, stride: int = 1, norm: str = "batch"):
        super().__init__()
        self.conv1 = nn.Conv2d(in_planes, planes, 3, stride=stride, padding=1, bias=False)
        self.bn1 = _norm(norm, planes)
        self.conv2 = nn.Conv2d(planes, planes, 3, padding=1, bias=False)
        self.bn2 = _norm(norm, planes)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = None
        if stride != 1 or in_planes != planes:
            self.downsample = nn.Sequential(
                nn.Conv2d(in_planes, planes, 1, stride=stride, bias=False), _norm(norm, planes)
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # contiguous: a channels-last 1x1 stride-2 convolution's weight gradient can crash (see the module docstring)
        identity = x if self.downsample is None else self.downsample(x.contiguous())
        out = self.relu(self.bn1(self.conv1(x)))
        return self.relu(self.bn2(self.conv2(out)) + identity)


class ResNet(nn.Module):
    """Args:
        in_channels: input channels (3 for RGB or a 3-channel spectrogram, 2 for log-mel only, 4 for RGB-D).
        num_outputs: size of the final linear layer; ``None`` returns the pooled features [B, 8 * width].
        width: channels of the first stage (64 in ResNet-18); stages have width, 2x, 4x, 8x.
        layers: blocks per stage.
        stem: ``image`` or ``small`` (see the module docstring).
        norm: ``batch`` (ResNet's batch norm, for the supervised classifiers) or ``group`` (per-sample group
            norm, for networks inside an RL policy, whose outputs must not depend on the batch).

    Shapes: [B, in_channels, H, W] -> [B, num_outputs] (or [B, 8 * width]).
    """

    def __init__(
        self,
        in_channels: int,
        num_outputs: int | None,
        width: int = 64,
        layers=(2, 2, 2, 2),
        stem: str = "image",
        norm: str = "batch",
    ):
        super().__init__()
        if stem not in STEMS:
            raise ValueError(f"unknown stem {stem!r}; expected one of {STEMS}")
        if norm not in NORMS:
            raise ValueError(f"unknown norm {norm!r}; expected one of {NORMS}")
        if in_channels < 1 or width < 1:
            raise ValueError(f"in_channels and width must be positive, got {in_channels} and {width}")
        self.in_channels, self.width, self.stem_kind, self.norm_kind = in_channels, width, stem, norm
        if stem == "image":
            self.conv1 = nn.Conv2d(in_channels, width, 7, stride=2, padding=3, bias=False)
            self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
        else:
            self.conv1 = nn.Conv2d(in_channels, width, 3, stride=1, padding=1, bias=False)
            self.maxpool = nn.Identity()
        self.bn1 = _norm(norm, width)
        self.relu = nn.ReLU(inplace=True)
        planes, stages = width, []
        for i, blocks in enumerate(layers):
            out = width * 2**i
            stage = [BasicBlock(planes, out, stride=1 if i == 0 else 2, norm=norm)]
            stage += [BasicBlock(out, out, norm=norm) for _ in range(blocks - 1)]
            stages.append(nn.Sequential(*stage))
            planes = out
        self.layer1, self.layer2, self.layer3, self.layer4 = stages
        self.avgpool = nn.AdaptiveAvgPool2d(1)
        self.num_features = planes
        self.fc = nn.Linear(planes, num_outputs) if num_outputs is not None else None
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[-3] != self.in_channels:
            raise ValueError(f"expected {self.in_channels} input channels, got input of shape {tuple(x.shape)}")
        if not (self.norm_kind == "batch" and self.training and torch.is_grad_enabled()):  # see the module docstring
            x = x.contiguous(memory_format=torch.channels_last)
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        x = torch.flatten(self.avgpool(x), 1)
        return x if self.fc is None else self.fc(x)

    def load_weights(self, path: str | os.PathLike) -> list[str]:
        """Load matching tensors from a state-dict file; returns the names that were not loaded."""
        state = torch.load(path, map_location="cpu", weights_only=True)
        state = state.get("state_dict", state) if isinstance(state, dict) else state
        own = self.state_dict()
        if "conv1.weight" in state and state["conv1.weight"].shape[1] != self.in_channels:
            w = state["conv1.weight"]
            state = {**state, "conv1.weight": w.mean(1, keepdim=True).expand(-1, self.in_channels, -1, -1).clone()}
        fitting = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
        self.load_state_dict(fitting, strict=False)
        skipped = sorted(set(own) - set(fitting))
        if skipped:
            warnings.warn(
                f"{path}: {len(skipped)} tensors not loaded (shapes differ or absent): {skipped[:6]}...", stacklevel=2
            )
        return skipped


def resnet18(
    in_channels: int,
    num_outputs: int | None,
    width: int = 64,
    stem: str = "image",
    weights: str | os.PathLike | None = None,
    norm: str = "batch",
) -> ResNet:
    """A ResNet-18; ``weights`` is an optional state-dict file to start from (see the module docstring)."""
    net = ResNet(in_channels, num_outputs, width=width, layers=(2, 2, 2, 2), stem=stem, norm=norm)
    if weights is not None:
        net.load_weights(weights)
    return net


def fold_batch_norm(net: ResNet) -> ResNet:
    """A copy of ``net`` for frozen inference, with each batch norm folded into the convolution before it.

    ``torch.nn.utils.fusion.fuse_conv_bn_eval`` merges an eval-mode batch norm's statistics and affine into its
    convolution's weight and bias: the same function up to float rounding, one pass over the activations fewer
    per layer. Group norms (the policy's networks) are kept: they depend on each sample's own statistics.

    Examples:
        >>> net = resnet18(3, 21, width=8).eval()
        >>> x = torch.randn(2, 3, 65, 26)
        >>> torch.allclose(fold_batch_norm(net)(x), net(x), atol=1e-5)
        True
    """
    folded = deepcopy(net).eval()

    def fuse(owner: nn.Module, conv: str, norm: str) -> None:
        if isinstance(getattr(owner, norm), nn.BatchNorm2d):
            setattr(owner, conv, fuse_conv_bn_eval(getattr(owner, conv), getattr(owner, norm)))
            setattr(owner, norm, nn.Identity())

    fuse(folded, "conv1", "bn1")
    for block in folded.modules():
        if isinstance(block, BasicBlock):
            fuse(block, "conv1", "bn1")
            fuse(block, "conv2", "bn2")
            if block.downsample is not None:
                fuse(block.downsample, "0", "1")
    return folded
