"""PPO for the SMT agents with TorchRL: a collector, GAE, ``ClipPPOLoss`` plus the location predictor's losses.

Each update collects ``frames_per_batch`` frames with TorchRL's ``Collector`` (the policy in inference mode,
its state carried by primers; with ``collector_workers`` W > 1, a ``MultiSyncCollector`` of W processes, each
stepping its own batched env of one W-th of the slots on one thread, the batches concatenated), computes
advantages with ``GAE`` (from the values the collecting pass computed,
:func:`ksaven.train.rollout.collected_values`), keeps what the losses read
(:func:`ksaven.train.rollout.compact_rollout`: the root keys, and the stage-2 memory as one entry a step), and
runs ``epochs`` passes of ``minibatches`` shuffled minibatches of frames through

    ClipPPOLoss (clip 0.2, value 0.5, entropy 0.05; SAVi's settings; one pass of the shared network, see
                 SharedNetworkPPOLoss)
    + location_coef * MSE(f_loc(spectrogram) location, goal_rel) on the frames whose sound is on
    + drr_coef * MSE(f_loc(spectrogram) DRR, drr) on every frame (the variants with a DRR head)

with one Adam over two groups (:mod:`ksaven.train.parameters`): the policy at ``lr`` 2.5e-4, eps 1e-5, its
gradient clipped to ``max_grad_norm``, and the location predictor at ``location_lr`` 1e-3, clipped on its own to
``location_max_grad_norm`` (SAVi trains it with an optimiser of its own), so the predictor's loss never scales the
policy's step. Each update logs each group's gradient norm before and after clipping (``grad/``) and how far each
part of the network moved (``move/``). The privileged ``goal_rel``, ``sound_on`` and ``drr`` are read by the
losses only; the policy's inputs are :func:`ksaven.train.policy.input_keys`. A NaN or infinite loss stops the
run with the last good checkpoint kept and names the loss. Logs (TorchRL's CSV or TensorBoard logger) go under
``train/`` and ``time/``; ``last.pt`` holds the weights, the optimiser, the frame count and the config.

Every ``eval_every`` updates (and at the end) an evaluation on a fixed episode set is logged under ``eval/``.
A ``curriculum`` caps how far from the goal the training episodes start early in the run
(:mod:`ksaven.train.curriculum`; the cap in force is logged as ``train/max_start_distance``).

``last.pt`` is written every ``checkpoint_every`` updates, at the end, and when SIGTERM (or a first Ctrl-C)
stops the run after the update in progress. Besides the weights, the optimiser, the frame count and the
config it holds the collection state (:func:`collection_state`): ``resume=True`` continues from it as the
uninterrupted run would have, losing at most the updates since the last checkpoint. With collector workers
the envs live in the workers' processes and their episodes in progress are not saved: a resumed run restarts
them (and warns), so it is not the uninterrupted run exactly.

``device`` places the network, the rollouts, GAE and the update (``cpu`` or ``cuda``); the env and its
transforms step on the CPU and the collector moves their outputs to the policy.

Stage 1 (memory S = 1) and stage 2 (``memory_size`` S, ``ksaven.train.stage2``) of the SMT agents, and the
whole of training for the seq2seq baselines. Under ``torchrun`` the run is data parallel, DD-PPO style
(:mod:`ksaven.train.distributed`).
"""

from __future__ import annotations

import dataclasses
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs.transforms import Compose
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from ksaven import keys
from ksaven.checkpoints import from_checkpoint_data, load_checkpoint, save_checkpoint, to_checkpoint_data
from ksaven.pretrain.loop import make_logger
from ksaven.run_directory import check_resumed_config, claim_run_directory, follows_checkpoint, trim_logs
from ksaven.train import distributed
from ksaven.train.curriculum import check_curriculum, start_distance_limit
from ksaven.train.parameters import Movement, clip_groups, grad_norm, network_parts, parameter_groups
from ksaven.train.policy import make_actor_critic
from ksaven.train.rollout import collected_values, compact_rollout, minibatch
from ksaven.transforms import ClassifierScores


@dataclasses.dataclass
class PPOConfig:
    """PPO settings (SAVi's defaults where it has them)."""

    total_frames: int = 20_000
    frames_per_batch: int = 1600  # rollout length x envs (100 steps x 16 envs; SAVi: 150 steps)
    epochs: int = 2
    minibatches: int = 2
    clip_epsilon: float = 0.2
    value_coef: float = 0.5
    entropy_coef: float = 0.05
    lr: float = 2.5e-4
    eps: float = 1e-5
    max_grad_norm: float = 0.2  # the policy's gradient (SAVi's); the location predictor's is clipped apart
    gamma: float = 0.99
    lmbda: float = 0.95
    location_coef: float = 1.0
    drr_coef: float = 1.0
    location_lr: float = 1e-3
    #: the location predictor's own clip (0: none); its MSE gradient is far larger than the policy's
    location_max_grad_norm: float = 1.0
    checkpoint_every: int = 10  # updates between checkpoints (and one at the end)
    eval_every: int = 10  # updates between evaluations on the val split (and one at the end); 0: none
    eval_episodes: int = 16  # val episodes each evaluation runs
    seed: int = 0
    logger: str = "csv"
    #: [until, max_geodesic] pairs: until that fraction of total_frames, training episodes start at most
    #: max_geodesic metres from the goal (ksaven.train.curriculum); empty: the paper's starts throughout
    curriculum: list[list[float]] = dataclasses.field(default_factory=list)
    device: str = "cpu"  # where the network trains: cpu, or cuda (under torchrun, each rank its LOCAL_RANK's GPU)
    #: processes that collect (TorchRL's MultiSyncCollector, one batched env of num_envs / workers slots each,
    #: one torch thread each); 1: TorchRL's Collector in the training process
    collector_workers: int = 1


def training_device(name: str) -> torch.device:
    """``ppo.device`` as a torch device: ``cpu``, or ``cuda`` / ``cuda:<i>`` (``cuda`` under torchrun is the GPU of the
    rank's ``LOCAL_RANK``, made the current device). The env always steps on the CPU (its physics are numpy)."""
    try:
        device = torch.device(name)
    except RuntimeError:
        device = None
    if device is None or device.type not in ("cpu", "cuda"):
        raise ValueError(f"ppo.device={name!r}; expected cpu, cuda or cuda:<index>")
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(
                f"ppo.device={name} but torch sees no CUDA device here (torch.cuda.is_available() is "
                "False); train with ppo.device=cpu"
            )
        if device.index is None:
            device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
        torch.cuda.set_device(device)
    return device


class LossNotFinite(RuntimeError):
    """A loss became NaN or infinite; the last good checkpoint is kept."""


def auxiliary_losses(net, batch) -> dict[str, torch.Tensor]:
    """The location predictor's losses on ``batch`` (holding the actor pass's ``location_estimate`` and
    ``drr_estimate``): location and DRR MSE on the frames the predictor heard (sounding and not silent: it
    runs on no others, ``LocationPredictor.sounding``); none for the seq2seq baselines, which have no
    location predictor."""
    if not hasattr(net, "locator"):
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


def rollout_record(batch) -> dict[str, float]:
    """The training scalars read from a collected batch: mean reward, and the success and SPL of the episodes
    that ended in it."""
    done = batch[keys.NEXT, keys.DONE].reshape(-1)
    record = {"train/reward": batch[keys.NEXT, keys.REWARD].mean().item()}
    if done.any():
        record["train/success"] = batch[keys.NEXT, keys.METRICS, keys.SUCCESS].reshape(-1)[done].float().mean().item()
        record["train/spl"] = batch[keys.NEXT, keys.METRICS, keys.SPL].reshape(-1)[done].float().mean().item()
    return record


def train_ppo(
    net,
    make_env,
    config: PPOConfig,
    directory: str | os.PathLike,
    *,
    resume: bool | str = False,
    progress: bool = True,
    run_config: dict | None = None,
    memory_size: int = 1,
    stage: int = 1,
    evaluation: Callable[[torch.nn.Module], dict[str, float]] | None = None,
) -> dict:
    """Train ``net`` (``SMTActorCritic`` or ``Seq2SeqActorCritic``) on envs from ``make_env()`` (see
    :func:`ksaven.train.env.make_agent_env`); ``memory_size`` > 1 is stage 2's scene memory (the env must
    prime it). Parameters with ``requires_grad=False`` (stage 2's frozen parts) are not optimised.
    ``evaluation(net)`` (e.g. :class:`ksaven.evaluate.trained.PeriodicEvaluation`) runs every
    ``config.eval_every`` updates and at the end; its scalars are logged. Returns a summary."""
    directory = Path(directory)
    check_curriculum(config.curriculum)
    workers = check_workers(config.collector_workers)
    device = training_device(config.device)
    ctx = distributed.setup(device.type)
    net.to(device)
    if ctx.main:
        directory.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(config.seed + ctx.rank)
    modules = make_actor_critic(net, memory_size)
    loss_module = SharedNetworkPPOLoss(
        net,
        modules.actor,
        modules.value_readout,
        clip_epsilon=config.clip_epsilon,
        entropy_coeff=config.entropy_coef,
        critic_coeff=config.value_coef,
    )
    gae = GAE(gamma=config.gamma, lmbda=config.lmbda, value_network=None)  # values: collected_values
    groups = parameter_groups(net)
    optimizer = torch.optim.Adam(
        [{"params": groups["policy"], "lr": config.lr}, {"params": groups["locator"], "lr": config.location_lr}],
        eps=config.eps,
    )
    max_norms = {"policy": config.max_grad_norm, "locator": config.location_max_grad_norm}
    parts = network_parts(net)
    movement = Movement(parts)
    frames, updates, state = 0, 0, None
    # the main process checks the folder; the other ranks follow the checkpoint it found
    resuming = claim_run_directory(directory, resume) if ctx.main else follows_checkpoint(directory, resume)
    if resuming:
        state = load_checkpoint(directory / "last.pt", "ppo")
        if (state.get("variant"), state.get("stage", 1)) != (net.spec.name, stage):
            raise ValueError(
                f"{directory / 'last.pt'} is a stage-{state.get('stage', 1)} {state.get('variant')!r} run; "
                f"this is stage {stage} of {net.spec.name!r}: choose another out_dir"
            )
        check_resumed_config(state.get("config"), run_config or dataclasses.asdict(config), directory / "last.pt")
        net.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        frames, updates = state["frames"], state["updates"]
        if ctx.main:
            trim_logs(directory / "logs", frames)  # what was logged after the checkpoint is logged again
    distributed.broadcast_parameters(net, ctx)  # every rank starts from rank 0's weights
    logger = make_logger(config.logger, directory, "logs") if ctx.main else None

    remaining = config.total_frames - frames
    if remaining <= 0:
        return {"frames": frames, "updates": updates}
    per_update = config.frames_per_batch * ctx.world_size  # frames an update trains on, all ranks together
    batches = -(-remaining // per_update)
    # the env steps on the CPU; on a GPU the collector moves its outputs to the policy and stores rollouts there
    devices = {} if device.type == "cpu" else dict(env_device="cpu", policy_device=device, storing_device=device)
    common = dict(
        frames_per_batch=config.frames_per_batch,
        total_frames=batches * config.frames_per_batch,
        auto_register_policy_transforms=False,
        **devices,
    )

    def limit_starts() -> float | None:  # the curriculum's cap on the episodes that start from now on
        cap = start_distance_limit(config.curriculum, frames, config.total_frames)
        cap_starts(cap)  # the branch below defines how the cap reaches the envs
        return cap

    if workers == 1:
        env = make_env()
        if ctx.enabled:
            env.set_seed(config.seed + ctx.rank)  # each rank its own episode stream

        def cap_starts(cap: float | None) -> None:
            base = _base_env(env)
            # a restored env may be capped even when this run has no curriculum
            if config.curriculum or getattr(base, "max_start_distance", None) is not None:
                base.limit_start_distance(cap)

        cap = limit_starts()  # before the collector's first reset
        collector = Collector(env, modules.policy, **common)
    else:  # each worker process builds its own env from make_env and runs the policy on one thread
        collector = MultiSyncCollector(
            [make_env] * workers,
            modules.policy,
            cat_results=0,
            use_buffers=True,
            num_threads=torch.get_num_threads(),
            num_sub_threads=1,
            **common,
        )

        def cap_starts(cap: float | None) -> None:
            if config.curriculum:
                on_workers(collector, "env.base_env.limit_start_distance", cap)

        cap = limit_starts()
        # each worker its own episode stream (TorchRL chains the seeds from worker to worker); this resets the
        # envs, so the first episodes are drawn under the cap
        collector.set_seed(config.seed + ctx.rank)

    collection = (state or {}).get("collection") if resume else None
    if collection is not None:
        ranks = collection.get("ranks", [collection])
        unsaved = "ppo.collector_workers > 1, whose episodes in progress are not saved"
        if len(ranks) != ctx.world_size:
            why = f"was written by {len(ranks)} ranks, this run has {ctx.world_size}"
        elif workers > 1:
            why = f"is resumed with {unsaved}"
        elif "env" not in ranks[ctx.rank]:
            why = f"was written with {unsaved}"
        else:
            why = None
            restore_collection(collector, ranks[ctx.rank])
            cap = limit_starts()  # this config's curriculum, whatever the snapshot's was
        if why and ctx.main:
            warnings.warn(
                f"{directory / 'last.pt'} {why}: weights, optimiser and frame count resume, episodes start afresh",
                stacklevel=2,
            )

    def checkpoint():
        distributed.check_in_sync(net, ctx)
        states = distributed.gather(collection_state(collector), ctx)
        if ctx.main:
            save_checkpoint(
                directory / "last.pt",
                {
                    "model": net.state_dict(),
                    "optimizer": optimizer.state_dict(),
                    "frames": frames,
                    "updates": updates,
                    "variant": net.spec.name,
                    "stage": stage,
                    "world_size": ctx.world_size,
                    "collection": states[0] if len(states) == 1 else {"ranks": states},
                    "config": run_config or dataclasses.asdict(config),
                },
                "ppo",
            )

    bar = tqdm(total=config.total_frames, initial=frames, unit="frame", desc="ppo", disable=not (progress and ctx.main))
    started, start_frames, summary, last_eval, eval_s = time.perf_counter(), frames, {}, updates, 0.0
    stop = _StopRequest()
    weights = {"loss_location": config.location_coef, "loss_drr": config.drr_coef}
    try:
        collect_from = time.perf_counter()
        for batch in collector:
            t0 = time.perf_counter()
            with torch.no_grad():
                gae(collected_values(batch, modules.critic))
            t_gae = time.perf_counter()
            record = rollout_record(batch)
            steps = batch.shape[-1]
            frames_kept, window = compact_rollout(batch)  # what the epochs read: no "next", one memory entry a step
            del batch
            size = max(1, len(frames_kept) // config.minibatches)
            movement.start()
            gradients = GradientLog()
            for _ in range(config.epochs):
                for index in torch.randperm(len(frames_kept)).split(size):
                    losses = dict(loss_module(minibatch(frames_kept, window, index, steps)))
                    total = sum(weights.get(k, 1.0) * v for k, v in losses.items() if k.startswith("loss_"))
                    bad = [k for k, v in losses.items() if k.startswith("loss_") and not torch.isfinite(v)]
                    if distributed.any_rank(bool(bad), ctx):
                        raise LossNotFinite(
                            f"{', '.join(bad) or 'a loss on another rank'} not finite at update "
                            f"{updates}; {directory / 'last.pt'} holds the last good weights"
                        )
                    gradients.add(update_step(total, optimizer, groups, max_norms, parts, ctx))
                    for name, value in losses.items():
                        if value.ndim == 0:
                            record[f"train/{name}"] = value.item()
            record.update(gradients.means())
            for name, (step, relative) in movement.measure().items():
                record[f"move/{name}"], record[f"move/{name}_relative"] = step, relative
            frames += per_update
            updates += 1
            collector.update_policy_weights_()
            if cap is not None:
                record["train/max_start_distance"] = cap  # the cap on the episodes this batch started
            cap = limit_starts()
            record["time/collect_s"] = t0 - collect_from  # env, transforms and policy inference
            record["time/gae_s"] = t_gae - t0
            record["time/update_s"] = time.perf_counter() - t_gae  # the PPO epochs
            training_s = time.perf_counter() - started - eval_s
            record["time/frames_per_s"] = (frames - start_frames) / max(training_s, 1e-9)  # evaluations left out
            if ctx.main and evaluation is not None and config.eval_every and updates % config.eval_every == 0:
                record.update(_evaluate(evaluation, net, bar))
                eval_s += record["time/eval_s"]
                last_eval = updates
            if logger is not None:
                for name, value in record.items():
                    logger.log_scalar(name, value, step=frames)
            summary = record
            bar.update(per_update)
            stopping = distributed.any_rank(stop.requested is not None, ctx)  # the ranks stop together
            if updates % config.checkpoint_every == 0 or stopping:
                checkpoint()
            if stopping:
                stop.requested = stop.requested or "SIGTERM on another rank"
                bar.write(
                    f"{stop.requested}: stopped after update {updates} ({frames} frames); "
                    f"{directory / 'last.pt'} holds the run, --resume continues it"
                )
                break
            collect_from = time.perf_counter()
        else:
            checkpoint()  # at the end (while the collector still holds its state)
    finally:
        stop.restore()
        collector.shutdown()
        bar.close()
    if stop.requested:
        return {"frames": frames, "updates": updates, "interrupted": stop.requested, **summary}
    if ctx.main and evaluation is not None and last_eval != updates:
        final = _evaluate(evaluation, net, None)
        if logger is not None:
            for name, value in final.items():
                logger.log_scalar(name, value, step=frames)
        summary.update(final)
    return {"frames": frames, "updates": updates, **summary}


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


class _StopRequest:
    """SIGTERM (a scheduler's pre-emption) or a first Ctrl-C asks the run to stop after the update in progress,
    with a checkpoint; a second Ctrl-C interrupts at once. Installed only in the main thread."""

    def __init__(self):
        self.requested: str | None = None
        self._previous = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGINT):
                self._previous[sig] = signal.signal(sig, self._handle)

    def _handle(self, signum, frame):
        self.requested = signal.Signals(signum).name
        if signum == signal.SIGINT:  # the next Ctrl-C is the usual KeyboardInterrupt
            signal.signal(signal.SIGINT, self._previous.get(signal.SIGINT, signal.default_int_handler))

    def restore(self):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}


def _evaluate(evaluation, net, bar) -> dict[str, float]:
    t0 = time.perf_counter()
    if bar is not None:
        bar.set_postfix_str("evaluating")
    out = evaluation(net)
    out["time/eval_s"] = time.perf_counter() - t0
    if bar is not None:
        bar.set_postfix({k.removeprefix("eval/"): round(v, 3) for k, v in out.items() if k.startswith("eval/s")})
    return out


def print_summary(summary: dict) -> None:
    """Print a training summary, floats rounded."""
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()})
