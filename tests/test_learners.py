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
