"""The benchmark's discrete action set (docs/design.md "Fixed numbers").

One definition for the robot, the environment, the experts and every agent, so an action id
means the same thing everywhere: 0 STOP, 1 MOVE_FORWARD (0.25 m), 2 TURN_LEFT (15 deg),
3 TURN_RIGHT (15 deg).
"""

from __future__ import annotations

__all__ = ["STOP", "MOVE_FORWARD", "TURN_LEFT", "TURN_RIGHT", "ACTIONS", "ACTION_NAMES", "NUM_ACTIONS",
           "BLOCKED_BELOW", "blocked_forward"]

STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT = 0, 1, 2, 3
ACTIONS: tuple[int, ...] = (STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT)
#: Action id -> name, for messages.
ACTION_NAMES: dict[int, str] = {STOP: "STOP", MOVE_FORWARD: "MOVE_FORWARD", TURN_LEFT: "TURN_LEFT",
                                TURN_RIGHT: "TURN_RIGHT"}
NUM_ACTIONS = len(ACTIONS)

#: A FORWARD that moved the base less than this (metres, of the commanded 0.25) was blocked.
BLOCKED_BELOW = 0.05


def blocked_forward(action: int | None, moved: float) -> bool:
    """The bump rule: whether a step was a FORWARD that an obstacle stopped, told from how far
    the base moved (the GPS), which is all an agent can see. One rule for the expert that
    builds the GT, the experts that label training data and the agents that react to bumps.
    A threshold rather than an exact same-position test: a FORWARD pressed into a wall still
    creeps a few millimetres, so the exact test misses almost every bump; 5 cm also counts a
    slide that gained almost nothing along the obstacle."""
    return action == MOVE_FORWARD and moved < BLOCKED_BELOW
