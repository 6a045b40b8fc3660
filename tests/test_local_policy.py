"""WS-MGMap's point-goal controller (agents/local_policy.py) on hand-made occupancy grids."""

from __future__ import annotations

import numpy as np

from agents.local_policy import Occupancy, PointGoalController
from core.actions import MOVE_FORWARD, TURN_LEFT


def _wall_with_gap(gap_rows: range) -> Occupancy:
    """A wall across the whole grid at x = 1.0 m (one cell thick) but for the rows in ``gap_rows``
    (cells of 0.1 m, row r at y = r * 0.1 m from the start)."""
    occ = Occupancy()
    col = occ.cell(np.array([1.05, 0.0]))[1]
    for r in range(occ.n):
        if r - occ.n // 2 not in gap_rows:
            occ.hits[r, col] = 2
    return occ


def test_the_controller_plans_around_a_wall_through_its_gap_and_stops_within_reach():
    """The waypoint is straight ahead behind a wall whose only gap (0.6 m) is to the left: the
    controller turns towards the gap instead of driving into the wall; with the gap straight
    ahead it drives forward; within 0.3 m of the waypoint it hands back (None)."""
    pose, target = np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0])
    left = PointGoalController(_wall_with_gap(range(10, 16)))    # y in [1.0, 1.6)
    heading = left._plan_heading(pose[:2], target)
    assert heading is not None and 0.3 < heading < 1.4
    assert left.act(pose, target) == TURN_LEFT
    ahead = PointGoalController(_wall_with_gap(range(-3, 3)))     # y in [-0.3, 0.3)
    assert ahead.act(pose, target) == MOVE_FORWARD
    assert ahead.act(np.array([1.9, 0.0, 0.0]), target) is None
