"""Command-line entry points behave as the README says."""

import os
import subprocess
import sys

import cv2


def _run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "MUJOCO_GL": "egl"})


def test_untrained_wsmgmap_variant_is_one_line_naming_the_training_command(tmp_path):
    r = _run("suite.run", "agent=wsmgmap", "wsmgmap.map=fine", "wsmgmap.aux=hard", "split=val_seen",
             f"data_dir={tmp_path}", f"hydra.run.dir={tmp_path}/r")
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert "variant map=fine,aux=hard" in r.stderr
    assert "python -m suite.train agent=wsmgmap wsmgmap.map=fine wsmgmap.aux=hard" in r.stderr


def test_preview_writes_labelled_pictures(house, tmp_path):
    r = _run("scenes.preview", f"scene={house}", f"out={tmp_path}", "frames=2")
    assert r.returncode == 0, r.stderr
    top = cv2.imread(str(tmp_path / "topdown.png"))
    frames = cv2.imread(str(tmp_path / "frames.png"))
    assert top is not None and top.shape[0] > 100 and top.std() > 10
    assert frames.shape == (2 * 224, 3 * 224, 3)


def test_generate_cli(tmp_path, coacd_cache):
    r = _run("scenes.generate", "seed=4", f"out={tmp_path / 'h'}", "house.max_rooms=4")
    assert r.returncode == 0, r.stderr
    assert "house seed=4" in r.stdout
    assert (tmp_path / "h" / "scene.xml").exists() and (tmp_path / "h" / "house.ply").exists()
    assert not (tmp_path / "h.partial").exists()
