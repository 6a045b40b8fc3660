"""Privileged training signals: what an expert knows and an evaluated agent never sees.

The oracle reads the nav grid (geodesic fields), the episode's goal and reference path, and
the house's top-down semantic map. It gives the goal-directed shortest-path action, LAW's
reference-path-aligned action, the ground-truth waypoint (where the shortest path to the
next sub-goal crosses a circle around the agent), progress, and egocentric ground-truth maps.
Evaluation code hands agents observations only; the oracle object stays with the trainer.
:class:`OracleAgent` (registered as ``oracle``) is the one agent that follows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from core.actions import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT, blocked_forward
from scenes.navgrid import NavGrid
from suite.agents import Agent, register_agent

#: The experts a learner may imitate (``suite.train expert=``): the oracle's ``NAME_action``.
EXPERTS = ("shortest_path", "path_aligned")

def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class FollowerConfig:
    turn_rad: float = math.radians(15.0)
    lookahead: float = 0.5        # metres: the direction to head is chosen this far ahead
    directions: int = 48
    stop_distance: float = 0.3    # geodesic metres to the target at which the follower stops


class Oracle:
    """Expert signals for one episode in one house."""

    def __init__(self, ng: NavGrid, goal: np.ndarray, reference_path: np.ndarray, semantic: np.ndarray | None = None,
                 semantic_origin: tuple[float, float] | None = None, semantic_res: float = 0.12,
                 cfg: FollowerConfig | None = None) -> None:
        self.ng = ng
        self.goal = np.asarray(goal, float)[:2]
        self.ref = np.asarray(reference_path, float)[:, :2]
        self.cfg = cfg or FollowerConfig()
        self.semantic = semantic
        self.semantic_origin = semantic_origin
        self.semantic_res = semantic_res
        self.d0 = self.ng.geodesic_distance(self.ref[0], self.goal)
        self._path_dist: np.ndarray | None = None
        self._blocked: dict[int, int] = {}
        self._dirs: tuple[np.ndarray, np.ndarray] | None = None

    # -- distances ---------------------------------------------------------------------------
    def distance_to_goal(self, xy: np.ndarray) -> float:
        return self.ng.geodesic_distance(np.asarray(xy, float)[:2], self.goal)

    def progress(self, xy: np.ndarray) -> float:
        """VLN-CE progress target: share of the start-goal geodesic already covered, in [0, 1]."""
        if not np.isfinite(self.d0) or self.d0 <= 0:
            return 1.0
        return float(np.clip(1.0 - self.distance_to_goal(xy) / self.d0, 0.0, 1.0))

    # -- actions -------------------------------------------------------------------------------
    def _heading_to(self, xy: np.ndarray, target: np.ndarray) -> float | None:
        """Heading of the best free direction: the sample `lookahead` ahead with the lowest
        geodesic distance to target, reached by a straight free segment."""
        field = self.ng.geodesic_field(target)
        c = self.cfg
        angles, units = self._directions()
        here = float(self._field_at(field, self.ng.snap(xy) if not self.ng.is_navigable(xy) else xy))
        open_k = [k for k in range(c.directions) if self._blocked.get(k, 0) <= 0]
        # Shorter look-aheads rescue the follower in tight spots (door frames, corners).
        for reach in (c.lookahead, c.lookahead * 0.6, c.lookahead * 0.3):
            pts = xy[None] + reach * units          # all directions at once; the scan below keeps their order
            free = self.ng.is_navigable(pts)
            vals = self._field_at(field, pts).tolist()
            best, best_v = None, here
            for k in open_k:
                if free[k] and vals[k] < best_v - 1e-6 and self._free_segment(xy, pts[k]):
                    best, best_v = angles[k], vals[k]
            if best is not None:
                return best
        return None

    def _directions(self) -> tuple[np.ndarray, np.ndarray]:
        """The follower's candidate headings and their unit vectors (computed once)."""
        if self._dirs is None:
            angles = np.linspace(-math.pi, math.pi, self.cfg.directions, endpoint=False)
            self._dirs = (angles, np.array([[math.cos(a), math.sin(a)] for a in angles]))
        return self._dirs

    def _field_at(self, field: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """The field's value (float64) at each world point (..., 2); inf outside the grid."""
        ij = self.ng.world_to_cell(np.asarray(xy))
        h, w = field.shape
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < h) & (ij[..., 1] >= 0) & (ij[..., 1] < w)
        vals = field[np.clip(ij[..., 0], 0, h - 1), np.clip(ij[..., 1], 0, w - 1)].astype(np.float64)
        return np.where(inside, vals, math.inf)

    def _free_segment(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Free from just past a to b: the robot may stand a few cm off the eroded grid."""
        n = max(2, int(np.linalg.norm(b - a) / (self.ng.resolution / 2)) + 1)
        pts = a[None] + (b - a)[None] * np.linspace(0, 1, n)[1:, None]
        return bool(np.all(self.ng.is_navigable(pts)))

    def action_towards(self, pose: tuple[float, float, float], target: np.ndarray, stop_at_target: bool = True) -> int:
        x, y, yaw = pose
        xy = np.array([x, y])
        target = np.asarray(target, float)[:2]
        if self.ng.geodesic_distance(xy, target) <= self.cfg.stop_distance:
            return STOP if stop_at_target else MOVE_FORWARD
        heading = self._heading_to(xy, target)
        if heading is None:
            # Nothing reachable improves: done if close, else turn in place to find a way.
            if self.ng.geodesic_distance(xy, target) <= 1.0:
                return STOP if stop_at_target else MOVE_FORWARD
            return TURN_LEFT
        err = _wrap(heading - yaw)
        if abs(err) <= self.cfg.turn_rad / 2 + 1e-6:
            return MOVE_FORWARD
        return TURN_LEFT if err > 0 else TURN_RIGHT

    def shortest_path_action(self, pose: tuple[float, float, float]) -> int:
        """Goal-directed expert (VLN-CE's ShortestPathFollower)."""
        return self.action_towards(pose, self.goal)

    def path_aligned_action(self, pose: tuple[float, float, float]) -> int:
        """LAW's expert: head for the nearest reference node that is more than 0.5 m away and
        closer (geodesically) to the goal than the agent is; STOP at the goal."""
        xy = np.array(pose[:2])
        sub = self.subgoal(xy, min_ahead=0.5)
        if sub is None or np.allclose(sub, self.goal):
            return self.shortest_path_action(pose)
        return self.action_towards(pose, sub, stop_at_target=False)

    def observe_move(self, action: int | None, moved: float, pose: tuple[float, float, float]) -> bool:
        """Tell the follower what the last action did before it picks the next one: after a
        blocked FORWARD (:func:`core.actions.blocked_forward`) the heading at ``pose`` is
        avoided for the next few steps, so the expert turns away instead of pushing again.
        Call once per step (``action`` None at the first); returns whether it was blocked."""
        blocked = blocked_forward(action, moved)
        if blocked:
            k = int(round((_wrap(pose[2]) + math.pi) / (2 * math.pi) * self.cfg.directions)) % self.cfg.directions
            for dk in (-1, 0, 1):
                self._blocked[(k + dk) % self.cfg.directions] = 4
        self._blocked = {k: v - 1 for k, v in self._blocked.items() if v > 1}
        return blocked

    # -- waypoints and maps --------------------------------------------------------------------
    def subgoal(self, xy: np.ndarray, min_ahead: float = 0.5) -> np.ndarray | None:
        """Nearest reference node more than `min_ahead` away and closer to the goal than xy."""
        d_agent = self.distance_to_goal(xy)
        best, best_d = None, math.inf
        for p in self.ref:
            d = float(np.linalg.norm(p - xy))
            if d > min_ahead and self.distance_to_goal(p) < d_agent and d < best_d:
                best, best_d = p, d
        return best

    def waypoint(self, pose: tuple[float, float, float], radius: float = 3.0, sub_ahead: float = 3.0) -> np.ndarray:
        """Ground-truth waypoint, agent-relative (dx forward, dy left) in metres: where the
        shortest path to the next sub-goal (>= sub_ahead along the reference) crosses a circle
        of `radius` around the agent; the sub-goal itself when it is inside the circle."""
        xy = np.array(pose[:2])
        sub = self.subgoal(xy, min_ahead=sub_ahead)
        if sub is None:
            sub = self.goal
        path = self.ng.shortest_path(xy, sub)
        target = path[-1]
        acc = 0.0
        for a, b in zip(path[:-1], path[1:]):
            if np.linalg.norm(b - xy) >= radius:
                # Walk along segment a->b to the circle crossing.
                da, db = np.linalg.norm(a - xy), np.linalg.norm(b - xy)
                t = 1.0 if db == da else float(np.clip((radius - da) / (db - da), 0, 1))
                target = a + t * (b - a)
                break
            acc += float(np.linalg.norm(b - a))
        d = target - xy
        c, s = math.cos(pose[2]), math.sin(pose[2])
        return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])

    def _egocentric(self, world_map: np.ndarray, origin: tuple[float, float], res: float,
                    pose: tuple[float, float, float], size: int, cell: float, fill: float) -> np.ndarray:
        """Crop a world-aligned map around the agent: agent at the centre, heading up."""
        x, y, yaw = pose
        # Output pixel (u, v) -> world point; v grows downwards = backwards.
        scale = cell / res
        c, s = math.cos(yaw), math.sin(yaw)
        # world = pos + (up * fwd) + (right * -left); build the affine from output to input pixels
        cx, cy = (x - origin[0]) / res - 0.5, (y - origin[1]) / res - 0.5
        # dst (u, v): forward = (size/2 - v) * cell, left = (size/2 - u) * cell
        m = np.array([
            [scale * s, -scale * c, 0.0],
            [-scale * c, -scale * s, 0.0],
        ])
        h = (size - 1) / 2.0
        m[0, 2] = cx - (m[0, 0] * h + m[0, 1] * h)
        m[1, 2] = cy - (m[1, 0] * h + m[1, 1] * h)
        # warpAffine maps dst->src with WARP_INVERSE_MAP; src axes are (col = x, row = y).
        return cv2.warpAffine(world_map, m, (size, size), flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=fill)

    def semantic_map(self, pose: tuple[float, float, float], size: int = 100, cell: float = 0.12) -> np.ndarray:
        """Egocentric ground-truth 27-class map (uint8, size x size, agent at centre facing up)."""
        if self.semantic is None:
            raise ValueError("oracle was built without the house's semantic map")
        return self._egocentric(self.semantic, self.semantic_origin, self.semantic_res, pose, size, cell, 0)

    def distance_to_path_map(self, pose: tuple[float, float, float], size: int = 100, cell: float = 0.12) -> np.ndarray:
        """Egocentric map of each cell's distance (m) to the reference path (WS-MGMap's soft GT)."""
        if self._path_dist is None:
            ng = self.ng
            mask = np.full(ng.shape, 255, np.uint8)
            pts = ((self.ref - np.array(ng.origin)) / ng.resolution - 0.5).round().astype(np.int32)
            cv2.polylines(mask, [pts.reshape(-1, 1, 2)], False, 0, 1)
            self._path_dist = (cv2.distanceTransform(mask, cv2.DIST_L2, 5) * ng.resolution).astype(np.float32)
        return self._egocentric(self._path_dist, self.ng.origin, self.ng.resolution, pose, size, cell, 99.0)


@register_agent("oracle")
class OracleAgent(Agent):
    """VLN-CE's shortest-path follower to the goal: the task's privileged expert as an agent.

    It is the only built-in agent that reads privileged state, so it says so (``privileged``)
    and the runner binds it to the environment's oracle explicitly; results of privileged
    agents are upper bounds, not entries to compare against. The dataset build replays it to
    make the GT (suite.build.simulate_gt).
    """

    privileged = True

    def __init__(self) -> None:
        self._env: Any = None

    def bind(self, env: Any) -> None:
        """Give the agent the environment whose oracle and pose it may read."""
        self._env = env

    def reset(self, episode: Any) -> None:
        super().reset(episode)
        self._last: tuple[np.ndarray, int] | None = None

    def act(self, observation: dict) -> int:
        if self._env is None:
            raise RuntimeError("the oracle agent is privileged: the runner must call bind(env) first")
        oracle = self._env.oracle()
        xy = np.asarray(observation["pose"][:2], np.float64)   # the GPS, as every bump test reads it
        last_xy, last_action = self._last if self._last is not None else (xy, None)
        oracle.observe_move(last_action, float(np.linalg.norm(xy - last_xy)), self._env.pose())
        action = oracle.shortest_path_action(self._env.pose())
        self._last = (xy, action)
        return action
