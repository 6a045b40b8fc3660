"""Training frames for the suite's encoders: rendered once per house, cached as .npz.

Each frame is taken from a random navigable pose of the house's nav grid at camera height
1.25 m (VLN-CE's), a uniform random heading and a small pitch jitter (the robot's camera
wobbles a little), and carries:
  * ``rgb`` (N, H, W, 3) uint8, ``depth`` (N, H, W) float16 metres, ``seg`` (N, H, W) uint8
    class ids (the simulator's segmentation ground truth);
  * ``free`` (N, E, E) bool: the egocentric navigable patch *in front of* the camera, sampled
    from ``NavGrid.free`` rotated to the heading. Row 0 is farthest ahead, row E-1 touches the
    camera; column 0 is on the left. It includes cells hidden behind walls, so predicting it
    from depth needs more than re-projecting the visible floor;
  * ``poses`` (N, 5) float32: x, y, z, yaw, pitch.

Poses come from a generator seeded by (seed, house name), so a house's frames do not depend on
which other houses are rendered or in what order, and the same seed gives the same frames.
"""

from __future__ import annotations

import json
import os
import zlib
from pathlib import Path
from typing import Iterable

import numpy as np

import scenes  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
import mujoco

from scenes.navgrid import NavGrid
from scenes.render import FrameRenderer, load_scene

__all__ = ["CAMERA_HEIGHT", "sample_poses", "ego_free", "render_house", "house_frames",
           "split_frames", "houses_frames", "dataset_root", "FRAME_KEYS"]

CAMERA_HEIGHT = 1.25
FRAME_KEYS = ("rgb", "depth", "seg", "free", "poses")
_CACHE_VERSION = 1


def house_rng(seed: int, house: str) -> np.random.Generator:
    """Per-house generator: independent of the order / subset of houses rendered."""
    return np.random.default_rng([int(seed), zlib.crc32(house.encode())])


def sample_poses(grid: NavGrid, n: int, rng: np.random.Generator, height: float = CAMERA_HEIGHT,
                 pitch_std_deg: float = 3.0) -> np.ndarray:
    """(n, 5) camera poses x, y, z, yaw, pitch on the largest free component."""
    xy = grid.sample_free(rng, n)
    yaw = rng.uniform(-np.pi, np.pi, n)
    pitch = np.clip(rng.normal(0.0, np.radians(pitch_std_deg), n), -np.radians(10), np.radians(10))
    z = np.full(n, grid.floor_z + height)
    return np.stack([xy[:, 0], xy[:, 1], z, yaw, pitch], 1).astype(np.float32)


def ego_free(grid: NavGrid, x: float, y: float, yaw: float, cells: int = 32, res: float = 0.2) -> np.ndarray:
    """(cells, cells) bool navigable patch in front of (x, y) facing yaw; see module docstring.

    Each cell takes the nav-grid value at its centre (nearest neighbour; nav cells are 5 cm,
    much finer than the 20 cm patch cells). Outside the grid counts as not navigable.
    """
    fwd = (cells - np.arange(cells) - 0.5) * res             # row 0 farthest
    left = (cells / 2 - np.arange(cells) - 0.5) * res        # column 0 leftmost
    f, l = np.meshgrid(fwd, left, indexing="ij")
    c, s = np.cos(yaw), np.sin(yaw)
    wx = x + f * c - l * s
    wy = y + f * s + l * c
    return np.asarray(grid.is_navigable(np.stack([wx, wy], -1)), dtype=bool)


def render_house(scene_dir: str | Path, n: int, seed: int, size: int = 224, ego_cells: int = 32,
                 ego_res: float = 0.2) -> dict[str, np.ndarray]:
    """Render n frames of one house (see module docstring for the arrays)."""
    scene_dir = Path(scene_dir)
    grid = NavGrid.load(scene_dir / "navgrid.npz")
    poses = sample_poses(grid, n, house_rng(seed, scene_dir.name))
    model, meta = load_scene(scene_dir)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    out = {"rgb": np.empty((n, size, size, 3), np.uint8), "depth": np.empty((n, size, size), np.float16),
           "seg": np.empty((n, size, size), np.uint8), "free": np.empty((n, ego_cells, ego_cells), bool),
           "poses": poses}
    with FrameRenderer(model, size, size) as r:
        r.set_labels(meta["geoms"])
        for k, (x, y, z, yaw, pitch) in enumerate(poses):
            r.look(float(x), float(y), float(z), float(yaw), float(pitch))
            rgb, depth = r.rgbd(data)
            seg, _ = r.segmentation(data)
            out["rgb"][k], out["seg"][k] = rgb, seg
            out["depth"][k] = np.minimum(depth, 60000.0)  # fp16 range; far misses stay "far"
            out["free"][k] = ego_free(grid, float(x), float(y), float(yaw), ego_cells, ego_res)
    return out


def _cache_path(cache_dir: Path, house: str, n: int, seed: int, size: int, ego_cells: int, ego_res: float) -> Path:
    return cache_dir / f"{house}_n{n}_s{seed}_r{size}_e{ego_cells}x{int(round(ego_res * 100))}cm_v{_CACHE_VERSION}.npz"


def house_frames(scene_dir: str | Path, cache_dir: str | Path, n: int, seed: int, size: int = 224,
                 ego_cells: int = 32, ego_res: float = 0.2) -> dict[str, np.ndarray]:
    """Frames of one house from the cache, rendering (and caching) them on a miss.

    The file name holds every parameter that changes the frames, so a changed setting never
    reads stale frames; writes go through a temp file + rename so an interrupted run leaves no
    truncated cache.
    """
    scene_dir, cache_dir = Path(scene_dir), Path(cache_dir)
    path = _cache_path(cache_dir, scene_dir.name, n, seed, size, ego_cells, ego_res)
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in FRAME_KEYS}
    frames = render_house(scene_dir, n, seed, size, ego_cells, ego_res)
    cache_dir.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp.npz")
    np.savez_compressed(tmp, **frames)
    tmp.replace(path)
    return frames


def dataset_root(data_dir: str | Path, dataset: str) -> Path:
    return Path(data_dir) / "datasets" / dataset


def split_frames(data_dir: str | Path, dataset: str, split: str, n_per_house: int, seed: int,
                 size: int = 224, ego_cells: int = 32, ego_res: float = 0.2,
                 max_houses: int | None = None, progress: bool = True) -> dict[str, np.ndarray]:
    """Concatenated frames of a split's houses (``dataset.json`` "houses"), cached under
    ``<data_dir>/frames/<dataset>/``. ``split`` is a house group: train | val_unseen | test."""
    root = dataset_root(data_dir, dataset)
    info = json.loads((root / "dataset.json").read_text())
    houses: list[str] = list(info["houses"][split])[:max_houses]
    if not houses:
        raise ValueError(f"{root}: no houses in group {split!r}")
    return houses_frames([root / "scenes" / h for h in houses], Path(data_dir) / "frames" / dataset, n_per_house,
                         seed, size, ego_cells, ego_res, desc=f"frames {split}", progress=progress)


def houses_frames(scene_dirs: list[Path], cache_dir: str | Path, n_per_house: int, seed: int, size: int = 224,
                  ego_cells: int = 32, ego_res: float = 0.2, desc: str = "frames",
                  progress: bool = True) -> dict[str, np.ndarray]:
    """Concatenated (cached) frames of the given house folders, in order."""
    return concat_frames(house_frames(d, cache_dir, n_per_house, seed, size, ego_cells, ego_res)
                         for d in _progress(list(scene_dirs), desc, progress))


def concat_frames(parts: Iterable[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    parts = list(parts)
    return {k: np.concatenate([p[k] for p in parts]) for k in FRAME_KEYS}


def _progress(items: list, desc: str, enabled: bool):
    if not enabled:
        return items
    from tqdm import tqdm
    return tqdm(items, desc=desc, unit="house")
