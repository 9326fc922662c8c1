"""Trained agents for the evaluator: a PPO checkpoint's network behind the env transforms it was trained with.

``TrainedAgent`` is an evaluator agent (see :mod:`ksaven.evaluate.evaluator`): it declares the transforms its
env needs (``transform(num_envs)``: the spectrogram, the frozen classifiers' scores, the belief and the policy
state's primers, exactly as in training), reads the same keys the policy read in training, and writes
``action`` and its next state. Actions are sampled from the policy's distribution, as the reference
evaluation does (with ``temperature`` < 1 from the sharpened distribution, logits divided by it), or taken
greedily (``greedy=True``). A sample is the inverse CDF of the categorical at a
uniform draw that depends only on ``(seed, episode id, step)`` (the random walk's counter-based draw), so an
episode's actions do not depend on which batch slot ran it or on how many ran at once.

``load_trained_agent(path)`` rebuilds the agent from a ``recipes/stage1.py`` or ``recipes/stage2.py``
checkpoint: the variant, model settings, memory size, classifier checkpoints and sound families are read from
the resolved config stored in it. ``PeriodicEvaluation`` is the evaluation a training run makes every few updates.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from ksaven import keys
from ksaven.checkpoints import load_checkpoint
from ksaven.evaluate.agents import counter_uniform
from ksaven.evaluate.evaluator import evaluate
from ksaven.evaluate.tables import summarize
from ksaven.modules.variants import variant
from ksaven.sensors.sounds import family_assignment
from ksaven.train.env import agent_sensors, agent_transforms
from ksaven.train.policy import Network, build_network, make_actor_critic
from ksaven.world.episodes import MAX_STEPS, EpisodeSet
from ksaven.world.world import World

SAMPLE_SALT = 0x5A17  # keeps the policy's draws apart from the random walk's with the same seed


def sample_actions(logits: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """int64 [...]: the categorical of ``logits`` [..., A] sampled by inverse CDF at ``u`` [...] in [0, 1).

    Examples:
        >>> logits = torch.log(torch.tensor([[0.1, 0.2, 0.3, 0.4]]))
        >>> sample_actions(logits.expand(4, 4), torch.tensor([0.05, 0.25, 0.55, 0.99])).tolist()
        [0, 1, 2, 3]
    """
    cdf = torch.softmax(logits.double(), dim=-1).cumsum(-1)
    index = torch.searchsorted(cdf, u.double().unsqueeze(-1).contiguous(), right=True).squeeze(-1)
    return index.clamp_max(logits.shape[-1] - 1)


class TrainedAgent(TensorDictModuleBase):
    """``net``'s actor as an evaluator agent (see the module docstring).

    Args:
        net: the trained network (``SMTActorCritic`` or ``Seq2SeqActorCritic``).
        audio_checkpoint: the audio classifier the network was trained behind.
        vision_checkpoint: the vision classifier (the GEN^v variants).
        memory_size: the scene memory's size (1 after stage 1; stage 2's ``memory_size`` after it).
        greedy: take the most probable action instead of sampling.
        temperature: sample from ``softmax(logits / temperature)``: 1 is the policy's own distribution (SAVi's
            evaluation); below 1 a sharper one, between it and greedy.
        seed: seeds the sampled actions.
        families: the sounds the env plays (the sound library's families, as in training: ``"default"`` or
            ``"shuffled"``); the evaluator builds the default sensors with them.
        mute: the agent hears nothing (its waveform zeroed, ``MuteAudio``): the control of what its ears give it.
    """

    def __init__(
        self,
        net: Network,
        *,
        audio_checkpoint: str | os.PathLike,
        vision_checkpoint: str | os.PathLike | None = None,
        memory_size: int = 1,
        greedy: bool = False,
        temperature: float = 1.0,
        seed: int = 0,
        families: str = "default",
        mute: bool = False,
    ):
        super().__init__()
        if not temperature > 0:
            raise ValueError(f"temperature={temperature}: it must be positive (1: the policy's own distribution)")
        self.temperature = float(temperature)
        family_assignment(families)  # an unknown one is named here, not when the env is built
        self.families = families
        self.net = net.eval()
        self.audio_checkpoint, self.vision_checkpoint = audio_checkpoint, vision_checkpoint
        self.memory_size, self.greedy, self.seed, self.mute = int(memory_size), bool(greedy), int(seed), bool(mute)
        self.body = make_actor_critic(net, self.memory_size).actor.module[0]  # logits and the next state
        self.in_keys = [*self.body.in_keys, keys.EPISODE_ID]
        # what was evaluated (load_trained_agent adds the checkpoint); the default sounds leave it as it was
        self.info: dict = {
            "variant": net.spec.name,
            "memory_size": self.memory_size,
            "greedy": self.greedy,
            "seed": self.seed,
            **({"temperature": self.temperature} if self.temperature != 1.0 else {}),
            **({"families": families} if families != "default" else {}),
            **({"muted": True} if self.mute else {}),
        }
        self.out_keys = [keys.ACTION, *self.body.out_keys, (keys.NEXT, keys.PREV_ACTION)]

    @property
    def sensors(self) -> list:
        """The sensors of its training env on ksaven's houses (see :meth:`sensors_for`)."""
        return self.sensors_for(None)

    def sensors_for(self, world) -> list:
        """The sensors of its training env on ``world``: the world's default ones (playing its ``families``) and,
        for the GEN^v variants, the vision classifier's per-view scores and, after stage 2 (a memory), the
        frozen GEN^v's per-view ``vision_gen``."""
        return agent_sensors(
            self.families, world=world, vision_checkpoint=self.vision_checkpoint, gen_v=self._frozen_gen_v()
        )

    def _frozen_gen_v(self):
        """Stage 2's frozen GEN^v (in the env, not the network), or None."""
        return self.net.entry.gen_v if self.memory_size > 1 else None

    def transform(self, num_envs: int):
        """The env transforms this agent reads through, for a batch of ``num_envs``."""
        recurrent = self.net.recurrent_size
        memory = (self.memory_size, self.net.spec.entry_dim) if self.memory_size > 1 else None
        return agent_transforms(
            num_envs,
            audio_checkpoint=self.audio_checkpoint,
            vision_checkpoint=self.vision_checkpoint,
            recurrent_size=recurrent,
            memory=memory,
            gen_v=self._frozen_gen_v(),
            mute=self.mute,
            view=self.net.entry.vision.view,
            heard=self.net.heard,
            vision_scores="per_view",  # the scores and vision_gen from its sensors (sensors_for)
        )

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        device = next(self.net.parameters()).device
        if device == (tensordict.device or torch.device("cpu")):
            self.body(tensordict)
        else:  # a network on a GPU behind the CPU env: its inputs go there, its outputs come back
            out = self.body(tensordict.select(*self.body.in_keys).to(device))
            for key in self.body.out_keys:
                tensordict.set(key, out.get(key).to(tensordict.device or "cpu"))
        logits = tensordict.get(keys.LOGITS)
        if self.greedy:
            action = logits.argmax(-1)
        else:
            episode = tensordict.get(keys.EPISODE_ID).reshape(-1).cpu().numpy()
            t = tensordict.get(keys.POSE)[..., 3].reshape(-1).cpu().numpy().astype(np.int64)
            u = torch.as_tensor(counter_uniform(self.seed ^ SAMPLE_SALT, episode, t), device=logits.device)
            action = sample_actions(logits / self.temperature, u.reshape(logits.shape[:-1]))
        tensordict.set(keys.ACTION, action)
        tensordict.set((keys.NEXT, keys.PREV_ACTION), action.clone())
        return tensordict


def _classifier(path: str | None, option: str, source: Path) -> str | None:
    if path is None:
        return None
    if not Path(path).exists():
        raise FileNotFoundError(
            f"{option}={path} (from {source}'s config) does not exist; relative paths are "
            f"read from the current folder: run from the folder the training ran in, or give "
            f"{option} (--{option.replace('_', '-')} on the command line)"
        )
    return path


def load_trained_agent(
    path: str | os.PathLike,
    *,
    greedy: bool = False,
    temperature: float = 1.0,
    seed: int = 0,
    audio_checkpoint: str | None = None,
    vision_checkpoint: str | None = None,
    mute: bool = False,
) -> TrainedAgent:
    """The agent of a stage-1 or stage-2 checkpoint (``last.pt`` of ``recipes/stage1.py`` or ``stage2.py``);
    the classifier checkpoints default to the ones its run used; ``mute``: it hears nothing (``MuteAudio``)."""
    path = Path(path)
    state = load_checkpoint(path, "ppo")
    config = state["config"]
    # a checkpoint without `ears`, `view` or `heard` was made before them, with the ears as they are, the centre
    # crop and live sound; the knowledge graph and a pretrained location predictor come from the weights (each
    # GEN's adjacency buffer, the locator's parameters), not from files that may have moved
    model = {
        "ears": "left-right",
        "view": "crop",
        "heard": "live",
        **config["model"],
        "knowledge_graph": "paper",
        "locator_checkpoint": "",
    }
    net = build_network(state["variant"], **model)
    net.load_state_dict(state["model"])
    audio = _classifier(audio_checkpoint or config["audio_checkpoint"], "audio_checkpoint", path)
    vision = vision_checkpoint or config.get("vision_checkpoint")
    vision = _classifier(vision, "vision_checkpoint", path) if variant(state["variant"]).gen_v else None
    stage = int(state.get("stage", 1))
    memory = int(config.get("memory_size", 1)) if stage == 2 else 1
    agent = TrainedAgent(
        net,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        memory_size=memory,
        greedy=greedy,
        temperature=temperature,
        seed=seed,
        families=config.get("families", "default"),
        mute=mute,
    )
    agent.info.update(
        checkpoint=str(path),
        stage=stage,
        frames=int(state.get("frames", 0)),
        knowledge_graph=config["model"].get("knowledge_graph", "paper"),
    )
    return agent


@dataclasses.dataclass
class PeriodicEvaluation:
    """What a training run calls every few updates: ``net`` as a :class:`TrainedAgent` on a fixed episode set
    (the val split's, in the recipes), sampled actions with a fixed seed, so evaluations along a run differ
    only by the weights. Returns ``eval/...`` scalars for the run's logger: success, SPL, SNA and SWS as
    fractions, DTG in metres, and the episode count."""

    episodes: EpisodeSet
    world: World
    audio_checkpoint: str | os.PathLike
    vision_checkpoint: str | os.PathLike | None = None
    memory_size: int = 1
    num_envs: int = 4
    max_steps: int = MAX_STEPS
    seed: int = 0
    families: str = "default"

    def __call__(self, net: Network) -> dict[str, float]:
        training = net.training
        agent = TrainedAgent(
            net,
            audio_checkpoint=self.audio_checkpoint,
            vision_checkpoint=self.vision_checkpoint,
            memory_size=self.memory_size,
            seed=self.seed,
            families=self.families,
        )
        try:
            results = evaluate(
                agent, self.episodes, world=self.world, num_envs=self.num_envs, max_steps=self.max_steps, progress=False
            )
        finally:
            net.train(training)
        s = summarize(results)
        out = {
            f"eval/{name}": s[column] / 100.0
            for name, column in ((keys.SUCCESS, "SR"), (keys.SPL, "SPL"), (keys.SNA, "SNA"), (keys.SWS, "SWS"))
        }
        return {**out, "eval/dtg": s["DTG"], "eval/episodes": float(s["n"])}
