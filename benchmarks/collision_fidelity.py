"""Collision fidelity: per-object volume IoU (voxels) of the convex parts vs the visual solid.

    python benchmarks/collision_fidelity.py [SCENE_DIR ...]   (default: builds seed 0 in a temp dir)

Prints the distribution over objects and the worst objects, and whether the median meets 0.8.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenes.fidelity import object_ious  # noqa: E402


def main(argv: list[str]) -> int:
    dirs = [Path(a) for a in argv]
    if not dirs:
        from scenes.generate import generate
        from core.config import compose_config

        tmp = Path(tempfile.mkdtemp())
        generate(0, tmp / "house_0000", compose_config("generate"))
        dirs = [tmp / "house_0000"]
    frames = [object_ious(d) for d in dirs]
    df = pd.concat(frames, ignore_index=True)
    print(f"objects: {len(df)}   volume IoU median {df.iou.median():.3f}   mean {df.iou.mean():.3f}   "
          f"p10 {df.iou.quantile(0.1):.3f}   min {df.iou.min():.3f}")
    print("by method:", df.groupby("method").iou.agg(["count", "median"]).round(3).to_dict("index"))
    print("worst objects:")
    print(df.nsmallest(8, "iou").to_string(index=False))
    ok = df.iou.median() >= 0.8
    print("median >= 0.8:", "yes" if ok else "NO")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
