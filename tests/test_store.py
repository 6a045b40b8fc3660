"""The SQLite results store: round trip, errors and concurrent writers."""

from __future__ import annotations

import math
import multiprocessing as mp
import sqlite3
from contextlib import closing

import numpy as np
import pytest

from suite.store import SCHEMA_VERSION, ResultsStore

RUN = dict(agent="random", variant="default", dataset="r2r_mj", split="val_unseen", rule="sliding",
           checkpoint_hash=None, code_revision="abc123", seed=0, config={"episodes": 3})


def test_default_layout_creates_parent(tmp_path):
    path = tmp_path / "data" / "results.sqlite"
    store = ResultsStore(path)
    assert path.is_file()
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert conn.execute("SELECT version FROM schema_version").fetchall() == [(SCHEMA_VERSION,)]
    ResultsStore(path)  # reopening does not duplicate the version row
    with sqlite3.connect(path) as conn:
        assert conn.execute("SELECT COUNT(*) FROM schema_version").fetchone()[0] == 1
    assert store.runs().empty


def test_round_trip(tmp_path):
    store = ResultsStore(tmp_path / "r.sqlite")
    rid = store.start_run(**{**RUN, "config": {"episodes": 3, "nested": {"a": [1, 2]}}})
    rows = [
        {"episode_id": "1", "SR": 1.0, "SPL": 0.8, "NE": 1.2, "steps": 40},
        {"episode_id": "2", "SR": 0.0, "SPL": 0.0, "NE": math.inf, "steps": 500,
         "annotations": {"note": "unreachable", "trajectory": np.zeros((2, 3))}},
        {"episode_id": 3, "SR": np.float32(1.0), "SPL": np.float64(0.5), "NE": 2.0,
         "steps": np.int64(12)},
    ]
    store.add_episodes(rid, rows)
    store.finish_run(rid, {"SR": 2 / 3, "SPL": 0.433, "num_episodes": 3})

    runs = store.runs()
    assert len(runs) == 1
    r = runs.iloc[0]
    assert r["run_id"] == rid
    assert (r["agent"], r["variant"], r["dataset"], r["split"]) == (
        "random", "default", "r2r_mj", "val_unseen")
    assert r["checkpoint_hash"] is None and r["code_revision"] == "abc123" and r["seed"] == 0
    assert r["config"] == {"episodes": 3, "nested": {"a": [1, 2]}}
    assert r["metrics"]["num_episodes"] == 3
    assert r["SR"] == pytest.approx(2 / 3)
    assert r["started_at"] <= r["finished_at"]
    # a re-run of the finished folder that scores the same keeps its finish time; new scores move it
    store.finish_run(rid, {"SR": 2 / 3, "SPL": 0.433, "num_episodes": 3})
    assert store.runs().iloc[0]["finished_at"] == r["finished_at"]
    store.finish_run(rid, {"SR": 1 / 3, "SPL": 0.433, "num_episodes": 3})
    assert store.runs().iloc[0]["finished_at"] > r["finished_at"] and store.runs().iloc[0]["SR"] == pytest.approx(1 / 3)

    eps = store.episodes(rid)
    assert list(eps["episode_id"]) == ["1", "2", "3"]
    assert list(eps.columns[:1]) == ["episode_id"] and eps.columns[-1] == "annotations"
    assert list(eps["SR"]) == [1.0, 0.0, 1.0]
    assert eps.loc[1, "NE"] == math.inf
    assert eps.loc[1, "annotations"] == {"note": "unreachable", "trajectory": [[0.0] * 3] * 2}
    assert eps.loc[0, "annotations"] is None
    assert eps.loc[2, "steps"] == 12


def test_insert_or_replace(tmp_path):
    store = ResultsStore(tmp_path / "r.sqlite")
    rid = store.start_run(**RUN)
    store.add_episodes(rid, [{"episode_id": "a", "SR": 0.0}, {"episode_id": "b", "SR": 0.0}])
    store.add_episodes(rid, [{"episode_id": "a", "SR": 1.0}])
    eps = store.episodes(rid).set_index("episode_id")
    assert len(eps) == 2
    assert eps.loc["a", "SR"] == 1.0 and eps.loc["b", "SR"] == 0.0


def test_filters_and_latest_run(tmp_path):
    store = ResultsStore(tmp_path / "r.sqlite")
    a1 = store.start_run(**RUN)
    store.finish_run(a1, {"SR": 0.1})
    a2 = store.start_run(**{**RUN, "seed": 1})
    store.finish_run(a2, {"SR": 0.2})
    a3 = store.start_run(**RUN)  # started, never finished (crashed)
    b = store.start_run(**{**RUN, "agent": "cma", "checkpoint_hash": "ff00"})
    store.finish_run(b, {"SR": 0.3})

    assert list(store.runs(agent="random")["run_id"]) == [a1, a2, a3]
    assert list(store.runs(agent="random", seed=1)["run_id"]) == [a2]
    assert list(store.runs(checkpoint_hash=None)["run_id"]) == [a1, a2, a3]
    assert list(store.runs(checkpoint_hash="ff00")["run_id"]) == [b]
    assert math.isnan(store.runs().set_index("run_id").loc[a3, "SR"])
    assert store.runs(run_id=a3).iloc[0]["metrics"] is None
    with pytest.raises(ValueError, match="unknown filter.*bogus.*allowed: run_id, agent"):
        store.runs(bogus=1)

    key = ("random", "default", "r2r_mj", "val_unseen")
    assert store.latest_run(*key, "sliding") == a2
    assert store.latest_run(*key, "sliding", finished_only=False) == a3
    assert store.latest_run("cma", "default", "r2r_mj", "val_unseen", "sliding") == b
    assert store.latest_run("nobody", "default", "r2r_mj", "val_unseen", "sliding") is None


def test_unknown_run_and_bad_rows(tmp_path):
    store = ResultsStore(tmp_path / "r.sqlite")
    with pytest.raises(KeyError, match="no run with id 99"):
        store.add_episodes(99, [{"episode_id": "x", "SR": 1.0}])
    with pytest.raises(KeyError, match="no run with id 99"):
        store.finish_run(99, {})
    with pytest.raises(KeyError, match="no run with id 99"):
        store.episodes(99)
    rid = store.start_run(**RUN)
    with pytest.raises(ValueError, match="row 1 has no 'episode_id'"):
        store.add_episodes(rid, [{"episode_id": "ok"}, {"SR": 1.0}])
    with pytest.raises(ValueError, match="cannot store as JSON"):
        store.add_episodes(rid, [{"episode_id": "x", "obj": object()}])
    assert store.episodes(rid).empty  # nothing half-written
    with pytest.raises(ValueError, match="agent must be a non-empty string"):
        store.start_run(**{**RUN, "agent": ""})


def test_corrupt_file_is_value_error_naming_it(tmp_path):
    bad = tmp_path / "results.sqlite"
    bad.write_bytes(b"this is not sqlite at all, just some text " * 100)
    with pytest.raises(ValueError, match=str(bad)):
        ResultsStore(bad)
    assert bad.read_bytes().startswith(b"this is not sqlite")  # left untouched


def test_foreign_sqlite_file_refused(tmp_path):
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as conn:
        conn.execute("CREATE TABLE customers (id INTEGER)")
    with pytest.raises(ValueError, match=r"other\.sqlite.*not a results store"):
        ResultsStore(other)


def test_newer_schema_refused(tmp_path):
    path = tmp_path / "r.sqlite"
    ResultsStore(path)
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE schema_version SET version = ?", (SCHEMA_VERSION + 1,))
    with pytest.raises(ValueError, match="newer"):
        ResultsStore(path)


# -- concurrency ---------------------------------------------------------------------------

N_EPISODES = 200


def _writer(args: tuple[str, int, int]) -> int:
    path, worker, shared_run = args
    store = ResultsStore(path)  # each process opens the store itself
    rid = store.start_run(**{**RUN, "seed": worker, "config": {"worker": worker}})
    for i in range(N_EPISODES):
        row = {"episode_id": f"{i}", "SR": float(i % 2), "worker": worker}
        store.add_episodes(rid, [row])  # one short transaction per episode: maximal contention
        store.add_episodes(shared_run, [{**row, "episode_id": f"w{worker}-{i}"}])
        if i % 50 == 0:
            store.runs(agent="random")  # readers interleaved with writers
    store.finish_run(rid, {"SR": 0.5, "num_episodes": N_EPISODES})
    return rid


@pytest.mark.parametrize("workers", [2, 4])
def test_concurrent_writers_lose_nothing(tmp_path, workers):
    path = tmp_path / "data" / "results.sqlite"
    store = ResultsStore(path)
    shared = store.start_run(**{**RUN, "agent": "shared"})
    ctx = mp.get_context("fork")
    with ctx.Pool(workers) as pool:
        run_ids = pool.map(_writer, [(str(path), w, shared) for w in range(workers)])
    assert len(set(run_ids)) == workers
    for w, rid in enumerate(run_ids):
        eps = store.episodes(rid)
        assert len(eps) == N_EPISODES
        assert sorted(eps["episode_id"], key=int) == [str(i) for i in range(N_EPISODES)]
        assert set(eps["worker"]) == {w}
    shared_eps = store.episodes(shared)
    assert len(shared_eps) == workers * N_EPISODES
    runs = store.runs(agent="random")
    assert len(runs) == workers and runs["finished_at"].notna().all()
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_a_version_1_store_is_migrated_and_its_runs_are_no_sliding(tmp_path):
    """Stores written before the sliding rule existed hold physical-rule runs only."""
    path = tmp_path / "old.sqlite"
    with sqlite3.connect(path) as conn:
        conn.executescript("""
            CREATE TABLE schema_version (version INTEGER NOT NULL);
            INSERT INTO schema_version VALUES (1);
            CREATE TABLE runs (run_id INTEGER PRIMARY KEY AUTOINCREMENT, agent TEXT NOT NULL,
                variant TEXT NOT NULL, dataset TEXT NOT NULL, split TEXT NOT NULL,
                checkpoint_hash TEXT, code_revision TEXT, seed INTEGER NOT NULL, config TEXT NOT NULL,
                started_at TEXT NOT NULL, finished_at TEXT, metrics TEXT);
            CREATE INDEX runs_key ON runs (agent, variant, dataset, split);
            CREATE TABLE episodes (run_id INTEGER NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
                episode_id TEXT NOT NULL, metrics TEXT NOT NULL, annotations TEXT,
                PRIMARY KEY (run_id, episode_id));
            INSERT INTO runs (agent, variant, dataset, split, seed, config, started_at, finished_at, metrics)
                VALUES ('cma', 'default', 'r2r_mj', 'val_unseen', 0, '{}', '2026-01-01', '2026-01-01', '{"SR": 0.1}');
        """)
    store = ResultsStore(path)
    old = store.runs()
    assert list(old["rule"]) == ["no_sliding"]
    assert store.latest_run("cma", "default", "r2r_mj", "val_unseen", "no_sliding") == int(old["run_id"][0])
    assert store.latest_run("cma", "default", "r2r_mj", "val_unseen", "sliding") is None
    with sqlite3.connect(path) as conn:
        assert conn.execute("SELECT MAX(version) FROM schema_version").fetchone()[0] == SCHEMA_VERSION
    new = store.start_run(**RUN)
    assert store.runs(rule="sliding")["run_id"].tolist() == [new]
    with pytest.raises(ValueError, match="rule must be one of sliding, no_sliding"):
        store.start_run(**{**RUN, "rule": "slide"})


# -- read-only opening (tables, export) --------------------------------------------------------

def _files(folder) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_read_only_open_reads_a_store_and_refuses_to_write(tmp_path):
    path = tmp_path / "r.sqlite"
    writer = ResultsStore(path)
    rid = writer.start_run(**RUN)
    writer.add_episodes(rid, [{"episode_id": "0", "SR": 1.0}])
    writer.finish_run(rid, {"SR": 1.0, "num_episodes": 1})
    reader = ResultsStore(path, read_only=True)
    assert reader.runs()["run_id"].tolist() == [rid]
    assert reader.episodes(rid)["SR"].tolist() == [1.0]
    with pytest.raises(ValueError, match="read-only"):
        reader.start_run(**RUN)
    assert ResultsStore(path).runs()["run_id"].tolist() == [rid]


@pytest.mark.parametrize("kind", ["foreign", "version_1", "empty_database", "missing"])
def test_read_only_open_refuses_what_it_cannot_read_and_writes_nothing(tmp_path, kind):
    """A read-only command must not create, migrate or switch the journal of a file it is
    pointed at: before, tables on another program's SQLite file turned on WAL mode in it."""
    path = tmp_path / "x.sqlite"
    if kind == "foreign":
        with closing(sqlite3.connect(path)) as conn:
            conn.execute("CREATE TABLE customers (id INTEGER)")
            conn.commit()
    elif kind == "version_1":
        with closing(sqlite3.connect(path)) as conn:
            conn.executescript("CREATE TABLE schema_version (version INTEGER NOT NULL);"
                               "INSERT INTO schema_version VALUES (1);")
    elif kind == "empty_database":
        path.write_bytes(b"")   # SQLite reads an empty file as an empty database
    before = _files(tmp_path)
    expected = {"foreign": "not a results store", "version_1": r"schema version 1, older.*upgrades it",
                "empty_database": "not a results store", "missing": "no such file"}[kind]
    with pytest.raises(ValueError, match=expected):
        ResultsStore(path, read_only=True)
    assert _files(tmp_path) == before
    if kind == "foreign":
        with closing(sqlite3.connect(path)) as conn:
            assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
