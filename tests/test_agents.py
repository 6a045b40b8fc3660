"""Agent registry behaviour and the random / handcrafted baselines."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from dataclasses import dataclass, field

import numpy as np
import pytest

import suite.agents as agents_mod
from core.actions import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT
from core.registry import UnknownName
from suite.agents import AGENTS, Agent, agent_names, make_agent, register_agent


@dataclass
class Ep:
    episode_id: str
    instruction_text: str = "walk past the red sofa and stop at the door"
    instruction_tokens: list = field(default_factory=lambda: [5, 6, 7])


OBS = {"rgb": np.zeros((224, 224, 3), np.uint8), "depth": np.zeros((224, 224, 1), np.float32),
       "instruction": np.array([5, 6, 7]), "pose": np.zeros(3)}


def rollout(agent: Agent, episode: Ep, n: int | None = None, **reset_kw) -> list[int]:
    agent.reset(episode, **reset_kw)
    out = []
    for _ in range(n if n is not None else 500):
        a = agent.act(OBS)
        out.append(a)
        if n is None and a == STOP:
            break
    return out


# -- registry ------------------------------------------------------------------------------

def test_builtin_agents_registered_lazily():
    names = agent_names()
    assert {"random", "handcrafted"} <= set(names)
    assert names == sorted(names)


def test_importing_suite_agents_does_not_import_baselines():
    code = ("import sys, suite.agents; "
            "assert 'baselines.simple' not in sys.modules; "
            "a = suite.agents.make_agent('random'); "
            "assert 'baselines.simple' in sys.modules; print(type(a).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=str(__import__("pathlib").Path(__file__).resolve().parents[1]))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "RandomAgent"


def test_make_agent_kinds_and_kwargs():
    from baselines.simple import HandcraftedAgent, RandomAgent

    assert isinstance(make_agent("random"), RandomAgent)
    h = make_agent("handcrafted", forward_steps=5, seed=3)
    assert isinstance(h, HandcraftedAgent) and h.forward_steps == 5 and h.seed == 3
    with pytest.raises(TypeError, match="agent 'random': bad arguments"):
        make_agent("random", nonsense=1)


def test_unknown_agent_lists_registered():
    with pytest.raises(UnknownName) as info:
        make_agent("randon")
    msg = str(info.value)
    assert msg.startswith("unknown agent 'randon'; registered: ")
    assert "handcrafted" in msg and "random" in msg
    assert isinstance(info.value, KeyError)


def test_duplicate_agent_rejected():
    agent_names()
    with pytest.raises(ValueError, match=r"duplicate agent 'random' \(registered: .*handcrafted"):
        @register_agent("random")
        class Another(Agent):
            def act(self, observation):
                return STOP


def test_register_custom_agent_and_make(monkeypatch):
    monkeypatch.setattr(AGENTS, "_items", dict(AGENTS._items))  # keep the global clean

    @register_agent("always_forward_test")
    class AlwaysForward(Agent):
        def act(self, observation):
            return MOVE_FORWARD

    a = make_agent("always_forward_test")
    a.reset(Ep("1"))
    assert a.episode.episode_id == "1"
    assert a.act_batch([OBS, OBS, OBS]) == [MOVE_FORWARD] * 3


def test_entry_point_agent(monkeypatch):
    class PluginAgent(Agent):
        def act(self, observation):
            return TURN_LEFT

    class FakeEP:
        name, value = "plugin_agent_test", "mypkg.agents:PluginAgent"

        def load(self):
            return PluginAgent

    monkeypatch.setattr(AGENTS, "_items", dict(AGENTS._items))
    monkeypatch.setattr(AGENTS, "_entry_points_loaded", False)
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda *, group: [FakeEP()] if group == "suite.agents" else [])
    agent = make_agent("plugin_agent_test")
    assert isinstance(agent, PluginAgent)
    assert "plugin_agent_test" in agent_names()


def test_factory_returning_non_agent_rejected(monkeypatch):
    monkeypatch.setattr(AGENTS, "_items", dict(AGENTS._items))
    register_agent("not_an_agent_test")(lambda: object())
    with pytest.raises(TypeError, match="no reset\\(\\)/act\\(\\)"):
        make_agent("not_an_agent_test")


def test_agent_is_abstract():
    with pytest.raises(TypeError):
        Agent()  # type: ignore[abstract]


def test_unknown_after_failed_builtin_module_mentions_it(monkeypatch):
    monkeypatch.setattr(agents_mod, "_builtin_failures", {"baselines.cma": "ModuleNotFoundError: torch"})
    with pytest.raises(UnknownName, match="baselines.cma .*torch"):
        make_agent("cma_not_here")


# -- random --------------------------------------------------------------------------------

def test_random_action_frequencies_match_distribution():
    agent = make_agent("random", seed=0)
    actions = []
    for i in range(200):
        actions += rollout(agent, Ep(str(i)), n=250)
    counts = np.bincount(actions, minlength=4)
    freq = counts / counts.sum()
    n = counts.sum()
    expected = np.array([0.02, 0.68, 0.15, 0.15])
    # 5 standard errors: fails for a wrong distribution, practically never by chance
    tol = 5 * np.sqrt(expected * (1 - expected) / n)
    assert np.all(np.abs(freq - expected) < tol), (freq, tol)


def test_random_custom_probs():
    agent = make_agent("random", probs=[0.0, 0.0, 1.0, 0.0])
    assert set(rollout(agent, Ep("x"), n=100)) == {TURN_LEFT}
    with pytest.raises(ValueError, match="probs"):
        make_agent("random", probs=[0.5, 0.5, 0.5, 0.0])
    with pytest.raises(ValueError, match="probs"):
        make_agent("random", probs=[1.0])


def test_random_deterministic_per_episode():
    a, b = make_agent("random", seed=7), make_agent("random", seed=7)
    seq_a = rollout(a, Ep("ep-12"), n=300)
    rollout(b, Ep("other"), n=123)  # b's history must not matter
    assert rollout(b, Ep("ep-12"), n=300) == seq_a
    assert rollout(a, Ep("ep-13"), n=300) != seq_a
    assert rollout(make_agent("random", seed=8), Ep("ep-12"), n=300) != seq_a
    # the reset seed overrides the constructor seed
    assert rollout(make_agent("random", seed=0), Ep("ep-12"), n=300, seed=7) == seq_a


def test_random_stable_across_processes():
    """crc32, not salted hash(): another interpreter yields the same actions."""
    code = ("from suite.agents import make_agent\n"
            "class E: episode_id='ep-12'\n"
            "a = make_agent('random', seed=7); a.reset(E())\n"
            "print(','.join(str(a.act({})) for _ in range(60)))")
    root = str(__import__("pathlib").Path(__file__).resolve().parents[1])
    outs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           cwd=root, env={"PYTHONHASHSEED": str(s), "PATH": ""}).stdout.strip()
            for s in (1, 2)}
    here = ",".join(map(str, rollout(make_agent("random", seed=7), Ep("ep-12"), n=60)))
    assert outs == {here}


def test_act_before_reset_is_clear_error():
    with pytest.raises(RuntimeError, match="before reset"):
        make_agent("random").act(OBS)


# -- handcrafted ---------------------------------------------------------------------------

def _shape(seq: list[int]) -> tuple[int, int, int]:
    """(turns, forwards, stops) and check the sequence is turns* forward* stop+."""
    i = 0
    while i < len(seq) and seq[i] in (TURN_LEFT, TURN_RIGHT):
        i += 1
    j = i
    while j < len(seq) and seq[j] == MOVE_FORWARD:
        j += 1
    assert all(a == STOP for a in seq[j:]), seq
    return i, j - i, len(seq) - j


def test_handcrafted_sequence_shape():
    agent = make_agent("handcrafted", seed=1)
    turns_seen = set()
    for k in range(300):
        seq = rollout(agent, Ep(f"e{k}"))
        turns, forwards, stops = _shape(seq)
        assert forwards == 37 and stops == 1
        assert 0 <= turns <= 24 and turns == agent.num_turns
        assert set(seq[:turns]) <= {TURN_RIGHT}
        turns_seen.add(turns)
    assert turns_seen == set(range(25))  # every heading in 0..360 deg occurs


def test_handcrafted_keeps_stopping_and_options():
    agent = make_agent("handcrafted", forward_steps=3, turn_action=TURN_LEFT, seed=0)
    seq = rollout(agent, Ep("a"), n=agent.forward_steps + 30)
    turns, forwards, stops = _shape(seq)
    assert forwards == 3 and stops == 30 - turns and set(seq[:turns]) <= {TURN_LEFT}
    with pytest.raises(ValueError, match="turn_action"):
        make_agent("handcrafted", turn_action=MOVE_FORWARD)
    with pytest.raises(ValueError, match="forward_steps"):
        make_agent("handcrafted", forward_steps=-1)


def test_handcrafted_deterministic_and_reset_restarts():
    a = make_agent("handcrafted", seed=5)
    first = rollout(a, Ep("x"), n=10)
    assert rollout(a, Ep("x")) == rollout(make_agent("handcrafted", seed=5), Ep("x"))
    assert rollout(a, Ep("x"), n=10) == first


def test_act_batch_default_loops_act():
    a = make_agent("random", seed=2)
    b = make_agent("random", seed=2)
    a.reset(Ep("z"))
    b.reset(Ep("z"))
    assert a.act_batch([OBS] * 20) == [b.act(OBS) for _ in range(20)]
    assert type(a).batched is False
