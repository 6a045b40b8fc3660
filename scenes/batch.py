"""Build many houses in parallel processes, resumably: `python -m scenes.batch seeds=0-19 out=DIR`.

Each house is written to `DIR/house_SSSS.partial` and renamed when complete, so an
interrupted batch leaves only finished houses (plus a partial folder that is rebuilt). A
house counts as done when its folder has a `build.json` whose config hash matches the
current configuration; changing a setting rebuilds, re-running with the same one skips.
"""

from __future__ import annotations

import hashlib
import json
import logging
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf
from tqdm import tqdm

from scenes.convert import BUILD_STATS

log = logging.getLogger(__name__)


def parse_seeds(spec: Any) -> list[int]:
    """'0-19', '3,5,8', 7 or a list -> sorted unique seeds. A ValueError names what is wrong: a
    part that is not a number or range, an empty range ('5-2'), a negative seed (the generator
    takes whole numbers >= 0, as scenes.generate's seed=), or no seeds at all."""
    def whole(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)   # true/false would read as 1/0

    if whole(spec):
        out = {spec}
    elif isinstance(spec, (list, tuple, ListConfig)) and all(whole(s) for s in spec):
        out = set(spec)
    elif not isinstance(spec, str):
        raise ValueError(f"seeds: {spec!r}: expected a range or list of whole numbers, e.g. '0-19' or '1,4,9'")
    else:
        out = set()
        for part in spec.split(","):
            part = part.strip()
            if not part:
                continue
            try:
                lo, hi = (int(x) for x in part.split("-", 1)) if "-" in part else (int(part), int(part))
            except ValueError:
                raise ValueError(f"seeds: cannot parse {part!r}; expected e.g. '0-19' or '1,4,9'") from None
            if lo > hi:
                raise ValueError(f"seeds: {part!r} is an empty range; expected low-high with low <= high, e.g. '0-19'")
            out.update(range(lo, hi + 1))
    if not out:
        raise ValueError(f"seeds: {spec!r} names no seed; expected e.g. '0-19' or '1,4,9'")
    if min(out) < 0:
        raise ValueError(f"seeds: {min(out)}: expected a whole number >= 0 for each seed, e.g. '0-19' or '1,4,9'")
    return sorted(out)


def config_hash(cfg: DictConfig) -> str:
    data = {"house": OmegaConf.to_container(cfg.house, resolve=True),
            "convert": OmegaConf.to_container(cfg.convert, resolve=True)}
    data["convert"].pop("cache_dir", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def house_dir(out: Path, seed: int) -> Path:
    return Path(out) / f"house_{seed:04d}"


def is_done(out: Path, seed: int, chash: str) -> bool:
    p = house_dir(out, seed) / "build.json"
    try:
        return json.loads(p.read_text()).get("config_hash") == chash
    except (OSError, json.JSONDecodeError):
        return False


def _build_one(seed: int, out: str, cfg_yaml: str, chash: str) -> dict[str, Any]:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from scenes.generate import generate

    cfg = OmegaConf.create(cfg_yaml)
    d = house_dir(Path(out), seed)
    info = generate(seed, d, cfg)
    info["seed"] = seed
    info["config_hash"] = chash
    # how this build went (time, CoACD cache use) goes to the log; the file says what was built
    log.info("house %d: generate %.1f s, convert %.1f s, CoACD %s", seed, info["timing"]["generate_s"],
             info["timing"]["convert_s"], info.get("coacd"))
    record = {k: v for k, v in info.items() if k not in ("timing", *BUILD_STATS)}
    tmp = d / "build.json.tmp"
    tmp.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    tmp.replace(d / "build.json")
    return info


def build_many(seeds: list[int], out: Path, cfg: DictConfig, workers: int = 2, progress: bool = True) -> list[dict[str, Any]]:
    """Build every seed not already built with this config; returns the build infos of all seeds."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    chash = config_hash(cfg)
    todo = [s for s in seeds if not is_done(out, s, chash)]
    cfg_yaml = OmegaConf.to_yaml(OmegaConf.masked_copy(cfg, ["house", "convert"]))
    errors = []
    bar = tqdm(total=len(seeds), initial=len(seeds) - len(todo), desc="houses", disable=not progress, unit="house")
    if workers <= 1 or len(todo) <= 1:
        for s in todo:
            try:
                _build_one(s, str(out), cfg_yaml, chash)
            except Exception as e:  # keep building the others; report at the end
                errors.append((s, e))
            bar.update()
    else:
        # spawn, not fork: a fork after CoACD / BLAS / GL threads exist can deadlock the child.
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(_build_one, s, str(out), cfg_yaml, chash): s for s in todo}
            for f in as_completed(futures):
                try:
                    f.result()
                except Exception as e:
                    errors.append((futures[f], e))
                bar.update()
    bar.close()
    if errors:
        lines = "; ".join(f"seed {s}: {type(e).__name__}: {e}" for s, e in sorted(errors, key=lambda x: x[0]))
        raise RuntimeError(f"{len(errors)} of {len(todo)} houses failed: {lines}")
    return [json.loads((house_dir(out, s) / "build.json").read_text()) for s in seeds]


if __name__ == "__main__":
    from core.config import at_least, check_args, hydra_main
    from scenes.convert import OUTPUT_FOLDER
    from scenes.generate import check_settings

    @hydra_main("batch")
    def _main(cfg: Any) -> None:
        check_args(cfg, {"workers": at_least(1), "out": OUTPUT_FOLDER})
        try:
            seeds = parse_seeds(cfg.seeds)
        except ValueError as e:
            raise SystemExit(f"error: {e}") from None
        check_settings(cfg)
        infos = build_many(seeds, Path(cfg.out), cfg, int(cfg.workers))
        area = [i["navigable_m2"] for i in infos]
        print(f"{len(infos)} houses in {cfg.out}: navigable {min(area):.0f}-{max(area):.0f} m2, "
              f"objects {min(i['objects'] for i in infos)}-{max(i['objects'] for i in infos)}")

    _main()
