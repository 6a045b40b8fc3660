"""Training throughput of every learned agent: trajectory-steps per second of a training step.

    python benchmarks/train_throughput.py [--device cpu|cuda|both] [--threads 1] [--batches 5]

One training step = forward over a padded batch of 5 trajectories (VLN-CE's batch), the
loss, backward and an Adam step, exactly as ``agents/trainer.py`` runs it, on synthetic
cached features of realistic shapes: 80 steps per trajectory for Seq2Seq / CMA / LAW (the
r2r_mini expert average) and, for WS-MGMap, 16-41 decision rows (a waypoint every 3 steps;
the spread of a teacher-forcing cache, so batches carry the real share of padding). Sizes are
the configs' (model=seq2seq, cma, wsmgmap_mini and the released-code wsmgmap). A WS-MGMap
"step" is one real decision row, i.e. 3 env steps.

WS-MGMap is measured twice in the same run: as trained now (the map stack on the real rows
only, channels-last convolutions fed channels-last maps by the collate) and the previous path
(every trajectory padded to the longest through the map stack, channels-first), with the ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import torch  # noqa: E402


def _baseline_trajs(n: int, T: int, cma: bool, rng: np.random.Generator) -> list[dict[str, np.ndarray]]:
    out = []
    for _ in range(n):
        t = {"rgb": rng.random((T, 256), np.float32), "depth": rng.random((T, 128), np.float32),
             "depth_map": rng.random((T, 64, 7, 7), np.float32), "expert": rng.integers(0, 4, T).astype(np.int8),
             "executed": rng.integers(0, 4, T).astype(np.int8), "progress": rng.random(T).astype(np.float32),
             "tokens": rng.integers(2, 170, 40).astype(np.int16)}
        if cma:
            t["rgb_map"] = rng.random((T, 256, 7, 7), np.float32)
        out.append(t)
    return out


def _ws_trajs(n: int, lengths: tuple[int, int], rng: np.random.Generator) -> list[dict[str, np.ndarray]]:
    return [{"fine": rng.random((T, 64, 100, 100), np.float32).astype(np.float16),
             "rgb": rng.random((T, 256), np.float32), "depth": rng.random((T, 128), np.float32),
             "waypoint": rng.normal(size=(T, 2)).astype(np.float32), "progress": rng.random(T).astype(np.float32),
             "sem_gt": rng.integers(0, 27, (T, 100, 100)).astype(np.uint8),
             "path_dist": (rng.random((T, 100, 100)) * 6).astype(np.float16),
             "tokens": rng.integers(2, 170, 40).astype(np.int16)}
            for T in rng.integers(lengths[0], lengths[1] + 1, n)]


def _padded(trajs: list[dict[str, np.ndarray]]) -> list[dict[str, np.ndarray]]:
    """Every trajectory zero-padded to the longest: the map stack then runs on every padded row,
    which is what the previous collate did (the loss still counts the real rows only)."""
    T = max(len(t["progress"]) for t in trajs)
    pad = lambda v: np.concatenate([v, np.zeros((T - len(v), *v.shape[1:]), v.dtype)]) if v.ndim and len(v) < T else v
    return [{k: (v if k == "tokens" else pad(v)) for k, v in t.items()} for t in trajs]


def measure(agent: str, device: str, batches: int, size: str = "mini", previous: bool = False) -> tuple[float, float]:
    """(trajectory-steps per second, ms per training step) for one agent on one device;
    ``previous``: WS-MGMap's previous path (padded map stack, channels-first)."""
    from omegaconf import OmegaConf

    from agents.learners import LEARNERS, learner_names
    from baselines.imitation import build_policy, collate, loss_fn
    from agents.wsmgmap import collate as ws_collate
    from agents.wsmgmap_model import WSMGMapNet, wsmgmap_loss
    from core.config import compose_config

    dev = torch.device(device)
    rng = np.random.default_rng(0)
    cfg = compose_config("train", [f"model@model.wsmgmap={'wsmgmap_mini' if size == 'mini' else 'wsmgmap'}"])
    torch.manual_seed(0)
    if agent == "wsmgmap":
        mc = OmegaConf.to_container(cfg.model.wsmgmap, resolve=True)
        mc.pop("name")
        net = WSMGMapNet({"rgb": 256, "depth": 128}, **mc).to(dev)
        trajs = _ws_trajs(5, (16, 41), rng)
        real = sum(len(t["progress"]) for t in trajs)
        if previous:
            net = net.to(memory_format=torch.contiguous_format)
            trajs = _padded(trajs)
        weights = OmegaConf.to_container(cfg.wsmgmap.loss, resolve=True)

        def step_loss():
            b = ws_collate(trajs, dev)
            if previous:   # the previous collate handed the map stack channels-first maps
                b["fine"] = b["fine"].contiguous()
            loss, info = wsmgmap_loss(net, net.encode_instruction(b["tokens"]), b, weights)
            return loss, {**info, "steps": real}
    else:
        learner_names()  # registers the built-in learners
        learner = LEARNERS.get(agent)
        arch = learner.arch
        mc = OmegaConf.to_container(cfg.model[arch], resolve=True)
        dims = {"rgb": 256, "rgb_map": 256, "depth": 128, "depth_map": 64}
        net = build_policy(learner.policy_cls, mc, dims).to(dev)
        keys = ["rgb", "depth", "depth_map"] + (["rgb_map"] if arch == "cma" else [])
        trajs = _baseline_trajs(5, 80, arch == "cma", rng)

        def step_loss():
            return loss_fn(net, collate(trajs, keys, dev), keys, 3.2, 1.0)
    opt = torch.optim.Adam(net.parameters(), lr=2.5e-4)
    net.train()

    def one() -> int:
        loss, info = step_loss()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        return info["steps"]

    one()
    if dev.type == "cuda":
        torch.cuda.synchronize()
    t, steps = time.perf_counter(), 0
    for _ in range(batches):
        steps += one()
    if dev.type == "cuda":
        torch.cuda.synchronize()
    wall = time.perf_counter() - t
    return steps / wall, wall / batches * 1000


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--device", default="cpu", choices=["cpu", "cuda", "both"])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--batches", type=int, default=5)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    devices = ["cpu", "cuda"] if a.device == "both" else [a.device]
    rows = [("seq2seq", "mini", False), ("cma", "mini", False), ("wsmgmap", "mini", True), ("wsmgmap", "mini", False),
            ("wsmgmap", "paper", True), ("wsmgmap", "paper", False)]
    print(f"{'agent':<34}" + "".join(f"{d + ' steps/s':>16}{d + ' ms/batch':>16}" for d in devices))
    before: dict[tuple[str, str], float] = {}
    for agent, size, previous in rows:
        label = agent if agent != "wsmgmap" else f"wsmgmap ({'wsmgmap_mini' if size == 'mini' else 'wsmgmap'})"
        label += ", previous path" if previous else ""
        cells = []
        for d in devices:
            sps, ms = measure(agent, d, a.batches, size, previous)
            cells.append(f"{sps:16.0f}{ms:16.0f}")
            if previous:
                before[(size, d)] = sps
            elif (size, d) in before:
                cells.append(f"   {sps / before[(size, d)]:.2f}x the previous path")
        print(f"{label:<34}" + "".join(cells))
    print("steps = trajectory steps (env steps) for seq2seq / cma (law = cma); decision rows (3 env steps each) "
          "for wsmgmap; batch = 5 trajectories")


if __name__ == "__main__":
    main()
