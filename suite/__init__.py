"""suite: the benchmark (task, episodes, metrics, agents registry, CLIs).

`suite.make(dataset=..., split=...)` gives a dm_env.Environment, `suite.make_gym(...)` the same
behind Gymnasium's API, `suite.make_vec(num_envs, ...)` a Gymnasium vector env; with Gymnasium
installed, `import suite` also registers the id "MujocoVLN-v0" (`gymnasium.make("MujocoVLN-v0", ...)`).
"""

import os

# Offscreen rendering needs an EGL (or OSMesa) context; GLFW needs a display. Default to EGL
# when the user has not chosen, before anything imports mujoco.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

# The implementation lives in suite.factory, not in a submodule named `make`: importing a
# submodule sets the package attribute of the same name, which would replace the function.
from suite.factory import GYM_ID, make, make_gym, make_vec, register_gymnasium  # noqa: E402
import suite.cli  # noqa: E402,F401 - registers the config resolvers that look agents up by name

register_gymnasium()

__all__ = ["GYM_ID", "make", "make_gym", "make_vec"]
