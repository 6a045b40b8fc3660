"""The torch device and thread count a command or an agent asks for, checked before any work.

One rule for the trainer, the encoder pretraining and the learned agents, so ``device=cuda`` on a
CPU build of torch is one line naming the key rather than torch's assertion deep in a model copy.
"""

from __future__ import annotations

from typing import Any

import torch

__all__ = ["pick_device", "set_threads"]


def pick_device(name: Any, key: str = "device") -> torch.device:
    """``cpu``, ``cuda``, ``cuda:N`` or ``auto`` (CUDA where this machine has it); ValueError
    naming ``key`` for anything else, and for a CUDA device this torch build or machine lacks."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    accepted = "cpu, cuda, cuda:N or auto"
    try:
        device = torch.device(str(name))
    except RuntimeError:
        raise ValueError(f"{key}={name!r}: expected {accepted}") from None
    if device.type not in ("cpu", "cuda"):
        raise ValueError(f"{key}={name!r}: expected {accepted}")
    if device.type == "cuda":
        if not torch.cuda.is_available():
            build = "a CPU build" if torch.version.cuda is None else f"CUDA {torch.version.cuda}, but no GPU is visible"
            raise ValueError(f"{key}={name!r}: no CUDA device here (torch {torch.__version__}, {build}); use cpu "
                             f"or auto, or install a CUDA build of torch (README, Install)")
        if device.index is not None and device.index >= torch.cuda.device_count():
            raise ValueError(f"{key}={name!r}: this machine has {torch.cuda.device_count()} CUDA device(s)")
    return device


def set_threads(threads: Any, key: str = "threads") -> None:
    """torch's intra-op thread count; ValueError naming ``key`` unless a whole number >= 1."""
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"{key}={threads!r}: expected a whole number >= 1")
    torch.set_num_threads(threads)
