"""The learner registry: the trainer finds agent families by name, never by importing them."""

from __future__ import annotations

import importlib.metadata

import pytest
import torch

from agents.learners import LEARNERS, Learner, learner_names, make_learner, register_learner
from core.config import compose_config


def test_every_learned_agent_registers_its_learner():
    assert {"seq2seq", "cma", "law", "wsmgmap"} <= set(learner_names())


def test_an_unknown_learner_lists_the_registered_ones():
    cfg = compose_config("train", ["agent=nope"])
    with pytest.raises(SystemExit, match="unknown learner 'nope'; registered: cma, law, seq2seq, wsmgmap"):
        make_learner(cfg, torch.device("cpu"))


def test_a_duplicate_learner_name_is_refused(monkeypatch):
    learner_names()
    monkeypatch.setattr(LEARNERS, "_items", dict(LEARNERS._items))
    with pytest.raises(ValueError, match="duplicate learner 'cma'"):
        register_learner("cma")(type("Again", (Learner,), {}))


def test_a_learner_from_outside_the_package_trains_through_its_entry_point(tiny_dataset, tmp_path, monkeypatch):
    """tests/toy_learner.py is advertised only as an entry point (the installed entry points are
    substituted; the entry point itself is real and imports the module), then trained for one
    teacher-forcing iteration on the tiny dataset and released as a checkpoint."""
    from agents.trainer import train

    monkeypatch.setattr(LEARNERS, "_items", dict(LEARNERS._items))
    monkeypatch.setattr(LEARNERS, "_entry_points_loaded", False)
    ep = importlib.metadata.EntryPoint(name="toy", value="toy_learner:ToyLearner", group="suite.learners")
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda *, group: [ep] if group == "suite.learners" else [])
    assert "toy" in learner_names()
    out = tmp_path / "toy.pt"
    cfg = compose_config("train", ["agent=toy", "dataset=r2r_tiny", f"data_dir={tiny_dataset}", f"run_dir={tmp_path}",
                                   f"out={out}", "progress=false", "tensorboard=false", "threads=1",
                                   "schedule.tf.episodes=1", "schedule.tf.epochs=1", "schedule.dagger.iterations=0",
                                   "schedule.collect_max_steps=10"])
    metrics = train(cfg)
    assert metrics["trajectories"] == 1 and len(metrics["history"]) == 1
    assert metrics["history"][0]["loss"] > 0
    released = torch.load(out, weights_only=True)
    assert released["config"]["agent"] == "toy" and set(released["state_dict"]) == {"weight", "bias"}


def test_suite_train_finds_its_default_trainer_by_name():
    from agents.trainer import train
    from suite.agents import find_trainer

    assert find_trainer(str(compose_config("train").trainer)) is train


def test_a_trainer_from_an_installed_package_runs_through_suite_train(tmp_path):
    """A third-party trainer advertised in the ``suite.trainers`` entry-point group of a real
    (if minimal) installed distribution: ``python -m suite.train trainer=NAME`` runs it, and the
    suite's own modules never name it."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    (tmp_path / "toy_trainer.py").write_text(
        "from pathlib import Path\n"
        "def train(cfg):\n"
        "    Path(cfg.out).write_text(f'{cfg.agent} {cfg.schedule.name}')\n"
        "    return {'stopped': True}\n")
    info = tmp_path / "toy_trainer-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-trainer\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[suite.trainers]\ntoy = toy_trainer:train\n")
    out = tmp_path / "out.txt"
    repo = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(repo)]), "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-m", "suite.train", "trainer=toy", "agent=cma", f"out={out}",
                        f"run_dir={tmp_path / 'run'}"], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert out.read_text() == "cma mini"
