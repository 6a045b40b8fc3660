"""The GPU path next to the CPU path, measured in one run: rendering fps, WS-MGMap env steps/s and
map-update ms, training steps/s.

    MUJOCO_GL=egl python benchmarks/gpu_path.py [--episodes 2] [--batches 3] [--frames 200]

Models and map projection run on each torch device (cpu, and cuda when torch sees one); the
renderer is the one EGL gives this process (Mesa llvmpipe on a CPU machine, the NVIDIA driver
on a GPU machine; its GL_RENDERER string is printed), so env steps/s in both columns use it.
Without CUDA the GPU column says so and the CPU numbers are still measured. Issue 7.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402


def render_fps(frames: int) -> tuple[float, str]:
    """RGB-D frames/s of the suite renderer in the first val_unseen house, and the GL renderer."""
    from scenes.navgrid import NavGrid
    from scenes.render import FrameRenderer, load_scene
    from core.config import compose_config
    from suite.datasets import load_split

    root, eps, _ = load_split(compose_config("run", ["split=val_unseen"]))
    scene = root / "scenes" / eps[0].scene_id
    model, _ = load_scene(scene)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    grid = NavGrid.load(scene / "navgrid.npz")
    rng = np.random.default_rng(0)
    poses = [(float(x), float(y), grid.floor_z + 1.25, float(rng.uniform(-np.pi, np.pi)))
             for x, y in grid.sample_free(rng, 50)]
    r = FrameRenderer(model)
    try:
        from OpenGL import GL

        gl = GL.glGetString(GL.GL_RENDERER).decode()
    except Exception as exc:  # the string is informative only
        gl = f"unknown ({type(exc).__name__})"
    for p in poses[:5]:
        r.look(*p)
        r.rgbd(data)
    t = time.perf_counter()
    for i in range(frames):
        r.look(*poses[i % len(poses)])
        r.rgbd(data)
    return frames / (time.perf_counter() - t), gl


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=2, help="val_unseen episodes of the WS-MGMap loop")
    ap.add_argument("--max-steps", type=int, default=120)
    ap.add_argument("--batches", type=int, default=3, help="training batches per agent")
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    import train_throughput
    import wsmgmap_step

    fps, gl = render_fps(a.frames)
    devices = ["cpu", "cuda"] if torch.cuda.is_available() else ["cpu"]
    rows: dict[str, dict[str, str]] = {}
    for d in devices:
        w = wsmgmap_step.measure(d, a.episodes, a.max_steps, None, a.threads)
        col = {"WS-MGMap loop env steps/s": f"{w['loop_steps_per_s']:.1f}",
               "env step alone steps/s": f"{w['env_steps_per_s']:.1f}",
               "map update ms (U-Net + projection + crop)": f"{w['map_update_ms']:.1f}",
               "  U-Net ms": f"{w['unet_ms']:.1f}", "  projection ms": f"{w['projection_ms']:.1f}",
               "decision ms": f"{w['decision_ms']:.1f}"}
        for agent, size, unit in (("cma", "mini", "traj-steps/s"), ("wsmgmap", "mini", "rows/s"),
                                  ("wsmgmap", "paper", "rows/s")):
            sps, _ = train_throughput.measure(agent, d, a.batches, size)
            name = agent if agent == "cma" else f"wsmgmap ({'wsmgmap_mini' if size == 'mini' else 'wsmgmap'})"
            col[f"training {name} {unit}"] = f"{sps:.0f}"
        rows[d] = col
    if "cuda" not in rows:
        rows["cuda"] = {k: "n/a" for k in rows["cpu"]}
        note = "no CUDA device visible to torch: GPU column not measured"
    else:
        note = torch.cuda.get_device_name(0)
    print(f"rendering (suite FrameRenderer, RGB-D 224x224): {fps:.1f} fps on GL_RENDERER = {gl}")
    print(f"torch {torch.__version__}, {a.threads} CPU thread(s); GPU: {note}")
    width = max(len(k) for k in rows["cpu"])
    print(f"{'':<{width}}  {'CPU':>10}  {'GPU':>10}")
    for k in rows["cpu"]:
        print(f"{k:<{width}}  {rows['cpu'][k]:>10}  {rows['cuda'][k]:>10}")


if __name__ == "__main__":
    main()
