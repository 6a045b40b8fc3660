"""`python -m suite.train agent=seq2seq|cma|law|wsmgmap [schedule=...] [device=cpu|cuda]`

Trains a learned baseline by imitation (teacher forcing, then DAgger) with the shared trainer
in agents/trainer.py; config in suite/conf/train.yaml. Re-running the same command resumes an
interrupted run from its run_dir (checkpoint, LMDB trajectory cache, state.json).
"""

from __future__ import annotations

from typing import Any

from suite.cli import hydra_main


def eval_overrides(cfg: Any) -> list[str]:
    """The ``suite.run`` overrides that evaluate this run's checkpoint (``agent_args`` starts empty,
    hence Hydra's ``+``)."""
    return [f"agent={cfg.agent}", "split=val_unseen", f"+agent_args.checkpoint={cfg.out}"]


@hydra_main("train")
def main(cfg: Any) -> None:
    from agents.trainer import train

    m = train(cfg)
    if m.get("stopped"):
        return
    last = m["history"][-1] if m.get("history") else {}
    terms = ", ".join(f"{k} {last[k]:.4f}" for k in ("action_loss", "accuracy", "l_s", "l_o", "l_p", "l_w")
                      if isinstance(last.get(k), float) and last[k] == last[k])
    print(f"{cfg.agent} ({cfg.schedule.name}) on {cfg.dataset.name}: {m['trajectories']} cached trajectories, "
          f"final loss {last.get('loss', float('nan')):.4f} ({terms}) -> {cfg.out}")
    print(f"evaluate: python -m suite.run {' '.join(eval_overrides(cfg))}")


if __name__ == "__main__":
    main()
