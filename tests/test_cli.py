"""Command-line entry points behave as the README says."""

import os
import re
import subprocess
import sys
from pathlib import Path

import cv2
import pytest
import torch

from cli_output import one_line

SCHEDULES = Path(__file__).resolve().parents[1] / "core" / "conf" / "schedule"


def _run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "MUJOCO_GL": "egl"})


def test_a_plug_in_that_fails_to_load_is_one_line_and_stops_no_other_agent(tmp_path):
    """An installed package whose `suite.agents` entry point no longer imports: asking for it is
    one line naming the entry point; every other name still resolves, and an unknown one lists it."""
    dist = tmp_path / "site" / "stale_agent-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: stale-agent\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[suite.agents]\nstale = stale_pkg.agents:Gone\n")
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(tmp_path / "site")}

    def run(agent: str, *args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "suite.run", f"agent={agent}", "split=val_seen",
                               f"data_dir={tmp_path / 'nodata'}", f"hydra.run.dir={tmp_path / 'r'}", *args],
                              capture_output=True, text=True, timeout=300, env=env)

    r = run("stale")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == ("error: could not load agent entry point 'stale' = 'stale_pkg.agents:Gone' "
                                  "(group 'suite.agents'): ModuleNotFoundError: No module named 'stale_pkg'")
    r = run("nope")
    assert r.returncode != 0 and one_line(r.stderr).startswith("error: unknown agent 'nope'; registered: cma, ")
    assert one_line(r.stderr).endswith("(a plug-in registers through entry-point group 'suite.agents' of an "
                                       "installed package; failed to load: stale)")
    r = run("random", "+agent_args.bogus=1")     # found, and built: refused only for its argument
    assert r.returncode != 0 and "bogus" in one_line(r.stderr) and "could not load" not in r.stderr
    assert not (tmp_path / "nodata").exists()
    assert not (tmp_path / "r").exists()     # Hydra made it; the refusal removed it


def test_a_refused_run_keeps_a_run_folder_that_holds_its_earlier_work(tmp_path):
    """Only a run folder holding nothing but Hydra's record is removed on refusal: one with
    another run's files in it stays as it was."""
    kept = tmp_path / "r" / "episodes.jsonl"
    kept.parent.mkdir()
    kept.write_text('{"episode_id": "1"}\n')
    r = subprocess.run([sys.executable, "-m", "suite.run", "agent=nope", f"data_dir={tmp_path / 'nodata'}",
                        f"hydra.run.dir={kept.parent}"], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "MUJOCO_GL": "egl"})
    assert r.returncode != 0 and one_line(r.stderr).startswith("error: unknown agent 'nope'")
    assert kept.read_text() == '{"episode_id": "1"}\n'
    assert {p.name for p in kept.parent.iterdir()} == {"episodes.jsonl", ".hydra"}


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
    ("env.max_steps=-1", "env.max_steps=-1: expected a whole number >= 1"),
    ("env.success_distance=abc", "env.success_distance='abc': expected a number > 0"),
    ("variant='seed=abc'", "variant='seed=abc': expected default, or the model's options as key=value joined by ','"),
    ("variant=''", "variant='': expected default"),
    ("variant=map", "variant='map': expected default"),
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
    released = torch.load(encoder.with_name("cma_r2r_mini.pt"), weights_only=True)
    no_encoders = tmp_path / "no_encoders.pt"          # a hand-edited config
    torch.save({**released, "config": {k: v for k, v in released["config"].items() if k != "encoders"}}, no_encoders)
    with pytest.raises(ValueError, match=re.escape(f"{no_encoders}: not a cma checkpoint this code can load "
                                                   f"(its config has no 'encoders')")):
        make_agent("cma", checkpoint=str(no_encoders))
    short = tmp_path / "short.pt"                     # weights that do not fit the network
    state = dict(released["state_dict"])
    state.pop(sorted(state)[0])
    torch.save({**released, "state_dict": state}, short)
    with pytest.raises(ValueError, match=re.escape(f"{short}: not a cma checkpoint this code can load (RuntimeError: "
                                                   f"Error(s) in loading state_dict for CMAPolicy: Missing key(s) in state_dict: "
                                                   f"\"{sorted(released['state_dict'])[0]}\".)")):
        make_agent("cma", checkpoint=str(short))
    diverged = tmp_path / "nan.pt"                    # reads as a checkpoint; would run, and score, as a model
    first = next(k for k, v in released["state_dict"].items() if v.is_floating_point())
    torch.save({**released, "state_dict": {**released["state_dict"], first: released["state_dict"][first] * float("nan")}},
               diverged)
    with pytest.raises(ValueError, match=re.escape(f"{diverged}: weight '{first}' holds NaN or infinite values")):
        make_agent("cma", checkpoint=str(diverged))
    for option, line in (("map", "wsmgmap.map='fnie': expected one of none, fine, semantic, multi"),
                         ("hallucination", "wsmgmap.hallucination='yes': expected one of true, false")):
        with pytest.raises(ValueError, match=re.escape(line)):
            make_agent("wsmgmap", **{option: "fnie" if option == "map" else "yes"})
    with pytest.raises(TypeError, match=re.escape("unexpected keyword argument 'nope'; accepted: checkpoint, device, "
                                                  "threads, unet, depth")):
        make_agent("cma", nope=1)
    with pytest.raises(FileNotFoundError, match="no checkpoint at"):           # missing
        make_agent("cma", checkpoint=str(bogus.with_name("missing.pt")))
    r = _run("suite.run", "agent=cma", "split=val_seen", f"+agent_args.checkpoint={bogus}",
             f"hydra.run.dir={tmp_path / 'run'}", f"data_dir={tmp_path / 'nodata'}")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == (f"error: {bogus}: not a checkpoint (torch.load(weights_only=True) "
                                                 f"cannot read it: UnpicklingError)")
    assert not (tmp_path / "nodata").exists()        # nothing built or written


_RAY_ADDRESS = ("null (start Ray on this machine), auto, or HOST:PORT (ray://HOST:PORT for Ray Client) of a running "
                "Ray head (ray start --head) that accepts a connection within 5 s")


@pytest.mark.parametrize("module, args, line", [
    ("suite.train", ["agent=cma", "schedule.tf.episodes=-5"],
     "error: schedule.tf.episodes=-5: expected a whole number >= 1, or null (the whole pool)"),
    ("suite.train", ["agent=cma", "seed=abc"], "error: seed='abc': expected an integer"),
    ("suite.language_report", ["split=nope"],
     "error: split='nope': expected one of train, val_seen, val_unseen, test, train_aug, rxr_val_unseen"),
    ("suite.train", ["agent=cma", "split=nope"],
     "error: split='nope': expected one of train, val_seen, val_unseen, test, train_aug, rxr_val_unseen"),
    ("suite.train", ["agent=cma", "expert=nope"], "error: expert='nope': expected one of auto, shortest_path, path_aligned"),
    ("suite.train", ["agent=cma", "trainer=nope"], "error: trainer=nope: unknown trainer 'nope'; registered: "
     "imitation (a plug-in registers through entry-point group 'suite.trainers' of an installed package)"),
    ("agents.pretrain", ["encoder=unet", "encoder.epochs=-1"], "error: encoder.epochs=-1: expected a whole number >= 0"),
    ("scenes.generate", ["seed=abc"], "error: seed='abc': expected a whole number >= 0"),
    ("scenes.generate", ["house.max_rooms=0"], "error: house.max_rooms=0: expected a whole number >= 4"),
    ("scenes.generate", ["house.min_rooms=abc"], "error: house.min_rooms='abc': expected a whole number >= 4"),
    ("scenes.generate", ["house.min_rooms=6", "house.max_rooms=5"],
     "error: house.min_rooms=6, house.max_rooms=5: need 4 <= min_rooms <= max_rooms"),
    ("scenes.generate", ["house.texture_size=-3"], "error: house.texture_size=-3: expected a whole number >= 16"),
    ("scenes.generate", ["house.pair_prob=5"], "error: house.pair_prob=5: expected a probability in [0, 1]"),
    ("scenes.convert", ["mesh=m.ply", "out=o", "convert.nav.resolution=-1"],
     "error: convert.nav.resolution=-1: expected a number > 0"),
    ("scenes.convert", ["mesh=m.ply", "out=o", "convert.nav.robot_radius=abc"],
     "error: convert.nav.robot_radius='abc': expected a number of metres >= 0"),
    ("scenes.batch", ["seeds=5-2", "out=o"],
     "error: seeds: '5-2' is an empty range; expected low-high with low <= high, e.g. '0-19'"),
    ("scenes.batch", ["seeds=-3", "out=o"],
     "error: seeds: -3: expected a whole number >= 0 for each seed, e.g. '0-19' or '1,4,9'"),
    ("scenes.batch", ["seeds=3", "out=o", "house.pair_prob=2"],
     "error: house.pair_prob=2: expected a probability in [0, 1]"),
    ("scenes.report", ["scenes=nowhere"], "error: nowhere: no built houses (*/house.json) under it"),
    ("scenes.batch", ["seeds=a-b"], "error: seeds: cannot parse 'a-b'; expected e.g. '0-19' or '1,4,9'"),
    ("scenes.batch", ["seeds=true", "out=o"],
     "error: seeds: True: expected a range or list of whole numbers, e.g. '0-19' or '1,4,9'"),
    ("suite.run", ["agent=random", "backend=ray", "ray_address=127.0.0.1:1"],   # nobody listens on port 1
     f"error: ray_address='127.0.0.1:1': expected {_RAY_ADDRESS}"),
    ("suite.train", ["agent=cma", "collect.backend=ray", "collect.ray_address=no-port"],
     f"error: collect.ray_address='no-port': expected {_RAY_ADDRESS}"),
    ("suite.build", ["dataset.workers=0"], "error: dataset.workers=0: expected a whole number >= 1"),
    ("suite.build", ["dataset.paths_per_house.train=-1"],
     "error: dataset.paths_per_house.train=-1: expected a whole number >= 1"),
    ("suite.build", ["dataset=r2r_fulltrain", "dataset.instructions_per_path.test=0"],
     "error: dataset.instructions_per_path.test=0: expected a whole number >= 1"),
    ("suite.build", ["house.max_rooms=3"], "error: house.max_rooms=3: expected a whole number >= 4"),
    ("suite.build", ["dataset.houses.train=[a]"],
     "error: dataset.houses.train=['a']: expected a non-empty list of house seeds (whole numbers >= 0), e.g. [100,101]"),
    ("suite.build", ["dataset.graph.spacing=-1"], "error: dataset.graph.spacing=-1: expected a number > 0"),
    ("suite.build", ["dataset.name=../../etc"],
     "error: dataset.name='../../etc': expected a dataset name (letters, digits, '_' and '-'; one folder under datasets/)"),
    ("suite.run", ["agent=cma", "+agent_args.threads=-1"], "error: agent_args.threads=-1: expected a whole number >= 1"),
    ("suite.run", ["agent=cma", "+agent_args.device=tpu"],
     "error: agent_args.device='tpu': expected cpu, cuda, cuda:N or auto"),
    ("suite.run", ["agent=random", "agent_args=5"], "error: agent_args=5: expected the agent's constructor arguments "
     "as keys, e.g. +agent_args.checkpoint=PATH"),
    ("suite.run", ["agent=random", "hydra.run.dir=/proc/nope/x"],   # Linux: nothing can be made under /proc
     "error: hydra.run.dir=/proc/nope/x: cannot make it (/proc/nope: No such file or directory)"),
    ("suite.train", ["agent=cma", "out=/"], "error: out='/': expected the path of the checkpoint file to write (not a folder)"),
    ("agents.pretrain", ["encoder.name=foo"], "error: encoder.name='foo': expected one of unet, depth"),
    ("agents.pretrain", ["val_split=val_seen"], "error: val_split='val_seen': expected one of val_unseen, test"),
    ("agents.pretrain", ["encoder=unet", "encoder.extra_train_houses=[a,1]"],
     "error: encoder.extra_train_houses=['a', 1]: expected null or a list of house seeds (whole numbers >= 0), "
     "e.g. [7001,7002]"),
    ("leaderboard.tables", ["bootstrap.level=2"], "error: bootstrap.level=2: expected a number in (0, 1)"),
    ("suite.run", ["agent=random", "justaword"],
     "error: 'justaword': expected key=value (e.g. split=val_unseen), or ~key to delete one"),
    ("suite.run", ["agent=random", "hydra.nope=1"],
     "error: Could not override 'hydra.nope'. To append to your config use +hydra.nope=1 (Key 'nope' not in 'HydraConf')"),
    ("suite.run", ["agent=random", "nosuchkey=1"],
     "error: Could not override 'nosuchkey'. To append to your config use +nosuchkey=1 (Key 'nosuchkey' is not in struct)"),
    ("suite.train", ["schedule=nope"], "error: In 'train': Could not find 'schedule/nope' Available options in "
                                       "'schedule': " + " ".join(sorted(p.stem for p in SCHEDULES.glob("*.yaml")))),
])
def test_every_cli_answers_a_bad_value_with_one_line(module, args, line, tmp_path):
    r = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "MUJOCO_GL": "egl", "SUITE_DATA_DIR": str(tmp_path / "data")}, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == line
    assert not list(tmp_path.iterdir())       # nothing written, not even Hydra's run folder


def test_a_checkpoint_without_a_word_list_is_refused_on_another_dataset():
    from agents.checkpoint_io import checkpoint_unfit_for, checkpoint_words
    from suite.agents import make_agent

    assert "trained on r2r_small and carries no word list" in checkpoint_unfit_for({"dataset": "r2r_small"}, "x.pt",
                                                                                     "r2r_mini")
    assert checkpoint_unfit_for({"dataset": "r2r_small"}, "x.pt", "r2r_small") is None
    assert checkpoint_unfit_for({"dataset": "r2r_small", "vocab": ["<PAD>", "<UNK>", "go"]}, "x.pt", "r2r_mini") is None
    assert checkpoint_words({"dataset": "r2r_mini"}) is None
    assert checkpoint_words({"dataset": "r2r_mini", "vocab": ["<PAD>", "<UNK>", "go"]}) == ["<PAD>", "<UNK>", "go"]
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
    assert r.stderr.strip() == ("error: unknown step 'bogus' for rule sliding; steps: random handcrafted oracle seq2seq cma law "
                                "wsmgmap wsmgmap_tf_only cma_seedN wsmgmap_seedN (N in 1-9)")


@pytest.mark.parametrize("module, args, line", [
    ("suite.run", ["agent=random", "hydra.run.dir=afile"],
     "error: hydra.run.dir=afile: a file; expected a folder (or a path that does not exist yet)"),
    ("scenes.preview", ["scene=afile"], "error: scene=afile: not a folder; expected a scene folder "
                                        "(make one with python -m scenes.generate or python -m scenes.convert)"),
    ("scenes.generate", ["out=afile"],
     "error: out='afile': expected a folder (or a path that does not exist yet), not a file"),
    ("scenes.convert", ["mesh=afile.ply", "out=afile"],
     "error: out='afile': expected a folder (or a path that does not exist yet), not a file"),
    ("scenes.batch", ["seeds=3", "out=afile"],
     "error: out='afile': expected a folder (or a path that does not exist yet), not a file"),
])
def test_a_path_that_cannot_be_used_is_one_line_naming_it(module, args, line, tmp_path):
    """Every CLI turns a file-system error on a path it was given into one line (core.config.hydra_main)."""
    (tmp_path / "afile").write_text("not a folder")
    r = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "MUJOCO_GL": "egl", "SUITE_DATA_DIR": str(tmp_path / "data")}, cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == line
    assert (tmp_path / "afile").read_text() == "not a folder"
    assert {p.name for p in tmp_path.iterdir()} <= {"afile", "outputs"}           # no afile.partial, no data


def _tiny_scene(d: Path) -> Path:
    """A scene folder a preview can read, in a second: a 2 m square floor, a box, no annotation."""
    import json

    import numpy as np

    from scenes.navgrid import build_navgrid

    d.mkdir()
    floor = np.array([[[0, 0, 0], [2, 0, 0], [2, 2, 0]], [[0, 0, 0], [2, 2, 0], [0, 2, 0]]], float)
    ng = build_navgrid(floor, [], 0.0)
    ng.save(d / "navgrid.npz")
    np.savez(d / "semantic.npz", classes_005=np.zeros(ng.free.shape, np.uint8))
    (d / "scene.json").write_text(json.dumps({"mjcf": "scene.xml", "annotation": None, "geoms": {}}))
    (d / "scene.xml").write_text('<mujoco><worldbody><geom type="box" size="5 5 0.01"/></worldbody></mujoco>')
    return d


MAKE_SCENE = "make one with python -m scenes.generate or python -m scenes.convert"


@pytest.mark.parametrize("broken, line", [
    (None, None),                                                    # the tiny scene itself previews
    ("scene.json", f"error: h/scene.json: missing; scene= expects a scene folder ({MAKE_SCENE})"),
    ("semantic.npz", f"error: h/semantic.npz: missing; scene= expects a scene folder ({MAKE_SCENE})"),
    ("navgrid.npz=garbage", "error: h/navgrid.npz: not a readable navgrid file (File is not a zip file)"),
    ("semantic.npz=garbage", "error: h/semantic.npz: cannot read it (BadZipFile: File is not a zip file)"),
    ("scene.json=garbage",
     "error: h/scene.json: cannot read it (JSONDecodeError: Expecting value: line 1 column 1 (char 0))"),
    ("scene.xml=garbage", "error: h/scene.xml: cannot read it (ValueError: XML parse error 6: "
                          "Error=XML_ERROR_PARSING_ELEMENT ErrorID=6 (0x6) Line number=1: XMLElement name=xml)"),
])
def test_preview_names_a_missing_or_unreadable_scene_file(broken, line, tmp_path):
    """A folder that is not a complete, readable scene is one line naming the file, and no picture
    is written; the files are checked for presence before anything is read."""
    scene = _tiny_scene(tmp_path / "h")
    if broken and "=" in broken:
        name = broken.split("=")[0]
        (scene / name).write_bytes(b"PK\x03\x04 garbage" if name.endswith(".npz") else b"garbage <xml")
    elif broken:
        (scene / broken).unlink()
    r = subprocess.run([sys.executable, "-m", "scenes.preview", "scene=h", "frames=1"], capture_output=True, text=True,
                       timeout=120, env={**os.environ, "MUJOCO_GL": "egl"}, cwd=tmp_path)
    if line is None:
        assert r.returncode == 0, r.stderr
        assert (scene / "preview" / "frames.png").is_file()
        return
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == line
    assert not (scene / "preview").exists()


def test_a_ray_address_is_checked_by_connecting_to_it():
    import socket

    from suite.distributed import RAY_ADDRESS

    with socket.socket() as head:
        head.bind(("127.0.0.1", 0))
        head.listen()
        port = head.getsockname()[1]
        assert RAY_ADDRESS.test(f"127.0.0.1:{port}") and RAY_ADDRESS.test(f"ray://127.0.0.1:{port}")
    assert not RAY_ADDRESS.test(f"127.0.0.1:{port}")   # closed: nobody answers
    assert RAY_ADDRESS.test(None) and RAY_ADDRESS.test("auto")
    assert not any(RAY_ADDRESS.test(v) for v in (5, "", "host", "host:", ":6379", "127.0.0.1:99999"))


def test_ctrl_c_is_one_line_and_the_rerun_resumes(tiny_dataset, tmp_path):
    """SIGINT in the middle of an evaluation: one line saying what was kept, exit status 130, and
    the same command then runs only the episodes that had not finished."""
    import signal
    import time

    cmd = [sys.executable, "-m", "suite.run", "agent=random", "dataset=r2r_tiny", f"data_dir={tiny_dataset}",
           "split=train", "num_envs=1", f"hydra.run.dir={tmp_path / 'r'}", f"results_store={tmp_path / 'r.sqlite'}"]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    rows = tmp_path / "r" / "episodes.jsonl"
    # a test runner's worker may ignore SIGINT, and a child inherits that: give it the default back
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 240
    while time.time() < deadline and not (rows.exists() and rows.read_text().count("\n") >= 1):
        time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    kept = rows.read_text().count("\n")
    assert p.returncode == 130 and "Traceback" not in err, err
    said = [x for x in err.splitlines() if x.strip() and "random train:" not in x]   # less the progress bar
    assert said == ["error: interrupted; what had finished is kept: re-run the same command to resume"], err
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    total = rows.read_text().count("\n")
    assert 1 <= kept < total == 18      # r2r_tiny's train split: 18 episodes, each once
