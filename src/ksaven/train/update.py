"""One optimisation step of the agents' trainers (PPO, and stage 0's imitation): the PPO loss with the location
predictor's losses from the same pass of the network, each parameter group's gradient clipped to its own norm
(:mod:`ksaven.train.parameters`), and the gradient norms the logs report.
"""

from __future__ import annotations

import torch
from torchrl.objectives import ClipPPOLoss

from ksaven import keys
from ksaven.train import distributed
from ksaven.train.parameters import clip_groups, grad_norm


class LossNotFinite(RuntimeError):
    """A loss became NaN or infinite; the last good checkpoint is kept."""


def detach_inputs(module, args):
    """A forward pre-hook: ``module`` reads its inputs detached, so a loss on its output trains it alone (the
    critic head on the shared network's state, ``register_forward_pre_hook(detach_inputs)``)."""
    return tuple(a.detach() for a in args)


def auxiliary_losses(net, batch) -> dict[str, torch.Tensor]:
    """The location predictor's losses on ``batch`` (holding the actor pass's ``location_estimate`` and
    ``drr_estimate``): location and DRR MSE on the frames the predictor heard (sounding and not silent: it
    runs on no others, ``LocationPredictor.sounding``); none for the seq2seq baselines, which have no
    location predictor."""
    if not net.spec.locator:
        return {}
    location, drr = batch[keys.LOCATION_ESTIMATE], batch[keys.DRR_ESTIMATE]
    heard = (batch[keys.SOUND_ON].bool() & ~batch[keys.SILENT].bool()).reshape(-1)
    location, drr = location.reshape(-1, 2), drr.reshape(-1, 1)
    out = {}
    if heard.any():
        out["loss_location"] = torch.nn.functional.mse_loss(location[heard], batch[keys.GOAL_REL].reshape(-1, 2)[heard])
    else:
        out["loss_location"] = location.sum() * 0.0
    if net.spec.drr_head:
        out["loss_drr"] = (
            torch.nn.functional.mse_loss(drr[heard], batch[keys.DRR].reshape(-1, 1)[heard])
            if heard.any()
            else drr.sum() * 0.0
        )
    return out


class SharedNetworkPPOLoss(ClipPPOLoss):
    """``ClipPPOLoss`` for an actor and critic that are one network, plus the location predictor's losses, with
    the network run once per minibatch.

    ``ClipPPOLoss`` evaluates the actor and then the critic on the same (shallow-copied) tensordict. The actor
    here also writes the value and the location estimates of its pass, so the critic given to this loss is
    ``ActorCritic.value_readout``, which reads that value, and the auxiliary losses are computed from the same
    pass; the usual two forward passes (and a third for the locator) become one. Subclassed rather than
    written anew so TorchRL's clipped objective, entropy bonus, critic loss and diagnostics are used as they
    are; a test checks its losses and gradients equal those of the plain ``ClipPPOLoss`` with the critic.
    """

    def __init__(self, net, actor, value_readout, **kwargs):
        super().__init__(actor, value_readout, **kwargs)
        self._net = [net]  # in a list: the network's parameters are the actor's; no second registration
        self._auxiliary: dict[str, torch.Tensor] = {}

    def _log_weight(self, tensordict, adv_shape):
        out = super()._log_weight(tensordict, adv_shape)  # runs the actor: its estimates are now in tensordict
        self._auxiliary = auxiliary_losses(self._net[0], tensordict)
        return out

    def forward(self, tensordict):
        out = super().forward(tensordict)
        for name, value in self._auxiliary.items():
            out.set(name, value)
        self._auxiliary = {}
        return out


def update_step(
    total: torch.Tensor, optimizer, groups: dict, max_norms: dict[str, float], parts: dict | None = None, ctx=None
) -> dict[str, float]:
    """One optimiser step on the loss ``total``: backward, the gradients averaged over ranks (under torchrun),
    each of ``groups`` clipped to its own ``max_norms`` (:func:`ksaven.train.parameters.clip_groups`), then the
    step. Returns the gradient norms: ``grad/<group>`` and ``grad/<group>_clipped`` for each group, and
    ``grad/part_<part>`` (before clipping) for each of ``parts``."""
    optimizer.zero_grad(set_to_none=True)
    total.backward()
    if ctx is not None:
        distributed.average_gradients([p for params in groups.values() for p in params], ctx)
    out = {f"grad/part_{name}": grad_norm(params) for name, params in (parts or {}).items()}
    for name, (before, after) in clip_groups(groups, max_norms).items():
        out[f"grad/{name}"], out[f"grad/{name}_clipped"] = before, after
    optimizer.step()
    return out


class GradientLog:
    """The mean over an update's minibatches of what :func:`update_step` returns."""

    def __init__(self):
        self._sums: dict[str, float] = {}
        self._count = 0

    def add(self, norms: dict[str, float]) -> None:
        for name, value in norms.items():
            self._sums[name] = self._sums.get(name, 0.0) + value
        self._count += 1

    def means(self) -> dict[str, float]:
        return {name: total / max(self._count, 1) for name, total in self._sums.items()}
