"""The shared imitation trainer of the learned agents (Seq2Seq, CMA, LAW): teacher forcing + DAgger.

Read top to bottom (CleanRL style), :func:`train` does:

1. **Stages.** Stage 0 is teacher forcing (the expert always acts); stages 1..N are DAgger
   iterations, where the executed action is the expert's with probability ``beta = p ** n``
   and the policy's argmax otherwise. The label is always the expert's action.
2. **Collection** (:func:`collect_episode`): run an episode in :class:`suite.env.VLNEnv`;
   at every step run the frozen encoders **once** (:class:`FeatureExtractor`) and store the
   per-step features (fp16), the expert action, the executed action, its source (expert or
   policy), the progress target and the instruction tokens as one LMDB record
   (:mod:`agents.cache`). Images are never stored.
3. **Training** (:func:`train_epoch`): shuffled batches of 5 cached trajectories, padded and
   time-major; cross-entropy with inflection weight 3.2 where the expert action changes, plus
   a progress-monitor MSE; Adam 2.5e-4. DAgger retrains on the whole aggregate cache.
4. **Resume.** After collection and after every epoch ``<run_dir>/state.pt`` (model,
   optimizer, stage, epoch, cache count) is written atomically, with ``state.json`` as a
   readable mirror; while a stage collects, ``collect.json`` counts its finished episodes. A
   restarted run truncates the LMDB cache to the recorded count (plus the finished episodes of
   an interrupted collection, which it does not collect again) and continues; every random
   draw is seeded by (seed, stage, epoch / episode), so the resumed run ends with the same
   weights as an uninterrupted one (tested).
5. **Output.** ``out`` is ``{"state_dict", "config", "metrics"}`` (plain types only, so
   ``torch.load(weights_only=True)`` reads it) after every stage; ``log.csv`` (and TensorBoard
   when installed) in the run dir.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
import torch.nn as nn
import torch.distributed as dist
import torch.nn.functional as F
from omegaconf import DictConfig, OmegaConf

from agents.encoders import load_encoder, normalise_depth, normalise_rgb
from baselines.seq2seq import BLOCKED, prev_token
from suite.oracle import BLOCKED_BELOW, blocked_forward
from core.io import file_sha256
from core.rules import RULES, contact_rule

__all__ = ["FeatureExtractor", "build_policy", "ARCH", "EXPERT", "collect_episode", "collate", "train_epoch",
           "train", "Stage", "plan_stages"]

REPO_ROOT = Path(__file__).resolve().parents[1]

#: Which network each agent trains, and which expert labels its data (LAW: path-aligned).
ARCH = {"seq2seq": "seq2seq", "cma": "cma", "law": "cma"}
EXPERT = {"seq2seq": "shortest_path", "cma": "shortest_path", "law": "path_aligned"}


def _resolve(path: str | Path) -> Path:
    p = Path(path)
    return p if p.is_absolute() or p.exists() else REPO_ROOT / p


def encoder_record(unet: str | Path, depth: str | Path) -> dict[str, Any]:
    """The ``encoders`` entry of a checkpoint config: paths plus the content hash of each file.

    A policy is only valid on the features it was trained on; the hash lets the agent refuse
    an encoder file that was replaced (a retrained U-Net released under the same name) instead
    of silently acting on different features.
    """
    return {"unet": str(unet), "depth": str(depth),
            "sha256": {"unet": file_sha256(_resolve(unet)), "depth": file_sha256(_resolve(depth))}}


def check_encoders(record: dict[str, Any], checkpoint: str | Path, unet: str | Path, depth: str | Path) -> None:
    """Raise if ``unet`` / ``depth`` are not the files ``checkpoint`` was trained with.

    Checkpoints written before the hashes were recorded carry none and are not checked.
    """
    pinned = record.get("sha256") or {}
    for name, path in (("unet", unet), ("depth", depth)):
        want = pinned.get(name)
        if want is None:
            continue
        have = file_sha256(_resolve(path))
        if have != want:
            raise ValueError(f"{checkpoint}: trained on the {name} encoder with sha256 {want} "
                             f"(config encoders.{name} = {record.get(name)}), but {_resolve(path)} has "
                             f"sha256 {have}; pass the encoder it was trained with or retrain the agent")


# -- features ------------------------------------------------------------------------------------

class FeatureExtractor:
    """Frozen-encoder features of one observation, in the exact form the cache stores (fp16).

    The agent and the trainer call the same code, so a policy sees at evaluation exactly the
    numbers it was trained on. Only the U-Net *encoder* runs (stem .. layer4): the decoder is
    at full resolution and would cost more than the rest of the step while no learned baseline
    reads it.
    """

    def __init__(self, unet: str | Path, depth: str | Path, rgb_map: bool, device: torch.device | str = "cpu") -> None:
        self.device = torch.device(device)
        # channels_last: ~30% faster convolutions on the CPU, the same fp16 features.
        self.unet = load_encoder(_resolve(unet), self.device).to(memory_format=torch.channels_last)
        self.depth = load_encoder(_resolve(depth), self.device).to(memory_format=torch.channels_last)
        self.rgb_map = bool(rgb_map)
        self.dims = {"rgb": 8 * self.unet.width, "rgb_map": 8 * self.unet.width,
                     "depth": self.depth.out_dim, "depth_map": 4 * self.depth.width}

    @torch.no_grad()
    def __call__(self, rgb: np.ndarray, depth: np.ndarray) -> dict[str, np.ndarray]:
        """rgb (H, W, 3) uint8, depth (H, W, 1) metres -> rgb (C,), [rgb_map (C, 7, 7)], depth (C,), depth_map."""
        u = self.unet
        x = normalise_rgb(torch.from_numpy(np.ascontiguousarray(rgb))[None].to(self.device))
        e4 = u.layer4(u.layer3(u.layer2(u.layer1(u.pool(u.stem(x))))))
        d = self.depth(normalise_depth(torch.from_numpy(np.ascontiguousarray(depth[..., 0]))[None].to(self.device)))
        out = {"rgb": e4.mean((2, 3))[0], "depth": d["vector"][0], "depth_map": d["spatial"][0]}
        if self.rgb_map:
            out["rgb_map"] = e4[0]
        return {k: v.to(torch.float16).contiguous().cpu().numpy() for k, v in out.items()}

    @staticmethod
    def as_tensors(f: dict[str, np.ndarray], device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
        """One step's features -> (T=1, B=1, ...) float tensors."""
        return {k: torch.from_numpy(v).float()[None, None].to(device) for k, v in f.items()}


def build_policy(arch: str, model_cfg: dict[str, Any], dims: dict[str, int]) -> nn.Module:
    """The network of ``arch`` ('seq2seq' | 'cma') from its model config (core/conf/model/)."""
    if arch == "seq2seq":
        from baselines.seq2seq import Seq2SeqPolicy as cls
    elif arch == "cma":
        from baselines.cma import CMAPolicy as cls
    else:
        raise ValueError(f"unknown architecture {arch!r} (expected seq2seq or cma)")
    kwargs = {k: v for k, v in dict(model_cfg).items() if k != "name"}
    return cls(dims, **kwargs)


# -- collection ----------------------------------------------------------------------------------

class _PolicyStepper:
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

    beta = 1 is teacher forcing (the policy is not even run). Blocked FORWARDs
    (:func:`suite.oracle.blocked_forward`, measured by the GPS) are reported to the oracle as
    the oracle agent does, so the expert label after a bump turns away instead of repeating the
    blocked move, and recorded as ``blocked`` for a bump policy.
    """
    ts = env.reset(episode)
    oracle = env.oracle()
    expert_fn: Callable = oracle.shortest_path_action if expert == "shortest_path" else oracle.path_aligned_action
    stepper = _PolicyStepper(policy, np.asarray(episode.instruction_tokens), device) if beta < 1.0 else None
    bump = bool(getattr(policy, "bump", False))
    steps: dict[str, list] = {k: [] for k in ("expert", "executed", "source", "policy", "progress", "blocked")}
    feats: dict[str, list] = {}
    last_action, last_xy = None, None
    while True:
        xy = np.asarray(ts.observation["pose"][:2], np.float64)   # the GPS, as the agent reads it
        moved = None if last_xy is None else float(np.linalg.norm(xy - last_xy))
        blocked = moved is not None and blocked_forward(last_action, moved)
        if blocked:
            oracle.note_collision(env.pose())
        oracle.tick()
        pose = env.pose()
        a_exp = int(expert_fn(pose))
        steps["blocked"].append(int(blocked))   # recorded for every policy; a bump policy reads it
        f = extractor(ts.observation["rgb"], ts.observation["depth"])
        for k, v in f.items():
            feats.setdefault(k, []).append(v)
        prev = 0 if moved is None else prev_token(last_action, moved, bump)
        a_pol = stepper(f, prev) if stepper is not None else -1
        from_expert = stepper is None or bool(rng.random() < beta)
        a = a_exp if from_expert else a_pol
        steps["expert"].append(a_exp)
        steps["executed"].append(a)
        steps["source"].append(int(from_expert))
        steps["policy"].append(a_pol)
        steps["progress"].append(oracle.progress(np.asarray(pose[:2])))
        ts = env.step(a)
        last_action, last_xy = a, xy
        if ts.last() or len(steps["expert"]) >= max_steps:
            break
    traj = {k: np.stack(v) for k, v in feats.items()}
    traj.update({k: np.asarray(steps[k], np.int8) for k in ("expert", "executed", "source", "policy", "blocked")})
    traj["progress"] = np.asarray(steps["progress"], np.float32)
    traj["tokens"] = np.asarray(episode.instruction_tokens, np.int16)
    return traj


# -- training ------------------------------------------------------------------------------------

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


def pad_tokens(trajs: list[dict[str, np.ndarray]]) -> torch.Tensor:
    """Instruction tokens of a batch, cut to its longest instruction: (B, L) int64."""
    L = max(int((t["tokens"] != 0).sum()) for t in trajs)
    tok = np.zeros((len(trajs), max(L, 1)), np.int64)
    for b, t in enumerate(trajs):
        tok[b] = t["tokens"][: tok.shape[1]]
    return torch.from_numpy(tok)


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


def _length(traj: dict[str, np.ndarray]) -> int:
    return len(traj["expert"]) if "expert" in traj else len(traj["progress"])


class _Objective(nn.Module):
    """The learner's loss as a module, so DistributedDataParallel wraps one forward that
    touches every parameter (instruction encoder included)."""

    def __init__(self, learner: "Learner") -> None:
        super().__init__()
        self.policy = learner.policy
        self._loss = learner.loss

    def forward(self, trajs: list[dict[str, np.ndarray]], norm: dict[str, float]) -> tuple[torch.Tensor, dict]:
        if not trajs:  # the last, short global batch left this rank nothing: join with a zero loss
            zero = sum(p.sum() for p in self.policy.parameters()) * 0.0
            return zero, {"loss": 0.0, "steps": 0}
        return self._loss(trajs, norm)


def train_epoch(learner: "Learner", optim: torch.optim.Optimizer, cache: Any, indices: list[int],
                ocfg: DictConfig, rng: np.random.Generator, bar: Any = None,
                objective: nn.Module | None = None) -> dict[str, float]:
    """One pass over ``indices`` of the cache in shuffled batches of ``ocfg.batch_size`` trajectories.

    With ``objective`` (a DDP-wrapped :class:`_Objective`) every rank draws the same shuffled
    global batches and trains on its slice of each; the gradients are averaged by DDP.
    """
    policy = learner.policy
    policy.train()
    order = rng.permutation(np.asarray(indices, np.int64))
    bs = int(ocfg.batch_size)
    tot: dict[str, float] = {}
    nb, steps, t0 = 0, 0, time.perf_counter()
    t_train = 0.0
    rank, world = (dist.get_rank(), dist.get_world_size()) if objective is not None else (0, 1)
    for s in range(0, len(order), bs):
        batch_idx = order[s: s + bs]
        trajs = [cache.get(int(i)) for i in batch_idx[rank::world]]  # this rank's share of the global batch
        t1 = time.perf_counter()
        if objective is None:
            loss, info = learner.loss(trajs)
        else:
            counts = torch.tensor([len(trajs), sum(_length(t) for t in trajs)], dtype=torch.float64)
            dist.all_reduce(counts)
            loss, info = objective(trajs, {"trajectories": float(counts[0]), "steps": float(counts[1]),
                                           "world": world})
        optim.zero_grad(set_to_none=True)
        loss.backward()
        if ocfg.get("grad_clip"):
            nn.utils.clip_grad_norm_(policy.parameters(), float(ocfg.grad_clip))
        optim.step()
        t_train += time.perf_counter() - t1
        for k, v in info.items():
            if k != "steps":
                tot[k] = tot.get(k, 0.0) + v * info["steps"]
        steps += info["steps"]
        nb += 1
        if bar is not None:
            bar.update(len(trajs))
            bar.set_postfix(loss=f"{info['loss']:.3f}")
    wall = time.perf_counter() - t0
    out = {k: v / max(1, steps) for k, v in tot.items()}
    out.update(batches=nb, steps=steps, wall_s=wall, steps_per_s=steps / max(wall, 1e-9),
               train_steps_per_s=steps / max(t_train, 1e-9))
    return out


# -- stages, state, checkpoints --------------------------------------------------------------------

class Stage(dict):
    """kind ('tf' | 'dagger'), iteration n, beta, episodes to collect, epochs."""


def plan_stages(sched: DictConfig, p: float | None = None, dagger: bool = True) -> list[Stage]:
    """Teacher forcing (beta 1), then DAgger iterations n = 1..N with beta = p ** n.

    ``p`` overrides the schedule's expert probability base (WS-MGMap uses 0.5); ``dagger=False``
    keeps teacher forcing only (the paper's "without DAgger" ablation).
    """
    stages = []
    if int(sched.tf.epochs) > 0 or int(sched.tf.episodes or 0) != 0:
        stages.append(Stage(kind="tf", n=0, beta=1.0, episodes=sched.tf.episodes, epochs=int(sched.tf.epochs)))
    p = float(sched.dagger.p if p is None else p)
    for n in range(1, (int(sched.dagger.iterations) if dagger else 0) + 1):
        stages.append(Stage(kind="dagger", n=n, beta=p ** n, episodes=int(sched.dagger.episodes),
                            epochs=int(sched.dagger.epochs)))
    return stages


#: Settings that only affect training on the cache, so a resumed run may change them (for
#: example a longer or faster schedule on trajectories already collected).
TRAINING_ONLY = ("optim.lr", "optim.grad_clip", "schedule.lr", "schedule.tf.epochs", "schedule.dagger.epochs",
                 "schedule.dagger.iterations")  # iterations: only those not yet run are affected


def _training_only_changes(old: dict[str, Any], new: dict[str, Any]) -> list[str] | None:
    """The TRAINING_ONLY keys that differ between two checkpoint configs, or None if anything
    else differs."""
    def strip(c: dict[str, Any]) -> dict[str, Any]:
        c = json.loads(json.dumps(c))
        for key in TRAINING_ONLY:
            node = c
            *parents, leaf = key.split(".")
            for p in parents:
                node = node.get(p, {})
            node.pop(leaf, None)
        return c

    if strip(old) != strip(new):
        return None

    def get(c: dict[str, Any], key: str) -> Any:
        for p in key.split("."):
            c = c.get(p, {}) if isinstance(c, dict) else {}
        return c

    return [f"{k}: {get(old, k)} -> {get(new, k)}" for k in TRAINING_ONLY if get(old, k) != get(new, k)]


def _stage_overrides(cfg: DictConfig) -> dict[str, Any]:
    if str(cfg.agent) != "wsmgmap":
        return {}
    return {"p": float(cfg.wsmgmap.dagger_p), "dagger": bool(cfg.wsmgmap.dagger)}


def _episode_pool(cfg: DictConfig, splits: list[str]) -> tuple[list[Any], dict[str, dict], Path]:
    """Episodes (and GT) of the given splits: the pool teacher forcing and DAgger draw from."""
    from suite.run import load_split

    pool, gts = [], {}
    for split in splits:
        c = cfg.copy()
        OmegaConf.set_struct(c, False)
        c.split, c.episodes = split, None
        root, eps, gt = load_split(c)
        pool.extend(eps)
        gts.update(gt)
    return pool, gts, root


def dataset_vocab(root: Path, split: str) -> list[str]:
    """The word list the dataset's instruction ids index (recorded in checkpoints)."""
    from suite.episodes import load

    return load(root / f"{split}.json.gz")[1].words


def _pick(pool: list[Any], n: int | None, seed: int, stage: int) -> list[Any]:
    """A seeded subset of the pool, grouped by house so the env reloads as few houses as possible."""
    rng = np.random.default_rng([seed, 7919, stage])
    idx = rng.permutation(len(pool))
    if n is not None and int(n) >= 0:
        idx = idx[: int(n)]
    chosen = [pool[i] for i in idx]
    return sorted(chosen, key=lambda e: e.scene_id)  # stable: keeps the seeded order within a house


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _save_atomic(obj: Any, path: Path) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    tmp.replace(path)


def release(policy: nn.Module, config: dict[str, Any], metrics: dict[str, Any], path: Path) -> Path:
    """The checkpoint agents load: fp32 state dict + its config + metrics, weights_only-readable."""
    path.parent.mkdir(parents=True, exist_ok=True)
    sd = {k: v.detach().cpu().clone() for k, v in policy.state_dict().items()}
    _save_atomic({"state_dict": sd, "config": config, "metrics": metrics}, path)
    return path


class Learner:
    """What the shared trainer needs from an agent family: the network (``policy``), the
    checkpoint ``config``, how to ``collect`` one trajectory and the ``loss`` of a batch of
    cached trajectories. Baselines use :class:`BaselineLearner`; WS-MGMap its own
    (:class:`agents.wsmgmap.WSMGMapLearner`)."""

    policy: nn.Module
    config: dict[str, Any]
    log_fields: list[str] = []

    def collect(self, env: Any, episode: Any, beta: float, rng: np.random.Generator, max_steps: int
                ) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def loss(self, trajs: list[dict[str, np.ndarray]], norm: dict[str, float] | None = None
             ) -> tuple[torch.Tensor, dict[str, float]]:
        raise NotImplementedError

    @staticmethod
    def recorded(config: dict[str, Any]) -> dict[str, Any]:
        """The parts of a checkpoint config that decide what a collected trajectory records
        (expert, encoders, features); the rest of the config (network, loss) only trains on it."""
        raise NotImplementedError

    @staticmethod
    def missing(have: dict[str, Any], need: dict[str, Any]) -> list[str]:
        """Keys of ``need`` (a run's :func:`teacher_data`) that data recorded as ``have`` does not meet."""
        return [k for k in need if need[k] != have.get(k)]

    @staticmethod
    def unneeded(have: dict[str, Any], need: dict[str, Any]) -> tuple[str, ...]:
        """Arrays that data recorded as ``have`` stores and a run needing ``need`` never reads
        (dropped when it copies the data)."""
        return ()


class BaselineLearner(Learner):
    """Seq2Seq / CMA / LAW: frozen-encoder features per step, action labels from an expert."""

    log_fields = ["accuracy"]

    def __init__(self, cfg: DictConfig, device: torch.device) -> None:
        agent = str(cfg.agent)
        self.arch = ARCH[agent]
        self.expert = EXPERT[agent] if cfg.expert in (None, "auto") else str(cfg.expert)
        model_cfg = OmegaConf.to_container(cfg.model[self.arch], resolve=True)
        uses_map = self.arch == "cma"
        self.extractor = FeatureExtractor(cfg.encoders.unet, cfg.encoders.depth, rgb_map=uses_map, device=device)
        self.feat_keys = ["rgb", "depth", "depth_map"] + (["rgb_map"] if uses_map else [])
        self.device = device
        self.ocfg = cfg.optim
        torch.manual_seed(int(cfg.seed))
        self.policy = build_policy(self.arch, model_cfg, self.extractor.dims).to(device)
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


def teacher_data(learner: Learner, config: dict[str, Any]) -> dict[str, Any]:
    """What decides a run's teacher-forcing trajectories: which episodes (dataset, seed, splits,
    count, step cap; :func:`_pick` is seeded by these), the contact rule they were driven under
    and what is recorded of them."""
    sched = config.get("schedule", {})
    tf = sched.get("tf", {})
    return {"dataset": config.get("dataset"), "rule": config.get("rule", RULES[1]), "seed": config.get("seed"),
            "splits": tf.get("splits"),
            "episodes": tf.get("episodes"), "collect_max_steps": sched.get("collect_max_steps"),
            **learner.recorded(config)}


def reuse_teacher_data(learner: Learner, config: dict[str, Any], source: Path, cache: Any) -> dict[str, Any]:
    """Copy another run's teacher-forcing trajectories instead of collecting them again.

    Variants that differ only in the network or the loss (WS-MGMap's map / aux ablations, say)
    collect byte-identical teacher-forcing data: the expert drives and the network is not run.
    The source run's saved config must agree on everything :func:`teacher_data` lists; its
    stage 0 must be collected. Returns this run's collection record."""
    from agents.cache import TrajectoryCache

    state_file = source / "state.json"
    if not state_file.exists():
        raise SystemExit(f"error: cache.tf_from={source}: no state.json there (not a training run directory)")
    src = json.loads(state_file.read_text())
    done = [c for c in src.get("collect", []) if c.get("stage") == 0]
    if not done:
        raise SystemExit(f"error: cache.tf_from={source}: that run has not collected its teacher-forcing stage yet")
    mine, theirs = teacher_data(learner, config), teacher_data(learner, src.get("config", {}))
    diff = learner.missing(theirs, mine)
    if diff:
        raise SystemExit(f"error: cache.tf_from={source}: its teacher-forcing data differs from this run's in "
                         + "; ".join(f"{k} ({theirs.get(k)!r} there, {mine[k]!r} here)" for k in diff))
    src_cache = TrajectoryCache(source / "cache.lmdb", readonly=True)
    try:
        cache.extend_from(src_cache, int(done[0]["episodes"]), drop=learner.unneeded(theirs, mine))
    finally:
        src_cache.close()
    return {**done[0], "copied_from": str(source)}


def make_learner(cfg: DictConfig, device: torch.device) -> Learner:
    agent = str(cfg.agent)
    if agent == "wsmgmap":
        from agents.wsmgmap import WSMGMapLearner

        torch.manual_seed(int(cfg.seed))
        return WSMGMapLearner(cfg, device)
    if agent not in ARCH:
        raise SystemExit(f"error: agent must be one of {', '.join([*ARCH, 'wsmgmap'])}, not {agent!r}")
    return BaselineLearner(cfg, device)


def train(cfg: DictConfig) -> dict[str, Any]:
    """Run (or resume) the whole schedule; returns the final metrics."""
    from tqdm import tqdm

    from agents.cache import TrajectoryCache
    from suite.env import VLNEnv, env_config

    torch.set_num_threads(int(cfg.threads))
    device = torch.device("cuda" if cfg.device == "cuda" or (cfg.device == "auto" and torch.cuda.is_available())
                          else "cpu")
    # torchrun: every rank trains on its slice of each global batch; rank 0 alone collects,
    # writes the cache, the state, the logs and the checkpoints.
    world = int(os.environ.get("WORLD_SIZE", "1"))
    own_group = world > 1 and not dist.is_initialized()
    if own_group:
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    rank = dist.get_rank() if world > 1 else 0
    if device.type == "cuda" and world > 1:
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", rank)))
        torch.cuda.set_device(device)
    lead = rank == 0
    seed = int(cfg.seed)
    run_dir = Path(cfg.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    sched, ocfg = cfg.schedule, cfg.optim
    learner = make_learner(cfg, device)
    policy = learner.policy
    optim = torch.optim.Adam(policy.parameters(), lr=float(ocfg.lr))
    pool, gt, root = _episode_pool(cfg, list(sched.tf.splits))
    ck_config = {**learner.config, "dataset": str(cfg.dataset.name),
                 # the contact rule the policy was trained under (checkpoints without it: no_sliding)
                 "rule": contact_rule(bool(cfg.env.allow_sliding)),
                 "vocab": dataset_vocab(root, str(sched.tf.splits[0])),
                 "schedule": OmegaConf.to_container(sched, resolve=True),
                 "optim": OmegaConf.to_container(ocfg, resolve=True), "seed": seed}

    # Resume: state.pt is the truth (model, optimizer, position); the cache is cut back to it.
    state_path = run_dir / "state.pt"
    state: dict[str, Any] = {"stage": 0, "collected": False, "epoch": 0, "cache_count": 0, "history": [],
                             "collect": [], "config": json.loads(json.dumps(ck_config))}
    if cfg.resume and state_path.exists():
        saved = torch.load(state_path, map_location=device, weights_only=True)
        state = json.loads(saved["state"])
        new_config = json.loads(json.dumps(ck_config))
        changed = _training_only_changes(state.get("config", {}), new_config)
        if changed is None:
            raise SystemExit(f"error: {run_dir} holds a run with a different configuration; resume it with the "
                             f"same settings (only {', '.join(TRAINING_ONLY)} may change), or start over with "
                             f"resume=false (or another run_dir)")
        mine, theirs = set(policy.state_dict()), set(saved["policy"])
        if mine != theirs:  # same config, different code: e.g. a run saved before a network change
            raise SystemExit(f"error: {state_path} holds a {learner.config.get('arch')!r} network whose parameters "
                             f"do not match this code's (saved only: {', '.join(sorted(theirs - mine)) or '-'}; "
                             f"expected: {', '.join(sorted(mine - theirs)) or '-'}); start over with resume=false "
                             f"(or another run_dir)")
        policy.load_state_dict(saved["policy"])
        optim.load_state_dict(saved["optim"])
        if changed:
            # The cached trajectories do not depend on these; later epochs use the new values.
            print(f"resuming with changed training settings: {', '.join(changed)}")
            state.setdefault("changes", []).append({"stage": state["stage"], "epoch": state["epoch"],
                                                    "changed": changed})
            state["config"] = new_config
            for g in optim.param_groups:
                g["lr"] = float(ocfg.lr)
        print(f"resuming {run_dir}: stage {state['stage']}, epoch {state['epoch']}, "
              f"{state['cache_count']} cached trajectories")
    cache = TrajectoryCache(run_dir / "cache.lmdb", map_size=int(cfg.cache.map_size))
    # A stage interrupted while collecting keeps the episodes it finished (collect.json, written
    # after each one): they do not depend on when the run stopped.
    partial_path = run_dir / "collect.json"
    partial = json.loads(partial_path.read_text()) if cfg.resume and partial_path.exists() else None
    if not (partial and not state["collected"] and partial["stage"] == state["stage"]
            and partial["start"] == state["cache_count"] and partial.get("config") == state["config"]):
        partial = None
    if lead:
        dropped = cache.truncate(int(state["cache_count"]) + (int(partial["done"]) if partial else 0))
        if dropped:
            print(f"dropped {dropped} trajectories collected after the last saved state")
    log_path = run_dir / "log.csv"
    if lead and not (cfg.resume and state_path.exists()) and log_path.exists():
        log_path.unlink()  # a fresh run starts a fresh log
    objective = None
    if world > 1:
        from torch.nn.parallel import DistributedDataParallel

        objective = DistributedDataParallel(_Objective(learner), device_ids=[device] if device.type == "cuda" else None)
        dist.barrier()

    def save_state() -> None:
        state["cache_count"] = len(cache)
        if not lead:
            return
        _save_atomic({"policy": policy.state_dict(), "optim": optim.state_dict(), "state": json.dumps(state)},
                     state_path)
        (run_dir / "state.json").write_text(json.dumps({k: v for k, v in state.items() if k != "history"},
                                                       indent=1) + "\n")

    fields = ["stage", "kind", "n", "beta", "epoch", "loss", "action_loss", "progress_loss", *learner.log_fields,
              "steps", "steps_per_s", "train_steps_per_s", "wall_s", "trajectories"]
    tb = None
    if lead and cfg.get("tensorboard", True) and importlib.util.find_spec("tensorboard") is not None:
        from torch.utils.tensorboard import SummaryWriter
        tb = SummaryWriter(str(run_dir / "tb"))

    stages = plan_stages(sched, **_stage_overrides(cfg))
    env = None
    epochs_this_run = 0
    stop_after = None if cfg.stop_after_epochs is None else int(cfg.stop_after_epochs)
    metrics: dict[str, Any] = {}
    try:
        for si, st in enumerate(stages):
            if si < state["stage"]:
                continue
            # 1. Collect this stage's trajectories (beta = 1: teacher forcing).
            if not state["collected"] and not lead:
                dist.barrier()  # rank 0 is collecting
                state["collected"], state["epoch"] = True, 0
            if not state["collected"] and si == 0 and st["kind"] == "tf" and cfg.cache.get("tf_from"):
                if lead:
                    rec = reuse_teacher_data(learner, ck_config, Path(str(cfg.cache.tf_from)), cache)
                    state["collect"].append(rec)
                    print(f"teacher-forcing stage: {rec['episodes']} trajectories copied from {rec['copied_from']}")
                state["collected"], state["epoch"] = True, 0
                save_state()
                if world > 1:
                    dist.barrier()
            if not state["collected"]:
                episodes = _pick(pool, st["episodes"], seed, si)
                policy.eval()
                t0, n_steps, src, n_src = time.perf_counter(), 0, 0, 0
                start = len(cache) - int(state["cache_count"])  # episodes of this stage already cached
                if start:
                    print(f"resuming the collection of stage {si}: {start} of {len(episodes)} episodes kept")
                def tally(traj: dict[str, np.ndarray]) -> None:
                    nonlocal n_steps, src, n_src
                    n_steps += int(traj["steps"]) if "steps" in traj else len(traj["expert"])
                    src += int(traj["source"].sum())
                    n_src += len(traj["source"])  # per step (baselines) or per decision (WS-MGMap)

                for i in range(int(state["cache_count"]), len(cache)):
                    tally(cache.get(i))

                def bar_wrap(it: Any, n: int, st: Stage = st) -> Any:
                    return tqdm(it, total=n, desc=f"collect {st['kind']} {st['n']} (beta {st['beta']:.3f})",
                                unit="ep", disable=not cfg.progress)
                if str(cfg.collect.get("backend", "local")) == "ray":
                    from suite.distributed import collect_on_ray

                    weights = ({k: v.detach().cpu() for k, v in policy.state_dict().items()}
                               if st["beta"] < 1 else None)
                    stream = (t for _, t in collect_on_ray(
                        OmegaConf.to_yaml(cfg, resolve=True), root / "scenes", gt, episodes, weights,
                        float(st["beta"]), si, int(cfg.collect.max_steps), int(cfg.collect.workers),
                        cfg.collect.get("ray_address"), start=start))
                else:
                    if env is None:
                        env = VLNEnv(pool, root / "scenes", env_config(cfg, seed), gt=gt)
                    stream = (learner.collect(env, ep, float(st["beta"]), np.random.default_rng([seed, si, ei]),
                                              int(cfg.collect.max_steps))
                              for ei, ep in enumerate(episodes) if ei >= start)
                for traj in bar_wrap(stream, len(episodes) - start):
                    cache.append(traj)
                    _write_atomic(partial_path, json.dumps({"stage": si, "start": int(state["cache_count"]),
                                                            "done": len(cache) - int(state["cache_count"]),
                                                            "config": state["config"]}))
                    tally(traj)
                wall = time.perf_counter() - t0
                state["collect"].append({"stage": si, "episodes": len(episodes), "steps": n_steps,
                                         "expert_share": src / max(1, n_src), "wall_s": wall,
                                         "env_steps_per_s": n_steps / max(wall, 1e-9)})
                state["collected"], state["epoch"] = True, 0
                save_state()
                partial_path.unlink(missing_ok=True)
                if world > 1:
                    dist.barrier()
            # 2. Train E epochs on the aggregate cache.
            indices = list(range(len(cache)))
            while state["epoch"] < st["epochs"]:
                if stop_after is not None and epochs_this_run >= stop_after:
                    print(f"stopping after {epochs_this_run} epoch(s) as asked (stop_after_epochs); "
                          f"re-run the same command to resume")
                    return {"stopped": True, **metrics}
                e = state["epoch"]
                torch.manual_seed((seed * 1_000_003 + si * 1009 + e) & 0x7FFFFFFF)
                rng = np.random.default_rng([seed, si, e, 1])
                bar = tqdm(total=len(indices), desc=f"train {st['kind']} {st['n']} epoch {e + 1}/{st['epochs']}",
                           unit="traj", disable=not (cfg.progress and lead))
                m = train_epoch(learner, optim, cache, indices, ocfg, rng, bar, objective)
                bar.close()
                row = {"stage": si, "kind": st["kind"], "n": st["n"], "beta": st["beta"], "epoch": e + 1,
                       "trajectories": len(indices), **{k: m[k] for k in fields if k in m}}
                state["history"].append(row)
                new = not log_path.exists()
                with open(log_path if lead else os.devnull, "a", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
                    if new:
                        w.writeheader()
                    w.writerow(row)
                if tb is not None:
                    step = len(state["history"])
                    for k in ("loss", "action_loss", "progress_loss", *learner.log_fields, "train_steps_per_s"):
                        if k in m:
                            tb.add_scalar(f"train/{k}", m[k], step)
                state["epoch"] = e + 1
                epochs_this_run += 1
                save_state()
            # 3. Stage done: release a checkpoint, move on.
            metrics = {"history": state["history"], "collect": state["collect"],
                       "final_loss": state["history"][-1]["loss"] if state["history"] else None,
                       "stages_done": si + 1, "stages": len(stages), "trajectories": len(cache)}
            if lead:
                release(policy, ck_config, metrics, Path(cfg.out))
            state.update(stage=si + 1, collected=False, epoch=0)
            save_state()
    finally:
        if env is not None:
            env.close()
        cache.close()
        if tb is not None:
            tb.close()
        if own_group:
            dist.destroy_process_group()
    if not metrics:  # everything was done already (a finished run re-invoked)
        metrics = {"history": state["history"], "collect": state["collect"],
                   "final_loss": state["history"][-1]["loss"] if state["history"] else None,
                   "stages_done": len(stages), "stages": len(stages), "trajectories": state["cache_count"]}
        if lead and not Path(cfg.out).exists():
            release(policy, ck_config, metrics, Path(cfg.out))
    return {"stopped": False, **metrics}
