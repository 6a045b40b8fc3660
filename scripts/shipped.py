"""Exit 0 when the shipped runs already hold a queue step's evaluations, so the lanes skip it.

    python scripts/shipped.py [--rule RULE] AGENT SCHEDULE SEED [VARIANT:SPLIT ...]
    python scripts/shipped.py --released AGENT SCHEDULE [CHECKPOINT]   # its seed-0 model is released
    python scripts/shipped.py --finished CHECKPOINT       # trained through every stage
    python scripts/shipped.py --ablation NAME VARIANT SCHEDULE   # an ablation's val_unseen is shipped

A session's machine may be new, and then only what is committed is left: the released
checkpoints and ``leaderboard/released_runs/r2r_mini.jsonl`` (``python -m leaderboard.archive
action=export`` keeps only evaluations over a whole split). A model counts as done when that
file holds its runs on the contact rule asked (``--rule``: sliding, the default track, or
no_sliding) and the current dataset format (suite.build.FORMAT),
trained on dataset r2r_fulltrain of that format with this
schedule and seed (the training the runner records with every result), on each VARIANT:SPLIT
asked (default: ``default`` on val_unseen, val_seen and test for seed 0; ``seed=N`` on
val_unseen and test for seed N, what scripts/eval_vlnce.sh runs for a second seed); for seed 0,
the released checkpoint must also record that training (dataset, schedule, seed, U-Net). For an
agent without weights (random, hand-crafted, oracle) pass SCHEDULE and SEED as ``-``.

``--released``: ``agents/checkpoints/AGENT_r2r_mini.pt`` is trained through every stage and records
this training (r2r_fulltrain, SCHEDULE, seed 0); CHECKPOINT names another file of agents/checkpoints/
(WS-MGMap's model after teacher forcing, say). scripts/train_vlnce.sh releases a model the moment
it is trained, so a model released in one session is evaluated in the next one, not trained again.
``--ablation``: scripts/ablations.sh's run NAME (released as ``wsmgmap_NAME_r2r_mini.pt``, trained
on r2r_mini with SCHEDULE, seed 0) has its val_unseen run of VARIANT shipped.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import torch

from agents.checkpoint_io import checkpoint_training
from core.rules import RULES
from suite.build import FORMAT

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "leaderboard" / "released_runs" / "r2r_mini.jsonl"
CHECKPOINTS = ROOT / "agents" / "checkpoints"


def _load(checkpoint: Path) -> dict | None:
    try:
        return torch.load(checkpoint, map_location="cpu", weights_only=True)
    except Exception:   # absent, cut short or not a checkpoint: not a finished model
        return None


def _finished(saved: dict | None) -> bool:
    return saved is not None and saved["metrics"].get("stages_done") == saved["metrics"].get("stages")


def finished(checkpoint: Path) -> bool:
    """Whether a trainer's checkpoint has been through every stage of its schedule."""
    return _finished(_load(checkpoint))


def released(agent: str, schedule: str, release: str | None = None) -> bool:
    """Whether the agent's released checkpoint (``release``, default ``AGENT_r2r_mini.pt``) is
    the finished seed-0 model of this schedule."""
    saved = _load(CHECKPOINTS / (release or f"{agent}_r2r_mini.pt"))
    return _finished(saved) and [checkpoint_training(saved["config"]).get(k) for k in
                                 ("dataset", "dataset_format", "schedule", "seed")] == ["r2r_fulltrain", FORMAT, schedule, 0]


def shipped(agent: str, schedule: str | None, seed: int | None, wanted: list[tuple[str, str]],
            dataset: str = "r2r_fulltrain", release: str | None = None, rule: str = RULES[0]) -> bool:
    """Whether every (variant, split) in ``wanted`` has a shipped run under ``rule`` of this
    training (on ``dataset``); for seed 0, of the training the released checkpoint (``release``,
    default ``AGENT_r2r_mini.pt``) records."""
    if not SHIPPED.exists():
        return False
    recorded = None
    if schedule is not None and seed == 0:
        saved = _load(CHECKPOINTS / (release or f"{agent}_r2r_mini.pt"))
        if saved is None:
            return False
        recorded = checkpoint_training(saved["config"])
    have = set()
    for line in SHIPPED.read_text().splitlines():
        run = json.loads(line)
        trained = run["config"].get("trained")
        if run["agent"] != agent or run["rule"] != rule or run["config"].get("dataset_format") != FORMAT:
            continue
        if schedule is None and trained is not None:
            continue
        if schedule is not None and (trained is None or recorded not in (None, trained) or
                                     [trained.get(k) for k in ("dataset", "dataset_format", "schedule", "seed")] !=
                                     [dataset, FORMAT, schedule, seed]):
            continue
        have.add((run["variant"], run["split"]))
    return all(w in have for w in wanted)


def main(argv: list[str]) -> int:
    if argv[:1] == ["--finished"] and len(argv) == 2:
        return 0 if finished(Path(argv[1])) else 1
    if argv[:1] == ["--released"] and len(argv) in (3, 4):
        return 0 if released(*argv[1:]) else 1
    if argv[:1] == ["--ablation"] and len(argv) == 4:
        name, variant, schedule = argv[1:]
        return 0 if shipped("wsmgmap", schedule, 0, [(variant, "val_unseen")], "r2r_mini",
                            f"wsmgmap_{name}_r2r_mini.pt") else 1
    rule = RULES[0]
    if argv[:1] == ["--rule"]:
        if len(argv) < 2 or argv[1] not in RULES:
            print(f"error: --rule {argv[1] if len(argv) > 1 else ''!r}: accepted: {', '.join(RULES)}", file=sys.stderr)
            return 2
        rule, argv = argv[1], argv[2:]
    if len(argv) < 3 or argv[0].startswith("--"):
        print("usage:", "; ".join(line.split("#")[0].strip() for line in __doc__.strip().splitlines()[2:6]),
              file=sys.stderr)
        return 2
    agent, schedule, seed_text, *pairs = argv
    if (schedule == "-") != (seed_text == "-") or not (seed_text == "-" or seed_text.isdigit()):
        print(f"error: SCHEDULE {schedule!r} and SEED {seed_text!r}: both '-' (no weights) or a schedule "
              "and a whole-number seed", file=sys.stderr)
        return 2
    seed = None if seed_text == "-" else int(seed_text)
    if pairs:
        wanted = [tuple(p.split(":", 1)) for p in pairs]
        if any(len(w) != 2 for w in wanted):
            print(f"error: {' '.join(pairs)!r}: expected VARIANT:SPLIT pairs, e.g. default:val_unseen", file=sys.stderr)
            return 2
    elif seed:
        wanted = [(f"seed={seed}", "val_unseen"), (f"seed={seed}", "test")]
    else:
        wanted = [("default", s) for s in ("val_unseen", "val_seen", "test")]
    return 0 if shipped(agent, None if schedule == "-" else schedule, seed, wanted, rule=rule) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
