"""Reading this project's checkpoints, with one clear error for anything else.

Every learned agent and encoder checkpoint is a plain dict ``{"state_dict", "config", ...}``
of tensors, strings and numbers, read with ``torch.load(weights_only=True)`` (no pickled code).
A file that is not one (a typo'd path, a text file, another project's pickle) must end a run
with one line naming the file, not a deserialiser traceback.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import torch

__all__ = ["read_checkpoint", "read_agent_checkpoint", "read_run_state", "checkpoint_contents", "checkpoint_unfit_for",
           "checkpoint_training", "checkpoint_words"]

def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The checkpoint at ``path``; FileNotFoundError if there is none, ValueError if the file is
    not a checkpoint this project wrote."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no checkpoint file there")
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 -- any deserialiser failure means "not a checkpoint"
        raise ValueError(f"{path}: not a checkpoint (torch.load(weights_only=True) cannot read it: "
                         f"{type(exc).__name__})") from None
    if not isinstance(ck, dict) or "state_dict" not in ck or not isinstance(ck.get("config"), dict):
        raise ValueError(f"{path}: not a checkpoint of this project (expected a dict with 'state_dict' "
                         f"and 'config')")
    weights = ck["state_dict"] if isinstance(ck["state_dict"], dict) else {}
    for name, w in weights.items():   # a diverged run's weights would run, and score, as a model
        if isinstance(w, torch.Tensor) and w.is_floating_point() and not bool(torch.isfinite(w).all()):
            raise ValueError(f"{path}: weight {name!r} holds NaN or infinite values (a diverged training?); "
                             f"not a usable checkpoint")
    return ck


def read_run_state(path: Path, what: str, keys: tuple[str, ...], expected: str, fix: str,
                   device: torch.device | str = "cpu") -> dict[str, Any]:
    """A resumable run's state file (a dict holding ``keys``); ValueError naming the file, what
    it should be (``what``, ``expected``) and the way out (``fix``) if it cannot be read or is
    not one: a run killed while writing it, or another file in its place."""
    try:
        state = torch.load(path, map_location=device, weights_only=True)
    except Exception as exc:  # noqa: BLE001 -- any deserialiser failure means "not a state file"
        raise ValueError(f"{path}: not a {what} (torch.load cannot read it: {type(exc).__name__}); {fix}") from None
    if not (isinstance(state, dict) and set(keys) <= set(state)):
        raise ValueError(f"{path}: not a {what} (expected {expected}); {fix}")
    return state


def read_agent_checkpoint(path: str | Path) -> dict[str, Any]:
    """A learned agent's checkpoint (one whose config names its policy architecture, ``arch``);
    ValueError for anything else, an encoder checkpoint included. Each agent then checks that
    the architecture is its own."""
    ck = read_checkpoint(path)
    if "arch" not in ck["config"]:
        raise ValueError(f"{path} is not an agent checkpoint (its config names no policy architecture; "
                         f"an encoder checkpoint?)")
    return ck


@contextmanager
def checkpoint_contents(path: str | Path, arch: str) -> Iterator[None]:
    """Around building a policy from a checkpoint that reads as one: a key it lacks or weights
    that do not fit the network (a hand-edited or truncated config, another code version's
    state_dict) become one ValueError naming the file, instead of a KeyError or a page of
    load_state_dict's missing keys."""
    try:
        yield
    except (KeyError, TypeError, RuntimeError) as exc:
        text = " ".join(str(exc).split())
        why = f"its config has no {exc}" if isinstance(exc, KeyError) else f"{type(exc).__name__}: {text}"
        if len(why) > 300:
            why = why[:297] + "..."
        raise ValueError(f"{path}: not a {arch} checkpoint this code can load ({why})") from exc


def checkpoint_training(config: dict[str, Any]) -> dict[str, Any]:
    """What a learned agent's checkpoint says of its training: dataset and its format (None:
    trained before formats were recorded), schedule name, seed and the frozen U-Net it read (its
    file name; two studies on different encoders differ here)."""
    sched = config.get("schedule")
    unet = (config.get("encoders") or {}).get("unet")
    return {"dataset": config.get("dataset"), "dataset_format": config.get("dataset_format"),
            "schedule": sched.get("name") if isinstance(sched, dict) else None,
            "seed": int(config.get("seed", 0)), "unet": Path(unet).stem if unet else None}


def checkpoint_words(config: dict[str, Any]) -> list[str] | None:
    """The word list a checkpoint's instruction ids index: its own record (``config.vocab``), else
    None (a checkpoint from before checkpoints carried it reads the ids of the dataset it was
    trained on)."""
    return list(config["vocab"]) if config.get("vocab") else None


def checkpoint_unfit_for(config: dict[str, Any], path: str | Path, dataset: str) -> str | None:
    """Why a learned agent's checkpoint cannot run on `dataset`, or None.

    Instruction token ids index each dataset's own sorted word list. A checkpoint whose word list
    is known (:func:`checkpoint_words`) re-tokenises the instruction text and reads any dataset;
    one without it reads the episode's ids, which mean the same words only on the dataset it was
    trained on.
    """
    trained_on = config.get("dataset")
    if checkpoint_words(config) is not None or trained_on in (None, dataset):
        return None
    return (f"{path} was trained on {trained_on} and carries no word list, so it reads {trained_on}'s "
            f"instruction token ids; evaluate it on dataset={trained_on}, or retrain it for {dataset}")
