"""Numbers reported in the WS-MGMap paper (Chen et al., NeurIPS 2022), as reference rows.

They come from the paper's tables (Table 1 ``tab:result``, the leaderboard table
``tab:leaderboard``, the ablation tables ``tab:map_type``, ``tab:aux_task``, ``tab:layer``,
the appendix hallucination / DAgger / RxR tables) and from the text of section 4
(localisation IoU 36.7 / 32.3 / 6.9% and waypoints in the path area 61.2 / 57.0 / 55.1% for the
full model / without the fine-grained map / without the auxiliary task; docs/design.md
"Reference points"). They were measured on
Matterport3D under Habitat, not on our MuJoCo houses, so the tables print them only as
separately labelled reference rows ("paper: ..."), never ranked against our runs.

All rates are percentages as printed in the paper; TL and NE are metres. A metric the paper
does not report is simply absent from the row's dict.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = [
    "ABLATIONS",
    "LOCALISATION",
    "PAPER_LABEL",
    "RXR_VAL_UNSEEN",
    "TABLE1",
    "TEST",
    "Metrics",
]

#: One row of paper numbers: metric name -> value (percent for rates, metres for TL/NE).
Metrics = Mapping[str, float]

#: How reference rows are labelled in every table.
PAPER_LABEL = "paper: {}"


def _m(tl: float, ne: float, os_: float, sr: float, spl: float) -> dict[str, float]:
    return {"TL": tl, "NE": ne, "OS": os_, "SR": sr, "SPL": spl}


#: Table 1 (``tab:result``): method -> split -> metrics. Only the methods without panoramic
#: input that the project reimplements or compares with directly.
TABLE1: dict[str, dict[str, dict[str, float]]] = {
    "Seq2Seq": {"val_seen": _m(9.37, 7.02, 46.0, 33.0, 31.0),
                "val_unseen": _m(9.32, 7.77, 37.0, 25.0, 22.0)},
    "CMA": {"val_seen": _m(9.26, 7.12, 46.0, 37.0, 35.0),
            "val_unseen": _m(8.64, 7.37, 40.0, 32.0, 30.0)},
    "LAW": {"val_seen": _m(9.34, 6.35, 49.0, 40.0, 37.0),
            "val_unseen": _m(8.89, 6.83, 44.0, 35.0, 31.0)},
    "CM2": {"val_seen": _m(12.05, 6.10, 50.7, 42.9, 34.8),
            "val_unseen": _m(11.54, 7.02, 41.5, 34.3, 27.6)},
    "WS-MGMap": {"val_seen": _m(10.12, 5.65, 51.7, 46.9, 43.4),
                 "val_unseen": _m(10.00, 6.28, 47.6, 38.9, 34.3)},
}

#: The VLN-CE leaderboard table (``tab:leaderboard``), test-unseen, non-panoramic entries.
TEST: dict[str, dict[str, float]] = {
    "VIRL_Team": _m(8.85, 7.91, 36.0, 28.0, 25.0),
    "CM2": _m(13.85, 7.74, 39.0, 31.0, 24.0),
    "WS-MGMap": _m(12.30, 7.11, 45.0, 35.0, 28.0),
}

_FULL = _m(10.00, 6.28, 47.6, 38.9, 34.3)

#: Ablations on val-unseen: table key -> variant string -> metrics. The variant strings are
#: the ones our WS-MGMap runs use (``cfg.variant``); the full model appears in every table.
ABLATIONS: dict[str, dict[str, dict[str, float]]] = {
    "map": {"map=none": _m(11.66, 7.20, 36.8, 26.5, 21.4),
            "map=fine": _m(10.11, 7.11, 41.1, 31.6, 28.2),
            "map=semantic": _m(10.89, 6.80, 42.2, 33.3, 28.2),
            "map=multi": dict(_FULL)},
    "aux": {"aux=none": _m(10.24, 6.68, 41.7, 33.1, 29.0),
            "aux=hard": _m(9.36, 6.36, 43.6, 35.2, 32.3),
            "aux=soft": dict(_FULL)},
    "feature_layer": {"feature_layer=first": _m(9.14, 6.29, 39.6, 32.1, 28.6),
                      "feature_layer=classification": _m(9.05, 6.49, 40.2, 33.3, 29.6),
                      "feature_layer=last": dict(_FULL)},
    "hallucination": {"hallucination=false": _m(10.05, 6.51, 44.9, 37.3, 33.2),
                      "hallucination=true": dict(_FULL)},
    "dagger": {"dagger=false": _m(7.9, 7.61, 30.0, 24.6, 22.5),
               "dagger=true": dict(_FULL)},
}

#: Appendix RxR table (``tab:rxr-result``), val-unseen columns (our rxr_val_unseen split is
#: built from unseen houses).
RXR_VAL_UNSEEN: dict[str, dict[str, float]] = {
    "LAW pano": _m(4.62, 11.04, 16.0, 10.0, 9.0),
    "LAW step": _m(4.01, 10.87, 21.0, 8.0, 8.0),
    "WS-MGMap": _m(10.80, 9.83, 29.8, 15.0, 12.1),
}

#: Section 4 figures: instruction-relevant localisation IoU (top 10% cells) and the share of
#: predicted waypoints inside the ground-truth path area, for the full model, the variant
#: without the fine-grained map (semantic map only) and the one without the auxiliary task.
LOCALISATION: dict[str, dict[str, float]] = {
    "default": {"loc_iou": 36.7, "waypoint_in_path": 61.2},
    "map=semantic": {"loc_iou": 32.3, "waypoint_in_path": 57.0},
    "aux=none": {"loc_iou": 6.9, "waypoint_in_path": 55.1},
}
