"""The score of a simulation against its recording: paper Eq. 7 (SPEC §5) and penalties.

``F = sqrt((F1^2 + F2^2 + F3^2 + F4^2) / 4)``, one degree counted as one per cent:

- F1: the mean of the horizontal and vertical ground-reaction-force RMS differences over
  the phase's frames, % of the recorded peak vertical force;
- F2: ``|dvx| + |dvy|`` of the athlete's mass-centre velocity at release, % of its
  recorded resultant;
- F3: the trunk orientation RMS difference over the phase, degrees;
- F4: ``|dvx| + |dvy|`` of the ball's release velocity, % of its recorded resultant.

Simulated values "at release" are taken at the simulation's release time (a fitted
per-trial value), recorded ones at the recorded release. A recording without force
plates has no F1, one without a ball marker or a given release velocity no F4: those
components are left out (``omitted``), ``F`` is the RMS of the others, and the score says
which it lacks (a study refuses to compare variants on fewer components unless told). Penalties are added to ``F``;
each is reported by name when it fires. The paper gives their triggers, not their size:
each fired penalty adds ``PENALTY_BASE`` points, and the displacement penalties one point
more per millimetre beyond their limit, so that a search is both kept out and led back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from numba import njit

from anglesim.model.trial import RecordedTrial
from anglesim.simulation.simulate import SimulationResult

# Front-foot displacement from first contact (m), and wobbling-mass displacement by group (m).
PENALTY_LIMITS = {
    "foot_vertical_m": 0.06,
    "foot_horizontal_m": 0.09,
    "wobbling_m": {"shank": 0.045, "thigh": 0.07, "trunk": 0.10},
}
PENALTY_BASE = 10.0
PENALTY_PER_MM = 1.0
DIVERGED_SCORE = 1000.0
# A foot that never moves slower than this while in contact is sliding throughout.
GRIP_SPEED_M_PER_S = 0.1


@dataclass(frozen=True)
class TrialScore:
    """The score of one simulated trial.

    Attributes
    ----------
    F1, F2, F3, F4, F : float
        Components and their RMS (% and degrees, as the paper).
    penalties : dict[str, float]
        Each penalty that fired and the points it added.
    score : float
        ``F`` plus the penalties: what a search minimises.
    """

    trial: str
    F1: float
    F2: float
    F3: float
    F4: float
    F: float
    penalties: dict[str, float] = field(default_factory=dict)
    omitted: tuple[str, ...] = ()

    @property
    def penalty(self) -> float:
        return float(sum(self.penalties.values()))

    @property
    def score(self) -> float:
        return self.F + self.penalty

    def as_dict(self) -> dict:
        return {"trial": self.trial, "F1": self.F1, "F2": self.F2, "F3": self.F3, "F4": self.F4, "F": self.F,
                "penalties": dict(self.penalties), "score": self.score, "omitted": list(self.omitted)}


COMPONENTS = ("F1", "F2", "F3", "F4")


def omitted_components(recorded: RecordedTrial) -> tuple[str, ...]:
    """The components a recording cannot give: F1 without forces, F4 without a ball release velocity."""
    out = []
    if not np.all(np.isfinite(np.asarray(recorded.grf_N, dtype=float))):
        out.append("F1")
    if not np.all(np.isfinite(np.asarray(recorded.ball_release_velocity_m_per_s, dtype=float))):
        out.append("F4")
    return tuple(out)


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def velocity_difference_percent(simulated: np.ndarray, recorded: np.ndarray) -> float:
    """``(|dvx| + |dvy|)`` as % of the recorded resultant (F2, F4)."""
    return float((abs(simulated[0] - recorded[0]) + abs(simulated[1] - recorded[1])) / math.hypot(*recorded) * 100.0)


@njit(cache=True, error_model="numpy")
def _displacement_measures(d: np.ndarray, on: np.ndarray, time_s: np.ndarray, w: np.ndarray,
                           grip_speed: float) -> tuple[float, float, bool, np.ndarray]:
    """What the displacement penalties look at, in one pass over the samples.

    ``d`` (point, sample, x/y): each contact point's displacement from where it first
    touched (x) and its compression coordinate (y), m; ``on`` (point, sample) whether
    it is in contact; ``w`` (mass, sample, x/y) each wobbling mass from its attachment.
    Returns the largest compression in contact, the largest slide in contact (m, zero if
    none), whether the foot slid throughout (three or more samples in contact, none of
    the intervals a point spent wholly in contact slower than ``grip_speed``) and each
    wobbling mass's largest distance from its attachment (m).
    """
    compression = 0.0
    slide = 0.0
    n = time_s.shape[0]
    in_contact = np.zeros(n, dtype=np.bool_)
    gripping = False
    for c in range(d.shape[0]):
        count = 0
        for k in range(n):
            if on[c, k]:
                count += 1
                compression = max(compression, -d[c, k, 1])
                slide = max(slide, abs(d[c, k, 0]))
        if count >= 3:
            for k in range(n):
                in_contact[k] = in_contact[k] or on[c, k]
                if k > 0 and on[c, k] and on[c, k - 1]:
                    if abs(d[c, k, 0] - d[c, k - 1, 0]) / (time_s[k] - time_s[k - 1]) < grip_speed:
                        gripping = True
    worst = np.zeros(w.shape[0])
    for j in range(w.shape[0]):
        largest = 0.0
        for k in range(n):
            largest = max(largest, w[j, k, 0] ** 2 + w[j, k, 1] ** 2)
        worst[j] = math.sqrt(largest)
    return compression, slide, in_contact.sum() >= 3 and not gripping, worst


def _penalties(result: SimulationResult, wobbling_groups: Mapping[str, str]) -> dict[str, float]:
    """The penalties that fire, each with the points it adds (compiled measures: this
    runs at every evaluation of a search)."""
    out: dict[str, float] = {}
    limits = PENALTY_LIMITS
    n = result.time_s.size
    names = list(result.contact_displacement_m)
    d = np.stack([result.contact_displacement_m[c] for c in names]) if names else np.zeros((0, n, 2))
    on = np.stack([result.in_contact[c] for c in names]) if names else np.zeros((0, n), dtype=bool)
    masses = list(result.wobbling_displacement_m)
    w = np.stack([result.wobbling_displacement_m[m] for m in masses]) if masses else np.zeros((0, n, 2))
    compression, slide, sliding, worst = _displacement_measures(d, on, result.time_s, w, GRIP_SPEED_M_PER_S)
    if compression > limits["foot_vertical_m"]:
        out["foot_vertical_displacement"] = PENALTY_BASE + PENALTY_PER_MM * (compression - limits["foot_vertical_m"]) * 1e3
    if slide > limits["foot_horizontal_m"]:  # after lift-off the foot is free to move
        out["foot_horizontal_displacement"] = PENALTY_BASE + PENALTY_PER_MM * (slide - limits["foot_horizontal_m"]) * 1e3
    if any(k > 1 for k in result.contact_starts.values()):
        out["bounce"] = PENALTY_BASE
    if sliding:
        out["continuous_slide"] = PENALTY_BASE
    for name, distance in zip(masses, worst.tolist()):
        group = wobbling_groups.get(name)
        limit = limits["wobbling_m"].get(group)
        if limit is not None and distance > limit:
            key = f"wobbling_{group}"
            out[key] = max(out.get(key, 0.0), PENALTY_BASE + PENALTY_PER_MM * (distance - limit) * 1e3)
    return out


def score_trial(result: SimulationResult, recorded: RecordedTrial, wobbling_groups: Mapping[str, str]) -> TrialScore:
    """Score one simulation against its recording (paper Eq. 7 plus penalties).

    Parameters
    ----------
    result : SimulationResult
        Sampled at the recording's frame times over the phase.
    recorded : RecordedTrial
    wobbling_groups : mapping wobbling-mass name -> group (shank, thigh, trunk)
    """
    omitted = omitted_components(recorded)
    if not result.success:
        return TrialScore(recorded.name, math.nan, math.nan, math.nan, math.nan, DIVERGED_SCORE,
                          {"diverged": 0.0}, omitted)
    n = min(result.time_s.size, recorded.times_s.size)
    if abs(result.time_s[0] - recorded.times_s[0]) > 1e-9 or abs(result.time_s[n - 1] - recorded.times_s[n - 1]) > 1e-9:
        raise ValueError(f"trial {recorded.name}: the simulation is not sampled at the recording's frames")
    F1 = math.nan
    if "F1" not in omitted:
        peak = float(np.max(recorded.grf_N[:n, 1]))
        f1 = 0.5 * (rms(result.grf_N[:n, 0] - recorded.grf_N[:n, 0]) + rms(result.grf_N[:n, 1] - recorded.grf_N[:n, 1]))
        F1 = f1 / peak * 100.0
    t_r = result.ball_release_time_s
    t_com = t_r if math.isfinite(t_r) and result.time_s[0] <= t_r <= result.time_s[-1] else recorded.ball_release_time_s
    F2 = velocity_difference_percent(result.com_velocity_at(t_com), recorded.com_velocity_at_release_m_per_s)
    F3 = math.degrees(rms(result.trunk_orientation_rad[:n] - recorded.trunk_orientation_rad[:n]))
    F4 = math.nan
    if "F4" not in omitted:
        release_v = result.ball_release_velocity_m_per_s
        if np.all(np.isfinite(release_v)):
            F4 = velocity_difference_percent(release_v, recorded.ball_release_velocity_m_per_s)
        else:
            F4 = 100.0  # never released within the phase: the whole release velocity is missed
    used = [v for name, v in zip(COMPONENTS, (F1, F2, F3, F4)) if name not in omitted]
    F = math.sqrt(sum(v**2 for v in used) / len(used))
    return TrialScore(recorded.name, F1, F2, F3, F4, F, _penalties(result, wobbling_groups), omitted)


def combine(scores: Sequence[TrialScore]) -> float:
    """The objective over trials fitted together: the mean of their penalised scores."""
    return float(np.mean([s.score for s in scores]))
