"""Frozen visual encoders trained inside the suite: a semantic U-Net (RGB) and a depth ResNet.

WS-MGMap projects features of a ResNet18 U-Net trained for 27-class segmentation into its map
(first layer, last 64-channel decoder layer or classification layer) and feeds the 512x7x7
bottleneck into its state; VLN-CE agents read a 128-d depth embedding from a frozen depth
network. We cannot download ImageNet / DD-PPO weights, so both are trained from frames this
suite renders (`python -m agents.pretrain encoder=unet|depth`) and then frozen for the agents.

Widths are configurable because cost matters on CPU (docs/design.md "Reference points", CPU
cost: about 89 ms per 224x224 frame at full width, 36 ms at half width): the released U-Net
is half width (base 32 -> 256x7x7 bottleneck, ~3.4 M parameters); ``width=64`` gives the
reference ResNet18 widths (512x7x7). The last decoder layer is always 64 channels, since that
is the layer WS-MGMap projects and its map code expects 64 channels.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
import torch.nn as nn
import torch.nn.functional as F

from agents.checkpoint_io import read_checkpoint
from scenes.categories import NUM_CLASSES

__all__ = ["SemanticUNet", "DepthEncoder", "freeze", "build_encoder", "encoder_checkpoint",
           "load_encoder", "save_encoder", "normalise_rgb", "normalise_depth", "DEPTH_MAX_M"]

DEPTH_MAX_M = 10.0  # VLN-CE clips depth to 0-10 m and normalises to [0, 1]
_RGB_MEAN = (0.485, 0.456, 0.406)
_RGB_STD = (0.229, 0.224, 0.225)


def normalise_rgb(rgb: torch.Tensor) -> torch.Tensor:
    """uint8 (B, H, W, 3) or float (B, 3, H, W) in 0-255 -> normalised float (B, 3, H, W).

    One function used by training and by agents, so the frozen network always sees the input
    statistics it was trained on.
    """
    if rgb.dtype == torch.uint8 or rgb.shape[-1] == 3 and rgb.shape[1] != 3:
        rgb = rgb.permute(0, 3, 1, 2)
    x = rgb.float() / 255.0
    mean = torch.tensor(_RGB_MEAN, device=x.device).view(1, 3, 1, 1)
    std = torch.tensor(_RGB_STD, device=x.device).view(1, 3, 1, 1)
    return (x - mean) / std


def normalise_depth(depth: torch.Tensor) -> torch.Tensor:
    """Metric depth (B, H, W) or (B, 1, H, W) -> (B, 1, H, W) clipped to 0-10 m, scaled to [0, 1]."""
    if depth.dim() == 3:
        depth = depth.unsqueeze(1)
    return depth.float().clamp(0.0, DEPTH_MAX_M) / DEPTH_MAX_M


class Encoder(nn.Module):
    """Base class whose ``train()`` is a no-op once frozen, so an agent's ``.train()`` cannot
    silently switch a frozen encoder's BatchNorm back to updating running statistics."""

    frozen: bool = False

    def train(self, mode: bool = True) -> "Encoder":
        return super().train(False if self.frozen else mode)

    def config(self) -> dict[str, Any]:
        raise NotImplementedError


def freeze(module: nn.Module) -> nn.Module:
    """Eval mode and ``requires_grad=False`` on every parameter; returns the module."""
    for p in module.parameters():
        p.requires_grad_(False)
    if isinstance(module, Encoder):
        module.frozen = True
    module.eval()
    return module


class BasicBlock(nn.Module):
    """ResNet18/34 basic block (two 3x3 convs, identity or 1x1 projection shortcut)."""

    def __init__(self, cin: int, cout: int, stride: int = 1) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.down = None
        if stride != 1 or cin != cout:
            self.down = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)), inplace=True)
        y = self.bn2(self.conv2(y))
        return F.relu(y + (x if self.down is None else self.down(x)), inplace=True)


def _stage(cin: int, cout: int, blocks: int, stride: int) -> nn.Sequential:
    return nn.Sequential(BasicBlock(cin, cout, stride), *[BasicBlock(cout, cout) for _ in range(blocks - 1)])


def _conv_bn_relu(cin: int, cout: int, k: int = 3) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, k, 1, k // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class _Up(nn.Module):
    """Bilinear x2 upsampling, concatenation with the skip, one 3x3 conv (cheap on CPU)."""

    def __init__(self, cin: int, cskip: int, cout: int) -> None:
        super().__init__()
        self.conv = _conv_bn_relu(cin + cskip, cout)

    def forward(self, x: torch.Tensor, skip: torch.Tensor | None = None) -> torch.Tensor:
        size = skip.shape[-2:] if skip is not None else (x.shape[-2] * 2, x.shape[-1] * 2)
        x = F.interpolate(x, size=size, mode="bilinear", align_corners=False)
        return self.conv(x if skip is None else torch.cat([x, skip], 1))


class SemanticUNet(Encoder):
    """ResNet18 encoder + U-Net decoder for 27-class segmentation at input resolution.

    ``forward`` returns a dict so agents can pick the layer they project:
      * ``first``: stem output (width x H/2 x W/2), WS-MGMap's "first layer" ablation;
      * ``bottleneck``: layer4 output (8*width x H/32 x W/32; 512x7x7 at width 64, 224 input);
      * ``last``: last decoder layer, always ``dec_out`` (64) channels at full resolution;
      * ``logits``: classification layer (27 x H x W).
    """

    def __init__(self, width: int = 32, dec_out: int = 64, num_classes: int = NUM_CLASSES,
                 blocks: tuple[int, ...] | list[int] = (2, 2, 2, 2)) -> None:
        super().__init__()
        self.width, self.dec_out, self.num_classes, self.blocks = int(width), int(dec_out), int(num_classes), list(blocks)
        w = self.width
        self.stem = nn.Sequential(nn.Conv2d(3, w, 7, 2, 3, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True))
        self.pool = nn.MaxPool2d(3, 2, 1)
        self.layer1 = _stage(w, w, self.blocks[0], 1)
        self.layer2 = _stage(w, 2 * w, self.blocks[1], 2)
        self.layer3 = _stage(2 * w, 4 * w, self.blocks[2], 2)
        self.layer4 = _stage(4 * w, 8 * w, self.blocks[3], 2)
        self.up3 = _Up(8 * w, 4 * w, 4 * w)      # 1/16
        self.up2 = _Up(4 * w, 2 * w, 2 * w)      # 1/8
        self.up1 = _Up(2 * w, w, w)              # 1/4
        self.up0 = _Up(w, w, w)                  # 1/2 (stem skip)
        # Full resolution: a thin conv to dec_out channels; the 64-channel map is what gets projected.
        self.last = _Up(w, 0, self.dec_out)
        self.classifier = nn.Conv2d(self.dec_out, self.num_classes, 1)

    def config(self) -> dict[str, Any]:
        return {"kind": "unet", "width": self.width, "dec_out": self.dec_out,
                "num_classes": self.num_classes, "blocks": list(self.blocks)}

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        """x: normalised RGB (B, 3, H, W), H and W multiples of 32."""
        first = self.stem(x)
        e1 = self.layer1(self.pool(first))
        e2 = self.layer2(e1)
        e3 = self.layer3(e2)
        e4 = self.layer4(e3)
        d = self.up3(e4, e3)
        d = self.up2(d, e2)
        d = self.up1(d, e1)
        d = self.up0(d, first)
        last = self.last(d)
        return {"first": first, "bottleneck": e4, "last": last, "logits": self.classifier(last)}


class DepthEncoder(Encoder):
    """Small ResNet on 1-channel depth -> ``vector`` (128-d, as VLN-CE's depth embedding) and
    ``spatial`` (width*4 x H/32 x W/32, for attention over depth cells).

    Pretrained by predicting the egocentric navigable-space patch in front of the camera from
    the nav grid (``free_head`` -> ``free_logits``, ego x ego cells), which needs the floor /
    obstacle / free-space structure that a point-goal or VLN policy reads from depth.
    """

    def __init__(self, width: int = 16, out_dim: int = 128, ego_cells: int = 32,
                 blocks: tuple[int, ...] | list[int] = (1, 1, 1, 1)) -> None:
        super().__init__()
        self.width, self.out_dim, self.ego_cells, self.blocks = int(width), int(out_dim), int(ego_cells), list(blocks)
        w = self.width
        self.stem = nn.Sequential(nn.Conv2d(1, w, 5, 2, 2, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True),
                                  nn.MaxPool2d(3, 2, 1))
        self.layers = nn.Sequential(_stage(w, w, self.blocks[0], 1), _stage(w, 2 * w, self.blocks[1], 2),
                                    _stage(2 * w, 4 * w, self.blocks[2], 2), _stage(4 * w, 4 * w, self.blocks[3], 2))
        self.compress = _conv_bn_relu(4 * w, 32, 1)
        self._fc_in = 32 * 7 * 7  # 224 input -> 7x7; other inputs are pooled to 7x7 first
        self.fc = nn.Sequential(nn.Linear(self._fc_in, self.out_dim), nn.ReLU(inplace=True))
        self.free_head = nn.Sequential(nn.Linear(self.out_dim, 512), nn.ReLU(inplace=True),
                                       nn.Linear(512, self.ego_cells * self.ego_cells))

    def config(self) -> dict[str, Any]:
        return {"kind": "depth", "width": self.width, "out_dim": self.out_dim,
                "ego_cells": self.ego_cells, "blocks": list(self.blocks)}

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        """x: normalised depth (B, 1, H, W) in [0, 1]."""
        spatial = self.layers(self.stem(x))
        c = self.compress(spatial)
        if c.shape[-2:] != (7, 7):
            c = F.adaptive_avg_pool2d(c, 7)
        vec = self.fc(c.flatten(1))
        n = self.ego_cells
        return {"spatial": spatial, "vector": vec, "free_logits": self.free_head(vec).view(-1, n, n)}


def build_encoder(config: dict[str, Any]) -> Encoder:
    """Model from the config dict stored in its checkpoint (``kind`` selects the class)."""
    cfg = dict(config)
    kind = cfg.pop("kind")
    if kind == "unet":
        return SemanticUNet(**cfg)
    if kind == "depth":
        return DepthEncoder(**cfg)
    raise ValueError(f"unknown encoder kind {kind!r} (expected 'unet' or 'depth')")


def encoder_checkpoint(model: Encoder, metrics: dict[str, Any] | None = None) -> dict[str, Any]:
    """Release format: fp16 floating tensors (halves the file), config dict, metrics.

    Only tensors, dicts, lists, strings and numbers, so ``torch.load(weights_only=True)`` reads it.
    """
    sd = {k: (v.detach().to("cpu", torch.float16) if v.is_floating_point() else v.detach().cpu())
          for k, v in model.state_dict().items()}
    return {"state_dict": sd, "config": model.config(), "metrics": dict(metrics or {})}


def save_encoder(model: Encoder, path: str | Path, metrics: dict[str, Any] | None = None) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(encoder_checkpoint(model, metrics), tmp)
    tmp.replace(path)
    return path


def load_encoder(path: str | Path, device: str | torch.device = "cpu", frozen: bool = True) -> Encoder:
    """Model from a released checkpoint, weights back in fp32, frozen (eval, no grads) by default."""
    ck = read_checkpoint(path)
    model = build_encoder(ck["config"])
    model.load_state_dict({k: (v.float() if v.is_floating_point() else v) for k, v in ck["state_dict"].items()})
    model.metrics = ck.get("metrics", {})  # type: ignore[attr-defined]
    model.to(device)
    return freeze(model) if frozen else model
