"""Build a dataset: houses -> viewpoint graphs -> paths -> instructions -> oracle GT -> splits.

`python -m suite.build dataset=r2r_mini` (the embedded default) or `dataset=r2r`.

Stages, each resumable: (1) houses with the scenes batch builder; (2) one shard per house,
built in parallel processes, holding that house's episodes of every split and their oracle
ground truth simulated with the real robot (so GT actions replay to GT locations); (3) the
merge, which builds the vocabulary from train instructions and writes VLN-CE files. Re-running
with the same configuration rebuilds nothing; the outputs are byte-identical across builds.
"""

from __future__ import annotations

import hashlib
import json
import logging
import multiprocessing
import os
import re
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf
from tqdm import tqdm

from scenes.batch import config_hash
from scenes.fileio import atomic_write
from suite.episodes import (FRAME, Episode, Vocab, canonical_position, canonical_yaw, path_length, read_json_gz,
                            sample_paths, sample_walks, viewpoint_graph, write_json_gz)

log = logging.getLogger(__name__)
SPLITS = ("train", "val_seen", "val_unseen", "test", "train_aug", "rxr_val_unseen")
SPLIT_GROUP = {"train": "train", "val_seen": "train", "train_aug": "train", "val_unseen": "val_unseen",
               "rxr_val_unseen": "val_unseen", "test": "test"}
EVAL_SPLITS = ("val_seen", "val_unseen", "test", "rxr_val_unseen")
STYLE = {"train": "r2r", "val_seen": "r2r", "val_unseen": "r2r", "test": "r2r", "train_aug": "envdrop",
         "rxr_val_unseen": "rxr"}


def dataset_dir(cfg: DictConfig) -> Path:
    return Path(cfg.data_dir) / "datasets" / str(cfg.dataset.name)


def _hash(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


#: The contact rule the oracle's GT is simulated under: the default track's. A dataset is one
#: dataset whichever rule a run then evaluates under, so the build ignores `env.allow_sliding`.
#: Runs read only the GT locations (nDTW's reference); the GT actions replay exactly under this
#: rule (tests/test_benchmark.py), not under the other, where the expert's grazes of door frames
#: play out differently. An evaluation path is kept only if the expert solves it under both rules.
GT_ALLOW_SLIDING = True


#: The dataset format: bumped when the houses, episodes or GT a build writes change for the same
#: settings. A dataset of another format is rebuilt before use (stale houses and shards only);
#: runs and trained models record the format, and the tables rank only runs of this one.
#: 7: a hidden skirt under every collision part that floats inside the robot's height band.
FORMAT = 7


def dataset_format(root: Path) -> int | None:
    """The format a built dataset folder records in its dataset.json (None: not built, or older
    than formats were recorded)."""
    try:
        return json.loads((root / "dataset.json").read_text()).get("format")
    except (OSError, json.JSONDecodeError, AttributeError):
        return None


def shard_config(cfg: DictConfig) -> dict[str, Any]:
    d = OmegaConf.to_container(cfg.dataset, resolve=True)
    env = OmegaConf.to_container(cfg.env, resolve=True)
    env["allow_sliding"] = GT_ALLOW_SLIDING
    # format: bump when shard contents change for the same settings (stale shards are rebuilt);
    # "scenes": the houses' build settings, so rebuilt houses get their expert GT simulated again.
    return {"format": FORMAT, "scenes": config_hash(cfg), "dataset": {k: d[k] for k in ("seed", "paths_per_house", "instructions_per_path", "graph")},
            "env": env, "robot": OmegaConf.to_container(cfg.robot, resolve=True)}


def simulate_gt(env, episode: Episode, max_steps: int) -> dict[str, Any]:
    """Run the shortest-path expert in the simulator; its actions replay to its locations."""
    from suite.oracle import OracleAgent

    ts = env.reset(episode)
    agent = OracleAgent()
    agent.bind(env)
    agent.reset(env.current_episode)
    actions = []
    while not ts.last() and len(actions) < max_steps:
        a = agent.act(ts.observation)
        actions.append(a)
        ts = env.step(a)
    oracle = env.oracle()
    return {"locations": env.trajectory, "actions": actions, "forward_steps": int(sum(a == 1 for a in actions)),
            "success": bool(env.task.stopped and oracle.distance_to_goal(np.array(env.trajectory[-1][:2])) < 3.0)}


def build_shard(house: str, scenes_dir: str, split_counts: dict[str, int], instr_counts: dict[str, int],
                seed: int, graph_cfg: dict, env_cfg_yaml: str, out: str) -> str:
    """All episodes of one house (every split it serves) with their GT, into out (json.gz)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from scenes.navgrid import NavGrid
    from suite.env import VLNEnv
    from suite.instructions import describe

    d = Path(scenes_dir) / house
    ann = json.loads((d / "house.json").read_text())
    ng = NavGrid.load(d / "navgrid.npz")
    hseed = int(hashlib.sha256(f"{seed}:{house}".encode()).hexdigest()[:8], 16)
    rng = np.random.default_rng(hseed)
    doors = [x["centre"] for x in ann["doors"] if x["kind"] != "window"]
    graph = viewpoint_graph(ng, rng, spacing=graph_cfg["spacing"], max_edge=graph_cfg["max_edge"],
                            doorways=doors, detour=graph_cfg["detour"])
    env_cfg = OmegaConf.create(env_cfg_yaml)
    other_cfg = OmegaConf.merge(env_cfg, {"allow_sliding": not env_cfg.allow_sliding})
    records: dict[str, list[dict[str, Any]]] = {}
    used: set[tuple[int, int]] = set()
    env = None
    for split, n_paths in split_counts.items():
        style = STYLE[split]
        if split == "rxr_val_unseen":
            paths = sample_walks(graph, rng, n_paths * 2)
        else:
            paths = sample_paths(graph, rng, n_paths * 2, exclude=used)
        out_split = []
        for nodes in paths:
            if len(out_split) >= n_paths:
                break
            pts = graph.nodes[nodes]
            start, goal = pts[0], pts[-1]
            first = pts[1] - pts[0]
            yaw = canonical_yaw(float(np.arctan2(first[1], first[0]) + rng.normal(0, np.radians(30))))
            ref = [canonical_position((x, y, ng.floor_z)) for x, y in pts]
            geo = ng.geodesic_distance(start, goal)
            if not np.isfinite(geo):
                continue
            ep = Episode("0", 0, house, ref[0], yaw, ref[-1], 3.0, float(geo), "", [], ref)
            if env is None:
                env = VLNEnv([ep], Path(scenes_dir), env_cfg, render=False)
                other = VLNEnv([ep], Path(scenes_dir), other_cfg, render=False)
            gt = simulate_gt(env, ep, int(env_cfg.max_steps))
            # both tracks evaluate on the same episodes, so the expert must solve them under either rule
            if not (gt["success"] and (split not in EVAL_SPLITS
                                       or simulate_gt(other, ep, int(env_cfg.max_steps))["success"])):
                log.warning("%s: expert failed on a %s path; resampling", house, split)
                continue
            instrs = []
            for _ in range(int(instr_counts[split])):
                ins = describe(ann, pts, rng, style=style)
                instrs.append({"text": ins.text, "landmarks": ins.landmarks, "attribute_needed": ins.attribute_needed,
                               "style": ins.style})
            if split != "rxr_val_unseen":
                used.add((nodes[0], nodes[-1]))
            out_split.append({"nodes": [int(k) for k in nodes], "start": ep.start_position, "yaw": yaw,
                              "goal": ep.goal, "geodesic": round(float(geo), 4), "reference_path": ref,
                              "path_length": round(path_length(pts), 4), "instructions": instrs,
                              "gt": {k: gt[k] for k in ("locations", "actions", "forward_steps")}})
        records[split] = out_split
    if env is not None:
        env.close()
        other.close()
    write_json_gz(Path(out), {"house": house, "graph": {"nodes": graph.nodes.round(4).tolist(),
                                                         "edges": [[a, b, round(w, 4)] for a, b, w in graph.edges]},
                              "splits": records})
    return house


def build(cfg: DictConfig, progress: bool = True) -> Path:
    """Build (or finish building) the dataset described by cfg.dataset; returns its folder."""
    from scenes.batch import build_many, house_dir
    from suite.instructions import tokenize

    root = dataset_dir(cfg)
    scenes_dir = root / "scenes"
    groups = {g: [int(s) for s in cfg.dataset.houses[g]] for g in ("train", "val_unseen", "test")}
    seeds = sorted({s for v in groups.values() for s in v})
    build_many(seeds, scenes_dir, cfg, workers=int(cfg.dataset.workers), progress=progress)

    shard_dir = root / "shards"
    shard_dir.mkdir(parents=True, exist_ok=True)
    sc = shard_config(cfg)
    chash = _hash(sc)
    from suite.env import env_config

    env_cfg = env_config(cfg)
    env_cfg.allow_sliding = GT_ALLOW_SLIDING
    env_cfg_yaml = OmegaConf.to_yaml(env_cfg)
    jobs = []
    for group, house_seeds in groups.items():
        splits = [s for s in SPLITS if SPLIT_GROUP[s] == group]
        for s in house_seeds:
            house = house_dir(scenes_dir, s).name
            out = shard_dir / f"{house}.{chash}.json.gz"
            if out.exists():
                continue
            jobs.append((house, str(scenes_dir), {k: int(cfg.dataset.paths_per_house[k]) for k in splits},
                         {k: int(cfg.dataset.instructions_per_path[k]) for k in splits}, int(cfg.dataset.seed),
                         dict(sc["dataset"]["graph"]), env_cfg_yaml, str(out)))
    workers = int(cfg.dataset.workers)
    bar = tqdm(total=len(jobs), desc="episodes+gt", unit="house", disable=not progress or not jobs)
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            for f in as_completed([pool.submit(build_shard, *j) for j in jobs]):
                f.result()
                bar.update()
    else:
        for j in jobs:
            build_shard(*j)
            bar.update()
    bar.close()
    _merge(cfg, root, groups, chash, tokenize)
    return root


def _merge(cfg: DictConfig, root: Path, groups: dict[str, list[int]], chash: str, tokenize) -> None:
    from scenes.batch import house_dir

    shards = {}
    for group, seeds in groups.items():
        for s in seeds:
            house = house_dir(root / "scenes", s).name
            shards[house] = (group, read_json_gz(root / "shards" / f"{house}.{chash}.json.gz"))
    train_tokens = [tokenize(i["text"]) for h, (g, sh) in sorted(shards.items()) if g == "train"
                    for r in sh["splits"]["train"] for i in r["instructions"]]
    vocab = Vocab.build(train_tokens)
    for split in SPLITS:
        episodes, gt = [], {}
        traj = 0
        for house, (group, sh) in sorted(shards.items()):
            if SPLIT_GROUP[split] != group:
                continue
            for r in sh["splits"][split]:
                traj += 1
                for ins in r["instructions"]:
                    eid = str(len(episodes) + 1)
                    hidden = split == "test"
                    episodes.append(Episode(
                        eid, traj, house, r["start"], r["yaw"], None if hidden else r["goal"], 3.0,
                        None if hidden else r["geodesic"], ins["text"], vocab.encode(tokenize(ins["text"])),
                        None if hidden else r["reference_path"],
                        info={} if hidden else {"landmarks": ins["landmarks"], "attribute_needed": ins["attribute_needed"],
                                                "style": ins["style"], "path_length": r["path_length"]}))
                    gt[eid] = dict(r["gt"])
                    if hidden:  # scoring needs these; agents never see the GT file
                        gt[eid].update(goal=r["goal"], reference_path=r["reference_path"], geodesic_distance=r["geodesic"],
                                       landmarks=ins["landmarks"], attribute_needed=ins["attribute_needed"])
        from suite.episodes import save
        save(root / f"{split}.json.gz", episodes, vocab, {"dataset": str(cfg.dataset.name), "split": split})
        write_json_gz(root / f"{split}_gt.json.gz", gt)
    meta = {"name": str(cfg.dataset.name), "format": FORMAT, "frame": FRAME, "splits": list(SPLITS), "shard_hash": chash,
            "houses": {g: [house_dir(root / "scenes", s).name for s in v] for g, v in groups.items()},
            "vocab_size": len(vocab.words)}
    atomic_write(root / "dataset.json", json.dumps(meta, indent=1, sort_keys=True) + "\n")


def _house_seeds(v: Any) -> bool:
    seeds = list(v) if isinstance(v, (list, ListConfig)) else None
    return bool(seeds) and all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in seeds)


def dataset_args(cfg: DictConfig) -> dict[str, Any]:
    """Rules for what the dataset config sets, checked before any house is built: a name that is
    one folder under datasets/ (never a path out of it), house seeds, the path graph's lengths,
    and the per-split counts (a split it leaves out is not checked here): paths per house and
    instructions per path are whole numbers >= 1, since 0 or less would quietly build an empty
    split."""
    from core.config import Rule, at_least, positive_number

    seeds = Rule("a non-empty list of house seeds (whole numbers >= 0), e.g. [100,101]", _house_seeds)
    rules = {"dataset.name": Rule("a dataset name (letters, digits, '_' and '-'; one folder under datasets/)",
                                  lambda v: isinstance(v, str) and re.fullmatch(r"[A-Za-z0-9_-]+", v) is not None),
             **{f"dataset.houses.{group}": seeds for group in cfg.dataset.get("houses") or {}},
             "dataset.graph.spacing": positive_number(), "dataset.graph.max_edge": positive_number(),
             "dataset.graph.detour": Rule("a number >= 1 (an edge's walk may be this many times its straight line)",
                                          lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 1)}
    return {**rules, **{f"dataset.{group}.{split}": at_least(1) for group in ("paths_per_house", "instructions_per_path")
                        for split in cfg.dataset.get(group) or {}}}


if __name__ == "__main__":
    from core.config import INTEGER, at_least, check_args, hydra_main
    from scenes.generate import check_settings

    @hydra_main("build")
    def _main(cfg: Any) -> None:
        check_args(cfg, {"dataset.workers": at_least(1), "dataset.seed": INTEGER, **dataset_args(cfg)})
        check_settings(cfg)
        root = build(cfg)
        meta = json.loads((root / "dataset.json").read_text())
        counts = {s: len(read_json_gz(root / f"{s}.json.gz")["episodes"]) for s in SPLITS}
        print(f"dataset {meta['name']} in {root}: " + ", ".join(f"{k} {v}" for k, v in counts.items())
              + f"; vocabulary {meta['vocab_size']} words")

    _main()
