"""The WS-MGMap network (paper sections 3.2-3.4, appendix A): maps -> localisation -> waypoint.

One decision step, for a batch of (time, episode) pairs:

1. **Fine-grained map** ``fine`` (C_f x 100 x 100): U-Net features projected by
   :mod:`agents.mapping` (computed outside the network; the network starts from the map).
2. **Semantic hallucination**: three ConvBR layers (the map stem, 100 -> 25 cells) and a U-Net
   with two encoder and two decoder blocks and skips, then a transposed conv to 27 x 50 x 50
   class logits; trained with pixel-wise cross-entropy against the ground-truth egocentric
   semantic map (``l_s``). ``hallucination=false`` replaces the prediction by the semantic
   map actually observed (the projected U-Net argmax) and drops ``l_s``.
3. **Map encoder**: the stem features and the semantic map each go through one ConvBR, are
   concatenated and fused by a ConvBR into the multi-granularity map M (c x 25 x 25).
   ``map=fine`` / ``map=semantic`` keep one branch, ``map=none`` has no map at all.
4. **Localisation**: GRU1 over [f_M(M), f_R(R), f_D(D)] gives s_t; s_t attends over the
   BiLSTM instruction tokens (scaled dot product) -> i_bar; P^ = softmax((W_q i_bar)(W_k M)^T)
   over the 25 x 25 cells; ``l_o`` = KL(P || P^) with P from :func:`soft_target` (or
   :func:`hard_target`).
5. **Navigator**: m_bar = sum_k P^_k M_k; GRU2 over [m_bar, i_bar, s_t] -> s'_t; linear heads
   for the waypoint (dx ahead, dy left, metres) and progress (tanh, as VLN-CE's monitor).

L = l_s + alpha l_o + beta l_p + gamma l_w (:func:`wsmgmap_loss`).

Sizes are configuration (core/conf/model/wsmgmap*.yaml): ``wsmgmap`` follows the released
code (stem 8x8/2 -> 5x5/2 -> 3x3 to 256 channels), ``wsmgmap_mini`` is the CPU size used for
the released mini checkpoint (a 1x1 channel reduction first, 64 channels).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import torch
import torch.nn as nn
import torch.nn.functional as F

from agents.instruction_encoder import InstructionEncoder
from scenes.categories import NUM_CLASSES

__all__ = ["WSMGMapNet", "soft_target", "hard_target", "kl_loss", "wsmgmap_loss", "MAP_KINDS", "AUX_KINDS",
           "FEATURE_LAYERS"]

MAP_KINDS = ("none", "fine", "semantic", "multi")
AUX_KINDS = ("none", "hard", "soft")
FEATURE_LAYERS = ("first", "last", "classification")


def conv_br(cin: int, cout: int, k: int, s: int = 1, p: int = 0) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, k, s, p, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def _check(name: str, value: str, options: Sequence[str]) -> str:
    if value not in options:
        raise ValueError(f"wsmgmap.{name} must be one of {', '.join(options)}, not {value!r}")
    return value


# -- ground truth of the localisation task --------------------------------------------------------

def soft_target(dist: torch.Tensor, tau: float = 1.0) -> torch.Tensor:
    """The paper's coarse ground truth: P = softmax(P' / tau), P' = (d_max - d) / (d_max - d_min).

    dist (..., K) distances of the K map cells to the instruction's path. tau = 1 is the paper;
    the released code divides by 0.07. A map whose cells are all equally far gives uniform P.
    """
    dmax, dmin = dist.amax(-1, keepdim=True), dist.amin(-1, keepdim=True)
    p = (dmax - dist) / (dmax - dmin).clamp_min(1e-6)
    return torch.softmax(p / float(tau), -1)


def hard_target(dist: torch.Tensor, threshold: float = 1.0) -> torch.Tensor:
    """Thresholded variant: uniform over the cells within ``threshold`` m of the path (over the
    nearest cells when none is that close)."""
    near = dist <= float(threshold)
    nearest = dist <= dist.amin(-1, keepdim=True) + 1e-6
    mask = torch.where(near.any(-1, keepdim=True), near, nearest).float()
    return mask / mask.sum(-1, keepdim=True)


def kl_loss(p: torch.Tensor, log_q: torch.Tensor) -> torch.Tensor:
    """KL(P || Q) over the last axis (..., K); zero where P == Q; 0 log 0 = 0."""
    return torch.where(p > 0, p * (torch.log(p.clamp_min(1e-12)) - log_q), torch.zeros_like(p)).sum(-1)


# -- network --------------------------------------------------------------------------------------

class _Hallucination(nn.Module):
    """U-Net with two encoder / two decoder blocks on the stem output, then 2x up to class logits."""

    def __init__(self, cin: int, width: int, num_classes: int) -> None:
        super().__init__()
        w = int(width)
        self.enc1 = conv_br(cin, w, 3, 2, 1)
        self.enc2 = conv_br(w, 2 * w, 3, 2, 1)
        self.dec2 = conv_br(2 * w + w, w, 3, 1, 1)
        self.dec1 = conv_br(w + cin, w, 3, 1, 1)
        self.up = nn.Sequential(nn.ConvTranspose2d(w, w, 4, 2, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True))
        self.cls = nn.Conv2d(w, num_classes, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        e1 = self.enc1(x)
        e2 = self.enc2(e1)
        d = F.interpolate(e2, size=e1.shape[-2:], mode="nearest")
        d = self.dec2(torch.cat([d, e1], 1))
        d = F.interpolate(d, size=x.shape[-2:], mode="nearest")
        d = self.dec1(torch.cat([d, x], 1))
        return self.cls(self.up(d))


class WSMGMapNet(nn.Module):
    """All learned parts of WS-MGMap; ``forward`` runs T decision steps of B episodes."""

    def __init__(self, dims: dict[str, int], map: str = "multi", aux: str = "soft", hallucination: bool = True,
                 fine_channels: int = 64, stem: Sequence[Sequence[int]] = ((128, 8, 2, 3), (256, 5, 2, 2), (256, 3, 1, 1)),
                 map_channels: int = 256, branch_channels: int = 128, hallucination_width: int = 64,
                 map_vector: int = 256, vocab_size: int = 2504, embed_dim: int = 50, instr_hidden: int = 128,
                 rgb_dim: int = 256, depth_dim: int = 128, hidden: int = 512, loc_dim: int = 128,
                 num_classes: int = NUM_CLASSES) -> None:
        super().__init__()
        self.map_kind = _check("map", map, MAP_KINDS)
        # No map, nothing to localise on: the paper's "no map" row has no auxiliary task either.
        self.aux = "none" if self.map_kind == "none" else _check("aux", aux, AUX_KINDS)
        self.hallucination = bool(hallucination)
        self.num_classes = int(num_classes)
        self.uses_map = self.map_kind != "none"
        self.uses_semantic = self.map_kind in ("semantic", "multi")
        self.predicts_semantic = self.uses_semantic and self.hallucination
        c = int(map_channels)
        if self.uses_map:
            layers, cin = [], int(fine_channels)
            for out, k, s, p in stem:
                layers.append(conv_br(cin, int(out), int(k), int(s), int(p)))
                cin = int(out)
            self.stem = nn.Sequential(*layers)
            branches = 0
            if self.map_kind in ("fine", "multi"):
                self.fine_branch = conv_br(cin, int(branch_channels), 3, 1, 1)
                branches += 1
            if self.uses_semantic:
                if self.predicts_semantic:
                    self.halluc = _Hallucination(cin, int(hallucination_width), self.num_classes)
                self.sem_branch = conv_br(self.num_classes, int(branch_channels), 4, 2, 1)
                branches += 1
            self.fuse = conv_br(branches * int(branch_channels), c, 3, 1, 1)
            self.map_fc = nn.Sequential(nn.AdaptiveAvgPool2d(5), nn.Flatten(), nn.Linear(c * 25, int(map_vector)),
                                        nn.ReLU(inplace=True))
        self.instr = InstructionEncoder(vocab_size, embed_dim, instr_hidden, bidirectional=True)
        t = self.instr.out_dim
        self.rgb_fc = nn.Sequential(nn.Linear(dims["rgb"], rgb_dim), nn.ReLU(inplace=True))
        self.depth_fc = nn.Sequential(nn.Linear(dims["depth"], depth_dim), nn.ReLU(inplace=True))
        self.gru1 = nn.GRU(rgb_dim + depth_dim + (int(map_vector) if self.uses_map else 0), hidden)
        self.state_q = nn.Linear(hidden, t)
        if self.uses_map:
            self.loc_q = nn.Linear(t, int(loc_dim))
            self.loc_k = nn.Conv2d(c, int(loc_dim), 1)
        self.gru2 = nn.GRU((c if self.uses_map else 0) + t + hidden, hidden)
        self.waypoint_head = nn.Linear(hidden, 2)
        self.progress_head = nn.Linear(hidden, 1)
        self.hidden_size = int(hidden)
        # The map stack's convolutions run channels-last: 1.3-1.5x faster training on the CPU
        # (measured; the same numbers up to float rounding, ~1e-5 relative).
        self.to(memory_format=torch.channels_last)

    def encode_instruction(self, tokens: torch.Tensor) -> dict[str, torch.Tensor]:
        out, mask, _ = self.instr(tokens)
        return {"tokens": out, "mask": mask}

    def maps(self, fine: torch.Tensor, sem_obs: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """fine (N, C_f, 100, 100) -> M (N, c, 25, 25) [+ semantic logits (N, 27, 50, 50)]."""
        out: dict[str, torch.Tensor] = {}
        x = self.stem(fine)
        parts = []
        if self.map_kind in ("fine", "multi"):
            parts.append(self.fine_branch(x))
        if self.uses_semantic:
            if self.predicts_semantic:
                logits = self.halluc(x)
                out["semantic_logits"] = logits
                sem = torch.softmax(logits, 1)
            else:
                if sem_obs is None:
                    raise ValueError("hallucination=false needs the observed semantic map (sem_obs)")
                sem = F.one_hot(sem_obs.long(), self.num_classes).permute(0, 3, 1, 2).float()
                sem = F.adaptive_avg_pool2d(sem, (2 * x.shape[-2], 2 * x.shape[-1]))
            parts.append(self.sem_branch(sem))
        out["M"] = self.fuse(torch.cat(parts, 1))
        return out

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> tuple[torch.Tensor, torch.Tensor]:
        z = torch.zeros(1, batch, self.hidden_size, device=device)
        return z, z.clone()

    def forward(self, instr: dict[str, torch.Tensor], feats: dict[str, torch.Tensor],
                state: tuple[torch.Tensor, torch.Tensor] | None = None, mask: torch.Tensor | None = None
                ) -> tuple[dict[str, torch.Tensor], tuple]:
        """feats: fine (T, B, C_f, 100, 100), rgb (T, B, C), depth (T, B, C) [, sem_obs (T, B, 100, 100)].

        Returns waypoint (T, B, 2), progress (T, B), loc_logits (T, B, K) [, semantic_logits
        (T, B, 27, 50, 50)] and the new (GRU1, GRU2) state.

        With ``mask`` (T, B) of a padded training batch, fine and sem_obs hold only the N real
        rows, packed in (t, b) order (N, ...), and semantic_logits comes back packed (N, 27, 50,
        50): the map stack, the costly part, never runs on padding, and padding never enters
        its BatchNorm statistics. Padded rows get a zero map.
        """
        T, B = feats["rgb"].shape[:2]
        out: dict[str, torch.Tensor] = {}
        x = [self.rgb_fc(feats["rgb"]), self.depth_fc(feats["depth"])]
        if self.uses_map:
            fine, sem_obs = feats["fine"], feats.get("sem_obs")
            if mask is None:
                fine = fine.reshape(T * B, *fine.shape[2:])
                sem_obs = None if sem_obs is None else sem_obs.reshape(T * B, *sem_obs.shape[2:])
            mm = self.maps(fine, sem_obs)
            M = mm["M"]
            if mask is not None:
                M = M.new_zeros(T * B, *M.shape[1:]).index_copy(0, mask.reshape(-1).nonzero().squeeze(1), M)
            if "semantic_logits" in mm:
                logits = mm["semantic_logits"]
                out["semantic_logits"] = logits if mask is not None else logits.view(T, B, *logits.shape[1:])
            x.append(self.map_fc(M).view(T, B, -1))
        if state is None:
            state = self.initial_state(B, x[0].device)
        s, h1 = self.gru1(torch.cat(x, -1), state[0])                       # (T, B, H)
        # State -> instruction attention (padding masked).
        tok, tok_mask = instr["tokens"], instr["mask"]                       # (B, L, t), (B, L)
        scores = torch.einsum("tbd,bld->tbl", self.state_q(s), tok) / math.sqrt(tok.shape[-1])
        scores = scores.masked_fill(~tok_mask.unsqueeze(0), float("-inf"))
        i_bar = torch.einsum("tbl,bld->tbd", torch.softmax(scores, -1), tok)
        nav_in = [i_bar, s]
        if self.uses_map:
            c = M.shape[1]
            k = self.loc_k(M).flatten(2)                                      # (TB, d, K)
            q = self.loc_q(i_bar).reshape(T * B, 1, -1)                       # (TB, 1, d)
            loc = (q @ k).squeeze(1) / math.sqrt(k.shape[1])                  # (TB, K)
            p_hat = torch.softmax(loc, -1)
            m_bar = torch.einsum("nk,nck->nc", p_hat, M.flatten(2))
            out["loc_logits"] = loc.view(T, B, -1)
            nav_in = [m_bar.view(T, B, c)] + nav_in
        s2, h2 = self.gru2(torch.cat(nav_in, -1), state[1])
        out["waypoint"] = self.waypoint_head(s2)
        out["progress"] = torch.tanh(self.progress_head(s2)).squeeze(-1)
        return out, (h1, h2)


def _cell_distances(path_dist: torch.Tensor, cells: int) -> torch.Tensor:
    """(N, 100, 100) per-map-cell distances -> (N, cells * cells) at the model's cell size."""
    return F.adaptive_avg_pool2d(path_dist.unsqueeze(1).float(), cells).flatten(1)


def wsmgmap_loss(net: WSMGMapNet, instr: dict[str, torch.Tensor], batch: dict[str, torch.Tensor],
                 weights: dict[str, float], tau: float = 1.0, hard_threshold: float = 1.0
                 ) -> tuple[torch.Tensor, dict[str, float]]:
    """L = l_s + alpha l_o + beta l_p + gamma l_w over the real (masked) decision steps.

    batch (:func:`agents.wsmgmap.collate`): the features of :meth:`WSMGMapNet.forward`, mask
    (T, B), waypoint (T, B, 2) and progress (T, B); the per-row maps (fine, sem_obs, sem_gt
    (N, 100, 100), path_dist (N, 100, 100)) packed over the N real rows.
    """
    feats = {k: batch[k] for k in ("fine", "rgb", "depth", "sem_obs") if k in batch}
    m = batch["mask"]
    out, _ = net(instr, feats, mask=m)
    mf = m.float()
    n = mf.sum().clamp_min(1.0)
    l_w = (((out["waypoint"] - batch["waypoint"]) ** 2).sum(-1) * mf).sum() / n
    l_p = (((out["progress"] - batch["progress"]) ** 2) * mf).sum() / n
    terms = {"l_w": l_w, "l_p": l_p}
    zero = l_w.new_zeros(())
    terms["l_s"] = zero
    if "semantic_logits" in out:
        logits = out["semantic_logits"]                                       # (N, 27, 50, 50)
        gt = batch["sem_gt"].long()
        gt = F.interpolate(gt.unsqueeze(1).float(), size=logits.shape[-2:], mode="nearest").squeeze(1).long()
        terms["l_s"] = F.cross_entropy(logits, gt)
    terms["l_o"] = zero
    if "loc_logits" in out and net.aux != "none":
        K = out["loc_logits"].shape[-1]
        d = _cell_distances(batch["path_dist"], int(round(math.sqrt(K))))
        target = soft_target(d, tau) if net.aux == "soft" else hard_target(d, hard_threshold)
        terms["l_o"] = kl_loss(target, torch.log_softmax(out["loc_logits"][m], -1)).mean()
    loss = (terms["l_s"] * weights.get("semantic", 1.0) + weights["alpha"] * terms["l_o"]
            + weights["beta"] * terms["l_p"] + weights["gamma"] * terms["l_w"])
    info = {k: float(v.detach()) for k, v in terms.items()}
    info["loss"] = float(loss.detach())
    info["steps"] = int(mf.sum())
    return loss, info


def localisation_iou(loc_logits: torch.Tensor, path_dist: torch.Tensor, top: float = 0.1, tau: float = 1.0) -> float:
    """The paper's localisation IoU: top ``top`` share of cells of P^ vs. of P (one step)."""
    K = loc_logits.numel()
    d = _cell_distances(path_dist[None], int(round(math.sqrt(K))))[0]
    p = soft_target(d, tau)
    k = max(1, int(round(top * K)))
    a = torch.zeros(K, dtype=torch.bool)
    b = torch.zeros(K, dtype=torch.bool)
    a[torch.topk(loc_logits.flatten().float(), k).indices] = True
    b[torch.topk(p, k).indices] = True
    return float((a & b).sum()) / float((a | b).sum())


def config_of(net_kwargs: dict[str, Any]) -> dict[str, Any]:
    """Plain-type copy of the constructor arguments (stored in checkpoints)."""
    return {k: (list(map(list, v)) if k == "stem" else v) for k, v in net_kwargs.items()}
