"""The environment APIs keep the libraries' own contracts, on real houses and real rendered frames.

dm_env (its `TimeStep` docs): a sequence ends with a LAST step; discount 0.0 there means the state
is terminal (`dm_env.termination`), discount 1.0 that it was cut short (`dm_env.truncation`, here
the env.max_steps limit); `observation_spec()` describes every observation; `reset()` starts a
new sequence and `step()` after LAST starts one too. Gymnasium (its `Env` docs and
`gymnasium.utils.env_checker.check_env`): `reset(seed=s)` is reproducible, observations are in
`observation_space`, `step` returns (obs, reward, terminated, truncated, info), `render_mode` is
fixed at construction and `render()` follows it.
"""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import dm_env
import gymnasium  # a declared test dependency: missing, these tests fail rather than skip
import numpy as np
import pytest

import suite

STOP, FORWARD, TURN_LEFT = 0, 1, 2
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny(tiny_dataset) -> Path:
    return tiny_dataset


def _kw(tiny: Path, *overrides: str, **kwargs):
    """make() arguments for the tiny dataset (never the repository's data/)."""
    return dict(dataset="r2r_tiny", split="val_seen", overrides=[f"data_dir={tiny}", *overrides], **kwargs)


def _validate(spec, obs) -> None:
    assert set(obs) == set(spec), (sorted(obs), sorted(spec))
    for k, s in spec.items():
        s.validate(obs[k])  # dtype, shape and (BoundedArray) bounds


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


# -- suite.make -----------------------------------------------------------------------------------

def test_make_works_on_every_call_in_a_fresh_process(tiny):
    """The reported bug: importing the `suite.make` submodule replaced the function. A fresh
    process, because this one may already have imported things in another order. Also: the
    Gymnasium id is registered by `import suite` without loading MuJoCo or Hydra."""
    code = (
        "import sys, suite, gymnasium\n"
        "assert 'MujocoVLN-v0' in gymnasium.registry\n"
        "assert 'mujoco' not in sys.modules and 'hydra' not in sys.modules, 'import suite is heavy'\n"
        "from suite import make as imported\n"
        f"kw = dict(dataset='r2r_tiny', split='val_seen', episodes=1, overrides=['data_dir={tiny}'])\n"
        "a = suite.make(**kw); b = suite.make(**kw); c = imported(**kw)\n"
        "g1 = suite.make_gym(**kw); g2 = suite.make_gym(**kw)\n"
        "print(type(a).__name__, type(b).__name__, type(c).__name__, type(g1).__name__, type(g2).__name__)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["VLNEnv", "VLNEnv", "VLNEnv", "GymVLN", "GymVLN"]


def test_make_twice_in_this_process(tiny):
    assert callable(suite.make) and callable(suite.make_gym)
    envs = [suite.make(**_kw(tiny, episodes=1)) for _ in range(2)]
    assert all(isinstance(e, dm_env.Environment) for e in envs)
    for e in envs:
        e.close()


def test_bad_arguments_are_one_clear_value_error(tiny):
    with pytest.raises(ValueError, match="overrides must be a list"):
        suite.make(dataset="r2r_tiny", overrides=f"data_dir={tiny}")
    with pytest.raises(ValueError, match="render_mode must be None or one of \\['rgb_array'\\]"):
        suite.make_gym(render_mode="human", **_kw(tiny))
    with pytest.raises(ValueError, match="render_mode='rgb_array' needs render=True"):
        suite.make_gym(render_mode="rgb_array", render=False, **_kw(tiny))
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        suite.make_vec(0, **_kw(tiny))


# -- dm_env ---------------------------------------------------------------------------------------

def test_step_limit_is_a_truncation_with_discount_one(tiny):
    env = suite.make(**_kw(tiny, "env.max_steps=3", episodes=1))
    spec = env.observation_spec()
    ts = env.reset()
    assert ts.first() and ts.discount is None and ts.reward is None
    _validate(spec, ts.observation)
    steps = []
    while not ts.last():
        ts = env.step(TURN_LEFT)  # never stops
        _validate(spec, ts.observation)
        steps.append(ts)
    assert len(steps) == 3 and all(s.mid() and s.discount == 1.0 for s in steps[:-1])
    assert ts.last() and ts.discount == 1.0 and ts.reward == 0.0 and not env.task.stopped
    # dm_env: a step after LAST starts a new sequence and ignores the action.
    ts = env.step(TURN_LEFT)
    assert ts.first() and env.task.steps == 0
    env.close()


def test_stop_is_a_termination_with_discount_zero(tiny):
    env = suite.make(**_kw(tiny, episodes=1))
    env.reset()
    ts = env.step(STOP)
    assert ts.last() and ts.discount == 0.0 and env.task.stopped
    _validate(env.observation_spec(), ts.observation)
    env.close()


def test_stop_on_the_last_allowed_step_is_a_termination(tiny):
    env = suite.make(**_kw(tiny, "env.max_steps=2", episodes=1))
    env.reset()
    assert env.step(TURN_LEFT).mid()
    ts = env.step(STOP)
    assert ts.last() and ts.discount == 0.0
    env.close()


def test_reset_always_starts_a_fresh_episode(tiny):
    env = suite.make(**_kw(tiny, episodes=2))
    ep = env.episodes[0]
    first = env.reset(ep)
    for a in (FORWARD, TURN_LEFT, FORWARD):
        env.step(a)
    again = env.reset(ep)  # in the middle of the episode
    assert again.first() and env.task.steps == 0 and len(env.task.trajectory) == 1
    assert _same(first.observation, again.observation)  # same start state, same rendered frame
    assert np.allclose(again.observation["pose"], 0.0, atol=1e-3)
    # reset() without an episode walks the split: each call a new FIRST step.
    ids = []
    for _ in range(2):
        assert env.reset().first()
        ids.append(env.current_episode.episode_id)
    assert ids == [e.episode_id for e in env.episodes[:2]]
    env.close()


@pytest.mark.parametrize("overrides", [[], ["env.sensors.depth_normalize=true"]], ids=["metres", "normalized"])
def test_observation_spec_holds_every_observation(tiny, overrides):
    env = suite.make(**_kw(tiny, "env.max_steps=8", *overrides, episodes=1))
    spec = env.observation_spec()
    assert spec["depth"].maximum == (1.0 if overrides else 10.0)
    ts = env.reset()
    _validate(spec, ts.observation)
    # Turning past +-pi exercises the heading wrap; forward moves exercise x, y and collisions.
    for a in [TURN_LEFT] * 5 + [FORWARD] * 3:
        ts = env.step(a)
        _validate(spec, ts.observation)
        if ts.last():
            break
    env.close()


def test_observation_spec_without_rendering(tiny):
    env = suite.make(**_kw(tiny, episodes=1), render=False)
    spec = env.observation_spec()
    assert set(spec) == {"pose", "instruction"}
    _validate(spec, env.reset().observation)
    _validate(spec, env.step(FORWARD).observation)
    env.close()


# -- Gymnasium ------------------------------------------------------------------------------------

def test_gymnasium_check_env_passes(tiny):
    """Gymnasium's own checker, on an env made through the registered id (so it also re-makes the
    env for each declared render mode). Its warnings about the unbounded pose x, y and the missing
    render_fps are expected: positions are not bounded by the API and frames have no time base."""
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("MujocoVLN-v0", render_mode="rgb_array", **_kw(tiny, "env.max_steps=3"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
    env.close()


def test_reset_seed_is_reproducible_and_options_pick_the_episode(tiny):
    env = suite.make_gym(**_kw(tiny))
    obs1, info1 = env.reset(seed=3)
    obs2, info2 = env.reset(seed=3)
    assert info1["episode_id"] == info2["episode_id"] and _same(obs1, obs2)
    # The seed picks the episode: over a few seeds more than one episode is drawn.
    drawn = {env.reset(seed=s)[1]["episode_id"] for s in range(8)}
    assert len(drawn) > 1
    eps = env.env.episodes
    _, info = env.reset(options={"episode": 1})
    assert info["episode_id"] == eps[1].episode_id
    _, info = env.reset(options={"episode": eps[2].episode_id})
    assert info["episode_id"] == eps[2].episode_id
    with pytest.raises(ValueError, match="index must be in"):
        env.reset(options={"episode": len(eps)})
    with pytest.raises(ValueError, match="not an episode id"):
        env.reset(options={"episode": "nope"})
    with pytest.raises(ValueError, match="the key 'episode'"):
        env.reset(options={"episdoe": 0})
    env.close()


def test_step_flags_spaces_and_info(tiny):
    env = suite.make_gym(**_kw(tiny, "env.max_steps=3"))
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and {"episode_id", "scene_id", "instruction_text"} <= set(info)
    flags = []
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(TURN_LEFT)
        assert env.observation_space.contains(obs) and isinstance(reward, float)
        assert type(terminated) is bool and type(truncated) is bool
        flags.append((terminated, truncated))
    assert flags == [(False, False), (False, False), (False, True)]
    assert info["steps"] == 3 and "collisions" in info and "SR" in info["metrics"]
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(TURN_LEFT)
    env.reset(seed=0)
    obs, _, terminated, truncated, info = env.step(np.int64(STOP))
    assert terminated and not truncated and "metrics" in info and env.observation_space.contains(obs)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be an integer in \\[0, 3\\]"):
        env.step(7)
    env.close()


def test_render_mode(tiny):
    env = suite.make_gym(render_mode="rgb_array", **_kw(tiny))
    assert env.render_mode == "rgb_array" and env.metadata["render_modes"] == ["rgb_array"]
    obs, _ = env.reset(seed=1)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == obs["rgb"].shape and np.array_equal(frame, obs["rgb"])
    obs, *_ = env.step(TURN_LEFT)
    assert np.array_equal(env.render(), obs["rgb"])
    env.close()
    env = suite.make_gym(**_kw(tiny))
    assert env.render_mode is None
    env.reset(seed=1)
    assert env.render() is None
    env.close()


def test_gym_without_rendering(tiny):
    env = suite.make_gym(render=False, **_kw(tiny))
    assert set(env.observation_space.spaces) == {"pose", "instruction"}
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.observation_space.contains(env.step(FORWARD)[0])
    env.close()


def test_registered_id_and_vector_forms(tiny):
    env = gymnasium.make("MujocoVLN-v0", **_kw(tiny, "env.max_steps=2"))
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs) and info["episode_id"]
    assert env.step(TURN_LEFT)[0] in env.observation_space
    env.close()

    for vec in (suite.make_vec(2, **_kw(tiny, "env.max_steps=2")),
                gymnasium.make_vec("MujocoVLN-v0", num_envs=2, **_kw(tiny, "env.max_steps=2"))):
        assert isinstance(vec, gymnasium.vector.SyncVectorEnv) and vec.num_envs == 2
        obs, info = vec.reset(seed=5)
        assert vec.observation_space.contains(obs) and obs["rgb"].shape == (2, 224, 224, 3)
        truncs = []
        for _ in range(3):  # the third step auto-resets both (Gymnasium's next-step autoreset)
            obs, reward, terminated, truncated, info = vec.step(np.array([TURN_LEFT, TURN_LEFT]))
            assert vec.observation_space.contains(obs) and reward.shape == (2,)
            truncs.append(truncated.tolist())
        assert truncs == [[False, False], [True, True], [False, False]]
        vec.close()
