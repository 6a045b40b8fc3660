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
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Callable

from core.config import Rule
from suite.datasets import split_by_house

__all__ = ["run_on_ray", "house_chunks", "ray_session", "RAY_ADDRESS"]


def _reachable_head(address: Any) -> bool:
    """Whether ``address`` names a Ray head that accepts a connection now. Checked before any
    work starts: given an address nobody answers at, ``ray.init`` retries for minutes."""
    if address is None or address in ("auto", "local"):
        return True
    if not isinstance(address, str):
        return False
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not (sep and host and port.isdigit()):
        return False
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except (OSError, OverflowError):   # refused, no route, unknown host, port out of range
        return False
    return True


#: The ``ray_address=`` argument of suite.run and suite.train.
RAY_ADDRESS = Rule("null (start Ray on this machine), auto, or HOST:PORT (ray://HOST:PORT for Ray Client) of a "
                   "running Ray head (ray start --head) that accepts a connection within 5 s", _reachable_head)


def house_chunks(episodes: list, workers: int, chunk: int) -> list[list[list]]:
    """Per worker, its list of chunks: whole houses per worker, at most ``chunk`` episodes per chunk."""
    out = []
    for part in split_by_house(episodes, workers):
        chunks: list[list] = []
        for e in part:
            if not chunks or len(chunks[-1]) >= chunk or chunks[-1][-1].scene_id != e.scene_id:
                chunks.append([])
            chunks[-1].append(e)
        out.append(chunks)
    return out


@contextlib.contextmanager
def ray_session(workers: int, address: str | None) -> Iterator[None]:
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

        from suite.rollout import run_episodes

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
    with ray_session(workers, address):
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
