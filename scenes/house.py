"""The house annotation: our analogue of Matterport3D's house_segmentations.

A House holds rooms (floor polygons), doors and windows, objects (id, 27-class category,
fine name, attributes, pose, oriented box, room) and the material table. Its JSON is what the
converter reads next to the semantic mesh, what the instruction generator reads to name
landmarks, and what a user's own scan annotation must look like. Geometry (trimesh parts) is
carried alongside while a house is being built but never serialised here: the mesh file holds it.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from scenes.categories import CLASSES
from scenes.fileio import atomic_write

SCHEMA_VERSION = 1


@dataclass
class Material:
    id: int
    name: str              # e.g. "leather_red_0": also the texture file stem and MJCF asset name
    kind: str              # texture kind (scenes.materials)
    colour: str            # colour word
    rgb: tuple[int, int, int]
    texture: str           # PNG path relative to the annotation file
    specular: float = 0.3
    shininess: float = 0.3
    alpha: float = 1.0
    tile_m: float = 1.0


@dataclass
class HouseObject:
    id: int
    category: str
    fine_name: str
    room: int              # room index, -1 for things spanning rooms (walls between two rooms)
    position: tuple[float, float, float]     # footprint centre on the floor (or mount point)
    yaw: float             # radians, rotation about z of the prototype's +y front
    size: tuple[float, float, float]         # W, D, H in the object's frame
    attributes: dict[str, Any] = field(default_factory=dict)   # colour, material, shape
    kind: str = ""
    variant: str = ""
    landmark: str | None = None
    rooms: tuple[int, ...] = ()   # every room the object borders (walls, doors)
    parts: list[tuple[trimesh.Trimesh, int]] = field(default_factory=list, repr=False)

    def obb(self) -> dict[str, Any]:
        """Oriented box: centre, half extents in the object frame, yaw."""
        x, y, z = self.position
        w, d, h = self.size
        return {"centre": [round(x, 4), round(y, 4), round(z + h / 2, 4)],
                "half_extents": [round(w / 2, 4), round(d / 2, 4), round(h / 2, 4)],
                "yaw": round(self.yaw, 5)}

    def footprint(self, pad: float = 0.0) -> np.ndarray:
        """(4, 2) corners of the oriented footprint, grown by pad on every side."""
        w, d = self.size[0] / 2 + pad, self.size[1] / 2 + pad
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([[-w, -d], [w, -d], [w, d], [-w, d]])
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.position[:2])


@dataclass
class Room:
    id: int
    type: str
    name: str
    polygon: list[tuple[float, float]]
    floor_object: int = -1

    @property
    def area(self) -> float:
        p = np.asarray(self.polygon)
        return float(0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], 1)) - np.dot(p[:, 1], np.roll(p[:, 0], 1))))


@dataclass
class Door:
    id: int
    kind: str              # "door" | "opening" | "window"
    rooms: tuple[int, int]  # -1 = outside
    centre: tuple[float, float]
    width: float
    z0: float
    z1: float
    axis: str              # the wall runs along "x" or "y"
    object: int = -1       # the door / window object id, -1 for open-plan openings


@dataclass
class House:
    seed: int
    rooms: list[Room]
    doors: list[Door]
    objects: list[HouseObject]
    materials: list[Material]
    ceiling_height: float
    attribute_pairs: list[tuple[int, int]] = field(default_factory=list)
    mesh: str = "house.ply"

    def to_json(self) -> dict[str, Any]:
        def r(v: Any) -> Any:
            if isinstance(v, float):
                return round(v, 4)
            if isinstance(v, (list, tuple)):
                return [r(x) for x in v]
            if isinstance(v, dict):
                return {k: r(x) for k, x in v.items()}
            return v

        objects = []
        for o in self.objects:
            objects.append(r({
                "id": o.id, "category": o.category, "fine_name": o.fine_name, "kind": o.kind,
                "variant": o.variant, "room": o.room, "rooms": list(o.rooms), "landmark": o.landmark,
                "attributes": o.attributes, "position": list(o.position), "yaw": o.yaw,
                "size": list(o.size), "obb": o.obb(),
            }))
        return {
            "schema": SCHEMA_VERSION,
            "seed": self.seed,
            "mesh": self.mesh,
            "ceiling_height": r(self.ceiling_height),
            "categories": list(CLASSES),
            "rooms": [r({"id": x.id, "type": x.type, "name": x.name, "polygon": [list(p) for p in x.polygon],
                         "area": x.area, "floor_object": x.floor_object}) for x in self.rooms],
            "doors": [r(asdict(d)) for d in self.doors],
            "objects": objects,
            "materials": [r(asdict(m)) for m in self.materials],
            "attribute_pairs": [list(p) for p in self.attribute_pairs],
        }


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write JSON atomically with a stable layout so identical houses are byte-identical files."""
    atomic_write(path, json.dumps(data, indent=1, sort_keys=True) + "\n")
