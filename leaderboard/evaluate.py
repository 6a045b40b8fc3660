"""`python -m leaderboard.evaluate predictions=FILE split=test [dataset=r2r_mini]`

Scores a VLN-CE style prediction file against the held-out ground truth::

    {"<episode_id>": [{"position": [x, y, z], "heading": h, "action": null, "stop": false},
                      {"position": [...], "heading": h, "action": "TURN_LEFT", "stop": false}, ...,
                      {"position": [...], "heading": h, "action": "STOP", "stop": true}], ...}

one entry per pose: the start (``action`` null), then one after every action, naming it (STOP,
MOVE_FORWARD, TURN_LEFT, TURN_RIGHT; the last action's entry carries ``stop``), which is what
``python -m suite.run ... mode=inference`` writes. VLN-CE's files hold poses only; the action is
added because poses alone cannot be replayed: in contact a blocked FORWARD can turn the base
and a turn can fall short, so the action is not told by the pose change.

A submission is untrusted input, so the file is checked before anything is scored: a size
limit before reading, UTF-8 JSON only (never pickle), duplicate keys and NaN/Infinity
rejected while parsing, an exact schema (no missing or unknown fields, numbers that are
numbers, booleans that are booleans), every episode of the split exactly once, at most
``max_entries`` poses per episode, positions inside the house (nav-grid extent plus a margin),
a start near the episode's start and no jump longer than ``max_step_m`` between consecutive
poses. Then every episode is replayed: the simulator is driven from the episode's start through
the submitted actions, under the contact rule the submission states, and each pose must be where
the simulator puts the robot (within ``replay_tolerance_m`` and ``replay_tolerance_deg``). So a
path through a wall, a longer step, a slide on the no-sliding track or an edited trajectory is
refused, and what is scored is the replayed trajectory: the one the benchmark's robot drives.
Each rejection is one line on stderr naming the episode and pose, with exit status 1; no
traceback.

Scoring uses the same code as ``suite.run``: :mod:`suite.metrics` with the house's nav-grid
geodesic (and the same off-grid fallback, :func:`fallback_geodesic`), nDTW against the
expert's dense GT ``locations``, success = last entry has ``stop`` and NE < 3 m,
steps = entries - 1. Collisions are unknown from poses and are not reported. A valid file
made from the trajectories of a ``suite.run`` evaluation scores exactly what it reported.

With ``record=true`` the scores become a run of the results store, under the dataset format they
were scored on. A file that ``suite.run mode=inference`` wrote (its run.json beside it names the
file's SHA-256) is recorded with that run's checkpoint hash, training and code revision, as a
val run is, and refused under a rule, split or dataset that run did not use.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from core.io import file_sha256
from core.rules import RULES, contact_rule
from suite.rollout import PREDICTION_FIELDS

__all__ = [
    "DatasetError",
    "Limits",
    "SubmissionError",
    "Target",
    "fallback_geodesic",
    "load_targets",
    "main",
    "read_submission",
    "score",
    "validate",
]

#: Every metric suite.run reports except collisions, which poses cannot tell.
SCORED = ("TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "steps")
ENTRY_KEYS = PREDICTION_FIELDS


class SubmissionError(ValueError):
    """The prediction file is unacceptable; the message is one line meant for the submitter."""


class DatasetError(ValueError):
    """The ground truth to score against is missing or broken (not the submitter's fault)."""


# -- geodesic ----------------------------------------------------------------------------------

def fallback_geodesic(navgrid: Any) -> Callable[[Any, Any], float]:
    """The runner's geodesic (nav grid + off-grid fallback), so scores match suite.run's."""
    from suite.metrics import navgrid_geodesic

    return navgrid_geodesic(navgrid)


# -- reading the file --------------------------------------------------------------------------

def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise SubmissionError(f"duplicate key {k!r} in a JSON object (each episode id and "
                                  f"each field may appear only once)")
        out[k] = v
    return out


def _no_constants(name: str) -> Any:
    raise SubmissionError(f"non-finite number {name} is not allowed (JSON has no NaN/Infinity)")


def read_submission(path: str | Path, max_bytes: int) -> Any:
    """Parse the file as strict JSON after checking its size; SubmissionError otherwise."""
    p = Path(path)
    if not p.exists():
        raise SubmissionError("file does not exist")
    if not p.is_file():
        raise SubmissionError("not a regular file")
    size = p.stat().st_size
    if size > max_bytes:
        raise SubmissionError(f"file is {size} bytes, over the limit of {max_bytes} bytes "
                              f"(max_bytes=...)")
    with open(p, "rb") as f:
        raw = f.read(max_bytes + 1)  # the file may grow after stat(): never read past the limit
    if len(raw) > max_bytes:
        raise SubmissionError(f"file is over the limit of {max_bytes} bytes (max_bytes=...)")
    if not raw.strip():
        raise SubmissionError("file is empty; expected a JSON object")
    if raw[:2] == b"\x1f\x8b":
        raise SubmissionError("file is gzip-compressed; submit plain JSON")
    if raw[:1] == b"\x80":
        raise SubmissionError("file looks like a Python pickle; only JSON is accepted")
    if raw[:2] == b"PK":
        raise SubmissionError("file is a zip archive; submit plain JSON")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise SubmissionError(f"not UTF-8 text (invalid byte at offset {e.start}); "
                              f"expected JSON") from None
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constants)
    except json.JSONDecodeError as e:
        raise SubmissionError(f"not valid JSON: {e.msg} (line {e.lineno}, column {e.colno})") from None
    except RecursionError:
        raise SubmissionError("not acceptable JSON: nested too deeply") from None
    except ValueError as e:  # e.g. an integer with more digits than Python converts
        if isinstance(e, SubmissionError):
            raise
        raise SubmissionError(f"not acceptable JSON: {e}") from None


# -- what to score against ---------------------------------------------------------------------

@dataclass(frozen=True)
class Target:
    """What one episode is scored against (goal, d0, nDTW reference) and where it happens."""

    episode_id: str
    scene_id: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    d0: float | None
    reference: list[list[float]]
    attribute_needed: bool | None
    trajectory_id: int


def load_targets(root: Path, split: str, episodes: int | None = None) -> list[Target]:
    """Episodes of ``split`` with goals and references, in file order.

    Non-test splits carry goals in the episode file; the held-out test split keeps them (and
    d0, the reference path) in its GT file. The nDTW reference is always the GT file's dense
    expert ``locations`` when present, as in ``suite.run``.
    """
    from suite.episodes import EpisodeFileError, load, load_gt

    try:
        eps, _ = load(root / f"{split}.json.gz")
        gt_path = root / f"{split}_gt.json.gz"
        gt = load_gt(gt_path) if gt_path.exists() else {}
    except EpisodeFileError as e:
        raise DatasetError(str(e)) from None
    if episodes is not None:
        eps = eps[: int(episodes)]
    out = []
    for e in eps:
        g = gt.get(e.episode_id) or {}
        goal = e.goal if e.goal is not None else g.get("goal")
        if goal is None:
            raise DatasetError(f"{root / f'{split}_gt.json.gz'}: no goal for episode "
                               f"{e.episode_id!r}; cannot score split {split!r}")
        d0 = e.geodesic_distance if e.geodesic_distance is not None else g.get("geodesic_distance")
        ref = g.get("locations") or e.reference_path or g.get("reference_path")
        if not ref:
            raise DatasetError(f"{root}: no reference path for episode {e.episode_id!r}")
        attr = e.info.get("attribute_needed", g.get("attribute_needed"))
        out.append(Target(e.episode_id, e.scene_id, tuple(float(v) for v in e.start_position),
                          tuple(float(v) for v in goal), None if d0 is None else float(d0),
                          [list(map(float, p)) for p in ref], attr, e.trajectory_id))
    return out


# -- validation --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Limits:
    """Sanity limits on a submission (all configurable in core/conf/evaluate.yaml)."""

    max_entries: int = 501          # max_steps + 1: the start pose and one per action
    bounds_margin: float = 1.0      # metres outside the nav-grid extent still accepted
    z_margin: float = 1.0           # metres above/below the floor
    start_tolerance: float | None = 0.5   # first pose vs the episode start (None: unchecked)
    max_step_m: float | None = 1.0  # longest jump between consecutive poses (None: unchecked)
    replay_tolerance_m: float | None = 0.02   # pose vs the replayed simulator's (None: not replayed)
    replay_tolerance_deg: float = 2.0         # heading vs the replayed simulator's


def _is_number(v: Any) -> bool:
    return type(v) in (int, float) and math.isfinite(v)


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return f"boolean {str(v).lower()}"
    if v is None:
        return "null"
    if isinstance(v, (int, float)):
        return f"number {v!r}"
    return {dict: "an object", list: "a list", str: "a string"}.get(type(v), type(v).__name__)


def validate(data: Any, targets: Sequence[Target], bounds: dict[str, tuple[np.ndarray, np.ndarray]],
             limits: Limits) -> dict[str, tuple[np.ndarray, np.ndarray, list[int], bool]]:
    """Check the parsed submission; returns episode id -> ((N, 3) positions, (N,) headings, the
    N - 1 action ids, whether the last pose stops).

    ``bounds[scene_id]`` is the (lo, hi) xyz box positions must lie in. Raises
    SubmissionError with the first problem found (episodes in split order, then steps).
    """
    from core.actions import ACTION_NAMES, STOP

    by_name = {name: a for a, name in ACTION_NAMES.items()}
    if not isinstance(data, dict):
        raise SubmissionError(f"top level must be an object mapping episode id -> list of "
                              f"poses, got {_describe(data)}")
    ids = [t.episode_id for t in targets]
    known = set(ids)
    missing = [i for i in ids if i not in data]
    if missing:
        raise SubmissionError(f"{len(missing)} of {len(ids)} episode(s) missing, e.g. "
                              f"{', '.join(repr(i) for i in missing[:5])}")
    extra = [k for k in data if k not in known]
    if extra:
        raise SubmissionError(f"{len(extra)} unknown episode id(s) for this split, e.g. "
                              f"{', '.join(repr(k) for k in extra[:5])}")
    out = {}
    for t in targets:
        steps = data[t.episode_id]
        where = f"episode {t.episode_id!r}"
        if not isinstance(steps, list):
            raise SubmissionError(f"{where}: expected a list of poses, got {_describe(steps)}")
        if not steps:
            raise SubmissionError(f"{where}: no poses (the start pose at least is required)")
        if len(steps) > limits.max_entries:
            raise SubmissionError(f"{where}: {len(steps)} poses, at most {limits.max_entries} "
                                  f"allowed (the start and one per action)")
        pos = np.empty((len(steps), 3), dtype=np.float64)
        headings = np.empty(len(steps), dtype=np.float64)
        stops, actions = [], []
        for k, st in enumerate(steps):
            w = f"{where} pose {k}"
            if not isinstance(st, dict):
                raise SubmissionError(f"{w}: expected an object with {', '.join(ENTRY_KEYS)}, "
                                      f"got {_describe(st)}")
            absent = [key for key in ENTRY_KEYS if key not in st]
            if absent:
                raise SubmissionError(f"{w}: missing field {absent[0]!r}")
            unknown = sorted(set(st) - set(ENTRY_KEYS))
            if unknown:
                raise SubmissionError(f"{w}: unknown field {unknown[0]!r} (allowed: "
                                      f"{', '.join(ENTRY_KEYS)})")
            p = st["position"]
            if not isinstance(p, list) or len(p) != 3 or not all(_is_number(v) for v in p):
                got = repr(p)[:80] if isinstance(p, list) else _describe(p)
                raise SubmissionError(f"{w}: 'position' must be a list of 3 finite numbers, "
                                      f"got {got}")
            if not _is_number(st["heading"]):
                raise SubmissionError(f"{w}: 'heading' must be a finite number (radians), "
                                      f"got {_describe(st['heading'])}")
            if not isinstance(st["stop"], bool):
                raise SubmissionError(f"{w}: 'stop' must be true or false, got "
                                      f"{_describe(st['stop'])}")
            if st["stop"] and k != len(steps) - 1:
                raise SubmissionError(f"{w}: 'stop' is true before the last pose (an episode "
                                      f"ends at STOP)")
            a = st["action"]
            if k == 0 and a is not None:
                raise SubmissionError(f"{w}: 'action' must be null at the start pose, got {_describe(a)}")
            if k > 0 and a not in by_name:
                raise SubmissionError(f"{w}: 'action' must name the action that led here, one of "
                                      f"{', '.join(by_name)}; got {repr(a)[:40] if isinstance(a, str) else _describe(a)}")
            if k > 0 and (by_name[a] == STOP) != st["stop"]:
                raise SubmissionError(f"{w}: 'stop' is {str(st['stop']).lower()} but the action is {a} "
                                      f"('stop' is true exactly when the action is STOP)")
            if k > 0:
                actions.append(by_name[a])
            pos[k], headings[k] = p, st["heading"]
            stops.append(st["stop"])
        lo, hi = bounds[t.scene_id]
        bad = np.flatnonzero(np.any((pos < lo) | (pos > hi), axis=1))
        if bad.size:
            k = int(bad[0])
            raise SubmissionError(f"{where} pose {k}: position {pos[k].round(3).tolist()} lies "
                                  f"outside house {t.scene_id} (x, y, z within "
                                  f"{lo.round(2).tolist()} .. {hi.round(2).tolist()})")
        if limits.start_tolerance is not None:
            d = float(np.linalg.norm(pos[0, :2] - np.asarray(t.start[:2])))
            if d > limits.start_tolerance:
                raise SubmissionError(f"{where} pose 0: {d:.2f} m from the episode start "
                                      f"(at most {limits.start_tolerance} m)")
        if limits.max_step_m is not None and len(pos) > 1:
            jumps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
            k = int(np.argmax(jumps))
            if jumps[k] > limits.max_step_m:
                raise SubmissionError(f"{where} pose {k + 1}: moved {jumps[k]:.2f} m in one step "
                                      f"(at most {limits.max_step_m} m; a forward step is 0.25 m)")
        out[t.episode_id] = (pos, headings, actions, bool(stops[-1]))
    return out


def _angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def replay(checked: dict[str, tuple[np.ndarray, np.ndarray, list[int], bool]], targets: Sequence[Target],
           root: Path, split: str, env_cfg: Any, limits: Limits) -> dict[str, tuple[np.ndarray, bool]]:
    """Drive the simulator (``env_cfg``: a VLNEnv config, its ``allow_sliding`` the stated rule)
    through each episode's submitted actions; returns episode id -> (the trajectory it drove,
    whether it stopped), or SubmissionError at the first pose the simulator does not reach.
    Replaying is what tells a trajectory the robot drove from one drawn through a wall."""
    from core.actions import ACTION_NAMES
    from suite.env import VLNEnv
    from suite.episodes import EpisodeFileError, load

    try:
        episodes = {e.episode_id: e for e in load(root / f"{split}.json.gz")[0]}
    except EpisodeFileError as e:
        raise DatasetError(str(e)) from None
    rule = contact_rule(bool(env_cfg.allow_sliding))
    tol_m, tol_h = float(limits.replay_tolerance_m), math.radians(float(limits.replay_tolerance_deg))
    env = VLNEnv([episodes[t.episode_id] for t in targets], root / "scenes", env_cfg, render=False)
    out = {}
    try:
        for t in targets:
            pos, headings, actions, _ = checked[t.episode_id]
            ts = env.reset(episodes[t.episode_id])
            for k in range(len(pos)):
                if k > 0:
                    if ts.last():
                        why = "the robot failed" if env.task.failed else "the step limit"
                        raise SubmissionError(f"episode {t.episode_id!r} pose {k}: the replayed episode ended at "
                                              f"pose {k - 1} ({why}); the submission goes on")
                    ts = env.step(actions[k - 1])
                at, heading = np.asarray(env.trajectory[-1]), env.pose()[2]
                off, turned = float(np.linalg.norm(pos[k] - at)), abs(_angle(headings[k] - heading))
                if off > tol_m or turned > tol_h:
                    step = "the start" if k == 0 else f"{ACTION_NAMES[actions[k - 1]]} from pose {k - 1}"
                    raise SubmissionError(
                        f"episode {t.episode_id!r} pose {k}: not where the simulator puts the robot after "
                        f"{step} under the {rule} rule (position {np.round(at, 3).tolist()}, heading "
                        f"{heading:.3f}; the pose is {off:.3f} m and {math.degrees(turned):.1f} deg off, at most "
                        f"{tol_m} m and {limits.replay_tolerance_deg} deg): poses must be the trajectory the "
                        f"robot drives (suite.run mode=inference writes them)")
            out[t.episode_id] = (np.asarray(env.trajectory, dtype=np.float64), bool(env.task.stopped))
    finally:
        env.close()
    return out


# -- scoring -----------------------------------------------------------------------------------

def _navgrids(root: Path, scenes: Sequence[str]) -> dict[str, Any]:
    from scenes.navgrid import NavGrid

    grids = {}
    for s in sorted(set(scenes)):
        path = root / "scenes" / s / "navgrid.npz"
        if not path.exists():
            raise DatasetError(f"{path}: missing (rebuild the dataset with python -m suite.build)")
        try:
            grids[s] = NavGrid.load(path)
        except ValueError as e:
            raise DatasetError(str(e)) from None
    return grids


def house_bounds(navgrid: Any, margin: float, z_margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The xyz box a position in this house may occupy: grid extent +- margin."""
    h, w = navgrid.shape
    x0, y0 = navgrid.origin
    lo = np.array([x0 - margin, y0 - margin, navgrid.floor_z - z_margin])
    hi = np.array([x0 + w * navgrid.resolution + margin, y0 + h * navgrid.resolution + margin,
                   navgrid.floor_z + z_margin])
    return lo, hi


def score_episode(positions: np.ndarray, stopped: bool, target: Target, geodesic: Callable,
                  success_distance: float) -> dict[str, float]:
    """Per-episode metrics exactly as suite.run computes them (collisions left out)."""
    import suite.metrics as metrics

    rec = metrics.EpisodeRecord(
        trajectory=positions, reference_path=np.asarray(target.reference, float),
        goal=np.asarray(target.goal, float), geodesic=geodesic,
        d0=target.d0 if target.d0 is not None else geodesic(target.start, target.goal),
        stopped=stopped, steps=len(positions) - 1, collisions=0,
        success_distance=success_distance)
    return metrics.compute_all(rec, SCORED)


def score(data: Any, root: Path, split: str, *, limits: Limits = Limits(), env_cfg: Any = None,
          success_distance: float = 3.0, episodes: int | None = None) -> tuple[dict, list[dict]]:
    """Validate, replay (under ``env_cfg``, a VLNEnv config whose ``allow_sliding`` is the rule
    the submission states, unless ``limits.replay_tolerance_m`` is None) and score a parsed
    submission; returns (aggregate, per-episode rows)."""
    from suite.metrics import aggregate

    targets = load_targets(root, split, episodes)
    if not targets:
        raise DatasetError(f"{root / f'{split}.json.gz'}: no episodes to score")
    grids = _navgrids(root, [t.scene_id for t in targets])
    bounds = {s: house_bounds(g, limits.bounds_margin, limits.z_margin) for s, g in grids.items()}
    checked = validate(data, targets, bounds, limits)
    if limits.replay_tolerance_m is not None:
        if env_cfg is None:
            raise ValueError("score: replaying needs env_cfg (or limits.replay_tolerance_m=None)")
        scored = replay(checked, targets, root, split, env_cfg, limits)
    else:
        scored = {k: (pos, stopped) for k, (pos, _, _, stopped) in checked.items()}
    geo = {s: fallback_geodesic(g) for s, g in grids.items()}
    rows = []
    for t in targets:
        pos, stopped = scored[t.episode_id]
        row: dict[str, Any] = {"episode_id": t.episode_id, "scene_id": t.scene_id,
                               "trajectory_id": t.trajectory_id}
        row.update(score_episode(pos, stopped, t, geo[t.scene_id], success_distance))
        row["attribute_needed"] = t.attribute_needed
        rows.append(row)
    return aggregate(rows), rows


# -- CLI ---------------------------------------------------------------------------------------

def provenance(cfg: Any, path: Path) -> dict[str, Any]:
    """The checkpoint hash, training and code revision to record with a prediction file: those of
    the ``suite.run mode=inference`` run that wrote exactly this file, when it ran this agent on
    this dataset and split (so a shipped test run says which model it scores, as a val run does);
    nothing for any other file. A file that run wrote under another dataset, split or rule is
    refused: recording it as asked would file its scores under the wrong row."""
    from suite.run import predictions_provenance

    found = predictions_provenance(path)
    if found is None:
        return {}
    ran = found["fingerprint"]
    asked = {"dataset": str(cfg.dataset.name), "split": str(cfg.split), "rule": str(cfg.rule)}
    wrong = [k for k, v in asked.items() if ran.get(k) != v]
    if wrong:
        raise DatasetError(f"{path}: its run.json says suite.run wrote it with "
                           f"{', '.join(f'{k}={ran.get(k)}' for k in wrong)}, so it cannot be recorded under "
                           f"{', '.join(f'{k}={asked[k]}' for k in wrong)}; pass "
                           f"{' '.join(f'{k}={ran.get(k)}' for k in wrong)}")
    if ran.get("agent") != str(cfg.agent):
        return {}
    return {"checkpoint_hash": ran.get("checkpoint_hash"), "code_revision": found["code_revision"],
            "trained": found["trained"]}


def _record(cfg: Any, known: dict[str, Any], digest: str, metrics: dict, rows: list[dict]) -> int:
    from omegaconf import OmegaConf

    from suite.build import FORMAT
    from suite.errors import RunError
    from suite.store import ResultsStore

    try:
        store = ResultsStore(Path(cfg.results_store))
    except (OSError, ValueError) as e:   # not the submission's fault: name the key to change
        raise RunError(f"results_store={cfg.results_store}: cannot record there "
                       f"({e.strerror if isinstance(e, OSError) else e})") from None
    config = OmegaConf.to_container(cfg, resolve=True)
    config["predictions_sha256"] = digest
    config["dataset_format"] = FORMAT   # run() scored against a dataset of this format
    if known:
        config["trained"] = known["trained"]
    run_id = store.start_run(agent=str(cfg.agent), variant=str(cfg.variant),
                             dataset=str(cfg.dataset.name), split=str(cfg.split), rule=str(cfg.rule),
                             checkpoint_hash=known.get("checkpoint_hash"), code_revision=known.get("code_revision"),
                             seed=int(cfg.seed), config=config)
    store.add_episodes(run_id, rows)
    store.finish_run(run_id, metrics)
    return run_id


def run(cfg: Any) -> dict:
    """Score per ``cfg`` (the composed `evaluate` config); raises the two error types."""
    from suite.build import FORMAT, SPLITS, dataset_dir, dataset_format

    if cfg.predictions is None:
        raise SubmissionError("no file given: pass predictions=FILE")
    if cfg.rule not in RULES:
        raise DatasetError(f"rule must be the contact rule the predictions were produced under, one of "
                           f"{', '.join(RULES)}; got {cfg.rule!r}")
    if cfg.record and not cfg.agent:
        raise DatasetError("record=true needs agent=NAME (the row label in the tables)")
    if str(cfg.split) not in SPLITS:
        raise DatasetError(f"unknown split {cfg.split!r}; choose one of: {', '.join(SPLITS)}")
    root = dataset_dir(cfg)
    if not (root / f"{cfg.split}.json.gz").exists():
        raise DatasetError(f"{root / f'{cfg.split}.json.gz'}: missing (build the dataset with "
                           f"python -m suite.build dataset={cfg.dataset.name})")
    found = dataset_format(root)
    if found != FORMAT:
        raise DatasetError(f"{root}: dataset format {found}, this code scores format {FORMAT} "
                           f"(rebuild it with python -m suite.build dataset={cfg.dataset.name})")
    limits = Limits(int(cfg.max_entries), float(cfg.bounds_margin), float(cfg.z_margin),
                    None if cfg.start_tolerance is None else float(cfg.start_tolerance),
                    None if cfg.max_step_m is None else float(cfg.max_step_m),
                    None if cfg.replay_tolerance_m is None else float(cfg.replay_tolerance_m),
                    float(cfg.replay_tolerance_deg))
    path = Path(str(cfg.predictions))
    data = read_submission(path, int(cfg.max_bytes))
    known = provenance(cfg, path) if cfg.record else {}
    metrics, rows = score(data, root, str(cfg.split), limits=limits, env_cfg=_replay_env(cfg),
                          success_distance=float(cfg.env.success_distance),
                          episodes=None if cfg.episodes is None else int(cfg.episodes))
    digest = file_sha256(path, digits=None)
    result = {"predictions": str(path), "sha256": digest, "dataset": str(cfg.dataset.name),
              "split": str(cfg.split), "rule": str(cfg.rule), "metrics": metrics, "episodes": rows}
    if cfg.record:
        result["run_id"] = _record(cfg, known, digest, metrics, rows)
    if cfg.out is not None:
        from leaderboard.tables import write_output

        write_output("out", cfg.out, json.dumps(result, indent=1, sort_keys=True) + "\n")
    return result


def _replay_env(cfg: Any) -> Any:
    """The simulator a submission is replayed in: the task settings and robot of ``suite.run``,
    under the contact rule the submission states."""
    from suite.env import env_config

    env = env_config(cfg, int(cfg.seed))
    env.allow_sliding = str(cfg.rule) == contact_rule(True)
    return env


def main() -> None:
    from core.config import BOOLEAN, INTEGER, Rule, at_least, check_args, hydra_main, positive_number
    from leaderboard.tables import check_output
    from suite.errors import RunError
    from suite.run import RUN_ARGS

    positive = positive_number()
    non_negative = Rule("a number >= 0", lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0)
    positive_or_null = Rule(f"{positive.accepted}, or null (unchecked)", lambda v: v is None or positive.test(v))

    @hydra_main("evaluate")
    def _main(cfg: Any) -> None:
        # Before the file is read: Hydra hands `max_bytes=abc` over as a string, `max_bytes=-1` as a
        # limit that refuses every file and `episodes=-1` as a slice that drops the last episode.
        if cfg.predictions is None:
            raise RunError("predictions=PATH is required: the VLN-CE style JSON file to score")
        check_args(cfg, {"episodes": RUN_ARGS["episodes"], "seed": INTEGER, "record": BOOLEAN,
                         "max_bytes": at_least(1), "max_entries": at_least(1), "bounds_margin": non_negative,
                         "z_margin": non_negative, "start_tolerance": positive_or_null,
                         "max_step_m": positive_or_null, "replay_tolerance_m": positive_or_null,
                         "replay_tolerance_deg": positive, "env.success_distance": positive})
        check_output("out", cfg.out)
        try:
            result = run(cfg)
        except SubmissionError as e:
            raise SystemExit(f"error: {cfg.predictions}: {e}") from None
        except DatasetError as e:
            raise SystemExit(f"error: {e}") from None
        except Exception as e:  # noqa: BLE001 -- never a traceback for a submitter
            msg = " ".join(str(e).split())[:300]
            raise SystemExit(f"error: internal error while scoring {cfg.predictions}: "
                             f"{type(e).__name__}: {msg}") from None
        m = result["metrics"]
        print(f"{result['predictions']} on {result['dataset']}/{result['split']}, {result['rule']} rule "
              f"({m['num_episodes']} episodes): "
              + " ".join(f"{k} {m[k]:.3f}" for k in ("TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW"))
              + f" | steps {m['steps']:.1f}"
              + (f" -> run {result['run_id']}" if "run_id" in result else ""))

    _main()


if __name__ == "__main__":
    main()
