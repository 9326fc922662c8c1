"""The SMT actor-critic of SAVi and K-SAVEN: observations and beliefs -> action logits, value, new beliefs.

One step (``SMTActorCritic.forward``), for a variant with an SMT policy (``ksaven.modules.variants``):

1. the location predictor reads the spectrogram of the steps that sound: l̂_t (ahead, left) and the DRR;
2. the location belief l_t = δ l̂_t + (1 - δ) f_p(l_{t-1}) (held while ``silent``; l̂_t at an episode's first
   step), δ = 0.5 or the predicted DRR (``ksaven.modules.location``);
3. the memory entry e_t and the belief query are assembled (``ksaven.modules.entries``);
4. the Scene Memory Transformer attends from the query over the memory — in stage 1 the memory is e_t alone
   (S = 1, :func:`single_slot`); in stage 2 (:func:`remember`) the previous S entries come with their mask,
   e_t is pushed in as the newest (the oldest leaves; all are cleared at an episode's start) and the new
   memory is returned for the next step, in the dtype it came in (float16 halves what a rollout stores; the
   step itself computes in float32 on exactly the stored values, so PPO's re-evaluation sees the same
   numbers);
5. linear heads give 4 action logits and the value.

The beliefs are returned detached: they are state carried from step to step (a TorchRL primer), never a path
for gradients through time, so PPO minibatches of shuffled frames recompute exactly what the collector ran.
The location predictor is trained by its own losses (MSE against the privileged ``goal_rel`` and ``drr``,
``ksaven.train``), not through the policy's state.

Examples:
    >>> import torch
    >>> from ksaven.modules.variants import variant
    >>> net = SMTActorCritic(variant("savi"), d_model=32, heads=4)
    >>> out = net(rgb=torch.zeros(2, 3, 128, 128, dtype=torch.uint8), depth=torch.zeros(2, 1, 128, 128),
    ...           spectrogram=torch.zeros(2, 3, 65, 26), silent=torch.ones(2, 1, dtype=torch.bool),
    ...           pose=torch.zeros(2, 4), audio_belief=torch.full((2, 21), 1 / 21),
    ...           prev_action=torch.zeros(2, dtype=torch.long), prev_location=torch.zeros(2, 2),
    ...           prev_pose=torch.zeros(2, 4), is_init=torch.ones(2, 1, dtype=torch.bool))
    >>> out.logits.shape, out.value.shape, out.location.shape
    (torch.Size([2, 4]), torch.Size([2, 1]), torch.Size([2, 2]))
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import nn

from ksaven.modules.encoders import NUM_ACTIONS, init_heads, previous_action
from ksaven.modules.entries import BeliefQueryEncoder, MemoryEntryEncoder
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.location import LocationPredictor, location_belief
from ksaven.modules.smt import SceneMemoryTransformer
from ksaven.modules.variants import DELTA_FROM_DRR, VariantSpec


class StepOutput(NamedTuple):
    logits: torch.Tensor  # [..., 4]
    value: torch.Tensor  # [..., 1]
    location: torch.Tensor  # [..., 2], the new location belief (detached)
    entry: torch.Tensor  # [..., E], the new memory entry
    location_hat: (
        torch.Tensor
    )  # [..., 2], this step's predicted location (the auxiliary loss's; detached in the belief)
    drr_hat: torch.Tensor  # [..., 1], this step's predicted DRR (likewise)


def push_entry(memory: torch.Tensor, mask: torch.Tensor, entry: torch.Tensor, first: torch.Tensor):
    """The memory after writing ``entry`` [..., E] as its newest slot: ``memory`` [..., S, E] and ``mask`` [..., S]
    shifted by one (the oldest entry leaves), cleared first where ``first`` [..., 1] (an episode's start)."""
    keep = ~first.bool()
    memory = torch.where(keep.unsqueeze(-1), memory.to(entry.dtype), torch.zeros((), dtype=entry.dtype))
    mask = mask.bool() & keep
    memory = torch.cat([memory[..., 1:, :], entry.unsqueeze(-2)], dim=-2)
    mask = torch.cat([mask[..., 1:], torch.ones_like(mask[..., :1])], dim=-1)
    return memory, mask


def single_slot(entry: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Stage 1's memory: the entry [..., E] alone, as slots [..., 1, E] and their mask [..., 1]."""
    return entry.unsqueeze(-2), torch.ones(*entry.shape[:-1], 1, dtype=torch.bool, device=entry.device)


def remember(memory: torch.Tensor, mask: torch.Tensor, entry: torch.Tensor, first: torch.Tensor):
    """Stage 2's memory: the slots this step attends over (:func:`push_entry`, in the entry's dtype) and the memory
    the next step reads, detached and in the stored dtype of ``memory``."""
    slots, mask = push_entry(memory, mask, entry, first)
    return slots, mask, slots.detach().to(memory.dtype), mask


class BeliefUpdate(nn.Module):
    """The location belief l_t (:func:`ksaven.modules.location.location_belief`) from the predictor's estimates,
    without gradient: it is state, and the predictor learns from its own losses only. ``delta``: the weight of a
    new estimate, a number or :data:`ksaven.modules.variants.DELTA_FROM_DRR`."""

    def __init__(self, delta: float | str):
        super().__init__()
        self.delta = delta

    @torch.no_grad()
    def forward(self, prev_location, location_hat, drr_hat, prev_pose, pose, silent, is_init) -> torch.Tensor:
        delta = drr_hat.detach() if self.delta == DELTA_FROM_DRR else float(self.delta)
        return location_belief(
            prev_location, location_hat.detach(), prev_pose, pose, silent.bool(), delta, first=is_init.bool()
        )

    def extra_repr(self) -> str:
        return f"delta={self.delta}"


class SMTActorCritic(nn.Module):
    """Args:
    spec: an SMT variant (``savi``, ``ksaven-*``, ``ksaven``).
    gen_v, gen_b: the GENs the variant has (``ksaven.modules.gen``).
    d_model, heads, encoder_layers, decoder_layers: the SMT (SAVi's: 256, 8, 1, 1).
    vision_kind, audio_kind: ``cnn`` (CPU-sized) or ``resnet`` encoders.
    location_width: width of the location predictor's ResNet-18.
    ears: how the audio encoder and the location predictor read the ears, ``mid-side`` or ``left-right``
        (``ksaven.modules.encoders.EarChannels``).
    view: how the vision encoder shrinks the 128 x 128 frames to 64 x 64, ``resize`` or ``crop``
        (``ksaven.modules.encoders.fit_view``).
    heard: what it hears while the sound is off, ``live`` (silence) or ``held`` (the last sounding second, and
        ``heard_offset`` in the query; ``ksaven.transforms.held_sound``).

    Its parts are what the TorchRL policy composes (``ksaven.train.policy``); :meth:`forward` runs them on tensors
    for stage 1, the reference the policy is tested against.
    """

    #: what the network carries from step to step besides the previous action and pose (0: no recurrent state)
    recurrent_size = 0

    def __init__(
        self,
        spec: VariantSpec,
        gen_v: GraphEncoderNetwork | None = None,
        gen_b: GraphEncoderNetwork | None = None,
        *,
        d_model: int = 256,
        heads: int = 8,
        encoder_layers: int = 1,
        decoder_layers: int = 1,
        vision_kind: str = "cnn",
        audio_kind: str = "cnn",
        location_width: int = 16,
        ears: str = "mid-side",
        view: str = "resize",
        heard: str = "live",
    ):
        super().__init__()
        if spec.policy != "smt":
            raise ValueError(f"variant {spec.name!r} has no SMT policy (its policy is {spec.policy!r})")
        self.spec = spec
        self.entry = MemoryEntryEncoder(
            spec, gen_v, vision_kind=vision_kind, audio_kind=audio_kind, ears=ears, view=view
        )
        self.query = BeliefQueryEncoder(spec, gen_b, heard)
        self.heard = heard
        self.locator = LocationPredictor(width=location_width, ears=ears)
        self.belief = BeliefUpdate(spec.delta)
        self.smt = SceneMemoryTransformer(
            spec.entry_dim, self.query.out_features, d_model, heads, encoder_layers, decoder_layers
        )
        self.actor = nn.Linear(d_model, NUM_ACTIONS)
        self.critic = nn.Linear(d_model, 1)
        init_heads(self.actor, self.critic)

    def named_parts(self) -> dict[str, tuple[nn.Module, ...]]:
        """The parts the training logs report on (``ksaven.train.parameters``); GENs the variant lacks are left out."""
        entry = self.entry
        parts = {
            "vision_encoder": (entry.vision,),
            "gen_v": (entry.gen_v,),
            "audio_encoder": (entry.audio,),
            "action_embedding": (entry.action,),
            "gen_b": (self.query.gen_b,),
            "smt": (self.smt,),
            "heads": (self.actor, self.critic),
            "locator": (self.locator,),
        }
        return {name: modules for name, modules in parts.items() if None not in modules}

    def forward(
        self,
        rgb,
        depth,
        spectrogram,
        silent,
        pose,
        audio_belief,
        prev_action,
        prev_location,
        prev_pose,
        is_init,
        vision_scores=None,
        category=None,
        heard_offset=None,
    ) -> StepOutput:
        """One stage-1 step for a batch of any shape (see the module docstring); returns a :class:`StepOutput`."""
        location_hat, drr_hat = self.locator.sounding(spectrogram, silent)  # with gradient: the auxiliary losses
        location = self.belief(prev_location, location_hat, drr_hat, prev_pose, pose, silent, is_init)
        entry = self.entry(
            rgb=rgb,
            depth=depth,
            spectrogram=spectrogram,
            pose=pose,
            prev_action=previous_action(prev_action, is_init),
            vision_scores=vision_scores,
            category=category,
        )
        state = self.smt(*single_slot(entry), self.query(audio_belief, location, heard_offset))
        return StepOutput(self.actor(state), self.critic(state), location, entry, location_hat, drr_hat)
