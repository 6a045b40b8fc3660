"""The point-goal controller that turns a waypoint into FORWARD / LEFT / RIGHT (WS-MGMap sec. 3.4).

The paper executes waypoints with a frozen DD-PPO point-goal policy. There is no such
pretrained policy here, so the controller is a classical one that, like DD-PPO, sees only
what the agent senses: an occupancy grid built from its own depth frames and GPS + compass
(no nav grid, no house), planned with fast marching (scikit-fmm) toward the waypoint, with
unknown space treated as free and obstacles inflated by the robot's radius. A forward step
that did not move the robot marks the cells in front of it as blocked, so the next plan goes
around. It never reads privileged state, so it is legal at evaluation time.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import skfmm

from agents.mapping import Camera
from core.actions import MOVE_FORWARD, TURN_LEFT, TURN_RIGHT

__all__ = ["Occupancy", "PointGoalController"]



class Occupancy:
    """World-aligned occupancy counts in the episode's start frame (x ahead, y left)."""

    def __init__(self, size_m: float = 32.0, res: float = 0.1, cam: Camera = Camera(), stride: int = 4,
                 obstacle_band: tuple[float, float] = (0.12, 1.4), max_depth: float = 6.0) -> None:
        self.res, self.cam, self.stride = float(res), cam, int(stride)
        self.n = int(round(size_m / res))
        self.band, self.max_depth = obstacle_band, float(max_depth)
        self.reset()

    def reset(self) -> None:
        self.hits = np.zeros((self.n, self.n), np.uint16)     # obstacle points per cell
        self.free = np.zeros((self.n, self.n), np.uint16)     # floor points per cell
        self.bumped = np.zeros((self.n, self.n), bool)

    def cell(self, xy: np.ndarray) -> np.ndarray:
        """World xy (..., 2) -> (row = y, col = x) integer cells, unclipped."""
        ij = np.floor(np.asarray(xy, float) / self.res).astype(np.int64) + self.n // 2
        return ij[..., ::-1]

    def update(self, depth: np.ndarray, pose: np.ndarray) -> None:
        """depth (H, W) metres; pose (x, y, yaw) from the GPS + compass sensor."""
        s = self.stride
        d = np.asarray(depth, np.float32)[s // 2::s, s // 2::s]
        h, w = d.shape
        f = (w / 2.0) / math.tan(math.radians(self.cam.hfov_deg) / 2.0)
        u = (np.arange(w) + 0.5 - w / 2.0) / f
        v = (h / 2.0 - (np.arange(h) + 0.5)) / f
        ok = (d > 1e-3) & (d < self.max_depth)
        fwd = d + self.cam.forward
        left = -d * u[None, :]
        height = self.cam.height + d * v[:, None]
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        c, sn = math.cos(yaw), math.sin(yaw)
        wx, wy = x + c * fwd - sn * left, y + sn * fwd + c * left
        rc = self.cell(np.stack([wx, wy], -1))
        inb = ok & (rc >= 0).all(-1) & (rc < self.n).all(-1)
        obst = inb & (height > self.band[0]) & (height < self.band[1])
        floor = inb & (height < 0.05)
        np.add.at(self.hits, (rc[obst][:, 0], rc[obst][:, 1]), 1)
        np.add.at(self.free, (rc[floor][:, 0], rc[floor][:, 1]), 1)

    def mark_bump(self, pose: np.ndarray, ahead: float = 0.22, half_width: float = 0.12) -> None:
        """A blocked forward step: the strip just ahead of the robot is an obstacle."""
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(yaw), math.sin(yaw)
        for a in np.linspace(0.12, ahead, 3):
            for l in np.linspace(-half_width, half_width, 5):
                r, col = self.cell(np.array([x + c * a - s * l, y + s * a + c * l]))
                if 0 <= r < self.n and 0 <= col < self.n:
                    self.bumped[r, col] = True

    def occupied(self) -> np.ndarray:
        return (self.hits >= 2) | self.bumped


class PointGoalController:
    """Fast-marching point-goal follower on the agent's own occupancy grid."""

    def __init__(self, occupancy: Occupancy, robot_radius: float = 0.1, margin: float = 0.08,
                 window_m: float = 9.0, turn_deg: float = 15.0, lookahead: float = 0.45,
                 reach: float = 0.3) -> None:
        self.occ = occupancy
        self.inflate = int(math.ceil((robot_radius + margin) / occupancy.res))
        self.half = int(round(window_m / 2 / occupancy.res))
        self.turn = math.radians(turn_deg)
        self.lookahead, self.reach = float(lookahead), float(reach)

    def act(self, pose: np.ndarray, target_xy: np.ndarray) -> int | None:
        """The next low-level action towards ``target_xy`` (world), or None once it is reached."""
        pose = np.asarray(pose, float)
        xy, target = pose[:2], np.asarray(target_xy, float)[:2]
        if np.linalg.norm(target - xy) <= self.reach:
            return None
        heading = self._plan_heading(xy, target)
        if heading is None:
            heading = math.atan2(target[1] - xy[1], target[0] - xy[0])
        err = (heading - pose[2] + math.pi) % (2 * math.pi) - math.pi
        if abs(err) <= self.turn / 2 + 1e-6:
            return MOVE_FORWARD
        return TURN_LEFT if err > 0 else TURN_RIGHT

    def _plan_heading(self, xy: np.ndarray, target: np.ndarray) -> float | None:
        occ, n, h = self.occ, self.occ.n, self.half
        r0, c0 = occ.cell(xy)
        rows = slice(max(0, r0 - h), min(n, r0 + h + 1))
        cols = slice(max(0, c0 - h), min(n, c0 + h + 1))
        blocked = occ.occupied()[rows, cols].astype(np.uint8)
        k = 2 * self.inflate + 1
        blocked = cv2.dilate(blocked, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))).astype(bool)
        ar, ac = r0 - rows.start, c0 - cols.start
        blocked[max(0, ar - 1):ar + 2, max(0, ac - 1):ac + 2] = False  # never plan from inside an obstacle
        tr, tc = occ.cell(target)
        tr, tc = int(np.clip(tr - rows.start, 0, blocked.shape[0] - 1)), int(np.clip(tc - cols.start, 0, blocked.shape[1] - 1))
        if blocked[tr, tc]:
            free = np.argwhere(~blocked)
            if len(free) == 0:
                return None
            tr, tc = free[np.argmin(((free - [tr, tc]) ** 2).sum(1))]
        phi = np.ones(blocked.shape)
        phi[tr, tc] = -1
        try:
            dist = skfmm.distance(np.ma.MaskedArray(phi, blocked), dx=occ.res)
        except ValueError:
            return None
        dist = np.ma.filled(dist, np.inf)
        if not np.isfinite(dist[ar, ac]):
            return None
        # Head for the cell within the look-ahead disc that is closest (geodesically) to the target.
        rad = max(1, int(round(self.lookahead / occ.res)))
        r_lo, r_hi = max(0, ar - rad), min(blocked.shape[0], ar + rad + 1)
        c_lo, c_hi = max(0, ac - rad), min(blocked.shape[1], ac + rad + 1)
        win = dist[r_lo:r_hi, c_lo:c_hi].copy()
        rr, cc = np.mgrid[r_lo:r_hi, c_lo:c_hi]
        win[(rr - ar) ** 2 + (cc - ac) ** 2 > rad * rad] = np.inf
        i, j = np.unravel_index(np.argmin(win), win.shape)
        br, bc = r_lo + i, c_lo + j
        if (br, bc) == (ar, ac):
            return None
        return math.atan2(br - ar, bc - ac)  # rows grow with y, cols with x
