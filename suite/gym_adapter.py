"""A Gymnasium adapter for people who use that API: spaces mirror the dm_env specs."""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # optional dependency
    raise ImportError("the Gymnasium adapter needs gymnasium: pip install gymnasium") from e


class GymVLN(gym.Env):
    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, env) -> None:
        self.env = env
        obs = env.observation_spec()
        self.observation_space = spaces.Dict({
            "rgb": spaces.Box(0, 255, obs["rgb"].shape, np.uint8),
            "depth": spaces.Box(0.0, float(obs["depth"].maximum), obs["depth"].shape, np.float32),
            "instruction": spaces.Box(0, np.iinfo(np.int32).max, obs["instruction"].shape, np.int32),
            "pose": spaces.Box(-np.inf, np.inf, (3,), np.float32),
        })
        self.action_space = spaces.Discrete(env.action_spec().num_values)
        self._last: dict[str, Any] | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        ts = self.env.reset((options or {}).get("episode"))
        self._last = dict(ts.observation)
        return self._last, {"episode": self.env.current_episode}

    def step(self, action: int):
        ts = self.env.step(int(action))
        self._last = dict(ts.observation)
        terminated = ts.last() and (self.env.task.stopped or bool(self.env.task.failed))
        truncated = ts.last() and not terminated
        info: dict[str, Any] = {"collided": self.env.task.collisions}
        if ts.last() and self.env.task.episode.goal is not None:
            info["metrics"] = self.env.episode_result()
        return self._last, 0.0, terminated, truncated, info

    def render(self):
        return None if self._last is None else self._last["rgb"]

    def close(self) -> None:
        self.env.close()
