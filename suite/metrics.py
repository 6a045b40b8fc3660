"""Per-episode navigation metrics (VLN-CE parity) and their aggregation.

Each metric is a small function ``EpisodeRecord -> float`` registered by name in
:data:`MEASURES`, so it can be tested on its own and so a user can add a measure without
touching :func:`compute_all`. Definitions follow VLN-CE (Krantz et al. 2020) and
docs/design.md "Fixed numbers" and "6. Metrics":

- ``TL``   trajectory length: sum of Euclidean displacements between consecutive positions.
- ``NE``   navigation error: geodesic distance from the final position to the goal.
- ``OS``   oracle success: some visited position (start included) is within
           ``success_distance`` (geodesic) of the goal.
- ``SR``   success: the agent called STOP *and* NE < ``success_distance``. Running out of
           steps near the goal is not a success (VLN-CE counts only explicit STOP).
- ``SPL``  SR * d0 / max(d0, TL).
- ``nDTW`` exp(-DTW(P, R) / (|R| * success_distance)), exact DTW with Euclidean point cost
           between the agent's positions P (recorded only when they change) and the
           reference path R. Exact dynamic programming rather than VLN-CE's ``fastdtw``
           approximation, so values are reproducible and independent of a radius setting.
- ``SDTW`` SR * nDTW.
- ``steps``, ``collisions``: counts.

Geodesic distances are computed in the ground plane (x, y of our z-up MuJoCo frame); the
callable returns ``inf`` for an unreachable pair, which makes NE infinite and the episode
unsuccessful rather than raising, because an agent that ends inside an obstacle's eroded
margin is a legitimate (failed) outcome.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from core.registry import Registry

__all__ = [
    "EpisodeRecord", "MEASURES", "METRIC_NAMES", "SUCCESS_DISTANCE", "DEDUP_TOL",
    "MOVE_COUNTS", "compute_all", "aggregate", "dtw", "dedup_consecutive",
]

#: VLN-CE's success radius in metres.
SUCCESS_DISTANCE = 3.0

#: Two consecutive positions closer than this (metres) count as "not changed" for nDTW.
#: VLN-CE compares Habitat positions exactly; under MuJoCo physics a turn in place can move
#: the base by micrometres, which would otherwise add one spurious DTW term per turn.
#: 1 mm is far below the 0.25 m forward step, so a real move is never dropped.
DEDUP_TOL = 1e-3

#: The metrics :func:`aggregate` reports, in table order.
METRIC_NAMES: tuple[str, ...] = (
    "TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "steps", "collisions")

Geodesic = Callable[[np.ndarray, np.ndarray], float]

MEASURES: Registry[Callable[["EpisodeRecord"], float]] = Registry("measure")


def _as_points(name: str, value, *, min_rows: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"EpisodeRecord.{name}: expected an (N, 3) array of positions, "
                         f"got shape {arr.shape}")
    if arr.shape[0] < min_rows:
        raise ValueError(f"EpisodeRecord.{name}: expected at least {min_rows} position(s), "
                         f"got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"EpisodeRecord.{name}: positions must be finite")
    return arr


@dataclass
class EpisodeRecord:
    """Everything the metrics need about one finished episode.

    ``trajectory`` holds the position after every step with the start position first
    (so ``len(trajectory) == steps + 1`` for a normal episode; not enforced, since an
    evaluator may record fewer). ``geodesic(xy_a, xy_b)`` returns metres or ``inf``.
    """

    trajectory: np.ndarray
    reference_path: np.ndarray
    goal: np.ndarray
    geodesic: Geodesic
    d0: float
    stopped: bool
    steps: int
    collisions: int
    success_distance: float = SUCCESS_DISTANCE

    def __post_init__(self) -> None:
        self.trajectory = _as_points("trajectory", self.trajectory, min_rows=1)
        self.reference_path = _as_points("reference_path", self.reference_path, min_rows=1)
        goal = np.asarray(self.goal, dtype=np.float64)
        if goal.shape != (3,):
            raise ValueError(f"EpisodeRecord.goal: expected shape (3,), got {goal.shape}")
        self.goal = goal
        if not callable(self.geodesic):
            raise ValueError("EpisodeRecord.geodesic: expected a callable (xy_a, xy_b) -> metres")
        self.d0 = float(self.d0)
        if math.isnan(self.d0) or self.d0 < 0:
            raise ValueError(f"EpisodeRecord.d0: expected a distance >= 0, got {self.d0}")
        if not (self.success_distance > 0):
            raise ValueError(
                f"EpisodeRecord.success_distance: expected > 0, got {self.success_distance}")
        for field in ("steps", "collisions"):
            v = getattr(self, field)
            if int(v) != v or v < 0:
                raise ValueError(f"EpisodeRecord.{field}: expected a count >= 0, got {v!r}")
            setattr(self, field, int(v))
        self.stopped = bool(self.stopped)

    # Cached because NE, OS, SR, SPL and SDTW all need geodesic distances, which can cost a
    # shortest-path query each; every distinct position is queried once per record.
    @cached_property
    def path(self) -> np.ndarray:
        """Agent positions with consecutive duplicates dropped (the nDTW point sequence)."""
        return dedup_consecutive(self.trajectory)

    @cached_property
    def goal_distances(self) -> np.ndarray:
        """Geodesic distance to the goal of every position in :attr:`path`."""
        g = self.goal[:2]
        return np.array([float(self.geodesic(p[:2], g)) for p in self.path], dtype=np.float64)

    @cached_property
    def final_distance(self) -> float:
        """Geodesic distance to the goal of the true final position (not its dedup proxy)."""
        final = self.trajectory[-1]
        if np.array_equal(final, self.path[-1]):
            return float(self.goal_distances[-1])
        return float(self.geodesic(final[:2], self.goal[:2]))


def dedup_consecutive(points: np.ndarray, tol: float = DEDUP_TOL) -> np.ndarray:
    """Drop each point that lies within ``tol`` of the last *kept* point.

    Comparing against the last kept point (not the immediate predecessor) stops a slow
    sub-tolerance drift from being dropped forever.
    """
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) == 0:
        return pts
    kept = [pts[0]]
    for p in pts[1:]:
        if np.linalg.norm(p - kept[-1]) >= tol:
            kept.append(p)
    return np.stack(kept)


def dtw(a: np.ndarray, b: np.ndarray) -> float:
    """Exact dynamic-time-warping distance with Euclidean point cost.

    D[i, j] = |a_i - b_j| + min(D[i-1, j], D[i, j-1], D[i-1, j-1]), D[0, 0] = |a_0 - b_0|;
    returns D[-1, -1]. Cells on one anti-diagonal depend only on the two previous
    anti-diagonals, so each diagonal is one vectorised numpy step: O(T*K) work in
    O(T+K) Python iterations.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if len(a) == 0 or len(b) == 0:
        raise ValueError("dtw: both sequences need at least one point")
    n, m = len(a), len(b)
    cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for s in range(2, n + m + 1):  # s = i + j in 1-based padded indices
        i = np.arange(max(1, s - m), min(n, s - 1) + 1)
        j = s - i
        best = np.minimum(np.minimum(D[i - 1, j], D[i, j - 1]), D[i - 1, j - 1])
        D[i, j] = cost[i - 1, j - 1] + best
    return float(D[n, m])


# -- measures -------------------------------------------------------------------------------

@MEASURES.register("TL")
def trajectory_length(rec: EpisodeRecord) -> float:
    """Sum of Euclidean displacements between consecutive positions (metres)."""
    return float(np.linalg.norm(np.diff(rec.trajectory, axis=0), axis=1).sum())


@MEASURES.register("NE")
def navigation_error(rec: EpisodeRecord) -> float:
    """Geodesic distance from the final position to the goal (``inf`` if unreachable)."""
    return rec.final_distance


@MEASURES.register("OS")
def oracle_success(rec: EpisodeRecord) -> float:
    """1.0 if any visited position (start included) was within the success radius."""
    near = bool(np.any(rec.goal_distances < rec.success_distance))
    return float(near or rec.final_distance < rec.success_distance)


@MEASURES.register("SR")
def success(rec: EpisodeRecord) -> float:
    """1.0 only if the agent called STOP within the success radius."""
    return float(rec.stopped and navigation_error(rec) < rec.success_distance)


@MEASURES.register("SPL")
def spl(rec: EpisodeRecord) -> float:
    """Success weighted by (normalised inverse) path length: SR * d0 / max(d0, TL)."""
    if not success(rec):
        return 0.0  # also avoids 0 * inf when d0 is infinite
    denom = max(rec.d0, trajectory_length(rec))
    return 1.0 if denom == 0 else rec.d0 / denom


@MEASURES.register("nDTW")
def ndtw(rec: EpisodeRecord) -> float:
    """Normalised DTW between the de-duplicated path and the reference path, in (0, 1]."""
    d = dtw(rec.path, rec.reference_path)
    return float(math.exp(-d / (len(rec.reference_path) * rec.success_distance)))


@MEASURES.register("SDTW")
def sdtw(rec: EpisodeRecord) -> float:
    """Success-weighted nDTW."""
    return ndtw(rec) if success(rec) else 0.0


@MEASURES.register("steps")
def steps(rec: EpisodeRecord) -> float:
    """Number of actions taken (STOP included, as in VLN-CE)."""
    return float(rec.steps)


@MEASURES.register("collisions")
def collisions(rec: EpisodeRecord) -> float:
    """Number of steps in which the robot collided."""
    return float(rec.collisions)


# -- batch helpers --------------------------------------------------------------------------

def compute_all(rec: EpisodeRecord, names: Iterable[str] | None = None) -> dict[str, float]:
    """Compute the named measures (default: :data:`METRIC_NAMES`) for one episode.

    Unknown names raise :class:`core.registry.UnknownName` listing the registered measures
    before anything is computed, so a typo never costs a geodesic query.
    """
    wanted = list(METRIC_NAMES if names is None else names)
    fns = [MEASURES.get(n) for n in wanted]
    return {n: float(fn(rec)) for n, fn in zip(wanted, fns)}


#: Per-episode counts of FORWARDs that met an obstacle: slid along it (the sliding rule) or
#: stopped there. The simulator reports them; poses alone (a submission) cannot tell them.
MOVE_COUNTS = ("slid_moves", "blocked_moves")


def aggregate(per_episode: Sequence[dict], diagnostics: Sequence[str] = ()) -> dict:
    """Mean of every standard metric over episodes, plus ``num_episodes``.

    OS, SR, SPL, nDTW and SDTW are fractions in [0, 1]. NE is a plain mean, so a single
    unreachable final position makes it ``inf``: we report that rather than silently
    dropping the episode. Only metrics from :data:`METRIC_NAMES` present in the episodes are
    averaged; one present in some episodes but missing in others is an error naming the
    episode, because averaging over a different subset per metric would mislead.

    ``diagnostics`` are the agent's own per-episode measures (:attr:`suite.agents.Agent.diagnostics`)
    and, like the move counts, are averaged over the episodes that report them.
    """
    if len(per_episode) == 0:
        raise ValueError("aggregate: no episodes to aggregate")
    present = [k for k in METRIC_NAMES if any(k in ep for ep in per_episode)]
    out: dict = {}
    for k in present:
        vals = []
        for i, ep in enumerate(per_episode):
            if k not in ep:
                eid = ep.get("episode_id", i)
                raise ValueError(f"aggregate: episode {eid!r} has no metric {k!r}")
            vals.append(float(ep[k]))
        out[k] = float(np.mean(vals))
    for k in (*MOVE_COUNTS, *diagnostics):  # where the episodes report them
        vals = [float(ep[k]) for ep in per_episode if k in ep]
        if vals:
            out[k] = float(np.mean(vals))
    out["num_episodes"] = len(per_episode)
    return out


def navgrid_geodesic(navgrid: Any) -> Callable[[Any, Any], float]:
    """The geodesic every scorer uses: the nav grid's, with an off-grid fallback.

    A robot pushed off the eroded free space (into a pocket, against furniture) has an
    infinite nav-grid distance although it plainly is somewhere; the distance is then taken
    from the nearest cell that reaches the goal, plus the straight offset to that cell. The
    runner and the submission scorer share this so they report the same numbers.
    """
    def geodesic(a: Any, b: Any) -> float:
        a, b = np.asarray(a, float)[:2], np.asarray(b, float)[:2]
        d = navgrid.geodesic_distance(a, b)
        if np.isfinite(d):
            return d
        field = navgrid.geodesic_field(b)
        ij = np.argwhere(np.isfinite(field))
        if len(ij) == 0:
            return d
        pts = navgrid.cell_to_world(ij)
        k = int(np.argmin(np.linalg.norm(pts - a, axis=1)))
        return float(field[tuple(ij[k])] + np.linalg.norm(pts[k] - a))

    return geodesic
