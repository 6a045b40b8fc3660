"""WS-MGMap: projection on a real rendered scene, localisation ground truth, losses, training, agent."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from core.config import compose_config

# A floor, a wall whose face is the plane x = 3.0 m, and a red patch on it (y 0.5..1.1 m).
WALL_XML = """
<mujoco>
  <visual><global fovy="90" offwidth="224" offheight="224"/><map znear="0.01" zfar="50"/></visual>
  <statistic extent="1"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" castshadow="false"/>
    <geom type="plane" size="10 10 0.1" rgba="0.5 0.5 0.5 1"/>
    <geom type="box" pos="3.1 0 1.25" size="0.1 3 1.25" rgba="0.9 0.9 0.9 1"/>
    <geom type="box" pos="2.995 0.8 1.1" size="0.005 0.3 0.3" rgba="1 0 0 1"/>
  </worldbody>
</mujoco>
"""
PATCH_Y = (0.5, 1.1)
PATCH_X = 2.99


@pytest.fixture(scope="module")
def wall_scene():
    from scenes.render import FrameRenderer

    model = mujoco.MjModel.from_xml_string(WALL_XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    r = FrameRenderer(model, 224, 224)
    yield r, data
    r.close()


def _frame(scene, pose):
    """RGB-D seen by the robot's camera (1.25 m high, 0.03 m ahead of the base) at pose (x, y, yaw)."""
    r, data = scene
    x, y, yaw = pose
    r.look(x + 0.03 * math.cos(yaw), y + 0.03 * math.sin(yaw), 1.25, yaw)
    rgb, depth = r.rgbd(data)
    r_, g_ = rgb[..., 0].astype(int), rgb[..., 1].astype(int)
    red = ((r_ > 90) & (r_ > 3 * g_)).astype(np.float32)
    return torch.from_numpy(red)[None, None], torch.from_numpy(depth)[None]


def _ego_expected(pose, size=100, cell=0.12):
    """Egocentric (row, col) of the patch centre (where on the wall the camera can see it)."""
    x, y, yaw = pose
    X, Y = PATCH_X, sum(PATCH_Y) / 2
    c, s = math.cos(yaw), math.sin(yaw)
    f, left = c * (X - x) + s * (Y - y), -s * (X - x) + c * (Y - y)
    return size / 2 - 0.5 - f / cell, size / 2 - 0.5 - left / cell


def test_painted_wall_feature_lands_on_the_right_cells_after_turning_and_moving(wall_scene):
    from agents.mapping import FeatureMapper

    m = FeatureMapper(1)
    poses = [(0.0, 0.0, 0.0), (1.0, -0.5, math.radians(30)), (0.6, 1.4, math.radians(-20))]
    global_cells = []
    for pose in poses:
        feat, depth = _frame(wall_scene, pose)
        assert feat.sum() > 50  # the patch is in view
        p = torch.tensor([pose], dtype=torch.float32)
        m.update(feat, depth, p)
        g = m.global_map()[0, 0]
        rows, cols = torch.nonzero(g > 0, as_tuple=True)  # rows index y, cols index x
        # World placement: the patch face x = 2.99 m is cell 24 (2.88 .. 3.00 m); y 0.5 .. 1.1 m is
        # cells 4 .. 9 (+ 120 for the centred origin). Fusing new frames never moves it.
        assert set((cols - 120).tolist()) <= {24, 25}
        assert (rows - 120).min() >= 3 and (rows - 120).max() <= 9
        global_cells.append(set(zip(rows.tolist(), cols.tolist())))
        # Egocentric placement at this pose: the centroid is where the geometry says (within 1 cell).
        ego = m.egocentric(p)[0, 0]
        er, ec = torch.nonzero(ego > 0, as_tuple=True)
        want_r, want_c = _ego_expected(pose)
        assert abs(er.float().mean() - want_r) < 1.0 and abs(ec.float().mean() - want_c) < 1.0, (pose, want_r, want_c)
        assert m.observed(p)[0].sum() > ego.gt(0).sum()  # floor and wall cells are observed too
    assert global_cells[0] <= global_cells[-1]  # max fusion keeps what was seen


def test_projection_is_batched_and_matches_one_by_one(wall_scene):
    from agents.mapping import FeatureMapper

    poses = [(0.0, 0.0, 0.0), (1.0, -0.5, math.radians(30))]
    frames = [_frame(wall_scene, p) for p in poses]
    batched = FeatureMapper(1, batch=2)
    batched.update(torch.cat([f for f, _ in frames]), torch.cat([d for _, d in frames]), torch.tensor(poses))
    for i, (f, d) in enumerate(frames):
        single = FeatureMapper(1)
        single.update(f, d, torch.tensor([poses[i]]))
        assert torch.equal(single.global_map()[0], batched.global_map()[i])


def test_soft_and_hard_ground_truth_match_hand_computed_cases():
    from agents.wsmgmap_model import hard_target, soft_target

    d = torch.tensor([0.0, 1.0, 2.0, 4.0])
    # P' = (dmax - d) / (dmax - dmin) = [1, 0.75, 0.5, 0]; P = softmax(P').
    p_prime = torch.tensor([1.0, 0.75, 0.5, 0.0])
    assert torch.allclose(soft_target(d), torch.softmax(p_prime, 0))
    e = torch.exp(p_prime / 0.07)
    assert torch.allclose(soft_target(d, tau=0.07), e / e.sum())
    assert torch.allclose(soft_target(torch.full((5,), 3.0)), torch.full((5,), 0.2))  # all equally far: uniform
    assert torch.allclose(hard_target(d, threshold=1.0), torch.tensor([0.5, 0.5, 0.0, 0.0]))
    assert torch.allclose(hard_target(torch.tensor([2.0, 3.0, 2.0]), threshold=1.0), torch.tensor([0.5, 0.0, 0.5]))
    assert torch.allclose(soft_target(d).sum(), torch.tensor(1.0))


def test_kl_loss_is_zero_for_identical_distributions_and_positive_otherwise():
    from agents.wsmgmap_model import kl_loss

    p = torch.softmax(torch.randn(3, 625), -1)
    assert torch.allclose(kl_loss(p, torch.log(p)), torch.zeros(3), atol=1e-6)
    hard = torch.zeros(625)
    hard[:10] = 0.1  # zeros in P contribute nothing (0 log 0 = 0)
    assert float(kl_loss(hard, torch.log(hard.clamp_min(1e-30)))) == pytest.approx(0.0, abs=1e-6)
    q = torch.softmax(torch.randn(3, 625), -1)
    assert (kl_loss(p, torch.log(q)) > 0).all()


def _net(**kw):
    from agents.wsmgmap_model import WSMGMapNet

    torch.manual_seed(0)
    args = dict(fine_channels=8, stem=[[8, 1, 1, 0], [8, 4, 2, 1], [8, 3, 2, 1]], map_channels=8,
                branch_channels=8, hallucination_width=8, map_vector=16, vocab_size=50, embed_dim=8,
                instr_hidden=8, rgb_dim=8, depth_dim=8, hidden=16, loc_dim=8)
    args.update(kw)
    return WSMGMapNet({"rgb": 12, "depth": 10}, **args).eval()


@pytest.mark.parametrize("options", [{}, {"map": "fine"}, {"map": "semantic"}, {"map": "none", "aux": "none"},
                                     {"hallucination": False}])
def test_sequence_forward_equals_step_by_step_for_every_map_variant(options):
    net = _net(**options)
    T, B = 4, 2
    feats = {"fine": torch.rand(T, B, 8, 100, 100), "rgb": torch.randn(T, B, 12), "depth": torch.randn(T, B, 10),
             "sem_obs": torch.randint(0, 27, (T, B, 100, 100), dtype=torch.uint8)}
    tokens = torch.tensor([[5, 9, 3, 0], [7, 2, 8, 4]])
    with torch.no_grad():
        instr = net.encode_instruction(tokens)
        seq, _ = net(instr, feats)
        state, wps = None, []
        for t in range(T):
            out, state = net(instr, {k: v[t:t + 1] for k, v in feats.items()}, state)
            wps.append(out["waypoint"])
    assert torch.allclose(seq["waypoint"], torch.cat(wps), atol=1e-5)
    assert seq["progress"].shape == (T, B) and seq["progress"].abs().max() <= 1
    assert ("loc_logits" in seq) == (net.map_kind != "none")
    assert ("semantic_logits" in seq) == net.predicts_semantic
    if net.predicts_semantic:
        assert seq["semantic_logits"].shape == (T, B, 27, 50, 50)


@pytest.mark.parametrize("options", [{}, {"map": "fine"}, {"hallucination": False}])
def test_a_packed_batch_gives_the_padded_batchs_outputs_on_every_real_row(options):
    """collate packs the per-row maps over the real rows; forward(mask=...) must return, on
    those rows, what the padded forward does (eval mode: BatchNorm uses its running statistics)."""
    from agents.wsmgmap import collate

    torch.manual_seed(0)
    net = _net(**options).eval()
    rng = np.random.default_rng(0)
    lens = [3, 5, 2]
    trajs = [{"fine": rng.random((n, 8, 100, 100)).astype(np.float16), "rgb": rng.random((n, 12), np.float32),
              "depth": rng.random((n, 10), np.float32), "sem_obs": rng.integers(0, 27, (n, 100, 100)).astype(np.uint8),
              "waypoint": rng.random((n, 2), np.float32), "progress": rng.random(n).astype(np.float32),
              "sem_gt": rng.integers(0, 27, (n, 100, 100)).astype(np.uint8),
              "path_dist": rng.random((n, 100, 100)).astype(np.float16),
              "tokens": rng.integers(2, 40, 12).astype(np.int16)} for n in lens]
    batch = collate(trajs, torch.device("cpu"))
    m = batch["mask"]
    assert batch["fine"].shape[0] == sum(lens) and m.shape == (5, 3) and int(m.sum()) == sum(lens)
    padded = {}
    for k in ("fine", "sem_obs"):
        v = batch[k]
        full = v.new_zeros(m.numel(), *v.shape[1:])
        full[m.reshape(-1)] = v
        padded[k] = full.view(*m.shape, *v.shape[1:])
    feats = {k: batch[k] for k in ("rgb", "depth")}
    instr = net.encode_instruction(batch["tokens"])
    with torch.no_grad():
        packed_out, _ = net(instr, {**feats, "fine": batch["fine"], "sem_obs": batch["sem_obs"]}, mask=m)
        padded_out, _ = net(instr, {**feats, **padded})
    for k in ("waypoint", "progress", "loc_logits"):
        if k in padded_out:
            assert torch.allclose(packed_out[k][m], padded_out[k][m], atol=1e-5), k
    if "semantic_logits" in padded_out:
        assert torch.allclose(packed_out["semantic_logits"], padded_out["semantic_logits"][m], atol=1e-5)
    # The rows are packed t-major: row 1 is trajectory 1's first decision.
    assert torch.equal(batch["fine"][1], torch.from_numpy(trajs[1]["fine"][0]).float())


def test_the_collated_channels_last_map_trains_to_the_channels_first_weights():
    """collate hands the map stack its fine map channels-last (one copy, no layout change inside
    the convolutions); three Adam steps end with the weights a channels-first input gives."""
    from agents.wsmgmap import collate
    from agents.wsmgmap_model import wsmgmap_loss

    rng = np.random.default_rng(1)
    trajs = [{"fine": rng.random((n, 8, 100, 100)).astype(np.float16), "rgb": rng.random((n, 12), np.float32),
              "depth": rng.random((n, 10), np.float32), "waypoint": rng.random((n, 2), np.float32),
              "progress": rng.random(n).astype(np.float32),
              "sem_gt": rng.integers(0, 27, (n, 100, 100)).astype(np.uint8),
              "path_dist": rng.random((n, 100, 100)).astype(np.float16),
              "tokens": rng.integers(2, 40, 12).astype(np.int16)} for n in (4, 2)]
    weights = dict(compose_config("train", ["agent=wsmgmap"]).wsmgmap.loss)
    batch = collate(trajs, torch.device("cpu"))
    assert batch["fine"].dtype == torch.float32 and batch["fine"].is_contiguous(memory_format=torch.channels_last)

    def trained(fine: torch.Tensor) -> dict[str, torch.Tensor]:
        net = _net(map="multi", aux="soft", hallucination=True).train()
        opt = torch.optim.Adam(net.parameters(), lr=1e-3)
        for _ in range(3):
            loss, _ = wsmgmap_loss(net, net.encode_instruction(batch["tokens"]), {**batch, "fine": fine}, weights)
            opt.zero_grad()
            loss.backward()
            opt.step()
        return net.state_dict()

    a, b = trained(batch["fine"]), trained(batch["fine"].contiguous())
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_bad_options_name_the_key_and_the_choices():
    from agents.wsmgmap_model import WSMGMapNet

    with pytest.raises(ValueError, match="wsmgmap.map must be one of none, fine, semantic, multi"):
        WSMGMapNet({"rgb": 4, "depth": 4}, map="both")
    with pytest.raises(ValueError, match="wsmgmap.aux must be one of none, hard, soft"):
        WSMGMapNet({"rgb": 4, "depth": 4}, aux="kl")
    # no map, no localisation: aux does not apply (and is not part of the variant's name)
    assert WSMGMapNet({"rgb": 4, "depth": 4}, map="none", aux="soft").aux == "none"


def test_variant_names_and_checkpoint_paths_follow_the_overrides():
    from agents.wsmgmap import checkpoint_path, variant_name

    assert variant_name({}) == "default"
    assert variant_name({"map": "fine"}) == "map=fine"
    assert variant_name({"map": "none", "aux": "soft"}) == variant_name({"map": "none", "aux": "none"}) == "map=none"
    assert variant_name({"hallucination": False, "aux": "hard"}) == "aux=hard,hallucination=false"
    assert checkpoint_path({"map": "fine"}).name == "wsmgmap_map-fine_r2r_mini.pt"
    assert checkpoint_path({}).name == "wsmgmap_r2r_mini.pt"
    cfg = compose_config("train", ["agent=wsmgmap", "wsmgmap.dagger=false"])
    assert cfg.run_dir.endswith("wsmgmap_dagger-false_mini")
    run = compose_config("run", ["agent=wsmgmap", "wsmgmap.feature_layer=first"])
    assert run.variant == "feature_layer=first"
    assert compose_config("run", ["agent=cma"]).variant == "default"


# -- a real (tiny) training run and evaluation ---------------------------------------------------

@pytest.fixture(scope="module")
def ws_run(tmp_path_factory, tiny_dataset):
    from agents.encoders import DepthEncoder, SemanticUNet, save_encoder
    from agents.trainer import train

    data = tiny_dataset
    enc = tmp_path_factory.mktemp("ws_enc")
    torch.manual_seed(0)
    unet = save_encoder(SemanticUNet(width=8, blocks=(1, 1, 1, 1)).eval(), enc / "unet.pt")
    depth = save_encoder(DepthEncoder(width=4, out_dim=16).eval(), enc / "depth.pt")
    run = tmp_path_factory.mktemp("ws_run")
    torch.set_num_threads(1)
    cfg = compose_config("train", [
        "agent=wsmgmap", "dataset=r2r_tiny", f"data_dir={data}", f"encoders.unet={unet}", f"encoders.depth={depth}",
        f"run_dir={run}", "progress=false", "tensorboard=false", "schedule=wsmgmap_mini", "schedule.tf.episodes=2",
        "schedule.tf.epochs=25", "schedule.dagger.iterations=1", "schedule.dagger.episodes=1",
        "schedule.dagger.epochs=1", "schedule.collect_max_steps=60", "optim.lr=3e-3", "wsmgmap.loss.tau=0.07",
        "model.wsmgmap.hidden=32", "model.wsmgmap.map_channels=16", "model.wsmgmap.branch_channels=8",
        "model.wsmgmap.hallucination_width=8", "model.wsmgmap.map_vector=16", "model.wsmgmap.vocab_size=300",
        "model.wsmgmap.embed_dim=8", "model.wsmgmap.instr_hidden=8", "model.wsmgmap.rgb_dim=8",
        "model.wsmgmap.depth_dim=8", "model.wsmgmap.loc_dim=8"])
    return cfg, train(cfg), data


def test_short_training_run_lowers_every_loss_term(ws_run):
    cfg, m, _ = ws_run
    tf = [h for h in m["history"] if h["kind"] == "tf"]
    assert len(tf) == 25
    for term in ("l_s", "l_o", "l_p", "l_w", "loss"):
        first, last = tf[0][term], tf[-1][term]
        assert last < first, (term, first, last)
    # The DAgger stage mixed expert and policy waypoints (0.5 ** 1) and the cache holds maps, not images.
    from agents.cache import TrajectoryCache

    cache = TrajectoryCache(Path(cfg.run_dir) / "cache.lmdb")
    t0, t2 = cache.get(0), cache.get(2)
    cache.close()
    assert t0["fine"].shape[1:] == (64, 100, 100) and t0["fine"].dtype == np.float16
    assert t0["sem_gt"].dtype == np.uint8 and t0["waypoint"].shape[1] == 2 and t0["source"].all()
    assert "rgb" in t0 and "depth" in t0 and "image" not in t0
    assert np.abs(t0["waypoint"].astype(np.float32)).max() <= 3.0 + 1e-2  # inside the 3 m circle
    assert len(t2["source"]) >= 1
    ck = torch.load(cfg.out, weights_only=True)
    assert ck["config"]["arch"] == "wsmgmap" and ck["config"]["variant"] == "default"


def test_agent_evaluates_from_its_checkpoint_and_reports_localisation(ws_run, tmp_path):
    from suite.run import evaluate

    cfg, _, data = ws_run
    run = compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", "agent=wsmgmap", "split=val_unseen",
                                 "episodes=1", "env.max_steps=45", f"+agent_args.checkpoint={cfg.out}",
                                 f"results_store={tmp_path / 'r.sqlite'}"])
    m = evaluate(run, tmp_path / "eval")
    assert m["num_episodes"] == 1 and 1 <= m["steps"] <= 45
    import json

    row = json.loads((tmp_path / "eval" / "episodes.jsonl").read_text().splitlines()[0])
    assert 0.0 <= row["loc_iou"] <= 1.0 and 0.0 <= row["waypoint_in_path"] <= 1.0
    assert -1.0 <= row["progress_error"] <= 1.0
    # The first 24 actions are the look-around (LEFT).
    assert row["steps"] >= 24


def test_a_premature_stop_is_scored_by_the_true_progress_where_it_stopped(ws_run, tmp_path):
    """With a stop threshold below any prediction the agent stops at its first decision, after
    turning in place: the true progress there is the start's, 0, and the signed error is the
    prediction itself."""
    import json

    from suite.run import evaluate

    cfg, _, data = ws_run
    ck = torch.load(cfg.out, weights_only=True)
    ck["config"]["control"]["stop_progress"] = -1.0
    torch.save(ck, tmp_path / "eager.pt")
    run = compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", "agent=wsmgmap", "split=val_unseen",
                                 "episodes=1", "env.max_steps=45", f"+agent_args.checkpoint={tmp_path / 'eager.pt'}",
                                 f"results_store={tmp_path / 'r.sqlite'}"])
    m = evaluate(run, tmp_path / "eval")
    row = json.loads((tmp_path / "eval" / "episodes.jsonl").read_text().splitlines()[0])
    assert row["steps"] == 25 and row["progress_at_stop"] == pytest.approx(0.0, abs=0.02)
    assert m["progress_at_stop"] == row["progress_at_stop"] and -1.0 <= row["progress_error"] <= 1.0


def test_missing_variant_checkpoint_is_one_clear_error(tmp_path):
    from suite.run import RunError, evaluate

    run = compose_config("run", ["agent=wsmgmap", "wsmgmap.map=semantic", "wsmgmap.aux=hard",
                                 f"results_store={tmp_path / 'r.sqlite'}"])
    with pytest.raises(RunError, match=r"variant map=semantic,aux=hard.*suite.train agent=wsmgmap wsmgmap.map=semantic "
                                       r"wsmgmap.aux=hard"):
        evaluate(run, tmp_path / "eval")


def _variant_of(cfg, run_dir: Path, **changes):
    """The ws_run config as another variant: teacher forcing only, one epoch, its own run dir."""
    from omegaconf import OmegaConf

    c = cfg.copy()
    OmegaConf.set_struct(c, False)
    c.run_dir = str(run_dir)
    c.out = str(run_dir / "ck.pt")
    c.schedule.tf.epochs = 1
    c.wsmgmap.dagger = False
    for k, v in changes.items():
        OmegaConf.update(c, k, v)
    return c


def test_variants_reuse_teacher_forcing_data_only_when_it_records_what_they_need(ws_run, tmp_path):
    """cache.tf_from: map / aux variants copy the released run's teacher-forcing trajectories
    byte for byte; a variant needing another feature layer is refused by name, and a
    record_all run's data serves the feature_layer / hallucination variants."""
    from agents.cache import TrajectoryCache
    from agents.trainer import train
    from agents.wsmgmap import collate

    cfg, _, _ = ws_run
    src = Path(cfg.run_dir)
    aux = _variant_of(cfg, tmp_path / "aux", **{"wsmgmap.aux": "none", "cache.tf_from": str(src)})
    m = train(aux)
    assert m["collect"][0]["copied_from"] == str(src) and len(m["history"]) == 1
    a, b = TrajectoryCache(src / "cache.lmdb"), TrajectoryCache(tmp_path / "aux" / "cache.lmdb")
    assert len(b) == 2 and all((v := a.env.begin().get(k)) is not None and v == b.env.begin().get(k)
                            for k in (b"%09d" % 0, b"%09d" % 1))
    a.close(), b.close()

    first = _variant_of(cfg, tmp_path / "first", **{"wsmgmap.feature_layer": "first", "cache.tf_from": str(src)})
    with pytest.raises(SystemExit, match=r"cache.tf_from=.*differs .* in layers \(\['last'\] there, \['first'\] here\)"):
        train(first)

    every = _variant_of(cfg, tmp_path / "all", **{"wsmgmap.feature_layer": "first", "wsmgmap.record_all": True})
    train(every)
    t = TrajectoryCache(tmp_path / "all" / "cache.lmdb").get(0)
    assert t["fine"].shape[1] == 8 and t["fine_last"].shape[1] == 64 and t["fine_classification"].shape[1] == 27
    assert t["sem_obs"].dtype == np.uint8
    assert collate([t], torch.device("cpu"), "classification")["fine"].shape[1] == 27
    assert collate([t], torch.device("cpu"), "first")["fine"].shape[1] == 8
    cls = _variant_of(cfg, tmp_path / "cls", **{"wsmgmap.feature_layer": "classification",
                                                "wsmgmap.hallucination": False, "cache.tf_from": str(tmp_path / "all")})
    m = train(cls)
    assert m["collect"][0]["copied_from"] == str(tmp_path / "all") and np.isfinite(m["final_loss"])


def test_a_dagger_runs_teacher_forcing_model_is_the_no_dagger_variant_byte_for_byte(ws_run, tmp_path):
    """The full run also releases its model as it stood after teacher forcing (tf_only_out), as
    variant dagger=false: the same weights, config and history as training that variant itself."""
    from agents.trainer import train

    cfg, _, _ = ws_run
    twin = torch.load(cfg.tf_only_out, weights_only=True)
    own_cfg = _variant_of(cfg, tmp_path / "tf", **{"schedule.tf.epochs": 25, "cache.tf_from": str(cfg.run_dir)})
    train(own_cfg)
    own = torch.load(own_cfg.out, weights_only=True)
    assert not Path(own_cfg.tf_only_out).exists()   # a run without DAgger has no twin to write
    assert twin["config"] == own["config"] and twin["config"]["variant"] == "dagger=false"
    assert twin["state_dict"].keys() == own["state_dict"].keys()
    assert all(torch.equal(twin["state_dict"][k], own["state_dict"][k]) for k in own["state_dict"])
    assert twin["metrics"]["stages"] == twin["metrics"]["stages_done"] == 1
    timing = ("steps_per_s", "train_steps_per_s", "wall_s")
    assert [{k: v for k, v in h.items() if k not in timing} for h in twin["metrics"]["history"]] == \
        [{k: v for k, v in h.items() if k not in timing} for h in own["metrics"]["history"]]


def test_simulator_segmentation_diagnostic_trains_evaluates_and_is_never_ranked(ws_run, tmp_path):
    """perception=gt_segmentation: the fine map holds the one-hot simulator classes (27 binary
    channels, only classes the frames showed), its teacher-forcing data is not the U-Net run's,
    and the agent is privileged: the runner binds it and the tables never rank it."""
    from agents.cache import TrajectoryCache
    from agents.trainer import train
    from leaderboard.tables import Entry, agent_label
    from suite.run import RunError, evaluate

    cfg, _, data = ws_run
    reuse = _variant_of(cfg, tmp_path / "refused", **{"wsmgmap.perception": "gt_segmentation",
                                                       "cache.tf_from": str(cfg.run_dir)})
    with pytest.raises(SystemExit, match=r"differs .* in perception \('unet' there, 'gt_segmentation' here\)"):
        train(reuse)
    gt = _variant_of(cfg, tmp_path / "gt", **{"wsmgmap.perception": "gt_segmentation"})
    m = train(gt)
    assert np.isfinite(m["final_loss"])
    fine = TrajectoryCache(tmp_path / "gt" / "cache.lmdb").get(0)["fine"]
    assert fine.shape[1:] == (27, 100, 100) and set(np.unique(fine)) == {0.0, 1.0}  # unobserved cells are 0
    ck = torch.load(gt.out, weights_only=True)
    assert ck["config"]["variant"] == "dagger=false,perception=gt_segmentation" and ck["config"]["dims"]["fine"] == 27

    # The map holds exactly the labels of the frame it was built from.
    from agents.wsmgmap import Perception
    from agents.trainer import episode_pool
    from suite.env import VLNEnv, env_config

    pool, _, root = episode_pool(cfg, ["train"])
    env = VLNEnv(pool[:1], root / "scenes", env_config(cfg))
    try:
        obs = env.reset().observation
        p = Perception(cfg.encoders.unet, cfg.encoders.depth, perception="gt_segmentation")
        with pytest.raises(RuntimeError, match="bind"):
            p.observe_map(obs)
        p.bind(env.segmentation)
        p.observe_map(obs)
        labels = set(np.unique(env.segmentation()).tolist())
        mapped = set(np.flatnonzero((p.mapper.global_map()[0] == 1).flatten(1).any(1).numpy()).tolist())
    finally:
        env.close()
    assert len(mapped) >= 2 and mapped <= labels, (mapped, labels)

    run = compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", "agent=wsmgmap", "split=val_unseen",
                                 "episodes=1", "env.max_steps=30", "wsmgmap.perception=gt_segmentation",
                                 f"+agent_args.checkpoint={gt.out}", f"results_store={tmp_path / 'r.sqlite'}"])
    with pytest.raises(RunError, match=r"variant: the checkpoint is WS-MGMap variant 'dagger=false,perception="
                                       r"gt_segmentation' .*\(wsmgmap.dagger=false wsmgmap.perception=gt_segmentation\)"):
        evaluate(run, tmp_path / "eval")
    run = compose_config("run", ["dataset=r2r_tiny", f"data_dir={data}", "agent=wsmgmap", "split=val_unseen",
                                 "episodes=1", "env.max_steps=30", "wsmgmap.perception=gt_segmentation",
                                 "wsmgmap.dagger=false", f"+agent_args.checkpoint={gt.out}",
                                 f"results_store={tmp_path / 'r.sqlite'}"])
    assert evaluate(run, tmp_path / "eval")["num_episodes"] == 1
    e = Entry("wsmgmap", "perception=gt_segmentation", agent_label("wsmgmap", "perception=gt_segmentation"))
    assert e.privileged and "privileged" in e.label and not Entry("wsmgmap", "map=fine", "x").privileged


@pytest.mark.parametrize("schedule", ["wsmgmap_mini", "wsmgmap_cma_episodes", "wsmgmap_vlnce_cpu", "wsmgmap_paper"])
def test_wsmgmap_dagger_follows_its_schedules_expert_probability(schedule):
    """The DAgger base is the schedule's dagger.p (0.5 ** n in every wsmgmap_* schedule, the
    paper's), one definition; wsmgmap.dagger=false keeps teacher forcing only."""
    from agents.trainer import plan_stages
    from agents.wsmgmap import WSMGMapLearner

    cfg = compose_config("train", ["agent=wsmgmap", f"schedule={schedule}"])
    stages = plan_stages(cfg.schedule, **WSMGMapLearner.stage_options(cfg))
    n = int(cfg.schedule.dagger.iterations)
    assert [s["beta"] for s in stages] == [1.0] + [0.5 ** i for i in range(1, n + 1)] and n >= 1
    off = compose_config("train", ["agent=wsmgmap", f"schedule={schedule}", "wsmgmap.dagger=false"])
    assert [s["kind"] for s in plan_stages(off.schedule, **WSMGMapLearner.stage_options(off))] == ["tf"]
    half = compose_config("train", ["agent=wsmgmap", f"schedule={schedule}", "schedule.dagger.p=0.25"])
    assert plan_stages(half.schedule, **WSMGMapLearner.stage_options(half))[1]["beta"] == 0.25
