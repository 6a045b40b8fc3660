"""A learner that lives outside the project's packages, as a third-party one would.

tests/test_learners.py advertises it only through the ``suite.learners`` entry-point group: the
trainer must find and train it without any module of the project naming it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from agents.learners import Learner, Step, expert_episode


class ToyLearner(Learner):
    """Imitates the shortest-path expert from the robot's pose alone (one linear layer)."""

    def __init__(self, cfg: Any, device: torch.device) -> None:
        torch.manual_seed(int(cfg.seed))
        self.device = device
        self.policy = nn.Linear(3, 4).to(device)
        self.config = {"agent": str(cfg.agent), "arch": "toy"}

    def collect(self, env: Any, episode: Any, beta: float, rng: np.random.Generator, max_steps: int
                ) -> dict[str, np.ndarray]:
        poses, labels = [], []

        def act(s: Step) -> int:
            poses.append(np.asarray(s.pose, np.float32))
            labels.append(int(s.oracle.shortest_path_action(s.pose)))
            return labels[-1]

        expert_episode(env, episode, act, max_steps)
        return {"pose": np.stack(poses), "expert": np.asarray(labels, np.int8),
                "source": np.ones(len(labels), np.int8)}

    def loss(self, trajs: list[dict[str, np.ndarray]], norm: dict[str, float] | None = None
             ) -> tuple[torch.Tensor, dict[str, float]]:
        pose = torch.from_numpy(np.concatenate([t["pose"] for t in trajs])).float().to(self.device)  # the cache stores fp16
        label = torch.from_numpy(np.concatenate([t["expert"] for t in trajs]).astype(np.int64)).to(self.device)
        loss = F.cross_entropy(self.policy(pose), label)
        return loss, {"loss": float(loss.detach()), "steps": len(label)}
