"""The benchmark's discrete action set (docs/design.md "Fixed numbers").

One definition for the robot, the environment, the experts and every agent, so an action id
means the same thing everywhere: 0 STOP, 1 MOVE_FORWARD (0.25 m), 2 TURN_LEFT (15 deg),
3 TURN_RIGHT (15 deg).
"""

from __future__ import annotations

__all__ = ["STOP", "MOVE_FORWARD", "TURN_LEFT", "TURN_RIGHT", "ACTIONS", "ACTION_NAMES", "NUM_ACTIONS"]

STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT = 0, 1, 2, 3
ACTIONS: tuple[int, ...] = (STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT)
#: Action id -> name, for messages.
ACTION_NAMES: dict[int, str] = {STOP: "STOP", MOVE_FORWARD: "MOVE_FORWARD", TURN_LEFT: "TURN_LEFT",
                                TURN_RIGHT: "TURN_RIGHT"}
NUM_ACTIONS = len(ACTIONS)
