"""Offscreen RGB-D (and segmentation) rendering with one draw pass per frame.

`mujoco.Renderer` renders depth as a separate pass with textures and lights off; reading
colour and depth from the same `mjr_render` is identical and about 1.5x faster on a software
rasteriser. The renderer keeps one GL context, scene and camera for its lifetime (building
them per frame, as dm_control's `physics.render` does, doubles the cost).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np




class FrameRenderer:
    """RGB, metric depth and per-pixel class / object ids from a free camera or a model camera."""

    def __init__(self, model: mujoco.MjModel, width: int = 224, height: int = 224, max_geom: int = 4000) -> None:
        self.model = model
        self.width, self.height = width, height
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(f"{width}x{height} exceeds the model's offscreen buffer "
                             f"{model.vis.global_.offwidth}x{model.vis.global_.offheight} (<visual><global offwidth/offheight>)")
        self._gl = mujoco.GLContext(width, height)
        self._gl.make_current()
        self.scene = mujoco.MjvScene(model, maxgeom=max_geom)
        self.context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.option = mujoco.MjvOption()
        self.camera = mujoco.MjvCamera()
        self.viewport = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), np.uint8)
        self._depth = np.empty((height, width), np.float32)
        self._geom_class = np.zeros(model.ngeom + 1, np.uint8)
        self._geom_object = np.full(model.ngeom + 1, -1, np.int32)
        extent = model.stat.extent
        self.near = float(model.vis.map.znear * extent)
        self.far = float(model.vis.map.zfar * extent)

    def set_labels(self, geom_objects: list[tuple[str, int, int]]) -> None:
        """Geom name -> (object id, class id), as written by the converter into scene.json."""
        for name, oid, cid in geom_objects:
            gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)
            if gid < 0:
                raise KeyError(f"geom {name!r} from scene.json is not in the model")
            self._geom_object[gid] = oid
            self._geom_class[gid] = cid

    def look(self, x: float, y: float, z: float, yaw: float, pitch: float = 0.0) -> None:
        """Point the free camera from (x, y, z) along heading yaw (radians, 0 = +x)."""
        c = self.camera
        c.type = mujoco.mjtCamera.mjCAMERA_FREE
        d = 1.0
        c.lookat[:] = (x + d * math.cos(yaw) * math.cos(pitch), y + d * math.sin(yaw) * math.cos(pitch),
                       z + d * math.sin(pitch))
        c.distance = d
        c.azimuth = math.degrees(yaw)
        c.elevation = math.degrees(pitch)

    def use_camera(self, name_or_id: str | int) -> None:
        cid = name_or_id if isinstance(name_or_id, int) else mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, name_or_id)
        if cid < 0:
            raise KeyError(f"no camera {name_or_id!r} in the model")
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = cid

    def _draw(self, data: mujoco.MjData) -> None:
        self._gl.make_current()
        mujoco.mjv_updateScene(self.model, data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        mujoco.mjr_render(self.viewport, self.scene, self.context)

    def rgbd(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(rgb uint8 (H, W, 3), depth float32 metres (H, W)) from one render pass."""
        self._draw(data)
        mujoco.mjr_readPixels(self._rgb, self._depth, self.viewport, self.context)
        rgb = np.flipud(self._rgb).copy()
        z = np.flipud(self._depth)
        # OpenGL depth buffer -> metric z-depth along the optical axis.
        depth = self.near / (1.0 - z * (1.0 - self.near / self.far))
        return rgb, depth.astype(np.float32)

    def segmentation(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(class ids uint8 (H, W), object ids int32 (H, W), -1 / void where no labelled geom)."""
        flags = self.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            self._draw(data)
            mujoco.mjr_readPixels(self._rgb, None, self.viewport, self.context)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        px = np.flipud(self._rgb).astype(np.int32)
        seg = px[..., 0] + px[..., 1] * 256 + px[..., 2] * 65536 - 1  # index into scene.geoms, -1 = none
        ngeom = self.scene.ngeom
        geom_ids = np.full(ngeom + 1, self.model.ngeom, np.int32)  # sentinel -> unlabelled
        for i in range(ngeom):
            g = self.scene.geoms[i]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                geom_ids[g.segid] = g.objid
        seg = np.where((seg >= 0) & (seg < ngeom), seg, ngeom)
        gid = geom_ids[seg]
        return self._geom_class[gid], self._geom_object[gid]

    def close(self) -> None:
        if self._gl is not None:
            self._gl.free()
            self._gl = None
        self.context.free()

    def __enter__(self) -> "FrameRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def load_scene(scene_dir: Path) -> tuple[mujoco.MjModel, dict]:
    """Model and scene.json of a converted scene."""
    scene_dir = Path(scene_dir)
    meta_path = scene_dir / "scene.json"
    if not meta_path.exists():
        raise FileNotFoundError(f"{scene_dir}: no scene.json (not a converted scene; run python -m scenes.convert)")
    meta = json.loads(meta_path.read_text())
    model = mujoco.MjModel.from_xml_path(str(scene_dir / meta["mjcf"]))
    return model, meta


