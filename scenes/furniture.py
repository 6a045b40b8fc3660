"""Procedural furniture prototypes built from primitives.

Each prototype is a list of :class:`Part` meshes (one closed, watertight component each, never
sharing vertices with another part) plus the words an instruction would use for it.  A later
stage places prototypes in rooms, paints each part by its material ``slot``, exports the house
mesh and convexifies each connected piece for collision, so almost every part is a convex
primitive; a few prototypes deliberately carry one or two genuinely concave, low-poly extruded
pieces (L-shaped sofa base, L-shaped counter, bathtub shells, sink basin ring, fireplace U).

Frame convention for every prototype: x = width (left-right), y = depth, z up; the origin is
the centre of the footprint on the floor (z = 0 is the floor); the FRONT (where a person sits,
opens, looks at) faces +y and the back is at y = -D/2 (that side goes against a wall).  Corner
items additionally put their left side (x = -W/2) against the second wall.  Wall-hung items keep
their back at y = -D/2 and are built at their real mounting height (see :data:`MOUNTING`); for
them ``size[2]`` is the height of the object itself, not of its top above the floor.
``on_surface`` items stand on z = 0, meaning the top of whatever carries them.

Concave pieces are extruded by this module's own small triangulator (ear clipping for simple
polygons, quad bands for rings): trimesh's ``extrude_polygon`` needs an optional triangulation
engine that is not a dependency of this project.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import trimesh

from scenes.categories import CLASSES, COLOURS, LANDMARKS, SIZE_SHAPE_WORDS, TEXTURE_KINDS

SLOTS: tuple[str, ...] = (
    "body", "accent", "metal", "glass", "ceramic", "wood", "fabric", "canvas", "foliage", "soil",
    "screen", "mirror", "cushion",
)


@dataclass
class Part:
    mesh: trimesh.Trimesh
    slot: str  # material slot: one of SLOTS


@dataclass
class Prototype:
    kind: str
    variant: str
    category: str
    fine_name: str
    size: tuple[float, float, float]
    parts: list[Part]
    shape_words: tuple[str, ...]
    placement: str
    materials: tuple[str, ...]
    colours: tuple[str, ...]
    landmark: str | None
    mount_z: float = 0.0  # z of the lowest point (0 for floor / on-surface items)

    @property
    def bounds(self) -> np.ndarray:
        return _bounds(self.parts)


PLACEMENTS = ("wall", "corner", "free", "wall_hung", "on_surface")

# Wall-hung mounting rule per (kind, variant): (anchor, z).  anchor "centre" -> the bounds'
# vertical centre is at z; "rail" -> the rail's axis is at z (top of bounds = z + rail radius);
# "bottom" -> the lowest point is at z.
MOUNTING: dict[tuple[str, str], tuple[str, float]] = {
    ("picture", "landscape"): ("centre", 1.5),
    ("picture", "portrait"): ("centre", 1.5),
    ("picture", "square"): ("centre", 1.5),
    ("mirror", "rect"): ("centre", 1.5),
    ("mirror", "round"): ("centre", 1.5),
    ("tv_monitor", "wall_tv"): ("centre", 1.3),
    ("towel", "rail"): ("rail", 1.1),
    ("curtain", "panel"): ("bottom", 0.01),
    ("kitchen_cabinet", "wall_unit"): ("bottom", 1.45),
}
_RAIL_R = 0.012  # towel / curtain rail radius


# ----------------------------------------------------------------------------- geometry


def _finish(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def _triangulate(poly: np.ndarray) -> list[tuple[int, int, int]]:
    """Ear-clip a simple counter-clockwise polygon (n, 2) into index triangles."""
    n = len(poly)
    idx = list(range(n))
    tris: list[tuple[int, int, int]] = []

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    while len(idx) > 3:
        m = len(idx)
        for k in range(m):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % m]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross(a, b, c) <= 1e-12:
                continue  # reflex or flat corner
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = poly[j]
                if cross(a, b, p) >= -1e-12 and cross(b, c, p) >= -1e-12 and cross(c, a, p) >= -1e-12:
                    inside = True
                    break
            if inside:
                continue
            tris.append((i0, i1, i2))
            idx.pop(k)
            break
        else:
            raise ValueError("polygon could not be triangulated (not simple?)")
    tris.append((idx[0], idx[1], idx[2]))
    return tris


def _ccw(poly) -> np.ndarray:
    p = np.asarray(poly, dtype=float)
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    return p if area > 0 else p[::-1].copy()


def _prism(poly, z0: float, z1: float) -> trimesh.Trimesh:
    """Extrude a simple (possibly concave) polygon in the xy plane from z0 to z1."""
    p = _ccw(poly)
    n = len(p)
    verts = np.vstack([np.column_stack([p, np.full(n, z0)]), np.column_stack([p, np.full(n, z1)])])
    faces = []
    for a, b, c in _triangulate(p):
        faces.append((a + n, b + n, c + n))
        faces.append((c, b, a))
    for i in range(n):
        j = (i + 1) % n
        faces.append((i, j, j + n))
        faces.append((i, j + n, i + n))
    return _finish(trimesh.Trimesh(verts, np.array(faces), process=False))


def _ring(outer, inner, z0: float, z1: float) -> trimesh.Trimesh:
    """Extrude the band between two polygons with corresponding vertices (a shell / ring)."""
    o, h = _ccw(outer), _ccw(inner)
    n = len(o)
    assert len(h) == n
    verts = np.vstack([
        np.column_stack([o, np.full(n, z0)]), np.column_stack([o, np.full(n, z1)]),
        np.column_stack([h, np.full(n, z0)]), np.column_stack([h, np.full(n, z1)]),
    ])
    ob, ot, ib, it = 0, n, 2 * n, 3 * n
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [(ot + i, ot + j, it + j), (ot + i, it + j, it + i)]  # top
        faces += [(ob + i, ib + j, ob + j), (ob + i, ib + i, ib + j)]  # bottom
        faces += [(ob + i, ob + j, ot + j), (ob + i, ot + j, ot + i)]  # outer wall
        faces += [(ib + i, it + j, ib + j), (ib + i, it + i, it + j)]  # inner wall
    return _finish(trimesh.Trimesh(verts, np.array(faces), process=False))


def _prism_xz(poly_xz, y0: float, y1: float) -> trimesh.Trimesh:
    """Extrude a polygon drawn in the xz plane along y from y0 to y1."""
    m = _prism(poly_xz, 0.0, y1 - y0)
    v = m.vertices
    verts = np.column_stack([v[:, 0], y1 - v[:, 2], v[:, 1]])  # a proper rotation + shift
    return _finish(trimesh.Trimesh(verts, m.faces.copy(), process=False))


def _prism_yz(poly_yz, x0: float, x1: float) -> trimesh.Trimesh:
    """Extrude a polygon drawn in the yz plane along x from x0 to x1."""
    m = _prism(poly_yz, 0.0, x1 - x0)
    v = m.vertices
    verts = np.column_stack([x0 + v[:, 2], v[:, 0], v[:, 1]])
    return _finish(trimesh.Trimesh(verts, m.faces.copy(), process=False))


def _ngon(rx: float, ry: float, n: int, cx: float = 0.0, cy: float = 0.0, phase: float = 0.0):
    t = phase + 2 * np.pi * np.arange(n) / n
    return np.column_stack([cx + rx * np.cos(t), cy + ry * np.sin(t)])


def _superellipse(a: float, b: float, n: int = 20, e: float = 4.0):
    t = 2 * np.pi * (np.arange(n) + 0.5) / n
    c, s = np.cos(t), np.sin(t)
    return np.column_stack([a * np.sign(c) * np.abs(c) ** (2 / e), b * np.sign(s) * np.abs(s) ** (2 / e)])


def _frustum_mesh(ring0: np.ndarray, z0: float, ring1: np.ndarray, z1: float) -> trimesh.Trimesh:
    """Convex solid between two corresponding convex rings (n, 2) at heights z0 < z1."""
    r0, r1 = _ccw(ring0), _ccw(ring1)
    n = len(r0)
    verts = np.vstack([np.column_stack([r0, np.full(n, z0)]), np.column_stack([r1, np.full(n, z1)])])
    faces = []
    for i in range(1, n - 1):
        faces.append((0, i + 1, i))
        faces.append((n, n + i, n + i + 1))
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, j + n), (i, j + n, i + n)]
    return _finish(trimesh.Trimesh(verts, np.array(faces), process=False))


class _B:
    """Collects parts; coordinates are explicit bounds (x0, x1, y0, y1, z0, z1)."""

    def __init__(self) -> None:
        self.parts: list[Part] = []

    def add(self, mesh: trimesh.Trimesh, slot: str) -> trimesh.Trimesh:
        assert slot in SLOTS, slot
        self.parts.append(Part(_finish(mesh), slot))
        return mesh

    def box(self, x0, x1, y0, y1, z0, z1, slot):
        lo, hi = np.array([x0, y0, z0], float), np.array([x1, y1, z1], float)
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        return self.add(trimesh.creation.box(bounds=np.array([lo, hi])), slot)

    def cbox(self, cx, cy, cz, w, d, h, slot, yaw: float = 0.0):
        t = trimesh.transformations.rotation_matrix(yaw, (0, 0, 1))
        t[:3, 3] = (cx, cy, cz)
        return self.add(trimesh.creation.box(extents=(w, d, h), transform=t), slot)

    def cyl(self, cx, cy, z0, z1, rx, slot, ry=None, n=16):
        ry = rx if ry is None else ry
        return self.add(_prism(_ngon(rx, ry, n, cx, cy), z0, z1), slot)

    def frustum(self, cx, cy, z0, z1, r0, r1, slot, n=16, sy=1.0):
        r1 = max(r1, 1e-3)
        return self.add(_frustum_mesh(_ngon(r0, r0 * sy, n, cx, cy), z0, _ngon(r1, r1 * sy, n, cx, cy), z1), slot)

    def rod(self, p0, p1, r, slot, n=12):
        return self.add(trimesh.creation.cylinder(radius=r, segment=np.array([p0, p1], float), sections=n), slot)

    def sphere(self, c, r, slot, scale=(1.0, 1.0, 1.0), sub=1):
        m = trimesh.creation.icosphere(subdivisions=sub, radius=1.0)
        m.vertices = m.vertices * (np.asarray(scale, float) * r) + np.asarray(c, float)
        return self.add(m, slot)

    def disc_y(self, cx, y0, y1, cz, r, slot, n=16, rz=None):
        """Cylinder whose axis is y (round doors, knobs, round mirrors)."""
        rz = r if rz is None else rz
        return self.add(_prism_xz(_ngon(r, rz, n, cx, cz), y0, y1), slot)


def _bounds(parts: list[Part]) -> np.ndarray:
    return np.array([
        np.min([p.mesh.bounds[0] for p in parts], axis=0),
        np.max([p.mesh.bounds[1] for p in parts], axis=0),
    ])


# ----------------------------------------------------------------------------- shared pieces


def _legs(b: _B, x: float, y: float, z1: float, t: float, style: str, slot: str, z0: float = 0.0):
    """Four legs with outer faces on the rectangle |x|<=X, |y|<=Y."""
    for sx in (-1, 1):
        for sy in (-1, 1):
            cx, cy = sx * (x - t / 2), sy * (y - t / 2)
            if style == "square":
                b.box(cx - t / 2, cx + t / 2, cy - t / 2, cy + t / 2, z0, z1, slot)
            elif style == "tapered":
                b.frustum(cx, cy, z0, z1, t * 0.3, t / 2, slot, n=12)
            else:
                b.cyl(cx, cy, z0, z1, t / 2, slot, n=12)


def _carcass_with_fronts(b, W, D, z0, z1, rows, cols, rng, front_slot="accent", knob="bar",
                         carcass_slot="body", gap=0.006, front_t=0.02, y_back=None):
    """A box carcass whose front (+y) is covered by a grid of door/drawer fronts with handles.

    rows: list of row heights (fractions, bottom to top); cols: columns per row.
    """
    yb = -D / 2 if y_back is None else y_back
    yf = D / 2 - front_t
    b.box(-W / 2, W / 2, yb, yf, z0, z1, carcass_slot)
    total = z1 - z0
    z = z0
    fr = np.asarray(rows, float) / np.sum(rows)
    for ri, f in enumerate(fr):
        h = f * total
        nc = cols[ri] if isinstance(cols, (list, tuple)) else cols
        cw = W / nc
        for ci in range(nc):
            x0 = -W / 2 + ci * cw + gap / 2
            x1 = x0 + cw - gap
            b.box(x0, x1, yf, D / 2 - 0.0, z + gap / 2, z + h - gap / 2, front_slot)
            cx, cz = (x0 + x1) / 2, z + h / 2
            if knob == "knob":
                b.sphere((cx, D / 2 + 0.012, cz), 0.014, "metal", scale=(1, 0.8, 1), sub=1)
            elif knob == "bar":
                hw = min(0.06, cw * 0.25)
                b.box(cx - hw, cx + hw, D / 2, D / 2 + 0.02, cz - 0.007, cz + 0.007, "metal")
        z += h


def _doors(b, x0, x1, yf, z0, z1, n, slot="accent", gap=0.006, t=0.02, handle="vbar", hinge=None):
    """n hinged doors on the plane y = yf (outer face at yf + t) with vertical bar handles."""
    w = (x1 - x0) / n
    for i in range(n):
        a, c = x0 + i * w + gap / 2, x0 + (i + 1) * w - gap / 2
        b.box(a, c, yf, yf + t, z0 + gap / 2, z1 - gap / 2, slot)
        if handle is None:
            continue
        # handles meet in the middle for pairs, otherwise on the side away from the hinge
        if n == 1:
            hx = c - 0.05 if hinge != "right" else a + 0.05
        else:
            hx = c - 0.05 if i < n / 2 else a + 0.05
        hz = min(z1 - 0.15, z0 + (z1 - z0) * 0.55) if (z1 - z0) > 1.0 else (z0 + z1) / 2
        hl = min(0.25, (z1 - z0) * 0.3)
        if handle == "vbar":
            b.box(hx - 0.007, hx + 0.007, yf + t, yf + t + 0.022, hz - hl / 2, hz + hl / 2, "metal")
        else:
            b.sphere((hx, yf + t + 0.012, hz), 0.015, "metal", scale=(1, 0.8, 1))


# ----------------------------------------------------------------------------- builders
# Each builder draws the prototype for bounds W x D x H (floor items) and may use rng for
# internal variety.  build() then fits the parts exactly onto the requested bounds.


def _chair(variant, W, D, H, rng):
    b = _B()
    if variant == "dining":
        seat_z, st = 0.46 * H / 0.88, 0.04
        t = float(rng.uniform(0.035, 0.045))
        style = str(rng.choice(["square", "round", "tapered"]))
        _legs(b, W / 2, D / 2, seat_z - st, t, style, "accent")
        b.box(-W / 2, W / 2, -D / 2, D / 2, seat_z - st, seat_z, "body")
        # back posts continue the back legs
        for sx in (-1, 1):
            cx = sx * (W / 2 - t / 2)
            b.box(cx - t / 2, cx + t / 2, -D / 2, -D / 2 + t, seat_z, H, "accent")
        if rng.random() < 0.5:  # solid back
            b.box(-W / 2 + t, W / 2 - t, -D / 2 + 0.005, -D / 2 + 0.025, seat_z + 0.2, H - 0.01, "body")
        else:  # slats under a top rail
            b.box(-W / 2 + t, W / 2 - t, -D / 2, -D / 2 + t * 0.8, H - 0.08, H, "body")
            ns = int(rng.integers(3, 6))
            xs = np.linspace(-W / 2 + t, W / 2 - t, ns + 2)[1:-1]
            for x in xs:
                b.box(x - 0.015, x + 0.015, -D / 2 + 0.005, -D / 2 + 0.022, seat_z + 0.03, H - 0.08, "body")
    elif variant == "armchair":
        leg_h, base_top = 0.1, 0.38
        arm_w = float(rng.uniform(0.12, 0.2))
        arm_h = float(rng.uniform(0.58, 0.66))
        back_t = float(rng.uniform(0.18, 0.24))
        _legs(b, W / 2 - 0.02, D / 2 - 0.02, leg_h, 0.05, str(rng.choice(["round", "tapered"])), "accent")
        b.box(-W / 2 + arm_w, W / 2 - arm_w, -D / 2, D / 2, leg_h, base_top, "body")
        for sx in (-1, 1):
            x0 = sx * W / 2
            b.box(x0, x0 - sx * arm_w, -D / 2, D / 2, leg_h, arm_h, "body")
        b.box(-W / 2 + arm_w, W / 2 - arm_w, -D / 2, -D / 2 + back_t, base_top, H, "body")
        b.box(-W / 2 + arm_w + 0.005, W / 2 - arm_w - 0.005, -D / 2 + back_t, D / 2 - 0.01,
              base_top, base_top + 0.12, "cushion")
        if rng.random() < 0.6:
            b.box(-W / 2 + arm_w + 0.02, W / 2 - arm_w - 0.02, -D / 2 + back_t, -D / 2 + back_t + 0.12,
                  base_top + 0.12, H - 0.08, "cushion")
    elif variant == "office":
        R = min(W, D) / 2
        n_arms = 5
        for k in range(n_arms):
            a = 2 * np.pi * k / n_arms + np.pi / 2
            L = R - 0.03
            b.cbox(0.5 * L * math.cos(a), 0.5 * L * math.sin(a), 0.07, L, 0.045, 0.035, "accent", yaw=a)
            b.sphere((L * math.cos(a), L * math.sin(a), 0.025), 0.025, "accent")
        seat_z = 0.48 * H / 1.0
        b.cyl(0, 0, 0.085, seat_z - 0.07, 0.025, "metal", n=12)
        b.cyl(0, 0, seat_z - 0.12, seat_z - 0.07, 0.05, "metal", n=12)
        b.box(-W / 2, W / 2, -D / 2 + 0.06, D / 2, seat_z - 0.07, seat_z, "body")
        b.box(-0.03, 0.03, -D / 2 + 0.02, -D / 2 + 0.06, seat_z - 0.06, seat_z + 0.15, "metal")
        bw = W * float(rng.uniform(0.75, 0.9))
        b.box(-bw / 2, bw / 2, -D / 2, -D / 2 + 0.06, seat_z + 0.1, H, "body")
        if rng.random() < 0.5:  # armrests
            for sx in (-1, 1):
                x = sx * (W / 2 - 0.04)
                b.box(x - 0.015, x + 0.015, -0.05, 0.05, seat_z, seat_z + 0.18, "metal")
                b.box(x - 0.035, x + 0.035, -0.14, 0.12, seat_z + 0.18, seat_z + 0.21, "accent")
    return b.parts


def _sofa_common(b, W, D, H, rng, n_cushions, arm_w, back_t, leg_h=0.08, base_top=0.42):
    _legs(b, W / 2 - 0.03, D / 2 - 0.03, leg_h, 0.05, str(rng.choice(["square", "tapered", "round"])), "accent")
    arm_h = float(rng.uniform(0.58, 0.68))
    b.box(-W / 2 + arm_w, W / 2 - arm_w, -D / 2, D / 2, leg_h, base_top - 0.12, "body")
    for sx in (-1, 1):
        x0 = sx * W / 2
        b.box(x0, x0 - sx * arm_w, -D / 2, D / 2, leg_h, arm_h, "body")
    b.box(-W / 2 + arm_w, W / 2 - arm_w, -D / 2, -D / 2 + back_t, base_top - 0.12, H, "body")
    inner = W - 2 * arm_w
    cw = inner / n_cushions
    for i in range(n_cushions):
        x0 = -W / 2 + arm_w + i * cw
        b.box(x0 + 0.004, x0 + cw - 0.004, -D / 2 + back_t, D / 2 - 0.01, base_top - 0.12, base_top, "cushion")
        if rng.random() < 0.7 or i == 0:
            b.box(x0 + 0.01, x0 + cw - 0.01, -D / 2 + back_t, -D / 2 + back_t + 0.14, base_top, H - 0.06, "cushion")


def _sofa(variant, W, D, H, rng):
    b = _B()
    arm_w = float(rng.uniform(0.16, 0.24))
    back_t = float(rng.uniform(0.2, 0.26))
    if variant == "straight":
        _sofa_common(b, W, D, H, rng, int(rng.integers(2, 4)), arm_w, back_t)
    elif variant == "loveseat":
        _sofa_common(b, W, D, H, rng, 2, arm_w, back_t)
    elif variant == "l_shaped":
        d = min(0.95, D * 0.55)  # seat depth of the main run (along the back wall)
        c = min(0.95, W * 0.4)  # width of the wing (along the right side)
        leg_h, seat_top = 0.08, 0.42
        xr = W / 2
        L = [(-W / 2, -D / 2), (xr, -D / 2), (xr, D / 2), (xr - c, D / 2), (xr - c, -D / 2 + d), (-W / 2, -D / 2 + d)]
        b.add(_prism(L, leg_h, seat_top - 0.12), "body")  # the concave L base
        for x, y in [(-W / 2 + 0.05, -D / 2 + 0.05), (-W / 2 + 0.05, -D / 2 + d - 0.05), (xr - 0.05, -D / 2 + 0.05),
                     (xr - 0.05, D / 2 - 0.05), (xr - c + 0.05, D / 2 - 0.05), (xr - c + 0.05, -D / 2 + d - 0.05)]:
            b.cyl(x, y, 0, leg_h, 0.025, "accent", n=12)
        arm_h = float(rng.uniform(0.58, 0.66))
        b.box(-W / 2, -W / 2 + arm_w, -D / 2 + back_t, -D / 2 + d, leg_h, arm_h, "body")  # left arm
        b.box(xr - c, xr - back_t, D / 2 - arm_w, D / 2, leg_h, arm_h, "body")  # wing-end arm
        b.box(-W / 2, xr, -D / 2, -D / 2 + back_t, leg_h, H, "body")  # back along the wall
        b.box(xr - back_t, xr, -D / 2 + back_t, D / 2, leg_h, H, "body")  # back along the side wall
        z0, z1 = seat_top - 0.12, seat_top
        run0, run1 = -W / 2 + arm_w, xr - back_t
        n = int(rng.integers(2, 4))
        cw = (run1 - run0) / n
        for i in range(n):
            b.box(run0 + i * cw + 0.004, run0 + (i + 1) * cw - 0.004, -D / 2 + back_t, -D / 2 + d, z0, z1, "cushion")
        b.box(xr - c + 0.004, xr - back_t - 0.004, -D / 2 + d + 0.004, D / 2 - arm_w, z0, z1, "cushion")
        for i in range(n):
            b.box(run0 + i * cw + 0.01, run0 + (i + 1) * cw - 0.01, -D / 2 + back_t, -D / 2 + back_t + 0.13,
                  z1, H - 0.06, "cushion")
    return b.parts


def _bed(variant, W, D, H, rng):
    b = _B()
    if variant in ("double", "single"):
        leg_h, frame_top, mat_top = 0.1, 0.34, 0.6 if H > 0.75 else H * 0.6
        head_t = float(rng.uniform(0.05, 0.09))
        _legs(b, W / 2, D / 2, leg_h + 0.01, 0.06, str(rng.choice(["square", "round"])), "accent")
        b.box(-W / 2, W / 2, -D / 2 + head_t, D / 2, leg_h, frame_top, "body")
        b.box(-W / 2 + 0.03, W / 2 - 0.03, -D / 2 + head_t + 0.01, D / 2 - 0.03, frame_top, mat_top, "fabric")
        b.box(-W / 2, W / 2, -D / 2, -D / 2 + head_t, 0, H, "body")  # headboard
        if rng.random() < 0.4:  # footboard
            b.box(-W / 2, W / 2, D / 2 - 0.04, D / 2, leg_h, frame_top + 0.2, "body")
        if rng.random() < 0.7:  # blanket over the foot two thirds
            b.box(-W / 2 + 0.02, W / 2 - 0.02, -D / 2 + D * 0.38, D / 2 - 0.02, mat_top - 0.02, mat_top + 0.02, "fabric")
        npil = 2 if variant == "double" else 1
        pw = (W - 0.16) / npil
        for i in range(npil):
            x0 = -W / 2 + 0.08 + i * pw
            b.sphere((x0 + pw / 2, -D / 2 + head_t + 0.22, mat_top + 0.06), 1.0, "cushion",
                     scale=(pw / 2 - 0.03, 0.18, 0.07))
    elif variant == "bunk":
        p = 0.06
        for sx in (-1, 1):
            for sy in (-1, 1):
                cx, cy = sx * (W / 2 - p / 2), sy * (D / 2 - p / 2)
                b.box(cx - p / 2, cx + p / 2, cy - p / 2, cy + p / 2, 0, H, "accent")
        upper = H * 0.62
        for z in (0.18, upper):
            b.box(-W / 2 + p, W / 2 - p, -D / 2, D / 2, z, z + 0.14, "body")
            b.box(-W / 2 + p + 0.01, W / 2 - p - 0.01, -D / 2 + p, D / 2 - p, z + 0.14, z + 0.3, "fabric")
            b.sphere((0, -D / 2 + p + 0.2, z + 0.35), 1.0, "cushion", scale=(W / 2 - p - 0.1, 0.16, 0.06))
        # guard rails on the upper tier (the wall side is the left, x = -W/2)
        b.box(W / 2 - 0.04, W / 2, -D / 2 + p, D / 2 - p - 0.45, H - 0.2, H - 0.1, "accent")
        b.box(-W / 2, -W / 2 + 0.04, -D / 2 + p, D / 2 - p, H - 0.2, H - 0.1, "accent")
        # ladder at the foot end (+y), on the open side
        lx0, lx1 = W / 2 - p - 0.38, W / 2 - p - 0.02
        for lx in (lx0, lx1):
            b.box(lx - 0.02, lx + 0.02, D / 2 - 0.04, D / 2, 0, upper + 0.3, "accent")
        for k in range(1, 5):
            z = (upper + 0.14) * k / 5
            b.rod((lx0, D / 2 - 0.02, z), (lx1, D / 2 - 0.02, z), 0.015, "metal")
    return b.parts


def _table(variant, W, D, H, rng):
    b = _B()
    tt = float(rng.uniform(0.03, 0.05))
    if variant in ("dining_rect", "coffee", "desk", "side"):
        style = str(rng.choice(["square", "round", "tapered"]))
        leg_t = {"dining_rect": 0.06, "coffee": 0.05, "desk": 0.05, "side": 0.04}[variant]
        b.box(-W / 2, W / 2, -D / 2, D / 2, H - tt, H, "body")
        if variant == "desk" and rng.random() < 0.5:
            for sx in (-1, 1):  # side panels
                x = sx * W / 2
                b.box(x, x - sx * 0.03, -D / 2, D / 2, 0, H - tt, "body")
            b.box(-W / 2 + 0.03, W / 2 - 0.03, -D / 2 + 0.02, -D / 2 + 0.04, H * 0.4, H - tt, "body")
        else:
            inset = 0.03
            _legs(b, W / 2 - inset, D / 2 - inset, H - tt, leg_t, style, "accent")
            if variant in ("dining_rect", "desk") or rng.random() < 0.5:  # apron
                for sy in (-1, 1):
                    y = sy * (D / 2 - inset - leg_t / 2)
                    b.box(-W / 2 + inset + leg_t, W / 2 - inset - leg_t, y - 0.01, y + 0.01, H - tt - 0.08, H - tt, "accent")
        if variant == "desk" and rng.random() < 0.6:  # drawer unit under the right end
            x1 = W / 2 - 0.04
            x0 = x1 - 0.4
            b.box(x0, x1, -D / 2 + 0.05, D / 2 - 0.05, H * 0.45, H - tt, "body")
            _nz = int(rng.integers(1, 3))
            for k in range(_nz):
                z0 = H * 0.45 + (H - tt - H * 0.45) * k / _nz
                z1 = H * 0.45 + (H - tt - H * 0.45) * (k + 1) / _nz
                b.box(x0 + 0.004, x1 - 0.004, D / 2 - 0.05, D / 2 - 0.03, z0 + 0.004, z1 - 0.004, "accent")
                b.box((x0 + x1) / 2 - 0.05, (x0 + x1) / 2 + 0.05, D / 2 - 0.03, D / 2 - 0.015,
                      (z0 + z1) / 2 - 0.006, (z0 + z1) / 2 + 0.006, "metal")
        if variant in ("coffee", "side") and rng.random() < 0.5:  # lower shelf
            b.box(-W / 2 + 0.06, W / 2 - 0.06, -D / 2 + 0.06, D / 2 - 0.06, H * 0.18, H * 0.18 + 0.02, "body")
    elif variant in ("dining_round", "coffee_round"):
        b.cyl(0, 0, H - tt, H, W / 2, "body", ry=D / 2, n=20)
        if variant == "dining_round" and rng.random() < 0.6 or variant == "coffee_round" and rng.random() < 0.3:
            b.cyl(0, 0, 0.03, H - tt, 0.05, "accent", n=16)  # pedestal
            if rng.random() < 0.5:
                b.cyl(0, 0, 0, 0.03, W * 0.27, "accent", ry=D * 0.27, n=16)
            else:
                for k in range(4):
                    a = np.pi / 4 + k * np.pi / 2
                    L = min(W, D) * 0.3
                    b.cbox(0.5 * L * math.cos(a), 0.5 * L * math.sin(a), 0.02, L, 0.06, 0.04, "accent", yaw=a)
        else:
            nl = int(rng.choice([3, 4]))
            for k in range(nl):
                a = 2 * np.pi * k / nl + np.pi / 2
                x, y = 0.36 * W * math.cos(a), 0.36 * D * math.sin(a)
                b.cyl(x, y, 0, H - tt, 0.025, "accent", n=12)
    return b.parts


def _cushion(variant, W, D, H, rng):
    b = _B()
    m = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    pts = m.vertices * (W / 2, D / 2, H / 2)
    corners = np.array([[sx * W * 0.42, sy * D * 0.2, sz * H * 0.42] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    hull = trimesh.convex.convex_hull(np.vstack([pts, corners]))
    hull.vertices = hull.vertices + (0, 0, H / 2)
    b.add(hull, "cushion")
    return b.parts


def _plant(variant, W, D, H, rng):
    b = _B()
    pot_h = float(np.clip(H * rng.uniform(0.25, 0.35), 0.12, 0.45))
    r_top = min(W, D) * float(rng.uniform(0.3, 0.4))
    r_bot = r_top * float(rng.uniform(0.7, 0.85))
    b.frustum(0, 0, 0, pot_h, r_bot, r_top, "ceramic", n=16)
    b.cyl(0, 0, pot_h, pot_h + 0.005, r_top * 0.93, "soil", n=16)
    style = str(rng.choice(["bush", "cones", "tree"]))
    top = H
    if style == "cones":
        b.cyl(0, 0, pot_h, pot_h + (H - pot_h) * 0.2, 0.015, "wood", n=12)
        nc = int(rng.integers(2, 4))
        zs = np.linspace(pot_h + (H - pot_h) * 0.12, top, nc + 1)
        for i in range(nc):
            z0 = zs[i] - (zs[1] - zs[0]) * 0.3 if i else zs[i]
            r = W / 2 * (1.0 - 0.22 * i)
            b.frustum(0, 0, z0, zs[i + 1], r, 0.0, "foliage", n=14, sy=D / W)
    else:
        trunk_top = pot_h + (H - pot_h) * (0.5 if style == "tree" else 0.25)
        b.cyl(0, 0, pot_h, trunk_top, 0.02, "wood", n=12)
        crown_h = top - trunk_top + 0.05 if style == "tree" else top - pot_h
        cz = top - crown_h / 2
        b.sphere((0, 0, cz), 1.0, "foliage", scale=(W / 2 * 0.75, D / 2 * 0.75, crown_h / 2))
        nb = int(rng.integers(2, 5))
        for k in range(nb):
            a = 2 * np.pi * k / nb + float(rng.uniform(0, 0.5))
            rr = float(rng.uniform(0.45, 0.6))
            rx, ry = W / 2 * rr, D / 2 * rr
            cx, cy = (W / 2 - rx) * math.cos(a), (D / 2 - ry) * math.sin(a)
            z = cz + crown_h * float(rng.uniform(-0.2, 0.15))
            rz = min(crown_h * 0.35, top - z, z - pot_h)
            b.sphere((cx, cy, z), 1.0, "foliage", scale=(rx, ry, max(rz, 0.03)))
    return b.parts


def _faucet(b, y_base, z_base, reach, height):
    b.cyl(0, y_base, z_base, z_base + height, 0.016, "metal", n=12)
    b.rod((0, y_base, z_base + height - 0.015), (0, y_base + reach, z_base + height - 0.015), 0.013, "metal")
    for sx in (-1, 1):
        b.cyl(sx * 0.07, y_base, z_base, z_base + 0.05, 0.018, "metal", n=12)


def _sink(variant, W, D, H, rng):
    b = _B()
    if variant == "vanity":
        top_z = H - 0.2
        plinth = 0.08
        b.box(-W / 2 + 0.02, W / 2 - 0.02, -D / 2, D / 2 - 0.06, 0, plinth, "accent")
        nd = 2 if W > 0.75 else 1
        b.box(-W / 2, W / 2, -D / 2, D / 2 - 0.04, plinth, top_z - 0.03, "body")
        _doors(b, -W / 2, W / 2, D / 2 - 0.04, plinth, top_z - 0.03, nd, slot="body", t=0.02,
               handle=str(rng.choice(["vbar", "knob"])))
        b.box(-W / 2, W / 2, -D / 2, D / 2, top_z - 0.03, top_z, "ceramic")
        bw, bd = min(0.5, W * 0.7), min(0.4, D * 0.65)
        by = 0.02
        if rng.random() < 0.5:  # vessel basin: a rectangular ring on the top (concave piece)
            outer = [(-bw / 2, by - bd / 2), (bw / 2, by - bd / 2), (bw / 2, by + bd / 2), (-bw / 2, by + bd / 2)]
            inner = [(-bw / 2 + 0.03, by - bd / 2 + 0.03), (bw / 2 - 0.03, by - bd / 2 + 0.03),
                     (bw / 2 - 0.03, by + bd / 2 - 0.03), (-bw / 2 + 0.03, by + bd / 2 - 0.03)]
            b.add(_ring(outer, inner, top_z, top_z + 0.12), "ceramic")
        else:  # round bowl
            b.frustum(0, by, top_z, top_z + 0.13, bw * 0.3, bw * 0.45, "ceramic", n=16, sy=bd / bw)
        _faucet(b, -D / 2 + 0.06, top_z, min(0.16, bd * 0.45), H - top_z)
    elif variant == "pedestal":
        top_z = H - 0.15
        b.frustum(0, -D / 2 + 0.16, 0, top_z - 0.16, 0.12, 0.08, "ceramic", n=16)
        b.frustum(0, 0, top_z - 0.18, top_z, W * 0.3, W / 2, "ceramic", n=20, sy=D / W)
        b.box(-0.1, 0.1, -D / 2, -D / 2 + 0.1, top_z - 0.05, top_z + 0.01, "ceramic")
        _faucet(b, -D / 2 + 0.05, top_z + 0.01, 0.12, H - top_z - 0.01)
    return b.parts


def _toilet(variant, W, D, H, rng):
    b = _B()
    tank_d = 0.2 * D / 0.7
    seat_z = 0.4 * H / 0.78
    by = -D / 2 + tank_d + (D - tank_d) / 2 - 0.03  # bowl centre
    br = (D - tank_d) / 2 + 0.03
    b.frustum(0, by - 0.02, 0, seat_z - 0.15, W * 0.28, W * 0.34, "body", n=16, sy=1.35)
    b.frustum(0, by, seat_z - 0.17, seat_z - 0.02, W * 0.36, W * 0.45, "body", n=20, sy=br / (W * 0.45))
    b.cyl(0, by, seat_z - 0.02, seat_z, W * 0.45, "body", ry=br, n=20)
    b.box(-0.12, 0.12, -D / 2 + tank_d - 0.02, by - br + 0.08, 0, seat_z - 0.03, "body")
    b.box(-W / 2, W / 2, -D / 2, -D / 2 + tank_d, seat_z, H - 0.03, "body")
    b.box(-W / 2 - 0.0, W / 2, -D / 2, -D / 2 + tank_d, H - 0.03, H, "body")
    b.cyl(0, -D / 2 + tank_d / 2, H, H + 0.004, 0.025, "metal", n=12)
    if rng.random() < 0.6:  # raised lid
        b.box(-W * 0.4, W * 0.4, -D / 2 + tank_d, -D / 2 + tank_d + 0.03, seat_z, seat_z + 0.35, "body")
    return b.parts


def _tv(variant, W, D, H, rng):
    b = _B()
    if variant == "tv":
        ph = H - 0.06
        pt = 0.06
        b.box(-W / 2, W / 2, -pt / 2, pt / 2, H - ph, H, "accent")
        b.box(-W / 2 + 0.015, W / 2 - 0.015, pt / 2, pt / 2 + 0.004, H - ph + 0.015, H - 0.015, "screen")
        if rng.random() < 0.5:  # central foot
            b.box(-0.04, 0.04, -0.02, 0.02, 0.01, H - ph + 0.02, "accent")
            b.box(-min(0.2, W * 0.2), min(0.2, W * 0.2), -D / 2, D / 2, 0, 0.015, "accent")
        else:  # two feet
            for sx in (-1, 1):
                x = sx * W * 0.38
                b.box(x - 0.02, x + 0.02, -D / 2, D / 2, 0, 0.015, "accent")
                b.box(x - 0.015, x + 0.015, -0.015, 0.015, 0.015, H - ph + 0.02, "accent")
    elif variant == "wall_tv":
        z0 = 1.3 - H / 2
        b.box(-0.15, 0.15, -D / 2, -D / 2 + 0.02, z0 + H * 0.3, z0 + H * 0.7, "metal")  # bracket
        b.box(-W / 2, W / 2, -D / 2 + 0.02, D / 2 - 0.004, z0, z0 + H, "accent")
        b.box(-W / 2 + 0.015, W / 2 - 0.015, D / 2 - 0.004, D / 2, z0 + 0.015, z0 + H - 0.015, "screen")
    elif variant == "monitor":
        ph = H * 0.75
        b.box(-W / 2, W / 2, -0.02, 0.01, H - ph, H, "accent")
        b.box(-W / 2 + 0.01, W / 2 - 0.01, 0.01, 0.013, H - ph + 0.01, H - 0.01, "screen")
        b.box(-0.025, 0.025, -0.05, -0.02, 0.01, H - ph * 0.4, "accent")
        b.box(-min(0.13, W * 0.3), min(0.13, W * 0.3), -D / 2, D / 2, 0, 0.012, "accent")
    return b.parts


def _tv_stand(variant, W, D, H, rng):
    b = _B()
    leg_h = 0.1 if rng.random() < 0.5 else 0.0
    if leg_h:
        _legs(b, W / 2 - 0.03, D / 2 - 0.03, leg_h, 0.04, "tapered", "accent")
    ncol = int(rng.integers(2, 4))
    if rng.random() < 0.5:
        _carcass_with_fronts(b, W, D, leg_h, H, [1], [ncol], rng, knob="bar")
    else:  # open shelf on top of a drawer row
        b.box(-W / 2, W / 2, -D / 2, D / 2, H - 0.03, H, "body")
        b.box(-W / 2, W / 2, -D / 2, D / 2, leg_h, leg_h + 0.03, "body")
        for sx in (-1, 1):
            b.box(sx * W / 2, sx * (W / 2 - 0.03), -D / 2, D / 2, leg_h + 0.03, H - 0.03, "body")
        b.box(-W / 2 + 0.03, W / 2 - 0.03, -D / 2, -D / 2 + 0.015, leg_h + 0.03, H - 0.03, "body")
        zm = leg_h + (H - leg_h) * 0.5
        b.box(-W / 2 + 0.03, W / 2 - 0.03, -D / 2 + 0.015, D / 2 - 0.02, zm - 0.01, zm + 0.01, "body")
        _doors(b, -W / 2 + 0.03, W / 2 - 0.03, D / 2 - 0.02, leg_h + 0.03, zm - 0.01, ncol, t=0.02, handle="knob")
    return b.parts


def _shower(variant, W, D, H, rng):
    b = _B()
    tray = 0.06
    b.box(-W / 2, W / 2, -D / 2, D / 2, 0, tray, "ceramic")
    b.cyl(0, 0, tray, tray + 0.004, 0.04, "metal", n=12)
    g = 0.01
    if variant == "cubicle":
        b.box(-W / 2 + 0.02, W / 2 - 0.03, D / 2 - 0.03, D / 2 - 0.03 + g, tray, H - 0.05, "glass")  # front
        b.box(W / 2 - 0.03, W / 2 - 0.03 + g, -D / 2, D / 2 - 0.03, tray, H - 0.05, "glass")  # right side
        b.box(W / 2 - 0.04, W / 2, D / 2 - 0.04, D / 2, tray, H - 0.05, "metal")  # corner post
        b.box(-W / 2 + 0.02, W / 2, D / 2 - 0.04, D / 2 - 0.02, H - 0.07, H - 0.05, "metal")
        b.box(-0.01, 0.01, D / 2 - 0.02, D / 2, tray + 0.9, tray + 1.2, "metal")  # door handle
    else:  # walk_in: one fixed panel on the right, open front
        b.box(W / 2 - 0.03, W / 2 - 0.03 + g, -D / 2, D / 2 - 0.02, tray, H - 0.05, "glass")
        b.rod((W / 2 - 0.025, -D / 2, H - 0.1), (W / 2 - 0.025, D / 2 - 0.02, H - 0.1), 0.01, "metal")
    # riser pipe on the back wall, arm and head
    px = -W / 4
    b.cyl(px, -D / 2 + 0.03, tray + 0.9, H - 0.02, 0.012, "metal", n=12)
    b.rod((px, -D / 2 + 0.03, H - 0.03), (px, -D / 2 + 0.25, H - 0.03), 0.01, "metal")
    b.cyl(px, -D / 2 + 0.3, H - 0.07, H - 0.02, 0.08, "metal", n=16)
    b.disc_y(px, -D / 2, -D / 2 + 0.05, tray + 1.0, 0.04, "metal", n=12)  # mixer
    return b.parts


def _bathtub(variant, W, D, H, rng):
    b = _B()
    if variant == "built_in":
        wall = float(rng.uniform(0.07, 0.1))
        slab = 0.08
        outer = [(-W / 2, -D / 2), (W / 2, -D / 2), (W / 2, D / 2), (-W / 2, D / 2)]
        inner = [(-W / 2 + wall + 0.05, -D / 2 + wall), (W / 2 - wall, -D / 2 + wall),
                 (W / 2 - wall, D / 2 - wall), (-W / 2 + wall + 0.05, D / 2 - wall)]
        b.add(_ring(outer, inner, 0, H), "body")  # the concave shell
        b.box(inner[0][0], inner[1][0], inner[0][1], inner[2][1], 0, slab, "body")
        b.cyl(W / 2 - wall - 0.12, 0, slab, slab + 0.005, 0.03, "metal", n=12)  # drain
        b.rod((-W / 2 + 0.04, 0, H - 0.04), (-W / 2 + wall + 0.17, 0, H - 0.04), 0.015, "metal")  # spout
    else:  # freestanding: rounded shell on four feet
        feet = 0.1
        wall = 0.05
        outer = _superellipse(W / 2, D / 2, 20, 4.0)
        inner = _superellipse(W / 2 - wall, D / 2 - wall, 20, 4.0)
        b.add(_ring(outer, inner, feet, H), "body")
        b.add(_prism(inner, feet, feet + 0.06), "body")
        for sx in (-1, 1):
            for sy in (-1, 1):
                b.frustum(sx * (W / 2 - 0.2), sy * (D / 2 - 0.12), 0, feet + 0.01, 0.03, 0.05, "metal", n=12)
        b.cyl(-W / 2 + 0.3, 0, feet + 0.06, feet + 0.065, 0.03, "metal", n=12)
    return b.parts


def _counter_front(b, x0, x1, y_face, z0, z1, rng, axis="y", sign=1):
    """Doors / drawer fronts on a counter face; axis y: face plane y=y_face spanning x0..x1."""
    n = max(1, int(round((x1 - x0) / 0.6)))
    w = (x1 - x0) / n
    drawer_top = rng.random() < 0.5
    for i in range(n):
        a, c = x0 + i * w + 0.003, x0 + (i + 1) * w - 0.003
        zs = [(z0, z1 - 0.17), (z1 - 0.17, z1)] if drawer_top else [(z0, z1)]
        for za, zb in zs:
            lo, hi = (y_face, y_face + sign * 0.02)
            if axis == "y":
                b.box(a, c, lo, hi, za + 0.003, zb - 0.003, "accent")
                hz = zb - 0.06 if zb - za > 0.3 else (za + zb) / 2
                b.box((a + c) / 2 - 0.06, (a + c) / 2 + 0.06, hi, hi + sign * 0.02, hz - 0.006, hz + 0.006, "metal")
            else:
                b.box(lo, hi, a, c, za + 0.003, zb - 0.003, "accent")
                hz = zb - 0.06 if zb - za > 0.3 else (za + zb) / 2
                b.box(hi, hi + sign * 0.02, (a + c) / 2 - 0.06, (a + c) / 2 + 0.06, hz - 0.006, hz + 0.006, "metal")


def _counter(variant, W, D, H, rng):
    b = _B()
    top_t = float(rng.uniform(0.03, 0.045))
    plinth = 0.1
    over = 0.02
    zt = H - top_t
    if variant == "straight":
        b.box(-W / 2 + 0.01, W / 2 - 0.01, -D / 2, D / 2 - over - 0.07, 0, plinth, "accent")
        b.box(-W / 2, W / 2, -D / 2, D / 2 - over - 0.02, plinth, zt, "accent")
        b.box(-W / 2, W / 2, -D / 2, D / 2, zt, H, "body")
        _counter_front(b, -W / 2, W / 2, D / 2 - over - 0.02, plinth, zt, rng)
    elif variant == "l_shaped":
        d = min(0.62, D * 0.45, W * 0.45)
        Ltop = [(-W / 2, -D / 2), (W / 2, -D / 2), (W / 2, -D / 2 + d), (-W / 2 + d, -D / 2 + d),
                (-W / 2 + d, D / 2), (-W / 2, D / 2)]
        dc = d - over - 0.02
        Lcar = [(-W / 2, -D / 2), (W / 2, -D / 2), (W / 2, -D / 2 + dc), (-W / 2 + dc, -D / 2 + dc),
                (-W / 2 + dc, D / 2), (-W / 2, D / 2)]
        b.add(_prism(Ltop, zt, H), "body")  # concave L worktop
        b.add(_prism(Lcar, plinth, zt), "accent")  # concave L carcass
        b.box(-W / 2 + dc, W / 2 - 0.01, -D / 2, -D / 2 + dc - 0.07, 0, plinth, "accent")
        b.box(-W / 2, -W / 2 + dc - 0.07, -D / 2, D / 2 - 0.01, 0, plinth, "accent")
        _counter_front(b, -W / 2 + dc + 0.02, W / 2, -D / 2 + dc, plinth, zt, rng)
        _counter_front(b, -D / 2 + dc + 0.02, D / 2, -W / 2 + dc, plinth, zt, rng, axis="x")
    elif variant == "island":
        ov = float(rng.uniform(0.2, 0.3))  # seating overhang at the back
        b.box(-W / 2 + 0.05, W / 2 - 0.05, -D / 2 + ov + 0.05, D / 2 - over - 0.07, 0, plinth, "accent")
        b.box(-W / 2 + 0.02, W / 2 - 0.02, -D / 2 + ov, D / 2 - over - 0.02, plinth, zt, "accent")
        b.box(-W / 2, W / 2, -D / 2, D / 2, zt, H, "body")
        _counter_front(b, -W / 2 + 0.02, W / 2 - 0.02, D / 2 - over - 0.02, plinth, zt, rng)
    return b.parts


def _stove(variant, W, D, H, rng):
    b = _B()
    fd = D - 0.05  # carcass depth, door/knobs in front
    y1 = -D / 2 + fd
    b.box(-W / 2, W / 2, -D / 2, y1, 0, H - 0.02, "body")
    top_slot = "glass" if rng.random() < 0.5 else "metal"
    b.box(-W / 2, W / 2, -D / 2, y1, H - 0.02, H - 0.005, top_slot)
    nb = int(rng.choice([4, 5]))
    pos = [(-0.2, -0.14), (0.2, -0.14), (-0.2, 0.14), (0.2, 0.14)] + ([(0.0, 0.0)] if nb == 5 else [])
    for x, y in pos:
        r = 0.08 if (x + y) > 0 else 0.065
        b.cyl(x * W / 0.76, y * fd / 0.6 - 0.025, H - 0.005, H, r, "metal", n=16)
    b.box(-W / 2 + 0.02, W / 2 - 0.02, y1, y1 + 0.025, 0.1, H - 0.22, "accent")  # oven door
    b.box(-W / 2 + 0.1, W / 2 - 0.1, y1 + 0.025, y1 + 0.028, 0.25, H - 0.38, "glass")
    b.rod((-W / 2 + 0.08, y1 + 0.045, H - 0.27), (W / 2 - 0.08, y1 + 0.045, H - 0.27), 0.012, "metal")
    for sx in (-1, 1):
        b.box(sx * (W / 2 - 0.08) - 0.01, sx * (W / 2 - 0.08) + 0.01, y1 + 0.025, y1 + 0.045,
              H - 0.28, H - 0.26, "metal")
    for k in range(nb):
        x = -W / 2 + 0.1 + k * (W - 0.2) / max(1, nb - 1)
        b.disc_y(x, y1, D / 2, H - 0.12, 0.022, "metal", n=12)
    return b.parts


def _refrigerator(variant, W, D, H, rng):
    b = _B()
    fd = D - 0.06
    y1 = -D / 2 + fd
    b.box(-W / 2, W / 2, -D / 2, y1 - 0.04, 0.02, H, "body")
    b.box(-W / 2 + 0.03, W / 2 - 0.03, -D / 2 + 0.02, y1 - 0.04, 0, 0.02, "accent")
    hx_off = 0.06
    if variant == "two_door":
        split = H * float(rng.uniform(0.62, 0.7))
        bottom_freezer = rng.random() < 0.5
        for z0, z1 in ((0.05, split), (split, H)):
            b.box(-W / 2, W / 2, y1 - 0.04, y1, z0 + 0.004, z1 - 0.004, "body")
            hz0, hz1 = (z1 - 0.45, z1 - 0.1) if z1 - z0 > 0.8 else (z0 + 0.08, z1 - 0.08)
            if bottom_freezer and z0 < 0.1 and z1 - z0 > 0.8:
                hz0, hz1 = z1 - 0.4, z1 - 0.1
            x = W / 2 - hx_off
            b.box(x - 0.012, x + 0.012, y1, D / 2, hz0, hz1, "metal")
    else:  # side_by_side
        for i, (x0, x1) in enumerate(((-W / 2, -0.003), (0.003, W / 2))):
            b.box(x0, x1, y1 - 0.04, y1, 0.05, H - 0.004, "body")
            x = -0.04 if i == 0 else 0.04
            b.box(x - 0.012, x + 0.012, y1, D / 2, H * 0.35, H * 0.75, "metal")
        b.box(-W * 0.35, -W * 0.12, y1, y1 + 0.01, H * 0.55, H * 0.72, "screen")  # dispenser
    return b.parts


def _washing_machine(variant, W, D, H, rng):
    b = _B()
    fd = D - 0.05
    y1 = -D / 2 + fd
    b.box(-W / 2, W / 2, -D / 2, y1, 0, H, "body")
    b.box(-W / 2 + 0.01, W / 2 - 0.01, y1, y1 + 0.01, H - 0.12, H - 0.01, "accent")  # control panel
    b.disc_y(W / 2 - 0.1, y1 + 0.01, y1 + 0.035, H - 0.065, 0.03, "metal", n=16)
    b.box(-W / 2 + 0.04, -W / 2 + 0.2, y1 + 0.01, y1 + 0.014, H - 0.09, H - 0.04, "screen")
    if variant == "front_load":
        r = min(W, H) * 0.27
        cz = (H - 0.12) * 0.52
        b.disc_y(0, y1, y1 + 0.03, cz, r, "metal", n=20)
        b.disc_y(0, y1 + 0.03, D / 2, cz, r * 0.75, "glass", n=20)
        b.box(-W / 2 + 0.05, -W / 2 + 0.2, y1, y1 + 0.01, 0.03, 0.1, "accent")
    else:  # top_load: lid outline on top
        b.box(-W / 2 + 0.05, W / 2 - 0.05, -D / 2 + 0.05, y1 - 0.15, H, H + 0.008, "accent")
        b.box(-W / 2 + 0.02, W / 2 - 0.02, y1, D / 2, 0.05, H - 0.14, "body")
    return b.parts


def _frame(b, x0, x1, y0, y1, z0, z1, t, slot):
    b.box(x0, x1, y0, y1, z1 - t, z1, slot)
    b.box(x0, x1, y0, y1, z0, z0 + t, slot)
    b.box(x0, x0 + t, y0, y1, z0 + t, z1 - t, slot)
    b.box(x1 - t, x1, y0, y1, z0 + t, z1 - t, slot)


def _picture(variant, W, D, H, rng):
    b = _B()
    z0 = 1.5 - H / 2
    t = float(rng.uniform(0.025, 0.06))
    _frame(b, -W / 2, W / 2, -D / 2, D / 2, z0, z0 + H, t, "body")
    if rng.random() < 0.5:  # passe-partout
        m = 0.04
        _frame(b, -W / 2 + t, W / 2 - t, -D / 2, D / 2 - 0.008, z0 + t, z0 + H - t, m, "ceramic")
        t += m
    b.box(-W / 2 + t, W / 2 - t, -D / 2, D / 2 - 0.01, z0 + t, z0 + H - t, "canvas")
    return b.parts


def _wardrobe(variant, W, D, H, rng):
    b = _B()
    plinth = 0.08
    b.box(-W / 2 + 0.02, W / 2 - 0.02, -D / 2, D / 2 - 0.04, 0, plinth, "accent")
    b.box(-W / 2, W / 2, -D / 2, D / 2 - 0.025, plinth, H - 0.04, "body")
    b.box(-W / 2, W / 2, -D / 2, D / 2, H - 0.04, H, "body")  # cornice
    if variant == "hinged":
        n = int(rng.integers(2, 4)) if W > 1.2 else 2
        _doors(b, -W / 2, W / 2, D / 2 - 0.025, plinth, H - 0.04, n, slot="body", t=0.02)
    else:  # sliding, one panel mirrored
        half = W / 2
        b.box(-W / 2, 0.02, D / 2 - 0.025, D / 2 - 0.005, plinth, H - 0.045, "body")
        b.box(-0.02, W / 2, D / 2 - 0.045, D / 2 - 0.025, plinth, H - 0.045, "body")
        b.box(-W / 2 + 0.08, -0.06, D / 2 - 0.005, D / 2, plinth + 0.1, H - 0.15, "mirror")
        b.box(half - 0.05, half - 0.03, D / 2 - 0.025, D / 2 - 0.012, H * 0.4, H * 0.6, "metal")
    return b.parts


def _kitchen_cabinet(variant, W, D, H, rng):
    b = _B()
    if variant == "pantry":
        plinth = 0.1
        b.box(-W / 2 + 0.01, W / 2 - 0.01, -D / 2, D / 2 - 0.07, 0, plinth, "accent")
        b.box(-W / 2, W / 2, -D / 2, D / 2 - 0.04, plinth, H, "body")
        split = H * float(rng.uniform(0.68, 0.78))
        nd = 2 if W > 0.75 else 1
        _doors(b, -W / 2, W / 2, D / 2 - 0.04, plinth, split, nd, slot="accent", t=0.02)
        _doors(b, -W / 2, W / 2, D / 2 - 0.04, split, H, nd, slot="accent", t=0.02)
    else:  # wall_unit, hung with its bottom at 1.45 m
        z0 = 1.45
        b.box(-W / 2, W / 2, -D / 2, D / 2 - 0.04, z0, z0 + H, "body")
        nd = 2 if W > 0.6 else 1
        door_slot = "glass" if rng.random() < 0.3 else "accent"
        _doors(b, -W / 2, W / 2, D / 2 - 0.04, z0, z0 + H, nd, slot=door_slot, t=0.02)
    return b.parts


def _drawers(variant, W, D, H, rng):
    b = _B()
    leg_h = float(rng.choice([0.0, 0.08, 0.12]))
    if leg_h:
        _legs(b, W / 2 - 0.02, D / 2 - 0.04, leg_h, 0.04, str(rng.choice(["tapered", "square"])), "accent")
    top_t = 0.025
    b.box(-W / 2, W / 2, -D / 2, D / 2, H - top_t, H, "body")
    if variant == "dresser":
        nrows = int(rng.integers(3, 6))
        cols = [1] * nrows
        if rng.random() < 0.5:
            cols[-1] = 2
        if rng.random() < 0.3:
            cols = [2] * nrows
    else:
        nrows = int(rng.integers(1, 4))
        cols = [1] * nrows
    _carcass_with_fronts(b, W, D, max(leg_h, 0.0) if leg_h else 0.0, H - top_t, [1] * nrows, cols, rng,
                         knob=str(rng.choice(["knob", "bar"])), carcass_slot="body", y_back=-D / 2)
    if variant == "nightstand" and nrows == 1:
        b.box(-W / 2 + 0.02, W / 2 - 0.02, -D / 2 + 0.02, D / 2 - 0.05, (leg_h + H) * 0.3, (leg_h + H) * 0.3 + 0.02, "body")
    return b.parts


def _stool(variant, W, D, H, rng):
    b = _B()
    if variant == "bar":
        st = 0.05
        b.cyl(0, 0, H - st, H, W / 2, "body", ry=D / 2, n=20)
        nl = int(rng.choice([3, 4]))
        Rb, Rt = 0.46, 0.3
        tips = []
        for k in range(nl):
            a = 2 * np.pi * k / nl + np.pi / 2
            c, s = math.cos(a), math.sin(a)
            p0 = (Rb * W * c, Rb * D * s, 0.02)
            p1 = (Rt * W * c, Rt * D * s, H - st)
            b.rod(p0, p1, 0.018, "accent")
            tips.append((p0, p1))
        zr = H * 0.33
        f = zr / (H - st)
        ring = [tuple(np.array(p0) + f * (np.array(p1) - np.array(p0))) for p0, p1 in tips]
        for k in range(nl):
            b.rod(ring[k], ring[(k + 1) % nl], 0.012, "metal")
        # close the floor bounds of the slanted rods
        for p0, _ in tips:
            b.cyl(p0[0], p0[1], 0, 0.02, 0.02, "accent", n=12)
    else:  # step stool
        t = 0.03
        b.box(-W / 2, W / 2, -D / 2, D / 2, H - t, H, "body")
        for sx in (-1, 1):
            b.box(sx * (W / 2 - 0.02), sx * (W / 2 - 0.02 - t), -D / 2 + 0.01, D / 2 - 0.01, 0, H - t, "body")
        b.box(-W / 2 + 0.02 + t, W / 2 - 0.02 - t, -D / 2 + 0.05, -D / 2 + 0.05 + 0.02, H * 0.3, H - t, "accent")
    return b.parts


def _towel(variant, W, D, H, rng):
    b = _B()
    zr = 1.1
    y_r = -D / 2 + 0.03
    b.rod((-W / 2, y_r, zr), (W / 2, y_r, zr), _RAIL_R, "metal")
    for sx in (-1, 1):
        b.rod((sx * (W / 2 - 0.03), -D / 2, zr), (sx * (W / 2 - 0.03), y_r, zr), 0.01, "metal")
    tw = W * float(rng.uniform(0.75, 0.88))
    drop_front = H - 0.01
    drop_back = drop_front * float(rng.uniform(0.6, 0.9))
    b.box(-tw / 2, tw / 2, y_r + _RAIL_R, D / 2, zr + _RAIL_R - drop_front, zr + _RAIL_R, "fabric")
    b.box(-tw / 2, tw / 2, -D / 2 + 0.005, y_r - _RAIL_R, zr + _RAIL_R - drop_back, zr + _RAIL_R, "fabric")
    return b.parts


def _fireplace(variant, W, D, H, rng):
    b = _B()
    if variant == "surround":
        sd = D * 0.55  # surround depth
        shelf = 0.06
        hs = H - shelf
        ow = W * float(rng.uniform(0.42, 0.5))
        oh = hs * float(rng.uniform(0.55, 0.65))
        U = [(-W / 2 + 0.05, 0), (-ow / 2, 0), (-ow / 2, oh), (ow / 2, oh), (ow / 2, 0), (W / 2 - 0.05, 0),
             (W / 2 - 0.05, hs), (-W / 2 + 0.05, hs)]
        b.add(_prism_xz(U, -D / 2, -D / 2 + sd), "body")  # the concave U surround
        b.box(-W / 2, W / 2, -D / 2, -D / 2 + sd + 0.06, hs, H, "body")  # mantel shelf
        b.box(-ow / 2, ow / 2, -D / 2, -D / 2 + 0.03, 0.0, oh, "accent")  # firebox back
        b.box(-ow / 2 - 0.15, ow / 2 + 0.15, -D / 2 + sd, D / 2, 0, 0.03, "accent")  # hearth
        b.box(-ow / 2 + 0.05, ow / 2 - 0.05, -D / 2 + 0.08, -D / 2 + 0.25, 0.0, 0.04, "metal")  # grate
        for k in range(3):  # logs
            x = -ow * 0.2 + k * ow * 0.2
            b.rod((x - 0.1, -D / 2 + 0.15, 0.07), (x + 0.1, -D / 2 + 0.17, 0.07), 0.03, "wood")
    else:  # wood-burning stove with a flue
        body_h = min(0.7, H * 0.45)
        leg_h = 0.12
        bw, bd = W * 0.8, D * 0.75
        yc = -D / 2 + bd / 2 + 0.02
        _legs(b, bw / 2, bd / 2, leg_h, 0.04, "square", "metal")
        for p in b.parts[-4:]:
            p.mesh.apply_translation((0, yc, 0))
        b.box(-bw / 2, bw / 2, yc - bd / 2, yc + bd / 2, leg_h, leg_h + body_h, "body")
        b.box(-bw / 2 + 0.05, bw / 2 - 0.05, yc + bd / 2, yc + bd / 2 + 0.02, leg_h + 0.08, leg_h + body_h - 0.1, "glass")
        b.cyl(0, yc - bd * 0.15, leg_h + body_h, H, 0.075, "metal", n=16)
        b.box(-W / 2, W / 2, -D / 2, D / 2, 0, 0.02, "accent")
    return b.parts


def _gym(kind, variant, W, D, H, rng):
    b = _B()
    if kind == "treadmill":
        deck_top = 0.22
        b.box(-W / 2, W / 2 - 0.1, -D / 2 + 0.08, D / 2 - 0.08, 0.03, deck_top - 0.03, "body")
        b.box(-W / 2 + 0.05, W / 2 - 0.15, -D / 2 + 0.14, D / 2 - 0.14, deck_top - 0.03, deck_top, "accent")  # belt
        for sy in (-1, 1):
            b.box(-W / 2, -W / 2 + 0.06, sy * (D / 2 - 0.08) - 0.04, sy * (D / 2 - 0.08) + 0.04, 0, 0.03, "accent")
            b.box(W / 2 - 0.3, W / 2 - 0.1, sy * (D / 2 - 0.08) - 0.04, sy * (D / 2 - 0.08) + 0.04, 0, 0.03, "accent")
            y = sy * (D / 2 - 0.05)
            b.rod((W / 2 - 0.15, y, deck_top - 0.05), (W / 2 - 0.3, y, H - 0.2), 0.03, "metal")
            b.rod((W / 2 - 0.3, y, H - 0.2), (W / 2 - 0.75, y, H - 0.25), 0.02, "metal")  # side handrail
        b.box(W / 2 - 0.1, W / 2, -D / 2 + 0.08, D / 2 - 0.08, 0.0, 0.12, "body")  # motor hood
        b.rod((W / 2 - 0.3, -D / 2 + 0.05, H - 0.2), (W / 2 - 0.3, D / 2 - 0.05, H - 0.2), 0.025, "metal")
        b.box(W / 2 - 0.36, W / 2 - 0.12, -D * 0.3, D * 0.3, H - 0.18, H, "accent")  # console
        b.box(W / 2 - 0.362, W / 2 - 0.36, -D * 0.2, D * 0.2, H - 0.14, H - 0.04, "screen")
    else:  # exercise bike, front (handlebar) towards +x
        for x in (-W / 2 + 0.05, W / 2 - 0.05):
            b.rod((x, -D / 2 + 0.02, 0.04), (x, D / 2 - 0.02, 0.04), 0.035, "accent")
            b.box(x - 0.03, x + 0.03, -D / 2, -D / 2 + 0.04, 0, 0.02, "accent")
            b.box(x - 0.03, x + 0.03, D / 2 - 0.04, D / 2, 0, 0.02, "accent")
        b.rod((-W / 2 + 0.05, 0, 0.07), (W / 2 - 0.05, 0, 0.07), 0.03, "metal")
        b.disc_y(W / 2 - 0.25, -0.04, 0.04, 0.36, 0.24, "body", n=20)  # flywheel + cover
        b.rod((-W * 0.1, 0, 0.07), (-W * 0.15, 0, H * 0.72), 0.03, "metal")  # seat post
        b.box(-W * 0.15 - 0.14, -W * 0.15 + 0.1, -0.1, 0.1, H * 0.72, H * 0.72 + 0.07, "body")  # saddle
        b.rod((W / 2 - 0.25, 0, 0.36), (W / 2 - 0.2, 0, H - 0.05), 0.03, "metal")
        b.rod((W / 2 - 0.2, -D * 0.4, H - 0.05), (W / 2 - 0.2, D * 0.4, H - 0.05), 0.02, "metal")
        b.box(W / 2 - 0.15, W / 2 - 0.03, -0.08, 0.08, H - 0.12, H - 0.04, "screen")
        b.disc_y(0.0, -0.1, 0.1, 0.3, 0.09, "metal", n=16)  # crank
        for sy in (-1, 1):
            b.box(-0.05, 0.05, sy * 0.12 - 0.04, sy * 0.12 + 0.04, 0.38 if sy > 0 else 0.2, (0.38 if sy > 0 else 0.2) + 0.03,
                  "accent")
    return b.parts


def _bench(variant, W, D, H, rng):
    b = _B()
    t = 0.04
    if variant == "slatted":
        ns = int(rng.integers(3, 6))
        sw = D / ns
        for i in range(ns):
            b.box(-W / 2, W / 2, -D / 2 + i * sw + 0.006, -D / 2 + (i + 1) * sw - 0.006, H - t, H, "body")
    else:
        b.box(-W / 2, W / 2, -D / 2, D / 2, H - t, H, "body")
    if rng.random() < 0.5:
        _legs(b, W / 2 - 0.05, D / 2, H - t, 0.05, str(rng.choice(["square", "round"])), "accent")
    else:  # two panel legs
        for sx in (-1, 1):
            x = sx * (W / 2 - 0.08)
            b.box(x - 0.025, x + 0.025, -D / 2 + 0.02, D / 2 - 0.02, 0, H - t, "accent")
        b.box(-W / 2 + 0.1, W / 2 - 0.1, -0.02, 0.02, H * 0.3, H * 0.3 + 0.04, "accent")
    return b.parts


def _ottoman(variant, W, D, H, rng):
    b = _B()
    leg_h = 0.06 if rng.random() < 0.6 else 0.0
    if variant == "rect":
        if leg_h:
            _legs(b, W / 2 - 0.03, D / 2 - 0.03, leg_h, 0.04, "tapered", "accent")
        b.box(-W / 2, W / 2, -D / 2, D / 2, leg_h, H - 0.06, "body")
        b.box(-W / 2 + 0.01, W / 2 - 0.01, -D / 2 + 0.01, D / 2 - 0.01, H - 0.06, H, "cushion")
    else:  # round pouf
        b.cyl(0, 0, 0, H * 0.15, W * 0.42, "body", ry=D * 0.42, n=20)
        b.frustum(0, 0, H * 0.15, H * 0.5, W * 0.42, W / 2, "body", n=20, sy=D / W)
        b.frustum(0, 0, H * 0.5, H, W / 2, W * 0.42, "body", n=20, sy=D / W)
    return b.parts


def _clothes(variant, W, D, H, rng):
    b = _B()
    if variant == "rack":
        for sx in (-1, 1):
            x = sx * (W / 2 - 0.02)
            b.rod((x, -D / 2 + 0.02, 0.02), (x, D / 2 - 0.02, 0.02), 0.02, "metal")
            b.box(x - 0.02, x + 0.02, -D / 2, D / 2, 0, 0.005, "metal")
            b.rod((x, 0, 0.03), (x, 0, H - 0.02), 0.015, "metal")
        b.rod((-W / 2 + 0.02, 0, H - 0.02), (W / 2 - 0.02, 0, H - 0.02), 0.015, "metal")
        ng = int(rng.integers(3, 7))
        xs = np.linspace(-W / 2 + 0.15, W / 2 - 0.15, ng)
        for x in xs:
            length = float(rng.uniform(0.55, 1.0))
            gw = float(rng.uniform(0.38, 0.46))
            b.box(x - 0.015, x + 0.015, -gw / 2, gw / 2, H - 0.08 - length, H - 0.08, "body")
            b.rod((x, 0, H - 0.08), (x, 0, H - 0.01), 0.004, "metal", n=8)  # hook
    else:  # pile of folded clothes
        n = int(rng.integers(3, 6))
        th = H / n
        for i in range(n):
            jw, jd = float(rng.uniform(0.75, 1.0)), float(rng.uniform(0.75, 1.0))
            yaw = float(rng.uniform(-0.25, 0.25)) if i else 0.0
            b.cbox(float(rng.uniform(-0.03, 0.03)), float(rng.uniform(-0.03, 0.03)), th * (i + 0.5),
                   W * 0.8 * jw, D * 0.8 * jd, th * 0.97, "body", yaw=yaw)
    return b.parts


def _rug(variant, W, D, H, rng):
    b = _B()
    if variant == "round":
        b.cyl(0, 0, 0, H, W / 2, "body", ry=D / 2, n=20)
    else:
        b.box(-W / 2, W / 2, -D / 2, D / 2, 0, H, "body")
    return b.parts


def _shelf(kind, variant, W, D, H, rng):
    b = _B()
    t = 0.02
    for sx in (-1, 1):
        b.box(sx * W / 2, sx * (W / 2 - t), -D / 2, D / 2, 0, H, "body")
    if kind == "shelf":
        nb = 4
        zs = np.linspace(0.05, H - t, nb)
        for z in zs:
            b.box(-W / 2 + t, W / 2 - t, -D / 2, D / 2, z, z + t, "body")
        if rng.random() < 0.5:  # cross brace at the back
            b.rod((-W / 2 + t, -D / 2 + 0.01, 0.1), (W / 2 - t, -D / 2 + 0.01, H - 0.1), 0.006, "metal", n=8)
        return b.parts
    # bookshelf: closed carcass with a back, shelves and rows of books
    b.box(-W / 2 + t, W / 2 - t, -D / 2, -D / 2 + 0.01, 0, H, "body")
    b.box(-W / 2 + t, W / 2 - t, -D / 2 + 0.01, D / 2, H - t, H, "body")
    b.box(-W / 2 + t, W / 2 - t, -D / 2 + 0.01, D / 2, 0, 0.06, "body")
    nrows = int(np.clip(round((H - 0.08) / 0.33), 2, 7))
    zs = np.linspace(0.06, H - t, nrows + 1)
    for z in zs[1:-1]:
        b.box(-W / 2 + t, W / 2 - t, -D / 2 + 0.01, D / 2, z, z + t, "body")
    for r in range(nrows):
        z0 = zs[r] + (t if r else 0)
        clear = zs[r + 1] - z0
        x = -W / 2 + t + 0.005
        xend = W / 2 - t - 0.005
        nblocks = int(rng.integers(1, 4))
        for _ in range(nblocks):
            if xend - x < 0.08:
                break
            bw = min(float(rng.uniform(0.12, 0.35)), xend - x)
            bh = clear * float(rng.uniform(0.65, 0.9))
            bd = (D - 0.01) * float(rng.uniform(0.7, 0.9))
            b.box(x, x + bw, -D / 2 + 0.01, -D / 2 + 0.01 + bd, z0, z0 + bh, "accent")
            x += bw + float(rng.uniform(0.01, 0.12))
    return b.parts


def _floor_lamp(variant, W, D, H, rng):
    b = _B()
    shade_h = float(rng.uniform(0.28, 0.36))
    if variant == "standard":
        b.cyl(0, 0, 0, 0.03, W * 0.28, "accent", ry=D * 0.28, n=20)
        b.cyl(0, 0, 0.03, H - shade_h * 0.5, 0.013, "metal", n=12)
    else:  # tripod
        for k in range(3):
            a = 2 * np.pi * k / 3 + np.pi / 2
            b.rod((0.45 * W * math.cos(a), 0.45 * D * math.sin(a), 0.015), (0, 0, H - shade_h * 0.6), 0.013, "accent")
            b.cyl(0.45 * W * math.cos(a), 0.45 * D * math.sin(a), 0, 0.02, 0.015, "accent", n=12)
    top_r = float(rng.uniform(0.3, 0.45))
    b.frustum(0, 0, H - shade_h, H, 0.5, top_r, "body", n=16, sy=1.0)
    # scale the shade to the footprint (bottom radius = W/2)
    shade = b.parts[-1].mesh
    shade.vertices[:, 0] *= W
    shade.vertices[:, 1] *= D
    return b.parts


def _mirror(variant, W, D, H, rng):
    b = _B()
    z0 = 1.5 - H / 2
    cz = 1.5
    if variant == "rect":
        t = float(rng.uniform(0.02, 0.05))
        _frame(b, -W / 2, W / 2, -D / 2, D / 2, z0, z0 + H, t, "accent")
        b.box(-W / 2 + t, W / 2 - t, -D / 2, D / 2 - 0.004, z0 + t, z0 + H - t, "mirror")
    else:
        b.disc_y(0, -D / 2, D / 2 - 0.006, cz, W / 2, "accent", n=20, rz=H / 2)
        b.disc_y(0, D / 2 - 0.006, D / 2, cz, W / 2 - 0.03, "mirror", n=20, rz=H / 2 - 0.03)
    return b.parts


def _railing(variant, W, D, H, rng):
    b = _B()
    post = min(0.05, D)
    n_posts = max(2, int(math.ceil(W / 1.2)) + 1)
    xs = np.linspace(-W / 2 + post / 2, W / 2 - post / 2, n_posts)
    for x in xs:
        b.box(x - post / 2, x + post / 2, -D / 2, D / 2, 0, H - 0.04, "accent")
    b.box(-W / 2, W / 2, -D / 2, D / 2, H - 0.04, H, "body")
    b.box(-W / 2 + post, W / 2 - post, -D * 0.3, D * 0.3, 0.08, 0.11, "accent")
    nbal = int(min(20, max(0, round(W / 0.15))))
    spans = []
    for i in range(len(xs) - 1):
        spans.append((xs[i] + post / 2, xs[i + 1] - post / 2))
    per = max(1, nbal // max(1, len(spans)))
    for a, c in spans:
        for x in np.linspace(a, c, per + 2)[1:-1]:
            b.box(x - 0.01, x + 0.01, -0.01, 0.01, 0.11, H - 0.04, "metal")
    return b.parts


def _staircase(variant, W, D, H, rng):
    b = _B()
    n = max(2, int(round(H / 0.18)))
    rise, run = H / n, D / n
    with_wall = rng.random() < 0.5
    side = 0.06 if with_wall else 0.03
    sx0 = -W / 2 + (side if with_wall else 0.0)
    sx1 = W / 2 - (0.0 if with_wall else side)
    for i in range(n):
        y1 = D / 2 - i * run
        b.box(sx0, sx1, y1 - run, y1, 0, (i + 1) * rise, "body")
    # side stringer under the pitch line, never above the top tread: a wall on the left, or a
    # thin open-side stringer on the right
    lip = min(0.1, 0.5 * rise) if with_wall else 0.0
    poly = [(D / 2, 0), (D / 2, rise + lip), (-D / 2 + run, H), (-D / 2, H), (-D / 2, 0)]
    if with_wall:
        b.add(_prism_yz(poly, -W / 2, -W / 2 + side), "accent")
    else:
        b.add(_prism_yz(poly, W / 2 - side, W / 2), "accent")
    return b.parts


def _piano(variant, W, D, H, rng):
    b = _B()
    case_d = 0.36 * D / 0.6
    kb_z = 0.72 * H / 1.25
    b.box(-W / 2, W / 2, -D / 2, -D / 2 + case_d, 0, H, "body")
    b.box(-W / 2, W / 2, -D / 2 + case_d, -D / 2 + case_d + 0.16, kb_z - 0.08, kb_z, "body")  # key bed
    for sx in (-1, 1):  # cheek blocks
        b.box(sx * W / 2, sx * (W / 2 - 0.05), -D / 2 + case_d, -D / 2 + case_d + 0.2, kb_z - 0.08, kb_z + 0.06, "body")
    b.box(-W / 2 + 0.06, W / 2 - 0.06, -D / 2 + case_d, -D / 2 + case_d + 0.15, kb_z, kb_z + 0.02, "ceramic")
    b.box(-W / 2 + 0.06, W / 2 - 0.06, -D / 2 + case_d, -D / 2 + case_d + 0.05, kb_z + 0.02, kb_z + 0.035, "screen")
    b.box(-W / 2 + 0.05, W / 2 - 0.05, -D / 2 + case_d, -D / 2 + case_d + 0.03, kb_z + 0.035, H - 0.25, "body")
    for sx in (-1, 1):  # front legs / toe blocks
        x = sx * (W / 2 - 0.04)
        b.box(x - 0.03, x + 0.03, -D / 2 + case_d + 0.12, -D / 2 + case_d + 0.18, 0.05, kb_z - 0.08, "body")
        b.box(x - 0.035, x + 0.035, -D / 2 + case_d, D / 2, 0, 0.05, "body")
    for k in range(2 + int(rng.integers(0, 2))):  # pedals
        x = (k - 1) * 0.08
        b.box(x - 0.015, x + 0.015, -D / 2 + case_d, -D / 2 + case_d + 0.1, 0.08, 0.1, "metal")
    return b.parts


def _vase(variant, W, D, H, rng):
    b = _B()
    R = W / 2
    sy = D / W
    if variant == "bulb":
        neck = R * float(rng.uniform(0.3, 0.45))
        b.frustum(0, 0, 0, H * 0.15, R * 0.6, R, "body", n=16, sy=sy)
        b.frustum(0, 0, H * 0.15, H * 0.5, R, R * 0.75, "body", n=16, sy=sy)
        b.frustum(0, 0, H * 0.5, H * 0.7, R * 0.75, neck, "body", n=16, sy=sy)
        b.cyl(0, 0, H * 0.7, H * 0.93, neck, "body", ry=neck * sy, n=16)
        b.frustum(0, 0, H * 0.93, H, neck, neck * 1.4, "body", n=16, sy=sy)
    else:  # cylinder
        b.frustum(0, 0, 0, H * 0.96, R * 0.85, R * 0.95, "body", n=16, sy=sy)
        b.cyl(0, 0, H * 0.96, H, R, "body", ry=R * sy, n=16)
    if rng.random() < 0.5:  # a few stems
        for k in range(3):
            a = 2 * np.pi * k / 3
            b.rod((0.01 * math.cos(a), 0.01 * math.sin(a), H * 0.6), (R * 0.5 * math.cos(a), R * 0.5 * math.sin(a) * sy, H * 1.0),
                  0.004, "foliage", n=8)
    return b.parts


def _curtain(variant, W, D, H, rng):
    b = _B()
    z0 = 0.01
    rail_z = z0 + H - _RAIL_R
    y_r = -D / 2 + 0.02
    b.rod((-W / 2, y_r, rail_z), (W / 2, y_r, rail_z), _RAIL_R, "metal")
    for sx in (-1, 1):
        b.box(sx * (W / 2 - 0.05) - 0.01, sx * (W / 2 - 0.05) + 0.01, -D / 2, y_r, rail_z - 0.02, rail_z + 0.01, "metal")
        b.sphere((sx * (W / 2 - 0.012), y_r, rail_z), 0.012, "metal")
    npl = int(rng.integers(4, 8))
    two = rng.random() < 0.6
    gap = W * float(rng.uniform(0.1, 0.3)) if two else 0.0
    ztop = rail_z - _RAIL_R - 0.01
    x_edges = []
    if two:
        half = (W - 0.04 - gap) / 2
        x_edges = [(-W / 2 + 0.02, -W / 2 + 0.02 + half), (W / 2 - 0.02 - half, W / 2 - 0.02)]
    else:
        x_edges = [(-W / 2 + 0.02, W / 2 - 0.02)]
    for a, c in x_edges:
        pw = (c - a) / npl
        for i in range(npl):
            front = i % 2 == 0
            ya, yb = (y_r + _RAIL_R + 0.005, D / 2) if front else (y_r + _RAIL_R + 0.005, D / 2 - 0.015)
            b.box(a + i * pw, a + (i + 1) * pw + (0.004 if i < npl - 1 else 0.0), ya, yb, z0, ztop, "body")
    return b.parts


def _door(variant, W, D, H, rng):
    b = _B()
    ft = 0.06  # frame (architrave) width
    lt = min(0.045, D * 0.45)  # leaf thickness
    b.box(-W / 2, -W / 2 + ft, -D / 2, D / 2 - 0.02, 0, H, "accent")
    b.box(W / 2 - ft, W / 2, -D / 2, D / 2 - 0.02, 0, H, "accent")
    b.box(-W / 2 + ft, W / 2 - ft, -D / 2, D / 2 - 0.02, H - ft, H, "accent")
    x0, x1, z1 = -W / 2 + ft, W / 2 - ft, H - ft
    yl0, yl1 = -lt / 2, lt / 2
    leaves = [(x0, x1)] if variant != "double" else [(x0, -0.002), (0.002, x1)]
    for i, (a, c) in enumerate(leaves):
        b.box(a + 0.003, c - 0.003, yl0, yl1, 0.01, z1 - 0.003, "body")
        if variant == "glass":
            b.box(a + 0.12, c - 0.12, yl1, yl1 + 0.003, z1 * 0.45, z1 - 0.15, "glass")
        elif rng.random() < 0.6:  # raised panels
            for za, zb in ((0.15, z1 * 0.45), (z1 * 0.5, z1 - 0.15)):
                b.box(a + 0.1, c - 0.1, yl1, yl1 + 0.006, za, zb, "body")
        hx = c - 0.07 if variant != "double" else (c - 0.06 if i == 0 else a + 0.06)
        lever = -0.1 if hx > (a + c) / 2 else 0.1
        for sgn in (1, -1):
            yh0 = yl1 if sgn > 0 else yl0
            b.rod((hx, yh0, 1.0), (hx, yh0 + sgn * 0.05, 1.0), 0.009, "metal", n=12)
            b.rod((hx, yh0 + sgn * 0.055, 1.0), (hx + lever, yh0 + sgn * 0.055, 1.0), 0.009, "metal",
                  n=12)
    return b.parts


# ----------------------------------------------------------------------------- registry


@dataclass(frozen=True)
class _V:
    size: tuple[float, float, float]
    fine_name: str
    placement: str
    words: tuple[str, ...] = ()


@dataclass(frozen=True)
class _K:
    category: str
    builder: Callable
    variants: dict
    materials: tuple[str, ...]
    colours: tuple[str, ...]
    landmark: str | None = None
    round_variants: tuple[str, ...] = ()  # W and D jitter together


_UPHOLSTERY = ("grey", "beige", "blue", "brown", "black", "white", "green", "red", "yellow", "purple", "orange", "pink")
_WOODS = ("brown", "white", "black", "beige", "grey")
_APPLIANCE = ("white", "silver", "black", "grey")


def _kind_builder(kind):
    return lambda variant, W, D, H, rng: _GYM_SHELF[kind](kind, variant, W, D, H, rng)


_GYM_SHELF = {"treadmill": _gym, "exercise_bike": _gym, "shelf": _shelf, "bookshelf": _shelf}

_SPECS: dict[str, _K] = {
    "chair": _K("chair", _chair, {
        "dining": _V((0.48, 0.54, 0.88), "dining chair", "free"),
        "armchair": _V((0.94, 0.89, 0.88), "armchair", "free"),
        "office": _V((0.6, 0.6, 1.0), "office chair", "free"),
    }, ("wood", "fabric", "leather", "metal", "wicker"), _UPHOLSTERY + ("silver", "gold")),
    "sofa": _K("sofa", _sofa, {
        "straight": _V((2.4, 0.93, 0.92), "sofa", "wall"),
        "loveseat": _V((1.6, 0.93, 0.92), "loveseat", "wall", ("small",)),
        "l_shaped": _V((2.6, 1.8, 0.92), "l-shaped sofa", "corner", ("l-shaped", "large")),
    }, ("leather", "fabric"), _UPHOLSTERY),
    "bed": _K("bed", _bed, {
        "double": _V((1.75, 2.1, 1.0), "double bed", "wall", ("double", "large")),
        "single": _V((0.95, 2.0, 0.9), "single bed", "wall", ("small",)),
        "bunk": _V((1.0, 2.0, 1.6), "bunk bed", "corner", ("bunk", "tall")),
    }, ("wood", "metal", "fabric", "leather"), _WOODS + ("blue", "silver", "gold")),
    "table": _K("table", _table, {
        "dining_rect": _V((1.5, 0.95, 0.76), "dining table", "free"),
        "dining_round": _V((1.1, 1.1, 0.76), "round dining table", "free", ("round",)),
        "coffee": _V((1.1, 0.65, 0.45), "coffee table", "free", ("short",)),
        "coffee_round": _V((0.9, 0.9, 0.45), "round coffee table", "free", ("round", "short")),
        "desk": _V((1.4, 0.6, 0.78), "desk", "wall"),
        "side": _V((0.5, 0.5, 0.55), "side table", "free", ("small",)),
    }, ("wood", "glass", "marble", "metal", "stone"), _WOODS + ("silver", "gold"),
        round_variants=("dining_round", "coffee_round")),
    "cushion": _K("cushion", _cushion, {
        "square": _V((0.45, 0.15, 0.45), "cushion", "on_surface"),
        "lumbar": _V((0.5, 0.14, 0.3), "cushion", "on_surface", ("small",)),
    }, ("fabric", "leather"), _UPHOLSTERY + ("gold", "silver")),
    "plant": _K("plant", _plant, {
        "potted": _V((0.4, 0.4, 1.1), "potted plant", "free"),
        "tabletop": _V((0.25, 0.25, 0.4), "small plant", "on_surface", ("small",)),
    }, ("foliage",), ("green",), round_variants=("potted", "tabletop")),
    "sink": _K("sink", _sink, {
        "vanity": _V((0.8, 0.55, 1.05), "vanity sink", "wall"),
        "pedestal": _V((0.55, 0.45, 1.0), "pedestal sink", "wall"),
    }, ("wood", "marble", "ceramic", "stone"), ("white", "grey", "black", "brown", "beige", "blue")),
    "toilet": _K("toilet", _toilet, {
        "standard": _V((0.42, 0.7, 0.78), "toilet", "wall"),
    }, ("ceramic",), ("white", "beige", "black", "grey")),
    "tv_monitor": _K("tv_monitor", _tv, {
        "tv": _V((1.2, 0.25, 0.76), "tv", "on_surface"),
        "wall_tv": _V((1.2, 0.06, 0.7), "television", "wall_hung"),
        "monitor": _V((0.6, 0.2, 0.45), "computer monitor", "on_surface", ("small",)),
    }, ("plastic", "metal"), ("black", "silver", "grey", "white")),
    "tv_stand": _K("cabinet", _tv_stand, {
        "low": _V((1.2, 0.5, 0.6), "tv stand", "wall", ("long", "short")),
    }, ("wood", "glass", "metal"), _WOODS),
    "shower": _K("shower", _shower, {
        "cubicle": _V((0.9, 0.9, 2.0), "shower", "corner"),
        "walk_in": _V((1.2, 0.9, 2.0), "walk-in shower", "corner", ("large",)),
    }, ("glass", "tile"), ("white", "silver", "grey")),
    "bathtub": _K("bathtub", _bathtub, {
        "built_in": _V((1.7, 0.8, 0.55), "bathtub", "corner"),
        "freestanding": _V((1.7, 0.8, 0.62), "freestanding bathtub", "free"),
    }, ("ceramic", "marble", "stone"), ("white", "beige", "black", "grey")),
    "counter": _K("counter", _counter, {
        "straight": _V((2.4, 0.62, 0.92), "kitchen counter", "wall", ("long",)),
        "l_shaped": _V((2.4, 1.8, 0.92), "l-shaped counter", "corner", ("l-shaped",)),
        "island": _V((1.8, 0.9, 0.92), "kitchen island", "free"),
    }, ("marble", "wood", "stone", "tile", "metal"), ("white", "black", "grey", "beige", "brown")),
    "stove": _K("appliances", _stove, {
        "range": _V((0.76, 0.65, 0.91), "stove", "wall"),
    }, ("metal",), _APPLIANCE),
    "refrigerator": _K("appliances", _refrigerator, {
        "two_door": _V((0.8, 0.72, 1.84), "refrigerator", "wall", ("tall",)),
        "side_by_side": _V((0.92, 0.75, 1.8), "refrigerator", "wall", ("large", "tall")),
    }, ("metal", "plastic"), _APPLIANCE, landmark="refrigerator"),
    "washing_machine": _K("appliances", _washing_machine, {
        "front_load": _V((0.6, 0.6, 0.85), "washing machine", "wall"),
        "top_load": _V((0.6, 0.6, 0.9), "washing machine", "wall"),
    }, ("metal", "plastic"), _APPLIANCE, landmark="washing machine"),
    "picture": _K("picture", _picture, {
        "landscape": _V((0.8, 0.03, 0.6), "picture", "wall_hung"),
        "portrait": _V((0.5, 0.03, 0.7), "picture", "wall_hung"),
        "square": _V((0.6, 0.03, 0.6), "picture", "wall_hung"),
    }, ("wood", "metal"), ("gold", "black", "white", "brown", "silver")),
    "wardrobe": _K("cabinet", _wardrobe, {
        "hinged": _V((1.5, 0.6, 2.0), "wardrobe", "wall", ("large", "tall")),
        "sliding": _V((1.8, 0.62, 2.1), "wardrobe", "wall", ("large", "tall")),
    }, ("wood", "metal"), _WOODS),
    "kitchen_cabinet": _K("cabinet", _kitchen_cabinet, {
        "pantry": _V((0.6, 0.6, 2.1), "tall cabinet", "wall", ("tall",)),
        "wall_unit": _V((0.8, 0.35, 0.7), "wall cabinet", "wall_hung"),
    }, ("wood", "metal", "glass"), _WOODS + ("blue", "green")),
    "dresser": _K("chest_of_drawers", _drawers, {
        "dresser": _V((1.2, 0.5, 0.97), "dresser", "wall"),
    }, ("wood",), _WOODS),
    "nightstand": _K("chest_of_drawers", _drawers, {
        "nightstand": _V((0.5, 0.4, 0.6), "nightstand", "wall", ("small",)),
    }, ("wood",), _WOODS),
    "stool": _K("stool", _stool, {
        "bar": _V((0.4, 0.4, 0.7), "bar stool", "free", ("round", "tall")),
        "step": _V((0.4, 0.3, 0.45), "step stool", "free", ("small",)),
    }, ("wood", "metal", "leather"), _WOODS + ("red", "silver"), round_variants=("bar",)),
    "towel": _K("towel", _towel, {
        "rail": _V((0.6, 0.06, 0.6), "towel", "wall_hung"),
    }, ("fabric",), ("white", "blue", "grey", "beige", "pink", "green", "yellow", "red")),
    "fireplace": _K("fireplace", _fireplace, {
        "surround": _V((1.5, 0.45, 1.15), "fireplace", "wall"),
        "stove": _V((0.7, 0.6, 1.8), "wood stove", "wall"),
    }, ("brick", "stone", "marble", "wood"), ("white", "grey", "black", "brown", "beige", "red")),
    "treadmill": _K("gym_equipment", _kind_builder("treadmill"), {
        "standard": _V((1.9, 0.85, 1.4), "treadmill", "free"),
    }, ("metal", "plastic"), ("black", "grey", "silver")),
    "exercise_bike": _K("gym_equipment", _kind_builder("exercise_bike"), {
        "upright": _V((1.0, 0.5, 1.2), "exercise bike", "free"),
    }, ("metal", "plastic"), ("black", "grey", "silver", "red")),
    "bench": _K("seating", _bench, {
        "slatted": _V((1.5, 0.4, 0.45), "bench", "free", ("long",)),
        "solid": _V((1.2, 0.4, 0.45), "bench", "free"),
    }, ("wood", "metal", "stone"), _WOODS),
    "ottoman": _K("seating", _ottoman, {
        "rect": _V((0.8, 0.6, 0.42), "ottoman", "free"),
        "round": _V((0.6, 0.6, 0.42), "round ottoman", "free", ("round",)),
    }, ("leather", "fabric", "wicker"), _UPHOLSTERY, round_variants=("round",)),
    "clothes": _K("clothes", _clothes, {
        "rack": _V((1.2, 0.5, 1.6), "clothes rack", "wall"),
        "pile": _V((0.5, 0.4, 0.15), "pile of clothes", "on_surface", ("small",)),
    }, ("fabric",), ("white", "blue", "black", "grey", "red", "green", "pink", "beige")),
    "rug": _K("other", _rug, {
        "rect": _V((2.0, 3.0, 0.01), "rug", "free", ("large",)),
        "round": _V((1.6, 1.6, 0.01), "round rug", "free", ("round",)),
        "runner": _V((0.8, 2.5, 0.01), "runner rug", "free", ("long",)),
    }, ("carpet", "fabric"), _UPHOLSTERY, landmark="rug", round_variants=("round",)),
    "shelf": _K("other", _kind_builder("shelf"), {
        "open": _V((0.9, 0.34, 1.45), "shelf", "wall"),
    }, ("wood", "metal", "glass"), _WOODS + ("silver",), landmark="shelf"),
    "bookshelf": _K("other", _kind_builder("bookshelf"), {
        "standard": _V((0.9, 0.3, 1.8), "bookshelf", "wall", ("tall",)),
    }, ("wood",), _WOODS, landmark="bookshelf"),
    "floor_lamp": _K("other", _floor_lamp, {
        "standard": _V((0.5, 0.5, 1.8), "floor lamp", "corner", ("tall",)),
        "tripod": _V((0.55, 0.55, 1.6), "floor lamp", "corner", ("tall",)),
    }, ("fabric", "metal"), ("white", "beige", "black", "gold", "grey"), landmark="floor lamp",
        round_variants=("standard", "tripod")),
    "mirror": _K("other", _mirror, {
        "rect": _V((0.6, 0.02, 0.8), "mirror", "wall_hung"),
        "round": _V((0.7, 0.02, 0.7), "round mirror", "wall_hung", ("round",)),
    }, ("wood", "metal"), ("gold", "silver", "black", "white", "brown"), landmark="mirror",
        round_variants=("round",)),
    "railing": _K("other", _railing, {
        "balusters": _V((2.0, 0.05, 0.95), "railing", "free"),
    }, ("wood", "metal", "glass"), ("black", "white", "brown", "silver"), landmark="railing"),
    "staircase": _K("free_space", _staircase, {
        "straight": _V((1.0, 2.16, 1.44), "staircase", "wall"),
    }, ("wood", "stone", "carpet", "marble", "tile"), ("brown", "white", "grey", "beige", "black"),
        landmark="staircase"),
    "piano": _K("other", _piano, {
        "upright": _V((1.5, 0.6, 1.25), "piano", "wall"),
    }, ("wood",), ("black", "brown", "white"), landmark="piano"),
    "vase": _K("other", _vase, {
        "bulb": _V((0.2, 0.2, 0.4), "vase", "on_surface", ("small",)),
        "cylinder": _V((0.16, 0.16, 0.35), "vase", "on_surface", ("small",)),
    }, ("ceramic", "glass", "metal"), ("white", "blue", "red", "green", "black", "gold", "yellow"),
        landmark="vase", round_variants=("bulb", "cylinder")),
    "curtain": _K("other", _curtain, {
        "panel": _V((1.2, 0.08, 2.2), "curtain", "wall_hung", ("long",)),
    }, ("fabric",), ("white", "beige", "grey", "blue", "red", "green", "purple", "yellow"), landmark="curtain"),
    "door": _K("door", _door, {
        "panel": _V((0.9, 0.14, 2.1), "door", "wall"),
        "glass": _V((0.9, 0.14, 2.1), "glass door", "wall"),
        "double": _V((1.5, 0.14, 2.1), "double door", "wall", ("double", "large")),
    }, ("wood", "glass", "metal"), _WOODS + ("red", "blue", "green")),
}

KINDS: tuple[str, ...] = tuple(_SPECS)


def variants(kind: str) -> tuple[str, ...]:
    return tuple(_spec(kind).variants)


def _spec(kind: str) -> _K:
    try:
        return _SPECS[kind]
    except KeyError:
        raise ValueError(f"unknown furniture kind {kind!r}; expected one of: {', '.join(KINDS)}") from None


def typical_size(kind: str, variant: str) -> tuple[float, float, float]:
    return _variant(kind, variant).size


def _variant(kind: str, variant: str) -> _V:
    spec = _spec(kind)
    try:
        return spec.variants[variant]
    except KeyError:
        raise ValueError(
            f"unknown variant {variant!r} of {kind!r}; expected one of: {', '.join(spec.variants)}") from None


def _shape_words(kind, variant, base: tuple[str, ...], W, D, H) -> tuple[str, ...]:
    words = set(base)
    if kind == "table" and variant == "dining_rect":
        words.discard("long")
        if W > 1.8:
            words.add("long")
    if kind == "counter" and variant == "straight":
        words.discard("long")
        if W > 2.0:
            words.add("long")
    if kind == "railing" and W > 3.0:
        words.add("long")
    if kind == "sofa" and variant == "straight" and W > 2.5:
        words.add("large")
    if kind == "plant" and variant == "potted":
        words.discard("tall")
        words.discard("small")
        if H > 1.1:
            words.add("tall")
        elif H < 0.85:
            words.add("small")
    if kind == "rug" and variant == "rect":
        words.discard("large")
        words.discard("small")
        if W * D >= 4.5:
            words.add("large")
        elif W * D < 2.0:
            words.add("small")
    return tuple(w for w in SIZE_SHAPE_WORDS if w in words)


def _fit(parts: list[Part], size, z_target: float | None) -> None:
    """Scale/translate parts so their bounds are exactly `size`, centred in x/y.

    z_target: the wanted z-min (None keeps the builder's own, used by wall-hung items)."""
    lo, hi = _bounds(parts)
    ext = hi - lo
    s = np.asarray(size, float) / np.where(ext > 1e-9, ext, 1.0)
    zmin = lo[2] if z_target is None else z_target
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    for p in parts:
        v = (p.mesh.vertices - centre) * s + np.array([0.0, 0.0, zmin])
        p.mesh.vertices = v
        _finish(p.mesh)


def build(kind: str, rng: np.random.Generator, variant: str | None = None,
          size: tuple[float, float, float] | None = None) -> Prototype:
    """Build one prototype.

    variant None -> chosen with rng; size None -> the variant's typical size with +-8 % rng
    jitter per axis (round variants keep W == D; potted plants draw their height in 0.7-1.5 m);
    an explicit size overrides (counters, railings, rugs, staircases whose length the room
    decides).  Unknown kind/variant -> ValueError listing the valid ones.
    """
    spec = _spec(kind)
    if variant is None:
        names = tuple(spec.variants)
        variant = names[int(rng.integers(len(names)))]
    v = _variant(kind, variant)
    if size is None:
        j = rng.uniform(0.92, 1.08, size=3)
        if variant in spec.round_variants:
            j[2 if v.placement == "wall_hung" else 1] = j[0]  # round mirrors are round in x-z
        W, D, H = (float(a * b) for a, b in zip(v.size, j))
        if kind == "plant" and variant == "potted":
            H = float(rng.uniform(0.7, 1.5))
    else:
        W, D, H = (float(x) for x in size)
        if min(W, D, H) <= 0:
            raise ValueError(f"size must be positive, got {size!r}")
    parts = spec.builder(variant, W, D, H, rng)
    if v.placement == "wall_hung":
        _fit(parts, (W, D, H), None)
        anchor, z = MOUNTING[(kind, variant)]
        lo, hi = _bounds(parts)
        if anchor == "centre":
            dz = z - (lo[2] + hi[2]) / 2
        elif anchor == "rail":
            dz = z + _RAIL_R - hi[2]
        else:
            dz = z - lo[2]
        for p in parts:
            p.mesh.apply_translation((0.0, 0.0, dz))
    else:
        _fit(parts, (W, D, H), 0.0)
    lo, hi = _bounds(parts)
    ext = hi - lo
    return Prototype(
        kind=kind, variant=variant, category=spec.category, fine_name=v.fine_name,
        size=(float(ext[0]), float(ext[1]), float(ext[2])), parts=parts,
        shape_words=_shape_words(kind, variant, v.words, W, D, H), placement=v.placement,
        materials=spec.materials, colours=spec.colours, landmark=spec.landmark, mount_z=float(lo[2]),
    )


def _self_check() -> None:  # cheap import-time sanity of the tables
    for kind, spec in _SPECS.items():
        assert spec.category in CLASSES, kind
        assert spec.landmark is None or LANDMARKS[spec.landmark] == spec.category, kind
        assert all(m in TEXTURE_KINDS for m in spec.materials), kind
        assert all(c in COLOURS for c in spec.colours), kind
        for name, v in spec.variants.items():
            assert v.placement in PLACEMENTS, (kind, name)
            assert all(w in SIZE_SHAPE_WORDS for w in v.words), (kind, name)
            assert (v.placement == "wall_hung") == ((kind, name) in MOUNTING), (kind, name)


_self_check()
