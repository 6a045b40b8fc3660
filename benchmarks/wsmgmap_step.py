"""WS-MGMap evaluation speed and its per-step costs, measured in one run.

    MUJOCO_GL=egl python benchmarks/wsmgmap_step.py [--episodes 4] [--max-steps 150] [--device cpu|cuda]

Runs the released agent (agents/checkpoints/wsmgmap_r2r_mini.pt, or ``--checkpoint``) on
val_unseen episodes and reports env steps/s of the whole loop (env step + agent), next to the
env step alone, and the cost of the pieces on the same frames: U-Net forward, projection
(scatter-max into the 240 x 240 global map), the egocentric crop, one network decision and
one local-planner call. Target (issue 5): >= 15 env steps/s in one process on the CPU.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import torch  # noqa: E402


def _ms(fn, n: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    if torch.cuda.is_available():
        torch.cuda.synchronize()
    return (time.perf_counter() - t) / n * 1000


def measure(device: str = "cpu", episodes: int = 4, max_steps: int = 150, checkpoint: str | None = None,
            threads: int = 1) -> dict[str, float]:
    """Run the agent on val_unseen episodes; the loop's env steps/s and each piece's ms."""
    torch.set_num_threads(threads)
    from agents.encoders import normalise_rgb
    from agents.wsmgmap import WSMGMapAgent
    from core.config import compose_config
    from suite.env import VLNEnv, env_config
    from suite.datasets import load_split

    cfg = compose_config("run", ["split=val_unseen", f"env.max_steps={max_steps}"])
    root, eps, gt = load_split(cfg)
    eps = eps[:: max(1, len(eps) // episodes)][:episodes]
    env = VLNEnv(eps, root / "scenes", env_config(cfg, 0), gt=gt)
    agent = WSMGMapAgent(checkpoint=checkpoint, device=device, threads=threads)

    # 1. The whole loop.
    steps, t_env, t0 = 0, 0.0, time.perf_counter()
    frames = []
    for ep in eps:
        ts = env.reset(ep)
        agent.reset(env.current_episode)
        while not ts.last():
            act = agent.act(ts.observation)
            t1 = time.perf_counter()
            ts = env.step(act)
            t_env += time.perf_counter() - t1
            steps += 1
            if len(frames) < 8 and steps % 7 == 0:
                frames.append(ts.observation)
    wall = time.perf_counter() - t0
    env.close()

    # 2. The pieces, on recorded frames.
    p = agent.perception
    obs = frames[-1]
    x = normalise_rgb(torch.from_numpy(obs["rgb"].copy())[None].to(p.device))
    with torch.no_grad():
        out = p.unet(x)
    depth = torch.from_numpy(obs["depth"][..., 0].copy())[None].to(p.device)
    pose = torch.as_tensor(obs["pose"])[None].to(p.device)
    with torch.no_grad():
        unet_ms = _ms(lambda: p.unet(x), 10)
        proj_ms = _ms(lambda: p.mapper.update(out[p.layer], depth, pose), 20)
        crop_ms = _ms(lambda: p.mapper.egocentric(pose), 20)
        feats = p.features(obs)
        from agents.wsmgmap import Stepper

        st = Stepper(agent.net, np.asarray([5, 6, 7, 8, 9]), agent.device)
        net_ms = _ms(lambda: st(feats), 10)
    agent.occ.update(obs["depth"][..., 0], obs["pose"])
    occ_ms = _ms(lambda: agent.occ.update(obs["depth"][..., 0], obs["pose"]), 20)
    target = np.asarray(obs["pose"][:2]) + np.array([2.5, 0.5])
    plan_ms = _ms(lambda: agent.local.act(np.asarray(obs["pose"]), target), 20)

    return {"episodes": len(eps), "steps": steps, "loop_steps_per_s": steps / wall, "env_steps_per_s": steps / t_env,
            "unet_ms": unet_ms, "projection_ms": proj_ms, "crop_ms": crop_ms,
            "map_update_ms": unet_ms + proj_ms + crop_ms, "decision_ms": net_ms, "occupancy_ms": occ_ms,
            "planner_ms": plan_ms, "map_every": int(agent.control["map_every"]),
            "decision_every": int(agent.control["decision_every"])}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--max-steps", type=int, default=150)
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    r = measure(a.device, a.episodes, a.max_steps, a.checkpoint, a.threads)
    steps = r["steps"]
    print(f"device {a.device}, {a.threads} thread(s), {r['episodes']} val_unseen episodes, {steps} steps")
    print(f"  WS-MGMap loop:  {r['loop_steps_per_s']:6.1f} env steps/s  ({1000 / r['loop_steps_per_s']:.1f} ms/step)")
    print(f"  env step alone: {r['env_steps_per_s']:6.1f} steps/s  ({1000 / r['env_steps_per_s']:.1f} ms/step)")
    print(f"  map update (every {r['map_every']} steps): U-Net {r['unet_ms']:.1f} ms + projection "
          f"{r['projection_ms']:.1f} ms + egocentric crop {r['crop_ms']:.1f} ms = {r['map_update_ms']:.1f} ms")
    print(f"  decision (every {r['decision_every']} steps): network {r['decision_ms']:.1f} ms")
    print(f"  every step: occupancy {r['occupancy_ms']:.2f} ms + local planner {r['planner_ms']:.2f} ms")


if __name__ == "__main__":
    main()
