"""Precision and cost of the robot's discrete actions executed through the physics.

    python benchmarks/robot_precision.py [SCENE_DIR ...] [key=value ...] [--forward N] [--turn N] [--seed S]

(key=value overrides the robot config, e.g. physics.substeps=3.)

Without scene directories it generates 3 small houses into a temporary directory. From free
poses sampled on each house's navgrid it runs random action sequences (MOVE_FORWARD only where the
path ahead is navigable with a margin, so every measured move is in free space; TURN_LEFT /
TURN_RIGHT otherwise) until N forward and N turn actions are measured, and reports, per action
and relative to the actual pose before the action:

* forward: |advance - 0.25 m|, |lateral offset|, |heading change|   (targets 1 cm, 1 cm, 0.5 deg)
* turn:    |yaw change - 15 deg|, base displacement                  (targets 0.5 deg, 1 cm)
* wall time of DiffDrive.step (physics + controller, no rendering): median target <= 3 ms.

Exit status 0 when every target is met.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenes.navgrid import NavGrid  # noqa: E402
from suite.robot import DiffDrive, build_model, default_config  # noqa: E402

TARGETS = {"fwd_err_m": 0.01, "lat_err_m": 0.01, "fwd_yaw_deg": 0.5, "turn_err_deg": 0.5, "turn_disp_m": 0.01,
           "median_ms": 3.0}


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def path_clear(ng: NavGrid, x: float, y: float, yaw: float, length: float, step: float = 0.05) -> bool:
    """Every point on the segment of `length` ahead of (x, y) along yaw is navigable (free)."""
    s = np.arange(0.0, length + 1e-9, step)
    pts = np.stack([x + s * math.cos(yaw), y + s * math.sin(yaw)], 1)
    return bool(np.all(ng.is_navigable(pts)))


def measure(scene_dir: Path, cfg, n_forward: int, n_turn: int, rng: np.random.Generator,
            episode_len: int = 12, margin: float = 0.2) -> dict[str, list[float]]:
    """Run random free-space action sequences in one house; per-action errors and timings."""
    ng = NavGrid.load(scene_dir / "navgrid.npz")
    model = build_model(scene_dir / "scene.xml", cfg, allow_sliding=False)
    data = mujoco.MjData(model)
    robot = DiffDrive(model, data, cfg, allow_sliding=False)
    out: dict[str, list[float]] = {k: [] for k in ("fwd_err_m", "lat_err_m", "fwd_yaw_deg", "turn_err_deg",
                                                   "turn_disp_m", "ms", "steps", "fwd_ms", "turn_ms",
                                                   "fwd_steps", "turn_steps")}
    out["collided"] = []
    out["failed"] = []
    nf = nt = 0
    turn = math.radians(float(cfg.turn_deg))
    ahead = float(cfg.forward_m) + margin
    while nf < n_forward or nt < n_turn:
        # a start pose with free space ahead (in a random direction) and around
        for _ in range(1000):
            x, y = ng.sample_free(rng, 1)[0]
            yaw = float(rng.uniform(-math.pi, math.pi))
            if path_clear(ng, x, y, yaw, ahead):
                break
        robot.reset(float(x), float(y), yaw)
        for _ in range(episode_len):
            x0, y0, yaw0 = robot.pose()
            tx, ty, tyaw = robot.target
            want_fwd = nf < n_forward and (nt >= n_turn or rng.random() < 0.5)
            if want_fwd and path_clear(ng, x0, y0, yaw0, ahead) and path_clear(ng, tx, ty, tyaw, ahead):
                action = 1
            elif nt < n_turn or nf < n_forward:
                action = int(rng.integers(2, 4))
            else:
                break
            t0 = time.perf_counter()
            res = robot.step(action)
            dt = (time.perf_counter() - t0) * 1e3
            x1, y1, yaw1 = robot.pose()
            out["ms"].append(dt)
            out["steps"].append(res.physics_steps)
            out["collided"].append(float(res.collided))
            out["failed"].append(float(res.failed))
            if res.failed:
                break
            dx, dy = x1 - x0, y1 - y0
            if action == 1:
                adv = dx * math.cos(yaw0) + dy * math.sin(yaw0)
                lat = -dx * math.sin(yaw0) + dy * math.cos(yaw0)
                out["fwd_err_m"].append(abs(adv - float(cfg.forward_m)))
                out["lat_err_m"].append(abs(lat))
                out["fwd_yaw_deg"].append(abs(math.degrees(_wrap(yaw1 - yaw0))))
                out["fwd_ms"].append(dt)
                out["fwd_steps"].append(res.physics_steps)
                nf += 1
            else:
                sgn = 1.0 if action == 2 else -1.0
                out["turn_err_deg"].append(abs(math.degrees(_wrap(yaw1 - yaw0 - sgn * turn))))
                out["turn_disp_m"].append(math.hypot(dx, dy))
                out["turn_ms"].append(dt)
                out["turn_steps"].append(res.physics_steps)
                nt += 1
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenes", nargs="*", help="scene directories, and robot-config overrides key=value")
    ap.add_argument("--forward", type=int, default=300, help="forward actions in total")
    ap.add_argument("--turn", type=int, default=300, help="turn actions in total")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cfg = default_config([a for a in args.scenes if "=" in a])
    scenes = [Path(a) for a in args.scenes if "=" not in a]
    tmp = None
    if not scenes:
        from scenes.generate import generate
        from core.config import compose_config

        tmp = tempfile.TemporaryDirectory(prefix="robot_precision_")
        gcfg = compose_config("generate", ["house.max_rooms=5"])
        for s in (1, 2, 3):
            d = Path(tmp.name) / f"house_{s}"
            generate(s, d, gcfg)
            scenes.append(d)
    rng = np.random.default_rng(args.seed)
    agg: dict[str, list[float]] = {}
    k = len(scenes)
    for i, sd in enumerate(scenes):
        nf = args.forward // k + (1 if i < args.forward % k else 0)
        nt = args.turn // k + (1 if i < args.turn % k else 0)
        r = measure(sd, cfg, nf, nt, rng)
        for key, v in r.items():
            agg.setdefault(key, []).extend(v)
    ok_all = True
    print(f"scenes: {len(scenes)}  forward actions: {len(agg['fwd_err_m'])}  turn actions: {len(agg['turn_err_deg'])}"
          f"  timestep {cfg.physics.timestep * 1e3:g} ms x {cfg.physics.substeps} substeps")
    print(f"{'metric':<16}{'mean':>10}{'p95':>10}{'max':>10}{'target':>10}  met")
    for key, unit in (("fwd_err_m", "cm"), ("lat_err_m", "cm"), ("fwd_yaw_deg", "deg"), ("turn_err_deg", "deg"),
                      ("turn_disp_m", "cm")):
        v = np.asarray(agg[key])
        sc = 100.0 if unit == "cm" else 1.0
        ok = bool(v.max() <= TARGETS[key])
        ok_all &= ok
        print(f"{key + ' (' + unit + ')':<16}{v.mean() * sc:10.3f}{np.percentile(v, 95) * sc:10.3f}{v.max() * sc:10.3f}"
              f"{TARGETS[key] * sc:10.2f}  {'yes' if ok else 'NO'}")
    ms = np.asarray(agg["ms"])
    med = float(np.median(ms))
    ok = med <= TARGETS["median_ms"]
    ok_all &= ok
    print(f"ms/action: median {med:.2f}  p95 {np.percentile(ms, 95):.2f}  max {ms.max():.2f}  "
          f"(forward median {np.median(agg['fwd_ms']):.2f}, turn median {np.median(agg['turn_ms']):.2f})"
          f"  target median <= {TARGETS['median_ms']:g}  {'yes' if ok else 'NO'}")
    st = np.asarray(agg["steps"])
    print(f"physics steps/action: median {np.median(st):.0f}  max {st.max():.0f}  (forward median "
          f"{np.median(agg['fwd_steps']):.0f}, turn median {np.median(agg['turn_steps']):.0f}; cap {cfg.done.max_steps})")
    nfail, ncol = int(sum(agg["failed"])), int(sum(agg["collided"]))
    print(f"failed actions: {nfail}  collided actions: {ncol}  (free space: both should be 0)")
    ok_all &= nfail == 0 and ncol == 0
    print("ALL TARGETS MET" if ok_all else "SOME TARGETS NOT MET")
    if tmp is not None:
        tmp.cleanup()
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
