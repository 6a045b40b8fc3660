"""R2R-like navigation instructions generated from a house and a reference path.

The grammar reads everything it says from the scene: which room each stretch of the path lies in,
the doors and openings it crosses (and how many doors it passes on either side before one), the
heading changes at the path nodes, and the objects near the path with their side of the path and
their colour / material / shape attributes. Word choices are weighted so that the aggregate
statistics of many instructions approach those of R2R (see ``suite.language`` and
``suite/data/r2r_language_targets.json``).

Public API
----------
* :class:`Instruction` - text, mentioned object ids, whether an attribute was needed, style.
* :func:`describe` - one instruction for ``(house, path)``; deterministic given the rng.
* :func:`tokenize` - VLN-CE-like tokens (lower-case words, ``. , ; ! ?`` kept as tokens).
* :func:`resample_path` - a polyline turned into an R2R-like node path that keeps its corners.
* :func:`referring_names` - the names the grammar may use for an object.

Three styles: ``"r2r"`` (human-like, about 26 words), ``"envdrop"`` (terse speaker-like
augmentation phrasing, lower case with spaced punctuation) and ``"rxr"`` (fine-grained,
78-120 words, narrates every segment).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from scenes.categories import COLOURS, MATERIAL_WORDS, SIZE_SHAPE_WORDS

__all__ = ["Instruction", "describe", "tokenize", "resample_path", "referring_names", "STYLES",
           "NAME_ALTERNATIVES", "ROOM_WORDS", "SALIENCE", "ambiguity_class"]

STYLES = ("r2r", "envdrop", "rxr")

# Other names a fine name may be referred to by (the fine name itself is always allowed).
NAME_ALTERNATIVES: dict[str, tuple[str, ...]] = {
    "bunk bed": ("bed",), "double bed": ("bed",), "single bed": ("bed",),
    "tall cabinet": ("cabinet",), "dining chair": ("chair",), "office chair": ("chair",),
    "armchair": ("chair",), "kitchen counter": ("counter",), "l-shaped counter": ("counter",),
    "glass door": ("door",), "double door": ("doors",),
    "round rug": ("rug", "carpet"), "rug": ("carpet", "mat"), "runner rug": ("rug", "runner"),
    "potted plant": ("plant",), "small plant": ("plant",),
    "pedestal sink": ("sink",), "vanity sink": ("sink",),
    "l-shaped sofa": ("sofa", "couch"), "sofa": ("couch",), "loveseat": ("sofa", "couch"),
    "bar stool": ("stool",), "step stool": ("stool",),
    "coffee table": ("table",), "round coffee table": ("coffee table", "table"),
    "round dining table": ("dining table", "table"), "dining table": ("table",),
    "walk-in shower": ("shower",), "television": ("tv",), "tv": ("television",),
    "computer monitor": ("monitor", "computer"), "round mirror": ("mirror",),
    "staircase": ("stairs", "steps"), "refrigerator": ("fridge",), "washing machine": ("washer",),
    "floor lamp": ("lamp",), "pile of clothes": ("clothes",), "bookshelf": ("shelf",),
    "nightstand": ("night stand",), "window": ("windows",),
}

# Room type -> (word, weight) choices.
ROOM_WORDS: dict[str, tuple[tuple[str, float], ...]] = {
    "hallway": (("hallway", 0.7), ("hall", 0.2), ("corridor", 0.1)),
    "living room": (("living room", 0.6), ("lounge", 0.2), ("family room", 0.2)),
    "dining room": (("dining room", 0.8), ("dining area", 0.2)),
    "bedroom": (("bedroom", 1.0),),
    "bathroom": (("bathroom", 0.9), ("restroom", 0.1)),
    "kitchen": (("kitchen", 1.0),),
    "office": (("office", 0.7), ("study", 0.3)),
    "closet": (("closet", 1.0),),
    "laundry": (("laundry room", 1.0),),
}

# How readily a speaker picks an object as a landmark, by object kind (then category).
SALIENCE: dict[str, float] = {
    "staircase": 12.0, "table": 4.5, "bed": 1.6, "sofa": 5.0, "fireplace": 4.0, "piano": 2.5,
    "counter": 2.0, "bathtub": 2.5, "sink": 2.0, "refrigerator": 1.2, "stove": 1.0,
    "washing_machine": 1.0, "chair": 3.0, "picture": 0.5, "window": 0.6, "rug": 0.45,
    "plant": 0.8, "tv_monitor": 0.5, "tv_stand": 0.3, "wardrobe": 0.9, "kitchen_cabinet": 0.9,
    "toilet": 0.7, "shower": 1.2, "bench": 0.6, "stool": 0.5, "mirror": 0.6, "floor_lamp": 0.7,
    "shelf": 0.6, "bookshelf": 0.6, "railing": 0.8, "vase": 0.4, "exercise_bike": 0.6,
    "dresser": 0.12, "nightstand": 0.05, "curtain": 0.05, "cushion": 0.01, "towel": 0.02,
    "clothes": 0.02, "door": 0.6,
}
_NO_ATTRIBUTE_RULE = ("door", "structure")
P_FREE_ATTRIBUTE = 0.03        # chance per mention of an attribute nobody needed
NONE_WEIGHT = 0.25              # weight of "no landmark" against the near objects' saliences
AMBIGUOUS_WEIGHT = 0.15         # speakers avoid landmarks that need disambiguation
_COLOUR_WORDS = set(COLOURS)
_MATERIALS = set(MATERIAL_WORDS.values())
_ORDINALS = ("first", "second", "third", "fourth")


@dataclass
class Instruction:
    text: str
    landmarks: list[int]            # object ids mentioned (doors are objects of category 'door')
    attribute_needed: bool          # an attribute disambiguates a same-category neighbour
    style: str
    phrases: list[str] = field(default_factory=list)   # referring phrase used per landmark


# ----------------------------------------------------------------------------------------------
# Tokens and path utilities
# ----------------------------------------------------------------------------------------------

_TOKEN_RE = re.compile(r"[a-z0-9]+|[.,;!?]")


def tokenize(text: str) -> list[str]:
    """Lower-case alphanumeric words plus ``. , ; ! ?`` as tokens; other characters split."""
    return _TOKEN_RE.findall(text.lower())


def resample_path(poly: np.ndarray, n_nodes: int) -> np.ndarray:
    """(n_nodes, 2) nodes along a polyline: its end points, its sharpest corners, then splits.

    Corners are kept (largest heading change first) so turns stay where they are; remaining
    nodes split the longest edges evenly, like R2R viewpoints about 2 m apart.
    """
    poly = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    keep = np.ones(len(poly), bool)
    keep[1:] = np.linalg.norm(np.diff(poly, axis=0), axis=1) > 1e-6
    poly = poly[keep]
    if len(poly) < 2:
        poly = np.stack([poly[0], poly[0] + 1e-3])
    n_nodes = max(2, int(n_nodes))
    idx = [0, len(poly) - 1]
    if len(poly) > 2:
        d = np.diff(poly, axis=0)
        h = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)
        order = np.argsort(-turn, kind="stable") + 1
        idx += [int(i) for i in order[: max(0, n_nodes - 2)]]
    nodes = [poly[i] for i in sorted(set(idx))]
    while len(nodes) < n_nodes:
        lens = [np.linalg.norm(nodes[i + 1] - nodes[i]) for i in range(len(nodes) - 1)]
        i = int(np.argmax(lens))
        nodes.insert(i + 1, 0.5 * (nodes[i] + nodes[i + 1]))
    return np.asarray(nodes)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _points_in_poly(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    x, y = pts[:, 0:1], pts[:, 1:2]
    x0, y0 = poly[:, 0][None], poly[:, 1][None]
    x1, y1 = np.roll(poly[:, 0], -1)[None], np.roll(poly[:, 1], -1)[None]
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = (y0 > y) != (y1 > y)
        xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        hit = cond & (x < xint)
    return (hit.sum(axis=1) % 2) == 1


def _dist_to_poly_edges(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a = poly[None, :, :]
    b = np.roll(poly, -1, axis=0)[None]
    p = pts[:, None, :]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
    q = a + t[..., None] * ab
    return np.linalg.norm(p - q, axis=-1).min(axis=1)


# ----------------------------------------------------------------------------------------------
# House context
# ----------------------------------------------------------------------------------------------

def ambiguity_class(o: dict) -> str:
    """The class two objects must share to be confusable: the category, except that the
    catch-all classes ('other', 'free_space') use the object kind (a rug is not a mirror)."""
    cat = str(o.get("category", ""))
    return str(o.get("kind", cat)) if cat in ("other", "free_space") else cat


class _House:
    """Pre-digested house: room polygons, adjacency, passages, landmark candidates."""

    def __init__(self, house: dict):
        self.rooms = {int(r["id"]): r for r in house.get("rooms", [])}
        self.polys = {i: np.asarray(r["polygon"], dtype=np.float64) for i, r in self.rooms.items()}
        self.adj: dict[int, set[int]] = {i: set() for i in self.rooms}
        self.passages = []
        for d in house.get("doors", []):
            rs = [int(r) for r in d.get("rooms", [])]
            if d.get("kind") in ("door", "opening") and len(rs) == 2 and min(rs) >= 0:
                self.adj.setdefault(rs[0], set()).add(rs[1])
                self.adj.setdefault(rs[1], set()).add(rs[0])
                self.passages.append(d)
        self.objects = {int(o["id"]): o for o in house.get("objects", [])}
        self.cands = []
        for o in house.get("objects", []):
            kind = o.get("kind", "")
            cat = o.get("category", "")
            if cat == "free_space" and kind != "staircase":
                continue
            if cat == "structure" and kind != "window":
                continue
            if "obb" not in o:
                continue
            self.cands.append(o)
        self.by_cat: dict[str, list[dict]] = {}
        for o in self.cands:
            self.by_cat.setdefault(ambiguity_class(o), []).append(o)
        self.door_objs = [o for o in self.cands if o["category"] == "door"]

    def distractors(self, o: dict) -> list[dict]:
        """Same-category objects in o's room or a room adjacent to it (doors/windows excluded)."""
        if o.get("category") in _NO_ATTRIBUTE_RULE:
            return []
        r = int(o.get("room", -1))
        near_rooms = {r} | self.adj.get(r, set())
        return [q for q in self.by_cat.get(ambiguity_class(o), [])
                if q["id"] != o["id"] and int(q.get("room", -1)) in near_rooms]

    def room_of(self, pts: np.ndarray) -> np.ndarray:
        pts = np.atleast_2d(pts)
        out = np.full(len(pts), -1, dtype=int)
        ids = sorted(self.polys)
        if not ids:
            return out
        for i in ids:
            m = (out < 0) & _points_in_poly(pts, self.polys[i])
            out[m] = i
        miss = np.flatnonzero(out < 0)
        if len(miss):
            d = np.stack([_dist_to_poly_edges(pts[miss], self.polys[i]) for i in ids], axis=1)
            out[miss] = np.asarray(ids)[np.argmin(d, axis=1)]
        return out

    def rtype(self, rid: int) -> str:
        r = self.rooms.get(int(rid))
        return str(r.get("type", "room")) if r else "room"


def _footprint(o: dict) -> np.ndarray:
    ob = o["obb"]
    c = np.asarray(ob["centre"][:2], float)
    hx, hy = float(ob["half_extents"][0]), float(ob["half_extents"][1])
    yaw = float(ob.get("yaw", 0.0))
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    loc = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return c + loc @ R.T


def _dist_to_rect(pts: np.ndarray, o: dict) -> np.ndarray:
    ob = o["obb"]
    c = np.asarray(ob["centre"][:2], float)
    hx, hy = float(ob["half_extents"][0]), float(ob["half_extents"][1])
    yaw = float(ob.get("yaw", 0.0))
    d = pts - c
    cs, sn = math.cos(yaw), math.sin(yaw)
    lx = d[:, 0] * cs + d[:, 1] * sn
    ly = -d[:, 0] * sn + d[:, 1] * cs
    ex = np.maximum(np.abs(lx) - hx, 0)
    ey = np.maximum(np.abs(ly) - hy, 0)
    return np.hypot(ex, ey)


# ----------------------------------------------------------------------------------------------
# Path analysis
# ----------------------------------------------------------------------------------------------

@dataclass
class _Cross:
    s: float
    a: int
    b: int
    door: dict | None           # the passage (door / opening) crossed, if one matches
    obj: dict | None            # its door object (None for openings)
    ordinal: int = -1           # index among doors on that side of the approach (0 = first)
    n_side: int = 0             # doors on that side of the approach
    side: str = ""              # "left" / "right" when the path turns into it
    after_turn: bool = False


@dataclass
class _Turn:
    s: float
    angle: float                # signed radians, + = left
    node: int

    @property
    def word(self) -> str:
        a = abs(self.angle)
        if a > math.radians(150):
            return "around"
        return "left" if self.angle > 0 else "right"


@dataclass
class _Near:
    obj: dict
    s: float
    dist: float
    side: str                   # left / right / ahead
    weight: float


class _Path:
    def __init__(self, H: _House, path: np.ndarray, start_heading: float | None):
        p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        keep = np.ones(len(p), bool)
        keep[1:] = np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-6
        p = p[keep]
        if len(p) == 1:
            p = np.stack([p[0], p[0] + np.array([1e-3, 0.0])])
        self.nodes = p
        e = np.diff(p, axis=0)
        self.elen = np.linalg.norm(e, axis=1)
        self.heads = np.arctan2(e[:, 1], e[:, 0])
        self.snode = np.concatenate([[0.0], np.cumsum(self.elen)])
        self.length = float(self.snode[-1])
        # Dense samples every ~0.1 m.
        pts, ss, ei = [], [], []
        for k in range(len(e)):
            n = max(1, int(math.ceil(self.elen[k] / 0.1)))
            t = np.arange(n) / n
            pts.append(p[k] + t[:, None] * e[k])
            ss.append(self.snode[k] + t * self.elen[k])
            ei.append(np.full(n, k))
        pts.append(p[-1:])
        ss.append([self.length])
        ei.append([len(e) - 1])
        self.pts = np.concatenate(pts)
        self.s = np.concatenate(ss)
        self.edge = np.concatenate(ei).astype(int)
        self.start_turn = 0.0 if start_heading is None else _wrap(self.heads[0] - start_heading)
        self.rooms = H.room_of(self.pts)
        self._smooth_rooms()
        self.turns = self._turns()
        self.crosses = self._crossings(H)
        self.near = self._near(H)

    def _smooth_rooms(self) -> None:
        r = self.rooms.copy()
        # Remove room runs shorter than 0.4 m (corner cuts, jamb noise), except at the ends.
        for _ in range(3):
            runs = []
            i = 0
            while i < len(r):
                j = i
                while j + 1 < len(r) and r[j + 1] == r[i]:
                    j += 1
                runs.append((i, j))
                i = j + 1
            changed = False
            for k, (i, j) in enumerate(runs):
                if 0 < k < len(runs) - 1 and self.s[j] - self.s[i] < 0.4:
                    r[i:j + 1] = r[runs[k - 1][0]]
                    changed = True
            if not changed:
                break
        self.rooms = r

    def heading_at(self, s: float) -> float:
        k = int(np.clip(np.searchsorted(self.snode, s, side="right") - 1, 0, len(self.heads) - 1))
        return float(self.heads[k])

    def point_at(self, s: float) -> np.ndarray:
        i = int(np.clip(np.searchsorted(self.s, s), 0, len(self.s) - 1))
        return self.pts[i]

    def _turns(self) -> list[_Turn]:
        out: list[_Turn] = []
        acc, first, last_s = 0.0, -1, -1e9
        for k in range(1, len(self.heads)):
            d = _wrap(self.heads[k] - self.heads[k - 1])
            if abs(d) < math.radians(10):
                if abs(acc) > math.radians(30):
                    out.append(_Turn(float(self.snode[first]), acc, first))
                acc, first = 0.0, -1
                continue
            if first >= 0 and (np.sign(d) != np.sign(acc) or self.snode[k] - last_s > 2.5):
                if abs(acc) > math.radians(30):
                    out.append(_Turn(float(self.snode[first]), acc, first))
                acc, first = 0.0, -1
            if first < 0:
                first = k
            acc += d
            last_s = self.snode[k]
        if first >= 0 and abs(acc) > math.radians(30):
            out.append(_Turn(float(self.snode[first]), acc, first))
        return out

    def _crossings(self, H: _House) -> list[_Cross]:
        out: list[_Cross] = []
        r = self.rooms
        for i in np.flatnonzero(r[1:] != r[:-1]):
            a, b = int(r[i]), int(r[i + 1])
            q = 0.5 * (self.pts[i] + self.pts[i + 1])
            best, bd = None, 2.0
            for d in H.passages:
                if set(int(x) for x in d["rooms"]) == {a, b}:
                    dd = float(np.hypot(*(np.asarray(d["centre"][:2]) - q)))
                    if dd < bd:
                        best, bd = d, dd
            obj = None
            if best is not None and best.get("kind") == "door":
                obj = H.objects.get(int(best.get("object", -1)))
                if obj is not None and obj.get("category") != "door":
                    obj = None
            c = _Cross(float(self.s[i]), a, b, best, obj)
            self._ordinal(H, c)
            out.append(c)
        return out

    def _ordinal(self, H: _House, c: _Cross) -> None:
        """Side and rank of a crossed door among the doors along the approach to it."""
        if c.door is None:
            return
        prior = [t for t in self.turns if c.s - 2.2 <= t.s <= c.s + 0.3 and t.word != "around"]
        if not prior:
            return
        t = prior[-1]
        c.after_turn = True
        c.side = "left" if t.angle > 0 else "right"
        h = self.heading_at(t.s - 1e-3)
        d = np.array([math.cos(h), math.sin(h)])
        nrm = np.array([-d[1], d[0]])                                  # left normal
        s0 = max(0.0, t.s - 6.0)
        p0 = self.point_at(s0)
        cen = np.asarray(c.door["centre"][:2], float)
        proj_c = float((cen - p0) @ d)
        rows = []
        for o in H.door_objs:
            oc = np.asarray(o["obb"]["centre"][:2], float)
            lat = float((oc - p0) @ nrm)
            pr = float((oc - p0) @ d)
            if (lat > 0) == (c.side == "left") and 0.2 < abs(lat) < 2.6 and -0.5 < pr < proj_c + 4:
                rows.append((pr, int(o["id"])))
        rows.sort()
        ids = [i for _, i in rows]
        me = int(c.obj["id"]) if c.obj is not None else None
        if me is not None and me in ids:
            c.ordinal = ids.index(me)
            c.n_side = len(ids)

    def _near(self, H: _House) -> list[_Near]:
        out = []
        path_rooms = set(int(x) for x in self.rooms)
        dirs = np.array([[math.cos(h), math.sin(h)] for h in self.heads])
        for o in H.cands:
            orooms = set(int(x) for x in o.get("rooms", [o.get("room", -1)]))
            if not (orooms & path_rooms):
                continue
            d = _dist_to_rect(self.pts, o)
            i = int(np.argmin(d))
            if d[i] > 1.5:
                continue
            base = SALIENCE.get(o.get("kind", ""), SALIENCE.get(o.get("category", ""), 0.5))
            if base <= 0:
                continue
            oc = np.asarray(o["obb"]["centre"][:2], float)
            k = int(self.edge[i])
            v = oc - self.pts[i]
            cr = dirs[k, 0] * v[1] - dirs[k, 1] * v[0]
            fw = float(dirs[k] @ v)
            if i >= len(self.pts) - 1 and fw > 0.3 and abs(cr) < fw:
                side = "ahead"
            else:
                side = "left" if cr > 0 else "right"
            w = base * (1.6 - d[i]) / 1.6
            if H.distractors(o):
                w *= AMBIGUOUS_WEIGHT
            out.append(_Near(o, float(self.s[i]), float(d[i]), side, float(w)))
        out.sort(key=lambda n: n.s)
        return out


# ----------------------------------------------------------------------------------------------
# Referring expressions
# ----------------------------------------------------------------------------------------------

def referring_names(obj: dict) -> list[str]:
    """Names the grammar may use for an object: its fine name and its alternatives."""
    fn = str(obj.get("fine_name") or obj.get("category", "object")).replace("_", " ")
    return [fn, *NAME_ALTERNATIVES.get(fn, ())]


class _Refer:
    """Builds noun phrases for objects, tracking mentions and attribute need."""

    def __init__(self, H: _House, rng: np.random.Generator, p_free: float, terse: bool = False):
        self.H, self.rng, self.p_free, self.terse = H, rng, p_free, terse
        self.ids: list[int] = []
        self.phrases: list[str] = []
        self.needed = False
        self._cache: dict[int, str] = {}

    def distractors(self, o: dict) -> list[dict]:
        return self.H.distractors(o)

    def __call__(self, o: dict, article: str = "the") -> str:
        oid = int(o["id"])
        if oid in self._cache:
            np_ = self._cache[oid]
        else:
            np_ = self._build(o)
            self._cache[oid] = np_
            self.ids.append(oid)
            self.phrases.append(np_)
        return f"{article} {np_}" if article else np_

    def _build(self, o: dict) -> str:
        rng = self.rng
        names = referring_names(o)
        if len(names) > 1 and rng.random() < 0.65:
            name = names[1 + int(rng.integers(len(names) - 1))]
        else:
            name = names[0]
        at = o.get("attributes") or {}
        colour = at.get("colour") if at.get("colour") in _COLOUR_WORDS else None
        mat = at.get("material") if at.get("material") in _MATERIALS else None
        shapes = [s for s in (at.get("shape") or []) if s in SIZE_SHAPE_WORDS]
        use_c = use_m = False
        use_s = None
        dis = self.distractors(o)
        if dis:
            c_ok = colour is not None and all((q.get("attributes") or {}).get("colour") != colour
                                              for q in dis)
            m_ok = mat is not None and all((q.get("attributes") or {}).get("material") != mat
                                           for q in dis)
            b_ok = colour is not None and mat is not None and all(
                ((q.get("attributes") or {}).get("colour"),
                 (q.get("attributes") or {}).get("material")) != (colour, mat) for q in dis)
            if c_ok and m_ok:
                use_c = rng.random() < 0.55
                use_m = not use_c
            elif c_ok:
                use_c = True
            elif m_ok:
                use_m = True
            elif b_ok:
                use_c = use_m = True
            if use_c or use_m:
                self.needed = True
        if not (use_c or use_m) and rng.random() < self.p_free:
            u = rng.random()
            if colour and mat:
                use_c, use_m = (u < 0.62, u >= 0.38)
            elif colour:
                use_c = True
            elif mat:
                use_m = True
        if shapes and rng.random() < 0.1:
            use_s = shapes[int(rng.integers(len(shapes)))]
        words = []
        if use_s and use_s not in name:
            words.append(use_s)
        if use_c and colour not in name:
            words.append(colour)
        if use_m and mat not in name:
            words.append(mat)
        words.append(name)
        return " ".join(words)


def _room_word(H: _House, rid: int, rng: np.random.Generator) -> str:
    t = H.rtype(rid)
    opts = ROOM_WORDS.get(t, ((t, 1.0),))
    w = np.array([x[1] for x in opts])
    return opts[int(rng.choice(len(opts), p=w / w.sum()))][0]


def _pick(rng: np.random.Generator, options: Sequence[tuple[str, float]]) -> str:
    w = np.array([x[1] for x in options], dtype=float)
    return options[int(rng.choice(len(options), p=w / w.sum()))][0]


# ----------------------------------------------------------------------------------------------
# Clause planning (shared by all styles)
# ----------------------------------------------------------------------------------------------

@dataclass
class _Clause:
    text: str
    prio: float                 # higher = keep when shortening
    s: float
    kind: str


def _turn_phrase(t: _Turn, rng: np.random.Generator, terse: bool) -> str:
    if t.word == "around":
        return "turn around"
    if terse:
        return f"turn {t.word}"
    if abs(t.angle) < math.radians(55):
        return _pick(rng, ((f"bear {t.word}", 0.3), (f"veer {t.word}", 0.2),
                           (f"turn slightly {t.word}", 0.2), (f"turn {t.word}", 0.3)))
    return _pick(rng, ((f"turn {t.word}", 0.62), (f"take a {t.word}", 0.12),
                       (f"make a {t.word}", 0.08), (f"turn to your {t.word}", 0.08),
                       (f"go {t.word}", 0.1)))


def _move_verb(rng: np.random.Generator) -> str:
    return _pick(rng, (("walk", 0.55), ("go", 0.3), ("continue", 0.05), ("head", 0.05),
                       ("move", 0.05)))


def _landmarks_for_leg(P: _Path, s0: float, s1: float, used: set[int]) -> list[_Near]:
    return [n for n in P.near if s0 - 0.3 <= n.s <= s1 + 0.3 and int(n.obj["id"]) not in used
            and n.obj["category"] != "door"]


def _choose(rng: np.random.Generator, cands: list[_Near], none_w: float = NONE_WEIGHT
            ) -> _Near | None:
    """A salience-weighted pick; ``none_w`` is the weight of mentioning nothing."""
    if not cands:
        return None
    w = np.array([c.weight for c in cands] + [none_w], dtype=float)
    if w[:-1].sum() <= 0:
        return None
    k = int(rng.choice(len(w), p=w / w.sum()))
    return cands[k] if k < len(cands) else None


def _plan(H: _House, P: _Path, rng: np.random.Generator, ref: _Refer, terse: bool) -> list[_Clause]:
    """Candidate clauses in path order with priorities; the realiser drops low priorities."""
    clauses: list[_Clause] = []
    used: set[int] = set()
    start_room = int(P.rooms[0])
    # Start-heading turn.
    if abs(P.start_turn) > math.radians(30):
        t = _Turn(0.0, P.start_turn, 0)
        clauses.append(_Clause(_turn_phrase(t, rng, terse), 9.0, 0.0, "turn"))
    # Legs between turns.
    bounds = [0.0] + [t.s for t in P.turns] + [P.length]
    turn_at = {t.s: t for t in P.turns}
    crosses = list(P.crosses)
    for li in range(len(bounds) - 1):
        s0, s1 = bounds[li], bounds[li + 1]
        if li > 0:
            t = turn_at[s0]
            tp = _turn_phrase(t, rng, terse)
            # Turn anchored at a landmark or into a room / door right after it.
            cx = [c for c in crosses if s0 - 0.3 <= c.s <= s0 + 2.2]
            lm = [n for n in P.near if abs(n.s - s0) < 1.0 and n.obj["category"] != "door"
                  and int(n.obj["id"]) not in used]
            u = rng.random()
            if cx and cx[0].obj is not None and cx[0].ordinal >= 0 and cx[0].n_side > 1 \
                    and u < 0.75:
                c = cx[0]
                crosses.remove(c)
                ordw = _ORDINALS[min(c.ordinal, 3)]
                dref = ref(c.obj)
                dnoun = dref.split(" ", 1)[1]
                dnoun = dnoun if "door" in dnoun else "door"
                text = _pick(rng, ((f"take the {ordw} {dnoun} on your {c.side}", 0.35),
                                   (f"go through the {ordw} {dnoun} on your {c.side}", 0.35),
                                   (f"turn {c.side} into the {ordw} {dnoun}", 0.3)))
                if dnoun != dref.split(" ", 1)[1]:
                    # The phrase lost the door's fine name; record the short one.
                    ref.phrases[ref.ids.index(int(c.obj["id"]))] = dnoun
                clauses.append(_Clause(text, 8.5, s0, "turn"))
                used.add(int(c.obj["id"]))
                continue
            if cx and u < 0.35:
                c = cx[0]
                crosses.remove(c)
                room = _room_word(H, c.b, rng)
                prep = _pick(rng, (("into", 0.4), ("and enter", 0.6)))
                clauses.append(_Clause(f"{tp} {prep} the {room}", 8.0, s0, "turn"))
                continue
            if lm and u < 0.8 and not terse:
                n = _choose(rng, lm)
                if n is not None:
                    used.add(int(n.obj["id"]))
                    prep = _pick(rng, (("at", 0.6), ("after", 0.25), ("before", 0.15)))
                    clauses.append(_Clause(f"{tp} {prep} {ref(n.obj)}", 5.5 + rng.uniform(-1, 2),
                                           s0, "turn"))
                    continue
            if cx and u < 0.65:
                continue        # the crossing clause says where to go
            clauses.append(_Clause(tp, 5.0 + rng.uniform(-1, 2), s0, "turn"))
        # Crossings inside the leg.
        leg_cross = [c for c in crosses if s0 - 0.2 < c.s <= s1 + 0.2]
        for c in leg_cross:
            crosses.remove(c)
            clauses.append(_cross_clause(H, P, c, rng, ref, terse, first=(c.a == start_room)))
        # Landmarks along the leg.
        cands = _landmarks_for_leg(P, s0, s1 - 0.5 if li < len(bounds) - 2 else s1 - 1.5, used)
        n = _choose(rng, cands)
        if n is not None:
            used.add(int(n.obj["id"]))
            clauses.append(_pass_clause(P, n, cands, rng, ref, used, terse))
            rest = [c for c in cands if int(c.obj["id"]) not in used and abs(c.s - n.s) > 1.0]
            n2 = _choose(rng, rest, none_w=4.0 * NONE_WEIGHT) if not terse else None
            if n2 is not None:
                used.add(int(n2.obj["id"]))
                clauses.append(_pass_clause(P, n2, rest, rng, ref, used, terse))
        elif not leg_cross and s1 - s0 > 1.5:
            v = _move_verb(rng)
            rid = int(P.rooms[min(int(np.searchsorted(P.s, s0)), len(P.rooms) - 1)])
            along = "down" if H.rtype(rid) == "hallway" else "across"
            txt = _pick(rng, ((f"{v} straight", 0.5), (f"{v} forward", 0.3),
                              (f"{v} {along} the {_room_word(H, rid, rng)}", 0.2)))
            clauses.append(_Clause(txt, 2.0, s0 + 0.01, "move"))
    return clauses + [_stop_clause(H, P, rng, ref, used, terse)]


def _cross_clause(H, P, c: _Cross, rng, ref: _Refer, terse: bool, first: bool) -> _Clause:
    ra, rb = _room_word(H, c.a, rng), _room_word(H, c.b, rng)
    v = _move_verb(rng)
    is_door = c.door is not None and c.door.get("kind") == "door"
    if c.door is not None and c.door.get("kind") == "opening":
        gap = _pick(rng, (("doorway", 0.6), ("archway", 0.2), ("opening", 0.2)))
    else:
        gap = "door"
    opts = [(f"exit the {ra}", 1.4 if first else 0.6), (f"walk into the {rb}", 0.5),
            (f"enter the {rb}", 0.9), (f"{v} into the {rb}", 0.25),
            (f"leave the {ra}", 0.3 if first else 0.1), (f"walk out of the {ra}", 0.4 if first else 0.15),
            (f"{v} towards the {rb}", 0.35), (f"{v} straight into the {rb}", 0.1),
            (f"walk to the {rb}", 0.3), (f"continue to the {rb}", 0.1)]
    if c.door is not None:
        opts += [(f"{v} through the {gap}", 0.45), (f"{v} through the {gap} into the {rb}", 0.2),
                 (f"exit the {ra} through the {gap}", 0.2 if first else 0.05),
                 (f"{v} straight through the {gap}", 0.15)]
    if is_door and c.obj is not None and not terse and rng.random() < 0.14:
        dref = ref(c.obj)
        txt = _pick(rng, ((f"{v} through {dref} into the {rb}", 0.3), (f"{v} through {dref}", 0.3),
                          (f"enter the {rb} through {dref}", 0.2),
                          (f"exit the {ra} through {dref}", 0.2)))
        return _Clause(txt, 6.0 + rng.uniform(-1, 1), c.s, "cross")
    return _Clause(_pick(rng, opts), 6.0 + rng.uniform(-1.5, 1), c.s, "cross")


def _pass_clause(P, n: _Near, cands, rng, ref: _Refer, used: set[int], terse: bool) -> _Clause:
    v = _move_verb(rng)
    side = n.side if n.side in ("left", "right") else "left"
    other = [c for c in cands if c is not n and c.side in ("left", "right") and c.side != side
             and abs(c.s - n.s) < 1.5 and int(c.obj["id"]) not in used]
    if terse:
        return _Clause(f"walk past {ref(n.obj)}", 4.0, n.s, "pass")
    if other and rng.random() < 0.15:
        o2 = other[0]
        used.add(int(o2.obj["id"]))
        return _Clause(f"{v} between {ref(n.obj)} and {ref(o2.obj)}", 4.5, n.s, "pass")
    u = rng.random()
    if u < 0.28:
        return _Clause(f"{v} past {ref(n.obj)}", 4.0, n.s, "pass")
    if u < 0.53:
        return _Clause(_pick(rng, ((f"{v} past {ref(n.obj)} on your {side}", 0.3),
                                   (f"keep {ref(n.obj)} on your {side}", 0.35),
                                   (f"{v} with {ref(n.obj)} on your {side}", 0.35))), 4.0, n.s, "pass")
    if u < 0.67:
        return _Clause(_pick(rng, ((f"{v} by {ref(n.obj)}", 0.4), (f"{v} around {ref(n.obj)}", 0.3),
                                   (f"{v} alongside {ref(n.obj)}", 0.3))), 3.5, n.s, "pass")
    if u < 0.88:
        return _Clause(_pick(rng, ((f"{v} towards {ref(n.obj)}", 0.8),
                                   (f"head towards {ref(n.obj)}", 0.2))), 3.5, n.s, "pass")
    return _Clause(f"{v} straight past {ref(n.obj)}", 3.5, n.s, "pass")


def _stop_clause(H, P, rng, ref: _Refer, used: set[int], terse: bool) -> _Clause:
    end = P.nodes[-1]
    end_room = int(P.rooms[-1])
    verb = _pick(rng, (("stop", 0.55), ("wait", 0.34), ("__other", 0.11)))
    cands = []
    for o in H.cands:
        if int(o.get("room", -1)) != end_room and end_room not in [int(x) for x in o.get("rooms", [])]:
            continue
        d = float(_dist_to_rect(end[None], o)[0])
        if d < 1.6:
            w = SALIENCE.get(o.get("kind", ""), SALIENCE.get(o["category"], 0.5))
            if o["category"] == "door":
                w = 1.5
            elif H.distractors(o):
                w *= AMBIGUOUS_WEIGHT
            cands.append((o, d, w * (1.7 - d)))
    cands = [c for c in cands if int(c[0]["id"]) not in used] or cands
    recent_cross = [c for c in P.crosses if P.length - c.s < 1.6]
    room = _room_word(H, end_room, rng)
    u = rng.random()
    if recent_cross and u < 0.35:
        if verb == "__other":
            return _Clause(f"you are just inside the {room}", 10.0, P.length, "stop")
        return _Clause(f"{verb} just inside the {room}", 10.0, P.length, "stop")
    w = np.array([c[2] for c in cands] + [NONE_WEIGHT])
    k = int(rng.choice(len(w), p=w / w.sum())) if cands else -1
    if 0 <= k < len(cands) and u < 0.95:
        o, d, _ = cands[k]
        used.add(int(o["id"]))
        h = P.heads[-1]
        v = np.asarray(o["obb"]["centre"][:2], float) - end
        fw = math.cos(h) * v[0] + math.sin(h) * v[1]
        cr = math.cos(h) * v[1] - math.sin(h) * v[0]
        if o.get("kind") == "staircase" and rng.random() < 0.5:
            rel = "at the bottom of"
        elif fw > abs(cr) and d < 1.2:
            rel = _pick(rng, (("in front of", 0.55), ("at", 0.35), ("near", 0.1)))
        elif fw < -abs(cr):
            rel = _pick(rng, (("near", 0.25), ("by", 0.4), ("at", 0.35)))
            if rng.random() < 0.2 and not terse:
                r = ref(o)
                if verb == "__other":
                    return _Clause(f"stand with {r} behind you", 10.0, P.length, "stop")
                return _Clause(f"{verb} with {r} behind you", 10.0, P.length, "stop")
        elif d < 0.8:
            rel = _pick(rng, (("next to", 0.45), ("beside", 0.2), ("near", 0.15), ("at", 0.2)))
        else:
            rel = _pick(rng, (("near", 0.3), ("by", 0.25), ("at", 0.45)))
        if terse:
            rel = "at" if rel not in ("in front of", "near") else rel
        r = ref(o)
        if verb == "__other":
            return _Clause(_pick(rng, ((f"you will be {rel} {r}", 0.5), (f"stand {rel} {r}", 0.5))),
                           10.0, P.length, "stop")
        if verb == "wait" and rel == "at":
            rel = "by"
        tail = f" in the {room}" if not terse and not recent_cross and rng.random() < 0.3 else ""
        return _Clause(f"{verb} {rel} {r}{tail}", 10.0, P.length, "stop")
    if verb == "__other":
        return _Clause(_pick(rng, ((f"you are in the {room}", 0.5), (f"end in the {room}", 0.5))),
                       10.0, P.length, "stop")
    return _Clause(_pick(rng, ((f"{verb} in the {room}", 0.6), (f"{verb} there", 0.2),
                               (f"{verb} once you are in the {room}", 0.2))), 10.0, P.length, "stop")


# ----------------------------------------------------------------------------------------------
# Realisation
# ----------------------------------------------------------------------------------------------

def _words(s: str) -> int:
    return sum(1 for t in tokenize(s) if t[0].isalnum())


def _join(clauses: list[str], rng: np.random.Generator, p_and: float, cap: bool,
          spaced: bool) -> str:
    sents: list[list[str]] = [[]]
    for i, c in enumerate(clauses):
        p = p_and + (0.25 if c.split(" ", 1)[0] in ("turn", "stop", "bear", "veer", "make") else 0.0)
        if i > 0 and len(sents[-1]) < 5 and rng.random() < (p if len(sents[-1]) < 3 else 0.4 * p):
            conj = _pick(rng, (("and", 0.7), ("then", 0.1), ("and then", 0.1), (", then", 0.1)))
            sents[-1].append(conj)
        elif i > 0:
            sents.append([])
        sents[-1].append(c)
    out = []
    for s in sents:
        txt = " ".join(s).replace(" , then", ", then")
        if cap:
            txt = txt[0].upper() + txt[1:]
        out.append(txt + (" ." if spaced else "."))
    res = " ".join(out)
    if spaced:
        res = res.replace(",", " ,").replace("  ", " ")
    return res


def describe(house: dict, path: np.ndarray, rng: np.random.Generator, style: str = "r2r",
             start_heading: float | None = None) -> Instruction:
    """An instruction for following ``path`` ((K, 2) world xy nodes) through ``house``.

    ``start_heading`` (radians, world frame) is the agent's initial yaw; by default it is the
    direction of the first edge (no initial turn). Deterministic given ``rng``'s state.
    """
    if style not in STYLES:
        raise ValueError(f"unknown style {style!r}; expected one of {STYLES}")
    H = _House(house)
    P = _Path(H, path, start_heading)
    if style == "rxr":
        return _describe_rxr(H, P, rng)
    terse = style == "envdrop"
    ref = _Refer(H, rng, p_free=0.03 if terse else P_FREE_ATTRIBUTE, terse=terse)
    clauses = _plan(H, P, rng, ref, terse)
    clauses.sort(key=lambda c: c.s)
    target = float(np.clip(rng.normal(16.0, 3.0), 10, 22)) if terse else \
        float(np.clip(rng.normal(31.0, 7.0), 15, 48))
    keep = list(clauses)
    # Drop low-priority clauses until the word budget is met (never the stop clause).
    while sum(_words(c.text) for c in keep) + 0.35 * len(keep) > target and len(keep) > 2:
        drop = min((c for c in keep if c.kind != "stop"), key=lambda c: (c.prio, -c.s))
        keep.remove(drop)
    # Too short: add a straight/continue clause before the stop.
    if not terse and sum(_words(c.text) for c in keep) < target - 8 and len(keep) <= 3:
        keep.insert(len(keep) - 1, _Clause(_pick(rng, (("continue straight", 0.4),
                                                        ("go straight ahead", 0.3),
                                                        ("walk straight ahead", 0.3))),
                                           1.0, P.length, "move"))
    texts = [c.text for c in keep]
    text = _join(texts, rng, p_and=0.62 if terse else 0.65, cap=not terse, spaced=terse)
    # Keep only the references that survived in the text.
    ids, phrases = [], []
    for i, p in zip(ref.ids, ref.phrases):
        if any(_has(p, t) for t in texts):
            ids.append(i)
            phrases.append(p)
    needed = ref.needed and any(_needed_in(H, ref, i, phrases[k]) for k, i in enumerate(ids))
    return Instruction(text=text, landmarks=ids, attribute_needed=needed, style=style,
                       phrases=phrases)


def _has(phrase: str, text: str) -> bool:
    return re.search(r"\b" + re.escape(phrase) + r"\b", text) is not None


def _needed_in(H: _House, ref: _Refer, oid: int, phrase: str) -> bool:
    o = H.objects[oid]
    if not ref.distractors(o):
        return False
    at = o.get("attributes") or {}
    words = set(phrase.split())
    return bool({at.get("colour"), at.get("material")} & words)


# ----------------------------------------------------------------------------------------------
# RxR style: fine-grained narration of every segment
# ----------------------------------------------------------------------------------------------

def _describe_rxr(H: _House, P: _Path, rng: np.random.Generator) -> Instruction:
    ref = _Refer(H, rng, p_free=0.3)
    sents: list[str] = []
    r0 = _room_word(H, int(P.rooms[0]), rng)
    start_objs = sorted([o for o in H.cands if int(o.get("room", -1)) == int(P.rooms[0])
                         and o["category"] not in ("door",)],
                        key=lambda o: -SALIENCE.get(o.get("kind", ""), 0.5))[:2]
    if start_objs:
        sents.append(f"You are starting in the {r0}, close to " +
                     " and ".join(ref(o, "a") for o in start_objs) + ".")
    else:
        sents.append(f"You are starting in the {r0}.")
    if abs(P.start_turn) > math.radians(30):
        sents.append(f"Turn {_Turn(0, P.start_turn, 0).word} slowly until the path is in front of you.")
    bounds = [0.0] + [t.s for t in P.turns] + [P.length]
    turn_at = {t.s: t for t in P.turns}
    n_turns = len(P.turns)
    sents.append(f"This path has {n_turns} turn{'s' if n_turns != 1 else ''} and is about "
                 f"{int(round(P.length / 0.75))} steps long.")
    used: set[int] = set()
    done: set[int] = set()
    for li in range(len(bounds) - 1):
        s0, s1 = bounds[li], bounds[li + 1]
        if li > 0:
            t = turn_at[s0]
            deg = int(round(abs(math.degrees(t.angle)) / 15.0) * 15)
            sents.append(f"Now turn {t.word}" + ("" if t.word == "around" else f", about {deg} degrees") + ".")
        steps = max(1, int(round((s1 - s0) / 0.75)))
        part = f"Walk forward about {steps} step{'s' if steps > 1 else ''}"
        cands = [n for n in P.near if s0 - 0.2 <= n.s <= s1 + 0.2 and n.obj["category"] != "door"
                 and int(n.obj["id"]) not in used]
        cands.sort(key=lambda n: -n.weight)
        sides = []
        for n in cands[:2]:
            used.add(int(n.obj["id"]))
            side = n.side if n.side in ("left", "right") else "front"
            sides.append(f"{ref(n.obj, 'a')} on your {side}" if side != "front"
                         else f"{ref(n.obj, 'a')} in front of you")
        if sides:
            part += ", passing " + " and ".join(sides)
        sents.append(part + ".")
        for c in [c for c in P.crosses if s0 - 0.2 < c.s <= s1 + 0.2 and id(c) not in done]:
            done.add(id(c))
            gap = "doorway" if (c.door or {}).get("kind") == "opening" else "door"
            door = ref(c.obj) if c.obj is not None else f"the {gap}"
            ordinal = ""
            if c.ordinal >= 0 and c.n_side > 1:
                ordinal = f" It is the {_ORDINALS[min(c.ordinal, 3)]} door on your {c.side}."
            sents.append(f"Go through {door}, leaving the {_room_word(H, c.a, rng)} and entering "
                         f"the {_room_word(H, c.b, rng)}.{ordinal}")
    # End surroundings.
    end = P.nodes[-1]
    er = int(P.rooms[-1])
    objs = [o for o in H.cands if int(o.get("room", -1)) == er and o["category"] != "door"]
    objs.sort(key=lambda o: float(_dist_to_rect(end[None], o)[0]))
    h = P.heads[-1]
    desc = []
    for o in objs[:3]:
        v = np.asarray(o["obb"]["centre"][:2], float) - end
        fw = math.cos(h) * v[0] + math.sin(h) * v[1]
        cr = math.cos(h) * v[1] - math.sin(h) * v[0]
        where = ("in front of you" if fw > abs(cr) else "behind you" if fw < -abs(cr)
                 else "on your left" if cr > 0 else "on your right")
        desc.append(f"{ref(o, 'a')} {where}")
    verb = _pick(rng, (("Stop", 0.6), ("Wait", 0.4)))
    last = f"{verb} there, inside the {_room_word(H, er, rng)}"
    if desc:
        last += ", with " + ", ".join(desc[:-1]) + (" and " if len(desc) > 1 else "") + desc[-1]
    sents.append(last + ". That is your destination.")
    text = " ".join(sents)
    # Length control: 78-120 words.
    while _words(text) > 120 and len(sents) > 3:
        # Drop the longest middle sentence's side description first.
        mids = [i for i in range(2, len(sents) - 1) if ", passing" in sents[i]]
        if mids:
            i = max(mids, key=lambda i: len(sents[i]))
            sents[i] = sents[i].split(", passing")[0] + "."
        else:
            del sents[len(sents) // 2]
        text = " ".join(sents)
    fillers = ["Take your time and look around as you go.",
               "Keep to the middle of the room and avoid the furniture.",
               "Make sure you do not enter any other room on the way.",
               "If you are unsure, look for the landmarks described above.",
               "Walk at a normal pace and do not rush.",
               "The floor here is clear, so just keep moving forward."]
    k = 0
    while _words(text) < 78 and k < len(fillers):
        sents.insert(-1, fillers[k])
        k += 1
        text = " ".join(sents)
    ids, phrases = [], []
    for i, p in zip(ref.ids, ref.phrases):
        if _has(p, text):
            ids.append(i)
            phrases.append(p)
    needed = ref.needed and any(_needed_in(H, ref, i, phrases[k]) for k, i in enumerate(ids))
    return Instruction(text=text, landmarks=ids, attribute_needed=needed, style="rxr",
                       phrases=phrases)
