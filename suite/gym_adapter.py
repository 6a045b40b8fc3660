"""A Gymnasium adapter for people who use that API: spaces mirror the dm_env specs."""

from __future__ import annotations

from typing import Any

import numpy as np
from dm_env import specs

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # optional dependency
    raise ImportError("the Gymnasium adapter needs gymnasium: pip install gymnasium") from e

from suite.episodes import Episode

RENDER_MODES = ("rgb_array",)


def spec_to_space(spec: specs.Array) -> spaces.Box:
    """The Box holding exactly the values a dm_env Array/BoundedArray spec allows."""
    dtype = np.dtype(spec.dtype)
    if isinstance(spec, specs.BoundedArray):
        low, high = spec.minimum, spec.maximum
    elif np.issubdtype(dtype, np.integer):
        low, high = np.iinfo(dtype).min, np.iinfo(dtype).max
    else:
        low, high = -np.inf, np.inf
    low = np.broadcast_to(np.asarray(low, dtype), spec.shape)
    high = np.broadcast_to(np.asarray(high, dtype), spec.shape)
    return spaces.Box(low, high, spec.shape, dtype)


class GymVLN(gym.Env):
    """A `VLNEnv` (dm_env) behind the Gymnasium `Env` API.

    Episodes: `reset(seed=s)` reseeds `np_random` and every reset draws the episode uniformly
    from the split with it, so the same seed always gives the same episode and the same first
    observation, and unseeded resets after it continue that sequence. `reset(options={"episode": e})`
    picks one instead: `e` is an index into the split, an episode id, or an `Episode`.

    `step` returns (obs, reward, terminated, truncated, info): terminated on STOP or a robot
    failure (dm_env discount 0), truncated when env.max_steps actions ran out (discount 1).
    Reward is always 0.0 (the benchmark scores episodes by their metrics). Stepping after the
    episode ended, or before a reset, raises `gymnasium.error.ResetNeeded`.

    info: reset gives {"episode_id", "scene_id", "instruction_text"}; step gives {"episode_id",
    "steps", "collisions"} and, on the step that ends the episode in a split with goals,
    "metrics" (the `VLNEnv.episode_result()` dict: SR, SPL, nDTW, ...).

    render_mode: None (`render()` returns None) or "rgb_array" (`render()` returns a copy of the
    last observed RGB frame, None before the first reset).
    """

    metadata = {"render_modes": list(RENDER_MODES)}

    @staticmethod
    def check_render_mode(render_mode: str | None, render: bool = True) -> None:
        """Raise ValueError for a render mode this env cannot honour."""
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, got {render_mode!r}")
        if render_mode == "rgb_array" and not render:
            raise ValueError("render_mode='rgb_array' needs render=True (render=False observes no RGB frames)")

    def __init__(self, env: Any, render_mode: str | None = None) -> None:
        self.check_render_mode(render_mode, bool(env.render))
        self.env = env
        self.render_mode = render_mode
        self.observation_space = spaces.Dict({k: spec_to_space(s) for k, s in env.observation_spec().items()})
        self.action_space = spaces.Discrete(env.action_spec().num_values)
        self._frame: np.ndarray | None = None
        self._running = False

    def _episode(self, options: dict | None) -> Episode:
        episodes = self.env.episodes
        if options is None:
            options = {}
        if not isinstance(options, dict) or set(options) - {"episode"}:
            raise ValueError(f"options must be None or a dict with the key 'episode', got {options!r}")
        choice = options.get("episode")
        if choice is None:
            return episodes[int(self.np_random.integers(len(episodes)))]
        if isinstance(choice, Episode):
            return choice
        if isinstance(choice, (int, np.integer)) and not isinstance(choice, bool):
            if 0 <= int(choice) < len(episodes):
                return episodes[int(choice)]
            raise ValueError(f"options['episode'] index must be in [0, {len(episodes) - 1}], got {choice}")
        if isinstance(choice, str):
            for e in episodes:
                if e.episode_id == choice:
                    return e
            raise ValueError(f"options['episode'] {choice!r} is not an episode id of this split "
                             f"(ids: {', '.join(e.episode_id for e in episodes[:5])}{', ...' if len(episodes) > 5 else ''})")
        raise ValueError(f"options['episode'] must be an index into the split, an episode id or an Episode, "
                         f"got {type(choice).__name__}")

    def _obs(self, observation: Any) -> dict[str, np.ndarray]:
        obs = {k: np.asarray(v) for k, v in observation.items()}
        if "rgb" in obs:
            self._frame = obs["rgb"]
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        ts = self.env.reset(self._episode(options))
        self._running = True
        e = self.env.task.episode
        return self._obs(ts.observation), {"episode_id": e.episode_id, "scene_id": e.scene_id,
                                           "instruction_text": e.instruction_text}

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if not self._running:
            raise gym.error.ResetNeeded("call reset() before step(): no episode is running")
        a = np.asarray(action)
        if a.shape != () or not np.issubdtype(a.dtype, np.integer) or not self.action_space.contains(int(a)):
            raise ValueError(f"action must be an integer in [0, {self.action_space.n - 1}] "
                             f"(0 STOP, 1 FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT), got {action!r}")
        ts = self.env.step(int(a))
        task = self.env.task
        terminated = bool(ts.last() and ts.discount == 0.0)
        truncated = bool(ts.last() and not terminated)
        info: dict[str, Any] = {"episode_id": task.episode.episode_id, "steps": task.steps,
                                "collisions": task.collisions}
        if ts.last():
            self._running = False
            if task.episode.goal is not None:
                info["metrics"] = self.env.episode_result()
        return self._obs(ts.observation), float(ts.reward or 0.0), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self._frame is None:
            return None
        return self._frame.copy()

    def close(self) -> None:
        self.env.close()
        self._running = False
