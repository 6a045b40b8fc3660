"""Generate one house: floor plan -> shell + furniture -> semantic mesh + annotation -> converter.

`python -m scenes.generate seed=S out=DIR` writes the semantic mesh (house.ply), the house
annotation (house.json) and its textures, then runs the same converter a user would run on a
scanned mesh, which writes the MJCF scene, its meshes, the navigation grid and semantic maps.
"""

from __future__ import annotations

import logging
import shutil
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from core.config import Rule, at_least, check_args
from scenes import materials, placement, shell
from scenes.categories import CLASS_ID, COLOURS, MATERIAL_WORDS
from scenes.house import Door, House, HouseObject, Material, Room, write_json
from scenes.layout import FloorPlan, generate_floorplan
from scenes.semantic_mesh import soup_from_parts, write_ply

log = logging.getLogger(__name__)


class MaterialTable:
    """Materials of one house, one per (texture kind, colour), registered on first use."""

    def __init__(self) -> None:
        self.materials: list[Material] = []
        self._index: dict[tuple[str, str], int] = {}

    def id(self, kind: str, colour: str) -> int:
        key = (kind, colour)
        if key not in self._index:
            lk = materials.look(kind)
            name = materials.texture_name(kind, colour)
            self._index[key] = len(self.materials)
            self.materials.append(Material(len(self.materials), name, kind, colour, COLOURS[colour],
                                           f"textures/{name}.png", lk.specular, lk.shininess, lk.alpha, lk.tile_m))
        return self._index[key]


def _shell_objects(rng: np.random.Generator, plan: FloorPlan, mats: MaterialTable) -> tuple[list[HouseObject], list[Door], list[int]]:
    objects: list[HouseObject] = []
    doors: list[Door] = []
    floors = []
    h = plan.ceiling
    wall_colour = str(rng.choice(shell.WALL_COLOURS))
    outside = mats.id("plaster", wall_colour)
    for i, (t, r) in enumerate(plan.rooms):
        looks = shell.FLOOR_LOOKS[t]
        kind, colour = looks[int(rng.integers(len(looks)))]
        floor = shell.box((r.x0, r.y0, -shell.FLOOR_T), (r.x1, r.y1, 0.0))
        floors.append(len(objects))
        objects.append(HouseObject(-1, "free_space", "floor", i, (r.centre[0], r.centre[1], -shell.FLOOR_T),
                                   0.0, (r.w, r.h, shell.FLOOR_T), {"colour": colour, "material": _word(kind), "shape": []},
                                   kind="floor", rooms=(i,), parts=[(floor, mats.id(kind, colour))]))
        ceil = shell.box((r.x0, r.y0, h), (r.x1, r.y1, h + shell.CEIL_T))
        objects.append(HouseObject(-1, "free_space", "ceiling", i, (r.centre[0], r.centre[1], h), 0.0,
                                   (r.w, r.h, shell.CEIL_T), {"colour": "white", "material": None, "shape": []},
                                   kind="ceiling", rooms=(i,), parts=[(ceil, mats.id("plaster", "white"))]))
    room_wall = {}
    for i, (t, _) in enumerate(plan.rooms):
        if t in ("bathroom",) and rng.random() < 0.6:
            room_wall[i] = mats.id("tile", str(rng.choice(["white", "blue", "beige"])))
        elif rng.random() < 0.3:
            room_wall[i] = mats.id("plaster", str(rng.choice(shell.WALL_COLOURS)))
        else:
            room_wall[i] = outside
    for bi, b in enumerate(plan.boundaries):
        ops = [o for o in plan.openings if o.boundary == bi]
        pieces = shell.wall_pieces(b, ops, h)
        room = b.rooms[0]
        mat = room_wall[room] if b.rooms[1] >= 0 or rng.random() < 0.8 else mats.id("brick", "red")
        mid_t = (b.lo + b.hi) / 2
        x, y = b.point(mid_t)
        objects.append(HouseObject(-1, "structure", "wall", room if b.rooms[1] < 0 else -1, (x, y, 0.0), shell.yaw_of(b),
                                   (b.length, 0.1, h), {"colour": mats.materials[mat].colour, "material": _word(mats.materials[mat].kind), "shape": []},
                                   kind="wall", rooms=tuple(r for r in b.rooms if r >= 0), parts=[(p, mat) for p in pieces]))
        for o in ops:
            if o.kind == "window":
                glass = mats.id("glass", "white")
                sill = mats.id("paint", "white")
                pane, s = shell.window_pane(o, b)
                objects.append(HouseObject(-1, "structure", "window", b.rooms[0], (o.centre[0], o.centre[1], o.z0),
                                           shell.yaw_of(b), (o.width, 0.02, o.z1 - o.z0),
                                           {"colour": None, "material": "glass", "shape": []}, kind="window",
                                           rooms=(b.rooms[0],), parts=[(pane, glass), (s, sill)]))
                doors.append(Door(-1, "window", o.rooms, o.centre, o.width, o.z0, o.z1, b.axis, len(objects) - 1))
            elif o.kind == "door":
                into = max((r for r in o.rooms if r >= 0), key=lambda r: plan.rooms[r][1].area)
                frame, leaves = shell.door_parts(o, b, into, plan)
                leaf_look = [("wood", "brown"), ("wood", "white"), ("paint", "white"), ("glass", "white"),
                             ("wood", "black"), ("paint", "grey")][int(rng.integers(6))]
                leaf = mats.id(*leaf_look)
                frame_m = mats.id("paint", "white") if leaf_look[0] != "paint" else mats.id("wood", "brown")
                name = "glass door" if leaf_look[0] == "glass" else ("double door" if len(leaves) > 1 else "door")
                shape = ["double"] if len(leaves) > 1 else []
                objects.append(HouseObject(-1, "door", name, into, (o.centre[0], o.centre[1], 0.0), shell.yaw_of(b),
                                           (o.width, 0.13, o.z1), {"colour": leaf_look[1], "material": _word(leaf_look[0]), "shape": shape},
                                           kind="door", variant="double" if shape else "single", rooms=tuple(o.rooms),
                                           parts=[(p, frame_m) for p in frame] + [(p, leaf) for p in leaves]))
                doors.append(Door(-1, "door", o.rooms, o.centre, o.width, o.z0, o.z1, b.axis, len(objects) - 1))
            else:
                doors.append(Door(-1, "opening", o.rooms, o.centre, o.width, o.z0, o.z1, b.axis, -1))
    return objects, doors, floors


def _word(kind: str) -> str | None:
    return MATERIAL_WORDS.get(kind)


#: What the house generator's settings accept (scenes.generate, scenes.batch, suite.build, agents.pretrain).
HOUSE_ARGS = {
    "house.min_rooms": at_least(4), "house.max_rooms": at_least(4),
    "house.pair_prob": Rule("a probability in [0, 1]",
                            lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1),
    "house.texture_size": at_least(materials._MIN_SIZE),
}


def check_settings(cfg: Any) -> None:
    """Check the house and convert settings a command builds houses with, before the first house:
    a bad one would otherwise stop it minutes in (or in a worker process) with a traceback."""
    from scenes.convert import CONVERT_ARGS

    check_args(cfg, {**HOUSE_ARGS, **CONVERT_ARGS})
    lo, hi = cfg.house.min_rooms, cfg.house.max_rooms
    if lo > hi:
        raise SystemExit(f"error: house.min_rooms={lo}, house.max_rooms={hi}: need 4 <= min_rooms <= max_rooms")


def build_house(seed: int, cfg: Any) -> House:
    """Sample a complete house (geometry kept on the objects) from a seed."""
    rng = np.random.default_rng(seed)
    plan = generate_floorplan(rng, int(cfg.min_rooms), int(cfg.max_rooms))
    mats = MaterialTable()
    objects, doors, floors = _shell_objects(rng, plan, mats)
    dresser = placement.Dresser(rng, mats.id)
    furnishers = [placement.RoomFurnisher(rng, plan, i, dresser) for i in range(len(plan.rooms))]
    for f in furnishers:
        placement.RECIPES[f.type](f)
        f.repair()
    pairs_local = []
    if rng.random() < float(cfg.pair_prob):
        pair = placement.place_pair(rng, furnishers, plan)
        if pair is not None:
            pairs_local.append(pair)
    # Number objects: shell first, then furniture room by room, in placement order.
    index: dict[tuple[int, int], int] = {}
    for f in furnishers:
        for k, p in enumerate(f.placed):
            if p.obj is not None:
                index[(f.room, k)] = len(objects)
                objects.append(p.obj)
    for k, o in enumerate(objects):
        o.id = k
    for k, d in enumerate(doors):
        d.id = k
    counts: dict[str, int] = {}
    rooms = []
    for i, (t, r) in enumerate(plan.rooms):
        counts[t] = counts.get(t, 0) + 1
        same = sum(1 for tt, _ in plan.rooms if tt == t)
        rooms.append(Room(i, t, f"{t} {counts[t]}" if same > 1 else t,
                          [(r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1), (r.x0, r.y1)], floor_object=floors[i]))
    pairs = [(index[a], index[b]) for a, b in pairs_local]
    return House(seed, rooms, doors, objects, mats.materials, plan.ceiling, pairs)


def export(house: House, out: Path, texture_size: int = 256) -> Path:
    """Write house.ply, house.json and textures/ into out; returns the annotation path."""
    out = Path(out)
    (out / "textures").mkdir(parents=True, exist_ok=True)
    for m in house.materials:
        png = out / m.texture
        if not png.exists():
            img = materials.make_texture(m.kind, m.rgb, size=texture_size)
            tmp = png.with_name(png.stem + ".tmp.png")
            cv2.imwrite(str(tmp), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
            tmp.replace(png)
    parts = [(mesh, o.id, mid, CLASS_ID[o.category]) for o in house.objects for mesh, mid in o.parts]
    soup = soup_from_parts(parts, {m.id: m.tile_m for m in house.materials})
    write_ply(out / house.mesh, soup, {m.id: m.rgb for m in house.materials})
    ann = out / "house.json"
    write_json(ann, house.to_json())
    return ann


def generate(seed: int, out: Path, cfg: Any) -> dict[str, Any]:
    """Generate and convert one house into out (written in a temp dir, then renamed into place)."""
    from scenes.convert import convert

    out = Path(out)
    tmp = out.with_name(out.name + ".partial")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    t0 = time.perf_counter()
    house = build_house(seed, cfg.house)
    ann = export(house, tmp, int(cfg.house.texture_size))
    t1 = time.perf_counter()
    info = convert(tmp / house.mesh, tmp, ann, cfg.convert)
    info["timing"] = {"generate_s": round(t1 - t0, 3), "convert_s": round(time.perf_counter() - t1, 3)}
    if out.exists():
        shutil.rmtree(out)
    tmp.replace(out)
    return info


if __name__ == "__main__":
    from core.config import hydra_main
    from scenes.convert import OUTPUT_FOLDER

    @hydra_main("generate")
    def _main(cfg: Any) -> None:
        check_args(cfg, {"seed": at_least(0), "out": OUTPUT_FOLDER})
        check_settings(cfg)
        info = generate(int(cfg.seed), Path(cfg.out), cfg)
        print(f"house seed={cfg.seed}: {info['objects']} objects, {info['rooms']} rooms, "
              f"{info['visual_geoms']} visual + {info['collision_geoms']} collision geoms, "
              f"navigable {info['navigable_m2']:.1f} m2 -> {cfg.out}/scene.xml "
              f"(generate {info['timing']['generate_s']:.1f} s, convert {info['timing']['convert_s']:.1f} s)")

    _main()
