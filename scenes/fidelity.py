"""How faithful a converted scene's collision geometry is to its visual geometry.

Recomputes each object's convex parts with the scene's converter settings (from the CoACD
cache, so it is cheap after a build) and measures voxel volume IoU against the object's
solid pieces.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from core.config import compose_config
from scenes import convex
from scenes.convert import apply_annotation, detect_floor, load_mesh, pieces_of

SHELL = ("floor", "ceiling")


def object_ious(scene_dir: Path, pitch: float = 0.02, overrides: tuple[str, ...] = ()) -> pd.DataFrame:
    """One row per furniture / structure object: category, name, method(s), IoU."""
    scene_dir = Path(scene_dir)
    cfg = compose_config("convert", list(overrides)).convert
    meta = json.loads((scene_dir / "scene.json").read_text())
    sm = load_mesh(scene_dir / meta["summary"]["source"])
    if meta.get("annotation"):
        apply_annotation(sm, scene_dir / meta["annotation"])
    floor_z, _ = detect_floor(sm)
    rows = []
    for oid in sorted(set(np.unique(sm.face_object).tolist())):
        spec = sm.objects.get(oid)
        if spec is None or spec.name in SHELL:
            continue
        pieces = pieces_of(sm, np.flatnonzero(sm.face_object == oid))
        parts, reports = convex.decompose(pieces, cfg.collision, floor_z, convex.default_cache_dir())
        kept = [p for p, r in zip(pieces, reports) if r.method != "skipped"]
        if not kept:
            continue
        methods = sorted({r.method for r in reports if r.method != "skipped"})
        rows.append({"object": oid, "category": spec.category, "name": spec.name, "method": "+".join(methods),
                     "iou": round(convex.voxel_iou(kept, parts, pitch), 4)})
    return pd.DataFrame(rows)
