"""The actor-critic as TorchRL modules: a ``ProbabilisticActor`` and a critic sharing one network, and the
primers that carry the policy's state (previous action, location belief, the pose it is expressed in).

``make_actor_critic(net)`` returns ``ActorCritic(policy, actor, critic, value_readout)``: the actor reads the
observation and state keys, writes ``logits``, samples ``action`` with its ``action_log_prob`` (a categorical
over the four actions), and writes the state of the next step under ``"next"`` (``prev_action`` = this
action, ``location_belief``, ``prev_pose``); the critic writes ``state_value``; ``policy`` is the actor
followed by the copy of the action into the next step's state, what a collector runs. All run the same
``SMTActorCritic``. The network computes its value and the location predictor's estimates in the same pass
as its logits, so the actor writes them too (``value_estimate``, ``location_estimate``, ``drr_estimate``)
and ``value_readout`` copies the value into ``state_value``: ``ClipPPOLoss(actor, value_readout)`` (see
``ksaven.train.ppo``) runs the network once per minibatch, not once for the actor and again for the critic.
``policy_primers(num_envs)`` gives the ``TensorDictPrimer`` (zeros at a reset) and ``InitTracker`` to append to
the env, so the state keys exist from the first reset and the policy knows an episode's first step.

Examples:
    >>> import torch
    >>> from ksaven.modules.actor_critic import SMTActorCritic, StepOutput
    >>> from ksaven.modules.variants import variant
    >>> modules = make_actor_critic(SMTActorCritic(variant("savi"), d_model=32, heads=4))
    >>> sorted(k for k in modules.policy.in_keys if isinstance(k, str))[:3]
    ['audio_belief', 'depth', 'is_init']
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Composite, Unbounded
from torchrl.envs import Compose, InitTracker, TensorDictPrimer
from torchrl.modules import ProbabilisticActor

from ksaven import keys
from ksaven.checkpoints import load_checkpoint
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.kg.triples import load_graph
from ksaven.modules.actor_critic import SMTActorCritic
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.seq2seq import RecurrentStepOutput, Seq2SeqActorCritic
from ksaven.modules.variants import VARIANTS, variant

#: What ``SMTActorCritic.forward`` reads, in its argument order; the optional inputs follow when the variant has them.
INPUT_KEYS = (
    keys.RGB,
    keys.DEPTH,
    keys.SPECTROGRAM,
    keys.SILENT,
    keys.POSE,
    keys.AUDIO_BELIEF,
    keys.PREV_ACTION,
    keys.LOCATION_BELIEF,
    keys.PREV_POSE,
    keys.IS_INIT,
)
#: What ``Seq2SeqActorCritic.forward`` reads, in its argument order (then the category for AudioObjectGoal).
SEQ2SEQ_INPUT_KEYS = (
    keys.RGB,
    keys.DEPTH,
    keys.SPECTROGRAM,
    keys.POSE,
    keys.PREV_ACTION,
    keys.RECURRENT_STATE,
    keys.IS_INIT,
)

Network = SMTActorCritic | Seq2SeqActorCritic


class _Core(nn.Module):
    """TensorDictModule passes its in_keys positionally: this fills the optional arguments the variant lacks
    with None and picks the outputs a module writes."""

    def __init__(self, net: Network, outputs, memory: bool = False):
        super().__init__()
        self.net, self.outputs = net, outputs  # outputs: the net's step output -> the tuple this module writes
        self.memory = memory  # stage 2: the memory and its mask follow the optional inputs

    def forward(self, *values):
        if isinstance(self.net, Seq2SeqActorCritic):
            base, rest = values[: len(SEQ2SEQ_INPUT_KEYS)], iter(values[len(SEQ2SEQ_INPUT_KEYS) :])
            return self.outputs(self.net(*base, next(rest) if self.net.spec.category else None))
        rest = iter(values[len(INPUT_KEYS) :])
        gen_v = next(rest) if self.net.spec.gen_v else None  # vision_scores, or in stage 2 vision_gen
        category = next(rest) if self.net.spec.category else None
        memory = (next(rest), next(rest)) if self.memory else (None, None)
        scores, embedding = (None, gen_v) if self.memory else (gen_v, None)
        return self.outputs(self.net(*values[: len(INPUT_KEYS)], scores, category, *memory, vision_gen=embedding))


def _actor_outputs(out):
    # the next state (the location belief of the SMT, or the GRU's hidden state), then the estimates the loss reads
    if isinstance(out, RecurrentStepOutput):
        return out.logits, out.hidden, out.value
    return out.logits, out.location, out.value, out.location_hat, out.drr_hat


def _actor_memory_outputs(out):
    return out.logits, out.location, out.value, out.location_hat, out.drr_hat, out.memory, out.memory_mask


def _critic_outputs(out):
    return (out.value,)


def _copy(x: torch.Tensor) -> torch.Tensor:
    return x.clone()


def _identity(x: torch.Tensor) -> torch.Tensor:
    return x


def input_keys(net: Network, memory_size: int = 1) -> list[str]:
    """The TensorDict keys ``net`` reads, for its variant (``vision_scores`` for GEN^v, ``category`` for
    AudioObjectGoal); in stage 2 (``memory_size`` > 1) GEN^v is frozen and runs in the env, so the network
    reads its output, ``vision_gen``, instead of the scores."""
    base = SEQ2SEQ_INPUT_KEYS if isinstance(net, Seq2SeqActorCritic) else INPUT_KEYS
    gen_v = [keys.VISION_GEN if memory_size > 1 else keys.VISION_SCORES] if net.spec.gen_v else []
    return [*base, *gen_v, *([keys.CATEGORY] if net.spec.category else [])]


def state_key(net: Network) -> str:
    """The state the network writes for the next step (besides the previous action and pose)."""
    return keys.RECURRENT_STATE if isinstance(net, Seq2SeqActorCritic) else keys.LOCATION_BELIEF


class ActorCritic(NamedTuple):
    policy: TensorDictSequential  # what a collector runs: the actor, then the action copied into the next state
    actor: ProbabilisticActor  # what ClipPPOLoss re-evaluates; it also writes the value and location estimates
    critic: TensorDictModule  # writes state_value from the observation (GAE)
    value_readout: TensorDictModule  # state_value from the actor's pass on the same tensordict (the PPO loss)


def make_actor_critic(net: Network, memory_size: int = 1) -> ActorCritic:
    """TorchRL actor and critic over ``net`` (see the module docstring); ``memory_size`` > 1 (stage 2) makes the
    SMT read and write a scene memory of that many entries (``memory``, ``memory_mask``)."""
    in_keys = input_keys(net, memory_size)
    out_keys = [keys.LOGITS, (keys.NEXT, state_key(net)), keys.VALUE_ESTIMATE]
    if not isinstance(net, Seq2SeqActorCritic):
        out_keys += [keys.LOCATION_ESTIMATE, keys.DRR_ESTIMATE]
    stage2 = memory_size > 1
    if stage2:
        if isinstance(net, Seq2SeqActorCritic):
            raise ValueError(f"variant {net.spec.name!r} has no scene memory; memory_size must be 1")
        in_keys += [keys.MEMORY, keys.MEMORY_MASK]
        out_keys += [(keys.NEXT, keys.MEMORY), (keys.NEXT, keys.MEMORY_MASK)]
    core = TensorDictModule(
        _Core(net, _actor_memory_outputs if stage2 else _actor_outputs, stage2), in_keys=in_keys, out_keys=out_keys
    )
    critic = TensorDictModule(_Core(net, _critic_outputs, stage2), in_keys=in_keys, out_keys=[keys.STATE_VALUE])
    carry_pose = TensorDictModule(_copy, in_keys=[keys.POSE], out_keys=[(keys.NEXT, keys.PREV_POSE)])
    actor = ProbabilisticActor(
        TensorDictSequential(core, carry_pose),
        in_keys=[keys.LOGITS],
        out_keys=[keys.ACTION],
        distribution_class=torch.distributions.Categorical,
        return_log_prob=True,
    )
    carry_action = TensorDictModule(_copy, in_keys=[keys.ACTION], out_keys=[(keys.NEXT, keys.PREV_ACTION)])
    readout = TensorDictModule(_identity, in_keys=[keys.VALUE_ESTIMATE], out_keys=[keys.STATE_VALUE])
    return ActorCritic(TensorDictSequential(actor, carry_action), actor, critic, readout)


def policy_primers(num_envs: int, recurrent_size: int = 0, memory: tuple[int, int] | None = None) -> Compose:
    """``InitTracker`` + ``TensorDictPrimer`` for the policy state keys of an env of batch ``[num_envs]``
    (with ``recurrent_state`` [recurrent_size] for the seq2seq baselines when ``recurrent_size``, and the
    stage-2 scene memory ``memory`` float16 [S, E] with its ``memory_mask`` when ``memory = (S, E)``)."""
    n = (num_envs,)
    specs = {
        keys.PREV_ACTION: Unbounded(shape=n, dtype=torch.int64),
        keys.LOCATION_BELIEF: Unbounded(shape=(*n, 2)),
        keys.PREV_POSE: Unbounded(shape=(*n, 4)),
    }
    if recurrent_size:
        specs[keys.RECURRENT_STATE] = Unbounded(shape=(*n, recurrent_size))
    if memory is not None:
        specs[keys.MEMORY] = Unbounded(shape=(*n, *memory), dtype=torch.float16)
        specs[keys.MEMORY_MASK] = Unbounded(shape=(*n, memory[0]), dtype=torch.bool)
    primer = TensorDictPrimer(Composite(specs, shape=n), reset_key=keys.RESET)
    return Compose(InitTracker(keys.IS_INIT), primer)


def build_network(
    name: str,
    *,
    d_model: int = 256,
    heads: int = 8,
    encoder_layers: int = 1,
    decoder_layers: int = 1,
    vision_kind: str = "cnn",
    audio_kind: str = "cnn",
    location_width: int = 16,
    hidden: int = 128,
    ears: str = "mid-side",
    view: str = "resize",
    knowledge_graph: str = "paper",
    locator_checkpoint: str = "",
) -> Network:
    """The network of variant ``name``: an ``SMTActorCritic`` with the GENs it has (built over
    ``knowledge_graph``, see :func:`ksaven.kg.triples.load_graph`, and the shipped node embeddings), or a
    ``Seq2SeqActorCritic`` of ``hidden`` units for the AudioGoal baselines. The graph's adjacency is a buffer of
    each GEN, so a checkpoint's ``state_dict`` carries the graph it was trained with. ``locator_checkpoint``
    (a ``location_predictor`` checkpoint): the location predictor's weights, frozen (:func:`load_locator`)."""
    spec = variant(name)
    if spec.policy == "gru":
        return Seq2SeqActorCritic(
            spec, hidden=hidden, vision_kind=vision_kind, audio_kind=audio_kind, ears=ears, view=view
        )
    if spec.policy != "smt":
        raise ValueError(
            f"variant {name!r} has no network to train; the trainable variants are "
            f"{[n for n, v in VARIANTS.items() if v.policy in ('smt', 'gru')]}"
        )
    graph, embeddings = load_graph(knowledge_graph), load_node_embeddings()
    gen_v = GraphEncoderNetwork.from_graph(graph, embeddings, scored="all") if spec.gen_v else None
    gen_b = GraphEncoderNetwork.from_graph(graph, embeddings, scored="objects") if spec.gen_b else None
    net = SMTActorCritic(
        spec,
        gen_v,
        gen_b,
        d_model=d_model,
        heads=heads,
        encoder_layers=encoder_layers,
        decoder_layers=decoder_layers,
        vision_kind=vision_kind,
        audio_kind=audio_kind,
        location_width=location_width,
        ears=ears,
        view=view,
    )
    if locator_checkpoint:
        load_locator(net, locator_checkpoint)
    return net


def load_locator(net: SMTActorCritic, checkpoint: str | os.PathLike) -> None:
    """Load a ``location_predictor`` checkpoint (``ksaven.pretrain.locator``) into ``net.locator`` and freeze it
    (``requires_grad=False``: its parameter group is empty, its losses train nothing)."""
    if not Path(checkpoint).exists():
        raise FileNotFoundError(
            f"model.locator_checkpoint={checkpoint} does not exist; make it with `ksaven pretrain "
            f"locator` (recipes/pretrain_locator.py), or set model.locator_checkpoint='' to "
            f"train the predictor with the agent"
        )
    data = load_checkpoint(checkpoint, "location_predictor")
    cfg = data["model_config"]
    want = {"width": net.locator.width, "ears": net.locator.ears.ears}
    if {k: cfg.get(k) for k in want} != want:
        raise ValueError(
            f"model.locator_checkpoint={checkpoint} holds a predictor of {cfg}; this agent's has {want} "
            f"(model.location_width, model.ears): pretrain one with those settings"
        )
    net.locator.load_state_dict(data["model"])
    net.locator.requires_grad_(False)
