"""The learner interface and the learner registry the trainer finds agent families in.

The trainer names no architecture: ``make_learner(cfg, device)`` looks the agent name up in
:data:`LEARNERS` and calls the class's ``from_config``. Built-in learners register themselves
with :func:`register_learner` in the modules of the ``baselines`` and ``agents`` packages
(imported on first use, as the agent registry does); a third-party package adds one through
the ``suite.learners`` entry-point group::

    [project.entry-points."suite.learners"]
    mylearner = "mypkg.learner:MyLearner"

Unknown and duplicate names are errors that list the registered names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch
import torch.nn as nn
from omegaconf import DictConfig

from core.registry import Registry, UnknownName
from suite.agents import load_builtin_agents

__all__ = ["Learner", "LEARNERS", "register_learner", "make_learner", "learner_names", "pad_tokens", "Step",
           "expert_episode", "path_key"]


class Learner:
    """What the shared trainer needs from an agent family: the network (``policy``), the
    checkpoint ``config``, how to ``collect`` one trajectory and the ``loss`` of a batch of
    cached trajectories. Baselines use :class:`baselines.imitation.BaselineLearner`; WS-MGMap its own
    (:class:`agents.wsmgmap.WSMGMapLearner`). A learner is registered by agent name
    (:func:`register_learner`) and built with :meth:`from_config`."""

    policy: nn.Module
    config: dict[str, Any]
    log_fields: list[str] = []
    #: Whether a teacher-forcing trajectory depends on the episode's path alone, not on its
    #: instruction (the expert drives, the network is not run): then the trainer collects each
    #: path once and stores its other instructions' trajectories as aliases differing in
    #: :meth:`instruction_arrays`. False (the safe default) collects every episode.
    teacher_path_only: bool = False

    def instruction_arrays(self, episode: Any) -> dict[str, np.ndarray]:
        """The arrays of a trajectory that come from the episode's instruction."""
        return {"tokens": np.asarray(episode.instruction_tokens, np.int16)}

    @classmethod
    def from_config(cls, cfg: DictConfig, device: torch.device) -> "Learner":
        """The learner of a composed train config (core/conf/train.yaml)."""
        return cls(cfg, device)

    @staticmethod
    def stage_options(cfg: DictConfig) -> dict[str, Any]:
        """Keyword arguments of :func:`agents.trainer.plan_stages` this family's options set
        (WS-MGMap: the no-DAgger ablation); none by default."""
        return {}

    @staticmethod
    def without_dagger(config: dict[str, Any]) -> dict[str, Any] | None:
        """The checkpoint config of this family's variant trained without DAgger, or None when
        it has no such variant. A run that also does DAgger releases its model at the end of
        teacher forcing under this config: the very weights that variant's run would train
        (same seed, data and batches), so the ablation costs no second training."""
        return None

    def collect(self, env: Any, episode: Any, beta: float, rng: np.random.Generator, max_steps: int
                ) -> dict[str, np.ndarray]:
        """One trajectory of ``episode`` to cache; step it with :func:`expert_episode`."""
        raise NotImplementedError

    def loss(self, trajs: list[dict[str, np.ndarray]], norm: dict[str, float] | None = None
             ) -> tuple[torch.Tensor, dict[str, float]]:
        raise NotImplementedError

    @staticmethod
    def recorded(config: dict[str, Any]) -> dict[str, Any]:
        """The parts of a checkpoint config that decide what a collected trajectory records
        (expert, encoders, features); the rest of the config (network, loss) only trains on it."""
        raise NotImplementedError

    @staticmethod
    def missing(have: dict[str, Any], need: dict[str, Any]) -> list[str]:
        """Keys of ``need`` (a run's :func:`teacher_data`) that data recorded as ``have`` does not meet."""
        return [k for k in need if need[k] != have.get(k)]

    @staticmethod
    def unneeded(have: dict[str, Any], need: dict[str, Any]) -> tuple[str, ...]:
        """Arrays that data recorded as ``have`` stores and a run needing ``need`` never reads
        (dropped when it copies the data)."""
        return ()


LEARNERS: Registry[type[Learner]] = Registry("learner", entry_point_group="suite.learners")


def register_learner(name: str) -> Callable[[Any], Any]:
    """Class decorator: ``suite.train agent=name`` trains with this learner."""
    return LEARNERS.register(name)


def learner_names() -> list[str]:
    """All learner names (built-in and entry points)."""
    load_builtin_agents()
    return LEARNERS.names()


def make_learner(cfg: DictConfig, device: torch.device) -> Learner:
    """The learner registered as ``cfg.agent``, built from the config."""
    load_builtin_agents()
    try:
        cls = LEARNERS.get(str(cfg.agent))
    except UnknownName as exc:
        raise SystemExit(f"error: {exc}") from None
    return cls.from_config(cfg, device)


def pad_tokens(trajs: list[dict[str, np.ndarray]]) -> torch.Tensor:
    """Instruction tokens of a batch, cut to its longest instruction: (B, L) int64."""
    L = max(int((t["tokens"] != 0).sum()) for t in trajs)
    tok = np.zeros((len(trajs), max(L, 1)), np.int64)
    for b, t in enumerate(trajs):
        tok[b] = t["tokens"][: tok.shape[1]]
    return torch.from_numpy(tok)


@dataclass
class Step:
    """What a learner's collection sees before it picks an action."""

    t: int                               # actions taken so far
    observation: dict[str, Any]          # what the agent observes
    pose: tuple[float, float, float]     # the world pose (privileged: the expert's input)
    oracle: Any                          # the episode's suite.oracle.Oracle, told of the last move
    last_action: int | None              # the action executed before (None: first step)
    moved: float | None                  # GPS metres it moved the base (None: first step)
    blocked: bool                        # the last action was a blocked FORWARD (core.actions.blocked_forward)


def expert_episode(env: Any, episode: Any, act: Callable[[Step], int], max_steps: int) -> tuple[int, Any]:
    """Step one training episode of ``env`` (a :class:`suite.env.VLNEnv`): the one stepping
    loop every learner's collection runs, so each family's expert hears of bumps the way the
    oracle agent that built the GT does (:meth:`suite.oracle.Oracle.observe_move`, from the
    GPS). ``act`` sees each step and returns the action to execute; the episode ends when the
    task does or after ``max_steps`` actions. Returns the number of actions and the last
    time step."""
    ts = env.reset(episode)
    oracle = env.oracle()
    last_xy, last_action, t = None, None, 0
    while not ts.last() and t < max_steps:
        xy = np.asarray(ts.observation["pose"][:2], np.float64)
        moved = None if last_xy is None else float(np.linalg.norm(xy - last_xy))
        pose = env.pose()
        blocked = oracle.observe_move(last_action, 0.0 if moved is None else moved, pose)
        action = int(act(Step(t, ts.observation, pose, oracle, last_action, moved, blocked)))
        ts = env.step(action)
        last_xy, last_action, t = xy, action, t + 1
    return t, ts


def path_key(episode: Any) -> tuple:
    """What the simulator and the experts read of an episode: episodes with equal keys (the
    instructions of one R2R path) give the same expert trajectory."""
    return (episode.scene_id, tuple(episode.start_position), float(episode.start_yaw),
            None if episode.goal is None else tuple(episode.goal), float(episode.goal_radius),
            None if episode.reference_path is None else tuple(map(tuple, episode.reference_path)))
