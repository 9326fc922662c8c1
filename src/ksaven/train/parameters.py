"""The network's parameters as the update treats them: two optimised groups, each clipped on its own, and the
named parts whose gradients and movement the training logs report.

The groups (:func:`parameter_groups`) follow SAVi, which trains its belief predictor with an optimiser of its
own and clips only the actor-critic: ``policy`` is everything but the location predictor, ``locator`` the
predictor. The predictor's loss is an MSE in square metres whose gradient is far larger than PPO's; clipped
together to one norm, the policy's share of the clipped gradient shrinks by that factor and
most of its entries fall below Adam's eps. Clipped apart (:func:`clip_groups`), a change in the location loss's
scale cannot change the policy's update: the predictor's losses reach only the predictor (the policy reads
its estimate detached, ``ksaven.modules.actor_critic``).

The parts (:func:`network_parts`) are what a reader of the logs asks about — the encoders, GEN^v, GEN^b, the
SMT (or the GRU), the heads, the predictor: each one's gradient norm before clipping and how far its parameters
moved in an update (:class:`Movement`).

Examples:
    >>> import torch
    >>> from ksaven.modules.actor_critic import SMTActorCritic
    >>> from ksaven.modules.variants import variant
    >>> net = SMTActorCritic(variant("savi"), d_model=32, heads=4, location_width=4)
    >>> sorted(parameter_groups(net)), sorted(network_parts(net))
    (['locator', 'policy'], ['action_embedding', 'audio_encoder', 'heads', 'locator', 'smt', 'vision_encoder'])
"""

from __future__ import annotations

import math

import torch
from torch import nn

#: The optimised groups, in the optimiser's order (a checkpoint's optimiser state loads into the same slots).
GROUPS = ("policy", "locator")


def _trainable(*modules: nn.Module | None) -> list[nn.Parameter]:
    return [p for m in modules if m is not None for p in m.parameters() if p.requires_grad]


def parameter_groups(net: nn.Module) -> dict[str, list[nn.Parameter]]:
    """``{"policy": [...], "locator": [...]}``: the trainable parameters of ``net``, the location predictor's
    (``net.locator``, absent from the seq2seq baselines: then an empty group) apart from the rest."""
    locator = _trainable(*net.named_parts().get("locator", ()))
    ids = {id(p) for p in locator}
    return {"policy": [p for p in net.parameters() if p.requires_grad and id(p) not in ids], "locator": locator}


def network_parts(net: nn.Module) -> dict[str, list[nn.Parameter]]:
    """The named parts of a network (its ``named_parts()``: ``SMTActorCritic``, ``Seq2SeqActorCritic``), trainable
    parameters only; a part with none, e.g. stage 2's frozen encoders, is left out."""
    parts = {name: _trainable(*modules) for name, modules in net.named_parts().items()}
    return {name: params for name, params in parts.items() if params}


def _grad_norm(params: list[nn.Parameter]) -> torch.Tensor:
    grads = [p.grad for p in params if p.grad is not None]
    return torch.nn.utils.get_total_norm(grads) if grads else torch.zeros(())


def grad_norm(params: list[nn.Parameter]) -> float:
    """The 2-norm of the gradients of ``params`` (those without a gradient count as zero)."""
    return _grad_norm(params).item()


def clip_groups(groups: dict[str, list[nn.Parameter]], max_norms: dict[str, float]) -> dict[str, tuple[float, float]]:
    """Clip each group's gradient to its own norm (``max_norms[name]``; 0 or absent: not clipped); returns
    ``{name: (norm before, norm after)}``."""
    out = {}
    for name, params in groups.items():
        if not params:
            continue
        limit = max_norms.get(name, 0.0)
        norm = _grad_norm(params)
        before = norm.item()
        if limit:
            torch.nn.utils.clip_grads_with_norm_([p for p in params if p.grad is not None], limit, norm)
        after = min(before, limit) if limit and math.isfinite(before) else before
        out[name] = (before, after)
    return out


class Movement:
    """How far each part's parameters moved between :meth:`start` and :meth:`measure`: the 2-norm of the
    change, and that over the part's norm (the relative step)."""

    def __init__(self, parts: dict[str, list[nn.Parameter]]):
        self.parts = parts
        self._before: dict[str, torch.Tensor] = {}

    @staticmethod
    def _flat(params: list[nn.Parameter]) -> torch.Tensor:
        return torch.cat([p.detach().reshape(-1) for p in params]).float()

    def start(self) -> None:
        self._before = {name: self._flat(params).clone() for name, params in self.parts.items()}

    def measure(self) -> dict[str, tuple[float, float]]:
        """``{part: (|Δθ|, |Δθ| / |θ|)}`` since :meth:`start`."""
        out = {}
        for name, before in self._before.items():
            now = self._flat(self.parts[name])
            step = (now - before).norm().item()
            out[name] = (step, step / max(before.norm().item(), 1e-12))
        return out
