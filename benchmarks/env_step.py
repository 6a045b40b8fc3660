"""Env step speed vs the raw floor, and multi-process scaling.

    MUJOCO_GL=egl python benchmarks/env_step.py [--dataset r2r_mini] [--split val_unseen] [--steps 600]

Floor = the same actions executed directly on the robot (physics) plus one raw RGB-D render
(mjr_render + mjr_readPixels) of each resulting state, measured in the same run on the same
houses; a bare two-pass mujoco.Renderer is timed on the same states for comparison. The env step adds the dm_env
plumbing, observation assembly and bookkeeping; the target is step <= 1.3 x floor and >= 100
steps/s in one process, and >= 1.6 x that rate with 2 processes.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

ACTION_MIX = (0.0, 0.6, 0.2, 0.2)  # forward-heavy, like real episodes; STOP excluded


def _actions(n: int, seed: int) -> list[int]:
    rng = np.random.default_rng(seed)
    return [int(a) for a in rng.choice(4, size=n, p=ACTION_MIX)]


def measure(dataset: str, split: str, steps: int, seed: int = 0) -> dict[str, float]:
    import mujoco

    from suite import make

    env = make(dataset=dataset, split=split)
    eps = env.episodes
    acts = _actions(steps, seed)
    # Env: full dm_env steps with observations.
    env.reset(eps[0])
    k = 0
    env_t = 0.0
    for i, a in enumerate(acts):
        t = time.perf_counter()
        ts = env.step(a)
        env_t += time.perf_counter() - t
        if ts.last() or env.task.steps >= 80:  # resets are not steps: timed out of both loops
            k += 1
            env.reset(eps[k % len(eps)])
    env_s = env_t / steps
    # Floor: same actions straight on the robot + a bare renderer, same houses, same resets.
    house = env.task.house
    e = eps[0]
    house = env.house(e.scene_id)
    bare = mujoco.Renderer(house.physics.model.ptr, 224, 224)
    cam = mujoco.mj_name2id(house.physics.model.ptr, mujoco.mjtObj.mjOBJ_CAMERA, "robot/eye")
    house.robot.reset(e.start_position[0], e.start_position[1], e.start_yaw)
    t_phys = t_rend = t_one = 0.0
    k = 0
    data = house.physics.data.ptr
    n = 0
    for a in acts:
        t0 = time.perf_counter()
        house.robot.step(a)
        t1 = time.perf_counter()
        house.renderer.rgbd(data)       # raw one-pass render (mjr_render + mjr_readPixels)
        t2 = time.perf_counter()
        bare.update_scene(data, cam)
        bare.render()
        bare.enable_depth_rendering()
        bare.update_scene(data, cam)
        bare.render()
        bare.disable_depth_rendering()
        t3 = time.perf_counter()
        t_phys += t1 - t0
        t_one += t2 - t1
        t_rend += t3 - t2
        n += 1
        if n % 80 == 0:
            k += 1
            e = eps[k % len(eps)]
            house = env.house(e.scene_id)
            data = house.physics.data.ptr
            house.robot.reset(e.start_position[0], e.start_position[1], e.start_yaw)
    bare.close()
    one_pass = t_one / n
    env.close()
    return {"env_step_s": env_s, "physics_s": t_phys / n, "bare_render_s": t_rend / n, "one_pass_render_s": one_pass}


def _proc(args):
    dataset, split, steps, seed = args
    m = measure(dataset, split, steps, seed)
    return m["env_step_s"]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", default="r2r_mini")
    ap.add_argument("--split", default="val_unseen")
    ap.add_argument("--steps", type=int, default=600)
    a = ap.parse_args()
    m = measure(a.dataset, a.split, a.steps)
    floor = m["physics_s"] + m["one_pass_render_s"]
    floor_bare = m["physics_s"] + m["bare_render_s"]
    print(f"physics per action          {m['physics_s'] * 1e3:6.2f} ms")
    print(f"bare mujoco.Renderer RGB+D  {m['bare_render_s'] * 1e3:6.2f} ms (two passes)")
    print(f"one-pass RGB-D render       {m['one_pass_render_s'] * 1e3:6.2f} ms")
    print(f"floor (physics + one pass)  {floor * 1e3:6.2f} ms  -> {1 / floor:6.1f} steps/s")
    print(f"env.step (dm_env, obs)      {m['env_step_s'] * 1e3:6.2f} ms  -> {1 / m['env_step_s']:6.1f} steps/s   "
          f"ratio to floor {m['env_step_s'] / floor:.2f}x (target <= 1.3), to bare floor {m['env_step_s'] / floor_bare:.2f}x")
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        per = pool.map(_proc, [(a.dataset, a.split, a.steps, 1), (a.dataset, a.split, a.steps, 2)])
    rate2 = sum(1 / s for s in per)
    print(f"2 processes                 {rate2:6.1f} steps/s total  = {rate2 * m['env_step_s']:.2f}x one process (target >= 1.6)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
