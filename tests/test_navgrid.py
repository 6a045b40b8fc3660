"""Tests for scenes.navgrid: rasterisation conventions, erosion, components, geodesics, paths,
height band, semantic top-down maps and persistence. Synthetic scenes only (no MuJoCo)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from scenes.categories import CLASS_ID
from scenes.navgrid import NavGrid, build_navgrid, grid_for, semantic_topdown

RES = 0.05
R = 0.1


def box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> np.ndarray:
    """The 8 corners of an axis-aligned box (a convex collision part)."""
    return np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], float)


def floor_rect(x0: float, x1: float, y0: float, y1: float, z: float = 0.0) -> np.ndarray:
    """Two upward-facing triangles covering a rectangle."""
    return np.array([[[x0, y0, z], [x1, y0, z], [x1, y1, z]],
                     [[x0, y0, z], [x1, y1, z], [x0, y1, z]]], float)


def room(obstacles=(), **kw) -> NavGrid:
    return build_navgrid(floor_rect(0, 4, 0, 4), list(obstacles), 0.0, robot_radius=R,
                         resolution=RES, **kw)


def path_length(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def assert_path_on_free(g: NavGrid, p: np.ndarray) -> None:
    """Every point sampled at <= half-cell spacing along every segment is navigable."""
    for q0, q1 in zip(p[:-1], p[1:]):
        n = max(1, int(np.ceil(np.hypot(*(q1 - q0)) / (0.5 * g.resolution))))
        t = np.linspace(0, 1, n + 1)[:, None]
        pts = q0 + t * (q1 - q0)
        assert np.all(g.is_navigable(pts)), f"segment {q0} -> {q1} leaves the free space"


def detour_around_disc(a: np.ndarray, b: np.ndarray, c: np.ndarray, rho: float) -> float:
    """Shortest a -> b length that must pass around the far side of a disc (centre c, radius rho).

    Models going round a wall end that blocks the chord a-b: tangent, arc over the far side of
    the disc (the reflex angle at c), tangent.
    """
    da, db = np.hypot(*(a - c)), np.hypot(*(b - c))
    ta, tb = np.sqrt(da ** 2 - rho ** 2), np.sqrt(db ** 2 - rho ** 2)
    ang = 2 * np.pi - np.arccos(np.dot(a - c, b - c) / (da * db))
    arc = ang - np.arccos(rho / da) - np.arccos(rho / db)
    return float(ta + tb + rho * max(arc, 0.0))


def two_rooms(door: float | None) -> NavGrid:
    """4x4 m room split at x = 2 by a 2 cm wall, with an optional centred doorway."""
    if door is None:
        walls = [box(1.99, 2.01, 0, 4, 0, 2.5)]
    else:
        y0, y1 = 2 - door / 2, 2 + door / 2
        walls = [box(1.99, 2.01, 0, y0, 0, 2.5), box(1.99, 2.01, y1, 4, 0, 2.5)]
    return room(walls)


# ------------------------------------------------------------------------------------------

def test_empty_room_floor_cells_and_eroded_area():
    g = room()
    assert g.floor.sum() == 80 * 80
    rows, cols = np.nonzero(g.floor)
    assert rows.max() - rows.min() + 1 == 80 and cols.max() - cols.min() + 1 == 80
    assert not g.occupied.any()
    assert g.area() == pytest.approx((4 - 2 * R) ** 2, rel=0.02)
    assert g.components.max() == 1 and g.area(1) == g.area()
    # Margin cells around the floor are not floor.
    assert g.shape == (100, 100)
    assert not g.is_navigable(np.array([-0.2, 2.0]))
    assert g.is_navigable(np.array([2.0, 2.0]))
    assert not g.is_navigable(np.array([0.05, 2.0]))  # within the robot radius of the edge


def test_world_cell_roundtrip():
    g = room()
    rng = np.random.default_rng(1)
    ij = rng.integers(0, 100, size=(50, 2))
    assert np.array_equal(g.world_to_cell(g.cell_to_world(ij)), ij)
    xy = rng.uniform(-0.5, 4.5, size=(7, 3, 2))
    ij2 = g.world_to_cell(xy)
    assert ij2.shape == (7, 3, 2)
    # The cell centre is within half a cell of the point on each axis.
    assert np.all(np.abs(g.cell_to_world(ij2) - xy) <= RES / 2 + 1e-12)
    # Row grows with y, column with x.
    assert tuple(g.world_to_cell(np.array([g.origin[0] + 0.01, g.origin[1] + 0.26]))) == (5, 0)


def test_box_obstacle_leaves_exact_ring():
    g = room([box(1.5, 2.5, 1.5, 2.5, 0.0, 1.0)])
    # Occupied: exactly the 20x20 cells under the (cell-aligned) box.
    centres = g.cell_to_world(np.stack(np.indices(g.shape), -1))
    x, y = centres[..., 0], centres[..., 1]
    in_box = (x > 1.5) & (x < 2.5) & (y > 1.5) & (y < 2.5)
    assert np.array_equal(g.occupied, in_box)
    assert not g.is_navigable(np.array([2.0, 2.0]))
    # Independent brute-force expectation of the free set from the geometry.
    blocked = ~((x > 0) & (x < 4) & (y > 0) & (y < 4)) | in_box
    bp = centres[blocked]
    cand = centres[~blocked]
    d2 = ((cand[:, None, :] - bp[None, :, :]) ** 2).sum(-1).min(1)
    expected = np.zeros(g.shape, bool)
    expected[~blocked] = d2 > R ** 2 + 1e-12
    assert np.array_equal(g.free, expected)
    # The free region is one ring that surrounds the box on every side.
    assert g.components.max() == 1
    for p in ([1.3, 2.0], [2.7, 2.0], [2.0, 1.3], [2.0, 2.7]):
        assert g.is_navigable(np.array(p))
    for p in ([1.42, 2.0], [2.0, 2.58]):      # within r of the box face
        assert not g.is_navigable(np.array(p))


def test_wall_splits_room_into_two_components():
    g = two_rooms(door=None)
    assert g.components.max() == 2
    assert g.area(1) == pytest.approx(g.area(2), rel=0.05)
    a, b = np.array([1.0, 2.0]), np.array([3.0, 2.0])
    assert g.geodesic_distance(a, b) == np.inf
    assert np.isinf(g.geodesic_field(b)[tuple(g.world_to_cell(a))])
    with pytest.raises(ValueError):
        g.shortest_path(a, b)
    # Within one side it is reachable and straight.
    c = np.array([1.0, 3.0])
    assert g.geodesic_distance(a, c) == pytest.approx(1.0, abs=1e-9)


def test_doorway_detour_geodesic_and_path():
    g = two_rooms(door=0.8)
    assert g.components.max() == 1
    a, b = np.array([1.0, 0.5]), np.array([3.0, 0.5])
    eucl = 2.0
    d = g.geodesic_distance(a, b)
    # Analytical detour: around the lower door jamb (wall end at y = 1.6) with clearance r.
    analytic = detour_around_disc(a, b, np.array([2.0, 1.6]), R)
    assert d > 1.4 * eucl
    # Never shorter than the continuous optimum; the grid's conservative rasterisation and
    # cell-centre erosion add roughly one cell of clearance, hence the tolerance.
    assert analytic - RES < d < 1.05 * analytic + RES, (d, analytic)
    assert d == pytest.approx(g.geodesic_distance(b, a), rel=0.02, abs=RES)
    p = g.shortest_path(a, b)
    assert np.array_equal(p[0], a) and np.array_equal(p[-1], b)
    assert_path_on_free(g, p)
    assert abs(path_length(p) - d) <= 0.03 * d + RES
    # The path passes through the doorway.
    crossing = p[np.argmin(np.abs(p[:, 0] - 2.0))]
    assert 1.6 < crossing[1] < 2.4 or np.any((p[:, 1] > 1.6) & (p[:, 1] < 2.4))


def test_field_values_and_cache():
    g = room()
    goal = np.array([2.0, 2.0])
    f = g.geodesic_field(goal)
    assert f.dtype == np.float32 and f.shape == g.shape
    gi = tuple(g.world_to_cell(goal))
    assert f[gi] == 0.0
    assert np.all(np.isinf(f[~g.free]))
    # Open room: geodesic == Euclidean from the goal cell centre (FMM, within 2% + 1 cell).
    centres = g.cell_to_world(np.argwhere(g.free))
    gc = g.cell_to_world(np.array(gi))
    eu = np.hypot(*(centres - gc).T)
    fv = f[g.free]
    assert np.all(np.abs(fv - eu) <= 0.02 * eu + RES)
    assert g.geodesic_field(goal + 0.01) is f          # same goal cell -> cached field
    # A non-navigable goal is snapped first.
    f2 = g.geodesic_field(np.array([-0.3, 2.0]))
    assert np.isfinite(f2[g.free]).all()
    assert np.min(f2) == 0.0 and g.free[np.unravel_index(np.argmin(f2), g.shape)]


def test_shortest_path_around_box():
    g = room([box(1.5, 2.5, 1.0, 3.0, 0.0, 1.0)])
    a, b = np.array([0.6, 2.0]), np.array([3.4, 2.1])
    d = g.geodesic_distance(a, b)
    assert d > np.hypot(*(b - a)) + 0.5
    p = g.shortest_path(a, b)
    assert np.array_equal(p[0], a) and np.array_equal(p[-1], b)
    assert_path_on_free(g, p)
    assert abs(path_length(p) - d) <= 0.03 * d + RES
    # Straight line of sight: the path is the segment itself.
    q = g.shortest_path(np.array([0.5, 0.5]), np.array([3.5, 0.5]))
    assert q.shape == (2, 2)


def test_rug_and_overhead_objects_do_not_block():
    empty = room()
    rug = box(0.5, 3.5, 0.5, 3.5, 0.0, 0.01)
    lamp = box(1.5, 2.5, 1.5, 2.5, 1.8, 2.0)
    ceiling = box(-0.5, 4.5, -0.5, 4.5, 2.6, 2.7)
    g = room([rug, lamp, ceiling])
    assert not g.occupied.any()
    assert np.array_equal(g.free, empty.free)
    # Sanity check that the same box does block once it reaches into the band.
    g2 = room([box(1.5, 2.5, 1.5, 2.5, 1.0, 2.0)])
    assert g2.occupied.sum() == 400


def table_parts() -> list[np.ndarray]:
    """A 1.3 m square table: top 0.72-0.76 m, four 5 cm legs 1.2 m apart (centre at 2, 2)."""
    parts = [box(1.35, 2.65, 1.35, 2.65, 0.72, 0.76)]
    for cx in (1.4, 2.6):
        for cy in (1.4, 2.6):
            parts.append(box(cx - 0.025, cx + 0.025, cy - 0.025, cy + 0.025, 0.0, 0.72))
    return parts


def test_table_blocks_with_default_band_but_not_low_band():
    centre = np.array([2.0, 2.0])
    g = room(table_parts())
    assert g.occupied[tuple(g.world_to_cell(centre))]
    assert not g.is_navigable(centre)
    low = room(table_parts(), height_band=(0.03, 0.5))
    assert not low.occupied[tuple(low.world_to_cell(centre))]
    assert low.is_navigable(centre)
    for cx in (1.4, 2.6):
        for cy in (1.4, 2.6):
            leg = np.array([cx, cy])
            assert low.occupied[tuple(low.world_to_cell(leg))]
            assert not low.is_navigable(leg)
    assert low.components.max() == 1


def test_slab_clipping_of_a_slanted_part():
    # A tetrahedron-like wedge whose footprint shrinks with height: above 1.5 m it is narrow.
    # Apex far to the right but only above the band -> the footprint stops where z hits 1.5.
    verts = np.array([[1.0, 1.0, 0.0], [1.0, 3.0, 0.0], [1.2, 2.0, 0.0], [3.5, 2.0, 3.0]])
    g = room([verts])
    # x where the edge from (1.2..1.0, z=0) to the apex reaches z=1.5: ~2.25 -> occupied there,
    # but not at x = 3.2 (that part of the wedge is above the band).
    assert g.occupied[tuple(g.world_to_cell(np.array([2.1, 2.0])))]
    assert not g.occupied[tuple(g.world_to_cell(np.array([3.2, 2.0])))]


def test_thin_rotated_wall_still_blocks():
    # A 1 cm thick diagonal wall must leave no diagonal gap for the robot's centre.
    th = np.deg2rad(37.0)
    c, s = np.cos(th), np.sin(th)
    corners = []
    for dx in (-3.0, 3.0):
        for dy in (-0.005, 0.005):
            for z in (0.0, 2.5):
                corners.append([2 + c * dx - s * dy, 2 + s * dx + c * dy, z])
    g = room([np.array(corners)])
    assert g.components.max() == 2


def test_snap_and_sample_free():
    g = room([box(1.5, 2.5, 1.5, 2.5, 0.0, 1.0)])
    p = g.snap(np.array([2.0, 2.0]))
    assert g.is_navigable(p)
    assert np.allclose(p, g.cell_to_world(g.world_to_cell(p)))
    # Distance to the nearest free cell centre from the box centre: box half-size + r + 1 cell.
    assert np.hypot(*(p - 2.0)) == pytest.approx(0.5 + R + RES / 2, abs=RES)
    q = g.snap(np.array([[2.0, 3.0], [3.0, 3.0]]))
    assert q.shape == (2, 2) and np.all(g.is_navigable(q))
    assert np.allclose(g.snap(np.array([[3.0, 3.0]])), g.cell_to_world(np.array([[70, 70]])))
    rng = np.random.default_rng(0)
    pts = g.sample_free(rng, 500)
    assert pts.shape == (500, 2) and np.all(g.is_navigable(pts))
    assert len(np.unique(g.world_to_cell(pts), axis=0)) > 300
    with pytest.raises(ValueError):
        g.sample_free(rng, 1, component=7)


def test_diagonal_pinch_is_reached_by_field():
    # Free cells touching only diagonally are one 8-connected component; the field (FMM is
    # 4-connected) must still reach across.
    g = room()
    free = np.zeros(g.shape, bool)
    free[10:20, 10:20] = True
    free[20:30, 20:30] = True       # touches the first block only at a corner
    g.free = free
    g.components = np.where(free, 1, 0).astype(np.int32)
    f = g.geodesic_field(g.cell_to_world(np.array([12, 12])))
    assert np.isfinite(f[free]).all()
    p = g.shortest_path(g.cell_to_world(np.array([12, 12])), g.cell_to_world(np.array([27, 27])))
    assert np.array_equal(g.world_to_cell(p[-1]), [27, 27])


def test_semantic_topdown_height_order_and_skips():
    floor_piece = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0]], float)
    table = box(1.5, 2.5, 1.5, 2.5, 0.72, 0.76)
    ceiling = np.array([[0, 0, 2.6], [4, 0, 2.6], [4, 4, 2.6], [0, 4, 2.6]], float)
    origin, shape, res = (-1.0, -1.0), (50, 50), 0.12
    pieces = [(table, CLASS_ID["table"], 7), (floor_piece, CLASS_ID["free_space"], 1),
              (ceiling, CLASS_ID["structure"], 2)]
    cls, ids = semantic_topdown(pieces, origin, shape, res, floor_z=0.0)
    assert cls.dtype == np.uint8 and ids.dtype == np.int32 and cls.shape == shape

    def at(x, y):
        j, i = int((x - origin[0]) // res), int((y - origin[1]) // res)
        return int(cls[i, j]), int(ids[i, j])

    assert at(2.0, 2.0) == (CLASS_ID["table"], 7)          # table above floor wins
    assert at(0.5, 0.5) == (CLASS_ID["free_space"], 1)
    assert at(-0.5, -0.5) == (CLASS_ID["void"], -1)         # nothing painted
    assert at(4.8, 4.8) == (0, -1)
    assert 2 not in ids and CLASS_ID["structure"] not in cls  # ceiling skipped
    assert np.array_equal(cls == 0, ids == -1)
    # A piece that straddles the cut keeps only its lower vertices.
    tall = box(3.0, 3.5, 3.0, 3.5, 0.0, 2.4)
    cls2, _ = semantic_topdown([(tall, CLASS_ID["cabinet"], 3)], origin, shape, res, 0.0)
    assert (cls2 == CLASS_ID["cabinet"]).sum() > 0


def test_grid_for_covers_navgrid():
    g = room()
    origin, shape = grid_for(g, 0.12)
    assert origin == g.origin
    assert shape[0] * 0.12 >= g.shape[0] * g.resolution - 1e-9
    assert (shape[0] - 1) * 0.12 < g.shape[0] * g.resolution
    assert shape == (42, 42)


def test_save_load_roundtrip(tmp_path):
    g = two_rooms(door=0.8)
    path = tmp_path / "grid.npz"
    g.save(path)
    h = NavGrid.load(path)
    assert h.resolution == g.resolution and h.origin == g.origin
    assert h.floor_z == g.floor_z and h.robot_radius == g.robot_radius
    for k in ("floor", "occupied", "free", "components"):
        assert np.array_equal(getattr(h, k), getattr(g, k)), k
        assert getattr(h, k).dtype == getattr(g, k).dtype, k
    a, b = np.array([1.0, 0.5]), np.array([3.0, 0.5])
    assert h.geodesic_distance(a, b) == g.geodesic_distance(a, b)


def test_load_errors_name_file_and_key(tmp_path):
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(b"this is not a zip file" * 10)
    with pytest.raises(ValueError, match="corrupt.npz"):
        NavGrid.load(bad)
    with pytest.raises(ValueError, match="nothere.npz"):
        NavGrid.load(tmp_path / "nothere.npz")
    g = room()
    full = tmp_path / "full.npz"
    g.save(full)
    with np.load(full) as z:
        d = {k: z[k] for k in z.files if k != "free"}
    partial = tmp_path / "partial.npz"
    np.savez_compressed(partial, **d)
    with pytest.raises(ValueError, match=r"partial\.npz.*'free'"):
        NavGrid.load(partial)
    # A truncated archive is also reported as a ValueError.
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(full.read_bytes()[:200])
    with pytest.raises(ValueError, match="trunc.npz"):
        NavGrid.load(trunc)


@pytest.mark.bench
def test_bench_house_scale():
    """Opt-in (pytest -m bench): 20x20 m house, 400 convex parts, 2000 floor triangles."""
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(0)
    n, s = 32, 20.0 / 32
    tris = []
    for i in range(n):
        for j in range(n):
            x0, y0 = j * s, i * s
            tris.append([[x0, y0, 0], [x0 + s, y0, 0], [x0 + s, y0 + s, 0]])
            tris.append([[x0, y0, 0], [x0 + s, y0 + s, 0], [x0, y0 + s, 0]])
    tris = np.array(tris[:2000])
    obs = []
    for k in range(40):
        x, y = rng.uniform(1, 19, 2)
        if k % 2:
            obs.append(box(x, x + rng.uniform(1, 6), y, y + 0.1, 0, 2.6))
        else:
            obs.append(box(x, x + 0.1, y, y + rng.uniform(1, 6), 0, 2.6))
    while len(obs) < 400:
        c = rng.uniform(0, 20, 2)
        p = np.c_[c + rng.normal(0, 0.15, (30, 2)), rng.uniform(0, 1.2, 30)]
        v = p[ConvexHull(p).vertices]
        if 8 <= len(v) <= 30:
            obs.append(v)
    t = time.perf_counter()
    g = build_navgrid(tris, obs, 0.0)
    t_build = time.perf_counter() - t
    goal = g.sample_free(rng, 1)[0]
    t = time.perf_counter()
    g.geodesic_field(goal)
    t_field = time.perf_counter() - t
    a = g.sample_free(rng, 1)[0]
    t = time.perf_counter()
    g.shortest_path(a, goal)
    t_path = time.perf_counter() - t
    print(f"build {t_build:.3f}s field {t_field:.3f}s path {t_path:.4f}s shape {g.shape}")
    assert t_build < 1.0 and t_field < 0.15 and t_path < 0.05
