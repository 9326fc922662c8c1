"""``ScoreBelief``: the running average of a classifier's scores, held while the sound is off.

``c_t = (1 - δ) ĉ_t + δ c_{t-1}`` with δ = 0.5 on probabilities (the paper's aggregation of the audio
classifier's predictions); while ``silent`` the last belief is held; an episode starts from a uniform
prior, so before the first sound the belief is uniform. The belief is an observation key of the
tensordict — the previous step's value is read from it — so resetting one sub-env (through the ``_reset``
mask) touches only its rows, and the transform works unchanged in ``ParallelEnv`` and on any env that
provides the two input keys.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, Composite
from torchrl.envs.transforms import Transform

from ksaven import keys
from ksaven.transforms.arguments import key_list
from ksaven.transforms.functional import belief_update


class ScoreBelief(Transform):
    """Args:
        in_keys: ``[scores, silent]``: the scores ĉ_t, probabilities [..., K], and a bool [..., 1], True while
            the sound is off (default ``keys.AUDIO_SCORES, keys.SILENT``).
        out_keys: ``[belief]``, the belief c_t [..., K] (default ``keys.AUDIO_BELIEF``).
        delta: the weight of the previous belief (0.5 in the paper).
        in_key, silent_key, out_key: single-key aliases of the above.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> belief = ScoreBelief()
        >>> reset = TensorDict({"audio_scores": torch.tensor([[1.0, 0.0]]), "silent": torch.tensor([[False]])}, [1])
        >>> belief._reset(None, reset)["audio_belief"]
        tensor([[0.7500, 0.2500]])
    """

    def __init__(
        self,
        in_keys: Sequence[NestedKey] | None = None,
        out_keys: NestedKey | Sequence[NestedKey] | None = None,
        delta: float = 0.5,
        *,
        in_key: NestedKey | None = None,
        silent_key: NestedKey | None = None,
        out_key: NestedKey | None = None,
    ):
        if not 0.0 <= delta <= 1.0:
            raise ValueError(f"delta must lie in [0, 1], got {delta}")
        name = type(self).__name__
        super().__init__(
            in_keys=key_list(name, "in_keys", in_keys, [in_key, silent_key], [keys.AUDIO_SCORES, keys.SILENT]),
            out_keys=key_list(name, "out_keys", out_keys, [out_key], [keys.AUDIO_BELIEF]),
        )
        self.delta = float(delta)

    def _update(self, previous: torch.Tensor, source: TensorDictBase) -> torch.Tensor:
        scores, silent = source.get(self.in_keys[0]), source.get(self.in_keys[1])
        return belief_update(previous, scores, silent.to(torch.bool), self.delta)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        scores = tensordict_reset.get(self.in_keys[0])
        prior = torch.full_like(scores, 1.0 / scores.shape[-1])
        return tensordict_reset.set(self.out_keys[0], self._update(prior, tensordict_reset))

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        previous = tensordict.get(self.out_keys[0])
        return next_tensordict.set(self.out_keys[0], self._update(previous, next_tensordict))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        raise RuntimeError(
            f"{type(self).__name__} carries state from step to step: use it in an env (TransformedEnv), "
            f"or call belief_update from ksaven.transforms.functional on your own tensors"
        )

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        source = observation_spec[self.in_keys[0]]
        observation_spec[self.out_keys[0]] = Bounded(
            0.0, 1.0, shape=source.shape, dtype=torch.float32, device=source.device
        )
        return observation_spec
