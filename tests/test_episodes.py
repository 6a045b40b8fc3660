"""Episode files: our VLN-CE format round trip, genuine habitat files, errors; graphs and paths."""

import gzip
import json
import math

import numpy as np
import pytest

from scenes.navgrid import NavGrid
from suite.episodes import (Episode, EpisodeFileError, Vocab, load, path_length, sample_paths, sample_walks, save,
                            viewpoint_graph, write_json_gz)


def _episode(i=1):
    return Episode(str(i), 7, "house_0001", [1.0, 2.0, 0.0], 0.5, [4.0, 6.0, 0.0], 3.0, 5.5, "walk into the kitchen .",
                   [2, 3, 4], [[1.0, 2.0, 0.0], [4.0, 6.0, 0.0]], info={"attribute_needed": True, "landmarks": [3]})


def test_round_trip_and_deterministic_bytes(tmp_path):
    vocab = Vocab.build([["walk", "into", "the", "kitchen", "."]])
    eps = [_episode(1), _episode(2)]
    save(tmp_path / "a.json.gz", eps, vocab)
    save(tmp_path / "b.json.gz", eps, vocab)
    assert (tmp_path / "a.json.gz").read_bytes() == (tmp_path / "b.json.gz").read_bytes()
    got, v = load(tmp_path / "a.json.gz")
    assert v.words == vocab.words
    assert got[0].start_yaw == pytest.approx(0.5)
    assert got[0].goal == [4.0, 6.0, 0.0] and got[0].info["attribute_needed"] is True
    raw = json.loads(gzip.open(tmp_path / "a.json.gz").read())
    e = raw["episodes"][0]
    for key in ("episode_id", "trajectory_id", "scene_id", "start_position", "start_rotation", "info", "goals",
                "instruction", "reference_path"):
        assert key in e
    assert set(e["instruction"]) == {"instruction_text", "instruction_tokens"}
    assert "word_list" in raw["instruction_vocab"]


def test_vocab_encode_pads_and_unknowns():
    v = Vocab.build([["a", "b"]])
    ids = v.encode(["a", "zzz"], length=5)
    assert ids == [v.index["a"], 1, 0, 0, 0]


def test_genuine_habitat_file_is_converted(tmp_path):
    """habitat: y up, agents face -z; heading 90 deg about +y faces -x (our yaw pi)."""
    theta = math.pi / 2
    data = {"episodes": [{
        "episode_id": 4, "trajectory_id": 9, "scene_id": "mp3d/abc123/abc123.glb",
        "start_position": [1.0, 0.2, -3.0], "start_rotation": [0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)],
        "info": {"geodesic_distance": 7.1}, "goals": [{"position": [2.0, 0.2, -5.0], "radius": 3.0}],
        "instruction": {"instruction_text": "Walk.", "instruction_tokens": [5, 6]},
        "reference_path": [[1.0, 0.2, -3.0], [2.0, 0.2, -5.0]]}],
        "instruction_vocab": {"word_list": ["<PAD>", "<UNK>", "walk"]}}
    write_json_gz(tmp_path / "r2r.json.gz", data)
    (e,), _ = load(tmp_path / "r2r.json.gz")
    assert e.scene_id == "abc123"
    assert e.start_position == [1.0, 3.0, 0.2]
    assert e.goal == [2.0, 5.0, 0.2]
    assert abs(math.cos(e.start_yaw) - (-1.0)) < 1e-6  # facing -x
    assert e.episode_id == "4" and e.geodesic_distance == 7.1


def test_bad_files_name_the_problem(tmp_path):
    (tmp_path / "x.json.gz").write_bytes(b"not gzip")
    with pytest.raises(EpisodeFileError, match="x.json.gz: not a readable json.gz"):
        load(tmp_path / "x.json.gz")
    with pytest.raises(EpisodeFileError, match="does not exist"):
        load(tmp_path / "missing.json.gz")
    write_json_gz(tmp_path / "y.json.gz", {"episodes": [{"episode_id": 1}], "frame": "mujoco-z-up"})
    with pytest.raises(EpisodeFileError, match=r"episodes\[0\]: missing field 'instruction'"):
        load(tmp_path / "y.json.gz")


def test_viewpoint_graph_and_r2r_like_paths(house):
    ng = NavGrid.load(house / "navgrid.npz")
    ann = json.loads((house / "house.json").read_text())
    rng = np.random.default_rng(0)
    g = viewpoint_graph(ng, rng, doorways=[d["centre"] for d in ann["doors"] if d["kind"] != "window"])
    assert len(g.nodes) >= 10
    assert all(ng.is_navigable(p) for p in g.nodes)
    d = np.linalg.norm(g.nodes[:, None] - g.nodes[None], axis=-1) + np.eye(len(g.nodes)) * 99
    assert d.min() >= 0.99  # Poisson-disk spacing (doorway nodes may be a little closer)
    edges = [w for *_, w in g.edges]
    assert 1.5 < np.mean(edges) < 3.5
    paths = sample_paths(g, np.random.default_rng(1), 30)
    assert len(paths) >= 20
    for p in paths:
        assert 4 <= len(p) - 1 <= 6
        assert 5.0 <= path_length(g.nodes[p]) <= 20.0
    walks = sample_walks(g, np.random.default_rng(2), 5)
    assert all(len(w) - 1 >= 6 for w in walks)


def test_start_yaw_survives_the_file_round_trip(tmp_path):
    """GT is simulated from the stored start; a yaw off by 1e-9 rad can end metres away."""
    from suite.episodes import canonical_yaw

    rng = np.random.default_rng(0)
    yaws = [canonical_yaw(float(y)) for y in rng.uniform(-math.pi, math.pi, 500)]
    eps = [Episode(str(i), i, "h", [0.0, 0.0, 0.0], y, [1.0, 1.0, 0.0], 3.0, 1.0, "x", [2], [[0, 0, 0], [1, 1, 0]])
           for i, y in enumerate(yaws)]
    save(tmp_path / "e.json.gz", eps, Vocab(["<PAD>", "<UNK>", "x"]))
    got, _ = load(tmp_path / "e.json.gz")
    assert [e.start_yaw for e in got] == yaws


def test_r2r_small_keeps_r2r_minis_unseen_task():
    """r2r_small only adds train houses: every shard input of its val_unseen / test houses (the
    dataset seed, graph settings and per-house counts) is r2r_mini's, so both datasets hold the
    same unseen episodes and results on them compare; its train houses stay clear of the
    encoder-only houses."""
    from core.config import compose_config

    mini = compose_config("build", ["dataset=r2r_mini"]).dataset
    small = compose_config("build", ["dataset=r2r_small"]).dataset
    for key in ("seed", "graph", "paths_per_house", "instructions_per_path"):
        assert small[key] == mini[key], key
    assert list(small.houses.val_unseen) == list(mini.houses.val_unseen)
    assert list(small.houses.test) == list(mini.houses.test)
    train = [int(s) for s in small.houses.train]
    assert train[:len(mini.houses.train)] == [int(s) for s in mini.houses.train] and len(train) == 24
    encoder_only = {int(s) for s in compose_config("pretrain", ["encoder=unet"]).encoder.extra_train_houses}
    assert not encoder_only & set(train)


def test_r2r_fulltrain_holds_r2r_minis_train_and_val_seen_episodes():
    """r2r_mini's train group has r2r_fulltrain's per-house counts, on a subset of its houses, and
    every other shard input is the same: so on r2r_mini's train houses both datasets hold the same
    train and val_seen episodes, and r2r_mini's val_seen shares no path with r2r_fulltrain's train
    split (what a model trained at VLN-CE's scale is evaluated on by default)."""
    from core.config import compose_config

    mini = compose_config("build", ["dataset=r2r_mini"]).dataset
    full = compose_config("build", ["dataset=r2r_fulltrain"]).dataset
    for key in ("seed", "graph", "instructions_per_path"):
        assert full[key] == mini[key], key
    for split in ("train", "val_seen", "val_unseen", "rxr_val_unseen", "test"):
        assert full.paths_per_house[split] == mini.paths_per_house[split], split
    assert set(mini.houses.train) <= set(full.houses.train)
    assert list(full.houses.val_unseen) == list(mini.houses.val_unseen) and list(full.houses.test) == list(mini.houses.test)


def test_a_houses_train_and_val_seen_paths_do_not_depend_on_its_train_aug_count(tiny_dataset, tmp_path):
    """train and val_seen are drawn before train_aug from the house's own stream, so datasets that
    differ only in train_aug's count (r2r_mini and r2r_fulltrain) share those episodes exactly."""
    from omegaconf import OmegaConf

    from core.config import compose_config
    from suite.build import GT_ALLOW_SLIDING, build_shard, shard_config
    from suite.env import env_config
    from suite.episodes import read_json_gz

    cfg = compose_config("build", ["dataset=r2r_tiny", f"data_dir={tiny_dataset}"])
    env = env_config(cfg)
    env.allow_sliding = GT_ALLOW_SLIDING
    scenes = tiny_dataset / "datasets" / "r2r_tiny" / "scenes"
    shards = []
    for aug in (3, 1):
        out = tmp_path / f"aug{aug}.json.gz"
        build_shard("house_0100", str(scenes), {"train": 3, "val_seen": 1, "train_aug": aug},
                    {"train": 3, "val_seen": 3, "train_aug": 1}, int(cfg.dataset.seed),
                    dict(shard_config(cfg)["dataset"]["graph"]), OmegaConf.to_yaml(env), str(out))
        shards.append(read_json_gz(out)["splits"])
    assert shards[0]["train"] and shards[0]["val_seen"]
    assert shards[0]["train"] == shards[1]["train"] and shards[0]["val_seen"] == shards[1]["val_seen"]
    assert len(shards[0]["train_aug"]) > len(shards[1]["train_aug"])
