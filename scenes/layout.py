"""Floor plans: rooms as rectangles tiling a house, doors between them, windows outside.

A house is a rectangle split into a public band (living, kitchen, dining), an optional
hallway strip and a private band (bedrooms, bathrooms, office, closet, laundry); each band is
tiled by a squarified treemap so rooms keep sensible proportions. Adjacency comes from shared
wall segments; doors follow a spanning tree over that graph (hallway and living room as hubs,
closets and en-suite bathrooms off bedrooms) plus a few extra loops, and kitchen-living is
often open plan. Everything is drawn from one numpy Generator so a seed fixes the plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PUBLIC = ("living room", "kitchen", "dining room")
# (min, max) floor area in m^2 per room type (typical areas: docs/design.md "Reference points";
# trimmed so 12-room houses stay < 250 m^2).
AREAS = {
    "living room": (24.0, 36.0), "kitchen": (12.0, 20.0), "dining room": (11.0, 18.0),
    "bedroom": (12.0, 24.0), "bathroom": (5.0, 9.0), "hallway": (6.0, 12.0),
    "office": (8.0, 13.0), "closet": (3.5, 5.5), "laundry": (4.0, 7.0),
}
MIN_WIDTH = {"bathroom": 1.8, "hallway": 1.2, "closet": 1.2, "laundry": 1.8}
EXTRA_ROOMS = {  # type: (weight, max count) for rooms beyond the four must-haves
    "bedroom": (0.30, 4), "bathroom": (0.12, 2), "dining room": (0.12, 1), "office": (0.12, 1),
    "closet": (0.14, 2), "laundry": (0.10, 1), "hallway": (0.05, 1),
}
WALL_T = 0.1
DOOR_H = 2.1


@dataclass
class Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def w(self) -> float:
        return self.x1 - self.x0

    @property
    def h(self) -> float:
        return self.y1 - self.y0

    @property
    def area(self) -> float:
        return self.w * self.h

    @property
    def centre(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)


@dataclass
class Opening:
    """A gap in a wall: a door (with a leaf), an open-plan opening, or a window."""
    kind: str                 # "door" | "opening" | "window"
    boundary: int             # index into FloorPlan.boundaries
    centre: tuple[float, float]
    width: float
    z0: float                 # bottom of the gap (0 for doors, sill for windows)
    z1: float                 # top of the gap
    rooms: tuple[int, int]    # the two rooms (-1 = outside)


@dataclass
class Boundary:
    """A maximal straight wall segment between two rooms (or a room and the outside)."""
    axis: str                 # "x": the wall runs along x at y = c; "y": along y at x = c
    c: float
    lo: float
    hi: float
    rooms: tuple[int, int]

    @property
    def length(self) -> float:
        return self.hi - self.lo

    def point(self, t: float) -> tuple[float, float]:
        return (t, self.c) if self.axis == "x" else (self.c, t)


@dataclass
class FloorPlan:
    rooms: list[tuple[str, Rect]]
    boundaries: list[Boundary]
    openings: list[Opening] = field(default_factory=list)
    ceiling: float = 2.6

    def neighbours(self, room: int) -> list[int]:
        out = set()
        for b in self.boundaries:
            if room in b.rooms and -1 not in b.rooms and b.length >= 1.2:
                out.add(b.rooms[0] if b.rooms[1] == room else b.rooms[1])
        return sorted(out)

    def doors_of(self, room: int) -> list[Opening]:
        return [o for o in self.openings if o.kind != "window" and room in o.rooms]


def _room_types(rng: np.random.Generator, n: int) -> list[str]:
    types = ["living room", "kitchen", "bedroom", "bathroom"]
    if n >= 6:
        types.append("hallway")
    while len(types) < n:
        names = [t for t, (_, cap) in EXTRA_ROOMS.items() if types.count(t) < cap]
        w = np.array([EXTRA_ROOMS[t][0] for t in names])
        types.append(names[int(rng.choice(len(names), p=w / w.sum()))])
    return types


def _squarify(areas: list[float], rect: Rect) -> list[Rect]:
    """Squarified treemap (Bruls et al.): rows of rectangles whose worst aspect ratio is smallest."""
    out: list[Rect] = []
    areas = list(areas)
    r = Rect(rect.x0, rect.y0, rect.x1, rect.y1)
    scale = r.area / sum(areas)
    areas = [a * scale for a in areas]

    def worst(row: list[float], side: float) -> float:
        s = sum(row)
        return max(max(side * side * a / (s * s), (s * s) / (side * side * a)) for a in row)

    while areas:
        side = min(r.w, r.h)
        row = [areas.pop(0)]
        while areas and worst(row + [areas[0]], side) <= worst(row, side):
            row.append(areas.pop(0))
        s = sum(row)
        if r.w >= r.h:  # lay the row as a column on the left
            dx = s / r.h if r.h > 0 else 0
            y = r.y0
            for a in row:
                dy = a / dx
                out.append(Rect(r.x0, y, r.x0 + dx, y + dy))
                y += dy
            r = Rect(r.x0 + dx, r.y0, r.x1, r.y1)
        else:
            dy = s / r.w if r.w > 0 else 0
            x = r.x0
            for a in row:
                dx = a / dy
                out.append(Rect(x, r.y0, x + dx, r.y0 + dy))
                x += dx
            r = Rect(r.x0, r.y0 + dy, r.x1, r.y1)
    return out


def _snap(v: float, q: float = 0.05) -> float:
    return round(round(v / q) * q, 4)


def _tile(rng: np.random.Generator, types: list[str]) -> list[tuple[str, Rect]] | None:
    """Tile a rectangle with the rooms; None when a room comes out badly shaped (caller retries)."""
    areas = {i: float(rng.uniform(*AREAS[t])) for i, t in enumerate(types)}
    hall = [i for i, t in enumerate(types) if t == "hallway"]
    rest = [i for i in range(len(types)) if i not in hall]
    total = sum(areas[i] for i in rest)
    length = float(np.sqrt(total * rng.uniform(1.1, 1.7)))
    if not hall:
        bands = [(rest, 0.0, total / length)]
    else:
        # Public rooms on one side of the hallway; private rooms fill the other side and spill
        # over to balance the two bands' depths.
        top = [i for i in rest if types[i] in PUBLIC]
        bottom = [i for i in rest if types[i] not in PUBLIC]
        for i in list(rng.permutation(bottom)):
            if sum(areas[k] for k in top) + areas[i] / 2 < total / 2 and types[i] != "bedroom":
                top.append(int(i))
                bottom.remove(int(i))
        hw = float(rng.uniform(1.3, 1.7))
        areas[hall[0]] = hw * length
        d_top = sum(areas[k] for k in top) / length
        d_bot = sum(areas[k] for k in bottom) / length
        bands = [(top, 0.0, d_top), (hall, d_top, d_top + hw), (bottom, d_top + hw, d_top + hw + d_bot)]
    rooms: list[tuple[str, Rect]] = []
    flip_x, flip_y = rng.random() < 0.5, rng.random() < 0.5
    width = max(b1 for _, _, b1 in bands)
    for members, b0, b1 in bands:
        order = sorted(members, key=lambda i: (-areas[i], i))
        for i, r in zip(order, _squarify([areas[i] for i in order], Rect(0.0, b0, length, b1))):
            x0, x1 = (length - r.x1, length - r.x0) if flip_x else (r.x0, r.x1)
            y0, y1 = (width - r.y1, width - r.y0) if flip_y else (r.y0, r.y1)
            rooms.append((types[i], Rect(_snap(x0), _snap(y0), _snap(x1), _snap(y1))))
    for t, r in rooms:
        short = min(r.w, r.h)
        if short < MIN_WIDTH.get(t, 2.4) or max(r.w, r.h) / max(short, 1e-6) > (14 if t == "hallway" else 3.0):
            return None
    return rooms


def _boundaries(rooms: list[tuple[str, Rect]]) -> list[Boundary]:
    """Split every room edge where neighbours change; one Boundary per (segment, room pair)."""
    segs: list[Boundary] = []
    eps = 1e-6
    for i, (_, r) in enumerate(rooms):
        for axis, c, lo, hi, side in (("x", r.y0, r.x0, r.x1, -1), ("x", r.y1, r.x0, r.x1, 1),
                                      ("y", r.x0, r.y0, r.y1, -1), ("y", r.x1, r.y0, r.y1, 1)):
            cuts = {lo, hi}
            others = []
            for j, (_, q) in enumerate(rooms):
                if j == i:
                    continue
                if axis == "x":
                    touch = abs((q.y0 if side > 0 else q.y1) - c) < eps
                    a, b = max(lo, q.x0), min(hi, q.x1)
                else:
                    touch = abs((q.x0 if side > 0 else q.x1) - c) < eps
                    a, b = max(lo, q.y0), min(hi, q.y1)
                if touch and b - a > eps:
                    others.append((a, b, j))
                    cuts.update((a, b))
            pts = sorted(cuts)
            for a, b in zip(pts[:-1], pts[1:]):
                if b - a < eps:
                    continue
                m = (a + b) / 2
                j = next((k for (p, q, k) in others if p - eps <= m <= q + eps), -1)
                pair = (min(i, j), max(i, j)) if j >= 0 else (i, -1)
                if j >= 0 and i > j:
                    continue  # the lower index already emitted this shared segment
                segs.append(Boundary(axis, round(c, 4), round(a, 4), round(b, 4), pair))
    # Merge collinear touching pieces with the same rooms (room edges split by far-away cuts).
    segs.sort(key=lambda s: (s.axis, s.c, s.rooms, s.lo))
    merged: list[Boundary] = []
    for s in segs:
        m = merged[-1] if merged else None
        if m and m.axis == s.axis and m.c == s.c and m.rooms == s.rooms and abs(m.hi - s.lo) < eps:
            m.hi = s.hi
        else:
            merged.append(Boundary(s.axis, s.c, s.lo, s.hi, s.rooms))
    return merged


def _door_on(rng: np.random.Generator, b: Boundary, bi: int, kind: str) -> Opening | None:
    if kind == "opening":
        width = min(b.length - 0.5, float(rng.uniform(1.8, 3.2)))
        if width < 1.4:
            kind = "door"
    if kind == "door":
        width = 0.9 if rng.random() < 0.85 else 1.5
        if b.length < width + 0.7:
            width = 0.8
    margin = 0.3 + width / 2
    if b.length < 2 * margin:
        return None
    t = float(rng.uniform(b.lo + margin, b.hi - margin))
    return Opening(kind, bi, b.point(_snap(t)), round(width, 3), 0.0, DOOR_H, b.rooms)


def _connect(rng: np.random.Generator, plan: FloorPlan) -> None:
    types = [t for t, _ in plan.rooms]
    n = len(types)

    def pair_boundary(i: int, j: int) -> int | None:
        best = None
        for bi, b in enumerate(plan.boundaries):
            if set(b.rooms) == {i, j} and (best is None or b.length > plan.boundaries[best].length):
                best = bi
        return best

    def priority(i: int, j: int) -> float:
        a, b = sorted((types[i], types[j]))
        hubs = ("hallway", "living room")
        if types[i] == "closet" or types[j] == "closet":
            other = types[j] if types[i] == "closet" else types[i]
            return 0.0 if other in ("bedroom", "hallway") else 9.0
        if "bathroom" in (a, b):
            other = b if a == "bathroom" else a
            return 0.5 if other == "hallway" else (1.5 if other == "bedroom" else 6.0)
        if {a, b} <= set(PUBLIC):
            return 0.2
        if types[i] in hubs or types[j] in hubs:
            return 1.0
        return 4.0

    edges = []
    for i in range(n):
        for j in plan.neighbours(i):
            if i < j and pair_boundary(i, j) is not None:
                edges.append((priority(i, j) + float(rng.uniform(0, 0.3)), i, j))
    edges.sort()
    parent = list(range(n))

    def find(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    chosen, extra = [], []
    for w, i, j in edges:
        if find(i) != find(j):
            parent[find(i)] = find(j)
            chosen.append((i, j))
        elif w < 1.2 and "closet" not in (types[i], types[j]) and "bathroom" not in (types[i], types[j]):
            extra.append((i, j))
    for e in extra:
        if rng.random() < 0.35:
            chosen.append(e)
    for i, j in chosen:
        bi = pair_boundary(i, j)
        open_plan = {types[i], types[j]} <= set(PUBLIC) and rng.random() < 0.6
        if types[i] == "hallway" and types[j] in PUBLIC or types[j] == "hallway" and types[i] in PUBLIC:
            open_plan = rng.random() < 0.3
        o = _door_on(rng, plan.boundaries[bi], bi, "opening" if open_plan else "door")
        if o is not None:
            plan.openings.append(o)


def _windows(rng: np.random.Generator, plan: FloorPlan) -> None:
    for bi, b in enumerate(plan.boundaries):
        if -1 not in b.rooms or b.length < 1.8:
            continue
        t = plan.rooms[b.rooms[0]][0]
        if t == "closet" or (t == "hallway" and rng.random() < 0.6):
            continue
        n = 1 if b.length < 4.5 else 2
        for k in range(n):
            lo = b.lo + k * b.length / n
            hi = lo + b.length / n
            width = float(min(rng.uniform(0.8, 1.6), hi - lo - 0.6))
            if width < 0.6:
                continue
            a, b_ = lo + 0.3 + width / 2, hi - 0.3 - width / 2
            c = _snap(float(rng.uniform(a, max(a, b_))))
            plan.openings.append(Opening("window", bi, b.point(c), round(width, 3), 0.9, 2.1, b.rooms))


def reachable(plan: FloorPlan) -> bool:
    """Whether every room can be reached from room 0 through doors and openings."""
    seen, todo = {0}, [0]
    while todo:
        r = todo.pop()
        for o in plan.doors_of(r):
            for q in o.rooms:
                if q >= 0 and q not in seen:
                    seen.add(q)
                    todo.append(q)
    return len(seen) == len(plan.rooms)


def generate_floorplan(rng: np.random.Generator, min_rooms: int = 4, max_rooms: int = 12,
                       max_tries: int = 200) -> FloorPlan:
    """Sample a floor plan; retries (from the same generator) until rooms are well-shaped and linked."""
    if not 4 <= min_rooms <= max_rooms:
        raise ValueError(f"rooms: need 4 <= min_rooms <= max_rooms, got {min_rooms}..{max_rooms}")
    n = int(rng.integers(min_rooms, max_rooms + 1))
    for _ in range(max_tries):
        types = _room_types(rng, n)
        rooms = _tile(rng, types)
        if rooms is None:
            continue
        plan = FloorPlan(rooms, _boundaries(rooms), ceiling=round(float(rng.uniform(2.5, 3.0)), 2))
        _connect(rng, plan)
        if not reachable(plan):
            continue
        _windows(rng, plan)
        return plan
    raise RuntimeError(f"no valid floor plan with {n} rooms after {max_tries} tries")
