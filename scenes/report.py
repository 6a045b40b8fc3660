"""`python -m scenes.report scenes=DIR`: statistics of built houses against the targets.

Prints one row per house (rooms, objects, navigable area, reachability, pairs) and the
coverage over all houses (object classes, landmark types), so a change to the generator is
judged by numbers, not by eye.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from scenes.categories import OBJECT_CLASSES
from scenes.navgrid import NavGrid

SHELL_KINDS = ("floor", "ceiling", "wall", "window")


def room_reachability(ann: dict[str, Any], ng: NavGrid) -> list[bool]:
    """Per room: does the largest nav-grid component reach into the room's floor polygon?"""
    out = []
    main = ng.components == 1
    for r in ann["rooms"]:
        p = np.asarray(r["polygon"])
        (i0, j0), (i1, j1) = ng.world_to_cell(p.min(0)), ng.world_to_cell(p.max(0))
        i0, j0 = max(i0, 0), max(j0, 0)
        out.append(bool(main[i0:i1 + 1, j0:j1 + 1].any()))
    return out


def attribute_pairs(ann: dict[str, Any]) -> list[dict[str, Any]]:
    """Check and describe the deliberate pairs: same category, differing colour/material,
    in one room or in two rooms joined by a door or opening."""
    objs = {o["id"]: o for o in ann["objects"]}
    linked = {tuple(sorted(d["rooms"])) for d in ann["doors"] if d["kind"] != "window"}
    out = []
    for a, b in ann["attribute_pairs"]:
        oa, ob = objs[a], objs[b]
        diff = [k for k in ("colour", "material") if oa["attributes"].get(k) != ob["attributes"].get(k)]
        rooms_ok = oa["room"] == ob["room"] or tuple(sorted((oa["room"], ob["room"]))) in linked
        out.append({"ids": (a, b), "category": oa["category"], "same_category": oa["category"] == ob["category"],
                    "differs_by": diff, "rooms_ok": rooms_ok,
                    "a": f"{oa['attributes'].get('colour')} {oa['attributes'].get('material')} {oa['fine_name']}",
                    "b": f"{ob['attributes'].get('colour')} {ob['attributes'].get('material')} {ob['fine_name']}"})
    return out


#: What a house annotation (house.json) must hold for its statistics.
HOUSE_KEYS = ("rooms", "objects", "doors", "attribute_pairs")


def read_house(scene_dir: Path) -> tuple[dict[str, Any], NavGrid]:
    """A built house's annotation and nav grid; a ValueError naming the file when one is missing
    or unreadable (a half-copied or hand-made folder), so the report says which house is broken."""
    path, grid = scene_dir / "house.json", scene_dir / "navgrid.npz"
    try:
        ann = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(ann, dict) or not all(k in ann for k in HOUSE_KEYS):
        raise ValueError(f"{path}: not a house annotation (expected an object with {', '.join(HOUSE_KEYS)})")
    if not grid.is_file():
        raise ValueError(f"{grid}: missing; build the house with python -m scenes.generate or python -m scenes.batch")
    return ann, NavGrid.load(grid)


def house_stats(scene_dir: Path) -> dict[str, Any]:
    scene_dir = Path(scene_dir)
    ann, ng = read_house(scene_dir)
    furniture = [o for o in ann["objects"] if o["kind"] not in SHELL_KINDS]
    reach = room_reachability(ann, ng)
    pairs = attribute_pairs(ann)
    return {
        "house": scene_dir.name,
        "rooms": len(ann["rooms"]),
        "objects": len(furniture),
        "navigable_m2": round(ng.area(1), 1),
        "components": int(ng.components.max()),
        "rooms_reachable": all(reach),
        "pairs": sum(p["same_category"] and bool(p["differs_by"]) and p["rooms_ok"] for p in pairs),
        "pair": "; ".join(f"{p['a']} / {p['b']}" for p in pairs),
        "categories": sorted({o["category"] for o in ann["objects"]}),
        "landmarks": sorted({o["landmark"] for o in ann["objects"] if o.get("landmark")}),
    }


def report(dirs: list[Path]) -> tuple[pd.DataFrame, dict[str, Any]]:
    rows = [house_stats(d) for d in dirs]
    df = pd.DataFrame(rows)
    cats = set().union(*[set(r["categories"]) for r in rows]) if rows else set()
    lms = set().union(*[set(r["landmarks"]) for r in rows]) if rows else set()
    summary = {
        "houses": len(rows),
        "min_rooms": int(df["rooms"].min()) if rows else 0,
        "min_objects": int(df["objects"].min()) if rows else 0,
        "navigable_m2_range": (float(df["navigable_m2"].min()), float(df["navigable_m2"].max())) if rows else (0, 0),
        "all_rooms_reachable": bool(df["rooms_reachable"].all()) if rows else False,
        "houses_with_pair": int((df["pairs"] > 0).sum()) if rows else 0,
        "object_classes_missing": sorted(set(OBJECT_CLASSES) - cats),
        "landmark_types": sorted(lms),
    }
    return df, summary


if __name__ == "__main__":
    from core.config import hydra_main

    @hydra_main("report")
    def _main(cfg: Any) -> None:
        root = Path(cfg.scenes)
        dirs = sorted(p.parent for p in root.glob("*/house.json") if not p.parent.name.endswith(".partial"))
        if not dirs:
            raise SystemExit(f"error: {root}: no built houses (*/house.json) under it")
        try:
            df, summary = report(dirs)
        except ValueError as e:
            raise SystemExit(f"error: {e}") from None
        with pd.option_context("display.width", 200, "display.max_colwidth", 90):
            print(df.drop(columns=["categories", "landmarks"]).to_string(index=False))
        for k, v in summary.items():
            print(f"{k}: {v}")

    _main()
