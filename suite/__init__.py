"""suite: the benchmark (task, episodes, metrics, agents registry, CLIs)."""

import os

# Offscreen rendering needs an EGL (or OSMesa) context; GLFW needs a display. Default to EGL
# when the user has not chosen, before anything imports mujoco.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"


def make(*args, **kwargs):
    """`suite.make(dataset=..., split=...)` -> dm_env.Environment (see suite.make.make)."""
    from suite.make import make as _make

    return _make(*args, **kwargs)
