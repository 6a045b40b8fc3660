"""Furnishing rooms: recipes per room type, wall / corner / free placement, groups, attributes.

Placement follows interior-design practice (docs/design.md "Reference points"): wall and
corner objects first, 0.35 m clearance around free-standing ones, door zones kept clear, groups
placed together (dining table with chairs, sofa facing a tv across a coffee table, bed between
nightstands, desk and chair). After each room is furnished a coarse occupancy check makes sure every doorway of the
room can still reach every other one; optional objects are dropped until it can.
Same-category pairs that differ only by colour / material are placed on purpose: they are what
makes an instruction need an attribute ("the red leather armchair", not "the armchair").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import trimesh
from scipy import ndimage
from shapely.geometry import Polygon, box as sbox
from shapely.ops import unary_union

from scenes import furniture
from scenes.categories import COLOURS, MATERIAL_WORDS
from scenes.house import HouseObject
from scenes.layout import WALL_T, FloorPlan, Rect

CLEARANCE = 0.35        # around free-standing objects
WALL_FRONT_CLEAR = 0.5  # in front of wall objects
DOOR_ZONE = 1.0         # kept clear in front of a doorway, both sides
COLOUR_ORDER = tuple(COLOURS)
ACCENTS = (("wood", "brown"), ("metal", "silver"), ("metal", "black"), ("paint", "black"),
           ("paint", "white"), ("wood", "black"))
FABRIC_COLOURS = ("white", "beige", "grey", "blue", "red", "green", "brown", "yellow", "purple", "pink")
FIXED_SLOTS = {"metal": ("metal", "silver"), "glass": ("glass", "white"), "ceramic": ("ceramic", "white"),
               "wood": ("wood", "brown"), "foliage": ("foliage", "green"), "soil": ("soil", "brown"),
               "screen": ("plastic", "black"), "mirror": ("metal", "silver")}


# Narrower body materials for variants where the kind's list would read oddly ("metal armchair").
PLAUSIBLE = {("chair", "armchair"): ("leather", "fabric", "wicker"),
             ("chair", "office"): ("fabric", "leather"),
             ("bed", "double"): ("wood", "fabric", "leather"),
             ("bench", "solid"): ("wood", "stone")}


@dataclass
class Placed:
    obj: HouseObject
    proto: furniture.Prototype
    poly: Polygon | None        # floor footprint (None for wall-hung / on-surface items)
    optional: bool
    parent: int | None = None   # index of the host in RoomFurnisher.placed
    children: list[int] = field(default_factory=list)


def colour_weights(colours: tuple[str, ...]) -> np.ndarray:
    """R2R frequency order: earlier colour words are more common."""
    w = np.array([1.0 / (COLOUR_ORDER.index(c) + 2) if c in COLOUR_ORDER else 0.05 for c in colours])
    return w / w.sum()


class Dresser:
    """Picks attributes and slot materials; `material_id(kind, colour)` registers a material."""

    def __init__(self, rng: np.random.Generator, material_id) -> None:
        self.rng = rng
        self.material_id = material_id

    def attributes(self, proto: furniture.Prototype, avoid: tuple[str, str] | None = None,
                   differ: str = "any") -> tuple[str, str]:
        """(material kind, colour) for the body; different from `avoid` in colour and/or material."""
        kinds = PLAUSIBLE.get((proto.kind, proto.variant), proto.materials)
        for _ in range(50):
            kind = str(self.rng.choice(kinds))
            fits = tuple(c for c in proto.colours if c in MATERIAL_COLOURS.get(kind, proto.colours)) or proto.colours
            colour = str(self.rng.choice(fits, p=colour_weights(fits)))
            if avoid is None:
                return kind, colour
            same_kind, same_colour = kind == avoid[0], colour == avoid[1]
            if differ == "colour" and same_kind and not same_colour:
                return kind, colour
            if differ == "material" and same_colour and not same_kind:
                return kind, colour
            if differ == "both" and not same_kind and not same_colour:
                return kind, colour
            if differ == "any" and not (same_kind and same_colour):
                return kind, colour
        # Fall back to any difference the prototype allows.
        for kind in proto.materials:
            for colour in proto.colours:
                if (kind, colour) != tuple(avoid):
                    return kind, colour
        raise ValueError(f"{proto.kind}: no two distinct (material, colour) combinations available")

    def dress(self, proto: furniture.Prototype, body: tuple[str, str]) -> tuple[dict, dict[str, int]]:
        kind, colour = body
        accent = ACCENTS[int(self.rng.integers(len(ACCENTS)))]
        if accent == body:
            accent = ("metal", "silver")
        slots: dict[str, int] = {}
        for part in proto.parts:
            s = part.slot
            if s in slots:
                continue
            if s == "body":
                look = body
            elif s == "accent":
                look = accent
            elif s in ("fabric", "cushion"):
                look = ("fabric", str(self.rng.choice(FABRIC_COLOURS)))
            elif s == "canvas":
                look = ("canvas", str(self.rng.choice(COLOUR_ORDER)))
            else:
                look = FIXED_SLOTS[s]
            slots[s] = self.material_id(*look)
        attrs = {"colour": colour, "material": MATERIAL_WORDS.get(kind), "shape": list(proto.shape_words)}
        return attrs, slots


def _transform(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    t = trimesh.transformations.rotation_matrix(yaw, (0, 0, 1))
    t[:3, 3] = (x, y, z)
    return t


class RoomFurnisher:
    """Places prototypes inside one room while keeping doorways and passages open."""

    def __init__(self, rng: np.random.Generator, plan: FloorPlan, room: int, dresser: Dresser) -> None:
        self.rng = rng
        self.plan = plan
        self.room = room
        self.type, r = plan.rooms[room]
        self.rect = Rect(r.x0 + WALL_T / 2, r.y0 + WALL_T / 2, r.x1 - WALL_T / 2, r.y1 - WALL_T / 2)
        self.area = Polygon([(self.rect.x0, self.rect.y0), (self.rect.x1, self.rect.y0),
                             (self.rect.x1, self.rect.y1), (self.rect.x0, self.rect.y1)])
        self.dresser = dresser
        self.placed: list[Placed] = []
        self.door_zones, self.door_points, self.wall_gaps = self._door_zones()

    # -- geometry of the room -------------------------------------------------------------
    def _door_zones(self):
        zones, points, gaps = [], [], []
        for o in self.plan.openings:
            if self.room not in o.rooms:
                continue
            b = self.plan.boundaries[o.boundary]
            t = 0 if b.axis == "x" else 1
            a, e = o.centre[t] - o.width / 2, o.centre[t] + o.width / 2
            c = self.rect.centre[1 - t]
            inward = 1.0 if c > b.c else -1.0
            gaps.append((b.axis, b.c, a, e, o.kind))
            if o.kind == "window":
                continue
            depth = DOOR_ZONE + (o.width if o.kind == "door" else 0.0)
            n0, n1 = sorted((b.c, b.c + inward * depth))
            pad = 0.15
            zone = sbox(a - pad, n0, e + pad, n1) if b.axis == "x" else sbox(n0, a - pad, n1, e + pad)
            zones.append(zone)
            p = (o.centre[0], b.c + inward * 0.35) if b.axis == "x" else (b.c + inward * 0.35, o.centre[1])
            points.append(p)
        return zones, points, gaps

    def _walls(self):
        r = self.rect
        return {"S": ("x", r.y0, r.x0, r.x1, 0.0), "N": ("x", r.y1, r.x0, r.x1, math.pi),
                "W": ("y", r.x0, r.y0, r.y1, -math.pi / 2), "E": ("y", r.x1, r.y0, r.y1, math.pi / 2)}

    def _pose_on_wall(self, side: str, t: float, depth: float, offset: float = 0.0):
        axis, c, _, _, yaw = self._walls()[side]
        inward = {"S": 1, "N": -1, "W": 1, "E": -1}[side]
        n = c + inward * (depth / 2 + offset)
        return ((t, n) if axis == "x" else (n, t)), yaw

    # -- checks ---------------------------------------------------------------------------
    def _footprint(self, proto: furniture.Prototype, x: float, y: float, yaw: float, pad: float = 0.0) -> Polygon:
        w, d = proto.size[0] / 2 + pad, proto.size[1] / 2 + pad
        c, s = math.cos(yaw), math.sin(yaw)
        pts = [(x + c * px - s * py, y + s * px + c * py) for px, py in ((-w, -d), (w, -d), (w, d), (-w, d))]
        return Polygon(pts)

    def _fits(self, proto: furniture.Prototype, x: float, y: float, yaw: float, clearance: float,
              ignore: set[int] = frozenset(), front_clear: float = 0.0) -> bool:
        fp = self._footprint(proto, x, y, yaw)
        if not self.area.buffer(1e-6).contains(fp):
            return False
        if proto.size[2] > 0.03 and any(z.intersects(fp) for z in self.door_zones):
            return False
        if proto.size[2] > 1.0 and self._blocks_window(fp):
            return False
        if front_clear > 0:
            # The strip in front of a wall object must stay clear of other objects.
            front = Polygon(self._strip(proto, x, y, yaw, front_clear))
            if any(p.poly is not None and p.poly.intersects(front) and i not in ignore
                   and p.proto.size[2] > 0.03 for i, p in enumerate(self.placed)):
                return False
        grown = fp.buffer(clearance)
        for i, p in enumerate(self.placed):
            if i in ignore or p.poly is None:
                continue
            if proto.size[2] <= 0.03 or p.proto.size[2] <= 0.03:
                continue  # rugs lie under things
            if p.poly.intersects(grown):
                return False
        return True

    def _strip(self, proto, x, y, yaw, depth):
        w, d = proto.size[0] / 2, proto.size[1] / 2
        c, s = math.cos(yaw), math.sin(yaw)
        return [(x + c * px - s * py, y + s * px + c * py) for px, py in ((-w, d), (w, d), (w, d + depth), (-w, d + depth))]

    def _blocks_window(self, fp: Polygon) -> bool:
        for axis, c, a, e, kind in self.wall_gaps:
            if kind != "window":
                continue
            line = sbox(a, c - 0.3, e, c + 0.3) if axis == "x" else sbox(c - 0.3, a, c + 0.3, e)
            if line.intersects(fp):
                return True
        return False

    # -- adding objects -------------------------------------------------------------------
    def _add(self, proto: furniture.Prototype, x: float, y: float, z: float, yaw: float, optional: bool,
             body: tuple[str, str] | None = None, parent: int | None = None, floor: bool = True) -> int:
        body = body or self.dresser.attributes(proto)
        attrs, slots = self.dresser.dress(proto, body)
        tf = _transform(x, y, z, yaw)
        parts = []
        for part in proto.parts:
            m = part.mesh.copy()
            m.apply_transform(tf)
            parts.append((m, slots[part.slot]))
        obj = HouseObject(id=-1, category=proto.category, fine_name=proto.fine_name, room=self.room,
                          position=(x, y, z), yaw=yaw, size=proto.size, attributes=attrs, kind=proto.kind,
                          variant=proto.variant, landmark=proto.landmark, rooms=(self.room,), parts=parts)
        poly = self._footprint(proto, x, y, yaw) if floor else None
        self.placed.append(Placed(obj, proto, poly, optional, parent))
        idx = len(self.placed) - 1
        if parent is not None:
            self.placed[parent].children.append(idx)
        return idx

    def wall(self, proto: furniture.Prototype, optional: bool = True, sides: str = "NSEW",
             corner: bool = False, tries: int = 40, body=None, offset: float = 0.0) -> int | None:
        walls = self._walls()
        for _ in range(tries):
            side = sides[int(self.rng.integers(len(sides)))]
            axis, c, lo, hi, yaw = walls[side]
            half = proto.size[0] / 2
            if hi - lo < 2 * half + 0.02:
                continue
            if corner:
                t = lo + half + 0.01 if self.rng.random() < 0.5 else hi - half - 0.01
            else:
                t = float(self.rng.uniform(lo + half + 0.01, hi - half - 0.01))
            (x, y), yaw = self._pose_on_wall(side, t, proto.size[1], offset + 0.005)
            if self._fits(proto, x, y, yaw, 0.05, front_clear=WALL_FRONT_CLEAR if proto.size[2] > 0.3 else 0.0):
                return self._add(proto, x, y, 0.0, yaw, optional, body)
        if not optional and (sides != "NSEW" or corner):
            return self.wall(proto, optional, "NSEW", False, tries, body, offset)  # a must-have goes anywhere
        return None

    def free(self, proto: furniture.Prototype, optional: bool = True, tries: int = 40, body=None,
             near: tuple[float, float] | None = None, spread: float = 1.0, yaw: float | None = None,
             clearance: float = CLEARANCE) -> int | None:
        r = self.rect
        for _ in range(tries):
            if near is not None:
                x, y = near[0] + self.rng.normal(0, spread * 0.3), near[1] + self.rng.normal(0, spread * 0.3)
            else:
                x, y = self.rng.uniform(r.x0 + 0.4, r.x1 - 0.4), self.rng.uniform(r.y0 + 0.4, r.y1 - 0.4)
            a = yaw if yaw is not None else float(self.rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2]))
            if self._fits(proto, float(x), float(y), a, clearance):
                return self._add(proto, float(x), float(y), 0.0, a, optional, body)
        return None

    def hung(self, proto: furniture.Prototype, optional: bool = True, tries: int = 30, body=None,
             above: int | None = None) -> int | None:
        """A wall-hung item (picture, mirror, towel, wall tv): must not cover an opening."""
        walls = self._walls()
        for _ in range(tries):
            if above is not None:
                host = self.placed[above].obj
                side = {0.0: "S", math.pi: "N", -math.pi / 2: "W", math.pi / 2: "E"}.get(round(host.yaw, 6), None)
                if side is None:
                    return None
                t = host.position[0] if side in "SN" else host.position[1]
            else:
                side = "NSEW"[int(self.rng.integers(4))]
                axis, c, lo, hi, _ = walls[side]
                half = proto.size[0] / 2
                if hi - lo < 2 * half + 0.3:
                    continue
                t = float(self.rng.uniform(lo + half + 0.15, hi - half - 0.15))
            axis, c, lo, hi, yaw = walls[side]
            half = proto.size[0] / 2
            if any(ax == axis and abs(cc - c) < 0.2 and a - 0.1 < t + half and t - half < e + 0.1
                   for ax, cc, a, e, _ in self.wall_gaps):
                continue
            clash = False
            for p in self.placed:
                if p.poly is None and p.proto.placement == "wall_hung" and round(p.obj.yaw, 6) == round(yaw, 6):
                    pt = p.obj.position[0] if axis == "x" else p.obj.position[1]
                    pc = p.obj.position[1] if axis == "x" else p.obj.position[0]
                    if abs(pc - c) < 0.5 and abs(pt - t) < (p.proto.size[0] + proto.size[0]) / 2 + 0.2:
                        clash = True
            if clash:
                continue
            (x, y), yaw = self._pose_on_wall(side, t, proto.size[1], 0.003)
            return self._add(proto, x, y, 0.0, yaw, optional, body, floor=False)
        return None

    def on(self, host: int | None, proto: furniture.Prototype, optional: bool = True,
           offset: tuple[float, float] = (0.0, 0.0), yaw_offset: float = 0.0, body=None) -> int | None:
        """Put a small object on top of a placed host (tv on stand, vase on table, cushion on sofa)."""
        if host is None:
            return None
        h = self.placed[host].obj
        top = h.position[2] + self.placed[host].proto.size[2]
        if proto.size[0] > h.size[0] + 0.05 or proto.size[1] > h.size[1] + 0.3:
            return None
        c, s = math.cos(h.yaw), math.sin(h.yaw)
        x = h.position[0] + c * offset[0] - s * offset[1]
        y = h.position[1] + s * offset[0] + c * offset[1]
        return self._add(proto, x, y, top, h.yaw + yaw_offset, optional, body, parent=host, floor=False)

    def facing(self, proto: furniture.Prototype, target: tuple[float, float], x: float, y: float,
               optional: bool = True, body=None, ignore: set[int] = frozenset(),
               clearance: float = 0.05) -> int | None:
        yaw = math.atan2(-(target[0] - x), target[1] - y)
        if self._fits(proto, x, y, yaw, clearance, ignore=ignore):
            return self._add(proto, x, y, 0.0, yaw, optional, body)
        return None

    # -- navigability ---------------------------------------------------------------------
    def passable(self, robot_clear: float = 0.2, res: float = 0.1) -> bool:
        """Can every doorway of the room reach every other through the remaining floor?"""
        if len(self.door_points) < 1:
            return True
        r = self.rect
        w, h = int(math.ceil(r.w / res)), int(math.ceil(r.h / res))
        xs = r.x0 + (np.arange(w) + 0.5) * res
        ys = r.y0 + (np.arange(h) + 0.5) * res
        gx, gy = np.meshgrid(xs, ys)
        free = np.ones((h, w), bool)
        free &= (gx > r.x0 + robot_clear) & (gx < r.x1 - robot_clear) & (gy > r.y0 + robot_clear) & (gy < r.y1 - robot_clear)
        blockers = [p.poly.buffer(robot_clear) for p in self.placed if p.poly is not None and p.proto.size[2] > 0.03]
        if blockers:
            import shapely
            u = unary_union(blockers)
            inside = shapely.contains_xy(u, gx.ravel(), gy.ravel()).reshape(h, w)
            free &= ~inside
        for zone in self.door_zones:  # doorways themselves are open by construction
            minx, miny, maxx, maxy = zone.bounds
            m = (gx >= minx) & (gx <= maxx) & (gy >= miny) & (gy <= maxy)
            free |= m & ~(blockers and inside) if blockers else m
        labels, n = ndimage.label(free, structure=np.ones((3, 3)))
        ids = set()
        for px, py in self.door_points:
            j = int(np.clip((px - r.x0) / res, 0, w - 1))
            i = int(np.clip((py - r.y0) / res, 0, h - 1))
            lab = labels[i, j]
            if lab == 0:
                return False
            ids.add(lab)
        if len(ids) != 1:
            return False
        return (labels == ids.pop()).sum() * res * res >= 0.3 * r.w * r.h * 0.5

    def repair(self) -> None:
        """Drop optional floor objects (newest first) until the room is passable."""
        while not self.passable():
            cand = [i for i, p in enumerate(self.placed) if p.optional and p.poly is not None and p.proto.size[2] > 0.03
                    and p.obj is not None]
            if not cand:
                break
            self.remove(cand[-1])

    def remove(self, idx: int) -> None:
        for c in list(self.placed[idx].children):
            self.remove(c)
        self.placed[idx].poly = None
        self.placed[idx].obj = None  # type: ignore[assignment]
        self.placed[idx].children = []

    def objects(self) -> list[HouseObject]:
        return [p.obj for p in self.placed if p.obj is not None]


# ---------------------------------------------------------------------------------------
# Recipes per room type. Each adds must-have objects (optional=False) and optional extras.
# ---------------------------------------------------------------------------------------

def _proto(f: RoomFurnisher, kind: str, variant: str | None = None, size=None) -> furniture.Prototype:
    return furniture.build(kind, f.rng, variant=variant, size=size)


def _maybe(f: RoomFurnisher, p: float) -> bool:
    return bool(f.rng.random() < p)


def curtains(f: RoomFurnisher, p: float) -> None:
    """Curtains hang either side of a window, against the wall."""
    for axis, c, a, e, kind in f.wall_gaps:
        if kind != "window" or not _maybe(f, p):
            continue
        side = {("x", f.rect.y0): "S", ("x", f.rect.y1): "N", ("y", f.rect.x0): "W", ("y", f.rect.x1): "E"}
        key = next((v for (ax, cc), v in side.items() if ax == axis and abs(cc - c) < 0.1), None)
        if key is None:
            continue
        proto = _proto(f, "curtain")
        w = proto.size[0]
        for t in (a - w / 2 - 0.02, e + w / 2 + 0.02):
            (x, y), yaw = f._pose_on_wall(key, t, proto.size[1], 0.005)
            if f._fits(proto, x, y, yaw, 0.0):
                f._add(proto, x, y, 0.0, yaw, True)


def staircase(f: RoomFurnisher, sides: str = "NSEW") -> None:
    stairs = f.wall(_proto(f, "staircase"), sides=sides)
    if stairs is None:
        return
    o = f.placed[stairs].obj
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    # The railing runs along the stairs' open side (the run is the stairs' local y axis).
    rail = _proto(f, "railing", size=(o.size[1], 0.05, 0.95))
    for side in (1.0, -1.0):
        lx = side * (o.size[0] / 2 + 0.04)
        x, y = o.position[0] + c * lx, o.position[1] + s * lx
        if f._fits(rail, x, y, o.yaw + math.pi / 2, 0.0, ignore={stairs}):
            f._add(rail, x, y, 0.0, o.yaw + math.pi / 2, True)
            return


def _decor(f: RoomFurnisher, pictures: int = 1, plant: float = 0.5, lamp: float = 0.0, rug: float = 0.0,
           mirror: float = 0.0, shelf: float = 0.0) -> None:
    for _ in range(pictures):
        f.hung(_proto(f, "picture"))
    if _maybe(f, plant):
        f.wall(_proto(f, "plant"), corner=True)
    if _maybe(f, lamp):
        f.wall(_proto(f, "floor_lamp"), corner=True)
    if _maybe(f, mirror):
        f.hung(_proto(f, "mirror"))
    if _maybe(f, shelf):
        f.wall(_proto(f, "shelf" if _maybe(f, 0.5) else "bookshelf"))


def living(f: RoomFurnisher) -> None:
    sofa = f.wall(_proto(f, "sofa"), optional=False)
    if sofa is not None:
        s = f.placed[sofa].obj
        fx, fy = -math.sin(s.yaw), math.cos(s.yaw)
        d = s.size[1] / 2
        # Rug and coffee table in front of the sofa, the tv on the opposite side 2-3 m away.
        if _maybe(f, 0.7):
            rug = _proto(f, "rug", size=(min(2.0, f.rect.w - 1.0), min(1.6, f.rect.h - 1.0), 0.01))
            f.facing(rug, (s.position[0], s.position[1]), s.position[0] + fx * (d + 0.9), s.position[1] + fy * (d + 0.9))
        table = _proto(f, "table", "coffee" if _maybe(f, 0.6) else "coffee_round")
        ct = f.facing(table, (s.position[0], s.position[1]), s.position[0] + fx * (d + 0.45 + table.size[1] / 2),
                      s.position[1] + fy * (d + 0.45 + table.size[1] / 2), ignore={sofa})
        if ct is not None and _maybe(f, 0.4):
            f.on(ct, _proto(f, "vase"))
        for k in range(int(f.rng.integers(1, 4))):
            f.on(sofa, _proto(f, "cushion"), offset=(-0.6 + 0.6 * k, 0.0))
        opposite = {0.0: "N", math.pi: "S", -math.pi / 2: "E", math.pi / 2: "W"}.get(round(s.yaw, 6), "N")
        stand = f.wall(_proto(f, "tv_stand"), sides=opposite)
        if stand is not None:
            f.on(stand, _proto(f, "tv_monitor", "tv"))
        else:
            f.hung(_proto(f, "tv_monitor", "wall_tv"))
        if s.variant != "l_shaped":
            f.hung(_proto(f, "picture"), above=sofa)
    if _maybe(f, 0.6):
        f.wall(_proto(f, "chair", "armchair"), corner=_maybe(f, 0.5))
    if _maybe(f, 0.35):
        f.wall(_proto(f, "fireplace"))
    if _maybe(f, 0.25):
        f.wall(_proto(f, "piano"))
    if _maybe(f, 0.15):
        f.wall(_proto(f, "treadmill" if _maybe(f, 0.5) else "exercise_bike"))
    if _maybe(f, 0.3):
        f.wall(_proto(f, "bench" if _maybe(f, 0.3) else "ottoman"))
    if _maybe(f, 0.35):
        staircase(f)
    curtains(f, 0.5)
    _decor(f, pictures=1, plant=0.8, lamp=0.6, shelf=0.4)


def dining(f: RoomFurnisher, table_optional: bool = False) -> None:
    r = f.rect
    variant = "dining_round" if _maybe(f, 0.4) else "dining_rect"
    table = _proto(f, "table", variant)
    t = f.free(table, optional=table_optional, near=r.centre, spread=0.8, clearance=0.9)
    if t is not None:
        o = f.placed[t].obj
        chair = _proto(f, "chair", "dining")
        body = f.dresser.attributes(chair)
        w, d = o.size[0] / 2, o.size[1] / 2
        gap = chair.size[1] / 2 + 0.05
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        spots = [(-w * 0.5, d + gap), (w * 0.5, d + gap), (-w * 0.5, -d - gap), (w * 0.5, -d - gap),
                 (w + gap, 0.0), (-w - gap, 0.0)]
        if variant == "dining_round":
            rr = w + gap
            spots = [(rr * math.cos(a), rr * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 5)[:-1]]
        for lx, ly in spots[: int(f.rng.integers(4, len(spots) + 1))]:
            x, y = o.position[0] + c * lx - s * ly, o.position[1] + s * lx + c * ly
            f.facing(chair, (o.position[0], o.position[1]), x, y, body=body, ignore={t})
        if _maybe(f, 0.4):
            f.on(t, _proto(f, "vase"))
    if _maybe(f, 0.5):
        f.wall(_proto(f, "kitchen_cabinet", "pantry") if _maybe(f, 0.3) else _proto(f, "dresser"))
    _decor(f, pictures=1, plant=0.6)


def kitchen(f: RoomFurnisher) -> None:
    r = f.rect
    long_side = "SN"[int(f.rng.integers(2))] if r.w >= r.h else "WE"[int(f.rng.integers(2))]
    span = (r.w if long_side in "SN" else r.h) - 1.0
    run = max(1.2, min(3.6, span - 1.7))
    variant = "l_shaped" if _maybe(f, 0.35) and min(r.w, r.h) > 3.0 else "straight"
    size = None if variant == "l_shaped" else (round(run, 2), 0.62, 0.92)
    if f.wall(_proto(f, "counter", variant, size=size), optional=False, sides=long_side, corner=variant == "l_shaped") is None:
        f.wall(_proto(f, "counter", "straight", size=(1.2, 0.62, 0.92)), optional=False)
    f.wall(_proto(f, "stove"), optional=False, sides=long_side)
    f.wall(_proto(f, "refrigerator"), optional=False, corner=True)
    if min(r.w, r.h) > 3.6 and _maybe(f, 0.6):
        isl = f.free(_proto(f, "counter", "island"), near=r.centre, spread=0.5, clearance=0.9)
        if isl is not None:
            o = f.placed[isl].obj
            stool = _proto(f, "stool", "bar")
            body = f.dresser.attributes(stool)
            c, s = math.cos(o.yaw), math.sin(o.yaw)
            for lx in (-0.5, 0.0, 0.5)[: int(f.rng.integers(2, 4))]:
                ly = o.size[1] / 2 + 0.3
                x, y = o.position[0] + c * lx - s * ly, o.position[1] + s * lx + c * ly
                f.facing(stool, (o.position[0], o.position[1]), x, y, body=body, ignore={isl})
    elif min(r.w, r.h) > 3.2 and _maybe(f, 0.5):
        dining(f, table_optional=True)
        return
    if _maybe(f, 0.4):
        f.wall(_proto(f, "kitchen_cabinet", "pantry"))
    _decor(f, pictures=0, plant=0.5)


def bedroom(f: RoomFurnisher) -> None:
    r = f.rect
    variant = str(f.rng.choice(["double", "double", "single", "bunk"])) if min(r.w, r.h) > 3.0 else "single"
    bed = f.wall(_proto(f, "bed", variant), optional=False)
    if bed is not None:
        o = f.placed[bed].obj
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        ns = _proto(f, "nightstand")
        body = f.dresser.attributes(ns)
        for side in (-1, 1):
            lx = side * (o.size[0] / 2 + ns.size[0] / 2 + 0.05)
            ly = -o.size[1] / 2 + ns.size[1] / 2
            x, y = o.position[0] + c * lx - s * ly, o.position[1] + s * lx + c * ly
            if f._fits(ns, x, y, o.yaw, 0.02, ignore={bed}):
                f._add(ns, x, y, 0.0, o.yaw, True, body)
        for k in range(int(f.rng.integers(0, 3))):
            f.on(bed, _proto(f, "cushion"), offset=(-0.35 + 0.7 * k, -o.size[1] / 2 + 0.35))
        if _maybe(f, 0.3):
            f.on(bed, _proto(f, "clothes", "pile"), offset=(0.0, 0.3))
        f.hung(_proto(f, "picture"), above=bed)
    f.wall(_proto(f, "dresser" if _maybe(f, 0.6) else "wardrobe"), optional=False)
    if _maybe(f, 0.4):
        f.wall(_proto(f, "wardrobe"))
    if _maybe(f, 0.3):
        f.wall(_proto(f, "clothes", "rack"))
    if _maybe(f, 0.3):
        desk = f.wall(_proto(f, "table", "desk"))
        _desk_chair(f, desk)
    if _maybe(f, 0.4):
        rug = _proto(f, "rug", size=(1.4, 2.0, 0.01))
        f.free(rug, clearance=0.0)
    if _maybe(f, 0.2):
        f.wall(_proto(f, "exercise_bike"))
    curtains(f, 0.4)
    _decor(f, pictures=0, plant=0.4, lamp=0.3, mirror=0.4)


def _desk_chair(f: RoomFurnisher, desk: int | None) -> None:
    if desk is None:
        return
    o = f.placed[desk].obj
    fx, fy = -math.sin(o.yaw), math.cos(o.yaw)
    ch = _proto(f, "chair", "office" if _maybe(f, 0.7) else "dining")
    d = o.size[1] / 2 + ch.size[1] / 2 - 0.1
    f.facing(ch, (o.position[0], o.position[1]), o.position[0] + fx * d, o.position[1] + fy * d, ignore={desk})
    if _maybe(f, 0.7):
        f.on(desk, _proto(f, "tv_monitor", "monitor"), offset=(0.0, -0.1))


def bathroom(f: RoomFurnisher) -> None:
    f.wall(_proto(f, "toilet"), optional=False)
    sink = f.wall(_proto(f, "sink"), optional=False)
    if sink is not None and _maybe(f, 0.7):
        f.hung(_proto(f, "mirror"), above=sink)
    if f.rect.area > 6.5 and _maybe(f, 0.6):
        if f.wall(_proto(f, "bathtub"), corner=True) is None:
            f.wall(_proto(f, "shower"), corner=True)
    else:
        f.wall(_proto(f, "shower"), corner=True)
    f.hung(_proto(f, "towel"))
    if _maybe(f, 0.3):
        f.wall(_proto(f, "stool", "step"))
    _decor(f, pictures=0, plant=0.3)


def hallway(f: RoomFurnisher) -> None:
    r = f.rect
    if max(r.w, r.h) > 5.0 and _maybe(f, 0.6):
        staircase(f, "SN" if r.w > r.h else "WE")
    if _maybe(f, 0.5):
        f.wall(_proto(f, "bench"))
    if _maybe(f, 0.4):
        length = max(r.w, r.h) - 1.5
        if length > 1.5:
            f.free(_proto(f, "rug", size=(0.8, min(3.0, length), 0.01)), clearance=0.0,
                   yaw=0.0 if r.h > r.w else math.pi / 2, near=r.centre, spread=0.3)
    _decor(f, pictures=int(f.rng.integers(1, 3)), plant=0.5, mirror=0.3, shelf=0.3)


def office(f: RoomFurnisher) -> None:
    desk = f.wall(_proto(f, "table", "desk"), optional=False)
    _desk_chair(f, desk)
    f.wall(_proto(f, "bookshelf"))
    if _maybe(f, 0.4):
        f.wall(_proto(f, "treadmill" if _maybe(f, 0.5) else "exercise_bike"))
    if _maybe(f, 0.4):
        f.wall(_proto(f, "chair", "armchair"), corner=True)
    _decor(f, pictures=1, plant=0.6, lamp=0.5)


def closet(f: RoomFurnisher) -> None:
    f.wall(_proto(f, "clothes", "rack"), optional=False)
    if _maybe(f, 0.6):
        f.wall(_proto(f, "shelf"))
    if _maybe(f, 0.5):
        f.wall(_proto(f, "clothes", "pile"))
    if _maybe(f, 0.3):
        f.hung(_proto(f, "mirror"))


def laundry(f: RoomFurnisher) -> None:
    f.wall(_proto(f, "washing_machine"), optional=False)
    if _maybe(f, 0.5):
        f.wall(_proto(f, "washing_machine"))
    f.wall(_proto(f, "counter", "straight", size=(1.2, 0.62, 0.92)))
    if _maybe(f, 0.6):
        f.wall(_proto(f, "clothes", "pile"))
    f.hung(_proto(f, "towel"))
    if _maybe(f, 0.4):
        f.wall(_proto(f, "kitchen_cabinet", "pantry"))


RECIPES = {"living room": living, "dining room": dining, "kitchen": kitchen, "bedroom": bedroom,
           "bathroom": bathroom, "hallway": hallway, "office": office, "closet": closet, "laundry": laundry}

# (kind, variant, room types, weight) whose two instances differ only by colour / material.
# Large, salient objects are favoured: an agent has to see the difference from a few metres.
PAIR_TEMPLATES = (
    ("chair", "armchair", ("living room", "office", "bedroom"), 3.0),
    ("sofa", "straight", ("living room",), 2.0),
    ("sofa", "loveseat", ("living room",), 1.0),
    ("rug", None, ("living room", "bedroom", "dining room", "hallway"), 1.5),
    ("bed", "single", ("bedroom",), 1.0),
    ("dresser", None, ("bedroom",), 1.0),
    ("bench", None, ("hallway", "living room"), 1.0),
    ("stool", "bar", ("kitchen",), 0.7),
    ("chair", "dining", ("dining room", "office", "kitchen"), 0.7),
    ("table", "side", ("living room", "bedroom", "hallway"), 0.4),
    ("plant", None, ("living room", "hallway", "office", "dining room"), 0.4),
)
# Colours that read naturally with a material ("brown wooden", "silver metal", not "silver wooden").
MATERIAL_COLOURS = {
    "wood": ("brown", "white", "black", "beige", "grey", "red"),
    "metal": ("silver", "gold", "black", "white", "grey"),
    "glass": ("white", "black", "blue", "green"),
    "marble": ("white", "black", "grey", "beige", "green"),
    "stone": ("grey", "beige", "white", "black", "brown"),
    "wicker": ("brown", "beige", "white", "black"),
}


def place_pair(rng: np.random.Generator, furnishers: list[RoomFurnisher], plan: FloorPlan) -> tuple[int, int] | None:
    """Place two same-kind objects that differ by colour and/or material, in one or adjacent rooms.

    Returns ((room, index), (room, index)) into the furnishers' placed lists, or None if no fit."""
    w = np.array([t[3] for t in PAIR_TEMPLATES])
    order = rng.choice(len(PAIR_TEMPLATES), size=len(PAIR_TEMPLATES), replace=False, p=w / w.sum())
    for k in order:
        kind, variant, rooms, _ = PAIR_TEMPLATES[int(k)]
        if kind not in furniture.KINDS:
            continue
        cands = [f for f in furnishers if f.type in rooms]
        if not cands:
            continue
        f = cands[int(rng.integers(len(cands)))]
        proto = furniture.build(kind, rng, variant=variant,
                                size=(1.4, 2.0, 0.01) if kind == "rug" else None)
        differ = str(rng.choice(["colour", "material", "both", "any"]))
        if len(set(proto.materials)) < 2 and differ in ("material", "both"):
            differ = "colour"
        body_a = f.dresser.attributes(proto)
        try:
            body_b = f.dresser.attributes(proto, avoid=body_a, differ=differ)
        except ValueError:
            continue
        place = f.free if proto.placement == "free" or kind == "rug" else f.wall
        a = place(proto, body=body_a, optional=False)
        if a is None:
            continue
        linked = sorted({r for o in plan.doors_of(f.room) for r in o.rooms if r >= 0 and r != f.room})
        targets = [f] + [furnishers[j] for j in linked if furnishers[j].type in rooms]
        for g in targets:
            b = (g.free if place == f.free else g.wall)(proto, body=body_b, optional=False)
            if b is not None:
                if not (f.passable() and g.passable()):
                    g.remove(b)
                    continue
                return (f.room, a), (g.room, b)
        f.remove(a)
    return None
