"""Running an agent through episodes in one environment: the loop every evaluation backend
(local worker processes, Ray actors) shares, one result row per finished episode."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig

__all__ = ["run_episodes"]


def run_episodes(episodes: list, scenes_dir: Path, env_cfg: DictConfig, agent_name: str, agent_args: dict,
                 seed: int, mode: str = "eval", gt: dict | None = None, video_dir: Path | None = None):
    """Run episodes one by one; yields one result row per finished episode."""
    from suite.agents import make_agent
    from suite.env import VLNEnv

    env = VLNEnv(episodes, scenes_dir, env_cfg, gt=gt)
    agent = make_agent(agent_name, **agent_args)
    if getattr(agent, "privileged", False):
        agent.bind(env)
    try:
        for ep in episodes:
            ts = env.reset(ep)
            if hasattr(agent, "seed"):
                agent.seed = seed
            agent.reset(env.current_episode)
            headings = [float(env.pose()[2])]
            video = None
            if video_dir is not None:
                from suite.video import EpisodeVideo

                h = env.task.house
                video = EpisodeVideo(h.semantic, h.semantic_origin, 0.12, ep.reference_path)
                video.add(ts.observation["rgb"], env.trajectory)
            while not ts.last():
                ts = env.step(agent.act(ts.observation))
                headings.append(float(env.pose()[2]))
                if video is not None:
                    video.add(ts.observation["rgb"], env.trajectory)
            if video is not None:
                video.write(Path(video_dir) / f"{ep.episode_id}.mp4")
            # the path: its instructions' outcomes go together (leaderboard.bootstrap resamples paths)
            row: dict[str, Any] = {"episode_id": ep.episode_id, "scene_id": ep.scene_id,
                                   "trajectory_id": ep.trajectory_id}
            if mode == "inference":
                row["predictions"] = [{"position": p, "heading": round(h, 5), "stop": False}
                                      for p, h in zip(env.trajectory, headings)]
                row["predictions"][-1]["stop"] = bool(env.task.stopped)
            else:
                row.update(env.episode_result())
                row["attribute_needed"] = ep.info.get("attribute_needed")
                if hasattr(agent, "score_episode"):  # agent diagnostics scored after the episode (GT read now)
                    row.update(agent.score_episode(env))
            row["trajectory"] = env.trajectory
            yield row
    finally:
        env.close()
