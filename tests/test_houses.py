"""Acceptance over seeds 0-19, built with the real batch pipeline, plus determinism."""

import filecmp
import json
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from scenes.categories import CLASSES, LANDMARKS, OBJECT_CLASSES
from scenes.generate import generate
from scenes.report import attribute_pairs, house_stats, report

from cli_output import one_line


def _dirs(root: Path) -> list[Path]:
    return sorted(root.glob("house_*[0-9]"))


def test_twenty_houses_meet_the_targets(houses20):
    df, summary = report(_dirs(houses20))
    assert summary["houses"] == 20
    assert (df["rooms"] >= 4).all()
    assert (df["objects"] >= 20).all()
    assert df["rooms_reachable"].all(), df[~df["rooms_reachable"]]
    assert ((df["navigable_m2"] >= 40) & (df["navigable_m2"] <= 250)).all(), df["navigable_m2"].tolist()
    assert summary["object_classes_missing"] == []
    assert len(summary["landmark_types"]) >= 8
    assert summary["houses_with_pair"] >= 10


def test_attribute_pairs_are_same_category_and_differ(houses20):
    n = 0
    for d in _dirs(houses20):
        ann = json.loads((d / "house.json").read_text())
        for p in attribute_pairs(ann):
            n += 1
            assert p["same_category"] and p["differs_by"] and p["rooms_ok"], p
    assert n >= 10


def test_object_records_are_complete(house):
    ann = json.loads((house / "house.json").read_text())
    assert ann["categories"] == list(CLASSES)
    room_ids = {r["id"] for r in ann["rooms"]}
    for o in ann["objects"]:
        for key in ("id", "category", "fine_name", "attributes", "position", "yaw", "obb", "room", "size"):
            assert key in o, (key, o)
        assert o["category"] in CLASSES
        assert set(o["attributes"]) == {"colour", "material", "shape"}
        assert o["room"] in room_ids or o["room"] == -1
        if o["landmark"]:
            assert LANDMARKS[o["landmark"]] == o["category"]
        assert len(o["obb"]["centre"]) == 3 and len(o["obb"]["half_extents"]) == 3
    furniture = [o for o in ann["objects"] if o["category"] in OBJECT_CLASSES]
    assert any(o["attributes"]["colour"] for o in furniture)
    for r in ann["rooms"]:
        assert r["area"] > 2.0
    assert all(d["kind"] in ("door", "opening", "window") for d in ann["doors"])


def test_same_seed_gives_byte_identical_house(tmp_path, houses20, gen_cfg):
    """The batch built house_0011 in a worker process; rebuilding here must match byte for byte."""
    generate(11, tmp_path / "again", gen_cfg)
    a, b = houses20 / "house_0011", tmp_path / "again"
    for name in ("house.json", "scene.xml", "house.ply"):
        assert filecmp.cmp(a / name, b / name, shallow=False), name
    meshes = sorted(p.name for p in (a / "meshes").iterdir())
    assert meshes == sorted(p.name for p in (b / "meshes").iterdir())
    match, mismatch, errors = filecmp.cmpfiles(a / "meshes", b / "meshes", meshes, shallow=False)
    assert not mismatch and not errors
    with np.load(a / "navgrid.npz") as za, np.load(b / "navgrid.npz") as zb:
        assert np.array_equal(za["free"], zb["free"])


def test_scene_loads_and_is_cheap_to_draw(house):
    model = mujoco.MjModel.from_xml_path(str(house / "scene.xml"))
    meta = json.loads((house / "scene.json").read_text())
    visual = [g for g in range(model.ngeom) if model.geom_group[g] in (1, 2)]
    collision = [g for g in range(model.ngeom) if model.geom_group[g] == 3]
    assert len(visual) == meta["summary"]["visual_geoms"] <= 400
    assert len(collision) == meta["summary"]["collision_geoms"] + meta["summary"]["skirt_geoms"]
    assert meta["summary"]["collision_geoms"] > meta["summary"]["skirt_geoms"] > 0   # tables, shelves, sills
    assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in visual)
    assert all(model.geom_contype[g] == 1 for g in collision)
    assert model.vis.map.znear * model.stat.extent <= 0.05  # nothing near the camera is clipped
    assert all(not model.light_castshadow[i] for i in range(model.nlight))
    assert model.ntex > 5


def test_house_stats_fields(house):
    s = house_stats(house)
    assert s["rooms"] >= 4 and s["rooms_reachable"]


@pytest.mark.parametrize("house_json, navgrid, line", [
    ("{not json", False,
     "error: s/h/house.json: not valid JSON (Expecting property name enclosed in double quotes: line 1 column 2 (char 1))"),
    ("[]", False, "error: s/h/house.json: not a house annotation (expected an object with rooms, objects, doors, "
                  "attribute_pairs)"),
    ('{"rooms": [], "objects": [], "doors": [], "attribute_pairs": []}', False,
     "error: s/h/navgrid.npz: missing; build the house with python -m scenes.generate or python -m scenes.batch"),
    ('{"rooms": [], "objects": [], "doors": [], "attribute_pairs": []}', True,
     "error: s/h/navgrid.npz: not a readable navgrid file (File is not a zip file)"),
])
def test_report_names_the_broken_house_file_in_one_line(house_json, navgrid, line, tmp_path):
    h = tmp_path / "s" / "h"
    h.mkdir(parents=True)
    (h / "house.json").write_text(house_json)
    if navgrid:
        (h / "navgrid.npz").write_bytes(b"PK\x03\x04 garbage")
    r = subprocess.run([sys.executable, "-m", "scenes.report", "scenes=s"], capture_output=True, text=True,
                       timeout=120, env={**os.environ, "MUJOCO_GL": "egl"}, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == line
    assert r.stdout == ""
