"""``GraphEmbedding``: a frozen Graph Encoder Network as a TorchRL transform.

Stage 2 freezes GEN^v (one of the paper's "vision networks"), so its output can be computed in the env
pipeline instead of the policy: ``vision_scores [..., 45] -> vision_gen [..., 64]``. Other projects can use
it on their own envs: it reads and writes one key each, and imports nothing from ``ksaven.envs``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from ksaven import keys
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.transforms.arguments import key_list


class GraphEmbedding(Transform):
    """Write ``gen(scores)``'s pooled graph vector; the GEN is put in ``eval()`` with ``requires_grad_(False)``
    here and stays so (``train()`` does not unfreeze it).

    Args:
        gen: the trained GEN.
        in_keys: ``[scores]``, its input [..., S] (S = 45 for ``scored="all"``, 21 for ``"objects"``; default
            ``keys.VISION_SCORES``).
        out_keys: ``[embedding]``, where the graph vector [..., F] goes (default ``keys.VISION_GEN``).
        in_key, out_key: single-key aliases of the above.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from ksaven.kg import KnowledgeGraph
        >>> from ksaven.kg.embeddings import load_node_embeddings
        >>> gen = GraphEncoderNetwork.from_graph(KnowledgeGraph.from_tables(), load_node_embeddings())
        >>> t = GraphEmbedding(gen)
        >>> t(TensorDict({"vision_scores": torch.rand(2, 4, 45)}, batch_size=[2, 4]))["vision_gen"].shape
        torch.Size([2, 4, 64])
    """

    def __init__(
        self,
        gen: GraphEncoderNetwork,
        in_keys: NestedKey | Sequence[NestedKey] | None = None,
        out_keys: NestedKey | Sequence[NestedKey] | None = None,
        *,
        in_key: NestedKey | None = None,
        out_key: NestedKey | None = None,
    ):
        name = type(self).__name__
        super().__init__(
            in_keys=key_list(name, "in_keys", in_keys, [in_key], [keys.VISION_SCORES]),
            out_keys=key_list(name, "out_keys", out_keys, [out_key], [keys.VISION_GEN]),
        )
        self.gen = gen.eval().requires_grad_(False)

    def train(self, mode: bool = True) -> GraphEmbedding:
        super().train(mode)
        self.gen.eval()
        return self

    def _apply_transform(self, scores: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return self.gen(scores)[1]

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        source = observation_spec[self.in_keys[0]]
        observation_spec[self.out_keys[0]] = Unbounded(
            shape=(*source.shape[:-1], self.gen.out_features), dtype=torch.float32, device=source.device
        )
        return observation_spec
