"""The VLN environment: a dm_control task around the robot in a house, exposed as dm_env.

`VLNTask` is a `dm_control.rl.control.Task`: `initialize_episode` places the robot at the
episode start, `before_step` runs one discrete action closed-loop through the physics,
`get_observation` renders RGB-D from the robot's camera. `VLNEnv` is the `dm_env.Environment`
that walks a list of episodes, keeping one Physics (and one renderer) per house so episodes in
the same house reuse it. Privileged signals are behind `VLNEnv.oracle()`, which evaluation
never hands to agents.
"""

from __future__ import annotations

import json
import logging
import math
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dm_env
import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_env import specs

from core.actions import ACTION_NAMES
from scenes.fileio import reading
from scenes.navgrid import NavGrid
from scenes.render import FrameRenderer
import suite.robot as robot_lib
from suite.episodes import MAX_TOKENS, Episode
from suite.oracle import Oracle

log = logging.getLogger(__name__)


@dataclass
class EpisodeView:
    """What an agent may know about the episode: its id, house and instruction."""
    episode_id: str
    scene_id: str
    instruction_text: str
    instruction_tokens: list[int]


@dataclass
class SimHouse:
    """A house loaded into the simulator, once per house: physics with the robot, renderer, grids,
    maps (scenes.house.House is the generated layout it was built from)."""
    scene_id: str
    physics: dm_mujoco.Physics
    robot: Any
    renderer: FrameRenderer
    navgrid: NavGrid
    semantic: np.ndarray
    semantic_origin: tuple[float, float]


class MissingHouseError(FileNotFoundError):
    pass


def load_house(scenes_dir: Path, scene_id: str, cfg: Any, render: bool = True) -> SimHouse:
    d = Path(scenes_dir) / scene_id
    if not (d / "scene.xml").exists():
        raise MissingHouseError(f"house {scene_id!r} is missing: {d / 'scene.xml'} does not exist "
                                f"(rebuild the dataset: python -m suite.build dataset=...)")
    sliding = bool(cfg.allow_sliding)
    with reading(d / "scene.xml"):
        model = robot_lib.build_model(d / "scene.xml", cfg.robot, allow_sliding=sliding)
    # Physics.from_model is broken with mujoco 4 in dm_control 1.0.52; MJB bytes round-trip exactly.
    buf = np.empty(mujoco.mj_sizeModel(model), np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    physics = dm_mujoco.Physics.from_byte_string(buf.tobytes())
    bot = robot_lib.DiffDrive(physics.model.ptr, physics.data.ptr, cfg.robot, allow_sliding=sliding)
    renderer = None
    if render:
        renderer = FrameRenderer(physics.model.ptr, int(cfg.sensors.width), int(cfg.sensors.height))
        renderer.use_camera("robot/eye")
        with reading(d / "scene.json"):
            renderer.set_labels(json.loads((d / "scene.json").read_text())["geoms"])
    with reading(d / "navgrid.npz"):
        ng = NavGrid.load(d / "navgrid.npz")
    with reading(d / "semantic.npz"), np.load(d / "semantic.npz") as z:
        sem, origin = z["classes_012"], tuple(float(v) for v in z["origin_012"])
    return SimHouse(scene_id, physics, bot, renderer, ng, sem, origin)


class VLNTask(control.Task):
    """One episode of instruction following; the task owns its random state."""

    def __init__(self, cfg: Any, random: np.random.RandomState | int | None = None) -> None:
        # The task owns its random state (dm_control convention).
        self.random = random if isinstance(random, np.random.RandomState) else np.random.RandomState(random)
        self.cfg = cfg
        self.house: SimHouse | None = None
        self.episode: Episode | None = None
        self.steps = 0
        self.collisions = 0
        self.slid_moves = 0         # FORWARDs that met an obstacle and slid along it (sliding rule)
        self.blocked_moves = 0      # FORWARDs that met an obstacle and did not slide
        self.stopped = False
        self.failed: str | None = None
        self.trajectory: list[list[float]] = []
        self._start = (0.0, 0.0, 0.0)

    def set_episode(self, house: SimHouse, episode: Episode) -> None:
        self.house, self.episode = house, episode

    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        e = self.episode
        self.house.robot.reset(float(e.start_position[0]), float(e.start_position[1]), float(e.start_yaw))
        self._start = self.house.robot.pose()
        self.steps = self.collisions = self.slid_moves = self.blocked_moves = 0
        self.stopped = False
        self.failed = None
        self.trajectory = [self._position()]

    def _position(self) -> list[float]:
        return [round(float(v), 4) for v in self.house.robot.position()]

    def before_step(self, action: Any, physics: dm_mujoco.Physics) -> None:
        a = int(np.asarray(action).reshape(()))
        if a not in ACTION_NAMES:
            raise ValueError(f"action {a} is not one of {sorted(ACTION_NAMES)} ({ACTION_NAMES})")
        self.steps += 1
        if a == 0:
            self.stopped = True
        else:
            result = self.house.robot.step(a)
            self.collisions += int(result.collided)
            if a == 1 and result.blocked:
                self.slid_moves += int(result.slid)
                self.blocked_moves += int(not result.slid)
            if result.failed:
                self.failed = result.reason or "robot failure"
                log.warning("episode %s: robot failed at step %d: %s", self.episode.episode_id, self.steps, self.failed)
        self.trajectory.append(self._position())

    def after_step(self, physics: dm_mujoco.Physics) -> None:
        pass

    def relative_pose(self) -> np.ndarray:
        """GPS + compass: (x, y) in the start frame and heading relative to the start heading."""
        x, y, yaw = self.house.robot.pose()
        x0, y0, yaw0 = self._start
        c, s = math.cos(yaw0), math.sin(yaw0)
        dx, dy = x - x0, y - y0
        return np.array([c * dx + s * dy, -s * dx + c * dy, (yaw - yaw0 + math.pi) % (2 * math.pi) - math.pi], np.float32)

    def get_observation(self, physics: dm_mujoco.Physics) -> OrderedDict:
        sensors = self.cfg.sensors
        rgb, depth = self.house.renderer.rgbd(physics.data.ptr)
        depth = np.clip(depth, float(sensors.depth_min), float(sensors.depth_max))
        if sensors.depth_normalize:
            depth = (depth - float(sensors.depth_min)) / (float(sensors.depth_max) - float(sensors.depth_min))
        tokens = np.asarray(self.episode.instruction_tokens, np.int32)
        return OrderedDict(rgb=rgb, depth=depth[..., None].astype(np.float32), instruction=tokens,
                           pose=self.relative_pose())

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        return 0.0

    def get_termination(self, physics: dm_mujoco.Physics) -> float | None:
        """Discount 0.0 when the episode ended for good (STOP or a robot failure), else None.

        The step limit is not a termination: like dm_control's `control.Environment`, `VLNEnv`
        ends the episode there as a truncation (discount 1.0), since the state is not terminal.
        """
        if self.stopped or self.failed:
            return 0.0
        return None

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.DiscreteArray:
        return specs.DiscreteArray(num_values=len(ACTION_NAMES), name="action")


class VLNEnv(dm_env.Environment):
    """Episodes of a split, one after the other, as a dm_env.Environment."""

    def __init__(self, episodes: list[Episode], scenes_dir: Path, cfg: Any, render: bool = True,
                 gt: dict[str, dict] | None = None) -> None:
        if not episodes:
            raise ValueError("VLNEnv needs at least one episode")
        self.episodes = episodes
        self.gt = gt or {}
        self.scenes_dir = Path(scenes_dir)
        self.cfg = cfg
        self.render = render
        self.task = VLNTask(cfg, random=int(cfg.get("seed", 0)))
        self._houses: dict[str, SimHouse] = {}
        self._next = 0
        self._done = True
        self._oracle: Oracle | None = None

    # -- episode control ---------------------------------------------------------------------
    def house(self, scene_id: str) -> SimHouse:
        if scene_id not in self._houses:
            # Keep a bounded number of houses in memory; episodes are grouped by house anyway.
            if len(self._houses) >= int(self.cfg.get("max_cached_houses", 2)):
                old = next(iter(self._houses))
                h = self._houses.pop(old)
                if h.renderer is not None:
                    h.renderer.close()
            self._houses[scene_id] = load_house(self.scenes_dir, scene_id, self.cfg, self.render)
        return self._houses[scene_id]

    def reset(self, episode: Episode | None = None) -> dm_env.TimeStep:
        """Start a fresh episode (FIRST time step): `episode`, or the next one of the split in order.

        Always a new episode, also in the middle of one: counters, trajectory and robot state
        restart from the episode's start.
        """
        if episode is None:
            episode = self.episodes[self._next % len(self.episodes)]
            self._next += 1
        house = self.house(episode.scene_id)
        self.task.set_episode(house, episode)
        self.task.initialize_episode(house.physics)
        self._oracle = None
        self._done = False
        return dm_env.restart(self._observe())

    def _observe(self) -> OrderedDict:
        if not self.render:
            return OrderedDict(pose=self.task.relative_pose(),
                               instruction=np.asarray(self.task.episode.instruction_tokens, np.int32))
        return self.task.get_observation(self.task.house.physics)

    def step(self, action: int) -> dm_env.TimeStep:
        """One action. dm_env semantics: after a LAST step (or before any reset) this resets
        instead and ignores `action`. The episode ends with a termination (discount 0.0) on STOP
        or a robot failure, and with a truncation (discount 1.0) when `max_steps` actions ran out.
        """
        if self._done:
            return self.reset()
        physics = self.task.house.physics
        self.task.before_step(action, physics)
        self.task.after_step(physics)
        obs = self._observe()
        reward = float(self.task.get_reward(physics))
        discount = self.task.get_termination(physics)
        if discount is not None:
            self._done = True
            return dm_env.TimeStep(dm_env.StepType.LAST, reward, float(discount), obs)
        if self.task.steps >= int(self.cfg.max_steps):
            self._done = True
            return dm_env.truncation(reward, obs)
        return dm_env.transition(reward, obs)

    @property
    def current_episode(self) -> EpisodeView:
        e = self.task.episode
        return EpisodeView(e.episode_id, e.scene_id, e.instruction_text, list(e.instruction_tokens))

    def oracle(self) -> Oracle:
        """Privileged expert for the current episode (training and data generation only)."""
        if self._oracle is None:
            e, h = self.task.episode, self.task.house
            if e.goal is None:
                raise ValueError(f"episode {e.episode_id} has no goal (a test split): the oracle needs the GT file")
            self._oracle = Oracle(h.navgrid, np.asarray(e.goal), np.asarray(e.reference_path), h.semantic, h.semantic_origin)
        return self._oracle

    def pose(self) -> tuple[float, float, float]:
        return self.task.house.robot.pose()

    def segmentation(self) -> np.ndarray:
        """Privileged: the simulator's class id (scenes.categories) of every pixel of the current
        view, uint8 (H, W), the labels the U-Net learns. Never an observation: only diagnostics
        that measure what perfect perception buys read it, and such agents declare ``privileged``."""
        h = self.task.house
        if h.renderer is None:
            raise ValueError("segmentation needs a rendering environment (render=True)")
        return h.renderer.segmentation(h.physics.data.ptr)[0]

    @property
    def trajectory(self) -> list[list[float]]:
        return self.task.trajectory

    def episode_result(self) -> dict[str, Any]:
        """Metrics of the episode that just ended (needs the goal; the test split scores elsewhere)."""
        import suite.metrics as metrics

        e, h, t = self.task.episode, self.task.house, self.task
        ng = h.navgrid

        geodesic = metrics.navgrid_geodesic(ng)

        # nDTW's reference is the expert's dense GT trajectory, as in VLN-CE (the sparse
        # reference_path only when no GT file is at hand).
        ref = self.gt.get(e.episode_id, {}).get("locations") or e.reference_path
        rec = metrics.EpisodeRecord(
            trajectory=np.asarray(t.trajectory, float), reference_path=np.asarray(ref, float),
            goal=np.asarray(e.goal, float), geodesic=geodesic,
            d0=float(e.geodesic_distance) if e.geodesic_distance is not None else geodesic(e.start_position, e.goal),
            stopped=t.stopped, steps=t.steps, collisions=t.collisions,
            success_distance=float(self.cfg.success_distance))
        out = metrics.compute_all(rec)
        out.update(slid_moves=float(t.slid_moves), blocked_moves=float(t.blocked_moves))
        out["failed"] = t.failed
        return out

    # -- specs ---------------------------------------------------------------------------------
    def observation_spec(self) -> OrderedDict:
        """Specs of exactly the observations `reset`/`step` return (keys, shapes, dtypes, bounds).

        rgb: uint8 (H, W, 3); depth: float32 (H, W, 1) metres clipped to [depth_min, depth_max],
        or [0, 1] with depth_normalize; instruction: int32 (200,) token ids, 0 = padding; pose:
        float32 (x, y, heading) in the start frame, heading wrapped to [-pi, pi]. With
        `render=False` only pose and instruction are observed.
        """
        s = self.cfg.sensors
        w, h = int(s.width), int(s.height)
        d_lo, d_hi = (0.0, 1.0) if s.depth_normalize else (float(s.depth_min), float(s.depth_max))
        pose = specs.BoundedArray((3,), np.float32, minimum=[-np.inf, -np.inf, -np.pi],
                                  maximum=[np.inf, np.inf, np.pi], name="pose")
        instruction = specs.BoundedArray((MAX_TOKENS,), np.int32, 0, np.iinfo(np.int32).max, "instruction")
        if not self.render:
            return OrderedDict(pose=pose, instruction=instruction)
        return OrderedDict(
            rgb=specs.BoundedArray((h, w, 3), np.uint8, 0, 255, "rgb"),
            depth=specs.BoundedArray((h, w, 1), np.float32, d_lo, d_hi, "depth"),
            instruction=instruction, pose=pose)

    def action_spec(self) -> specs.DiscreteArray:
        return specs.DiscreteArray(num_values=len(ACTION_NAMES), name="action")

    def close(self) -> None:
        for h in self._houses.values():
            if h.renderer is not None:
                h.renderer.close()
        self._houses.clear()


def env_config(cfg: Any, seed: int | None = None) -> Any:
    """The env config a VLNEnv needs (task settings + robot) from a composed CLI config."""
    from omegaconf import OmegaConf

    d = OmegaConf.to_container(cfg.env, resolve=True)
    if not isinstance(d.get("allow_sliding"), bool):
        raise ValueError(f"env.allow_sliding must be true (the R2R-CE sliding rule) or false (no sliding), "
                         f"got {d.get('allow_sliding')!r}")
    d["robot"] = OmegaConf.to_container(cfg.robot, resolve=True)
    if seed is not None:
        d["seed"] = int(seed)
    return OmegaConf.create(d)
