"""The oracle's privileged signals on a synthetic grid: maps, waypoints, actions, progress."""

import math

import numpy as np
import pytest

from core.actions import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT
from scenes.navgrid import build_navgrid
from suite.oracle import Oracle


@pytest.fixture(scope="module")
def room():
    floor = np.array([[[0, 0, 0], [10, 0, 0], [10, 6, 0]], [[0, 0, 0], [10, 6, 0], [0, 6, 0]]], float)
    return build_navgrid(floor, [], 0.0, robot_radius=0.1)


def test_egocentric_map_puts_what_is_ahead_above_the_centre(room):
    sem = np.zeros((50, 84), np.uint8)  # 0.12 m cells covering the room
    origin = (0.0, 0.0)
    # Mark a class-5 blob at world (6.0, 3.0): 1 m ahead of an agent at (5, 3) facing +x.
    i, j = int(3.0 / 0.12), int(6.0 / 0.12)
    sem[i - 1:i + 2, j - 1:j + 2] = 5
    o = Oracle(room, np.array([9.0, 3.0]), np.array([[1.0, 3.0], [9.0, 3.0]]), sem, origin, 0.12)
    ego = o.semantic_map((5.0, 3.0, 0.0), size=100, cell=0.12)
    ys, xs = np.nonzero(ego == 5)
    assert abs(xs.mean() - 49.5) < 1.5 and abs((49.5 - ys.mean()) * 0.12 - 1.0) < 0.15
    # Facing +y (yaw 90 deg) the blob is on the agent's right.
    ego = o.semantic_map((5.0, 3.0, math.pi / 2), size=100, cell=0.12)
    ys, xs = np.nonzero(ego == 5)
    assert abs(ys.mean() - 49.5) < 1.5 and abs((xs.mean() - 49.5) * 0.12 - 1.0) < 0.15


def test_distance_to_path_map_is_zero_on_the_path(room):
    o = Oracle(room, np.array([9.0, 3.0]), np.array([[1.0, 3.0], [9.0, 3.0]]))
    m = o.distance_to_path_map((5.0, 3.0, 0.0), size=100, cell=0.12)
    assert m[49:51, 49:51].max() <= 0.15   # one nav-grid cell of rasterisation
    assert m[49 - 10, 49] <= 0.15          # 1.2 m ahead, still on the path
    assert m[49, 49 - 10] == pytest.approx(1.2, abs=0.1)   # 1.2 m to the left


def test_actions_turn_towards_the_goal_and_stop_there(room):
    o = Oracle(room, np.array([9.0, 3.0]), np.array([[1.0, 3.0], [9.0, 3.0]]))
    assert o.shortest_path_action((5.0, 3.0, 0.0)) == MOVE_FORWARD
    assert o.shortest_path_action((5.0, 3.0, math.pi / 2)) == TURN_RIGHT
    assert o.shortest_path_action((5.0, 3.0, -math.pi / 2)) == TURN_LEFT
    assert o.shortest_path_action((8.9, 3.0, 0.0)) == STOP
    assert o.progress(np.array([5.0, 3.0])) == pytest.approx(0.5, abs=0.02)


def test_law_action_follows_the_reference_not_the_goal(room):
    # The reference detours through (5, 5): LAW heads up there, the goal-directed expert does not.
    ref = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 1.0]])
    o = Oracle(room, ref[-1], ref)
    pose = (3.0, 1.0, 0.0)
    assert o.shortest_path_action(pose) == MOVE_FORWARD
    assert o.path_aligned_action(pose) == TURN_LEFT


def test_waypoint_lies_on_the_circle_towards_the_subgoal(room):
    o = Oracle(room, np.array([9.0, 3.0]), np.array([[1.0, 3.0], [5.0, 3.0], [9.0, 3.0]]))
    wp = o.waypoint((1.0, 3.0, 0.0), radius=3.0)
    assert wp == pytest.approx([3.0, 0.0], abs=0.1)
    wp = o.waypoint((1.0, 3.0, math.pi / 2), radius=2.0)  # agent faces +y: the waypoint is to its right
    assert wp == pytest.approx([0.0, -2.0], abs=0.1)


def test_one_bump_rule_a_forward_that_moved_under_5cm():
    from core.actions import BLOCKED_BELOW, blocked_forward

    assert BLOCKED_BELOW == 0.05
    assert blocked_forward(MOVE_FORWARD, 0.0) and blocked_forward(MOVE_FORWARD, 0.004)   # pressed, creeping
    assert not blocked_forward(MOVE_FORWARD, 0.177)     # a slide along a wall at 45 degrees
    assert not blocked_forward(TURN_LEFT, 0.0) and not blocked_forward(None, 0.0)


def test_after_a_bump_the_expert_avoids_that_heading_for_a_few_steps(room):
    o = Oracle(room, np.array([9.0, 3.0]), np.array([[1.0, 3.0], [9.0, 3.0]]))
    pose = (5.0, 3.0, 0.0)
    assert not o.observe_move(MOVE_FORWARD, 0.25, pose)
    assert o.shortest_path_action(pose) == MOVE_FORWARD
    assert o.observe_move(MOVE_FORWARD, 0.003, pose)        # the FORWARD did not get through
    assert o.shortest_path_action(pose) != MOVE_FORWARD     # it turns to go round
    for _ in range(3):
        o.observe_move(TURN_LEFT, 0.0, pose)
    assert o.shortest_path_action(pose) == MOVE_FORWARD     # the mark has expired
