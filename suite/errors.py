"""The suite's user-facing error: one line on the terminal, no traceback."""

from __future__ import annotations

__all__ = ["RunError"]


class RunError(SystemExit):
    """A user-facing error: printed as one line, exit status 1 (SystemExit with a message)."""

    def __init__(self, msg: str) -> None:
        super().__init__(f"error: {msg}")
