"""The agents of the paper's Tables 1 and 2 as data: which parts each variant has.

A variant is a composition of parts (``ksaven.modules``): the policy (``smt``, SAVi's Scene Memory
Transformer, or ``gru``, the AudioGoal seq2seq baseline), the memory-entry parts (vision encoder, GEN^v, audio
encoder, pose, previous action) and the belief-query parts (GEN^b, audio belief, location belief), whether the
location predictor has a DRR head, and how the location belief weighs a new estimate (``delta``: 0.5, or the
predicted DRR for the "+ δ_t" ablation). The paper's "only GEN" and "both GENs" rows train no DRR head, as its
appendix says. Sizes follow the paper's Table 3: K-SAVEN's memory entry is 274 = 128 + 64 + 64 + 2 + 16 and its
belief query 87 = 64 + 21 + 2; SAVi's entry is 210 (no GEN^v) and its query 23.

Examples:
    >>> spec = variant("ksaven")
    >>> spec.entry_dim, spec.query_dim, spec.drr_head, spec.delta
    (274, 87, True, 0.5)
    >>> variant("savi").entry_dim, variant("savi").query_dim
    (210, 23)
    >>> variant("ksaven-both-gens-drr-delta").delta
    'predicted-drr'
"""

from __future__ import annotations

import dataclasses

from ksaven import ontology

VISION_FEATURES = 128  # f_e^v
AUDIO_FEATURES = 64  # f_e^b
GEN_FEATURES = 64  # the pooled output of a GEN
POSE_FEATURES = 2  # the agent's (x, y) in the episode-start frame
ACTION_FEATURES = 16
LOCATION_FEATURES = 2
HEARD_FEATURES = 5  # where the held sound was heard (ksaven.transforms.held_sound.heard_offset)
#: what the policy hears while the sound is off: silence (``live``, the paper's) or the last second that sounded
#: with where it was heard (``held``: ``HoldLastSound`` in the env, ``heard_offset`` in the query)
HEARD = ("live", "held")
DELTA_FROM_DRR = "predicted-drr"  # ``delta`` of the "+ δ_t" ablation: the new estimate weighs the predicted DRR


@dataclasses.dataclass(frozen=True)
class VariantSpec:
    name: str
    policy: str  # "smt", "gru" or "random"
    gen_v: bool = False  # GEN^v on the vision scores, in the memory entry
    gen_b: bool = False  # GEN^b on the audio belief, in the belief query
    beliefs: bool = False  # the audio belief and the location belief in the query (SAVi's goal descriptor)
    drr_head: bool = False  # the location predictor also predicts DRR (an auxiliary loss)
    delta: float | str = 0.5  # weight of a new location estimate: a number, or DELTA_FROM_DRR
    category: bool = False  # reads the goal category (AudioObjectGoal only)
    row: str = ""  # the paper's name for it

    @property
    def entry_dim(self) -> int:
        """Size of a memory entry (or of the GRU's input for the seq2seq baselines)."""
        if self.policy == "random":
            return 0
        size = VISION_FEATURES + AUDIO_FEATURES + POSE_FEATURES + ACTION_FEATURES
        size += GEN_FEATURES if self.gen_v else 0
        return size + (ontology.NUM_OBJECTS if self.category else 0)

    @property
    def query_dim(self) -> int:
        """Size of the SMT decoder's query (0 without an SMT)."""
        if self.policy != "smt":
            return 0
        return (GEN_FEATURES if self.gen_b else 0) + (ontology.NUM_OBJECTS + LOCATION_FEATURES if self.beliefs else 0)

    @property
    def locator(self) -> bool:
        """Whether the network has a location predictor (an SMT's; the seq2seq baselines have none)."""
        return self.policy == "smt"


VARIANTS: dict[str, VariantSpec] = {
    v.name: v
    for v in (
        VariantSpec("random", "random", row="Random"),
        VariantSpec("audiogoal", "gru", row="AudioGoal"),
        VariantSpec("audioobjectgoal", "gru", category=True, row="AudioObjectGoal"),
        VariantSpec("savi", "smt", beliefs=True, drr_head=False, row="SAVi"),
        VariantSpec("ksaven-gen-b", "smt", gen_b=True, beliefs=True, row="K-SAVEN only-GEN^b"),
        VariantSpec("ksaven-gen-v", "smt", gen_v=True, beliefs=True, row="K-SAVEN only-GEN^v"),
        VariantSpec("ksaven-both-gens", "smt", gen_v=True, gen_b=True, beliefs=True, row="K-SAVEN both GENs"),
        VariantSpec(
            "ksaven-both-gens-drr-delta",
            "smt",
            gen_v=True,
            gen_b=True,
            beliefs=True,
            drr_head=True,
            delta=DELTA_FROM_DRR,
            row="K-SAVEN both GENs + DRR + δ_t",
        ),
        VariantSpec("ksaven", "smt", gen_v=True, gen_b=True, beliefs=True, drr_head=True, row="K-SAVEN (full)"),
    )
}


def variant(name: str) -> VariantSpec:
    """The variant called ``name`` (see :data:`VARIANTS`)."""
    if name not in VARIANTS:
        raise ValueError(f"unknown variant {name!r}; expected one of {tuple(VARIANTS)}")
    return VARIANTS[name]
