"""Navigation grid and navigation ground truth for a scene.

Episodes, the metrics (geodesic distance to goal, success = within 3 m geodesic) and the oracle's
shortest-path follower all read the same 2-D occupancy grid, so it is built once per scene from the
scene's *collision* geometry (the convex parts MuJoCo actually collides with) and its floor
triangles. World frame is MuJoCo's: z up, metres.

Conventions
-----------
* ``origin`` is the world (x, y) of the *corner* of cell ``[0, 0]``; row ``i`` grows with y and
  column ``j`` grows with x, so cell ``(i, j)`` covers
  ``[ox + j*res, ox + (j+1)*res) x [oy + i*res, oy + (i+1)*res)`` and its centre is at
  ``origin + (j + 0.5, i + 0.5) * res``.
* The origin is placed a whole number of cells below the floor's minimum corner, so a floor whose
  extent is a multiple of the resolution covers exactly ``extent / res`` cells (4 m at 5 cm -> 80).
* ``floor``: the cell centre lies inside (or on the edge of) a floor triangle.
* ``occupied``: *conservative* rasterisation of each obstacle's footprint - every cell whose square
  the footprint overlaps (by more than floating-point noise) is marked, so a 2 cm wall or a thin
  leg blocks even if it covers no cell centre. Footprints aligned with cell boundaries mark exactly
  the cells they cover.
* ``free``: cells whose centre is farther than ``robot_radius`` from the centre of every non-floor
  or occupied cell (Euclidean distance transform on cell centres).
"""

from __future__ import annotations

import os
import zipfile
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Sequence

import cv2
import numpy as np
import skfmm
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["NavGrid", "build_navgrid", "footprint_skirts", "semantic_topdown", "grid_for"]

_EPS_CELL = 1e-6          # overlap (in cells) below which a footprint does not "touch" a cell
_FIELD_CACHE_SIZE = 64
_FORMAT_VERSION = 1
_NAV_KEYS = ("resolution", "origin", "floor_z", "robot_radius", "floor", "occupied", "free",
             "components", "version")
# 8-neighbourhood offsets (drow, dcol) and their lengths in cells.
_NBR = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
_NBR_LEN = np.hypot(_NBR[:, 0], _NBR[:, 1])


# ----------------------------------------------------------------------------------------------
# Rasterisation
# ----------------------------------------------------------------------------------------------

def _pad_polygons(polys: Sequence[np.ndarray]) -> np.ndarray:
    """Stack polygons of different vertex counts into (N, Vmax, 2) by repeating the last vertex.

    Repeated vertices add zero-length edges, which the span computation ignores, so all polygons
    can be rasterised in one vectorised pass.
    """
    vmax = max(len(p) for p in polys)
    out = np.empty((len(polys), vmax, 2), dtype=np.float64)
    for k, p in enumerate(polys):
        n = len(p)
        out[k, :n] = p
        out[k, n:] = p[n - 1]
    return out


def _polygon_spans(polys: Sequence[np.ndarray], shape: tuple[int, int], touch: bool,
                   max_elems: int = 4_000_000) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                         np.ndarray]:
    """Horizontal spans covered by convex polygons given in *pixel* coordinates.

    Pixel coordinates put the centre of cell (i, j) at (x=j, y=i). With ``touch=False`` a cell
    is covered when its centre lies in the closed polygon; with ``touch=True`` when its unit square
    overlaps the polygon (conservative rasterisation; degenerate polygons - segments, points -
    still mark the cells they pass through). Returns (poly_index, row, col_first, col_last) with
    inclusive, grid-clipped column ranges; polygons are handled in chunks to bound memory.
    """
    H, W = shape
    empty = (np.zeros(0, np.int64),) * 4
    if len(polys) == 0:
        return empty
    out_p, out_r, out_c0, out_c1 = [], [], [], []
    order = np.argsort([len(p) for p in polys], kind="stable")  # similar sizes pad less
    start = 0
    while start < len(order):
        # Grow the chunk while its estimated work stays under max_elems.
        stop, work = start, 0
        while stop < len(order):
            p = polys[order[stop]]
            rows = float(np.ptp(p[:, 1])) + 2.0
            w = rows * len(p)
            if stop > start and work + w > max_elems:
                break
            work += w
            stop += 1
        idx = order[start:stop]
        start = stop
        P = _pad_polygons([polys[k] for k in idx])                   # (N, V, 2)
        ymin, ymax = P[:, :, 1].min(1), P[:, :, 1].max(1)
        if touch:
            r0 = np.floor(ymin + _EPS_CELL - 0.5).astype(np.int64) + 1
            r1 = np.ceil(ymax - _EPS_CELL + 0.5).astype(np.int64) - 1
            # A horizontal degenerate polygon lying inside a row still marks that row.
            flat = r0 > r1
            r0 = np.where(flat, np.floor(ymin + 0.5).astype(np.int64), r0)
            r1 = np.where(flat, r0, r1)
        else:
            r0 = np.ceil(ymin).astype(np.int64)
            r1 = np.floor(ymax).astype(np.int64)
        r0 = np.maximum(r0, 0)
        r1 = np.minimum(r1, H - 1)
        cnt = np.maximum(r1 - r0 + 1, 0)
        if cnt.sum() == 0:
            continue
        pid = np.repeat(np.arange(len(idx)), cnt)
        first = np.cumsum(cnt) - cnt
        row = r0[pid] + (np.arange(cnt.sum()) - first[pid])
        if touch:
            y0 = np.maximum(row - 0.5, ymin[pid])
            y1 = np.minimum(row + 0.5, ymax[pid])
        else:
            y0 = y1 = row.astype(np.float64)
        V = P[pid]                                                   # (M, V, 2)
        xa, ya = V[:, :, 0], V[:, :, 1]
        Vb = np.roll(V, -1, axis=1)
        xb, yb = Vb[:, :, 0], Vb[:, :, 1]
        inf = np.inf
        # Vertices inside the band.
        inb = (ya >= y0[:, None]) & (ya <= y1[:, None])
        xl = np.where(inb, xa, inf).min(1)
        xr = np.where(inb, xa, -inf).max(1)
        dy = yb - ya
        nz = dy != 0
        safe = np.where(nz, dy, 1.0)
        for c in (y0, y1):
            cc = c[:, None]
            hit = nz & ((ya - cc) * (yb - cc) <= 0)
            xi = xa + (cc - ya) / safe * (xb - xa)
            xl = np.minimum(xl, np.where(hit, xi, inf).min(1))
            xr = np.maximum(xr, np.where(hit, xi, -inf).max(1))
        ok = xl <= xr
        if touch:
            c0 = np.floor(xl + _EPS_CELL - 0.5) + 1
            c1 = np.ceil(xr - _EPS_CELL + 0.5) - 1
            thin = ok & (c0 > c1)          # vertical degenerate polygon inside one column
            c0 = np.where(thin, np.floor(xl + 0.5), c0)
            c1 = np.where(thin, c0, c1)
        else:
            c0 = np.ceil(xl)
            c1 = np.floor(xr)
        ok &= (c1 >= 0) & (c0 <= W - 1) & (c0 <= c1)
        out_p.append(idx[pid[ok]])
        out_r.append(row[ok])
        out_c0.append(np.clip(c0[ok], 0, W - 1).astype(np.int64))
        out_c1.append(np.clip(c1[ok], 0, W - 1).astype(np.int64))
    if not out_p:
        return empty
    return (np.concatenate(out_p), np.concatenate(out_r), np.concatenate(out_c0),
            np.concatenate(out_c1))


def _fill_spans(shape: tuple[int, int], rows: np.ndarray, c0: np.ndarray,
                c1: np.ndarray) -> np.ndarray:
    """Union of spans as a boolean mask (difference array + cumulative sum: no Python loop)."""
    H, W = shape
    diff = np.bincount(rows * (W + 1) + c0, minlength=H * (W + 1))
    diff -= np.bincount(rows * (W + 1) + c1 + 1, minlength=H * (W + 1))
    return np.cumsum(diff.reshape(H, W + 1), axis=1)[:, :W] > 0


def _hull2d(pts: np.ndarray) -> np.ndarray:
    """2-D convex hull (counter-clockwise or clockwise, any start) tolerant of degenerate input.

    cv2.convexHull handles collinear / repeated points (a wall modelled as a flat quad) where
    qhull would raise; indices are taken so the hull keeps the float64 coordinates.
    """
    pts = np.unique(np.asarray(pts, np.float64), axis=0)
    if len(pts) <= 2:
        return pts
    # Subtract the mean so float32 keeps sub-millimetre precision far from the origin.
    c = pts.mean(0)
    idx = cv2.convexHull((pts - c).astype(np.float32), returnPoints=False).reshape(-1)
    return pts[idx]


_PAIR_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _slab_points(v: np.ndarray, lo: float, hi: float) -> np.ndarray | None:
    """xy points whose 2-D hull is the footprint of convex part ``v`` clipped to lo <= z <= hi.

    The clipped polytope's vertices are the part's vertices inside the slab plus the points where
    its edges cross the slab planes. Without face data we intersect *every* vertex pair's segment
    with the planes: each such segment lies inside the convex part, so the extra points lie inside
    the section and the hull is unchanged, while the true edges are among the pairs.
    Returns None when the part does not overlap the open slab.
    """
    z = v[:, 2]
    zmin, zmax = float(z.min()), float(z.max())
    if zmax <= lo or zmin >= hi:
        return None
    if zmin >= lo and zmax <= hi:
        return v[:, :2]
    n = len(v)
    if n not in _PAIR_CACHE:
        _PAIR_CACHE[n] = np.triu_indices(n, 1)
    ia, ib = _PAIR_CACHE[n]
    parts = [v[(z >= lo) & (z <= hi), :2]]
    za, zb = z[ia], z[ib]
    for c in (lo, hi):
        if zmin < c < zmax:
            cross = (za - c) * (zb - c) < 0
            a, b = v[ia[cross]], v[ib[cross]]
            t = (c - a[:, 2]) / (b[:, 2] - a[:, 2])
            parts.append(a[:, :2] + t[:, None] * (b[:, :2] - a[:, :2]))
    pts = np.concatenate(parts)
    return pts if len(pts) else None


# ----------------------------------------------------------------------------------------------
# NavGrid
# ----------------------------------------------------------------------------------------------

@dataclass(eq=False)
class NavGrid:
    """Occupancy / navigability grid of one floor of a scene, plus geodesic queries on it.

    Compare grids field by field (arrays), not with ``==``. Geodesic fields are cached per goal
    cell (LRU, 64 entries), so repeated metric queries towards the same goal cost one FMM solve.
    """

    resolution: float
    origin: tuple[float, float]
    floor_z: float
    robot_radius: float
    floor: np.ndarray
    occupied: np.ndarray
    free: np.ndarray
    components: np.ndarray
    _fields: OrderedDict = field(default_factory=OrderedDict, init=False, repr=False)
    _snap_idx: np.ndarray | None = field(default=None, init=False, repr=False)
    _bboxes: list | None = field(default=None, init=False, repr=False)

    # -- geometry --------------------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) = (rows along y, columns along x)."""
        return tuple(self.free.shape)  # type: ignore[return-value]

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """World (..., 2) (x, y) -> integer (..., 2) (row, col); not clipped to the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        u = np.floor((xy - np.asarray(self.origin)) / self.resolution).astype(np.int64)
        return u[..., ::-1].copy()

    def cell_to_world(self, ij: np.ndarray) -> np.ndarray:
        """Integer (..., 2) (row, col) -> world (..., 2) (x, y) of the cell centres."""
        ij = np.asarray(ij, dtype=np.float64)
        return np.asarray(self.origin) + (ij[..., ::-1] + 0.5) * self.resolution

    def _in_grid(self, ij: np.ndarray) -> np.ndarray:
        H, W = self.shape
        return (ij[..., 0] >= 0) & (ij[..., 0] < H) & (ij[..., 1] >= 0) & (ij[..., 1] < W)

    def is_navigable(self, xy: np.ndarray) -> bool | np.ndarray:
        """True where the point's cell is free (robot centre may be there). Scalar in, bool out."""
        xy = np.asarray(xy, dtype=np.float64)
        ij = self.world_to_cell(xy)
        inside = self._in_grid(ij)
        H, W = self.shape
        r = np.clip(ij[..., 0], 0, H - 1)
        c = np.clip(ij[..., 1], 0, W - 1)
        res = inside & self.free[r, c]
        return bool(res) if xy.ndim == 1 else res

    def snap(self, xy: np.ndarray) -> np.ndarray:
        """Centre of the free cell nearest to the point's (grid-clipped) cell; (..., 2) world.

        A free point maps to its own cell centre. Uses a distance transform with indices that is
        computed once per grid, so snapping many points is a table look-up.
        """
        if not self.free.any():
            raise ValueError("NavGrid has no free cell to snap to")
        if self._snap_idx is None:
            _, idx = ndimage.distance_transform_edt(~self.free, return_indices=True)
            self._snap_idx = idx.astype(np.int32)
        ij = self.world_to_cell(xy)
        H, W = self.shape
        r = np.clip(ij[..., 0], 0, H - 1)
        c = np.clip(ij[..., 1], 0, W - 1)
        nij = np.stack([self._snap_idx[0][r, c], self._snap_idx[1][r, c]], axis=-1)
        return self.cell_to_world(nij)

    def area(self, component: int | None = None) -> float:
        """Free area in m^2, of the whole grid or of one component (1 = largest)."""
        n = int(self.free.sum()) if component is None else int((self.components == component).sum())
        return n * self.resolution ** 2

    # -- geodesics -------------------------------------------------------------------------

    def _goal_cell(self, xy: np.ndarray) -> tuple[int, int]:
        xy = np.asarray(xy, dtype=np.float64)
        if not self.is_navigable(xy):
            xy = self.snap(xy)
        i, j = self.world_to_cell(xy)
        return int(i), int(j)

    def _component_bboxes(self) -> list:
        if self._bboxes is None:
            self._bboxes = ndimage.find_objects(self.components)
        return self._bboxes

    def _field_for_cell(self, cell: tuple[int, int]) -> np.ndarray:
        f = self._fields.get(cell)
        if f is not None:
            self._fields.move_to_end(cell)
            return f
        f = self._compute_field(cell)
        f.setflags(write=False)
        self._fields[cell] = f
        if len(self._fields) > _FIELD_CACHE_SIZE:
            self._fields.popitem(last=False)
        return f

    def _compute_field(self, cell: tuple[int, int]) -> np.ndarray:
        """FMM distance from the goal cell's centre over the goal's component (second order).

        skfmm measures from the zero level set, which lies half a cell from the goal centre when
        only the goal cell is negative; adding res/2 restores the distance to the centre (exact
        along the axes, ~+1 cm on the diagonal neighbours, negligible far away). FMM only
        propagates through 4-neighbours, so parts of an 8-connected component joined only by a
        diagonal pinch are finished with an 8-neighbour Dijkstra seeded from the reached cells.
        """
        H, W = self.shape
        res = self.resolution
        out = np.full((H, W), np.inf, dtype=np.float32)
        lab = int(self.components[cell])
        if lab <= 0:
            return out
        sl = self._component_bboxes()[lab - 1]
        # One cell of padding keeps the zero contour off the array edge.
        r0, r1 = max(sl[0].start - 1, 0), min(sl[0].stop + 1, H)
        c0, c1 = max(sl[1].start - 1, 0), min(sl[1].stop + 1, W)
        comp = self.components[r0:r1, c0:c1] == lab
        gi, gj = cell[0] - r0, cell[1] - c0
        phi = np.ones(comp.shape)
        phi[gi, gj] = -1.0
        sub = np.full(comp.shape, np.inf)
        if comp.sum() > 1:
            try:
                d = skfmm.distance(np.ma.MaskedArray(phi, ~comp), dx=res, order=2)
                vals = np.ma.filled(d, np.inf).astype(np.float64)
                sub = np.where(comp & np.isfinite(vals), np.abs(vals) + 0.5 * res, np.inf)
            except ValueError:       # no zero contour: goal isolated in 4-connectivity
                pass
        sub[gi, gj] = 0.0
        missing = comp & ~np.isfinite(sub)
        if missing.any():
            sub = self._dijkstra_fill(sub, comp)
        out[r0:r1, c0:c1] = sub.astype(np.float32)
        return out

    def _dijkstra_fill(self, sub: np.ndarray, comp: np.ndarray) -> np.ndarray:
        """Extend a partial field to the rest of ``comp`` with an 8-neighbour Dijkstra.

        A virtual source node links to every reached cell with its field value as edge weight,
        so the result continues the FMM values across diagonal-only links.
        """
        h, w = comp.shape
        res = self.resolution
        idx = np.arange(h * w).reshape(h, w)
        src, dst, wt = [], [], []
        for (di, dj), ln in zip(_NBR, _NBR_LEN):
            a = comp[max(-di, 0):h - max(di, 0), max(-dj, 0):w - max(dj, 0)]
            b = comp[max(di, 0):h - max(-di, 0), max(dj, 0):w - max(-dj, 0)]
            m = a & b
            ia = idx[max(-di, 0):h - max(di, 0), max(-dj, 0):w - max(dj, 0)][m]
            ib = idx[max(di, 0):h - max(-di, 0), max(dj, 0):w - max(-dj, 0)][m]
            src.append(ia)
            dst.append(ib)
            wt.append(np.full(len(ia), ln * res))
        reached = np.flatnonzero(np.isfinite(sub).ravel() & comp.ravel())
        virt = h * w
        src.append(np.full(len(reached), virt))
        dst.append(reached)
        wt.append(sub.ravel()[reached] + 1e-9)   # csgraph drops explicit zero weights
        g = coo_matrix((np.concatenate(wt), (np.concatenate(src), np.concatenate(dst))),
                       shape=(virt + 1, virt + 1)).tocsr()
        dist = dijkstra(g, directed=True, indices=virt)[:virt].reshape(h, w)
        return np.where(np.isfinite(sub), sub, np.where(comp, dist, np.inf))

    def geodesic_field(self, goal_xy: np.ndarray) -> np.ndarray:
        """float32 (H, W) geodesic distance (m) from each free cell centre to the goal cell centre.

        np.inf where not free or not in the goal's component. A non-navigable goal is snapped to
        the nearest free cell first. The returned array is cached and read-only.
        """
        return self._field_for_cell(self._goal_cell(goal_xy))

    def _segment_free(self, p: np.ndarray, q: np.ndarray) -> bool:
        """True when every sample of segment p-q, spaced <= res/4, lies on a free cell."""
        L = float(np.hypot(*(q - p)))
        n = 2 * max(1, int(np.ceil(L / (0.5 * self.resolution))))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        return bool(np.all(self.is_navigable(p + t * (q - p))))

    def geodesic_distance(self, a_xy: np.ndarray, b_xy: np.ndarray) -> float:
        """Geodesic distance (m) from a to b; inf if they are in different components.

        Uses b's cached field (distance to b's cell centre). If the straight segment a-b stays on
        free cells the Euclidean distance is returned (exact). Otherwise the field is interpolated
        bilinearly at a from the four surrounding cell centres, using only finite (reachable)
        ones with renormalised weights; the result is never less than the Euclidean distance.
        The approximation error is below half a cell diagonal (~3.5 cm at 5 cm cells).
        Non-navigable endpoints are snapped to the nearest free cell first.
        """
        a = np.asarray(a_xy, dtype=np.float64)
        b = np.asarray(b_xy, dtype=np.float64)
        if not self.is_navigable(a):
            a = self.snap(a)
        if not self.is_navigable(b):
            b = self.snap(b)
        ca, cb = self.world_to_cell(a), self.world_to_cell(b)
        la, lb = self.components[ca[0], ca[1]], self.components[cb[0], cb[1]]
        if la != lb or la <= 0:
            return float("inf")
        eucl = float(np.hypot(*(b - a)))
        if self._segment_free(a, b):
            return eucl
        f = self._field_for_cell((int(cb[0]), int(cb[1])))
        # Bilinear interpolation on cell centres.
        u = (a - np.asarray(self.origin)) / self.resolution - 0.5     # (x, y) in centre units
        j0, i0 = int(np.floor(u[0])), int(np.floor(u[1]))
        fx, fy = u[0] - j0, u[1] - i0
        H, W = self.shape
        num = den = 0.0
        for di, dj, wgt in ((0, 0, (1 - fx) * (1 - fy)), (0, 1, fx * (1 - fy)),
                            (1, 0, (1 - fx) * fy), (1, 1, fx * fy)):
            i, j = i0 + di, j0 + dj
            if 0 <= i < H and 0 <= j < W and np.isfinite(f[i, j]) and wgt > 0:
                num += wgt * float(f[i, j])
                den += wgt
        val = num / den if den > 0 else float(f[ca[0], ca[1]])
        return max(val, eucl)

    def shortest_path(self, a_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
        """(K, 2) world polyline from a (first point) to b (last point) through free cells.

        Steepest descent on b's geodesic field over the 8-neighbourhood gives a cell chain, which
        is string-pulled: from each kept point we jump to the farthest later point (galloping then
        bisection) whose straight segment stays on free cells, sampled at <= res/4. Non-navigable
        endpoints are joined to their snapped cell centres by a first / last straight segment.
        Raises ValueError when b is unreachable from a.
        """
        a = np.asarray(a_xy, dtype=np.float64).reshape(2)
        b = np.asarray(b_xy, dtype=np.float64).reshape(2)
        s = a if self.is_navigable(a) else self.snap(a)
        t = b if self.is_navigable(b) else self.snap(b)
        cs, ct = self.world_to_cell(s), self.world_to_cell(t)
        if self.components[cs[0], cs[1]] != self.components[ct[0], ct[1]]:
            raise ValueError(f"shortest_path: {b.tolist()} is unreachable from {a.tolist()}")
        f = self._field_for_cell((int(ct[0]), int(ct[1])))
        H, W = self.shape
        i, j = int(cs[0]), int(cs[1])
        goal = (int(ct[0]), int(ct[1]))
        chain = [(i, j)]
        visited = {(i, j)}
        fl = f  # local alias
        for _ in range(H * W):
            if (i, j) == goal:
                break
            # Least unvisited neighbour; on a discretisation plateau this may not decrease,
            # the visited set still guarantees progress.
            best, bi, bj = np.inf, -1, -1
            for di, dj in _NBR.tolist():
                ni, nj = i + di, j + dj
                if 0 <= ni < H and 0 <= nj < W:
                    v = float(fl[ni, nj])
                    if v < best and (ni, nj) not in visited:
                        best, bi, bj = v, ni, nj
            if not np.isfinite(best):
                raise ValueError(f"shortest_path: descent from {a.tolist()} got stuck")
            i, j = bi, bj
            visited.add((i, j))
            chain.append((i, j))
        else:
            raise ValueError(f"shortest_path: descent from {a.tolist()} did not reach the goal")
        pts = self.cell_to_world(np.array(chain))
        pts[0], pts[-1] = s, t
        if len(pts) == 1:
            pts = np.stack([s, t])
        pulled = self._string_pull(pts)
        out = [a] if not np.array_equal(a, s) else []
        out.extend(pulled)
        if not np.array_equal(b, t):
            out.append(b)
        path = np.asarray(out, dtype=np.float64)
        # Drop consecutive duplicates (e.g. a == b).
        keep = np.ones(len(path), bool)
        keep[1:] = np.any(np.diff(path, axis=0) != 0, axis=1)
        path = path[keep]
        if len(path) == 1:
            path = np.stack([path[0], path[0]])
        return path

    def _string_pull(self, pts: np.ndarray) -> list[np.ndarray]:
        n = len(pts)
        out = [pts[0]]
        k = 0
        while k < n - 1:
            if self._segment_free(pts[k], pts[n - 1]):
                out.append(pts[n - 1])
                break
            # Gallop: find a failing step, then bisect for the last visible point.
            lo, step = k + 1, 1
            hi = None
            while True:
                cand = k + step
                if cand >= n - 1:
                    hi = n - 1
                    break
                if self._segment_free(pts[k], pts[cand]):
                    lo = cand
                    step *= 2
                else:
                    hi = cand
                    break
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if self._segment_free(pts[k], pts[mid]):
                    lo = mid
                else:
                    hi = mid
            out.append(pts[lo])
            k = lo
        return out

    # -- sampling & persistence ------------------------------------------------------------

    def sample_free(self, rng: np.random.Generator, n: int, component: int = 1) -> np.ndarray:
        """(n, 2) world points uniform over the free area of a component (1 = largest).

        Cells are drawn uniformly and the point jittered uniformly inside its cell; a free cell
        is free everywhere inside, so every sample is navigable.
        """
        cells = np.argwhere(self.components == component)
        if len(cells) == 0:
            raise ValueError(f"sample_free: component {component} has no free cell")
        pick = cells[rng.integers(0, len(cells), size=n)]
        jitter = rng.uniform(0.0, 1.0, size=(n, 2))
        return np.asarray(self.origin) + (pick[:, ::-1] + jitter) * self.resolution

    def save(self, path: str | os.PathLike) -> None:
        """Write one compressed .npz with the four grids and the scalar metadata."""
        np.savez_compressed(
            path, version=np.int32(_FORMAT_VERSION), resolution=np.float64(self.resolution),
            origin=np.asarray(self.origin, np.float64), floor_z=np.float64(self.floor_z),
            robot_radius=np.float64(self.robot_radius), floor=self.floor,
            occupied=self.occupied, free=self.free, components=self.components.astype(np.int32))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "NavGrid":
        """Read a grid written by save(); ValueError naming the file (and key) on any problem."""
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in _NAV_KEYS if k not in z.files]
                if missing:
                    raise ValueError(f"{os.fspath(path)}: missing key {missing[0]!r}")
                d = {k: z[k] for k in _NAV_KEYS}
        except ValueError as e:
            if os.fspath(path) in str(e):
                raise
            raise ValueError(f"{os.fspath(path)}: not a readable navgrid file ({e})") from e
        except (OSError, EOFError, zipfile.BadZipFile, KeyError) as e:
            raise ValueError(f"{os.fspath(path)}: not a readable navgrid file ({e})") from e
        shape = d["free"].shape
        for k in ("floor", "occupied", "free", "components"):
            if d[k].ndim != 2 or d[k].shape != shape:
                raise ValueError(f"{os.fspath(path)}: key {k!r} has shape {d[k].shape}, "
                                 f"expected {shape}")
        if d["origin"].shape != (2,):
            raise ValueError(f"{os.fspath(path)}: key 'origin' has shape {d['origin'].shape}")
        return cls(resolution=float(d["resolution"]),
                   origin=(float(d["origin"][0]), float(d["origin"][1])),
                   floor_z=float(d["floor_z"]), robot_radius=float(d["robot_radius"]),
                   floor=d["floor"].astype(bool), occupied=d["occupied"].astype(bool),
                   free=d["free"].astype(bool), components=d["components"].astype(np.int32))


# ----------------------------------------------------------------------------------------------
# Construction
# ----------------------------------------------------------------------------------------------

def _label_components(free: np.ndarray) -> np.ndarray:
    """8-connected labels of ``free``, renumbered 1.. by decreasing size (ties: first seen)."""
    lab, n = ndimage.label(free, structure=np.ones((3, 3), bool))
    if n == 0:
        return lab.astype(np.int32)
    sizes = np.bincount(lab.ravel())[1:]
    order = np.argsort(-sizes, kind="stable")
    remap = np.zeros(n + 1, np.int32)
    remap[order + 1] = np.arange(1, n + 1, dtype=np.int32)
    return remap[lab]


def build_navgrid(floor_tris: np.ndarray, obstacles: list[np.ndarray], floor_z: float,
                  robot_radius: float = 0.1, resolution: float = 0.05,
                  height_band: tuple[float, float] = (0.03, 1.5),
                  margin: float = 0.5) -> NavGrid:
    """Build the navigation grid of one floor from floor triangles and convex collision parts.

    floor_tris: (F, 3, 3) world triangles of the walkable floor. obstacles: (V, 3) world vertex
    arrays, each a convex collision part. Only the part of each obstacle inside the robot's height
    band [floor_z + band_lo, floor_z + band_hi] blocks (the convex part is clipped to that slab
    and its 2-D hull rasterised conservatively), so rugs, ceilings, hanging lamps - and table tops
    when the band is lower than the top - do not. The grid covers the floor's xy bounds plus
    ``margin``, rounded out to whole cells so floor edges fall on cell boundaries.
    """
    tris = np.asarray(floor_tris, dtype=np.float64)
    if tris.ndim != 3 or tris.shape[1:] != (3, 3) or len(tris) == 0:
        raise ValueError(f"floor_tris must be a non-empty (F, 3, 3) array, got {tris.shape}")
    res = float(resolution)
    lo_xy = tris[:, :, :2].reshape(-1, 2).min(0)
    hi_xy = tris[:, :, :2].reshape(-1, 2).max(0)
    mcells = int(np.ceil(margin / res - 1e-9))
    origin = lo_xy - mcells * res
    ext = (hi_xy - lo_xy) / res
    ncells = np.ceil(ext - 1e-6).astype(np.int64) + 2 * mcells
    W, H = int(max(ncells[0], 1)), int(max(ncells[1], 1))
    shape = (H, W)
    o = np.asarray(origin)

    def to_px(xy: np.ndarray) -> np.ndarray:
        return (xy - o) / res - 0.5

    # Floor: cell centres inside any triangle.
    polys = list(to_px(tris[:, :, :2]))
    _, r, c0, c1 = _polygon_spans(polys, shape, touch=False)
    floor = _fill_spans(shape, r, c0, c1)

    # Obstacles: slab-clipped 2-D hulls, conservative rasterisation.
    zlo, zhi = floor_z + height_band[0], floor_z + height_band[1]
    foot = []
    for v in obstacles:
        v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
        if len(v) == 0:
            continue
        pts = _slab_points(v, zlo, zhi)
        if pts is None:
            continue
        foot.append(to_px(_hull2d(pts)))
    if foot:
        _, r, c0, c1 = _polygon_spans(foot, shape, touch=True)
        occupied = _fill_spans(shape, r, c0, c1)
    else:
        occupied = np.zeros(shape, bool)

    # Erosion by the robot radius: distance (cell centre to cell centre) to any blocked cell.
    walk = np.pad(floor & ~occupied, 1, constant_values=False)
    dist = ndimage.distance_transform_edt(walk, sampling=res)[1:-1, 1:-1]
    free = dist > robot_radius + 1e-9
    return NavGrid(resolution=res, origin=(float(origin[0]), float(origin[1])),
                   floor_z=float(floor_z), robot_radius=float(robot_radius), floor=floor,
                   occupied=occupied, free=free, components=_label_components(free))


def footprint_skirts(obstacles: list[np.ndarray], floor_z: float, height_band: tuple[float, float],
                     min_height: float) -> list[np.ndarray | None]:
    """For each convex collision part, the prism that fills the space under it down to the band's
    bottom, or None where nothing needs filling.

    The grid counts an obstacle's whole footprint inside the robot's height band as occupied
    (:func:`build_navgrid`), as VLN-CE's navmesh does for its cylinder agent, but a table top,
    shelf or window sill floats above the floor, and the robot's low chassis would drive under it
    until its mast caught the edge and tipped the base over. The prism (the part's band footprint,
    from the band's bottom up to the part's lowest point) makes physics agree with the grid: the
    chassis meets it as a wall. Parts reaching down to the band's bottom, parts outside the band
    and gaps lower than ``min_height`` (the chassis meets the part itself there) get none.
    """
    zlo, zhi = floor_z + height_band[0], floor_z + height_band[1]
    out: list[np.ndarray | None] = []
    for v in obstacles:
        v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
        pts = _slab_points(v, zlo, zhi) if len(v) else None
        top = float(v[:, 2].min()) if len(v) else zlo
        foot = _hull2d(pts) if pts is not None and top - zlo >= min_height else None
        if foot is None or len(foot) < 3:
            out.append(None)
            continue
        out.append(np.vstack([np.c_[foot, np.full(len(foot), zlo)], np.c_[foot, np.full(len(foot), top)]]))
    return out


def semantic_topdown(pieces: list[tuple[np.ndarray, int, int]], origin: tuple[float, float],
                     shape: tuple[int, int], resolution: float, floor_z: float,
                     z_cut: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Top-down semantic and instance maps, the ground truth CM2 / WS-MGMap learn to predict.

    Each piece's footprint is the 2-D hull of its vertices below floor_z + z_cut (pieces with none,
    such as ceilings, are skipped). Pieces are painted in increasing order of their top height
    (below the cut) so the highest surface wins, as seen by a camera looking down; equal heights
    keep input order. Footprints are rasterised conservatively (every touched cell), so thin
    walls survive at the 0.12 m map resolution. Returns (classes uint8, 0 = void;
    object_ids int32, -1 = nothing).
    """
    H, W = shape
    classes = np.zeros((H, W), np.uint8)
    ids = np.full((H, W), -1, np.int32)
    cut = floor_z + z_cut
    o = np.asarray(origin, np.float64)
    polys, tops, meta = [], [], []
    for verts, cls_id, obj_id in pieces:
        v = np.asarray(verts, np.float64).reshape(-1, 3)
        below = v[v[:, 2] < cut]
        if len(below) == 0:
            continue
        polys.append((_hull2d(below[:, :2]) - o) / resolution - 0.5)
        tops.append(float(below[:, 2].max()))
        meta.append((int(cls_id), int(obj_id)))
    if not polys:
        return classes, ids
    pid, r, c0, c1 = _polygon_spans(polys, shape, touch=True)
    rank = np.empty(len(polys), np.int64)
    rank[np.argsort(np.asarray(tops), kind="stable")] = np.arange(len(polys))
    order = np.lexsort((np.arange(len(pid)), rank[pid]))
    cls_arr = np.array([m[0] for m in meta], np.uint8)
    id_arr = np.array([m[1] for m in meta], np.int32)
    for k in order.tolist():
        p, row, a, b = pid[k], r[k], c0[k], c1[k] + 1
        classes[row, a:b] = cls_arr[p]
        ids[row, a:b] = id_arr[p]
    return classes, ids


def grid_for(navgrid: NavGrid, resolution: float) -> tuple[tuple[float, float], tuple[int, int]]:
    """(origin, shape) of a grid with the navgrid's origin covering at least its area.

    Used for the 0.12 m semantic map: same corner, so both maps index the same world region.
    """
    H, W = navgrid.shape
    h = int(np.ceil(H * navgrid.resolution / resolution - 1e-9))
    w = int(np.ceil(W * navgrid.resolution / resolution - 1e-9))
    return (float(navgrid.origin[0]), float(navgrid.origin[1])), (h, w)
