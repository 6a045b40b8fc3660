"""`suite.make(...)`: the one-call way to get an environment for a dataset split."""

from __future__ import annotations

from typing import Any

from suite.cli import compose_config


def make(dataset: str = "r2r_mini", split: str = "val_seen", episodes: int | None = None,
         overrides: list[str] | tuple[str, ...] = (), render: bool = True, build: bool = True):
    """A `dm_env.Environment` over the split's episodes (building the dataset if needed).

    `overrides` are Hydra overrides of the run config, e.g. ["env.sensors.depth_normalize=true"].
    """
    from suite.env import VLNEnv, env_config
    from suite.run import load_split

    cfg = compose_config("run", [f"dataset={dataset}", f"split={split}", *overrides])
    if episodes is not None:
        cfg.episodes = int(episodes)
    if not build:
        from suite.build import dataset_dir

        if not (dataset_dir(cfg) / "dataset.json").exists():
            raise FileNotFoundError(f"dataset {dataset!r} is not built: python -m suite.build dataset={dataset}")
    root, eps, gt = load_split(cfg)
    return VLNEnv(eps, root / "scenes", env_config(cfg, int(cfg.seed)), render=render, gt=gt)


def make_gym(**kwargs: Any):
    """The same environment behind the Gymnasium API (needs `pip install gymnasium`)."""
    from suite.gym_adapter import GymVLN

    return GymVLN(make(**kwargs))
