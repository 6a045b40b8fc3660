"""torchrun + DistributedDataParallel (gloo, 2 CPU processes) trains to the one-process result."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import torch

from test_trainer import TINY_MODEL

REPO = Path(__file__).resolve().parents[1]


def _train(cmd: list[str], tiny: Path, enc: tuple[Path, Path], run: Path) -> dict:
    args = ["agent=seq2seq", "dataset=r2r_tiny", f"data_dir={tiny}", f"encoders.unet={enc[0]}",
            f"encoders.depth={enc[1]}", f"run_dir={run}", "progress=false", "tensorboard=false", "threads=1",
            "schedule.tf.episodes=4", "schedule.tf.epochs=3", "schedule.dagger.iterations=1",
            "schedule.dagger.episodes=2", "schedule.dagger.epochs=1", "schedule.collect_max_steps=25",
            "optim.batch_size=4", "optim.lr=3e-3", *TINY_MODEL]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    r = subprocess.run([*cmd, "-m", "suite.train", *args], cwd=REPO, env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return torch.load(run / "seq2seq_r2r_tiny.pt", weights_only=True)


def test_two_process_ddp_matches_one_process_at_the_same_global_batch(tiny_dataset, tmp_path):
    from agents.encoders import DepthEncoder, SemanticUNet, save_encoder

    torch.manual_seed(0)
    enc = (save_encoder(SemanticUNet(width=8, blocks=(1, 1, 1, 1)).eval(), tmp_path / "unet.pt"),
           save_encoder(DepthEncoder(width=4, out_dim=16).eval(), tmp_path / "depth.pt"))
    one = _train([sys.executable], tiny_dataset, enc, tmp_path / "one")
    two = _train([sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", "--master_port=29517"],
                 tiny_dataset, enc, tmp_path / "two")
    assert one["metrics"]["trajectories"] == two["metrics"]["trajectories"] == 6
    assert one["state_dict"].keys() == two["state_dict"].keys()
    for k, w in one["state_dict"].items():
        assert torch.allclose(w, two["state_dict"][k], atol=1e-5, rtol=1e-4), k
    # Rank 0 alone wrote the cache and the log: 4 epochs, one row each.
    log = (tmp_path / "two" / "log.csv").read_text().splitlines()
    assert len(log) == 1 + 4
