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
others; a force file without the horizontal component (vertical only) gives F1 as the
vertical RMS difference alone, ``omitted`` then holding ``"F1 horizontal"``, and the score says which it lacks (a study refuses to compare variants on fewer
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
from anglesim.simulation.simulate import HERMITE_POWERS, ScoredSeries, SimulationResult, hermite_velocity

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


#: A force recording without its horizontal component (a vertical-only file): F1 is the
#: vertical force's RMS difference alone, and ``omitted`` says so.
F1_HORIZONTAL = "F1 horizontal"


def omitted_components(recorded: RecordedTrial) -> tuple[str, ...]:
    """The components a recording cannot give: F1 without a vertical force
    (:data:`F1_HORIZONTAL`, F1's horizontal half, without a horizontal one), F4 without a
    ball release velocity."""
    out = []
    grf = np.asarray(recorded.grf_N, dtype=float)
    if not np.isfinite(grf[:, 1]).all():
        out.append("F1")
    elif not np.isfinite(grf[:, 0]).all():
        out.append(F1_HORIZONTAL)
    if not np.isfinite(np.asarray(recorded.ball_release_velocity_m_per_s, dtype=float)).all():
        out.append("F4")
    return tuple(out)


#: numpy sums blocks of up to this many elements with eight running sums (pairwise above).
_NUMPY_SUM_BLOCK = 128


@njit(cache=True, nogil=True, error_model="numpy")
def _block_sum(a: np.ndarray, lo: int, n: int) -> float:
    """``a[lo:lo + n].sum()`` for ``n <= 128`` in numpy's order: eight running sums,
    combined pairwise, then the rest (a plain loop below eight)."""
    if n < 8:
        total = 0.0
        for k in range(lo, lo + n):
            total += a[k]
        return total
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += a[lo + i]
        i += 1
    return total


@njit(cache=True, nogil=True, error_model="numpy")
def _pairwise_sum(a: np.ndarray, n: int) -> float:
    """``a[:n].sum()`` in numpy's own order, so that it is numpy's to the bit: blocks of up
    to 128 (:func:`_block_sum`), above that the two halves (the first a multiple of 8
    long) summed alike and added. numpy recurses; this walks the same tree with a stack
    (numba's cache cannot reload a recursive function)."""
    if n <= _NUMPY_SUM_BLOCK:
        return _block_sum(a, 0, n)
    # a task is a segment (lo, n) to sum, or (-1, 0): add the last two sums
    task_lo = np.empty(128, dtype=np.int64)
    task_n = np.empty(128, dtype=np.int64)
    sums = np.empty(64)
    tasks, done = 1, 0
    task_lo[0], task_n[0] = 0, n
    while tasks:
        tasks -= 1
        lo, m = task_lo[tasks], task_n[tasks]
        if lo < 0:
            done -= 1
            sums[done - 1] = sums[done - 1] + sums[done]
        elif m <= _NUMPY_SUM_BLOCK:
            sums[done] = _block_sum(a, lo, m)
            done += 1
        else:
            half = m // 2
            half -= half % 8
            # popped last to first: the first half, then the second, then their sum
            task_lo[tasks], task_n[tasks] = -1, 0
            task_lo[tasks + 1], task_n[tasks + 1] = lo + half, m - half
            task_lo[tasks + 2], task_n[tasks + 2] = lo, half
            tasks += 3
    return sums[0]


@njit(cache=True, nogil=True, error_model="numpy")
def _rms_difference(a: np.ndarray, b: np.ndarray, n: int) -> float:
    """``rms(a[:n] - b[:n])`` with numpy's arithmetic to the bit (NaN for no samples)."""
    if n <= 0:
        return np.nan
    sq = np.empty(n)
    for k in range(n):
        d = a[k] - b[k]
        sq[k] = d * d
    return math.sqrt(_pairwise_sum(sq, n) / n)


def rms_difference(a: np.ndarray, b: np.ndarray, n: int) -> float:
    """``rms(a[:n] - b[:n])``: compiled (a search asks at every evaluation), numpy's own
    arithmetic to the bit."""
    return float(_rms_difference(a, b, n))


def velocity_difference_percent(simulated: np.ndarray, recorded: np.ndarray) -> float:
    """``(|dvx| + |dvy|)`` as % of the recorded resultant (F2, F4)."""
    return float((abs(simulated[0] - recorded[0]) + abs(simulated[1] - recorded[1])) / math.hypot(*recorded) * 100.0)


@njit(cache=True, nogil=True, error_model="numpy")
def _displacement_measures(d: np.ndarray, on: np.ndarray, time_s: np.ndarray, w: np.ndarray,
                           grip_speed: float) -> tuple[float, float, bool, np.ndarray]:
    """What the displacement penalties look at, in one pass over the samples (a search
    asks at every evaluation).

    ``d`` (sample, point, x/y): each contact point's displacement from where it first
    touched (x) and its compression coordinate (y), m; ``on`` (sample, point): whether it
    is in contact; ``w`` (sample, mass, x/y): each wobbling mass from its attachment, m
    (the engine's layout).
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
    for c in range(d.shape[1]):
        deepest = -np.inf
        count = 0
        for k in range(n):
            x = -d[k, c, 1] if on[k, c] else 0.0
            if x > deepest or x != x:
                deepest = x
            if on[k, c]:
                count += 1
                slide = max(slide, abs(d[k, c, 0]))
        if c == 0 or deepest > compression:
            compression = deepest
        if count >= 3:
            for k in range(n):
                in_contact[k] = in_contact[k] or on[k, c]
                if k > 0 and on[k, c] and on[k - 1, c]:
                    if abs(d[k, c, 0] - d[k - 1, c, 0]) / (time_s[k] - time_s[k - 1]) < grip_speed:
                        gripping = True
    worst = np.zeros(w.shape[1])
    for j in range(w.shape[1]):
        largest = -np.inf
        for k in range(n):
            r = math.sqrt(w[k, j, 0] * w[k, j, 0] + w[k, j, 1] * w[k, j, 1])
            if r > largest or r != r:
                largest = r
        worst[j] = largest
    return compression, slide, in_contact.sum() >= 3 and not gripping, worst


def _penalties(compression: float, slide: float, sliding: bool, worst: Sequence[float], bounced: bool,
               wobbling_names: Sequence[str], limits: PenaltyLimits) -> dict[str, float]:
    """The penalties that fire, by name, from what :func:`_displacement_measures` found."""
    out: dict[str, float] = {}
    if compression > limits.foot_vertical_m:
        out["foot_vertical_displacement"] = PENALTY_BASE + PENALTY_PER_MM * (compression - limits.foot_vertical_m) * 1e3
    if slide > limits.foot_horizontal_m:  # after lift-off the foot is free to move
        out["foot_horizontal_displacement"] = PENALTY_BASE + PENALTY_PER_MM * (slide - limits.foot_horizontal_m) * 1e3
    if bounced:
        out["bounce"] = PENALTY_BASE
    if sliding:
        out["continuous_slide"] = PENALTY_BASE
    for name, distance in zip(wobbling_names, worst):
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


@njit(cache=True, nogil=True, error_model="numpy")
def _ball_velocity_at(times: np.ndarray, v: np.ndarray, t_r: float, v_r: np.ndarray, t: float) -> np.ndarray:
    """The simulated ball's free-flight velocity at ``t`` (s), m/s, from its sampled velocity
    ``v`` (n, 2) at ``times``, its release time ``t_r`` and release velocity ``v_r``; NaN if
    it was never released.

    After release the ball flies freely, so its velocity is linear in time: its release
    velocity plus the flight's constant acceleration (gravity, taken from the first two
    samples after release) times ``t - t_r``. Before the release the same line is extended
    back: the velocity its flight would have had then, so that a later release of a faster
    ball is told from an earlier release of a slower one.
    """
    out = np.full(2, np.nan)
    if not (math.isfinite(v_r[0]) and math.isfinite(v_r[1])):
        return out
    i = np.searchsorted(times, t_r)
    for k in range(2):
        # released at the last sample: no flight to measure
        acceleration = (v[i + 1, k] - v[i, k]) / (times[i + 1] - times[i]) if i + 1 < times.size else 0.0
        out[k] = v_r[k] + acceleration * (t - t_r)
    return out


#: The scoring windows of F1 and F3 (module docstring).
SCORING_WINDOWS = ("release", "phase")

# Where :func:`_measures` writes what it measured.
_GRF_X, _GRF_Y, _TRUNK, _SIM_COM, _REC_COM, _BALL, _COMPRESSION, _SLIDE, _SLIDING, _WORST = (
    0, 1, 2, 3, 5, 7, 9, 10, 11, 12)


@njit(cache=True, nogil=True, error_model="numpy")
def _measures(times, grf, trunk, com_v, com_a, ball_v, release_s, release_v, contact_disp, on, wob_disp,
              recorded, n, grip_speed, powers):
    """Everything the score reads from a simulation's arrays, in one compiled pass that
    needs no interpreter (a search asks at every evaluation, on several threads at once):
    the RMS force and trunk differences over the first ``n`` samples, the simulated and
    recorded mass-centre velocities at the comparison instant, the ball's velocity at
    the recorded release velocity's instant and the displacement penalties' measures, at
    the offsets named above. ``recorded``: :attr:`ScoringTarget.arrays`. The arithmetic
    is that of the numpy and Python expressions it replaced, operation for operation."""
    rec_times, rec_grf, rec_trunk, rec_com_v, rec_com_at_release, rec_release_s, t_ball = recorded
    out = np.full(_WORST + wob_disp.shape[1], np.nan)
    out[_GRF_X] = _rms_difference(grf[:, 0], rec_grf[:, 0], n)
    out[_GRF_Y] = _rms_difference(grf[:, 1], rec_grf[:, 1], n)
    out[_TRUNK] = _rms_difference(trunk, rec_trunk, n)
    if math.isfinite(release_s) and times[0] <= release_s <= times[-1]:
        # the same instant in both: the recorded mass-centre velocity at the simulated release
        sim = hermite_velocity(times, com_v, com_a, release_s, powers)
        if rec_times.size >= 4:  # else the caller interpolates
            rec = _lagrange4(rec_times, rec_com_v, release_s)
            out[_REC_COM], out[_REC_COM + 1] = rec[0], rec[1]
    else:
        sim = hermite_velocity(times, com_v, com_a, rec_release_s, powers)
        out[_REC_COM], out[_REC_COM + 1] = rec_com_at_release[0], rec_com_at_release[1]
    out[_SIM_COM], out[_SIM_COM + 1] = sim[0], sim[1]
    ball = _ball_velocity_at(times, ball_v, release_s, release_v, t_ball)
    out[_BALL], out[_BALL + 1] = ball[0], ball[1]
    compression, slide, sliding, worst = _displacement_measures(contact_disp, on, times, wob_disp, grip_speed)
    out[_COMPRESSION], out[_SLIDE], out[_SLIDING] = compression, slide, 1.0 if sliding else 0.0
    out[_WORST:] = worst
    return out


@dataclass(frozen=True)
class ScoringTarget:
    """What a trial's score compares a simulation with, for simulations of ``n_samples``
    output samples: prepared once per trial (a search scores it at every evaluation).

    Attributes
    ----------
    name : str
    omitted : tuple of str
        The components the recording cannot give (:func:`omitted_components`).
    n : int
        The samples of F1 and F3 (the scoring window), from contact.
    peak_vertical_N : float
        The recorded peak vertical force over them, N (NaN without forces).
    arrays : tuple
        The recording's arrays and instants :func:`_measures` reads.
    """

    name: str
    omitted: tuple[str, ...]
    n: int
    peak_vertical_N: float
    arrays: tuple
    recorded: RecordedTrial = field(repr=False, compare=False)

    @classmethod
    def of(cls, recorded: RecordedTrial, time_s: np.ndarray, window: str = "release") -> "ScoringTarget":
        """The target of simulations sampled at ``time_s`` (s).

        Raises
        ------
        ValueError
            An unknown ``window``, or ``time_s`` is not the recording's frames.
        """
        if window not in SCORING_WINDOWS:
            raise ValueError(f"unknown scoring window {window!r}: choose {', '.join(SCORING_WINDOWS)}")
        times = np.asarray(recorded.times_s, dtype=float)
        n = min(time_s.size, times.size)
        if abs(time_s[0] - times[0]) > 1e-9 or abs(time_s[n - 1] - times[n - 1]) > 1e-9:
            raise ValueError(f"trial {recorded.name}: the simulation is not sampled at the recording's frames")
        if window == "release" and math.isfinite(recorded.ball_release_time_s):
            # contact to the recorded release frame, inclusive
            n = min(n, int(np.searchsorted(times, recorded.ball_release_time_s + 1e-9)))
        omitted = omitted_components(recorded)
        grf = np.asarray(recorded.grf_N, dtype=float)
        peak = math.nan if "F1" in omitted else float(np.max(grf[:n, 1]))
        t_ball = float(recorded.events.get("ball_release_velocity", recorded.ball_release_time_s))
        arrays = (times, grf, np.asarray(recorded.trunk_orientation_rad, dtype=float),
                  np.asarray(recorded.com_velocity_m_per_s, dtype=float),
                  np.asarray(recorded.com_velocity_at_release_m_per_s, dtype=float),
                  float(recorded.ball_release_time_s), t_ball)
        return cls(recorded.name, omitted, n, peak, arrays, recorded)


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
    return score_result(result, ScoringTarget.of(recorded, result.time_s, window), limits)


def score_result(result: SimulationResult, target: ScoringTarget, limits: PenaltyLimits) -> TrialScore:
    """:func:`score_trial` against a prepared :class:`ScoringTarget`."""
    return score_series(result.scored_series(), target, limits)


def score_series(result: ScoredSeries, target: ScoringTarget, limits: PenaltyLimits) -> TrialScore:
    """:func:`score_result` of what a score reads of a run (what a search calls: its threads
    make no :class:`SimulationResult`); the same score to the bit."""
    if not result.success:
        return TrialScore(target.name, math.nan, math.nan, math.nan, math.nan, DIVERGED_SCORE,
                          {"diverged": 0.0}, target.omitted)
    m = _measures(result.time_s, result.grf_N, result.trunk_orientation_rad, result.com_velocity_m_per_s,
                  result.com_acceleration_m_per_s2, result.ball_velocity_m_per_s, result.ball_release_time_s,
                  result.ball_release_velocity_m_per_s, result.contact_displacement_m, result.in_contact,
                  result.wobbling_displacement_m, target.arrays, target.n, GRIP_SPEED_M_PER_S, HERMITE_POWERS)
    omitted = target.omitted
    recorded = target.recorded
    F1 = math.nan
    if "F1" not in omitted:
        f1 = float(m[_GRF_Y]) if F1_HORIZONTAL in omitted else 0.5 * (float(m[_GRF_X]) + float(m[_GRF_Y]))
        F1 = f1 / target.peak_vertical_N * 100.0
    recorded_com = m[_REC_COM:_REC_COM + 2]
    t_r = result.ball_release_time_s
    if recorded.times_s.size < 4 and math.isfinite(t_r) and result.time_s[0] <= t_r <= result.time_s[-1]:
        recorded_com = _at(recorded.times_s, recorded.com_velocity_m_per_s, t_r)  # too few frames for _measures
    F2 = velocity_difference_percent(m[_SIM_COM:_SIM_COM + 2], recorded_com)
    F3 = math.degrees(float(m[_TRUNK]))
    F4 = math.nan
    if "F4" not in omitted:
        ball_v = m[_BALL:_BALL + 2]
        if np.isfinite(ball_v).all():
            F4 = velocity_difference_percent(ball_v, recorded.ball_release_velocity_m_per_s)
        else:
            F4 = 100.0  # never released within the phase: the whole release velocity is missed
    used = [v for name, v in zip(COMPONENTS, (F1, F2, F3, F4)) if name not in omitted]
    F = math.sqrt(sum(v**2 for v in used) / len(used))
    penalties = _penalties(float(m[_COMPRESSION]), float(m[_SLIDE]), bool(m[_SLIDING]), m[_WORST:].tolist(),
                           result.bounced, result.wobbling_names, limits)
    return TrialScore(target.name, F1, F2, F3, F4, F, penalties, omitted)


def combine(scores: Sequence[TrialScore]) -> float:
    """The objective over trials fitted together: the mean of their penalised scores."""
    return float(np.mean([s.score for s in scores]))
