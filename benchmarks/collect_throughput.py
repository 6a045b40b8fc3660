"""Teacher-forcing collection throughput: the trainer's collection with and without path sharing.

    python benchmarks/collect_throughput.py [--agents cma wsmgmap] [--dataset r2r_mini] [--split val_seen]

Runs the shared trainer's teacher-forcing stage (``python -m suite.train``, one epoch) twice on
the same episodes, in this process, one after the other: ``collect.share_paths=false`` (every
episode simulated and its frames encoded, the path before sharing) and ``true`` (each path
simulated once, its other instructions stored as cache aliases). The stage takes the whole
split, as teacher forcing at VLN-CE's scale does (``schedule.tf.episodes=null``), so every
path comes with all its instructions (r2r_mini: 3). It prints, per agent and path, the
episodes, the simulated ones, the cached trajectory steps per second (what the learning loop
consumes), the simulated env steps per second and the ratio of the two paths, and checks that
both caches hold the same trajectories. DAgger collection (the policy acts, so each
instruction's trajectory is its own) is unchanged and not measured here.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402


def collect(agent: str, dataset: str, data_dir: str, split: str, share: bool, run_dir: Path) -> dict:
    """The teacher-forcing collection record of one trainer run (one training epoch)."""
    from agents.trainer import train
    from core.config import compose_config

    cfg = compose_config("train", [f"agent={agent}", f"dataset={dataset}", f"data_dir={data_dir}", f"run_dir={run_dir}",
                                   f"schedule.tf.splits=[{split}]", "schedule.tf.episodes=null",
                                   "schedule.tf.epochs=1", "schedule.dagger.iterations=0", "progress=false",
                                   "tensorboard=false", "threads=1", f"collect.share_paths={str(share).lower()}"])
    return train(cfg)["collect"][0]


def same_caches(a: Path, b: Path) -> bool:
    from agents.cache import TrajectoryCache

    ca, cb = TrajectoryCache(a, readonly=True), TrajectoryCache(b, readonly=True)
    try:
        return len(ca) == len(cb) and all(x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x)
                                          for x, y in zip(ca, cb))
    finally:
        ca.close()
        cb.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--agents", nargs="+", default=["cma", "wsmgmap"])
    ap.add_argument("--dataset", default="r2r_mini")
    ap.add_argument("--data-dir", default="data")
    ap.add_argument("--split", default="val_seen", help="the episodes collected (whole split)")
    a = ap.parse_args()
    print(f"{'agent':<9}{'path':<16}{'episodes':>9}{'simulated':>10}{'traj steps':>11}{'wall s':>8}"
          f"{'traj steps/s':>13}{'env steps/s':>12}")
    with tempfile.TemporaryDirectory() as tmp:
        for agent in a.agents:
            rec = {}
            for share in (False, True):
                rec[share] = r = collect(agent, a.dataset, a.data_dir, a.split, share, Path(tmp) / f"{agent}_{share}")
                label = "shared paths" if share else "every episode"
                print(f"{agent:<9}{label:<16}{r['episodes']:>9}{r['simulated']:>10}{r['steps']:>11}"
                      f"{r['wall_s']:>8.0f}{r['trajectory_steps_per_s']:>13.1f}{r['env_steps_per_s']:>12.1f}",
                      flush=True)
            same = same_caches(Path(tmp) / f"{agent}_False" / "cache.lmdb", Path(tmp) / f"{agent}_True" / "cache.lmdb")
            ratio = rec[True]["trajectory_steps_per_s"] / rec[False]["trajectory_steps_per_s"]
            print(f"{agent:<9}ratio shared / every episode: {ratio:.2f}x cached trajectory steps per second; "
                  f"caches identical: {same}", flush=True)


if __name__ == "__main__":
    main()
