"""Rendering speed: the suite's RGB-D renderer vs a bare mujoco.Renderer on the same model.

    MUJOCO_GL=egl python benchmarks/render_fps.py [SCENE_DIR] [--frames N]

Both render 224x224 RGB + depth from the same camera poses (1.25 m, random navigable points
and headings). The bare renderer needs two passes (RGB, then depth); the suite reads both from
one pass. The ratio shows the suite adds no hidden cost. Target: >= 100 RGB-D frames/s.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from scenes.navgrid import NavGrid  # noqa: E402
from scenes.render import FrameRenderer, load_scene  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args()
    scene = Path(args.scene) if args.scene else None
    if scene is None:
        from scenes.generate import generate
        from core.config import compose_config

        scene = Path(tempfile.mkdtemp()) / "house_0000"
        generate(0, scene, compose_config("generate"))
    model, meta = load_scene(scene)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ng = NavGrid.load(scene / "navgrid.npz")
    rng = np.random.default_rng(0)
    poses = [(float(x), float(y), ng.floor_z + 1.25, float(rng.uniform(-np.pi, np.pi))) for x, y in ng.sample_free(rng, 50)]
    n = args.frames
    suite = FrameRenderer(model)
    for p in poses[:5]:
        suite.look(*p)
        suite.rgbd(data)

    def fps(render) -> float:
        """Frames per second of `render()` over the same n camera poses."""
        t = time.perf_counter()
        for i in range(n):
            suite.look(*poses[i % len(poses)])
            render()
        return n / (time.perf_counter() - t)

    bare = mujoco.Renderer(model, 224, 224)

    def bare_render():
        bare.update_scene(data, suite.camera)
        bare.render()

    fps_suite = fps(lambda: suite.rgbd(data))
    fps_seg = fps(lambda: suite.segmentation(data))
    fps_rgb = fps(bare_render)
    bare.enable_depth_rendering()
    fps_depth = fps(bare_render)
    fps_bare = 1.0 / (1.0 / fps_rgb + 1.0 / fps_depth)
    visual = sum(1 for g in range(model.ngeom) if model.geom_group[g] in (1, 2))
    print(f"scene: {scene}  ({visual} visual geoms, {model.ngeom - visual} collision geoms, 224x224)")
    print(f"bare mujoco.Renderer   RGB only          {fps_rgb:7.1f} fps")
    print(f"bare mujoco.Renderer   depth only        {fps_depth:7.1f} fps")
    print(f"bare mujoco.Renderer   RGB + depth       {fps_bare:7.1f} fps (two passes)")
    print(f"suite FrameRenderer    RGB + depth       {fps_suite:7.1f} fps (one pass)   ratio vs bare RGB+D {fps_suite / fps_bare:.2f}x, "
          f"vs bare RGB alone {fps_suite / fps_rgb:.2f}x")
    print(f"suite FrameRenderer    segmentation      {fps_seg:7.1f} fps")
    print("target >= 100 RGB-D fps:", "met" if fps_suite >= 100 else "NOT met")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
