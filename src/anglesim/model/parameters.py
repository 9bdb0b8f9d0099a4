"""Viscoelastic and per-trial parameters: names, units, files.

Shared parameters (one set for all trials of an athlete, paper Table 2):

- per contact point ``<point>.vertical_stiffness`` (s1, N/m, Eq. 1),
  ``<point>.vertical_damping`` (d2, N s/m², Eq. 1), ``<point>.horizontal_stiffness``
  (s3, 1/m, Eq. 2), ``<point>.horizontal_damping`` (d4, s/m, Eq. 2) and
  ``<point>.natural_length`` (the vertical spring's natural length, m);
- per wobbling group ``<group>.wobbling_stiffness`` (s5, N/m³, Eq. 5) and
  ``<group>.wobbling_damping`` (d6, N s/m, Eq. 5).

Per-trial parameters: ``initial_com_velocity_x``, ``initial_com_velocity_y`` (m/s),
``initial_trunk_angular_velocity`` (rad/s), ``ball_release_time`` (s).

The kinds, their units and symbols are stated once here (:data:`CONTACT_KINDS`,
:data:`WOBBLING_KINDS`, :data:`TRIAL_KINDS`); :func:`parameter_schema` gives a model's
shared parameters with their columns in the engine's arrays.

The paper prints d2 in N s/m; Eq. 1 (``d2 * ydot * |y|``) makes it N s/m², which is what
the values of its Table 2 are, read as coefficients of that equation.
A parameter file is TOML with one table per point or group::

    [toe]
    vertical_stiffness = 33566.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Mapping

import numpy as np

from anglesim.files import read_toml
from anglesim.model.description import ModelDescription
from anglesim.model.names import value_of
from anglesim.model.trial import TRIAL_VALUE_NAMES


class ParameterError(ValueError):
    """A parameter set that does not fit the model; the message names the parameter."""


@dataclass(frozen=True)
class Kind:
    """A kind of parameter: its name, SI unit and the paper's symbol."""

    name: str
    unit: str
    symbol: str


#: Per contact point, in the columns of the engine's contact array (paper Eq. 1-2; the
#: natural length is the vertical spring's). d2 is N s/m^2: Eq. 1 is ``d2 * ydot * |y|``.
CONTACT_KINDS = (
    Kind("vertical_stiffness", "N/m", "s1"),
    Kind("vertical_damping", "N s/m^2", "d2"),
    Kind("horizontal_stiffness", "1/m", "s3"),
    Kind("horizontal_damping", "s/m", "d4"),
    Kind("natural_length", "m", "l0"),
)
NATURAL_LENGTH = CONTACT_KINDS[-1]
#: The columns of the engine's contact array.
S1, D2, S3, D4, L0 = range(len(CONTACT_KINDS))
#: Per wobbling group, in the columns of the engine's wobbling array (paper Eq. 5).
WOBBLING_KINDS = (Kind("wobbling_stiffness", "N/m^3", "s5"), Kind("wobbling_damping", "N s/m", "d6"))
#: The columns of the engine's wobbling array.
S5, D6 = range(len(WOBBLING_KINDS))
#: A trial's own values (:class:`~anglesim.model.trial.TrialValues`).
TRIAL_KINDS = tuple(Kind(n, u, "") for n, u in zip(TRIAL_VALUE_NAMES, ("m/s", "m/s", "rad/s", "s")))

#: Kind -> SI unit, for every kind of parameter and per-trial value.
UNITS = {k.name: k.unit for k in (*CONTACT_KINDS, *WOBBLING_KINDS, *TRIAL_KINDS)}
#: The per-trial values and their units (the names of :class:`~anglesim.model.trial.TrialValues`).
TRIAL_PARAMETERS = {k.name: k.unit for k in TRIAL_KINDS}


@dataclass(frozen=True)
class Parameter:
    """One shared parameter: ``<owner>.<kind>``, in row ``row`` and column ``column`` of
    the engine's contact or wobbling array."""

    name: str
    owner: str
    kind: Kind
    array: str  # "contact" or "wobbling"
    row: int
    column: int

    @property
    def unit(self) -> str:
        return self.kind.unit


@dataclass(frozen=True)
class ParameterSchema:
    """The shared parameters of a model in the paper's order, and the per-trial values.

    The paper's order: the four foot coefficients of each contact point, then the two
    of each wobbling group, then each point's natural length (21 for the bundled bowler).
    """

    model: str
    shared: tuple[Parameter, ...]
    trial: tuple[Kind, ...]
    n_contacts: int
    n_wobbling_groups: int

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.shared)

    def __getitem__(self, name: str) -> Parameter:
        for p in self.shared:
            if p.name == name:
                return p
        raise KeyError(name)

    def unit(self, name: str) -> str:
        """The SI unit of a shared parameter or a per-trial value (``<trial>:<value>`` too).

        Raises
        ------
        KeyError
            For a name that is neither.
        """
        key = value_of(name)
        for kind in self.trial:
            if kind.name == key:
                return kind.unit
        return self[name].unit

    def check(self, values: Mapping[str, float], where: str = "parameters") -> dict[str, float]:
        """Refuse a shared set with a missing, unknown, non-finite or (but for a natural
        length) negative value; return a plain dict of the shared ones.

        Raises
        ------
        ParameterError
            Naming ``where`` and the parameter.
        """
        expected = self.names
        unknown = sorted(set(values) - set(expected) - set(TRIAL_PARAMETERS))
        if unknown:
            raise ParameterError(f"{where}: unknown parameter(s) {', '.join(unknown)} for model {self.model!r}")
        missing = [n for n in expected if n not in values]
        if missing:
            raise ParameterError(f"{where}: missing parameter(s) {', '.join(missing)}")
        out = {}
        for p in self.shared:
            v = float(values[p.name])
            if not math.isfinite(v):
                raise ParameterError(f"{where}: {p.name} is not finite ({v})")
            if v < 0 and p.kind is not NATURAL_LENGTH:
                raise ParameterError(f"{where}: {p.name} must not be negative ({v} {p.unit})")
            out[p.name] = v
        return out

    def arrays(self, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """The engine's contact ``(n_contacts, 5)`` and wobbling ``(n_groups, 2)`` arrays
        (columns as :data:`CONTACT_KINDS`, :data:`WOBBLING_KINDS`) from named values."""
        v = np.array([float(values[p.name]) for p in self.shared])
        return v[self.contact_index], v[self.wobbling_index]

    def _index(self, array: str, rows: int, kinds: tuple[Kind, ...]) -> np.ndarray:
        out = np.full((rows, len(kinds)), -1, dtype=np.int64)
        for k, p in enumerate(self.shared):
            if p.array == array:
                out[p.row, p.column] = k
        return out

    @cached_property
    def contact_index(self) -> np.ndarray:
        """Where each contact point's coefficients are in the shared vector:
        ``(n_contacts, len(CONTACT_KINDS))`` ints, columns ``S1, D2, S3, D4, L0``."""
        return self._index("contact", self.n_contacts, CONTACT_KINDS)

    @cached_property
    def wobbling_index(self) -> np.ndarray:
        """Where each wobbling group's coefficients are in the shared vector:
        ``(n_groups, len(WOBBLING_KINDS))`` ints, columns ``S5, D6``."""
        return self._index("wobbling", self.n_wobbling_groups, WOBBLING_KINDS)

    @cached_property
    def _may_be_negative(self) -> np.ndarray:
        return np.array([p.kind is NATURAL_LENGTH for p in self.shared])

    def vector(self, values: Mapping[str, float], where: str = "parameters") -> np.ndarray:
        """The shared vector: every shared value in the schema's order (:attr:`names`), SI,
        checked as :meth:`check` checks a mapping. What the engine reads (through the
        compiled model's index arrays); a search's own vector holds it first."""
        checked = self.check(values, where)
        return np.array([checked[p.name] for p in self.shared])

    def check_vector(self, vector: np.ndarray, where: str = "parameters") -> np.ndarray:
        """Refuse a shared vector with a non-finite or (but for a natural length) negative
        value, naming the parameter (as :meth:`check`); return it as a float array."""
        v = np.asarray(vector, dtype=float)
        if v.shape != (len(self.shared),):
            raise ParameterError(f"{where}: {v.shape} values for the {len(self.shared)} shared parameters "
                                 f"of model {self.model!r}")
        if not (np.isfinite(v).all() and ((v >= 0.0) | self._may_be_negative).all()):
            self.check(dict(zip(self.names, map(float, v))), where)  # names the parameter
        return v


def parameter_schema(description: ModelDescription) -> ParameterSchema:
    """The shared parameters of a description (the same for every variant)."""
    points = [c.name for c in description.contact_points]
    groups = description.wobbling_groups()
    natural = NATURAL_LENGTH
    shared = [Parameter(f"{c}.{k.name}", c, k, "contact", i, col)
              for i, c in enumerate(points) for col, k in enumerate(CONTACT_KINDS[:-1])]
    shared += [Parameter(f"{g}.{k.name}", g, k, "wobbling", i, col)
               for i, g in enumerate(groups) for col, k in enumerate(WOBBLING_KINDS)]
    shared += [Parameter(f"{c}.{natural.name}", c, natural, "contact", i, len(CONTACT_KINDS) - 1)
               for i, c in enumerate(points)]
    return ParameterSchema(description.name, tuple(shared), TRIAL_KINDS, len(points), len(groups))


def shared_parameter_names(model: ModelDescription) -> tuple[str, ...]:
    """The shared viscoelastic parameters of a model, in the paper's order.

    For the bundled bowler: 12 foot coefficients, 6 wobbling coefficients and 3 natural
    lengths (21).
    """
    return parameter_schema(model).names


def parameter_unit(name: str) -> str:
    """The SI unit of a parameter, from its name."""
    key = value_of(name).rsplit(".", 1)[-1]
    if key in UNITS:
        return UNITS[key]
    raise ParameterError(f"unknown parameter {name!r}")


def check_shared(model: ModelDescription, values: Mapping[str, float], where: str = "parameters") -> dict[str, float]:
    """Refuse a shared set with a missing, unknown or non-finite value; return a plain dict
    (:meth:`ParameterSchema.check`)."""
    return parameter_schema(model).check(values, where)


def load_parameters(path: str | Path) -> dict[str, float]:
    """Read a parameter file (TOML, one table per point or group) into flat names.

    Top-level keys are taken as they are (per-trial values such as
    ``ball_release_time``).
    """
    raw = read_toml(path, ParameterError, "parameter file")
    flat: dict[str, float] = {}
    for key, value in raw.items():
        if isinstance(value, dict):
            for sub, v in value.items():
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    flat[f"{key}.{sub}"] = float(v)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            flat[key] = float(value)
    return flat


def load_trial_values(path: str | Path) -> dict[str, dict[str, float]]:
    """The per-trial values a parameter file holds: each ``[trials."NAME"]`` table (as a
    fit writes them) by trial name, and top-level ones (``ball_release_time = ...``)
    under ``""``, for any trial.

    Raises
    ------
    ParameterError
        An unknown or non-finite per-trial value, named with its file and table.
    """
    raw = read_toml(path, ParameterError, "parameter file")
    tables = raw.get("trials", {})
    if not isinstance(tables, dict) or not all(isinstance(t, dict) for t in tables.values()):
        raise ParameterError(f"{path}: [trials] must hold one table per trial, [trials.\"NAME\"]")
    found = {"": {k: v for k, v in raw.items() if k in TRIAL_PARAMETERS}} | dict(tables)
    out: dict[str, dict[str, float]] = {}
    for trial, values in found.items():
        where = f"{path}: [trials.{trial!r}]" if trial else f"{path}:"
        unknown = sorted(set(values) - set(TRIAL_PARAMETERS))
        if unknown:
            raise ParameterError(f"{where} unknown per-trial value(s) {', '.join(unknown)}; "
                                 f"known: {', '.join(TRIAL_PARAMETERS)}")
        for k, v in values.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"{where} {k} must be a finite number ({TRIAL_PARAMETERS[k]}), not {v!r}")
        if values:
            out[trial] = {k: float(v) for k, v in values.items()}
    return out


def dump_trial_values(per_trial: Mapping[str, Mapping[str, float]]) -> str:
    """Per-trial values as ``[trials."NAME"]`` tables (read back by :func:`load_trial_values`)."""
    import json

    text = ""
    for trial, values in per_trial.items():
        text += f"\n[trials.{json.dumps(trial)}]\n" + "".join(
            f"{k} = {v!r}  # {parameter_unit(k)}\n" for k, v in values.items())
    return text


def dump_parameters(values: Mapping[str, float]) -> str:
    """Write flat parameter names back as TOML tables with units in comments."""
    groups: dict[str, dict[str, float]] = {}
    top: dict[str, float] = {}
    for name, v in values.items():
        if "." in name:
            g, k = name.split(".", 1)
            groups.setdefault(g, {})[k] = v
        else:
            top[name] = v
    lines = [f"{k} = {v!r}  # {parameter_unit(k)}" for k, v in top.items()]
    for g, entries in groups.items():
        lines += ["", f"[{g}]"] + [f"{k} = {v!r}  # {parameter_unit(k)}" for k, v in entries.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def paper_parameters(variant: str) -> dict[str, float]:
    """The paper's Table 2 viscoelastic parameters for PM, HM or TM (bundled files)."""
    path = resources.files("anglesim") / "data" / "parameters" / f"paper_table2_{variant}.toml"
    return load_parameters(Path(str(path)))
