"""Stage 0: the student learns the privileged oracle's actions, DAgger-style, before any PPO.

The paper trains its agents for 300 M frames of PPO; a laptop collects tens of thousands an hour, and reward
alone teaches little at that budget. The task has a teacher that knows the shortest path (``OracleSensor``'s
``oracle_action``), so stage 0 learns from its labels on every step (DAgger, Ross et al. 2011; PIRLNav,
Ramrakhya et al. 2023, pretrains by imitation and fine-tunes with RL). Each of ``len(teacher)`` rounds

1. collects ``total_frames / rounds`` frames with TorchRL's ``Collector``: the student samples its action and,
   with the round's probability β (``teacher``, e.g. 1, 0.5, 0.25, 0), the teacher's action is taken instead
   (:class:`TeacherMix`), so later rounds visit the states the student's own mistakes lead to; with
   ``overrule_stop`` a Stop the teacher would not call is overruled too, so the episode goes on from the
   mistake instead of ending at it;
2. adds them, each labelled with the teacher's action, to a TorchRL ``ReplayBuffer`` holding every round's
   frames (DAgger's aggregate);
3. trains ``epochs`` passes over the buffer in minibatches of ``batch_size``:

       cross-entropy(logits, oracle_action)
       + value_coef * smooth-L1(value, GAE's target under the collecting policy)
       + location_coef * MSE(location, goal_rel) on sounding frames + drr_coef * MSE(drr, drr)

   with the parameter groups of :mod:`ksaven.train.parameters` stepped and clipped apart, as in PPO, and the
   critic head in a group of its own that reads the network's state detached: it learns a value for PPO to
   start from without steering the features the policy imitates with (trained through the shared network,
   the value loss took much of what the student learned; docs/learning.md).

The student reads only what a policy may read (``ksaven.train.policy.input_keys``): the teacher's action and
the privileged goal reach the losses and the mix, never the network. Its state (beliefs, previous action) is
carried as in PPO, from the action actually taken. ``last.pt`` (kind ``ppo``, ``stage`` 0, or 2 for stage 2 by
imitation with its memory) holds the weights after each round; stage 1 starts from it
(``Stage1Config.init_checkpoint``). A resumed run continues at the next round with the buffer empty (frames
are not checkpointed: 50 KB each), which it warns about.
"""

from __future__ import annotations

import dataclasses
import os
import time
import warnings
from pathlib import Path

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from ksaven import keys
from ksaven.checkpoints import load_checkpoint, save_checkpoint
from ksaven.pretrain.loop import make_logger
from ksaven.run_directory import check_resumed_config, claim_run_directory, trim_logs
from ksaven.train.parameters import network_parts, parameter_groups
from ksaven.train.policy import make_actor_critic
from ksaven.train.ppo import training_device
from ksaven.train.rollout import collected_values, compact_rollout
from ksaven.train.update import GradientLog, auxiliary_losses, detach_inputs, update_step
from ksaven.world.navigation import STOP


@dataclasses.dataclass
class ImitationConfig:
    """Stage 0's settings (none is the paper's: it has no stage 0)."""

    total_frames: int = 32_000
    frames_per_batch: int = 1600  # a collector batch (100 steps of 16 envs)
    #: the probability that the teacher's action is taken, one round each (DAgger's β_i)
    teacher: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.5, 0.25, 0.0])
    #: passes over the aggregated frames after each round, in minibatches of ``batch_size``: the student is short
    #: of updates, not of frames, so 4 passes of 256 (as many steps as 8 of 512, at half the compute; docs/learning.md)
    epochs: int = 4
    batch_size: int = 256
    lr: float = 5e-4
    eps: float = 1e-5
    max_grad_norm: float = 1.0  # the policy's clip (cross-entropy is better scaled than PPO's objective)
    value_coef: float = 0.5
    location_coef: float = 1.0
    drr_coef: float = 1.0
    location_lr: float = 1e-3
    location_max_grad_norm: float = 1.0
    gamma: float = 0.99  # the critic's targets (GAE, as PPO computes them)
    lmbda: float = 0.95
    seed: int = 0
    logger: str = "csv"
    device: str = "cpu"
    #: while collecting, the teacher's action replaces a Stop the teacher would not call (the frame keeps its
    #: label), so a wrong Stop near the goal is followed by more frames near it instead of ending the episode
    overrule_stop: bool = False
    #: the student samples from softmax(logits / temperature) while collecting: below 1 it visits the states
    #: it will visit when evaluated at that temperature (DAgger's aim: the deployed policy's states)
    temperature: float = 1.0
    #: the teacher's plan ends on a viewpoint at a heading that sees the goal (``OracleSensor(face_goal=True)``),
    #: so the Stops the student learns are taken with the goal in view
    teacher_faces_goal: bool = False
    #: what the student is taught: ``plan``, the plan's next action (cross-entropy); ``optimal``, any action that
    #: begins an optimal plan (minus the log of their summed probability), so a tie the plan breaks is no label
    labels: str = "plan"


#: the values of ``ImitationConfig.labels``
LABELS = ("plan", "optimal")


class TeacherMix(torch.nn.Module):
    """``action`` <- ``oracle_action`` with probability ``probability`` per step (draws from torch's generator,
    seeded by the run), and, with ``overrule_stop``, wherever the student calls Stop and the teacher does not;
    writes ``teacher_acted``. With ``temperature`` != 1 the student's action is first drawn again from
    ``softmax(logits / temperature)``."""

    def __init__(self, probability: float = 1.0, overrule_stop: bool = False, temperature: float = 1.0):
        super().__init__()
        self.probability = float(probability)
        self.overrule_stop = bool(overrule_stop)
        self.temperature = float(temperature)

    def forward(
        self, action: torch.Tensor, teacher: torch.Tensor, logits: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        if self.temperature != 1.0:
            action = torch.distributions.Categorical(logits=logits / self.temperature).sample().to(action.dtype)
        acted = torch.rand(action.shape, device=action.device) < self.probability
        if self.overrule_stop:
            acted = acted | ((action == STOP) & (teacher != STOP))
        return torch.where(acted, teacher.to(action.dtype), action), acted


def mixed_policy(modules, mix: TeacherMix) -> TensorDictSequential:
    """The collector's policy: the student's actor, the teacher mix, then the taken action carried into the next
    step's state (``ActorCritic.policy`` with the mix before its last module)."""
    actor, carry_action = modules.policy[0], modules.policy[-1]
    teacher = TensorDictModule(
        mix, in_keys=[keys.ACTION, keys.ORACLE_ACTION, keys.LOGITS], out_keys=[keys.ACTION, keys.TEACHER_ACTED]
    )
    return TensorDictSequential(actor, teacher, carry_action)


def imitation_groups(net) -> dict[str, list[torch.nn.Parameter]]:
    """:func:`ksaven.train.parameters.parameter_groups` with the critic head apart from the policy."""
    groups = parameter_groups(net)
    critic = {id(p) for p in net.critic.parameters()}
    return {
        "policy": [p for p in groups["policy"] if id(p) not in critic],
        "critic": [p for p in net.critic.parameters() if p.requires_grad],
        "locator": groups["locator"],
    }


def optimal_set_loss(logits: torch.Tensor, optimal: torch.Tensor) -> torch.Tensor:
    """Mean over rows of ``-log sum_{a in optimal} softmax(logits)_a``: the student may put its probability on
    any action that begins an optimal plan. ``logits`` [B, A], ``optimal`` bool [B, A] with one True a row at
    least. Where one action is optimal it is the cross-entropy on it.

    >>> logits = torch.tensor([[0.0, 2.0, 2.0, -1.0]])
    >>> round(optimal_set_loss(logits, torch.tensor([[False, True, True, False]])).item(), 4)
    0.0885
    """
    chosen = logits.masked_fill(~optimal, float("-inf"))
    return (torch.logsumexp(logits, -1) - torch.logsumexp(chosen, -1)).mean()


def imitation_losses(net, modules, batch, labels: str = "plan") -> dict[str, torch.Tensor]:
    """The losses of a minibatch of labelled frames (see the module docstring), unweighted; ``labels`` as
    ``ImitationConfig.labels``."""
    td = modules.actor(batch)  # logits, value and the locator's estimates of one pass
    logits = td[keys.LOGITS]
    if labels == "optimal":
        optimal = td[keys.ORACLE_OPTIMAL].bool()
        imitation = optimal_set_loss(logits, optimal)
    else:
        imitation = torch.nn.functional.cross_entropy(logits, td[keys.ORACLE_ACTION].long())
    out = {
        "loss_imitation": imitation,
        "loss_critic": torch.nn.functional.smooth_l1_loss(td[keys.VALUE_ESTIMATE], td[keys.VALUE_TARGET]),
    }
    out.update(auxiliary_losses(net, td))
    with torch.no_grad():
        out["accuracy"] = (logits.argmax(-1) == td[keys.ORACLE_ACTION]).float().mean()
        if labels == "optimal":
            out["accuracy_optimal"] = optimal.gather(-1, logits.argmax(-1, keepdim=True)).float().mean()
    return out


def round_frames(config: ImitationConfig) -> int:
    """The frames each round collects: ``total_frames / rounds`` rounded up to whole collector batches.

    >>> round_frames(ImitationConfig(total_frames=32_000)), round_frames(ImitationConfig(total_frames=40_000))
    (8000, 11200)
    """
    rounds = len(config.teacher)
    return -(-config.total_frames // rounds // config.frames_per_batch) * config.frames_per_batch


def check_imitation(config: ImitationConfig, num_envs: int | None = None) -> None:
    """Refuse settings that cannot run, naming the field (with ``num_envs``, also a batch that is not a whole
    number of the envs' steps)."""
    if num_envs is not None and config.frames_per_batch % num_envs:
        raise ValueError(
            f"imitation.frames_per_batch={config.frames_per_batch} is not a whole number of steps of "
            f"num_envs={num_envs} envs: choose a multiple of {num_envs}"
        )
    if not config.teacher or any(not 0.0 <= b <= 1.0 for b in config.teacher):
        raise ValueError(f"imitation.teacher={config.teacher}: expected one probability in [0, 1] per round")
    per_round = config.total_frames / len(config.teacher)
    if per_round < config.frames_per_batch:
        raise ValueError(
            f"imitation.total_frames={config.total_frames} over {len(config.teacher)} rounds is less than "
            f"one batch of imitation.frames_per_batch={config.frames_per_batch}"
        )
    if not config.temperature > 0:
        raise ValueError(
            f"imitation.temperature={config.temperature}: it must be positive (1: the student's own distribution)"
        )
    if config.labels not in LABELS:
        raise ValueError(f"imitation.labels={config.labels!r}; expected one of {LABELS}")
    if config.batch_size < 1 or config.epochs < 1:
        raise ValueError(f"imitation.batch_size={config.batch_size} and imitation.epochs={config.epochs} must be >= 1")


def train_imitation(
    net,
    make_env,
    config: ImitationConfig,
    directory: str | os.PathLike,
    *,
    resume: bool | str = False,
    progress: bool = True,
    run_config: dict | None = None,
    memory_size: int = 1,
    stage: int = 0,
) -> dict:
    """Stage 0 of ``net`` (an ``SMTActorCritic``) on envs from ``make_env()``, which must carry the
    ``OracleSensor`` (``make_agent_env(..., oracle=True)``); see the module docstring. Returns a summary.

    ``memory_size`` > 1 with ``stage=2`` is stage 2 by imitation (``Stage2Config.trainer="imitation"``): the
    env carries the scene memory, the network's entry is frozen, and each stored frame keeps the memory it
    read (``[S, E]`` float16: a few KB at the small memories a laptop trains)."""
    check_imitation(config)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    device = training_device(config.device)
    net.to(device)
    torch.manual_seed(config.seed)
    modules = make_actor_critic(net, memory_size)
    groups = imitation_groups(net)
    lrs = {"policy": config.lr, "critic": config.lr, "locator": config.location_lr}
    optimizer = torch.optim.Adam([{"params": groups[name], "lr": lr} for name, lr in lrs.items()], eps=config.eps)
    max_norms = {
        "policy": config.max_grad_norm,
        "critic": config.max_grad_norm,
        "locator": config.location_max_grad_norm,
    }
    weights = {
        "loss_imitation": 1.0,
        "loss_critic": config.value_coef,
        "loss_location": config.location_coef,
        "loss_drr": config.drr_coef,
    }
    rounds = len(config.teacher)
    per_round = round_frames(config)
    frames, done_rounds = 0, 0
    if claim_run_directory(directory, resume):
        state = load_checkpoint(directory / "last.pt", "ppo")
        if (state.get("variant"), state.get("stage")) != (net.spec.name, stage):
            raise ValueError(
                f"{directory / 'last.pt'} is a stage-{state.get('stage')} {state.get('variant')!r} run; "
                f"this is stage {stage} of {net.spec.name!r}: choose another out_dir"
            )
        check_resumed_config(state.get("config"), run_config or dataclasses.asdict(config), directory / "last.pt")
        net.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        frames, done_rounds = state["frames"], state["rounds"]
        trim_logs(directory / "logs", frames)  # what was logged after the checkpoint is logged again
        torch.manual_seed(config.seed + done_rounds)
        if done_rounds < rounds:
            warnings.warn(
                f"{directory / 'last.pt'}: stage {stage} resumes at round {done_rounds + 1} of {rounds} with "
                "the frames of the earlier rounds gone (they are not checkpointed)",
                stacklevel=2,
            )
    if done_rounds >= rounds:
        return {"frames": frames, "rounds": done_rounds}

    logger = make_logger(config.logger, directory, "logs")
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(per_round * rounds, device=device),
        sampler=SamplerWithoutReplacement(),
        batch_size=config.batch_size,
    )
    gae = GAE(gamma=config.gamma, lmbda=config.lmbda, value_network=None)
    env = make_env()
    env.set_seed(config.seed + done_rounds)
    mix = TeacherMix(overrule_stop=config.overrule_stop, temperature=config.temperature)
    devices = (
        {} if device.type == "cpu" else dict(policy_device=device, storing_device=device)
    )  # the env says where it is
    bar = tqdm(
        total=per_round * rounds, initial=frames, unit="frame", desc=f"stage {stage} imitation", disable=not progress
    )
    summary: dict = {}
    parts = network_parts(net)
    started = time.perf_counter()
    detached = net.critic.register_forward_pre_hook(detach_inputs)  # the value loss reaches the critic head only
    try:
        for k in range(done_rounds, rounds):
            mix.probability = config.teacher[k]
            collector = Collector(
                env,
                mixed_policy(modules, mix),
                frames_per_batch=config.frames_per_batch,
                total_frames=per_round,
                auto_register_policy_transforms=False,
                **devices,
            )
            record = {"train/teacher_probability": mix.probability}
            successes, ended, rewards, t_collect = [], 0, [], time.perf_counter()
            for batch in collector:
                with torch.no_grad():
                    gae(collected_values(batch, modules.critic))
                done = batch[keys.NEXT, keys.DONE].reshape(-1)
                ended += int(done.sum())
                successes.append(batch[keys.NEXT, keys.METRICS, keys.SUCCESS].reshape(-1)[done].float())
                rewards.append(batch[keys.NEXT, keys.REWARD].mean().item())
                kept = batch.exclude(keys.NEXT).reshape(-1) if memory_size > 1 else compact_rollout(batch)[0]
                buffer.extend(kept.exclude(keys.ADVANTAGE, keys.ACTION_LOG_PROB, keys.LOGITS))
                frames += batch.numel()
                bar.update(batch.numel())
            collector.shutdown(close_env=False)
            record["time/collect_s"] = time.perf_counter() - t_collect
            record["train/reward"] = sum(rewards) / len(rewards)
            record["train/episodes"] = float(ended)
            if ended:
                record["train/success"] = torch.cat(successes).mean().item()
            t_train, gradients = time.perf_counter(), GradientLog()
            for _ in range(config.epochs):
                sums, count = {}, 0  # the losses reported are the last epoch's
                for sample in buffer:
                    losses = imitation_losses(net, modules, sample.to(device), config.labels)
                    total = sum(weights[name] * v for name, v in losses.items() if name in weights)
                    if not torch.isfinite(total):
                        raise FloatingPointError(
                            f"the imitation loss is not finite in round {k + 1}; "
                            f"{directory / 'last.pt'} holds the last good weights"
                        )
                    gradients.add(update_step(total, optimizer, groups, max_norms, parts))
                    for name, value in losses.items():
                        sums[name] = sums.get(name, 0.0) + value.item()
                    count += 1
            record.update({f"train/{name}": value / count for name, value in sums.items()})
            record.update(gradients.means())
            record["time/update_s"] = time.perf_counter() - t_train
            record["train/buffer_frames"] = float(len(buffer))
            for name, value in record.items():
                if logger is not None:
                    logger.log_scalar(name, value, step=frames)
            save_checkpoint(
                directory / "last.pt",
                {
                    "model": net.state_dict(),
                    "optimizer": optimizer.state_dict(),
                    "frames": frames,
                    "rounds": k + 1,
                    "variant": net.spec.name,
                    "stage": stage,
                    "config": run_config or dataclasses.asdict(config),
                },
                "ppo",
            )
            bar.set_postfix_str(
                f"round {k + 1}, accuracy {record['train/accuracy']:.3f}, training episodes' "
                f"success {record.get('train/success', float('nan')):.3f}"
            )
            summary = record
    finally:
        detached.remove()
        bar.close()
        env.close()
    return {"frames": frames, "rounds": rounds, "seconds": time.perf_counter() - started, **summary}
