"""Collision geometry: split an object into connected pieces, hull the convex ones, CoACD the rest.

MuJoCo collides a mesh geom as its convex hull, so a U-shaped sofa or a table seen as one
mesh would be filled in. Box-built furniture is already a union of convex pieces; only the
truly concave pieces (an L-shaped counter, a bathtub shell, a scanned wall) need CoACD, which
costs seconds each and is therefore cached on disk by mesh content + parameters.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh


@dataclass
class PieceReport:
    method: str          # "hull" | "coacd" | "flat" | "skipped"
    parts: int
    volume_ratio: float  # piece volume / hull volume (nan if not watertight)


def default_cache_dir() -> Path:
    root = os.environ.get("MUJOCO_VLN_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "mujoco-vln")
    return Path(root) / "coacd"


def _key(piece: trimesh.Trimesh, params: dict[str, Any]) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(np.round(piece.vertices, 6), dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(piece.faces, dtype=np.int64).tobytes())
    h.update(json.dumps(params, sort_keys=True).encode())
    return h.hexdigest()[:32]


def coacd_parts(piece: trimesh.Trimesh, params: dict[str, Any], cache_dir: Path | None) -> tuple[list[np.ndarray], bool]:
    """Convex parts (vertex arrays) of a concave piece, from the cache when possible.

    Returns (parts, cache_hit)."""
    import coacd

    path = None
    if cache_dir is not None:
        path = Path(cache_dir) / f"{_key(piece, params)}.npz"
        if path.exists():
            try:
                with np.load(path) as z:
                    verts, splits = z["vertices"], z["splits"]
                return np.split(verts, splits), True
            except (OSError, KeyError, ValueError):
                path.unlink(missing_ok=True)  # a corrupt entry is recomputed
    coacd.set_log_level("error")
    mesh = coacd.Mesh(np.asarray(piece.vertices, np.float64), np.asarray(piece.faces, np.int64))
    result = coacd.run_coacd(mesh, **params)
    parts = [np.asarray(v, np.float64) for v, _ in result if len(v) >= 4]
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.stem + f".{os.getpid()}.tmp.npz")
        splits = np.cumsum([len(p) for p in parts])[:-1]
        np.savez(tmp, vertices=np.concatenate(parts), splits=splits)
        tmp.replace(path)
    return parts, False


def split_pieces(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """Connected pieces, joined only across manifold edges (shared by exactly two faces).

    Two closed parts that merely touch along an edge (a toilet seat on its bowl) share a
    non-manifold edge after vertices are merged; splitting there keeps each part closed, so
    it is recognised as convex instead of being sent to CoACD as one broken piece."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    nf = len(m.faces)
    if nf == 0:
        return []
    edges = m.edges_sorted
    face_of = np.repeat(np.arange(nf), 3)
    _, inv, counts = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    sel = np.flatnonzero(counts[inv] == 2)
    sel = sel[np.argsort(inv[sel], kind="stable")]
    pairs = face_of[sel].reshape(-1, 2)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(nf, nf))
    n, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    groups = np.split(order, np.flatnonzero(np.diff(labels[order])) + 1)
    return [m.submesh([g], append=True) for g in groups]


def _thicken(piece: trimesh.Trimesh, thickness: float) -> np.ndarray:
    """Vertices of a flat piece pushed out along its thin axis so its hull has volume."""
    v = np.asarray(piece.vertices, np.float64)
    centred = v - v.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    n = vt[-1]
    return np.concatenate([v + n * thickness / 2, v - n * thickness / 2])


def decompose(pieces: list[trimesh.Trimesh], cfg: Any, floor_z: float, cache_dir: Path | None,
              stats: dict[str, int] | None = None, is_floor: bool = False) -> tuple[list[np.ndarray], list[PieceReport]]:
    """Convex collision parts (vertex arrays, world frame) for one object's solid pieces.

    Floors always collide: each floor piece becomes its hull extruded downwards, so the top
    surface the wheels roll on stays where the mesh has it. Anything else lying flat on the
    floor below `flat_height` (rugs) gets no collision, as a robot drives over it."""
    params = dict(cfg.coacd)
    parts: list[np.ndarray] = []
    reports: list[PieceReport] = []
    for piece in pieces:
        ext = piece.extents
        lo, hi = piece.bounds
        if is_floor:
            v = np.asarray(piece.vertices, np.float64)
            parts.append(np.concatenate([v, v - [0.0, 0.0, float(cfg.flat_thickness)]]))
            reports.append(PieceReport("flat", 1, float("nan")))
            continue
        lying = lo[2] >= floor_z - 0.005 and hi[2] < floor_z + float(cfg.flat_height)
        if ext.max() < float(cfg.min_piece) or lying:
            reports.append(PieceReport("skipped", 0, float("nan")))
            continue
        try:
            hull = piece.convex_hull
            hull_volume = float(hull.volume)
        except Exception:  # qhull fails on coplanar input: an open flat surface
            hull, hull_volume = None, 0.0
        open_thin = not piece.is_watertight and ext.min() < float(cfg.flat_thickness)
        if hull is None or hull_volume < 1e-7 or open_thin:
            parts.append(_thicken(piece, float(cfg.flat_thickness)))
            reports.append(PieceReport("flat", 1, float("nan")))
            continue
        ratio = float(piece.volume / hull_volume) if piece.is_watertight else float("nan")
        if ratio >= float(cfg.hull_ratio):
            parts.append(np.asarray(hull.vertices, np.float64))
            reports.append(PieceReport("hull", 1, ratio))
            continue
        convex_parts, hit = coacd_parts(piece, params, cache_dir)
        if stats is not None:
            stats["coacd_hits" if hit else "coacd_runs"] = stats.get("coacd_hits" if hit else "coacd_runs", 0) + 1
        parts.extend(convex_parts)
        reports.append(PieceReport("coacd", len(convex_parts), ratio))
    return parts, reports


def _inside_hull(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull

    try:
        eq = ConvexHull(vertices).equations
    except Exception:  # flat or degenerate: contains nothing
        return np.zeros(len(points), bool)
    return np.all(points @ eq[:, :3].T + eq[:, 3] <= 1e-9, axis=1)


def voxel_iou(pieces: list[trimesh.Trimesh], parts: list[np.ndarray], pitch: float = 0.02) -> float:
    """Volume IoU, on a voxel grid of voxel centres, between an object's solid and the union of
    its convex collision parts. Convex pieces are tested exactly by their hull's half-spaces,
    concave closed pieces by a filled voxelisation at half the pitch, open pieces by their hull (the best any
    convex cover could do)."""
    allv = np.concatenate([p.vertices for p in pieces] + list(parts))
    lo, hi = allv.min(0), allv.max(0)
    axes = [np.arange(a + pitch / 2, b, pitch) for a, b in zip(lo - pitch, hi + pitch)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    ref = np.zeros(len(grid), bool)
    for piece in pieces:
        inside = _inside_hull(grid, piece.vertices)
        if piece.is_watertight and piece.volume < 0.999 * piece.convex_hull.volume and inside.any():
            sub = np.flatnonzero(inside)
            solid = piece.voxelized(pitch / 2).fill()  # surface voxels + filled interior
            inside[sub] = solid.is_filled(grid[sub])
        ref |= inside
    got = np.zeros(len(grid), bool)
    for p in parts:
        got |= _inside_hull(grid, p)
    union = (ref | got).sum()
    return float((ref & got).sum() / union) if union else 1.0
