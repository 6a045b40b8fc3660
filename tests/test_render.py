"""Rendering a real house: metric depth agrees with ray casts, segmentation gives classes."""

import math

import mujoco
import numpy as np
import pytest

from scenes.categories import CLASS_ID
from scenes.navgrid import NavGrid
from scenes.render import FrameRenderer, load_scene


@pytest.fixture(scope="module")
def scene(house):
    model, meta = load_scene(house)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    r = FrameRenderer(model)
    r.set_labels(meta["geoms"])
    yield model, data, r, meta, NavGrid.load(house / "navgrid.npz")
    r.close()


def test_depth_is_metric_z_depth(scene):
    model, data, r, _, ng = scene
    rng = np.random.default_rng(0)
    checked = 0
    for x, y in ng.sample_free(rng, 6):
        yaw = float(rng.uniform(-math.pi, math.pi))
        z = ng.floor_z + 1.25
        r.look(x, y, z, yaw)
        rgb, depth = r.rgbd(data)
        assert rgb.shape == (224, 224, 3) and rgb.dtype == np.uint8 and depth.dtype == np.float32
        assert rgb.std() > 5, "blank frame"
        geomid = np.zeros(1, np.int32)
        # Rays through the optical axis and 30 degrees to the side: z-depth = distance * cos(angle).
        for px, ang in ((112, 0.0), (112 + 112 * math.tan(math.radians(30)), math.radians(30))):
            d = np.array([math.cos(yaw - ang), math.sin(yaw - ang), 0.0])
            # Opaque visual geoms only (group 1): depth sees through translucent glass (group 2).
            dist = mujoco.mj_ray(model, data, np.array([x, y, z]), d, np.array([0, 1, 0, 0, 0, 0], np.uint8), 1, -1, geomid)
            if dist < 0 or dist > 9:
                continue
            col = int(round(px - 0.5)) if ang else 112
            got = float(depth[111:113, col - 1:col + 1].mean())
            assert got == pytest.approx(dist * math.cos(ang), abs=0.03 + 0.01 * dist), (x, y, yaw, ang)
            checked += 1
    assert checked >= 4


def test_near_plane_does_not_clip_close_walls(scene):
    model, data, r, _, ng = scene
    # Stand 0.15 m in front of the wall closest to a free cell and look at it.
    rng = np.random.default_rng(1)
    geomid = np.zeros(1, np.int32)
    for x, y in ng.sample_free(rng, 20):
        for yaw in np.linspace(-math.pi, math.pi, 16, endpoint=False):
            d = np.array([math.cos(yaw), math.sin(yaw), 0.0])
            p = np.array([x, y, ng.floor_z + 1.25])
            dist = mujoco.mj_ray(model, data, p, d, np.array([0, 1, 0, 0, 0, 0], np.uint8), 1, -1, geomid)
            if 0.3 < dist < 3.0:
                eye = p + d * (dist - 0.15)
                r.look(*eye, float(yaw))
                _, depth = r.rgbd(data)
                assert float(depth[112, 112]) == pytest.approx(0.15, abs=0.01)
                return
    pytest.fail("no wall found to test against")


def test_segmentation_classes_match_the_scene(scene):
    model, data, r, meta, ng = scene
    rng = np.random.default_rng(2)
    seen = set()
    present = {CLASS_ID[v["category"]] for v in meta["objects"].values()}
    for x, y in ng.sample_free(rng, 8):
        r.look(x, y, ng.floor_z + 1.25, float(rng.uniform(-math.pi, math.pi)))
        cls, obj = r.segmentation(data)
        assert cls.shape == (224, 224) and obj.shape == (224, 224)
        labels = set(np.unique(cls).tolist())
        assert labels <= present | {0}
        # Object ids and classes agree pixel by pixel.
        for oid in np.unique(obj):
            if oid >= 0:
                assert set(np.unique(cls[obj == oid]).tolist()) == {CLASS_ID[meta["objects"][str(oid)]["category"]]}
        seen |= labels
    assert {CLASS_ID["structure"], CLASS_ID["free_space"]} <= seen
    assert len(seen - {0, CLASS_ID["structure"], CLASS_ID["free_space"]}) >= 2


def test_floor_pixels_are_free_space(scene):
    model, data, r, meta, ng = scene
    x, y = ng.sample_free(np.random.default_rng(3), 1)[0]
    r.look(x, y, ng.floor_z + 1.25, 0.0, pitch=-math.pi / 2 + 0.05)  # look straight down
    cls, _ = r.segmentation(data)
    assert cls[112, 112] == CLASS_ID["free_space"]
