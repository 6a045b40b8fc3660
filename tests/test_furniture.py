"""Tests of the procedural furniture prototypes (scenes/furniture.py)."""

from __future__ import annotations

import numpy as np
import pytest

from scenes import furniture as F
from scenes.categories import (
    CLASSES, COLOURS, LANDMARKS, OBJECT_CLASSES, SIZE_SHAPE_WORDS, TEXTURE_KINDS,
)

TOL = 0.01
SEEDS = (0, 1, 2)
ALL = [(k, v) for k in F.KINDS for v in F.variants(k)]


@pytest.fixture(scope="module")
def protos() -> dict[tuple[str, str, int], F.Prototype]:
    return {(k, v, s): F.build(k, np.random.default_rng(s), v) for k, v in ALL for s in SEEDS}


def _bounds(p: F.Prototype) -> np.ndarray:
    return np.array([np.min([q.mesh.bounds[0] for q in p.parts], axis=0),
                     np.max([q.mesh.bounds[1] for q in p.parts], axis=0)])


def _hull_ratio(mesh) -> float:
    return float(mesh.volume / mesh.convex_hull.volume)


def test_every_kind_has_variants_and_builds(protos):
    assert len(F.KINDS) >= 35
    for k in F.KINDS:
        assert len(F.variants(k)) >= 1
    assert len(protos) == len(ALL) * len(SEEDS)
    for (k, v, _), p in protos.items():
        assert p.kind == k and p.variant == v
        assert 1 <= len(p.parts) < 30, (k, v, len(p.parts))


def test_parts_are_single_watertight_solids(protos):
    for key, p in protos.items():
        for i, part in enumerate(p.parts):
            m = part.mesh
            assert part.slot in F.SLOTS, (key, i, part.slot)
            assert m.is_watertight, (key, i)
            assert m.volume > 1e-8, (key, i, m.volume)
            assert m.body_count == 1, (key, i, m.body_count)
        faces = sum(len(q.mesh.faces) for q in p.parts)
        assert faces < 2500, (key, faces)


def test_size_matches_bounds(protos):
    for key, p in protos.items():
        lo, hi = _bounds(p)
        assert np.allclose(hi - lo, p.size, atol=TOL), (key, hi - lo, p.size)


def test_footprint_centred_and_floor_or_mounting_height(protos):
    for (k, v, s), p in protos.items():
        lo, hi = _bounds(p)
        assert abs(lo[0] + hi[0]) < TOL and abs(lo[1] + hi[1]) < TOL, (k, v, s, lo, hi)
        assert abs(p.mount_z - lo[2]) < 1e-9
        if p.placement == "wall_hung":
            assert (k, v) in F.MOUNTING
        else:
            assert abs(lo[2]) < 1e-6, (k, v, s, lo[2])


# Documented real mounting heights of the wall-hung items.
def test_wall_hung_heights(protos):
    for s in SEEDS:
        for v in F.variants("picture"):
            lo, hi = _bounds(protos[("picture", v, s)])
            assert abs((lo[2] + hi[2]) / 2 - 1.5) < TOL
        for v in F.variants("mirror"):
            lo, hi = _bounds(protos[("mirror", v, s)])
            assert abs((lo[2] + hi[2]) / 2 - 1.5) < TOL
        lo, hi = _bounds(protos[("tv_monitor", "wall_tv", s)])
        assert abs((lo[2] + hi[2]) / 2 - 1.3) < TOL
        towel = protos[("towel", "rail", s)]
        rail = [q for q in towel.parts if q.slot == "metal"]
        rail_z = max((q.mesh.bounds[0][2] + q.mesh.bounds[1][2]) / 2 for q in rail)
        assert abs(rail_z - 1.1) < TOL
        assert _bounds(towel)[0][2] > 0.3  # hangs well off the floor
        lo, hi = _bounds(protos[("curtain", "panel", s)])
        assert lo[2] < 0.05 and hi[2] > 1.8
        lo, _ = _bounds(protos[("kitchen_cabinet", "wall_unit", s)])
        assert abs(lo[2] - 1.45) < TOL
    p = F.build("picture", np.random.default_rng(0), "landscape")
    assert np.allclose(p.size, (0.8, 0.03, 0.6), rtol=0.09)


def test_vocabulary(protos):
    for (k, v, _), p in protos.items():
        assert p.category in CLASSES, (k, p.category)
        assert p.placement in ("wall", "corner", "free", "wall_hung", "on_surface"), (k, v)
        assert p.materials and all(m in TEXTURE_KINDS for m in p.materials), (k, p.materials)
        assert p.colours and all(c in COLOURS for c in p.colours), (k, p.colours)
        assert all(w in SIZE_SHAPE_WORDS for w in p.shape_words), (k, v, p.shape_words)
        assert isinstance(p.fine_name, str) and p.fine_name == p.fine_name.lower() and p.fine_name
        if p.landmark is not None:
            assert p.landmark in LANDMARKS, (k, p.landmark)
            assert LANDMARKS[p.landmark] == p.category, (k, p.landmark, p.category)


def test_every_object_class_and_many_landmarks(protos):
    cats = {p.category for p in protos.values()}
    missing = set(OBJECT_CLASSES) - cats
    assert not missing, missing
    landmarks = {p.landmark for p in protos.values()} - {None}
    assert len(landmarks) >= 8, landmarks
    assert {"refrigerator", "washing machine", "rug", "staircase", "mirror"} <= landmarks


def test_concave_pieces_few_and_simple(protos):
    concave_kinds = set()
    for (k, v, s), p in protos.items():
        ratios = [(_hull_ratio(q.mesh), len(q.mesh.faces)) for q in p.parts]
        concave = [(r, f) for r, f in ratios if r < 0.95]
        assert len(concave) <= 3, (k, v, s, concave)
        for r, f in concave:
            assert f < 200, (k, v, f)
        if any(r < 0.8 for r, _ in concave):
            concave_kinds.add(k)
    assert len(concave_kinds) >= 2, concave_kinds
    assert {"bathtub", "fireplace", "counter"} <= concave_kinds
    # the L-shaped sofa base is one concave piece; the straight sofa has none
    lsofa = protos[("sofa", "l_shaped", 0)]
    assert min(_hull_ratio(q.mesh) for q in lsofa.parts) < 0.9
    straight = protos[("sofa", "straight", 0)]
    assert min(_hull_ratio(q.mesh) for q in straight.parts) > 0.99


def test_determinism():
    for k, v in ALL:
        a = F.build(k, np.random.default_rng(7), v)
        b = F.build(k, np.random.default_rng(7), v)
        assert len(a.parts) == len(b.parts)
        for pa, pb in zip(a.parts, b.parts):
            assert pa.slot == pb.slot
            assert np.array_equal(pa.mesh.vertices, pb.mesh.vertices)
            assert np.array_equal(pa.mesh.faces, pb.mesh.faces)
    # variant None is drawn with the rng, deterministically
    assert F.build("sofa", np.random.default_rng(3)).variant == F.build("sofa", np.random.default_rng(3)).variant
    drawn = {F.build("table", np.random.default_rng(s)).variant for s in range(30)}
    assert len(drawn) >= 4


def test_size_jitter_small():
    for k, v in ALL:
        t = np.array(F.typical_size(k, v))
        for s in SEEDS:
            p = F.build(k, np.random.default_rng(s), v)
            r = np.array(p.size) / t
            if k == "plant" and v == "potted":
                assert 0.7 - TOL <= p.size[2] <= 1.5 + TOL
                r = r[:2]
            assert np.all(np.abs(r - 1) <= 0.08 + 1e-6), (k, v, p.size, t)


def test_size_override_honoured():
    rng = np.random.default_rng(0)
    for k, v in ALL:
        want = tuple(1.13 * x for x in F.typical_size(k, v))
        p = F.build(k, rng, v, size=want)
        assert np.allclose(p.size, want, atol=TOL), (k, v, p.size, want)
    c = F.build("counter", rng, "straight", size=(3.3, 0.62, 0.92))
    assert np.allclose(c.size, (3.3, 0.62, 0.92), atol=TOL) and "long" in c.shape_words
    r = F.build("railing", rng, size=(4.5, 0.05, 0.95))
    assert np.allclose(r.size, (4.5, 0.05, 0.95), atol=TOL) and len(r.parts) < 30
    st = F.build("staircase", rng, size=(1.0, 2.7, 1.8))
    steps = [q for q in st.parts if q.slot == "body"]
    assert len(steps) == 10  # 1.8 m / 0.18 m risers
    tops = sorted(q.mesh.bounds[1][2] for q in steps)
    assert np.allclose(np.diff(tops), 0.18, atol=1e-6)
    assert all(abs(q.mesh.bounds[0][2]) < 1e-9 for q in steps)  # each step solid from the floor
    assert all(_hull_ratio(q.mesh) > 0.999 for q in steps)
    # the highest step is at the back (against the wall), the first step at the front
    hi = max(steps, key=lambda q: q.mesh.bounds[1][2])
    lo = min(steps, key=lambda q: q.mesh.bounds[1][2])
    assert hi.mesh.centroid[1] < 0 < lo.mesh.centroid[1]
    rug = F.build("rug", rng, "rect", size=(2.5, 3.5, 0.01))
    assert np.allclose(rug.size, (2.5, 3.5, 0.01), atol=1e-3)
    with pytest.raises(ValueError):
        F.build("rug", rng, "rect", size=(2.0, 0.0, 0.01))


def test_variety_claims(protos):
    ls, st = protos[("sofa", "l_shaped", 0)], protos[("sofa", "straight", 0)]
    assert ls.size[1] > 1.5 * st.size[1]  # the L is much deeper than a straight sofa
    assert "l-shaped" in ls.shape_words and ls.fine_name == "l-shaped sofa"
    for s in SEEDS:
        t = protos[("table", "dining_round", s)]
        top = max((q for q in t.parts if q.slot == "body"), key=lambda q: q.mesh.bounds[1][2])
        lo, hi = top.mesh.bounds
        ext = hi - lo
        assert abs(ext[0] - ext[1]) < TOL  # square bounds
        assert abs(ext[0] - t.size[0]) < TOL
        # a disc: its area is about pi/4 of its bounding square
        area = top.mesh.volume / ext[2]
        assert 0.7 * ext[0] * ext[1] < area < 0.85 * ext[0] * ext[1]
        assert "round" in t.shape_words
        rect = protos[("table", "dining_rect", s)]
        rtop = max((q for q in rect.parts if q.slot == "body"), key=lambda q: q.mesh.bounds[1][2])
        e = rtop.mesh.extents
        assert rtop.mesh.volume / e[2] > 0.98 * e[0] * e[1]
    # variants within a kind differ in footprint
    beds = {v: protos[("bed", v, 0)].size for v in F.variants("bed")}
    assert beds["double"][0] > beds["single"][0] + 0.4 and beds["bunk"][2] > beds["double"][2] + 0.3
    assert "bunk" in protos[("bed", "bunk", 0)].shape_words
    assert "double" in protos[("bed", "double", 0)].shape_words
    # in-variant variety: seeds give different part layouts somewhere for chairs
    layouts = {len(F.build("chair", np.random.default_rng(s), "dining").parts) for s in range(10)}
    assert len(layouts) >= 2


def test_shape_words_follow_size():
    rng = np.random.default_rng(0)
    assert "long" in F.build("table", rng, "dining_rect", size=(2.2, 1.0, 0.76)).shape_words
    assert "long" not in F.build("table", rng, "dining_rect", size=(1.4, 0.9, 0.76)).shape_words
    assert "tall" in F.build("plant", rng, "potted", size=(0.45, 0.45, 1.4)).shape_words
    assert "small" in F.build("plant", rng, "potted", size=(0.4, 0.4, 0.75)).shape_words
    assert "small" in F.build("sofa", rng, "loveseat").shape_words


def test_front_faces_plus_y(protos):
    # the tall parts of seating / beds (backs, headboards) sit at the back, y < 0
    for k, v in [("chair", "dining"), ("chair", "armchair"), ("sofa", "straight"), ("sofa", "loveseat"),
                 ("bed", "double"), ("bed", "single"), ("piano", "upright")]:
        p = protos[(k, v, 0)]
        top = max(q.mesh.bounds[1][2] for q in p.parts)
        tall = [q for q in p.parts if q.mesh.bounds[1][2] > top - 0.02]
        assert all(q.mesh.centroid[1] < 0 for q in tall), (k, v)
    # handles / knobs of fronts protrude towards +y
    for k, v in [("refrigerator", "two_door"), ("dresser", "dresser"), ("stove", "range"), ("wardrobe", "hinged")]:
        p = protos[(k, v, 0)]
        top = max(q.mesh.bounds[1][2] for q in p.parts)
        metal = [q for q in p.parts if q.slot == "metal" and q.mesh.bounds[1][2] < top - 0.05]
        assert metal and all(q.mesh.centroid[1] > 0 for q in metal), (k, v)


def test_unknown_kind_and_variant_list_options():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError) as e:
        F.build("spaceship", rng)
    assert "sofa" in str(e.value) and "staircase" in str(e.value)
    with pytest.raises(ValueError) as e:
        F.build("sofa", rng, "hovering")
    assert "l_shaped" in str(e.value) and "loveseat" in str(e.value)
    with pytest.raises(ValueError) as e:
        F.variants("spaceship")
    assert "chair" in str(e.value)
