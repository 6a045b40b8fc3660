"""Atomic file writes: a crash or kill never leaves a half-written output behind."""

from __future__ import annotations

import os
from pathlib import Path


def atomic_write(path: str | Path, data: bytes | str) -> None:
    """Write to a sibling temp file, then rename it over `path` (creating parent folders). The
    temp file is the writer's own (named by its process id), so two processes writing the same
    file at once each rename a whole file and the last one wins."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(data, str):
            tmp.write_text(data)
        else:
            tmp.write_bytes(data)
        tmp.replace(path)
    except OSError as exc:   # named by the file the caller asked for, not by the temp file
        if tmp.parent.is_dir():
            tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
