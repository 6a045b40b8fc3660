"""Print constraints.txt: the installed versions of this package's dependency closure.

Run after a deliberate upgrade (`python scripts/lock.py > constraints.txt`), then re-measure the
numbers in README / docs: a published number holds for the versions that produced it.
"""

from __future__ import annotations

import importlib.metadata as md
import re

from packaging.requirements import Requirement

EXTRAS = ("test", "ray", "gym")


def closure(name: str, extras: tuple[str, ...] = ()) -> dict[str, str]:
    """{normalised name: version} of `name` and everything it requires (with `extras`)."""
    seen: dict[str, str] = {}

    def walk(dist_name: str, dist_extras: tuple[str, ...]) -> None:
        key = re.sub(r"[-_.]+", "-", dist_name).lower()
        if key in seen:
            return
        try:
            dist = md.distribution(dist_name)
        except md.PackageNotFoundError:
            return
        seen[key] = dist.version
        for r in dist.requires or []:
            req = Requirement(r)
            if req.marker is None or any(req.marker.evaluate({"extra": e}) for e in ("",) + dist_extras):
                walk(req.name, ())

    walk(name, extras)
    return seen


if __name__ == "__main__":
    versions = closure("mujoco-vln", EXTRAS)
    for k in ("mujoco-vln", "setuptools"):   # the package itself; the build backend
        versions.pop(k, None)
    print("# The package versions this project is tested with (CI and the numbers in README / docs).")
    print("# scripts/setup.sh installs with `-c constraints.txt`; regenerate after a deliberate upgrade")
    print("# (python scripts/lock.py > constraints.txt) and re-measure. torch: the CPU build's version.")
    for k, v in sorted(versions.items()):
        print(f"{k}=={v.split('+')[0]}")
