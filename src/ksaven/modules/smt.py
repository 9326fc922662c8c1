"""The Scene Memory Transformer (Fang et al. 2019, as SAVi and K-SAVEN use it).

Memory entries ``memory [..., S, E]`` (E = 274 for K-SAVEN: f_e^v 128, GEN^v 64, f_e^b 64, pose 2, action
16; 210 for SAVi) with ``mask [..., S]`` (True where an entry holds an observation of this episode) are
projected to ``d_model`` and encoded by self-attention; a decoder attends from the projected belief query
``query [..., Q]`` (87 for K-SAVEN: GEN^b 64, audio belief 21, location belief 2) over the encoded memory, and
returns the state s_t ``[..., d_model]`` the actor and critic read. Defaults are SAVi's: d_model 256, 8
heads, one encoder and one decoder layer. torch's ``nn.TransformerEncoder/Decoder`` do the attention.

A row whose mask is all False (no entry yet, which an env that writes the current step first never
produces) attends to a zero entry instead of producing NaN.

Examples:
    >>> import torch
    >>> smt = SceneMemoryTransformer(entry_dim=274, query_dim=87, d_model=32, heads=4)
    >>> memory, mask = torch.randn(2, 5, 274), torch.tensor([[True] * 5, [True, True, False, False, False]])
    >>> smt(memory, mask, torch.randn(2, 87)).shape
    torch.Size([2, 32])
"""

from __future__ import annotations

import torch
from torch import nn


class SceneMemoryTransformer(nn.Module):
    """Args:
    entry_dim: size E of a memory entry; query_dim: size Q of the belief query.
    d_model, heads, encoder_layers, decoder_layers, feedforward, dropout: the transformer.
    """

    def __init__(
        self,
        entry_dim: int,
        query_dim: int,
        d_model: int = 256,
        heads: int = 8,
        encoder_layers: int = 1,
        decoder_layers: int = 1,
        feedforward: int | None = None,
        dropout: float = 0.0,
    ):
        super().__init__()
        if d_model % heads:
            raise ValueError(f"d_model={d_model} must be a multiple of heads={heads}")
        feedforward = feedforward or 4 * d_model
        self.entry_dim, self.query_dim, self.d_model = entry_dim, query_dim, d_model
        self.embed_memory = nn.Sequential(nn.Linear(entry_dim, d_model), nn.ReLU())
        self.embed_query = nn.Sequential(nn.Linear(query_dim, d_model), nn.ReLU())
        self.encoder = nn.TransformerEncoder(
            nn.TransformerEncoderLayer(d_model, heads, feedforward, dropout, batch_first=True),
            encoder_layers,
            enable_nested_tensor=False,
        )
        self.decoder = nn.TransformerDecoder(
            nn.TransformerDecoderLayer(d_model, heads, feedforward, dropout, batch_first=True), decoder_layers
        )

    def forward(self, memory: torch.Tensor, mask: torch.Tensor, query: torch.Tensor) -> torch.Tensor:
        if memory.shape[-1] != self.entry_dim or query.shape[-1] != self.query_dim:
            raise ValueError(
                f"memory [..., S, {self.entry_dim}] and query [..., {self.query_dim}] expected, got "
                f"{list(memory.shape)} and {list(query.shape)}"
            )
        if mask.shape != memory.shape[:-1]:
            raise ValueError(
                f"mask {list(mask.shape)} must be memory's shape without its last dim, {list(memory.shape[:-1])}"
            )
        batch, slots = memory.shape[:-2], memory.shape[-2]
        memory = memory.reshape(-1, slots, self.entry_dim)
        mask = mask.reshape(-1, slots).bool()
        empty = ~mask.any(-1)
        if empty.any():  # attend to one zero entry rather than to nothing (NaN)
            memory = torch.where(empty[:, None, None], torch.zeros_like(memory), memory)
            mask = mask.clone()
            mask[empty, 0] = True
        encoded = self.encoder(self.embed_memory(memory), src_key_padding_mask=~mask)
        target = self.embed_query(query.reshape(-1, 1, self.query_dim))
        state = self.decoder(target, encoded, memory_key_padding_mask=~mask)
        return state.reshape(*batch, self.d_model)
