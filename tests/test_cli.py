"""Command-line entry points behave as the README says."""

import os
import re
import subprocess
import sys
from pathlib import Path

import cv2
import pytest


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


@pytest.mark.parametrize("arg, named", [
    ("episodes=-1", "episodes=-1: expected a whole number of episodes >= 1"),
    ("episodes=0", "episodes=0: expected"),
    ("episodes=abc", "episodes='abc': expected"),
    ("num_envs=-3", "num_envs=-3: expected a whole number of worker processes >= 1"),
    ("seed=abc", "seed='abc': expected an integer"),
    ("ray_chunk=0", "ray_chunk=0: expected"),
    ("video=maybe", "video='maybe': expected true or false"),
    ("mode=train", "mode='train': expected eval or inference"),
    ("backend=mpi", "backend='mpi': expected local or ray"),
])
def test_run_arguments_are_checked_before_anything_runs(arg, named):
    from suite.cli import compose_config
    from suite.run import RunError, check_arguments

    with pytest.raises(RunError, match=re.escape(named)):
        check_arguments(compose_config("run", ["agent=random", arg]))
    check_arguments(compose_config("run", ["agent=random", "episodes=3", "num_envs=2", "seed=7"]))


def test_a_file_that_is_not_a_checkpoint_is_one_line(tmp_path):
    from suite.agents import make_agent

    bogus = tmp_path / "notes.pt"
    bogus.write_text("not a checkpoint\n")
    for agent in ("cma", "wsmgmap"):
        with pytest.raises(ValueError, match=re.escape(f"{bogus}: not a checkpoint")):
            make_agent(agent, checkpoint=str(bogus))
    encoder = Path(__file__).resolve().parents[1] / "agents" / "checkpoints" / "depth_r2r_mini.pt"
    with pytest.raises(ValueError, match="not an agent checkpoint"):
        make_agent("cma", checkpoint=str(encoder))
    r = _run("suite.run", "agent=cma", "split=val_seen", f"+agent_args.checkpoint={bogus}",
             f"hydra.run.dir={tmp_path / 'run'}", f"data_dir={tmp_path / 'nodata'}")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1] == (f"error: {bogus}: not a checkpoint (torch.load(weights_only=True) "
                                                 f"cannot read it: UnpicklingError)")
    assert not (tmp_path / "nodata").exists()        # nothing built or written
