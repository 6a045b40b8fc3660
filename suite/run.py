"""`python -m suite.run agent=NAME split=SPLIT [dataset=...]`: evaluate an agent on a split.

The benchmark task, episodes and agents arrive with the benchmark issue; until the dataset
exists this command says exactly what to build first instead of failing obscurely.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from suite.cli import hydra_main


@hydra_main("run")
def main(cfg: Any) -> None:
    root = Path(cfg.data_dir) / "datasets" / str(cfg.dataset)
    if not root.exists():
        raise SystemExit(
            f"dataset {cfg.dataset!r} is not built yet ({root} does not exist).\n"
            f"The scenes stage is ready: python -m scenes.batch seeds=0-9 out={cfg.data_dir}/scenes builds houses;\n"
            f"episodes, the task and agent={cfg.agent} evaluation arrive with the benchmark (suite) stage.")
    raise SystemExit(f"evaluation of agent={cfg.agent} on split={cfg.split} is not implemented yet")


if __name__ == "__main__":
    main()
