"""The Matterport-like semantic mesh: one PLY for the whole house with per-face ids.

Like MP3D's house_segmentations, each face carries the id of the object it belongs to (and its
material and 27-class category for convenience); vertices carry UVs and a colour so any mesh
viewer shows something sensible. Faces do not share vertices, which keeps UVs per face and
lets the converter recover connected pieces by merging coincident positions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from plyfile import PlyData, PlyElement


def box_uv(vertices: np.ndarray, normals: np.ndarray, tile_m: float) -> np.ndarray:
    """Box-projection UVs for unshared-vertex triangles: project each face on its dominant plane.

    vertices (F, 3, 3), normals (F, 3); returns (F, 3, 2) in texture repeats (metres / tile_m).
    """
    axis = np.abs(normals).argmax(axis=1)
    uv = np.empty(vertices.shape[:2] + (2,), dtype=np.float64)
    for a, (u, v) in enumerate(((1, 2), (0, 2), (0, 1))):
        m = axis == a
        uv[m, :, 0] = vertices[m][:, :, u]
        uv[m, :, 1] = vertices[m][:, :, v]
    return uv / tile_m


@dataclass
class FaceSoup:
    """Triangles with per-face ids, the in-memory form of the semantic mesh."""
    vertices: np.ndarray      # (F, 3, 3) float32
    uv: np.ndarray            # (F, 3, 2) float32
    object_id: np.ndarray     # (F,) int32
    material_id: np.ndarray   # (F,) int32
    category_id: np.ndarray   # (F,) uint8
    segment_id: np.ndarray    # (F,) int32: one id per solid part, like MP3D's over-segmentation

    @property
    def n_faces(self) -> int:
        return len(self.object_id)


def soup_from_parts(parts: list[tuple[trimesh.Trimesh, int, int, int]], tile_m: dict[int, float]) -> FaceSoup:
    """parts: (mesh, object id, material id, category id)."""
    vs, uvs, oid, mid, cid, sid = [], [], [], [], [], []
    for k, (mesh, o, m, c) in enumerate(parts):
        tri = mesh.vertices[mesh.faces]
        uvs.append(box_uv(tri, mesh.face_normals, tile_m.get(m, 1.0)))
        vs.append(tri)
        n = len(mesh.faces)
        oid.append(np.full(n, o, np.int32))
        mid.append(np.full(n, m, np.int32))
        cid.append(np.full(n, c, np.uint8))
        sid.append(np.full(n, k, np.int32))
    return FaceSoup(np.concatenate(vs).astype(np.float32), np.concatenate(uvs).astype(np.float32),
                    np.concatenate(oid), np.concatenate(mid), np.concatenate(cid), np.concatenate(sid))


def write_ply(path: Path, soup: FaceSoup, colours: dict[int, tuple[int, int, int]]) -> None:
    """Binary little-endian PLY; written to a temp file and renamed so a crash leaves no half file."""
    f = soup.n_faces
    vert = np.empty(f * 3, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("s", "f4"), ("t", "f4"),
                                  ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    v = soup.vertices.reshape(-1, 3)
    vert["x"], vert["y"], vert["z"] = v[:, 0], v[:, 1], v[:, 2]
    uv = soup.uv.reshape(-1, 2)
    vert["s"], vert["t"] = uv[:, 0], uv[:, 1]
    lut = np.zeros((max(colours, default=0) + 1, 3), np.uint8)
    for k, rgb in colours.items():
        lut[k] = rgb
    rgb = np.repeat(lut[soup.material_id], 3, axis=0)
    vert["red"], vert["green"], vert["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    face = np.empty(f, dtype=[("vertex_indices", "i4", (3,)), ("object_id", "i4"), ("material_id", "i4"),
                              ("category_id", "u1"), ("segment_id", "i4")])
    face["vertex_indices"] = np.arange(f * 3, dtype=np.int32).reshape(f, 3)
    face["object_id"], face["material_id"], face["category_id"] = soup.object_id, soup.material_id, soup.category_id
    face["segment_id"] = soup.segment_id
    ply = PlyData([PlyElement.describe(vert, "vertex"), PlyElement.describe(face, "face")], byte_order="<",
                  comments=["mujoco-vln semantic mesh: per-face object_id, material_id, category_id, segment_id"])
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    ply.write(str(tmp))
    tmp.replace(path)
