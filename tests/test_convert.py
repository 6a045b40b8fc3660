"""The converter on a mesh it has never seen, on bad input, and its CoACD cache."""

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import shapely
import trimesh
from shapely.geometry import box as sbox

from core.config import compose_config
from scenes import convex
from scenes.convert import ConversionError, convert, load_mesh, pieces_of
from scenes.navgrid import NavGrid, build_navgrid

from cli_output import one_line

ROOM = (5.0, 4.0)
TABLE = (3.5, 2.5)       # centre
DOOR = (2.0, 2.9)        # doorway in the south wall


def _extrude(poly, height: float) -> trimesh.Trimesh:
    tris = shapely.constrained_delaunay_triangles(poly)
    pts, faces, index = [], [], {}
    for t in tris.geoms:
        ids = []
        for p in list(t.exterior.coords)[:3]:
            key = (round(p[0], 6), round(p[1], 6))
            if key not in index:
                index[key] = len(pts)
                pts.append(key)
            ids.append(index[key])
        faces.append(ids)
    return trimesh.creation.extrude_triangulation(np.array(pts), np.array(faces), height)


def unseen_room() -> trimesh.Scene:
    """A walled room (one concave wall mesh with a doorway), a four-legged table, a floor quad."""
    w, h = ROOM
    outer = sbox(-0.1, -0.1, w + 0.1, h + 0.1)
    walls = outer.difference(sbox(0, 0, w, h)).difference(sbox(DOOR[0], -0.2, DOOR[1], 0.05))
    wall_mesh = _extrude(walls, 2.5)
    floor = trimesh.Trimesh([[0, 0, 0], [w, 0, 0], [w, h, 0], [0, h, 0]], [[0, 1, 2], [0, 2, 3]])
    cx, cy = TABLE
    parts = [trimesh.creation.box((1.2, 0.8, 0.04), trimesh.transformations.translation_matrix((cx, cy, 0.74)))]
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(trimesh.creation.box((0.05, 0.05, 0.72), trimesh.transformations.translation_matrix(
                (cx + sx * 0.55, cy + sy * 0.35, 0.36))))
    table = trimesh.util.concatenate(parts)
    scene = trimesh.Scene()
    y_up = trimesh.transformations.rotation_matrix(-np.pi / 2, (1, 0, 0))  # glTF is y-up
    for name, m in (("floor", floor), ("walls", wall_mesh), ("table", table)):
        m = m.copy()
        m.visual.face_colors = (180, 120, 60, 255) if name == "table" else (200, 200, 200, 255)
        m.apply_transform(y_up)
        scene.add_geometry(m, node_name=name, geom_name=name)
    return scene


@pytest.fixture(scope="module")
def unseen(tmp_path_factory, coacd_cache):
    d = tmp_path_factory.mktemp("unseen")
    unseen_room().export(d / "room.glb")
    cfg = compose_config("convert").convert
    summary = convert(d / "room.glb", d / "scene", None, cfg)
    return d, summary, cfg


def test_unseen_mesh_becomes_a_navigable_scene(unseen):
    d, summary, _ = unseen
    meta = json.loads((d / "scene" / "scene.json").read_text())
    cats = sorted(o["category"] for o in meta["objects"].values())
    assert cats == ["free_space", "other", "other"]
    assert abs(summary["floor_z"]) < 1e-3
    assert summary["coacd"]["runs"] >= 1, "the concave wall should go through CoACD"
    model = mujoco.MjModel.from_xml_path(str(d / "scene" / "scene.xml"))
    assert model.ngeom == summary["visual_geoms"] + summary["collision_geoms"] + summary["skirt_geoms"]
    assert summary["skirt_geoms"] == 1   # under the table top; the legs and walls reach the floor
    ng = NavGrid.load(d / "scene" / "navgrid.npz")
    inner = (ROOM[0] - 0.2) * (ROOM[1] - 0.2)
    assert inner - 2.5 < ng.area(1) < inner - 0.6, ng.area(1)   # minus the table (+ clearance)
    assert not ng.is_navigable(TABLE)
    path = ng.shortest_path((0.5, 0.5), (4.5, 3.5))
    assert ng.geodesic_distance((0.5, 0.5), (4.5, 3.5)) >= np.hypot(4.0, 3.0) - 0.05
    assert all(ng.is_navigable(p) for p in path)


def test_doorway_and_table_legs_are_not_sealed(unseen):
    d, _, cfg = unseen
    model = mujoco.MjModel.from_xml_path(str(d / "scene" / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    coll = np.array([0, 0, 0, 1, 0, 0], np.uint8)
    gid = np.zeros(1, np.int32)
    # Through the doorway: a ray from inside the room at 1 m height leaves without a hit.
    hit = mujoco.mj_ray(model, data, np.array([sum(DOOR) / 2, 1.0, 1.0]), np.array([0, -1.0, 0]), coll, 1, -1, gid)
    assert hit < 0 or hit > 1.5
    # Beside the doorway the wall blocks.
    hit = mujoco.mj_ray(model, data, np.array([1.0, 1.0, 1.0]), np.array([0, -1.0, 0]), coll, 1, -1, gid)
    assert 0.9 < hit < 1.1
    # Under the table top, between the legs, there is free space (a low robot band sees it):
    # the collision parts, without the skirt that makes the robot meet the top as a wall.
    hulls = []
    for g in range(model.ngeom):
        if model.geom_group[g] == 3 and model.geom(g).name.startswith("c"):
            m = model.geom_dataid[g]
            v = model.mesh_vert[model.mesh_vertadr[m]:model.mesh_vertadr[m] + model.mesh_vertnum[m]]
            hulls.append(v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g])  # mesh frame -> world
    floor = np.array([[[0, 0, 0], [5, 0, 0], [5, 4, 0]], [[0, 0, 0], [5, 4, 0], [0, 4, 0]]], float)
    low = build_navgrid(floor, hulls, 0.0, robot_radius=0.1, height_band=(0.03, 0.5))
    assert low.is_navigable(TABLE)
    assert not low.is_navigable((TABLE[0] + 0.55, TABLE[1] + 0.35))  # a leg


def test_the_robot_meets_a_table_top_where_the_grid_says_it_cannot_go(unseen, tmp_path):
    """The grid counts the table's whole footprint as occupied; without the skirt under its top the
    robot's chassis drives under it until the mast catches the edge and the base tips over, with
    the skirt the chassis is blocked at the edge like at a wall. The grid is the same either way."""
    import math

    from omegaconf import OmegaConf

    from suite.robot import DiffDrive, build_model, default_config

    d, _, cfg = unseen
    convert(d / "room.glb", tmp_path / "bare", None, OmegaConf.merge(cfg, {"collision": {"skirts": False}}))
    grids = [np.load(p / "navgrid.npz") for p in (d / "scene", tmp_path / "bare")]
    assert all(np.array_equal(grids[0][k], grids[1][k]) for k in grids[0].files)
    edge = TABLE[1] - 0.4                      # the top's near edge, between two legs
    ends = {}
    for name, scene in (("skirts", d / "scene"), ("bare", tmp_path / "bare")):
        rc = default_config()
        model = build_model(scene / "scene.xml", rc, allow_sliding=True)
        robot = DiffDrive(model, mujoco.MjData(model), rc, allow_sliding=True)
        robot.reset(TABLE[0], edge - 0.12, math.pi / 2)   # chassis 2 cm from the edge, facing it
        ends[name] = [robot.step(1) for _ in range(3)], robot.pose()
    results, pose = ends["skirts"]
    assert results[0].blocked and not any(r.failed for r in results)
    assert edge - 0.1 - 0.01 < pose[1] <= edge - 0.1 + 0.005   # the chassis at the edge, not under it
    results, pose = ends["bare"]
    assert pose[1] > edge and results[0].failed and results[0].reason.startswith("tipped")


def test_collision_parts_cover_the_concave_wall(unseen):
    d, _, cfg = unseen
    sm = load_mesh(d / "room.glb")
    by_size = {oid: np.ptp(sm.vertices[sm.face_object == oid].reshape(-1, 3), axis=0).max()
               for oid in np.unique(sm.face_object)}
    wall_id = max(by_size, key=by_size.get)  # the walls are the widest node (floor ties lose: it is split off later)
    walls = pieces_of(sm, np.flatnonzero(sm.face_object == wall_id))
    parts, reports = convex.decompose(walls, cfg.collision, 0.0, convex.default_cache_dir())
    assert [r.method for r in reports] == ["coacd"]
    assert convex.voxel_iou(walls, parts, pitch=0.05) >= 0.8


def test_coacd_cache_hit_gives_the_same_scene(unseen, tmp_path):
    d, first, cfg = unseen
    again = convert(d / "room.glb", tmp_path / "scene", None, cfg)
    assert again["coacd"]["runs"] == 0 and again["coacd"]["cache_hits"] == first["coacd"]["runs"]
    assert (tmp_path / "scene" / "scene.xml").read_bytes() == (d / "scene" / "scene.xml").read_bytes()


def test_generated_house_collision_fidelity(house):
    from scenes.fidelity import object_ious

    df = object_ious(house, pitch=0.03)
    assert len(df) >= 30
    assert df.iou.median() >= 0.8


# -- bad input --------------------------------------------------------------------------------

def test_unreadable_mesh(tmp_path):
    bad = tmp_path / "broken.glb"
    bad.write_bytes(b"this is not a gltf file")
    with pytest.raises(ConversionError, match="broken.glb"):
        convert(bad, tmp_path / "out", None, compose_config("convert").convert)
    with pytest.raises(ConversionError, match="does not exist"):
        load_mesh(tmp_path / "missing.ply")
    (tmp_path / "x.stl").write_text("solid x")
    with pytest.raises(ConversionError, match="unsupported mesh type"):
        load_mesh(tmp_path / "x.stl")
    (tmp_path / "scan.glb").mkdir()
    with pytest.raises(ConversionError, match=r"scan.glb: a folder; expected a mesh file \(.glb, .gltf, .obj, .ply\)"):
        load_mesh(tmp_path / "scan.glb")


def _edited_annotation(house: Path, tmp_path: Path, edit) -> Path:
    ann = json.loads((house / "house.json").read_text())
    edit(ann)
    p = tmp_path / "house.json"
    p.write_text(json.dumps(ann))
    for t in (house / "textures").iterdir():
        (tmp_path / "textures").mkdir(exist_ok=True)
        (tmp_path / "textures" / t.name).write_bytes(t.read_bytes())
    return p


def test_annotation_with_missing_faces(house, tmp_path):
    p = _edited_annotation(house, tmp_path, lambda a: a["objects"].append(
        {"id": 9999, "category": "chair", "fine_name": "ghost chair"}))
    with pytest.raises(ConversionError, match=r"house.json.*objects\[\d+\].*9999.*no faces"):
        convert(house / "house.ply", tmp_path / "out", p, compose_config("convert").convert)


def test_annotation_with_unknown_category(house, tmp_path):
    def edit(a):
        a["objects"][5]["category"] = "spaceship"
    p = _edited_annotation(house, tmp_path, edit)
    with pytest.raises(ConversionError, match=r"objects\[5\].*unknown category 'spaceship'.*chair"):
        convert(house / "house.ply", tmp_path / "out", p, compose_config("convert").convert)


def test_annotation_face_ranges_out_of_bounds(unseen, tmp_path):
    d, _, _ = unseen
    p = tmp_path / "ann.json"
    p.write_text(json.dumps({"objects": [{"id": 0, "category": "table", "faces": [0, 10 ** 7]}]}))
    with pytest.raises(ConversionError, match="names faces up to 10000000"):
        convert(d / "room.glb", tmp_path / "out", p, compose_config("convert").convert)


def test_annotation_not_json(house, tmp_path):
    p = tmp_path / "ann.json"
    p.write_text("{not json")
    with pytest.raises(ConversionError, match="ann.json: not valid JSON"):
        convert(house / "house.ply", tmp_path / "out", p, compose_config("convert").convert)


def test_cli_reports_bad_input_in_one_line(tmp_path):
    bad = tmp_path / "broken.obj"
    bad.write_bytes(b"\x00\x01garbage")
    r = subprocess.run([sys.executable, "-m", "scenes.convert", f"mesh={bad}", f"out={tmp_path / 'o'}"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    lines = [x for x in r.stderr.strip().splitlines() if x.strip() and "OpenGL_accelerate" not in x]
    assert len(lines) == 1 and "broken.obj" in lines[0], r.stderr


def test_cli_names_a_folder_given_as_the_mesh(tmp_path):
    (tmp_path / "scan").mkdir()
    r = subprocess.run([sys.executable, "-m", "scenes.convert", "mesh=scan", "out=o"], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == "error: scan: a folder; expected a mesh file (.glb, .gltf, .obj, .ply)"
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".gltf"])
def test_other_formats_convert(tmp_path, coacd_cache, suffix):
    """obj / plain ply (no per-face ids) / gltf go through the generic path."""
    scene = unseen_room()
    if suffix == ".gltf":
        scene.export(tmp_path / "room.gltf")
        up = "auto"
    else:
        merged = trimesh.util.concatenate([g for g in scene.dump()])
        merged.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))  # back to z-up
        merged.export(tmp_path / f"room{suffix}")
        up = "z"
    cfg = compose_config("convert", [f"convert.up={up}"]).convert
    summary = convert(tmp_path / f"room{suffix}", tmp_path / "scene", None, cfg)
    assert abs(summary["floor_z"]) < 1e-3
    ng = NavGrid.load(tmp_path / "scene" / "navgrid.npz")
    assert 12 < ng.area(1) < 18.5
    assert not ng.is_navigable(TABLE)


def test_semantic_ply_carries_the_annotation_ids(house):
    from plyfile import PlyData

    ply = PlyData.read(str(house / "house.ply"))
    face = ply["face"].data
    ann = json.loads((house / "house.json").read_text())
    ids = {o["id"] for o in ann["objects"]}
    assert set(np.unique(face["object_id"]).tolist()) == ids
    cats = {o["id"]: o["category"] for o in ann["objects"]}
    from scenes.categories import CLASS_ID
    for oid in list(ids)[:20]:
        got = np.unique(face["category_id"][face["object_id"] == oid])
        assert got.tolist() == [CLASS_ID[cats[oid]]]
    assert {"s", "t", "red"} <= set(ply["vertex"].data.dtype.names)
