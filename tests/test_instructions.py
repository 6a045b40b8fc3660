"""Instruction grammar and its language statistics on real generated houses."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from scenes.categories import COLOURS, MATERIAL_WORDS
from scenes.navgrid import NavGrid
from suite.instructions import (STYLES, Instruction, ambiguity_class, describe, referring_names,
                                resample_path, tokenize)
from suite.language import compare, key_regex, load_targets, stats

SEEDS = (3, 7, 12)
PATHS_PER_HOUSE = 67          # ~200 paths in all


def _r2r_paths(nav: NavGrid, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    out, tries = [], 0
    while len(out) < n and tries < 60 * n:
        tries += 1
        a, b = nav.sample_free(rng, 2)
        if not 5.0 <= nav.geodesic_distance(a, b) <= 20.0:
            continue
        out.append(resample_path(nav.shortest_path(a, b), int(rng.integers(5, 8))))
    return out


@pytest.fixture(scope="session")
def small_houses(tmp_path_factory) -> list[tuple[dict, list[np.ndarray]]]:
    from scenes.generate import generate
    from core.config import compose_config

    cfg = compose_config("generate", ["house.max_rooms=6"])
    root = tmp_path_factory.mktemp("instr_houses")
    rng = np.random.default_rng(0)
    out = []
    for s in SEEDS:
        d = root / f"house_{s:04d}"
        generate(s, d, cfg)
        house = json.loads((d / "house.json").read_text())
        nav = NavGrid.load(d / "navgrid.npz")
        out.append((house, _r2r_paths(nav, rng, PATHS_PER_HOUSE)))
    return out


def _generate(small_houses, style="r2r", seed=1):
    rng = np.random.default_rng(seed)
    res = []
    for hi, (house, paths) in enumerate(small_houses):
        for pi, p in enumerate(paths):
            res.append((hi, pi, describe(house, p, rng, style=style)))
    return res


@pytest.fixture(scope="session")
def r2r_set(small_houses):
    return _generate(small_houses, "r2r")


def test_paths_are_r2r_like(small_houses):
    n = sum(len(p) for _, p in small_houses)
    assert n >= 180
    for _, paths in small_houses:
        for p in paths:
            assert 5 <= len(p) <= 7
            assert 4.0 < np.linalg.norm(np.diff(p, axis=0), axis=1).sum() < 30.0


def test_tokenize():
    assert tokenize("Walk past the L-shaped sofa, then STOP.") == \
        ["walk", "past", "the", "l", "shaped", "sofa", ",", "then", "stop", "."]
    assert tokenize("  ") == []
    assert tokenize("Turn left; wait!") == ["turn", "left", ";", "wait", "!"]
    assert tokenize("room 2's door") == ["room", "2", "s", "door"]


def test_deterministic(small_houses):
    house, paths = small_houses[0]
    for style in STYLES:
        a = [describe(house, p, np.random.default_rng(5), style=style) for p in paths[:10]]
        b = [describe(house, p, np.random.default_rng(5), style=style) for p in paths[:10]]
        assert a == b
    texts = {describe(house, paths[0], np.random.default_rng(k)).text for k in range(8)}
    assert len(texts) > 1, "different rng states should give different wordings"


def test_landmarks_exist_and_are_named(r2r_set, small_houses):
    n_lm = 0
    for hi, _, ins in r2r_set:
        assert isinstance(ins, Instruction) and ins.style == "r2r"
        objs = {o["id"]: o for o in small_houses[hi][0]["objects"]}
        assert len(ins.landmarks) == len(ins.phrases)
        low = ins.text.lower()
        for oid, phrase in zip(ins.landmarks, ins.phrases):
            assert oid in objs
            names = referring_names(objs[oid])
            assert any(re.search(r"\b" + re.escape(nm) + r"\b", low) for nm in names), \
                (ins.text, objs[oid]["fine_name"])
            assert re.search(r"\b" + re.escape(phrase) + r"\b", low)
            n_lm += 1
    assert n_lm / len(r2r_set) > 1.0


def test_attribute_needed_is_justified(r2r_set, small_houses):
    colour_mat = set(COLOURS) | set(MATERIAL_WORDS.values())
    n_needed = 0
    for hi, _, ins in r2r_set:
        if not ins.attribute_needed:
            continue
        n_needed += 1
        house = small_houses[hi][0]
        objs = {o["id"]: o for o in house["objects"]}
        adj: dict[int, set[int]] = {}
        for d in house["doors"]:
            a, b = d["rooms"]
            if d["kind"] in ("door", "opening") and a >= 0 and b >= 0:
                adj.setdefault(a, set()).add(b)
                adj.setdefault(b, set()).add(a)
        ok = False
        for oid, phrase in zip(ins.landmarks, ins.phrases):
            o = objs[oid]
            at = o["attributes"]
            words = set(phrase.split()) & colour_mat
            if not words or not words & {at.get("colour"), at.get("material")}:
                continue
            rooms = {o["room"]} | adj.get(o["room"], set())
            others = [q for q in house["objects"] if q["id"] != oid and q["room"] in rooms
                      and ambiguity_class(q) == ambiguity_class(o)]
            if others:
                ok = True
        assert ok, ins
    assert n_needed > 0.03 * len(r2r_set), "the ambiguity rule never fired"


def test_language_stats_near_r2r(r2r_set):
    tg = load_targets()
    texts = [ins.text for _, _, ins in r2r_set]
    st = stats(texts, path_ids=[(h, p) for h, p, _ in r2r_set])
    w = st["words_per_instruction"]
    assert abs(w["mean"] - 26.3) < 4.0
    assert abs(w["tokens_with_punctuation_mean"] - 29.4) < 4.5
    assert abs(w["sentences_mean"] - 2.5) < 0.8
    sh = st["share"]
    assert abs(sh["stop"] - 0.527) < 0.12
    assert abs(sh["wait"] - 0.329) < 0.12
    assert abs(sh["turn left"] - 0.267) < 0.12
    assert abs(sh["turn right"] - 0.254) < 0.15
    for k in ("into", "through", "past", "on your left|right", "towards"):
        assert abs(sh[k] - tg["share"][k]) < 0.15, (k, sh[k])
    for k in ("in front of", "near", "next to", "between", "behind", "ordinal (first|second|third)"):
        assert 0.0 < sh[k] < tg["share"][k] + 0.12, (k, sh[k])
    at = st["attributes"]
    assert abs(at["colour_or_material_share"] - 0.219) < 0.1
    assert abs(at["colour_share"] - 0.142) < 0.1
    assert abs(at["material_share"] - 0.132) < 0.1
    assert abs(st["object_mentions_per_instruction"] - 2.4) < 0.8
    assert st["landmark_share_27_classes"]["door|doorway"] > 0.3
    # Sentence-opening verbs: walk first; the target's top 5 are all in our top 7.
    assert st["opening_verbs_rank"][0] == "walk"
    assert set(tg["opening_verbs_rank"][:5]) <= set(st["opening_verbs_rank"][:7])
    df = compare(st, tg)
    assert {"metric", "ours", "target", "abs_diff"} <= set(df.columns)
    assert len(df) > 40 and np.isfinite(df["abs_diff"]).all()


def test_styles_differ_in_length(small_houses, r2r_set):
    r2r = np.mean([len(tokenize(i.text)) for _, _, i in r2r_set])
    env = _generate(small_houses, "envdrop")
    rxr = _generate(small_houses, "rxr")
    env_w = np.mean([sum(t[0].isalnum() for t in tokenize(i.text)) for _, _, i in env])
    rxr_w = [sum(t[0].isalnum() for t in tokenize(i.text)) for _, _, i in rxr]
    assert env_w < r2r - 5
    assert all(" ." in i.text and i.text == i.text.lower() for _, _, i in env)
    assert 78 <= np.mean(rxr_w) <= 120
    assert np.percentile(rxr_w, 10) >= 60 and np.percentile(rxr_w, 90) <= 135
    with pytest.raises(ValueError):
        describe(small_houses[0][0], small_houses[0][1][0], np.random.default_rng(0), style="x")


def test_robust_to_degenerate_input(small_houses):
    house = small_houses[0][0]
    rng = np.random.default_rng(0)
    for p in (np.zeros((1, 2)), np.zeros((2, 2)), np.array([[50.0, 50.0], [60.0, 50.0]])):
        for style in STYLES:
            ins = describe(house, p, rng, style=style)
            assert ins.text and ins.text.strip()[-1] == "."
    ins = describe({"rooms": [], "doors": [], "objects": []}, np.array([[0, 0], [3, 0], [3, 3.0]]), rng)
    assert ins.landmarks == [] and ins.text
    # A given start heading opposite to the first edge makes the instruction start by turning.
    p = small_houses[0][1][0]
    h0 = float(np.arctan2(*(p[1] - p[0])[::-1]))
    t = describe(house, p, np.random.default_rng(3), start_heading=h0 + np.pi).text.lower()
    assert t.startswith("turn around")


def test_key_regex_and_targets(tmp_path, monkeypatch):
    assert key_regex("on your left|right").search("keep it on your right")
    assert not key_regex("on your left|right").search("on your way")
    assert key_regex("ordinal (first|second|third)").search("the second door")
    assert key_regex("door|doorway").search("a doorway")
    assert not key_regex("door|doorway").search("outdoor")
    assert key_regex("table|desk", plural=True).search("two tables")
    tg = load_targets()
    assert tg["share"]["stop"] == pytest.approx(0.527)
    pkg = Path(__file__).resolve().parents[1] / "suite" / "data" / "r2r_language_targets.json"
    assert json.loads(pkg.read_text()) == tg
    alt = tmp_path / "t.json"
    alt.write_text(json.dumps({"share": {"stop": 0.9}}))
    monkeypatch.setenv("SUITE_LANGUAGE_TARGETS", str(alt))
    assert load_targets()["share"]["stop"] == 0.9
    st = stats(["Walk past the table. Stop at the door.", "Turn left and wait."],
               targets=load_targets())
    assert st["share"]["stop"] == 0.5
    assert st["words_per_instruction"]["sentences_mean"] == 1.5
