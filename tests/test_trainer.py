"""The shared imitation trainer and the Seq2Seq / CMA / LAW agents, on the tiny dataset.

Tiny randomly initialised frozen encoders and tiny policy sizes keep every run to seconds;
the code paths (render -> frozen encoders -> LMDB cache -> training -> checkpoint -> agent)
are the real ones.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn as nn

from core.config import compose_config

TINY_MODEL = ["model.seq2seq.embed_dim=8", "model.seq2seq.instr_hidden=16", "model.seq2seq.rgb_dim=16",
              "model.seq2seq.depth_dim=16", "model.seq2seq.hidden=32", "model.seq2seq.vocab_size=300",
              "model.cma.embed_dim=8", "model.cma.instr_hidden=8", "model.cma.rgb_dim=16", "model.cma.depth_dim=16",
              "model.cma.prev_action_dim=4", "model.cma.hidden=32", "model.cma.attn_dim=8", "model.cma.vocab_size=300"]


@pytest.fixture(scope="session")
def tiny_data(tiny_dataset) -> Path:
    return tiny_dataset


@pytest.fixture(scope="session")
def tiny_encoders(tmp_path_factory) -> tuple[Path, Path]:
    """Random, small frozen encoders: the trainer only needs fixed features, not good ones."""
    from agents.encoders import DepthEncoder, SemanticUNet, save_encoder

    d = tmp_path_factory.mktemp("trainer_enc")
    torch.manual_seed(0)
    return (save_encoder(SemanticUNet(width=8, blocks=(1, 1, 1, 1)).eval(), d / "unet.pt"),
            save_encoder(DepthEncoder(width=4, out_dim=16).eval(), d / "depth.pt"))


def _script(name: str):
    """scripts/NAME.py as a module (the scripts folder is not a package)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def train_cfg(data: Path, enc: tuple[Path, Path], run_dir: Path, *overrides: str):
    torch.set_num_threads(1)
    return compose_config("train", ["dataset=r2r_tiny", f"data_dir={data}", f"encoders.unet={enc[0]}",
                                    f"encoders.depth={enc[1]}", f"run_dir={run_dir}", "progress=false",
                                    "tensorboard=false", "threads=1", *TINY_MODEL, *overrides])


@pytest.fixture(scope="session")
def seq2seq_run(tiny_data, tiny_encoders, tmp_path_factory):
    """Two teacher-forced episodes trained for 20 epochs (one batch per epoch)."""
    from agents.trainer import train

    run = tmp_path_factory.mktemp("s2s_run")
    cfg = train_cfg(tiny_data, tiny_encoders, run, "agent=seq2seq", "schedule.tf.episodes=2", "schedule.tf.epochs=20",
                    "schedule.dagger.iterations=0", "schedule.collect_max_steps=30", "optim.lr=5e-3")
    return cfg, train(cfg)


def test_cache_alias_is_its_base_but_for_the_overrides_after_copying_and_truncating(tmp_path):
    from agents.cache import TrajectoryCache

    rng = np.random.default_rng(0)
    base = {"rgb": rng.random((7, 16)).astype(np.float16), "expert": np.arange(7, dtype=np.int8),
            "tokens": np.array([5, 6, 0], np.int16)}
    a = TrajectoryCache(tmp_path / "a")
    a.append(base)
    a.append({**base, "expert": np.zeros(7, np.int8)})
    a.append_alias(0, {"tokens": np.array([9, 9, 9], np.int16)})
    got = a.get(2)
    assert got.keys() == base.keys() and np.array_equal(got["rgb"], base["rgb"])
    assert np.array_equal(got["tokens"], [9, 9, 9]) and np.array_equal(got["expert"], base["expert"])
    b = TrajectoryCache(tmp_path / "b")
    b.append({**base, "expert": np.ones(7, np.int8)})
    b.extend_from(a, 3, drop=("nothing",))   # shifted by one record: the alias still finds its base
    assert np.array_equal(b.get(3)["expert"], base["expert"]) and np.array_equal(b.get(3)["tokens"], [9, 9, 9])
    a.truncate(2)
    assert len(a) == 2
    with pytest.raises(KeyError, match="holds 2"):
        a.append_alias(2, {})
    a.close()
    b.close()


def test_two_episode_training_lowers_the_loss(seq2seq_run):
    from agents.cache import TrajectoryCache

    cfg, m = seq2seq_run
    losses = [h["loss"] for h in m["history"]]
    assert len(losses) == 20
    assert losses[-1] < 0.7 * losses[0], losses
    # The cache holds features (fp16) and labels, never images.
    cache = TrajectoryCache(Path(cfg.run_dir) / "cache.lmdb")
    assert len(cache) == 2
    t = cache.get(0)
    cache.close()
    assert "rgb" in t and t["rgb"].dtype == np.float16 and t["rgb"].ndim == 2 and t["rgb"].shape[1] == 64
    assert t["depth_map"].shape[1:] == (16, 7, 7) and "rgb_map" not in t  # seq2seq does not attend over cells
    assert t["source"].all() and (t["executed"] == t["expert"]).all()  # teacher forcing
    assert set(np.unique(t["expert"])) <= {0, 1, 2, 3} and 0 <= t["progress"].min() <= t["progress"].max() <= 1
    ck = torch.load(cfg.out, weights_only=True)
    assert set(ck) == {"state_dict", "config", "metrics"} and ck["config"]["arch"] == "seq2seq"
    assert ck["config"]["model"]["hidden"] == 32 and ck["metrics"]["final_loss"] == losses[-1]


def test_seq2seq_copies_a_cma_runs_teacher_forcing_data_but_law_and_cma_do_not(seq2seq_run, tiny_data,
                                                                              tiny_encoders, tmp_path):
    """Seq2Seq records CMA's teacher-forcing data minus the spatial RGB cells: copying a CMA run's
    (with those dropped) gives exactly the trajectories Seq2Seq collects itself; LAW's expert
    differs and Seq2Seq data lacks what CMA attends over, so both are refused by name."""
    from agents.cache import TrajectoryCache
    from agents.trainer import train

    same = ("schedule.tf.episodes=2", "schedule.tf.epochs=1", "schedule.dagger.iterations=0",
            "schedule.collect_max_steps=30")
    cma_dir = tmp_path / "cma"
    train(train_cfg(tiny_data, tiny_encoders, cma_dir, "agent=cma", *same))
    m = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "s2s", "agent=seq2seq", *same, f"cache.tf_from={cma_dir}"))
    assert m["collect"][0]["copied_from"] == str(cma_dir)
    own = TrajectoryCache(Path(seq2seq_run[0].run_dir) / "cache.lmdb", readonly=True)
    copied, src = TrajectoryCache(tmp_path / "s2s" / "cache.lmdb"), TrajectoryCache(cma_dir / "cache.lmdb")
    assert len(copied) == 2 and "rgb_map" in src.get(0)
    for i in range(2):
        a, b = own.get(i), copied.get(i)
        assert set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)
    for c in (own, copied, src):
        c.close()
    with pytest.raises(SystemExit, match=r"differs .* in expert \('shortest_path' there, 'path_aligned' here\)"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path / "law", "agent=law", *same, f"cache.tf_from={cma_dir}"))
    with pytest.raises(SystemExit, match=r"differs .* in rgb_map \(False there, True here\)"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cma2", "agent=cma", *same,
                        f"cache.tf_from={seq2seq_run[0].run_dir}"))
    # scripts/queue_vlnce.sh's order: copy only (stop_after_epochs=0), free the source's cache, then
    # train: the same model as copying and training in one go
    from core.config import check_args
    from suite.train import TRAIN_ARGS

    queued = tmp_path / "s2s_queued"
    copy_only = train_cfg(tiny_data, tiny_encoders, queued, "agent=seq2seq", *same, f"cache.tf_from={cma_dir}",
                          "stop_after_epochs=0")
    check_args(copy_only, TRAIN_ARGS)   # what `python -m suite.train` accepts
    stopped = train(copy_only)
    assert stopped["stopped"] and not stopped.get("history")
    shutil.rmtree(cma_dir / "cache.lmdb")
    train(train_cfg(tiny_data, tiny_encoders, queued, "agent=seq2seq", *same, f"cache.tf_from={cma_dir}"))
    a = torch.load(tmp_path / "s2s" / "seq2seq_r2r_tiny.pt", weights_only=True)["state_dict"]
    b = torch.load(queued / "seq2seq_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    # a freed run re-invoked (a lane restarted) only re-checks: same checkpoint, nothing collected
    before = (cma_dir / "cma_r2r_tiny.pt").read_bytes()
    again = train(train_cfg(tiny_data, tiny_encoders, cma_dir, "agent=cma", *same))
    assert not again["stopped"] and again["stages_done"] == again["stages"]
    assert (cma_dir / "cma_r2r_tiny.pt").read_bytes() == before


class _TurnLeft(nn.Module):
    """A 'policy' that always says TURN_LEFT: it never stops or collides, so episodes stay long."""

    def encode_instruction(self, tokens):
        return {}

    def forward(self, instr, feats, prev, state=None):
        T, B = feats["rgb"].shape[:2]
        logits = torch.zeros(T, B, 4)
        logits[..., 2] = 1.0
        return logits, torch.zeros(T, B), state


def test_dagger_mixes_expert_and_policy_at_the_configured_rate(tiny_data, tiny_encoders, tmp_path):
    from agents.features import FeatureExtractor
    from agents.trainer import episode_pool, plan_stages
    from baselines.imitation import collect_episode
    from suite.env import VLNEnv, env_config

    cfg = train_cfg(tiny_data, tiny_encoders, tmp_path, "schedule.dagger.p=0.5", "schedule.dagger.iterations=2")
    stages = plan_stages(cfg.schedule)
    assert [s["beta"] for s in stages if s["kind"] == "dagger"] == [0.5, 0.25]
    beta = stages[1]["beta"]
    pool, gt, root = episode_pool(cfg, ["train"])
    env = VLNEnv(pool, root / "scenes", env_config(cfg, 0), gt=gt)
    ex = FeatureExtractor(cfg.encoders.unet, cfg.encoders.depth, rgb_map=False)
    src, executed, expert, policy = [], [], [], []
    try:
        for i, ep in enumerate(pool[:6]):
            t = collect_episode(env, ep, ex, "shortest_path", beta, np.random.default_rng([0, 1, i]), _TurnLeft(),
                                60, torch.device("cpu"))
            src.append(t["source"]); executed.append(t["executed"]); expert.append(t["expert"])
            policy.append(t["policy"])
    finally:
        env.close()
    src, executed, expert, policy = map(np.concatenate, (src, executed, expert, policy))
    assert len(src) >= 300  # the policy never stops, the expert stops only at the goal
    share = src.mean()
    assert 0.40 <= share <= 0.60, share  # binomial std at n=300 is 0.029
    assert (executed[src == 1] == expert[src == 1]).all()
    assert (executed[src == 0] == 2).all() and (policy == 2).all()


def test_killed_run_resumes_to_the_same_result(tiny_data, tiny_encoders, tmp_path):
    from agents.trainer import train

    common = ["agent=cma", "schedule.tf.episodes=2", "schedule.tf.epochs=2", "schedule.dagger.iterations=1",
              "schedule.dagger.episodes=2", "schedule.dagger.epochs=2", "schedule.dagger.p=0.5",
              "schedule.collect_max_steps=20"]
    full = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "full", *common))
    # "Killed" after the first TF epoch, then after the DAgger collection + one DAgger epoch.
    a = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common, "stop_after_epochs=1"))
    assert a["stopped"]
    b = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common, "stop_after_epochs=2"))
    assert b["stopped"]
    c = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    assert not c["stopped"] and c["trajectories"] == full["trajectories"] == 4
    assert [h["loss"] for h in c["history"]] == [h["loss"] for h in full["history"]]
    w_full = torch.load(tmp_path / "full" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_cut = torch.load(tmp_path / "cut" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert w_full.keys() == w_cut.keys()
    assert all(torch.equal(w_full[k], w_cut[k]) for k in w_full)


def test_a_run_whose_cache_was_lost_collects_it_again_and_ends_as_an_uninterrupted_one(tiny_data, tiny_encoders,
                                                                                        tmp_path):
    """Only state.pt outlives a machine: a run stopped inside its DAgger stage whose cache.lmdb
    is gone collects the teacher-forcing stage and the DAgger stage again, the latter with the
    weights that collected it (not the ones trained since), and ends with the weights of an
    uninterrupted run."""
    cut = 3
    from agents.cache import TrajectoryCache
    from agents.trainer import train

    common = ["agent=cma", "schedule.tf.episodes=2", "schedule.tf.epochs=2", "schedule.dagger.iterations=1",
              "schedule.dagger.episodes=2", "schedule.dagger.epochs=2", "schedule.dagger.p=0.5",
              "schedule.collect_max_steps=20"]
    full = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "full", *common))
    assert train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common, f"stop_after_epochs={cut}"))["stopped"]
    shutil.rmtree(tmp_path / "cut" / "cache.lmdb")
    resumed = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    assert resumed["trajectories"] == full["trajectories"] == 4
    assert [h["loss"] for h in resumed["history"]] == [h["loss"] for h in full["history"]]
    w_full = torch.load(tmp_path / "full" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_cut = torch.load(tmp_path / "cut" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_full[k], w_cut[k]) for k in w_full)
    # A finished run has nothing left to train: its freed cache is not collected again.
    shutil.rmtree(tmp_path / "cut" / "cache.lmdb")
    again = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    assert not again["stopped"] and again["stages_done"] == again["stages"]
    cache = TrajectoryCache(tmp_path / "cut" / "cache.lmdb", readonly=True)
    assert len(cache) == 0
    cache.close()


def test_a_lost_cache_copied_from_another_run_is_copied_again(tiny_data, tiny_encoders, tmp_path, monkeypatch):
    """A run whose teacher-forcing stage was copied from another run's cache copies it again
    from there (nothing is simulated) and ends with the weights of an uninterrupted run; where
    the source has lost its cache too, the run collects the same trajectories itself, and a new
    run cannot copy from it (one line)."""
    import agents.trainer as trainer

    same = ["schedule.tf.episodes=2", "schedule.tf.epochs=2", "schedule.dagger.iterations=0",
            "schedule.collect_max_steps=20"]
    cma_dir = tmp_path / "cma"
    trainer.train(train_cfg(tiny_data, tiny_encoders, cma_dir, "agent=cma", *same))
    copy = ["agent=seq2seq", *same, f"cache.tf_from={cma_dir}"]
    full = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "full", *copy))
    for cut in ("cut", "cut2"):
        assert trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / cut, *copy, "stop_after_epochs=1"))["stopped"]
        shutil.rmtree(tmp_path / cut / "cache.lmdb")

    def no_simulation(*args, **kwargs):
        raise AssertionError("the copied stage was simulated instead of copied")

    monkeypatch.setattr(trainer, "_collect_stage", no_simulation)
    resumed = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *copy))
    assert [h["loss"] for h in resumed["history"]] == [h["loss"] for h in full["history"]]
    w_full = torch.load(tmp_path / "full" / "seq2seq_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_cut = torch.load(tmp_path / "cut" / "seq2seq_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_full[k], w_cut[k]) for k in w_full)

    monkeypatch.undo()
    shutil.rmtree(cma_dir / "cache.lmdb")
    resumed = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut2", *copy))
    w_cut = torch.load(tmp_path / "cut2" / "seq2seq_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_full[k], w_cut[k]) for k in w_full)
    with pytest.raises(SystemExit, match=r"cache.tf_from=.*cma: its cache holds 0 of the 2 .*recorded"):
        trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "new", *copy))


def test_a_lost_dagger_cache_without_the_weights_that_collected_it_is_one_line(tiny_data, tiny_encoders, tmp_path):
    """A state.pt of an older trainer does not hold the DAgger stage's collecting weights."""
    from agents.trainer import train

    common = ["agent=cma", "schedule.tf.episodes=2", "schedule.tf.epochs=1", "schedule.dagger.iterations=1",
              "schedule.dagger.episodes=2", "schedule.dagger.epochs=2", "schedule.collect_max_steps=20"]
    train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common, "stop_after_epochs=2"))
    saved = torch.load(tmp_path / "state.pt", weights_only=True)
    del saved["collectors"]
    torch.save(saved, tmp_path / "state.pt")
    shutil.rmtree(tmp_path / "cache.lmdb")
    with pytest.raises(SystemExit, match=r"lost stage 1's trajectories .*does not hold the weights .*resume=false"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common))


def test_a_run_killed_inside_an_epoch_resumes_at_the_batch_it_reached(tiny_data, tiny_encoders, tmp_path, monkeypatch):
    """checkpoint_every_s=0 saves after every batch; a run killed in its third batch resumes
    there (the batches before are not trained again) and ends with the uninterrupted weights."""
    import json

    import agents.trainer as trainer
    from baselines.imitation import BaselineLearner

    common = ["agent=cma", "schedule.tf.episodes=4", "schedule.tf.epochs=2", "schedule.dagger.iterations=0",
              "schedule.collect_max_steps=20", "optim.batch_size=1", "checkpoint_every_s=0"]
    full = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "full", *common))
    real, calls = BaselineLearner.loss, []

    def dies_at(n):
        def loss(self, *args, **kwargs):
            if len(calls) == n:
                raise KeyboardInterrupt("killed")
            calls.append(1)
            return real(self, *args, **kwargs)
        return loss

    monkeypatch.setattr(BaselineLearner, "loss", dies_at(6))     # epoch 2, batch 3 of 4
    with pytest.raises(KeyboardInterrupt):
        trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    saved = json.loads((tmp_path / "cut" / "state.json").read_text())
    assert saved["epoch"] == 1 and saved["part"]["batch"] == 2
    monkeypatch.setattr(BaselineLearner, "loss", dies_at(10 ** 6))
    resumed = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    assert len(calls) == 6 + 2                                   # only the two batches left were trained
    assert [h["loss"] for h in resumed["history"]] == [h["loss"] for h in full["history"]]
    w_full = torch.load(tmp_path / "full" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_cut = torch.load(tmp_path / "cut" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_full[k], w_cut[k]) for k in w_full)

    # Killed inside epoch 2 again, then resumed with one teacher-forcing epoch (a TRAINING_ONLY
    # change) and a DAgger stage: the saved position belongs to the skipped epoch, so the DAgger
    # epoch trains every batch instead of skipping two.
    dagger_stage = ["schedule.dagger.episodes=2", "schedule.dagger.epochs=1", "schedule.dagger.p=0.5"]
    monkeypatch.setattr(BaselineLearner, "loss", dies_at(len(calls) + 6))
    with pytest.raises(KeyboardInterrupt):
        trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut2", *common, *dagger_stage))
    monkeypatch.setattr(BaselineLearner, "loss", dies_at(10 ** 6))
    before = len(calls)
    m = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut2", *common, *dagger_stage,
                                "schedule.tf.epochs=1", "schedule.dagger.iterations=1"))
    dagger = [h for h in m["history"] if h["kind"] == "dagger"]
    assert len(dagger) == 1 and len(calls) - before == dagger[0]["trajectories"]   # batch size 1: one call each


def test_teacher_forcing_simulates_each_path_once_and_caches_what_collecting_each_episode_would(
        tiny_data, tiny_encoders, tmp_path):
    from agents.cache import TrajectoryCache
    from agents.trainer import train

    common = ["agent=cma", "schedule.tf.splits=[train]", "schedule.tf.episodes=null", "schedule.tf.epochs=1",
              "schedule.dagger.iterations=0", "schedule.collect_max_steps=20"]
    runs = {share: train(train_cfg(tiny_data, tiny_encoders, tmp_path / str(share), *common,
                                   f"collect.share_paths={str(share).lower()}")) for share in (True, False)}
    rec = {share: m["collect"][0] for share, m in runs.items()}
    # r2r_tiny's train split: 6 paths x 3 instructions
    assert rec[False]["episodes"] == rec[True]["episodes"] == rec[False]["simulated"] == 18
    assert rec[True]["simulated"] == 6 and rec[True]["steps"] == rec[False]["steps"]
    caches = {share: TrajectoryCache(tmp_path / str(share) / "cache.lmdb", readonly=True) for share in runs}
    try:
        assert len(caches[True]) == len(caches[False]) == 18
        for a, b in zip(caches[True], caches[False]):
            assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
        assert caches[True].nbytes() < 0.5 * caches[False].nbytes()
    finally:
        for c in caches.values():
            c.close()
    assert [h["loss"] for h in runs[True]["history"]] == [h["loss"] for h in runs[False]["history"]]


def test_cma_sequence_forward_equals_step_by_step():
    """Training runs whole trajectories, the agent one step at a time: same numbers."""
    from baselines.cma import CMAPolicy

    torch.manual_seed(0)
    dims = {"rgb": 12, "rgb_map": 12, "depth": 10, "depth_map": 6}
    p = CMAPolicy(dims, vocab_size=50, embed_dim=8, instr_hidden=8, rgb_dim=8, depth_dim=8, prev_action_dim=4,
                  hidden=16, attn_dim=8).eval()
    T, B = 7, 2
    feats = {"rgb": torch.randn(T, B, 12), "depth": torch.randn(T, B, 10),
             "rgb_map": torch.randn(T, B, 12, 7, 7), "depth_map": torch.randn(T, B, 6, 7, 7)}
    prev = torch.randint(0, 5, (T, B))
    tokens = torch.tensor([[5, 9, 3, 0, 0], [7, 2, 8, 4, 11]])
    with torch.no_grad():
        instr = p.encode_instruction(tokens)
        seq, prog, _ = p(instr, feats, prev)
        state, steps = None, []
        for t in range(T):
            out, _, state = p(instr, {k: v[t:t + 1] for k, v in feats.items()}, prev[t:t + 1], state)
            steps.append(out)
    assert torch.allclose(seq, torch.cat(steps), atol=1e-5)
    assert prog.shape == (T, B) and prog.abs().max() <= 1


def test_cell_attention_equals_attending_over_projected_cells():
    """CellAttention's shortcut is exactly VLN-CE's attention over linearly projected cells."""
    from baselines.cma import CellAttention, attend

    torch.manual_seed(0)
    att = CellAttention(in_dim=12, query_dim=8, out_dim=6)
    with torch.no_grad():
        att.key.bias.normal_()  # a non-zero key bias must cancel in the softmax
        q, cells = torch.randn(3, 2, 8), torch.randn(3, 2, 12, 49)
        x = cells.transpose(-1, -2)  # (..., 49, 12): one row per cell
        expected = attend(q, att.key(x), att.value(x))
        assert torch.allclose(att(q, cells), expected, atol=1e-5)


def test_agents_register_load_and_run_through_evaluate(seq2seq_run, tiny_data, tmp_path):
    from suite.agents import agent_names, make_agent
    from suite.run import evaluate

    assert {"seq2seq", "cma", "law"} <= set(agent_names())
    with pytest.raises(FileNotFoundError, match="python -m suite.train agent=law"):
        make_agent("law", checkpoint=str(tmp_path / "missing.pt"))
    with pytest.raises(ValueError, match="needs a 'cma'"):
        make_agent("cma", checkpoint=str(seq2seq_run[0].out))
    from suite.train import eval_overrides

    # The command `suite.train` prints at the end must itself work.
    cfg = compose_config("run", ["dataset=r2r_tiny", f"data_dir={tiny_data}", "episodes=1", "env.max_steps=40",
                                 *eval_overrides(seq2seq_run[0])])
    assert cfg.agent_args.checkpoint == str(seq2seq_run[0].out)
    m = evaluate(cfg, tmp_path / "eval")
    assert m["num_episodes"] == 1 and 1 <= m["steps"] <= 40
    row = (tmp_path / "eval" / "episodes.jsonl").read_text().splitlines()
    assert len(row) == 1


def test_another_training_seed_is_recorded_as_its_own_variant(seq2seq_run, tiny_data, tmp_path):
    """A checkpoint trained with seed 1 evaluated as the default variant would shadow the released
    model's results: the runner refuses it by name; eval_overrides (what suite.train prints) gives
    the variant and a run folder of its own, and that evaluation is recorded as 'seed=1'."""
    from omegaconf import OmegaConf

    from suite.run import RunError, evaluate
    from suite.store import ResultsStore
    from suite.train import eval_overrides

    ck = torch.load(seq2seq_run[0].out, weights_only=True)
    ck["config"]["seed"] = 1
    torch.save(ck, tmp_path / "seed1.pt")
    train_cfg = seq2seq_run[0].copy()
    OmegaConf.set_struct(train_cfg, False)
    train_cfg.seed, train_cfg.out, train_cfg.run_dir = 1, str(tmp_path / "seed1.pt"), str(tmp_path / "run1")
    common = ["dataset=r2r_tiny", f"data_dir={tiny_data}", "episodes=1", "env.max_steps=20",
              f"results_store={tmp_path / 'r.sqlite'}"]
    plain = compose_config("run", [*common, "agent=seq2seq", "split=val_unseen",
                                   f"+agent_args.checkpoint={tmp_path / 'seed1.pt'}"])
    with pytest.raises(RunError, match=r"trained with seed 1, so its results are variant 'seed=1'"):
        evaluate(plain, tmp_path / "eval_plain")
    overrides = eval_overrides(train_cfg)
    assert "variant='seed=1'" in overrides and f"hydra.run.dir={tmp_path / 'run1'}/eval_val_unseen" in overrides
    cfg = compose_config("run", [*common, *[o for o in overrides if not o.startswith("hydra.")]])
    evaluate(cfg, tmp_path / "eval1")
    runs = ResultsStore(tmp_path / "r.sqlite").runs(dataset="r2r_tiny")
    assert list(runs["variant"]) == ["seed=1"]


def test_an_agent_refuses_an_encoder_file_other_than_the_one_it_was_trained_on(seq2seq_run, tmp_path):
    """Releasing a retrained U-Net under the old name must not silently feed old policies new features."""
    from agents.encoders import SemanticUNet, save_encoder
    from agents.features import REPO_ROOT
    from core.io import file_sha256
    from suite.agents import make_agent

    out = seq2seq_run[0].out
    pins = torch.load(out, weights_only=True)["config"]["encoders"]
    assert pins["sha256"]["unet"] == file_sha256(REPO_ROOT / pins["unet"])
    unet = Path(pins["unet"])
    copy = tmp_path / "same_unet.pt"
    copy.write_bytes(unet.read_bytes())
    make_agent("seq2seq", checkpoint=str(out), unet=str(copy))  # same bytes elsewhere: fine
    torch.manual_seed(1)
    other = save_encoder(SemanticUNet(width=8, blocks=(1, 1, 1, 1)).eval(), tmp_path / "other_unet.pt")
    with pytest.raises(ValueError, match=r"unet encoder with sha256 .*other_unet\.pt has sha256"):
        make_agent("seq2seq", checkpoint=str(out), unet=str(other))


def test_resume_may_change_training_settings_but_nothing_that_shaped_the_cache(tiny_data, tiny_encoders, tmp_path):
    from agents.trainer import train

    common = ["agent=seq2seq", "schedule.tf.episodes=2", "schedule.dagger.iterations=0", "schedule.collect_max_steps=20"]
    a = train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common, "schedule.tf.epochs=2", "stop_after_epochs=1"))
    assert a["stopped"]
    b = train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common, "schedule.tf.epochs=3", "optim.lr=1e-3"))
    assert not b["stopped"] and len(b["history"]) == 3 and b["trajectories"] == 2
    ck = torch.load(tmp_path / "seq2seq_r2r_tiny.pt", weights_only=True)
    assert ck["config"]["optim"]["lr"] == 1e-3 and ck["config"]["schedule"]["tf"]["epochs"] == 3
    with pytest.raises(SystemExit, match="different configuration"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common[:1], "schedule.tf.episodes=3",
                        *common[2:], "schedule.tf.epochs=3", "optim.lr=1e-3"))


def test_resuming_a_run_saved_by_another_network_version_names_the_state_file(tiny_data, tiny_encoders, tmp_path):
    """Same config, changed code (a renamed layer): a clear error, not a raw load_state_dict trace."""
    from agents.trainer import train

    common = ["agent=seq2seq", "schedule.tf.episodes=2", "schedule.dagger.iterations=0", "schedule.collect_max_steps=20",
              "schedule.tf.epochs=2"]
    train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common, "stop_after_epochs=1"))
    saved = torch.load(tmp_path / "state.pt", weights_only=True)
    saved["policy"] = {k.replace("action_head", "old_head"): v for k, v in saved["policy"].items()}
    torch.save(saved, tmp_path / "state.pt")
    with pytest.raises(SystemExit, match=r"state\.pt holds a 'seq2seq' network .*old_head.*resume=false"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common))


def test_an_unreadable_state_or_collection_record_is_one_line_naming_it(tiny_data, tiny_encoders, tmp_path):
    """A state.pt or collect.json cut short or replaced: one line naming the file and the way out,
    before anything is collected; the recorded cache is left as it was."""
    from agents.trainer import train

    common = ["agent=seq2seq", "schedule.tf.episodes=2", "schedule.dagger.iterations=0", "schedule.collect_max_steps=20",
              "schedule.tf.epochs=1"]
    (tmp_path / "state.pt").write_bytes(b"\x80\x02garbage")
    with pytest.raises(SystemExit, match=r"state\.pt: not a training state \(torch\.load cannot read it: "
                                         r"UnpicklingError\); start over with resume=false"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common))
    torch.save({"policy": {}}, tmp_path / "state.pt")
    with pytest.raises(SystemExit, match=r"state\.pt: not a training state \(expected state, policy and optim\)"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common))
    (tmp_path / "state.pt").unlink()
    (tmp_path / "collect.json").write_text('{"stage": 0, "sta')
    with pytest.raises(SystemExit, match=r"collect\.json: not a collection record .*delete it to collect the "
                                         r"current stage again"):
        train(train_cfg(tiny_data, tiny_encoders, tmp_path, *common))
    assert not (tmp_path / "state.pt").exists()


def test_prev_token_marks_a_forward_the_gps_says_went_nowhere():
    from baselines.imitation import BLOCKED, prev_token

    assert prev_token(1, 0.01, bump=True) == BLOCKED
    assert prev_token(1, 0.01, bump=False) == 2   # VLN-CE's inputs: no blocked token
    assert prev_token(1, 0.24, bump=True) == 2
    assert prev_token(2, 0.0, bump=True) == 3     # a turn never moves the base
    assert prev_token(0, 0.0, bump=True) == 1


class _ForwardRecorder(nn.Module):
    """A bump 'policy' that always says FORWARD (so it ends up pushing against a wall) and
    records the previous-action tokens it was given."""

    bump = True

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[int] = []

    def encode_instruction(self, tokens):
        return {}

    def forward(self, instr, feats, prev, state=None):
        self.seen.extend(int(v) for v in prev.reshape(-1))
        T, B = prev.shape
        logits = torch.zeros(T, B, 4)
        logits[..., 1] = 1.0
        return logits, torch.zeros(T, B), state


def test_a_bump_policy_is_trained_on_the_blocked_tokens_it_saw_while_acting(tiny_data, tiny_encoders, tmp_path):
    """DAgger collection feeds the acting policy BLOCKED after a FORWARD that did not move; the
    trajectory records it, and collate rebuilds exactly the tokens the policy saw."""
    from agents.features import FeatureExtractor
    from agents.trainer import episode_pool
    from baselines.imitation import BLOCKED, collate, collect_episode
    from suite.env import VLNEnv, env_config

    cfg = train_cfg(tiny_data, tiny_encoders, tmp_path)
    pool, gt, root = episode_pool(cfg, ["train"])
    env = VLNEnv(pool, root / "scenes", env_config(cfg, 0), gt=gt)
    ex = FeatureExtractor(cfg.encoders.unet, cfg.encoders.depth, rgb_map=False)
    trajs, seen = [], []
    try:
        for i, ep in enumerate(pool[:2]):
            pol = _ForwardRecorder()
            trajs.append(collect_episode(env, ep, ex, "shortest_path", 0.0, np.random.default_rng(i), pol, 80,
                                         torch.device("cpu")))
            seen.append(pol.seen)
            # the recorded flag is exactly "a FORWARD that moved < 5 cm", measured on the trajectory
            xy = np.asarray(env.trajectory)[:, :2]
            moved = np.linalg.norm(np.diff(xy, axis=0), axis=1)
            n = len(trajs[-1]["blocked"])
            assert list(trajs[-1]["blocked"]) == [0] + [int(m < 0.05) for m in moved[: n - 1]]
    finally:
        env.close()
    blocked = np.concatenate([t["blocked"] for t in trajs])
    assert blocked.sum() >= 5 and blocked[0] == 0   # always-FORWARD hits walls
    batch = collate(trajs, ["rgb", "depth"], torch.device("cpu"), bump=True)
    for b, s in enumerate(seen):
        assert batch["prev"][: len(s), b].tolist() == s
        assert BLOCKED in s
    plain = collate(trajs, ["rgb", "depth"], torch.device("cpu"))
    assert BLOCKED not in plain["prev"].tolist() and (plain["prev"] <= 4).all()
    with pytest.raises(ValueError, match="record 'blocked'"):
        collate([{k: v for k, v in trajs[0].items() if k != "blocked"}], ["rgb", "depth"], torch.device("cpu"),
                bump=True)


def test_a_bump_agent_feeds_blocked_after_a_forward_that_did_not_move(seq2seq_run):
    """The agent reads the same GPS rule from its observations as the trainer does."""
    from baselines.imitation import BLOCKED
    from suite.agents import make_agent

    agent = make_agent("seq2seq", checkpoint=str(seq2seq_run[0].out))
    agent.policy = _ForwardRecorder()
    agent.reset(type("E", (), {"instruction_text": "walk past the door", "instruction_tokens": [5, 6, 7]})())
    obs = {"rgb": np.zeros((32, 32, 3), np.uint8), "depth": np.ones((32, 32, 1), np.float32)}
    for xy in ([0.0, 0.0], [0.25, 0.0], [0.26, 0.0], [0.26, 0.0]):
        assert agent.act({**obs, "pose": np.array([*xy, 0.0], np.float32)}) == 1
    assert agent.policy.seen == [0, 2, BLOCKED, BLOCKED]


@pytest.mark.parametrize("arch", ["seq2seq", "cma"])
def test_only_a_bump_policy_reads_the_blocked_token(arch):
    from baselines.cma import CMAPolicy
    from baselines.imitation import BLOCKED, build_policy
    from baselines.seq2seq import Seq2SeqPolicy

    torch.manual_seed(0)
    dims = {"rgb": 12, "rgb_map": 12, "depth": 10, "depth_map": 6}
    sizes = {"vocab_size": 50, "embed_dim": 8, "instr_hidden": 8, "rgb_dim": 8, "depth_dim": 8, "hidden": 16}
    if arch == "cma":
        sizes.update(prev_action_dim=4, attn_dim=8)
    feats = {"rgb": torch.randn(1, 1, 12), "depth": torch.randn(1, 1, 10),
             "rgb_map": torch.randn(1, 1, 12, 7, 7), "depth_map": torch.randn(1, 1, 6, 7, 7)}
    for bump in (False, True):
        policy_cls = {"seq2seq": Seq2SeqPolicy, "cma": CMAPolicy}[arch]
        p = build_policy(policy_cls, {**sizes, "bump": bump}, dims).eval()
        with torch.no_grad():
            instr = p.encode_instruction(torch.tensor([[5, 9, 3]]))
            fwd = p(instr, feats, torch.tensor([[2]]))[0]
            if bump:
                assert not torch.allclose(fwd, p(instr, feats, torch.tensor([[BLOCKED]]))[0])
            elif arch == "seq2seq":  # VLN-CE's Seq2Seq ignores the previous action altogether
                assert torch.equal(fwd, p(instr, feats, torch.tensor([[BLOCKED]]))[0])
            else:                    # VLN-CE's CMA has no embedding row for it
                with pytest.raises(IndexError):
                    p(instr, feats, torch.tensor([[BLOCKED]]))


@pytest.mark.parametrize("kill_at", [1, 3])  # during teacher forcing (no state.pt yet) / during DAgger
def test_a_run_killed_while_collecting_keeps_the_finished_episodes(tiny_data, tiny_encoders, tmp_path, monkeypatch,
                                                                   kill_at):
    """Episodes collected before the kill are not collected again, and the resumed run ends
    with the weights of an uninterrupted one."""
    import agents.trainer as trainer
    import baselines.imitation as imitation

    # one simulation per episode: teacher forcing draws its two as one path's two instructions,
    # which collect.share_paths would simulate once
    common = ["agent=cma", "schedule.tf.episodes=2", "schedule.tf.epochs=1", "schedule.dagger.iterations=1",
              "schedule.dagger.episodes=2", "schedule.dagger.epochs=1", "schedule.dagger.p=0.5",
              "schedule.collect_max_steps=20", "collect.share_paths=false"]
    full = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "full", *common))
    real, calls = imitation.collect_episode, []

    def dies_after(n):
        def collect(*args, **kwargs):
            if len(calls) == n:
                raise KeyboardInterrupt("killed")
            calls.append(args[1].episode_id)
            return real(*args, **kwargs)
        return collect

    monkeypatch.setattr(imitation, "collect_episode", dies_after(kill_at))
    with pytest.raises(KeyboardInterrupt):
        trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    assert (tmp_path / "cut" / "collect.json").exists()
    stage, done = (1, kill_at) if kill_at < 2 else (2, kill_at - 2)   # teacher forcing collects 2 episodes
    status = _script("queue_status")
    assert f"stage {stage}/2 {'tf' if stage == 1 else 'dagger'}: collecting, {done}/2 episodes" in \
        status.describe(tmp_path / "cut")
    before = list(calls)
    monkeypatch.setattr(imitation, "collect_episode", dies_after(10 ** 6))
    resumed = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *common))
    assert len(calls) - len(before) == 4 - kill_at      # nothing collected twice
    assert not (tmp_path / "cut" / "collect.json").exists()
    assert status.describe(tmp_path / "cut").startswith("cut: finished, last epoch loss ")
    assert resumed["trajectories"] == full["trajectories"] == 4
    assert [h["loss"] for h in resumed["history"]] == [h["loss"] for h in full["history"]]
    w_full = torch.load(tmp_path / "full" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_cut = torch.load(tmp_path / "cut" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_full[k], w_cut[k]) for k in w_full)


def test_a_copy_replaces_an_interrupted_collection_and_a_changed_learning_rate_keeps_it(
        tiny_data, tiny_encoders, tmp_path, monkeypatch):
    """A run killed while collecting its teacher-forcing stage keeps the finished episodes when
    resumed with a changed training-only setting (nothing collected twice); resumed instead with
    cache.tf_from, the copy replaces them: the cache holds the source's trajectories once and
    the run ends with the weights of a run that copied them from the start."""
    import agents.trainer as trainer
    import baselines.imitation as imitation

    same = ["schedule.tf.episodes=2", "schedule.tf.epochs=1", "schedule.dagger.iterations=0",
            "schedule.collect_max_steps=20", "collect.share_paths=false"]
    src = tmp_path / "src"
    trainer.train(train_cfg(tiny_data, tiny_encoders, src, "agent=cma", *same))
    copied = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "copied", "agent=cma", *same,
                                     f"cache.tf_from={src}"))
    real, calls = imitation.collect_episode, []

    def dies_after_one(*args, **kwargs):
        if calls:
            raise KeyboardInterrupt("killed")
        calls.append(args[1].episode_id)
        return real(*args, **kwargs)

    for cut in ("lr", "copy"):
        calls.clear()
        monkeypatch.setattr(imitation, "collect_episode", dies_after_one)
        with pytest.raises(KeyboardInterrupt):
            trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / cut, "agent=cma", *same))
        assert (tmp_path / cut / "collect.json").exists()
    monkeypatch.setattr(imitation, "collect_episode", lambda *a, **k: (calls.append(a[1].episode_id), real(*a, **k))[1])
    calls.clear()
    trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "lr", "agent=cma", *same, "optim.lr=3e-3"))
    assert len(calls) == 1   # only the episode the kill cut short
    calls.clear()
    m = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path / "copy", "agent=cma", *same,
                                f"cache.tf_from={src}"))
    assert not calls and m["trajectories"] == copied["trajectories"] == 2
    assert not (tmp_path / "copy" / "collect.json").exists()
    w_a = torch.load(tmp_path / "copied" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_b = torch.load(tmp_path / "copy" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_a[k], w_b[k]) for k in w_a)


def test_a_lost_copy_of_another_seeds_whole_pool_is_drawn_in_the_sources_order(tiny_data, tiny_encoders, tmp_path):
    """Teacher forcing on the whole pool (tf.episodes null) is the same episodes under any seed, so
    a seed-1 run may copy a seed-0 run's data, in seed 0's order; when both caches are lost the
    seed-1 run simulates them again in that order and ends as the uninterrupted copy did."""
    from agents.trainer import train

    same = ["agent=cma", "schedule.tf.episodes=null", "schedule.tf.epochs=2",
            "schedule.dagger.iterations=0", "schedule.collect_max_steps=10", "optim.batch_size=4"]
    src = tmp_path / "seed0"
    train(train_cfg(tiny_data, tiny_encoders, src, *same, "seed=0"))
    copy = [*same, "seed=1", f"cache.tf_from={src}"]
    full = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "full", *copy))
    assert full["collect"][0]["drawn_with"] == 0
    assert train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *copy, "stop_after_epochs=1"))["stopped"]
    shutil.rmtree(src / "cache.lmdb")
    shutil.rmtree(tmp_path / "cut" / "cache.lmdb")
    resumed = train(train_cfg(tiny_data, tiny_encoders, tmp_path / "cut", *copy))
    assert [h["loss"] for h in resumed["history"]] == [h["loss"] for h in full["history"]]
    w_a = torch.load(tmp_path / "full" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    w_b = torch.load(tmp_path / "cut" / "cma_r2r_tiny.pt", weights_only=True)["state_dict"]
    assert all(torch.equal(w_a[k], w_b[k]) for k in w_a)


def test_an_epoch_logged_but_not_saved_is_logged_once_when_trained_again(tiny_data, tiny_encoders, tmp_path,
                                                                         monkeypatch):
    """A kill between an epoch's log.csv row and its saved state trains that epoch again on
    resume: log.csv then holds one row per epoch, as an uninterrupted run's does."""
    import agents.trainer as trainer

    same = ["agent=cma", "schedule.tf.episodes=2", "schedule.tf.epochs=2", "schedule.dagger.iterations=0",
            "schedule.collect_max_steps=10"]
    real = trainer._log_epoch

    def then_killed(*args, **kwargs):
        real(*args, **kwargs)
        if args[5] == 1:   # the first epoch's row written, its state not yet saved
            raise KeyboardInterrupt("killed")

    monkeypatch.setattr(trainer, "_log_epoch", then_killed)
    with pytest.raises(KeyboardInterrupt):
        trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path, *same))
    monkeypatch.undo()
    m = trainer.train(train_cfg(tiny_data, tiny_encoders, tmp_path, *same))
    rows = (tmp_path / "log.csv").read_text().splitlines()
    assert len(rows) == 1 + len(m["history"]) == 3 and [r.split(",")[4] for r in rows[1:]] == ["1", "2"]


def test_eval_tf_episodes_replays_the_episodes_a_run_was_taught(tiny_data, tiny_encoders, tmp_path):
    """A policy fitted to its two teacher-forcing trajectories follows them closed loop: the
    script picks exactly the taught episodes, and features, controller and policy agree."""
    from agents.trainer import train

    over = ["agent=cma", "schedule.tf.episodes=2", "schedule.tf.epochs=200", "schedule.dagger.iterations=0",
            "schedule.collect_max_steps=200", "optim.lr=1e-2", "model.cma.hidden=64"]
    cfg = train_cfg(tiny_data, tiny_encoders, tmp_path, *over)
    m = train(cfg)
    assert m["history"][-1]["accuracy"] == 1.0
    mod = _script("eval_tf_episodes")
    means, rows = mod.main(["dataset=r2r_tiny", f"data_dir={tiny_data}", f"encoders.unet={tiny_encoders[0]}",
                            f"encoders.depth={tiny_encoders[1]}", *TINY_MODEL, *over, "n=2", f"checkpoint={cfg.out}"])
    from agents.cache import TrajectoryCache

    cache = TrajectoryCache(Path(cfg.run_dir) / "cache.lmdb", readonly=True)
    taught = [len(cache.get(i)["expert"]) for i in range(len(cache))]
    cache.close()
    assert means["SR"] == 1.0, means
    assert [r["steps"] for r in rows] == taught   # the expert's own episodes, step for step


def test_a_checkpoint_reads_instructions_with_the_vocabulary_it_was_trained_on(seq2seq_run, tiny_data):
    """Ids index a dataset's sorted train word list, so another dataset gives the same word another
    id: the agent re-tokenises the text with the checkpoint's own list instead of trusting the ids."""
    import dataclasses

    from suite.agents import make_agent
    from suite.episodes import Vocab, instruction_tokens, load
    from suite.instructions import tokenize

    cfg, _ = seq2seq_run
    episodes, vocab = load(Path(tiny_data) / "datasets" / "r2r_tiny" / "train.json.gz")
    agent = make_agent("seq2seq", checkpoint=str(cfg.out))
    assert agent.config["vocab"] == vocab.words
    # On its own dataset the re-tokenised ids are exactly the episode's.
    for ep in episodes:
        assert (instruction_tokens(ep, agent.vocab) == np.asarray(ep.instruction_tokens)).all()
    # A dataset with one more train word ("aardvark" sorts first) shifts every id by one; the
    # agent still sees its own ids, and the policy's instruction encoding is unchanged.
    ep = episodes[0]
    grown = Vocab(["<PAD>", "<UNK>", "aardvark", *vocab.words[2:]])
    shifted = dataclasses.replace(ep, instruction_tokens=grown.encode(tokenize(ep.instruction_text)))
    assert list(shifted.instruction_tokens) != list(ep.instruction_tokens)
    agent.reset(ep)
    mine = {k: v.clone() for k, v in agent._instr.items()}
    agent.reset(shifted)
    assert all(torch.equal(mine[k], agent._instr[k]) for k in mine)
    # Without a recorded list (checkpoints trained before it was recorded) the ids are used as given.
    assert (instruction_tokens(shifted, None) == np.asarray(shifted.instruction_tokens)).all()


def test_a_second_trainer_on_the_same_run_dir_is_refused(tiny_data, tiny_encoders, tmp_path):
    import fcntl

    from agents.trainer import train

    run = tmp_path / "busy"
    run.mkdir()
    with open(run / "train.lock", "w") as held:
        held.write("pid 12345\n")
        held.flush()
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(SystemExit, match=r"run_dir=.*busy is being trained by pid 12345"):
            train(train_cfg(tiny_data, tiny_encoders, run, "agent=cma", "schedule.tf.episodes=1",
                            "schedule.dagger.iterations=0", "schedule.collect_max_steps=10"))
