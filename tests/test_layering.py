"""The layering contract: every import points down and no module graph circle exists, counting
the imports inside functions (a lazy import hides a circle from Python, not from a reader)."""

from __future__ import annotations

import sys
from pathlib import Path

import grimp
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("core", "scenes", "suite", "agents", "baselines", "leaderboard")


@pytest.fixture(scope="module")
def graph(monkeypatch_module) -> grimp.ImportGraph:
    return grimp.build_graph(*PACKAGES, cache_dir=None)


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    mp.syspath_prepend(str(REPO_ROOT))  # analyse this checkout, not another installed copy
    yield mp
    mp.undo()


def circles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.find_modules_directly_imported_by(v):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        for module in sorted(graph.modules):
            if module not in index:
                visit(module)
    finally:
        sys.setrecursionlimit(limit)
    return found


def test_the_graph_is_this_checkout_and_sees_imports_inside_functions(graph):
    import suite

    assert Path(suite.__file__).resolve().parents[1] == REPO_ROOT
    # suite.train imports the agent registry inside main() only; it finds the trainer by name
    assert graph.direct_import_exists(importer="suite.train", imported="suite.agents")
    assert not graph.direct_import_exists(importer="suite.train", imported="agents.trainer")


def test_no_import_circle(graph):
    assert circles(graph) == []


def test_a_circle_is_found_when_there_is_one(monkeypatch_module):
    graph = grimp.build_graph(*PACKAGES, cache_dir=None)  # its own: the import added is made up
    graph.add_import(importer="core.registry", imported="suite.agents")
    assert ["core.registry", "suite.agents"] in circles(graph)


def test_the_layers_contract_holds(monkeypatch):
    from importlinter.cli import lint_imports

    monkeypatch.chdir(REPO_ROOT)
    assert lint_imports(config_filename=str(REPO_ROOT / "pyproject.toml"), no_cache=True, no_logo=True) == 0
