"""The shared imitation trainer of the learned agents: teacher forcing + DAgger.

It names no architecture: the agent family's learner (:mod:`agents.learners`, found by the
agent name) builds the network and says how to collect and score a trajectory; the baselines'
is :class:`baselines.imitation.BaselineLearner`, WS-MGMap's :class:`agents.wsmgmap.WSMGMapLearner`.
Read top to bottom (CleanRL style), :func:`train` does:

1. **Stages.** Stage 0 is teacher forcing (the expert always acts); stages 1..N are DAgger
   iterations, where the executed action is the expert's with probability ``beta = p ** n``
   and the policy's argmax otherwise. The label is always the expert's action.
2. **Collection** (the learner's ``collect``; baselines: :func:`baselines.imitation.collect_episode`):
   run an episode in :class:`suite.env.VLNEnv`; at every step run the frozen encoders **once**
   (:class:`agents.features.FeatureExtractor`) and store the
   per-step features (fp16), the expert action, the executed action, its source (expert or
   policy), the progress target and the instruction tokens as one LMDB record
   (:mod:`agents.cache`). Images are never stored. In teacher forcing the instructions of one
   path drive the same trajectory, so each path is simulated once and its other episodes are
   stored as aliases with their own tokens (``collect.share_paths``).
3. **Training** (:func:`train_epoch`): shuffled batches of 5 cached trajectories, padded and
   time-major; cross-entropy with inflection weight 3.2 where the expert action changes, plus
   a progress-monitor MSE; Adam at ``schedule.lr`` (VLN-CE's 2.5e-4 in the paper schedules).
   DAgger retrains on the whole aggregate cache.
4. **Resume.** After collection, after every epoch and every ``checkpoint_every_s`` within
   one ``<run_dir>/state.pt`` (model, optimizer, stage, epoch, batch, cache count) is written
   atomically, with ``state.json`` as a readable mirror; while a stage collects,
   ``collect.json`` counts its finished episodes. A restarted run truncates the LMDB cache to
   the recorded count (plus the finished episodes of an interrupted collection, which it does
   not collect again) and continues; every random draw is seeded by (seed, stage, epoch /
   episode, batch), so the resumed run ends with the same weights as an uninterrupted one
   (tested). A cache shorter than the count (lost with its machine, or freed to save disk)
   is collected again first, each DAgger stage with the weights that collected it (kept in
   state.pt), so only state.pt has to outlive a machine.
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
from omegaconf import DictConfig, OmegaConf

from agents.checkpoint_io import read_run_state
from agents.device import pick_device
from agents.learners import Learner, make_learner, path_key
from core.rules import RULES, contact_rule
from suite.agents import register_trainer
from suite.build import FORMAT

__all__ = ["train_epoch", "train", "Stage", "plan_stages", "release", "teacher_data", "reuse_teacher_data"]

# -- training ------------------------------------------------------------------------------------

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
                objective: nn.Module | None = None, *, epoch_seed: int = 0, resume: dict[str, Any] | None = None,
                checkpoint: Callable[[dict[str, Any]], None] | None = None,
                checkpoint_every_s: float = float("inf")) -> dict[str, float]:
    """One pass over ``indices`` of the cache in shuffled batches of ``ocfg.batch_size`` trajectories.

    With ``objective`` (a DDP-wrapped :class:`_Objective`) every rank draws the same shuffled
    global batches and trains on its slice of each; the gradients are averaged by DDP.

    An epoch can be hours long (WS-MGMap at VLN-CE's scale on a CPU), so it can be cut and
    resumed in the middle: at most every ``checkpoint_every_s`` seconds ``checkpoint`` receives
    the position and running sums (the caller saves them with the model and optimizer), and
    ``resume`` (such a record) skips the batches already trained. torch is reseeded from
    (``epoch_seed``, batch) before every batch, so a resumed epoch ends exactly as an
    uninterrupted one.
    """
    policy = learner.policy
    policy.train()
    order = rng.permutation(np.asarray(indices, np.int64))
    bs = int(ocfg.batch_size)
    part = resume or {"batch": 0, "tot": {}, "steps": 0, "t_train": 0.0, "wall_s": 0.0}
    tot: dict[str, float] = dict(part["tot"])
    start, steps, t_train, wall0 = int(part["batch"]), part["steps"], float(part["t_train"]), float(part["wall_s"])
    t0 = last_save = time.perf_counter()
    rank, world = (dist.get_rank(), dist.get_world_size()) if objective is not None else (0, 1)
    starts = range(0, len(order), bs)
    if bar is not None and start:
        bar.update(min(len(order), start * bs))
    nb = start
    for b in range(start, len(starts)):
        torch.manual_seed((epoch_seed * 1_000_003 + b) & 0x7FFFFFFF)
        batch_idx = order[starts[b]: starts[b] + bs]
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
            bar.update(len(batch_idx))
            bar.set_postfix(loss=f"{info['loss']:.3f}")
        if checkpoint is not None and nb < len(starts) and time.perf_counter() - last_save >= checkpoint_every_s:
            checkpoint({"batch": nb, "tot": dict(tot), "steps": steps, "t_train": t_train,
                        "wall_s": wall0 + time.perf_counter() - t0})
            last_save = time.perf_counter()
    wall = wall0 + time.perf_counter() - t0
    out = {k: v / max(1, steps) for k, v in tot.items()}
    out.update(batches=nb, steps=steps, wall_s=wall, steps_per_s=steps / max(wall, 1e-9),
               train_steps_per_s=steps / max(t_train, 1e-9))
    return out


# -- stages, state, checkpoints --------------------------------------------------------------------

class Stage(dict):
    """kind ('tf' | 'dagger'), iteration n, beta, episodes to collect, epochs."""


def plan_stages(sched: DictConfig, dagger: bool = True) -> list[Stage]:
    """Teacher forcing (beta 1), then DAgger iterations n = 1..N with beta = p ** n, p the
    schedule's ``dagger.p``; ``dagger=False`` keeps teacher forcing only (the paper's "without
    DAgger" ablation)."""
    stages = []
    if int(sched.tf.epochs) > 0 or int(sched.tf.episodes or 0) != 0:
        stages.append(Stage(kind="tf", n=0, beta=1.0, episodes=sched.tf.episodes, epochs=int(sched.tf.epochs)))
    p = float(sched.dagger.p)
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


def episode_pool(cfg: DictConfig, splits: list[str]) -> tuple[list[Any], dict[str, dict], Path]:
    """Episodes (and GT) of the given splits: the pool teacher forcing and DAgger draw from."""
    from suite.datasets import load_split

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


def pick_episodes(pool: list[Any], n: int | None, seed: int, stage: int, by_path: bool = False) -> list[Any]:
    """A seeded subset of the pool, grouped by house so the env reloads as few houses as possible.

    ``by_path`` (teacher forcing) draws whole R2R paths, all of a path's instructions together,
    until ``n`` episodes are drawn: the teacher-forcing collection simulates each path once
    (``collect.share_paths``), so a subset of 3-instruction paths costs a third of as many single
    instructions of different paths."""
    rng = np.random.default_rng([seed, 7919, stage])
    if by_path:
        groups: dict[tuple, list[int]] = {}
        for i, ep in enumerate(pool):
            groups.setdefault(path_key(ep), []).append(i)
        paths = list(groups.values())
        idx = np.asarray([i for k in rng.permutation(len(paths)) for i in paths[k]], np.int64)
    else:
        idx = rng.permutation(len(pool))
    if n is not None and int(n) >= 0:
        idx = idx[: int(n)]
    chosen = [pool[i] for i in idx]
    return sorted(chosen, key=lambda e: e.scene_id)  # stable: keeps the seeded order within a house


def draw_seed(config: Any) -> int:
    """The seed teacher forcing draws its episodes with: ``schedule.tf.episode_seed``, or the
    run's seed where it is null (a run config or a checkpoint config)."""
    pick = (config.get("schedule") or {}).get("tf", {}).get("episode_seed")
    return int(config.get("seed", 0) if pick is None else pick)


def stage_episodes(cfg: DictConfig, pool: list[Any], kind: str, n: int | None, stage: int,
                   seed: int | None = None) -> list[Any]:
    """The episodes stage ``stage`` of a run collects: teacher forcing ("tf") draws whole paths
    seeded by :func:`draw_seed` (or ``seed``: that of the run its data was copied from), so every
    agent and seed of a schedule is taught the same episodes; a DAgger stage draws single
    episodes seeded by the run's seed."""
    tf = kind == "tf"
    if not tf:
        seed = int(cfg.seed)
    return pick_episodes(pool, n, draw_seed(cfg) if seed is None else int(seed), stage, by_path=tf)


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


def teacher_data(learner: Learner, config: dict[str, Any]) -> dict[str, Any]:
    """What decides a run's teacher-forcing trajectories: which episodes (dataset, seed, splits,
    count, step cap; :func:`stage_episodes` draws by these; with the whole pool, ``episodes``
    null, the seed orders the same episodes only, so it does not count), the contact rule they
    were driven under and what is recorded of them."""
    sched = config.get("schedule", {})
    tf = sched.get("tf", {})
    seed = tf.get("episode_seed")
    seed = (config.get("seed") if seed is None else seed) if tf.get("episodes") is not None else None
    return {"dataset": config.get("dataset"), "dataset_format": config.get("dataset_format"),
            "rule": config.get("rule", RULES[1]), "seed": seed,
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
    n, held = int(done[0]["episodes"]), _cached_count(source)
    if held < n:
        raise SystemExit(f"error: cache.tf_from={source}: its cache holds {held} of the {n} "
                         f"teacher-forcing trajectories it recorded (freed, or being collected again); wait "
                         f"for that run, or drop cache.tf_from to collect them here")
    src_cache = TrajectoryCache(source / "cache.lmdb", readonly=True)
    try:
        cache.extend_from(src_cache, n, drop=learner.unneeded(theirs, mine))
    finally:
        src_cache.close()
    # their order is the source's draw: a lost copy simulated again draws with the same seed
    return {**done[0], "copied_from": str(source),
            "drawn_with": int(done[0].get("drawn_with", draw_seed(src.get("config", {}))))}


def _cached_count(run_dir: Path) -> int:
    """How many trajectories a run folder's cache holds (0 without one)."""
    from agents.cache import TrajectoryCache

    if not (run_dir / "cache.lmdb").exists():
        return 0
    c = TrajectoryCache(run_dir / "cache.lmdb", readonly=True)
    try:
        return len(c)
    finally:
        c.close()


def _join_ranks(cfg: DictConfig) -> tuple[torch.device, int, int, bool]:
    """The device and, under torchrun, the process group: (device, world size, rank, whether
    this call created the group). Every rank trains on its slice of each global batch; rank 0
    alone collects, writes the cache, the state, the logs and the checkpoints."""
    try:
        device = pick_device(cfg.device)
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    world = int(os.environ.get("WORLD_SIZE", "1"))
    own_group = world > 1 and not dist.is_initialized()
    if own_group:
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    rank = dist.get_rank() if world > 1 else 0
    if device.type == "cuda" and world > 1:
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", rank)))
        torch.cuda.set_device(device)
    return device, world, rank, own_group


def checkpoint_config(cfg: DictConfig, learner: Learner, root: Path) -> dict[str, Any]:
    """The ``config`` of the checkpoints a run releases: the learner's, plus what decides the
    data (dataset, contact rule, word list, schedule, seed) and the optimiser."""
    sched = cfg.schedule
    return {**learner.config, "dataset": str(cfg.dataset.name), "dataset_format": FORMAT,
            # the contact rule the policy was trained under (checkpoints without it: no_sliding)
            "rule": contact_rule(bool(cfg.env.allow_sliding)),
            "vocab": dataset_vocab(root, str(sched.tf.splits[0])),
            "schedule": OmegaConf.to_container(sched, resolve=True),
            "optim": OmegaConf.to_container(cfg.optim, resolve=True), "seed": int(cfg.seed)}


def _read_state(state_path: Path, device: torch.device) -> dict[str, Any]:
    """state.pt as the trainer wrote it ({"state", "policy", "optim"}); one line if it is not."""
    fix = "start over with resume=false (or another run_dir)"
    what, expected = "training state", "state, policy and optim"
    try:
        saved = read_run_state(state_path, what, ("state", "policy", "optim"), expected, fix, device)
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    if not isinstance(saved["state"], str):
        raise SystemExit(f"error: {state_path}: not a {what} (expected {expected}); {fix}")
    return saved


def _read_partial(path: Path) -> dict[str, Any]:
    """collect.json (the finished episodes of an interrupted collection); one line if it is not."""
    try:
        partial = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        partial = exc
    if not (isinstance(partial, dict) and {"stage", "start", "done"} <= set(partial)):
        raise SystemExit(f"error: {path}: not a collection record (expected stage, start and done); delete it "
                         f"to collect the current stage again from its start")
    return partial


def _resumed_state(cfg: DictConfig, run_dir: Path, state_path: Path, ck_config: dict[str, Any], learner: Learner,
                   optim: torch.optim.Optimizer, device: torch.device) -> tuple[dict[str, Any], dict[str, Any]]:
    """The run's position (stage, epoch, cache count, history): a fresh one, or the saved one
    with the model and optimizer restored from state.pt; and the weights that collected each
    DAgger stage so far (stage number as a string -> state_dict), which a lost cache is
    collected again with. A saved run of another configuration (beyond TRAINING_ONLY settings)
    or another network is refused."""
    policy, ocfg = learner.policy, cfg.optim
    state: dict[str, Any] = {"stage": 0, "collected": False, "epoch": 0, "cache_count": 0, "history": [],
                             "collect": [], "config": json.loads(json.dumps(ck_config))}
    collectors: dict[str, Any] = {}
    if cfg.resume and state_path.exists():
        saved = _read_state(state_path, device)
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
        collectors = dict(saved.get("collectors", {}))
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
    return state, collectors


def _metrics(state: dict[str, Any], stages_done: int, stages: int, trajectories: int) -> dict[str, Any]:
    """What :func:`train` returns and a released checkpoint records of the run so far."""
    return {"history": state["history"], "collect": state["collect"],
            "final_loss": state["history"][-1]["loss"] if state["history"] else None,
            "stages_done": stages_done, "stages": stages, "trajectories": trajectories}


def _log_epoch(log_path: Path | None, fields: list[str], row: dict[str, Any], tb: Any, m: dict[str, float], step: int,
               log_fields: list[str]) -> None:
    """One epoch's row in log.csv (``log_path`` None: not the lead rank) and TensorBoard."""
    new = log_path is not None and not log_path.exists()
    with open(log_path if log_path is not None else os.devnull, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow(row)
    if tb is not None:
        for k in ("loss", "action_loss", "progress_loss", *log_fields, "train_steps_per_s"):
            if k in m:
                tb.add_scalar(f"train/{k}", m[k], step)


def _match_log(log_path: Path, fields: list[str], history: list[dict[str, Any]]) -> None:
    """Make log.csv one row per epoch of the saved history: a run killed after logging an epoch
    but before saving its state trains and logs that epoch again when it resumes."""
    with open(log_path, newline="") as f:
        logged = sum(1 for _ in csv.DictReader(f))
    if logged != len(history):
        tmp = log_path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
            w.writeheader()
            w.writerows(history)
        os.replace(tmp, log_path)


def _collect_stage(cfg: DictConfig, learner: Learner, cache: Any, state: dict[str, Any], st: Stage, si: int,
                   pool: list[Any], gt: dict[str, dict], root: Path, partial_path: Path,
                   local_env: Callable[[], Any], seed_drawn: int | None = None) -> None:
    """Collect stage ``si``'s trajectories into the cache (locally in ``local_env()`` or on Ray),
    from where an interrupted collection stopped, and record the collection in ``state``
    (``seed_drawn``: teacher forcing's draw, where it was copied from a run of another seed)."""
    from tqdm import tqdm

    seed, policy = int(cfg.seed), learner.policy
    episodes = stage_episodes(cfg, pool, st["kind"], st["episodes"], si, seed_drawn)
    base = _shared_paths(episodes) if (st["beta"] >= 1.0 and learner.teacher_path_only
                                       and bool(cfg.collect.get("share_paths", True))) else [None] * len(episodes)
    policy.eval()
    t0, n_steps, n_env_steps, src, n_src = time.perf_counter(), 0, 0, 0, 0
    cached = int(state["cache_count"])   # the cache index of this stage's first episode
    start = len(cache) - cached          # episodes of this stage already cached
    if start:
        print(f"resuming the collection of stage {si}: {start} of {len(episodes)} episodes kept")

    counts: dict[int, tuple[int, int, int]] = {}   # per episode: steps, expert-sourced, sourced rows

    def tally(ei: int, traj: dict[str, np.ndarray] | None) -> None:
        """Count episode ``ei`` (an alias counts as its base, whose features are not decoded again)."""
        nonlocal n_steps, n_env_steps, src, n_src
        if traj is None:
            counts[ei] = counts[base[ei]]
        else:   # source: per step (baselines) or per decision (WS-MGMap)
            steps = int(traj["steps"]) if "steps" in traj else len(traj["expert"])
            counts[ei] = (steps, int(traj["source"].sum()), len(traj["source"]))
        steps, s, n = counts[ei]
        n_steps += steps
        n_env_steps += steps * (base[ei] is None)
        src += s
        n_src += n

    for ei in range(start):
        tally(ei, cache.get(cached + ei) if base[ei] is None else None)

    # Only the episodes that are not aliases of an earlier path are simulated.
    todo = [ei for ei in range(start, len(episodes)) if base[ei] is None]
    if str(cfg.collect.get("backend", "local")) == "ray":
        from agents.collect_ray import collect_on_ray

        weights = ({k: v.detach().cpu() for k, v in policy.state_dict().items()}
                   if st["beta"] < 1 else None)
        leaders = [ei for ei in range(len(episodes)) if base[ei] is None]
        stream = (t for _, t in collect_on_ray(
            OmegaConf.to_yaml(cfg, resolve=True), root / "scenes", gt, [episodes[ei] for ei in leaders], weights,
            float(st["beta"]), si, int(cfg.collect.max_steps), int(cfg.collect.workers),
            cfg.collect.get("ray_address"), start=len(leaders) - len(todo)))
    else:
        env = local_env()
        stream = (learner.collect(env, episodes[ei], float(st["beta"]), np.random.default_rng([seed, si, ei]),
                                  int(cfg.collect.max_steps))
                  for ei in todo)
    desc = f"collect {st['kind']} {st['n']} (beta {st['beta']:.3f})"
    for ei in tqdm(range(start, len(episodes)), desc=desc, unit="ep", disable=not cfg.progress):
        traj = None
        if base[ei] is None:
            traj = next(stream)
            cache.append(traj)
        else:
            cache.append_alias(cached + base[ei], learner.instruction_arrays(episodes[ei]))
        _write_atomic(partial_path, json.dumps({"stage": si, "start": cached, "done": len(cache) - cached,
                                                "config": state["config"]}))
        tally(ei, traj)
    wall = time.perf_counter() - t0
    state["collect"].append({"stage": si, "episodes": len(episodes),
                             "simulated": sum(b is None for b in base), "steps": n_steps,
                             "expert_share": src / max(1, n_src), "wall_s": wall,
                             "env_steps_per_s": n_env_steps / max(wall, 1e-9),
                             "trajectory_steps_per_s": n_steps / max(wall, 1e-9)})


def _recollect_lost(cfg: DictConfig, learner: Learner, cache: Any, state: dict[str, Any], stages: list[Stage],
                    collectors: dict[str, Any], pool: list[Any], gt: dict[str, dict], root: Path, partial_path: Path,
                    local_env: Callable[[], Any]) -> None:
    """Collect again the trajectories a resumed run's cache has lost (a new machine, a freed
    cache): stage by stage, each with the weights that collected it and the same seeds, so the
    cache is rebuilt as it was and the run resumes where its state says. A teacher-forcing stage
    copied from another run is copied again while that run's cache holds it. Each stage's
    steps and expert share are checked against the lost collection's record."""
    policy = learner.policy
    current = {k: v.detach().clone() for k, v in policy.state_dict().items()}
    first = 0   # the cache index of the stage's first trajectory
    for rec in state["collect"]:
        sj, n = int(rec["stage"]), int(rec["episodes"])
        if len(cache) >= first + n:
            first += n
            continue
        st = stages[sj]
        print(f"the cache holds {len(cache)} of the run's {state['cache_count']} trajectories: "
              f"collecting stage {sj} ({st['kind']}) again")
        source = Path(rec["copied_from"]) if rec.get("copied_from") else None
        if source is not None and len(cache) == first and _cached_count(source) >= n:
            reuse_teacher_data(learner, state["config"], source, cache)
            first += n
            continue
        if st["beta"] < 1:
            if str(sj) not in collectors:
                raise SystemExit(f"error: {cfg.run_dir}: its cache lost stage {sj}'s trajectories and its state.pt "
                                 f"does not hold the weights that collected them (saved by an older trainer); "
                                 f"start over with resume=false")
            policy.load_state_dict(collectors[str(sj)])
        scratch = {"cache_count": first, "collect": [], "config": state["config"]}
        _collect_stage(cfg, learner, cache, scratch, st, sj, pool, gt, root, partial_path, local_env,
                       rec.get("drawn_with"))
        again = scratch["collect"][0]
        for key in ("steps", "expert_share"):
            if key in rec and not np.isclose(again[key], rec[key], rtol=0, atol=1e-12):
                raise SystemExit(f"error: {cfg.run_dir}: stage {sj} collected again has {key} {again[key]} where "
                                 f"the lost cache had {rec[key]} (another code version or build?); start over "
                                 f"with resume=false")
        first += n
    policy.load_state_dict(current)
    partial_path.unlink(missing_ok=True)   # its episodes were lost with the cache
    if len(cache) != int(state["cache_count"]):
        raise SystemExit(f"error: {cfg.run_dir}: collected the lost cache again but it holds {len(cache)} "
                         f"trajectories where state.json counts {state['cache_count']}; start over with resume=false")


def _shared_paths(episodes: list[Any]) -> list[int | None]:
    """Per episode, the index of an earlier episode on the same path (:func:`agents.learners.path_key`),
    whose teacher-forcing trajectory it shares; None for the first episode of each path."""
    first: dict[tuple, int] = {}
    base: list[int | None] = []
    for ei, ep in enumerate(episodes):
        key = path_key(ep)
        base.append(first.get(key))
        first.setdefault(key, ei)
    return base


def _lock_run_dir(run_dir: Path) -> Any:
    """Hold ``run_dir/train.lock`` for the life of the process: two trainers appending to one
    cache and state would corrupt both, so a second one is refused with one line."""
    import fcntl

    f = open(run_dir / "train.lock", "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        holder = f.read().strip() or "another process"
        f.close()
        raise SystemExit(f"error: run_dir={run_dir} is being trained by {holder}; wait for it, or stop it "
                         f"and re-run this command to resume") from None
    f.truncate(0)
    f.write(f"pid {os.getpid()}\n")
    f.flush()
    return f


@register_trainer("imitation")
def train(cfg: DictConfig) -> dict[str, Any]:
    """Run (or resume) the whole schedule; returns the final metrics. Registered as
    ``trainer=imitation``, the default of ``python -m suite.train``."""
    from tqdm import tqdm

    from agents.cache import TrajectoryCache
    from suite.env import VLNEnv, env_config

    torch.set_num_threads(int(cfg.threads))
    device, world, rank, own_group = _join_ranks(cfg)
    lead = rank == 0
    seed = int(cfg.seed)
    try:   # before the run folder is made: a refusal leaves nothing behind
        learner = make_learner(cfg, device)
    except ValueError as exc:   # an encoder file that is not one, an option it does not take
        raise SystemExit(f"error: {exc}") from None
    run_dir = Path(cfg.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    lock = _lock_run_dir(run_dir) if lead else None
    sched, ocfg = cfg.schedule, cfg.optim
    policy = learner.policy
    optim = torch.optim.Adam(policy.parameters(), lr=float(ocfg.lr))
    pool, gt, root = episode_pool(cfg, list(sched.tf.splits))
    ck_config = checkpoint_config(cfg, learner, root)

    # Resume: state.pt is the truth (model, optimizer, position); the cache is cut back to it.
    state_path = run_dir / "state.pt"
    state, collectors = _resumed_state(cfg, run_dir, state_path, ck_config, learner, optim, device)
    cache = TrajectoryCache(run_dir / "cache.lmdb", map_size=int(cfg.cache.map_size))
    # A stage interrupted while collecting keeps the episodes it finished (collect.json, written
    # after each one): they do not depend on when the run stopped.
    partial_path = run_dir / "collect.json"
    partial = _read_partial(partial_path) if cfg.resume and partial_path.exists() else None
    # its episodes do not depend on TRAINING_ONLY settings, which a resumed run may change
    if not (partial and not state["collected"] and partial["stage"] == state["stage"]
            and partial["start"] == state["cache_count"]
            and isinstance(partial.get("config"), dict)
            and _training_only_changes(partial["config"], state["config"]) is not None):
        partial = None
    if lead:
        dropped = cache.truncate(int(state["cache_count"]) + (int(partial["done"]) if partial else 0))
        if dropped:
            print(f"dropped {dropped} trajectories collected after the last saved state")
    lost = len(cache) < int(state["cache_count"])   # e.g. a new machine: collected again below, unless finished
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
        _save_atomic({"policy": policy.state_dict(), "optim": optim.state_dict(), "state": json.dumps(state),
                      "collectors": collectors}, state_path)
        _write_atomic(run_dir / "state.json", json.dumps({k: v for k, v in state.items() if k != "history"},
                                                         indent=1) + "\n")

    fields = ["stage", "kind", "n", "beta", "epoch", "loss", "action_loss", "progress_loss", *learner.log_fields,
              "steps", "steps_per_s", "train_steps_per_s", "wall_s", "trajectories"]
    if lead and cfg.resume and state_path.exists() and log_path.exists():
        _match_log(log_path, fields, state["history"])
    tb = None
    if lead and cfg.get("tensorboard", True) and importlib.util.find_spec("tensorboard") is not None:
        from torch.utils.tensorboard import SummaryWriter
        tb = SummaryWriter(str(run_dir / "tb"))

    stages = plan_stages(sched, **learner.stage_options(cfg))
    lost = lost and state["stage"] < len(stages)
    env = None

    def local_env() -> Any:
        """The simulator of local collection, built on first use and closed at the end."""
        nonlocal env
        if env is None:
            env = VLNEnv(pool, root / "scenes", env_config(cfg, seed), gt=gt)
        return env

    if lost and lead:
        _recollect_lost(cfg, learner, cache, state, stages, collectors, pool, gt, root, partial_path, local_env)
    if lost and world > 1:
        dist.barrier()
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
                if lead:   # what an interrupted collection of this stage had cached is replaced by the copy
                    cache.truncate(int(state["cache_count"]))
                    partial_path.unlink(missing_ok=True)
                    rec = reuse_teacher_data(learner, ck_config, Path(str(cfg.cache.tf_from)), cache)
                    state["collect"].append(rec)
                    print(f"teacher-forcing stage: {rec['episodes']} trajectories copied from {rec['copied_from']}")
                state["collected"], state["epoch"] = True, 0
                save_state()
                if world > 1:
                    dist.barrier()
            if not state["collected"]:
                if st["beta"] < 1:   # these weights act in the episodes: kept to collect them again
                    collectors[str(si)] = {k: v.detach().clone() for k, v in policy.state_dict().items()}
                _collect_stage(cfg, learner, cache, state, st, si, pool, gt, root, partial_path, local_env)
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
                rng = np.random.default_rng([seed, si, e, 1])
                bar = tqdm(total=len(indices), desc=f"train {st['kind']} {st['n']} epoch {e + 1}/{st['epochs']}",
                           unit="traj", disable=not (cfg.progress and lead))

                where = {"stage": si, "epoch": e, "trajectories": len(indices), "batch_size": int(ocfg.batch_size)}
                part = state.get("part")
                if part and {k: part.get(k) for k in where} != where:
                    part = None   # saved inside another epoch or batching: not this one's position
                if part:
                    print(f"resuming epoch {e + 1} of stage {si} at batch {part['batch']}")

                def checkpoint(p: dict[str, Any]) -> None:
                    state["part"] = {**where, **p}
                    save_state()

                m = train_epoch(learner, optim, cache, indices, ocfg, rng, bar, objective,
                                epoch_seed=seed * 1_000_003 + si * 1009 + e, resume=part,
                                checkpoint=checkpoint if world == 1 else None,
                                checkpoint_every_s=float(cfg.get("checkpoint_every_s", float("inf"))))
                state["part"] = None
                bar.close()
                row = {"stage": si, "kind": st["kind"], "n": st["n"], "beta": st["beta"], "epoch": e + 1,
                       "trajectories": len(indices), **{k: m[k] for k in fields if k in m}}
                state["history"].append(row)
                _log_epoch(log_path if lead else None, fields, row, tb, m, len(state["history"]), learner.log_fields)
                state["epoch"] = e + 1
                epochs_this_run += 1
                save_state()
            # 3. Stage done: release a checkpoint, move on.
            metrics = _metrics(state, si + 1, len(stages), len(cache))
            if lead:
                release(policy, ck_config, metrics, Path(cfg.out))
                twin = learner.without_dagger(ck_config) if st["kind"] == "tf" and len(stages) > 1 else None
                if twin is not None and cfg.get("tf_only_out"):
                    release(policy, twin, _metrics(state, 1, 1, len(cache)), Path(cfg.tf_only_out))
            state.update(stage=si + 1, collected=False, epoch=0, part=None)
            save_state()
    finally:
        if env is not None:
            env.close()
        cache.close()
        if lock is not None:
            lock.close()
        if tb is not None:
            tb.close()
        if own_group:
            dist.destroy_process_group()
    if not metrics:  # everything was done already (a finished run re-invoked)
        metrics = _metrics(state, len(stages), len(stages), state["cache_count"])
        if lead and not Path(cfg.out).exists():
            release(policy, ck_config, metrics, Path(cfg.out))
    return {"stopped": False, **metrics}
