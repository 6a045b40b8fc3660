"""What a command printed, as the tests of "one clear line" read it."""

from __future__ import annotations

# Lines third-party libraries print on import, never the command's own answer.
_NOISE = ("GLFW", "warnings.warn", "OpenGL_accelerate", "MUJOCO_GL=", "MuJoCo library version", "OpenGL backend")


def one_line(stderr: str) -> str:
    """The single line a refused command printed; fails the test if it printed more than one."""
    lines = [x for x in stderr.strip().splitlines() if x.strip() and not any(n in x for n in _NOISE)]
    assert len(lines) == 1, stderr
    return lines[0]


def own_output(stdout: str) -> str:
    """What a command printed on stdout less the import noise its libraries log there (the
    commands log to stdout, so dm_control's and PyOpenGL's start-up lines land there too)."""
    return "\n".join(x for x in stdout.splitlines() if x.strip() and not any(n in x for n in _NOISE))
