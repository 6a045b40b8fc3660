"""The generic registry: strict duplicates/unknowns and lazy entry-point loading."""

from __future__ import annotations

import importlib.metadata
import sys
import textwrap

import pytest

from core.registry import EntryPointError, Registry, UnknownName


def _three() -> Registry:
    reg: Registry = Registry("agent")
    for name in ("c", "a", "b"):
        reg.register(name)(type(name.upper(), (), {}))
    return reg


def test_register_returns_object_and_get_finds_it():
    reg: Registry = Registry("agent")

    @reg.register("mine")
    class Mine:
        pass

    assert Mine.__name__ == "Mine"  # decorator hands the class back unchanged
    assert reg.get("mine") is Mine
    assert "mine" in reg
    assert "other" not in reg
    assert reg.names() == ["mine"]


def test_names_sorted():
    assert _three().names() == ["a", "b", "c"]


def test_duplicate_is_value_error_listing_registered():
    reg = _three()
    with pytest.raises(ValueError) as info:
        reg.register("a")(object)
    assert str(info.value) == "duplicate agent 'a' (registered: a, b, c)"
    # the original entry survives
    assert reg.get("a").__name__ == "A"


def test_unknown_is_keyerror_subclass_listing_registered():
    reg = _three()
    with pytest.raises(UnknownName) as info:
        reg.get("x")
    assert isinstance(info.value, KeyError)
    assert str(info.value) == "unknown agent 'x'; registered: a, b, c"


def test_unknown_on_empty_registry_and_kind_in_message():
    reg: Registry = Registry("measure")
    with pytest.raises(KeyError, match=r"unknown measure 'NE'; registered: \(none\)"):
        reg.get("NE")


def test_empty_name_rejected():
    with pytest.raises(ValueError):
        Registry("agent").register("")


class FakeEntryPoint:
    """Stands in for importlib.metadata.EntryPoint: name, value, load()."""

    def __init__(self, name: str, value: str, obj=None, error: Exception | None = None):
        self.name, self.value, self._obj, self._error = name, value, obj, error
        self.loads = 0

    def load(self):
        self.loads += 1
        if self._error is not None:
            raise self._error
        return self._obj


@pytest.fixture
def fake_eps(monkeypatch):
    """Replace importlib.metadata.entry_points with one serving a dict group -> list."""
    groups: dict[str, list] = {}
    calls: list[str] = []

    def fake(*, group: str):
        calls.append(group)
        return list(groups.get(group, []))

    monkeypatch.setattr(importlib.metadata, "entry_points", fake)
    return groups, calls


def test_entry_points_loaded_lazily_once(fake_eps):
    groups, calls = fake_eps

    class Plugin:
        pass

    ep = FakeEntryPoint("plugin", "pkg.mod:Plugin", Plugin)
    groups["suite.agents"] = [ep]
    reg: Registry = Registry("agent", entry_point_group="suite.agents")
    reg.register("local")(object)
    assert calls == []  # nothing loaded at construction or registration
    assert reg.get("plugin") is Plugin
    assert reg.names() == ["local", "plugin"]
    assert "plugin" in reg
    with pytest.raises(UnknownName, match="registered: local, plugin"):
        reg.get("nope")
    assert calls == ["suite.agents"]
    assert ep.loads == 1


def test_registry_without_group_never_queries_entry_points(fake_eps):
    _, calls = fake_eps
    reg = _three()
    reg.names()
    with pytest.raises(UnknownName):
        reg.get("zzz")
    assert calls == []


def test_broken_entry_point_error_names_it(fake_eps):
    groups, _ = fake_eps
    groups["suite.agents"] = [
        FakeEntryPoint("broken", "nopkg.agents:Broken", error=ModuleNotFoundError("No module named 'nopkg'"))]
    reg: Registry = Registry("agent", entry_point_group="suite.agents")
    with pytest.raises(EntryPointError) as info:
        reg.get("broken")
    msg = str(info.value)
    assert "'broken'" in msg and "nopkg.agents:Broken" in msg and "suite.agents" in msg
    assert isinstance(info.value.__cause__, ModuleNotFoundError)


def test_entry_point_duplicate_of_different_object_is_error(fake_eps):
    groups, _ = fake_eps
    groups["suite.agents"] = [FakeEntryPoint("a", "x:Y", object())]
    reg: Registry = Registry("agent", entry_point_group="suite.agents")
    reg.register("a")(object)
    with pytest.raises(ValueError, match="duplicate agent 'a'"):
        reg.names()


def test_entry_point_same_object_is_not_duplicate(fake_eps):
    groups, _ = fake_eps

    class A:
        pass

    groups["suite.agents"] = [FakeEntryPoint("a", "x:A", A)]
    reg: Registry = Registry("agent", entry_point_group="suite.agents")
    reg.register("a")(A)
    assert reg.get("a") is A


def test_real_entry_point_object_imports_module(fake_eps, tmp_path, monkeypatch):
    """A genuine importlib.metadata.EntryPoint pointing at a module on sys.path loads."""
    groups, _ = fake_eps
    pkg = tmp_path / "fake_vln_plugin_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "agents.py").write_text(textwrap.dedent("""
        class MyAgent:
            marker = 42
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "fake_vln_plugin_pkg", raising=False)
    groups["suite.agents"] = [importlib.metadata.EntryPoint(
        name="myagent", value="fake_vln_plugin_pkg.agents:MyAgent", group="suite.agents")]
    reg: Registry = Registry("agent", entry_point_group="suite.agents")
    assert reg.get("myagent").marker == 42
