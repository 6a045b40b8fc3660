"""The WS-MGMap agent: perception -> maps -> waypoint every 3 steps -> point-goal controller.

Per step the agent (and the data collection of its trainer, which runs the same code):

* updates its occupancy grid from depth + pose (for the local controller, every step);
* on map steps (every ``map_every`` steps, aligned with decision steps) runs the frozen U-Net
  once, projects the selected layer into the fine-grained global map (:mod:`agents.mapping`)
  and reads the egocentric 100 x 100 crop; the pooled U-Net bottleneck and the depth
  encoder's vector are the f_R / f_D inputs;
* during the first ``lookaround`` steps turns left (24 x 15 deg = the released code's 360 deg
  look-around) building the map;
* every ``decision_every`` steps runs one step of :class:`agents.wsmgmap_model.WSMGMapNet`:
  waypoint (dx ahead, dy left) and progress; STOP when progress > ``stop_progress`` (0.8);
* otherwise asks :class:`agents.local_policy.PointGoalController` for FORWARD / LEFT / RIGHT
  towards the current waypoint, on the agent's own occupancy (never the nav grid).

Training data (:func:`collect_episode`) records one row per decision with the features and
the ground truth (waypoint, progress, egocentric semantic map, distance-to-path map); while
collecting, the executed moves come from the privileged follower heading for the chosen
waypoint, as in the released code, and the chosen waypoint is the expert's with probability
beta (DAgger), the network's otherwise.

Design choice for CPU cost, documented in docs/design.md "WS-MGMap": the map is updated on
decision steps (every 3 actions) and during the look-around every 3rd turn, not every frame;
with 90 deg HFOV consecutive map frames still overlap. ``map_every: 1`` restores per-frame updates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from agents.checkpoint_io import (checkpoint_contents, checkpoint_training, checkpoint_unfit_for, checkpoint_words,
                                  read_agent_checkpoint)
from agents.device import pick_device, set_threads
from agents.encoders import load_encoder, normalise_depth, normalise_rgb
from agents.features import REPO_ROOT, check_encoders, encoder_record, resolve_path
from agents.learners import Learner, Step, expert_episode, pad_tokens, register_learner
from agents.local_policy import Occupancy, PointGoalController
from agents.mapping import FeatureMapper, MapSpec
from agents.wsmgmap_model import AUX_KINDS, FEATURE_LAYERS, MAP_KINDS, WSMGMapNet, localisation_iou
from core.actions import MOVE_FORWARD, STOP, TURN_LEFT, blocked_forward
from scenes.categories import NUM_CLASSES
from suite.agents import Agent, EpisodeLike, register_agent
from suite.episodes import Vocab, instruction_tokens

__all__ = ["Perception", "WSMGMapAgent", "collect_episode", "variant_name", "checkpoint_path", "DEFAULT_OPTIONS",
           "PERCEPTIONS", "OPTION_VALUES", "check_options"]


#: The full model; every ablation changes one of these (core/conf/wsmgmap/default.yaml).
#: ``perception`` is a diagnostic, not an ablation: ``gt_segmentation`` reads the simulator's
#: segmentation instead of the U-Net (privileged, so never ranked).
DEFAULT_OPTIONS = {"map": "multi", "aux": "soft", "feature_layer": "last", "hallucination": True, "dagger": True,
                   "perception": "unet"}
#: What fills the fine-grained map: the frozen U-Net's features, or the one-hot simulator classes.
PERCEPTIONS = ("unet", "gt_segmentation")
_LAYER_KEY = {"first": "first", "last": "last", "classification": "logits"}
#: What each option accepts (``wsmgmap.KEY=VALUE`` on suite.run and suite.train).
OPTION_VALUES: dict[str, tuple[Any, ...]] = {"map": MAP_KINDS, "aux": AUX_KINDS, "feature_layer": FEATURE_LAYERS,
                                             "hallucination": (True, False), "dagger": (True, False),
                                             "perception": PERCEPTIONS}


def check_options(options: dict[str, Any]) -> None:
    """ValueError naming the first option whose value is not one it accepts: checked before a
    checkpoint is looked up, so `wsmgmap.map=fnie` is a typo and not an untrained variant."""
    for key, accepted in OPTION_VALUES.items():
        value = options.get(key, DEFAULT_OPTIONS[key])
        if not any(value is a if isinstance(a, bool) else value == a for a in accepted):
            raise ValueError(f"wsmgmap.{key}={value!r}: expected one of "
                             f"{', '.join(str(a).lower() for a in accepted)}")


def variant_name(options: dict[str, Any]) -> str:
    """'default' for the full model, else the changed options as 'key=value' joined by ','."""
    changed = []
    for k, full in DEFAULT_OPTIONS.items():
        if k == "aux" and str(options.get("map", "multi")).lower() == "none":
            continue  # map=none has no localisation, whatever aux says
        v = options.get(k, full)
        if str(v).lower() != str(full).lower():
            changed.append(f"{k}={str(v).lower()}")
    return ",".join(changed) or "default"


def checkpoint_path(options: dict[str, Any], dataset: str = "r2r_mini") -> Path:
    """Where the released checkpoint of a variant lives: agents/checkpoints/wsmgmap[_variant]_DATASET.pt."""
    v = variant_name(options)
    tag = "" if v == "default" else "_" + v.replace("=", "-").replace(",", "_")
    return REPO_ROOT / "agents" / "checkpoints" / f"wsmgmap{tag}_{dataset}.pt"


def observes_semantics(map_kind: str, hallucination: bool) -> bool:
    """Without hallucination the semantic branch reads the observed (projected) U-Net argmax."""
    return not hallucination and map_kind in ("semantic", "multi")


def _rotate(yaw: float, v: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


class Perception:
    """Frozen encoders + the fine-grained (and, if asked, observed-semantic) map of one episode.

    ``observe_map(obs)`` runs the U-Net once and fuses the frame into the map;
    ``features(obs)`` returns what the network reads at a decision, already rounded to fp16
    exactly as the training cache stores it.

    ``perception="gt_segmentation"`` (the diagnostic that separates perception from policy and
    data) fills the fine map, and the observed semantic map, with the one-hot simulator classes
    of each frame instead of U-Net features; the U-Net still gives f_R. It needs the frame's
    labels from the environment: :meth:`bind` a ``VLNEnv.segmentation``.
    """

    def __init__(self, unet: str | Path, depth: str | Path, feature_layer: str = "last", sem_obs: bool = False,
                 stride: int = 1, device: torch.device | str = "cpu", record_all: bool = False,
                 perception: str = "unet") -> None:
        if feature_layer not in FEATURE_LAYERS:
            raise ValueError(f"feature_layer must be one of {', '.join(FEATURE_LAYERS)}, not {feature_layer!r}")
        if perception not in PERCEPTIONS:
            raise ValueError(f"perception must be one of {', '.join(PERCEPTIONS)}, not {perception!r}")
        self.gt = perception == "gt_segmentation"
        if self.gt and (feature_layer != "last" or record_all):
            raise ValueError("perception=gt_segmentation projects the simulator's classes: it takes no "
                             f"feature_layer (got {feature_layer!r}) and no record_all")
        self._segment: Callable[[], np.ndarray] | None = None
        self.device = torch.device(device)
        self.unet = load_encoder(resolve_path(unet), self.device)
        self.depth_enc = load_encoder(resolve_path(depth), self.device)
        self.layer = _LAYER_KEY[feature_layer]
        u = self.unet
        channels = {"first": u.width, "last": u.dec_out, "logits": u.num_classes}
        self.fine_channels = NUM_CLASSES if self.gt else channels[self.layer]
        self.dims = {"rgb": 8 * u.width, "depth": self.depth_enc.out_dim, "fine": self.fine_channels}
        self.mapper = FeatureMapper(self.fine_channels, stride=stride, device=self.device)
        # record_all (training data shared by variants): the other layers' maps as fine_<layer>
        self.extra = {name: FeatureMapper(channels[_LAYER_KEY[name]], stride=stride, device=self.device)
                      for name in FEATURE_LAYERS if record_all and name != feature_layer}
        self.sem_mapper = FeatureMapper(NUM_CLASSES if self.gt else u.num_classes, stride=stride, device=self.device) \
            if sem_obs or record_all else None
        self._rgb_vec: np.ndarray | None = None

    def bind(self, segment: Callable[[], np.ndarray]) -> None:
        """The source of the current frame's class ids (perception=gt_segmentation only)."""
        self._segment = segment

    def reset(self) -> None:
        self.mapper.reset()
        for m in self.extra.values():
            m.reset()
        if self.sem_mapper is not None:
            self.sem_mapper.reset()

    @staticmethod
    def _pose(obs: dict) -> torch.Tensor:
        return torch.as_tensor(np.asarray(obs["pose"], np.float32))[None]

    @torch.no_grad()
    def observe_map(self, obs: dict) -> None:
        x = normalise_rgb(torch.from_numpy(np.ascontiguousarray(obs["rgb"]))[None].to(self.device))
        out = self.unet(x)
        depth = torch.from_numpy(np.ascontiguousarray(obs["depth"][..., 0]))[None].to(self.device)
        pose = self._pose(obs).to(self.device)
        if self.gt:
            if self._segment is None:
                raise RuntimeError("perception=gt_segmentation reads the simulator's labels: bind(env.segmentation) first")
            classes = torch.from_numpy(np.ascontiguousarray(self._segment())).long().to(self.device)
            out[self.layer] = out["logits"] = F.one_hot(classes, NUM_CLASSES).permute(2, 0, 1)[None].float()
        self.mapper.update(out[self.layer], depth, pose)
        for name, m in self.extra.items():
            m.update(out[_LAYER_KEY[name]], depth, pose)
        if self.sem_mapper is not None:
            self.sem_mapper.update(out["logits"], depth, pose)
        self._rgb_vec = out["bottleneck"].mean((2, 3))[0].to(torch.float16).cpu().numpy()

    @torch.no_grad()
    def features(self, obs: dict) -> dict[str, np.ndarray]:
        """fine (C, 100, 100), rgb (C,), depth (C,) [, sem_obs (100, 100) uint8] of the current map."""
        if self._rgb_vec is None:
            self.observe_map(obs)
        pose = self._pose(obs).to(self.device)
        d = self.depth_enc(normalise_depth(torch.from_numpy(np.ascontiguousarray(obs["depth"][..., 0]))[None]
                                           .to(self.device)))
        f = {"fine": self.mapper.egocentric(pose)[0].to(torch.float16).cpu().numpy(),
             "rgb": self._rgb_vec, "depth": d["vector"][0].to(torch.float16).cpu().numpy()}
        for name, m in self.extra.items():
            f[f"fine_{name}"] = m.egocentric(pose)[0].to(torch.float16).cpu().numpy()
        if self.sem_mapper is not None:
            logits = self.sem_mapper.egocentric(pose)[0]
            seen = self.sem_mapper.observed(pose)[0]
            f["sem_obs"] = torch.where(seen, logits.argmax(0), torch.zeros_like(seen, dtype=torch.long)) \
                .to(torch.uint8).cpu().numpy()
        return f


def _as_step(f: dict[str, np.ndarray], device: torch.device) -> dict[str, torch.Tensor]:
    """One decision's features -> (T=1, B=1, ...) tensors (uint8 maps stay integer)."""
    return {k: torch.from_numpy(np.ascontiguousarray(v))[None, None].to(device).float()
            if v.dtype != np.uint8 else torch.from_numpy(v)[None, None].to(device) for k, v in f.items()}


class Stepper:
    """The network acting one decision at a time (recurrent state kept between decisions)."""

    def __init__(self, net: WSMGMapNet, tokens: np.ndarray, device: torch.device) -> None:
        self.net, self.device = net, device
        with torch.no_grad():
            self.instr = net.encode_instruction(torch.as_tensor(np.asarray(tokens, np.int64))[None].to(device))
        self.state = None

    @torch.no_grad()
    def __call__(self, f: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out, self.state = self.net(self.instr, _as_step(f, self.device), self.state)
        res = {"waypoint": out["waypoint"][0, 0].cpu().numpy().astype(np.float64),
               "progress": float(out["progress"][0, 0])}
        if "loc_logits" in out:
            res["loc_logits"] = out["loc_logits"][0, 0].cpu().numpy()
        return res


@register_agent("wsmgmap")
class WSMGMapAgent(Agent):
    """WS-MGMap evaluated greedily from a checkpoint of ``python -m suite.train agent=wsmgmap``.

    Without ``checkpoint`` the variant's released checkpoint is used
    (:func:`checkpoint_path` of the options: ``map``, ``aux``, ``feature_layer``,
    ``hallucination``, ``dagger``), so ``suite.run agent=wsmgmap wsmgmap.map=fine`` finds the
    checkpoint trained with ``suite.train agent=wsmgmap wsmgmap.map=fine``.
    """

    config_group = "wsmgmap"
    variant_name = staticmethod(variant_name)
    #: localisation IoU of the top 10% cells, share of predicted waypoints in the path area, the
    #: progress head's mean signed error and the true progress where the agent chose to STOP
    diagnostics = ("loc_iou", "waypoint_in_path", "progress_error", "progress_at_stop")

    @classmethod
    def config_arguments(cls, cfg: Any) -> dict[str, Any]:
        """The ``wsmgmap.*`` options (variant, checkpoint lookup) and the dataset of a run."""
        if cfg.get("wsmgmap") is None:
            return {}
        from omegaconf import OmegaConf

        options = OmegaConf.to_container(cfg.wsmgmap, resolve=True)
        return {**{k: options[k] for k in DEFAULT_OPTIONS}, "dataset": str(cfg.dataset.name)}

    def __init__(self, checkpoint: str | None = None, device: str = "cpu", threads: int | None = 1,
                 dataset: str = "r2r_mini", **options: Any) -> None:
        if threads is not None:
            set_threads(threads, "agent_args.threads")
        self.device = pick_device(device, "agent_args.device")
        unknown = set(options) - set(DEFAULT_OPTIONS)
        if unknown:
            raise ValueError(f"wsmgmap: unknown option(s) {', '.join(sorted(unknown))}; "
                             f"expected {', '.join(DEFAULT_OPTIONS)}")
        check_options(options)
        path = Path(checkpoint) if checkpoint else checkpoint_path(options, dataset)
        if not path.exists():
            v = variant_name(options)
            extra = "" if v == "default" else " " + " ".join(f"wsmgmap.{kv}" for kv in v.split(","))
            raise FileNotFoundError(f"agent 'wsmgmap' (variant {v}): no checkpoint at {path}. Train it with "
                                    f"`python -m suite.train agent=wsmgmap{extra}` and copy the checkpoint it writes "
                                    f"there (or pass +agent_args.checkpoint=PATH)")
        ck = read_agent_checkpoint(path)
        cfg = ck["config"]
        if cfg.get("arch") != "wsmgmap":
            raise ValueError(f"{path} holds a {cfg.get('arch')!r} policy, not a WS-MGMap one")
        with checkpoint_contents(path, "wsmgmap"):
            self.config, self.metrics = cfg, ck.get("metrics", {})
            words = checkpoint_words(cfg)   # see suite.episodes.instruction_tokens
            self.vocab = Vocab(words) if words is not None else None
            ctl = cfg["control"]
            self.control = ctl
            self.net = WSMGMapNet(cfg["dims"], **cfg["model"]).to(self.device)
            self.net.load_state_dict(ck["state_dict"])
            self.net.eval()
            check_encoders(cfg["encoders"], path, cfg["encoders"]["unet"], cfg["encoders"]["depth"])
            perception = cfg["model_options"].get("perception", DEFAULT_OPTIONS["perception"])
            sem_obs = observes_semantics(self.net.map_kind, self.net.hallucination)
            self.perception = Perception(cfg["encoders"]["unet"], cfg["encoders"]["depth"],
                                         cfg["model_options"]["feature_layer"], sem_obs=sem_obs,
                                         stride=int(ctl.get("pixel_stride", 1)), device=self.device, perception=perception)
        #: The simulator-segmentation diagnostic reads the ground truth: the runner binds it, tables never rank it.
        self.privileged = self.perception.gt
        self.variant = variant_name(cfg["model_options"])
        self._weights = [str(resolve_path(f)) for f in (path, cfg["encoders"]["unet"], cfg["encoders"]["depth"])]
        self._stepper: Stepper | None = None

    def weights(self) -> list[str]:
        return list(self._weights)

    def bind(self, env: Any) -> None:
        """perception=gt_segmentation: read each frame's class ids from the environment."""
        self.perception.bind(env.segmentation)

    def training(self) -> dict[str, Any] | None:
        return checkpoint_training(self.config)

    def unfit_for(self, dataset: str) -> str | None:
        return checkpoint_unfit_for(self.config, self._weights[0], dataset)

    def reset(self, episode: EpisodeLike) -> None:
        super().reset(episode)
        self.perception.reset()
        self.occ = Occupancy()
        self.local = PointGoalController(self.occ)
        self._stepper = Stepper(self.net, instruction_tokens(episode, self.vocab), self.device)
        self.t = 0
        self.target: np.ndarray | None = None
        self._last: tuple[np.ndarray, int] | None = None
        self.log: list[dict[str, Any]] = []   # per decision: pose, waypoint (episode frame), loc logits

    def _decide(self, obs: dict) -> int | None:
        out = self._stepper(self.perception.features(obs))
        pose = np.asarray(obs["pose"], float)
        self.target = pose[:2] + _rotate(pose[2], out["waypoint"])
        self.log.append({"pose": pose.tolist(), "target": self.target.tolist(), "progress": out["progress"],
                         "loc_logits": out.get("loc_logits")})
        return STOP if stops(out["progress"], self.control) else None

    @torch.no_grad()
    def act(self, observation: dict) -> int:
        if self._stepper is None:
            raise RuntimeError("WSMGMapAgent.act() called before reset(episode)")
        ctl, obs, t = self.control, observation, self.t
        self.t += 1
        pose = np.asarray(obs["pose"], float)
        self.occ.update(obs["depth"][..., 0], pose)
        if self._last is not None and blocked_forward(self._last[1], float(np.linalg.norm(pose[:2] - self._last[0][:2]))):
            self.occ.mark_bump(pose)
        look = int(ctl["lookaround"])
        if t < look:
            if t % int(ctl["map_every"]) == 0:
                self.perception.observe_map(obs)
            self._last = (pose, TURN_LEFT)
            return TURN_LEFT
        k = t - look
        if k % int(ctl["map_every"]) == 0:
            self.perception.observe_map(obs)
        if k % int(ctl["decision_every"]) == 0 or self.target is None:
            if self._decide(obs) == STOP:
                return STOP
        a = self.local.act(pose, self.target)
        if a is None:  # waypoint reached before the next decision: decide now
            self.perception.observe_map(obs)
            if self._decide(obs) == STOP:
                return STOP
            a = self.local.act(pose, self.target) or MOVE_FORWARD
        self._last = (pose, a)
        return a

    def score_episode(self, env: Any) -> dict[str, float]:
        """Diagnostics after the episode ended (the GT is read only now, never while acting):
        localisation IoU of the top 10% cells of P^ vs. P, the share of predicted waypoints
        within ``path_area`` m of the reference path, the progress head's mean signed error
        (predicted - true, over decisions) and, where the agent stopped by its progress, the
        true progress there: together they tell a premature STOP from a lost agent."""
        try:
            orc = env.oracle()
        except ValueError:
            return {}
        x0, y0, yaw0 = env.task._start
        ious, inside, progress = [], [], []
        radius = float(self.control.get("path_area", 1.0))
        for d in self.log:
            px, py, pyaw = d["pose"]
            wxy = np.array([x0, y0]) + _rotate(yaw0, np.array([px, py]))
            wpose = (float(wxy[0]), float(wxy[1]), float(yaw0 + pyaw))
            if d["loc_logits"] is not None:
                dist = torch.from_numpy(orc.distance_to_path_map(wpose))
                ious.append(localisation_iou(torch.from_numpy(d["loc_logits"]), dist))
            txy = np.array([x0, y0]) + _rotate(yaw0, np.asarray(d["target"]))
            inside.append(float(np.min(_segment_distances(txy, orc.ref)) <= radius))
            progress.append((float(d["progress"]), orc.progress(wxy)))
        out: dict[str, float] = {}
        if ious:
            out["loc_iou"] = float(np.mean(ious))
        if inside:
            out["waypoint_in_path"] = float(np.mean(inside))
            out["progress_error"] = float(np.mean([p - q for p, q in progress]))
            if stops(progress[-1][0], self.control):   # its last decision was STOP
                out["progress_at_stop"] = progress[-1][1]
        return out


def stops(progress: float, control: dict[str, Any]) -> bool:
    """The paper's STOP rule: the predicted progress exceeds ``stop_progress`` (lambda_p, 0.8)."""
    return progress > float(control["stop_progress"])


def _segment_distances(p: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from point p to each segment of a polyline (N, 2)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0, 1)
    return np.linalg.norm(a + t[:, None] * ab - p, axis=1) if len(path) > 1 else np.linalg.norm(path - p, axis=1)


# -- training data ---------------------------------------------------------------------------------

def _decision_row(f: dict[str, np.ndarray], orc: Any, wpose: tuple[float, float, float],
                  gt_waypoint: np.ndarray) -> dict[str, np.ndarray]:
    """The features of one decision plus its ground truth (waypoint, progress, maps)."""
    size = MapSpec().ego
    return dict(f, waypoint=gt_waypoint.astype(np.float32),
                progress=np.float32(orc.progress(np.asarray(wpose[:2]))),
                sem_gt=orc.semantic_map(wpose, size=size), path_dist=orc.distance_to_path_map(wpose, size=size))


def collect_episode(env: Any, episode: Any, perception: Perception, control: dict[str, Any], beta: float,
                    rng: np.random.Generator, net: WSMGMapNet | None, max_steps: int,
                    device: torch.device) -> dict[str, np.ndarray]:
    """One trajectory of decision rows for the WS-MGMap trainer.

    At each decision the waypoint that is executed is the ground-truth one with probability
    ``beta`` (always for teacher forcing, when ``net`` is not even run) and the network's
    otherwise; the moves towards it come from the privileged follower (training only). The
    expert stops within ``expert_stop`` m (geodesic) of the goal, the network when its
    progress exceeds ``stop_progress``.
    """
    perception.reset()
    stepper = Stepper(net, np.asarray(episode.instruction_tokens), device) if beta < 1.0 and net is not None else None
    rows: dict[str, list] = {}
    look, map_every, every = int(control["lookaround"]), int(control["map_every"]), int(control["decision_every"])
    target_w: np.ndarray | None = None

    def act(s: Step) -> int:
        nonlocal target_w
        obs, wpose, orc = s.observation, s.pose, s.oracle
        if s.t < look:
            if s.t % map_every == 0:
                perception.observe_map(obs)
            return TURN_LEFT
        k = s.t - look
        if k % map_every == 0:
            perception.observe_map(obs)
        a = None
        if k % every == 0 or target_w is None:
            gt_w = orc.waypoint(wpose, radius=float(control["waypoint_radius"]))
            f = perception.features(obs)
            row = _decision_row(f, orc, wpose, gt_w)
            pred = stepper(f) if stepper is not None else None
            from_expert = pred is None or bool(rng.random() < beta)
            row["source"] = np.int8(from_expert)
            for key, v in row.items():
                rows.setdefault(key, []).append(v)
            if from_expert:
                if orc.distance_to_goal(np.asarray(wpose[:2])) <= float(control["expert_stop"]):
                    a = STOP
                w = gt_w
            else:
                if stops(pred["progress"], control):
                    a = STOP
                w = pred["waypoint"]
            target_w = np.asarray(wpose[:2]) + _rotate(wpose[2], w)
        return orc.action_towards(wpose, target_w, stop_at_target=False) if a is None else a

    t, ts = expert_episode(env, episode, act, max_steps)
    orc = env.oracle()
    if not rows:  # the step budget ended inside the look-around: one decision so the row set is not empty
        wpose = env.pose()
        row = _decision_row(perception.features(ts.observation), orc, wpose, orc.waypoint(wpose))
        rows = {k: [v] for k, v in row.items()}
        rows["source"] = [np.int8(1)]
    traj = {k: np.stack(v) for k, v in rows.items()}
    traj["path_dist"] = np.minimum(traj["path_dist"], 60.0).astype(np.float16)
    traj["tokens"] = np.asarray(episode.instruction_tokens, np.int16)
    traj["steps"] = np.int32(t)
    return traj



# -- the trainer's view of WS-MGMap ----------------------------------------------------------------

#: Per-decision arrays the network reads (besides the instruction).
_FEATURES = ("fine", "rgb", "depth", "sem_obs")
#: Ground truth per decision.
_TARGETS = ("waypoint", "progress", "sem_gt", "path_dist")


#: Per-row maps: packed over the real rows (see :meth:`WSMGMapNet.forward`), the rest padded.
_MAPS = ("fine", "sem_obs", "sem_gt", "path_dist")


def collate(trajs: list[dict[str, np.ndarray]], device: torch.device, layer: str | None = None
            ) -> dict[str, torch.Tensor]:
    """A batch of trajectories, time-major: ``mask`` (T, B) marks the real decision rows of the
    padded (T, B, ...) arrays; the per-row maps (fine, sem_obs, sem_gt, path_dist) hold only
    those N rows, packed in (t, b) order (N, ...), since padding them would only cost.

    ``layer``: read ``fine`` from ``fine_<layer>`` where a shared (record_all) cache has it."""
    T, B = max(len(t["progress"]) for t in trajs), len(trajs)
    mask = np.zeros((T, B), bool)
    for b, t in enumerate(trajs):
        mask[: len(t["progress"]), b] = True
    rows = list(zip(*np.nonzero(mask)))                       # (t, b) of the real rows, t-major
    out: dict[str, torch.Tensor] = {}
    for k in _FEATURES + _TARGETS:
        src = f"fine_{layer}" if k == "fine" and layer and f"fine_{layer}" in trajs[0] else k
        if src not in trajs[0]:
            continue
        first = trajs[0][src]
        integer = first.dtype == np.uint8
        if k in _MAPS:
            packed = torch.from_numpy(np.stack([trajs[b][src][t] for t, b in rows]))
            # fine goes straight to the channels-last layout of the map stack's convolutions: one
            # copy of the batch's largest array instead of three (fp32, then a layout change in
            # the forward pass and another in the backward one); the same numbers
            out[k] = packed if integer else packed.to(torch.float32, memory_format=torch.channels_last
                                                      if packed.ndim == 4 else torch.preserve_format)
            continue
        buf = np.zeros((T, B, *first.shape[1:]), np.uint8 if integer else np.float32)
        for b, t in enumerate(trajs):
            buf[: len(t[src]), b] = t[src]
        out[k] = torch.from_numpy(buf)
    out["mask"] = torch.from_numpy(mask)
    out["tokens"] = pad_tokens(trajs)
    return {k: v.to(device) for k, v in out.items()}


@register_learner("wsmgmap")
class WSMGMapLearner(Learner):
    """Builds the network and perception from the train config and tells the shared trainer
    how to collect a trajectory and compute the loss (agents/trainer.py)."""

    teacher_path_only = True   # teacher forcing: GT waypoints and the follower; the network is not run

    @classmethod
    def from_config(cls, cfg: Any, device: torch.device) -> "WSMGMapLearner":
        try:
            check_options(dict(cfg.wsmgmap))
        except ValueError as exc:
            raise SystemExit(f"error: {exc}") from None
        torch.manual_seed(int(cfg.seed))
        return cls(cfg, device)

    @staticmethod
    def stage_options(cfg: Any) -> dict[str, Any]:
        """The "without DAgger" ablation (wsmgmap.dagger=false). The DAgger base is the
        schedule's dagger.p, as for every family (0.5, the paper's, in the wsmgmap_* schedules)."""
        return {"dagger": bool(cfg.wsmgmap.dagger)}

    @staticmethod
    def without_dagger(config: dict[str, Any]) -> dict[str, Any] | None:
        """The same model with option dagger=false (the paper's "w/o DAgger" ablation)."""
        if not config["model_options"].get("dagger", True):
            return None
        options = {**config["model_options"], "dagger": False}
        return {**config, "model_options": options, "variant": variant_name(options)}

    def __init__(self, cfg: Any, device: torch.device) -> None:
        from omegaconf import OmegaConf

        w = OmegaConf.to_container(cfg.wsmgmap, resolve=True)
        self.options = {k: w[k] for k in DEFAULT_OPTIONS}
        self.control = dict(w["control"])
        self.loss_weights = dict(w["loss"])
        self.device = device
        model_cfg = OmegaConf.to_container(cfg.model.wsmgmap, resolve=True)
        model_cfg.pop("name", None)
        model_cfg.update(map=self.options["map"], aux=self.options["aux"],
                         hallucination=bool(self.options["hallucination"]))
        sem_obs = observes_semantics(model_cfg["map"], model_cfg["hallucination"])
        record_all = bool(w.get("record_all", False))
        self.perception = Perception(cfg.encoders.unet, cfg.encoders.depth, self.options["feature_layer"], sem_obs=sem_obs,
                                     stride=int(self.control.get("pixel_stride", 1)), device=device,
                                     record_all=record_all, perception=self.options["perception"])
        model_cfg["fine_channels"] = self.perception.fine_channels
        self.policy = WSMGMapNet(self.perception.dims, **model_cfg).to(device)
        self.config = {"agent": "wsmgmap", "arch": "wsmgmap", "expert": "waypoint", "model": model_cfg,
                       "model_options": self.options, "variant": variant_name(self.options),
                       "dims": self.perception.dims, "control": self.control, "loss": self.loss_weights,
                       "encoders": encoder_record(cfg.encoders.unet, cfg.encoders.depth)}
        if record_all:
            self.config["record_all"] = True
        self.log_fields = ["l_s", "l_o", "l_p", "l_w"]

    def collect(self, env: Any, episode: Any, beta: float, rng: np.random.Generator, max_steps: int
                ) -> dict[str, np.ndarray]:
        if self.perception.gt:
            self.perception.bind(env.segmentation)
        return collect_episode(env, episode, self.perception, self.control, beta, rng,
                               self.policy if beta < 1 else None, max_steps, self.device)

    def loss(self, trajs: list[dict[str, np.ndarray]], norm: dict[str, float] | None = None
             ) -> tuple[torch.Tensor, dict[str, float]]:
        """Under DDP (``norm`` given) each rank averages over its own rows and DDP averages the
        ranks: equal to one process only for equal row counts, and BatchNorm statistics are per
        rank, so WS-MGMap's DDP training is close to, not identical with, one process."""
        from agents.wsmgmap_model import wsmgmap_loss

        batch = collate(trajs, self.device, self.options["feature_layer"])
        instr = self.policy.encode_instruction(batch["tokens"])
        return wsmgmap_loss(self.policy, instr, batch, self.loss_weights, tau=float(self.loss_weights.get("tau", 1.0)),
                            hard_threshold=float(self.loss_weights.get("hard_threshold", 1.0)))

    @staticmethod
    def recorded(config: dict[str, Any]) -> dict[str, Any]:
        """Teacher forcing never runs the network: only the encoders, the projected layer, the
        control settings and whether the observed semantic map is stored decide the data."""
        opts = config.get("model_options", {})
        every = bool(config.get("record_all"))
        sem_obs = every or observes_semantics(opts.get("map", "multi"), opts.get("hallucination", True))
        dims = {k: v for k, v in config.get("dims", {}).items() if k != "fine"}  # "fine" follows the layer
        return {"agent": config.get("agent"), "encoders": config.get("encoders"), "dims": dims,
                "control": config.get("control"), "perception": opts.get("perception", DEFAULT_OPTIONS["perception"]),
                "layers": sorted(FEATURE_LAYERS if every else [opts.get("feature_layer")]), "sem_obs": sem_obs}

    @staticmethod
    def missing(have: dict[str, Any], need: dict[str, Any]) -> list[str]:
        """A cache recording every layer (record_all) serves each layer's variant."""
        bad = [k for k in need if k not in ("layers", "sem_obs") and need[k] != have.get(k)]
        if not set(need["layers"]) <= set(have.get("layers", [])):
            bad.append("layers")
        if need["sem_obs"] and not have.get("sem_obs"):
            bad.append("sem_obs")
        return bad

    def close(self) -> None:
        pass
