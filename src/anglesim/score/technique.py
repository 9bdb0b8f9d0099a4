"""Scores of a torque-driven simulation: how well it matches a delivery, and how fast and
how safely it bowls (SPEC §8).

Matching (``match_score``): the study's F1–F4 (``anglesim.score.score``) plus, for each
torque-driven joint ``j``, ``Jj`` = the RMS difference of its angle from the recorded one
over the scoring window, degrees (1° counted as 1 %, as F3). The components are combined
as Eq. 7 is, ``F = sqrt(mean of the squares)`` over the components the recording gives
and the joints, and the study's penalties are added: a whole-body match of the group's
reaches 3–4 %.

Optimisation (``delivery_measures``, ``constraint_checks``): the ball's release speed,
the release direction, the peak vertical and braking ground forces up to release, every
torque-driven joint's excursion beyond the anatomical range the model file names, and
the study's foot and wobbling-mass penalties. A constraint that is broken adds
``PENALTY_BASE`` (m/s, the optimisation's unit) plus ``PENALTY_PER_UNIT`` per unit of
overshoot (a degree, a per cent of a force limit), so a search is kept out and led back,
as the study's penalties do; one whose slack is within ``BINDING_*`` of its limit at the
optimum *binds*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from anglesim.score.score import COMPONENTS, PENALTY_BASE, TrialScore

#: Points a broken optimisation constraint adds per unit of overshoot (deg, % of a limit).
PENALTY_PER_UNIT = 1.0
#: A constraint binds at the optimum when its slack is at most this: 2 % of a force
#: limit, 0.2° of the release direction's tolerance, 1° of a joint's range.
BINDING_FORCE_FRACTION = 0.02
BINDING_DIRECTION_DEG = 0.2
BINDING_JOINT_DEG = 1.0


@dataclass(frozen=True)
class MatchScore:
    """The match of one torque-driven simulation to its recording.

    Attributes
    ----------
    base : TrialScore
        F1–F4 and the study's penalties (``anglesim.score.score.score_series``).
    joint_rms_deg : dict joint -> float
        Each torque-driven joint's angle RMS difference over the scoring window, degrees.
    """

    base: TrialScore
    joint_rms_deg: Mapping[str, float] = field(default_factory=dict)

    @property
    def trial(self) -> str:
        return self.base.trial

    @property
    def F1(self) -> float:
        return self.base.F1

    @property
    def F2(self) -> float:
        return self.base.F2

    @property
    def F3(self) -> float:
        return self.base.F3

    @property
    def F4(self) -> float:
        return self.base.F4

    @property
    def omitted(self) -> tuple[str, ...]:
        return self.base.omitted

    @property
    def penalties(self) -> dict[str, float]:
        return dict(self.base.penalties)

    @property
    def F(self) -> float:
        """RMS of F1–F4 (those the recording gives) and every joint's angle RMS, %."""
        if "diverged" in self.base.penalties or not math.isfinite(self.base.F):
            return self.base.F
        values = [getattr(self.base, c) for c in COMPONENTS if c not in self.base.omitted]
        values += list(self.joint_rms_deg.values())
        return math.sqrt(sum(v * v for v in values) / len(values))

    @property
    def penalty(self) -> float:
        return self.base.penalty

    @property
    def score(self) -> float:
        """``F`` plus the penalties: what a match minimises."""
        return self.F + self.penalty

    def as_dict(self) -> dict:
        return {**self.base.as_dict(), "F": self.F, "score": self.score,
                "F_angle_driven_components": self.base.F,
                "joint_rms_deg": {k: float(v) for k, v in self.joint_rms_deg.items()}}


def joint_rms_deg(simulated_rad: Mapping[str, np.ndarray], recorded_rad: Mapping[str, np.ndarray],
                  n: int) -> dict[str, float]:
    """Each joint's angle RMS difference over the first ``n`` samples, degrees.

    Raises
    ------
    KeyError
        A joint of ``recorded_rad`` the simulation does not give.
    """
    out = {}
    for joint, rec in recorded_rad.items():
        d = np.asarray(simulated_rad[joint][:n], dtype=float) - np.asarray(rec[:n], dtype=float)
        out[joint] = math.degrees(math.sqrt(float(np.mean(d * d)))) if d.size else math.nan
    return out


def match_score(base: TrialScore, simulated_rad: Mapping[str, np.ndarray], recorded_rad: Mapping[str, np.ndarray],
                n: int) -> MatchScore:
    """The match score of a simulation whose F1–F4 and penalties are ``base``."""
    if "diverged" in base.penalties:
        return MatchScore(base, {j: math.nan for j in recorded_rad})
    return MatchScore(base, joint_rms_deg(simulated_rad, recorded_rad, n))


@dataclass(frozen=True)
class DeliveryMeasures:
    """What the optimisation reads of one simulated delivery, SI.

    Attributes
    ----------
    ball_speed_m_per_s : float
        Release speed (NaN if the ball was not released).
    release_direction_rad : float
        The release velocity's angle above the forward horizontal.
    peak_vertical_N, peak_braking_N : float
        The largest vertical and braking (backward, ``-Fx``) ground force up to release.
    joint_range_rad : dict joint -> (lowest, highest)
        Each torque-driven joint's angle extremes up to release.
    study_penalties : dict
        The study's foot and wobbling-mass penalties that fired (points).
    diverged : bool
    """

    ball_speed_m_per_s: float
    release_direction_rad: float
    peak_vertical_N: float
    peak_braking_N: float
    joint_range_rad: Mapping[str, tuple[float, float]]
    study_penalties: Mapping[str, float]
    diverged: bool = False

    def as_dict(self) -> dict:
        return {"ball_speed_m_per_s": self.ball_speed_m_per_s,
                "release_direction_deg": math.degrees(self.release_direction_rad),
                "peak_vertical_N": self.peak_vertical_N, "peak_braking_N": self.peak_braking_N,
                "joint_range_deg": {j: [math.degrees(a), math.degrees(b)] for j, (a, b) in self.joint_range_rad.items()},
                "study_penalties": dict(self.study_penalties), "diverged": self.diverged}


def delivery_measures(time_s: np.ndarray, grf_N: np.ndarray, release_time_s: float, release_velocity: np.ndarray,
                      joint_angles_rad: Mapping[str, np.ndarray], study_penalties: Mapping[str, float],
                      success: bool = True) -> DeliveryMeasures:
    """The measures of a run from its arrays: samples up to the release (all, if it was
    never released) count."""
    v = np.asarray(release_velocity, dtype=float)
    if not success or not np.isfinite(v).all():
        return DeliveryMeasures(math.nan, math.nan, math.nan, math.nan, {j: (math.nan, math.nan) for j in joint_angles_rad},
                                dict(study_penalties), diverged=not success)
    upto = time_s <= release_time_s + 1e-12 if math.isfinite(release_time_s) else np.ones(time_s.size, bool)
    upto[0] = True
    fx, fy = grf_N[upto, 0], grf_N[upto, 1]
    ranges = {j: (float(np.min(q[upto])), float(np.max(q[upto]))) for j, q in joint_angles_rad.items()}
    return DeliveryMeasures(float(math.hypot(v[0], v[1])), float(math.atan2(v[1], v[0])), float(np.max(fy)),
                            float(max(0.0, np.max(-fx))), ranges, dict(study_penalties))


@dataclass(frozen=True)
class Constraints:
    """The optimisation's constraints, as a user sets them (``[optimise.constraints]``).

    Attributes
    ----------
    joint_ranges : bool
        Keep every torque-driven joint within the anatomical range the model file names.
    vertical_force_ratio, braking_force_ratio : float or None
        The peak vertical and braking ground forces allowed, as multiples of the matched
        delivery's (1.0: no more than it; None: unconstrained).
    release_direction_deg : float or None
        The release direction's largest difference from the matched one, degrees.
    study_penalties : bool
        The study's foot and wobbling-mass limits.
    """

    joint_ranges: bool = True
    vertical_force_ratio: float | None = 1.0
    braking_force_ratio: float | None = 1.0
    release_direction_deg: float | None = 2.0
    study_penalties: bool = True


@dataclass(frozen=True)
class ConstraintCheck:
    """One constraint at one delivery: its value, its limit, the slack (limit minus value,
    in ``unit``; negative when broken), whether it binds, the points it adds."""

    name: str
    value: float
    limit: float
    slack: float
    unit: str
    binding: bool
    penalty: float

    def as_dict(self) -> dict:
        return {"constraint": self.name, "value": self.value, "limit": self.limit, "slack": self.slack,
                "unit": self.unit, "binding": self.binding, "penalty": self.penalty}


def _check(name: str, value: float, limit: float, unit: str, binding_slack: float, per_unit: float) -> ConstraintCheck:
    slack = limit - value
    if not math.isfinite(slack):
        return ConstraintCheck(name, value, limit, slack, unit, False, PENALTY_BASE * 10)
    penalty = PENALTY_BASE + PENALTY_PER_UNIT * per_unit * -slack if slack < 0 else 0.0
    return ConstraintCheck(name, value, limit, slack, unit, slack <= binding_slack, penalty)


def constraint_checks(m: DeliveryMeasures, matched: DeliveryMeasures, constraints: Constraints,
                      joint_limits_rad: Mapping[str, tuple[float, float]]) -> list[ConstraintCheck]:
    """Every constraint of ``constraints`` at the delivery ``m``, against the matched
    delivery ``matched`` and the model's anatomical ranges (joint -> (lowest, highest),
    rad; joints without one are not constrained)."""
    out: list[ConstraintCheck] = []
    if constraints.vertical_force_ratio is not None:
        limit = constraints.vertical_force_ratio * matched.peak_vertical_N
        out.append(_check("peak_vertical_force", m.peak_vertical_N, limit, "N", BINDING_FORCE_FRACTION * limit,
                          100.0 / limit))
    if constraints.braking_force_ratio is not None:
        limit = constraints.braking_force_ratio * matched.peak_braking_N
        out.append(_check("peak_braking_force", m.peak_braking_N, limit, "N", BINDING_FORCE_FRACTION * limit,
                          100.0 / max(limit, 1.0)))
    if constraints.release_direction_deg is not None:
        d = math.degrees(abs(m.release_direction_rad - matched.release_direction_rad))
        out.append(_check("release_direction", d, constraints.release_direction_deg, "deg", BINDING_DIRECTION_DEG, 1.0))
    if constraints.joint_ranges:
        for joint, (lo, hi) in joint_limits_rad.items():
            if joint not in m.joint_range_rad:
                continue
            low, high = m.joint_range_rad[joint]
            out.append(_check(f"{joint}_lowest_angle", -math.degrees(low), -math.degrees(lo), "deg",
                              BINDING_JOINT_DEG, 1.0))
            out.append(_check(f"{joint}_highest_angle", math.degrees(high), math.degrees(hi), "deg",
                              BINDING_JOINT_DEG, 1.0))
    if constraints.study_penalties:
        for name, points in m.study_penalties.items():
            out.append(ConstraintCheck(f"study:{name}", points, 0.0, -points, "points", True, points))
    return out


@dataclass(frozen=True)
class OptimisationScore:
    """An optimisation's objective at one point: the worst speed over the onset
    perturbations, and the constraints at each (``checks[k]`` for perturbation ``k``).

    ``score`` = ``-worst speed`` + the penalties of the worst-penalised perturbation (m/s):
    what the search minimises. ``F`` is the worst speed itself (a fit's reports read ``F``).
    """

    trial: str
    speeds_m_per_s: tuple[float, ...]
    measures: tuple[DeliveryMeasures, ...]
    checks: tuple[tuple[ConstraintCheck, ...], ...]

    @property
    def worst_speed_m_per_s(self) -> float:
        speeds = np.asarray(self.speeds_m_per_s, dtype=float)
        return float(np.min(speeds)) if np.isfinite(speeds).all() else math.nan

    @property
    def F(self) -> float:
        return self.worst_speed_m_per_s

    @property
    def penalties(self) -> dict[str, float]:
        """Each broken constraint's points at the perturbation where it is worst."""
        out: dict[str, float] = {}
        for row in self.checks:
            for c in row:
                if c.penalty > 0:
                    out[c.name] = max(out.get(c.name, 0.0), c.penalty)
        if any(m.diverged for m in self.measures):
            out["diverged"] = PENALTY_BASE * 100
        return out

    @property
    def penalty(self) -> float:
        return max((sum(c.penalty for c in row) for row in self.checks), default=0.0) + (
            PENALTY_BASE * 100 if any(m.diverged for m in self.measures) else 0.0)

    @property
    def score(self) -> float:
        speed = self.worst_speed_m_per_s
        return (-speed if math.isfinite(speed) else 0.0) + self.penalty

    def binding(self) -> list[ConstraintCheck]:
        """The constraints that bind (or are broken) at any perturbation, each at its least slack."""
        least: dict[str, ConstraintCheck] = {}
        for row in self.checks:
            for c in row:
                if c.binding and (c.name not in least or c.slack < least[c.name].slack):
                    least[c.name] = c
        return sorted(least.values(), key=lambda c: c.name)

    def as_dict(self) -> dict:
        return {"trial": self.trial, "worst_ball_speed_m_per_s": self.worst_speed_m_per_s,
                "ball_speeds_m_per_s": list(self.speeds_m_per_s), "penalties": self.penalties, "score": self.score,
                "binding_constraints": [c.as_dict() for c in self.binding()]}


def worst_over(trial: str, measures: Sequence[DeliveryMeasures],
               matched: DeliveryMeasures | Sequence[DeliveryMeasures], constraints: Constraints,
               joint_limits_rad: Mapping[str, tuple[float, float]]) -> OptimisationScore:
    """The optimisation score of one point from its perturbed deliveries' measures, each
    checked against ``matched`` (one delivery, or the matched delivery under the same
    perturbation, one per measure: then the match itself breaks no constraint)."""
    refs = list(matched) if isinstance(matched, (list, tuple)) else [matched] * len(measures)
    if len(refs) != len(measures):
        raise ValueError(f"{len(measures)} perturbed deliveries against {len(refs)} matched ones")
    checks = tuple(tuple(constraint_checks(m, r, constraints, joint_limits_rad)) for m, r in zip(measures, refs))
    return OptimisationScore(trial, tuple(m.ball_speed_m_per_s for m in measures), tuple(measures), checks)
