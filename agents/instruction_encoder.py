"""The instruction encoder of the learned agents (VLN-CE's baselines and WS-MGMap)."""

from __future__ import annotations

import torch
import torch.nn as nn

from suite.episodes import UNK

__all__ = ["InstructionEncoder"]


class InstructionEncoder(nn.Module):
    """Word embeddings (index 0 is padding) -> (bi)LSTM over the non-padded tokens.

    Returns per-token outputs (B, L, D), the padding mask (B, L) and the final state (B, D);
    ids beyond the embedding table become UNK rather than an index error. (Which word an id
    means is the agent's concern: it re-tokenises with the checkpoint's word list,
    :func:`suite.episodes.instruction_tokens`.)
    """

    def __init__(self, vocab_size: int, embed_dim: int, hidden: int, bidirectional: bool) -> None:
        super().__init__()
        self.vocab_size = int(vocab_size)
        self.embed = nn.Embedding(self.vocab_size, int(embed_dim), padding_idx=0)
        self.lstm = nn.LSTM(int(embed_dim), int(hidden), batch_first=True, bidirectional=bidirectional)
        self.out_dim = int(hidden) * (2 if bidirectional else 1)

    def forward(self, tokens: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        tokens = tokens.long()
        tokens = torch.where(tokens >= self.vocab_size, torch.full_like(tokens, UNK), tokens)
        mask = tokens != 0
        lengths = mask.sum(1).clamp(min=1)
        L = int(lengths.max())
        tokens, mask = tokens[:, :L], mask[:, :L]
        packed = nn.utils.rnn.pack_padded_sequence(self.embed(tokens), lengths.cpu(), batch_first=True,
                                                   enforce_sorted=False)
        out, (h, _) = self.lstm(packed)
        out, _ = nn.utils.rnn.pad_packed_sequence(out, batch_first=True, total_length=L)
        final = torch.cat([h[-2], h[-1]], -1) if self.lstm.bidirectional else h[-1]
        return out, mask, final
