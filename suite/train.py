"""`python -m suite.train agent=seq2seq|cma|law|wsmgmap [schedule=...] [device=cpu|cuda] [trainer=imitation]`

Trains a learned agent with the trainer registered under ``trainer`` (suite.agents.TRAINERS):
by default ``imitation``, the shared teacher-forcing + DAgger trainer of agents/trainer.py;
config in core/conf/train.yaml. The suite looks the trainer up by name and never imports it. Re-running the same command resumes an
interrupted run from its run_dir (checkpoint, LMDB trajectory cache, state.json).
"""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any

from core.config import BOOLEAN, INTEGER, Rule, at_least, check_args, hydra_main, one_of, positive_number
from suite.build import SPLITS
from suite.distributed import RAY_ADDRESS
from suite.oracle import EXPERTS


def eval_overrides(cfg: Any) -> list[str]:
    """The ``suite.run`` overrides that evaluate this run's checkpoint (``agent_args`` starts empty,
    hence Hydra's ``+``): its WS-MGMap options, and for a seed other than 0 the variant that
    says so and a run folder of its own."""
    from suite.agents import find_agent, seed_variant

    out = [f"agent={cfg.agent}", "split=val_unseen", f"+agent_args.checkpoint={cfg.out}"]
    agent = find_agent(str(cfg.agent))
    group = getattr(agent, "config_group", None)
    variant = agent.variant_name(dict(cfg[group])) if group and cfg.get(group) is not None else "default"
    if variant != "default":
        out += [f"{group}.{kv}" for kv in variant.split(",")]
    if int(cfg.seed):
        out += [f"variant='{seed_variant(variant, int(cfg.seed))}'", f"hydra.run.dir={cfg.run_dir}/eval_val_unseen"]
    return out


#: What `python -m suite.train` accepts, checked before anything is collected or written.
TRAIN_ARGS = {
    "seed": INTEGER, "threads": at_least(1), "device": one_of("cpu", "cuda", "auto"), "split": one_of(*SPLITS),
    "expert": one_of("auto", *EXPERTS), "cache.map_size": at_least(1 << 20),
    "env.allow_sliding": BOOLEAN, "schedule.tf.episodes": at_least(1, null="the whole pool"),
    "schedule.tf.episode_seed": Rule("a whole number, or null (the run's seed draws the episodes)",
                                     lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool))),
    "schedule.tf.epochs": at_least(0), "schedule.dagger.iterations": at_least(0),
    "schedule.dagger.episodes": at_least(1), "schedule.dagger.epochs": at_least(0),
    "schedule.dagger.p": Rule("a number in (0, 1]", lambda v: isinstance(v, (int, float)) and 0 < v <= 1),
    "schedule.collect_max_steps": at_least(1),
    "optim.lr": positive_number(), "optim.batch_size": at_least(1),
    "collect.backend": one_of("local", "ray"), "collect.ray_address": RAY_ADDRESS, "collect.workers": at_least(1),
    "resume": BOOLEAN, "stop_after_epochs": at_least(0, null="no limit"), "progress": BOOLEAN,
    "checkpoint_every_s": Rule("a number of seconds >= 0", lambda v: isinstance(v, (int, float)) and v >= 0),
    "out": Rule("the path of the checkpoint file to write (not a folder)",
                lambda v: isinstance(v, str) and bool(v) and not Path(v).is_dir()),
}


@hydra_main("train")
def main(cfg: Any) -> None:
    from core.registry import UnknownName
    from suite.agents import find_trainer

    check_args(cfg, TRAIN_ARGS)
    try:
        train = find_trainer(str(cfg.trainer))
    except UnknownName as exc:
        raise SystemExit(f"error: trainer={cfg.trainer}: {exc}") from None
    m = train(cfg)
    if m.get("stopped"):
        return
    last = m["history"][-1] if m.get("history") else {}
    terms = ", ".join(f"{k} {last[k]:.4f}" for k in ("action_loss", "accuracy", "l_s", "l_o", "l_p", "l_w")
                      if isinstance(last.get(k), float) and last[k] == last[k])
    print(f"{cfg.agent} ({cfg.schedule.name}) on {cfg.dataset.name}: {m['trajectories']} cached trajectories, "
          f"final loss {last.get('loss', float('nan')):.4f} ({terms}) -> {cfg.out}")
    print(f"evaluate: python -m suite.run {' '.join(shlex.quote(o) for o in eval_overrides(cfg))}")


if __name__ == "__main__":
    main()
