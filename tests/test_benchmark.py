"""The benchmark end to end on a tiny dataset: build, GT replay, oracle, runner, resume, errors."""

import filecmp
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.config import compose_config

from cli_output import one_line


def _build(data_dir: Path):
    from suite.build import build

    cfg = compose_config("build", ["dataset=r2r_tiny", f"data_dir={data_dir}"])
    return build(cfg, progress=False)


@pytest.fixture(scope="session")
def tiny(tiny_dataset) -> Path:
    return tiny_dataset


def _cfg(tiny: Path, *over: str):
    return compose_config("run", ["dataset=r2r_tiny", f"data_dir={tiny}", f"results_store={tiny}/results.sqlite", *over])


def test_two_builds_are_byte_identical(tiny, tmp_path):
    root_a = tiny / "datasets" / "r2r_tiny"
    root_b = _build(tmp_path)
    names = sorted(p.name for p in root_a.glob("*.json.gz"))
    assert len(names) == 12  # six splits + six GT files
    _, mismatch, errors = filecmp.cmpfiles(root_a, root_b, names + ["dataset.json"], shallow=False)
    assert not mismatch and not errors
    # every file of every house (the second build hits the CoACD cache the first one filled:
    # how a build went is logged, never written into the house)
    for house in (root_a / "scenes").glob("house_*[0-9]"):
        files = [f for f in house.rglob("*") if f.is_file()]
        assert len(files) > 10
        for f in files:
            assert filecmp.cmp(f, root_b / "scenes" / house.name / f.relative_to(house), shallow=False), f


def test_test_split_hides_goals(tiny):
    from suite.episodes import load, load_gt

    root = tiny / "datasets" / "r2r_tiny"
    eps, vocab = load(root / "test.json.gz")
    assert eps and all(e.goal is None and e.reference_path is None for e in eps)
    gt = load_gt(root / "test_gt.json.gz")
    assert set(gt) == {e.episode_id for e in eps} and all("goal" in g for g in gt.values())
    train, _ = load(root / "train.json.gz")
    assert all(len(e.instruction_tokens) == 200 for e in train)
    assert all(t < len(vocab.words) for e in train for t in e.instruction_tokens)


def test_gt_actions_replay_to_gt_locations(tiny):
    """The GT is simulated under the default (sliding) rule and replays under it. The expert
    grazes door frames about once an episode, where the rules part ways, so under the
    no-sliding rule its actions are not replayed: that track's expert is the closed-loop oracle
    (test_oracle_and_random), and runs read only the GT locations (nDTW's reference)."""
    from suite.env import VLNEnv, env_config
    from suite.episodes import load, load_gt

    root = tiny / "datasets" / "r2r_tiny"
    cfg = compose_config("build", ["dataset=r2r_tiny", f"data_dir={tiny}", "env.allow_sliding=true"])
    worst = 0.0
    for split in ("train", "val_seen", "val_unseen", "rxr_val_unseen"):
        eps, _ = load(root / f"{split}.json.gz")
        gt = load_gt(root / f"{split}_gt.json.gz")
        env = VLNEnv(eps, root / "scenes", env_config(cfg), render=False)
        for e in eps:
            env.reset(e)
            for a in gt[e.episode_id]["actions"]:
                env.step(a)
            got, want = np.asarray(env.trajectory), np.asarray(gt[e.episode_id]["locations"])
            assert got.shape == want.shape
            worst = max(worst, float(np.abs(got - want).max()))
            assert gt[e.episode_id]["forward_steps"] == sum(a == 1 for a in gt[e.episode_id]["actions"])
        env.close()
    assert worst <= 0.05


def test_oracle_and_random(tiny, tmp_path):
    from suite.run import evaluate

    for split in ("val_seen", "val_unseen"):
        for rule in ("true", "false"):
            m = evaluate(_cfg(tiny, "agent=oracle", f"split={split}", f"env.allow_sliding={rule}"),
                         tmp_path / f"oracle_{split}_{rule}")
            assert m["SR"] >= 0.95 and m["SPL"] >= 0.85, m
            assert m["nDTW"] >= 0.9
            if rule == "false":
                assert m["slid_moves"] == 0.0
    m = evaluate(_cfg(tiny, "agent=random", "split=val_unseen"), tmp_path / "random")
    assert m["SR"] <= 0.05
    metrics = json.loads((tmp_path / "random" / "metrics.json").read_text())
    assert set(metrics) >= {"TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "steps", "collisions", "slid_moves",
                            "blocked_moves", "num_episodes"}
    for k in ("OS", "SR", "SPL", "nDTW", "SDTW"):
        assert 0.0 <= metrics[k] <= 1.0
    lines = (tmp_path / "random" / "episodes.jsonl").read_text().splitlines()
    row = json.loads(lines[0])
    assert {"episode_id", "SR", "trajectory"} <= set(row) and len(row["trajectory"]) == row["steps"] + 1
    from suite.store import ResultsStore
    runs = ResultsStore(tiny / "results.sqlite").runs(agent="random")
    assert len(runs) >= 1 and set(runs["rule"]) == {"sliding"}
    assert set(ResultsStore(tiny / "results.sqlite").runs(agent="oracle")["rule"]) == {"sliding", "no_sliding"}


def _spy_on_runs(monkeypatch) -> list[list[str]]:
    """The episode ids each evaluation hands to its backend: what it ran, not what it kept."""
    import suite.run

    ran: list[list[str]] = []
    real = suite.run._run_todo

    def spy(cfg, todo, *args, **kwargs):
        ran.append([e.episode_id for e in todo])
        return real(cfg, todo, *args, **kwargs)

    monkeypatch.setattr(suite.run, "_run_todo", spy)
    return ran


def test_interrupted_run_resumes_to_the_same_metrics(tiny, tmp_path, monkeypatch):
    from suite.run import evaluate

    full = evaluate(_cfg(tiny, "agent=random", "split=val_seen"), tmp_path / "full")
    part = tmp_path / "part"
    evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=2"), part)
    first = (part / "episodes.jsonl").read_text()
    kept = [json.loads(line)["episode_id"] for line in first.splitlines()]
    # Cut the last line in half, as a kill mid-write would.
    (part / "episodes.jsonl").write_text(first + first.splitlines()[-1][:20])
    ran = _spy_on_runs(monkeypatch)
    resumed = evaluate(_cfg(tiny, "agent=random", "split=val_seen"), part)
    assert (part / "episodes.jsonl").read_text().startswith(first)
    assert len(ran) == 1 and len(ran[0]) == full["num_episodes"] - 2 and not set(ran[0]) & set(kept)
    for k in ("TL", "NE", "SR", "SPL", "nDTW", "steps", "num_episodes"):
        assert resumed[k] == pytest.approx(full[k]), k


def test_a_rebuilt_split_with_other_episodes_under_the_same_ids_is_another_run(tiny, tmp_path):
    """The run folder records what its split's episodes ask (id, house, start, goal, text): after
    a rebuild changed them, its rows are not resumed as if they were the new episodes'."""
    import dataclasses

    from suite.episodes import load, save
    from suite.run import RunError, evaluate

    data = tmp_path / "data"
    root = data / "datasets" / "r2r_tiny"
    root.mkdir(parents=True)
    for f in (tiny / "datasets" / "r2r_tiny").iterdir():
        (root / f.name).symlink_to(f)
    out = tmp_path / "run"
    cfg = lambda: compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", "agent=random", "split=val_seen",
                                         "episodes=1", f"results_store={tmp_path / 'r.sqlite'}"])
    evaluate(cfg(), out)
    episodes, vocab = load(root / "val_seen.json.gz")[:2]
    (root / "val_seen.json.gz").unlink()
    save(root / "val_seen.json.gz", [dataclasses.replace(episodes[0], instruction_text="turn around and stop")]
         + episodes[1:], vocab)
    with pytest.raises(RunError, match=r"1 finished episodes of a different run \(episodes: [0-9a-f]{16} -> "):
        evaluate(cfg(), out)


def test_a_finished_run_reruns_to_its_metrics_and_a_changed_agent_is_refused(tiny, tmp_path, monkeypatch):
    from suite.run import RunError, evaluate, weights_hash

    out = tmp_path / "run"
    first = evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=2"), out)
    ran = _spy_on_runs(monkeypatch)
    again = evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=2"), out)
    assert ran == [[]] and again["SR"] == first["SR"] and again["num_episodes"] == 2   # nothing left to run
    with pytest.raises(RunError, match=r"2 finished episodes of a different run \(agent: random -> handcrafted"):
        evaluate(_cfg(tiny, "agent=handcrafted", "split=val_seen", "episodes=2"), out)
    with pytest.raises(RunError, match=r"rule: sliding -> no_sliding"):
        evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=2", "env.allow_sliding=false"), out)
    fresh = evaluate(_cfg(tiny, "agent=handcrafted", "split=val_seen", "episodes=2", "resume=false"), out)
    rows = [json.loads(l) for l in (out / "episodes.jsonl").read_text().splitlines()]
    assert fresh["num_episodes"] == len(rows) == 2
    record = json.loads((out / "run.json").read_text())
    assert record["fingerprint"]["agent"] == "handcrafted" and record["fingerprint"]["rule"] == "sliding"
    assert record["versions"]["mujoco"] and record["versions"]["python"]
    # a retrained checkpoint is a different run: its hash changes with the file contents
    w = tmp_path / "w.pt"
    w.write_bytes(b"one")
    h1 = weights_hash([str(w)])
    w.write_bytes(b"two")
    assert weights_hash([str(w)]) != h1 and weights_hash([]) is None


@pytest.mark.parametrize("name, says", [("scene.xml", r"scene\.xml: cannot read it \(ValueError: XML parse error"),
                                         ("navgrid.npz", r"navgrid\.npz: not a readable navgrid file"),
                                         ("semantic.npz", r"semantic\.npz: cannot read it")])
def test_a_house_file_cut_short_is_one_line_naming_it(tiny, tmp_path, name, says):
    """A dataset whose house file was cut short (or edited): the run ends with one line naming
    the file and how to rebuild it, not a parser's traceback."""
    import shutil

    from suite.episodes import load
    from suite.run import RunError, evaluate

    src = tiny / "datasets" / "r2r_tiny"
    data = tmp_path / "data"
    root = data / "datasets" / "r2r_tiny"
    root.mkdir(parents=True)
    for f in src.iterdir():
        if f.name != "scenes":
            (root / f.name).symlink_to(f)
    house = load(src / "val_seen.json.gz")[0][0].scene_id
    for h in (src / "scenes").iterdir():
        if h.name == house:
            shutil.copytree(h, root / "scenes" / h.name, symlinks=True)
        else:
            (root / "scenes").mkdir(exist_ok=True)
            (root / "scenes" / h.name).symlink_to(h)
    bad = root / "scenes" / house / name
    bad.unlink()
    bad.write_bytes(b"<mujoco><worldbody" if name.endswith(".xml") else b"PK\x03\x04 cut short")
    cfg = compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", "agent=random", "split=val_seen",
                                 "episodes=1", "num_envs=1", f"results_store={tmp_path / 'r.sqlite'}"])
    with pytest.raises(RunError, match=rf"{says}.*rebuild the dataset: python -m suite\.build dataset=r2r_tiny") as info:
        evaluate(cfg, tmp_path / "run")
    assert str(bad) in str(info.value) and "\n" not in str(info.value)


def test_a_run_folder_with_a_broken_run_json_is_refused_then_discarded(tiny, tmp_path):
    """run.json cut short (or edited) is one line naming it; resume=false starts the folder over."""
    from suite.run import RunError, evaluate

    out = tmp_path / "run"
    first = evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=1"), out)
    for broken in ('{"run_id": 1, "finger', '[1, 2]'):
        (out / "run.json").write_text(broken)
        with pytest.raises(RunError, match=r"run\.json: not (JSON|a run record).*resume=false to discard this "
                                           r"folder's 1 finished episodes"):
            evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=1"), out)
    again = evaluate(_cfg(tiny, "agent=random", "split=val_seen", "episodes=1", "resume=false"), out)
    assert again["SR"] == first["SR"] and json.loads((out / "run.json").read_text())["run_id"]


def test_a_results_store_that_is_not_sqlite_is_one_line_before_the_run_folder(tiny, tmp_path):
    from suite.run import RunError, evaluate

    bad = tmp_path / "store.sqlite"
    bad.write_text("not a database " * 100)
    cfg = compose_config("run", ["dataset=r2r_tiny", f"data_dir={tiny}", f"results_store={bad}", "agent=random",
                                 "split=val_seen", "episodes=1"])
    with pytest.raises(RunError, match=rf"results_store={bad}: results store {bad}: not a valid SQLite database"):
        evaluate(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_two_workers_give_the_same_metrics(tiny, tmp_path):
    from suite.run import evaluate

    one = evaluate(_cfg(tiny, "agent=random", "split=val_unseen", "num_envs=1"), tmp_path / "one")
    two = evaluate(_cfg(tiny, "agent=random", "split=train", "num_envs=2", "episodes=12"), tmp_path / "two")
    again = evaluate(_cfg(tiny, "agent=random", "split=train", "num_envs=1", "episodes=12"), tmp_path / "again")
    assert two["num_episodes"] == 12
    for k in ("TL", "NE", "SR", "nDTW", "steps"):
        assert two[k] == pytest.approx(again[k]), k
    assert one["num_episodes"] > 0


def test_inference_mode_writes_predictions(tiny, tmp_path):
    from suite.run import evaluate

    m = evaluate(_cfg(tiny, "agent=handcrafted", "split=test", "mode=inference"), tmp_path / "inf")
    preds = json.loads((tmp_path / "inf" / "predictions.json").read_text())
    assert len(preds) == m["num_episodes"] > 0
    first = next(iter(preds.values()))
    assert {"position", "heading", "stop"} <= set(first[0]) and first[-1]["stop"] is True


def test_make_gives_a_dm_env_with_the_documented_observations(tiny):
    import dm_env

    from suite import make

    env = make(dataset="r2r_tiny", split="val_seen", overrides=[f"data_dir={tiny}"])
    assert isinstance(env, dm_env.Environment)
    ts = env.reset()
    obs = ts.observation
    assert obs["rgb"].shape == (224, 224, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (224, 224, 1) and obs["depth"].dtype == np.float32
    assert 0.0 <= obs["depth"].min() and obs["depth"].max() <= 10.0
    assert obs["instruction"].shape == (200,) and obs["instruction"].dtype == np.int32
    assert np.allclose(obs["pose"], 0.0, atol=1e-3)
    ts = env.step(1)
    assert ts.observation["pose"][0] == pytest.approx(0.25, abs=0.03) or env.task.collisions == 1
    assert env.current_episode.instruction_text
    assert not hasattr(env.current_episode, "goal")
    ts = env.step(0)
    assert ts.last()
    env.close()


def test_gymnasium_adapter(tiny):
    from suite import make_gym

    env = make_gym(dataset="r2r_tiny", split="val_seen", overrides=[f"data_dir={tiny}"])
    obs, info = env.reset()
    assert env.observation_space.contains(obs)
    obs, r, term, trunc, info = env.step(0)
    assert term and not trunc and "metrics" in info
    env.close()


def _cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "suite.run", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})


def test_cli_errors_are_one_clear_line(tiny, tmp_path):
    base = [f"data_dir={tiny}", "dataset=r2r_tiny", f"hydra.run.dir={tmp_path}/x"]
    r = _cli("agent=nope", "split=val_seen", *base)
    assert r.returncode != 0 and "unknown agent 'nope'; registered:" in one_line(r.stderr) and "oracle" in r.stderr
    r = _cli("agent=random", "split=nope", *base)
    assert r.returncode != 0 and "unknown split 'nope'" in one_line(r.stderr)
    r = _cli("agent=random", "split=val_seen", "dataset=nope", f"data_dir={tiny}")
    assert r.returncode != 0 and "r2r_mini" in r.stderr and "Traceback" not in r.stderr


def test_corrupt_episode_file_and_missing_house(tiny, tmp_path):
    import shutil

    data = tmp_path / "data"
    shutil.copytree(tiny / "datasets", data / "datasets", symlinks=True)
    root = data / "datasets" / "r2r_tiny"
    (root / "val_seen.json.gz").write_bytes(b"garbage")
    r = _cli("agent=random", "split=val_seen", f"data_dir={data}", "dataset=r2r_tiny", f"hydra.run.dir={tmp_path}/a")
    line = one_line(r.stderr)
    assert r.returncode != 0 and "val_seen.json.gz" in line and "rebuild" in line
    house = sorted((root / "scenes").glob("house_*[0-9]"))[0]
    shutil.rmtree(house)
    r = _cli("agent=random", "split=train", f"data_dir={data}", "dataset=r2r_tiny", f"hydra.run.dir={tmp_path}/b")
    line = one_line(r.stderr)
    assert r.returncode != 0 and house.name in line and "missing" in line
