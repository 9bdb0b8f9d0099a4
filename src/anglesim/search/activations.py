"""The activation parameters a match or an optimisation varies, as a search space.

Each torque generator (a torque-driven joint's extensor or flexor, SPEC §8) is activated
by chained quintic ramps: it starts at ``initial`` level, and ramp ``r`` takes it from
the level the previous one reached to ``level_r`` over ``duration_r`` seconds from its
onset. The search varies, per generator,

- ``initial``: the level at the phase's start (a bowler lands with the leg braced);
- ramp 1: ``onset`` (s from the phase's start, front-foot contact: the engine's time
  base of activations), ``duration`` (s), ``level``;
- each later ramp: ``gap`` (s after the previous ramp ended, ≥ 0, so that the chain
  stays in order whatever the search proposes), ``duration``, ``level``.

Names are ``<joint>.<direction>.initial``, ``<joint>.<direction>.<r>.onset`` (``gap``
from ramp 2), ``.duration`` and ``.level``, with ``r`` from 1. A generator's *onsets*
are its ramps' start times; shifting a generator's timing (the robustness test) moves
its first onset and with it the whole chain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from anglesim.model.activations import DIRECTIONS, ActivationHistory, ActivationSet, Ramp
from anglesim.model.parameters import ParameterError

#: Activations of a model: generator ``"<joint>.<direction>"`` -> its history.
Activations = Mapping[str, ActivationHistory]


def shifted(history: ActivationHistory, dt_s: float) -> ActivationHistory:
    """The same history ``dt_s`` later (earlier if negative)."""
    return ActivationHistory(history.initial, tuple(Ramp(r.onset_s + dt_s, r.duration_s, r.level) for r in history.ramps))


def history_dict(history: ActivationHistory) -> dict[str, Any]:
    """A history's plain form (that of an activation file's generator table)."""
    return {"initial": history.initial,
            "ramps": [{"onset_s": r.onset_s, "duration_s": r.duration_s, "level": r.level} for r in history.ramps]}


@dataclass(frozen=True)
class ScheduleBounds:
    """The bounds of the activation parameters (``[activation]`` of a match's config);
    onsets in s from the phase's start (front-foot contact)."""

    ramps: int = 2
    level: tuple[float, float] = (0.0, 1.0)
    initial: tuple[float, float] = (0.0, 1.0)
    onset_s: tuple[float, float] = (-0.05, 0.12)
    duration_s: tuple[float, float] = (0.01, 0.15)
    gap_s: tuple[float, float] = (0.0, 0.10)
    start_initial: float = 0.2
    start_ramps: tuple[tuple[float, float, float], ...] = ((0.0, 0.05, 0.8), (0.01, 0.05, 0.2))
    #: Parameters held at a value, by name (``"elbow.flexor.1.level" = 0.0``): not searched.
    fixed: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.ramps < 1:
            raise ParameterError(f"activation ramps: at least one per generator, not {self.ramps}")
        for name in ("level", "initial", "onset_s", "duration_s", "gap_s"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ParameterError(f"activation bounds of {name}: lower {lo} is above upper {hi}")

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], where: str = "[activation]") -> "ScheduleBounds":
        known = {"ramps", "level", "initial", "onset_s", "duration_s", "gap_s", "start_initial", "start_ramps", "fixed"}
        unknown = sorted(set(raw) - known)
        if unknown:
            raise ParameterError(f"{where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        values: dict[str, Any] = {}
        for k, v in raw.items():
            if k == "ramps":
                values[k] = int(v)
            elif k == "start_initial":
                values[k] = float(v)
            elif k == "fixed":
                values[k] = {str(n): float(x) for n, x in dict(v).items()}
            elif k == "start_ramps":
                values[k] = tuple(tuple(float(x) for x in r) for r in v)
            else:
                if not isinstance(v, (list, tuple)) or len(v) != 2:
                    raise ParameterError(f"{where}: {k} must be [lower, upper], not {v!r}")
                values[k] = (float(v[0]), float(v[1]))
        return cls(**values)


@dataclass(frozen=True)
class ActivationEntry:
    """One activation parameter: its name, bounds and start (SI; onsets from the phase's start)."""

    name: str
    lower: float
    upper: float
    start: float
    unit: str


def generator_names(joints: Sequence[str]) -> tuple[str, ...]:
    """The generators of the torque-driven ``joints``: extensor and flexor of each."""
    return tuple(f"{j}.{d}" for j in joints for d in DIRECTIONS)


def activation_entries(generators: Sequence[str], bounds: ScheduleBounds, start: Activations | None = None) -> list[ActivationEntry]:
    """The search's activation parameters (module docstring), starting at ``start``'s
    values where given (a match's answer, for an optimisation), else at the bounds'
    ``start_*`` values, clipped into the bounds."""
    out = []
    for g in generators:
        given = start.get(g) if start else None
        if given is not None and len(given.ramps) != bounds.ramps:
            raise ParameterError(f"activation start of {g}: {len(given.ramps)} ramps, the schedule has {bounds.ramps}")
        a0 = given.initial if given is not None else bounds.start_initial
        out.append(ActivationEntry(f"{g}.initial", *bounds.initial, _clip(a0, bounds.initial), "1"))
        end = None
        for r in range(bounds.ramps):
            if given is not None:
                ramp = given.ramps[r]
                first = ramp.onset_s if r == 0 else ramp.onset_s - end
                duration, level = ramp.duration_s, ramp.level
            else:
                s = bounds.start_ramps[min(r, len(bounds.start_ramps) - 1)]
                first, duration, level = s
            if r == 0:
                lo, hi = bounds.onset_s
                out.append(ActivationEntry(f"{g}.1.onset", lo, hi, _clip(first, (lo, hi)), "s"))
                onset = _clip(first, (lo, hi))
            else:
                out.append(ActivationEntry(f"{g}.{r + 1}.gap", *bounds.gap_s, _clip(first, bounds.gap_s), "s"))
                onset = end + _clip(first, bounds.gap_s)
            d = _clip(duration, bounds.duration_s)
            out.append(ActivationEntry(f"{g}.{r + 1}.duration", *bounds.duration_s, d, "s"))
            out.append(ActivationEntry(f"{g}.{r + 1}.level", *bounds.level, _clip(level, bounds.level), "1"))
            end = onset + d
    names = {e.name for e in out}
    unknown = sorted(set(bounds.fixed) - names)
    if unknown:
        raise ParameterError(f"activation fixed: {', '.join(unknown)} name no parameter (they are {', '.join(sorted(names))})")
    return [ActivationEntry(e.name, bounds.fixed[e.name], bounds.fixed[e.name], bounds.fixed[e.name], e.unit)
            if e.name in bounds.fixed else e for e in out]


def _clip(x: float, bounds: tuple[float, float]) -> float:
    return float(min(max(x, bounds[0]), bounds[1]))


def activations_from_values(generators: Sequence[str], ramps: int, values: Mapping[str, float]) -> ActivationSet:
    """The activation histories that named parameter values (:func:`activation_entries`) describe."""
    out = {}
    for g in generators:
        chain, end = [], None
        for r in range(1, ramps + 1):
            onset = values[f"{g}.1.onset"] if r == 1 else end + values[f"{g}.{r}.gap"]
            duration = values[f"{g}.{r}.duration"]
            chain.append(Ramp(float(onset), float(duration), float(values[f"{g}.{r}.level"])))
            end = onset + duration
        out[g] = ActivationHistory(float(values[f"{g}.initial"]), tuple(chain))
    return ActivationSet(out, where="search point")


@dataclass(frozen=True)
class Perturbation:
    """A shift of the generators' timing for the robustness test: ``shifts_s`` by generator."""

    name: str
    shifts_s: Mapping[str, float] = field(default_factory=dict)

    def apply(self, activations: Activations) -> ActivationSet:
        return ActivationSet({g: shifted(h, self.shifts_s.get(g, 0.0)) for g, h in activations.items()},
                             where=f"perturbation {self.name}")


#: The robustness test's perturbations (SPEC §8: onsets ±5 ms), each named.
PERTURBATIONS = ("none", "all_later", "all_earlier", "proximal_later", "distal_later")


def perturbations(joints: Sequence[str], shift_s: float, names: Sequence[str] = PERTURBATIONS) -> list[Perturbation]:
    """The onset perturbations of a robustness test, for ``joints`` in the model's
    parent-first order: every generator ``shift_s`` later, or earlier; the proximal half
    of the joints later and the distal half earlier (a tighter proximal-to-distal
    sequence), or the reverse. ``"none"`` is the delivery itself.

    Raises
    ------
    ParameterError
        An unknown perturbation name.
    """
    unknown = [n for n in names if n not in PERTURBATIONS]
    if unknown:
        raise ParameterError(f"unknown onset perturbation(s) {', '.join(unknown)}: choose from {', '.join(PERTURBATIONS)}")
    half = math.ceil(len(joints) / 2)
    sign = {"none": lambda k: 0.0, "all_later": lambda k: 1.0, "all_earlier": lambda k: -1.0,
            "proximal_later": lambda k: 1.0 if k < half else -1.0,
            "distal_later": lambda k: -1.0 if k < half else 1.0}
    out = []
    for n in names:
        shifts = {f"{j}.{d}": sign[n](k) * shift_s for k, j in enumerate(joints) for d in DIRECTIONS}
        out.append(Perturbation(n, shifts))
    return out


def changes(before: Activations, after: Activations) -> list[dict[str, Any]]:
    """What changed from ``before`` to ``after``, generator by generator: the first onset
    (ms), each ramp's level and the initial level, and the peak level (tidy rows)."""
    rows = []
    for g in before:
        b, a = before[g], after[g]
        joint, direction = g.rsplit(".", 1)
        rows.append({"joint": joint, "generator": direction, "quantity": "first_onset_ms",
                     "matched": 1e3 * b.ramps[0].onset_s, "optimised": 1e3 * a.ramps[0].onset_s,
                     "change": 1e3 * (a.ramps[0].onset_s - b.ramps[0].onset_s)})
        peak_b = max([b.initial, *(r.level for r in b.ramps)])
        peak_a = max([a.initial, *(r.level for r in a.ramps)])
        rows.append({"joint": joint, "generator": direction, "quantity": "peak_level", "matched": peak_b,
                     "optimised": peak_a, "change": peak_a - peak_b})
        rows.append({"joint": joint, "generator": direction, "quantity": "initial_level", "matched": b.initial,
                     "optimised": a.initial, "change": a.initial - b.initial})
        for k, (rb, ra) in enumerate(zip(b.ramps, a.ramps), start=1):
            rows.append({"joint": joint, "generator": direction, "quantity": f"ramp{k}_onset_ms",
                         "matched": 1e3 * rb.onset_s, "optimised": 1e3 * ra.onset_s,
                         "change": 1e3 * (ra.onset_s - rb.onset_s)})
            rows.append({"joint": joint, "generator": direction, "quantity": f"ramp{k}_level", "matched": rb.level,
                         "optimised": ra.level, "change": ra.level - rb.level})
    return rows
