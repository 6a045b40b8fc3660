"""Evaluation throughput vs number of workers, local process pool and Ray, on one machine.

    MUJOCO_GL=egl python benchmarks/scaling.py [--workers 1,2,4] [--episodes 48] [--agent random]

Each cell is a full ``suite.run`` evaluation (``suite.run.evaluate``) of the same episodes of
r2r_mini's train split (many houses, so workers get whole houses) into a fresh output folder:
env steps per second end to end, worker start-up included, and the speed-up over one local
worker. Metrics of every cell must be identical (checked; a mismatch is printed). Beyond the
machine's cores the numbers show oversubscription, not scaling.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", default="1,2,4")
    ap.add_argument("--episodes", type=int, default=48)
    ap.add_argument("--agent", default="random")
    ap.add_argument("--backends", default="local,ray")
    a = ap.parse_args()

    from core.config import compose_config
    from suite.run import evaluate

    rows, ref, base = [], None, None
    with tempfile.TemporaryDirectory() as tmp:
        for backend in a.backends.split(","):
            for k in map(int, a.workers.split(",")):
                cfg = compose_config("run", [f"agent={a.agent}", "split=train", f"episodes={a.episodes}",
                                             f"num_envs={k}", f"backend={backend}",
                                             f"results_store={tmp}/results.sqlite"])
                m = evaluate(cfg, Path(tmp) / f"{backend}_{k}")
                wall = m.pop("_wall_s")
                steps = m["steps"] * m["num_episodes"]
                if ref is None:
                    ref, base = m, steps / wall
                rows.append((backend, k, steps / wall, steps / wall / base, m == ref))
    print(f"{'backend':<8}{'workers':>8}{'env steps/s':>14}{'speed-up':>10}  same metrics")
    for backend, k, sps, up, same in rows:
        print(f"{backend:<8}{k:>8}{sps:>14.1f}{up:>10.2f}  {same}")
    print(f"({os.cpu_count()} CPUs; end to end incl. worker start-up; agent {a.agent}, {a.episodes} episodes)")


if __name__ == "__main__":
    main()
