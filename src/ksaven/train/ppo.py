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

``device`` places the network, the rollouts, GAE and the update (``cpu`` or ``cuda``). The stage recipes
build their envs with the same device (``make_agent_env(device=...)``): the task steps on the CPU, its
outputs move to the device once, and the transforms run there; an env that stays on the CPU has its outputs
moved to the policy by the collector.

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
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from ksaven import keys
from ksaven.checkpoints import load_checkpoint, save_checkpoint
from ksaven.pretrain.loop import make_logger
from ksaven.run_directory import check_resumed_config, claim_run_directory, follows_checkpoint, trim_logs
from ksaven.train import distributed
from ksaven.train.collection import (
    check_workers,
    collection_state,
    limit_starts,
    make_collector,
    restore_collection,
)
from ksaven.train.curriculum import check_curriculum, start_distance_limit
from ksaven.train.parameters import Movement, network_parts, parameter_groups
from ksaven.train.policy import make_actor_critic
from ksaven.train.rollout import collected_values, compact_rollout, minibatch
from ksaven.train.update import GradientLog, LossNotFinite, SharedNetworkPPOLoss, detach_inputs, update_step


@dataclasses.dataclass
class PPOConfig:
    """PPO settings (SAVi's defaults where it has them)."""

    total_frames: int = 20_000
    frames_per_batch: int = 1600  # rollout length x envs (100 steps x 16 envs; SAVi: 150 steps)
    epochs: int = 2
    minibatches: int = 2
    clip_epsilon: float = 0.2
    value_coef: float = 0.5
    #: True: the value loss trains the critic head alone, on the shared network's state detached (as stage 0's
    #: does); SAVi's (False) trains the whole network with it
    value_detached: bool = False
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
    run = PPORun(net, config, directory, run_config=run_config, memory_size=memory_size, stage=stage)
    state = run.resume(resume)
    if run.frames >= config.total_frames:
        return {"frames": run.frames, "updates": run.updates}
    run.setup_collector(make_env)
    if resume and state is not None:
        run.restore_collection(state.get("collection"))
    return run.train(progress, evaluation)


class PPORun:
    r"""A PPO run in named steps: set up (device, seed, actor-critic, loss, optimiser), :meth:`resume`,
    :meth:`setup_collector`, :meth:`restore_collection`, then :meth:`train`, whose loop collects a batch,
    :meth:`update`\ s on it, logs and checkpoints (:meth:`checkpoint`)."""

    def __init__(self, net, config: PPOConfig, directory, *, run_config=None, memory_size: int = 1, stage: int = 1):
        self.net, self.config, self.directory, self.stage = net, config, Path(directory), stage
        self.run_config = run_config or dataclasses.asdict(config)
        # device and ranks
        check_curriculum(config.curriculum)
        self.workers = check_workers(config.collector_workers)
        self.device = training_device(config.device)
        self.ctx = distributed.setup(self.device.type)
        net.to(self.device)
        if self.ctx.main:
            self.directory.mkdir(parents=True, exist_ok=True)
        torch.manual_seed(config.seed + self.ctx.rank)
        # the algorithm: the actor-critic, PPO's loss with the locator's, GAE, one Adam over two clipped groups
        self.modules = make_actor_critic(net, memory_size)
        if config.value_detached:
            net.critic.register_forward_pre_hook(detach_inputs)
        self.loss = SharedNetworkPPOLoss(
            net,
            self.modules.actor,
            self.modules.value_readout,
            clip_epsilon=config.clip_epsilon,
            entropy_coeff=config.entropy_coef,
            critic_coeff=config.value_coef,
        )
        self.gae = GAE(gamma=config.gamma, lmbda=config.lmbda, value_network=None)  # values: collected_values
        self.groups = parameter_groups(net)
        self.optimizer = torch.optim.Adam(
            [
                {"params": self.groups["policy"], "lr": config.lr},
                {"params": self.groups["locator"], "lr": config.location_lr},
            ],
            eps=config.eps,
        )
        self.max_norms = {"policy": config.max_grad_norm, "locator": config.location_max_grad_norm}
        self.weights = {"loss_location": config.location_coef, "loss_drr": config.drr_coef}
        self.parts = network_parts(net)
        self.frames = self.updates = 0
        self.per_update = config.frames_per_batch * self.ctx.world_size  # frames an update trains on, all ranks
        self.collector = None
        self.cap: float | None = None

    def resume(self, resume: bool | str) -> dict | None:
        """Claim the run folder; when resuming, load weights, optimiser and counters from ``last.pt`` and return
        its state (the main process checks the folder; the other ranks follow the checkpoint it found). Every
        rank then starts from rank 0's weights, and the logger opens (trimmed to the checkpoint's frames)."""
        directory, state = self.directory, None
        if claim_run_directory(directory, resume) if self.ctx.main else follows_checkpoint(directory, resume):
            state = load_checkpoint(directory / "last.pt", "ppo")
            net = self.net
            if (state.get("variant"), state.get("stage", 1)) != (net.spec.name, self.stage):
                raise ValueError(
                    f"{directory / 'last.pt'} is a stage-{state.get('stage', 1)} {state.get('variant')!r} run; "
                    f"this is stage {self.stage} of {net.spec.name!r}: choose another out_dir"
                )
            check_resumed_config(state.get("config"), self.run_config, directory / "last.pt")
            net.load_state_dict(state["model"])
            self.optimizer.load_state_dict(state["optimizer"])
            self.frames, self.updates = state["frames"], state["updates"]
            if self.ctx.main:
                trim_logs(directory / "logs", self.frames)  # what was logged after the checkpoint is logged again
        distributed.broadcast_parameters(self.net, self.ctx)
        self.logger = make_logger(self.config.logger, directory, "logs") if self.ctx.main else None
        return state

    def setup_collector(self, make_env) -> None:
        """The collector of the frames left to train, its first episodes under the curriculum's cap."""
        config, device = self.config, self.device
        batches = -(-(config.total_frames - self.frames) // self.per_update)
        # the env steps on the CPU; on a GPU the collector moves its outputs to the policy and stores rollouts there
        devices = (
            {} if device.type == "cpu" else dict(policy_device=device, storing_device=device)
        )  # the env says where it is
        self.cap = start_distance_limit(config.curriculum, self.frames, config.total_frames)
        self.collector = make_collector(
            make_env,
            self.modules.policy,
            workers=self.workers,
            seed=config.seed,
            rank=self.ctx.rank,
            seeded=self.ctx.enabled,
            cap=self.cap,
            curriculum=bool(config.curriculum),
            frames_per_batch=config.frames_per_batch,
            total_frames=batches * config.frames_per_batch,
            auto_register_policy_transforms=False,
            **devices,
        )

    def restore_collection(self, collection: dict | None) -> None:
        """Continue the checkpoint's episodes in progress where they can be (one collector process, the same
        ranks); otherwise warn that they start afresh."""
        if collection is None:
            return
        ranks = collection.get("ranks", [collection])
        unsaved = "ppo.collector_workers > 1, whose episodes in progress are not saved"
        if len(ranks) != self.ctx.world_size:
            why = f"was written by {len(ranks)} ranks, this run has {self.ctx.world_size}"
        elif self.workers > 1:
            why = f"is resumed with {unsaved}"
        elif "env" not in ranks[self.ctx.rank]:
            why = f"was written with {unsaved}"
        else:
            why = None
            restore_collection(self.collector, ranks[self.ctx.rank])
            self._limit_starts()  # this config's curriculum, whatever the snapshot's was
        if why and self.ctx.main:
            warnings.warn(
                f"{self.directory / 'last.pt'} {why}: weights, optimiser and frame count resume, episodes start afresh",
                stacklevel=3,
            )

    def _limit_starts(self) -> None:
        self.cap = start_distance_limit(self.config.curriculum, self.frames, self.config.total_frames)
        limit_starts(self.collector, self.cap, bool(self.config.curriculum))

    def advantages(self, batch) -> None:
        """GAE's advantages and value targets of a collected ``batch``, in place."""
        with torch.no_grad():
            self.gae(collected_values(batch, self.modules.critic))

    def update(self, frames_kept, window, steps: int) -> dict[str, float]:
        """``epochs`` passes of shuffled minibatches of a rollout's frames (:func:`compact_rollout` of a batch
        with its advantages, of ``steps`` steps) through the loss, each an optimiser step; returns the scalars
        to log (losses, gradient norms, how far each part moved)."""
        config, record = self.config, {}
        size = max(1, len(frames_kept) // config.minibatches)
        movement, gradients = Movement(self.parts), GradientLog()
        movement.start()
        for _ in range(config.epochs):
            for index in torch.randperm(len(frames_kept)).split(size):
                losses = dict(self.loss(minibatch(frames_kept, window, index, steps)))
                total = sum(self.weights.get(k, 1.0) * v for k, v in losses.items() if k.startswith("loss_"))
                bad = [k for k, v in losses.items() if k.startswith("loss_") and not torch.isfinite(v)]
                if distributed.any_rank(bool(bad), self.ctx):
                    raise LossNotFinite(
                        f"{', '.join(bad) or 'a loss on another rank'} not finite at update "
                        f"{self.updates}; {self.directory / 'last.pt'} holds the last good weights"
                    )
                gradients.add(update_step(total, self.optimizer, self.groups, self.max_norms, self.parts, self.ctx))
                for name, value in losses.items():
                    if value.ndim == 0:
                        record[f"train/{name}"] = value.item()
        record.update(gradients.means())
        for name, (step, relative) in movement.measure().items():
            record[f"move/{name}"], record[f"move/{name}_relative"] = step, relative
        return record

    def checkpoint(self) -> None:
        """``last.pt``: weights, optimiser, counters, the collection state of every rank and the config."""
        distributed.check_in_sync(self.net, self.ctx)
        states = distributed.gather(collection_state(self.collector), self.ctx)
        if self.ctx.main:
            save_checkpoint(
                self.directory / "last.pt",
                {
                    "model": self.net.state_dict(),
                    "optimizer": self.optimizer.state_dict(),
                    "frames": self.frames,
                    "updates": self.updates,
                    "variant": self.net.spec.name,
                    "stage": self.stage,
                    "world_size": self.ctx.world_size,
                    "collection": states[0] if len(states) == 1 else {"ranks": states},
                    "config": self.run_config,
                },
                "ppo",
            )

    def train(self, progress: bool = True, evaluation=None) -> dict:
        """Collect, update, log and checkpoint until ``total_frames`` (or SIGTERM); returns a summary."""
        config, ctx = self.config, self.ctx
        bar = tqdm(
            total=config.total_frames,
            initial=self.frames,
            unit="frame",
            desc="ppo",
            disable=not (progress and ctx.main),
        )
        started, start_frames, summary, last_eval, eval_s = time.perf_counter(), self.frames, {}, self.updates, 0.0
        stop = _StopRequest()
        try:
            collect_from = time.perf_counter()
            for batch in self.collector:
                t0 = time.perf_counter()
                cap = self.cap  # the cap on the episodes this batch started
                self.advantages(batch)
                t_gae = time.perf_counter()
                record, steps = rollout_record(batch), batch.shape[-1]
                frames_kept, window = compact_rollout(batch)  # what the epochs read: no "next", one memory entry a step
                del batch
                record.update(self.update(frames_kept, window, steps))
                del frames_kept, window
                self.frames += self.per_update
                self.updates += 1
                self.collector.update_policy_weights_()
                if cap is not None:
                    record["train/max_start_distance"] = cap
                self._limit_starts()
                record["time/collect_s"] = t0 - collect_from  # env, transforms and policy inference
                record["time/gae_s"] = t_gae - t0
                record["time/update_s"] = time.perf_counter() - t_gae  # the PPO epochs
                training_s = time.perf_counter() - started - eval_s
                record["time/frames_per_s"] = (self.frames - start_frames) / max(training_s, 1e-9)  # no evaluations
                if ctx.main and evaluation is not None and config.eval_every and self.updates % config.eval_every == 0:
                    record.update(_evaluate(evaluation, self.net, bar))
                    eval_s += record["time/eval_s"]
                    last_eval = self.updates
                self._log(record)
                summary = record
                bar.update(self.per_update)
                stopping = distributed.any_rank(stop.requested is not None, ctx)  # the ranks stop together
                if self.updates % config.checkpoint_every == 0 or stopping:
                    self.checkpoint()
                if stopping:
                    stop.requested = stop.requested or "SIGTERM on another rank"
                    bar.write(
                        f"{stop.requested}: stopped after update {self.updates} ({self.frames} frames); "
                        f"{self.directory / 'last.pt'} holds the run, --resume continues it"
                    )
                    break
                collect_from = time.perf_counter()
            else:
                self.checkpoint()  # at the end (while the collector still holds its state)
        finally:
            stop.restore()
            self.collector.shutdown()
            bar.close()
        if stop.requested:
            return {"frames": self.frames, "updates": self.updates, "interrupted": stop.requested, **summary}
        if ctx.main and evaluation is not None and last_eval != self.updates:
            final = _evaluate(evaluation, self.net, None)
            self._log(final)
            summary.update(final)
        return {"frames": self.frames, "updates": self.updates, **summary}

    def _log(self, record: dict[str, float]) -> None:
        if self.logger is not None:
            for name, value in record.items():
                self.logger.log_scalar(name, value, step=self.frames)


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
