"""``GraphEmbedding``: a frozen Graph Encoder Network as a TorchRL transform.

Stage 2 freezes GEN^v (one of the paper's "vision networks"), so its output can be computed in the env
pipeline instead of the policy: ``vision_scores [..., 45] -> vision_gen [..., 64]``. Other projects can use
it on their own envs: it reads and writes one key each, and imports nothing from ``ksaven.envs``.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from ksaven import keys
from ksaven.modules.gen import GraphEncoderNetwork


class GraphEmbedding(Transform):
    """Write ``gen(scores)``'s pooled graph vector; the GEN is put in ``eval()`` with ``requires_grad_(False)``
    here and stays so (``train()`` does not unfreeze it).

    Args:
        gen: the trained GEN.
        in_key: its input, scores [..., S] (S = 45 for ``scored="all"``, 21 for ``"objects"``).
        out_key: where the graph vector [..., F] goes.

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

    def __init__(self, gen: GraphEncoderNetwork, in_key: str = keys.VISION_SCORES, out_key: str = keys.VISION_GEN):
        super().__init__(in_keys=[in_key], out_keys=[out_key])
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
