"""The released mini checkpoints under agents/checkpoints: small enough to commit, loadable
without pickled code, carrying the config that trained them, and found by agent name alone
(what `python -m suite.run agent=cma` relies on)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import torch

from core.actions import ACTIONS
from suite.agents import make_agent

CHECKPOINTS = Path(__file__).resolve().parents[1] / "agents" / "checkpoints"
RELEASED_AGENTS = ("seq2seq", "cma", "law", "wsmgmap")


@dataclass
class _Episode:
    episode_id: str = "0"
    instruction_text: str = "walk past the sofa and stop at the door"
    instruction_tokens: list[int] = field(default_factory=lambda: [5, 17, 9, 40, 3, 22, 9, 31] + [0] * 192)


@pytest.mark.parametrize("path", sorted(CHECKPOINTS.glob("*.pt")), ids=lambda p: p.name)
def test_checkpoint_is_small_and_self_describing(path):
    assert path.stat().st_size < 25 * 2**20, f"{path.name}: over the 25 MB limit for committed checkpoints"
    ck = torch.load(path, map_location="cpu", weights_only=True)
    assert isinstance(ck.get("config"), dict) and ck["config"], f"{path.name}: no training config"


@pytest.mark.parametrize("path", sorted(p for p in CHECKPOINTS.glob("*.pt") if not p.name.startswith(("unet", "depth"))),
                         ids=lambda p: p.name)
def test_released_agent_finds_the_released_encoders_it_was_trained_on(path):
    """An agent's encoders must be committed files, and the very bytes it was trained on where it
    pinned them (checkpoints from before pinning record paths only)."""
    from agents.features import REPO_ROOT
    from core.io import file_sha256

    enc = torch.load(path, map_location="cpu", weights_only=True)["config"]["encoders"]
    for name in ("unet", "depth"):
        f = REPO_ROOT / enc[name]
        assert f.parent == CHECKPOINTS and f.exists(), f"{path.name}: encoders.{name} = {enc[name]} is not released"
        if "sha256" in enc:
            assert file_sha256(f) == enc["sha256"][name], f"{path.name}: {f.name} is not the {name} it was trained on"


@pytest.mark.parametrize("name", RELEASED_AGENTS)
def test_agent_loads_its_released_checkpoint_by_name_and_acts(name):
    assert (CHECKPOINTS / f"{name}_r2r_mini.pt").exists(), f"{name}: no released checkpoint"
    agent = make_agent(name)
    assert Path(agent.weights()[0]).name == f"{name}_r2r_mini.pt" and len(agent.weights()) == 3  # + encoders
    rng = np.random.default_rng(0)
    ep = _Episode()
    agent.reset(ep)
    obs = {"rgb": rng.integers(0, 255, (224, 224, 3), dtype=np.uint8),
           "depth": rng.uniform(0.3, 5.0, (224, 224, 1)).astype(np.float32),
           "instruction": np.asarray(ep.instruction_tokens, np.int32),
           "pose": np.zeros(3, np.float32)}
    for _ in range(3):
        assert agent.act(obs) in ACTIONS
