"""`python -m leaderboard.archive action=load|export [dataset=NAME] [file=PATH]`

The released agents' evaluation runs travel with the suite as text (one JSON line per run: its
record, config, aggregate metrics and every episode's row), in
``leaderboard/released_runs/DATASET.jsonl``. Loading them into a results store lets
``leaderboard.tables`` rank a new agent against ours, with paired intervals over the same
episodes, without hours of re-evaluating ours; it also keeps the evaluations that a session
measured when the machine that ran them is gone. Config: core/conf/archive.yaml.

Runs keep their start and finish times, so the tables pick the same runs from an imported store
as from the one exported; loading twice adds nothing. Export keeps, of each model (agent,
variant, split, rule, checkpoint, training, dataset format), the latest finished run over the
whole split, the only one any table can show; runs of an older dataset format stay as its record.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

from core.io import read_json_lines
from core.rules import RULES
from leaderboard.tables import limited, trained_text
from scenes.fileio import atomic_write
from suite.store import ResultsStore, check_record

#: The runs shipped with the suite, one file per dataset.
RELEASED_DIR = Path(__file__).resolve().parent / "released_runs"
#: What an archive file holds.
ARCHIVE_LINES = "one JSON object per line, as action=export writes them"


def archive_path(cfg: Any) -> Path:
    return Path(str(cfg.file)) if cfg.file is not None else RELEASED_DIR / f"{cfg.dataset.name}.jsonl"


def export_runs(store: ResultsStore, dataset: str) -> list[dict]:
    """The records of the dataset's runs that a table can show, in a fixed order."""
    keep: dict[tuple, tuple[str, int]] = {}
    for rule in RULES:
        df = store.runs(dataset=dataset, rule=rule)
        for run_id, agent, variant, split, ck, config, started, finished in zip(
                df["run_id"], df["agent"], df["variant"], df["split"], df["checkpoint_hash"], df["config"],
                df["started_at"], df["finished_at"]):
            if finished is None or limited(config):
                continue
            key = (rule, split, agent, variant, ck, trained_text(config),
                   config.get("dataset_format") if isinstance(config, dict) else None)
            keep[key] = max(keep.get(key, ("", -1)), (str(started), int(run_id)))
    # in start order, so that loading into an empty store gives the runs their ids in that order too
    return [store.export_run(run_id) for _, run_id in sorted(keep.values())]


def write_archive(records: list[dict], path: Path) -> None:
    text = "".join(json.dumps(r, sort_keys=True, separators=(",", ":")) + "\n" for r in records)
    atomic_write(path, text.encode("utf-8"))


def check_archive(path: Path) -> None:
    """A file to load must be there. The shipped file of a dataset may not exist yet (its runs are
    shipped once the released agents are evaluated): say so, rather than "no such file"."""
    if path.is_file():
        return
    if path.is_dir():
        raise ValueError(f"file={path}: a folder; expected an archive file (.jsonl)")
    shipped = ", ".join(sorted(p.stem for p in RELEASED_DIR.glob("*.jsonl"))) or "none yet"
    if path.parent == RELEASED_DIR:
        raise ValueError(f"no released runs are shipped for dataset {path.stem} yet (no {path}; datasets "
                         f"shipped: {shipped}); load a file exported with action=export by passing file=PATH")
    raise ValueError(f"file={path}: no such archive (shipped with the suite: {shipped})")


def missing_from(path: Path, store: ResultsStore) -> int:
    """How many runs of an existing archive file the store does not hold. Exporting replaces the
    file, so a store that never loaded it (a new machine) would silently drop what it ships."""
    if not path.is_file():
        return 0
    df = store.runs()
    held = set(zip(df["agent"], df["variant"], df["split"], df["rule"], map(str, df["started_at"])))
    lines = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
    return sum((r.get("agent"), r.get("variant"), r.get("split"), r.get("rule"), str(r.get("started_at")))
               not in held for r in lines)


def read_archive(path: Path) -> list[dict]:
    """Every run of the file, each line checked: a bad line is one error naming the file, the
    line and the key; a file without runs (empty, or not UTF-8 text) one naming the file."""
    check_archive(path)
    records = read_json_lines(path, ARCHIVE_LINES, _record_problem)
    if not records:
        raise ValueError(f"{path}: holds no runs; expected {ARCHIVE_LINES}")
    return records


def _record_problem(record: dict[str, Any]) -> str | None:
    try:
        check_record(record)
    except ValueError as e:
        return str(e)
    return None


def import_runs(records: list[dict], store: ResultsStore) -> tuple[int, int]:
    """Import the runs; (runs added, runs the store already held)."""
    added = sum(store.import_run(record) is not None for record in records)
    return added, len(records) - added


def load_archive(path: Path, store: ResultsStore) -> tuple[int, int]:
    """Import every run of the file; (runs added, runs the store already held). Every line is
    checked before the first is imported (:func:`read_archive`), so a bad line leaves the store
    as it was."""
    return import_runs(read_archive(path), store)


def main() -> None:
    from core.config import check_args, hydra_main, one_of

    @hydra_main("archive")
    def _main(cfg: Any) -> None:
        check_args(cfg, {"action": one_of("load", "export")})
        path = archive_path(cfg)
        try:
            if cfg.action == "export" and not Path(str(cfg.results_store)).is_file():
                raise ValueError(f"results_store={cfg.results_store}: no such results store to export")
            if cfg.action == "load":
                records = read_archive(path)   # every line checked before the store is created
            store = ResultsStore(Path(str(cfg.results_store)), read_only=cfg.action == "export")
            if cfg.action == "export":
                lacking = missing_from(path, store)
                if lacking:
                    raise ValueError(f"{path} holds {lacking} runs that results_store={store.path} lacks, and "
                                     f"exporting would drop them; load it first (python -m leaderboard.archive), "
                                     f"then export, or pass file=PATH to write elsewhere")
                records = export_runs(store, str(cfg.dataset.name))
                if not records:   # never replace a file with nothing
                    raise ValueError(f"results_store={store.path}: no finished whole-split run of "
                                     f"{cfg.dataset.name}; nothing written to {path}")
                write_archive(records, path)
                print(f"wrote {len(records)} runs of {cfg.dataset.name} to {path}")
            else:
                added, held = import_runs(records, store)
                print(f"loaded {added} runs from {path} into {store.path} ({held} already there)")
        except (ValueError, OSError, sqlite3.Error) as e:
            raise SystemExit(f"error: {e}") from None

    _main()


if __name__ == "__main__":
    main()
