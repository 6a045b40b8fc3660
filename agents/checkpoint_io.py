"""Reading this project's checkpoints, with one clear error for anything else.

Every learned agent and encoder checkpoint is a plain dict ``{"state_dict", "config", ...}``
of tensors, strings and numbers, read with ``torch.load(weights_only=True)`` (no pickled code).
A file that is not one (a typo'd path, a text file, another project's pickle) must end a run
with one line naming the file, not a deserialiser traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

__all__ = ["read_checkpoint"]


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The checkpoint at ``path``; FileNotFoundError if there is none, ValueError if the file is
    not a checkpoint this project wrote."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no checkpoint file there")
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 -- any deserialiser failure means "not a checkpoint"
        raise ValueError(f"{path}: not a checkpoint (torch.load(weights_only=True) cannot read it: "
                         f"{type(exc).__name__})") from None
    if not isinstance(ck, dict) or "state_dict" not in ck or not isinstance(ck.get("config"), dict):
        raise ValueError(f"{path}: not a checkpoint of this project (expected a dict with 'state_dict' "
                         f"and 'config')")
    return ck
