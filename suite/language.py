"""Language statistics of instruction sets, compared with the public R2R statistics.

``stats(texts)`` measures the same quantities as ``r2r_language_targets.json`` (shares are
fractions of instructions containing a phrase, case-insensitive, with the synonyms the JSON key
lists); ``compare(stats, targets)`` puts them side by side; ``load_targets()`` reads the targets
(packaged copy in ``suite/data``, overridable with ``$SUITE_LANGUAGE_TARGETS``).
"""

from __future__ import annotations

import json
import os
import re
from collections import Counter
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from suite.instructions import tokenize

__all__ = ["stats", "compare", "load_targets", "key_regex", "DEFAULT_TARGETS"]

_PKG_TARGETS = Path(__file__).resolve().parent / "data" / "r2r_language_targets.json"
DEFAULT_TARGETS = _PKG_TARGETS

_OPENING_VERBS = ("walk", "turn", "go", "stop", "wait", "exit", "enter", "take", "continue",
                  "head", "move", "make", "keep", "leave", "proceed", "you", "then")


def load_targets(path: str | os.PathLike | None = None) -> dict:
    """Targets from ``path``, else ``$SUITE_LANGUAGE_TARGETS``, else the packaged copy."""
    cands = [path, os.environ.get("SUITE_LANGUAGE_TARGETS"), _PKG_TARGETS]
    for c in cands:
        if c and Path(c).is_file():
            with open(c) as f:
                return json.load(f)
    raise FileNotFoundError("r2r_language_targets.json not found (set $SUITE_LANGUAGE_TARGETS)")


def key_regex(key: str, plural: bool = False) -> re.Pattern:
    """The regex a targets key stands for.

    ``"ordinal (first|second|third)"`` -> the alternation in parentheses; ``"on your left|right"``
    -> ``on your (left|right)``; ``"door|doorway"`` -> either word; ``"turn left"`` -> the phrase.
    Whole words only; ``plural`` also accepts a trailing s / es (for nouns).
    """
    m = re.search(r"\(([^)]*)\)", key)
    body = m.group(1) if m else key
    suf = r"(?:e?s)?" if plural else ""
    if " " in body and "|" in body and not m:
        parts = []
        for w in body.split(" "):
            parts.append("(?:" + w + ")" if "|" in w else re.escape(w))
        pat = r"\s+".join(parts)
        return re.compile(r"\b" + pat + suf + r"\b")
    alts = [a.strip() for a in body.split("|")]
    pat = "|".join(r"\s+".join(re.escape(x) for x in a.split()) for a in alts)
    return re.compile(r"\b(?:" + pat + ")" + suf + r"\b")


def _share(texts: Sequence[str], rx: re.Pattern) -> float:
    if not texts:
        return 0.0
    return float(np.mean([rx.search(t) is not None for t in texts]))


def _sentences(text: str) -> int:
    parts = [p for p in re.split(r"[.!?;]+", text) if re.search(r"[a-z0-9]", p)]
    return max(1, len(parts))


def stats(instructions: Sequence[str], path_ids: Sequence[Any] | None = None,
          targets: dict | None = None) -> dict:
    """Statistics of a list of instruction texts, keyed like the targets JSON.

    ``path_ids`` (one per instruction) enables ``attributes.paths_with_colour_or_material``.
    """
    tg = targets if targets is not None else load_targets()
    low = [t.lower() for t in instructions]
    toks = [tokenize(t) for t in low]
    words = [[w for w in ts if w[0].isalnum()] for ts in toks]
    out: dict[str, Any] = {}
    out["n_instructions"] = len(low)
    out["words_per_instruction"] = {
        "mean": float(np.mean([len(w) for w in words])) if words else 0.0,
        "tokens_with_punctuation_mean": float(np.mean([len(t) for t in toks])) if toks else 0.0,
        "sentences_mean": float(np.mean([_sentences(t) for t in low])) if low else 0.0,
    }
    wc = Counter(w for ws in words for w in ws)
    out["vocabulary"] = {"train_words": len(wc), "seen_5_or_more": sum(1 for v in wc.values() if v >= 5)}
    # Sentence-opening verbs.
    opens = Counter()
    for t in low:
        for s in re.split(r"[.!?;]+", t):
            w = tokenize(s)
            if w and w[0][0].isalpha():
                opens[w[0]] += 1
    verbs = [v for v, _ in opens.most_common() if v in _OPENING_VERBS]
    out["opening_verbs_rank"] = verbs
    out["opening_verbs_counts"] = dict(opens.most_common(15))
    out["share"] = {k: _share(low, key_regex(k)) for k in tg.get("share", {})}
    out["rooms_share"] = {k: _share(low, key_regex(k, plural=True))
                          for k in tg.get("rooms_share", {})}
    lm27 = {k: key_regex(k, plural=True) for k in tg.get("landmark_share_27_classes", {})}
    lmo = {k: key_regex(k, plural=True) for k in tg.get("landmark_share_outside", {})}
    out["landmark_share_27_classes"] = {k: _share(low, r) for k, r in lm27.items()}
    out["landmark_share_outside"] = {k: _share(low, r) for k, r in lmo.items()}
    allrx = list(lm27.values()) + list(lmo.values())
    out["object_mentions_per_instruction"] = float(np.mean(
        [sum(len(r.findall(t)) for r in allrx) for t in low])) if low else 0.0
    colours = tg.get("colours_rank", [])
    materials = tg.get("materials_rank", [])
    sizes = tg.get("size_shape_rank", [])
    crx = re.compile(r"\b(?:" + "|".join(map(re.escape, colours)) + r")\b") if colours else None
    mrx = re.compile(r"\b(?:" + "|".join(map(re.escape, materials)) + r")\b") if materials else None
    srx = re.compile(r"\b(?:" + "|".join(map(re.escape, sizes)) + r")\b") if sizes else None
    has_c = np.array([bool(crx and crx.search(t)) for t in low], bool)
    has_m = np.array([bool(mrx and mrx.search(t)) for t in low], bool)
    has_s = np.array([bool(srx and srx.search(t)) for t in low], bool)
    attrs = {
        "colour_share": float(has_c.mean()) if low else 0.0,
        "material_share": float(has_m.mean()) if low else 0.0,
        "colour_or_material_share": float((has_c | has_m).mean()) if low else 0.0,
        "with_size_or_shape_share": float((has_c | has_m | has_s).mean()) if low else 0.0,
    }
    if path_ids is not None:
        if len(path_ids) != len(low):
            raise ValueError("path_ids must have one entry per instruction")
        per: dict[Any, bool] = {}
        for pid, h in zip(path_ids, has_c | has_m):
            per[pid] = per.get(pid, False) or bool(h)
        attrs["paths_with_colour_or_material"] = float(np.mean(list(per.values()))) if per else 0.0
    out["attributes"] = attrs

    def rank(words_: Sequence[str]) -> list[str]:
        c = Counter()
        for t in low:
            for w in words_:
                c[w] += len(re.findall(r"\b" + re.escape(w) + r"\b", t))
        return [w for w, k in c.most_common() if k > 0]

    out["colours_rank"] = rank(colours)
    out["materials_rank"] = rank(materials)
    out["size_shape_rank"] = rank(sizes)
    return out


def _spearman(ours: Sequence[str], target: Sequence[str]) -> float:
    """Spearman correlation of the target items' ranks in ours (missing items rank last)."""
    t = list(target)
    if len(t) < 2:
        return float("nan")
    pos = {w: i for i, w in enumerate(ours)}
    r_o = np.array([pos.get(w, len(ours) + len(t)) for w in t], float)
    r_o = np.argsort(np.argsort(r_o, kind="stable"), kind="stable").astype(float)
    r_t = np.arange(len(t), dtype=float)
    return float(np.corrcoef(r_o, r_t)[0, 1])


def compare(st: dict, targets: dict) -> pd.DataFrame:
    """One row per metric present in both: metric, ours, target, abs_diff.

    Rank lists are compared by the Spearman correlation of the target order (target 1.0).
    """
    rows = []

    def add(name, o, t):
        rows.append({"metric": name, "ours": float(o), "target": float(t),
                     "abs_diff": abs(float(o) - float(t))})

    for group in ("words_per_instruction", "vocabulary", "share", "rooms_share",
                  "landmark_share_27_classes", "landmark_share_outside", "attributes"):
        tg = targets.get(group, {})
        og = st.get(group, {})
        for k, tv in tg.items():
            if k in og and isinstance(tv, (int, float)):
                add(f"{group}.{k}" if group not in ("share",) else f"share.{k}", og[k], tv)
    if "object_mentions_per_instruction" in targets and "object_mentions_per_instruction" in st:
        add("object_mentions_per_instruction", st["object_mentions_per_instruction"],
            targets["object_mentions_per_instruction"])
    for k in ("opening_verbs_rank", "colours_rank", "materials_rank", "size_shape_rank"):
        if k in targets and k in st:
            add(f"{k} (spearman)", _spearman(st[k], targets[k]), 1.0)
    return pd.DataFrame(rows, columns=["metric", "ours", "target", "abs_diff"])
