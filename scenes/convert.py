"""Any triangle mesh (+ optional annotation) -> a MuJoCo scene with faithful collision geometry.

`python -m scenes.convert mesh=PATH out=DIR [annotation=PATH]`

The generator's houses go through this same path as a user's scan. With our annotation (the
house JSON, MP3D house_segmentations style) faces are grouped by their object ids; without
one, each mesh node (or connected component of a single-node mesh) becomes an `other`
object and the floor is found as the lowest large upward-facing surface. Visual geometry is
merged per (object, material) so the house renders with a few hundred draw calls; collision
is convex pieces in a hidden geom group; a geom -> object -> category map makes
segmentation renders give classes. The navigation grid and top-down semantic maps are built
from the same collision parts and written beside the MJCF.
"""

from __future__ import annotations

import json
import logging
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from core.config import Rule, one_of, positive_number
from core.io import file_sha256
from scenes import convex, mjcf, navgrid
from scenes.categories import CLASS_ID, CLASSES, class_id

log = logging.getLogger(__name__)
MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply")


class ConversionError(ValueError):
    """Bad input to the converter; the message names the file and the problem."""


#: A folder a command writes into: one that exists, or a path that does not exist yet (a file
#: there would only fail when the results are written, after the expensive part).
OUTPUT_FOLDER = Rule("a folder (or a path that does not exist yet), not a file",
                     lambda v: bool(v) and (Path(str(v)).is_dir() or not Path(str(v)).exists()))

#: What the conversion settings accept, checked by every command that converts a mesh before it
#: starts (a bad value otherwise stops it after the collision decomposition, with a traceback).
CONVERT_ARGS = {
    "convert.up": one_of("auto", "y", "z"),
    "convert.nav.robot_radius": Rule("a number of metres >= 0",
                                     lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0),
    "convert.nav.resolution": positive_number(),
}


@dataclass
class MaterialSpec:
    name: str
    rgba: tuple[float, float, float, float]
    texture: np.ndarray | None = None      # RGB uint8 image
    texture_file: Path | None = None       # or a PNG to copy
    specular: float = 0.3
    shininess: float = 0.3


@dataclass
class ObjectSpec:
    id: int
    category: str
    name: str


@dataclass
class SceneMesh:
    """Triangle soup with per-face object and material ids: what every input is turned into."""
    vertices: np.ndarray       # (F, 3, 3) world, z up
    uv: np.ndarray | None      # (F, 3, 2)
    face_object: np.ndarray    # (F,)
    face_material: np.ndarray  # (F,)
    materials: list[MaterialSpec]
    face_segment: np.ndarray | None = None  # (F,) solid-part ids when the mesh has them
    objects: dict[int, ObjectSpec] = field(default_factory=dict)


# -- loading ---------------------------------------------------------------------------------

def _y_up_to_z_up(v: np.ndarray) -> np.ndarray:
    return np.stack([v[..., 0], -v[..., 2], v[..., 1]], axis=-1)


def _load_ply_soup(path: Path) -> SceneMesh | None:
    """Our semantic PLY (per-face object_id); None when the PLY has no such face property."""
    from plyfile import PlyData

    ply = PlyData.read(str(path))
    face = ply["face"].data
    if "object_id" not in face.dtype.names:
        return None
    vert = ply["vertex"].data
    xyz = np.stack([vert["x"], vert["y"], vert["z"]], -1).astype(np.float64)
    idx = np.stack(face["vertex_indices"]).astype(np.int64)
    if idx.ndim != 2 or idx.shape[1] != 3:
        raise ConversionError(f"{path}: faces must be triangles")
    if idx.size and (idx.max() >= len(xyz) or idx.min() < 0):
        raise ConversionError(f"{path}: face vertex index out of range (mesh has {len(xyz)} vertices)")
    uv = None
    if "s" in vert.dtype.names:
        uv = np.stack([vert["s"], vert["t"]], -1).astype(np.float64)[idx]
    mat = face["material_id"].astype(np.int64) if "material_id" in face.dtype.names else np.zeros(len(idx), np.int64)
    n_mat = int(mat.max()) + 1 if len(mat) else 1
    rgb = np.stack([vert["red"], vert["green"], vert["blue"]], -1) if "red" in vert.dtype.names else None
    mats = []
    for k in range(n_mat):
        c = (0.7, 0.7, 0.7)
        if rgb is not None and (mat == k).any():
            c = tuple(float(x) / 255 for x in rgb[idx[mat == k][0, 0]])
        mats.append(MaterialSpec(f"mat{k}", (*c, 1.0)))
    seg = face["segment_id"].astype(np.int64) if "segment_id" in face.dtype.names else None
    return SceneMesh(xyz[idx], uv, face["object_id"].astype(np.int64), mat, mats, face_segment=seg)


def _load_trimesh_soup(path: Path, up: str) -> SceneMesh:
    """Any trimesh-readable mesh: each node (or connected component) becomes an object."""
    try:
        scene = trimesh.load(str(path), force="scene")
    except Exception as e:  # trimesh raises many types for bad files
        raise ConversionError(f"{path}: cannot read mesh ({type(e).__name__}: {e})") from None
    verts, uvs, fobj, fmat, mats = [], [], [], [], []
    mat_index: dict[int, int] = {}
    nodes = [n for n in scene.graph.nodes_geometry]
    if not nodes:
        raise ConversionError(f"{path}: no triangle geometry found")
    single = len(nodes) == 1
    next_obj = 0
    for node in sorted(nodes):
        tf, gname = scene.graph[node]
        geom = scene.geometry[gname]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        g = geom.copy()
        g.apply_transform(tf)
        tri = np.asarray(g.vertices)[g.faces]
        uv = None
        vis = g.visual
        spec = MaterialSpec(f"mat{len(mats)}", (0.7, 0.7, 0.7, 1.0))
        if isinstance(vis, trimesh.visual.texture.TextureVisuals):
            m = vis.material
            img = getattr(m, "baseColorTexture", None) or getattr(m, "image", None)
            if img is not None and vis.uv is not None and len(vis.uv) == len(g.vertices):
                spec.texture = np.asarray(img.convert("RGB"))
                uv = np.asarray(vis.uv)[g.faces]
            colour = getattr(m, "baseColorFactor", None)
            if colour is None:
                colour = getattr(m, "diffuse", None)
            if colour is not None:
                c = np.asarray(colour, float).ravel()
                c = c / 255.0 if c.max() > 1.0 else c
                spec.rgba = (float(c[0]), float(c[1]), float(c[2]), float(c[3]) if len(c) > 3 else 1.0)
        elif isinstance(vis, trimesh.visual.ColorVisuals) and vis.kind is not None:
            c = np.asarray(vis.face_colors, float).mean(0) / 255.0
            spec.rgba = (float(c[0]), float(c[1]), float(c[2]), 1.0)
        key = id(vis.material) if isinstance(vis, trimesh.visual.texture.TextureVisuals) else -1 - len(mats)
        if key not in mat_index:
            mat_index[key] = len(mats)
            spec.name = f"mat{len(mats)}"
            mats.append(spec)
        mid = mat_index[key]
        if single:
            labels = trimesh.graph.connected_component_labels(
                trimesh.Trimesh(g.vertices, g.faces, process=True).face_adjacency, node_count=len(g.faces))
            fobj.append(labels + next_obj)
            next_obj += int(labels.max()) + 1 if len(labels) else 0
        else:
            fobj.append(np.full(len(g.faces), next_obj))
            next_obj += 1
        verts.append(tri)
        uvs.append(uv if uv is not None else np.zeros(tri.shape[:2] + (2,)))
        fmat.append(np.full(len(g.faces), mid))
    if not verts:
        raise ConversionError(f"{path}: no triangle geometry found")
    v = np.concatenate(verts)
    if up == "y":
        v = _y_up_to_z_up(v)
    has_uv = any(m.texture is not None for m in mats)
    return SceneMesh(v, np.concatenate(uvs) if has_uv else None, np.concatenate(fobj), np.concatenate(fmat), mats)


def load_mesh(path: Path, up: str = "auto") -> SceneMesh:
    path = Path(path)
    if not path.exists():
        raise ConversionError(f"{path}: mesh file does not exist")
    if path.is_dir():
        raise ConversionError(f"{path}: a folder; expected a mesh file ({', '.join(MESH_SUFFIXES)})")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise ConversionError(f"{path}: unsupported mesh type {path.suffix!r}; expected one of {', '.join(MESH_SUFFIXES)}")
    if up == "auto":
        up = "y" if path.suffix.lower() in (".glb", ".gltf") else "z"
    if up not in ("y", "z"):
        raise ConversionError(f"up: expected 'auto', 'y' or 'z', got {up!r}")
    if path.suffix.lower() == ".ply":
        try:
            soup = _load_ply_soup(path)
        except ConversionError:
            raise
        except Exception as e:
            raise ConversionError(f"{path}: cannot read PLY ({type(e).__name__}: {e})") from None
        if soup is not None:
            if up == "y":
                soup.vertices = _y_up_to_z_up(soup.vertices)
            return soup
    return _load_trimesh_soup(path, up)


# -- annotation --------------------------------------------------------------------------------

def _require(d: dict, key: str, typ, where: str):
    if key not in d:
        raise ConversionError(f"{where}: missing key {key!r}")
    if not isinstance(d[key], typ):
        raise ConversionError(f"{where}: key {key!r} must be {getattr(typ, '__name__', typ)}, got {type(d[key]).__name__}")
    return d[key]


def apply_annotation(sm: SceneMesh, path: Path) -> dict[str, Any]:
    """Check an annotation against the mesh and take its objects and materials; returns the JSON."""
    path = Path(path)
    try:
        ann = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConversionError(f"{path}: annotation file does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ConversionError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(ann, dict):
        raise ConversionError(f"{path}: top level must be an object with 'objects'")
    objs = _require(ann, "objects", list, str(path))
    present = set(np.unique(sm.face_object).tolist())
    sm.objects = {}
    n_faces = len(sm.face_object)
    for k, o in enumerate(objs):
        where = f"{path}: objects[{k}]"
        if not isinstance(o, dict):
            raise ConversionError(f"{where}: must be an object")
        oid = _require(o, "id", int, where)
        cat = _require(o, "category", str, where)
        if cat not in CLASS_ID:
            raise ConversionError(f"{where}: unknown category {cat!r}; expected one of: {', '.join(CLASSES)}")
        if "faces" in o:  # explicit face ranges, for meshes without per-face ids
            faces = np.asarray(o["faces"], dtype=np.int64).ravel()
            if faces.size and (faces.min() < 0 or faces.max() >= n_faces):
                raise ConversionError(f"{where}: names faces up to {int(faces.max())} but {path.name}'s mesh has {n_faces} faces")
            sm.face_object[faces] = oid
            present.add(oid)
        if oid not in present:
            raise ConversionError(f"{where}: object id {oid} has no faces in the mesh (the mesh's faces carry no object_id {oid})")
        sm.objects[oid] = ObjectSpec(oid, cat, str(o.get("fine_name", o.get("name", cat))))
    missing = sorted(present - set(sm.objects))
    if missing:
        raise ConversionError(f"{path}: the mesh has faces with object ids {missing[:10]} that the annotation does not list")
    if "materials" in ann:
        mats = []
        for k, m in enumerate(_require(ann, "materials", list, str(path))):
            where = f"{path}: materials[{k}]"
            name = _require(m, "name", str, where)
            rgb = [c / 255 for c in m.get("rgb", (180, 180, 180))]
            tex = None
            if m.get("texture"):
                tex = (path.parent / m["texture"]).resolve()
                if not tex.exists():
                    raise ConversionError(f"{where}: texture file {tex} does not exist")
            mats.append(MaterialSpec(name, (*rgb, float(m.get("alpha", 1.0))), texture_file=tex,
                                     specular=float(m.get("specular", 0.3)), shininess=float(m.get("shininess", 0.3))))
        used = int(sm.face_material.max()) if len(sm.face_material) else -1
        if used >= len(mats):
            raise ConversionError(f"{path}: the mesh uses material id {used} but 'materials' has {len(mats)} entries")
        sm.materials = mats
    return ann


def detect_floor(sm: SceneMesh, bin_m: float = 0.02) -> tuple[float, np.ndarray]:
    """Floor height and mask of floor faces: the lowest level holding a large up-facing area."""
    v = sm.vertices
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    area = 0.5 * np.linalg.norm(n, axis=1)
    nz = n[:, 2] / np.maximum(2 * area, 1e-12)
    up = (nz > 0.95) & (area > 0)
    if not up.any():
        raise ConversionError("no upward-facing surface found: cannot detect a floor (is the mesh y-up? set up=y)")
    z = v[up, :, 2].mean(1)
    lo = z.min()
    bins = np.floor((z - lo) / bin_m).astype(int)
    hist = np.bincount(bins, weights=area[up])
    level = int(np.argmax(hist >= 0.25 * hist.max()))
    floor_z = float(lo + (level + 0.5) * bin_m)
    mask = np.zeros(len(v), bool)
    mask[np.flatnonzero(up)[np.abs(z - floor_z) <= bin_m * 1.5]] = True
    zs, w = v[mask, :, 2].mean(1), area[mask]
    k = np.argsort(zs)
    median = zs[k][np.searchsorted(np.cumsum(w[k]), 0.5 * w.sum())]  # area-weighted: rugs do not move it
    return float(median), mask


# -- conversion --------------------------------------------------------------------------------

def pieces_of(sm: SceneMesh, faces: np.ndarray) -> list[trimesh.Trimesh]:
    """Solid pieces of one object: its segments when the mesh has segment ids (our PLY, like
    MP3D's over-segmentation), else connected components split at non-manifold edges."""
    def soup(f: np.ndarray) -> trimesh.Trimesh:
        tri = sm.vertices[f]
        return trimesh.Trimesh(tri.reshape(-1, 3), np.arange(len(tri) * 3).reshape(-1, 3), process=False)

    if sm.face_segment is None:
        return convex.split_pieces(soup(faces))
    seg = sm.face_segment[faces]
    order = np.argsort(seg, kind="stable")
    out = []
    for g in np.split(order, np.flatnonzero(np.diff(seg[order])) + 1):
        out.extend(convex.split_pieces(soup(faces[g])))
    return out


#: Summary entries that describe one build (time spent, CoACD cache use), not the house:
#: returned and printed, never written into scene.json.
BUILD_STATS = ("coacd", "collision_s")


def convert(mesh: Path, out: Path, annotation: Path | None, cfg: Any) -> dict[str, Any]:
    """Convert a mesh (+ annotation) into out/scene.xml and friends; returns a summary."""
    t0 = time.perf_counter()
    mesh, out = Path(mesh), Path(out)
    sm = load_mesh(mesh, str(cfg.get("up", "auto")))
    ann = apply_annotation(sm, Path(annotation)) if annotation else None
    floor_z, floor_mask = detect_floor(sm)
    if ann is None:
        # Each node / component is an `other` object; floor faces become their own object.
        ids = np.unique(sm.face_object)
        sm.objects = {int(i): ObjectSpec(int(i), "other", f"object {int(i)}") for i in ids}
        fid = int(ids.max()) + 1
        sm.face_object = sm.face_object.copy()
        sm.face_object[floor_mask] = fid
        sm.objects[fid] = ObjectSpec(fid, "free_space", "floor")
        for i in ids:
            if not (sm.face_object == i).any():
                del sm.objects[int(i)]
    cache_dir = Path(cfg.cache_dir) if cfg.get("cache_dir") else convex.default_cache_dir()
    stats: dict[str, int] = {}
    hulls: list[tuple[int, np.ndarray]] = []
    reports = {}
    order = np.argsort(sm.face_object, kind="stable")
    bounds = np.flatnonzero(np.diff(sm.face_object[order])) + 1
    groups = np.split(order, bounds)
    obj_faces = {int(sm.face_object[g[0]]): g for g in groups if len(g)}
    obj_pieces = {oid: pieces_of(sm, obj_faces[oid]) for oid in sorted(obj_faces)}
    for oid in sorted(obj_faces):
        is_floor = sm.objects[oid].category == "free_space" and bool(floor_mask[obj_faces[oid]].any()) \
            and sm.objects[oid].name in ("floor", "ground")
        parts, rep = convex.decompose(obj_pieces[oid], cfg.collision, floor_z, cache_dir, stats, is_floor=is_floor)
        reports[oid] = rep
        hulls.extend((oid, p) for p in parts)
    t_collision = time.perf_counter() - t0

    out.mkdir(parents=True, exist_ok=True)
    skirts = navgrid.footprint_skirts([h for _, h in hulls], floor_z, tuple(cfg.nav.height_band),
                                      float(cfg.collision.flat_thickness)) if cfg.collision.skirts else None
    files = mjcf.write_scene(out, sm, obj_faces, hulls, floor_z, cfg, model_name=mesh.stem, skirts=skirts)

    # Navigation grid and top-down semantic maps from the same geometry.
    ng = navgrid.build_navgrid(sm.vertices[floor_mask], [h for _, h in hulls], floor_z,
                               robot_radius=float(cfg.nav.robot_radius), resolution=float(cfg.nav.resolution),
                               height_band=tuple(cfg.nav.height_band))
    ng.save(out / "navgrid.npz")
    pieces = []
    for oid in sorted(obj_faces):
        cid = class_id(sm.objects[oid].category)
        pieces.extend((np.asarray(p.vertices), cid, oid) for p in obj_pieces[oid])
    sem = {}
    for res in cfg.nav.semantic_resolutions:
        origin, shape = navgrid.grid_for(ng, float(res))
        classes, objects = navgrid.semantic_topdown(pieces, origin, shape, float(res), floor_z)
        tag = f"{int(round(float(res) * 100)):03d}"
        sem[f"classes_{tag}"], sem[f"objects_{tag}"] = classes, objects
        sem[f"origin_{tag}"] = np.asarray(origin)
    tmp = out / "semantic.tmp.npz"
    np.savez_compressed(tmp, **sem)
    tmp.replace(out / "semantic.npz")

    comp_areas = [ng.area(c) for c in range(1, int(ng.components.max()) + 1)]
    summary = {
        "source": str(mesh.name),
        "source_sha256": file_sha256(mesh),
        "floor_z": round(floor_z, 4),
        "objects": len(sm.objects),
        "rooms": len(ann.get("rooms", [])) if ann else 0,
        "visual_geoms": files["visual_geoms"],
        "collision_geoms": files["collision_geoms"],
        "skirt_geoms": files["skirt_geoms"],
        "navigable_m2": round(float(sum(comp_areas)), 3),
        "largest_component_m2": round(float(comp_areas[0]) if comp_areas else 0.0, 3),
        "components": len(comp_areas),
        "coacd": {"runs": stats.get("coacd_runs", 0), "cache_hits": stats.get("coacd_hits", 0)},
        "collision_s": round(t_collision, 3),
        "pieces": {m: sum(r.method == m for rep in reports.values() for r in rep)
                   for m in ("hull", "coacd", "flat", "skipped")},
    }
    scene = {
        "mjcf": "scene.xml",
        "navgrid": "navgrid.npz",
        "semantic": "semantic.npz",
        "annotation": Path(annotation).name if annotation else None,
        "categories": list(CLASSES),
        "objects": {str(o.id): {"category": o.category, "name": o.name} for o in sorted(sm.objects.values(), key=lambda o: o.id)},
        "geoms": files["geom_objects"],
        # what the house is, not how this build went: two builds of one house write the same file
        "summary": {k: v for k, v in summary.items() if k not in BUILD_STATS},
    }
    if annotation and Path(annotation).resolve().parent != out.resolve():
        shutil.copyfile(annotation, out / Path(annotation).name)
    from scenes.house import write_json
    write_json(out / "scene.json", scene)
    return summary


if __name__ == "__main__":
    from core.config import check_args, hydra_main

    @hydra_main("convert")
    def _main(cfg: Any) -> None:
        if not cfg.get("mesh") or not cfg.get("out"):
            raise SystemExit("usage: python -m scenes.convert mesh=PATH out=DIR [annotation=PATH]")
        check_args(cfg, {"out": OUTPUT_FOLDER, **CONVERT_ARGS})
        try:
            s = convert(Path(cfg.mesh), Path(cfg.out), Path(cfg.annotation) if cfg.get("annotation") else None, cfg.convert)
        except ConversionError as e:
            raise SystemExit(f"error: {e}")
        print(json.dumps(s, indent=1))

    _main()
