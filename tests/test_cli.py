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
    ("episodes=-1", "episodes=-1: expected a whole number >= 1, or null (the whole split)"),
    ("episodes=0", "episodes=0: expected"),
    ("episodes=abc", "episodes='abc': expected"),
    ("num_envs=-3", "num_envs=-3: expected a whole number >= 1"),
    ("seed=abc", "seed='abc': expected an integer"),
    ("ray_chunk=0", "ray_chunk=0: expected"),
    ("video=maybe", "video='maybe': expected true or false"),
    ("mode=train", "mode='train': expected one of eval, inference"),
    ("backend=mpi", "backend='mpi': expected one of local, ray"),
    ("env.allow_sliding=maybe", "env.allow_sliding='maybe': expected true or false"),
])
def test_run_arguments_are_checked_before_anything_runs(arg, named):
    from core.config import ArgumentError, check_args, compose_config
    from suite.run import RUN_ARGS

    with pytest.raises(ArgumentError, match=re.escape(named)):
        check_args(compose_config("run", ["agent=random", arg]), RUN_ARGS)
    check_args(compose_config("run", ["agent=random", "episodes=3", "num_envs=2", "seed=7"]), RUN_ARGS)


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
    other = encoder.with_name("wsmgmap_r2r_mini.pt")             # another architecture
    with pytest.raises(ValueError, match="holds a 'wsmgmap' policy"):
        make_agent("cma", checkpoint=str(other))
    with pytest.raises(ValueError, match="not a WS-MGMap one"):
        make_agent("wsmgmap", checkpoint=str(encoder.with_name("cma_r2r_mini.pt")))
    with pytest.raises(FileNotFoundError, match="no checkpoint at"):           # missing
        make_agent("cma", checkpoint=str(bogus.with_name("missing.pt")))
    r = _run("suite.run", "agent=cma", "split=val_seen", f"+agent_args.checkpoint={bogus}",
             f"hydra.run.dir={tmp_path / 'run'}", f"data_dir={tmp_path / 'nodata'}")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1] == (f"error: {bogus}: not a checkpoint (torch.load(weights_only=True) "
                                                 f"cannot read it: UnpicklingError)")
    assert not (tmp_path / "nodata").exists()        # nothing built or written


@pytest.mark.parametrize("module, args, line", [
    ("suite.train", ["agent=cma", "schedule.tf.episodes=-5"],
     "error: schedule.tf.episodes=-5: expected a whole number >= 1, or null (the whole pool)"),
    ("suite.train", ["agent=cma", "seed=abc"], "error: seed='abc': expected an integer"),
    ("suite.train", ["agent=cma", "trainer=nope"], "error: trainer=nope: unknown trainer 'nope'; registered: imitation"),
    ("agents.pretrain", ["encoder=unet", "encoder.epochs=-1"], "error: encoder.epochs=-1: expected a whole number >= 0"),
    ("scenes.generate", ["seed=abc"], "error: seed='abc': expected a whole number >= 0"),
    ("scenes.batch", ["seeds=a-b"], "error: seeds: cannot parse 'a-b'; expected e.g. '0-19' or '1,4,9'"),
    ("suite.build", ["dataset.workers=0"], "error: dataset.workers=0: expected a whole number >= 1"),
    ("leaderboard.tables", ["bootstrap.level=2"], "error: bootstrap.level=2: expected a number in (0, 1)"),
    ("suite.run", ["agent=random", "nosuchkey=1"],
     "error: Could not override 'nosuchkey'. To append to your config use +nosuchkey=1 (Key 'nosuchkey' is not in struct)"),
    ("suite.train", ["schedule=nope"], "error: In 'train': Could not find 'schedule/nope' Available options in "
                                       "'schedule': mini paper vlnce_cpu wsmgmap_mini wsmgmap_paper wsmgmap_vlnce_cpu"),
])
def test_every_cli_answers_a_bad_value_with_one_line(module, args, line, tmp_path):
    r = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "MUJOCO_GL": "egl", "SUITE_DATA_DIR": str(tmp_path / "data")}, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1] == line
    made = {p.name for p in tmp_path.iterdir()} - {"outputs"}          # Hydra's run folder, nothing else
    assert not made and not list((tmp_path / "outputs").rglob("*.pt"))


def test_a_checkpoint_without_a_word_list_is_refused_on_another_dataset():
    from agents.checkpoint_io import LEGACY_WORDS, checkpoint_unfit_for, checkpoint_words
    from suite.agents import make_agent

    assert "trained on r2r_small and carries no word list" in checkpoint_unfit_for({"dataset": "r2r_small"}, "x.pt",
                                                                                     "r2r_mini")
    assert checkpoint_unfit_for({"dataset": "r2r_small"}, "x.pt", "r2r_small") is None
    assert checkpoint_unfit_for({"dataset": "r2r_small", "vocab": ["<PAD>", "<UNK>", "go"]}, "x.pt", "r2r_mini") is None
    # r2r_mini's checkpoints from before word lists read r2r_mini's word list of that time
    legacy = checkpoint_words({"dataset": "r2r_mini"})
    assert legacy[:2] == ["<PAD>", "<UNK>"] and legacy[2:] == sorted(legacy[2:]) and LEGACY_WORDS.is_file()
    for name in ("cma", "wsmgmap"):
        assert make_agent(name).unfit_for("r2r_small") is None
    assert make_agent("random").unfit_for("r2r_small") is None


@pytest.mark.parametrize("script", ["train_vlnce.sh", "eval_vlnce.sh", "ablations.sh", "queue_vlnce.sh"])
def test_queue_scripts_refuse_an_unknown_step_before_running_anything(script):
    """A typo'd step is one line and exit 2, before any build, training or evaluation starts."""
    repo = Path(__file__).resolve().parents[1]
    r = subprocess.run(["bash", str(repo / "scripts" / script), "bogus=1" if script == "ablations.sh" else "bogus"],
                       capture_output=True, text=True, timeout=60, cwd=repo)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("error: unknown") and len(r.stderr.strip().splitlines()) == 1
    assert r.stdout == ""


def test_eval_vlnce_checks_every_step_before_the_first_runs():
    """`eval_vlnce.sh cma bogus` must not evaluate cma first and fail an hour later."""
    repo = Path(__file__).resolve().parents[1]
    r = subprocess.run(["bash", str(repo / "scripts" / "eval_vlnce.sh"), "cma", "bogus"],
                       capture_output=True, text=True, timeout=60, cwd=repo)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == ("error: unknown step 'bogus'; steps: random handcrafted oracle seq2seq cma law "
                                "wsmgmap wsmgmap_tf_only cma_seed1 wsmgmap_seed1")


@pytest.mark.parametrize("module, args, line", [
    ("suite.run", ["agent=random", "hydra.run.dir=afile"],
     "error: hydra.run.dir=afile: a file; expected a folder (or a path that does not exist yet)"),
    ("scenes.preview", ["scene=afile"], "error: afile/preview: Not a directory"),
])
def test_a_path_that_cannot_be_used_is_one_line_naming_it(module, args, line, tmp_path):
    """Every CLI turns a file-system error on a path it was given into one line (core.config.hydra_main)."""
    (tmp_path / "afile").write_text("not a folder")
    r = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "MUJOCO_GL": "egl", "SUITE_DATA_DIR": str(tmp_path / "data")}, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1] == line
    assert (tmp_path / "afile").read_text() == "not a folder"
