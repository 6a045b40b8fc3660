"""Tests for scenes.materials: procedural textures must be reproducible, tileable, true to their
colour word and structurally distinct, because instructions name colours and materials."""

from __future__ import annotations

import re
import time

import cv2
import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from scenes import categories
from scenes.categories import COLOURS
from scenes.materials import (
    TEXTURE_KINDS,
    MaterialLook,
    contact_sheet,
    look,
    make_texture,
    texture_name,
)

GREY = (128, 128, 128)
RED = COLOURS["red"]


# ---------------------------------------------------------------------------------------------
# helpers (features a person would notice: fine detail, streak direction, regular repeats)
# ---------------------------------------------------------------------------------------------

def _lum(img: np.ndarray) -> np.ndarray:
    return img.astype(np.float64) @ np.array([0.299, 0.587, 0.114])


def _highpass_energy(img: np.ndarray) -> float:
    L = _lum(img)
    return float((L - gaussian_filter(L, 1.5, mode="wrap")).std())


def _anisotropy(img: np.ndarray) -> float:
    """> 1 when the texture streaks along x (varies much more down columns than along rows)."""
    L = _lum(img)
    dy = np.abs(np.diff(L, axis=0)).mean()
    dx = np.abs(np.diff(L, axis=1)).mean()
    return float((dy + 1e-3) / (dx + 1e-3))


def _periodic_peak(img: np.ndarray) -> tuple[float, float]:
    """(peak / mean power above 8 cycles, radius of that peak): a regular weave gives a sharp line."""
    L = _lum(img)
    P = np.abs(np.fft.fft2(L - L.mean())) ** 2
    n = L.shape[0]
    f = np.fft.fftfreq(n, 1.0 / n)
    R = np.hypot(f[:, None], f[None, :])
    P[R < 8] = 0.0
    i = np.unravel_index(P.argmax(), P.shape)
    return float(P.max() / P[R >= 8].mean()), float(R[i])


def _seam_ratio(img: np.ndarray, axis: int) -> float:
    """Wrap-around seam difference over the typical neighbouring-line difference."""
    a = img.astype(np.float64)
    if axis == 1:
        seam = np.abs(a[:, 0] - a[:, -1]).mean()
        typical = np.abs(np.diff(a, axis=1)).mean()
    else:
        seam = np.abs(a[0] - a[-1]).mean()
        typical = np.abs(np.diff(a, axis=0)).mean()
    return float(seam / (typical + 0.05))


# ---------------------------------------------------------------------------------------------
# basics
# ---------------------------------------------------------------------------------------------

def test_kinds_reexported_from_categories():
    assert TEXTURE_KINDS == categories.TEXTURE_KINDS
    assert len(TEXTURE_KINDS) == 18


@pytest.mark.parametrize("kind", TEXTURE_KINDS)
def test_shape_and_dtype(kind):
    for size in (256, 64):
        img = make_texture(kind, RED, seed=3, size=size)
        assert img.shape == (size, size, 3)
        assert img.dtype == np.uint8


@pytest.mark.parametrize("kind", TEXTURE_KINDS)
def test_deterministic_and_seed_dependent(kind):
    a = make_texture(kind, GREY, seed=5, size=128)
    b = make_texture(kind, GREY, seed=5, size=128)
    assert a.tobytes() == b.tobytes()
    c = make_texture(kind, GREY, seed=6, size=128)
    assert np.count_nonzero(a != c) > 0.05 * a.size, "different seed should give a different texture"


def test_deterministic_across_processes():
    """The seed must not come from Python's salted hash(): a fresh interpreter gives the same bytes."""
    import subprocess
    import sys

    code = ("import zlib,sys; sys.path.insert(0, '.');"
            "from scenes.materials import make_texture;"
            "print(zlib.crc32(make_texture('stone', (110, 70, 40), 2, 64).tobytes()))")
    import os
    import zlib

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert int(out) == zlib.crc32(make_texture("stone", (110, 70, 40), 2, 64).tobytes())


@pytest.mark.parametrize("kind", [k for k in TEXTURE_KINDS if k != "canvas"])
def test_mean_colour_stays_close(kind):
    for name, rgb in COLOURS.items():
        img = make_texture(kind, rgb, seed=1, size=96)
        diff = np.abs(img.reshape(-1, 3).mean(axis=0) - np.asarray(rgb)).mean()
        assert diff <= 25, f"{kind} in {name}: mean colour off by {diff:.1f}"
    img = make_texture(kind, (178, 34, 34), seed=0, size=256)
    assert np.abs(img.reshape(-1, 3).mean(axis=0) - [178, 34, 34]).mean() <= 25


def test_canvas_dominant_tone_and_variety():
    for name in ("red", "blue", "white", "black"):
        rgb = COLOURS[name]
        img = make_texture("canvas", rgb, seed=0, size=128).reshape(-1, 3).astype(np.float64)
        assert np.abs(np.median(img, axis=0) - rgb).mean() <= 40, name
    a = make_texture("canvas", GREY, seed=0, size=128).astype(int)
    b = make_texture("canvas", GREY, seed=1, size=128).astype(int)
    assert np.abs(a - b).mean() > 5, "paintings should differ by seed"
    # shapes in other hues: a painting is not a flat tint
    hues = cv2.cvtColor(make_texture("canvas", GREY, seed=0, size=128), cv2.COLOR_RGB2HSV)[..., 1]
    assert (hues > 60).mean() > 0.03


@pytest.mark.parametrize("kind", TEXTURE_KINDS)
def test_tileable_both_axes(kind):
    for rgb, seed in ((GREY, 0), (RED, 4), (COLOURS["white"], 2)):
        img = make_texture(kind, rgb, seed=seed, size=128)
        for axis in (0, 1):
            r = _seam_ratio(img, axis)
            assert r <= 3.0, f"{kind} seam ratio {r:.2f} on axis {axis}"


def test_seam_metric_catches_non_tileable_image():
    """Guard the guard: an image with an edge at the wrap must fail the tileability rule."""
    ramp = np.tile(np.linspace(0, 255, 128)[None, :, None], (128, 1, 3)).astype(np.uint8)
    assert _seam_ratio(ramp, 1) > 3.0


# ---------------------------------------------------------------------------------------------
# kinds look different from each other
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("rgb", [GREY, RED, COLOURS["brown"], COLOURS["black"]])
def test_fabric_weave_differs_from_leather(rgb):
    fab = make_texture("fabric", rgb)
    lea = make_texture("leather", rgb)
    assert _highpass_energy(fab) > 1.5 * _highpass_energy(lea)
    assert _periodic_peak(fab)[0] > 3.0 * _periodic_peak(lea)[0]


@pytest.mark.parametrize("rgb", [GREY, COLOURS["white"], COLOURS["blue"]])
def test_tile_grout_differs_from_plaster(rgb):
    assert _highpass_energy(make_texture("tile", rgb)) > 5.0 * _highpass_energy(make_texture("plaster", rgb))


def test_streaked_kinds_are_anisotropic():
    for kind in ("metal", "wood"):
        assert _anisotropy(make_texture(kind, GREY)) > 3.0, kind
    for kind in ("carpet", "leather", "stone", "fabric", "tile", "marble"):
        assert 0.7 < _anisotropy(make_texture(kind, GREY)) < 1.4, kind


def test_weave_scales_differ_and_carpet_is_irregular():
    fab_peak, fab_r = _periodic_peak(make_texture("fabric", GREY))
    wic_peak, wic_r = _periodic_peak(make_texture("wicker", GREY))
    car_peak, _ = _periodic_peak(make_texture("carpet", GREY))
    assert fab_r > 1.4 * wic_r, "fabric threads are finer than wicker strands"
    assert car_peak * 10 < min(fab_peak, wic_peak), "carpet speckle has no regular repeat"


def test_smooth_kinds_are_smooth_and_structured_kinds_are_not():
    smooth = ("ceramic", "plastic", "paint", "glass", "plaster")
    structured = ("wood", "marble", "fabric", "leather", "metal", "tile", "carpet", "brick",
                  "stone", "wicker", "foliage", "soil")
    worst_smooth = max(_lum(make_texture(k, GREY)).std() for k in smooth)
    least_structured = min(_lum(make_texture(k, GREY)).std() for k in structured)
    assert worst_smooth < 6.0
    assert least_structured > 1.5 * worst_smooth


def test_every_kind_distinct_pixels():
    imgs = {k: make_texture(k, GREY, size=64).astype(int) for k in TEXTURE_KINDS}
    for a in TEXTURE_KINDS:
        for b in TEXTURE_KINDS:
            if a < b:
                assert not np.array_equal(imgs[a], imgs[b]), (a, b)


# ---------------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------------

def test_unknown_kind_lists_valid_kinds():
    with pytest.raises(ValueError) as e:
        make_texture("velvet", RED)
    msg = str(e.value)
    assert "velvet" in msg
    for k in TEXTURE_KINDS:
        assert k in msg
    with pytest.raises(ValueError, match="wicker"):
        look("velvet")
    with pytest.raises(ValueError, match="unknown texture kind"):
        texture_name("velvet", "red")


@pytest.mark.parametrize("bad, pattern", [
    ((256, 0, 0), r"0\.\.255"),
    ((-1, 0, 0), r"0\.\.255"),
    ((1, 2), r"3 components"),
    ((1, 2, 3, 4), r"3 components"),
    ((1.5, 2, 3), r"ints"),
    ("red", r"sequence of 3 ints"),
    (None, r"sequence of 3 ints"),
])
def test_bad_rgb_raises(bad, pattern):
    with pytest.raises(ValueError, match=pattern):
        make_texture("wood", bad)


def test_numpy_rgb_accepted():
    a = make_texture("tile", np.array([40, 80, 170]), size=32)
    b = make_texture("tile", (40, 80, 170), size=32)
    assert a.tobytes() == b.tobytes()


def test_bad_size_raises():
    with pytest.raises(ValueError, match="size"):
        make_texture("wood", RED, size=4)


# ---------------------------------------------------------------------------------------------
# looks and names
# ---------------------------------------------------------------------------------------------

def test_looks_cover_every_kind_with_valid_ranges():
    for k in TEXTURE_KINDS:
        lk = look(k)
        assert isinstance(lk, MaterialLook)
        for v in (lk.specular, lk.shininess, lk.reflectance, lk.alpha):
            assert 0.0 <= v <= 1.0
        assert lk.reflectance == 0.0
        assert lk.tile_m > 0
        if k != "glass":
            assert lk.alpha == 1.0
    assert 0.2 <= look("glass").alpha <= 0.4
    assert look("leather").specular > look("fabric").specular + 0.3
    assert look("leather").shininess > look("fabric").shininess + 0.3
    assert look("metal").specular > look("carpet").specular + 0.5
    assert look("ceramic").shininess > look("plaster").shininess
    assert look("tile").tile_m == pytest.approx(0.6)
    assert look("brick").tile_m == pytest.approx(1.0)
    with pytest.raises(Exception):
        look("wood").alpha = 0.5  # frozen


def test_material_look_validates():
    with pytest.raises(ValueError):
        MaterialLook(1.5, 0.1, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError):
        MaterialLook(0.1, 0.1, 0.0, 1.0, 0.0)


def test_texture_name_stable_and_safe():
    assert texture_name("leather", "red", 0) == "leather_red_0"
    assert texture_name("leather", "red") == "leather_red_0"
    assert texture_name("wood", "Dark Brown!", 12) == "wood_dark_brown_12"
    assert texture_name("wood", "red", 1) != texture_name("wood", "red", 2)
    assert texture_name("wood", "red", -3) == "wood_red_m3"
    for k in TEXTURE_KINDS:
        for c in COLOURS:
            assert re.fullmatch(r"[a-z0-9_]+", texture_name(k, c, 7))
    with pytest.raises(ValueError):
        texture_name("wood", "!!!")


# ---------------------------------------------------------------------------------------------
# contact sheet and speed
# ---------------------------------------------------------------------------------------------

def test_contact_sheet_writes_readable_png(tmp_path):
    path = tmp_path / "sub" / "sheet.png"
    kinds = ("wood", "tile", "glass")
    colours = ("red", "blue")
    contact_sheet(str(path), kinds=kinds, colours=colours, size=48)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert img is not None
    h, w = img.shape[:2]
    assert h >= len(kinds) * 48 and w >= len(colours) * 48
    rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    tile = make_texture("tile", COLOURS["blue"], seed=0, size=48)
    # the tile/blue cell must appear somewhere in the grid, pixel for pixel
    found = cv2.matchTemplate(rgb, tile, cv2.TM_SQDIFF)
    assert found.min() < 1.0
    # labels are drawn (dark text pixels on the white margin)
    assert (rgb[:, :40] < 100).any()
    with pytest.raises(ValueError):
        contact_sheet(str(tmp_path / "x.png"), colours=("not_a_colour",))


def test_generation_is_fast():
    """Budget is 40 ms per 256 px texture; allow slack here so a loaded CI box does not flake,
    while still catching per-pixel Python loops (which would be seconds)."""
    for k in TEXTURE_KINDS:
        make_texture(k, RED, seed=0)
        t = time.perf_counter()
        make_texture(k, RED, seed=1)
        assert time.perf_counter() - t < 0.2, k
