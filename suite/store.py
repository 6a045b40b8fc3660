"""The SQLite results store: every evaluation run and its per-episode metrics.

One file (``data/results.sqlite`` by default) collects runs from many evaluations, which are
often launched in parallel (one process per agent, split or seed). SQLite handles that well
if used carefully, so this module:

- opens a fresh short-lived connection per operation (nothing is shared across ``fork``),
- puts the database in WAL mode (readers never block the single writer and vice versa),
- sets ``busy_timeout`` so a writer waits for the lock instead of failing at once,
- writes in short ``BEGIN IMMEDIATE`` transactions (taking the write lock up front avoids
  the deferred-transaction lock-upgrade deadlock, which SQLite reports as an immediate
  ``SQLITE_BUSY`` that the busy handler cannot wait out),
- retries a transaction that still reports "locked"/"busy", with jittered backoff.

Per-episode metrics and annotations are stored as JSON so that a new measure does not need
a schema migration; :meth:`ResultsStore.episodes` expands them into DataFrame columns.
Non-finite numbers (an unreachable goal gives ``NE = inf``) are kept: Python's JSON
round-trips ``Infinity``.
"""

from __future__ import annotations

import json
import math
import random
import sqlite3
import time
from contextlib import closing
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, TypeVar

import numpy as np
import pandas as pd

from core.rules import RULES
from suite.metrics import METRIC_NAMES

__all__ = ["ResultsStore", "DEFAULT_PATH", "SCHEMA_VERSION", "RULES", "check_record"]

#: Where results land unless a path is given (relative to the working directory).
DEFAULT_PATH = Path("data") / "results.sqlite"

#: Bump when the schema changes; a file written by a newer schema is refused, an older one is
#: migrated. 2: runs.rule, the contact rule a run was evaluated under ("sliding" | "no_sliding").
SCHEMA_VERSION = 2

#: Version 1 predates the sliding rule: every run it holds was evaluated without sliding.
_V1_RULE = "no_sliding"

_BUSY_TIMEOUT_MS = 30_000
_MAX_RETRIES = 20

_RUN_COLUMNS = ("agent", "variant", "dataset", "split", "rule", "checkpoint_hash", "code_revision",
                "seed")
_FILTERABLE = ("run_id",) + _RUN_COLUMNS

_SCHEMA = """
CREATE TABLE IF NOT EXISTS schema_version (
    version INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    run_id          INTEGER PRIMARY KEY AUTOINCREMENT,
    agent           TEXT NOT NULL,
    variant         TEXT NOT NULL,
    dataset         TEXT NOT NULL,
    split           TEXT NOT NULL,
    rule            TEXT NOT NULL,
    checkpoint_hash TEXT,
    code_revision   TEXT,
    seed            INTEGER NOT NULL,
    config          TEXT NOT NULL,
    started_at      TEXT NOT NULL,
    finished_at     TEXT,
    metrics         TEXT
);
CREATE INDEX IF NOT EXISTS runs_key ON runs (agent, variant, dataset, split, rule);
CREATE TABLE IF NOT EXISTS episodes (
    run_id      INTEGER NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
    episode_id  TEXT NOT NULL,
    metrics     TEXT NOT NULL,
    annotations TEXT,
    PRIMARY KEY (run_id, episode_id)
);
"""

R = TypeVar("R")


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="microseconds")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _dumps(value: Any, what: str) -> str:
    try:
        return json.dumps(value, default=_json_default, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what}: cannot store as JSON: {exc}") from exc


def _is_busy(exc: sqlite3.OperationalError) -> bool:
    msg = str(exc).lower()
    return "locked" in msg or "busy" in msg


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


#: SQLite's INTEGER column holds 64-bit signed values; a larger seed cannot be stored.
_INT64 = (-(2 ** 63), 2 ** 63 - 1)

#: The one metric that may be infinite: NE of a final position the goal cannot be reached from.
_MAY_BE_INFINITE = ("NE",)


def _metric(name: str, v: Any) -> bool:
    """A metric value the tables can average: a number, finite except an unreachable goal's NE
    (``inf``); never NaN, and never an integer too large for a float."""
    if not _number(v):
        return False
    try:
        return math.isfinite(v) or (name in _MAY_BE_INFINITE and v == math.inf)
    except OverflowError:
        return False


def check_record(record: dict) -> None:
    """What :meth:`ResultsStore.import_run` requires of a run record: the fields of a finished
    run, a split the suite knows, a seed SQLite can store, a config holding what the tables read
    of it, metrics the tables can average (the run's and each episode's, the same names in every
    episode), and start and finish times that are ISO times in order and not in the future. A
    record comes from a file (``leaderboard.archive``), so each check names the key at fault."""
    from suite.build import SPLITS

    for key, typ in (*((c, str) for c in ("agent", "variant", "dataset", "split", "rule", "started_at",
                                           "finished_at")), ("seed", int), ("config", dict), ("metrics", dict),
                     ("episodes", list)):
        if not isinstance(record.get(key), typ) or isinstance(record.get(key), bool) or record.get(key) == "":
            raise ValueError(f"key {key!r}: expected a non-empty {typ.__name__}, got {record.get(key)!r:.60}")
    if record["rule"] not in RULES:
        raise ValueError(f"key 'rule': one of {', '.join(RULES)}, got {record['rule']!r}")
    if record["split"] not in SPLITS:
        raise ValueError(f"key 'split': one of {', '.join(SPLITS)}, got {record['split']!r:.60}")
    if not _INT64[0] <= record["seed"] <= _INT64[1]:
        raise ValueError(f"key 'seed': an integer from -2**63 to 2**63-1 (SQLite INTEGER), got {record['seed']!r:.60}")
    # the tables read these of a run's config: a limited run (episodes=N) is never ranked, and
    # a config without `episodes` would pass for a whole-split run
    config = record["config"]
    episodes = config.get("episodes", "missing")
    if episodes is not None and (not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1):
        raise ValueError(f"key 'config.episodes': null (the whole split) or a whole number >= 1, got {episodes!r:.60}")
    for key in ("trained", "versions"):
        if config.get(key) is not None and not isinstance(config[key], dict):
            raise ValueError(f"key 'config.{key}': an object or null, got {config[key]!r:.60}")
    for key in ("checkpoint_hash", "code_revision"):
        if record.get(key) is not None and not isinstance(record[key], str):
            raise ValueError(f"key {key!r}: expected a string or null, got {record[key]!r:.60}")
    try:
        times = [datetime.fromisoformat(record[k]) for k in ("started_at", "finished_at")]
        ordered = times[0] <= times[1] <= datetime.now(timezone.utc)
    except (ValueError, TypeError):   # not ISO, or without a time zone
        ordered = False
    if not ordered:
        raise ValueError(f"keys 'started_at', 'finished_at': ISO times with a time zone, in order and not in the "
                         f"future; got {record['started_at']!r}, {record['finished_at']!r}")
    bad = [k for k, v in record["metrics"].items() if not _metric(k, v)]
    if bad or "SR" not in record["metrics"]:
        raise ValueError(f"key 'metrics': finite numbers (NE may be Infinity), SR among them "
                         f"(not such numbers: {', '.join(bad) or '-'})")
    if not record["episodes"]:
        raise ValueError("key 'episodes': a finished run has at least one episode")
    names = None
    for i, ep in enumerate(record["episodes"]):
        ok = isinstance(ep, dict) and isinstance(ep.get("episode_id"), str) and isinstance(ep.get("metrics"), dict)
        mine = {k for k in METRIC_NAMES if k in ep["metrics"]} if ok else set()
        if not ok or "SR" not in mine or not all(_metric(k, ep["metrics"][k]) for k in mine) or names not in (None, mine):
            raise ValueError(f"key 'episodes', item {i}: expected {{episode_id: str, metrics: {{SR: number, ...}}, "
                             f"annotations}} with finite metrics (NE may be Infinity), the same as every other "
                             f"episode's")
        names = mine


class ResultsStore:
    """Runs and per-episode results in one SQLite file, safe for concurrent writers.

    The object holds only the path, so it is cheap, picklable and can be created in each
    worker process. ``read_only=True`` is for commands that only read (tables, export): they
    never create the file, switch its journal mode or upgrade its schema, and a file that is not
    a current results store is refused untouched.
    """

    def __init__(self, path: str | Path = DEFAULT_PATH, *, read_only: bool = False) -> None:
        self.path = Path(path)
        self.read_only = bool(read_only)
        if self.path.exists() and not self.path.is_file():
            raise ValueError(f"results store {self.path}: not a file")
        if self.read_only:
            if not self.path.is_file():
                raise ValueError(f"results store {self.path}: no such file")
            self._retry(self._check_schema, write=False)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._init_schema()

    def __repr__(self) -> str:
        return f"ResultsStore({str(self.path)!r})"

    # -- connection handling ------------------------------------------------------------
    def _connect(self) -> sqlite3.Connection:
        # isolation_level=None: we issue BEGIN/COMMIT ourselves (Python's implicit
        # transactions would start deferred ones).
        # A read-only store uses the same connection and never writes through it: SQLite's own
        # mode=ro would leave -wal/-shm files behind that only a writer may remove.
        conn = sqlite3.connect(self.path, timeout=_BUSY_TIMEOUT_MS / 1000,
                               isolation_level=None)
        conn.execute(f"PRAGMA busy_timeout = {_BUSY_TIMEOUT_MS}")
        conn.execute("PRAGMA foreign_keys = ON")
        # NORMAL is safe against application crashes in WAL mode and much faster than FULL.
        conn.execute("PRAGMA synchronous = NORMAL")
        return conn

    def _retry(self, fn: Callable[[sqlite3.Connection], R], *, write: bool) -> R:
        """Run ``fn`` in its own connection (and, if ``write``, an immediate transaction)."""
        if write and self.read_only:
            raise ValueError(f"results store {self.path}: opened read-only, not written")
        delay = 0.005
        for attempt in range(_MAX_RETRIES):
            try:
                with closing(self._connect()) as conn:
                    if not write:
                        return fn(conn)
                    conn.execute("BEGIN IMMEDIATE")
                    try:
                        result = fn(conn)
                        conn.execute("COMMIT")
                        return result
                    except BaseException:
                        if conn.in_transaction:
                            conn.execute("ROLLBACK")
                        raise
            except sqlite3.OperationalError as exc:
                if not _is_busy(exc) or attempt == _MAX_RETRIES - 1:
                    raise
                time.sleep(delay * (1 + random.random()))
                delay = min(delay * 2, 1.0)
            except sqlite3.DatabaseError as exc:
                msg = str(exc).lower()
                if "not a database" not in msg and "malformed" not in msg:
                    raise
                raise ValueError(
                    f"results store {self.path}: not a valid SQLite database ({exc})") from exc
        raise AssertionError("unreachable")  # pragma: no cover

    def _schema_version(self, conn: sqlite3.Connection) -> int | None:
        """The file's schema version (None for an empty database); refuses what is not a store."""
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if tables - {"sqlite_sequence"} and "schema_version" not in tables:
            raise ValueError(
                f"results store {self.path}: SQLite file without a schema_version table "
                f"(tables: {', '.join(sorted(tables))}); not a results store")
        version = None
        if "schema_version" in tables:
            version = conn.execute("SELECT MAX(version) FROM schema_version").fetchone()[0]
        if version is not None and version > SCHEMA_VERSION:
            raise ValueError(
                f"results store {self.path}: schema version {version} is newer than this "
                f"code understands ({SCHEMA_VERSION}); upgrade the package")
        return version

    def _check_schema(self, conn: sqlite3.Connection) -> None:
        """A read-only open accepts only a store at the current schema (it cannot upgrade one)."""
        version = self._schema_version(conn)
        if version != SCHEMA_VERSION:
            raise ValueError(
                f"results store {self.path}: " + ("an empty database, not a results store" if version is None else
                f"schema version {version}, older than this code's ({SCHEMA_VERSION}); any command that "
                f"writes to it (e.g. python -m leaderboard.archive results_store={self.path}) upgrades it"))

    def _init_schema(self) -> None:
        def wal(conn: sqlite3.Connection) -> None:
            mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            if str(mode).lower() != "wal":  # e.g. a filesystem without shared memory
                raise ValueError(f"results store {self.path}: cannot enable WAL mode "
                                 f"(journal_mode is {mode!r})")

        def setup(conn: sqlite3.Connection) -> None:
            version = self._schema_version(conn)
            if version == 1:
                conn.execute("DROP INDEX IF EXISTS runs_key")
                conn.execute(f"ALTER TABLE runs ADD COLUMN rule TEXT NOT NULL DEFAULT '{_V1_RULE}'")
            for statement in _SCHEMA.split(";"):
                if statement.strip():
                    conn.execute(statement)
            if version is None:
                conn.execute("INSERT INTO schema_version (version) VALUES (?)",
                             (SCHEMA_VERSION,))
            elif version < SCHEMA_VERSION:
                conn.execute("UPDATE schema_version SET version = ?", (SCHEMA_VERSION,))

        self._retry(wal, write=False)
        self._retry(setup, write=True)

    # -- writing ------------------------------------------------------------------------
    def start_run(self, *, agent: str, variant: str, dataset: str, split: str, rule: str,
                  checkpoint_hash: str | None, code_revision: str | None, seed: int,
                  config: dict) -> int:
        """Record the start of an evaluation run; returns its id.

        Everything needed to reproduce the run (contact rule, checkpoint hash, code revision,
        seed, full config) is stored with it, so a leaderboard number can be traced back.
        """
        for name, value in (("agent", agent), ("variant", variant), ("dataset", dataset),
                            ("split", split)):
            if not isinstance(value, str) or not value:
                raise ValueError(f"start_run: {name} must be a non-empty string, got {value!r}")
        if rule not in RULES:
            raise ValueError(f"start_run: rule must be one of {', '.join(RULES)}, got {rule!r}")
        if int(seed) != seed:
            raise ValueError(f"start_run: seed must be an integer, got {seed!r}")
        config_json = _dumps(config, "start_run config")

        def insert(conn: sqlite3.Connection) -> int:
            cur = conn.execute(
                "INSERT INTO runs (agent, variant, dataset, split, rule, checkpoint_hash, "
                "code_revision, seed, config, started_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (agent, variant, dataset, split, rule, checkpoint_hash, code_revision, int(seed),
                 config_json, _now()))
            return int(cur.lastrowid)

        return self._retry(insert, write=True)

    def add_episodes(self, run_id: int, rows: list[dict]) -> None:
        """Store per-episode results; a row for an existing (run, episode) replaces it.

        Each row is ``{"episode_id": ..., <metric>: value, ..., "annotations": {...}}``
        (``annotations`` optional, any JSON). Replacing lets a resumed evaluation re-write
        episodes it had already done without duplicating them. All rows go in one
        transaction: either all are stored or none.
        """
        prepared = []
        for i, row in enumerate(rows):
            if not isinstance(row, dict) or "episode_id" not in row:
                raise ValueError(f"add_episodes: row {i} has no 'episode_id'")
            metrics = {k: v for k, v in row.items() if k not in ("episode_id", "annotations")}
            annotations = row.get("annotations")
            prepared.append((
                int(run_id), str(row["episode_id"]),
                _dumps(metrics, f"add_episodes row {i} (episode {row['episode_id']!r})"),
                None if annotations is None else _dumps(
                    annotations, f"add_episodes row {i} annotations")))
        if not prepared:
            return

        def insert(conn: sqlite3.Connection) -> None:
            self._require_run(conn, run_id)
            conn.executemany(
                "INSERT OR REPLACE INTO episodes (run_id, episode_id, metrics, annotations) "
                "VALUES (?, ?, ?, ?)", prepared)

        self._retry(insert, write=True)

    def finish_run(self, run_id: int, metrics: dict) -> None:
        """Mark a run finished with its aggregate metrics (finish time recorded). Re-running a
        finished run folder that scores the same keeps the first finish time: it is the same run,
        and the archive shipped from it (leaderboard.archive) must still match it."""
        metrics_json = _dumps(metrics, "finish_run metrics")

        def update(conn: sqlite3.Connection) -> None:
            self._require_run(conn, run_id)
            conn.execute("UPDATE runs SET finished_at = CASE WHEN finished_at IS NOT NULL AND metrics = ? "
                         "THEN finished_at ELSE ? END, metrics = ? WHERE run_id = ?",
                         (metrics_json, _now(), metrics_json, int(run_id)))

        self._retry(update, write=True)

    def import_run(self, record: dict) -> int | None:
        """Insert a finished run exported by :meth:`export_run` from another store, with its
        start and finish times, so "latest" picks the same run in both stores. Returns its new
        id, or None when this store already holds it (the same record: key, checkpoint, times
        and config), so importing a file twice adds nothing. A record the tables could not read
        raises ValueError naming the key.
        """
        check_record(record)
        episodes = [(ep["episode_id"], _dumps(ep["metrics"], f"episode {ep['episode_id']!r}"),
                     None if ep.get("annotations") is None else _dumps(ep["annotations"], "annotations"))
                    for ep in record["episodes"]]
        row = (*(record[c] for c in ("agent", "variant", "dataset", "split", "rule")), record.get("checkpoint_hash"),
               record.get("code_revision"), record["seed"], _dumps(record["config"], "config"), record["started_at"],
               record["finished_at"], _dumps(record["metrics"], "metrics"))

        def insert(conn: sqlite3.Connection) -> int | None:
            if conn.execute("SELECT 1 FROM runs WHERE agent = ? AND variant = ? AND dataset = ? AND split = ? "
                            "AND rule = ? AND checkpoint_hash IS ? AND config = ? AND started_at = ? "
                            "AND finished_at = ?", (*row[:6], row[8], row[9], row[10])).fetchone():
                return None
            cur = conn.execute(
                "INSERT INTO runs (agent, variant, dataset, split, rule, checkpoint_hash, code_revision, seed, "
                "config, started_at, finished_at, metrics) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", row)
            run_id = int(cur.lastrowid)
            conn.executemany("INSERT INTO episodes (run_id, episode_id, metrics, annotations) VALUES (?, ?, ?, ?)",
                             [(run_id, *e) for e in episodes])
            return run_id

        try:
            return self._retry(insert, write=True)
        except sqlite3.IntegrityError as e:   # an episode listed twice
            raise ValueError(f"key 'episodes': {e}") from None

    def _require_run(self, conn: sqlite3.Connection, run_id: int) -> None:
        if conn.execute("SELECT 1 FROM runs WHERE run_id = ?", (int(run_id),)).fetchone() is None:
            raise KeyError(f"results store {self.path}: no run with id {run_id}")

    # -- reading ------------------------------------------------------------------------
    def runs(self, **filters: Any) -> pd.DataFrame:
        """Runs matching ``filters`` (column=value; ``None`` matches NULL), oldest first.

        Columns: run_id, agent, variant, dataset, split, rule, checkpoint_hash, code_revision,
        seed, config (dict), started_at, finished_at, metrics (dict or None), then one
        column per aggregate metric key found in any run.
        """
        unknown = sorted(set(filters) - set(_FILTERABLE))
        if unknown:
            raise ValueError(f"runs: unknown filter(s) {', '.join(unknown)}; "
                             f"allowed: {', '.join(_FILTERABLE)}")
        where, params = [], []
        for key, value in filters.items():
            if value is None:
                where.append(f"{key} IS NULL")
            else:
                where.append(f"{key} = ?")
                params.append(value)
        sql = "SELECT * FROM runs"
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY run_id"

        def read(conn: sqlite3.Connection) -> list[dict]:
            conn.row_factory = sqlite3.Row
            return [dict(r) for r in conn.execute(sql, params)]

        records = self._retry(read, write=False)
        keys: list[str] = []
        for rec in records:
            # parse JSON before pandas sees the column (it would turn None into NaN)
            rec["config"] = json.loads(rec["config"])
            rec["metrics"] = None if rec["metrics"] is None else json.loads(rec["metrics"])
            for k in rec["metrics"] or {}:
                if k not in keys and k not in rec:
                    keys.append(k)
        base = ["run_id", *_RUN_COLUMNS, "config", "started_at", "finished_at", "metrics"]
        df = pd.DataFrame({c: pd.Series([rec[c] for rec in records], dtype=object)
                           for c in base})
        for c in ("run_id", "seed"):
            df[c] = df[c].astype("int64")
        for k in keys:
            df[k] = [math.nan if rec["metrics"] is None else rec["metrics"].get(k, math.nan)
                     for rec in records]
        return df

    def episodes(self, run_id: int) -> pd.DataFrame:
        """Per-episode rows of one run: episode_id, one column per metric, annotations."""
        def read(conn: sqlite3.Connection) -> list[tuple]:
            self._require_run(conn, run_id)
            return conn.execute(
                "SELECT episode_id, metrics, annotations FROM episodes WHERE run_id = ? "
                "ORDER BY rowid", (int(run_id),)).fetchall()

        rows = self._retry(read, write=False)
        records = []
        for episode_id, metrics, notes in rows:
            rec = {"episode_id": episode_id}
            rec.update(json.loads(metrics))
            rec["annotations"] = None if notes is None else json.loads(notes)
            records.append(rec)
        df = pd.DataFrame(records)
        if df.empty:
            df = pd.DataFrame(columns=["episode_id", "annotations"])
        cols = ["episode_id"] + [c for c in df.columns if c not in ("episode_id", "annotations")]
        return df[cols + ["annotations"]]

    def export_run(self, run_id: int) -> dict:
        """A finished run as plain JSON data (its record, config, metrics and episode rows in
        stored order), what :meth:`import_run` takes back."""
        def read(conn: sqlite3.Connection) -> tuple[dict, list[tuple]]:
            conn.row_factory = sqlite3.Row
            self._require_run(conn, run_id)
            run = dict(conn.execute("SELECT * FROM runs WHERE run_id = ?", (int(run_id),)).fetchone())
            rows = conn.execute("SELECT episode_id, metrics, annotations FROM episodes WHERE run_id = ? "
                                "ORDER BY rowid", (int(run_id),)).fetchall()
            return run, [tuple(r) for r in rows]

        run, rows = self._retry(read, write=False)
        if run["finished_at"] is None:
            raise ValueError(f"results store {self.path}: run {run_id} has not finished")
        record = {c: run[c] for c in (*_RUN_COLUMNS, "started_at", "finished_at")}
        record["config"], record["metrics"] = json.loads(run["config"]), json.loads(run["metrics"])
        record["episodes"] = [{"episode_id": e, "metrics": json.loads(m),
                               "annotations": None if a is None else json.loads(a)} for e, m, a in rows]
        return record

    def latest_run(self, agent: str, variant: str, dataset: str, split: str, rule: str, *,
                   finished_only: bool = True) -> int | None:
        """Id of the most recently started run for this key, or ``None``.

        By default only finished runs count, so a crashed or still-running evaluation never
        shadows the last complete one in the tables. The contact rule is part of the key: runs
        under different rules are different tracks, never each other's latest.
        """
        sql = ("SELECT run_id FROM runs WHERE agent = ? AND variant = ? AND dataset = ? "
               "AND split = ? AND rule = ?")
        if finished_only:
            sql += " AND finished_at IS NOT NULL"
        sql += " ORDER BY started_at DESC, run_id DESC LIMIT 1"

        def read(conn: sqlite3.Connection) -> int | None:
            row = conn.execute(sql, (agent, variant, dataset, split, rule)).fetchone()
            return None if row is None else int(row[0])

        return self._retry(read, write=False)
