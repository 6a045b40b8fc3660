"""Atomic file writes (a crash or kill never leaves a half-written output behind), and reads
that name the file they could not parse."""

from __future__ import annotations

import os
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


class FileFormatError(ValueError):
    """A file that exists but cannot be parsed; the message names it and says why, on one line."""


@contextmanager
def reading(path: str | Path) -> Iterator[None]:
    """A file that cannot be parsed (a MuJoCo XML error, a corrupt npz or JSON, a key it lacks)
    becomes one FileFormatError naming it; the parsers' own messages do not say which file."""
    try:
        yield
    except FileFormatError:
        raise
    except (ValueError, KeyError, EOFError, OSError, zipfile.BadZipFile) as exc:
        why = " ".join(str(exc).split())
        raise FileFormatError(why if str(path) in why else f"{path}: cannot read it ({type(exc).__name__}: {why})") from None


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
