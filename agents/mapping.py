"""Projecting per-pixel features onto top-down maps with depth and pose (WS-MGMap sec. 3.2).

The fine-grained map of WS-MGMap is built like MapNet / the released code: every pixel of a
frame is back-projected with its metric depth and the agent's pose (GPS + compass, in the
episode's start frame), points between 1.5 m below and 0.1 m above the camera are kept, and
their feature vectors are max-pooled per cell (scatter-max) into a world-aligned **global**
map of 240 x 240 cells at 0.12 m centred on the start. Consecutive frames are fused by the
same element-wise max. What the agent reads is the **egocentric** 100 x 100 crop around it,
facing up. Everything is batched tensor code (no Python loop over pixels or cells) and runs
on the device of the tensors given, CPU or CUDA.

Conventions (shared with :mod:`suite.oracle`'s egocentric ground-truth maps, which is what
makes the predicted and ground-truth maps line up cell for cell): world x is the start
heading, y is to its left; an egocentric map has the agent at its centre, row 0 is the
farthest ahead, column 0 the farthest to the left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

__all__ = ["Camera", "MapSpec", "FeatureMapper", "back_project", "egocentric_grid"]


@dataclass(frozen=True)
class Camera:
    """The robot's RGB-D camera (suite/assets/robot.xml): pinhole, HFOV 90 deg, 1.25 m high,
    0.03 m ahead of the base centre, looking along the base's heading."""

    hfov_deg: float = 90.0
    height: float = 1.25
    forward: float = 0.03


@dataclass(frozen=True)
class MapSpec:
    """Map geometry: 0.12 m cells, 100 x 100 egocentric, 240 x 240 global.

    These are fixed numbers of the benchmark (docs/design.md "Fixed numbers")."""

    cell: float = 0.12
    ego: int = 100
    global_cells: int = 240
    below: float = 1.5   # keep points at most this far below the camera ...
    above: float = 0.1   # ... and at most this far above it (released WS-MGMap code)
    max_depth: float = 9.99  # depth clipped at the sensor's 10 m carries no position


def back_project(depth: torch.Tensor, pose: torch.Tensor, cam: Camera = Camera()) -> tuple[torch.Tensor, torch.Tensor]:
    """Metric z-depth (B, H, W) + pose (B, 3) [x, y, yaw] -> world xy (B, H*W, 2), height
    relative to the camera (B, H*W).

    Pixel centres are used; the focal length follows from the HFOV and the image width, so
    a depth map that was subsampled (every k-th pixel) projects with its own intrinsics.
    """
    B, H, W = depth.shape
    f = (W / 2.0) / math.tan(math.radians(cam.hfov_deg) / 2.0)
    dev, dt = depth.device, depth.dtype
    u = (torch.arange(W, device=dev, dtype=dt) + 0.5 - W / 2.0) / f     # right, per unit depth
    v = (H / 2.0 - (torch.arange(H, device=dev, dtype=dt) + 0.5)) / f  # up (square pixels)
    z = depth
    right = z * u.view(1, 1, W)
    up = z * v.view(1, H, 1)
    fwd = z + cam.forward
    left = -right
    yaw = pose[:, 2].view(B, 1, 1)
    c, s = torch.cos(yaw), torch.sin(yaw)
    wx = pose[:, 0].view(B, 1, 1) + c * fwd - s * left
    wy = pose[:, 1].view(B, 1, 1) + s * fwd + c * left
    return torch.stack([wx, wy], -1).view(B, H * W, 2), up.reshape(B, H * W)


def egocentric_grid(pose: torch.Tensor, size: int, cell: float) -> torch.Tensor:
    """World xy (B, size*size, 2) of the centres of an egocentric map's cells (row-major)."""
    B = pose.shape[0]
    dev, dt = pose.device, pose.dtype
    k = torch.arange(size, device=dev, dtype=dt)
    fwd = (size / 2.0 - k - 0.5) * cell            # by row
    left = (size / 2.0 - k - 0.5) * cell           # by column
    fwd, left = fwd.view(size, 1).expand(size, size), left.view(1, size).expand(size, size)
    yaw = pose[:, 2].view(B, 1, 1)
    c, s = torch.cos(yaw), torch.sin(yaw)
    wx = pose[:, 0].view(B, 1, 1) + c * fwd - s * left
    wy = pose[:, 1].view(B, 1, 1) + s * fwd + c * left
    return torch.stack([wx, wy], -1).view(B, size * size, 2)


class FeatureMapper:
    """A batch of global feature maps, updated by scatter-max and read as egocentric crops.

    ``update(features, depth, pose)`` projects one frame per batch element; ``egocentric(pose)``
    returns (B, C, ego, ego) with 0 in cells never observed and ``observed(pose)`` says which.
    Features may have a lower resolution than depth (the U-Net's first layer is at half
    resolution): depth is subsampled to the feature grid, which keeps each feature on the
    pixel it was computed from. ``stride`` subsamples both further (cheaper, coarser).
    """

    def __init__(self, channels: int, batch: int = 1, spec: MapSpec = MapSpec(), cam: Camera = Camera(),
                 stride: int = 1, device: torch.device | str = "cpu") -> None:
        self.C, self.B, self.spec, self.cam, self.stride = int(channels), int(batch), spec, cam, int(stride)
        self.device = torch.device(device)
        self.reset()

    def reset(self) -> None:
        G = self.spec.global_cells
        # Channel-major over all batch elements, so one scatter serves the whole batch.
        self._map = torch.full((self.C, self.B * G * G), -math.inf, device=self.device)

    def global_map(self) -> torch.Tensor:
        """(B, C, G, G) world-aligned maps (row = y cell, column = x cell; -inf = unobserved)."""
        G = self.spec.global_cells
        return self._map.view(self.C, self.B, G, G).permute(1, 0, 2, 3)

    def _cells(self, xy: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World xy (B, N, 2) -> flat global cell index (B, N) and an in-bounds mask."""
        G, cell = self.spec.global_cells, self.spec.cell
        ij = torch.floor(xy / cell).long() + G // 2
        ok = (ij >= 0).all(-1) & (ij < G).all(-1)
        return ij[..., 1].clamp(0, G - 1) * G + ij[..., 0].clamp(0, G - 1), ok

    @torch.no_grad()
    def update(self, features: torch.Tensor, depth: torch.Tensor, pose: torch.Tensor,
               valid: torch.Tensor | None = None) -> None:
        """features (B, C, h, w); depth (B, H, W) metres; pose (B, 3). ``valid`` (B,) skips elements."""
        B, C, h, w = features.shape
        H, W = depth.shape[-2:]
        if C != self.C or B != self.B:
            raise ValueError(f"features have shape {tuple(features.shape)}; this mapper holds {self.B} maps of "
                             f"{self.C} channels")
        if H % h or W % w or H // h != W // w:
            raise ValueError(f"feature grid {h}x{w} does not divide the depth image {H}x{W}")
        k = H // h
        d = depth[:, k // 2::k, k // 2::k]                   # the pixel each feature sits on
        s = self.stride
        if s > 1:
            d, features = d[:, s // 2::s, s // 2::s], features[:, :, s // 2::s, s // 2::s]
        xy, up = back_project(d.float(), pose.float(), self.cam)
        idx, ok = self._cells(xy)
        ok &= (up >= -self.spec.below) & (up <= self.spec.above) & (d.reshape(B, -1) > 1e-3) & (d.reshape(B, -1) < self.spec.max_depth)
        if valid is not None:
            ok &= valid.view(B, 1).to(ok.device)
        G2 = self.spec.global_cells ** 2
        flat = (idx + torch.arange(B, device=idx.device).view(B, 1) * G2).reshape(-1)
        keep = ok.reshape(-1).nonzero().squeeze(1)           # only valid points are scattered
        src = features.float().permute(1, 0, 2, 3).reshape(C, -1)[:, keep]
        self._map.scatter_reduce_(1, flat[keep].unsqueeze(0).expand(C, -1), src, reduce="amax", include_self=True)

    def _gather(self, pose: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        S = self.spec.ego
        idx, ok = self._cells(egocentric_grid(pose.float().to(self.device), S, self.spec.cell))
        G2 = self.spec.global_cells ** 2
        flat = (idx + torch.arange(self.B, device=idx.device).view(self.B, 1) * G2).reshape(-1)
        vals = self._map.index_select(1, flat).view(self.C, self.B, S * S).permute(1, 0, 2)
        vals = torch.where(ok.unsqueeze(1), vals, torch.full_like(vals, -math.inf))
        return vals.reshape(self.B, self.C, S, S), ok

    @torch.no_grad()
    def egocentric(self, pose: torch.Tensor) -> torch.Tensor:
        """(B, C, ego, ego) crop around ``pose``, facing up; unobserved cells are 0."""
        vals, _ = self._gather(pose)
        return torch.where(torch.isfinite(vals), vals, torch.zeros_like(vals))

    @torch.no_grad()
    def observed(self, pose: torch.Tensor) -> torch.Tensor:
        """(B, ego, ego) bool: cells that received at least one point."""
        vals, _ = self._gather(pose)
        return torch.isfinite(vals[:, 0])
