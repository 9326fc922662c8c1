"""The location predictor f_loc^b and the location belief.

``LocationPredictor``: a narrow ResNet-18 (``ksaven.modules.resnet``, width 16, group norm so a sample's
output does not depend on its batch) on the spectrogram
[..., 3, 65, 26] -> ``location`` [..., 2], the sounding object's (ahead, left) offset in metres from the
agent (the frame of the privileged ``goal_rel`` it is trained against), and ``drr`` [..., 1] in [0, 1]
(a sigmoid), trained against the privileged direct-to-reverberant ratio.

The belief l_t = δ l̂_t + (1 - δ) f_p(l_{t-1}, Δp_t) (SAVi's, with the paper's δ = 0.5 or the predicted DRR):
:func:`reexpress` is f_p, which moves the previous estimate into the agent's new frame from the two poses
(``pose`` = x ahead, y left of the episode start, heading in radians, t); while the sound is silent the
estimate is only re-expressed. Both are pure tensor functions over any batch dims.

Examples:
    >>> import torch
    >>> start = torch.tensor([0.0, 0.0, 0.0, 0.0])
    >>> ahead = torch.tensor([1.0, 0.0, 0.0, 1.0])  # one metre forward
    >>> reexpress(torch.tensor([3.0, 0.0]), start, ahead)  # the source is now 2 m ahead
    tensor([2., 0.])
    >>> turned = torch.tensor([0.0, 0.0, torch.pi / 2, 1.0])  # turned left
    >>> reexpress(torch.tensor([3.0, 0.0]), start, turned).round(decimals=4).tolist()  # now 3 m to the right
    [-0.0, -3.0]
"""

from __future__ import annotations

import torch
from torch import nn

from ksaven.modules.encoders import EarChannels
from ksaven.modules.resnet import resnet18


def reexpress(location: torch.Tensor, pose_before: torch.Tensor, pose_now: torch.Tensor) -> torch.Tensor:
    """f_p: an (ahead, left) offset [..., 2] seen from ``pose_before`` [..., 4], seen from ``pose_now``."""
    h0, h1 = pose_before[..., 2], pose_now[..., 2]
    c0, s0 = torch.cos(h0), torch.sin(h0)
    # the target in the episode-start frame, then relative to the new position, then rotated into its heading
    gx = pose_before[..., 0] + c0 * location[..., 0] - s0 * location[..., 1]
    gy = pose_before[..., 1] + s0 * location[..., 0] + c0 * location[..., 1]
    dx, dy = gx - pose_now[..., 0], gy - pose_now[..., 1]
    c1, s1 = torch.cos(h1), torch.sin(h1)
    return torch.stack([c1 * dx + s1 * dy, -s1 * dx + c1 * dy], dim=-1)


def location_belief(
    previous: torch.Tensor,
    predicted: torch.Tensor,
    pose_before: torch.Tensor,
    pose_now: torch.Tensor,
    silent: torch.Tensor,
    delta: torch.Tensor | float = 0.5,
    first: torch.Tensor | None = None,
) -> torch.Tensor:
    """l_t = δ l̂_t + (1 - δ) f_p(l_{t-1}); f_p(l_{t-1}) alone while ``silent`` [..., 1]; l̂_t alone where
    ``first`` [..., 1] (an episode's first step: no previous estimate). ``delta`` is a float or [..., 1]."""
    carried = reexpress(previous, pose_before, pose_now)
    updated = delta * predicted + (1 - delta) * carried
    if first is not None:
        updated = torch.where(first, predicted, updated)
        carried = torch.where(first, torch.zeros_like(carried), carried)
    return torch.where(silent, carried, updated)


class LocationPredictor(nn.Module):
    """f_loc^b: spectrogram -> (location [..., 2] in metres, drr [..., 1] in [0, 1]), reading the ears as
    ``ears`` says (``ksaven.modules.encoders.EarChannels``)."""

    def __init__(self, width: int = 16, in_channels: int = 3, ears: str = "mid-side"):
        super().__init__()
        self.width = int(width)
        self.ears = EarChannels(ears)
        self.net = resnet18(in_channels, 3, width=width, stem="image", norm="group")

    def forward(self, spectrogram: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        batch = spectrogram.shape[:-3]
        out = self.net(self.ears(spectrogram).reshape(-1, *spectrogram.shape[-3:])).reshape(*batch, 3)
        return out[..., :2], torch.sigmoid(out[..., 2:])

    def sounding(self, spectrogram: torch.Tensor, silent: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """:meth:`forward` on the rows that are not ``silent`` [..., 1] and zeros on the others: a silent step's
        estimate is never read (the belief is carried, ``location_belief``), and most steps are silent, so
        the network runs on the few that sound. Group norm makes each row's output independent of the rest."""
        batch = spectrogram.shape[:-3]
        rows = ~silent.reshape(-1).bool()
        location = spectrogram.new_zeros(rows.numel(), 2, dtype=torch.float32)
        drr = spectrogram.new_zeros(rows.numel(), 1, dtype=torch.float32)
        if rows.any():
            heard, ratio = self(spectrogram.reshape(-1, *spectrogram.shape[-3:])[rows])
            location, drr = location.index_put((rows,), heard), drr.index_put((rows,), ratio)
        return location.reshape(*batch, 2), drr.reshape(*batch, 1)
