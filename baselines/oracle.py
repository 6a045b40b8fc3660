"""The oracle agent: VLN-CE's shortest-path follower to the goal.

It is the only built-in agent that reads privileged state, so it says so (`privileged = True`)
and the runner binds it to the environment's oracle explicitly; results of privileged agents
are upper bounds, not entries to compare against.
"""

from __future__ import annotations

from typing import Any

from suite.agents import Agent, register_agent


@register_agent("oracle")
class OracleAgent(Agent):
    privileged = True

    def __init__(self) -> None:
        self._env: Any = None

    def bind(self, env: Any) -> None:
        """Give the agent the environment whose oracle and pose it may read."""
        self._env = env

    def reset(self, episode: Any) -> None:
        super().reset(episode)
        self._last_pos = None

    def act(self, observation: dict) -> int:
        if self._env is None:
            raise RuntimeError("the oracle agent is privileged: the runner must call bind(env) first")
        oracle = self._env.oracle()
        pos = self._env.trajectory[-1]
        if self._last_pos is not None and pos == self._last_pos and self._last_action == 1:
            oracle.note_collision(self._env.pose())
        oracle.tick()
        self._last_action = oracle.shortest_path_action(self._env.pose())
        self._last_pos = pos
        return self._last_action
