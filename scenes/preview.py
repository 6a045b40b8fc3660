"""`python -m scenes.preview scene=DIR`: a labelled top-down map and a few first-person frames.

The top-down PNG shows the 27-class semantic map, the navigable area (robot-centre free
space) as a hatch, room names and object labels; the frames PNG has RGB | depth |
segmentation rows from random navigable poses at camera height. Both are what a person
checks before trusting a scene.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from scenes.categories import CLASS_COLOURS, CLASSES
from scenes.fileio import reading
from scenes.navgrid import NavGrid

#: The files of a scene folder a preview reads (scenes.generate and scenes.convert write them).
SCENE_FILES = ("scene.json", "scene.xml", "navgrid.npz", "semantic.npz")


def missing_file(scene_dir: Path) -> str | None:
    """What keeps ``scene_dir`` from being previewed, as one line, or None: checked before any
    picture is drawn, so a wrong folder is named, not a traceback from deep in the loaders."""
    make = "make one with python -m scenes.generate or python -m scenes.convert"
    if not scene_dir.is_dir():
        return f"scene={scene_dir}: not a folder; expected a scene folder ({make})"
    for name in SCENE_FILES:
        if not (scene_dir / name).is_file():
            return f"{scene_dir / name}: missing; scene= expects a scene folder ({make})"
    return None


def topdown(scene_dir: Path, scale: int = 4) -> np.ndarray:
    """RGB image of the semantic map at the nav-grid resolution, labelled."""
    scene_dir = Path(scene_dir)
    ng = NavGrid.load(scene_dir / "navgrid.npz")
    with reading(scene_dir / "semantic.npz"), np.load(scene_dir / "semantic.npz") as z:
        tag = f"{int(round(ng.resolution * 100)):03d}"
        classes = z[f"classes_{tag}"]
    img = np.array(CLASS_COLOURS, np.uint8)[classes]
    free = ng.free
    hatch = (np.add.outer(np.arange(free.shape[0]), np.arange(free.shape[1])) % 6) < 2
    img[free & hatch] = (0.5 * img[free & hatch] + 0.5 * np.array([60, 170, 60])).astype(np.uint8)
    img = np.flipud(img)  # rows grow with y: put +y at the top of the picture
    img = cv2.resize(img, (img.shape[1] * scale // 2, img.shape[0] * scale // 2), interpolation=cv2.INTER_NEAREST)
    s = scale / 2

    def px(x: float, y: float) -> tuple[int, int]:
        j = (x - ng.origin[0]) / ng.resolution
        i = (y - ng.origin[1]) / ng.resolution
        return int(j * s), int((free.shape[0] - i) * s)

    with reading(scene_dir / "scene.json"):
        meta = json.loads((scene_dir / "scene.json").read_text())
    ann_name = meta.get("annotation")
    font = cv2.FONT_HERSHEY_SIMPLEX
    if ann_name and (scene_dir / ann_name).exists():
        with reading(scene_dir / ann_name):
            ann = json.loads((scene_dir / ann_name).read_text())
        for o in ann["objects"]:
            if o["category"] in ("structure", "free_space") and o.get("landmark") is None:
                continue
            x, y = o["position"][:2]
            label = " ".join(w for w in (o["attributes"].get("colour"), o["attributes"].get("material")) if w)
            cv2.putText(img, f"{o['fine_name']}", px(x, y), font, 0.3, (0, 0, 0), 1, cv2.LINE_AA)
            if label:
                p = px(x, y)
                cv2.putText(img, label, (p[0], p[1] + 10), font, 0.28, (40, 40, 40), 1, cv2.LINE_AA)
        for r in ann["rooms"]:
            poly = np.array(r["polygon"])
            c = poly.mean(0)
            p = px(c[0], c[1])
            cv2.putText(img, r["name"].upper(), (p[0] - 30, p[1]), font, 0.45, (255, 255, 255), 3, cv2.LINE_AA)
            cv2.putText(img, r["name"].upper(), (p[0] - 30, p[1]), font, 0.45, (0, 0, 120), 1, cv2.LINE_AA)
    # Legend of the classes present.
    present = [c for c in np.unique(classes) if c > 0]
    legend = np.full((14 * len(present) + 6, 170, 3), 255, np.uint8)
    for k, c in enumerate(present):
        cv2.rectangle(legend, (4, 4 + 14 * k), (14, 14 + 14 * k), tuple(int(v) for v in CLASS_COLOURS[c]), -1)
        cv2.putText(legend, CLASSES[c], (20, 13 + 14 * k), font, 0.38, (0, 0, 0), 1, cv2.LINE_AA)
    h = max(img.shape[0], legend.shape[0])
    canvas = np.full((h, img.shape[1] + legend.shape[1], 3), 255, np.uint8)
    canvas[: img.shape[0], : img.shape[1]] = img
    canvas[: legend.shape[0], img.shape[1]:] = legend
    return canvas


def frames(scene_dir: Path, n: int = 4, seed: int = 0, size: int = 224, height: float = 1.25) -> np.ndarray:
    """Rows of RGB | depth | segmentation at n random navigable poses."""
    import mujoco

    from scenes.render import FrameRenderer, load_scene

    with reading(Path(scene_dir) / "scene.xml"):
        model, meta = load_scene(scene_dir)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ng = NavGrid.load(Path(scene_dir) / "navgrid.npz")
    rng = np.random.default_rng(seed)
    rows = []
    with FrameRenderer(model, size, size) as r:
        r.set_labels(meta["geoms"])
        for (x, y) in ng.sample_free(rng, n):
            r.look(float(x), float(y), ng.floor_z + height, float(rng.uniform(-np.pi, np.pi)))
            rgb, depth = r.rgbd(data)
            cls, _ = r.segmentation(data)
            d = (np.clip(depth / 10.0, 0, 1) * 255).astype(np.uint8)
            rows.append(np.concatenate([rgb, np.stack([d] * 3, -1), np.array(CLASS_COLOURS, np.uint8)[cls]], 1))
    return np.concatenate(rows, 0)


def preview(scene_dir: Path, out: Path | None = None, n_frames: int = 4, seed: int = 0) -> list[Path]:
    """Draw both pictures, then write them: a scene that cannot be read leaves no output folder."""
    scene_dir = Path(scene_dir)
    out = Path(out) if out else scene_dir / "preview"
    images = [topdown(scene_dir), frames(scene_dir, n_frames, seed)]
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "topdown.png", out / "frames.png"]
    for path, img in zip(paths, images):
        cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    return paths


if __name__ == "__main__":
    from core.config import INTEGER, at_least, check_args, existing_path, hydra_main

    @hydra_main("preview")
    def _main(cfg: Any) -> None:
        if not cfg.get("scene"):
            raise SystemExit("usage: python -m scenes.preview scene=DIR [out=DIR] [frames=N]")
        check_args(cfg, {"scene": existing_path("house folder"), "frames": at_least(1), "seed": INTEGER})
        problem = missing_file(Path(cfg.scene))
        if problem:
            raise SystemExit(f"error: {problem}")
        try:
            paths = preview(Path(cfg.scene), Path(cfg.out) if cfg.get("out") else None, int(cfg.frames), int(cfg.seed))
        except ValueError as e:
            raise SystemExit(f"error: {e}") from None
        for p in paths:
            print(p)

    _main()
