"""Running an agent through episodes in one environment: the loop every evaluation backend
(local worker processes, Ray actors) shares, one result row per finished episode."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig

__all__ = ["PREDICTION_FIELDS", "run_episodes"]

#: The fields of each pose an inference run writes (predictions.json; leaderboard.evaluate reads
#: exactly these): VLN-CE's position, heading and stop, and the action that led to the pose (null
#: at the start), without which a trajectory cannot be replayed to check it.
PREDICTION_FIELDS = ("position", "heading", "action", "stop")


def run_episodes(episodes: list, scenes_dir: Path, env_cfg: DictConfig, agent_name: str, agent_args: dict,
                 seed: int, mode: str = "eval", gt: dict | None = None, video_dir: Path | None = None):
    """Run episodes one by one; yields one result row per finished episode."""
    from core.actions import ACTION_NAMES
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
            headings, actions = [float(env.pose()[2])], [None]
            video = None
            if video_dir is not None:
                from suite.video import EpisodeVideo

                h = env.task.house
                video = EpisodeVideo(h.semantic, h.semantic_origin, 0.12, ep.reference_path)
                video.add(ts.observation["rgb"], env.trajectory)
            while not ts.last():
                action = agent.act(ts.observation)
                ts = env.step(action)
                headings.append(float(env.pose()[2]))
                actions.append(ACTION_NAMES[int(action)])
                if video is not None:
                    video.add(ts.observation["rgb"], env.trajectory)
            if video is not None:
                video.write(Path(video_dir) / f"{ep.episode_id}.mp4")
            # the path: its instructions' outcomes go together (leaderboard.bootstrap resamples paths)
            row: dict[str, Any] = {"episode_id": ep.episode_id, "scene_id": ep.scene_id,
                                   "trajectory_id": ep.trajectory_id}
            if mode == "inference":
                row["predictions"] = [dict(zip(PREDICTION_FIELDS, (p, round(h, 5), a, False)))
                                      for p, h, a in zip(env.trajectory, headings, actions)]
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
