"""The search space: named, bounded parameters with units, shared and per trial.

A space for N trials holds the model's shared viscoelastic parameters (21 for the
bundled bowler) and four per-trial values for each trial (33 for three trials, as the
paper). Its bounds come from a TOML file (``data/bounds/default.toml``: one table per
kind of parameter, overrides and fixed values per name). Vectors hold only the free
parameters; fixed ones keep their value. A kind declared ``scale = "log"`` (a stiffness
spanning orders of magnitude) is searched in the logarithm of ``value + offset``, so
that a step means a ratio, not a fixed amount; searches see only these internal
coordinates, and :meth:`ParameterSpace.values` turns them back into SI values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from anglesim.files import read_toml
from anglesim.model.description import ModelDescription
from anglesim.model.names import TrialParameterName, trial_parameter
from anglesim.model.parameters import TRIAL_PARAMETERS, ParameterError, parameter_schema
from anglesim.model.trial import TRIAL_VALUE_NAMES, RecordedTrial, TrialValues


#: A fitted value this close to a bound (a fraction of its range) is flagged: the bound,
#: not the data, may have decided it.
LIMIT_FRACTION = 0.02


def default_bounds_path() -> Path:
    return Path(str(resources.files("anglesim") / "data" / "bounds" / "default.toml"))


def load_bounds(path: str | Path | None = None) -> dict[str, Any]:
    """Read a bounds file (default: the bundled one)."""
    path = Path(path) if path is not None else default_bounds_path()
    raw = read_toml(path, ParameterError, "bounds file")
    raw["_source"] = str(path)
    return raw


@dataclass(frozen=True)
class ParameterSpace:
    """Named parameters with bounds; vectors of the free ones.

    Attributes
    ----------
    names : tuple[str, ...]
        All parameters: shared names, then ``<trial>:<per-trial name>`` for each trial.
    lower, upper, start : (n,) arrays
    fixed : (n,) bool array
    units : tuple[str, ...]
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    fixed: np.ndarray
    units: tuple[str, ...]
    trials: tuple[str, ...]
    log_offset: np.ndarray  # NaN: searched as it is; else searched as log(value + offset)

    @property
    def free_names(self) -> tuple[str, ...]:
        return tuple(n for n, f in zip(self.names, self.fixed) if not f)

    def _internal(self, x: np.ndarray) -> np.ndarray:
        log = np.isfinite(self.log_offset)
        out = np.asarray(x, dtype=float).copy()
        out[log] = np.log(out[log] + self.log_offset[log])
        return out

    def _external(self, u: np.ndarray) -> np.ndarray:
        log = np.isfinite(self.log_offset)
        out = np.asarray(u, dtype=float).copy()
        out[log] = np.exp(out[log]) - self.log_offset[log]
        return out

    @property
    def free_lower(self) -> np.ndarray:
        """Lower bounds of the free parameters, in search coordinates."""
        return self._internal(self.lower)[~self.fixed]

    @property
    def free_upper(self) -> np.ndarray:
        return self._internal(self.upper)[~self.fixed]

    @property
    def free_start(self) -> np.ndarray:
        return self._internal(self.start)[~self.fixed]

    @cached_property
    def _start_internal(self) -> np.ndarray:
        """The start in search coordinates (a search asks for it at every evaluation)."""
        return self._internal(self.start)

    def full(self, free: np.ndarray) -> np.ndarray:
        """All parameter values (SI) from a vector of the free ones (search coordinates)."""
        u = self._start_internal.copy()
        u[~self.fixed] = free
        x = self._external(u)
        # exp(log(x)) need not give x back to the last bit: keep bounds and fixed values exact
        x = np.clip(x, self.lower, self.upper)
        x[self.fixed] = self.start[self.fixed]
        return x

    def internal(self, values: np.ndarray) -> np.ndarray:
        """Search coordinates of the free parameters from all values (SI)."""
        return self._internal(values)[~self.fixed]

    def values(self, free: np.ndarray) -> dict[str, float]:
        """Named values from a vector of the free ones."""
        return dict(zip(self.names, map(float, self.full(free))))

    def split(self, free: np.ndarray) -> tuple[dict[str, float], list[TrialValues]]:
        """Shared values and each trial's own values."""
        named = self.values(free)
        shared = {k: v for k, v in named.items() if not TrialParameterName.is_per_trial(k)}
        per_trial = [TrialValues(**{p: named[trial_parameter(t, p)] for p in TRIAL_VALUE_NAMES}) for t in self.trials]
        return shared, per_trial

    def engine_values(self, free: np.ndarray, shared_names: tuple[str, ...]) -> tuple[np.ndarray, list[TrialValues]]:
        """What a simulation reads of a point: the shared vector (SI, in the order of
        ``shared_names``, the model's ``ParameterSchema.names``) and each trial's own
        values. The point changes form once (:meth:`full`); the shared vector is an index
        of it, which the engine reads as it is."""
        x = self.full(free)
        shared, trials = self._engine_index(shared_names)
        return x[shared], [TrialValues(**dict(zip(TRIAL_VALUE_NAMES, map(float, x[row])))) for row in trials]

    def _engine_index(self, shared_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        cache = self.__dict__.setdefault("_engine_indices", {})
        if shared_names not in cache:
            where = {n: k for k, n in enumerate(self.names)}
            missing = [n for n in shared_names if n not in where]
            if missing:
                raise ParameterError(f"the space has no parameter(s) {', '.join(missing)}")
            trials = np.array([[where[trial_parameter(t, p)] for p in TRIAL_VALUE_NAMES] for t in self.trials],
                              dtype=np.int64).reshape(len(self.trials), len(TRIAL_VALUE_NAMES))
            cache[shared_names] = (np.array([where[n] for n in shared_names], dtype=np.int64), trials)
        return cache[shared_names]

    def at_limits(self, free: np.ndarray, fraction: float = LIMIT_FRACTION) -> dict[str, dict[str, Any]]:
        """The free parameters within ``fraction`` of their range of a bound.

        Measured in the coordinates the search moves in (the logarithm for a log-scaled
        kind), so that "near" means the same to the search for every parameter.

        Returns
        -------
        dict name -> {"value", "limit" ("lower" or "upper"), "bound", "distance_fraction"}
            Values and bounds in SI.
        """
        u = np.asarray(free, dtype=float)
        lo, hi = self.free_lower, self.free_upper
        values = self.full(u)[~self.fixed]
        lower, upper = self.lower[~self.fixed], self.upper[~self.fixed]
        out: dict[str, dict[str, Any]] = {}
        for name, x, a, b, v, la, ub in zip(self.free_names, u, lo, hi, values, lower, upper):
            span = b - a
            if not span > 0:
                continue
            below, above = (x - a) / span, (b - x) / span
            if min(below, above) <= fraction:
                limit = "lower" if below <= above else "upper"
                out[name] = {"value": float(v), "limit": limit, "bound": float(la if limit == "lower" else ub),
                             "distance_fraction": float(max(min(below, above), 0.0))}
        return out

    def check_start(self) -> None:
        """Refuse bounds that exclude the start point or are empty, naming the parameter."""
        for n, lo, hi, s, u in zip(self.names, self.lower, self.upper, self.start, self.units):
            if not lo <= hi:
                raise ParameterError(f"bounds of {n}: lower {lo} {u} is above upper {hi} {u}")
            if not lo <= s <= hi:
                raise ParameterError(f"bounds of {n} ({lo} to {hi} {u}) exclude its start {s} {u}")


def build_space(model: ModelDescription, trials: Sequence[RecordedTrial], bounds: Mapping[str, Any] | None = None,
                shared_fixed: Mapping[str, float] | None = None, shared_start: Mapping[str, float] | None = None,
                evaluation: bool = False) -> ParameterSpace:
    """The space of a determination (shared and per-trial values free) or, with
    ``shared_fixed`` and ``evaluation=True``, of an evaluation (only the trials' own four
    values free, within the tight half-widths).

    Raises
    ------
    ParameterError
        An unknown parameter in the bounds file, a start outside its bounds.
    """
    bounds = dict(bounds) if bounds is not None else load_bounds()
    source = bounds.get("_source", "bounds")
    kinds = bounds.get("kind", {})
    overrides = bounds.get("parameter", {})
    per_trial_kinds = bounds.get("trial", {})
    schema = parameter_schema(model)
    shared = schema.names
    known = set(shared) | {trial_parameter(t.name, p) for t in trials for p in TRIAL_PARAMETERS} | set(TRIAL_PARAMETERS)
    for name in overrides:
        if name not in known:
            raise ParameterError(f"{source}: unknown parameter {name!r} in [parameter]")
    names, lower, upper, start, fixed, units, offsets = [], [], [], [], [], [], []
    for parameter in schema.shared:
        n, kind = parameter.name, parameter.kind.name
        spec = dict(kinds.get(kind, {}))
        spec.update(overrides.get(n, {}))
        if "lower" not in spec or "upper" not in spec:
            raise ParameterError(f"{source}: no bounds for {n} (add [kind.{kind}] or [parameter.\"{n}\"])")
        value = spec.get("start", 0.5 * (spec["lower"] + spec["upper"]))
        if shared_start and n in shared_start:
            value = shared_start[n]
        is_fixed = "fixed" in spec or (shared_fixed is not None and n in shared_fixed)
        if shared_fixed is not None and n in shared_fixed:
            value = shared_fixed[n]
        elif "fixed" in spec:
            value = spec["fixed"]
        names.append(n)
        lower.append(float(spec["lower"]))
        upper.append(float(spec["upper"]))
        start.append(float(value))
        fixed.append(bool(is_fixed))
        if spec.get("unit", parameter.unit) != parameter.unit:
            raise ParameterError(f"{source}: {n} is in {parameter.unit}, not {spec['unit']!r}")
        units.append(parameter.unit)
        scale = spec.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise ParameterError(f"{source}: {n}: scale must be 'linear' or 'log', not {scale!r}")
        offset = float(spec.get("log_offset", 0.0)) if scale == "log" else math.nan
        if scale == "log" and not spec["lower"] + offset > 0:
            raise ParameterError(f"{source}: {n}: a log scale needs lower + log_offset > 0")
        offsets.append(offset)
    for t in trials:
        recorded = t.values
        for p, unit in TRIAL_PARAMETERS.items():
            spec = dict(per_trial_kinds.get(p, {}))
            spec.update(overrides.get(p, {}))
            spec.update(overrides.get(trial_parameter(t.name, p), {}))
            half = spec.get("evaluation_half_width" if evaluation else "half_width")
            if half is None:
                raise ParameterError(f"{source}: no half-width for the per-trial value {p}")
            centre = recorded[p]
            names.append(trial_parameter(t.name, p))
            lower.append(centre - float(half))
            upper.append(centre + float(half))
            start.append(float(spec.get("fixed", centre)))
            fixed.append("fixed" in spec)
            units.append(unit)
            offsets.append(math.nan)
    if len({t.name for t in trials}) != len(trials):
        raise ParameterError("two trials share a name; per-trial parameters need distinct names")
    space = ParameterSpace(tuple(names), np.array(lower), np.array(upper), np.array(start), np.array(fixed),
                           tuple(units), tuple(t.name for t in trials), np.array(offsets))
    space.check_start()
    return space
