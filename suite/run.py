"""`python -m suite.run agent=NAME split=SPLIT [dataset=r2r_mini] [episodes=N] [num_envs=K] [seed=S]`

Evaluates an agent on a split: episodes run in K worker processes (houses grouped so each
worker reuses its Physics), results stream back and are appended to `episodes.jsonl` as
each episode finishes, so an interrupted run resumed with the same arguments skips what is
done and ends with the same metrics. A run folder remembers what decided its results (agent,
options, a hash of the weight files, environment, seed); resuming with anything else, e.g. a
retrained checkpoint, is refused unless `resume=false` discards the old episodes. Writes
`metrics.json` and records the run in the results store. The run folder is Hydra's run
directory (`hydra.run.dir=PATH` picks it). If the dataset is not built yet, it is built first.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import logging
import multiprocessing
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any, Callable

from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from core.config import BOOLEAN, INTEGER, Rule, at_least, check_args, hydra_main, one_of, positive_number
from core.io import file_sha256, files_sha256
from core.registry import UnknownName
from core.rules import contact_rule
from scenes.fileio import FileFormatError, atomic_write
from suite.agents import SEED_KEY, find_agent, make_agent, seed_variant, variant_seed
from suite.build import FORMAT
from suite.datasets import load_split, split_by_house
from suite.distributed import RAY_ADDRESS, run_on_ray
from suite.episodes import load
from suite.errors import RunError
from suite.rollout import PREDICTION_FIELDS, run_episodes

log = logging.getLogger(__name__)


def _git_revision() -> str | None:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                           cwd=Path(__file__).resolve().parent)
        return r.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


#: The packages whose versions decide a run's numbers (simulation, rendering, geometry, learning).
VERSIONED = ("mujoco", "dm-control", "numpy", "scipy", "torch", "coacd", "trimesh", "shapely", "scikit-fmm",
             "opencv-python-headless", "hydra-core")


def package_versions() -> dict[str, str | None]:
    """Python's and the deciding packages' versions, recorded with every run: numbers that do not
    come back on another machine are first compared by these (constraints.txt pins them)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def _worker(wid: int, episodes: list, scenes_dir: str, env_yaml: str, agent: str, agent_args: dict,
            seed: int, mode: str, gt: dict, video_dir: str | None, queue, parent: int) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        for row in run_episodes(episodes, Path(scenes_dir), OmegaConf.create(env_yaml), agent, agent_args, seed, mode,
                                gt, Path(video_dir) if video_dir else None):
            if os.getppid() != parent:
                return      # the run was killed: nobody records this worker's episodes any more
            queue.put(("row", row))
    except Exception as e:  # reported by the parent as one line
        queue.put(("error", f"worker {wid}: {type(e).__name__}: {' '.join(str(e).split())}"))
    queue.put(("done", wid))


def _read_done(path: Path) -> dict[str, dict]:
    done = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
                done[str(row["episode_id"])] = row
            except (json.JSONDecodeError, KeyError):
                continue  # a line cut by an interruption is redone
    return done


def agent_arguments(cfg: DictConfig) -> dict[str, Any]:
    """Constructor arguments of the agent: what it takes from the run config
    (``Agent.config_arguments``: WS-MGMap's ``wsmgmap.*`` options), overridden by ``agent_args``."""
    raw = cfg.get("agent_args")
    if raw is not None and not isinstance(raw, DictConfig):
        raise RunError(f"agent_args={raw!r}: expected the agent's constructor arguments as keys, e.g. "
                       f"+agent_args.checkpoint=PATH")
    args = OmegaConf.to_container(raw, resolve=True) if raw else {}
    from_config = getattr(find_agent(str(cfg.agent)), "config_arguments", None)
    return {**from_config(cfg), **args} if from_config is not None else args


def _check_agent(cfg: DictConfig) -> Any:
    """Build the agent once up front, so a missing checkpoint or a bad option is one clear line
    before any worker starts."""
    try:
        agent = make_agent(str(cfg.agent), **agent_arguments(cfg))
    except (FileNotFoundError, ValueError, TypeError) as exc:
        raise RunError(str(exc)) from None
    reason = agent.unfit_for(str(cfg.dataset.name))
    if reason:
        raise RunError(reason)
    variant, (options, _) = str(cfg.variant), variant_seed(str(cfg.variant))
    own = getattr(agent, "variant", None)   # a checkpoint that knows its variant (WS-MGMap's options)
    if own is not None and own != options:
        raise RunError(f"variant: the checkpoint is WS-MGMap variant {own!r} but the options select "
                       f"{options!r}; pass the options it was trained with "
                       f"({' '.join('wsmgmap.' + kv for kv in own.split(',')) if own != 'default' else 'the defaults'})")
    training = getattr(agent, "training", lambda: None)()
    if training is not None and variant != seed_variant(options, training["seed"]):
        want = seed_variant(options, training["seed"])
        raise RunError(f"variant: the checkpoint was trained with seed {training['seed']}, so its results are "
                       f"variant {want!r}, not {variant!r}; run with \"variant='{want}'\" and a run folder of its "
                       f"own (hydra.run.dir=...)")
    return agent


def weights_hash(files: list[str]) -> str | None:
    """SHA-256 (16 hex digits) over the contents of an agent's weight files, in order; None
    for agents without any."""
    return files_sha256(files) if files else None


def episodes_digest(episodes: list[Any]) -> str:
    """16 hex digits over what each episode asks (id, house, start, goal, instruction text): a
    rebuilt split with other episodes under the same ids is another split. Token ids are left
    out: they move with the vocabulary, and agents that know their word list re-tokenise."""
    rows = [[e.episode_id, e.scene_id, e.start_position, e.start_yaw, e.goal, e.instruction_text] for e in episodes]
    return hashlib.sha256(json.dumps(rows).encode()).hexdigest()[:16]


def run_fingerprint(cfg: DictConfig, agent_args: dict[str, Any], checkpoint_hash: str | None,
                    env_yaml: str, split_digest: str) -> dict[str, Any]:
    """What decides every episode's result: finished episodes of a run folder are reused only
    when this matches (the episode count is not part of it: a prefix run's rows stay valid, so
    ``split_digest`` is the whole split's :func:`episodes_digest`)."""
    fingerprint = {"agent": str(cfg.agent), "variant": str(cfg.variant),
                   "agent_args": json.loads(json.dumps(agent_args, sort_keys=True, default=str)),
                   "checkpoint_hash": checkpoint_hash, "dataset": str(cfg.dataset.name), "dataset_format": FORMAT,
                   "split": str(cfg.split),
                   "episodes": split_digest, "seed": int(cfg.seed), "mode": str(cfg.mode),
                   "rule": run_rule(cfg), "env": hashlib.sha256(env_yaml.encode()).hexdigest()[:16]}
    if str(cfg.mode) == "inference":   # rows written before poses named their action are not reused
        fingerprint["predictions"] = list(PREDICTION_FIELDS)
    return fingerprint


def run_rule(cfg: DictConfig) -> str:
    """The contact rule a run evaluates under (env.allow_sliding), by the name results record."""
    return contact_rule(bool(cfg.env.allow_sliding))


def _is_variant(v: Any) -> bool:
    """'default' or comma-separated key=value options, a seed= among them a whole number."""
    if not isinstance(v, str) or not v:
        return False
    for part in v.split(","):
        key, sep, value = part.partition("=")
        if part != "default" and not (sep and key and value):
            return False
        if key == SEED_KEY and not value.isdigit():
            return False
    return True


#: What `python -m suite.run` accepts (checked before anything is built or written: a negative
#: episode count would otherwise quietly evaluate all but a few episodes).
RUN_ARGS = {
    "variant": Rule("default, or the model's options as key=value joined by ',' (seed=N a whole number), "
                    "e.g. 'map=fine,seed=1'", _is_variant),
    "episodes": at_least(1, null="the whole split"), "num_envs": at_least(1), "seed": INTEGER,
    "ray_chunk": at_least(1), "video": BOOLEAN, "resume": BOOLEAN, "mode": one_of("eval", "inference"),
    "backend": one_of("local", "ray"), "ray_address": RAY_ADDRESS, "env.allow_sliding": BOOLEAN,
    "env.max_steps": at_least(1), "env.success_distance": positive_number(), "env.seed": INTEGER,
}


def _check_run(cfg: DictConfig) -> tuple[str, str | None, dict[str, Any] | None, Path, list, dict]:
    """Everything a run can refuse before it writes anything: the arguments, the agent (built
    once), the environment config, the split and its houses. Returns (env yaml, checkpoint
    hash, how the agent was trained, dataset root, episodes, GT)."""
    check_args(cfg, RUN_ARGS)
    try:
        find_agent(str(cfg.agent))
    except UnknownName as exc:   # also a plug-in whose entry point failed to load (EntryPointError)
        raise RunError(str(exc)) from None
    from suite.env import env_config

    env_yaml = OmegaConf.to_yaml(env_config(cfg, int(cfg.seed)))   # RUN_ARGS checked env.allow_sliding
    agent = _check_agent(cfg)
    checkpoint_hash = weights_hash(agent.weights())
    root, episodes, gt = load_split(cfg)
    if str(cfg.mode) == "eval" and episodes and episodes[0].goal is None:
        raise RunError(f"split {cfg.split!r} has no goals (held-out): use mode=inference and score the "
                       f"predictions with python -m leaderboard.evaluate")
    if getattr(agent, "privileged", False) and episodes and episodes[0].goal is None:
        raise RunError(f"agent={cfg.agent} is privileged: it follows the goal, which split {cfg.split!r} holds "
                       f"out; evaluate it on a split with goals (val_seen, val_unseen)")
    missing = sorted({e.scene_id for e in episodes if not (root / "scenes" / e.scene_id / "scene.xml").exists()})
    if missing:
        raise RunError(f"house(s) {', '.join(missing)} missing under {root / 'scenes'}; "
                       f"rebuild with: python -m suite.build dataset={cfg.dataset.name}")
    return env_yaml, checkpoint_hash, getattr(agent, "training", lambda: None)(), root, episodes, gt


def _read_run_file(run_file: Path) -> tuple[dict[str, Any] | None, str]:
    """A run folder's run.json ({"run_id", "fingerprint", "versions", "trained", "code_revision"}; an
    inference run's also "predictions_sha256"), or None and why it is not one
    (a file cut short or edited by hand)."""
    try:
        record = json.loads(run_file.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        return None, f"not JSON ({exc})"
    if not (isinstance(record, dict) and "run_id" in record and isinstance(record.get("fingerprint"), dict)):
        return None, "not a run record (expected an object with run_id and fingerprint)"
    return record, ""


def _resumable_rows(cfg: DictConfig, out_dir: Path, fingerprint: dict[str, Any]) -> tuple[dict[str, dict], dict | None]:
    """The finished episodes of the run folder and its run.json, if they belong to this run
    (same fingerprint); a different run, or one whose run.json cannot be read, is refused, or
    discarded with resume=false."""
    rows_path = out_dir / "episodes.jsonl"
    run_file = out_dir / "run.json"
    done = _read_done(rows_path)
    previous, why = _read_run_file(run_file) if run_file.exists() and done else (None, "")
    if why or (previous is not None and previous.get("fingerprint") != fingerprint):
        if cfg.resume and why:
            raise RunError(f"{run_file}: {why}; re-run with resume=false to discard this folder's "
                           f"{len(done)} finished episodes, or pick another hydra.run.dir")
        if cfg.resume:
            old = previous.get("fingerprint") or {}
            diff = [f"{k}: {old.get(k, '(not recorded)')} -> {v}" for k, v in fingerprint.items() if old.get(k) != v]
            raise RunError(f"{out_dir} holds {len(done)} finished episodes of a different run ({'; '.join(diff)}); "
                           f"re-run with resume=false to discard them, or pick another hydra.run.dir")
        log.warning("resume=false: discarding %d finished episodes in %s", len(done), out_dir)
        done, previous = {}, None
        rows_path.unlink()
    if rows_path.exists():  # drop a line cut by an interruption before appending
        atomic_write(rows_path, "".join(json.dumps(r) + "\n" for r in done.values()))
    return done, previous


def _store_run(cfg: DictConfig, store: Any, out_dir: Path, previous: dict | None, fingerprint: dict[str, Any],
               checkpoint_hash: str | None, training: dict[str, Any] | None) -> int | None:
    """The results-store run these episodes belong to: the resumed one, or a new one recorded in
    run.json. An inference run has no scores to store (``leaderboard.evaluate`` records what it
    scores), so it starts none and its run.json holds run_id null."""
    if previous is not None and previous["run_id"] is not None:
        return previous["run_id"]
    versions, revision = package_versions(), _git_revision()
    run_id = None
    if str(cfg.mode) == "eval":
        run_id = store.start_run(agent=str(cfg.agent), variant=str(cfg.variant), dataset=str(cfg.dataset.name),
                                 split=str(cfg.split), rule=fingerprint["rule"], checkpoint_hash=checkpoint_hash,
                                 code_revision=revision, seed=int(cfg.seed),
                                 config={**OmegaConf.to_container(cfg, resolve=True), "versions": versions,
                                         "trained": training, "episodes_digest": fingerprint["episodes"],
                                         "dataset_format": FORMAT})
    atomic_write(out_dir / "run.json", json.dumps({"run_id": run_id, "fingerprint": fingerprint, "versions": versions,
                                                   "trained": training, "code_revision": revision},
                                                  indent=1) + "\n")
    return run_id


def _sign_predictions(out_dir: Path, pred_path: Path) -> None:
    """Name the prediction file's SHA-256 in run.json, so that whoever scores exactly this file
    knows which weights and training wrote it (:func:`predictions_provenance`)."""
    record, _ = _read_run_file(out_dir / "run.json")
    digest = file_sha256(pred_path, digits=None)
    if record is not None and record.get("predictions_sha256") != digest:
        atomic_write(out_dir / "run.json", json.dumps({**record, "predictions_sha256": digest}, indent=1) + "\n")


def predictions_provenance(pred_path: Path) -> dict[str, Any] | None:
    """What wrote a prediction file, when a ``mode=inference`` run wrote exactly this file: its
    run.json beside it (agent, dataset, split, rule, checkpoint_hash in "fingerprint"; "trained";
    "code_revision") names the file's SHA-256. None for any other file: a submission from
    elsewhere, or one edited after the run, carries no provenance the scorer can vouch for."""
    run_file = pred_path.parent / "run.json"
    record = _read_run_file(run_file)[0] if run_file.is_file() else None
    if record is None or record["fingerprint"].get("mode") != "inference" or \
            record.get("predictions_sha256") != file_sha256(pred_path, digits=None):
        return None
    return {"fingerprint": record["fingerprint"], "trained": record.get("trained"),
            "code_revision": record.get("code_revision")}


def _run_worker_pool(todo: list, k: int, scenes_dir: Path, env_yaml: str, agent: str, agent_args: dict, seed: int,
                     mode: str, gt: dict, video_dir: Path | None, record: Callable[[dict], None]) -> list[str]:
    """The local backend: ``k`` spawned worker processes, whole houses each; returns their errors."""
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    parts = split_by_house(todo, k)
    procs = [ctx.Process(target=_worker, args=(i, p, str(scenes_dir), env_yaml, agent, agent_args, seed, mode,
                                               {e.episode_id: gt[e.episode_id] for e in p if e.episode_id in gt},
                                               str(video_dir) if video_dir else None, queue, os.getpid()))
             for i, p in enumerate(parts)]
    for p in procs:
        p.start()
    running, errors = len(procs), []
    while running:
        kind, payload = queue.get()
        if kind == "row":
            record(payload)
        elif kind == "error":
            errors.append(payload)
        else:
            running -= 1
    for p in procs:
        p.join()
    return errors


def _run_todo(cfg: DictConfig, todo: list, scenes_dir: Path, env_yaml: str, agent_args: dict, gt: dict,
              video_dir: Path | None, record: Callable[[dict], None], rows_path: Path) -> None:
    """Run the unfinished episodes on the chosen backend: Ray, this process, or worker processes."""
    agent, seed, mode = str(cfg.agent), int(cfg.seed), str(cfg.mode)
    k = max(1, min(int(cfg.num_envs), len({e.scene_id for e in todo}) or 1))
    if str(cfg.get("backend", "local")) == "ray":
        run_on_ray(todo, scenes_dir, env_yaml, agent, agent_args, seed, mode, gt, video_dir,
                   workers=k, record=record, address=cfg.get("ray_address"), chunk=int(cfg.get("ray_chunk", 8)))
    elif k == 1 and todo:
        try:
            for row in run_episodes(todo, scenes_dir, OmegaConf.create(env_yaml), agent, agent_args, seed, mode, gt,
                                    video_dir):
                record(row)
        except FileFormatError as exc:   # a house file of the dataset, cut short or edited
            raise RunError(f"{exc} (finished episodes are kept in {rows_path}; rebuild the dataset: python -m "
                           f"suite.build dataset={cfg.dataset.name})") from None
    elif todo:
        errors = _run_worker_pool(todo, k, scenes_dir, env_yaml, agent, agent_args, seed, mode, gt, video_dir, record)
        if errors:
            raise RunError("; ".join(errors) + f" (finished episodes are kept in {rows_path}; re-run to resume)")


def evaluate(cfg: DictConfig, out_dir: Path) -> dict[str, Any]:
    """Run (or resume) the evaluation of ``cfg.agent`` on ``cfg.split`` into ``out_dir``; returns
    the metrics (eval) or where the predictions are (inference)."""
    from suite.metrics import aggregate
    from suite.store import ResultsStore

    env_yaml, checkpoint_hash, training, root, episodes, gt = _check_run(cfg)
    split_digest = episodes_digest(load(root / f"{cfg.split}.json.gz")[0])   # the whole split, not a prefix
    mode = str(cfg.mode)
    agent_args = agent_arguments(cfg)
    fingerprint = run_fingerprint(cfg, agent_args, checkpoint_hash, env_yaml, split_digest)
    try:
        store = ResultsStore(Path(cfg.results_store))
    except ValueError as exc:
        raise RunError(f"results_store={cfg.results_store}: {exc}") from None
    out_dir.mkdir(parents=True, exist_ok=True)
    rows_path = out_dir / "episodes.jsonl"
    done, previous = _resumable_rows(cfg, out_dir, fingerprint)
    todo = [e for e in episodes if e.episode_id not in done]
    run_id = _store_run(cfg, store, out_dir, previous, fingerprint, checkpoint_hash, training)
    video_dir = None
    if cfg.video:
        video_dir = out_dir / "videos"
        video_dir.mkdir(exist_ok=True)
    t0 = time.perf_counter()
    # the bar is closed however the loop ends, so an error (or Ctrl-C) line starts a line of its own
    with open(rows_path, "a") as f, tqdm(total=len(episodes), initial=len(episodes) - len(todo),
                                         desc=f"{cfg.agent} {cfg.split}", unit="ep") as bar:
        def record(row: dict) -> None:
            f.write(json.dumps(row) + "\n")
            f.flush()
            if mode == "eval":
                store.add_episodes(run_id, [{k: v for k, v in row.items() if k != "trajectory"}])
            bar.update()

        _run_todo(cfg, todo, root / "scenes", env_yaml, agent_args, gt, video_dir, record, rows_path)
    wall = time.perf_counter() - t0
    rows = _read_done(rows_path)
    ordered = [rows[e.episode_id] for e in episodes if e.episode_id in rows]
    if mode == "inference":
        preds = {r["episode_id"]: r["predictions"] for r in ordered}
        text = json.dumps(preds) + "\n"
        pred_path = out_dir / "predictions.json"
        if not pred_path.exists() or pred_path.read_text() != text:   # a finished run resumed leaves it be
            atomic_write(pred_path, text)
        _sign_predictions(out_dir, pred_path)
        return {"num_episodes": len(preds), "predictions": str(out_dir / "predictions.json")}
    metrics = aggregate(ordered, getattr(find_agent(str(cfg.agent)), "diagnostics", ()))
    atomic_write(out_dir / "metrics.json", json.dumps(metrics, indent=1, sort_keys=True) + "\n")
    store.finish_run(run_id, metrics)
    metrics["_wall_s"] = wall
    return metrics


@hydra_main("run")
def main(cfg: Any) -> None:
    from hydra.core.hydra_config import HydraConfig

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    m = evaluate(cfg, out_dir)
    if cfg.mode == "inference":
        print(f"{cfg.agent} on {cfg.dataset.name}/{cfg.split}: {m['num_episodes']} episodes -> {m['predictions']}")
        return
    print(f"{cfg.agent} on {cfg.dataset.name}/{cfg.split}, {run_rule(cfg)} rule ({m['num_episodes']} episodes): "
          + " ".join(f"{k} {m[k]:.3f}" for k in ("TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW"))
          + f" | steps {m['steps']:.1f} collisions {m['collisions']:.2f} slid {m.get('slid_moves', 0):.2f}"
          f" blocked {m.get('blocked_moves', 0):.2f} -> {out_dir}")


if __name__ == "__main__":
    main()
