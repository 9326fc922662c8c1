"""The actor-critic as TorchRL modules: a ``ProbabilisticActor`` and a critic sharing one network, and the
primers that carry the policy's state (previous action, location belief, the pose it is expressed in).

A network's step is a ``TensorDictSequential`` of keyed parts (:func:`network_step`): for an SMT variant the
location predictor, the belief update, the memory entry's parts (f_e^v, GEN^v, f_e^b, pose, previous action),
the memory, the query, the SMT and the heads, each reading and writing keys of ``ksaven.keys``. A variant is a
different list of parts (SAVi has no GEN^v part; stage 2 reads ``vision_gen`` where stage 1 runs GEN^v and
pushes the entry into a scene memory where stage 1 attends over the entry alone; the seq2seq baselines have a
GRU where the SMT is), never a branch on which inputs exist.

``make_actor_critic(net)`` returns ``ActorCritic(policy, actor, critic, value_readout)``: the actor reads the
observation and state keys, writes ``logits``, samples ``action`` with its ``action_log_prob`` (a categorical
over the four actions), and writes the state of the next step under ``"next"`` (``prev_action`` = this
action, ``location_belief``, ``prev_pose``); the critic writes ``state_value``; ``policy`` is the actor
followed by the copy of the action into the next step's state, what a collector runs. All run the same
``SMTActorCritic``. The network computes its value and the location predictor's estimates in the same pass
as its logits, so the actor writes them too (``value_estimate``, ``location_estimate``, ``drr_estimate``)
and ``value_readout`` copies the value into ``state_value``: ``ClipPPOLoss(actor, value_readout)`` (see
``ksaven.train.update``) runs the network once per minibatch, not once for the actor and again for the critic.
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
from ksaven.modules.actor_critic import SMTActorCritic, remember, single_slot
from ksaven.modules.entries import MemoryEntryEncoder, check_heard, concatenate, planar
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.seq2seq import Seq2SeqActorCritic
from ksaven.modules.variants import VARIANTS, variant

Network = SMTActorCritic | Seq2SeqActorCritic


class Method(nn.Module):
    """A method of ``module`` as a module of its own, so a ``TensorDictModule`` over it holds ``module``'s
    parameters (a bound method would hide them from the PPO loss and the optimiser)."""

    def __init__(self, module: nn.Module, name: str):
        super().__init__()
        self.module, self.name = module, name

    def forward(self, *args):
        return getattr(self.module, self.name)(*args)

    def extra_repr(self) -> str:
        return self.name


def _float(x: torch.Tensor) -> torch.Tensor:
    return x.float()


def _copy(x: torch.Tensor) -> torch.Tensor:
    return x.clone()


def _detach(x: torch.Tensor) -> torch.Tensor:
    return x.detach()


def _identity(x: torch.Tensor) -> torch.Tensor:
    return x


def entry_parts(entry: MemoryEntryEncoder, memory_size: int = 1) -> list[TensorDictModule]:
    """The memory entry ``memory_entry`` from its parts, in the layout of ``MemoryEntryEncoder``: f_e^v, GEN^v
    (run here on ``vision_scores``; in stage 2, frozen, it runs in the env and its ``vision_gen`` is read), f_e^b,
    the pose, the previous action (and the category for AudioObjectGoal)."""
    parts = [TensorDictModule(entry.vision, in_keys=[keys.RGB, keys.DEPTH], out_keys=[keys.VISION_FEATURES])]
    features = [keys.VISION_FEATURES]
    if entry.gen_v is not None:
        parts.append(
            TensorDictModule(_float, in_keys=[keys.VISION_GEN], out_keys=[keys.GEN_V_FEATURES])
            if memory_size > 1
            else TensorDictModule(
                Method(entry.gen_v, "pooled"), in_keys=[keys.VISION_SCORES], out_keys=[keys.GEN_V_FEATURES]
            )
        )
        features.append(keys.GEN_V_FEATURES)
    parts += [
        TensorDictModule(entry.audio, in_keys=[keys.SPECTROGRAM], out_keys=[keys.AUDIO_FEATURES]),
        TensorDictModule(planar, in_keys=[keys.POSE], out_keys=[keys.POSE_FEATURES]),
        TensorDictModule(
            Method(entry.action, "previous"), in_keys=[keys.PREV_ACTION, keys.IS_INIT], out_keys=[keys.ACTION_FEATURES]
        ),
    ]
    features += [keys.AUDIO_FEATURES, keys.POSE_FEATURES, keys.ACTION_FEATURES]
    if entry.spec.category:
        parts.append(TensorDictModule(_float, in_keys=[keys.CATEGORY], out_keys=[keys.CATEGORY_FEATURES]))
        features.append(keys.CATEGORY_FEATURES)
    return [*parts, TensorDictModule(concatenate, in_keys=features, out_keys=[keys.MEMORY_ENTRY])]


def smt_parts(net: SMTActorCritic, memory_size: int = 1) -> list[TensorDictModule]:
    """The SMT step (``ksaven.modules.actor_critic``) as keyed parts: hear, update the belief, the entry, the memory
    (the entry alone in stage 1; the scene memory of ``memory_size`` entries in stage 2), the query, the SMT, the
    heads. It writes ``logits``, ``value_estimate``, the predictor's estimates and the next step's state."""
    if memory_size > 1:
        memory = TensorDictModule(
            remember,
            in_keys=[keys.MEMORY, keys.MEMORY_MASK, keys.MEMORY_ENTRY, keys.IS_INIT],
            out_keys=[
                keys.MEMORY_SLOTS,
                keys.MEMORY_SLOTS_MASK,
                (keys.NEXT, keys.MEMORY),
                (keys.NEXT, keys.MEMORY_MASK),
            ],
        )
    else:
        memory = TensorDictModule(
            single_slot, in_keys=[keys.MEMORY_ENTRY], out_keys=[keys.MEMORY_SLOTS, keys.MEMORY_SLOTS_MASK]
        )
    return [
        TensorDictModule(
            Method(net.locator, "sounding"),
            in_keys=[keys.SPECTROGRAM, keys.SILENT],
            out_keys=[keys.LOCATION_ESTIMATE, keys.DRR_ESTIMATE],
        ),
        TensorDictModule(
            net.belief,
            in_keys=[
                keys.LOCATION_BELIEF,
                keys.LOCATION_ESTIMATE,
                keys.DRR_ESTIMATE,
                keys.PREV_POSE,
                keys.POSE,
                keys.SILENT,
                keys.IS_INIT,
            ],
            out_keys=[(keys.NEXT, keys.LOCATION_BELIEF)],
        ),
        *entry_parts(net.entry, memory_size),
        memory,
        TensorDictModule(
            net.query,
            in_keys=[keys.AUDIO_BELIEF, (keys.NEXT, keys.LOCATION_BELIEF)]
            + ([keys.HEARD_OFFSET] if net.heard == "held" else []),
            out_keys=[keys.BELIEF_QUERY],
        ),
        TensorDictModule(
            net.smt,
            in_keys=[keys.MEMORY_SLOTS, keys.MEMORY_SLOTS_MASK, keys.BELIEF_QUERY],
            out_keys=[keys.STATE_FEATURES],
        ),
        *_heads(net),
    ]


def gru_parts(net: Seq2SeqActorCritic, memory_size: int = 1) -> list[TensorDictModule]:
    """The seq2seq baselines' step as keyed parts: the entry, the GRU (its state restarted at an episode's
    start), the heads. It writes ``logits``, ``value_estimate`` and the next ``recurrent_state``."""
    if memory_size > 1:
        raise ValueError(f"variant {net.spec.name!r} has no scene memory; memory_size must be 1")
    return [
        *entry_parts(net.entry),
        TensorDictModule(
            net.gru, in_keys=[keys.MEMORY_ENTRY, keys.RECURRENT_STATE, keys.IS_INIT], out_keys=[keys.STATE_FEATURES]
        ),
        TensorDictModule(_detach, in_keys=[keys.STATE_FEATURES], out_keys=[(keys.NEXT, keys.RECURRENT_STATE)]),
        *_heads(net),
    ]


def _heads(net: Network) -> list[TensorDictModule]:
    return [
        TensorDictModule(net.actor, in_keys=[keys.STATE_FEATURES], out_keys=[keys.LOGITS]),
        TensorDictModule(net.critic, in_keys=[keys.STATE_FEATURES], out_keys=[keys.VALUE_ESTIMATE]),
    ]


#: each policy kind's step (``VariantSpec.policy``)
STEPS = {"smt": smt_parts, "gru": gru_parts}


def network_step(net: Network, memory_size: int = 1) -> TensorDictSequential:
    """``net``'s step as a ``TensorDictSequential`` of keyed parts (:data:`STEPS`), returning only what the
    loss and the next step read: the parts' intermediate keys are dropped."""
    parts = STEPS[net.spec.policy](net, memory_size)
    written = [key for part in parts for key in part.out_keys]
    return TensorDictSequential(*parts, selected_out_keys=[key for key in written if key not in keys.POLICY_INTERNAL])


def input_keys(net: Network, memory_size: int = 1) -> list[str]:
    """The TensorDict keys ``net`` reads, for its variant (``vision_scores`` for GEN^v, ``category`` for
    AudioObjectGoal); in stage 2 (``memory_size`` > 1) GEN^v is frozen and runs in the env, so the network
    reads its output, ``vision_gen``, instead of the scores."""
    return list(network_step(net, memory_size).in_keys)


class ActorCritic(NamedTuple):
    policy: TensorDictSequential  # what a collector runs: the actor, then the action copied into the next state
    actor: ProbabilisticActor  # what ClipPPOLoss re-evaluates; it also writes the value and location estimates
    critic: TensorDictSequential  # writes state_value from the observation (GAE)
    value_readout: TensorDictModule  # state_value from the actor's pass on the same tensordict (the PPO loss)


def make_actor_critic(net: Network, memory_size: int = 1) -> ActorCritic:
    """TorchRL actor and critic over ``net`` (see the module docstring); ``memory_size`` > 1 (stage 2) makes the
    SMT read and write a scene memory of that many entries (``memory``, ``memory_mask``)."""
    step = network_step(net, memory_size)
    carry_pose = TensorDictModule(_copy, in_keys=[keys.POSE], out_keys=[(keys.NEXT, keys.PREV_POSE)])
    actor = ProbabilisticActor(
        TensorDictSequential(step, carry_pose),
        in_keys=[keys.LOGITS],
        out_keys=[keys.ACTION],
        distribution_class=torch.distributions.Categorical,
        return_log_prob=True,
    )
    readout = TensorDictModule(_identity, in_keys=[keys.VALUE_ESTIMATE], out_keys=[keys.STATE_VALUE])
    critic = TensorDictSequential(network_step(net, memory_size), readout, selected_out_keys=[keys.STATE_VALUE])
    carry_action = TensorDictModule(_copy, in_keys=[keys.ACTION], out_keys=[(keys.NEXT, keys.PREV_ACTION)])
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
    heard: str = "live",
    knowledge_graph: str = "paper",
    locator_checkpoint: str = "",
    gen_init: str = "torch",
) -> Network:
    """The network of variant ``name``: an ``SMTActorCritic`` with the GENs it has (built over
    ``knowledge_graph``, see :func:`ksaven.kg.triples.load_graph`, and the shipped node embeddings), or a
    ``Seq2SeqActorCritic`` of ``hidden`` units for the AudioGoal baselines. The graph's adjacency is a buffer of
    each GEN, so a checkpoint's ``state_dict`` carries the graph it was trained with. ``locator_checkpoint``
    (a ``location_predictor`` checkpoint): the location predictor's weights, frozen (:func:`load_locator`).
    ``heard="held"`` (the SMT agents only): the held sound's offset in the query (``ksaven.transforms.held_sound``).
    ``gen_init``: the GENs' initialisation (``ksaven.modules.gen``)."""
    spec = variant(name)
    check_heard(heard)
    if spec.policy == "gru":
        if heard != "live":
            raise ValueError(f"model.heard={heard!r}: the GRU baseline {name!r} hears live sound only; use 'live'")
        return Seq2SeqActorCritic(
            spec, hidden=hidden, vision_kind=vision_kind, audio_kind=audio_kind, ears=ears, view=view
        )
    if spec.policy != "smt":
        raise ValueError(
            f"variant {name!r} has no network to train; the trainable variants are "
            f"{[n for n, v in VARIANTS.items() if v.policy in ('smt', 'gru')]}"
        )
    graph, embeddings = load_graph(knowledge_graph), load_node_embeddings()
    gen_v = GraphEncoderNetwork.from_graph(graph, embeddings, scored="all", init=gen_init) if spec.gen_v else None
    gen_b = GraphEncoderNetwork.from_graph(graph, embeddings, scored="objects", init=gen_init) if spec.gen_b else None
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
        heard=heard,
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
