"""A small, strict name -> object registry for agents and measures.

Habitat-lab's registry silently overwrites duplicates and returns ``None`` for unknown names,
which turns a typo on the command line into an ``AttributeError`` deep inside evaluation. This
registry refuses both: a duplicate name is a ``ValueError`` and an unknown name is an
:class:`UnknownName` (a ``KeyError``), and both messages list what *is* registered so the user
can see the right spelling at once.

Third-party packages can add entries without editing this repository by declaring an entry
point in the registry's group, e.g. in their ``pyproject.toml``::

    [project.entry-points."suite.agents"]
    myagent = "mypkg.agents:MyAgent"

Entry points are loaded lazily, on the first lookup (``get``, ``names``, ``in``), and only
once, so importing the suite stays cheap. A plugin that fails to import only matters when it is
asked for: its name then raises :class:`EntryPointError`, and every other name still works.
"""

from __future__ import annotations

import importlib.metadata
import threading
from typing import Callable, Generic, Iterator, TypeVar

T = TypeVar("T")

__all__ = ["Registry", "UnknownName", "EntryPointError", "entry_points"]


class UnknownName(KeyError):
    """Raised for a name that is not registered; the message lists what is registered."""

    def __str__(self) -> str:  # KeyError's str() would wrap the message in quotes
        return str(self.args[0]) if self.args else ""


class EntryPointError(UnknownName):
    """The entry point registering this name could not be imported: the name is not available,
    so every caller that answers an unknown name in one line answers this one too."""


def entry_points(group: str) -> list[importlib.metadata.EntryPoint]:
    """The installed entry points of ``group`` (indirection so tests can substitute them)."""
    return list(importlib.metadata.entry_points(group=group))


class Registry(Generic[T]):
    """Maps names to objects (classes, factories, functions) of one ``kind``.

    ``kind`` only shapes error messages ("unknown agent 'x'"). ``entry_point_group``, when
    given, names the ``importlib.metadata`` entry-point group whose members are registered
    under their entry-point name the first time the registry is queried.
    """

    def __init__(self, kind: str, entry_point_group: str | None = None) -> None:
        self.kind = kind
        self.entry_point_group = entry_point_group
        self._items: dict[str, T] = {}
        self._entry_points_loaded = entry_point_group is None
        self._broken: dict[str, tuple[str, Exception]] = {}   # entry point name -> (message, its error)
        self._lock = threading.RLock()

    # -- registration -------------------------------------------------------------------
    def register(self, name: str) -> Callable[[T], T]:
        """Decorator registering the decorated object under ``name``; returns it unchanged.

        A duplicate name raises ``ValueError`` instead of overwriting, because two agents
        silently sharing a name would make leaderboard rows ambiguous.
        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.kind} name must be a non-empty string, got {name!r}")

        def decorator(obj: T) -> T:
            self._add(name, obj)
            return obj

        return decorator

    def _add(self, name: str, obj: T) -> None:
        with self._lock:
            if name in self._items:
                raise ValueError(
                    f"duplicate {self.kind} {name!r} (registered: {self._listing()})")
            self._items[name] = obj

    # -- lookup -------------------------------------------------------------------------
    def get(self, name: str) -> T:
        """The object registered as ``name``; :class:`UnknownName` if there is none."""
        self._load_entry_points()
        try:
            return self._items[name]
        except (KeyError, TypeError):
            pass
        if isinstance(name, str) and name in self._broken:
            message, cause = self._broken[name]
            raise EntryPointError(message) from cause
        raise UnknownName(f"unknown {self.kind} {name!r}; registered: {self._listing()}{self._plugins_note()}")

    def names(self) -> list[str]:
        """All registered names, sorted (stable output for error messages and CLIs)."""
        self._load_entry_points()
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        self._load_entry_points()
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, entry_point_group={self.entry_point_group!r})"

    def _listing(self) -> str:
        return ", ".join(sorted(self._items)) or "(none)"

    def _plugins_note(self) -> str:
        """Where a missing plug-in name comes from, for the unknown-name message."""
        if self.entry_point_group is None:
            return ""
        note = f" (a plug-in registers through entry-point group {self.entry_point_group!r}"
        note += " of an installed package"
        if self._broken:
            note += f"; failed to load: {', '.join(sorted(self._broken))}"
        return note + ")"

    # -- entry points -------------------------------------------------------------------
    def _load_entry_points(self) -> None:
        """Register every entry point of the group, once.

        A plugin that fails to import is set aside: looking its name up raises
        :class:`EntryPointError` naming the entry point and its target, chained to the original
        exception, and the unknown-name message lists it; every other name stays usable, so one
        stale plug-in does not stop the built-in agents. An entry point whose name is already
        registered by the same object is ignored (an in-repo module may be both imported and
        advertised); a different object is a duplicate error.
        """
        if self._entry_points_loaded:
            return
        with self._lock:
            if self._entry_points_loaded:
                return
            self._entry_points_loaded = True
            assert self.entry_point_group is not None
            for ep in entry_points(self.entry_point_group):
                try:
                    obj = ep.load()
                except Exception as exc:  # noqa: BLE001 - raised with context when the name is asked for
                    self._broken[ep.name] = (
                        f"could not load {self.kind} entry point {ep.name!r} = {ep.value!r} "
                        f"(group {self.entry_point_group!r}): {type(exc).__name__}: {exc}", exc)
                    continue
                if ep.name in self._items:
                    if self._items[ep.name] is obj:
                        continue
                    raise ValueError(
                        f"duplicate {self.kind} {ep.name!r} from entry point {ep.value!r} "
                        f"(group {self.entry_point_group!r}; registered: {self._listing()})")
                self._items[ep.name] = obj
