"""Hand-computed cases for every navigation metric."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from suite.metrics import (
    MEASURES, METRIC_NAMES, EpisodeRecord, aggregate, compute_all, dedup_consecutive, dtw)
from core.registry import UnknownName


def euclid(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == (2,) and b.shape == (2,), "geodesic must receive ground-plane xy"
    return float(np.linalg.norm(a - b))


def line(x0: float, x1: float, n: int, y: float = 0.0) -> np.ndarray:
    xs = np.linspace(x0, x1, n)
    return np.stack([xs, np.full(n, y), np.zeros(n)], axis=1)


def rec(traj, *, goal=(10.0, 0.0, 0.0), ref=None, geodesic=euclid, d0=None, stopped=True,
        steps=None, collisions=0, **kw) -> EpisodeRecord:
    traj = np.asarray(traj, dtype=float)
    goal = np.asarray(goal, dtype=float)
    if ref is None:
        ref = np.stack([traj[0], goal])
    if d0 is None:
        d0 = geodesic(traj[0][:2], goal[:2])
    if steps is None:
        steps = len(traj) - 1
    return EpisodeRecord(trajectory=traj, reference_path=ref, goal=goal, geodesic=geodesic,
                         d0=d0, stopped=stopped, steps=steps, collisions=collisions, **kw)


# -- TL ------------------------------------------------------------------------------------

def test_tl_straight_line():
    r = rec(line(0, 8, 33))  # 32 forward steps of 0.25 m
    assert MEASURES.get("TL")(r) == pytest.approx(8.0)


def test_tl_counts_back_and_forth_and_3d():
    traj = [(0, 0, 0), (3, 4, 0), (0, 0, 0), (0, 0, 2)]
    assert MEASURES.get("TL")(rec(traj)) == pytest.approx(5 + 5 + 2)


def test_tl_single_position_is_zero():
    assert MEASURES.get("TL")(rec([(1, 1, 0)])) == 0.0


# -- NE / SR / OS ----------------------------------------------------------------------------

def test_ne_is_final_geodesic_distance():
    r = rec(line(0, 8, 33))
    assert MEASURES.get("NE")(r) == pytest.approx(2.0)
    assert MEASURES.get("SR")(r) == 1.0


def test_ne_uses_geodesic_not_euclidean():
    # a wall forces a 2 m detour: geodesic = euclidean + 2
    r = rec(line(0, 8, 33), geodesic=lambda a, b: euclid(a, b) + 2.0)
    assert MEASURES.get("NE")(r) == pytest.approx(4.0)
    assert MEASURES.get("SR")(r) == 0.0


def test_success_threshold_is_strict():
    r = rec(line(0, 7, 29))  # ends exactly 3.0 m away
    assert MEASURES.get("NE")(r) == pytest.approx(3.0)
    assert MEASURES.get("SR")(r) == 0.0
    r2 = rec(line(0, 7.01, 29))
    assert MEASURES.get("SR")(r2) == 1.0


def test_not_stopped_is_not_success():
    r = rec(line(0, 10, 41), ref=line(0, 10, 41), stopped=False, steps=500)
    m = compute_all(r)
    assert m["NE"] == pytest.approx(0.0)
    assert m["OS"] == 1.0
    assert m["SR"] == 0.0 and m["SPL"] == 0.0 and m["SDTW"] == 0.0
    assert m["nDTW"] > 0.9  # path quality is still measured


def test_oracle_success_while_sr_false():
    # walk to 8 m (2 m from goal), then back to 2 m (8 m from goal), stop there
    traj = np.concatenate([line(0, 8, 33), line(7.75, 2, 24)])
    r = rec(traj)
    m = compute_all(r)
    assert m["OS"] == 1.0
    assert m["SR"] == 0.0
    assert m["NE"] == pytest.approx(8.0)
    assert m["TL"] == pytest.approx(8 + 6)


def test_oracle_success_includes_start():
    r = rec([(9, 0, 0), (5, 0, 0)])
    assert MEASURES.get("OS")(r) == 1.0
    assert MEASURES.get("SR")(r) == 0.0


def test_oracle_fails_when_never_near():
    assert MEASURES.get("OS")(rec(line(0, 6, 25))) == 0.0


def test_unreachable_goal_gives_inf_ne_and_no_success():
    def geo(a, b):
        # the final cell is cut off from the goal
        return math.inf if a[0] > 7.5 else euclid(a, b)

    r = rec(line(0, 9, 37), geodesic=geo, d0=10.0)
    m = compute_all(r)
    assert m["NE"] == math.inf
    assert m["SR"] == 0.0 and m["SPL"] == 0.0 and m["SDTW"] == 0.0
    assert m["OS"] == 1.0  # positions at x in (7, 7.5] were reachable and within 3 m
    assert not any(math.isnan(v) for v in m.values())


def test_everything_unreachable():
    r = rec(line(0, 9, 37), geodesic=lambda a, b: math.inf, d0=math.inf)
    m = compute_all(r)
    assert m["NE"] == math.inf and m["OS"] == 0.0 and m["SR"] == 0.0 and m["SPL"] == 0.0


# -- SPL -----------------------------------------------------------------------------------

def test_spl_shortest_path_is_sr():
    assert MEASURES.get("SPL")(rec(line(0, 8, 33))) == pytest.approx(1.0)


def test_spl_with_detour():
    # start (0,0) goal (10,0), d0 = 10; go up 3, across 9, down 3 -> TL = 15, ends 1 m off
    traj = np.array([(0, 0, 0), (0, 3, 0), (9, 3, 0), (9, 0, 0)], float)
    r = rec(traj)
    assert MEASURES.get("TL")(r) == pytest.approx(15.0)
    assert MEASURES.get("SR")(r) == 1.0
    assert MEASURES.get("SPL")(r) == pytest.approx(10 / 15)


def test_spl_uses_d0_not_recomputed():
    # d0 from the dataset (geodesic 12 m around a wall) beats TL 8 -> SPL capped at 1
    r = rec(line(0, 8, 33), d0=12.0)
    assert MEASURES.get("SPL")(r) == pytest.approx(1.0)
    r = rec(line(0, 8, 33), d0=4.0)
    assert MEASURES.get("SPL")(r) == pytest.approx(0.5)


def test_spl_zero_length_episode_at_goal():
    r = rec([(10, 0, 0)], d0=0.0, steps=1)
    assert MEASURES.get("SPL")(r) == 1.0


# -- DTW / nDTW / SDTW ---------------------------------------------------------------------

def naive_dtw(a, b) -> float:
    n, m = len(a), len(b)
    D = [[math.inf] * (m + 1) for _ in range(n + 1)]
    D[0][0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            c = float(np.linalg.norm(np.asarray(a[i - 1]) - np.asarray(b[j - 1])))
            D[i][j] = c + min(D[i - 1][j], D[i][j - 1], D[i - 1][j - 1])
    return D[n][m]


def test_dtw_hand_example_1():
    # cost rows: a0 [0, 2], a1 [1, 1], a2 [2, 0]; best warp (a0b0)(a1b0|a1b1)(a2b1) = 0+1+0
    a = [(0, 0, 0), (1, 0, 0), (2, 0, 0)]
    b = [(0, 0, 0), (2, 0, 0)]
    assert dtw(a, b) == pytest.approx(1.0)


def test_dtw_hand_example_2():
    # a = (0,0),(0,1); b = (1,0),(1,1),(1,2)
    # cost a0: [1, sqrt2, sqrt5]; a1: [sqrt2, 1, sqrt2]
    # D00=1, D11=1+1=2, D12=sqrt2+2 (via D11)
    a = [(0, 0, 0), (0, 1, 0)]
    b = [(1, 0, 0), (1, 1, 0), (1, 2, 0)]
    assert dtw(a, b) == pytest.approx(2 + math.sqrt(2))


def test_dtw_identical_is_zero_and_symmetric():
    p = line(0, 5, 11)
    assert dtw(p, p) == 0.0
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(7, 3)), rng.normal(size=(4, 3))
    assert dtw(a, b) == pytest.approx(dtw(b, a))


@pytest.mark.parametrize("n,m", [(1, 1), (1, 5), (5, 1), (6, 9), (13, 4)])
def test_dtw_matches_naive(n, m):
    rng = np.random.default_rng(n * 100 + m)
    a, b = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
    assert dtw(a, b) == pytest.approx(naive_dtw(a, b))


def test_ndtw_hand_example():
    traj = [(0, 0, 0), (1, 0, 0), (2, 0, 0)]
    ref = [(0, 0, 0), (2, 0, 0)]
    r = rec(traj, goal=(2, 0, 0), ref=ref)
    assert MEASURES.get("nDTW")(r) == pytest.approx(math.exp(-1.0 / (2 * 3.0)))
    assert MEASURES.get("SDTW")(r) == pytest.approx(math.exp(-1.0 / 6.0))


def test_ndtw_respects_success_distance():
    traj = [(0, 0, 0), (1, 0, 0), (2, 0, 0)]
    ref = [(0, 0, 0), (2, 0, 0)]
    r = rec(traj, goal=(2, 0, 0), ref=ref, success_distance=0.5)
    assert MEASURES.get("nDTW")(r) == pytest.approx(math.exp(-1.0 / (2 * 0.5)))


def test_ndtw_drops_consecutive_duplicates():
    # turning in place repeats positions; with duplicates kept DTW would add a0-b1 costs
    traj = [(0, 0, 0), (0, 0, 0), (0, 0, 0), (1, 0, 0), (1, 0, 0), (2, 0, 0)]
    ref = [(0, 0, 0), (2, 0, 0)]
    r = rec(traj, goal=(2, 0, 0), ref=ref)
    assert MEASURES.get("nDTW")(r) == pytest.approx(math.exp(-1.0 / 6.0))
    # sanity: without dropping, the value would differ (duplicates of (1,0,0) add cost 1)
    assert naive_dtw(traj, ref) > 1.0


def test_dedup_keeps_revisits_and_drops_jitter():
    pts = np.array([(0, 0, 0), (0, 0, 0), (1, 0, 0), (0, 0, 0), (0, 0, 1e-5)], float)
    out = dedup_consecutive(pts)
    np.testing.assert_array_equal(out, [(0, 0, 0), (1, 0, 0), (0, 0, 0)])


def test_ndtw_perfect_path_is_one_and_far_path_low():
    ref = line(0, 10, 41)
    assert MEASURES.get("nDTW")(rec(ref, ref=ref)) == pytest.approx(1.0)
    far = line(0, 10, 41, y=20.0)
    v = MEASURES.get("nDTW")(rec(far, ref=ref, stopped=False))
    assert v == pytest.approx(math.exp(-20.0 * 41 / (41 * 3.0)))
    assert MEASURES.get("SDTW")(rec(far, ref=ref, stopped=False)) == 0.0


# -- counts, compute_all, registry ---------------------------------------------------------

def test_steps_and_collisions():
    m = compute_all(rec(line(0, 8, 33), steps=40, collisions=3))
    assert m["steps"] == 40.0 and m["collisions"] == 3.0


def test_compute_all_default_names_and_subset():
    r = rec(line(0, 8, 33))
    m = compute_all(r)
    assert list(m) == list(METRIC_NAMES)
    assert compute_all(r, names=["SR", "TL"]) == {"SR": 1.0, "TL": pytest.approx(8.0)}


def test_unknown_measure_lists_registered():
    with pytest.raises(UnknownName) as info:
        compute_all(rec(line(0, 8, 33)), names=["SR", "SPLL"])
    msg = str(info.value)
    assert "unknown measure 'SPLL'" in msg
    for name in METRIC_NAMES:
        assert name in msg


def test_duplicate_measure_rejected():
    with pytest.raises(ValueError, match="duplicate measure 'SR'"):
        MEASURES.register("SR")(lambda r: 0.0)


def test_geodesic_queried_once_per_distinct_position():
    calls = []

    def geo(a, b):
        calls.append(tuple(a))
        return euclid(a, b)

    traj = np.concatenate([line(0, 8, 33), np.repeat(line(8, 8, 1), 5, axis=0)])
    compute_all(rec(traj, geodesic=geo, d0=10.0))
    assert len(calls) == 33


@pytest.mark.parametrize("field,kwargs", [
    ("trajectory", dict(traj=np.zeros((3, 2)), ref=line(0, 1, 2), d0=1.0)),
    ("goal", dict(traj=line(0, 1, 3), goal=(1, 2), ref=line(0, 1, 2), d0=1.0)),
    ("reference_path", dict(traj=line(0, 1, 3), ref=np.zeros((0, 3)))),
    ("d0", dict(traj=line(0, 1, 3), d0=-1.0)),
    ("steps", dict(traj=line(0, 1, 3), steps=-2)),
])
def test_bad_record_names_field(field, kwargs):
    traj = kwargs.pop("traj")
    with pytest.raises(ValueError, match=f"EpisodeRecord.{field}"):
        rec(traj, **kwargs)


# -- aggregate -----------------------------------------------------------------------------

def test_aggregate_means_and_fractions():
    good = compute_all(rec(line(0, 8, 33)))                      # success, SPL 1
    bad = compute_all(rec(line(0, 4, 17), stopped=True))         # NE 6, fail
    detour = compute_all(rec(np.array([(0, 0, 0), (0, 3, 0), (9, 3, 0), (9, 0, 0)], float)))
    agg = aggregate([good, bad, detour])
    assert agg["num_episodes"] == 3
    assert agg["SR"] == pytest.approx(2 / 3)
    assert agg["OS"] == pytest.approx(2 / 3)
    assert agg["SPL"] == pytest.approx((1 + 0 + 10 / 15) / 3)
    assert agg["NE"] == pytest.approx((2 + 6 + 1) / 3)
    assert agg["TL"] == pytest.approx((8 + 4 + 15) / 3)
    for k in ("OS", "SR", "SPL", "nDTW", "SDTW"):
        assert 0.0 <= agg[k] <= 1.0
    assert set(agg) == set(METRIC_NAMES) | {"num_episodes"}


def test_aggregate_errors():
    with pytest.raises(ValueError, match="no episodes"):
        aggregate([])
    with pytest.raises(ValueError, match="'ep2' has no metric 'SR'"):
        aggregate([{"SR": 1.0, "TL": 1.0}, {"episode_id": "ep2", "TL": 1.0}])


def test_metrics_deterministic():
    rng = np.random.default_rng(3)
    traj = np.cumsum(rng.normal(scale=0.25, size=(60, 3)) * [1, 1, 0], axis=0)
    ref = line(0, 10, 5)
    a = compute_all(rec(traj, ref=ref))
    b = compute_all(rec(traj.copy(), ref=ref.copy()))
    assert a == b
    assert all(isinstance(v, float) for v in itertools.chain(a.values()))
