"""Activation histories of torque generators: the activation set, its file and its search vector.

A torque-driven joint has two generators, ``<joint>.extensor`` and ``<joint>.flexor``.
Each generator's activation starts at ``initial`` and follows a chain of quintic ramps
(``onset_s``, ``duration_s``, ``level``): from the level reached before the ramp to
``level`` over ``[onset, onset + duration]``, C2 at both ends (docs/model.md, "Torque
drive"). Times are seconds from the start of the simulated phase (front-foot contact);
levels lie in [0, 1]; ramps of one generator are in time order and do not overlap. A
generator the set does not name is not activated (0 throughout).

File (TOML)::

    # which joints the set drives by torque (optional: the model's own drive otherwise)
    torque_driven = ["left_knee", "right_elbow"]

    [left_knee.extensor]
    initial = 0.3
    ramps = [{onset_s = 0.0, duration_s = 0.04, level = 1.0},
             {onset_s = 0.08, duration_s = 0.03, level = 0.2}]

    [left_knee.flexor]
    initial = 0.1

A search varies a set through :class:`ActivationLayout`: for each generator in order,
``[initial, onset_1, duration_1, level_1, onset_2, ...]`` (a fixed number of ramps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np
import tomli_w

from anglesim.files import atomic_write_text, read_toml

DIRECTIONS = ("extensor", "flexor")


class ActivationError(ValueError):
    """An activation set that cannot be used; the message names the file and the generator."""


@dataclass(frozen=True)
class Ramp:
    """One quintic ramp: from the level before it to ``level`` over ``duration_s`` from ``onset_s`` (s)."""

    onset_s: float
    duration_s: float
    level: float


@dataclass(frozen=True)
class ActivationHistory:
    """A generator's activation: ``initial`` then its ramps (module docstring)."""

    initial: float = 0.0
    ramps: tuple[Ramp, ...] = ()

    def check(self, where: str) -> None:
        """Refuse levels outside [0, 1], negative durations and ramps out of order or overlapping."""
        for level, what in [(self.initial, "initial"), *((r.level, f"ramp {i + 1} level") for i, r in enumerate(self.ramps))]:
            if not (math.isfinite(level) and 0.0 <= level <= 1.0):
                raise ActivationError(f"{where}: {what} must lie in [0, 1], not {level!r}")
        end = -math.inf
        for i, r in enumerate(self.ramps):
            if not (math.isfinite(r.onset_s) and math.isfinite(r.duration_s) and r.duration_s >= 0.0):
                raise ActivationError(f"{where}: ramp {i + 1} needs a finite onset_s and a duration_s >= 0 "
                                      f"(got {r.onset_s!r}, {r.duration_s!r})")
            if r.onset_s < end - 1e-12:
                raise ActivationError(f"{where}: ramp {i + 1} starts at {r.onset_s} s, before ramp {i} ends "
                                      f"({end} s): ramps must be in time order and not overlap")
            end = r.onset_s + r.duration_s

    def arrays(self) -> tuple[float, np.ndarray]:
        """``initial`` and the ramps as an (n, 3) array (onset, duration, level)."""
        return self.initial, np.array([[r.onset_s, r.duration_s, r.level] for r in self.ramps], dtype=float).reshape(-1, 3)


class ActivationSet(Mapping[str, ActivationHistory]):
    """Activation histories by generator name (``"<joint>.extensor"``, ``"<joint>.flexor"``).

    ``torque_driven``: the joints the set drives by torque (empty: the model's own choice).
    """

    def __init__(self, histories: Mapping[str, ActivationHistory], torque_driven: Sequence[str] = (),
                 where: str = "activations"):
        self._histories = dict(histories)
        self.torque_driven = tuple(torque_driven)
        self.where = where
        for name, h in self._histories.items():
            joint, _, direction = name.rpartition(".")
            if not joint or direction not in DIRECTIONS:
                raise ActivationError(f"{where}: generator {name!r} must be '<joint>.extensor' or '<joint>.flexor'")
            h.check(f"{where}: {name}")

    def __getitem__(self, name: str) -> ActivationHistory:
        return self._histories[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._histories)

    def __len__(self) -> int:
        return len(self._histories)

    def __repr__(self) -> str:
        return f"ActivationSet({len(self)} generators, torque_driven={list(self.torque_driven)})"

    def joints(self) -> tuple[str, ...]:
        """The joints the set names, in order of first appearance."""
        return tuple(dict.fromkeys(n.rpartition(".")[0] for n in self._histories))

    def to_dict(self) -> dict[str, Any]:
        """The file's TOML structure (module docstring)."""
        raw: dict[str, Any] = {}
        if self.torque_driven:
            raw["torque_driven"] = list(self.torque_driven)
        for name, h in self._histories.items():
            joint, _, direction = name.rpartition(".")
            entry: dict[str, Any] = {"initial": h.initial}
            if h.ramps:
                entry["ramps"] = [{"onset_s": r.onset_s, "duration_s": r.duration_s, "level": r.level} for r in h.ramps]
            raw.setdefault(joint, {})[direction] = entry
        return raw


def activation_set_from_dict(raw: Mapping[str, Any], where: str = "activations") -> ActivationSet:
    """An :class:`ActivationSet` from the file's TOML structure (module docstring)."""
    driven = raw.get("torque_driven", [])
    if not isinstance(driven, list) or not all(isinstance(j, str) for j in driven):
        raise ActivationError(f"{where}: 'torque_driven' must be a list of joint names, not {driven!r}")
    histories = {}
    for joint, table in raw.items():
        if joint == "torque_driven":
            continue
        if not isinstance(table, Mapping):
            raise ActivationError(f"{where}: [{joint}] must be a table of 'extensor' and 'flexor'")
        for direction, entry in table.items():
            name = f"{joint}.{direction}"
            if direction not in DIRECTIONS or not isinstance(entry, Mapping):
                raise ActivationError(f"{where}: [{name}] must be [<joint>.extensor] or [<joint>.flexor] tables")
            unknown = sorted(set(entry) - {"initial", "ramps"})
            if unknown:
                raise ActivationError(f"{where}: [{name}] has unknown key(s) {', '.join(unknown)} (initial, ramps)")
            ramps = []
            for i, r in enumerate(entry.get("ramps", [])):
                try:
                    ramps.append(Ramp(float(r["onset_s"]), float(r["duration_s"]), float(r["level"])))
                except (KeyError, TypeError, ValueError):
                    raise ActivationError(f"{where}: [{name}] ramp {i + 1} needs numbers onset_s, duration_s and "
                                          f"level, not {r!r}") from None
            try:
                initial = float(entry.get("initial", 0.0))
            except (TypeError, ValueError):
                raise ActivationError(f"{where}: [{name}] initial must be a number, not {entry.get('initial')!r}") from None
            histories[name] = ActivationHistory(initial, tuple(ramps))
    return ActivationSet(histories, driven, where)


def load_activations(path: str | PathLike[str]) -> ActivationSet:
    """Read an activation file (module docstring)."""
    path = Path(path)
    return activation_set_from_dict(read_toml(path, ActivationError, "activation file"), where=str(path))


def write_activations(activations: ActivationSet, path: str | PathLike[str]) -> Path:
    """Write ``activations`` as an activation file; return the path."""
    path = Path(path)
    atomic_write_text(path, tomli_w.dumps(activations.to_dict()))
    return path


@dataclass(frozen=True)
class ActivationLayout:
    """How a search vector maps to an activation set: per generator (in ``generators``
    order) ``[initial, onset, duration, level] + [onset, duration, level] * (n_ramps - 1)``.

    A vector's ramps are sorted by onset and a ramp that would start before the previous
    one ends starts when it ends (so that every vector is a valid set).
    """

    generators: tuple[str, ...]
    n_ramps: int = 2
    torque_driven: tuple[str, ...] = ()

    @classmethod
    def for_joints(cls, joints: Sequence[str], n_ramps: int = 2) -> "ActivationLayout":
        """Both generators of each of ``joints``, each with ``n_ramps`` ramps; the joints torque-driven."""
        return cls(tuple(f"{j}.{d}" for j in joints for d in DIRECTIONS), n_ramps, tuple(joints))

    @property
    def per_generator(self) -> int:
        return 1 + 3 * self.n_ramps

    @property
    def size(self) -> int:
        """Entries of a search vector."""
        return self.per_generator * len(self.generators)

    def names(self) -> tuple[str, ...]:
        """Each entry's name (``left_knee.extensor.initial``, ``left_knee.extensor.ramp1.onset_s`` ...)."""
        out = []
        for g in self.generators:
            out.append(f"{g}.initial")
            for i in range(self.n_ramps):
                out += [f"{g}.ramp{i + 1}.onset_s", f"{g}.ramp{i + 1}.duration_s", f"{g}.ramp{i + 1}.level"]
        return tuple(out)

    def activations(self, x: Sequence[float]) -> ActivationSet:
        """The set a vector stands for (class docstring)."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.size,):
            raise ActivationError(f"a search vector of this layout has {self.size} entries, not {x.shape}")
        histories = {}
        for k, g in enumerate(self.generators):
            v = x[k * self.per_generator:(k + 1) * self.per_generator]
            triples = sorted((tuple(v[1 + 3 * i:4 + 3 * i]) for i in range(self.n_ramps)), key=lambda r: r[0])
            ramps, end = [], -math.inf
            for onset, duration, level in triples:
                onset = max(onset, end)
                duration = max(duration, 0.0)
                ramps.append(Ramp(float(onset), float(duration), float(min(max(level, 0.0), 1.0))))
                end = onset + duration
            histories[g] = ActivationHistory(float(min(max(v[0], 0.0), 1.0)), tuple(ramps))
        return ActivationSet(histories, self.torque_driven, "search vector")

    def vector(self, activations: ActivationSet) -> np.ndarray:
        """The vector of a set with at most ``n_ramps`` ramps a generator (missing ramps:
        zero-length ramps at the last one's end, to the level already reached)."""
        out = []
        for g in self.generators:
            h = activations.get(g, ActivationHistory())
            if len(h.ramps) > self.n_ramps:
                raise ActivationError(f"{g} has {len(h.ramps)} ramps; this layout holds {self.n_ramps}")
            out.append(h.initial)
            level = h.initial
            end = 0.0
            for r in h.ramps:
                out += [r.onset_s, r.duration_s, r.level]
                level, end = r.level, r.onset_s + r.duration_s
            for _ in range(self.n_ramps - len(h.ramps)):
                out += [end, 0.0, level]
        return np.array(out, dtype=float)

    def bounds(self, phase_s: float, max_duration_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of a vector for a phase of ``phase_s`` seconds: levels in
        [0, 1], onsets in [0, phase], durations in [0, max_duration] (default: the phase)."""
        dmax = phase_s if max_duration_s is None else max_duration_s
        lo = np.tile(np.r_[0.0, np.tile([0.0, 0.0, 0.0], self.n_ramps)], len(self.generators))
        hi = np.tile(np.r_[1.0, np.tile([phase_s, dmax, 1.0], self.n_ramps)], len(self.generators))
        return lo, hi
