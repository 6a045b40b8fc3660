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
