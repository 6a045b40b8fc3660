"""File hashing and JSON-lines reading shared by the scene builder, the trainer, the runner and
the leaderboard."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Callable, Iterable

__all__ = ["files_sha256", "file_sha256", "read_json_lines"]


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


def read_json_lines(path: str | Path, expected: str,
                    problem: Callable[[dict[str, Any]], str | None] | None = None) -> list[dict[str, Any]]:
    """The objects of a JSON-lines file (blank lines skipped). Text that is not UTF-8, a line that
    is not JSON or not an object, or one ``problem`` finds fault with (it returns what is wrong)
    is one ValueError naming the file, the line and what it should hold (``expected``): these
    files are written by one command and read back by another, maybe after a hand edit."""
    try:
        lines = Path(path).read_text(encoding="utf-8").split("\n")
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not UTF-8 text (invalid byte at offset {e.start}); expected {expected}") from None
    rows = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except (ValueError, RecursionError) as e:   # json.JSONDecodeError is a ValueError
            raise ValueError(f"{path}, line {n}: not JSON ({e}); expected {expected}") from None
        why = "not an object" if not isinstance(row, dict) else problem(row) if problem else None
        if why:
            raise ValueError(f"{path}, line {n}: {why}; expected {expected}")
        rows.append(row)
    return rows
