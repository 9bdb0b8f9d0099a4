"""The score of a simulation against its recording: paper Eq. 7 (SPEC §5) and penalties.

``F = sqrt((F1^2 + F2^2 + F3^2 + F4^2) / 4)``, one degree counted as one per cent:

- F1: the mean of the horizontal and vertical ground-reaction-force RMS differences over
  front-foot contact to ball release, % of the recorded peak vertical force there;
- F2: ``|dvx| + |dvy|`` of the athlete's mass-centre velocity at release, % of its
  recorded resultant;
- F3: the trunk orientation RMS difference over front-foot contact to ball release, degrees;
- F4: ``|dvx| + |dvy|`` of the ball's release velocity, % of its recorded resultant.

Where the paper leaves a choice, this is what is compared (README, "The score"):

- the window of F1 and F3 is the recording's frames from front-foot contact to the
  recorded (lab) release frame, inclusive: a fixed set of frames, so that the score does
  not jump as a fitted release time crosses a frame (``window="phase"`` scores the whole
  simulated phase instead, to release + 10 frames, as earlier versions did);
- F2 compares recording and simulation at the same instant, the simulation's release
  time (a fitted per-trial value): the recorded mass-centre velocity is interpolated
  there between its frames (it is a quintic spline's, smooth at the frame scale);
- F4 compares them at the same instant too: the recorded release velocity is the mean
  over the ten frames after the lab's release, which for a ball in free flight is its
  velocity at the middle of those frames (``recorded.events["ball_release_velocity"]``,
  the release itself where a recording gives an instantaneous velocity); the simulated
  ball's free flight (its release velocity and gravity) is taken at that instant.

A recording without force plates has no F1, one without a ball marker or a given release
velocity no F4: those components are left out (``omitted``), ``F`` is the RMS of the
others, and the score says which it lacks (a study refuses to compare variants on fewer
components unless told). Penalties are added to ``F``;
each is reported by name when it fires. The paper gives their triggers, not their size:
each fired penalty adds ``PENALTY_BASE`` points, and the displacement penalties one point
more per millimetre beyond their limit, so that a search is both kept out and led back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numba import njit

from anglesim.model.compiled import PenaltyLimits
from anglesim.model.trial import RecordedTrial
from anglesim.simulation.simulate import SimulationResult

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
    if not np.isfinite(np.asarray(recorded.grf_N, dtype=float)).all():
        out.append("F1")
    if not np.isfinite(np.asarray(recorded.ball_release_velocity_m_per_s, dtype=float)).all():
        out.append("F4")
    return tuple(out)


def rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


#: numpy sums blocks of up to this many elements with eight running sums (pairwise above).
_NUMPY_SUM_BLOCK = 128


@njit(cache=True, nogil=True, error_model="numpy")
def _rms_difference_block(a: np.ndarray, b: np.ndarray, n: int) -> float:
    """``rms(a[:n] - b[:n])`` for ``n <= 128``, with the sum in numpy's own order (eight
    running sums, combined pairwise, then the rest), so that it is numpy's to the bit."""
    sq = np.empty(n)
    for k in range(n):
        d = a[k] - b[k]
        sq[k] = d * d
    if n < 8:
        total = 0.0
        for k in range(n):
            total += sq[k]
        return math.sqrt(total / n)
    r0, r1, r2, r3, r4, r5, r6, r7 = sq[0], sq[1], sq[2], sq[3], sq[4], sq[5], sq[6], sq[7]
    i = 8
    while i < n - n % 8:
        r0 += sq[i]
        r1 += sq[i + 1]
        r2 += sq[i + 2]
        r3 += sq[i + 3]
        r4 += sq[i + 4]
        r5 += sq[i + 5]
        r6 += sq[i + 6]
        r7 += sq[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += sq[i]
        i += 1
    return math.sqrt(total / n)


def rms_difference(a: np.ndarray, b: np.ndarray, n: int) -> float:
    """``rms(a[:n] - b[:n])``: compiled for the windows of motion capture (a search asks
    at every evaluation), numpy's own arithmetic to the bit; numpy itself above 128 samples."""
    if 0 < n <= _NUMPY_SUM_BLOCK:
        return _rms_difference_block(a, b, n)
    return rms(a[:n] - b[:n])


def velocity_difference_percent(simulated: np.ndarray, recorded: np.ndarray) -> float:
    """``(|dvx| + |dvy|)`` as % of the recorded resultant (F2, F4)."""
    return float((abs(simulated[0] - recorded[0]) + abs(simulated[1] - recorded[1])) / math.hypot(*recorded) * 100.0)


@njit(cache=True, nogil=True, error_model="numpy")
def _displacement_measures(d: np.ndarray, on: np.ndarray, time_s: np.ndarray, w: np.ndarray,
                           grip_speed: float) -> tuple[float, float, bool, np.ndarray]:
    """What the displacement penalties look at, in one pass over the samples (a search
    asks at every evaluation).

    ``d`` (point, sample, x/y): each contact point's displacement from where it first
    touched (x) and its compression coordinate (y), m; ``on`` (point, sample): whether it
    is in contact; ``w`` (mass, sample, x/y): each wobbling mass from its attachment, m.
    Returns the largest compression in contact (m; a sample out of contact counts as
    zero), the largest slide in contact (m, zero if none), whether the foot slid
    throughout (three or more samples in contact, none of the intervals a point spent
    wholly in contact slower than ``grip_speed``, m/s) and each wobbling mass's largest
    distance from its attachment (m). Operation for operation the numpy expressions
    this replaced (no fast-math licence), so the values are the same to the bit.
    """
    n = time_s.shape[0]
    compression = 0.0
    slide = 0.0
    in_contact = np.zeros(n, dtype=np.bool_)
    gripping = False
    for c in range(d.shape[0]):
        deepest = -np.inf
        count = 0
        for k in range(n):
            x = -d[c, k, 1] if on[c, k] else 0.0
            if x > deepest or x != x:
                deepest = x
            if on[c, k]:
                count += 1
                slide = max(slide, abs(d[c, k, 0]))
        if c == 0 or deepest > compression:
            compression = deepest
        if count >= 3:
            for k in range(n):
                in_contact[k] = in_contact[k] or on[c, k]
                if k > 0 and on[c, k] and on[c, k - 1]:
                    if abs(d[c, k, 0] - d[c, k - 1, 0]) / (time_s[k] - time_s[k - 1]) < grip_speed:
                        gripping = True
    worst = np.zeros(w.shape[0])
    for j in range(w.shape[0]):
        largest = -np.inf
        for k in range(n):
            r = math.sqrt(w[j, k, 0] * w[j, k, 0] + w[j, k, 1] * w[j, k, 1])
            if r > largest or r != r:
                largest = r
        worst[j] = largest
    return compression, slide, in_contact.sum() >= 3 and not gripping, worst


def _stacked(result: SimulationResult, name: str, shape: tuple[int, ...], dtype=float) -> np.ndarray:
    """A result's series ``name`` (point, sample, ...): the engine's own array where the
    result carries it, else the dict's values stacked."""
    if result.stacked is not None:
        a = result.stacked[name]
        return a.transpose(1, 0, *range(2, a.ndim))
    series = getattr(result, name)
    return np.stack(list(series.values())) if series else np.zeros((0, result.time_s.size, *shape), dtype=dtype)


def _penalties(result: SimulationResult, limits: PenaltyLimits) -> dict[str, float]:
    out: dict[str, float] = {}
    compression, slide, sliding, worst = _displacement_measures(
        _stacked(result, "contact_displacement_m", (2,)), _stacked(result, "in_contact", (), bool), result.time_s,
        _stacked(result, "wobbling_displacement_m", (2,)), GRIP_SPEED_M_PER_S)
    if compression > limits.foot_vertical_m:
        out["foot_vertical_displacement"] = PENALTY_BASE + PENALTY_PER_MM * (compression - limits.foot_vertical_m) * 1e3
    if slide > limits.foot_horizontal_m:  # after lift-off the foot is free to move
        out["foot_horizontal_displacement"] = PENALTY_BASE + PENALTY_PER_MM * (slide - limits.foot_horizontal_m) * 1e3
    if any(k > 1 for k in result.contact_starts.values()):
        out["bounce"] = PENALTY_BASE
    if sliding:
        out["continuous_slide"] = PENALTY_BASE
    for name, distance in zip(result.wobbling_displacement_m, worst.tolist()):
        group, limit = limits.wobbling[name]  # every mass has its group's limit (the compiled model's)
        if distance > limit:
            key = f"wobbling_{group}"
            out[key] = max(out.get(key, 0.0), PENALTY_BASE + PENALTY_PER_MM * (distance - limit) * 1e3)
    return out


def _at(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """``values`` (n, 2) at time ``t`` by cubic Lagrange interpolation on the four samples
    around it (error of order h^4 times the fourth derivative: far below a velocity's
    measurement error at motion-capture rates)."""
    n = times.size
    if n < 4:
        return np.array([np.interp(t, times, values[:, k]) for k in range(values.shape[1])])
    return _lagrange4(times, values, float(t))


@njit(cache=True, nogil=True, error_model="numpy")
def _lagrange4(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """:func:`_at`'s interpolation on four samples (compiled: a search asks at every
    evaluation; no fast-math licence, so the arithmetic is Python's, to the bit)."""
    n = times.size
    i = min(max(np.searchsorted(times, t) - 2, 0), n - 4)
    out = np.zeros(values.shape[1])
    for a in range(i, i + 4):
        w = 1.0
        for b in range(i, i + 4):
            if b != a:
                w *= (t - times[b]) / (times[a] - times[b])
        for k in range(values.shape[1]):
            out[k] += w * values[a, k]
    return out


def simulated_ball_velocity_at(result: SimulationResult, t: float) -> np.ndarray:
    """The simulated ball's free-flight velocity at ``t`` (s), m/s; NaN if it was never released.

    After release the ball flies freely, so its velocity is linear in time: its release
    velocity plus the flight's constant acceleration (gravity, taken from the first two
    samples after release) times ``t - t_release``. Before the release the same line
    is extended back: the velocity its flight would have had then, so that a later release
    of a faster ball is told from an earlier release of a slower one.
    """
    times, v = result.time_s, result.ball_velocity_m_per_s
    t_r = result.ball_release_time_s
    v_r = result.ball_release_velocity_m_per_s
    if not np.isfinite(v_r).all():
        return np.full(2, np.nan)
    i = int(np.searchsorted(times, t_r))
    if i + 1 < times.size:
        acceleration = (v[i + 1] - v[i]) / (times[i + 1] - times[i])
    else:
        acceleration = np.zeros(2)  # released at the last sample: no flight to measure
    return v_r + acceleration * (t - t_r)


#: The scoring windows of F1 and F3 (module docstring).
SCORING_WINDOWS = ("release", "phase")


def score_trial(result: SimulationResult, recorded: RecordedTrial, limits: PenaltyLimits,
                window: str = "release") -> TrialScore:
    """Score one simulation against its recording (paper Eq. 7 plus penalties).

    Parameters
    ----------
    result : SimulationResult
        Sampled at the recording's frame times over the phase.
    recorded : RecordedTrial
    limits : PenaltyLimits
        The model's (:attr:`anglesim.model.compiled.CompiledModel.penalty_limits`).
    window : {"release", "phase"}
        The frames of F1 and F3: front-foot contact to the recorded release (the paper),
        or the whole simulated phase (to release + 10 frames).
    """
    if window not in SCORING_WINDOWS:
        raise ValueError(f"unknown scoring window {window!r}: choose {', '.join(SCORING_WINDOWS)}")
    omitted = omitted_components(recorded)
    if not result.success:
        return TrialScore(recorded.name, math.nan, math.nan, math.nan, math.nan, DIVERGED_SCORE,
                          {"diverged": 0.0}, omitted)
    n = min(result.time_s.size, recorded.times_s.size)
    if abs(result.time_s[0] - recorded.times_s[0]) > 1e-9 or abs(result.time_s[n - 1] - recorded.times_s[n - 1]) > 1e-9:
        raise ValueError(f"trial {recorded.name}: the simulation is not sampled at the recording's frames")
    if window == "release" and math.isfinite(recorded.ball_release_time_s):
        # contact to the recorded release frame, inclusive
        n = min(n, int(np.searchsorted(recorded.times_s, recorded.ball_release_time_s + 1e-9)))
    F1 = math.nan
    if "F1" not in omitted:
        peak = float(np.max(recorded.grf_N[:n, 1]))
        f1 = 0.5 * (rms_difference(result.grf_N[:, 0], recorded.grf_N[:, 0], n)
                    + rms_difference(result.grf_N[:, 1], recorded.grf_N[:, 1], n))
        F1 = f1 / peak * 100.0
    t_r = result.ball_release_time_s
    if math.isfinite(t_r) and result.time_s[0] <= t_r <= result.time_s[-1]:
        # the same instant in both: the recorded mass-centre velocity at the simulated release
        recorded_com = _at(recorded.times_s, recorded.com_velocity_m_per_s, t_r)
        F2 = velocity_difference_percent(result.com_velocity_at(t_r), recorded_com)
    else:
        F2 = velocity_difference_percent(result.com_velocity_at(recorded.ball_release_time_s),
                                         recorded.com_velocity_at_release_m_per_s)
    F3 = math.degrees(rms_difference(result.trunk_orientation_rad, recorded.trunk_orientation_rad, n))
    F4 = math.nan
    if "F4" not in omitted:
        t_ball = float(recorded.events.get("ball_release_velocity", recorded.ball_release_time_s))
        ball_v = simulated_ball_velocity_at(result, t_ball)
        if np.isfinite(ball_v).all():
            F4 = velocity_difference_percent(ball_v, recorded.ball_release_velocity_m_per_s)
        else:
            F4 = 100.0  # never released within the phase: the whole release velocity is missed
    used = [v for name, v in zip(COMPONENTS, (F1, F2, F3, F4)) if name not in omitted]
    F = math.sqrt(sum(v**2 for v in used) / len(used))
    return TrialScore(recorded.name, F1, F2, F3, F4, F, _penalties(result, limits), omitted)


def combine(scores: Sequence[TrialScore]) -> float:
    """The objective over trials fitted together: the mean of their penalised scores."""
    return float(np.mean([s.score for s in scores]))
