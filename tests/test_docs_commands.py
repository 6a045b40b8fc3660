"""The commands the README and docs/ show compose: every `python -m MODULE key=value ...` line of
their shell blocks is checked against the module's Hydra config, so a renamed key, group or
option cannot leave a documented command that fails with "Could not override"."""

from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import pytest

from core.config import override_error

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
SHELL_FENCES = ("bash", "sh", "")
#: Where a command's own arguments end on a shell line.
SHELL_BREAKS = ("&&", "&", ">", "|", ";", "2>&1")


def documented_commands() -> list[tuple[str, str, list[str]]]:
    """(where, module, overrides) for every `-m MODULE ...` line inside a shell code block."""
    out = []
    for doc in DOCS:
        fence = None
        for n, line in enumerate(doc.read_text().splitlines(), 1):
            if line.startswith("```"):
                fence = line[3:].strip() if fence is None else None
                continue
            if fence not in SHELL_FENCES or " -m " not in f" {line}":
                continue
            words = shlex.split(line.split(" #")[0])
            if "-m" not in words:
                continue
            i = words.index("-m")
            args = words[i + 2:]
            for stop in SHELL_BREAKS:
                args = args[:args.index(stop)] if stop in args else args
            out.append((f"{doc.relative_to(REPO)}:{n}", words[i + 1], args))
    return out


def config_name(module: str) -> str | None:
    """The primary config a project CLI composes (its ``@hydra_main("NAME")``); None for others."""
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin, f"no module {module}"
    found = re.search(r'hydra_main\("(\w+)"\)', Path(spec.origin).read_text())
    return found.group(1) if found else None


COMMANDS = documented_commands()


def test_the_docs_show_the_main_commands():
    modules = {m for _, m, _ in COMMANDS}
    assert {"suite.run", "suite.train", "suite.build", "leaderboard.tables", "scenes.generate"} <= modules
    assert len(COMMANDS) >= 30


@pytest.mark.parametrize("where, module, args", COMMANDS, ids=[w for w, _, _ in COMMANDS])
def test_a_documented_command_composes(where, module, args):
    name = config_name(module)
    assert name is not None, f"{where}: {module} is not a Hydra CLI of this project"
    assert override_error(name, args) is None, f"{where}: python -m {module} {' '.join(args)}"
