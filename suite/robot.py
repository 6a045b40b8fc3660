"""Differential-drive robot and the closed-loop controller behind VLN-CE's discrete actions.

VLN-CE's actions (STOP, MOVE_FORWARD 0.25 m, TURN_LEFT / TURN_RIGHT 15 deg) are executed through
the physics: the two wheel velocity servos are the only inputs, nothing is teleported and qpos is
never written during an action. The controller tracks an *absolute* target pose that advances by
exactly one action from the previous target (so errors do not accumulate over an episode); a
trapezoidal feed-forward profile moves a reference pose from the old target to the new one and a
pose-tracking law (longitudinal, lateral-through-heading and heading-hold feedback in the robot
frame) turns the reference error into base speed / yaw rate, then into wheel speeds. The action
ends once the profile is over and the base is within tolerance and nearly stopped, or at a step
cap. A move whose reference runs away from the base (commanded vs. achieved motion) is "blocked":
the wheels brake, the target is reset to the actual pose and the result says collided.

Two contact rules (`allow_sliding`, the env's `env.allow_sliding`): without sliding (the
physical rule) a blocked FORWARD ends where the obstacle stopped it. With sliding (VLN-CE's
R2R-CE rule, habitat-sim's `allow_sliding`) a blocked FORWARD continues along the obstacle: the
end position is the commanded displacement less its component into the obstacle, and the heading
at the end is the heading at the start. The slide is a differential-drive manoeuvre hidden inside
the one action (turn in place towards the slide's end, drive there, turn back), executed by the
same controller through the same physics. A manoeuvre rather than a second, holonomic base
mode: both tracks then run the same robot, the same wheels and the same contacts, and differ only
in what one action does after a bump. The base is round, so turning in place next to the obstacle
sweeps no new volume. The obstacle's direction is the contact normal the physics reported when the
move was blocked (never the nav grid, which is more conservative than the collision geometry);
the slide ends `slide.clearance_m` off the obstacle, so the end pose touches nothing.

Failures (tipping, sinking, launching, deep penetration, NaN / bad accelerations) never raise:
they are reported as StepResult.failed with a reason, and stay reported until reset().

All numbers (gains, tolerances, limits, timestep) come from core/conf/robot/default.yaml.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from core.actions import ACTION_NAMES
from core.config import CONF_DIR

__all__ = ["ROBOT_XML", "PREFIX", "build_model", "default_config", "StepResult", "DiffDrive"]

ROBOT_XML = Path(__file__).resolve().parent / "assets" / "robot.xml"
PREFIX = "robot/"
_SUPPORT = ("wheel_left", "wheel_right", "caster_front", "caster_back")   # geoms meant to touch the floor
_BUMPER = ("chassis", "mast")                                              # geoms that meet obstacles


def default_config(overrides: list[str] | tuple[str, ...] = ()) -> Any:
    """core/conf/robot/default.yaml as an OmegaConf object, with dotted `key=value` overrides.

    Loaded directly (not through Hydra) because the robot config is a group that other configs
    pull in; tests and benchmarks need it stand-alone.
    """
    from omegaconf import OmegaConf

    cfg = OmegaConf.load(Path(CONF_DIR) / "robot" / "default.yaml")
    if overrides:
        cfg = OmegaConf.merge(cfg, OmegaConf.from_dotlist(list(overrides)))
    return cfg


def build_model(scene_xml: str | Path, cfg: Any, *, allow_sliding: bool) -> mujoco.MjModel:
    """House scene + robot in one model (the camera is then 'robot/eye').

    The scene's spec is loaded and the robot's spec attached at the world origin with the prefix
    'robot/', so one compiled model holds both (one MjData, one collision pass). Settings that
    the controller relies on are applied here from cfg rather than hard-coded in the XML: the
    timestep (the robot's, not the scene's 2 ms: the cost per action is dominated by physics
    steps), implicitfast integration (stiff wheel servos stay stable), the wheel servo gain and
    force limit (unlimited torque flips the base), the robot's contact stiffness, the camera's
    height and fovy. The collision radius in cfg is checked against the chassis so the navgrid's
    robot radius and the physical robot cannot silently disagree.

    Under the sliding rule the chassis and mast are a frictionless bumper (condim 1, winning
    over the house's condim 3 by priority, as the casters do): the rule moves the robot along
    obstacles, and wall friction at the bumper's rim would otherwise yaw the base on every
    glancing bump and hold it when it turns in place against a wall.
    """
    scene = mujoco.MjSpec.from_file(str(scene_xml))
    robot = mujoco.MjSpec.from_file(str(cfg.xml or ROBOT_XML))
    ph = cfg.physics
    for act in robot.actuators:
        act.gainprm[0] = float(ph.wheel_kv)
        act.biasprm[2] = -float(ph.wheel_kv)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-float(ph.wheel_force), float(ph.wheel_force)]
    for g in robot.geoms:
        support = g.name in _SUPPORT
        g.solref = [float(v) for v in (ph.support_solref if support else ph.contact_solref)]
        if allow_sliding and g.name in _BUMPER:
            g.condim, g.priority, g.friction = 1, 1, [0.0, 0.0, 0.0]
    cam = robot.camera("eye")
    cam.pos = [cam.pos[0], cam.pos[1], float(cfg.camera_height) - float(cfg.floor_z)]
    cam.fovy = float(cfg.fovy)
    site = robot.site("eye_site")
    site.pos = list(cam.pos)
    chassis = robot.geom("chassis")
    if abs(chassis.size[0] - float(cfg.radius)) > 1e-9:
        raise ValueError(f"robot chassis radius {chassis.size[0]} != cfg.radius {cfg.radius}")
    frame = scene.worldbody.add_frame()
    scene.attach(robot, prefix=PREFIX, frame=frame)
    scene.option.timestep = float(ph.timestep)
    scene.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    model = scene.compile()
    model.opt.timestep = float(ph.timestep)
    return model


@dataclass
class StepResult:
    """Outcome of one action.

    collided: the move was blocked (commanded vs. achieved motion) or the robot touched the house
        with anything but its wheels / casters on the floor - VLN-CE's collision count.
    failed: tipped over / sank / unstable; the episode must end as failed (never an exception, so
        a benchmark run survives a bad scene or bad settings).
    reason: human-readable cause of failure, e.g. "tipped: roll 31 deg", else None.
    physics_steps: mj_step calls spent on this action (the cost driver).
    blocked: the commanded motion was stopped short by an obstacle.
    slid: a blocked FORWARD continued along the obstacle (sliding rule only).
    """

    collided: bool
    failed: bool
    reason: str | None
    physics_steps: int
    blocked: bool = False
    slid: bool = False


@dataclass
class _Move:
    """What one closed-loop motion did (see DiffDrive._move)."""
    collided: bool
    blocked: bool
    done: bool
    failure: str | None
    steps: int
    pen: float
    met: tuple[float, float] = (0.0, 0.0)     # (x, y) where the motion ended or was blocked


def _wrap(a: float) -> float:
    """Angle to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class _Profile:
    """Trapezoidal (or triangular) velocity profile over a distance D >= 0: s(t), v(t)."""

    __slots__ = ("D", "v", "a", "t1", "t2", "T")

    def __init__(self, D: float, vmax: float, amax: float) -> None:
        self.D, self.a = D, amax
        if D <= 0.0:
            self.v = self.t1 = self.t2 = self.T = 0.0
            return
        if D * amax < vmax * vmax:          # never reaches vmax
            self.v = math.sqrt(D * amax)
            self.t1 = self.t2 = self.v / amax
        else:
            self.v = vmax
            self.t1 = vmax / amax
            self.t2 = D / vmax
        self.T = self.t1 + self.t2

    def __call__(self, t: float) -> tuple[float, float]:
        if t >= self.T:
            return self.D, 0.0
        if t < self.t1:
            return 0.5 * self.a * t * t, self.a * t
        if t < self.t2:
            return 0.5 * self.a * self.t1 * self.t1 + self.v * (t - self.t1), self.v
        r = self.T - t
        return self.D - 0.5 * self.a * r * r, self.a * r


class DiffDrive:
    """Closed-loop executor of VLN-CE's discrete actions on the robot in `model` / `data`."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, cfg: Any, *, allow_sliding: bool) -> None:
        self.m, self.d, self.cfg = model, data, cfg
        self.allow_sliding = bool(allow_sliding)
        if self.allow_sliding != bool(model.geom_condim[model.geom(PREFIX + "chassis").id] == 1):
            raise ValueError(f"DiffDrive(allow_sliding={allow_sliding}) needs a model built with "
                             f"build_model(..., allow_sliding={allow_sliding})")
        self.body = model.body(PREFIX + "base").id
        jnt = model.body_jntadr[self.body]
        self.qadr = int(model.jnt_qposadr[jnt])
        self.vadr = int(model.jnt_dofadr[jnt])
        self.wheel_q = [int(model.jnt_qposadr[model.joint(PREFIX + n).id]) for n in ("wheel_left", "wheel_right")]
        self.act = [model.actuator(PREFIX + n).id for n in ("wheel_left", "wheel_right")]
        wl, wr = model.geom(PREFIX + "wheel_left"), model.geom(PREFIX + "wheel_right")
        self.wheel_r = float(wl.size[0])
        # track from the wheel bodies' offsets in the base frame
        self.track = float(model.body_pos[model.body(PREFIX + "wheel_left").id][1]
                           - model.body_pos[model.body(PREFIX + "wheel_right").id][1])
        robot_geoms = [i for i in range(model.ngeom) if model.geom_bodyid[i] in
                       (self.body, wl.bodyid[0], wr.bodyid[0])]
        self.is_robot = np.zeros(model.ngeom, dtype=bool)
        self.is_robot[robot_geoms] = True
        self.is_support = np.zeros(model.ngeom, dtype=bool)
        self.is_support[[model.geom(PREFIX + n).id for n in _SUPPORT]] = True
        ph = cfg.physics
        self.dt = float(model.opt.timestep)
        self.sub = int(ph.substeps)
        self.fwd = float(cfg.forward_m)
        self.turn = math.radians(float(cfg.turn_deg))
        pr, g, dn, bl, fl = cfg.profile, cfg.gains, cfg.done, cfg.blocked, cfg.failure
        self.v_max, self.a_max = float(pr.v_max), float(pr.a_max)
        self.w_max, self.al_max = float(pr.w_max), float(pr.alpha_max)
        self.kx, self.ky, self.kth = float(g.k_x), float(g.k_y), float(g.k_yaw)
        self.kdv, self.kdw = float(g.kd_v), float(g.kd_yaw)
        self.v_lim, self.w_lim = float(g.v_limit), float(g.w_limit)
        self.pos_tol, self.yaw_tol = float(dn.pos_tol), math.radians(float(dn.yaw_tol_deg))
        self.v_tol, self.w_tol = float(dn.v_tol), float(dn.w_tol)
        self.max_steps = int(dn.max_steps)
        self.lag_m, self.lag_yaw = float(bl.lag_m), math.radians(float(bl.lag_yaw_deg))
        self.brake_steps = int(bl.brake_steps)
        self.tilt_cos = math.cos(math.radians(float(fl.tilt_deg)))
        self.floor_z = float(cfg.floor_z)
        self.z_lo = self.floor_z - float(fl.sink_m)
        self.z_hi = self.floor_z + float(fl.rise_m)
        self.speed_lim = float(fl.speed)
        self.pen_fail = float(fl.penetration_m)
        self.slide_min, self.clearance = float(cfg.slide.min_m), float(cfg.slide.clearance_m)
        self.sens_chassis = int(model.sensor_adr[model.sensor(PREFIX + "hit_chassis").id])
        self.sens_mast = int(model.sensor_adr[model.sensor(PREFIX + "hit_mast").id])
        self.target = (0.0, 0.0, 0.0)
        self.max_penetration = 0.0      # deepest robot contact seen during the last reset()/step()
        self._failure: str | None = None
        self._warn0 = 0

    # -- state -----------------------------------------------------------------------------

    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) of the base in the world (radians), from the free joint."""
        q = self.d.qpos
        a = self.qadr
        w, x, y, z = q[a + 3], q[a + 4], q[a + 5], q[a + 6]
        return float(q[a]), float(q[a + 1]), math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def position(self) -> np.ndarray:
        """(3,) position of the base origin, which is on the floor between the wheels."""
        return self.d.qpos[self.qadr:self.qadr + 3].copy()

    def _warnings(self) -> int:
        w = self.d.warning
        return int(w[mujoco.mjtWarning.mjWARN_BADQACC].number + w[mujoco.mjtWarning.mjWARN_BADQPOS].number
                   + w[mujoco.mjtWarning.mjWARN_BADQVEL].number)

    def _check_failure(self) -> str | None:
        """Reason the state is unusable (tipped / sank / unstable), or None."""
        d, a = self.d, self.qadr
        if self._warnings() != self._warn0:
            return "unstable: simulator reported bad qacc/qpos/qvel (state was reset by MuJoCo)"
        q = d.qpos[a:a + 7]
        v = d.qvel[self.vadr:self.vadr + 6]
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            return "unstable: qpos/qvel not finite"
        zz = d.xmat[self.body][8]
        if zz < self.tilt_cos:
            return f"tipped: tilt {math.degrees(math.acos(max(-1.0, min(1.0, zz)))):.0f} deg"
        if q[2] < self.z_lo:
            return f"sank: z={q[2]:.3f}"
        if q[2] > self.z_hi:
            return f"launched: z={q[2]:.3f}"
        sp = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if sp > self.speed_lim or abs(v[3]) + abs(v[4]) + abs(v[5]) > 10.0 * self.speed_lim:
            return f"unstable: speed {sp:.1f} m/s"
        return None

    def _contacts(self) -> tuple[bool, float]:
        """(touching the house with anything but wheels/casters on the floor, deepest robot contact)."""
        d = self.d
        n = d.ncon
        if n == 0:
            return False, 0.0
        con = d.contact
        g = con.geom[:n]
        r1, r2 = self.is_robot[g[:, 0]], self.is_robot[g[:, 1]]
        robot = r1 ^ r2
        if not robot.any():
            return False, 0.0
        dist = con.dist[:n][robot]
        pen = float(max(0.0, -dist.min()))
        rg = np.where(r1, g[:, 0], g[:, 1])[robot]
        floorlike = self.is_support[rg] & (np.abs(con.frame[:n, 2][robot]) > 0.9)
        return bool((~floorlike).any()), pen

    # -- reset -----------------------------------------------------------------------------

    def reset(self, x: float, y: float, yaw: float) -> None:
        """Put the base at (x, y, yaw) with the wheels on the floor, zero velocities, settle briefly.

        Everything comes from mj_resetData plus this pose, so the same reset followed by the same
        actions gives bit-identical trajectories. After the settle the target is the actual pose
        (the settle moves the base by well under a millimetre). A state that is already bad (e.g.
        the robot was put inside a wall) is remembered and returned by the next step() as failed.
        """
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        a = self.qadr
        d.qpos[a:a + 3] = (x, y, self.floor_z)
        d.qpos[a + 3:a + 7] = (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))
        d.ctrl[self.act] = 0.0
        self._warn0 = self._warnings()
        self._failure = None
        mujoco.mj_forward(m, d)
        _, pen = self._contacts()
        self.max_penetration = pen
        steps = int(self.cfg.physics.settle_steps)
        mujoco.mj_step(m, d, steps)
        _, pen2 = self._contacts()
        self.max_penetration = max(pen, pen2)
        self._failure = self._check_failure()
        if self._failure is None and self.max_penetration > self.pen_fail:
            self._failure = f"stuck: penetration {self.max_penetration * 100:.1f} cm"
        self.target = self.pose()

    # -- actions -----------------------------------------------------------------------------

    def step(self, action: int) -> StepResult:
        """Execute one discrete action through the physics; see the module docstring."""
        if action not in ACTION_NAMES:
            raise ValueError(f"unknown action {action!r}; valid actions: {ACTION_NAMES}")
        if self._failure is not None:
            return StepResult(False, True, self._failure, 0)
        if action == 0:                              # STOP: no motion, no physics
            return StepResult(False, False, None, 0)
        tx, ty, tyaw = self.target
        if action == 1:
            D, lin, sgn = self.fwd, True, 1.0
        else:
            D, lin = self.turn, False
            sgn = 1.0 if action == 2 else -1.0
        c0, s0 = math.cos(tyaw), math.sin(tyaw)
        gx, gy = tx + (D * c0 if lin else 0.0), ty + (D * s0 if lin else 0.0)
        gyaw = _wrap(tyaw + (0.0 if lin else sgn * D))
        normals: list[np.ndarray] | None = [] if (lin and self.allow_sliding) else None
        mv = self._move(tx, ty, tyaw, lin, D, sgn, normals)
        collided, blocked, done, pen, failure, steps = mv.collided, mv.blocked, mv.done, mv.pen, mv.failure, mv.steps
        slid = turned_back = False
        if failure is None and blocked and normals is not None and pen <= self.pen_fail:
            slide, slid = self._slide((gx, gy), tyaw, normals, mv.met)
            turned_back, failure, pen, steps = slide.done, slide.failure, max(pen, slide.pen), steps + slide.steps
        self.max_penetration = pen
        if failure is None and pen > self.pen_fail:
            failure = f"stuck: penetration {pen * 100:.1f} cm"
        if failure is not None:
            self._failure = failure
            return StepResult(collided or blocked, True, failure, steps, blocked, slid)
        if turned_back:
            # the sliding rule ends a blocked FORWARD at the heading it started with
            x, y, _ = self.pose()
            self.target = (x, y, tyaw)
        elif blocked or (not done and collided):
            # blocked, or pushed off course by the house until the step cap: a target the base
            # did not reach would make the next action chase it, so restart from where it is
            self.target = self.pose()
        else:
            self.target = (gx, gy, gyaw)
        return StepResult(collided or blocked, False, None, steps, blocked, slid)

    def _move(self, tx: float, ty: float, tyaw: float, lin: bool, D: float, sgn: float,
              normals: list[np.ndarray] | None = None) -> _Move:
        """Track a reference from pose (tx, ty, tyaw) over D (metres along the heading if `lin`,
        else radians of turn with sign `sgn`) until done, blocked (then brake) or the step cap.

        `normals`, when given (a FORWARD under the sliding rule), ends a straight move as blocked
        as soon as the base presses into an obstacle, before contact friction can turn it, and
        receives the obstacle normals read at that moment (braking may let the base spring off).
        """
        m, d = self.m, self.d
        prof = _Profile(D, self.v_max, self.a_max) if lin else _Profile(D, self.w_max, self.al_max)
        c0, s0 = math.cos(tyaw), math.sin(tyaw)
        half, r = 0.5 * self.track, self.wheel_r
        ctrl = d.ctrl
        aL, aR = self.act
        qa = self.qadr
        qpos, qvel, sens, xmat = d.qpos, d.qvel, d.sensordata, d.xmat
        va, body = self.vadr, self.body
        sc, sm = self.sens_chassis, self.sens_mast
        kx, ky, kth, v_lim, w_lim = self.kx, self.ky, self.kth, self.v_lim, self.w_lim
        kdv, kdw = self.kdv, self.kdw
        pos_tol, yaw_tol, v_tol2, w_tol = self.pos_tol, self.yaw_tol, self.v_tol ** 2, self.w_tol
        lag_m, lag_yaw, z_lo, z_hi, tilt_cos = self.lag_m, self.lag_yaw, self.z_lo, self.z_hi, self.tilt_cos
        sub, dtc, T = self.sub, self.dt * self.sub, prof.T
        steps, t = 0, 0.0
        collided = blocked = done = False
        pen = 0.0
        failure = None
        # The loop body is plain float arithmetic on a few state entries: at ~15 us per mj_step,
        # Python overhead per control update decides whether an action costs 2 or 5 ms.
        while steps < self.max_steps:
            s_, vr = prof(t)
            if lin:
                rx, ry, ryaw = tx + s_ * c0, ty + s_ * s0, tyaw
                v_ref, w_ref = vr, 0.0
            else:
                rx, ry, ryaw = tx, ty, tyaw + sgn * s_
                v_ref, w_ref = 0.0, sgn * vr
            x, y, z = qpos[qa], qpos[qa + 1], qpos[qa + 2]
            w_, xq, yq, zq = qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]
            yaw = math.atan2(2.0 * (w_ * zq + xq * yq), 1.0 - 2.0 * (yq * yq + zq * zq))
            if steps:
                # failure checks on the state just reached (NaN fails every comparison -> not (a <= b))
                zz = xmat[body, 8]
                if not (z_lo <= z <= z_hi and zz >= tilt_cos and yaw == yaw):
                    failure = self._check_failure() or f"unstable: state z={z:.3f} tilt-cos={zz:.3f}"
                    break
                if sens[sc] > 0.0 or sens[sm] > 0.0:
                    collided = True
                    pen = max(pen, -min(sens[sc + 1], sens[sm + 1]))
                    if normals is not None and self._pressing(math.cos(yaw), math.sin(yaw)):
                        blocked = True      # sliding rule: the straight move ends at the obstacle
                        break
            cy, sy = math.cos(yaw), math.sin(yaw)
            dx, dy = rx - x, ry - y
            ex = cy * dx + sy * dy
            ey = cy * dy - sy * dx
            eth = (ryaw - yaw + math.pi) % (2.0 * math.pi) - math.pi
            # blocked: the reference has run away from the base (commanded vs. achieved motion)
            if (lin and ex > lag_m) or (not lin and (eth > lag_yaw or eth < -lag_yaw)):
                blocked = True
                break
            if t >= T:
                vx, vy, wz = qvel[va], qvel[va + 1], qvel[va + 5]
                if (-pos_tol < ex < pos_tol and -yaw_tol < eth < yaw_tol and vx * vx + vy * vy < v_tol2
                        and -w_tol < wz < w_tol):
                    done = True
                    break
            vx, vy, wz = qvel[va], qvel[va + 1], qvel[va + 5]
            # P on the pose error plus damping on the base's velocity error: the wheel-floor
            # contact is a (soft) spring between wheel rotation and base motion, and the damping
            # keeps that spring from ringing around the target at the end of an action.
            v = v_ref * math.cos(eth) + kx * ex + kdv * (v_ref - (cy * vx + sy * vy))
            w = w_ref + kth * eth + ky * v_ref * ey + kdw * (w_ref - wz)
            v = -v_lim if v < -v_lim else (v_lim if v > v_lim else v)
            w = -w_lim if w < -w_lim else (w_lim if w > w_lim else w)
            ctrl[aL] = (v - w * half) / r
            ctrl[aR] = (v + w * half) / r
            mujoco.mj_step(m, d, sub)
            steps += sub
            t += dtc
        met = (float(qpos[qa]), float(qpos[qa + 1]))
        if failure is None:
            if blocked:
                ctrl[aL] = ctrl[aR] = 0.0
                if normals is None:
                    mujoco.mj_step(m, d, self.brake_steps)
                    steps += self.brake_steps
                else:
                    # the slide starts from rest: brake until the base has stopped (capped)
                    normals.extend(self._obstacle_normals())
                    for _ in range(0, self.max_steps, sub):
                        vx, vy, wz = qvel[va], qvel[va + 1], qvel[va + 5]
                        if vx * vx + vy * vy < v_tol2 and -w_tol < wz < w_tol:
                            break
                        mujoco.mj_step(m, d, sub)
                        steps += sub
            hit, p = self._contacts()
            collided |= hit
            pen = max(pen, p)
            failure = self._check_failure()
        ctrl[aL] = ctrl[aR] = 0.0
        return _Move(collided, blocked, done, failure, steps, pen, met)

    def _pressing(self, hx: float, hy: float) -> bool:
        """Does driving along heading (hx, hy) push into an obstacle the robot touches?"""
        return any(hx * nrm[0] + hy * nrm[1] < -0.05 for nrm in self._obstacle_normals())

    def _obstacle_normals(self) -> list[np.ndarray]:
        """Unit (x, y) normals, pointing from the obstacle to the robot, of the robot's contacts
        with the house other than wheels / casters on the floor (near-vertical normals skipped)."""
        d, n = self.d, self.d.ncon
        out = []
        for i in range(n):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if self.is_robot[g1] == self.is_robot[g2]:
                continue
            rg = g1 if self.is_robot[g1] else g2
            nrm = np.array(c.frame[:3], float) * (-1.0 if rg == g1 else 1.0)   # frame[0:3]: geom1 -> geom2
            if self.is_support[rg] and abs(nrm[2]) > 0.9:
                continue
            h = math.hypot(nrm[0], nrm[1])
            if h > 0.5:
                out.append(nrm[:2] / h)
        return out

    def _slide(self, goal: tuple[float, float], heading: float, normals: list[np.ndarray],
               met: tuple[float, float]) -> tuple[_Move, bool]:
        """After a FORWARD met an obstacle at `met` (the sliding rule): continue along it towards
        the slide's end and turn back to the FORWARD's `heading`. Returns the manoeuvre's move
        (`done`: it ended at `heading`) and whether the robot slid (moved on from `met`).

        The remaining displacement to the FORWARD's goal loses its components into the obstacle's
        normals; whatever still points into one of them (a corner) or is shorter than
        `slide.min_m` (head-on) leaves nothing to slide, nor does a block with no side contact
        (e.g. the mast caught from above), and only the heading is restored. The
        manoeuvre: turn in place to face the slide's end, drive there, turn back to `heading`.
        """
        x0, y0, _ = self.pose()
        rem = np.array([goal[0] - x0, goal[1] - y0])
        for nrm in normals:
            into = float(rem @ nrm)
            if into < 0.0:
                rem = rem - into * nrm
        room = (bool(normals) and all(float(rem @ nrm) >= -1e-3 for nrm in normals)
                and float(math.hypot(rem[0], rem[1])) >= self.slide_min)
        legs: tuple[str, ...] = ("back",)
        if room:
            away = np.sum(normals, axis=0)
            away = away / max(float(math.hypot(away[0], away[1])), 1e-9)
            end = np.array([x0, y0]) + rem + self.clearance * away
            face = math.atan2(end[1] - y0, end[0] - x0)
            legs = ("face", "drive", "back")
        steps, pen, done = 0, 0.0, False
        for leg in legs:
            x, y, yaw = self.pose()
            if leg == "drive":
                mv = self._move(x, y, face, True, float(math.hypot(end[0] - x, end[1] - y)), 1.0, [])
            else:
                turn = _wrap((face if leg == "face" else heading) - yaw)
                mv = self._move(x, y, yaw, False, abs(turn), 1.0 if turn >= 0.0 else -1.0)
            steps, pen = steps + mv.steps, max(pen, mv.pen)
            if mv.failure is not None:
                return _Move(True, True, False, mv.failure, steps, pen), False
            if leg != "drive" and not mv.done:
                break                      # a turn that could not finish: stop where it is
            done = leg == "back"
        x, y, _ = self.pose()
        slid = math.hypot(x - met[0], y - met[1]) >= self.slide_min
        return _Move(True, True, done, None, steps, pen), slid
