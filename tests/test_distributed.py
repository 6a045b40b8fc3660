"""Ray evaluation backend: same metrics as the local one, and a killed worker loses nothing."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import ray  # a declared test dependency: missing, these tests fail rather than skip

from core.config import compose_config


def _cfg(data: Path, tmp: Path, *over: str):
    return compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", f"results_store={tmp}/results.sqlite",
                                  "split=val_unseen", "agent=oracle", *over])


def _rows(out: Path) -> dict:
    return {r["episode_id"]: r for r in map(json.loads, (out / "episodes.jsonl").read_text().splitlines())}


def test_ray_backend_gives_exactly_the_local_metrics_and_store_rows(tiny_dataset, tmp_path):
    from suite.store import ResultsStore
    from suite.run import evaluate

    local = evaluate(_cfg(tiny_dataset, tmp_path, "num_envs=1"), tmp_path / "local")
    on_ray = evaluate(_cfg(tiny_dataset, tmp_path, "backend=ray", "num_envs=2", "ray_chunk=2"), tmp_path / "ray")
    local.pop("_wall_s"), on_ray.pop("_wall_s")
    assert on_ray == local and local["num_episodes"] >= 4
    a, b = _rows(tmp_path / "local"), _rows(tmp_path / "ray")
    assert a.keys() == b.keys()
    assert all(a[k]["trajectory"] == b[k]["trajectory"] for k in a)
    runs = ResultsStore(tmp_path / "results.sqlite").runs(agent="oracle")
    assert len(runs) == 2 and runs["num_episodes"].tolist() == [local["num_episodes"]] * 2


def test_killed_ray_worker_has_its_episodes_rerun_once(tiny_dataset, tmp_path):
    from omegaconf import OmegaConf

    from suite.distributed import house_chunks, run_on_ray
    from suite.env import env_config
    from suite.datasets import load_split
    from suite.rollout import run_episodes

    cfg = _cfg(tiny_dataset, tmp_path, "agent=random")
    root, episodes, gt = load_split(cfg)
    env_yaml = OmegaConf.to_yaml(env_config(cfg, 0))
    expected = {r["episode_id"]: r for r in run_episodes(episodes, root / "scenes", OmegaConf.create(env_yaml),
                                                        "random", {}, 0, "eval", gt)}
    victim = {e.episode_id for c in house_chunks(episodes, 2, 1)[0] for e in c}   # actor 0's chunks
    killed: list[int] = []

    def kill_one(actors):
        pid = ray.get(actors[0].pid.remote())

        def go():
            time.sleep(3.0)  # the worker is loading its house / running its first chunks
            os.kill(pid, signal.SIGKILL)
            killed.append(sum(r["episode_id"] in victim for r in got))  # its episodes recorded when it died
        threading.Thread(target=go, daemon=True).start()

    got: list[dict] = []
    run_on_ray(episodes, root / "scenes", env_yaml, "random", {}, 0, "eval", gt, None, workers=2,
               record=got.append, chunk=1, on_started=kill_one)
    # At the kill, at most one of its one-episode chunks can have finished unrecorded (the driver
    # records a chunk as soon as it returns): two or more unrecorded means the dead worker still
    # had work queued, which its restart then ran.
    assert killed and len(victim) - killed[0] >= 2, "the worker was not killed with episodes still queued"
    ids = [r["episode_id"] for r in got]
    assert sorted(ids) == sorted(expected) and len(ids) == len(set(ids))  # every episode exactly once
    for r in got:
        assert r["trajectory"] == expected[r["episode_id"]]["trajectory"]


def test_dagger_collection_on_ray_fills_the_same_cache_and_trains_the_same_weights(tiny_dataset, tmp_path):
    import numpy as np
    import torch

    from agents.cache import TrajectoryCache
    from agents.encoders import DepthEncoder, SemanticUNet, save_encoder
    from agents.trainer import train
    from test_trainer import TINY_MODEL

    torch.manual_seed(0)
    enc = (save_encoder(SemanticUNet(width=8, blocks=(1, 1, 1, 1)).eval(), tmp_path / "unet.pt"),
           save_encoder(DepthEncoder(width=4, out_dim=16).eval(), tmp_path / "depth.pt"))

    def run(name: str, *over: str):
        torch.set_num_threads(1)
        cfg = compose_config("train", [
            "agent=seq2seq", "dataset=r2r_tiny", f"data_dir={tiny_dataset}", f"encoders.unet={enc[0]}",
            f"encoders.depth={enc[1]}", f"run_dir={tmp_path / name}", "progress=false", "tensorboard=false",
            "schedule.tf.episodes=3", "schedule.tf.epochs=2", "schedule.dagger.iterations=1",
            "schedule.dagger.episodes=3", "schedule.dagger.epochs=1", "schedule.dagger.p=0.5",
            "schedule.collect_max_steps=25", *TINY_MODEL, *over])
        train(cfg)
        return cfg

    a, b = run("local"), run("ray", "collect.backend=ray", "collect.workers=2")
    ca, cb = TrajectoryCache(tmp_path / "local" / "cache.lmdb"), TrajectoryCache(tmp_path / "ray" / "cache.lmdb")
    assert len(ca) == len(cb) == 6
    for i in range(6):
        ta, tb = ca.get(i), cb.get(i)
        assert ta.keys() == tb.keys() and all(np.array_equal(ta[k], tb[k]) for k in ta), i
    ca.close(), cb.close()
    wa, wb = (torch.load(c.out, weights_only=True)["state_dict"] for c in (a, b))
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_a_resumed_ray_collection_starts_at_its_first_unfinished_episode(tiny_dataset, tmp_path):
    """collect_on_ray(start=k) (a stage resumed after k finished episodes) yields episodes k.. in
    order, each the trajectory the local loop collects for that index."""
    import numpy as np
    import torch
    from omegaconf import OmegaConf

    from agents.encoders import DepthEncoder, SemanticUNet, save_encoder
    from agents.learners import make_learner
    from agents.trainer import episode_pool
    from agents.collect_ray import collect_on_ray
    from suite.env import VLNEnv, env_config
    from test_trainer import TINY_MODEL

    torch.manual_seed(0)
    enc = (save_encoder(SemanticUNet(width=8, blocks=(1, 1, 1, 1)).eval(), tmp_path / "unet.pt"),
           save_encoder(DepthEncoder(width=4, out_dim=16).eval(), tmp_path / "depth.pt"))
    cfg = compose_config("train", ["agent=seq2seq", "dataset=r2r_tiny", f"data_dir={tiny_dataset}",
                                   f"encoders.unet={enc[0]}", f"encoders.depth={enc[1]}", f"run_dir={tmp_path}",
                                   "threads=1", *TINY_MODEL])
    pool, gt, root = episode_pool(cfg, ["train"])
    eps = pool[:3]
    got = list(collect_on_ray(OmegaConf.to_yaml(cfg, resolve=True), root / "scenes", gt, eps, None, 1.0, 0, 25,
                              workers=2, start=1))
    assert [i for i, _ in got] == [1, 2]
    learner = make_learner(cfg, torch.device("cpu"))
    env = VLNEnv(pool, root / "scenes", env_config(cfg, 0), gt=gt)
    try:
        for i, traj in got:
            want = learner.collect(env, eps[i], 1.0, np.random.default_rng([0, 0, i]), 25)
            assert want.keys() == traj.keys() and all(np.array_equal(want[k], traj[k]) for k in want), i
    finally:
        env.close()


def test_house_parts_keep_whole_houses_balanced_and_in_index_order():
    from types import SimpleNamespace

    from agents.collect_ray import house_parts

    # Houses contiguous in index order, as the trainer's stages are; the biggest house comes last.
    sizes = {"house_a": 3, "house_b": 2, "house_c": 2, "house_d": 5}
    indexed, i = [], 0
    for house, n in sizes.items():
        for _ in range(n):
            indexed.append((i, SimpleNamespace(scene_id=house)))
            i += 1
    parts = house_parts(indexed, workers=2)
    assert sorted(i for p in parts for i, _ in p) == list(range(12))
    homes = [{e.scene_id for _, e in p} for p in parts]
    assert not homes[0] & homes[1]  # whole houses: a worker keeps its Physics
    assert sorted(len(p) for p in parts) == [5, 7]  # biggest first, each to the emptier worker
    for p in parts:
        assert [i for i, _ in p] == sorted(i for i, _ in p)  # so in-order yields are not held back
    assert [i for i, _ in parts[1]] == [0, 1, 2, 3, 4]  # starts on the first house, not after the biggest
    assert house_parts(indexed[:3], workers=4) == [indexed[:3]]
