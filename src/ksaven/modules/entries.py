"""What the Scene Memory Transformer stores and asks: the memory entry and the belief query of a variant.

``MemoryEntryEncoder``: [f_e^v(rgb-d) 128 · GEN^v(vision_scores) 64 · f_e^b(spectrogram) 64 · pose (x, y) 2 ·
embedding of the previous action 16] -> the entry e_t (274 for K-SAVEN; without GEN^v, 210 for SAVi; plus the
goal category, 21, for AudioObjectGoal). ``BeliefQueryEncoder``: [GEN^b(audio_belief) 64 · audio_belief 21 ·
location belief 2] -> the query (87; 23 for SAVi). Which parts are present is the variant's
(``ksaven.modules.variants``); the GENs are passed in (built from the knowledge graph by the caller), so these
modules know nothing of graphs or files.

Examples:
    >>> import torch
    >>> from ksaven.modules.variants import variant
    >>> entry = MemoryEntryEncoder(variant("savi"))
    >>> e = entry(rgb=torch.zeros(2, 3, 128, 128, dtype=torch.uint8), depth=torch.zeros(2, 1, 128, 128),
    ...           spectrogram=torch.zeros(2, 3, 65, 26), pose=torch.zeros(2, 4), prev_action=torch.tensor([4, 1]))
    >>> e.shape
    torch.Size([2, 210])
    >>> BeliefQueryEncoder(variant("savi"))(audio_belief=torch.full((2, 21), 1 / 21), location=torch.zeros(2, 2)).shape
    torch.Size([2, 23])
"""

from __future__ import annotations

import torch
from torch import nn

from ksaven.modules.encoders import ActionEmbedding, AudioEncoder, VisionEncoder
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.variants import (
    ACTION_FEATURES,
    AUDIO_FEATURES,
    GEN_FEATURES,
    HEARD,
    HEARD_FEATURES,
    POSE_FEATURES,
    VISION_FEATURES,
    VariantSpec,
)


def _check_gen(gen: GraphEncoderNetwork | None, wanted: bool, name: str, spec: VariantSpec) -> None:
    if wanted and gen is None:
        raise ValueError(f"variant {spec.name!r} needs {name}; pass a GraphEncoderNetwork (ksaven.modules.gen)")
    if not wanted and gen is not None:
        raise ValueError(f"variant {spec.name!r} has no {name}; do not pass one")
    if gen is not None and gen.out_features != GEN_FEATURES:
        raise ValueError(f"{name} gives {gen.out_features} features; the memory layout expects {GEN_FEATURES}")


def planar(pose: torch.Tensor) -> torch.Tensor:
    """The part of ``pose`` [..., 4] an entry holds: (x, y) [..., 2]."""
    return pose[..., :POSE_FEATURES].float()


def concatenate(*features: torch.Tensor) -> torch.Tensor:
    """The entry (or query) from its parts [..., F_i], in the order given."""
    return torch.cat(features, dim=-1)


class MemoryEntryEncoder(nn.Module):
    """The memory entry e_t of ``spec``. Args: ``gen_v`` (when the variant has GEN^v), ``vision_kind`` and
    ``audio_kind`` (``cnn`` or ``resnet``), ``ears`` (``mid-side`` or ``left-right``) and ``view`` (``resize``
    or ``crop``; see ``ksaven.modules.encoders``)."""

    def __init__(
        self,
        spec: VariantSpec,
        gen_v: GraphEncoderNetwork | None = None,
        *,
        vision_kind: str = "cnn",
        audio_kind: str = "cnn",
        ears: str = "mid-side",
        view: str = "resize",
    ):
        super().__init__()
        _check_gen(gen_v, spec.gen_v, "GEN^v", spec)
        self.spec = spec
        self.vision = VisionEncoder(VISION_FEATURES, kind=vision_kind, view=view)
        self.audio = AudioEncoder(AUDIO_FEATURES, kind=audio_kind, ears=ears)
        self.action = ActionEmbedding(ACTION_FEATURES)
        self.gen_v = gen_v
        self.out_features = spec.entry_dim

    def forward(self, *, rgb, depth, spectrogram, pose, prev_action, vision_scores=None, category=None) -> torch.Tensor:
        """The entry from tensors (the TorchRL policy composes the same parts, ``ksaven.train.policy``)."""
        parts = [self.vision(rgb, depth)]
        if self.gen_v is not None:
            if vision_scores is None:
                raise ValueError(
                    f"variant {self.spec.name!r} reads vision_scores (GEN^v); add ClassifierScores to the env"
                )
            parts.append(self.gen_v.pooled(vision_scores))
        parts += [self.audio(spectrogram), planar(pose), self.action(prev_action)]
        if self.spec.category:
            if category is None:
                raise ValueError(f"variant {self.spec.name!r} reads the goal category; add the CategorySensor")
            parts.append(category.float())
        return concatenate(*parts)


def check_heard(heard: str) -> None:
    if heard not in HEARD:
        raise ValueError(f"model.heard={heard!r}; expected one of {HEARD}")


class BeliefQueryEncoder(nn.Module):
    """The SMT decoder's query of ``spec``: [GEN^b(belief) · belief · location], as the variant has them, and
    with ``heard="held"`` where the held sound was heard (``heard_offset``, :data:`HEARD_FEATURES`)."""

    def __init__(self, spec: VariantSpec, gen_b: GraphEncoderNetwork | None = None, heard: str = "live"):
        super().__init__()
        _check_gen(gen_b, spec.gen_b, "GEN^b", spec)
        check_heard(heard)
        self.spec, self.gen_b, self.heard = spec, gen_b, heard
        self.out_features = spec.query_dim + (HEARD_FEATURES if heard == "held" else 0)

    def forward(
        self, audio_belief: torch.Tensor, location: torch.Tensor, heard_offset: torch.Tensor | None = None
    ) -> torch.Tensor:
        parts = [self.gen_b.pooled(audio_belief)] if self.gen_b is not None else []
        if self.spec.beliefs:
            parts += [audio_belief.float(), location.float()]
        if self.heard == "held":
            if heard_offset is None:
                raise ValueError("a network with model.heard='held' reads heard_offset; add HoldLastSound to the env")
            parts.append(heard_offset.float())
        return concatenate(*parts)
