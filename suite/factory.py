"""`suite.make(...)` / `suite.make_gym(...)` / `suite.make_vec(...)`: one call to an environment.

There is no submodule `suite.make` on purpose: a submodule named `make` would replace the
package function `suite.make` with the module the first time it is imported, so the second
`suite.make(...)` of a process failed. This module imports nothing heavy at import time (Hydra,
MuJoCo and Gymnasium load on the first call), so `import suite` stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

if TYPE_CHECKING:  # pragma: no cover - typing only
    from gymnasium.vector import SyncVectorEnv

    from suite.env import VLNEnv
    from suite.gym_adapter import GymVLN

GYM_ID = "MujocoVLN-v0"


def make(dataset: str = "r2r_mini", split: str = "val_seen", episodes: int | None = None,
         overrides: Sequence[str] = (), render: bool = True, build: bool = True) -> "VLNEnv":
    """A `dm_env.Environment` over the split's episodes (building the dataset if needed).

    `overrides` are Hydra overrides of the run config, e.g. ["env.sensors.depth_normalize=true"].
    `render=False` skips the renderer: observations then hold only `pose` and `instruction`
    (and `observation_spec()` says so). `build=False` refuses to build a missing dataset.
    """
    from core.config import compose_config
    from suite.env import VLNEnv, env_config
    from suite.datasets import load_split

    if isinstance(overrides, str):  # a lone string would be split into characters by Hydra
        raise ValueError(f"overrides must be a list of 'key=value' strings, got the string {overrides!r}")
    cfg = compose_config("run", [f"dataset={dataset}", f"split={split}", *overrides])
    if episodes is not None:
        if int(episodes) < 1:
            raise ValueError(f"episodes must be a positive number of episodes or None (all), got {episodes!r}")
        cfg.episodes = int(episodes)
    if not build:
        from suite.build import dataset_dir

        if not (dataset_dir(cfg) / "dataset.json").exists():
            raise FileNotFoundError(f"dataset {dataset!r} is not built: python -m suite.build dataset={dataset}")
    root, eps, gt = load_split(cfg)
    return VLNEnv(eps, root / "scenes", env_config(cfg, int(cfg.seed)), render=render, gt=gt)


def make_gym(render_mode: str | None = None, **kwargs: Any) -> "GymVLN":
    """The same environment behind the Gymnasium API (needs `pip install gymnasium`).

    `render_mode` is Gymnasium's: None (default; `render()` returns None) or "rgb_array"
    (`render()` returns the last RGB frame). Other keyword arguments go to `make`. This is the
    entry point of the registered id "MujocoVLN-v0", so `gymnasium.make("MujocoVLN-v0", ...)`
    takes the same arguments.
    """
    from suite.gym_adapter import GymVLN

    GymVLN.check_render_mode(render_mode, bool(kwargs.get("render", True)))  # before building anything
    return GymVLN(make(**kwargs), render_mode=render_mode)


def make_vec(num_envs: int, **kwargs: Any) -> "SyncVectorEnv":
    """`num_envs` copies of `make_gym(**kwargs)` as a `gymnasium.vector.SyncVectorEnv`.

    Sync (one process) because every copy holds its own MuJoCo physics and EGL renderer, which
    subprocesses would have to rebuild; `gymnasium.make_vec("MujocoVLN-v0", num_envs, vectorization_mode="async", ...)`
    gives the multi-process form. `reset(seed=s)` seeds copy i with s + i (Gymnasium's rule), so the
    copies start different episodes.
    """
    from gymnasium.vector import SyncVectorEnv

    if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
    return SyncVectorEnv([lambda: make_gym(**kwargs) for _ in range(num_envs)])


def register_gymnasium() -> bool:
    """Register "MujocoVLN-v0" with Gymnasium if it is installed; True when the id is available.

    The entry point is a string, so registering loads neither MuJoCo nor Hydra: they load when
    `gymnasium.make` builds an environment. Registering twice is a no-op.
    """
    try:
        import gymnasium
    except ImportError:
        return False
    if GYM_ID not in gymnasium.registry:
        # No max_episode_steps: the environment truncates at its own env.max_steps.
        gymnasium.register(id=GYM_ID, entry_point="suite.factory:make_gym")
    return True
