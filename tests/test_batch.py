"""Batch building: seeds parsing, skip-when-done, resume after an interruption, error report."""

import json
import os
import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from core.config import compose_config
from scenes.batch import build_many, config_hash, house_dir, is_done, parse_seeds


def test_parse_seeds():
    assert parse_seeds("0-3,7") == [0, 1, 2, 3, 7]
    assert parse_seeds(5) == [5]
    assert parse_seeds([3, 1, 3]) == [1, 3]
    with pytest.raises(ValueError, match="cannot parse 'x'"):
        parse_seeds("1,x")
    with pytest.raises(ValueError, match="'5-2' is an empty range"):
        parse_seeds("5-2")
    for negative in (-3, [2, -1]):
        with pytest.raises(ValueError, match="expected a whole number >= 0"):
            parse_seeds(negative)
    with pytest.raises(ValueError, match="names no seed"):
        parse_seeds("")
    for not_whole in (True, [1, 2.5], [False], 1.0, {"a": 1}):   # never read as seed 1, 2 or 0
        with pytest.raises(ValueError, match="expected a range or list of whole numbers"):
            parse_seeds(not_whole)
    assert parse_seeds(OmegaConf.create([4, 2])) == [2, 4]   # seeds=[4,2] on the command line


def test_interrupted_batch_resumes(tmp_path, coacd_cache):
    cfg = compose_config("batch", ["house.min_rooms=4", "house.max_rooms=4"])
    out = tmp_path / "scenes"
    build_many([0, 1], out, cfg, workers=1, progress=False)
    chash = config_hash(cfg)
    assert is_done(out, 0, chash) and is_done(out, 1, chash)
    stamp = (house_dir(out, 0) / "scene.xml").stat().st_mtime_ns
    # Simulate a batch killed while building seed 2: a partial folder and no build.json.
    partial = out / "house_0002.partial"
    partial.mkdir()
    (partial / "house.ply").write_bytes(b"half written")
    infos = build_many([0, 1, 2], out, cfg, workers=1, progress=False)
    assert [i["seed"] for i in infos] == [0, 1, 2]
    assert (house_dir(out, 0) / "scene.xml").stat().st_mtime_ns == stamp, "finished house was rebuilt"
    assert not partial.exists() and is_done(out, 2, chash)
    # A different configuration is not 'done'.
    other = compose_config("batch", ["house.min_rooms=4", "house.max_rooms=4", "convert.nav.robot_radius=0.15"])
    assert not is_done(out, 0, config_hash(other))


def test_batch_reports_failures(tmp_path, coacd_cache):
    cfg = compose_config("batch", ["house.min_rooms=4", "house.max_rooms=3"])
    with pytest.raises(RuntimeError, match="seed 0: ValueError: rooms"):
        build_many([0], tmp_path, cfg, workers=1, progress=False)


def test_batch_cli_runs_in_parallel_processes(tmp_path, coacd_cache):
    r = subprocess.run([sys.executable, "-m", "scenes.batch", "seeds=3-4", f"out={tmp_path}", "workers=2",
                        "house.min_rooms=4", "house.max_rooms=4"], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "MUJOCO_GL": "egl"})
    assert r.returncode == 0, r.stderr
    assert "2 houses in" in r.stdout
    for s in (3, 4):
        info = json.loads((tmp_path / f"house_{s:04d}" / "build.json").read_text())
        assert info["seed"] == s and info["components"] >= 1
