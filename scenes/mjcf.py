"""Writing the MJCF scene: merged visual meshes, hidden convex collision geoms, textures, lights.

Visual geoms are in group 1, translucent ones (glass) in group 2: MuJoCo draws translucent
geoms without writing depth, so the depth image sees through glass as many real depth
sensors do, while collision still blocks. Software rendering cost is dominated by draw calls, so visual triangles are merged into one
mesh per (object, material); collision parts are inline convex meshes in geom group 3, which
the default visual options hide. Near/far planes are set explicitly because MuJoCo scales
them with `statistic/extent`: in a 20 m house the default near plane would clip a chair
15 cm from the camera. The output is a pure function of the inputs (fixed number formats,
sorted iteration), so the same house gives a byte-identical scene.
"""

from __future__ import annotations

import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from scenes.categories import class_id


def _num(x: float, digits: int) -> str:
    s = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _fmt(a: Any, digits: int = 5) -> str:
    return " ".join(_num(float(x), digits) for x in np.asarray(a, np.float64).ravel())


def write_obj(path: Path, tri: np.ndarray, uv: np.ndarray | None) -> None:
    """Unshared-vertex triangles as OBJ (v, optional vt, f), fixed precision for byte stability."""
    v = tri.reshape(-1, 3)
    lines = ["# mujoco-vln visual mesh"]
    lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in v]
    n = len(v)
    if uv is not None:
        lines += [f"vt {s:.5f} {t:.5f}" for s, t in uv.reshape(-1, 2)]
        lines += [f"f {i}/{i} {i + 1}/{i + 1} {i + 2}/{i + 2}" for i in range(1, n + 1, 3)]
    else:
        lines += [f"f {i} {i + 1} {i + 2}" for i in range(1, n + 1, 3)]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def write_scene(out: Path, sm: Any, obj_faces: dict[int, np.ndarray], hulls: list[tuple[int, np.ndarray]],
                floor_z: float, cfg: Any, model_name: str = "scene",
                skirts: list[np.ndarray | None] | None = None) -> dict[str, Any]:
    """Write out/scene.xml, out/meshes/*.obj and out/textures/*.png. ``skirts[i]``, when given and
    not None, is the prism filling under collision part ``hulls[i]`` (navgrid.footprint_skirts),
    written as a collision geom named after the part (``s<object>_<k>`` under ``c<object>_<k>``)."""
    out = Path(out)
    mdir, tdir = out / "meshes", out / "textures"
    if mdir.exists():
        shutil.rmtree(mdir)
    mdir.mkdir(parents=True)
    tdir.mkdir(exist_ok=True)
    lo = sm.vertices.reshape(-1, 3).min(0)
    hi = sm.vertices.reshape(-1, 3).max(0)
    extent = float(np.linalg.norm(hi - lo))
    centre = (lo + hi) / 2
    vis = cfg.visual

    root = ET.Element("mujoco", model=str(model_name))
    ET.SubElement(root, "compiler", angle="radian", meshdir="meshes", texturedir="textures", autolimits="true")
    ET.SubElement(root, "option", timestep=str(cfg.physics.timestep), integrator=str(cfg.physics.integrator))
    ET.SubElement(root, "statistic", extent=f"{extent:.3f}", center=_fmt(centre, 3))
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", fovy=str(vis.fovy), offwidth=str(vis.offwidth), offheight=str(vis.offheight))
    ET.SubElement(visual, "quality", shadowsize=str(0 if not vis.shadows else 2048), offsamples=str(vis.offsamples))
    # znear / zfar are fractions of the extent.
    ET.SubElement(visual, "map", znear=f"{float(vis.near) / extent:.6f}", zfar=f"{float(vis.far) / extent:.6f}")
    ET.SubElement(visual, "headlight", ambient=_fmt([vis.ambient] * 3, 3), diffuse=_fmt([vis.headlight] * 3, 3),
                  specular="0.1 0.1 0.1")
    ET.SubElement(visual, "rgba", haze="0 0 0 1")
    default = ET.SubElement(root, "default")
    dv = ET.SubElement(default, "default", attrib={"class": "visual"})
    ET.SubElement(dv, "geom", contype="0", conaffinity="0", group="1", type="mesh")
    dc = ET.SubElement(default, "default", attrib={"class": "collision"})
    ET.SubElement(dc, "geom", contype="1", conaffinity="1", group="3", type="mesh", condim="3",
                  friction=_fmt(cfg.physics.friction, 3), rgba="0.6 0.3 0.3 1")
    asset = ET.SubElement(root, "asset")
    world = ET.SubElement(root, "worldbody")
    for k, d in enumerate(vis.lights):
        ET.SubElement(world, "light", name=f"sun{k}", directional="true", castshadow="true" if vis.shadows else "false",
                      pos=_fmt([centre[0], centre[1], floor_z + 10.0], 3), dir=_fmt(d, 3),
                      diffuse=_fmt([vis.sun] * 3, 3), specular="0.05 0.05 0.05")

    used_mats = sorted(set(int(m) for m in np.unique(sm.face_material)))
    for k in used_mats:
        m = sm.materials[k]
        attrs = {"name": m.name, "specular": f"{m.specular:.3f}", "shininess": f"{m.shininess:.3f}", "reflectance": "0"}
        tex_file = None
        if m.texture_file is not None:
            tex_file = f"{m.name}.png"
            dst = tdir / tex_file
            if Path(m.texture_file).resolve() != dst.resolve():
                shutil.copyfile(m.texture_file, dst)
        elif m.texture is not None and sm.uv is not None:
            tex_file = f"{m.name}.png"
            cv2.imwrite(str(tdir / tex_file), cv2.cvtColor(np.ascontiguousarray(m.texture), cv2.COLOR_RGB2BGR))
        if tex_file:
            ET.SubElement(asset, "texture", name=f"tex_{m.name}", type="2d", file=tex_file)
            attrs["texture"] = f"tex_{m.name}"
            attrs["rgba"] = _fmt([1, 1, 1, m.rgba[3]], 3)
        else:
            attrs["rgba"] = _fmt(m.rgba, 3)
        ET.SubElement(asset, "material", attrib=attrs)

    geom_objects = []
    n_vis = 0
    for oid in sorted(obj_faces):
        faces = obj_faces[oid]
        cid = class_id(sm.objects[oid].category)
        mats = sm.face_material[faces]
        for mk in sorted(set(int(x) for x in np.unique(mats))):
            sel = faces[mats == mk]
            name = f"o{oid}_m{mk}"
            uv = sm.uv[sel] if sm.uv is not None else None
            write_obj(mdir / f"{name}.obj", sm.vertices[sel], uv)
            ET.SubElement(asset, "mesh", name=name, file=f"{name}.obj", inertia="shell")
            extra = {"group": "2"} if sm.materials[mk].rgba[3] < 1.0 else {}
            ET.SubElement(world, "geom", name=name, attrib={"class": "visual", **extra}, mesh=name,
                          material=sm.materials[mk].name)
            geom_objects.append([name, oid, cid])
            n_vis += 1
    counts: dict[int, int] = {}
    skirts = skirts if skirts is not None else [None] * len(hulls)
    for (oid, pts), skirt in zip(hulls, skirts, strict=True):
        k = counts.get(oid, 0)
        counts[oid] = k + 1
        for name, v in ((f"c{oid}_{k}", pts), (f"s{oid}_{k}", skirt)):
            if v is not None:
                ET.SubElement(asset, "mesh", name=name, vertex=_fmt(v, 4))
                ET.SubElement(world, "geom", name=name, attrib={"class": "collision"}, mesh=name)
    ET.indent(root, space=" ")
    xml = ET.tostring(root, encoding="unicode")
    tmp = out / "scene.xml.tmp"
    tmp.write_text(xml + "\n")
    os.replace(tmp, out / "scene.xml")
    return {"visual_geoms": n_vis, "collision_geoms": len(hulls), "skirt_geoms": sum(v is not None for v in skirts),
            "geom_objects": geom_objects}
