"""DAgger and teacher-forcing collection on Ray: the trainer's episodes spread over actors that
each hold a simulator and a copy of the learner.

``suite.train ... collect.backend=ray`` uses it; the actors and the session come from
suite.distributed's evaluation backend, the learner from the learner registry.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from suite.datasets import split_by_house
from suite.distributed import ray_session

__all__ = ["CollectWorker", "house_parts", "collect_on_ray"]


class CollectWorker:
    """A simulator plus a copy of the learner (frozen encoders + policy) in a Ray worker."""

    def __init__(self, cfg_yaml: str, scenes_dir: str, gt: dict) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        import torch
        from omegaconf import OmegaConf

        from agents.learners import make_learner

        self.cfg = OmegaConf.create(cfg_yaml)
        torch.set_num_threads(int(self.cfg.threads))
        self.learner = make_learner(self.cfg, torch.device("cpu"))
        self.scenes_dir, self.gt, self.env = Path(scenes_dir), gt, None

    def pid(self) -> int:
        return os.getpid()

    def run(self, items: list, weights: Any, beta: float, stage: int, max_steps: int) -> list:
        """items: (index in the stage, episode); returns (index, trajectory) in the same order."""
        import numpy as np

        from suite.env import VLNEnv, env_config

        if weights is not None:
            self.learner.policy.load_state_dict(weights)
        self.learner.policy.eval()
        if self.env is None:
            self.env = VLNEnv([e for _, e in items], self.scenes_dir, env_config(self.cfg, int(self.cfg.seed)),
                              gt=self.gt)
        seed = int(self.cfg.seed)
        return [(i, self.learner.collect(self.env, ep, beta, np.random.default_rng([seed, stage, i]), max_steps))
                for i, ep in items]


def house_parts(indexed: list[tuple[int, Any]], workers: int) -> list[list[tuple[int, Any]]]:
    """Split (index, episode) pairs into one list per worker as suite.datasets.split_by_house does.

    Each list is in index order: trajectories are yielded (and saved for resume) in index order,
    so a worker that started on a late house would hold every finished episode of the other back
    until the end of the stage, and a kill would lose them.
    """
    parts = split_by_house(indexed, workers, house=lambda t: t[1].scene_id)
    return [sorted(p, key=lambda t: t[0]) for p in parts]


def collect_on_ray(cfg_yaml: str, scenes_dir: Path, gt: dict, episodes: list, weights: Any, beta: float,
                   stage: int, max_steps: int, workers: int, address: str | None = None, chunk: int = 4,
                   max_restarts: int = 3, start: int = 0):
    """Yield (index, trajectory) for every episode of a collection stage from index ``start`` on
    (a resumed stage), in index order.

    The same per-episode random streams as the local loop ((seed, stage, index)) make the
    trajectories, and so the cache, identical to a local collection; episodes are grouped by
    house per worker, and a dead worker's chunk is re-run.
    """
    import ray

    with ray_session(workers, address):
        actor_cls = ray.remote(num_cpus=1, max_restarts=max_restarts, max_task_retries=max_restarts)(CollectWorker)
        parts = house_parts([(i, e) for i, e in enumerate(episodes) if i >= start], workers)
        wref = ray.put(weights)
        actors = [actor_cls.remote(cfg_yaml, str(scenes_dir), gt) for _ in parts]
        pending = [actor.run.remote(part[s: s + chunk], wref, beta, stage, max_steps)
                   for actor, part in zip(actors, parts, strict=True) for s in range(0, len(part), chunk)]
        ready: dict[int, Any] = {}
        nxt = start
        while pending or ready:
            if nxt in ready:
                yield nxt, ready.pop(nxt)
                nxt += 1
                continue
            done, pending = ray.wait(pending, num_returns=1)
            for i, traj in ray.get(done[0]):
                ready[i] = traj
