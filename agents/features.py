"""Frozen-encoder features and the encoder records a checkpoint pins them with.

Shared by every learned agent family and the trainer: an agent and its learner compute features
with the same code, so a policy sees at evaluation exactly the numbers it was trained on.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from agents.encoders import load_encoder, normalise_depth, normalise_rgb
from core.io import file_sha256

__all__ = ["REPO_ROOT", "resolve_path", "encoder_record", "check_encoders", "FeatureExtractor"]

REPO_ROOT = Path(__file__).resolve().parents[1]


def resolve_path(path: str | Path) -> Path:
    """A released file's path: as given if it exists (or is absolute), else relative to the
    repository (checkpoints record repository-relative paths)."""
    p = Path(path)
    return p if p.is_absolute() or p.exists() else REPO_ROOT / p


def encoder_record(unet: str | Path, depth: str | Path) -> dict[str, Any]:
    """The ``encoders`` entry of a checkpoint config: paths plus the content hash of each file.

    A policy is only valid on the features it was trained on; the hash lets the agent refuse
    an encoder file that was replaced (a retrained U-Net released under the same name) instead
    of silently acting on different features.
    """
    return {"unet": str(unet), "depth": str(depth),
            "sha256": {"unet": file_sha256(resolve_path(unet)), "depth": file_sha256(resolve_path(depth))}}


def check_encoders(record: dict[str, Any], checkpoint: str | Path, unet: str | Path, depth: str | Path) -> None:
    """Raise if ``unet`` / ``depth`` are not the files ``checkpoint`` was trained with.

    Checkpoints written before the hashes were recorded carry none and are not checked.
    """
    pinned = record.get("sha256") or {}
    for name, path in (("unet", unet), ("depth", depth)):
        want = pinned.get(name)
        if want is None:
            continue
        have = file_sha256(resolve_path(path))
        if have != want:
            raise ValueError(f"{checkpoint}: trained on the {name} encoder with sha256 {want} "
                             f"(config encoders.{name} = {record.get(name)}), but {resolve_path(path)} has "
                             f"sha256 {have}; pass the encoder it was trained with or retrain the agent")


class FeatureExtractor:
    """Frozen-encoder features of one observation, in the exact form the cache stores (fp16).

    The agent and the trainer call the same code, so a policy sees at evaluation exactly the
    numbers it was trained on. Only the U-Net *encoder* runs (stem .. layer4): the decoder is
    at full resolution and would cost more than the rest of the step while no learned baseline
    reads it.
    """

    def __init__(self, unet: str | Path, depth: str | Path, rgb_map: bool, device: torch.device | str = "cpu") -> None:
        self.device = torch.device(device)
        # channels_last: ~30% faster convolutions on the CPU, the same fp16 features.
        self.unet = load_encoder(resolve_path(unet), self.device).to(memory_format=torch.channels_last)
        self.depth = load_encoder(resolve_path(depth), self.device).to(memory_format=torch.channels_last)
        self.rgb_map = bool(rgb_map)
        self.dims = {"rgb": 8 * self.unet.width, "rgb_map": 8 * self.unet.width,
                     "depth": self.depth.out_dim, "depth_map": 4 * self.depth.width}

    @torch.no_grad()
    def __call__(self, rgb: np.ndarray, depth: np.ndarray) -> dict[str, np.ndarray]:
        """rgb (H, W, 3) uint8, depth (H, W, 1) metres -> rgb (C,), [rgb_map (C, 7, 7)], depth (C,), depth_map."""
        u = self.unet
        x = normalise_rgb(torch.from_numpy(np.ascontiguousarray(rgb))[None].to(self.device))
        e4 = u.layer4(u.layer3(u.layer2(u.layer1(u.pool(u.stem(x))))))
        d = self.depth(normalise_depth(torch.from_numpy(np.ascontiguousarray(depth[..., 0]))[None].to(self.device)))
        out = {"rgb": e4.mean((2, 3))[0], "depth": d["vector"][0], "depth_map": d["spatial"][0]}
        if self.rgb_map:
            out["rgb_map"] = e4[0]
        return {k: v.to(torch.float16).contiguous().cpu().numpy() for k, v in out.items()}

    @staticmethod
    def as_tensors(f: dict[str, np.ndarray], device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
        """One step's features -> (T=1, B=1, ...) float tensors."""
        return {k: torch.from_numpy(v).float()[None, None].to(device) for k, v in f.items()}
