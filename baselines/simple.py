"""VLN-CE's two non-learning baselines: ``random`` and ``handcrafted``.

They bound what the benchmark can measure: a learned agent that does not beat them has
learned nothing from vision or language. Both ignore observations.

Randomness is derived from ``(seed, episode_id)`` with ``zlib.crc32`` (stable across
processes and Python versions, unlike ``hash()``, which is salted per process), so an
episode gets the same actions whatever order or process evaluates it in.
"""

from __future__ import annotations

import zlib
from typing import Sequence

import numpy as np

from core.actions import ACTIONS, MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT
from suite.agents import Agent, EpisodeLike, register_agent

__all__ = ["RandomAgent", "HandcraftedAgent", "episode_rng"]

#: VLN-CE's action distribution of the R2R train split (STOP, FORWARD, LEFT, RIGHT).
TRAIN_ACTION_PROBS: tuple[float, ...] = (0.02, 0.68, 0.15, 0.15)

#: Average train oracle path (9.27 m) / 0.25 m forward step, as in VLN-CE.
DEFAULT_FORWARD_STEPS = 37

#: 15-degree turns in a full circle.
TURNS_PER_CIRCLE = 24


def episode_rng(seed: int, episode_id: object) -> np.random.Generator:
    """A generator that depends only on ``seed`` and the episode id."""
    key = zlib.crc32(str(episode_id).encode("utf-8"))
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, key])


class _SeededAgent(Agent):
    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)
        self.rng: np.random.Generator | None = None

    def reset(self, episode: EpisodeLike, seed: int | None = None) -> None:
        """Start an episode; ``seed`` overrides the constructor's seed for this episode."""
        super().reset(episode)
        self.rng = episode_rng(self.seed if seed is None else seed, episode.episode_id)

    def _require_reset(self) -> np.random.Generator:
        if self.rng is None:
            raise RuntimeError(f"{type(self).__name__}.act() called before reset(episode)")
        return self.rng


@register_agent("random")
class RandomAgent(_SeededAgent):
    """Samples each action independently from the train split's action distribution."""

    def __init__(self, probs: Sequence[float] = TRAIN_ACTION_PROBS, seed: int = 0) -> None:
        super().__init__(seed)
        p = np.asarray(probs, dtype=np.float64)
        if p.shape != (len(ACTIONS),) or np.any(p < 0) or not np.isclose(p.sum(), 1.0):
            raise ValueError(f"random agent: probs must be {len(ACTIONS)} non-negative numbers "
                             f"summing to 1 (STOP, FORWARD, LEFT, RIGHT), got {list(probs)}")
        self.probs = p / p.sum()

    def act(self, observation: dict) -> int:
        rng = self._require_reset()
        return int(rng.choice(len(ACTIONS), p=self.probs))


@register_agent("handcrafted")
class HandcraftedAgent(_SeededAgent):
    """Turn to a random heading, walk straight a fixed number of steps, then STOP.

    As in VLN-CE the number of turns is uniform in 0..24 (inclusive, so 0 and 360 degrees
    both occur) and the turns all go one way (right by default).
    """

    def __init__(self, forward_steps: int = DEFAULT_FORWARD_STEPS,
                 turn_action: int = TURN_RIGHT, seed: int = 0) -> None:
        super().__init__(seed)
        if int(forward_steps) != forward_steps or forward_steps < 0:
            raise ValueError(f"handcrafted agent: forward_steps must be an integer >= 0, "
                             f"got {forward_steps!r}")
        if turn_action not in (TURN_LEFT, TURN_RIGHT):
            raise ValueError(f"handcrafted agent: turn_action must be TURN_LEFT ({TURN_LEFT}) "
                             f"or TURN_RIGHT ({TURN_RIGHT}), got {turn_action!r}")
        self.forward_steps = int(forward_steps)
        self.turn_action = int(turn_action)
        self._turns_left = 0
        self._forward_left = 0

    def reset(self, episode: EpisodeLike, seed: int | None = None) -> None:
        super().reset(episode, seed)
        self.num_turns = int(self.rng.integers(0, TURNS_PER_CIRCLE + 1))
        self._turns_left = self.num_turns
        self._forward_left = self.forward_steps

    def act(self, observation: dict) -> int:
        self._require_reset()
        if self._turns_left > 0:
            self._turns_left -= 1
            return self.turn_action
        if self._forward_left > 0:
            self._forward_left -= 1
            return MOVE_FORWARD
        return STOP
