"""VLN-CE's Seq2Seq baseline and the agent base class shared by the learned baselines.

Architecture (VLN-CE, docs/design.md "Reference points"): learned 50-d word embeddings
(no GloVe download here) -> LSTM 128, final state; frozen depth encoder -> 128; frozen RGB
encoder (the suite's semantic U-Net, pooled bottleneck) -> linear 256; a GRU 512 over
[instruction, rgb, depth]; a 4-way categorical head and a progress monitor (linear + tanh).

Every policy of this module and of ``baselines.cma`` has the same sequence interface, which is
what lets one trainer (``agents/trainer.py``) train them all and makes training and acting the
same computation: ``forward`` takes time-major features ``(T, B, ...)`` and a recurrent state;
training calls it once on whole padded trajectories, the agent once per step with ``T = 1``.

Previous-action tokens: 0 = start, ``a + 1`` = action ``a``, and ``BLOCKED`` for a FORWARD that
the GPS says went nowhere (:func:`prev_token`). Under the no-sliding rule (the only rule before
the sliding rule was added) our differential-drive robot does not slide along walls as VLN-CE's
agent does, and the camera, 1.25 m up, cannot see an obstacle that touches the chassis, so
policies trained under it kept pushing. With ``bump: true`` in the model config a policy reads the blocked token (CMA: one more embedding row; Seq2Seq, which has no previous-action
input, one more GRU input); with ``bump: false`` (the default, VLN-CE's inputs) ``BLOCKED`` is
never fed. Tried on CMA, it pushed less but navigated no better (docs/results.md "Told of bumps").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
import torch.nn as nn

from agents.checkpoint_io import (checkpoint_contents, checkpoint_training, checkpoint_unfit_for, checkpoint_words,
                                  read_agent_checkpoint)
from agents.device import pick_device, set_threads
from agents.features import REPO_ROOT, FeatureExtractor, check_encoders, resolve_path
from agents.instruction_encoder import InstructionEncoder
from agents.learners import register_learner
from baselines.imitation import BLOCKED, BaselineLearner, build_policy, prev_token
from core.actions import NUM_ACTIONS
from suite.agents import Agent, EpisodeLike, register_agent
from suite.episodes import Vocab, instruction_tokens

__all__ = ["Seq2SeqPolicy", "LearnedAgent", "Seq2SeqAgent", "Seq2SeqLearner"]

class Seq2SeqPolicy(nn.Module):
    """Seq2Seq: GRU over [instruction final state, rgb, depth] -> action logits + progress."""

    uses_rgb_map: ClassVar[bool] = False

    def __init__(self, dims: dict[str, int], vocab_size: int = 2504, embed_dim: int = 50, instr_hidden: int = 128,
                 rgb_dim: int = 256, depth_dim: int = 128, hidden: int = 512, bump: bool = False) -> None:
        super().__init__()
        self.bump = bool(bump)
        self.instr = InstructionEncoder(vocab_size, embed_dim, instr_hidden, bidirectional=False)
        self.rgb_fc = nn.Sequential(nn.Linear(dims["rgb"], rgb_dim), nn.ReLU())
        # VLN-CE trains the depth encoder's last fc on top of the frozen ResNet; same here.
        self.depth_fc = nn.Sequential(nn.Linear(dims["depth"], depth_dim), nn.ReLU())
        self.gru = nn.GRU(self.instr.out_dim + rgb_dim + depth_dim + int(self.bump), hidden)
        self.action_head = nn.Linear(hidden, NUM_ACTIONS)
        self.progress_head = nn.Linear(hidden, 1)
        self.hidden_size = int(hidden)

    def encode_instruction(self, tokens: torch.Tensor) -> dict[str, torch.Tensor]:
        _, _, final = self.instr(tokens)
        return {"final": final}

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> torch.Tensor:
        return torch.zeros(1, batch, self.hidden_size, device=device)

    def forward(self, instr: dict[str, torch.Tensor], feats: dict[str, torch.Tensor], prev_actions: torch.Tensor,
                state: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """feats: rgb (T, B, C), depth (T, B, C); prev_actions (T, B): unused (VLN-CE's Seq2Seq has
        none) but for the blocked flag when ``bump``.

        Returns logits (T, B, 4), progress (T, B) in [-1, 1], new state.
        """
        T, B = feats["rgb"].shape[:2]
        parts = [instr["final"].unsqueeze(0).expand(T, B, -1), self.rgb_fc(feats["rgb"]), self.depth_fc(feats["depth"])]
        if self.bump:
            parts.append((prev_actions == BLOCKED).to(parts[1].dtype).unsqueeze(-1))
        x = torch.cat(parts, -1)
        if state is None:
            state = self.initial_state(B, x.device)
        out, state = self.gru(x, state)
        return self.action_head(out), torch.tanh(self.progress_head(out)).squeeze(-1), state


class LearnedAgent(Agent):
    """Greedy evaluation of a policy trained by ``python -m suite.train agent=NAME``.

    Loads the checkpoint (``{"state_dict", "config", "metrics"}``, read with
    ``weights_only=True``), the frozen encoders the features were cached with, and then at
    every step: features (through fp16, exactly as the trainer stored them) -> one policy step
    -> argmax; argmax 0 is STOP. Depth must be metric (the env default, ``depth_normalize:
    false``), as in training. ``threads`` sets torch's intra-op threads (the CPUs are shared).
    """

    name: ClassVar[str] = ""

    def __init__(self, checkpoint: str | None = None, device: str = "cpu", threads: int | None = 1,
                 unet: str | None = None, depth: str | None = None) -> None:
        if threads is not None:
            set_threads(threads, "agent_args.threads")
        self.device = pick_device(device, "agent_args.device")
        path = Path(checkpoint) if checkpoint else REPO_ROOT / "agents" / "checkpoints" / f"{self.name}_r2r_mini.pt"
        if not path.exists():
            raise FileNotFoundError(
                f"agent {self.name!r}: no checkpoint at {path}. Train one with "
                f"`python -m suite.train agent={self.name}` (then pass +agent_args.checkpoint=PATH "
                f"or copy it to agents/checkpoints/{self.name}_r2r_mini.pt)")
        ck = read_agent_checkpoint(path)
        cfg = ck["config"]
        if cfg.get("arch") != self.arch:
            raise ValueError(f"{path} holds a {cfg.get('arch')!r} policy ({cfg.get('agent')!r}); "
                             f"agent {self.name!r} needs a {self.arch!r} one")
        with checkpoint_contents(path, self.arch):
            self.config, self.metrics = cfg, ck.get("metrics", {})
            words = checkpoint_words(cfg)   # see suite.episodes.instruction_tokens
            self.vocab = Vocab(words) if words is not None else None
            unet, depth = unet or cfg["encoders"]["unet"], depth or cfg["encoders"]["depth"]
            check_encoders(cfg["encoders"], path, unet, depth)
            self.extractor = FeatureExtractor(unet, depth, rgb_map=bool(cfg["rgb_map"]), device=self.device)
            self._weights = [str(resolve_path(f)) for f in (path, unet, depth)]
            self.policy = build_policy(self.policy_cls, cfg["model"], cfg["dims"]).to(self.device)
            self.policy.load_state_dict(ck["state_dict"])
        self.policy.eval()
        self._instr: dict[str, torch.Tensor] | None = None

    arch: ClassVar[str] = ""
    policy_cls: ClassVar[type[nn.Module]]

    def weights(self) -> list[str]:
        return list(self._weights)

    def training(self) -> dict[str, Any] | None:
        return checkpoint_training(self.config)

    def unfit_for(self, dataset: str) -> str | None:
        return checkpoint_unfit_for(self.config, self._weights[0], dataset)

    def reset(self, episode: EpisodeLike) -> None:
        super().reset(episode)
        tokens = torch.as_tensor(instruction_tokens(episode, self.vocab))[None].to(self.device)
        with torch.no_grad():
            self._instr = self.policy.encode_instruction(tokens)
        self._state = None
        self._prev = 0  # start token; action a is fed back as prev_token(a, ...)
        self._last: tuple[int, np.ndarray] | None = None  # (action, GPS position) of the last step

    @torch.no_grad()
    def act(self, observation: dict) -> int:
        if self._instr is None:
            raise RuntimeError(f"{type(self).__name__}.act() called before reset(episode)")
        xy = np.asarray(observation["pose"][:2], np.float64)
        if self._last is not None:
            a, xy0 = self._last
            self._prev = prev_token(a, float(np.linalg.norm(xy - xy0)), self.policy.bump)
        feats = self.extractor.as_tensors(self.extractor(observation["rgb"], observation["depth"]), self.device)
        prev = torch.tensor([[self._prev]], device=self.device)
        logits, _, self._state = self.policy(self._instr, feats, prev, self._state)
        a = int(logits[0, 0].argmax())
        self._last = (a, xy)
        return a  # 0 is STOP


@register_agent("seq2seq")
class Seq2SeqAgent(LearnedAgent):
    """VLN-CE Seq2Seq trained with the goal-directed shortest-path expert."""

    name = "seq2seq"
    arch = "seq2seq"
    policy_cls = Seq2SeqPolicy


@register_learner("seq2seq")
class Seq2SeqLearner(BaselineLearner):
    """Seq2Seq imitating the goal-directed shortest-path expert."""

    arch = "seq2seq"
    policy_cls = Seq2SeqPolicy
