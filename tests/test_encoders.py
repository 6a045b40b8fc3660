"""Suite-trained encoders: shapes, freezing, frame cache, training, checkpoints, resume.

Everything runs on one tiny generated house (4 rooms) and a few frames, with narrow models,
so the whole file stays well under a minute and a half on one thread.
"""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import numpy as np
import pytest
import torch

from agents.encoders import DepthEncoder, SemanticUNet, freeze, load_encoder, normalise_rgb
from agents.frames import house_frames, render_house
from core.config import compose_config

from cli_output import one_line

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory) -> Path:
    """<data_dir>/datasets/tiny with one 4-room house used as both train and val_unseen."""
    from scenes.generate import generate

    root = tmp_path_factory.mktemp("enc_data")
    ds = root / "datasets" / "tiny"
    generate(7, ds / "scenes" / "house_0000", compose_config("generate", ["house.max_rooms=4"]))
    (ds / "dataset.json").write_text(json.dumps({"name": "tiny", "houses": {
        "train": ["house_0000"], "val_unseen": ["house_0000"], "test": []}}))
    return root


def _cfg(data_dir: Path, tmp: Path, encoder: str, *extra: str):
    small = {"unet": ["encoder.width=8", "encoder.crop=64", "encoder.batch_size=4", "encoder.lr=3e-3"],
             "depth": ["encoder.width=8", "encoder.batch_size=4", "encoder.lr=3e-3"]}[encoder]
    return compose_config("pretrain", [f"encoder={encoder}", f"data_dir={data_dir}", "dataset.name=tiny",
                                       "encoder.frames_per_house=12", "encoder.val_frames_per_house=3",
                                       "encoder.epochs=2", "encoder.extra_train_houses=[]", "progress=false",
                                       "preview_rows=2",
                                       f"out={tmp}/{encoder}.pt", f"run_dir={tmp}/run_{encoder}", *small, *extra])


def test_unet_shapes_half_and_full_width() -> None:
    x = torch.randn(1, 3, 224, 224)
    with torch.no_grad():
        half = SemanticUNet(width=32).eval()(x)
        full = SemanticUNet(width=64).eval()(x)
    assert half["first"].shape == (1, 32, 112, 112)
    assert half["last"].shape == (1, 64, 224, 224)
    assert half["logits"].shape == (1, 27, 224, 224)
    assert half["bottleneck"].shape == (1, 256, 7, 7)
    assert full["bottleneck"].shape == (1, 512, 7, 7)
    assert full["last"].shape == (1, 64, 224, 224)          # 64 channels at any width
    n_half = sum(p.numel() for p in SemanticUNet(width=32).parameters())
    assert 3.0e6 < n_half < 3.8e6                           # the released half-width U-Net (docs/design.md: 3.4 M)


def test_depth_encoder_shapes() -> None:
    out = DepthEncoder().eval()(torch.rand(2, 1, 224, 224))
    assert out["vector"].shape == (2, 128)
    assert out["spatial"].shape[:2] == (2, 64) and out["spatial"].shape[-2:] == (7, 7)
    assert out["free_logits"].shape == (2, 32, 32)


def test_frozen_encoders_give_no_grads() -> None:
    unet, depth = freeze(SemanticUNet(width=8)), freeze(DepthEncoder(width=8))
    head = torch.nn.Linear(64 + 128, 1)
    unet.train(); depth.train()                                # an agent's .train() must not unfreeze
    assert not unet.training and not depth.training
    bn = unet.stem[1].running_mean.clone()
    f = unet(torch.randn(2, 3, 64, 64))["last"].mean((2, 3))
    v = depth(torch.rand(2, 1, 224, 224))["vector"]
    assert not f.requires_grad and not v.requires_grad
    head(torch.cat([f, v], 1)).sum().backward()
    assert head.weight.grad is not None
    assert all(p.grad is None for p in list(unet.parameters()) + list(depth.parameters()))
    assert torch.equal(bn, unet.stem[1].running_mean)        # BN statistics untouched


def test_frames_cache_round_trip_and_determinism(tiny_data: Path, tmp_path: Path) -> None:
    scene = tiny_data / "datasets" / "tiny" / "scenes" / "house_0000"
    a = house_frames(scene, tmp_path, 4, seed=3)
    files = list(tmp_path.glob("house_0000_n4_s3_*.npz"))
    assert len(files) == 1
    b = house_frames(scene, tmp_path, 4, seed=3)              # from the cache
    c = render_house(scene, 4, seed=3)                        # re-rendered
    d = render_house(scene, 4, seed=4)
    for k in a:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), k
        assert np.array_equal(a[k], c[k]), k
    assert not np.array_equal(a["poses"], d["poses"])
    assert a["rgb"].shape == (4, 224, 224, 3) and a["seg"].dtype == np.uint8
    assert np.allclose(a["poses"][:, 2] - a["poses"][0, 2], 0)   # one camera height
    assert len(np.unique(a["seg"])) >= 3                      # walls, floor and something else
    assert 0 < a["free"].mean() < 1


def test_preview_shows_spread_frames_and_the_ones_with_most_furniture() -> None:
    from agents.pretrain import preview_frames
    from scenes.categories import CLASSES

    seg = np.full((20, 8, 8), CLASSES.index("structure"), np.uint8)
    seg[7, :4] = CLASSES.index("sofa")          # most furniture
    seg[12, :2] = CLASSES.index("bed")          # second most
    seg[3, :1] = CLASSES.index("chair")         # small objects do not count
    pick = preview_frames(seg, 6)
    assert len(pick) == len(set(pick.tolist())) == 6
    assert list(pick[:3]) == [0, 10, 19] and list(pick[3:5]) == [7, 12]


def test_extra_encoder_houses_are_generated_and_join_the_train_frames(tiny_data: Path, tmp_path: Path) -> None:
    from agents.pretrain import load_train

    extra = ["encoder.extra_train_houses=[7001]", "house.max_rooms=4", "workers=1",
             f"extra_houses_dir={tmp_path}/extra_houses"]
    train = load_train(_cfg(tiny_data, tmp_path, "unet", *extra))
    assert (tmp_path / "extra_houses" / "house_7001" / "navgrid.npz").exists()
    assert len(train["rgb"]) == 2 * 12                        # the dataset's house, then the extra one
    own = load_train(_cfg(tiny_data, tmp_path, "unet"))
    assert np.array_equal(train["rgb"][:12], own["rgb"])
    assert not np.array_equal(train["rgb"][12:], own["rgb"])
    # A seed of a house the agents are evaluated on is refused, naming the key and the group.
    with pytest.raises(ValueError, match=r"extra_train_houses.*\[200\].*houses.val_unseen"):
        load_train(_cfg(tiny_data, tmp_path, "unet", "encoder.extra_train_houses=[200,7001]"))


@pytest.mark.parametrize("encoder", ["unet", "depth"])
def test_training_lowers_loss_and_checkpoint_round_trip(tiny_data: Path, tmp_path: Path, encoder: str) -> None:
    from agents.pretrain import pretrain

    m = pretrain(_cfg(tiny_data, tmp_path, encoder))
    assert m["loss_history"][1] < m["loss_history"][0]
    ck = torch.load(tmp_path / f"{encoder}.pt", weights_only=True)
    assert ck["config"]["kind"] == encoder and ck["metrics"]["epochs"] == 2
    assert all(v.dtype == torch.float16 for v in ck["state_dict"].values() if v.is_floating_point())
    model = load_encoder(tmp_path / f"{encoder}.pt")
    assert not model.training and not any(p.requires_grad for p in model.parameters())
    x = normalise_rgb(torch.randint(0, 255, (1, 224, 224, 3), dtype=torch.uint8)) if encoder == "unet" \
        else torch.rand(1, 1, 224, 224)
    key = "logits" if encoder == "unet" else "free_logits"
    # The fp32 run-state model and the fp16 release agree up to fp16 rounding.
    st = torch.load(tmp_path / f"run_{encoder}" / "state.pt", weights_only=True)
    ref = type(model)(**{k: v for k, v in ck["config"].items() if k != "kind"})
    ref.load_state_dict(st["model"])
    ref.eval()
    with torch.no_grad():
        assert torch.allclose(model(x)[key], ref(x)[key], atol=5e-2, rtol=5e-2)
    if encoder == "unet":
        assert 0 <= m["miou"] <= 1 and (tmp_path / "unet_preview.png").stat().st_size > 0
    else:
        assert 0 <= m["free_iou"] <= 1 and 0 <= m["accuracy"] <= 1


def test_resume_continues_from_saved_epoch(tiny_data: Path, tmp_path: Path) -> None:
    from agents.pretrain import pretrain

    full = pretrain(_cfg(tiny_data, tmp_path / "a", "depth"))
    part = pretrain(_cfg(tiny_data, tmp_path / "b", "depth", "stop_after_epochs=1"))
    assert part["stopped_at_epoch"] == 1 and len(part["loss_history"]) == 1
    resumed = pretrain(_cfg(tiny_data, tmp_path / "b", "depth"))
    assert resumed["start_epoch"] == 1 and full["start_epoch"] == 0
    assert resumed["loss_history"] == pytest.approx(full["loss_history"], rel=1e-5)
    a = torch.load(tmp_path / "a" / "run_depth" / "state.pt", weights_only=True)["model"]
    b = torch.load(tmp_path / "b" / "run_depth" / "state.pt", weights_only=True)["model"]
    assert all(torch.allclose(a[k].float(), b[k].float(), atol=1e-5) for k in a)


def test_init_fine_tunes_a_released_encoder_and_refuses_another_architecture(tiny_data: Path, tmp_path: Path) -> None:
    from agents.pretrain import pretrain

    scratch = pretrain(_cfg(tiny_data, tmp_path / "a", "depth"))
    tuned = pretrain(_cfg(tiny_data, tmp_path / "b", "depth", "encoder.epochs=1", f"init={tmp_path}/a/depth.pt"))
    # starting from trained weights, the first epoch's loss is already below the scratch run's first
    assert tuned["loss_history"][0] < scratch["loss_history"][0] and tuned["init"] == f"{tmp_path}/a/depth.pt"
    with pytest.raises(ValueError, match=r"init=.*depth\.pt.*not encoder=depth"):
        pretrain(_cfg(tiny_data, tmp_path / "c", "depth", "encoder.width=4", f"init={tmp_path}/a/depth.pt"))


REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("setup, args, line", [
    ("bad.pt", ["init=bad.pt"],
     "error: init=bad.pt: not a checkpoint (torch.load(weights_only=True) cannot read it: UnpicklingError)"),
    (None, [f"init={REPO}/agents/checkpoints/cma_r2r_mini.pt"],
     f"error: init={REPO}/agents/checkpoints/cma_r2r_mini.pt: not an encoder checkpoint (its config's kind is "
     f"none of unet, depth; an agent checkpoint?)"),
    (None, ["encoder=depth", f"init={REPO}/agents/checkpoints/unet_v4_r2r_mini.pt", "encoder.width=8"],
     f"error: init={REPO}/agents/checkpoints/unet_v4_r2r_mini.pt: its encoder {{'kind': 'unet', 'width': 32, "
     f"'dec_out': 64, 'num_classes': 27, 'blocks': [2, 2, 2, 2]}} is not encoder=depth's {{'kind': 'depth', "
     f"'width': 8, 'out_dim': 128, 'ego_cells': 32, 'blocks': [1, 1, 1, 1]}}"),
    ("run/state.pt", ["run_dir=run"], "error: run/state.pt: not a pretraining state (torch.load cannot read it: "
                                      "UnpicklingError); delete it or pass resume=false"),
])
def test_pretrain_refuses_an_unusable_init_or_state_before_rendering(setup, args, line, tmp_path: Path) -> None:
    """A file it cannot start from is one line naming it, before any house is built or frame rendered."""
    import subprocess
    import sys

    if setup:
        (tmp_path / setup).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / setup).write_text("not a checkpoint\n")
    r = subprocess.run([sys.executable, "-m", "agents.pretrain", *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "SUITE_DATA_DIR": str(tmp_path / "data")}, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == line
    assert not (tmp_path / "data").exists() and not (tmp_path / "outputs").exists()
