"""Scoring VLN-CE prediction files: parity with suite.run, and hostile submissions rejected."""

from __future__ import annotations

import copy
import gzip
import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.config import compose_config
from leaderboard import evaluate as ev

from cli_output import one_line, own_output

DATASET = "r2r_tiny"
N = 2  # episodes per suite.run call: enough for successes (oracle) and failures (random)
REPO = Path(ev.__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def tiny_lb(tmp_path_factory) -> Path:
    """The r2r_tiny dataset, plus eval- and inference-mode runs of the same agents/seeds."""
    from suite.build import build
    from suite.run import evaluate

    d = tmp_path_factory.mktemp("lb_data")
    build(compose_config("build", [f"dataset={DATASET}", f"data_dir={d}"]), progress=False)

    def cfg(*over: str):
        return compose_config("run", [f"dataset={DATASET}", f"data_dir={d}",
                                      f"results_store={d}/results.sqlite", "seed=3", *over])

    for agent in ("random", "oracle"):
        for mode in ("eval", "inference"):
            evaluate(cfg(f"agent={agent}", "split=val_seen", f"episodes={N}", f"mode={mode}"),
                     d / "runs" / f"{agent}_{mode}")
    evaluate(cfg("agent=random", "split=test", f"episodes={N}", "mode=inference"),
             d / "runs" / "random_test")
    evaluate(cfg("agent=random", "split=val_seen", f"episodes={N}", "mode=inference", "env.allow_sliding=false"),
             d / "runs" / "random_no_sliding")
    return d


def _cfg(data: Path, preds: Path, *over: str):
    return compose_config("evaluate", [f"dataset={DATASET}", f"data_dir={data}",
                                       f"predictions={preds}", f"results_store={data}/lb.sqlite",
                                       *over])


def _preds(data: Path, name: str) -> dict:
    return json.loads((data / "runs" / name / "predictions.json").read_text())


@pytest.mark.parametrize("agent", ["random", "oracle"])
def test_scores_match_suite_run(tiny_lb, agent):
    preds = tiny_lb / "runs" / f"{agent}_inference" / "predictions.json"
    result = ev.run(_cfg(tiny_lb, preds, "split=val_seen", f"episodes={N}"))
    reported = json.loads((tiny_lb / "runs" / f"{agent}_eval" / "metrics.json").read_text())
    rows = {json.loads(l)["episode_id"]: json.loads(l) for l in
            (tiny_lb / "runs" / f"{agent}_eval" / "episodes.jsonl").read_text().splitlines()}
    assert result["metrics"]["num_episodes"] == reported["num_episodes"] == N
    with gzip.open(tiny_lb / "datasets" / DATASET / "val_seen.json.gz", "rt") as f:
        paths = {str(e["episode_id"]): e["trajectory_id"] for e in json.load(f)["episodes"]}
    for k in ("TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "steps"):
        assert abs(result["metrics"][k] - reported[k]) < 1e-6, k
    for row in result["episodes"]:
        ref = rows[row["episode_id"]]
        for k in ("SR", "SPL", "NE", "nDTW", "TL", "OS", "steps"):
            assert abs(row[k] - ref[k]) < 1e-6, (row["episode_id"], k)
        assert row["scene_id"] == ref["scene_id"]
        assert row["attribute_needed"] == ref["attribute_needed"]
        # the path, which the intervals resample: the dataset's, recorded by both
        assert row["trajectory_id"] == ref["trajectory_id"] == paths[row["episode_id"]]
    assert "collisions" not in result["metrics"]
    if agent == "oracle":
        assert result["metrics"]["SR"] == 1.0 and result["metrics"]["SPL"] > 0.8
    else:
        assert result["metrics"]["SR"] == 0.0


def test_test_split_from_suite_run_and_from_gt(tiny_lb, tmp_path):
    """Held-out goals come from test_gt.json.gz; the expert's own trajectory scores perfectly."""
    from suite.episodes import load_gt

    preds = tiny_lb / "runs" / "random_test" / "predictions.json"
    r = ev.run(_cfg(tiny_lb, preds, f"episodes={N}", f"out={tmp_path / 'scores.json'}",
                    "record=true", "agent=random"))
    assert r["metrics"]["num_episodes"] == len(_preds(tiny_lb, "random_test"))
    assert json.loads((tmp_path / "scores.json").read_text())["metrics"] == r["metrics"]
    from suite.store import ResultsStore

    store = ResultsStore(tiny_lb / "lb.sqlite")
    assert r["rule"] == "sliding"
    assert store.latest_run("random", "default", DATASET, "test", "sliding") == r["run_id"]
    # suite.run wrote this file under the sliding rule (its run.json says so): it is not recorded as
    # the no-sliding track's; the same poses submitted from elsewhere are replayed under the rule they
    # state, and a FORWARD that slid along a wall is not what the no-sliding robot does
    with pytest.raises(ev.DatasetError, match=r"suite.run wrote it with rule=sliding.*pass rule=sliding"):
        ev.run(_cfg(tiny_lb, preds, f"episodes={N}", "record=true", "agent=random", "rule=no_sliding"))
    elsewhere = tmp_path / "submitted.json"
    elsewhere.write_bytes(preds.read_bytes())
    with pytest.raises(ev.SubmissionError, match=r"MOVE_FORWARD from pose \d+ under the no_sliding rule"):
        ev.run(_cfg(tiny_lb, elsewhere, f"episodes={N}", "record=true", "agent=random", "rule=no_sliding"))
    assert store.latest_run("random", "default", DATASET, "test", "no_sliding") is None
    assert store.latest_run("random", "default", DATASET, "test", "sliding") == r["run_id"]
    gt = load_gt(tiny_lb / "datasets" / DATASET / "test_gt.json.gz")
    expert = {eid: [{"position": p, "heading": 0.0, "action": "MOVE_FORWARD" if k else None, "stop": False}
                    for k, p in enumerate(g["locations"])] for eid, g in gt.items()}
    for steps in expert.values():
        steps[-1].update(action="STOP", stop=True)
    f = tmp_path / "expert.json"
    f.write_text(json.dumps(expert))
    # the GT's positions with made-up headings and actions are no trajectory the robot drives ...
    with pytest.raises(ev.SubmissionError, match="not where the simulator puts the robot after the start"):
        ev.run(_cfg(tiny_lb, f))
    # ... and scored as given (not replayed) they reach every goal
    m = ev.run(_cfg(tiny_lb, f, "replay_tolerance_m=null"))["metrics"]
    # nDTW is 1 up to the 1 mm de-duplication of the expert's turns in place
    assert m["SR"] == 1.0 and m["OS"] == 1.0 and m["nDTW"] == pytest.approx(1.0, abs=1e-3)
    assert m["NE"] < 3.0


def test_a_submission_is_replayed_under_the_rule_it_states(tiny_lb, tmp_path):
    """Poses the no-sliding robot drove score under rule=no_sliding exactly as its run would; the
    same poses claimed for the sliding track are refused where a blocked FORWARD would have slid."""
    preds = tiny_lb / "runs" / "random_no_sliding" / "predictions.json"
    copy_ = tmp_path / "p.json"
    copy_.write_bytes(preds.read_bytes())
    r = ev.run(_cfg(tiny_lb, copy_, "split=val_seen", f"episodes={N}", "rule=no_sliding"))
    assert r["metrics"]["num_episodes"] == N and r["rule"] == "no_sliding"
    with pytest.raises(ev.SubmissionError, match=r"MOVE_FORWARD from pose \d+ under the sliding rule"):
        ev.run(_cfg(tiny_lb, copy_, "split=val_seen", f"episodes={N}", "rule=sliding"))


def test_an_inference_folder_written_without_actions_is_not_resumed(tiny_lb, tmp_path):
    """Rows of an inference run from before poses named their action would make a file the scorer
    refuses: such a folder is one line asking for resume=false, not silently reused."""
    import shutil

    from suite.errors import RunError
    from suite.run import evaluate

    old = tmp_path / "old"
    shutil.copytree(tiny_lb / "runs" / "random_test", old)
    record = json.loads((old / "run.json").read_text())
    del record["fingerprint"]["predictions"]
    (old / "run.json").write_text(json.dumps(record))
    cfg = compose_config("run", [f"dataset={DATASET}", f"data_dir={tiny_lb}", f"results_store={tmp_path}/r.sqlite",
                                 "seed=3", "agent=random", "split=test", f"episodes={N}", "mode=inference"])
    with pytest.raises(RunError, match=r"holds \d+ finished episodes of a different run \(predictions: "
                                       r"\(not recorded\) -> \['position', 'heading', 'action', 'stop'\]\)"):
        evaluate(cfg, old)


def test_a_recorded_test_run_names_the_model_that_wrote_it(tiny_lb, tmp_path):
    """Scores of a released model's own predictions carry its checkpoint hash and training, as its
    val runs do (so a shipped test run counts as that model's); an edited file carries neither."""
    from suite.run import evaluate
    from suite.store import ResultsStore

    cfg = compose_config("run", [f"dataset={DATASET}", f"data_dir={tiny_lb}", "agent=cma", "split=test",
                                 "episodes=1", "mode=inference", f"results_store={tmp_path}/runs.sqlite"])
    evaluate(cfg, tmp_path / "cma_test")
    ran = json.loads((tmp_path / "cma_test" / "run.json").read_text())
    assert ran["trained"]["dataset"] and ran["fingerprint"]["checkpoint_hash"]
    assert ran["run_id"] is None and ResultsStore(tmp_path / "runs.sqlite").runs().empty   # nothing scored yet
    preds = tmp_path / "cma_test" / "predictions.json"
    store = ResultsStore(tmp_path / "lb.sqlite")
    over = ("episodes=1", "record=true", f"results_store={tmp_path}/lb.sqlite")
    run = store.export_run(ev.run(_cfg(tiny_lb, preds, *over, "agent=cma"))["run_id"])
    assert run["checkpoint_hash"] == ran["fingerprint"]["checkpoint_hash"]
    assert run["config"]["trained"] == ran["trained"] and run["code_revision"] == ran["code_revision"]
    # another agent's label, or the file changed after the run: scored, but no model is vouched for
    other = store.export_run(ev.run(_cfg(tiny_lb, preds, *over, "agent=mine"))["run_id"])
    preds.write_text(json.dumps(json.loads(preds.read_text()), indent=1))   # same poses, other bytes
    edited = store.export_run(ev.run(_cfg(tiny_lb, preds, *over, "agent=cma"))["run_id"])
    for r in (other, edited):
        assert r["checkpoint_hash"] is None and "trained" not in r["config"]


def test_fallback_geodesic_off_grid():
    """A robot pushed into a pocket (another component) still gets a finite distance."""
    from scenes.navgrid import NavGrid

    free = np.zeros((40, 40), bool)
    free[:, :25] = True                    # the house: one open rectangle (component 1)
    free[10:15, 30:35] = True              # a pocket the robot was pushed into (component 2)
    comp = np.zeros((40, 40), np.int32)
    comp[:, :25] = 1
    comp[10:15, 30:35] = 2
    ng = NavGrid(resolution=0.1, origin=(0.0, 0.0), floor_z=0.0, robot_radius=0.1,
                 floor=np.ones((40, 40), bool), occupied=~free, free=free, components=comp)
    geo = ev.fallback_geodesic(ng)
    a, b = np.array([0.55, 0.55]), np.array([2.05, 3.55])
    assert geo(a, b) == ng.geodesic_distance(a, b) == pytest.approx(np.hypot(1.5, 3.0))
    p = np.array([3.25, 1.25])             # inside the pocket
    assert not np.isfinite(ng.geodesic_distance(p, b))
    q = ng.cell_to_world(np.array([12, 24]))   # nearest cell of the house: same row, last column
    expected = np.linalg.norm(q - b) + np.linalg.norm(p - q)
    assert geo(p, b) == pytest.approx(expected, abs=0.05)


# -- hostile submissions -----------------------------------------------------------------------

def _valid(tiny_lb) -> dict:
    return _preds(tiny_lb, "random_inference")


def _mutations(tiny_lb):
    """(name, file bytes, expected message fragment) for malformed submissions."""
    good = _valid(tiny_lb)
    first = next(iter(good))

    def with_(fn) -> bytes:
        d = copy.deepcopy(good)
        fn(d)
        return json.dumps(d).encode()

    raw = json.dumps(good)
    yield "not json", b"episode 1: forward, forward, stop", "not valid JSON"
    yield "truncated", raw[:-5].encode(), "not valid JSON"
    yield "top-level list", json.dumps(list(good.values())).encode(), "top level must be an object"
    marked = with_(lambda d: d[first][0].__setitem__("position", [12345.5, 0.0, 0.0]))
    yield "NaN", marked.replace(b"12345.5", b"NaN"), "NaN is not allowed"
    yield "Infinity", marked.replace(b"12345.5", b"-Infinity"), "Infinity is not allowed"
    yield "overflow to inf", with_(lambda d: d[first][0].__setitem__("position", [1e999, 0, 0])) \
        .replace(b"Infinity", b"1e999"), "3 finite numbers"
    dup = f'{{"{first}": {json.dumps(good[first])}, ' + raw[1:]
    yield "duplicate episode", dup.encode(), f"duplicate key '{first}'"
    yield "duplicate field", raw.replace('"stop": false', '"stop": false, "stop": true', 1).encode(), \
        "duplicate key 'stop'"
    yield "missing episode", with_(lambda d: d.pop(first)), f"1 of {N} episode(s) missing"
    yield "unknown episode", with_(lambda d: d.__setitem__("999", d[first])), "unknown episode id"
    yield "episode not a list", with_(lambda d: d.__setitem__(first, {"a": 1})), \
        "expected a list of poses"
    yield "empty episode", with_(lambda d: d.__setitem__(first, [])), "no poses"
    yield "too many poses", with_(lambda d: d.__setitem__(first, d[first][:1] * 502)), \
        "502 poses, at most 501"
    yield "position wrong length", with_(lambda d: d[first][0].__setitem__("position", [1, 2])), \
        "'position' must be a list of 3 finite numbers"
    yield "position string", with_(lambda d: d[first][0].__setitem__("position", "1,2,0")), \
        "'position' must be a list of 3"
    yield "position bool", with_(lambda d: d[first][0].__setitem__("position", [True, 1, 0])), \
        "'position' must be a list of 3"
    yield "heading string", with_(lambda d: d[first][0].__setitem__("heading", "north")), \
        "'heading' must be a finite number"
    yield "stop string", with_(lambda d: d[first][-1].__setitem__("stop", "yes")), \
        "'stop' must be true or false"
    yield "stop before end", with_(lambda d: d[first][0].__setitem__("stop", True)), \
        "before the last pose"
    yield "missing field", with_(lambda d: d[first][0].pop("heading")), "missing field 'heading'"
    yield "unknown field", with_(lambda d: d[first][0].__setitem__("collided", False)), \
        "unknown field 'collided'"
    yield "outside house", with_(lambda d: d[first][-1].__setitem__("position", [500.0, 0.0, 0.0])), \
        "outside house"
    def teleport(d: dict) -> None:
        d[first][-1].update(stop=False, action="MOVE_FORWARD")
        x, y, z = d[first][-1]["position"]
        d[first].append({"position": [x + 2.0, y + 2.0, z], "heading": 0.0, "action": "STOP", "stop": True})

    yield "teleport", with_(teleport), "in one step"
    yield "action at the start", with_(lambda d: d[first][0].__setitem__("action", "MOVE_FORWARD")), \
        "'action' must be null at the start pose"
    yield "unknown action", with_(lambda d: d[first][1].__setitem__("action", "JUMP")), \
        "'action' must name the action that led here, one of STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT; got 'JUMP'"
    yield "no action", with_(lambda d: d[first][1].__setitem__("action", None)), "'action' must name the action"
    yield "stop without STOP", with_(lambda d: d[first][-1].__setitem__("action", "MOVE_FORWARD")), \
        "'stop' is true but the action is MOVE_FORWARD"

    # forgeries that pass every check on poses alone; replaying the actions tells them
    def nudge(d: dict) -> None:   # one pose moved 10 cm (towards the goal, say)
        d[first][3]["position"][0] += 0.1

    def longer_steps(d: dict) -> None:   # every move half as long again, still under max_step_m
        x0 = np.asarray(d[first][0]["position"])
        for st in d[first]:
            st["position"] = (x0 + 1.5 * (np.asarray(st["position"]) - x0)).tolist()

    yield "a pose moved", with_(nudge), "pose 3: not where the simulator puts the robot after"
    yield "longer steps", with_(longer_steps), "not where the simulator puts the robot after"
    yield "a pose cut out", with_(lambda d: d[first].pop(2)), "not where the simulator puts the robot after"
    yield "far start", with_(lambda d: d[first][0].__setitem__(
        "position", [d[first][0]["position"][0] + 0.9] + d[first][0]["position"][1:])), \
        "from the episode start"
    yield "pickle", pickle.dumps(good), "pickle"
    yield "gzip", gzip.compress(raw.encode()), "gzip"
    yield "not utf-8", b'{"1": "\xff\xfe"}', "not UTF-8"
    yield "empty file", b"", "empty"


def test_malformed_submissions_rejected(tiny_lb, tmp_path):
    seen = 0
    for name, data, fragment in _mutations(tiny_lb):
        f = tmp_path / "bad.json"
        f.write_bytes(data)
        with pytest.raises(ev.SubmissionError) as err:
            ev.run(_cfg(tiny_lb, f, "split=val_seen", f"episodes={N}"))
        msg = str(err.value)
        assert fragment in msg, (name, msg)
        assert "\n" not in msg, name
        seen += 1
    assert seen == 35
    # the size limit is checked before the file is read
    f = tmp_path / "big.json"
    f.write_text(json.dumps(_valid(tiny_lb)))
    with pytest.raises(ev.SubmissionError, match="over the limit of 1000 bytes"):
        ev.run(_cfg(tiny_lb, f, "split=val_seen", f"episodes={N}", "max_bytes=1000"))
    # and the same file is accepted under the default limit
    assert ev.run(_cfg(tiny_lb, f, "split=val_seen", f"episodes={N}"))["metrics"]["SR"] == 0.0


def _cli(tiny_lb: Path, preds: Path, *over: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "leaderboard.evaluate", f"dataset={DATASET}",
                           f"data_dir={tiny_lb}", f"predictions={preds}", *over],
                          check=False, capture_output=True, text=True, cwd=REPO, timeout=120)


def test_cli_rejects_with_one_line_and_accepts_valid(tiny_lb, tmp_path):
    cases = {"nan.json": (b'{"1": [{"position": [NaN, 0, 0], "heading": 0, "stop": true}]}',
                          "NaN is not allowed"),
             "dup.json": (b'{"1": [], "1": []}', "duplicate key '1'")}
    for name, (data, fragment) in cases.items():
        f = tmp_path / name
        f.write_bytes(data)
        r = _cli(tiny_lb, f, "split=val_seen")
        assert r.returncode != 0, name
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"error: {f}: "), (name, r.stderr)
        assert fragment in lines[0] and "Traceback" not in r.stderr and own_output(r.stdout) == ""
    good = tiny_lb / "runs" / "random_test" / "predictions.json"
    r = _cli(tiny_lb, good, f"episodes={N}")
    assert r.returncode == 0, r.stderr
    assert f"r2r_tiny/test, sliding rule ({N} episodes)" in r.stdout and " SR 0.000" in r.stdout


def test_missing_file_and_unknown_split(tiny_lb, tmp_path):
    with pytest.raises(ev.SubmissionError, match="does not exist"):
        ev.run(_cfg(tiny_lb, tmp_path / "nope.json"))
    with pytest.raises(ev.SubmissionError, match="not a regular file"):
        ev.run(_cfg(tiny_lb, tmp_path))
    f = tmp_path / "p.json"
    f.write_text("{}")
    with pytest.raises(ev.DatasetError, match="unknown split 'val_unknown'"):
        ev.run(_cfg(tiny_lb, f, "split=val_unknown"))
    with pytest.raises(ev.DatasetError, match="rule must be .* one of sliding, no_sliding; got 'slide'"):
        ev.run(_cfg(tiny_lb, f, "rule=slide"))


def test_the_oracle_on_a_held_out_split_is_one_line_before_any_episode(tiny_lb, tmp_path):
    from suite.errors import RunError
    from suite.run import evaluate

    cfg = compose_config("run", [f"dataset={DATASET}", f"data_dir={tiny_lb}", f"results_store={tmp_path}/r.sqlite",
                                 "agent=oracle", "split=test", "mode=inference"])
    with pytest.raises(RunError, match=r"agent=oracle is privileged: it follows the goal, which split 'test' holds out"):
        evaluate(cfg, tmp_path / "run")
    assert not (tmp_path / "run" / "episodes.jsonl").exists()


@pytest.mark.parametrize("args, line", [
    (["predictions=null"], "error: predictions=PATH is required: the VLN-CE style JSON file to score"),
    (["max_bytes=abc"], "error: max_bytes='abc': expected a whole number >= 1"),
    (["max_bytes=-1"], "error: max_bytes=-1: expected a whole number >= 1"),
    (["max_entries=0"], "error: max_entries=0: expected a whole number >= 1"),
    (["start_tolerance=abc"], "error: start_tolerance='abc': expected a number > 0, or null (unchecked)"),
    (["max_step_m=-1"], "error: max_step_m=-1: expected a number > 0, or null (unchecked)"),
    (["bounds_margin=abc"], "error: bounds_margin='abc': expected a number >= 0"),
    (["episodes=abc"], "error: episodes='abc': expected a whole number >= 1, or null (the whole split)"),
    (["episodes=-1"], "error: episodes=-1: expected a whole number >= 1, or null (the whole split)"),
    (["episodes=0"], "error: episodes=0: expected a whole number >= 1, or null (the whole split)"),
    (["seed=abc"], "error: seed='abc': expected an integer"),
    (["env.success_distance=abc"], "error: env.success_distance='abc': expected a number > 0"),
    (["record=yes", "agent=me"], "error: record='yes': expected true or false"),
    (["out=afolder"], "error: out=afolder: a folder; expected a file path"),
    (["out=/proc/x"], "error: out=/proc/x: cannot write there (No such file or directory)"),
])
def test_cli_refuses_a_bad_argument_in_one_line_naming_it(tiny_lb, tmp_path, args, line):
    """A bad value is the key and what it accepts, before the file is read; nothing is recorded or written."""
    good = tiny_lb / "runs" / "random_test" / "predictions.json"
    (tmp_path / "afolder").mkdir()
    r = subprocess.run([sys.executable, "-m", "leaderboard.evaluate", f"dataset={DATASET}", f"data_dir={tiny_lb}",
                        f"predictions={good}", f"episodes={N}", f"results_store={tmp_path / 'lb.sqlite'}", *args],
                       check=False, capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr and own_output(r.stdout) == ""
    assert one_line(r.stderr) == line
    assert [p.name for p in tmp_path.rglob("*")] == ["afolder"]



def test_endings_of_real_runs_match_their_metrics(tiny_lb):
    """leaderboard.endings on real runs: the oracle is all success and walks its own path (ratio
    1); the random agent's episodes all fall in a class, and its successes are its SR."""
    from leaderboard.endings import CLASSES, summarise

    def rows(name):
        return [json.loads(l) for l in (tiny_lb / "runs" / name / "episodes.jsonl").read_text().splitlines()]

    max_steps = int(compose_config("run", [f"dataset={DATASET}"]).env.max_steps)
    oracle, rand = rows("oracle_eval"), rows("random_eval")
    s = summarise(oracle, max_steps, reference=oracle)
    assert (s["episodes"], s["success"], s["tl_ratio_median"]) == (N, N, 1.0)
    r = summarise(rand, max_steps, reference=oracle)
    m = json.loads((tiny_lb / "runs" / "random_eval" / "metrics.json").read_text())
    assert sum(r[c] for c in CLASSES) == N
    assert (r["success"], r["passed the goal"]) == (round(m["SR"] * N), round((m["OS"] - m["SR"]) * N))
    assert r["tl_ratio_median"] is not None and r["tl_ratio_median"] > 0
