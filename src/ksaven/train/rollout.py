"""What the PPO update reads of a collected rollout: the values GAE needs, taken from the collecting pass
(:func:`collected_values`), and the frames the epochs keep, the stage-2 memory rebuilt from one entry a step.

A collected batch ``[N envs, T steps]`` holds each observation twice (the root and ``"next"``) and, in stage 2,
the whole scene memory ``[S, E]`` each step read: at the paper's S = 150 that is 80 KB a frame in float16,
twice, although consecutive memories differ by one entry. Once GAE has read the ``"next"`` half (the critic's
value of the next observation), the losses read only root keys, so :func:`compact_rollout` keeps:

* the root keys, minus the memory: ``[N * T]`` frames, what minibatches index;
* the memory as one window per env, ``[N, S + T, E]``: the S entries the rollout's first step read (the
  previous rollout's last entries), then the entry each step wrote (the newest slot of its next memory).
  Frame ``(n, t)`` read ``window[n, t : t + S]`` (:func:`memory_at`).

The per-frame ``memory_mask`` is kept as collected: it marks the slots that belong to the frame's episode.
Slots it masks hold, in the window, entries of the episode before, where the collected memory held zeros
(it is cleared at an episode's start); attention gives masked slots weight exactly 0, so the actor's outputs
are the collected ones (``tests/train/test_rollout.py`` recomputes the stored log-probs from the window).

Written here because TorchRL's ``CatFrames`` rebuilds stacks from stored frames but pads across episode
boundaries instead of reading the policy's own mask, and recomputing entries would rerun the frozen encoders.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from ksaven import keys


def memory_window(memory: torch.Tensor, next_memory: torch.Tensor) -> torch.Tensor:
    """``[N, S + T, E]``: the first step's memory [N, S, E], then each step's newest entry.

    Args:
        memory: the memory each step read, ``[N, T, S, E]``.
        next_memory: the memory each step wrote, ``[N, T, S, E]`` (its last slot is that step's entry).

    Examples:
        >>> entries = torch.arange(6.0).reshape(1, 6, 1)  # one env, an entry a step
        >>> read = torch.stack([entries[:, t : t + 3] for t in range(3)], 1)  # [1, 3 steps, 3 slots, 1]
        >>> memory_window(read, torch.stack([entries[:, t + 1 : t + 4] for t in range(3)], 1)).flatten().tolist()
        [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    """
    if memory.shape != next_memory.shape or memory.ndim != 4:
        raise ValueError(
            f"memory {list(memory.shape)} and next memory {list(next_memory.shape)} must both be [N, T, S, E]"
        )
    return torch.cat([memory[:, 0], next_memory[:, :, -1]], dim=1)


def memory_at(window: torch.Tensor, index: torch.Tensor, steps: int) -> torch.Tensor:
    """The memory ``[B, S, E]`` that frames ``index`` (positions in the flattened ``[N * T]`` rollout) read.

    Args:
        window: ``[N, S + T, E]`` from :func:`memory_window`.
        index: int64 ``[B]``, ``n * T + t``.
        steps: T, the rollout's length.
    """
    slots = window.shape[1] - steps
    index = index.to(window.device)  # minibatch indices are drawn on the CPU; the rollout may be on a GPU
    n, t = index.div(steps, rounding_mode="floor"), index.remainder(steps)
    return window[n.unsqueeze(-1), t.unsqueeze(-1) + torch.arange(slots, device=window.device)]


def compact_rollout(batch: TensorDictBase) -> tuple[TensorDictBase, torch.Tensor | None]:
    """What the PPO epochs read of ``batch`` ``[N, T]`` after GAE: the root keys as ``[N * T]`` frames, without
    the memory, and the stage-2 memory window ``[N, S + T, E]`` (None without a memory)."""
    window = None
    if keys.MEMORY in batch.keys():
        window = memory_window(batch[keys.MEMORY], batch[keys.NEXT, keys.MEMORY])
    return batch.exclude(keys.NEXT, keys.MEMORY).reshape(-1), window


def minibatch(frames: TensorDictBase, window: torch.Tensor | None, index: torch.Tensor, steps: int) -> TensorDictBase:
    """Frames ``index`` of a :func:`compact_rollout`, with the memory they read when there is one."""
    out = frames[index].clone()
    if window is not None:
        out.set(keys.MEMORY, memory_at(window, index, steps))
    return out


def collected_values(batch: TensorDictBase, critic) -> TensorDictBase:
    """Write the ``state_value`` and ``("next", "state_value")`` GAE reads, from the values the collecting
    policy already computed (``value_estimate``, the same network's value head on the same inputs).

    The next observation of step ``t`` is the root of step ``t + 1`` (observation and carried state) wherever
    no episode ended at ``t``, so its value is the next step's; ``critic`` runs only on the next observations
    of the rollout's last step and of the steps where an episode ended (its terminal observation, whose value
    GAE needs when the episode was truncated). This replaces GAE's two passes of the critic over the whole
    rollout (root and "next") with one over a few frames; ``tests/train/test_rollout.py`` checks every value
    equals the critic's on that observation.

    It also keeps the next step's own state: ``GAE`` with a value network marks the next observation of an
    episode's first step as a start too (``next is_init |= is_init``, so that an RNN run over the sequence
    separates trajectories), which for this network, whose state comes with each frame, would clear the
    memory and the belief the next step actually reads.
    """
    value = batch[keys.VALUE_ESTIMATE]
    ended = batch[keys.NEXT, keys.DONE].reshape(batch.shape).clone()
    ended[..., -1] = True
    next_value = torch.cat([value[:, 1:], torch.zeros_like(value[:, :1])], dim=1)
    with torch.no_grad():
        terminal = critic(batch[keys.NEXT][ended].clone())
    next_value[ended] = terminal[keys.STATE_VALUE].to(next_value.dtype)
    batch.set(keys.STATE_VALUE, value)
    batch.set((keys.NEXT, keys.STATE_VALUE), next_value)
    return batch
