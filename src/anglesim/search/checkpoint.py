"""Checkpoints of long searches: data, written atomically, read back to resume exactly.

A checkpoint is a JSON document: the search's state (numbers, arrays as lists of
numbers, each trial's score as its fields) and the configuration that made it. Reading
one builds nothing but numbers, strings, arrays, tuples and :class:`TrialScore`, so a
crafted file can at worst be refused; it can never run code (a pickle could). Resuming
checks the saved configuration against the search asked for and refuses another's,
naming what differs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from anglesim.files import atomic_write_bytes
from anglesim.score.score import TrialScore
from anglesim.score.technique import ConstraintCheck, DeliveryMeasures, MatchScore, OptimisationScore

#: The scores a search keeps in its state, by the tag they are saved under: a checkpoint can
#: rebuild these frozen dataclasses of numbers and names, and no other class.
SCORE_TYPES = {"trial_score": TrialScore, "match_score": MatchScore, "optimisation_score": OptimisationScore,
               "delivery_measures": DeliveryMeasures, "constraint_check": ConstraintCheck}
_TAGS = {cls: f"__{tag}__" for tag, cls in SCORE_TYPES.items()}

FORMAT = "anglesim-search-checkpoint-2"

# What every search's state holds, and what each optimiser's adds.
FIELDS = ("optimiser", "nfev", "best_x", "best_f", "best_detail", "history", "seed", "done", "message")
OPTIMISER_FIELDS = {
    "annealing": ("x", "f", "steps", "temperature", "accepted", "sweep", "adjustment", "coordinate",
                  "temperatures_done", "ends", "rng"),
    "cma-es": ("generations", "mean", "sigma"),
}


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable, or not of the search being resumed."""


# -- state as data -------------------------------------------------------------------

def to_data(value: Any) -> Any:
    """``value`` as JSON-ready data: arrays, tuples and scores tagged so that
    :func:`from_data` rebuilds them exactly (floats are written by ``repr``, which
    round-trips every double)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise TypeError(f"an array of {value.dtype} cannot be saved in a checkpoint")
        return {"__array__": value.dtype.str, "shape": list(value.shape), "data": value.ravel().tolist()}
    if type(value) in _TAGS:
        return {_TAGS[type(value)]: {f.name: to_data(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, tuple):
        return {"__tuple__": [to_data(v) for v in value]}
    if isinstance(value, list):
        return [to_data(v) for v in value]
    if isinstance(value, Mapping):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("a checkpoint's tables are keyed by names (strings)")
        return {k: to_data(v) for k, v in value.items()}
    raise TypeError(f"a {type(value).__name__} cannot be saved in a checkpoint")


def _tagged(obj: dict[str, Any]) -> Any:
    """json's object hook: rebuild what :func:`to_data` tagged, and nothing else."""
    if "__array__" in obj:
        dtype = np.dtype(obj["__array__"])
        if dtype.kind not in "biuf":
            raise ValueError(f"an array of {dtype} is not a checkpoint's")
        return np.asarray(obj["data"], dtype=dtype).reshape(obj["shape"])
    if "__tuple__" in obj:
        return tuple(obj["__tuple__"])
    for cls, tag in _TAGS.items():
        if tag in obj:
            return cls(**obj[tag])
    return obj


def from_data(text: str | bytes) -> Any:
    """The value :func:`to_data` made, from its JSON text."""
    return json.loads(text, object_hook=_tagged)


def write_checkpoint(path: str | Path, state: dict[str, Any], configuration: Mapping[str, Any] | None = None) -> None:
    """Write ``state`` and the ``configuration`` that made it to ``path`` as JSON, through
    a temporary file and a rename: a crash while writing leaves the previous checkpoint
    whole."""
    payload = {"format": FORMAT, "configuration": to_data(dict(configuration or {})), "state": to_data(state)}
    atomic_write_bytes(path, (json.dumps(payload, separators=(",", ":")) + "\n").encode("utf-8"))


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The state saved by :func:`write_checkpoint` (its configuration as ``state["configuration"]``).

    Raises
    ------
    CheckpointError
        The file is missing, unreadable, or not a whole anglesim search checkpoint; the
        message names it.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint to resume from") from None
    except IsADirectoryError:
        raise CheckpointError(f"{path}: a folder, not a checkpoint") from None
    except OSError as exc:
        raise CheckpointError(f"{path}: the checkpoint cannot be read ({exc.strerror or exc})") from None
    if data[:1] == b"\x80":
        raise CheckpointError(f"{path}: a pickle, not an anglesim search checkpoint (checkpoints are JSON: a "
                              "pickle is never loaded, since loading one can run code); start afresh without --resume")
    try:
        payload = from_data(data)
    except (ValueError, TypeError, RecursionError) as exc:  # bad JSON, UTF-8 or tagged values
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not an anglesim search checkpoint (format {FORMAT} expected)")
    state, configuration = payload.get("state"), payload.get("configuration")
    if not isinstance(state, dict) or not isinstance(configuration, dict):
        raise CheckpointError(f"{path}: the checkpoint holds no search state")
    missing = [k for k in FIELDS + OPTIMISER_FIELDS.get(state.get("optimiser"), ()) if k not in state]
    if missing:
        raise CheckpointError(f"{path}: the checkpoint lacks {', '.join(missing)}: it is damaged or of "
                              "another version; start afresh without --resume")
    state["configuration"] = configuration
    return state


# -- the configuration a checkpoint belongs to -----------------------------------------

def digest(value: Any) -> str:
    """A content hash (SHA-256, hex) of plain data: dataclasses, tables, sequences,
    arrays and numbers, the same in every process and on every run (floats by their
    exact hex form)."""
    h = hashlib.sha256()
    _feed(h, value)
    return h.hexdigest()


def _feed(h: Any, value: Any) -> None:
    if value is None or isinstance(value, (bool, str, int, np.integer)):
        h.update(f"{type(value).__name__}:{value!r};".encode())
    elif isinstance(value, (float, np.floating)):
        h.update(f"f:{float(value).hex()};".encode())
    elif isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        h.update(f"a:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes() if a.dtype.kind in "biufc" else repr(a.tolist()).encode())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        h.update(f"d:{type(value).__name__}(".encode())
        for f in dataclasses.fields(value):
            h.update(f"{f.name}=".encode())
            _feed(h, getattr(value, f.name))
        h.update(b")")
    elif isinstance(value, Mapping):
        h.update(b"{")
        for k in sorted(value, key=str):
            _feed(h, str(k))
            _feed(h, value[k])
        h.update(b"}")
    elif isinstance(value, (list, tuple, set, frozenset)):
        h.update(b"[")
        for v in (sorted(value, key=repr) if isinstance(value, (set, frozenset)) else value):
            _feed(h, v)
        h.update(b"]")
    else:
        raise TypeError(f"a {type(value).__name__} has no content hash")


#: Instants at which a trial's drive is sampled for its hash (a drive may be formulas).
DRIVE_SAMPLES = 101


#: Two trials' fingerprints agree when every sum does to this relative tolerance: an
#: engine-made (synthetic) trial's values move in their last bits with how numba compiled
#: the engine (a fresh compile against a cache load, docs/model.md), far below it.
FINGERPRINT_RTOL = 1e-9


def trial_digest(trial: Any) -> dict[str, Any]:
    """The fingerprint of what a search reads of a :class:`RecordedTrial`: its phase,
    initial conditions, recorded histories and release values, projected landmarks,
    events and mass, its drive (sampled at :data:`DRIVE_SAMPLES` instants over its span:
    a drive may be made of formulas), and the landmark layout the simulation places the
    foot by. Not its ``source`` path or the rest of its notes, so a recording folder
    that moved still resumes.

    Returns ``{"structure": hash, "sums": [...]}``: a content hash (:func:`digest`) of
    everything but the floating-point values (names, shapes, integers, strings), and of
    those values a few weighted sums per array, compared to :data:`FINGERPRINT_RTOL`
    (:func:`same_trial`), so that last-bit differences do not refuse a resume.
    """
    skip = {"source", "metadata", "spline_report", "drive", "name"}
    content = {f.name: getattr(trial, f.name) for f in dataclasses.fields(trial) if f.name not in skip}
    t = np.linspace(trial.drive.t_start, trial.drive.t_end, DRIVE_SAMPLES)
    content["drive"] = {c: tuple(np.asarray(v, dtype=float) for v in triple)
                        for c, triple in trial.drive.evaluate(t).items()}
    content["landmark_layout"] = (trial.metadata or {}).get("landmark_layout")
    sums: list[float] = []
    h = hashlib.sha256()
    _feed(h, _without_floats(content, sums))
    return {"structure": h.hexdigest(), "sums": sums}


def _without_floats(value: Any, sums: list[float]) -> Any:
    """``value`` with every float replaced by its kind and shape, the floats' sums appended
    to ``sums`` in a fixed order (each array: its sum and a sum weighted 1..2 along it)."""
    if isinstance(value, (float, np.floating)):
        sums.append(float(value))
        return "float"
    if isinstance(value, np.ndarray) and value.dtype.kind in "fc":
        a = np.asarray(value, dtype=float).ravel()
        finite = np.where(np.isfinite(a), a, 0.0)
        sums.extend([float(finite.sum()), float(finite @ np.linspace(1.0, 2.0, a.size)) if a.size else 0.0])
        return ("array", value.dtype.str, value.shape, tuple(np.flatnonzero(~np.isfinite(a)).tolist()))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__, {f.name: _without_floats(getattr(value, f.name), sums)
                                       for f in dataclasses.fields(value)})
    if isinstance(value, Mapping):
        return {str(k): _without_floats(value[k], sums) for k in sorted(value, key=str)}
    if isinstance(value, (list, tuple)):
        return tuple(_without_floats(v, sums) for v in value)
    return value


def same_trial(a: Any, b: Any) -> bool:
    """Whether two :func:`trial_digest` fingerprints are of the same trial."""
    if not (isinstance(a, Mapping) and isinstance(b, Mapping)) or a.get("structure") != b.get("structure"):
        return False
    x, y = np.asarray(a.get("sums", ()), dtype=float), np.asarray(b.get("sums", ()), dtype=float)
    scale = np.maximum(np.abs(x), np.abs(y))
    return x.shape == y.shape and bool(np.all(np.abs(x - y) <= FINGERPRINT_RTOL * scale + 1e-300))


def model_digest(model: Any) -> str:
    """The content hash of a :class:`ModelDescription`, not counting where it was read from."""
    return digest({f.name: getattr(model, f.name) for f in dataclasses.fields(model) if f.name != "source"})


def problem_configuration(problem: Any) -> dict[str, Any]:
    """What a checkpoint of ``problem``'s search must match beside the optimiser's own
    settings: variant, trials, the model's and each trial's content hash, every
    parameter's bounds, start and fixing, and the simulation's settings."""
    space = problem.space
    return {
        "variant": problem.variant,
        "trials": [t.name for t in problem.trials],
        "model": model_digest(problem.model),
        "data": {t.name: trial_digest(t) for t in problem.trials},
        "bounds": {n: [float(lo), float(hi), float(s), bool(f)]
                   for n, lo, hi, s, f in zip(space.names, space.lower, space.upper, space.start, space.fixed)},
        "simulation": {"max_step_s": problem.max_step_s, "scoring_window": problem.scoring_window,
                       "placement": problem.placement},
    }


def search_configuration(optimiser: str, seed: int, budget: int, settings: Mapping[str, Any],
                         lower: np.ndarray, upper: np.ndarray, start: np.ndarray,
                         problem: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The whole configuration of one search: its optimiser, settings, seed, budget and
    free bounds, and the ``problem``'s (:func:`problem_configuration`), whose named
    bounds replace the free ones where given."""
    out = {"optimiser": optimiser, "optimiser_settings": dict(settings), "seed": int(seed), "budget": int(budget),
           "bounds": {"lower": [float(v) for v in lower], "upper": [float(v) for v in upper],
                      "start": [float(v) for v in start]}}
    out.update(problem or {})
    return from_data(json.dumps(to_data(out)))  # as it reads back from a file, for comparison


# How each configuration entry is named in a refusal.
_NAMES = {"optimiser": "optimiser", "optimiser_settings": "optimiser settings", "seed": "seed",
          "budget": "budget", "bounds": "bounds", "variant": "variant", "trials": "trials",
          "model": "model (its content hash)", "data": "data", "simulation": "simulation settings"}


def differences(saved: Mapping[str, Any], asked: Mapping[str, Any], done: int) -> list[str]:
    """What differs between a checkpoint's configuration and the search asked for, each
    in words. A larger budget (or any not below the evaluations already done) is not a
    difference: the budget decides only where the same path ends."""
    out = []
    for key in dict.fromkeys([*saved, *asked]):
        a, b = saved.get(key), asked.get(key)
        if _same(a, b):
            continue
        if key == "budget" and isinstance(b, int) and b >= done:
            continue
        if key == "budget":
            out.append(f"budget {b} is below the {done} evaluations the checkpoint has done")
        elif key == "bounds" and isinstance(a, dict) and isinstance(b, dict):
            changed = [n for n in dict.fromkeys([*a, *b]) if not _same(a.get(n), b.get(n))]
            more = f" and {len(changed) - 3} more" if len(changed) > 3 else ""
            out.append(f"bounds of {', '.join(changed[:3])}{more}")
        elif key == "data" and isinstance(a, dict) and isinstance(b, dict):
            changed = [n for n in b if n in a and not same_trial(a[n], b[n])]
            if changed:
                out.append(f"data of {', '.join(changed)} (its content hash)")
            elif a.keys() != b.keys():
                out.append("data")
        elif key in ("model", "data"):
            out.append(_NAMES[key])
        else:
            out.append(f"{_NAMES.get(key, key)} {_short(b)} (the checkpoint's: {_short(a)})")
    return out


def _same(a: Any, b: Any) -> bool:
    """Equal as written (so NaN bounds compare equal to themselves)."""
    return json.dumps(to_data(a), sort_keys=True) == json.dumps(to_data(b), sort_keys=True)


def _short(value: Any) -> str:
    text = ", ".join(map(str, value)) if isinstance(value, list) else str(value)
    return text if len(text) <= 80 else text[:77] + "..."


def resume_state(checkpoint: str | Path | None, configuration: Mapping[str, Any]) -> dict[str, Any]:
    """The saved state of a search to resume, checked to be of ``configuration``
    (:func:`search_configuration`).

    A search that stopped only because its budget ran out continues when resumed with a
    larger one.

    Raises
    ------
    CheckpointError
        No checkpoint, or one of another configuration: the message names each difference.
    """
    if checkpoint is None:
        raise CheckpointError("resume needs the checkpoint to resume from")
    state = read_checkpoint(checkpoint)
    saved = state.pop("configuration")
    different = differences(saved, configuration, int(state["nfev"]))
    if different:
        raise CheckpointError(f"{checkpoint}: a checkpoint of another search: {'; '.join(different)}; give the "
                              "configuration it was made with, or start afresh without --resume")
    budget = configuration["budget"]
    if state["done"] and state.get("stopped_by") == "budget" and budget > state["nfev"]:
        state["done"] = False
    return state


class Checkpointer:
    """Writes a search's state and configuration to its checkpoint now, or when
    ``every_s`` seconds have passed since the last write; does nothing without a
    checkpoint path."""

    def __init__(self, path: str | Path | None, every_s: float, configuration: Mapping[str, Any] | None = None):
        self.path = path
        self.every_s = every_s
        self.configuration = dict(configuration or {})
        self.last = time.monotonic()

    def save(self, state: dict[str, Any]) -> None:
        if self.path is not None:
            write_checkpoint(self.path, state, self.configuration)
        self.last = time.monotonic()

    def due(self) -> bool:
        return self.path is not None and time.monotonic() - self.last >= self.every_s

    def save_if_due(self, state: dict[str, Any]) -> None:
        if self.due():
            self.save(state)


__all__ = ["CheckpointError", "Checkpointer", "differences", "digest", "from_data", "model_digest",
           "problem_configuration", "read_checkpoint", "resume_state", "search_configuration", "to_data",
           "trial_digest", "write_checkpoint"]
