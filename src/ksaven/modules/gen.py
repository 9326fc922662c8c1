"""Graph Encoder Networks (GEN^v, GEN^b): graph convolutions over the knowledge graph.

``H^(l+1) = σ(Ã H^(l) W^(l))`` (Kipf and Welling), ``H^(0) = X`` with one row per vertex,
``X_v = [node embedding of v; score of v]``. GEN^v scores all 45 vertices with the vision classifier's
21 object and 24 region scores; GEN^b puts the audio belief on the 21 object vertices and 0 on the 24
regions (``scored="objects"``). The output is F features per vertex and their mean, the graph vector
the policy uses (64 and 64 by default; 3 layers, ReLU, as in the paper).

Initialisation (``init``): ``torch``, the default, is PyTorch's ``nn.Linear`` one (uniform in ±1/sqrt(fan_in), the
score's row of ``W^(0)`` likewise). An embedding row is E numbers of norm 1 and the score a single number in
[0, 1] (a softmax over 21 objects puts about 0.05 on each), so under it the score's share of a vertex's
first-layer features is its value over the embedding's norm, a few hundredths, and the pooled graph vector
barely varies with what the agent sees. ``glorot`` is Kipf and Welling's initialisation (Glorot uniform for every
``W^(l)``) with the score's row drawn ``sqrt(E)`` times wider, so a score moves a vertex's features about as
much as its name does; at the quickstart's budget it did not help (docs/learning.md), so it is an option.

The first layer is computed as ``Ã E W_e + (Ã s) w_s`` — the same product as ``Ã [E; s] W`` — so the
constant embeddings ``E`` are not copied over the batch; every layer is one batched matrix product, with
no loop over the batch.

Examples:
    >>> import torch
    >>> from ksaven.kg import KnowledgeGraph
    >>> from ksaven.kg.embeddings import load_node_embeddings
    >>> from ksaven.modules.gen import GraphEncoderNetwork
    >>> graph = KnowledgeGraph.from_tables()
    >>> gen = GraphEncoderNetwork.from_graph(graph, load_node_embeddings(), scored="objects")
    >>> vertices, pooled = gen(torch.rand(8, 21))   # audio belief [B, 21]
    >>> vertices.shape, pooled.shape
    (torch.Size([8, 45, 64]), torch.Size([8, 64]))
"""

from __future__ import annotations

import math

import torch
from torch import nn

from ksaven import ontology

SCORED = ("all", "objects")
INITS = ("torch", "glorot")


class GraphEncoderNetwork(nn.Module):
    """A GEN over a fixed graph with fixed node embeddings.

    Args:
        adjacency: Ã, float [V, V] (normalised, self-loops included), e.g. ``graph.normalized_adjacency()``.
        node_features: float [V, E], the node embeddings, rows in the adjacency's vertex order.
        scored: ``all`` (scores [..., V], one per vertex) or ``objects`` (scores [..., 21] on the first 21
            vertices, the objects, and 0 on the rest).
        hidden: width of the hidden layers.
        out_features: F, the width of the output per vertex and of the pooled vector.
        num_layers: L >= 1.
        init: ``torch`` (PyTorch's default) or ``glorot`` (Kipf's, the score's row widened; the module docstring).

    Shapes: scores [..., S] -> vertex features [..., V, F] and pooled [..., F].
    """

    def __init__(
        self,
        adjacency: torch.Tensor,
        node_features: torch.Tensor,
        *,
        scored: str = "all",
        hidden: int = 64,
        out_features: int = 64,
        num_layers: int = 3,
        init: str = "torch",
    ):
        super().__init__()
        adjacency = torch.as_tensor(adjacency, dtype=torch.float32)
        node_features = torch.as_tensor(node_features, dtype=torch.float32)
        v = adjacency.shape[0]
        if adjacency.shape != (v, v):
            raise ValueError(f"adjacency must be square, got shape {tuple(adjacency.shape)}")
        if node_features.ndim != 2 or node_features.shape[0] != v:
            raise ValueError(f"node_features must be [{v}, E] to match the adjacency, got {tuple(node_features.shape)}")
        if scored not in SCORED:
            raise ValueError(f"scored must be one of {SCORED}, got {scored!r}")
        if num_layers < 1:
            raise ValueError(f"num_layers must be at least 1, got {num_layers}")
        if init not in INITS:
            raise ValueError(f"init must be one of {INITS}, got {init!r}")
        self.scored = scored
        self.num_scores = v if scored == "all" else ontology.NUM_OBJECTS
        self.register_buffer("adjacency", adjacency)
        self.register_buffer("node_features", node_features)
        widths = [hidden] * (num_layers - 1) + [out_features]
        self.embed = nn.Linear(node_features.shape[1], widths[0], bias=False)  # W^(0) rows of the embeddings
        self.score = nn.Parameter(torch.empty(widths[0]))  # W^(0) row of the score
        nn.init.uniform_(
            self.score, -1.0 / (node_features.shape[1] + 1) ** 0.5, 1.0 / (node_features.shape[1] + 1) ** 0.5
        )
        self.layers = nn.ModuleList(nn.Linear(a, b, bias=False) for a, b in zip(widths[:-1], widths[1:]))
        if init == "glorot":
            embedding_size = node_features.shape[1]
            bound = math.sqrt(6.0 / (embedding_size + 1 + widths[0]))  # Glorot over W^(0), [E + 1, width]
            nn.init.uniform_(self.embed.weight, -bound, bound)
            wide = bound * math.sqrt(embedding_size)  # one score against an embedding of norm 1 (module docstring)
            nn.init.uniform_(self.score, -wide, wide)
            for layer in self.layers:
                nn.init.xavier_uniform_(layer.weight)
        self.activation = nn.ReLU()
        self.out_features = out_features

    @classmethod
    def from_graph(cls, graph, embeddings, **kwargs) -> GraphEncoderNetwork:
        """A GEN over ``graph`` (a ``KnowledgeGraph``) with ``embeddings`` (``NodeEmbeddings``) in its vertex order."""
        features = torch.as_tensor(embeddings.for_vertices(graph.vertices))
        return cls(graph.normalized_adjacency(), features, **kwargs)

    @property
    def num_vertices(self) -> int:
        return self.adjacency.shape[0]

    def vertex_scores(self, scores: torch.Tensor) -> torch.Tensor:
        """[..., V]: the scores laid out on the vertices (zeros on unscored ones)."""
        if scores.shape[-1] != self.num_scores:
            raise ValueError(
                f"expected {self.num_scores} scores in the last dimension (scored={self.scored!r}), "
                f"got shape {tuple(scores.shape)}"
            )
        if self.scored == "all":
            return scores
        pad = scores.new_zeros(*scores.shape[:-1], self.num_vertices - self.num_scores)
        return torch.cat([scores, pad], dim=-1)

    def forward(self, scores: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        s = self.vertex_scores(scores).to(self.adjacency.dtype)
        a = self.adjacency
        # layer 0: Ã [E; s] W = Ã E W_e + (Ã s) w_s
        h = self.activation(a @ self.embed(self.node_features) + (s @ a.T).unsqueeze(-1) * self.score)
        for layer in self.layers:
            h = self.activation(layer(a @ h))
        return h, h.mean(dim=-2)

    def pooled(self, scores: torch.Tensor) -> torch.Tensor:
        """The graph's embedding [..., out_features], what the memory entry and the belief query take."""
        return self(scores)[1]
