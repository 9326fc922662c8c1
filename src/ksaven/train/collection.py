"""The collector of a PPO run and its state: TorchRL's ``Collector`` in the training process, or a
``MultiSyncCollector`` of worker processes (``ppo.collector_workers``), each built over ``make_env``; the
curriculum's cap on where the training episodes start (applied before the first reset, and in every worker);
and the collection state (:func:`collection_state`) with which a resumed run collects as the uninterrupted one
would have.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs.transforms import Compose

from ksaven.checkpoints import from_checkpoint_data, to_checkpoint_data
from ksaven.transforms import ClassifierScores


def make_collector(
    make_env, policy, *, workers: int, seed: int, rank: int, seeded: bool, cap, curriculum: bool, **common
):
    """The run's collector over envs from ``make_env()`` running ``policy``, its episodes started under ``cap``
    (:func:`limit_starts`) from the first. ``common``: the collector's own arguments (frames per batch, total
    frames, devices). One process (``workers`` 1): the env is seeded ``seed + rank`` when ``seeded`` (under
    torchrun, each rank its own episode stream). Worker processes run the policy on one thread each, every
    worker with its own episode stream (TorchRL chains the seeds from worker to worker)."""
    if workers == 1:
        env = make_env()
        if seeded:
            env.set_seed(seed + rank)
        _limit_env(env, cap, curriculum)  # before the collector's first reset
        return Collector(env, policy, **common)
    collector = MultiSyncCollector(
        [make_env] * workers,
        policy,
        cat_results=0,
        use_buffers=True,
        num_threads=torch.get_num_threads(),
        num_sub_threads=1,
        **common,
    )
    limit_starts(collector, cap, curriculum)
    collector.set_seed(seed + rank)  # this resets the envs, so the first episodes are drawn under the cap
    return collector


def limit_starts(collector, cap: float | None, curriculum: bool) -> None:
    """Cap how far from the goal the episodes that start from now on may start (``None``: no cap), in the
    collector's env or in every worker's."""
    if isinstance(collector, MultiSyncCollector):
        if curriculum:
            on_workers(collector, "env.base_env.limit_start_distance", cap)
    else:
        _limit_env(collector.env, cap, curriculum)


def _limit_env(env, cap: float | None, curriculum: bool) -> None:
    base = _base_env(env)
    # a restored env may be capped even when this run has no curriculum
    if curriculum or getattr(base, "max_start_distance", None) is not None:
        base.limit_start_distance(cap)


def _base_env(env):
    """The env under ``env``'s transforms (the one with ``snapshot``/``restore`` and ``limit_start_distance``)."""
    return getattr(env, "base_env", env)


def collection_state(collector) -> dict:
    """What resuming needs to collect exactly as the uninterrupted run would have: the env's snapshot (episodes,
    positions, generators), the collector's carried tensordict (the last observation and the policy's state:
    beliefs, memory), the classifiers' score caches, and torch's RNG (actions are sampled from it, minibatches
    shuffled by it).

    The carried tensordict is the collector's ``_carrier``: TorchRL 0.14 keeps the state between batches
    there and has no public way to set it (``Collector.state_dict`` holds the transforms' parameters and the
    counters, not the episode in progress); a test resumes a run and compares it with the uninterrupted one.
    With several collector workers (``ppo.collector_workers``) the envs live in other processes and only the
    worker count is kept: a resumed run restarts their episodes.
    """
    if not hasattr(collector, "_carrier"):  # a MultiSyncCollector
        return {"workers": collector.num_workers}
    state = {
        "env": to_checkpoint_data(_base_env(collector.env).snapshot()),
        "carrier": collector._carrier.to_dict(),
        "torch_rng": torch.get_rng_state(),
        "score_caches": [t.cache_state() for t in _score_caches(collector.env)],
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():  # a policy on a GPU samples from its generator
        state["cuda_rng"] = torch.cuda.get_rng_state()
    return state


def _score_caches(env) -> list:
    """The ``ClassifierScores`` transforms of ``env``'s pipeline, in order (their caches are collection state)."""
    transform = getattr(env, "transform", None)
    parts = list(transform) if isinstance(transform, Compose) else [transform]
    return [t for t in parts if isinstance(t, ClassifierScores)]


def restore_collection(collector, state: dict) -> None:
    """Put ``collector`` (just built over a fresh env of the same configuration) back where
    :func:`collection_state` found its predecessor."""
    _base_env(collector.env).restore(from_checkpoint_data(state["env"]))
    carrier = collector._carrier
    saved = TensorDict(state["carrier"], batch_size=carrier.batch_size, device=carrier.device)
    missing = set(carrier.keys(True, True)) - set(saved.keys(True, True))  # (it also holds the last step's outputs)
    if missing:
        raise ValueError(
            f"the checkpoint's collector state lacks {sorted(map(str, missing))}, which this run's env "
            "and policy carry; resume with the config that wrote it"
        )
    carrier.update(saved)
    caches = _score_caches(collector.env)
    for transform, cache in zip(caches, state.get("score_caches", [])):
        transform.load_cache_state(cache)
    torch.set_rng_state(state["torch_rng"])
    if "cuda_rng" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state(state["cuda_rng"])


def check_workers(workers) -> int:
    """``ppo.collector_workers`` as a positive int, or a ValueError naming it."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(
            f"ppo.collector_workers={workers!r}; expected a whole number >= 1 (1: collect in the training process)"
        )
    return workers


def on_workers(collector, path: str, *args) -> list:
    """Call ``path`` (e.g. ``"env.base_env.limit_start_distance"``, resolved on each worker's inner
    ``Collector``) with ``args`` in every worker process of a ``MultiSyncCollector``, between batches; returns
    their results in worker order. TorchRL 0.14 sends such calls itself (its ``"cascade_execute"`` message,
    answered by every worker's loop) but offers no public method that reaches all workers, so this sends it."""
    for pipe in collector.pipes:
        pipe.send(((path, args, {}), "cascade_execute"))
    results = []
    for index, pipe in enumerate(collector.pipes):
        result, message = collector._recv_and_check(pipe, worker_idx=index)
        if message != "cascade_execute":
            raise RuntimeError(f"collector worker {index} answered {message!r} to {path}")
        if isinstance(result, Exception):
            raise RuntimeError(f"collector worker {index} failed in {path}: {result!r}") from result
        results.append(result)
    return results
