"""Procedural, tileable textures and MuJoCo material looks for generated houses.

An instruction says "the red leather sofa" or "the marble counter", so a 224x224 render must let a
person (and an agent) tell those apart. Each texture kind therefore gets a structure that survives
being seen from 1-3 m (planks, veins, weave, grout, bricks, cells), a mean colour pinned to the
colour word's RGB (so 'red' still reads red), and a :class:`MaterialLook` carrying the glossiness
and translucency that pixels alone cannot convey.

Every pattern is built on a periodic domain (FFT-filtered noise, integer-period stripes and grids,
Voronoi cells on a torus, shapes drawn at wrapped offsets) so MuJoCo can repeat a tile across a
wall or floor without visible seams. Randomness comes from a CRC of the arguments, never from
Python's salted ``hash()``, so the same house renders identically in every process.
"""

from __future__ import annotations

import os
import re
import zlib
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import cv2
import numpy as np

from scenes.categories import COLOURS, TEXTURE_KINDS

__all__ = ["TEXTURE_KINDS", "MaterialLook", "make_texture", "look", "texture_name", "contact_sheet"]

_MIN_SIZE = 16


# --------------------------------------------------------------------------------------------
# Validation and seeding
# --------------------------------------------------------------------------------------------

def _check_kind(kind: str) -> None:
    """Fail early with the vocabulary, since a typo'd kind would otherwise render as nothing."""
    if kind not in TEXTURE_KINDS:
        raise ValueError(f"unknown texture kind {kind!r}; expected one of: {', '.join(TEXTURE_KINDS)}")


def _check_rgb(rgb: object) -> tuple[int, int, int]:
    """Reject colours that would silently wrap or broadcast wrongly in uint8 arithmetic."""
    if isinstance(rgb, (str, bytes)) or not isinstance(rgb, Sequence) and not isinstance(rgb, np.ndarray):
        raise ValueError(f"rgb must be a sequence of 3 ints in 0..255, got {rgb!r}")
    values = list(rgb)
    if len(values) != 3:
        raise ValueError(f"rgb must have exactly 3 components, got {len(values)}: {rgb!r}")
    out = []
    for v in values:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise ValueError(f"rgb components must be ints, got {v!r} in {rgb!r}")
        if not 0 <= int(v) <= 255:
            raise ValueError(f"rgb components must be in 0..255, got {int(v)} in {rgb!r}")
        out.append(int(v))
    return out[0], out[1], out[2]


def _rng(kind: str, rgb: tuple[int, int, int], seed: int) -> np.random.Generator:
    """A generator keyed on a stable CRC so textures are reproducible across processes."""
    key = f"{kind}|{rgb[0]},{rgb[1]},{rgb[2]}|{int(seed)}".encode()
    return np.random.default_rng([zlib.crc32(key), int(seed) & 0xFFFFFFFF])


# --------------------------------------------------------------------------------------------
# Periodic building blocks
# --------------------------------------------------------------------------------------------

class _Field:
    """Periodic noise on an n x n torus, made by shaping white noise in the Fourier domain.

    Filtering in frequency space keeps the result exactly periodic, which is what makes every
    kind tileable without edge blending.
    """

    def __init__(self, rng: np.random.Generator, n: int):
        self.rng = rng
        self.n = n
        self.fy = np.fft.fftfreq(n, 1.0 / n)[:, None]  # cycles per texture
        self.fx = np.fft.rfftfreq(n, 1.0 / n)[None, :]

    def _shape(self, filt: np.ndarray) -> np.ndarray:
        spec = np.fft.rfft2(self.rng.standard_normal((self.n, self.n)))
        filt = filt.copy()
        filt[0, 0] = 0.0
        out = np.fft.irfft2(spec * filt, s=(self.n, self.n))
        sd = out.std()
        return out / sd if sd > 1e-12 else out

    def smooth(self, cutoff: float, sx: float = 1.0, sy: float = 1.0, rot: float = 0.0) -> np.ndarray:
        """Gaussian-lowpass noise, zero mean, unit std; cutoff in cycles per texture.

        sx/sy > 1 suppress frequencies along that axis, stretching features along it (streaks).
        rot rotates the stretch axes (radians), e.g. for diagonal glass streaks.
        """
        fx, fy = self.fx, self.fy
        if rot:
            c, s = np.cos(rot), np.sin(rot)
            fx, fy = c * fx + s * fy, -s * fx + c * fy
        f2 = (fx * sx) ** 2 + (fy * sy) ** 2
        return self._shape(np.exp(-f2 / (2.0 * cutoff ** 2)))

    def fractal(self, base: float, beta: float = 1.8) -> np.ndarray:
        """Power-law (1/f-like) noise: rough, cloudy detail at every scale above `base`."""
        f2 = self.fx ** 2 + self.fy ** 2
        top = self.n / 3.0
        filt = (1.0 + f2 / base ** 2) ** (-beta / 2.0) * np.exp(-f2 / (2.0 * top ** 2))
        return self._shape(filt)

    def white(self) -> np.ndarray:
        """Per-pixel noise for speckle (trivially periodic)."""
        return self.rng.standard_normal((self.n, self.n))


def _coords(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel-centre coordinates in [0, 1), so a grid line at 0 sits exactly on the wrap seam."""
    c = (np.arange(n) + 0.5) / n
    return c[:, None], c[None, :]


def _edge_dist(t: np.ndarray) -> np.ndarray:
    """Distance (in cells) from a periodic cell coordinate to the nearest cell boundary."""
    f = t - np.floor(t)
    return np.minimum(f, 1.0 - f)


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _voronoi(rng: np.random.Generator, n: int, g: int, jitter: float = 0.8, dtype=np.float64):
    """Jittered-grid Voronoi on a torus with g x g cells.

    Returns (d1, d2, cell_id, dy, dx): distances (cell units) to the nearest and second-nearest
    sites, the nearest site's flat id, and the offset from that site. Only the 3x3 neighbouring
    cells are searched (exact enough with jitter < 1); sites are expanded per cell with
    np.repeat rather than gathered per pixel, which keeps it well inside the time budget.
    """
    pts = (0.5 + jitter * (rng.random((g, g, 2)) - 0.5)).astype(np.float32)
    c = ((np.arange(n) + 0.5) / n * g).astype(np.float32)
    cy = np.floor(c).astype(np.int64)
    cnt = np.bincount(cy, minlength=g)
    d1 = np.full((n, n), np.inf, np.float32)
    d2 = np.full((n, n), np.inf, np.float32)
    best = np.zeros((n, n), np.int8)
    k = 0
    for dy in (-1, 0, 1):
        py_cells = np.roll(pts[..., 0], -dy, axis=0) + dy  # site y relative to own cell origin
        px_cells = np.roll(pts[..., 1], -dy, axis=0)
        for dx in (-1, 0, 1):
            sy = np.roll(py_cells, -dx, axis=1)
            sx = np.roll(px_cells, -dx, axis=1) + dx
            sy = np.repeat(np.repeat(sy, cnt, 0), cnt, 1)
            sx = np.repeat(np.repeat(sx, cnt, 0), cnt, 1)
            vy = (c - cy)[:, None] - sy
            vx = (c - cy)[None, :] - sx
            d = vy * vy + vx * vx
            best[d < d1] = k
            np.minimum(d2, np.maximum(d1, d), out=d2)
            np.minimum(d1, d, out=d1)
            k += 1
    oy = best // 3 - 1
    ox = best % 3 - 1
    wy = (cy[:, None] + oy) % g
    wx = (cy[None, :] + ox) % g
    vy = (c - cy)[:, None] - (oy + pts[wy, wx, 0])
    vx = (c - cy)[None, :] - (ox + pts[wy, wx, 1])
    return (np.sqrt(d1).astype(dtype), np.sqrt(d2).astype(dtype), wy * g + wx,
            vy.astype(dtype), vx.astype(dtype))


def _tint(rgb: Sequence[float], p: np.ndarray, contrast: float, floor: float = 45.0) -> np.ndarray:
    """Apply a zero-mean pattern p as light/dark variation around rgb.

    The additive `floor` keeps structure visible on near-black colours, where a purely
    multiplicative pattern would vanish.
    """
    base = np.asarray(rgb, dtype=np.float64)
    return base[None, None, :] + (p * contrast)[..., None] * (base + floor)[None, None, :]


def _hue_jitter(rgb: Sequence[float], amount: np.ndarray) -> np.ndarray:
    """Per-channel multipliers that vary saturation and warmth, not hue.

    Random per-channel factors turn grey stones into confetti; pushing along the colour's own
    chroma (plus a faint warm/cool shift) keeps grey grey and red red.
    """
    base = np.asarray(rgb, dtype=np.float64)
    chroma = (base - base.mean()) / (base.mean() + 1.0)
    warm = np.array([1.0, 0.2, -1.0]) * 0.04
    a = np.asarray(amount)
    return a[..., :1] * chroma + a[..., 1:2] * warm


def _lum(rgb: Sequence[float]) -> float:
    r, g, b = rgb
    return 0.299 * r + 0.587 * g + 0.114 * b


def _pin_mean(img: np.ndarray, rgb: Sequence[float], iters: int = 4) -> np.ndarray:
    """Shift channels so the mean colour equals rgb despite clipping, so colour words stay true."""
    target = np.asarray(rgb, dtype=np.float64)
    img = np.clip(img, 0.0, 255.0)
    for _ in range(iters):
        err = target - img.reshape(-1, 3).mean(axis=0)
        if np.all(np.abs(err) < 0.5):
            break
        img = np.clip(img + err, 0.0, 255.0)
    return img


# --------------------------------------------------------------------------------------------
# Kinds
# --------------------------------------------------------------------------------------------

def _wood(rng, n, rgb):
    F = _Field(rng, n)
    y, x = _coords(n)
    planks = 4
    yp = y * planks
    pid = (np.floor(yp).astype(int) % planks)  # (n, 1)
    v = yp - np.floor(yp)
    joint = rng.uniform(0.1, 0.9, planks)[pid]  # one butt joint per plank row
    t = (x - joint) % 1.0  # position along the plank; jumps only at the joint
    phase = rng.uniform(0, 1, planks)[pid]
    slope = rng.uniform(-2.0, 2.0, planks)[pid]
    warp = F.smooth(3.0, sx=3.0)
    rings = 5.0 * v + 1.2 * warp + phase + slope * t
    ring = rings - np.floor(rings)
    ring_p = ring ** 3 - 0.25  # gradual darkening then a sharp latewood edge
    grain = F.smooth(n / 5.0, sx=25.0)
    streak = F.smooth(18.0, sx=10.0)
    streak = -np.maximum(streak - 0.8, 0.0)
    tone = rng.normal(0.0, 0.22, planks)[pid]
    p = -0.55 * ring_p + 0.18 * grain + 0.6 * streak + tone
    # dark gaps between boards and at butt joints
    gap_y = _edge_dist(yp) / planks
    gap_x = np.minimum(t, 1.0 - t)
    gap = np.maximum(1.0 - _smoothstep(0.0035, 0.0065, gap_y), 1.0 - _smoothstep(0.0015, 0.004, gap_x))
    p = p * (1.0 - gap) - 1.6 * gap
    return _tint(rgb, p, 0.22)


def _marble(rng, n, rgb):
    F = _Field(rng, n)
    y, x = _coords(n)
    # band-limited turbulence: veins must stay continuous lines, not break into speckle
    turb = 1.3 * F.smooth(1.8) + 0.35 * np.abs(F.smooth(5.0)) + 0.1 * F.smooth(12.0)
    k1, k2 = int(rng.choice([1, 2])), int(rng.choice([-2, -1, 1, 2]))
    s = np.sin(np.pi * (k1 * x + k2 * y) * 2 + turb)
    vein = np.exp(-(s / 0.07) ** 2)
    t2 = 1.2 * F.smooth(2.2) + 0.3 * np.abs(F.smooth(7.0))
    s2 = np.sin(2 * np.pi * (2 * k2 * x - k1 * y) + t2)
    vein2 = np.exp(-(s2 / 0.04) ** 2) * _smoothstep(-0.2, 0.8, F.smooth(2.0))
    cloud = F.smooth(3.0) + 0.3 * F.smooth(12.0)
    sign = 1.0 if _lum(rgb) < 80 else -1.0  # dark marble gets light veins
    p = sign * (1.0 * vein + 0.6 * vein2) + 0.1 * cloud
    return _tint(rgb, p, 0.5, floor=70.0)


def _fabric(rng, n, rgb):
    F = _Field(rng, n)
    y, x = _coords(n)
    T = max(2, 2 * int(round(n / 12.0)))  # even thread count keeps the weave periodic
    u, w = x * T + 0.5, y * T + 0.5  # wrap seam falls mid-thread, not on an over/under switch
    iu, iw = np.floor(u).astype(int) % T, np.floor(w).astype(int) % T
    fu, fw = u - np.floor(u), w - np.floor(w)
    warp_on_top = ((iu + iw) % 2) == 0
    prof_u = np.sin(np.pi * fu) ** 0.7  # bright thread centre, dark gap between threads
    prof_w = np.sin(np.pi * fw) ** 0.7
    along_u = 0.9 + 0.1 * np.sin(np.pi * fw)  # thread dips under its neighbour
    along_w = 0.9 + 0.1 * np.sin(np.pi * fu)
    weave = np.where(warp_on_top, prof_u * along_u, prof_w * along_w)
    thread_u = rng.normal(0, 0.12, T)[iu]
    thread_w = rng.normal(0, 0.12, T)[iw]
    weave = weave + np.where(warp_on_top, thread_u, thread_w)
    weave = weave - weave.mean()
    mottle = F.smooth(3.0) * 0.12 + F.smooth(12.0) * 0.06
    fuzz = F.white() * 0.06
    p = 1.3 * weave + mottle + fuzz
    return _tint(rgb, p, 0.28)


def _leather(rng, n, rgb):
    F = _Field(rng, n)
    g = max(4, n // 6)
    d1, d2, cid, _, _ = _voronoi(rng, n, g, jitter=0.9)
    # rounded pebbles: bright domes that fall off into soft valleys between neighbours
    pebble = -(d1 ** 2) - 0.2 * (1.0 - _smoothstep(0.0, 0.3, d2 - d1)) + rng.normal(0, 0.05, g * g)[cid]
    pebble = (pebble - pebble.mean()) / (pebble.std() + 1e-9)
    f = F.smooth(2.5)
    sparse = _smoothstep(0.5, 1.5, F.smooth(1.5))
    crease = np.exp(-(f / 0.12) ** 2) * sparse
    mottle = F.smooth(2.5)
    p = 0.4 * pebble - 0.6 * crease + 0.25 * mottle
    return _tint(rgb, p, 0.16)


def _metal(rng, n, rgb):
    F = _Field(rng, n)
    brush = F.smooth(n / 3.0, sx=60.0) + 0.5 * F.smooth(n / 10.0, sx=30.0)
    sheen = F.smooth(1.5, rot=0.4)
    scratches = np.maximum(F.smooth(n / 4.0, sx=80.0) - 1.8, 0.0)
    p = 0.35 * brush / 1.2 + 0.25 * sheen + 1.2 * scratches
    return _tint(rgb, p, 0.16)


def _tile(rng, n, rgb):
    F = _Field(rng, n)
    y, x = _coords(n)
    T = 4
    ty, tx = np.floor(y * T).astype(int) % T, np.floor(x * T).astype(int) % T
    tone = rng.normal(0.0, 0.05, (T, T))[ty, tx]
    d = np.minimum(_edge_dist(y * T), _edge_dist(x * T)) / T  # texture units to nearest grout
    surface = 1.0 + tone + 0.015 * F.smooth(10.0) - 0.06 * (1.0 - _smoothstep(0.008, 0.03, d))
    base = np.asarray(rgb, float)[None, None, :] * surface[..., None]
    if _lum(rgb) > 165:
        grout_rgb = np.asarray(rgb, float) * 0.62
    else:
        grout_rgb = np.array([214.0, 210.0, 202.0])
    grout_col = grout_rgb[None, None, :] * (1.0 + 0.03 * F.smooth(n / 8.0)[..., None])
    g = 1.0 - _smoothstep(0.004, 0.008, d)
    return base * (1 - g[..., None]) + grout_col * g[..., None]


def _carpet(rng, n, rgb):
    F = _Field(rng, n)
    speckle = F.smooth(n / 3.0)
    tufts = F.smooth(n / 8.0)
    mottle = F.smooth(4.0)
    p = 0.75 * speckle + 0.5 * tufts + 0.2 * mottle
    return _tint(rgb, p, 0.17)


def _brick(rng, n, rgb):
    F = _Field(rng, n)
    y, x = _coords(n)
    R, B = 14, 4  # even course count keeps the half-brick offset periodic
    yr = y * R
    row = np.floor(yr).astype(int) % R
    xb = x * B + 0.5 * (row % 2)
    col = np.floor(xb).astype(int) % B
    bid = row * B + col
    tone = rng.normal(0.0, 0.12, R * B)[bid]
    hue = _hue_jitter(rgb, rng.normal(0.0, 1.0, (R * B, 2)) * [0.12, 0.4])[bid]
    rough = F.fractal(12.0, 1.5)
    spots = -np.maximum(F.smooth(40.0) - 1.8, 0.0)
    surf = 1.0 + tone + 0.07 * rough + 0.3 * spots
    base = np.asarray(rgb, float)[None, None, :] * (surf[..., None] + hue)
    d = np.minimum(_edge_dist(yr) / R, _edge_dist(xb) / B)
    m = 1.0 - _smoothstep(0.004, 0.0075, d)
    mortar_rgb = np.asarray(rgb, float) * 0.68 if _lum(rgb) > 165 else np.array([196.0, 190.0, 178.0])
    mortar = mortar_rgb[None, None, :] * (1.0 + 0.08 * F.smooth(n / 4.0)[..., None])
    return base * (1 - m[..., None]) + mortar * m[..., None]


def _stone(rng, n, rgb):
    F = _Field(rng, n)
    g = 5
    d1, d2, cid, _, _ = _voronoi(rng, n, g, jitter=0.85)
    edge = d2 - d1
    joint = 1.0 - _smoothstep(0.035, 0.07, edge)
    bevel = 1.0 - _smoothstep(0.07, 0.25, edge)
    tone = rng.normal(0.0, 0.12, g * g)[cid]
    hue = _hue_jitter(rgb, rng.normal(0.0, 1.0, (g * g, 2)) * [0.2, 0.5])[cid]
    rough = F.fractal(6.0, 1.4)
    surf = 1.0 + tone + 0.1 * rough - 0.12 * bevel
    base = np.asarray(rgb, float)[None, None, :] * (surf[..., None] + hue) + 12.0 * rough[..., None] * 0.5
    dark = np.asarray(rgb, float) * 0.35
    return base * (1 - joint[..., None]) + dark[None, None, :] * joint[..., None]


def _wicker(rng, n, rgb):
    F = _Field(rng, n)
    y, x = _coords(n)
    C, S = 8, 3  # even cell count keeps the alternating weave periodic
    cy, cx = np.floor(y * C).astype(int), np.floor(x * C).astype(int)
    horiz = ((cy + cx) % 2) == 0
    fu, fv = x * C - np.floor(x * C), y * C - np.floor(y * C)
    across = np.where(horiz, fv, fu) * S
    along = np.where(horiz, fu, fv)
    a = across - np.floor(across)
    prof = np.sin(np.pi * a) ** 0.8
    dip = np.sin(np.pi * along) ** 0.35
    fib_h = F.smooth(n / 4.0, sx=12.0)
    fib_v = F.smooth(n / 4.0, sy=12.0)
    fib = np.where(horiz, fib_h, fib_v)
    shade = prof * dip
    p = 1.6 * (shade - shade.mean()) + 0.15 * fib
    return _tint(rgb, p, 0.38)


def _glass(rng, n, rgb):
    F = _Field(rng, n)
    streak = F.smooth(n / 12.0, sx=14.0, rot=np.pi / 4)
    cloud = F.smooth(2.0)
    p = 0.5 * streak + 0.5 * cloud
    return _tint(rgb, p, 0.035)


def _plaster(rng, n, rgb):
    F = _Field(rng, n)
    p = 0.8 * F.smooth(3.0) + 0.4 * F.smooth(9.0) + 0.15 * F.smooth(n / 4.0)
    return _tint(rgb, p, 0.03)


def _ceramic(rng, n, rgb):
    F = _Field(rng, n)
    return _tint(rgb, F.smooth(2.0), 0.01)


def _plastic(rng, n, rgb):
    F = _Field(rng, n)
    return _tint(rgb, F.smooth(3.0), 0.006)


def _paint(rng, n, rgb):
    F = _Field(rng, n)
    return _tint(rgb, 0.7 * F.white() + 0.5 * F.smooth(3.0), 0.015)


def _hsv_colour(rng: np.random.Generator) -> np.ndarray:
    """A random saturated colour, for accents in a painting."""
    hsv = np.uint8([[[rng.integers(0, 180), rng.integers(120, 255), rng.integers(90, 255)]]])
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0].astype(np.float64)


def _canvas(rng, n, rgb):
    F = _Field(rng, n)
    base = np.asarray(rgb, float)
    img = _tint(rgb, 0.6 * F.smooth(3.0) + 0.3 * F.smooth(10.0), 0.12).astype(np.float32)
    img = np.ascontiguousarray(img)
    count = int(rng.integers(5, 10))
    offs = (-n, 0, n)
    for _ in range(count):
        accent = _hsv_colour(rng)
        mix = rng.uniform(0.25, 0.85)
        colour = tuple(float(v) for v in (mix * accent + (1 - mix) * base))
        shape = int(rng.integers(0, 4))
        cx, cy = rng.uniform(0, n, 2)
        r = rng.uniform(0.06, 0.22) * n
        ang = rng.uniform(0, 180)
        thick = max(1, int(rng.uniform(0.015, 0.05) * n))
        pts = None
        if shape == 3:
            k = int(rng.integers(3, 6))
            pts = np.cumsum(rng.normal(0, r * 0.6, (k, 2)), axis=0)
        for oy in offs:  # draw at wrapped copies so the painting tiles seamlessly
            for ox in offs:
                px, py = cx + ox, cy + oy
                if shape == 0:
                    cv2.circle(img, (int(px), int(py)), int(r), colour, -1, cv2.LINE_AA)
                elif shape == 1:
                    box = cv2.boxPoints(((px, py), (2 * r, 1.2 * r), ang)).astype(np.int32)
                    cv2.fillPoly(img, [box], colour, cv2.LINE_AA)
                elif shape == 2:
                    cv2.ellipse(img, (int(px), int(py)), (int(r), int(r * 0.4)), ang, 0, 360, colour, -1,
                                cv2.LINE_AA)
                else:
                    poly = (pts + [px, py]).astype(np.int32)
                    cv2.polylines(img, [poly], False, colour, thick, cv2.LINE_AA)
    brush = F.smooth(n / 6.0, sx=6.0, rot=rng.uniform(0, np.pi))
    weave = 0.5 * (np.sin(2 * np.pi * (np.arange(n) + 0.5) / n * (n // 3))[None, :]
                   + np.sin(2 * np.pi * (np.arange(n) + 0.5) / n * (n // 3))[:, None])
    img = img.astype(np.float64) * (1.0 + 0.04 * brush + 0.02 * weave)[..., None]
    return img


def _foliage(rng, n, rgb):
    F = _Field(rng, n)
    g = 7
    shade = np.full((n, n), 0.38, dtype=np.float32)
    owner = np.full((n, n), -1, dtype=np.int64)  # which leaf (layer * g*g + cell) covers a pixel
    a, b = 0.62, 0.26
    cells = _voronoi(rng, n, g, jitter=0.9, dtype=np.float32)
    shift = (n // 2 + n // (2 * g), n // 3 + n // (2 * g))
    for layer in range(2):  # a second layer over the first makes leaves overlap
        # the second layer reuses the cells rolled by about half a cell (cheaper than a new
        # Voronoi, still periodic); fresh angles and tones hide the reuse
        d1, d2, cid, oy, ox = cells if layer == 0 else [np.roll(a, shift, axis=(0, 1)) for a in cells]
        ang = rng.uniform(0, np.pi, g * g).astype(np.float32)
        c, s = np.cos(ang)[cid], np.sin(ang)[cid]
        un = (ox * c + oy * s) * (1.0 / a)
        v = np.abs(oy * c - ox * s)
        width = b * np.sqrt(np.clip(1.0 - un * un, 0.0, 1.0))  # pointed ends
        inside = (v < width) & ((d2 - d1) > 0.03)
        rib = 1.0 - _smoothstep(0.0, 0.025, v)
        leaf = (0.85 + 0.2 * un - 0.25 * rib) * (0.85 + 0.15 * (1.0 - v / np.maximum(width, 1e-6)))
        shade = np.where(inside, leaf, shade)
        owner = np.where(inside, layer * g * g + cid, owner)
    tone = np.append(rng.normal(0.0, 0.1, 2 * g * g), 0.0)[owner]  # index -1 -> background 0
    hue = np.vstack([_hue_jitter(rgb, rng.normal(0.0, 1.0, (2 * g * g, 2)) * [0.3, 0.6]),
                     np.zeros((1, 3))])[owner]
    shade = shade + 0.05 * F.smooth(n / 5.0)
    base = np.asarray(rgb, float)
    return (base * (shade + tone)[..., None] * (1.0 + hue)) + 10.0 * (shade - 0.38)[..., None]


def _soil(rng, n, rgb):
    F = _Field(rng, n)
    g = max(4, n // 5)
    d1, d2, cid, _, _ = _voronoi(rng, n, g, jitter=0.9)
    grain = rng.normal(0.0, 1.0, g * g)[cid] - 0.8 * (1.0 - _smoothstep(0.0, 0.2, d2 - d1))
    pebbles = np.maximum(rng.normal(0.0, 1.0, g * g) - 2.0, 0.0)[cid] * (0.5 - d1)
    clumps = F.smooth(5.0)
    p = 0.45 * grain + 2.0 * pebbles + 0.35 * clumps + 0.3 * F.white()
    return _tint(rgb, p, 0.2, floor=60.0)


_MAKERS: dict[str, Callable[[np.random.Generator, int, tuple[int, int, int]], np.ndarray]] = {
    "wood": _wood, "marble": _marble, "fabric": _fabric, "leather": _leather, "metal": _metal,
    "tile": _tile, "carpet": _carpet, "brick": _brick, "stone": _stone, "wicker": _wicker,
    "glass": _glass, "plaster": _plaster, "ceramic": _ceramic, "plastic": _plastic,
    "canvas": _canvas, "foliage": _foliage, "soil": _soil, "paint": _paint,
}
assert set(_MAKERS) == set(TEXTURE_KINDS), "every texture kind needs a generator"


def make_texture(kind: str, rgb: tuple[int, int, int], seed: int = 0, size: int = 256) -> np.ndarray:
    """A tileable RGB texture (size, size, 3) uint8 for one material in one colour.

    Deterministic for (kind, rgb, seed, size) so scenes are reproducible; periodic in both axes so
    MuJoCo can repeat it; mean colour pinned to rgb (except canvas, a painting whose dominant tone
    is rgb) so the colour word in an instruction matches what is seen.
    Unknown kind or malformed rgb raises ValueError saying what was expected.
    """
    _check_kind(kind)
    rgb = _check_rgb(rgb)
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or int(size) < _MIN_SIZE:
        raise ValueError(f"size must be an int >= {_MIN_SIZE}, got {size!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an int, got {seed!r}")
    n = int(size)
    img = _MAKERS[kind](_rng(kind, rgb, int(seed)), n, rgb)
    if kind == "canvas":
        img = np.clip(img, 0.0, 255.0)
    else:
        img = _pin_mean(img, rgb)
    return np.ascontiguousarray(np.rint(img).astype(np.uint8))


# --------------------------------------------------------------------------------------------
# Material looks
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class MaterialLook:
    """The non-colour half of a material: how MuJoCo should light it and how big one tile is.

    Gloss separates leather from fabric and ceramic from plaster where the textures alone are
    similar; tile_m keeps bricks and tiles at a believable physical size on any surface.
    Reflectance stays 0 because MuJoCo's planar reflections cost a render pass each.
    """

    specular: float
    shininess: float
    reflectance: float
    alpha: float
    tile_m: float

    def __post_init__(self) -> None:
        for name in ("specular", "shininess", "reflectance", "alpha"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"MaterialLook.{name} must be in 0..1, got {v}")
        if not self.tile_m > 0.0:
            raise ValueError(f"MaterialLook.tile_m must be > 0, got {self.tile_m}")


_LOOKS: dict[str, MaterialLook] = {
    "wood": MaterialLook(0.3, 0.3, 0.0, 1.0, 1.0),
    "marble": MaterialLook(0.6, 0.7, 0.0, 1.0, 1.0),
    "fabric": MaterialLook(0.03, 0.05, 0.0, 1.0, 0.5),
    "leather": MaterialLook(0.55, 0.6, 0.0, 1.0, 0.5),
    "metal": MaterialLook(0.85, 0.8, 0.0, 1.0, 0.5),
    "tile": MaterialLook(0.5, 0.6, 0.0, 1.0, 0.6),
    "carpet": MaterialLook(0.0, 0.0, 0.0, 1.0, 1.0),
    "brick": MaterialLook(0.05, 0.05, 0.0, 1.0, 1.0),
    "stone": MaterialLook(0.15, 0.1, 0.0, 1.0, 1.5),
    "wicker": MaterialLook(0.15, 0.1, 0.0, 1.0, 0.4),
    "glass": MaterialLook(0.9, 0.9, 0.0, 0.3, 1.0),
    "plaster": MaterialLook(0.05, 0.05, 0.0, 1.0, 2.0),
    "ceramic": MaterialLook(0.7, 0.8, 0.0, 1.0, 1.0),
    "plastic": MaterialLook(0.4, 0.5, 0.0, 1.0, 1.0),
    "canvas": MaterialLook(0.1, 0.1, 0.0, 1.0, 1.0),
    "foliage": MaterialLook(0.2, 0.2, 0.0, 1.0, 0.5),
    "soil": MaterialLook(0.0, 0.0, 0.0, 1.0, 0.5),
    "paint": MaterialLook(0.2, 0.2, 0.0, 1.0, 2.0),
}
assert set(_LOOKS) == set(TEXTURE_KINDS), "every texture kind needs a look"


def look(kind: str) -> MaterialLook:
    """The MuJoCo material parameters for a kind, so gloss and translucency match the texture."""
    _check_kind(kind)
    return _LOOKS[kind]


def texture_name(kind: str, colour: str, seed: int = 0) -> str:
    """A stable file-system-safe name such as 'leather_red_0' used for PNG file names and MJCF asset names.

    Names must be identical across runs so cached PNGs and MJCF asset references line up, and
    must contain only [a-z0-9_] so they are valid both as file names and as MJCF names.
    """
    _check_kind(kind)
    if not isinstance(colour, str):
        raise ValueError(f"colour must be a string, got {colour!r}")
    safe = re.sub(r"[^a-z0-9]+", "_", colour.strip().lower()).strip("_")
    if not safe:
        raise ValueError(f"colour {colour!r} has no usable characters for a name")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an int, got {seed!r}")
    s = int(seed)
    return f"{kind}_{safe}_{s if s >= 0 else 'm' + str(-s)}"


# --------------------------------------------------------------------------------------------
# Contact sheet
# --------------------------------------------------------------------------------------------

def _resolve_colour(colour: str | tuple[int, int, int]) -> tuple[str, tuple[int, int, int]]:
    if isinstance(colour, str):
        if colour not in COLOURS:
            raise ValueError(f"unknown colour {colour!r}; expected one of: {', '.join(COLOURS)}")
        return colour, COLOURS[colour]
    rgb = _check_rgb(colour)
    return f"{rgb[0]},{rgb[1]},{rgb[2]}", rgb


def contact_sheet(path: str, kinds: Iterable[str] = TEXTURE_KINDS,
                  colours: Iterable[str | tuple[int, int, int]] = ("red", "grey", "white", "brown", "blue"),
                  size: int = 128) -> None:
    """Write a labelled PNG grid (rows = kinds, columns = colours) for a person to judge the looks.

    Numbers cannot tell whether wood looks like wood; a grid of every kind in several colours
    lets someone check recognisability and distinctness at a glance.
    """
    kinds = list(kinds)
    for k in kinds:
        _check_kind(k)
    cols = [_resolve_colour(c) for c in colours]
    if not kinds or not cols:
        raise ValueError("contact_sheet needs at least one kind and one colour")
    pad, label_w, head_h = 4, 80, 22
    h = head_h + len(kinds) * (size + pad) + pad
    w = label_w + len(cols) * (size + pad) + pad
    sheet = np.full((h, w, 3), 255, dtype=np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for j, (name, _) in enumerate(cols):
        x0 = label_w + pad + j * (size + pad)
        cv2.putText(sheet, name, (x0 + 2, head_h - 7), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    for i, kind in enumerate(kinds):
        y0 = head_h + pad + i * (size + pad)
        cv2.putText(sheet, kind, (4, y0 + size // 2 + 5), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
        for j, (_, rgb) in enumerate(cols):
            x0 = label_w + pad + j * (size + pad)
            sheet[y0:y0 + size, x0:x0 + size] = make_texture(kind, rgb, seed=0, size=size)
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    if not cv2.imwrite(path, cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write contact sheet to {path!r}")
