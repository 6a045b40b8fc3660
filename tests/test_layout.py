"""Floor plans: rooms tile the house, doors sit on shared walls, every room is reachable."""

import itertools

import numpy as np
import pytest

from scenes.layout import MIN_WIDTH, generate_floorplan, reachable


@pytest.mark.parametrize("seed", range(12))
def test_floorplan_is_well_formed(seed):
    plan = generate_floorplan(np.random.default_rng(seed))
    assert 4 <= len(plan.rooms) <= 12
    rects = [r for _, r in plan.rooms]
    for a, b in itertools.combinations(rects, 2):
        overlap_x = min(a.x1, b.x1) - max(a.x0, b.x0)
        overlap_y = min(a.y1, b.y1) - max(a.y0, b.y0)
        assert overlap_x <= 1e-6 or overlap_y <= 1e-6, "rooms overlap"
    x0, y0 = min(r.x0 for r in rects), min(r.y0 for r in rects)
    x1, y1 = max(r.x1 for r in rects), max(r.y1 for r in rects)
    assert sum(r.area for r in rects) == pytest.approx((x1 - x0) * (y1 - y0), rel=1e-6), "rooms do not tile the house"
    for t, r in plan.rooms:
        assert min(r.w, r.h) >= MIN_WIDTH.get(t, 2.4) - 1e-6
    assert reachable(plan)
    for o in plan.openings:
        b = plan.boundaries[o.boundary]
        t = 0 if b.axis == "x" else 1
        assert b.lo - 1e-6 <= o.centre[t] - o.width / 2 and o.centre[t] + o.width / 2 <= b.hi + 1e-6
        if o.kind == "window":
            assert -1 in o.rooms, "windows only on exterior walls"
        else:
            assert -1 not in o.rooms and o.width >= 0.8


def test_floorplan_deterministic_and_varied():
    a = generate_floorplan(np.random.default_rng(5))
    b = generate_floorplan(np.random.default_rng(5))
    c = generate_floorplan(np.random.default_rng(6))
    assert [(t, r.x0, r.y0, r.x1, r.y1) for t, r in a.rooms] == [(t, r.x0, r.y0, r.x1, r.y1) for t, r in b.rooms]
    assert [(t, r.x0, r.y0) for t, r in a.rooms] != [(t, r.x0, r.y0) for t, r in c.rooms]


def test_room_count_bounds_are_checked():
    with pytest.raises(ValueError, match="min_rooms"):
        generate_floorplan(np.random.default_rng(0), min_rooms=3)
