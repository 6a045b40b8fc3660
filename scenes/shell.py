"""The house shell: floors, ceilings, walls cut by doors and windows, door leaves, window panes.

Every wall is split into solid boxes around its openings so each piece is convex; the
converter then gets exact collision hulls for the whole shell without running CoACD.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

from scenes.layout import WALL_T, Boundary, FloorPlan, Opening

FLOOR_T = 0.05
CEIL_T = 0.05

FLOOR_LOOKS = {
    "living room": [("wood", "brown"), ("marble", "white"), ("wood", "beige")],
    "dining room": [("wood", "brown"), ("marble", "white"), ("stone", "grey")],
    "kitchen": [("tile", "white"), ("tile", "grey"), ("stone", "beige")],
    "bathroom": [("tile", "white"), ("tile", "blue"), ("marble", "white")],
    "laundry": [("tile", "grey"), ("tile", "white")],
    "bedroom": [("carpet", "beige"), ("carpet", "grey"), ("wood", "brown"), ("carpet", "blue")],
    "office": [("carpet", "grey"), ("wood", "brown")],
    "closet": [("carpet", "beige"), ("wood", "brown")],
    "hallway": [("wood", "brown"), ("tile", "beige"), ("stone", "grey"), ("marble", "white")],
}
WALL_COLOURS = ("white", "beige", "grey", "white", "yellow", "blue", "green", "pink")


def box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    """Axis-aligned box between two corners."""
    lo_, hi_ = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi_ - lo_)
    m.apply_translation((lo_ + hi_) / 2)
    return m


def _along(b: Boundary, t0: float, t1: float, z0: float, z1: float, thick: float) -> trimesh.Trimesh:
    if b.axis == "x":
        return box((t0, b.c - thick / 2, z0), (t1, b.c + thick / 2, z1))
    return box((b.c - thick / 2, t0, z0), (b.c + thick / 2, t1, z1))


def wall_pieces(b: Boundary, openings: list[Opening], height: float) -> list[trimesh.Trimesh]:
    """Solid boxes of one wall: full-height runs between openings, sills and lintels around them."""
    t = 0 if b.axis == "x" else 1
    cuts = sorted(((o.centre[t] - o.width / 2, o.centre[t] + o.width / 2, o) for o in openings), key=lambda c: c[0])
    pieces = []
    cur = b.lo - WALL_T / 2
    for a, e, o in cuts:
        if a - cur > 1e-3:
            pieces.append(_along(b, cur, a, 0.0, height, WALL_T))
        if o.z0 > 1e-3:
            pieces.append(_along(b, a, e, 0.0, o.z0, WALL_T))
        if height - o.z1 > 1e-3:
            pieces.append(_along(b, a, e, o.z1, height, WALL_T))
        cur = e
    end = b.hi + WALL_T / 2
    if end - cur > 1e-3:
        pieces.append(_along(b, cur, end, 0.0, height, WALL_T))
    return pieces


def door_parts(o: Opening, b: Boundary, into: int, plan: FloorPlan) -> tuple[list[trimesh.Trimesh], list[trimesh.Trimesh]]:
    """(frame parts, leaf parts) of a door; the leaf stands open at 90 degrees inside room `into`."""
    t = 0 if b.axis == "x" else 1
    a, e = o.centre[t] - o.width / 2, o.centre[t] + o.width / 2
    fw, ft = 0.05, WALL_T + 0.03
    frame = [_along(b, a, a + fw, 0.0, o.z1, ft), _along(b, e - fw, e, 0.0, o.z1, ft),
             _along(b, a, e, o.z1 - fw, o.z1, ft)]
    _, rect = plan.rooms[into]
    rc = rect.centre[1 - t]
    side = 1.0 if rc > b.c else -1.0
    leaves = []
    hinges = [(a + fw, 1.0)] if o.width < 1.2 else [(a + fw, 1.0), (e - fw, -1.0)]
    leaf_w = (o.width - 2 * fw) / len(hinges) - 0.01
    lt = 0.04
    for h, direction in hinges:
        # The open leaf lies perpendicular to the wall, against the hinge-side jamb.
        p0 = h + (0 if direction > 0 else -lt)
        n0, n1 = sorted((b.c + side * (WALL_T / 2 + 0.005), b.c + side * (WALL_T / 2 + 0.005 + leaf_w)))
        if b.axis == "x":
            leaves.append(box((p0, n0, 0.01), (p0 + lt, n1, o.z1 - fw - 0.01)))
        else:
            leaves.append(box((n0, p0, 0.01), (n1, p0 + lt, o.z1 - fw - 0.01)))
    return frame, leaves


def window_pane(o: Opening, b: Boundary) -> list[trimesh.Trimesh]:
    t = 0 if b.axis == "x" else 1
    a, e = o.centre[t] - o.width / 2, o.centre[t] + o.width / 2
    sill = _along(b, a, e, o.z0 - 0.03, o.z0, WALL_T + 0.06)
    return [_along(b, a, e, o.z0, o.z1, 0.02), sill]


def yaw_of(b: Boundary) -> float:
    return 0.0 if b.axis == "x" else math.pi / 2
