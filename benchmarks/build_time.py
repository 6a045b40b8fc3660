"""House build time, cold (empty CoACD cache) and warm (cache hit).

    python benchmarks/build_time.py [--seeds 0,1,2]

Targets on 2 cores: cold <= 60 s, warm <= 10 s per house.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    os.environ["MUJOCO_VLN_CACHE"] = str(tmp / "cache")  # cold: an empty cache
    from scenes.generate import generate
    from core.config import compose_config

    cfg = compose_config("generate")
    ok = True
    print(f"{'seed':>4} {'cold s':>8} {'warm s':>8} {'coacd runs':>10} {'objects':>8} {'vis geoms':>9} {'col geoms':>9}")
    for s in [int(x) for x in args.seeds.split(",")]:
        t = time.perf_counter()
        info = generate(s, tmp / f"cold_{s}", cfg)
        cold = time.perf_counter() - t
        t = time.perf_counter()
        warm_info = generate(s, tmp / f"warm_{s}", cfg)
        warm = time.perf_counter() - t
        assert warm_info["coacd"]["runs"] == 0
        ok &= cold <= 60 and warm <= 10
        print(f"{s:>4} {cold:8.2f} {warm:8.2f} {info['coacd']['runs']:>10} {info['objects']:>8} "
              f"{info['visual_geoms']:>9} {info['collision_geoms']:>9}")
    print("targets (cold <= 60 s, warm <= 10 s):", "met" if ok else "NOT met")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
