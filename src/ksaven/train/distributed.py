"""DD-PPO-style data-parallel training over ``torch.distributed``.

    torchrun --standalone --nproc-per-node 2 recipes/stage1.py ppo.total_frames=100000

Each rank (process) builds its own envs with its own seed (``seed + rank``) and collects its own experience;
after each backward the gradients are averaged over the ranks, so every rank takes the same optimiser step
from the same weights (rank 0's, broadcast at the start) and the weights stay identical (checked at every
checkpoint). Rank 0 logs, evaluates, shows the progress bar and writes checkpoints, which hold every rank's
collection state. Frame counts are global: an update is ``frames_per_batch`` frames from each rank.
Backend: ``gloo`` on CPU, ``nccl`` on CUDA. DD-PPO's straggler pre-emption is not implemented.

Gradients are averaged by hand (one all-reduce over the flattened gradients, what
``DistributedDataParallel``'s reducer computes) rather than through a DDP wrapper: the network is called
through TorchRL modules during collection, GAE and the loss, and a DDP wrapper expects each forward with
gradients to be paired with one backward through it.

Without torchrun (no ``WORLD_SIZE`` > 1 in the environment) nothing here does anything.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable

import torch
import torch.distributed as dist


@dataclasses.dataclass(frozen=True)
class Context:
    rank: int = 0
    world_size: int = 1

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def main(self) -> bool:
        return self.rank == 0


def setup(device: str = "cpu") -> Context:
    """Join the process group torchrun describes (``RANK``, ``WORLD_SIZE``, ``MASTER_ADDR``...), once; a
    single-process context when there is none."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    if world_size <= 1:
        return Context()
    if not dist.is_initialized():
        backend = "nccl" if str(device).startswith("cuda") else "gloo"
        dist.init_process_group(backend)
    return Context(dist.get_rank(), dist.get_world_size())


def broadcast_parameters(module: torch.nn.Module, ctx: Context) -> None:
    """Every rank takes rank 0's parameters and buffers."""
    if not ctx.enabled:
        return
    with torch.no_grad():
        for tensor in [*module.parameters(), *module.buffers()]:
            dist.broadcast(tensor.data, src=0)


def average_gradients(parameters: Iterable[torch.nn.Parameter], ctx: Context) -> None:
    """Replace each gradient by its mean over the ranks (one all-reduce of the flattened gradients)."""
    if not ctx.enabled:
        return
    params = [p for p in parameters if p.requires_grad]
    grads = [p.grad if p.grad is not None else torch.zeros_like(p) for p in params]
    flat = torch.cat([g.reshape(-1) for g in grads])
    dist.all_reduce(flat)
    flat /= ctx.world_size
    offset = 0
    for p, g in zip(params, grads):
        n = g.numel()
        p.grad = flat[offset : offset + n].view_as(p).clone()
        offset += n


def any_rank(flag: bool, ctx: Context) -> bool:
    """True on every rank when ``flag`` is true on any (a stop request, a non-finite loss)."""
    if not ctx.enabled:
        return flag
    value = torch.tensor([1.0 if flag else 0.0])
    dist.all_reduce(value, op=dist.ReduceOp.MAX)
    return bool(value.item())


def gather(obj, ctx: Context) -> list | None:
    """Every rank's ``obj`` as a list on rank 0 (None elsewhere); ``[obj]`` without distribution."""
    if not ctx.enabled:
        return [obj]
    out = [None] * ctx.world_size if ctx.main else None
    dist.gather_object(obj, out, dst=0)
    return out


def check_in_sync(module: torch.nn.Module, ctx: Context) -> None:
    """Raise if the ranks' weights have drifted apart (they must be identical after every step)."""
    if not ctx.enabled:
        return
    with torch.no_grad():
        checksum = torch.stack([p.double().sum() for p in module.parameters()]).sum().reshape(1)
    low, high = checksum.clone(), checksum.clone()
    dist.all_reduce(low, op=dist.ReduceOp.MIN)
    dist.all_reduce(high, op=dist.ReduceOp.MAX)
    if low.item() != high.item():
        raise RuntimeError(
            f"the ranks' weights differ (checksums {low.item()} to {high.item()}); "
            "gradients were not averaged the same way on every rank"
        )
