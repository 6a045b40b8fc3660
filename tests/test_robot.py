"""Real-physics tests of the differential-drive robot and its discrete-action controller."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from core.actions import ACTION_NAMES
from core.config import compose_config
from scenes.navgrid import NavGrid
from suite.robot import DiffDrive, build_model, default_config

ROOT = Path(__file__).resolve().parents[1]


def _bench():
    spec = importlib.util.spec_from_file_location("robot_precision", ROOT / "benchmarks" / "robot_precision.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def robot_houses(tmp_path_factory) -> list[Path]:
    """Two small generated houses (5 rooms at most)."""
    from scenes.generate import generate

    out = tmp_path_factory.mktemp("robot_houses")
    cfg = compose_config("generate", ["house.max_rooms=5"])
    dirs = []
    for seed in (1, 2):
        d = out / f"house_{seed}"
        generate(seed, d, cfg)
        dirs.append(d)
    return dirs


@pytest.fixture(scope="session")
def rcfg():
    return default_config()


@pytest.fixture()
def sim(robot_houses, rcfg):
    scene = robot_houses[0]
    model = build_model(scene / "scene.xml", rcfg, allow_sliding=False)
    data = mujoco.MjData(model)
    return model, data, DiffDrive(model, data, rcfg, allow_sliding=False), NavGrid.load(scene / "navgrid.npz")


def _free_pose(ng: NavGrid, seed: int = 0) -> tuple[float, float, float]:
    bench = _bench()
    rng = np.random.default_rng(seed)
    for _ in range(1000):
        x, y = ng.sample_free(rng, 1)[0]
        yaw = float(rng.uniform(-math.pi, math.pi))
        if bench.path_clear(ng, x, y, yaw, 0.5):
            return float(x), float(y), yaw
    raise AssertionError("no free pose found")


def test_camera_eye(sim, rcfg):
    model, data, robot, ng = sim
    cam = model.camera("robot/eye")
    assert model.cam_fovy[cam.id] == pytest.approx(90.0)
    assert rcfg.fovy == 90 and rcfg.camera_height == 1.25
    x, y, yaw = _free_pose(ng)
    robot.reset(x, y, yaw)
    pos = data.cam_xpos[cam.id]
    assert pos[2] == pytest.approx(1.25, abs=3e-3)
    base = robot.position()
    assert math.hypot(pos[0] - base[0], pos[1] - base[1]) < rcfg.radius
    look = -data.cam_xmat[cam.id].reshape(3, 3)[:, 2]          # cameras look along their -z
    assert np.allclose(look, [math.cos(yaw), math.sin(yaw), 0.0], atol=2e-3)
    # the robot is invisible to the renderer (groups 0-2 are drawn) and stays inside the radius
    rob = [i for i in range(model.ngeom) if model.geom(i).name.startswith("robot/")]
    assert len(rob) >= 6 and all(model.geom_group[i] == 4 for i in rob)
    chassis = model.geom("robot/chassis")
    assert chassis.size[0] == pytest.approx(0.1)
    mast = model.geom("robot/mast")
    # the camera is in front of the mast (its front face), so it cannot see it even if rendered
    assert model.geom_pos[mast.id][0] + mast.size[0] < model.cam_pos[cam.id][0] < rcfg.radius


def test_forward_and_turn_precision(robot_houses, rcfg):
    bench = _bench()
    rng = np.random.default_rng(7)
    agg: dict[str, list[float]] = {}
    for scene in robot_houses:
        r = bench.measure(scene, rcfg, 25, 25, rng)
        for k, v in r.items():
            agg.setdefault(k, []).extend(v)
    assert len(agg["fwd_err_m"]) >= 50 and len(agg["turn_err_deg"]) >= 50
    assert max(agg["failed"]) == 0 and max(agg["collided"]) == 0
    assert max(agg["fwd_err_m"]) <= 0.01
    assert max(agg["lat_err_m"]) <= 0.01
    assert max(agg["fwd_yaw_deg"]) <= 0.5
    assert max(agg["turn_err_deg"]) <= 0.5
    assert max(agg["turn_disp_m"]) <= 0.01
    # cost proxy that does not depend on machine load: physics steps per action
    assert np.median(agg["steps"]) <= 160
    assert max(agg["steps"]) <= rcfg.done.max_steps


def _wall_approach(ng: NavGrid, rng) -> tuple[float, float, float]:
    """A pose 10 cm before the first non-navigable point straight ahead (a wall or furniture)."""
    for _ in range(500):
        x, y = ng.sample_free(rng, 1)[0]
        yaw = float(rng.uniform(-math.pi, math.pi))
        s = np.arange(0.0, 1.5, 0.01)
        pts = np.stack([x + s * math.cos(yaw), y + s * math.sin(yaw)], 1)
        bad = np.flatnonzero(~np.asarray(ng.is_navigable(pts)))
        if len(bad) and s[bad[0]] >= 0.3:
            d = s[bad[0]] - 0.1
            return float(x + d * math.cos(yaw)), float(y + d * math.sin(yaw)), yaw
    raise AssertionError("no wall approach found")


def test_blocked_move_into_wall(sim, rcfg):
    model, data, robot, ng = sim
    rng = np.random.default_rng(1)
    cap = rcfg.done.max_steps + rcfg.blocked.brake_steps
    for trial in range(3):
        robot.reset(*_wall_approach(ng, rng))
        hit = None
        for _ in range(4):
            res = robot.step(1)
            assert not res.failed, res.reason
            assert 0 < res.physics_steps <= cap
            assert robot.max_penetration < 0.01
            assert all(c.dist > -0.01 for c in data.contact[:data.ncon])
            if res.collided:
                hit = res
                break
        assert hit is not None, "driving at a wall never reported a collision"
        yaw0 = robot.pose()[2]
        turn = robot.step(2)
        assert not turn.failed
        dyaw = math.degrees((robot.pose()[2] - yaw0 + math.pi) % (2 * math.pi) - math.pi)
        assert dyaw == pytest.approx(15.0, abs=2.0)


def test_failure_detection_never_raises(robot_houses, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # MuJoCo writes MUJOCO_LOG.TXT into the cwd on warnings
    scene = robot_houses[0]
    ng = NavGrid.load(scene / "navgrid.npz")
    x, y, yaw = _free_pose(ng)
    # absurd wheel torque: the base flips over
    cfg = default_config(["physics.wheel_force=1e6", "physics.wheel_kv=1e5"])
    model = build_model(scene / "scene.xml", cfg, allow_sliding=False)
    data = mujoco.MjData(model)
    robot = DiffDrive(model, data, cfg, allow_sliding=False)
    robot.reset(x, y, yaw)
    results = [robot.step(1) for _ in range(3)]
    assert results[0].failed and results[0].reason.startswith(("tipped", "unstable", "launched"))
    assert all(r.failed for r in results)               # sticky until reset
    robot.reset(x, y, yaw)                               # reset clears the failure
    assert not robot.step(0).failed

    # robot placed inside an obstacle at reset
    cfg = default_config()
    model = build_model(scene / "scene.xml", cfg, allow_sliding=False)
    data = mujoco.MjData(model)
    robot = DiffDrive(model, data, cfg, allow_sliding=False)
    occ = np.argwhere(ng.occupied & ng.floor)
    p = ng.cell_to_world(occ[len(occ) // 2][None])[0]
    robot.reset(float(p[0]), float(p[1]), 0.0)
    res = robot.step(1)
    assert res.failed and res.reason

    # numerical blow-up (simulated by poisoning the state): reported, not raised
    robot.reset(x, y, yaw)
    assert not robot.step(3).failed
    data.qvel[:] = np.nan
    res = robot.step(1)
    assert res.failed and res.reason.startswith("unstable")


def test_determinism(robot_houses, rcfg):
    scene = robot_houses[1]
    ng = NavGrid.load(scene / "navgrid.npz")
    x, y, yaw = _free_pose(ng, seed=3)
    seq = [1, 2, 1, 3, 3, 1, 0, 2, 1]
    runs = []
    for _ in range(2):
        model = build_model(scene / "scene.xml", rcfg, allow_sliding=False)
        data = mujoco.MjData(model)
        robot = DiffDrive(model, data, rcfg, allow_sliding=False)
        poses = []
        for _rep in range(2):                            # also: reset on the same data repeats exactly
            robot.reset(x, y, yaw)
            poses.append([(robot.step(a).physics_steps, robot.pose()) for a in seq])
        assert poses[0] == poses[1]
        runs.append(poses[0])
    assert runs[0] == runs[1]


def test_actions_and_errors(sim, robot_houses):
    model, data, robot, ng = sim
    assert ACTION_NAMES == {0: "STOP", 1: "MOVE_FORWARD", 2: "TURN_LEFT", 3: "TURN_RIGHT"}
    robot.reset(*_free_pose(ng))
    p0 = robot.pose()
    res = robot.step(0)
    assert res.physics_steps == 0 and not res.collided and not res.failed and robot.pose() == p0
    with pytest.raises(ValueError, match="MOVE_FORWARD"):
        robot.step(7)
    # the config's collision radius must match the robot's chassis
    with pytest.raises(ValueError, match="radius"):
        build_model(robot_houses[0] / "scene.xml", default_config(["radius=0.2"]), allow_sliding=False)


# -- contact rules ---------------------------------------------------------------------------
# tests/assets/walls.xml: a 4 x 4 m room whose inner wall faces lie at x, y = +-2.0 m.
WALLS = ROOT / "tests" / "assets" / "walls.xml"


def _walls(allow_sliding: bool):
    cfg = default_config()
    model = build_model(WALLS, cfg, allow_sliding=allow_sliding)
    data = mujoco.MjData(model)
    return model, data, DiffDrive(model, data, cfg, allow_sliding=allow_sliding)


def _touches_house(model, data) -> bool:
    """A robot geom in contact with anything but the floor."""
    for i in range(data.ncon):
        names = {model.geom(int(g)).name for g in data.contact[i].geom}
        if any(n.startswith("robot/") for n in names) and not names & {"floor"} and not all(
                n.startswith("robot/") for n in names):
            return True
    return False


def _forward(robot, x, y, yaw_deg):
    robot.reset(x, y, math.radians(yaw_deg))
    p0 = robot.pose()
    res = robot.step(1)
    p1 = robot.pose()
    dyaw = math.degrees((p1[2] - p0[2] + math.pi) % (2 * math.pi) - math.pi)
    return res, p1[0] - p0[0], p1[1] - p0[1], dyaw


@pytest.mark.parametrize("yaw_deg", [45.0, 135.0 - 180.0])
def test_sliding_forward_at_45_degrees_moves_along_the_wall(yaw_deg):
    model, data, robot = _walls(True)
    res, dx, dy, dyaw = _forward(robot, 1.88, 0.0, yaw_deg)       # 2 cm off the east wall
    assert res.collided and res.blocked and res.slid and not res.failed
    assert abs(dy) == pytest.approx(0.25 * math.cos(math.radians(45)), abs=0.02)
    assert math.copysign(1.0, dy) == math.copysign(1.0, yaw_deg)
    assert 0.0 <= dx < 0.03                                       # up to the wall, not into it
    assert abs(dyaw) < 0.5
    assert not _touches_house(model, data)                        # the end pose is collision-free


def test_without_sliding_the_same_forward_stops_at_the_wall():
    _, _, robot = _walls(False)
    res, dx, dy, _ = _forward(robot, 1.88, 0.0, 45.0)
    assert res.collided and res.blocked and not res.slid
    assert dy < 0.05


@pytest.mark.parametrize("allow_sliding", [True, False])
@pytest.mark.parametrize("start", [(1.88, 0.0, 0.0), (1.85, 1.85, 45.0)], ids=["head-on", "corner"])
def test_head_on_and_into_a_corner_nothing_moves_sideways(allow_sliding, start):
    _, _, robot = _walls(allow_sliding)
    x, y, yaw_deg = start
    res, dx, dy, dyaw = _forward(robot, x, y, yaw_deg)
    assert res.collided and res.blocked and not res.slid
    h = math.radians(yaw_deg)
    sideways = -dx * math.sin(h) + dy * math.cos(h)
    assert abs(sideways) < 0.005 and abs(dyaw) < 0.5


def test_without_sliding_the_controller_is_unchanged():
    """150 forward-heavy actions in the walls room reproduce, pose by pose, what the controller
    did before the sliding rule existed (recorded then: tests/assets/no_sliding_trajectory.json)."""
    import json

    _, _, robot = _walls(False)
    want = json.loads((ROOT / "tests" / "assets" / "no_sliding_trajectory.json").read_text())
    robot.reset(0.3, -0.2, math.radians(30))
    for action, x, y, yaw, collided, failed, steps in want:
        res = robot.step(action)
        got = robot.pose()
        assert np.allclose(got, [float(x), float(y), float(yaw)], rtol=0, atol=1e-7)
        assert (res.collided, res.failed, res.physics_steps) == (collided, failed, steps)


def _walk(allow_sliding: bool, n: int = 160, seed: int = 3) -> tuple[float, float]:
    """A walker that presses FORWARD, turning now and then: (metres per FORWARD, worst heading
    change in a FORWARD, degrees)."""
    _, _, robot = _walls(allow_sliding)
    rng = np.random.default_rng(seed)
    robot.reset(-0.5, -1.0, 0.3)
    moved, worst, forwards = 0.0, 0.0, 0
    for _ in range(n):
        a = 1 if rng.random() < 0.85 else int(rng.choice([2, 3]))
        x0, y0, h0 = robot.pose()
        res = robot.step(a)
        assert not res.failed
        x1, y1, h1 = robot.pose()
        if a == 1:
            forwards += 1
            moved += math.hypot(x1 - x0, y1 - y0)
            worst = max(worst, abs(math.degrees((h1 - h0 + math.pi) % (2 * math.pi) - math.pi)))
    return moved / forwards, worst


def test_a_forward_pressing_walker_covers_more_ground_with_sliding():
    slide, slide_turn = _walk(True)
    stop, _ = _walk(False)
    assert slide > 1.5 * stop, (slide, stop)
    assert slide_turn < 0.5


def test_a_model_built_for_one_rule_is_refused_by_the_other():
    cfg = default_config()
    model = build_model(WALLS, cfg, allow_sliding=False)
    with pytest.raises(ValueError, match="allow_sliding"):
        DiffDrive(model, mujoco.MjData(model), cfg, allow_sliding=True)
