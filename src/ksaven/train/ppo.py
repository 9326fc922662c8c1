"""PPO for the SMT agents with TorchRL: a collector, GAE, ``ClipPPOLoss`` plus the location predictor's losses.

Each update collects ``frames_per_batch`` frames with TorchRL's ``Collector`` (the policy in inference mode,
its state carried by primers), computes advantages with ``GAE``, and runs ``epochs`` passes of ``minibatches``
shuffled minibatches of frames through

    ClipPPOLoss (clip 0.2, value 0.5, entropy 0.05; SAVi's settings)
    + location_coef * MSE(f_loc(spectrogram) location, goal_rel) on the frames whose sound is on
    + drr_coef * MSE(f_loc(spectrogram) DRR, drr) on every frame (the variants with a DRR head)

with one Adam (policy at ``lr`` 2.5e-4, eps 1e-5, and the location predictor at ``location_lr`` 1e-3, as SAVi),
gradients clipped to ``max_grad_norm``. The privileged ``goal_rel``, ``sound_on`` and ``drr`` are read by the
losses only; the policy's inputs are :func:`ksaven.train.policy.input_keys`. A NaN or infinite loss stops the
run with the last good checkpoint kept and names the loss. Logs (TorchRL's CSV or TensorBoard logger) go under
``train/`` and ``time/``; ``last.pt`` holds the weights, the optimiser, the frame count and the config.

Stage 1 (memory S = 1) and stage 2 (``memory_size`` S, ``ksaven.train.stage2``) of the SMT agents, and the
whole of training for the seq2seq baselines. The evaluation during training, exact resume of the env batch
and distributed training come with the rest of the training issue.
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path

import torch
from tqdm.auto import tqdm

from ksaven import keys
from ksaven.checkpoints import load_checkpoint, save_checkpoint
from ksaven.train.policy import make_actor_critic


@dataclasses.dataclass
class PPOConfig:
    """PPO settings (SAVi's defaults where it has them)."""

    total_frames: int = 20_000
    frames_per_batch: int = 600  # rollout length x envs (SAVi: 150 steps)
    epochs: int = 2
    minibatches: int = 2
    clip_epsilon: float = 0.2
    value_coef: float = 0.5
    entropy_coef: float = 0.05
    lr: float = 2.5e-4
    eps: float = 1e-5
    max_grad_norm: float = 0.2
    gamma: float = 0.99
    lmbda: float = 0.95
    location_coef: float = 1.0
    drr_coef: float = 1.0
    location_lr: float = 1e-3
    checkpoint_every: int = 10  # updates between checkpoints (and one at the end)
    seed: int = 0
    logger: str = "csv"


class LossNotFinite(RuntimeError):
    """A loss became NaN or infinite; the last good checkpoint is kept."""


def auxiliary_losses(net, batch) -> dict[str, torch.Tensor]:
    """The location predictor's losses on ``batch``: location MSE on sounding frames, DRR MSE on all (none for
    the seq2seq baselines, which have no location predictor)."""
    if not hasattr(net, "locator"):
        return {}
    location, drr = net.locator(batch[keys.SPECTROGRAM])
    sounding = batch[keys.SOUND_ON].reshape(-1).bool()
    out = {}
    if sounding.any():
        out["loss_location"] = torch.nn.functional.mse_loss(location[sounding], batch[keys.GOAL_REL][sounding])
    else:
        out["loss_location"] = location.sum() * 0.0
    if net.spec.drr_head:
        out["loss_drr"] = torch.nn.functional.mse_loss(drr, batch[keys.DRR])
    return out


def train_ppo(net, make_env, config: PPOConfig, directory: str | os.PathLike, *, resume: bool = False,
              progress: bool = True, run_config: dict | None = None, memory_size: int = 1,
              stage: int = 1) -> dict:  # fmt: skip
    """Train ``net`` (``SMTActorCritic`` or ``Seq2SeqActorCritic``) on envs from ``make_env()`` (see
    :func:`ksaven.train.env.make_agent_env`); ``memory_size`` > 1 is stage 2's scene memory (the env must
    prime it). Parameters with ``requires_grad=False`` (stage 2's frozen parts) are not optimised. Returns a
    summary."""
    from torchrl.collectors import Collector
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value import GAE

    from ksaven.pretrain.loop import make_logger

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(config.seed)
    modules = make_actor_critic(net, memory_size)
    loss_module = ClipPPOLoss(modules.actor, modules.critic, clip_epsilon=config.clip_epsilon,
                              entropy_coeff=config.entropy_coef, critic_coeff=config.value_coef)  # fmt: skip
    gae = GAE(gamma=config.gamma, lmbda=config.lmbda, value_network=modules.critic, deactivate_vmap=True)
    locator = list(net.locator.parameters()) if hasattr(net, "locator") else []  # in module order: the optimiser's state must load into the same slots
    ids = {id(p) for p in locator}
    optimizer = torch.optim.Adam(
        [{"params": [p for p in net.parameters() if id(p) not in ids and p.requires_grad], "lr": config.lr},
         {"params": [p for p in locator if p.requires_grad], "lr": config.location_lr}], eps=config.eps,
    )  # fmt: skip
    frames, updates = 0, 0
    if resume and (directory / "last.pt").exists():
        state = load_checkpoint(directory / "last.pt", "ppo")
        if (state.get("variant"), state.get("stage", 1)) != (net.spec.name, stage):
            raise ValueError(f"{directory / 'last.pt'} is a stage-{state.get('stage', 1)} {state.get('variant')!r} run; "
                             f"this is stage {stage} of {net.spec.name!r}: choose another out_dir")  # fmt: skip
        net.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        frames, updates = state["frames"], state["updates"]
    logger = make_logger(config.logger, directory, "logs")

    def checkpoint():
        save_checkpoint(directory / "last.pt", {"model": net.state_dict(), "optimizer": optimizer.state_dict(),
                                                "frames": frames, "updates": updates, "variant": net.spec.name, "stage": stage,
                                                "config": run_config or dataclasses.asdict(config)}, "ppo")  # fmt: skip

    remaining = config.total_frames - frames
    if remaining <= 0:
        return {"frames": frames, "updates": updates}
    env = make_env()
    collector = Collector(env, modules.policy, frames_per_batch=config.frames_per_batch, total_frames=remaining,
                          auto_register_policy_transforms=False)  # fmt: skip
    bar = tqdm(total=config.total_frames, initial=frames, unit="frame", desc="ppo", disable=not progress)
    started, start_frames, summary = time.perf_counter(), frames, {}
    try:
        for batch in collector:
            t0 = time.perf_counter()
            with torch.no_grad():
                gae(batch)
            flat = batch.reshape(-1)
            size = max(1, len(flat) // config.minibatches)
            record = {}
            for _ in range(config.epochs):
                for index in torch.randperm(len(flat)).split(size):
                    minibatch = flat[index].clone()
                    losses = dict(loss_module(minibatch))
                    losses.update(auxiliary_losses(net, minibatch))
                    weights = {"loss_location": config.location_coef, "loss_drr": config.drr_coef}
                    total = sum(weights.get(k, 1.0) * v for k, v in losses.items() if k.startswith("loss_"))
                    for name, value in losses.items():
                        if name.startswith("loss_") and not torch.isfinite(value):
                            raise LossNotFinite(f"{name} is {value.item()} at update {updates}; "
                                                f"{directory / 'last.pt'} holds the last good weights")  # fmt: skip
                    optimizer.zero_grad(set_to_none=True)
                    total.backward()
                    torch.nn.utils.clip_grad_norm_(net.parameters(), config.max_grad_norm)
                    optimizer.step()
                    for name, value in losses.items():
                        if value.ndim == 0:
                            record[f"train/{name}"] = value.item()
            frames += len(flat)
            updates += 1
            collector.update_policy_weights_()
            done = batch[keys.NEXT, keys.DONE].reshape(-1)
            record["train/reward"] = batch[keys.NEXT, keys.REWARD].mean().item()
            if done.any():
                record["train/success"] = batch[keys.NEXT, keys.METRICS, keys.SUCCESS].reshape(-1)[done].float().mean().item()
                record["train/spl"] = batch[keys.NEXT, keys.METRICS, keys.SPL].reshape(-1)[done].float().mean().item()
            record["time/update_s"] = time.perf_counter() - t0
            record["time/frames_per_s"] = (frames - start_frames) / max(time.perf_counter() - started, 1e-9)
            if logger is not None:
                for name, value in record.items():
                    logger.log_scalar(name, value, step=frames)
            summary = record
            bar.update(len(flat))
            if updates % config.checkpoint_every == 0:
                checkpoint()
    finally:
        collector.shutdown()
        bar.close()
    checkpoint()
    return {"frames": frames, "updates": updates, **summary}


def print_summary(summary: dict) -> None:
    """Print a training summary, floats rounded."""
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()})
