"""Leaderboard tables, breakdowns, plots and bootstrap intervals on small synthetic stores."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sqlite3
import sys
from contextlib import closing
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from core.config import compose_config
from leaderboard import tables
from leaderboard.bootstrap import merge_paths, path_labels, bootstrap_mean, paired_difference
from suite.build import FORMAT
from suite.metrics import aggregate
from suite.store import ResultsStore

from cli_output import one_line

DATASET = "r2r_tiny"


def _rows(agent: str, split: str, n: int, seed: int) -> list[dict]:
    """Fake per-episode rows: the oracle always succeeds, others succeed on some episodes."""
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n):
        attr = i % 3 == 0
        if agent == "oracle":
            sr = 1.0
        elif agent == "handcrafted":
            sr = float(not attr and i % 2 == 0)   # only unambiguous, even episodes
        else:
            sr = 0.0
        d0 = 4.0 + 2.0 * i                      # spreads over the length bins
        tl = float(rng.uniform(1, 12))
        rows.append({"episode_id": str(i + 1), "TL": tl, "NE": float(rng.uniform(0, 10)),
                     "OS": max(sr, float(rng.random() < 0.3)), "SR": sr,
                     "SPL": sr * d0 / max(d0, tl), "nDTW": float(rng.random()),
                     "SDTW": 0.0, "steps": float(rng.integers(1, 100)), "collisions": 0.0,
                     "failed": None, "scene_id": f"house_{200 + i % 2:04d}",
                     "attribute_needed": attr, "geodesic_distance": d0})
    return rows


def _add_run(store: ResultsStore, agent: str, split: str, *, variant: str = "default", n: int = 12,
             seed: int = 0, finish: bool = True, episodes_limit: int | None = None,
             extra: dict | None = None, rule: str = "sliding", versions: dict | None = None,
             trained: dict | None = None, checkpoint_hash: str | None = None,
             dataset_format: int | None = FORMAT, max_steps: int | None = 500) -> int:
    run = store.start_run(agent=agent, variant=variant, dataset=DATASET, split=split, rule=rule,
                          checkpoint_hash=checkpoint_hash, code_revision=None, seed=seed,
                          config={"agent": agent, "episodes": episodes_limit, "versions": versions,
                                  "trained": trained, "dataset_format": dataset_format,
                                  **({"env": {"max_steps": max_steps}} if max_steps else {})})
    rows = _rows(agent, split, n, seed)
    for r in rows:
        r.update(extra or {})
    store.add_episodes(run, rows)
    if finish:
        m = aggregate(rows)
        for k in extra or {}:
            m[k] = float(np.mean([r[k] for r in rows]))
        store.finish_run(run, m)
    return run


@pytest.fixture()
def store(tmp_path: Path) -> ResultsStore:
    """Non-learning agents only, on both validation splits."""
    s = ResultsStore(tmp_path / "results.sqlite")
    for i, agent in enumerate(("random", "handcrafted", "oracle")):
        for split in ("val_seen", "val_unseen"):
            _add_run(s, agent, split, seed=i)
    return s


def _cfg(store: ResultsStore, tmp_path: Path, *over: str):
    return compose_config("tables", [f"dataset={DATASET}", f"data_dir={tmp_path / 'nodata'}",
                                     f"results_store={store.path}", *over])


def _md_row(text: str, section: str, label: str) -> list[str]:
    """Cells of the markdown row starting with ``label`` inside section ``## section...``."""
    part = text.split(f"## {section}", 1)[1].split("\n## ", 1)[0]
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if cells and cells[0] == label:
            return cells
    raise AssertionError(f"no row {label!r} in section {section!r}")


def test_each_contact_rule_is_its_own_track(store, tmp_path):
    """A no-sliding run never shows in the sliding track's tables (nor the other way round),
    and the paper's rows, measured under VLN-CE's sliding rule, only in the sliding track."""
    cma = _add_run(store, "cma", "val_unseen", rule="no_sliding", seed=5, versions={"python": "3.11.7", "mujoco": "4.1.0"})
    sliding = tables.run(_cfg(store, tmp_path))
    physical = tables.run(_cfg(store, tmp_path, "rule=no_sliding"))
    assert "sliding track (R2R-CE rule" in sliding.splitlines()[0]
    assert "no-sliding track" in physical.splitlines()[0]
    assert _md_row(sliding, "Table 1", "CMA")[6:] == [""] * 5
    eps = ResultsStore(store.path).episodes(cma)
    assert _md_row(physical, "Table 1", "CMA")[9].strip("*").startswith(f"{100 * eps['SR'].mean():.1f}")
    with pytest.raises(AssertionError, match="no row 'Random'"):      # random ran under sliding only
        _md_row(physical, "Table 1", "Random")
    assert "paper: WS-MGMap" in sliding and "paper:" not in physical
    # the footer says which package versions produced the numbers shown
    assert physical.rstrip().splitlines()[-1] == "Package versions of these runs: mujoco 4.1.0, python 3.11.7 (1 run)"
    assert sliding.rstrip().splitlines()[-1] == "Package versions of these runs: not recorded (older runs) (6 runs)"
    with pytest.raises(SystemExit, match="rule must be one of sliding, no_sliding"):
        try:
            tables.run(_cfg(store, tmp_path, "rule=slide"))
        except ValueError as e:
            raise SystemExit(str(e))


def test_markdown_table1_ours_paper_missing_and_bold(store, tmp_path):
    text = tables.run(_cfg(store, tmp_path))
    hand = _md_row(text, "Table 1", "Hand-crafted")
    rand = _md_row(text, "Table 1", "Random")
    oracle = _md_row(text, "Table 1", "Oracle (privileged)")
    # missing learned runs: a row with empty cells, not an error
    assert _md_row(text, "Table 1", "Seq2Seq")[1:] == [""] * 10
    assert _md_row(text, "Table 1", "WS-MGMap")[1:] == [""] * 10
    # SR (column 4 of val-seen): hand-crafted beats random and is bold; the oracle (100) is
    # privileged and never bold
    eps = ResultsStore(store.path).episodes(store.latest_run("handcrafted", "default", DATASET,
                                                             "val_seen", "sliding"))
    sr = 100 * eps["SR"].mean()
    assert hand[4].startswith(f"**{sr:.1f}**")
    assert not rand[4].startswith("**") and not oracle[4].startswith("**")
    assert oracle[4].startswith("100.0")
    # the interval is the seeded bootstrap over the run's episodes
    iv = bootstrap_mean(eps["SR"].to_numpy(), resamples=1000, seed=0)
    assert hand[4] == f"**{sr:.1f}** ±{100 * (iv.hi - iv.lo) / 2:.1f}"
    # lower is better for TL: the smaller mean TL of the two competitors is bold
    tl = {a: ResultsStore(store.path).runs(agent=a, split="val_seen")["TL"].iloc[-1]
          for a in ("random", "handcrafted")}
    best = min(tl, key=tl.get)
    assert {"random": rand, "handcrafted": hand}[best][1].startswith("**")
    assert not {"random": hand, "handcrafted": rand}[best][1].startswith("**")
    # paper rows are labelled and carry the paper's numbers, never bold, no interval
    ws = _md_row(text, "Table 1", "paper: WS-MGMap")
    assert ws[1:] == ["10.12", "5.65", "51.7", "46.9", "43.4", "10.00", "6.28", "47.6", "38.9",
                      "34.3"]
    assert _md_row(text, "Table 1", "paper: Seq2Seq")[9] == "25.0"
    # ours come before the reference block
    part = text.split("## Table 1", 1)[1].split("\n## ", 1)[0]
    assert part.index("| Oracle") < part.index("| paper: Seq2Seq")


def test_all_formats_render_and_are_reproducible(store, tmp_path):
    outs = {}
    for fmt in tables.FORMATS:
        a = tables.run(_cfg(store, tmp_path, f"format={fmt}"))
        b = tables.run(_cfg(store, tmp_path, f"format={fmt}"))
        assert a == b, fmt
        assert "paper: WS-MGMap" in a and "Hand-crafted" in a
        outs[fmt] = a
    assert outs["html"].startswith("<!DOCTYPE html>")
    assert outs["html"].count("data:image/png;base64,") == 3
    csv_lines = outs["csv"].splitlines()
    assert csv_lines[0] == "table,rule,source,row,group,metric,value,ci_lo,ci_hi,run_id,best"
    seq = [l for l in csv_lines if l.startswith("table1,sliding,ours,Seq2Seq,")]
    assert len(seq) == 10 and all(",,,,," in l for l in seq)  # empty value/ci/run_id
    assert any(l.startswith("table1,sliding,paper,paper: WS-MGMap,Val-Unseen,SR,38.9") for l in csv_lines)


def test_plots_written_and_byte_identical(store, tmp_path):
    for d in ("p1", "p2"):
        tables.run(_cfg(store, tmp_path, f"plots_dir={tmp_path / d}",
                        f"out={tmp_path / d / 'tables.md'}"))
    names = sorted(p.name for p in (tmp_path / "p1").glob("*.png"))
    assert names == ["ambiguity.png", "houses.png", "path_length.png"]
    for n in names:
        data = (tmp_path / "p1" / n).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert data == (tmp_path / "p2" / n).read_bytes()
    md = (tmp_path / "p1" / "tables.md").read_text()
    assert "![ambiguity.png](ambiguity.png)" in md


def _tex_columns(line: str) -> int:
    """Columns a tabular row spans (\\multicolumn{n} counts n; escaped \\& is not a separator)."""
    body = line.rstrip()
    assert body.endswith(r"\\"), line
    cells = re.split(r"(?<!\\)&", body[:-2])
    total = 0
    for c in cells:
        m = re.match(r"\s*\\multicolumn\{(\d+)\}", c)
        total += int(m.group(1)) if m else 1
    return total


def test_latex_booktabs_structure(store, tmp_path):
    tex = tables.run(_cfg(store, tmp_path, "format=latex"))
    blocks = re.findall(r"\\begin\{tabular\}\{([a-z]+)\}\n(.*?)\\end\{tabular\}", tex, re.DOTALL)
    assert len(blocks) == len(tables.TABLE_KEYS)
    specs = [s for s, _ in blocks]
    assert specs[0] == "lccccclccccc"          # Table 1 as in the paper
    assert specs[1] == "llccccc"               # leaderboard table
    assert specs[2] == "clccccc"               # map-type ablation
    assert specs[3] == "cclccccc"              # auxiliary task x GT type
    for spec, body in blocks:
        lines = body.strip().splitlines()
        assert lines[0] == r"\toprule" and lines[-1] == r"\bottomrule"
        assert r"\midrule" in lines
        rows = [l for l in lines if l.rstrip().endswith(r"\\")]
        assert rows and all(_tex_columns(l) == len(spec) for l in rows), spec
        for l in lines:
            for a, b in re.findall(r"\\cmidrule\(r\)\{(\d+)-(\d+)\}", l):
                assert 1 <= int(a) <= int(b) <= len(spec)
    assert r"\textbf{" in tex and r"paper: WS-MGMap" in tex and r"$\pm$" in tex
    assert tex.count(r"\begin{tabular}") == tex.count(r"\end{tabular}")
    if shutil.which("pdflatex"):  # compile for real where a TeX installation exists
        doc = tmp_path / "t.tex"
        doc.write_text("\\documentclass{article}\\usepackage{booktabs,amssymb}"
                       "\\usepackage[T1]{fontenc}\\begin{document}\n" + tex.replace("±", "")
                       + "\n\\end{document}\n")
        r = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", doc.name],
                           cwd=tmp_path, check=False, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout[-2000:]


def test_missing_store_gives_empty_cells_and_creates_nothing(tmp_path):
    path = tmp_path / "absent.sqlite"
    cfg = compose_config("tables", [f"dataset={DATASET}", f"results_store={path}",
                                    f"data_dir={tmp_path}", "format=md"])
    text = tables.run(cfg)
    assert not path.exists()
    assert _md_row(text, "Table 1", "WS-MGMap")[1:] == [""] * 10
    assert _md_row(text, "Table 1", "paper: CMA")[4] == "37.0"
    for fmt in ("latex", "csv", "html"):
        assert tables.run(compose_config("tables", [f"dataset={DATASET}", f"results_store={path}",
                                                    f"data_dir={tmp_path}", f"format={fmt}"]))
    path.write_bytes(b"")   # an empty file too: opening it as a store would write a schema into it
    assert _md_row(tables.run(cfg), "Table 1", "WS-MGMap")[1:] == [""] * 10
    assert path.stat().st_size == 0 and [p.name for p in tmp_path.iterdir()] == [path.name]


def test_latest_finished_full_split_run_is_used(store, tmp_path):
    cfg = _cfg(store, tmp_path, "tables=table1")
    before = _md_row(tables.run(cfg), "Table 1", "Random")
    _add_run(store, "random", "val_seen", seed=5, finish=False)             # crashed run
    assert "Left out:" not in tables.run(cfg)
    _add_run(store, "random", "val_seen", seed=6, episodes_limit=2, n=2)    # smoke test
    text = tables.run(cfg)
    assert _md_row(text, "Table 1", "Random") == before
    # said under the tables, with the switch that shows it
    assert "Left out: 1 finished run on part of a split (episodes=N); full_split_only=false shows it." in text
    assert "% Left out: 1 finished run" in tables.run(_cfg(store, tmp_path, "tables=table1", "format=latex"))
    shown = tables.run(_cfg(store, tmp_path, "tables=table1", "full_split_only=false"))
    assert _md_row(shown, "Table 1", "Random") != before and "Left out:" not in shown
    _add_run(store, "random", "val_seen", seed=7)                            # a newer full run
    after = _md_row(tables.run(cfg), "Table 1", "Random")
    assert after[1] != before[1] and after[6:] == before[6:]
    # a newer run on another dataset format (or one from before formats were recorded) ran on
    # other houses or episodes: not comparable, never shown
    for old_format in (FORMAT - 1, None):
        _add_run(store, "random", "val_seen", seed=8, dataset_format=old_format)
        assert _md_row(tables.run(cfg), "Table 1", "Random") == after


def test_ablation_rows_keyed_by_variant(store, tmp_path):
    _add_run(store, "wsmgmap", "val_unseen", variant="aux=hard", seed=1)
    _add_run(store, "wsmgmap", "val_unseen", variant="default", seed=2)
    _add_run(store, "wsmgmap", "val_unseen", variant="map=none", seed=3)
    text = tables.run(_cfg(store, tmp_path))
    hard = _md_row(text, "Ablation: auxiliary task", "✓")  # first ✓ row is Hard
    assert hard[1] == "Hard" and hard[2] != ""
    assert _md_row(text, "Ablation: auxiliary task", "✗")[2:] == [""] * 5
    tl_default = store.runs(agent="wsmgmap", variant="default")["TL"].iloc[-1]
    # the full-model row (aux=soft) falls back to the default run
    soft = [l for l in text.split("## Ablation: auxiliary task", 1)[1].split("\n## ")[0]
            .splitlines() if l.startswith("| ✓ | Soft |")]
    assert soft and soft[0].split(" | ")[2].strip("*").startswith(f"{tl_default:.2f}")
    assert _md_row(text, "Ablation: map type", "No Map")[1] != ""
    # ablation variants stay out of Table 1; the default WS-MGMap run fills its row
    part = text.split("## Table 1", 1)[1].split("\n## ", 1)[0]
    assert "aux=hard" not in part and "map=none" not in part
    ws = _md_row(text, "Table 1", "WS-MGMap")
    assert ws[1:6] == [""] * 5 and ws[6] != ""


def test_teacher_forcing_only_study_rows(store, tmp_path):
    _add_run(store, "wsmgmap", "val_unseen", variant="aux=none,dagger=false", seed=4,
             extra={"loc_iou": 0.1, "waypoint_in_path": 0.3})
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", seed=5)
    text = tables.run(_cfg(store, tmp_path))
    aux = text.split("## Ablation: auxiliary task", 1)[1].split("\n## ")[0]
    assert _md_row(text, "Ablation: auxiliary task", "✗")[2:] == [""] * 5          # released-schedule row
    none_tf = [l for l in aux.splitlines() if l.startswith("| ✗ | - (TF only) |")]
    soft_tf = [l for l in aux.splitlines() if l.startswith("| ✓ | Soft (TF only) |")]
    tl = store.runs(agent="wsmgmap", variant="dagger=false")["TL"].iloc[-1]
    assert none_tf and none_tf[0].split(" | ")[2] != ""
    assert soft_tf and soft_tf[0].split(" | ")[2].startswith(f"{tl:.2f}") and "**" not in soft_tf[0]
    assert "(TF only)" not in text.split("## Ablation: map type", 1)[1].split("\n## ")[0]  # no map=... runs
    assert "dagger=false" not in text.split("## Table 1", 1)[1].split("\n## ", 1)[0]
    loc = _md_row(text, "Instruction-relevant", "w/o auxiliary task (TF only)")
    assert loc[1].startswith("10.0")


def _run_sr(store: ResultsStore, agent: str, variant: str, srs: list[float]) -> None:
    run = store.start_run(agent=agent, variant=variant, dataset=DATASET, split="val_unseen", rule="sliding",
                          checkpoint_hash=None, code_revision=None, seed=0,
                          config={"agent": agent, "dataset_format": FORMAT})
    rows = _rows(agent, "val_unseen", len(srs), 0)
    for r, sr in zip(rows, srs):
        r["SR"] = sr
    store.add_episodes(run, rows)
    store.finish_run(run, aggregate(rows))


def test_orderings_are_paired_differences_with_a_verdict(tmp_path):
    store = ResultsStore(tmp_path / "o.sqlite")
    _run_sr(store, "seq2seq", "default", [1.0] * 12)
    _run_sr(store, "cma", "default", [0.0] * 12)
    _run_sr(store, "random", "default", [0.0] * 12)
    _run_sr(store, "wsmgmap", "default", [1.0] * 6 + [0.0] * 6)
    _run_sr(store, "wsmgmap", "dagger=false", [1.0, 0.0] * 6)
    _run_sr(store, "wsmgmap", "aux=hard,dagger=false", [0.0, 1.0] * 6)
    text = tables.run(_cfg(store, tmp_path, "tables=orderings", "ci=interval"))
    row = _md_row(text, "The paper's orderings", "CMA < WS-MGMap")
    assert row[1:3] == ["released", "yes"] and row[3] == "6.9" and row[4].startswith("50.0 [") and row[6] == "12"
    assert row[5] == ""   # one seed each: no seed means
    assert _md_row(text, "The paper's orderings", "Seq2Seq < CMA")[2] == "reversed"
    assert _md_row(text, "The paper's orderings", "CMA < LAW")[2] == "not run"
    # the floor: each learned agent against the non-learning agents
    assert _md_row(text, "The paper's orderings", "Random < Seq2Seq")[2] == "yes"
    assert _md_row(text, "The paper's orderings", "Random < CMA")[2] == "not resolved (equal)"
    assert _md_row(text, "The paper's orderings", "Hand-crafted < CMA")[2] == "not run"
    # the TF-only study: aux=hard,dagger=false vs dagger=false, same SR on different episodes
    part = text.split("## The paper's orderings", 1)[1]
    tf = [l for l in part.splitlines() if l.startswith("| aux=hard < aux=soft | TF only |")]
    assert tf and "not resolved (equal)" in tf[0] and "0.0 [" in tf[0]
    assert "| aux=none < aux=hard | TF only |" not in part   # aux=none,dagger=false was not run

    # a resolved difference no larger than an agent's spread between training seeds is no result:
    # CMA's second seed scores 75% (seed 0: 0%), so WS-MGMap's +50 over its seed 0 is within it,
    # and Seq2Seq's lead of 100 is not
    _run_sr(store, "cma", "seed=1", [1.0] * 9 + [0.0] * 3)
    text = tables.run(_cfg(store, tmp_path, "tables=[orderings,seeds]", "ci=interval"))
    assert _md_row(text, "The paper's orderings", "CMA < WS-MGMap")[2] == \
        "within seed spread (higher; CMA's seeds differ by 75.0)"
    assert _md_row(text, "The paper's orderings", "Seq2Seq < CMA")[2] == "reversed"
    assert _md_row(text, "The paper's orderings", "Random < CMA")[2] == "not resolved (equal)"
    assert _md_row(text, "Training seeds", "CMA")[1] == "0: 0.0, 1: 75.0"
    assert _md_row(text, "The paper's orderings", "CMA < WS-MGMap")[5] == ""   # WS-MGMap: one seed
    # two seeds each: per episode, CMA (0 + [1]*9+[0]*3) / 2 against WS-MGMap ([1]*6+[0]*6 + 1) / 2
    _run_sr(store, "wsmgmap", "seed=1", [1.0] * 12)
    text = tables.run(_cfg(store, tmp_path, "tables=[orderings,seeds]", "ci=interval"))
    assert _md_row(text, "The paper's orderings", "CMA < WS-MGMap")[5].startswith("37.5 [")
    assert _md_row(text, "The paper's orderings", "Seq2Seq < CMA")[5] == ""   # Seq2Seq: one seed


def test_localisation_metrics_when_present(store, tmp_path):
    _add_run(store, "wsmgmap", "val_unseen", extra={"loc_iou": 0.25, "waypoint_in_path": 0.5})
    text = tables.run(_cfg(store, tmp_path, "tables=localisation"))
    row = _md_row(text, "Instruction-relevant", "WS-MGMap")
    assert row[1].startswith("**25.0**") and row[2].startswith("**50.0**")  # lone value: best
    assert _md_row(text, "Instruction-relevant", "w/o auxiliary task")[1:] == ["", ""]
    assert _md_row(text, "Instruction-relevant", "paper: WS-MGMap")[1:] == ["36.7", "61.2"]


def test_breakdowns(store, tmp_path):
    text = tables.run(_cfg(store, tmp_path, "tables=[ambiguity,path_length,houses]", "ci=none"))
    rows = _rows("handcrafted", "val_seen", 12, 1)
    attr = [r["SR"] for r in rows if r["attribute_needed"]]
    plain = [r["SR"] for r in rows if not r["attribute_needed"]]
    amb = text.split("## SR by instruction ambiguity", 1)[1].split("\n## ", 1)[0]
    line = next(l for l in amb.splitlines() if l.startswith("| Hand-crafted | val_seen |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2:] == [f"{100 * np.mean(attr):.1f}", str(len(attr)),
                         f"{100 * np.mean(plain):.1f}", str(len(plain))]
    # path length: d0 = 4, 6, ..., 26 -> <5: 4 | 5-10: 6 8 | 10-15: 10 12 14 | 15-20: 16 18 | 20+
    pl = text.split("## SR and SPL by path length", 1)[1].split("\n## ", 1)[0]
    line = next(l for l in pl.splitlines() if l.startswith("| Oracle (privileged) | val_unseen |"))
    counts = [c.strip() for c in line.strip("|").split("|")][4::3]
    assert counts == ["1", "2", "3", "2", "4"]
    houses = text.split("## Per-house results", 1)[1]
    assert "| Random | val_unseen | house_0200 |" in houses
    assert "| Random | val_unseen | house_0201 |" in houses


def test_bootstrap_interval():
    x = np.r_[np.ones(30), np.zeros(70)]
    a = bootstrap_mean(x, resamples=1000, seed=0)
    assert a == bootstrap_mean(x, resamples=1000, seed=0)
    assert a.mean == pytest.approx(0.3) and a.lo < 0.3 < a.hi
    assert 0.15 < a.lo and a.hi < 0.45 and a.n == 100
    wide = bootstrap_mean(x[::10], resamples=1000, seed=0)
    assert wide.hi - wide.lo > a.hi - a.lo
    inf = bootstrap_mean([1.0, np.inf], seed=0)
    assert inf.mean == np.inf and inf.lo is None
    assert bootstrap_mean([], seed=0).n == 0


def test_an_interval_resamples_paths_whose_instructions_go_together():
    """Three instructions of one path that succeed or fail together are one observation, not
    three: resampling paths widens the interval; one path per episode is the plain bootstrap."""
    rng = np.random.default_rng(2)
    per_path = (rng.random(40) < 0.3).astype(float)
    x = np.repeat(per_path, 3)
    paths = np.repeat(np.arange(40), 3).tolist()
    episodes, clustered = bootstrap_mean(x, seed=0), bootstrap_mean(x, groups=paths, seed=0)
    assert clustered.mean == episodes.mean and clustered.n == episodes.n == 120
    assert clustered.hi - clustered.lo > 1.4 * (episodes.hi - episodes.lo)
    assert bootstrap_mean(x, groups=list(range(120)), seed=0) == episodes
    ids = [f"ep{i:03d}" for i in range(120)]
    a, b = dict(zip(ids, np.zeros(120))), dict(zip(ids, x))
    by_path = paired_difference(a, b, groups=dict(zip(ids, paths)), seed=0)
    assert (by_path.lo, by_path.hi) == (clustered.lo, clustered.hi)
    with pytest.raises(ValueError, match="2 group labels for 120 values"):
        bootstrap_mean(x, groups=[0, 1])
    # no path recorded (None, NaN, pandas' NA, the -1 of a file without ids): the episode alone
    assert path_labels(["a", "b", "c", "d", "e"], [None, float("nan"), pd.NA, -1, 4.0]) == \
        [("episode", "a"), ("episode", "b"), ("episode", "c"), ("episode", "d"), ("path", 4)]
    # a pair takes the paths from whichever run recorded them, and refuses two different ones
    old, new = dict(zip(ids, path_labels(ids, None))), dict(zip(ids, path_labels(ids, paths)))
    assert merge_paths(old, new) == merge_paths(new, old) == new
    with pytest.raises(ValueError, match="is on path 0 in one run and 1 in the other"):
        merge_paths({"ep000": ("path", 0)}, {"ep000": ("path", 1)})


def test_tables_resample_the_paths_their_runs_record(store, tmp_path):
    """A run that recorded each episode's path gets the path bootstrap's wider interval, both
    for its own SR and for a paired ordering; a run from before paths were recorded, the
    episode bootstrap."""
    def add(agent: str, paths: bool) -> None:
        run = store.start_run(agent=agent, variant="default", dataset=DATASET, split="val_unseen",
                              rule="sliding", checkpoint_hash=None, code_revision=None, seed=0,
                              config={"agent": agent, "episodes": None, "dataset_format": FORMAT})
        success = np.repeat((np.random.default_rng(3).random(30) < 0.4).astype(float), 3)
        rows = [{"episode_id": str(i), "SR": s, "OS": s, "SPL": s, "NE": 1.0, "TL": 1.0,
                 **({"trajectory_id": i // 3} if paths else {})} for i, s in enumerate(success)]
        store.add_episodes(run, rows)
        store.finish_run(run, aggregate(rows))

    add("cma", paths=True)
    add("law", paths=False)
    text = tables.run(_cfg(store, tmp_path, "tables=[table1,orderings]", "ci=interval"))
    width = lambda cell: float(cell.split("[")[1].split(",")[1].rstrip("]")) - float(cell.split("[")[1].split(",")[0])
    cma, law = _md_row(text, "Table 1", "CMA")[9], _md_row(text, "Table 1", "LAW")[9]
    assert cma.split(" ")[0].strip("*") == law.split(" ")[0].strip("*")   # the same successes
    assert width(cma) > 1.4 * width(law)
    assert "interval over paths" in text


def test_a_paired_ordering_resamples_the_paths_either_run_recorded(store, tmp_path):
    """The same two runs' outcomes recorded without paths, with paths in one run only, and in
    both: the pair resamples paths as soon as one run says what they are."""
    def add(agent: str, paths: bool, flip: int) -> None:
        run = store.start_run(agent=agent, variant="default", dataset=DATASET, split="val_unseen",
                              rule="sliding", checkpoint_hash=None, code_revision=None, seed=0,
                              config={"agent": agent, "episodes": None, "dataset_format": FORMAT})
        success = np.repeat((np.random.default_rng(flip).random(30) < 0.4).astype(float), 3)
        rows = [{"episode_id": str(i), "SR": s, "OS": s, "SPL": s, "NE": 1.0, "TL": 1.0,
                 **({"trajectory_id": i // 3} if paths else {})} for i, s in enumerate(success)]
        store.add_episodes(run, rows)
        store.finish_run(run, aggregate(rows))

    width = lambda cell: float(cell.split("[")[1].split(",")[1].rstrip("]")) - float(cell.split("[")[1].split(",")[0])
    cells = []
    for cma_paths, law_paths in ((False, False), (True, False), (False, True), (True, True)):
        add("cma", cma_paths, flip=4)
        add("law", law_paths, flip=5)
        text = tables.run(_cfg(store, tmp_path, "tables=[orderings]", "ci=interval"))
        cells.append(_md_row(text, "The paper's orderings", "CMA < LAW")[4])
    episodes, first, second, both = cells
    assert first == second == both and episodes.split(" ")[0] == both.split(" ")[0]
    assert width(both) > 1.3 * width(episodes)


def test_paired_difference_is_over_shared_episodes_and_independent_of_their_order():
    rng = np.random.default_rng(1)
    ids = [f"ep{i:03d}" for i in range(200)]
    base = rng.random(200) < 0.3
    better = base | (rng.random(200) < 0.15)         # the same episodes, plus some
    a = dict(zip(ids, base.astype(float)))
    b = dict(zip(ids, better.astype(float)))
    b["only_here"] = 1.0                              # not shared: not counted
    iv = paired_difference(a, b, resamples=1000, seed=0)
    assert iv.n == 200 and iv.mean == pytest.approx(float((better.astype(float) - base).mean()))
    assert iv.lo > 0                                  # pairing resolves what two marginal intervals would not
    shuffled = dict(reversed(list(b.items())))
    assert paired_difference(dict(reversed(list(a.items()))), shuffled, resamples=1000, seed=0) == iv


def test_cli_subprocess_csv_and_bad_format(store, tmp_path):
    base = [sys.executable, "-m", "leaderboard.tables", f"dataset={DATASET}",
            f"results_store={store.path}", f"data_dir={tmp_path}"]
    cwd = Path(tables.__file__).resolve().parents[1]
    r = subprocess.run(base + ["format=csv", "tables=table1"], check=False, capture_output=True, text=True,
                       cwd=cwd, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("table,rule,source,row,group,metric")
    r = subprocess.run(base + ["format=docx"], check=False, capture_output=True, text=True, cwd=cwd,
                       timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == "error: format='docx': expected one of md, latex, csv, html"


def _files(root: Path) -> dict[str, tuple[int, int]]:
    """Every file under root with its size and modification time: what a read-only command leaves alone."""
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*") if p.is_file()}


_STORE_HINT = "a results store is filled by python -m suite.run agent=NAME split=SPLIT results_store={0}, or by " \
              "python -m leaderboard.archive results_store={0} (the released runs)"


@pytest.mark.parametrize("args, line", [
    (["results_store=absent.sqlite"], "error: results_store=absent.sqlite: no such file; "
                                      + _STORE_HINT.format("absent.sqlite")),
    (["results_store=empty.sqlite"], "error: results_store=empty.sqlite: an empty file; "
                                     + _STORE_HINT.format("empty.sqlite")),
    (["results_store=other.sqlite"], "error: results store other.sqlite: SQLite file without a schema_version "
                                     "table (tables: customers); not a results store"),
    (["length_key=nope"], "error: length_key='nope': expected one of geodesic_distance, path_length"),
    (["breakdown_splits=[nope]"], "error: breakdown_splits=['nope']: expected a list of splits among train, "
                                  "val_seen, val_unseen, test, train_aug, rxr_val_unseen"),
    (["length_bins=abc"], "error: length_bins='abc': expected a list of increasing numbers (inner bin edges in "
                          "metres), e.g. [5,10,15,20]"),
    (["out=afolder"], "error: out=afolder: a folder; expected a file path"),
    (["out=/proc/x"], "error: out=/proc/x: cannot write there (No such file or directory)"),
    (["plots_dir=afile"], "error: plots_dir=afile: not a folder; expected a folder (or a path that does not exist yet)"),
    (["plots_dir=/proc/x"], "error: plots_dir=/proc/x: cannot write ambiguity.png there (No such file or directory)"),
])
def test_tables_cli_refuses_bad_input_in_one_line_and_writes_nothing(store, tmp_path, args, line):
    """A store that is not there (or an empty file) is not an empty leaderboard, and an output
    path is named by its key; the command reads the store and writes nothing else."""
    (tmp_path / "afolder").mkdir()
    (tmp_path / "afile").write_text("")
    (tmp_path / "empty.sqlite").write_bytes(b"")
    with closing(sqlite3.connect(tmp_path / "other.sqlite")) as conn:   # another program's database
        conn.execute("CREATE TABLE customers (id INTEGER)")
        conn.commit()
    before = _files(tmp_path)
    r = subprocess.run([sys.executable, "-m", "leaderboard.tables", f"dataset={DATASET}", "tables=table1",
                        f"data_dir={tmp_path / 'nodata'}", f"results_store={store.path}", *args],
                       capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == line
    assert _files(tmp_path) == before and r.stdout == ""


def _failures_cli(data: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "leaderboard.failures", f"dataset={DATASET}", f"data_dir={data}",
                           *args], capture_output=True, text=True, cwd=cwd, timeout=120)


@pytest.mark.parametrize("lines, says", [
    (["GOOD", "garbage{"], "{f}, line 2: not JSON (Expecting value: line 1 column 1 (char 0)); expected {row}"),
    (['{"episode_id": "1", "scene_id": "house_0100", "steps": 3}'],
     "{f}, line 1: key 'trajectory' missing or not a list of finite [x, y, z]; expected {row}"),
    (['{"episode_id": "1", "scene_id": "house_0100", "trajectory": [[0, 0, 0]]}'],   # an inference run's row
     "{f}, line 1: key 'steps' missing or not a number; expected {row}"),
    (["GOOD", '{"episode_id": "2", "scene_id": "house_9999", "steps": 1, "trajectory": [[0, 0, 0]]}'],
     "{run}: house(s) house_9999 not in dataset r2r_tiny (no nav grid under {scenes}); pass the dataset the run "
     "evaluated: dataset=NAME (and data_dir=)"),
])
def test_failures_cli_refuses_a_bad_run_folder_in_one_line(tiny_dataset, tmp_path, lines, says):
    from leaderboard.failures import ROW

    good = json.dumps({"episode_id": "1", "scene_id": "house_0100", "steps": 2,
                       "trajectory": [[1.0, 1.0, 0.0], [1.25, 1.0, 0.0], [1.5, 1.0, 0.0]]})
    run = tmp_path / "run"
    run.mkdir()
    (run / "episodes.jsonl").write_text("".join((good if x == "GOOD" else x) + "\n" for x in lines))
    r = _failures_cli(tiny_dataset, tmp_path, f"runs=[{run}]")
    assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
    scenes = tiny_dataset / "datasets" / DATASET / "scenes"
    assert r.stderr.strip().splitlines() == [
        "error: " + says.format(f=run / "episodes.jsonl", row=ROW, run=run, scenes=scenes)]


def test_failures_cli_takes_one_run_folder_as_a_list_of_one(tiny_dataset, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "episodes.jsonl").write_text(json.dumps({"episode_id": "1", "scene_id": "house_0100", "steps": 2,
                                                    "trajectory": [[1.0, 1.0, 0.0], [1.25, 1.0, 0.0]]}) + "\n")
    r = _failures_cli(tiny_dataset, tmp_path, f"runs={run}")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"{run}: 1 episodes, 0 at the step limit") and len(r.stdout.splitlines()) == 1
    bad = _failures_cli(tiny_dataset, tmp_path, "runs=5")
    assert bad.returncode != 0 and "Traceback" not in bad.stderr
    assert one_line(bad.stderr) == \
        'error: runs=5: expected run folders of python -m suite.run: "runs=[PATH,...]" (or runs=PATH for one)'


def test_failures_finds_stuck_runs_and_tells_under_furniture_from_at_an_obstacle(house):
    """A trajectory that stops for 60 steps is one stuck run; where it ends is classified by its
    depth inside the nav grid's blocked area (real house, real nav grid)."""
    from scipy import ndimage

    from leaderboard.failures import depth_off_grid, stationary_runs, stuck_runs, summarise
    from scenes.navgrid import NavGrid

    ng = NavGrid.load(house / "navgrid.npz")
    # cells by their distance to the nearest free cell: one on the grid, one just off, one deep inside
    dist = ndimage.distance_transform_edt(~ng.free) * ng.resolution
    on = ng.cell_to_world(np.argwhere(ng.free)[0])
    near = ng.cell_to_world(np.argwhere((dist > 0.02) & (dist <= 0.05))[0])
    deep = ng.cell_to_world(np.argwhere(dist >= 0.3)[0])
    assert depth_off_grid(ng, on) == 0.0
    assert 0.0 < depth_off_grid(ng, near) <= 0.07
    assert depth_off_grid(ng, deep) >= 0.25

    rng = np.random.default_rng(0)

    def trajectory(end):
        moving = [end - np.array([0.25 * k, 0.0]) for k in (3, 2, 1)]
        still = [end + rng.uniform(-0.001, 0.001, 2) for _ in range(60)]
        return [[*p, 0.0] for p in moving + still]

    assert [n for _, n in stationary_runs(np.asarray(trajectory(on))[:, :2]) if n >= 50] == [59]
    rows = [{"episode_id": "1", "scene_id": "h", "steps": 500, "trajectory": trajectory(near)},
            {"episode_id": "2", "scene_id": "h", "steps": 63, "trajectory": trajectory(deep)},
            {"episode_id": "3", "scene_id": "h", "steps": 4, "trajectory": trajectory(on)[:4]}]
    runs = stuck_runs(rows, lambda scene: ng)
    assert [r.episode_id for r in runs] == ["1", "2"]
    s = summarise(rows, runs, max_steps=500, under_m=0.12)
    assert (s["step_limit"], s["with_stuck_run"], s["under_furniture_runs"], s["under_furniture_steps"]) == (1, 2, 1, 59)


def _ending(i, sr=0.0, os_=0.0, steps=40, ne=7.0, tl=4.0, **extra):
    """One episode's metrics as suite.run records them (OS is 1 wherever NE < 3)."""
    return {"episode_id": str(i), "SR": sr, "OS": max(os_, float(ne < 3.0)), "steps": steps, "NE": ne, "TL": tl,
            "SPL": 0.0, "nDTW": 0.5, "SDTW": 0.0, "failed": None, "scene_id": "house_0200",
            "attribute_needed": False, "geodesic_distance": 8.0, **extra}


#: one episode of each class, in CLASSES order: success, passed the goal (then ran out), ran out of
#: steps, robot failed, stopped short, stopped far
_ONE_OF_EACH = [dict(sr=1.0, ne=1.0), dict(os_=1.0, ne=6.0, steps=500), dict(steps=500, ne=4.0),
                dict(steps=30, ne=4.0, failed="tipped over"), dict(ne=3.5), dict(ne=9.0)]


def test_endings_tell_a_premature_stop_from_a_lost_agent_and_one_that_never_stops():
    """Each episode falls in exactly one class, by SR, OS, the step limit, a robot failure and
    NE (in that order); the path ratio pairs episodes by id, over those the reference holds."""
    from leaderboard.endings import CLASSES, classify, summarise

    rows = [_ending(i, **kw) for i, kw in enumerate(_ONE_OF_EACH, 1)]
    assert [classify(r, 500, 5.0) for r in rows] == list(CLASSES)
    assert classify(_ending(1, ne=4.0), 500, short_m=3.9) == "stopped far"
    ref = [_ending(i, tl=4.0 * i) for i in range(1, 7)]   # ratios 1, 1/2, ..., 1/6: median (1/3 + 1/4) / 2
    s = summarise(rows, 500, 5.0, reference=ref[::-1])
    assert [s[c] for c in CLASSES] == [1] * 6 and s["tl_ratio_median"] == pytest.approx((1 / 3 + 1 / 4) / 2)
    assert summarise(rows, 500, reference=[_ending(2, tl=2.0), _ending(9, tl=1.0)])["tl_ratio_median"] == 2.0
    assert summarise(rows, 500, reference=[_ending(9, tl=1.0)])["tl_ratio_median"] is None


def test_endings_table_shows_each_method_and_wsmgmaps_model_after_teacher_forcing(store, tmp_path):
    """From the store alone: a method's classes, its path ratio against the oracle's run (the
    yardstick, not a row) and WS-MGMap's true progress where its progress head stopped it (over the
    episodes that record it); the TF-only model shows only when trained like the release; a run
    that recorded no step limit, or whose episodes lack a metric, is a blank row."""
    def add(agent, rows, variant="default", trained=None, max_steps=500):
        run = store.start_run(agent=agent, variant=variant, dataset=DATASET, split="val_unseen", rule="sliding",
                              checkpoint_hash=None, code_revision=None, seed=0,
                              config={"agent": agent, "trained": trained, "dataset_format": FORMAT,
                                      **({"env": {"max_steps": max_steps}} if max_steps else {})})
        store.add_episodes(run, rows)
        store.finish_run(run, aggregate(rows))

    add("oracle", [_ending(i, sr=1.0, ne=0.2, tl=8.0) for i in range(1, 7)])
    ws = [_ending(i, **kw, tl=2.0 * i) for i, kw in enumerate(_ONE_OF_EACH, 1)]
    ws[0]["progress_at_stop"], ws[4]["progress_at_stop"] = 0.9, 0.5   # the others did not stop by progress
    trained = {"dataset": "r2r_fulltrain", "schedule": "s", "seed": 0, "unet": "u"}
    add("wsmgmap", ws, trained=trained)
    add("wsmgmap", [_ending(i, steps=500) for i in range(1, 7)], "dagger=false", trained={**trained, "schedule": "x"})
    add("cma", [_ending(i) for i in range(1, 7)], max_steps=None)
    add("law", [{k: v for k, v in _ending(i).items() if k != "NE"} for i in range(1, 7)])
    text = tables.run(_cfg(store, tmp_path, "tables=endings"))
    assert "| Oracle" not in text and "WS-MGMap (dagger=false)" not in text
    assert _md_row(text, "How episodes end", "WS-MGMap")[1:] == ["16.7"] * 6 + [f"{(6 + 8) / 2 / 8:.2f}", "0.70"]
    for label in ("CMA", "LAW"):
        assert _md_row(text, "How episodes end", label)[1:] == [""] * 8
    add("wsmgmap", [_ending(i, steps=500) for i in range(1, 7)], "dagger=false", trained=trained)
    text = tables.run(_cfg(store, tmp_path, "tables=endings"))
    assert _md_row(text, "How episodes end", "WS-MGMap (dagger=false)")[1:] == \
        ["0.0", "0.0", "100.0", "0.0", "0.0", "0.0", "0.50", ""]


def test_seeds_table_reports_each_training_seed_and_table1_only_the_released_one(store, tmp_path):
    """A run of another training seed (variant "seed=N") is a row of the seeds table (mean and
    spread with the released seed 0), never a Table 1 entry; privileged diagnostics are left out."""
    def run_with(agent: str, variant: str, successes: int, trained: dict | None = None) -> None:
        run = store.start_run(agent=agent, variant=variant, dataset=DATASET, split="val_unseen", rule="sliding",
                              checkpoint_hash=None, code_revision=None, seed=0,
                              config={"agent": agent, "trained": trained, "dataset_format": FORMAT})
        rows = _rows(agent, "val_unseen", 12, 0)
        for i, r in enumerate(rows):
            r["SR"] = float(i < successes)
        store.add_episodes(run, rows)
        store.finish_run(run, aggregate(rows))

    run_with("cma", "default", 3)
    run_with("cma", "seed=1", 6)
    run_with("wsmgmap", "default", 9)
    run_with("wsmgmap", "perception=gt_segmentation", 12)
    # a seed trained otherwise than seed 0 (here on another dataset) is no seed of that model
    run_with("law", "default", 3, {"dataset": "r2r_fulltrain", "schedule": "vlnce_cpu", "seed": 0, "unet": "u"})
    run_with("law", "seed=1", 6, {"dataset": "r2r_mini", "schedule": "mini", "seed": 1, "unet": "u"})
    text = tables.run(_cfg(store, tmp_path, "tables=[seeds,table1]"))
    assert _md_row(text, "Training seeds", "LAW")[1:3] == ["0: 25.0", "1"]
    assert _md_row(text, "Training seeds", "CMA")[1:] == ["0: 25.0, 1: 50.0", "2", "37.5", "25.0", "50.0", "25.0"]
    assert _md_row(text, "Training seeds", "WS-MGMap")[1:3] == ["0: 75.0", "1"]
    with pytest.raises(AssertionError, match="no row"):
        _md_row(text, "Training seeds", "WS-MGMap (perception=gt_segmentation) (privileged)")
    with pytest.raises(AssertionError, match="no row"):
        _md_row(text, "Table 1", "CMA (seed=1)")
    # The diagnostic is shown in Table 1, labelled, and never bold (never ranked).
    diag = _md_row(text, "Table 1", "WS-MGMap (perception=gt_segmentation) (privileged)")
    assert not any(c.startswith("**") for c in diag[1:])


def test_orderings_and_seeds_compare_on_the_split_asked(store, tmp_path):
    """comparison_split=test pairs the test runs, so that a val_unseen verdict can be checked on
    held-out goals; the paper's column stays its val-unseen claim, and a split that is no
    evaluation split is one line naming the key. scripts/compare_seeds.py gives the same
    seed-means difference per split and pools the splits' episodes (their paths kept apart)."""
    def run_with(agent: str, variant: str, split: str, successes: int) -> None:
        run = store.start_run(agent=agent, variant=variant, dataset=DATASET, split=split, rule="sliding",
                              checkpoint_hash=None, code_revision=None, seed=0,
                              config={"agent": agent, "dataset_format": FORMAT})
        rows = _rows(agent, split, 12, 0)
        for i, r in enumerate(rows):
            r["SR"] = float(i < successes)
        store.add_episodes(run, rows)
        store.finish_run(run, aggregate(rows))

    for split, (cma, ws) in {"val_unseen": ((3, 6), (9, 12)), "test": ((12, 12), (0, 3))}.items():
        for seed, (c, w) in enumerate(zip(cma, ws)):
            variant = "default" if seed == 0 else f"seed={seed}"
            run_with("cma", variant, split, c)
            run_with("wsmgmap", variant, split, w)
    for split, sr, delta, means, verdict in [("val_unseen", ("37.5", "87.5"), "50.0", "50.0", "yes"),
                                             ("test", ("100.0", "12.5"), "-100.0", "-87.5", "reversed")]:
        text = tables.run(_cfg(store, tmp_path, "tables=[orderings,seeds]", "ci=interval", f"comparison_split={split}"))
        assert f"## Training seeds ({split.replace('_', '-')} SR, %)" in text
        assert [_md_row(text, "Training seeds", a)[3].strip("*") for a in ("CMA", "WS-MGMap")] == list(sr)
        row = _md_row(text, "The paper's orderings", "CMA < WS-MGMap")
        assert row[2] == verdict and row[3] == "6.9"   # the paper's val-unseen claim, on either split
        assert row[4].startswith(delta + " [") and row[5].startswith(means + " [")
        assert ("the claim checked here on test" in text) == (split == "test")
    r = subprocess.run([sys.executable, "-m", "leaderboard.tables", "comparison_split=train", f"results_store={store.path}"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and r.stderr.strip() == (
        "error: comparison_split='train': expected one of val_seen, val_unseen, test, rxr_val_unseen")
    # scripts/compare_seeds.py: the same seed-means difference per split, and the splits pooled
    root = Path(__file__).resolve().parents[1]
    r = subprocess.run([sys.executable, str(root / "scripts" / "compare_seeds.py"), "cma", "wsmgmap",
                        "--store", str(store.path), "--dataset", DATASET], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rows = {line.split(" | ")[0].strip("| "): [c.strip() for c in line.strip("|").split("|")]
            for line in r.stdout.splitlines()[2:]}
    assert rows["val_unseen"][1:5] == ["0: 25.0, 1: 50.0", "0: 75.0, 1: 100.0", "37.5", "87.5"]
    assert rows["val_unseen"][5].startswith("50.0 [") and rows["test"][5].startswith("-87.5 [")
    assert rows["val_unseen + test (pooled)"][5].startswith("-18.8 [") and rows["val_unseen + test (pooled)"][6] == "24"
    r = subprocess.run([sys.executable, str(root / "scripts" / "compare_seeds.py"), "cma", "law",
                        "--store", str(store.path), "--dataset", DATASET], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and r.stdout == "" and r.stderr.strip().startswith(
        "error: law: fewer than two training seeds on val_unseen") and r.stderr.strip().endswith("several there: cma, wsmgmap")


def test_each_ablation_compares_the_runs_trained_like_its_reference(store, tmp_path):
    """Variant dagger=false exists twice: the released run's model after teacher forcing (VLN-CE
    scale) and the TF-only study's base (r2r_mini, newer). The DAgger ablation pairs the released
    model with the former; the study's orderings pair its variants with the latter."""
    scale = {"dataset": "r2r_fulltrain", "schedule": "wsmgmap_vlnce_cpu", "seed": 0, "unet": "unet_v4_r2r_mini"}
    mini = {"dataset": "r2r_mini", "schedule": "wsmgmap_mini", "seed": 0, "unet": "unet_v4_r2r_mini"}
    _add_run(store, "wsmgmap", "val_unseen", trained=scale, extra={"SR": 1.0})
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", trained=scale, extra={"SR": 0.0})
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", trained=mini, extra={"SR": 1.0})
    for v in ("map=fine,dagger=false", "map=semantic,dagger=false"):
        _add_run(store, "wsmgmap", "val_unseen", variant=v, trained=mini, extra={"SR": 0.0})
    text = tables.run(_cfg(store, tmp_path, "tables=[ablation_dagger,ablation_map,orderings]", "ci=interval"))
    assert _md_row(text, "Ablation: DAgger", "w/o DAgger Training")[4].startswith("0.0")   # SR: the twin's
    part = text.split("## The paper's orderings", 1)[1]
    rows = {(c[0], c[1]): c for c in ([x.strip() for x in line.strip().strip("|").split(" | ")]
                                      for line in part.splitlines()) if len(c) > 2}
    assert rows[("dagger=false < dagger=true", "released")][2] == "yes"
    assert rows[("map=semantic < map=multi", "TF only")][2] == "yes"    # against the mini base, not the twin
    assert rows[("map=fine < map=semantic", "TF only")][2] == "not resolved (equal)"
    assert "[trained" not in text.split("## Ablation: map", 1)[1].split("\n## ", 1)[0]


def test_table1_never_puts_two_models_in_one_row(store, tmp_path):
    """A retrained agent evaluated on val-unseen only: its row's val-seen stays blank rather than
    showing the previous model's, until the new model runs val-seen."""
    _add_run(store, "cma", "val_seen", checkpoint_hash="old", extra={"SR": 1.0})
    _add_run(store, "cma", "val_unseen", checkpoint_hash="new")
    row = _md_row(tables.run(_cfg(store, tmp_path, "tables=[table1]")), "Table 1", "CMA")
    assert row[1:6] == [""] * 5 and row[6] != ""
    _add_run(store, "cma", "val_seen", checkpoint_hash="new")
    row = _md_row(tables.run(_cfg(store, tmp_path, "tables=[table1]")), "Table 1", "CMA")
    assert row[4].startswith("0.0")   # SR of the new model's val-seen run (the old one: 100)


def test_the_test_table_shows_the_model_table1_shows(store, tmp_path):
    """A retrained agent whose new model has not finished the test split: its test row is blank,
    not the previous model's score under the new model's name."""
    _add_run(store, "cma", "test", checkpoint_hash="old", extra={"SR": 1.0})
    _add_run(store, "cma", "val_unseen", checkpoint_hash="new")
    row = _md_row(tables.run(_cfg(store, tmp_path, "tables=[test]")), "Test split", "CMA")
    assert row[1:] == [""] * 5
    _add_run(store, "cma", "test", checkpoint_hash="new")
    row = _md_row(tables.run(_cfg(store, tmp_path, "tables=[test]")), "Test split", "CMA")
    assert row[4].strip("*").startswith("0.0")   # SR of the new model's test run (the old one: 100)


def test_a_run_without_a_training_record_is_compared_with_none_that_has_one(store, tmp_path):
    """An old released model (no training record) and a recorded study base are not one setup."""
    mini = {"dataset": "r2r_mini", "schedule": "wsmgmap_mini", "seed": 0, "unet": "unet_v4_r2r_mini"}
    _add_run(store, "wsmgmap", "val_unseen", extra={"SR": 1.0})
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", trained=mini)
    _add_run(store, "cma", "val_unseen", trained=mini)
    text = tables.run(_cfg(store, tmp_path, "tables=[ablation_dagger,orderings]"))
    _md_row(text, "Ablation: DAgger", "w/o DAgger Training [trained r2r_mini/wsmgmap_mini/unet_v4_r2r_mini]")
    # two released methods are still compared, with how each was trained beside the verdict
    row = _md_row(text, "The paper's orderings", "CMA < WS-MGMap")
    assert row[1] == "released (trained r2r_mini/wsmgmap_mini/unet_v4_r2r_mini vs not recorded)"
    assert row[2].startswith(("yes", "not resolved", "reversed"))
    assert _md_row(text, "The paper's orderings", "dagger=false < dagger=true")[2] == \
        "not comparable (trained r2r_mini/wsmgmap_mini/unet_v4_r2r_mini vs not recorded)"


def test_ablations_never_compare_models_of_two_training_setups(store, tmp_path):
    """The released full model trained at VLN-CE's scale and a DAgger-free variant trained on the
    mini schedule are two studies: the ablation row says so and is not ranked, and the ordering
    is 'not comparable' instead of a verdict; seed and privileged variants are no ablation rows."""
    scale = {"dataset": "r2r_fulltrain", "schedule": "wsmgmap_vlnce_cpu", "seed": 0, "unet": "unet_v4_r2r_mini"}
    mini = {"dataset": "r2r_mini", "schedule": "wsmgmap_mini", "seed": 0, "unet": "unet_r2r_mini"}
    _add_run(store, "wsmgmap", "val_unseen", trained=scale, extra={"SR": 1.0})
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", trained=mini)
    _add_run(store, "wsmgmap", "val_unseen", variant="map=fine", trained=scale)
    _add_run(store, "wsmgmap", "val_unseen", variant="map=fine,seed=1", trained={**scale, "seed": 1})
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false,perception=gt_segmentation", trained=mini)
    text = tables.run(_cfg(store, tmp_path, "tables=[ablation_dagger,ablation_map,orderings]", "ci=interval"))
    row = _md_row(text, "Ablation: DAgger", "w/o DAgger Training [trained r2r_mini/wsmgmap_mini/unet_r2r_mini]")
    assert not any(c.startswith("**") for c in row[1:])
    assert _md_row(text, "Ablation: DAgger", "w/ DAgger Training")[1:] != [""] * 5
    assert _md_row(text, "The paper's orderings", "dagger=false < dagger=true")[2] == \
        "not comparable (trained r2r_mini/wsmgmap_mini/unet_r2r_mini vs r2r_fulltrain/wsmgmap_vlnce_cpu/unet_v4_r2r_mini)"
    assert _md_row(text, "The paper's orderings", "map=fine < map=semantic")[2] == \
        "not run at the released model's training (see TF only)"
    for label in ("map=fine,seed=1", "dagger=false,perception=gt_segmentation"):
        for section in ("Ablation: map", "Ablation: DAgger"):
            with pytest.raises(AssertionError, match="no row"):
                _md_row(text, section, label)


def _learned_runs(store: ResultsStore) -> None:
    """CMA at two checkpoints (the older one superseded on val_unseen, still the only one on
    val_seen), a WS-MGMap variant at two training scales, a smoke test and a crashed run."""
    mini = {"dataset": "r2r_mini", "schedule": "wsmgmap_mini", "unet": "v4"}
    full = {"dataset": "r2r_fulltrain", "schedule": "wsmgmap_vlnce_cpu", "unet": "v4"}
    _add_run(store, "cma", "val_seen", seed=10, checkpoint_hash="old")
    _add_run(store, "cma", "val_unseen", seed=11, checkpoint_hash="old")
    _add_run(store, "cma", "val_unseen", seed=12, checkpoint_hash="old")   # supersedes seed 11
    _add_run(store, "cma", "val_unseen", seed=13, checkpoint_hash="new")
    _add_run(store, "wsmgmap", "val_unseen", seed=14, checkpoint_hash="ws", trained=full)
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", seed=15, checkpoint_hash="a", trained=full)
    _add_run(store, "wsmgmap", "val_unseen", variant="dagger=false", seed=16, checkpoint_hash="b", trained=mini)
    _add_run(store, "wsmgmap", "val_unseen", variant="map=fine,dagger=false", seed=20, checkpoint_hash="c",
             trained=full)
    _add_run(store, "wsmgmap", "val_unseen", variant="map=none,dagger=false", seed=21, checkpoint_hash="d",
             trained=mini)   # the study's newest run: its training decides the study's rows
    _add_run(store, "cma", "val_unseen", seed=17, checkpoint_hash="new", episodes_limit=2, n=2)
    _add_run(store, "cma", "val_unseen", seed=18, checkpoint_hash="new", finish=False)
    _add_run(store, "random", "val_unseen", seed=19, rule="no_sliding")


def test_released_runs_load_into_an_empty_store_and_give_the_same_tables(store, tmp_path):
    from leaderboard import archive

    _learned_runs(store)
    path = tmp_path / "runs.jsonl"
    archive.write_archive(archive.export_runs(store, DATASET), path)
    exported = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["seed"] for r in exported if r["agent"] == "cma"] == [10, 12, 13]   # none superseded, limited or crashed
    assert len(exported) == 6 + 9     # the fixture's six runs and nine of the twelve above
    fresh = ResultsStore(tmp_path / "fresh.sqlite")
    fresh.finish_run(fresh.start_run(agent="cma", variant="default", dataset="other", split="val_unseen",
                                     rule="sliding", checkpoint_hash=None, code_revision=None, seed=0, config={}),
                     {"SR": 0.0})   # another dataset's run first: the loaded runs' ids differ from the exported
    assert archive.load_archive(path, fresh) == (15, 0)
    assert archive.load_archive(path, fresh) == (0, 15)                           # nothing twice
    for rule in ("sliding", "no_sliding"):
        shown = [tables.run(_cfg(s, tmp_path, "ci=interval", f"rule={rule}")) for s in (store, fresh)]
        # the archive leaves the limited run out, so only the source store's tables count it as left out
        left_out = [line for line in shown[0].splitlines() if line.startswith("Left out:")]
        assert left_out == (["Left out: 1 finished run on part of a split (episodes=N); full_split_only=false "
                             "shows it."] if rule == "sliding" else [])
        assert (shown[0].replace(left_out[0] + "\n\n", "") if left_out else shown[0]) == shown[1]
        assert "Seq2Seq" in shown[0] and "Left out:" not in shown[1]
    again = tmp_path / "again.jsonl"
    archive.write_archive(archive.export_runs(fresh, DATASET), again)
    assert again.read_bytes() == path.read_bytes()
    one = exported[0]
    assert fresh.episodes(fresh.runs(seed=one["seed"], agent=one["agent"])["run_id"].iloc[0])[
        "SR"].tolist() == [e["metrics"]["SR"] for e in one["episodes"]]


def test_an_unreachable_goals_infinite_ne_loads_from_an_archive(store, tmp_path):
    """NE is infinite where the final position cannot reach the goal (suite.metrics): a real
    outcome, so a released run with one loads; other non-finite metrics are refused (below)."""
    from leaderboard import archive

    record = archive.export_runs(store, DATASET)[0]
    record["metrics"]["NE"] = record["episodes"][0]["metrics"]["NE"] = float("inf")
    path = tmp_path / "runs.jsonl"
    archive.write_archive([record], path)
    fresh = ResultsStore(tmp_path / "fresh.sqlite")
    assert archive.load_archive(path, fresh) == (1, 0)
    assert fresh.episodes(int(fresh.runs()["run_id"].iloc[0]))["NE"].iloc[0] == float("inf")


@pytest.mark.parametrize("line, says", [
    ('{"agent": "cma"', "line 2: not JSON (Expecting"),
    ('[1, 2]', "line 2: not an object"),
    ('{"variant": "default"}', "line 2: key 'agent': expected a non-empty str"),
    ("RUN:metrics.SR=\"high\"", "line 2: key 'metrics': finite numbers (NE may be Infinity), SR among them "
                                "(not such numbers: SR)"),
    ("RUN:metrics.SR=Infinity", "line 2: key 'metrics': finite numbers (NE may be Infinity), SR among them "
                                "(not such numbers: SR)"),
    ("RUN:metrics.NE=NaN", "line 2: key 'metrics': finite numbers (NE may be Infinity), SR among them "
                           "(not such numbers: NE)"),
    ("RUN:episodes.0.metrics.SR=NaN", "line 2: key 'episodes', item 0: expected {episode_id: str, metrics: "
                                      "{SR: number, ...}, annotations} with finite metrics"),
    ("RUN:episodes=[]", "line 2: key 'episodes': a finished run has at least one episode"),
    ("RUN:started_at=\"9999-01-01T00:00:00+00:00\"", "line 2: keys 'started_at', 'finished_at': ISO times"),
    ("RUN:seed=1180591620717411303424", "line 2: key 'seed': an integer from -2**63 to 2**63-1 (SQLite INTEGER), "
                                        "got 1180591620717411303424"),
    ("RUN:config={}", "line 2: key 'config.episodes': null (the whole split) or a whole number >= 1, got 'missing'"),
    ("RUN:config.versions=\"x\"", "line 2: key 'config.versions': an object or null, got 'x'"),
    ("RUN:split=\"nope\"", "line 2: key 'split': one of train, val_seen, val_unseen, test, train_aug, "
                           "rxr_val_unseen, got 'nope'"),
])
def test_a_bad_released_runs_file_is_one_line_naming_file_line_and_key(store, tmp_path, line, says):
    from leaderboard import archive

    path = tmp_path / "runs.jsonl"
    first = archive.export_runs(store, DATASET)[0]
    archive.write_archive([first], path)
    if line.startswith("RUN:"):    # the first run with one field changed
        key, value = line[4:].split("=", 1)
        record = json.loads(json.dumps(first))
        *parents, last = key.split(".")
        target = record
        for k in parents:
            target = target[int(k)] if isinstance(target, list) else target[k]
        target[last] = json.loads(value)
        line = json.dumps(record)
    path.write_text(path.read_text() + line + "\n")
    r = subprocess.run([sys.executable, "-m", "leaderboard.archive", f"dataset={DATASET}", f"file={path}",
                        f"results_store={tmp_path / 'fresh.sqlite'}"], capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [r.stderr.strip()] and r.stderr.startswith(f"error: {path}, {says}")
    fresh = tmp_path / "fresh.sqlite"     # the good first line was not loaded either: all or nothing
    assert not fresh.exists() or not ResultsStore(fresh).runs(dataset=DATASET).shape[0]


def test_an_archive_that_is_not_there_or_a_store_without_runs_is_one_line(store, tmp_path):
    from leaderboard import archive

    missing = subprocess.run([sys.executable, "-m", "leaderboard.archive", f"dataset={DATASET}",
                              f"results_store={tmp_path / 'unmade.sqlite'}"], capture_output=True, text=True)
    shipped = ", ".join(sorted(p.stem for p in archive.RELEASED_DIR.glob("*.jsonl"))) or "none yet"
    assert missing.returncode != 0 and "Traceback" not in missing.stderr
    assert missing.stderr.strip() == (   # a dataset's runs are shipped once its released agents are evaluated
        f"error: no released runs are shipped for dataset {DATASET} yet (no {archive.RELEASED_DIR / DATASET}.jsonl; "
        f"datasets shipped: {shipped}); load a file exported with action=export by passing file=PATH")
    assert not (tmp_path / "unmade.sqlite").exists()    # a load of no file creates no store
    ResultsStore(tmp_path / "empty.sqlite")
    empty = subprocess.run([sys.executable, "-m", "leaderboard.archive", "action=export", f"dataset={DATASET}",
                            f"file={tmp_path / 'none.jsonl'}", f"results_store={tmp_path / 'empty.sqlite'}"],
                           capture_output=True, text=True)
    assert empty.returncode != 0 and "nothing written" in empty.stderr and not (tmp_path / "none.jsonl").exists()


def test_the_shipped_runs_load_into_a_clone_store_and_rank_the_baselines(tmp_path):
    """leaderboard/released_runs/r2r_mini.jsonl is what `python -m leaderboard.archive` puts into
    a clone's store: every record passes the import checks, each run is whole-split, and the
    tables show the agents without weights on val_unseen (the README's rows)."""
    from leaderboard import archive

    path = archive.RELEASED_DIR / "r2r_mini.jsonl"
    records = [json.loads(line) for line in path.read_text().splitlines()]
    fresh = ResultsStore(tmp_path / "clone.sqlite")
    assert archive.load_archive(path, fresh) == (len(records), 0)
    assert {(r["agent"], r["split"]) for r in records} >= {(a, s) for a in ("random", "handcrafted", "oracle")
                                                            for s in ("val_unseen", "val_seen")}
    assert all(r["dataset"] == "r2r_mini" and r["config"]["episodes"] is None for r in records)
    cfg = compose_config("tables", ["dataset=r2r_mini", f"data_dir={tmp_path / 'nodata'}",
                                    f"results_store={fresh.path}", "tables=[table1,test]", "ci=interval"])
    text = tables.run(cfg)
    unseen_sr = {label: _md_row(text, "Table 1", label)[9].replace("**", "") for label in ("Random", "Hand-crafted")}
    assert unseen_sr == {"Random": "0.6 [0.0, 1.6]", "Hand-crafted": "0.3 [0.0, 1.0]"}   # bold: best of the rows

    # The README's results table says what these tables say: each of its rows whose agent has
    # shipped runs shows the tables' val_unseen SR (with its interval), OS and NE on the sliding track,
    # and its test SR (none for the oracle, which test's held-out goals rule out);
    # a row marked "(old build)" is a release not yet retrained, so its agent has no shipped run.
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    lines = [ln for ln in readme.split("## Current results", 1)[1].split("\n## ", 1)[0].splitlines()
             if ln.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    sr, os_, ne = header.index(next(h for h in header if "SR" in h)), header.index("OS"), header.index("NE m")
    test_sr = header.index("Test SR [95% CI]")
    checked = []
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0].endswith(" (old build)"):
            label = cells[0].removesuffix(" (old build)")
            assert not _md_row(text, "Table 1", label)[9], f"README row {cells[0]!r}: {label} has shipped runs now"
            continue
        row = _md_row(text, "Table 1", cells[0])
        if not row[9]:
            continue   # not shipped yet
        plain = [c.replace("**", "") for c in row]
        assert (cells[sr], cells[os_], cells[ne]) == (plain[9], plain[8].split(" [")[0], plain[7].split(" [")[0]), \
            f"README row {cells[0]!r} differs from python -m leaderboard.tables over the shipped runs"
        try:
            test = _md_row(text, "Test split", cells[0])[4].replace("**", "")
        except AssertionError:
            test = "–"
        assert cells[test_sr] == test, f"README row {cells[0]!r}: test SR differs from tables=test"
        checked.append(cells[0])
    assert {"Random", "Hand-crafted", "Oracle (privileged)"} <= set(checked)


def test_export_refuses_to_drop_shipped_runs_the_store_never_loaded(tmp_path):
    """On a new machine the store holds only what it evaluated; exporting it over the shipped file
    would drop every other shipped run. The export names what is missing until the file is loaded."""
    from leaderboard import archive

    lines = (archive.RELEASED_DIR / "r2r_mini.jsonl").read_text().splitlines()
    shipped = tmp_path / "r2r_mini.jsonl"
    shipped.write_text("\n".join(lines) + "\n")
    one = tmp_path / "one.jsonl"
    one.write_text(lines[0] + "\n")
    store = ResultsStore(tmp_path / "new_machine.sqlite")
    archive.load_archive(one, store)
    assert archive.missing_from(shipped, store) == len(lines) - 1
    archive.load_archive(shipped, store)
    assert archive.missing_from(shipped, store) == 0
    assert archive.missing_from(tmp_path / "absent.jsonl", store) == 0


def test_a_breakdown_never_shows_a_retrained_agents_earlier_model(store, tmp_path):
    """The per-house breakdown takes a method's val-seen run from the model its val-unseen run
    evaluated, as Table 1 does: the earlier model's val-seen run is not broken down under it."""
    _add_run(store, "cma", "val_seen", checkpoint_hash="old", extra={"SR": 1.0})
    _add_run(store, "cma", "val_unseen", checkpoint_hash="new")
    houses = tables.run(_cfg(store, tmp_path, "tables=[houses]", "ci=none")).split("## Per-house results", 1)[1]
    assert "| CMA | val_unseen |" in houses and "| CMA | val_seen |" not in houses
    _add_run(store, "cma", "val_seen", checkpoint_hash="new")
    houses = tables.run(_cfg(store, tmp_path, "tables=[houses]", "ci=none")).split("## Per-house results", 1)[1]
    assert "| CMA | val_seen |" in houses


def test_compare_runs_pairs_run_folders_by_path(tmp_path):
    """scripts/compare_runs.py prints the tables' path-resampled interval for two run folders,
    taking the paths from whichever folder recorded them."""
    rng = np.random.default_rng(6)
    outcomes = {name: np.repeat((rng.random(30) < p).astype(float), 3) for name, p in (("a", 0.2), ("b", 0.5))}
    for name, sr in outcomes.items():
        (tmp_path / name).mkdir()
        rows = [{"episode_id": str(i), "SR": s, "OS": s, "SPL": s, "NE": 1.0, "TL": 1.0,
                 **({"trajectory_id": i // 3} if name == "b" else {})} for i, s in enumerate(sr)]
        (tmp_path / name / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    out = subprocess.run([sys.executable, "scripts/compare_runs.py", f"a={tmp_path / 'a'}", f"b={tmp_path / 'b'}"],
                         cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True, check=True).stdout
    ids = [str(i) for i in range(90)]
    sr = lambda name: dict(zip(ids, 100.0 * outcomes[name]))
    by_path = paired_difference(sr("a"), sr("b"), groups={e: ("path", int(e) // 3) for e in ids})
    assert f"| b - a | 90 | {by_path.text()} |" in out
    assert by_path.text() != paired_difference(sr("a"), sr("b")).text()


@pytest.mark.parametrize("content, says", [
    (b'{"episode_id": "1", "SR": 1, "OS": 1, "SPL": 1, "NE": 1, "TL": 1}\n{broken\n',
     ", line 2: not JSON (Expecting property name enclosed in double quotes: line 1 column 2 (char 1))"),
    (b"\xff\xfe\n", ": not UTF-8 text (invalid byte at offset 0)"),
    (b'[1, 2]\n', ", line 1: not an object"),
    (b'{"episode_id": "1", "trajectory": [[0, 0, 0]]}\n',   # an inference run's row
     ", line 1: no SR, OS, SPL, NE, TL (an evaluation row, a mode=eval run's, has them)"),
])
def test_compare_runs_names_a_bad_episodes_file_in_one_line(tmp_path, content, says):
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "episodes.jsonl").write_bytes(b'{"episode_id": "1", "SR": 1, "OS": 1, "SPL": 1, '
                                                         b'"NE": 1, "TL": 1}\n')
    bad = tmp_path / "b" / "episodes.jsonl"
    bad.write_bytes(content)
    r = subprocess.run([sys.executable, "scripts/compare_runs.py", f"a={tmp_path / 'a'}", f"b={tmp_path / 'b'}"],
                       cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
    assert one_line(r.stderr) == f"error: {bad}{says}; expected one JSON object per line, as python -m suite.run writes them"


def test_compare_seeds_refuses_a_store_that_is_not_sqlite_and_a_dataset_it_lacks(store, tmp_path):
    script = Path(__file__).resolve().parents[1] / "scripts" / "compare_seeds.py"
    not_sqlite = tmp_path / "notes.sqlite"
    not_sqlite.write_text("not a database\n")
    for args, line in [
        (["--store", str(not_sqlite)],
         f"error: results store {not_sqlite}: not a valid SQLite database (file is not a database)"),
        (["--store", str(store.path), "--dataset", "nope"],
         f"error: --dataset 'nope': no runs of it in {store.path}; datasets it has runs of: {DATASET}"),
    ]:
        r = subprocess.run([sys.executable, str(script), "cma", "wsmgmap", *args], capture_output=True, text=True,
                           timeout=120)
        assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
        assert one_line(r.stderr) == line


def test_tables_cli_refuses_an_empty_list_of_tables_in_one_line(store, tmp_path):
    r = subprocess.run([sys.executable, "-m", "leaderboard.tables", f"dataset={DATASET}", "tables=[]",
                        f"data_dir={tmp_path / 'nodata'}", f"results_store={store.path}"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
    assert one_line(r.stderr) == ("error: tables=[] selects no table; pass tables=all, or one or a list of: "
                                  + ", ".join(tables.TABLE_KEYS))
    assert "table1" in tables.TABLE_KEYS


@pytest.mark.parametrize("name, content, says", [
    ("empty.jsonl", b"", "{f}: holds no runs; expected one JSON object per line, as action=export writes them"),
    ("blank.jsonl", b"\n\n", "{f}: holds no runs; expected one JSON object per line, as action=export writes them"),
    ("binary.jsonl", b"\xff\xfe\n", "{f}: not UTF-8 text (invalid byte at offset 0); expected one JSON object per "
                                    "line, as action=export writes them"),
    ("afolder", None, "file={f}: a folder; expected an archive file (.jsonl)"),
])
def test_archive_load_names_a_file_without_runs_in_one_line(tmp_path, name, content, says):
    f = tmp_path / name
    if content is None:
        f.mkdir()
    else:
        f.write_bytes(content)
    fresh = tmp_path / "fresh.sqlite"
    r = subprocess.run([sys.executable, "-m", "leaderboard.archive", f"dataset={DATASET}", f"file={f}",
                        f"results_store={fresh}"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
    assert one_line(r.stderr) == "error: " + says.format(f=f)
    assert [p.name for p in tmp_path.iterdir()] == [name]   # refused before the store is created


def test_failures_cli_names_a_run_file_that_is_not_utf8(tmp_path):
    from leaderboard.failures import ROW

    run = tmp_path / "run"
    run.mkdir()
    (run / "episodes.jsonl").write_bytes(b"\xff\xfe\n")
    r = _failures_cli(tmp_path / "nodata", tmp_path, f"runs=[{run}]")
    assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
    assert one_line(r.stderr) == f"error: {run / 'episodes.jsonl'}: not UTF-8 text (invalid byte at offset 0); expected {ROW}"
