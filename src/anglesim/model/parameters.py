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

The paper prints d2 in N s/m; Eq. 1 (``d2 * ydot * |y|``) makes it N s/m², which is what
the values of its Table 2 are, read as coefficients of that equation.
A parameter file is TOML with one table per point or group::

    [toe]
    vertical_stiffness = 33566.0
"""

from __future__ import annotations

import math

from importlib import resources
from pathlib import Path
from typing import Mapping

from anglesim.files import read_toml
from anglesim.model.description import ModelDescription

CONTACT_PARAMETERS = {
    "vertical_stiffness": "N/m",
    "vertical_damping": "N s/m^2",
    "horizontal_stiffness": "1/m",
    "horizontal_damping": "s/m",
}
NATURAL_LENGTH = ("natural_length", "m")
WOBBLING_PARAMETERS = {"wobbling_stiffness": "N/m^3", "wobbling_damping": "N s/m"}
TRIAL_PARAMETERS = {
    "initial_com_velocity_x": "m/s",
    "initial_com_velocity_y": "m/s",
    "initial_trunk_angular_velocity": "rad/s",
    "ball_release_time": "s",
}


class ParameterError(ValueError):
    """A parameter set that does not fit the model; the message names the parameter."""


def shared_parameter_names(model: ModelDescription) -> tuple[str, ...]:
    """The shared viscoelastic parameters of a model, in the paper's order.

    For the bundled bowler: 12 foot coefficients, 6 wobbling coefficients and 3 natural
    lengths (21).
    """
    names = [f"{c.name}.{p}" for c in model.contact_points for p in CONTACT_PARAMETERS]
    names += [f"{g}.{p}" for g in model.wobbling_groups() for p in WOBBLING_PARAMETERS]
    names += [f"{c.name}.{NATURAL_LENGTH[0]}" for c in model.contact_points]
    return tuple(names)


def parameter_unit(name: str) -> str:
    """The SI unit of a parameter, from its name."""
    key = name.rsplit(".", 1)[-1]
    for table in (CONTACT_PARAMETERS, WOBBLING_PARAMETERS, TRIAL_PARAMETERS):
        if key in table:
            return table[key]
    if key == NATURAL_LENGTH[0]:
        return NATURAL_LENGTH[1]
    raise ParameterError(f"unknown parameter {name!r}")


def check_shared(model: ModelDescription, values: Mapping[str, float], where: str = "parameters") -> dict[str, float]:
    """Refuse a shared set with a missing, unknown or non-finite value; return a plain dict."""
    expected = shared_parameter_names(model)
    unknown = sorted(set(values) - set(expected) - set(TRIAL_PARAMETERS))
    if unknown:
        raise ParameterError(f"{where}: unknown parameter(s) {', '.join(unknown)} for model {model.name!r}")
    missing = [n for n in expected if n not in values]
    if missing:
        raise ParameterError(f"{where}: missing parameter(s) {', '.join(missing)}")
    out = {}
    for n in expected:
        v = float(values[n])
        if not v == v or v in (float("inf"), float("-inf")):
            raise ParameterError(f"{where}: {n} is not finite ({v})")
        if v < 0 and not n.endswith("natural_length"):
            raise ParameterError(f"{where}: {n} must not be negative ({v} {parameter_unit(n)})")
        out[n] = v
    return out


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
