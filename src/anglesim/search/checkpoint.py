"""Checkpoints of long searches: written atomically, read back to resume exactly."""

from __future__ import annotations

import pickle
import time
from pathlib import Path
from typing import Any

from anglesim.files import atomic_write_bytes

FORMAT = "anglesim-search-checkpoint-1"


def write_checkpoint(path: str | Path, state: dict[str, Any]) -> None:
    """Pickle ``state`` to ``path`` through a temporary file and a rename: a crash while
    writing leaves the previous checkpoint whole."""
    atomic_write_bytes(path, pickle.dumps({"format": FORMAT, "state": state}, protocol=pickle.HIGHEST_PROTOCOL))


# What every search's state holds, and what each optimiser's adds.
FIELDS = ("optimiser", "nfev", "best_x", "best_f", "best_detail", "history", "seed", "done", "message")
OPTIMISER_FIELDS = {
    "annealing": ("x", "f", "steps", "temperature", "accepted", "sweep", "adjustment", "coordinate",
                  "temperatures_done", "ends", "rng"),
    "cma-es": ("es",),
}


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable, or not of the search being resumed."""


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The state saved by :func:`write_checkpoint`.

    Raises
    ------
    CheckpointError
        The file is missing, unreadable, or not a whole anglesim search checkpoint; the
        message names it.
    """
    path = Path(path)
    try:
        with path.open("rb") as f:
            payload = pickle.load(f)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint to resume from") from None
    except IsADirectoryError:
        raise CheckpointError(f"{path}: a folder, not a checkpoint") from None
    except OSError as exc:
        raise CheckpointError(f"{path}: the checkpoint cannot be read ({exc.strerror or exc})") from None
    except Exception as exc:  # noqa: BLE001 - unpickling garbage raises almost anything
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not an anglesim search checkpoint (format {FORMAT} expected)")
    state = payload.get("state")
    if not isinstance(state, dict):
        raise CheckpointError(f"{path}: the checkpoint holds no search state")
    missing = [k for k in FIELDS + OPTIMISER_FIELDS.get(state.get("optimiser"), ()) if k not in state]
    if missing:
        raise CheckpointError(f"{path}: the checkpoint lacks {', '.join(missing)}: it is damaged or of "
                              "another version; start afresh without --resume")
    return state


def resume_state(checkpoint: str | Path | None, optimiser: str, n_parameters: int, budget: int) -> dict[str, Any]:
    """The saved state of a search to resume, checked to be one of this optimiser and size.

    A search that stopped only because its budget ran out continues when resumed with a
    larger one.
    """
    if checkpoint is None:
        raise CheckpointError("resume needs the checkpoint to resume from")
    state = read_checkpoint(checkpoint)
    if state["optimiser"] != optimiser or len(state["best_x"]) != n_parameters:
        raise CheckpointError(f"{checkpoint}: a checkpoint of another search (a {state['optimiser']} search of "
                              f"{len(state['best_x'])} parameters, not {optimiser} of {n_parameters})")
    if state["done"] and state.get("stopped_by") == "budget" and budget > state["nfev"]:
        state["done"] = False
    return state


class Checkpointer:
    """Writes a search's state to its checkpoint now, or when ``every_s`` seconds have
    passed since the last write; does nothing without a checkpoint path."""

    def __init__(self, path: str | Path | None, every_s: float):
        self.path = path
        self.every_s = every_s
        self.last = time.monotonic()

    def save(self, state: dict[str, Any]) -> None:
        if self.path is not None:
            write_checkpoint(self.path, state)
        self.last = time.monotonic()

    def due(self) -> bool:
        return self.path is not None and time.monotonic() - self.last >= self.every_s

    def save_if_due(self, state: dict[str, Any]) -> None:
        if self.due():
            self.save(state)
