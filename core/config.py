"""One Hydra config root for every command-line entry point.

Each CLI is `python -m PACKAGE.MODULE key=value ...`; its primary config lives in
core/conf/NAME.yaml and pulls shared groups (house, convert, ...) from the same root, so a
setting means the same thing in every command. The root sits in the bottom layer so that the
scene builder's CLIs read it without importing the suite. Resolvers that need to know the
agents (``variant_tag``, ``variant_name``) are registered by suite.cli.
"""

from __future__ import annotations

import functools
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import hydra
from omegaconf import OmegaConf

from core.rules import contact_rule

# ${range:a,b} in configs: the integers a..b-1 (house seed lists of the paper-scale dataset).
if not OmegaConf.has_resolver("range"):
    OmegaConf.register_new_resolver("range", lambda a, b: list(range(int(a), int(b))))


def _rule_name(allow_sliding: Any) -> str:
    """${rule_name:${env.allow_sliding}}: 'sliding' or 'no_sliding', the track a run is on
    (a value that is not a boolean is named as it is; the run then refuses it in one line)."""
    return contact_rule(allow_sliding) if isinstance(allow_sliding, bool) else str(allow_sliding)


if not OmegaConf.has_resolver("rule_name"):
    OmegaConf.register_new_resolver("rule_name", _rule_name)
    # ${cpu_count:}: worker processes that use the whole machine
    OmegaConf.register_new_resolver("cpu_count", lambda: max(1, len(os.sched_getaffinity(0))))

CONF_DIR = str(Path(__file__).resolve().parent / "conf")


# -- command-line values -----------------------------------------------------------------------
# Hydra parses `key=value` into YAML types without a schema, so `seed=abc` arrives as a string and
# `episodes=-1` as a valid int. Each CLI states what its keys accept (a table of rules, checked
# before anything runs); a bad value is one line naming the key and what it accepts.

@dataclass(frozen=True)
class Rule:
    """What one command-line key accepts: a description for the message and a test."""
    accepted: str
    test: Callable[[Any], bool]


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


INTEGER = Rule("an integer", _is_int)
BOOLEAN = Rule("true or false", lambda v: isinstance(v, bool))


def at_least(n: int, *, null: str | None = None) -> Rule:
    """A whole number >= n (or null, described by `null`, when given)."""
    text = f"a whole number >= {n}" + (f", or null ({null})" if null else "")
    return Rule(text, lambda v: (null is not None and v is None) or (_is_int(v) and v >= n))


def positive_number(*, below: float | None = None) -> Rule:
    """A number > 0 (and < `below`, when given)."""
    text = "a number > 0" + (f" and < {below}" if below is not None else "")
    return Rule(text, lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                and (below is None or v < below))


def one_of(*options: Any) -> Rule:
    return Rule("one of " + ", ".join(str(o) for o in options), lambda v: v in options)


def existing_path(what: str) -> Rule:
    return Rule(f"an existing {what}", lambda v: v is not None and Path(str(v)).exists())


class ArgumentError(SystemExit):
    """A bad command-line value: one line, exit status 1, no traceback."""

    def __init__(self, key: str, value: Any, accepted: str) -> None:
        super().__init__(f"error: {key}={value!r}: expected {accepted}")


def check_args(cfg: Any, rules: dict[str, Rule]) -> None:
    """Check the keys (dotted paths) of a composed config against their rules, in order."""
    for key, rule in rules.items():
        value = OmegaConf.select(cfg, key)
        if not rule.test(value):
            raise ArgumentError(key, value, rule.accepted)


def override_error(config_name: str, args: list[str]) -> str | None:
    """What Hydra would refuse in these command-line overrides (a word that is no override, an
    unknown key, an unknown group option, its own settings included), as one line, or None.
    Hydra itself prints several lines and a hint about stack traces; its flags (``--help``,
    ``-m``, ...) are left to it."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException

    for arg in args:
        if not arg.startswith(("-", "~")) and "=" not in arg:
            return f"error: {arg!r}: expected key=value (e.g. split=val_unseen), or ~key to delete one"
    overrides = [a for a in args if not a.startswith("-")]
    try:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            compose(config_name=config_name, overrides=overrides, return_hydra_config=True)
    except HydraException as exc:
        why = " ".join(str(exc).split("Config search path")[0].split())
        if exc.__cause__ is not None:
            why += f" ({' '.join(str(exc.__cause__).splitlines()[0].split())})"
        return f"error: {why}"
    return None


def file_error(exc: OSError) -> str:
    """One line for a file-system error: the path it names, then why (no traceback)."""
    why = exc.strerror or str(exc)
    if isinstance(exc, FileExistsError) and exc.filename is not None and not Path(exc.filename).is_dir():
        why = "a file; expected a folder (or a path that does not exist yet)"
    return f"error: {exc.filename}: {why}" if exc.filename is not None else f"error: {why}"


def _drop_unused_run_dir() -> None:
    """Remove the run folder Hydra made for a command that refused before writing anything into
    it (it holds only Hydra's own record, ``.hydra/``), and the parents Hydra made that are left
    empty, so a refused command leaves no trace. A folder holding anything else is kept."""
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    run_dir, cwd = Path(hc.runtime.output_dir).resolve(), Path.cwd().resolve()
    if not run_dir.is_dir() or run_dir == cwd or cwd.is_relative_to(run_dir):
        return
    if {p.name for p in run_dir.iterdir()} - {str(hc.output_subdir or "")}:
        return
    shutil.rmtree(run_dir)
    parent = run_dir.parent
    while parent != cwd and parent.is_relative_to(cwd) and not any(parent.iterdir()):
        parent.rmdir()
        parent = parent.parent


def _run_dir_error(args: list[str]) -> str | None:
    """Hydra makes ``hydra.run.dir`` before the command starts and answers a path it cannot make
    (a file, a folder it may not write in) with a traceback; this line says so first. The folder
    is made and removed again to find out, so nothing is left behind."""
    for arg in args:
        if arg.startswith("hydra.run.dir=") and "${" not in arg:
            path = Path(arg.split("=", 1)[1])
            if path.exists() and not path.is_dir():
                return f"error: hydra.run.dir={path}: a file; expected a folder (or a path that does not exist yet)"
            made = [p for p in (path, *path.parents) if not p.exists()]
            try:
                path.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                return f"error: hydra.run.dir={path}: cannot make it ({file_error(exc).removeprefix('error: ')})"
            for p in made:
                p.rmdir()
    return None


def hydra_main(config_name: str) -> Callable[[Callable[[Any], Any]], Callable[[], Any]]:
    """`@hydra_main("generate")` wraps a function taking the composed config; an override Hydra
    cannot apply ends the command with one line (:func:`override_error`), exit status 2. A
    file-system error (a path that is missing, a file where a folder belongs, no permission)
    ends it with one line naming the path (:func:`file_error`), exit status 1: these come from
    the paths a user passes, so a traceback would only hide which one."""
    def wrap(fn: Callable[[Any], Any]) -> Callable[[], Any]:
        @functools.wraps(fn)
        def guarded(cfg: Any) -> Any:
            try:
                return fn(cfg)
            except OSError as exc:
                _drop_unused_run_dir()
                raise SystemExit(file_error(exc)) from None
            except SystemExit as exc:
                if exc.code not in (0, None):
                    _drop_unused_run_dir()
                raise

        run = hydra.main(config_path=CONF_DIR, config_name=config_name, version_base=None)(guarded)

        def main() -> Any:
            import sys

            error = override_error(config_name, sys.argv[1:]) or _run_dir_error(sys.argv[1:])
            if error:
                print(error, file=sys.stderr)
                raise SystemExit(2)
            try:
                return run()
            except KeyboardInterrupt:   # Ctrl-C: what finished is on disk, and every command resumes
                print("error: interrupted; what had finished is kept: re-run the same command to resume",
                      file=sys.stderr)
                raise SystemExit(130) from None
        return main
    return wrap


def compose_config(config_name: str, overrides: list[str] | tuple[str, ...] = ()) -> Any:
    """The same config a CLI would see, for library use and tests (no Hydra run directory)."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
        return compose(config_name=config_name, overrides=list(overrides))
