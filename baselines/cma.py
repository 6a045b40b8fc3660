"""VLN-CE's Cross-Modal Attention (CMA) baseline, and LAW (the same network, path-aligned expert).

Architecture (VLN-CE, docs/design.md "Reference points"):
  * instruction: 50-d learned embeddings -> bidirectional LSTM, 256 per token;
  * GRU1 (512) on [rgb 256 (pooled U-Net bottleneck), depth 128, previous action 32];
  * the GRU1 state attends over the tokens -> text vector;
  * the text vector attends over the 7x7 RGB cells and the 7x7 depth cells, keys and values
    linear in the cell features (VLN-CE's 1x1 ``rgb_kv`` / ``depth_kv``), one query for both;
  * GRU2 (512) on [GRU1 state, text, attended rgb, attended depth, previous action], compressed
    by a linear layer first, as VLN-CE does; 4-way head and progress monitor on GRU2's output.

Attention is scaled dot product with learned key projections and a padding mask over tokens.
Because the cell keys and values are linear, ``CellAttention`` never projects the 49 cells: the
query is mapped back to feature space (``q . W x = (W^T q) . x``; the key bias adds the same
score to every cell and cancels in the softmax) and the value projection is applied once to the
attention-weighted mean of the raw cells. The result is that of projecting every cell, at
about 1.5x the CMA training throughput (``benchmarks/train_throughput.py``; figures in
docs/results.md "Training throughput"). The earlier network had a ReLU on the cell values,
which VLN-CE has not, and could not take this shortcut.
GRU1's inputs do not depend on its own state, so training runs both GRUs over whole padded
trajectories with no per-step Python loop; the agent runs the same modules with ``T = 1``.

LAW (Raychaudhuri et al. 2021) changes only the supervision: the expert heads for the nearest
reference-path node more than 0.5 m ahead (``Oracle.path_aligned_action``), so the agent is
taught to follow the described path, not the shortest one.
"""

from __future__ import annotations

import math
from typing import ClassVar

import torch
import torch.nn as nn

from agents.instruction_encoder import InstructionEncoder
from agents.learners import register_learner
from baselines.imitation import BaselineLearner
from baselines.seq2seq import LearnedAgent
from core.actions import NUM_ACTIONS
from suite.agents import register_agent

__all__ = ["CellAttention", "CMAPolicy", "CMAAgent", "LAWAgent", "CMALearner", "LAWLearner"]


def attend(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
    """q (..., d), k (..., N, d), v (..., N, c), mask (..., N) True = keep -> (..., c)."""
    scores = (k @ q.unsqueeze(-1)).squeeze(-1) / math.sqrt(q.shape[-1])
    if mask is not None:
        scores = scores.masked_fill(~mask, float("-inf"))
    return (torch.softmax(scores, -1).unsqueeze(-2) @ v).squeeze(-2)


class CellAttention(nn.Module):
    """A query attends over feature-map cells with linear keys ``W_k x + b_k`` and values ``W_v x + b_v``.

    ``forward(q (..., d), cells (..., C, N)) -> (..., out_dim)`` equals
    ``attend(q, key(x_i), value(x_i))`` over the cells ``x_i`` (tested), computed without
    projecting every cell.
    """

    def __init__(self, in_dim: int, query_dim: int, out_dim: int) -> None:
        super().__init__()
        self.key = nn.Linear(in_dim, query_dim)
        self.value = nn.Linear(in_dim, out_dim)

    def forward(self, q: torch.Tensor, cells: torch.Tensor) -> torch.Tensor:
        q_in = (q @ self.key.weight) / math.sqrt(q.shape[-1])               # (..., C)
        weights = torch.softmax((q_in.unsqueeze(-2) @ cells).squeeze(-2), -1)  # (..., N)
        return self.value((cells @ weights.unsqueeze(-1)).squeeze(-1))


class CMAPolicy(nn.Module):
    uses_rgb_map: ClassVar[bool] = True

    def __init__(self, dims: dict[str, int], vocab_size: int = 2504, embed_dim: int = 50, instr_hidden: int = 128,
                 rgb_dim: int = 256, depth_dim: int = 128, prev_action_dim: int = 32, hidden: int = 512,
                 attn_dim: int = 128, bump: bool = False) -> None:
        super().__init__()
        self.bump = bool(bump)
        self.instr = InstructionEncoder(vocab_size, embed_dim, instr_hidden, bidirectional=True)
        t = self.instr.out_dim
        self.rgb_fc = nn.Sequential(nn.Linear(dims["rgb"], rgb_dim), nn.ReLU())
        self.depth_fc = nn.Sequential(nn.Linear(dims["depth"], depth_dim), nn.ReLU())
        # 0 = start, a + 1 = action a, and BLOCKED (baselines.imitation.prev_token) when bump
        self.prev_embed = nn.Embedding(NUM_ACTIONS + 1 + int(self.bump), prev_action_dim)
        self.gru1 = nn.GRU(rgb_dim + depth_dim + prev_action_dim, hidden)
        self.state_q = nn.Linear(hidden, attn_dim)
        self.text_k = nn.Linear(t, attn_dim)
        self.text_q = nn.Linear(t, attn_dim)
        self.rgb_att = CellAttention(dims["rgb_map"], attn_dim, rgb_dim)
        self.depth_att = CellAttention(dims["depth_map"], attn_dim, depth_dim)
        self.compress = nn.Sequential(nn.Linear(hidden + t + rgb_dim + depth_dim + prev_action_dim, hidden), nn.ReLU())
        self.gru2 = nn.GRU(hidden, hidden)
        self.action_head = nn.Linear(hidden, NUM_ACTIONS)
        self.progress_head = nn.Linear(hidden, 1)
        self.hidden_size = int(hidden)

    def encode_instruction(self, tokens: torch.Tensor) -> dict[str, torch.Tensor]:
        out, mask, _ = self.instr(tokens)
        return {"tokens": out, "mask": mask, "keys": self.text_k(out)}

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> torch.Tensor:
        return torch.zeros(2, batch, self.hidden_size, device=device)

    def forward(self, instr: dict[str, torch.Tensor], feats: dict[str, torch.Tensor], prev_actions: torch.Tensor,
                state: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """feats: rgb (T, B, C), depth (T, B, C), rgb_map (T, B, C, 7, 7), depth_map (T, B, C, 7, 7);
        prev_actions (T, B): tokens of baselines.imitation.prev_token, 0 = start.
        Returns logits (T, B, 4), progress (T, B), state (2, B, H)."""
        T, B = feats["rgb"].shape[:2]
        if state is None:
            state = self.initial_state(B, feats["rgb"].device)
        pa = self.prev_embed(prev_actions.long())
        rgb, depth = self.rgb_fc(feats["rgb"]), self.depth_fc(feats["depth"])
        h1, s1 = self.gru1(torch.cat([rgb, depth, pa], -1), state[:1].contiguous())
        # state -> tokens: (T, B, L, *) views of the per-episode token tensors
        keys = instr["keys"].unsqueeze(0).expand(T, -1, -1, -1)
        toks = instr["tokens"].unsqueeze(0).expand(T, -1, -1, -1)
        text = attend(self.state_q(h1), keys, toks, instr["mask"].unsqueeze(0).expand(T, -1, -1))
        # text -> visual cells: (T, B, C, 7, 7) -> (T, B, C, 49)
        q = self.text_q(text)
        rgb_att = self.rgb_att(q, feats["rgb_map"].flatten(3))
        depth_att = self.depth_att(q, feats["depth_map"].flatten(3))
        x = self.compress(torch.cat([h1, text, rgb_att, depth_att, pa], -1))
        h2, s2 = self.gru2(x, state[1:].contiguous())
        return self.action_head(h2), torch.tanh(self.progress_head(h2)).squeeze(-1), torch.cat([s1, s2], 0)


@register_agent("cma")
class CMAAgent(LearnedAgent):
    """VLN-CE CMA trained with the goal-directed shortest-path expert."""

    name = "cma"
    arch = "cma"
    policy_cls = CMAPolicy


@register_agent("law")
class LAWAgent(LearnedAgent):
    """CMA trained with LAW's path-aligned expert (``python -m suite.train agent=law``)."""

    name = "law"
    arch = "cma"
    policy_cls = CMAPolicy


@register_learner("cma")
class CMALearner(BaselineLearner):
    """CMA imitating the goal-directed shortest-path expert."""

    arch = "cma"
    policy_cls = CMAPolicy


@register_learner("law")
class LAWLearner(BaselineLearner):
    """CMA imitating LAW's path-aligned expert."""

    arch = "cma"
    policy_cls = CMAPolicy
    default_expert = "path_aligned"
