"""A family member's correction search: the technique of one delivery searched so that the
member holds the K = 1 delivery's sagittal figures (issue 18 item 5).

Turning the girdles moves the delivery: on bowl_36 at K = 0, with the girdle turns
corrected and each leg reaching for its designed ankle path, the vertical peak was 1.31 of
K = 1's, the 40-80 ms mean 0.51 BW lower, the foot unloaded (0.00 BW) and the mass centre
left 0.27 m/s differently at release; a flexing knee in place of the straight leg did not
change that (1.29-1.33 of K = 1's, with the designed knee angle pointed at the ankle, with
the ankle's height from the leg's length, or with the thigh's lab orientation kept).

So the landing and the front leg of that delivery (:data:`SEARCHED`, a few of the
technique's design values; the girdle turns held) are searched by CMA-ES (the ``cma``
package, as :mod:`anglesim.reference.tune` searches the mean technique), each candidate
simulated in MuJoCo to :data:`QUICK_LOOK_S` after its release and
scored by :func:`hold_score`: how far its figures of :data:`HOLD_TOLERANCES`
lie from K = 1's, in half-tolerances, and how far the foot's least vertical force from 10 ms
after contact to release lies below :data:`LOADED_AIM_BW`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from .simulate import ServoSettings, TrialResult
from .technique import TrialParameters

#: Issue 18's tolerances for a member against the same delivery at K = 1: peak forces
#: (ratio), their times (s), the mean vertical force 40-80 ms after contact (BW), the
#: projected trunk angle's RMS difference (rad), the mass centre's velocity at contact
#: and at release (m/s); separations: ranges within K +- 0.05 of K = 1's, under 1 cm at K = 0.
HOLD_TOLERANCES = {"peak_vertical_ratio": (0.9, 1.1), "peak_braking_ratio": (0.9, 1.1),
                   "peak_vertical_dt": (-0.003, 0.003), "peak_braking_dt": (-0.003, 0.003),
                   "mean_vertical_diff_bw": (-0.3, 0.3), "trunk_angle_rms": (0.0, np.radians(2.0)),
                   "v_ffc_diff": (0.0, 0.1), "v_release_diff": (0.0, 0.1)}
#: Design values searched: the step of one search unit and the range (technique units: deg,
#: s; the ranges are the mean technique's search's, ``tune.DESIGN``): the front leg's angles
#: and the foot's landing, which decide how the leg takes the load.
SEARCHED: dict[str, tuple[float, float, float]] = {
    "thigh_ffc": (3.0, 25.0, 52.0), "thigh_mid_frac": (0.05, 0.5, 1.0), "thigh_release": (4.0, 0.0, 40.0),
    "knee_ffc": (2.0, 5.0, 15.0), "knee_peak": (3.0, 14.0, 40.0), "toe_up_ffc": (3.0, 0.0, 20.0),
    "foot_flat_time": (0.005, 0.004, 0.03), "heel_rise": (2.0, 0.0, 15.0),
}
#: The front ankle's quasi-stiffness (N m/rad) and damping (N m s/rad), searched with them
#: (:class:`~anglesim.reference.simulate.ServoSettings` fields; step and ``tune.SERVO``'s
#: range): how stiffly the heel-first landing is taken (the bowler's, as the mean
#: technique's search found it, not the plate's).
SEARCHED_SERVO: dict[str, tuple[float, float, float]] = {"ankle_kp": (3000.0, 2000.0, 40000.0),
                                                         "ankle_kd": (3.0, 2.0, 80.0)}
#: A candidate is simulated to this long after its release (s; the figures need no more).
QUICK_LOOK_S = 0.012
#: Simulations of the search at most (CMA-ES's population 8: six generations).
SEARCH_EVALS = 48
SEARCH_POPSIZE = 8
#: The search's seed (the simulation itself is deterministic, so a member rebuilds bit for bit).
SEARCH_SEED = 18
#: The foot's least vertical force from 10 ms after contact to release is aimed above this
#: (BW): the issue asks >= 0.5; the margin keeps the final corrections of the turns from
#: taking it below.
LOADED_AIM_BW = 0.6


def hold_score(held: dict[str, float], fz_min_bw: float) -> float:
    """Sum of squares of each figure of ``HOLD_TOLERANCES`` from its K = 1 value (ratios 1,
    differences 0) in half-widths of its tolerance, and of the shortfall of ``fz_min_bw``
    below :data:`LOADED_AIM_BW` in 0.1 BW (0 only for a member that is the K = 1 delivery)."""
    total = 0.0
    for name, (lo, hi) in HOLD_TOLERANCES.items():
        centre = 1.0 if name.endswith("ratio") else 0.0
        half = 0.5 * (hi - lo) if lo < 0.0 or centre == 1.0 else hi
        total += ((held[name] - centre) / half) ** 2
    if not np.isfinite(fz_min_bw):
        return 1.0e4
    return total + (max(0.0, LOADED_AIM_BW - fz_min_bw) / 0.1) ** 2


def search_member(p: TrialParameters, servo: ServoSettings, simulate: Callable[..., TrialResult],
                  score: Callable[[TrialResult], float], evals: int = SEARCH_EVALS,
                  ) -> tuple[TrialParameters, ServoSettings, dict[str, float]]:
    """CMA-ES over :data:`SEARCHED` and :data:`SEARCHED_SERVO` from ``p`` and ``servo``.

    Parameters
    ----------
    p, servo : TrialParameters, ServoSettings
        The start (the member's delivery and the bowler's servos).
    simulate : callable
        ``simulate(params, servo, stop_after_release=s)`` -> the member's delivery with its
        girdle turns held.
    score : callable
        Of a simulated delivery, lower is better (:func:`hold_score` of its figures).
    evals : int
        Simulations at most.

    Returns
    -------
    params, servo : TrialParameters, ServoSettings
        The best candidate (``p`` and ``servo`` themselves if none scored better).
    info : dict
        ``search_evals``, ``search_score_start`` and ``search_score`` (-).
    """
    import cma

    steps = {**SEARCHED, **SEARCHED_SERVO}
    names = list(steps)
    step = np.array([steps[n][0] for n in names])
    x0 = np.array([getattr(p, n) for n in SEARCHED] + [getattr(servo, n) for n in SEARCHED_SERVO])
    lo = np.minimum([steps[n][1] for n in names], x0)
    hi = np.maximum([steps[n][2] for n in names], x0)

    def candidate(u: np.ndarray) -> tuple[TrialParameters, ServoSettings]:
        v = dict(zip(names, (float(x) for x in np.clip(x0 + step * np.asarray(u), lo, hi))))
        return (replace(p, **{n: v[n] for n in SEARCHED}), replace(servo, **{n: v[n] for n in SEARCHED_SERVO}))

    def value(q: tuple[TrialParameters, ServoSettings]) -> float:
        try:
            r = simulate(q[0], q[1], stop_after_release=QUICK_LOOK_S)
        except FloatingPointError:
            return 1.0e4
        if not np.isfinite(r.ffc_time):
            return 1.0e4
        return score(r)

    start = value((p, servo))
    best = (start, (p, servo))
    es = cma.CMAEvolutionStrategy([0.0] * len(names), 1.0, {
        "seed": SEARCH_SEED, "popsize": SEARCH_POPSIZE, "maxfevals": max(evals - 1, SEARCH_POPSIZE),
        "verbose": -9})
    n = 1
    while not es.stop() and n < evals:
        us = es.ask()
        fs = []
        for u in us:
            q = candidate(u)
            f = value(q)
            n += 1
            fs.append(f)
            if f < best[0]:
                best = (f, q)
        es.tell(us, fs)
    return best[1][0], best[1][1], {"search_evals": n, "search_score_start": float(start),
                                    "search_score": float(best[0])}
