"""The agent interface and the agent registry.

An agent is anything that, given the observation of the current step, returns one of the
four discrete actions of core.actions (docs/design.md "Fixed numbers"): 0 STOP, 1 MOVE_FORWARD (0.25 m),
2 TURN_LEFT (15 deg), 3 TURN_RIGHT (15 deg).

Agents are found by name in :data:`AGENTS`:

- in this repository with the :func:`register_agent` decorator in a module of the
  ``baselines`` or ``agents`` package, or the suite's own expert in ``suite.oracle`` (those
  modules are imported by :func:`make_agent`
  on first use, so ``import suite.agents`` stays cheap and there is no import cycle:
  ``baselines.simple`` imports this module, never the other way round at import time);
- from a third-party package, without editing this repository, through the
  ``suite.agents`` entry-point group::

      [project.entry-points."suite.agents"]
      myagent = "mypkg.agents:MyAgent"

Trainers are found by name the same way, in :data:`TRAINERS` (``python -m suite.train
trainer=NAME``, VLN-CE's ``TRAINER_NAME``): :func:`register_trainer` in a module of those
packages, or the ``suite.trainers`` entry-point group. The suite never imports a learner; it
only looks one up.

Unknown and duplicate names are errors that list the registered names.
"""

from __future__ import annotations

import abc
import importlib
import inspect
import pkgutil
import threading
import warnings
from typing import Any, Callable, ClassVar, Protocol, Sequence

from core.registry import Registry, UnknownName

__all__ = [
    "Agent", "AGENTS", "register_agent", "make_agent", "find_agent", "agent_names", "load_builtin_agents", "EpisodeLike",
    "variant_seed", "seed_variant", "TRAINERS", "register_trainer", "find_trainer",
]

#: Packages whose top-level modules may register built-in agents.
BUILTIN_AGENT_PACKAGES: tuple[str, ...] = ("baselines", "agents")
#: The suite's own agent: the task's privileged expert (suite.oracle.OracleAgent).
BUILTIN_AGENT_MODULES: tuple[str, ...] = ("suite.oracle",)


class EpisodeLike(Protocol):
    """What an agent may rely on in the episode the environment passes to ``reset``."""

    episode_id: Any
    instruction_text: str
    instruction_tokens: Sequence[int]


class Agent(abc.ABC):
    """Base class for agents.

    Lifecycle: ``reset(episode)`` at the start of every episode, then ``act(observation)``
    once per step until the agent returns STOP or the step limit is reached. The observation
    is a dict with ``rgb`` (224x224x3 uint8), ``depth`` (224x224x1 metres), ``instruction``
    (token ids) and ``pose``.

    One instance holds the state of one episode (recurrent state, a plan, an RNG). A
    vectorised evaluator therefore creates **one agent instance per environment** and calls
    ``act`` on each, unless the class sets :attr:`batched` to ``True``. The default
    :meth:`act_batch` just loops ``act`` over the observations on this single instance,
    which is only correct for agents without per-episode state; agents that batch a network
    over environments override it (and set ``batched = True``), keeping per-environment
    state indexed by position in the list.
    """

    #: True if one instance serves several environments through :meth:`act_batch`.
    batched: ClassVar[bool] = False
    #: The config group holding this agent's ablation options (None: it has none); the
    #: runner's results-store variant is then ``variant_name(options)`` (suite.cli).
    config_group: ClassVar[str | None] = None

    #: Per-episode diagnostics ``score_episode(env)`` adds to a result row (if the agent has
    #: one); the runner averages each over the episodes that report it.
    diagnostics: ClassVar[tuple[str, ...]] = ()

    @staticmethod
    def variant_name(options: dict[str, Any]) -> str:
        """The name of the variant the options select; agents without options have one."""
        return "default"

    @classmethod
    def config_arguments(cls, cfg: Any) -> dict[str, Any]:
        """Constructor arguments the agent takes from the run config besides ``agent_args``
        (its ``config_group`` options, say); none by default."""
        return {}

    def reset(self, episode: EpisodeLike) -> None:
        """Start a new episode. The default only remembers it; override to clear state."""
        self.episode = episode

    @abc.abstractmethod
    def act(self, observation: dict) -> int:
        """The action (0-3) for this step."""

    def act_batch(self, observations: list[dict]) -> list[int]:
        """Actions for a batch of observations; by default one :meth:`act` call each."""
        return [self.act(obs) for obs in observations]

    def weights(self) -> list[str]:
        """Paths of the files whose contents decide what this agent does (checkpoint, frozen
        encoders), as the agent opened them.

        The runner hashes them into the run's ``checkpoint_hash``, so resuming an evaluation
        after retraining refuses to mix two models' episodes. Agents without files return [].
        """
        return []

    def training(self) -> dict[str, Any] | None:
        """How a learned agent's checkpoint was trained: ``{"dataset", "schedule", "seed"}``
        (None: not a trained agent). The runner records it with every result, so tables never
        compare models trained on different data as if they were one study, and results of a
        seed other than 0 (the released checkpoints') must be their own variant,
        :func:`seed_variant`."""
        return None

    def unfit_for(self, dataset: str) -> str | None:
        """Why this agent cannot be evaluated on `dataset` (one line), or None if it can.

        The runner asks before any episode runs; a learned agent whose checkpoint reads one
        dataset's instruction token ids, for example, must not silently read another's.
        """
        return None


AGENTS: Registry[Callable[..., Agent]] = Registry("agent", entry_point_group="suite.agents")

#: The variant component naming a training seed: "seed=1", "map=fine,seed=1".
SEED_KEY = "seed"


def variant_seed(variant: str) -> tuple[str, int]:
    """(the variant without its seed, the training seed): ('default', 0) for 'default',
    ('map=fine', 1) for 'map=fine,seed=1'."""
    parts = [p for p in variant.split(",") if p and p != "default"]
    seeds = [int(p.split("=", 1)[1]) for p in parts if p.startswith(f"{SEED_KEY}=")]
    rest = ",".join(p for p in parts if not p.startswith(f"{SEED_KEY}="))
    return rest or "default", seeds[0] if seeds else 0


def seed_variant(variant: str, seed: int) -> str:
    """The results-store variant of ``variant`` trained with ``seed`` (seed 0: itself)."""
    base, _ = variant_seed(variant)
    if not seed:
        return base
    return f"{SEED_KEY}={seed}" if base == "default" else f"{base},{SEED_KEY}={seed}"


def register_agent(name: str) -> Callable[[Any], Any]:
    """Class decorator: make the agent available as ``make_agent(name)``."""
    return AGENTS.register(name)


_builtin_lock = threading.Lock()
_builtin_loaded = False
_builtin_failures: dict[str, str] = {}


def load_builtin_agents() -> None:
    """Import every top-level module of the built-in agent packages, once.

    A module that fails to import (say a learned baseline whose optional dependency is
    missing) must not make ``random`` unusable, so failures are collected and reported only
    if the requested agent is then not found, or as a warning if it is.
    """
    global _builtin_loaded
    if _builtin_loaded:
        return
    with _builtin_lock:
        if _builtin_loaded:
            return
        for pkg_name in BUILTIN_AGENT_PACKAGES:
            try:
                pkg = importlib.import_module(pkg_name)
            except ImportError as exc:
                if getattr(exc, "name", None) == pkg_name:
                    continue  # the package is simply not there (yet)
                _builtin_failures[pkg_name] = f"{type(exc).__name__}: {exc}"
                continue
            for info in pkgutil.iter_modules(getattr(pkg, "__path__", [])):
                if info.name.startswith("_"):
                    continue
                mod_name = f"{pkg_name}.{info.name}"
                try:
                    importlib.import_module(mod_name)
                except Exception as exc:  # noqa: BLE001 - reported below
                    _builtin_failures[mod_name] = f"{type(exc).__name__}: {exc}"
        for mod_name in BUILTIN_AGENT_MODULES:
            importlib.import_module(mod_name)  # the suite's own module: a failure is a bug, raised
        _builtin_loaded = True


def agent_names() -> list[str]:
    """All available agent names (built-in and entry points)."""
    load_builtin_agents()
    return AGENTS.names()


def find_agent(name: str) -> Callable[..., Agent]:
    """The class (or factory) registered as ``name``, built-in agents loaded first."""
    load_builtin_agents()
    return AGENTS.get(name)


#: Training procedures by name: ``fn(cfg) -> metrics`` for the composed ``suite.train`` config.
TRAINERS: Registry[Callable[[Any], dict]] = Registry("trainer", entry_point_group="suite.trainers")


def register_trainer(name: str) -> Callable[[Any], Any]:
    """Function decorator: ``python -m suite.train trainer=name`` calls it with the config."""
    return TRAINERS.register(name)


def find_trainer(name: str) -> Callable[[Any], dict]:
    """The trainer registered as ``name``, built-in modules loaded first (as for agents, a
    module that failed to import is named when the trainer is then not found)."""
    load_builtin_agents()
    try:
        return TRAINERS.get(name)
    except UnknownName as exc:
        if _builtin_failures:
            failed = "; ".join(f"{m} ({e})" for m, e in sorted(_builtin_failures.items()))
            raise UnknownName(f"{exc}. Modules that failed to import: {failed}") from None
        raise


def _accepted(factory: Callable[..., Any]) -> str:
    """'; accepted: a, b' for the named keyword arguments of an agent factory ('' if unknown)."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return ""
    named = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    return f"; accepted: {', '.join(named)}" if named else ""


def make_agent(name: str, **kwargs: Any) -> Agent:
    """Construct the agent registered as ``name`` with ``kwargs``.

    The registered object may be an :class:`Agent` subclass or any factory returning an
    object with ``reset`` and ``act``.
    """
    load_builtin_agents()
    try:
        factory = AGENTS.get(name)
    except UnknownName as exc:
        if _builtin_failures:
            failed = "; ".join(f"{m} ({e})" for m, e in sorted(_builtin_failures.items()))
            raise UnknownName(f"{exc}. Modules that failed to import: {failed}") from None
        raise
    if _builtin_failures:
        warnings.warn("some built-in agent modules failed to import: "
                      + "; ".join(f"{m} ({e})" for m, e in sorted(_builtin_failures.items())),
                      RuntimeWarning, stacklevel=2)
    try:
        agent = factory(**kwargs)
    except TypeError as exc:
        raise TypeError(f"agent {name!r}: bad arguments {sorted(kwargs)}: {exc}{_accepted(factory)}") from exc
    if not (callable(getattr(agent, "act", None)) and callable(getattr(agent, "reset", None))):
        raise TypeError(f"agent {name!r}: {factory!r} returned {type(agent).__name__}, "
                        f"which has no reset()/act()")
    return agent
