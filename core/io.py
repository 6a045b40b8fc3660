"""File hashing shared by the scene builder, the trainer, the runner and the leaderboard."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Iterable

__all__ = ["files_sha256", "file_sha256"]


def files_sha256(paths: Iterable[str | Path], digits: int | None = 16) -> str:
    """SHA-256 over the bytes of the files, in order, as `digits` hex digits (None: all 64).

    16 digits are enough to tell two releases of a file apart and keep records short."""
    h = hashlib.sha256()
    for path in paths:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    digest = h.hexdigest()
    return digest if digits is None else digest[:digits]


def file_sha256(path: str | Path, digits: int | None = 16) -> str:
    """SHA-256 of one file's bytes (see :func:`files_sha256`)."""
    return files_sha256([path], digits)
