"""Imitation learning of the VLN-CE baselines (Seq2Seq, CMA, LAW): what the shared trainer
(agents/trainer.py) calls for them.

:class:`BaselineLearner` collects one trajectory per episode (:func:`collect_episode`: the
frozen-encoder features of every step, the expert's label, the executed action and its source),
pads a batch of them (:func:`collate`) and computes VLN-CE's loss (:func:`loss_fn`). The agents
of ``baselines.seq2seq`` / ``baselines.cma`` act with the same features and the same
previous-action tokens (:func:`prev_token`), so training and acting are the same computation.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from omegaconf import DictConfig, OmegaConf

from agents.features import FeatureExtractor, encoder_record
from agents.learners import Learner, Step, expert_episode, pad_tokens
from core.actions import BLOCKED_BELOW, NUM_ACTIONS, blocked_forward

__all__ = ["BLOCKED", "prev_token", "build_policy", "PolicyStepper", "collect_episode", "collate", "loss_fn",
           "BaselineLearner"]

BLOCKED = NUM_ACTIONS + 1    # previous-action token of a FORWARD that did not move the robot


def prev_token(action: int, moved: float, bump: bool) -> int:
    """The previous-action token a policy sees after executing ``action``, which moved the
    robot ``moved`` metres (from the GPS): ``action + 1``, or ``BLOCKED`` for a blocked FORWARD
    (:func:`core.actions.blocked_forward`) when the policy reads it (``bump``)."""
    if bump and blocked_forward(action, moved):
        return BLOCKED
    return int(action) + 1


def build_policy(policy_cls: type[nn.Module], model_cfg: dict[str, Any], dims: dict[str, int]) -> nn.Module:
    """The network ``policy_cls`` from its model config (core/conf/model/; ``name`` is the group's)."""
    kwargs = {k: v for k, v in dict(model_cfg).items() if k != "name"}
    return policy_cls(dims, **kwargs)


class PolicyStepper:
    """The policy acting step by step during DAgger collection (same code path as the agent)."""

    def __init__(self, policy: nn.Module, tokens: np.ndarray, device: torch.device) -> None:
        self.policy, self.device = policy, device
        with torch.no_grad():
            self.instr = policy.encode_instruction(torch.as_tensor(tokens, dtype=torch.long)[None].to(device))
        self.state = None

    @torch.no_grad()
    def __call__(self, feats: dict[str, np.ndarray], prev: int) -> int:
        """One greedy action given this step's features and the previous-action token."""
        t = FeatureExtractor.as_tensors(feats, self.device)
        logits, _, self.state = self.policy(self.instr, t, torch.tensor([[prev]], device=self.device), self.state)
        return int(logits[0, 0].argmax())


def collect_episode(env: Any, episode: Any, extractor: FeatureExtractor, expert: str, beta: float,
                    rng: np.random.Generator, policy: nn.Module | None, max_steps: int,
                    device: torch.device) -> dict[str, np.ndarray]:
    """One trajectory: per step features, expert label, executed action and its source.

    beta = 1 is teacher forcing (the policy is not even run). The shared stepping loop
    (:func:`agents.learners.expert_episode`) tells the oracle of every move, so the expert label
    after a bump turns away instead of repeating the blocked move; blocked FORWARDs are
    recorded as ``blocked`` for a bump policy.
    """
    stepper = PolicyStepper(policy, np.asarray(episode.instruction_tokens), device) if beta < 1.0 else None
    bump = bool(getattr(policy, "bump", False))
    steps: dict[str, list] = {k: [] for k in ("expert", "executed", "source", "policy", "progress", "blocked")}
    feats: dict[str, list] = {}

    def act(s: Step) -> int:
        label = s.oracle.shortest_path_action if expert == "shortest_path" else s.oracle.path_aligned_action
        a_exp = int(label(s.pose))
        steps["blocked"].append(int(s.blocked))   # recorded for every policy; a bump policy reads it
        f = extractor(s.observation["rgb"], s.observation["depth"])
        for k, v in f.items():
            feats.setdefault(k, []).append(v)
        prev = 0 if s.last_action is None else prev_token(s.last_action, s.moved, bump)
        a_pol = stepper(f, prev) if stepper is not None else -1
        from_expert = stepper is None or bool(rng.random() < beta)
        a = a_exp if from_expert else a_pol
        steps["expert"].append(a_exp)
        steps["executed"].append(a)
        steps["source"].append(int(from_expert))
        steps["policy"].append(a_pol)
        steps["progress"].append(s.oracle.progress(np.asarray(s.pose[:2])))
        return a

    expert_episode(env, episode, act, max_steps)
    traj = {k: np.stack(v) for k, v in feats.items()}
    traj.update({k: np.asarray(steps[k], np.int8) for k in ("expert", "executed", "source", "policy", "blocked")})
    traj["progress"] = np.asarray(steps["progress"], np.float32)
    traj["tokens"] = np.asarray(episode.instruction_tokens, np.int16)
    return traj


def collate(trajs: list[dict[str, np.ndarray]], keys: list[str], device: torch.device, bump: bool = False
            ) -> dict[str, torch.Tensor]:
    """Pad trajectories to the longest (time-major (T, B, ...)); ``mask`` marks real steps.

    prev_actions[t] = executed[t-1] + 1 (0 = start), i.e. what the policy saw when it acted;
    with ``bump``, BLOCKED where the trajectory recorded the FORWARD at t-1 as blocked.
    """
    T, B = max(len(t["expert"]) for t in trajs), len(trajs)
    out: dict[str, torch.Tensor] = {}
    for k in keys:
        shape = trajs[0][k].shape[1:]
        buf = np.zeros((T, B, *shape), np.float32)
        for b, t in enumerate(trajs):
            buf[: len(t[k]), b] = t[k]
        out[k] = torch.from_numpy(buf)
    mask = np.zeros((T, B), bool)
    expert = np.zeros((T, B), np.int64)
    prev = np.zeros((T, B), np.int64)
    progress = np.zeros((T, B), np.float32)
    infl = np.zeros((T, B), bool)
    for b, t in enumerate(trajs):
        n = len(t["expert"])
        mask[:n, b] = True
        expert[:n, b] = t["expert"]
        prev[1:n, b] = t["executed"][: n - 1].astype(np.int64) + 1
        if bump:
            if "blocked" not in t:
                raise ValueError("a bump policy needs trajectories that record 'blocked'; this cache was "
                                 "collected before it was recorded (collect again: a new run_dir)")
            prev[:n, b][t["blocked"][:n].astype(bool)] = BLOCKED
        progress[:n, b] = t["progress"]
        e = t["expert"]
        infl[:n, b] = np.concatenate([[True], e[1:] != e[:-1]])  # VLN-CE: first step counts as one
    out.update(mask=torch.from_numpy(mask), expert=torch.from_numpy(expert), prev=torch.from_numpy(prev),
               progress=torch.from_numpy(progress), inflection=torch.from_numpy(infl))
    out["tokens"] = pad_tokens(trajs)
    return {k: v.to(device) for k, v in out.items()}


def loss_fn(policy: nn.Module, batch: dict[str, torch.Tensor], feat_keys: list[str], inflection_weight: float,
            progress_weight: float, norm: dict[str, float] | None = None) -> tuple[torch.Tensor, dict[str, float]]:
    """VLN-CE's imitation loss: inflection-weighted CE per trajectory, mean over the batch, + progress MSE.

    ``norm`` (distributed training): the global batch's trajectory and step counts and the world
    size. Each rank then divides its sums by the global counts and multiplies by the world size,
    so DDP's gradient average equals the gradient of the one-process loss on the whole batch.
    """
    logits, progress, _ = policy(policy.encode_instruction(batch["tokens"]), {k: batch[k] for k in feat_keys},
                                 batch["prev"])
    T, B = batch["mask"].shape
    ce = F.cross_entropy(logits.reshape(T * B, -1), batch["expert"].reshape(-1), reduction="none").view(T, B)
    m = batch["mask"].float()
    w = torch.where(batch["inflection"], torch.full_like(m, inflection_weight), torch.ones_like(m)) * m
    per_traj = (ce * w).sum(0) / w.sum(0)
    sq = (((progress - batch["progress"]) ** 2) * m).sum()
    action_loss, progress_loss = per_traj.mean(), sq / m.sum()
    if norm is None:
        loss = action_loss + progress_weight * progress_loss
    else:
        world = float(norm["world"])
        loss = (per_traj.sum() / norm["trajectories"] + progress_weight * sq / norm["steps"]) * world
    acc = float(((logits.argmax(-1) == batch["expert"]).float() * m).sum() / m.sum())
    return loss, {"loss": float(loss.detach()), "action_loss": float(action_loss.detach()),
                  "progress_loss": float(progress_loss.detach()),
                  "accuracy": acc, "steps": int(m.sum())}


class BaselineLearner(Learner):
    """Seq2Seq / CMA / LAW: frozen-encoder features per step, action labels from an expert.

    A subclass per agent names its network (``arch``, the model config group, and
    ``policy_cls``) and the expert that labels its data by default."""

    log_fields = ["accuracy"]
    teacher_path_only = True   # teacher forcing: the expert acts, the policy is not run
    arch: ClassVar[str]
    policy_cls: ClassVar[type[nn.Module]]
    default_expert: ClassVar[str] = "shortest_path"

    def __init__(self, cfg: DictConfig, device: torch.device) -> None:
        agent = str(cfg.agent)
        self.expert = self.default_expert if cfg.expert in (None, "auto") else str(cfg.expert)
        model_cfg = OmegaConf.to_container(cfg.model[self.arch], resolve=True)
        uses_map = bool(self.policy_cls.uses_rgb_map)
        self.extractor = FeatureExtractor(cfg.encoders.unet, cfg.encoders.depth, rgb_map=uses_map, device=device)
        self.feat_keys = ["rgb", "depth", "depth_map"] + (["rgb_map"] if uses_map else [])
        self.device = device
        self.ocfg = cfg.optim
        torch.manual_seed(int(cfg.seed))
        self.policy = build_policy(self.policy_cls, model_cfg, self.extractor.dims).to(device)
        self.config = {"agent": agent, "arch": self.arch, "expert": self.expert, "model": model_cfg,
                       "dims": self.extractor.dims, "rgb_map": uses_map, "records_blocked": True,
                       # the expert hears of a bump below this (checkpoints without it: exact-position rule)
                       "blocked_below": BLOCKED_BELOW,
                       "encoders": encoder_record(cfg.encoders.unet, cfg.encoders.depth)}

    def collect(self, env: Any, episode: Any, beta: float, rng: np.random.Generator, max_steps: int
                ) -> dict[str, np.ndarray]:
        return collect_episode(env, episode, self.extractor, self.expert, beta, rng,
                               self.policy if beta < 1 else None, max_steps, self.device)

    def loss(self, trajs: list[dict[str, np.ndarray]], norm: dict[str, float] | None = None
             ) -> tuple[torch.Tensor, dict[str, float]]:
        batch = collate(trajs, self.feat_keys, self.device, bump=self.policy.bump)
        return loss_fn(self.policy, batch, self.feat_keys, float(self.ocfg.inflection_weight),
                       float(self.ocfg.progress_weight), norm)

    @staticmethod
    def recorded(config: dict[str, Any]) -> dict[str, Any]:
        """Seq2Seq and CMA record the same teacher-forcing data but for CMA's spatial RGB
        features, so a Seq2Seq run can copy a CMA run's (LAW's expert differs)."""
        return {k: config.get(k) for k in ("expert", "rgb_map", "encoders", "dims", "records_blocked")}

    @staticmethod
    def missing(have: dict[str, Any], need: dict[str, Any]) -> list[str]:
        bad = [k for k in need if k != "rgb_map" and need[k] != have.get(k)]
        return bad + (["rgb_map"] if need.get("rgb_map") and not have.get("rgb_map") else [])

    @staticmethod
    def unneeded(have: dict[str, Any], need: dict[str, Any]) -> tuple[str, ...]:
        return ("rgb_map",) if have.get("rgb_map") and not need.get("rgb_map") else ()
