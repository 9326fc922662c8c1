"""The AudioGoal and AudioObjectGoal baselines: a GRU over [f_e^v · f_e^b · pose · previous action (· goal
category)], with actor and critic heads (SoundSpaces' seq2seq agents; SAVi's Table 1 rows).

The hidden state is carried from step to step as detached policy state, like the SMT agents' beliefs, and
reset to zeros at an episode's first step; PPO then trains one GRU step per stored frame (truncated
backpropagation of one step), the price of frame-level minibatches.

Examples:
    >>> import torch
    >>> from ksaven.modules.variants import variant
    >>> net = Seq2SeqActorCritic(variant("audiogoal"), hidden=32)
    >>> out = net(rgb=torch.zeros(2, 3, 128, 128, dtype=torch.uint8), depth=torch.zeros(2, 1, 128, 128),
    ...           spectrogram=torch.zeros(2, 3, 65, 26), pose=torch.zeros(2, 4), prev_action=torch.zeros(2).long(),
    ...           hidden=torch.zeros(2, 32), is_init=torch.ones(2, 1, dtype=torch.bool))
    >>> out.logits.shape, out.value.shape, out.hidden.shape
    (torch.Size([2, 4]), torch.Size([2, 1]), torch.Size([2, 32]))
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import nn

from ksaven.modules.encoders import NUM_ACTIONS, init_heads, previous_action
from ksaven.modules.entries import MemoryEntryEncoder
from ksaven.modules.variants import VariantSpec


class RecurrentStepOutput(NamedTuple):
    logits: torch.Tensor  # [..., 4]
    value: torch.Tensor  # [..., 1]
    hidden: torch.Tensor  # [..., H], the next hidden state (detached)


class EpisodeGRUCell(nn.GRUCell):
    """A ``GRUCell`` over inputs [..., I] of any batch shape, whose state restarts from zeros where ``is_init``
    [..., 1] (an episode's first step)."""

    def forward(self, x: torch.Tensor, hidden: torch.Tensor, is_init: torch.Tensor) -> torch.Tensor:
        hidden = torch.where(is_init.bool(), torch.zeros_like(hidden), hidden)
        batch = x.shape[:-1]
        h = super().forward(x.reshape(-1, x.shape[-1]), hidden.reshape(-1, self.hidden_size))
        return h.reshape(*batch, self.hidden_size)


class Seq2SeqActorCritic(nn.Module):
    """Args: spec (``audiogoal`` or ``audioobjectgoal``), hidden (the GRU's size), vision_kind, audio_kind, ears.

    Its parts are what the TorchRL policy composes (``ksaven.train.policy``); :meth:`forward` runs them on tensors,
    the reference the policy is tested against."""

    #: what it hears while the sound is off: silence (a GRU carries the past itself)
    heard = "live"

    def __init__(
        self,
        spec: VariantSpec,
        *,
        hidden: int = 128,
        vision_kind: str = "cnn",
        audio_kind: str = "cnn",
        ears: str = "mid-side",
        view: str = "resize",
    ):
        super().__init__()
        if spec.policy != "gru":
            raise ValueError(f"variant {spec.name!r} is not a seq2seq baseline (its policy is {spec.policy!r})")
        self.spec = spec
        self.entry = MemoryEntryEncoder(spec, vision_kind=vision_kind, audio_kind=audio_kind, ears=ears, view=view)
        self.gru = EpisodeGRUCell(spec.entry_dim, hidden)
        self.actor = nn.Linear(hidden, NUM_ACTIONS)
        self.critic = nn.Linear(hidden, 1)
        init_heads(self.actor, self.critic)

    @property
    def recurrent_size(self) -> int:
        """The size of the state carried from step to step (``recurrent_state``)."""
        return self.gru.hidden_size

    def named_parts(self) -> dict[str, tuple[nn.Module, ...]]:
        """The parts the training logs report on (``ksaven.train.parameters``)."""
        entry = self.entry
        return {
            "vision_encoder": (entry.vision,),
            "audio_encoder": (entry.audio,),
            "action_embedding": (entry.action,),
            "gru": (self.gru,),
            "heads": (self.actor, self.critic),
        }

    def forward(
        self, rgb, depth, spectrogram, pose, prev_action, hidden, is_init, category=None
    ) -> RecurrentStepOutput:
        x = self.entry(
            rgb=rgb,
            depth=depth,
            spectrogram=spectrogram,
            pose=pose,
            prev_action=previous_action(prev_action, is_init),
            category=category,
        )
        h = self.gru(x, hidden, is_init)
        return RecurrentStepOutput(self.actor(h), self.critic(h), h.detach())
