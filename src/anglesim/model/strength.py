"""Strength: each torque-driven joint's two generators, from a preset scaled to the athlete.

A preset (``data/strength/<name>.toml``, or a path) gives per joint the direction of
extension and, per generator, the nine parameters of Yeadon, King & Wilson (2006) with
its torques per kg of body mass; :func:`load_strength` scales them to an athlete's mass
(an assumption the preset states) and returns SI values (N m, rad/s, rad). A joint is
found by its name (``left_knee``) or, failing that, by the name less its side (``knee``).
Conventions and equations: docs/model.md, "Torque drive".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from anglesim.files import read_toml
from anglesim.model.description import ModelDescription, ModelError
#: The torque-angle forms, in the order of their engine codes (``GAUSSIAN``, ``QUADRATIC``).
TORQUE_ANGLE_FORMS = ("gaussian", "quadratic")
GAUSSIAN, QUADRATIC = 0, 1
#: The columns of a generator's parameter row in the engine (SI: N m, rad/s, rad).
T0, TMAX, OMEGA_MAX, OMEGA_C, K, AMIN, OMEGA_R, OMEGA_1, THETA_OPT, WIDTH, FORM = range(11)
GENERATOR_COLUMNS = 11
#: The eccentric-to-concentric slope ratio at omega = 0 (Yeadon, King & Wilson 2006).
SLOPE_RATIO = 4.3

DEFAULT_STRENGTH = "male_fast_bowler"
_SIDES = ("left_", "right_")


class StrengthError(ValueError):
    """A strength preset that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True)
class Generator:
    """One generator's nine parameters (SI) and its torque-angle form.

    ``T0_N_m`` isometric torque at ``theta_opt_rad``; ``Tmax_N_m`` the eccentric plateau;
    ``omega_max_rad_per_s`` and ``omega_c_rad_per_s`` the concentric hyperbola;
    ``amin``, ``omega_r_rad_per_s``, ``omega_1_rad_per_s`` the differential activation;
    ``theta_opt_rad`` and ``width_rad`` the torque-angle factor; ``k`` the eccentric to
    concentric slope ratio at zero velocity.
    """

    T0_N_m: float
    Tmax_N_m: float
    omega_max_rad_per_s: float
    omega_c_rad_per_s: float
    amin: float
    omega_r_rad_per_s: float
    omega_1_rad_per_s: float
    theta_opt_rad: float
    width_rad: float
    form: str = "gaussian"
    k: float = SLOPE_RATIO

    def row(self) -> np.ndarray:
        """The engine's parameter row (``anglesim.simulation.generators`` columns)."""
        out = np.array([self.T0_N_m, self.Tmax_N_m, self.omega_max_rad_per_s, self.omega_c_rad_per_s, self.k,
                        self.amin, self.omega_r_rad_per_s, self.omega_1_rad_per_s, self.theta_opt_rad, self.width_rad,
                        float(TORQUE_ANGLE_FORMS.index(self.form))])
        assert out.size == GENERATOR_COLUMNS
        return out


@dataclass(frozen=True)
class JointStrength:
    """A joint's generators; ``extension`` is +1 where its angle grows in extension, else -1."""

    extension: int
    extensor: Generator
    flexor: Generator


@dataclass(frozen=True)
class Strength:
    """A preset scaled to one athlete (module docstring)."""

    name: str
    source: str
    body_mass_kg: float
    joints: Mapping[str, JointStrength]
    passive_stiffness_N_m_per_rad: float
    passive_damping_N_m_s_per_rad: float
    notes: tuple[str, ...] = field(default=())

    def of(self, joint: str) -> JointStrength:
        """The generators of ``joint`` (by name, or by name less its side)."""
        if joint in self.joints:
            return self.joints[joint]
        for side in _SIDES:
            if joint.startswith(side) and joint[len(side):] in self.joints:
                return self.joints[joint[len(side):]]
        raise StrengthError(f"{self.source}: no generators for joint {joint!r} (it has "
                            f"{', '.join(self.joints)})")


def strength_path(name: str) -> Path:
    """The path of a bundled preset."""
    return Path(str(resources.files("anglesim") / "data" / "strength" / f"{name}.toml"))


def _number(entry: Mapping[str, Any], key: str, where: str, positive: bool = True) -> float:
    value = entry.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or (positive and value <= 0):
        raise StrengthError(f"{where}: '{key}' must be a {'positive ' if positive else ''}number, not {value!r}")
    return float(value)


def _generator(entry: Mapping[str, Any], defaults: Mapping[str, Any], mass: float, where: str) -> Generator:
    e = {**defaults, **entry}
    t0 = _number(e, "T0_N_m_per_kg", where) * mass
    omega_max = _number(e, "omega_max_rad_per_s", where)
    omega_c = e["omega_c_rad_per_s"] if "omega_c_rad_per_s" in e else _number(e, "omega_c_over_omega_max", where) * omega_max
    form = e.get("form", "gaussian")
    if form not in TORQUE_ANGLE_FORMS:
        raise StrengthError(f"{where}: 'form' must be one of {', '.join(TORQUE_ANGLE_FORMS)}, not {form!r}")
    amin = _number(e, "amin", where)
    if not amin <= 1.0:
        raise StrengthError(f"{where}: 'amin' must lie in (0, 1], not {amin}")
    ratio = _number(e, "Tmax_over_T0", where)
    if not ratio > 1.0:
        raise StrengthError(f"{where}: 'Tmax_over_T0' must exceed 1 (the eccentric plateau), not {ratio}")
    return Generator(t0, ratio * t0, omega_max, float(omega_c), amin, _number(e, "omega_r_rad_per_s", where),
                     _number(e, "omega_1_rad_per_s", where, positive=False),
                     math.radians(_number(e, "theta_opt_deg", where, positive=False)),
                     math.radians(_number(e, "width_deg", where)), form, float(e.get("k", SLOPE_RATIO)))


def load_strength(preset: str | PathLike[str] = DEFAULT_STRENGTH, body_mass_kg: float | None = None,
                  model: ModelDescription | None = None) -> Strength:
    """A preset scaled to ``body_mass_kg`` (default: ``model``'s athlete mass).

    Raises
    ------
    StrengthError
        A missing or malformed preset; the message names the file and the entry.
    """
    path = Path(preset)
    if not path.suffix and not path.exists():
        path = strength_path(str(preset))
    raw = read_toml(path, StrengthError, "strength preset")
    where = path.name
    if body_mass_kg is None:
        if model is None:
            raise ModelError("load_strength needs body_mass_kg or the model")
        body_mass_kg = model.athlete_mass_kg
    head = raw.get("preset", {})
    defaults = raw.get("defaults", {})
    joints = {}
    for name, entry in raw.get("joint", {}).items():
        w = f"{where}: [joint.{name}]"
        if entry.get("extension") not in (1, -1):
            raise StrengthError(f"{w}: 'extension' must be 1 or -1, not {entry.get('extension')!r}")
        for d in ("extensor", "flexor"):
            if not isinstance(entry.get(d), Mapping):
                raise StrengthError(f"{w}: the '{d}' generator is missing")
        joints[name] = JointStrength(int(entry["extension"]),
                                     _generator(entry["extensor"], defaults, body_mass_kg, f"{w}.extensor"),
                                     _generator(entry["flexor"], defaults, body_mass_kg, f"{w}.flexor"))
    if not joints:
        raise StrengthError(f"{where}: no [joint.<name>] entries")
    return Strength(str(head.get("name", path.stem)), str(path), float(body_mass_kg), joints,
                    _number(head, "passive_stiffness_N_m_per_rad", f"{where}: [preset]"),
                    _number(head, "passive_damping_N_m_s_per_rad", f"{where}: [preset]", positive=False),
                    (str(head.get("assumption", "")),))
