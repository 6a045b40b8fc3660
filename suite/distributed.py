"""Evaluation on Ray: episodes spread over worker actors, each holding one simulator.

``python -m suite.run ... backend=ray [ray_address=HOST:PORT] num_envs=K`` hands the episodes
to K :class:`EpisodeWorker` actors. Episodes are grouped by house (each worker gets whole
houses, as the local pool does) and cut into chunks of ``ray_chunk`` episodes; a worker runs
its chunks one after another with one ``VLNEnv`` and one agent, so a house's Physics and
renderer are built once per worker. Rows come back per chunk and are recorded by the caller
exactly as the local backend records them (episodes.jsonl, results store, resume).

Fault tolerance is Ray's: an actor that dies is restarted (``max_restarts``) and the chunk it
was running is retried (``max_task_retries``), so its episodes are run again, not lost, and
each is recorded once because rows are only taken from a chunk that completed. Episodes are
deterministic (same seed, same episode -> same trajectory), so a retried chunk gives the
rows the dead worker would have given.

Without ``ray_address`` a local Ray instance is started with ``num_envs`` CPUs (one machine);
with it, the driver joins that cluster (``ray start --head`` on the head node, ``ray start
--address=HEAD:6379`` on the others; every node needs this package and the dataset at the
same path or on shared storage).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Callable

__all__ = ["run_on_ray", "house_chunks"]


def house_chunks(episodes: list, workers: int, chunk: int) -> list[list[list]]:
    """Per worker, its list of chunks: whole houses per worker, at most ``chunk`` episodes per chunk."""
    from suite.run import _split_by_house

    out = []
    for part in _split_by_house(episodes, workers):
        chunks: list[list] = []
        for e in part:
            if not chunks or len(chunks[-1]) >= chunk or chunks[-1][-1].scene_id != e.scene_id:
                chunks.append([])
            chunks[-1].append(e)
        out.append(chunks)
    return out


@contextlib.contextmanager
def _ray_session(workers: int, address: str | None) -> Iterator[None]:
    """Join ``address`` or start Ray here with ``workers`` CPUs; shut down only what we started."""
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                  "runtime_env": {"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=workers, **kwargs)
    try:
        yield
    finally:
        if started_here:
            ray.shutdown()


class EpisodeWorker:
    """One simulator and one agent in a Ray worker process (made a Ray actor by :func:`run_on_ray`)."""

    def __init__(self, scenes_dir: str, env_yaml: str, agent: str, agent_args: dict, seed: int, mode: str,
                 video_dir: str | None) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        self.args = (Path(scenes_dir), env_yaml, agent, agent_args, seed, mode, video_dir)

    def pid(self) -> int:
        return os.getpid()

    def run(self, episodes: list, gt: dict) -> list[dict]:
        from omegaconf import OmegaConf

        from suite.run import run_episodes

        scenes_dir, env_yaml, agent, agent_args, seed, mode, video_dir = self.args
        return list(run_episodes(episodes, scenes_dir, OmegaConf.create(env_yaml), agent, agent_args, seed, mode, gt,
                                 Path(video_dir) if video_dir else None))


def run_on_ray(todo: list, scenes_dir: Path, env_yaml: str, agent: str, agent_args: dict, seed: int, mode: str,
               gt: dict, video_dir: Path | None, workers: int, record: Callable[[dict], None],
               address: str | None = None, chunk: int = 8, max_restarts: int = 3,
               on_started: Callable[[list[Any]], None] | None = None) -> None:
    """Run ``todo`` on ``workers`` Ray actors, calling ``record(row)`` for every finished episode.

    ``on_started(actors)`` is called once the actors exist, before any chunk is submitted (tests
    use it to kill a worker mid-run).
    """
    try:
        import ray
    except ImportError:
        raise SystemExit("error: backend=ray needs Ray: pip install 'mujoco-vln[ray]' (or pip install ray)") from None
    if not todo:
        return
    with _ray_session(workers, address):
        actor_cls = ray.remote(num_cpus=1, max_restarts=max_restarts, max_task_retries=max_restarts)(EpisodeWorker)
        plan = house_chunks(todo, workers, chunk)
        actors = [actor_cls.remote(str(scenes_dir), env_yaml, agent, agent_args, seed, mode,
                                   str(video_dir) if video_dir else None) for _ in plan]
        if on_started is not None:
            on_started(actors)
        pending = []
        for actor, chunks in zip(actors, plan, strict=True):
            for c in chunks:
                pending.append(actor.run.remote(c, {e.episode_id: gt[e.episode_id] for e in c if e.episode_id in gt}))
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                rows = ray.get(done[0])
            except ray.exceptions.RayError as e:
                raise SystemExit(f"error: a Ray worker failed beyond its {max_restarts} restarts: "
                                 f"{type(e).__name__}: {str(e).splitlines()[0]} (finished episodes are kept; "
                                 f"re-run to resume)") from None
            for row in rows:
                record(row)


# -- DAgger / teacher-forcing collection -----------------------------------------------------------

class CollectWorker:
    """A simulator plus a copy of the learner (frozen encoders + policy) in a Ray worker."""

    def __init__(self, cfg_yaml: str, scenes_dir: str, gt: dict) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        import torch
        from omegaconf import OmegaConf

        from agents.trainer import make_learner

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
    """Split (index, episode) pairs into one list per worker as suite.run._split_by_house does.

    Each list is in index order: trajectories are yielded (and saved for resume) in index order,
    so a worker that started on a late house would hold every finished episode of the other back
    until the end of the stage, and a kill would lose them.
    """
    from suite.run import _split_by_house

    parts = _split_by_house(indexed, workers, house=lambda t: t[1].scene_id)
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

    with _ray_session(workers, address):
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
