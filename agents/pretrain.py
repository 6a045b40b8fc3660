"""Pretrain the suite's frozen encoders: ``python -m agents.pretrain encoder=unet|depth``.

Read top to bottom (CleanRL style): render / load cached frames of the train houses (plus any
encoder-only houses, ``encoder.extra_train_houses``), build
the model, train with Adam + cosine schedule, evaluate on val_unseen-house frames, save.

* ``encoder=unet``: 27-class segmentation from RGB against the simulator's segmentation
  ground truth; trained on random crops (same pixel scale as 224x224 inference, ~4x cheaper
  on CPU), evaluated on full frames; reports mIoU and per-class IoU; writes a preview PNG
  (frame | GT | prediction) next to the checkpoint.
* ``encoder=depth``: predicts the egocentric navigable patch in front of the camera (from
  the nav grid, see agents/frames.py) from depth alone; reports accuracy and IoU of free cells.

Resumable at epoch boundaries: ``<run_dir>/state.pt`` holds model, optimizer, scheduler and
epoch; the per-epoch shuffling / crops come from a generator seeded by (seed, epoch), so a
resumed run produces the same weights as an uninterrupted one. The released checkpoint
(``out``) is fp16 weights + config + metrics, readable with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from omegaconf import DictConfig, ListConfig, OmegaConf

from agents.checkpoint_io import read_checkpoint, read_run_state
from agents.device import pick_device
from agents.encoders import DepthEncoder, Encoder, SemanticUNet, normalise_depth, normalise_rgb, save_encoder
from agents.frames import concat_frames, houses_frames, split_frames
from core.config import BOOLEAN, INTEGER, Rule, at_least, check_args, hydra_main, one_of, positive_number
from scenes.categories import CLASS_COLOURS, CLASSES, NUM_CLASSES

ENCODERS = ("unet", "depth")
LARGE_OBJECTS = ("bed", "sofa", "table", "counter", "cabinet", "chest_of_drawers", "appliances")
REPORT_CLASSES = ("structure", "free_space", "door", *LARGE_OBJECTS)


class SettingError(ValueError):
    """A setting or an input file (``init``, a resumed ``state.pt``) a pretraining cannot use; its
    message names the key or the file. Raised before any house is generated or frame rendered."""


def build_model(cfg: DictConfig) -> Encoder:
    e = cfg.encoder
    if e.name == "unet":
        return SemanticUNet(width=e.width, dec_out=e.dec_out, num_classes=NUM_CLASSES, blocks=list(e.blocks))
    if e.name == "depth":
        return DepthEncoder(width=e.width, out_dim=e.out_dim, ego_cells=e.ego_cells, blocks=list(e.blocks))
    raise SettingError(f"encoder.name must be one of {', '.join(ENCODERS)}, not {e.name!r}")


def _frame_settings(cfg: DictConfig) -> tuple[int, int, int, float]:
    """(seed, size, ego_cells, ego_res): every setting that shapes a house's frames."""
    e = cfg.encoder
    return int(cfg.seed), int(cfg.frame_size), int(e.get("ego_cells", 32)), float(e.get("ego_res", 0.2))


def load_frames(cfg: DictConfig, split: str, n_per_house: int, max_houses: int | None) -> dict[str, np.ndarray]:
    """Rendered frames and their labels for encoder training, ``n_per_house`` per house of ``split``."""
    return split_frames(cfg.data_dir, cfg.dataset.name, split, n_per_house, *_frame_settings(cfg), max_houses,
                        cfg.progress)


def extra_train_seeds(cfg: DictConfig) -> list[int]:
    """``encoder.extra_train_houses``, checked to be disjoint from every house of the dataset.

    Six train houses (r2r_mini) are too few for a segmenter that generalises to unseen houses;
    the house generator makes more for free. They are encoder-only: in no episode split, and
    never one of the val_unseen / test houses the metrics (and the agents) are judged on.
    """
    seeds = [int(s) for s in cfg.encoder.get("extra_train_houses") or []]
    taken = {int(s): g for g in ("train", "val_unseen", "test") for s in cfg.dataset.houses[g]}
    clash = sorted(s for s in seeds if s in taken)
    if clash:
        raise SettingError(f"encoder.extra_train_houses: seeds {clash} are already dataset {cfg.dataset.name}'s "
                           f"houses.{taken[clash[0]]}; pick seeds in none of its house groups")
    return sorted(set(seeds))


def load_train(cfg: DictConfig) -> dict[str, np.ndarray]:
    """Frames of the dataset's train houses, then of the extra encoder-only houses (built here,
    resumably, under ``extra_houses_dir``; frames cached under ``<data_dir>/frames/extra/<house
    config hash>/``, so a changed generator setting never reads stale frames)."""
    n = int(cfg.encoder.frames_per_house)
    train = load_frames(cfg, "train", n, cfg.max_train_houses)
    seeds = extra_train_seeds(cfg)
    if not seeds:
        return train
    from scenes.batch import build_many, config_hash, house_dir

    out = Path(cfg.extra_houses_dir)
    build_many(seeds, out, cfg, workers=int(cfg.workers), progress=cfg.progress)
    cache = Path(cfg.data_dir) / "frames" / "extra" / config_hash(cfg)
    extra = houses_frames([house_dir(out, s) for s in seeds], cache, n, *_frame_settings(cfg),
                          desc="frames extra", progress=cfg.progress)
    return concat_frames([train, extra])


def init_weights(path: str, model: Encoder, name: str) -> dict[str, torch.Tensor]:
    """The weights of ``init``, a released checkpoint of the very encoder being trained (fine-tuning);
    a file that is not one is a SettingError naming it."""
    try:
        ck = read_checkpoint(path)
    except ValueError as exc:
        raise SettingError(f"init={exc}") from None
    if ck["config"].get("kind") not in ENCODERS:
        raise SettingError(f"init={path}: not an encoder checkpoint (its config's kind is none of "
                           f"{', '.join(ENCODERS)}; an agent checkpoint?)")
    if ck["config"] != model.config():
        raise SettingError(f"init={path}: its encoder {ck['config']} is not encoder={name}'s {model.config()}")
    return {k: (v.float() if v.is_floating_point() else v) for k, v in ck["state_dict"].items()}


STATE_KEYS = ("model", "opt", "sched", "epoch", "epochs", "n_train", "config", "history", "train_seconds")


def read_state(path: Path, model: Encoder, epochs: int, device: torch.device) -> dict[str, Any]:
    """The resumable state an earlier run of this setting left in ``path``; a file that is not
    one (truncated, another file, another model or epoch count) is a SettingError naming it."""
    fix = "delete it or pass resume=false"
    try:
        st = read_run_state(path, "pretraining state", STATE_KEYS, ", ".join(STATE_KEYS), fix, device)
    except ValueError as exc:
        raise SettingError(str(exc)) from None
    if st["config"] != model.config() or st["epochs"] != epochs:
        raise SettingError(f"{path}: saved run has a different model / epochs / data; {fix}")
    return st


def class_weights(seg: np.ndarray, power: float) -> torch.Tensor:
    """CE weights ~ freq^-power, normalised to a pixel-weighted mean of 1; absent classes get
    the largest present weight (they never occur in the loss anyway)."""
    freq = np.bincount(seg.ravel(), minlength=NUM_CLASSES).astype(np.float64)
    freq /= freq.sum()
    w = np.where(freq > 0, np.maximum(freq, 1e-5) ** -power, 0.0)
    w /= (w * freq).sum()
    w[freq == 0] = w.max()
    return torch.tensor(w, dtype=torch.float32)


def unet_batch(frames: dict[str, np.ndarray], idx: np.ndarray, crop: int | None, rng: np.random.Generator,
               device: torch.device, augment: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """(normalised rgb, class ids) for frames idx, random crop + horizontal flip when augmenting."""
    rgb, seg = frames["rgb"][idx], frames["seg"][idx]
    if augment:
        H, W = seg.shape[1:]
        if crop and crop < H:
            out_r, out_s = [], []
            for k in range(len(idx)):
                i, j = rng.integers(0, H - crop + 1), rng.integers(0, W - crop + 1)
                out_r.append(rgb[k, i:i + crop, j:j + crop])
                out_s.append(seg[k, i:i + crop, j:j + crop])
            rgb, seg = np.stack(out_r), np.stack(out_s)
        flip = rng.random(len(idx)) < 0.5
        rgb = np.where(flip[:, None, None, None], rgb[:, :, ::-1], rgb)
        seg = np.where(flip[:, None, None], seg[:, :, ::-1], seg)
    x = normalise_rgb(torch.from_numpy(np.ascontiguousarray(rgb)).to(device))
    if augment:  # brightness / contrast jitter: lighting differs between houses
        g = torch.from_numpy(rng.uniform(0.8, 1.2, (len(idx), 1, 1, 1)).astype(np.float32)).to(device)
        b = torch.from_numpy(rng.uniform(-0.2, 0.2, (len(idx), 1, 1, 1)).astype(np.float32)).to(device)
        x = x * g + b
    return x, torch.from_numpy(np.ascontiguousarray(seg)).long().to(device)


def depth_batch(frames: dict[str, np.ndarray], idx: np.ndarray, rng: np.random.Generator,
                device: torch.device, augment: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """(normalised depth, free patch); a horizontal flip mirrors both the image and the patch."""
    d, free = frames["depth"][idx].astype(np.float32), frames["free"][idx]
    if augment:
        flip = rng.random(len(idx)) < 0.5
        d = np.where(flip[:, None, None], d[:, :, ::-1], d)
        free = np.where(flip[:, None, None], free[:, :, ::-1], free)
    x = normalise_depth(torch.from_numpy(np.ascontiguousarray(d)).to(device))
    return x, torch.from_numpy(np.ascontiguousarray(free)).float().to(device)


@torch.no_grad()
def evaluate(model: Encoder, frames: dict[str, np.ndarray], kind: str, device: torch.device,
             batch: int = 4) -> tuple[dict[str, Any], np.ndarray]:
    """Metrics on full frames, plus predictions (class ids for unet, free bool for depth)."""
    model.eval()
    n = len(frames["poses"])
    preds = []
    conf = np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64)
    tp = fp = fn = correct = total = 0
    for s in range(0, n, batch):
        idx = np.arange(s, min(n, s + batch))
        if kind == "unet":
            x, y = unet_batch(frames, idx, None, None, device, augment=False)
            p = model(x)["logits"].argmax(1)
            conf += np.bincount((y * NUM_CLASSES + p).flatten().cpu().numpy(),
                                minlength=NUM_CLASSES ** 2).reshape(NUM_CLASSES, NUM_CLASSES)
            preds.append(p.to(torch.uint8).cpu().numpy())
        else:
            x, y = depth_batch(frames, idx, None, device, augment=False)
            p = model(x)["free_logits"] > 0
            t = y > 0.5
            tp += int((p & t).sum()); fp += int((p & ~t).sum()); fn += int((~p & t).sum())
            correct += int((p == t).sum()); total += t.numel()
            preds.append(p.cpu().numpy())
    if kind == "unet":
        inter = np.diag(conf).astype(np.float64)
        gt, pr = conf.sum(1), conf.sum(0)
        union = gt + pr - inter
        present = gt > 0
        iou = np.where(union > 0, inter / np.maximum(union, 1), 0.0)
        metrics = {"miou": float(iou[present].mean()), "pixel_acc": float(inter.sum() / conf.sum()),
                   "classes_in_val": int(present.sum()),
                   "iou": {CLASSES[c]: round(float(iou[c]), 4) for c in range(NUM_CLASSES) if present[c]},
                   "val_pixel_share": {CLASSES[c]: round(float(gt[c] / gt.sum()), 4)
                                       for c in range(NUM_CLASSES) if present[c]}}
    else:
        free_share = (tp + fn) / total
        metrics = {"accuracy": correct / total, "free_iou": tp / max(1, tp + fp + fn),
                   "majority_accuracy": max(free_share, 1 - free_share), "free_share": free_share}
    return metrics, np.concatenate(preds)


def colourise(ids: np.ndarray) -> np.ndarray:
    return np.asarray(CLASS_COLOURS, np.uint8)[ids]


def preview_frames(seg: np.ndarray, rows: int) -> np.ndarray:
    """Indices of the preview rows: half spread evenly over the set (mostly walls and floor), half
    the frames with the most large-furniture pixels, where a weak segmenter shows its errors."""
    spread = np.linspace(0, len(seg) - 1, rows - rows // 2).round().astype(int)
    large = np.isin(seg, [CLASSES.index(c) for c in LARGE_OBJECTS]).sum((1, 2))
    shown = set(spread.tolist())
    ranked = [i for i in np.argsort(-large, kind="stable") if i not in shown]
    return np.concatenate([spread, np.asarray(ranked[:rows // 2], int)])


def write_preview(path: Path, frames: dict[str, np.ndarray], pred: np.ndarray, rows: int) -> Path:
    """frame | GT | prediction for the ``rows`` val frames of ``preview_frames``."""
    import cv2

    pick = preview_frames(frames["seg"], rows)
    img = np.concatenate([np.concatenate([frames["rgb"][i], colourise(frames["seg"][i]), colourise(pred[i])], 1)
                          for i in pick], 0)
    cv2.imwrite(str(path), img[..., ::-1])
    return path


def pretrain(cfg: DictConfig) -> dict[str, Any]:
    """Train (or resume) one encoder, evaluate it, save the release checkpoint; returns metrics."""
    e = cfg.encoder
    torch.set_num_threads(int(cfg.threads))
    torch.manual_seed(int(cfg.seed))
    try:
        device = pick_device(cfg.device)
    except ValueError as exc:
        raise SettingError(str(exc)) from None
    run_dir = Path(cfg.run_dir)

    # 1. Model, and the files and settings it starts from, checked before any frame is rendered.
    model = build_model(cfg).to(device)
    if cfg.get("init"):  # fine-tune: start from a released encoder of the same architecture
        model.load_state_dict(init_weights(cfg.init, model, e.name))
    extra_train_seeds(cfg)
    state_path = run_dir / "state.pt"
    st = read_state(state_path, model, int(e.epochs), device) if cfg.resume and state_path.exists() else None
    run_dir.mkdir(parents=True, exist_ok=True)

    # 2. Frames (rendered once, cached under <data_dir>/frames/<dataset>/).
    train = load_train(cfg)
    val = load_frames(cfg, cfg.val_split, int(e.val_frames_per_house), None)
    n_train = len(train["poses"])

    # 3. Loss, optimizer, schedule.
    if e.name == "unet":
        weights = class_weights(train["seg"], float(e.class_weight_power)).to(device)
    else:  # balance free / not-free cells
        pos = float(train["free"].mean())
        pos_weight = torch.tensor((1 - pos) / max(pos, 1e-3), device=device)
    opt = torch.optim.AdamW(model.parameters(), lr=float(e.lr), weight_decay=float(e.weight_decay))
    steps_per_epoch = math.ceil(n_train / int(e.batch_size))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=float(e.lr), total_steps=int(e.epochs) * steps_per_epoch,
                                                pct_start=0.15)

    # 4. Resume at an epoch boundary.
    start_epoch, history, train_seconds = 0, [], 0.0
    if st is not None:
        if st["n_train"] != n_train:
            raise SettingError(f"{state_path}: saved run has a different model / epochs / data; "
                               f"delete it or pass resume=false")
        model.load_state_dict(st["model"])
        opt.load_state_dict(st["opt"])
        sched.load_state_dict(st["sched"])
        start_epoch, history, train_seconds = int(st["epoch"]), list(st["history"]), float(st["train_seconds"])
        print(f"resuming {state_path} after epoch {start_epoch}")

    # 5. Train.
    from tqdm import tqdm
    stop = int(e.epochs) if cfg.stop_after_epochs is None else min(int(e.epochs), start_epoch + int(cfg.stop_after_epochs))
    for epoch in range(start_epoch, stop):
        t0 = time.time()
        model.train()
        rng = np.random.default_rng([int(cfg.seed), epoch])
        order = rng.permutation(n_train)
        total, count = 0.0, 0
        bar = tqdm(range(steps_per_epoch), desc=f"{e.name} epoch {epoch + 1}/{e.epochs}", disable=not cfg.progress)
        for step in bar:
            idx = np.sort(order[step * int(e.batch_size):(step + 1) * int(e.batch_size)])
            if e.name == "unet":
                x, y = unet_batch(train, idx, e.crop, rng, device, augment=True)
                loss = F.cross_entropy(model(x)["logits"], y, weight=weights)
            else:
                x, y = depth_batch(train, idx, rng, device, augment=True)
                loss = F.binary_cross_entropy_with_logits(model(x)["free_logits"], y, pos_weight=pos_weight)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(idx)
            count += len(idx)
            bar.set_postfix(loss=f"{total / count:.4f}")
        train_seconds += time.time() - t0
        history.append(total / count)
        torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "sched": sched.state_dict(),
                    "epoch": epoch + 1, "epochs": int(e.epochs), "n_train": n_train, "config": model.config(),
                    "history": history, "train_seconds": train_seconds}, state_path)

    if stop < int(e.epochs):  # time-sliced run: resume later with the same command
        print(f"stopped after epoch {stop}/{e.epochs}; state in {state_path}")
        return {"stopped_at_epoch": stop, "loss_history": history, "start_epoch": start_epoch}

    # 6. Evaluate on val_unseen-house frames, save the release checkpoint (+ preview).
    metrics, pred = evaluate(model, val, e.name, device)
    metrics.update({"loss_history": [round(h, 5) for h in history], "train_seconds": round(train_seconds, 1),
                    "epochs": int(e.epochs), "start_epoch": start_epoch, "train_frames": n_train,
                    "val_frames": len(val["poses"]), "dataset": cfg.dataset.name, "val_split": cfg.val_split,
                    "device": str(device), "params": sum(p.numel() for p in model.parameters()),
                    "init": str(cfg.init) if cfg.get("init") else None})
    out = save_encoder(model, cfg.out, metrics)
    metrics["checkpoint_bytes"] = out.stat().st_size
    if e.name == "unet" and cfg.preview_rows:
        write_preview(out.with_name(out.stem + "_preview.png"), val, pred, int(cfg.preview_rows))
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
    return metrics


#: What `python -m agents.pretrain` accepts, checked before any house is generated or frame rendered.
PRETRAIN_ARGS = {
    "seed": INTEGER, "threads": at_least(1), "device": one_of("auto", "cpu", "cuda"), "frame_size": at_least(16),
    "max_train_houses": at_least(1, null="every train house"), "workers": at_least(1), "resume": BOOLEAN,
    "stop_after_epochs": at_least(1, null="no limit"), "progress": BOOLEAN, "preview_rows": at_least(0),
    "encoder.name": one_of(*ENCODERS), "encoder.epochs": at_least(0), "encoder.batch_size": at_least(1),
    "encoder.lr": positive_number(), "val_split": one_of("val_unseen", "test"),   # house groups no encoder trains on
    "init": Rule("null or an existing encoder checkpoint", lambda v: v is None or Path(str(v)).is_file()),
    "encoder.extra_train_houses": Rule(
        "null or a list of house seeds (whole numbers >= 0), e.g. [7001,7002]",
        lambda v: v is None or (isinstance(v, (list, tuple, ListConfig))
                                and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in v))),
}


@hydra_main("pretrain")
def main(cfg: DictConfig) -> None:
    from scenes.generate import check_settings

    check_args(cfg, PRETRAIN_ARGS)
    check_settings(cfg)   # the generator's, for encoder.extra_train_houses
    print(OmegaConf.to_yaml(cfg.encoder))
    try:
        m = pretrain(cfg)
    except SettingError as exc:
        raise SystemExit(f"error: {exc}") from None
    shown = {k: v for k, v in m.items() if k not in ("val_pixel_share",)}
    print(json.dumps(shown, indent=1))


if __name__ == "__main__":
    main()
