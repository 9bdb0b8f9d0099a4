"""The recorded mass centre against the force plate: Newton's law for the whole body, on the recording.

A recording gives the athlete's mass-centre velocity twice: from the landmarks (the
model's segments placed on them, :func:`anglesim.recording.inertia.model_mass_centre`,
differentiated through its quintic spline) and, from front-foot contact on, from the
plate (``v(t) = v(t0) + ∫ (F / m - g) dt``, the only external forces being the plate's
and gravity while the back foot is off the ground). The two agree only as far as the
landmarks see the body's mass: a kinematic estimate misses what moves against the
bones (the wobbling masses) and what the planar segments place differently from the
athlete's own. The residual is what the per-trial initial-velocity bounds of a fit
must absorb; a residual larger than those bounds is noted (``recording_notes``).

On the bundled reference bowler (issue 18's set: one body for the bowler and the model, a
trunk that bends mostly at the hips), the one-piece trunk's landmark velocity stays within
0.38-0.45 m/s of the plate's impulse integrated from the truth's contact velocity (the
truth's noise-free markers); from the landmark start the residual reaches 0.51-0.63 m/s
at 50-53 ms after contact on every bundled trial.
"""

from __future__ import annotations

import numpy as np

#: The per-trial initial-velocity half-width of a determination (bounds file), m/s: a
#: larger disagreement is beyond what a fit can absorb, and is noted.
NEWTON_NOTE_M_PER_S = 0.2


def impulse_residual(times_s: np.ndarray, com_velocity_m_per_s: np.ndarray, grf_N: np.ndarray, mass_kg: float,
                     gravity_m_per_s2: float) -> np.ndarray:
    """The landmark mass-centre velocity less the plate's, frame by frame, m/s (n, 2).

    The plate's velocity starts at the landmark one at the first frame and adds the
    impulse of ``grf_N - m g`` (trapezoidal rule over the frames): the residual is zero
    at the first frame and grows with the disagreement of the two.
    """
    t = np.asarray(times_s, dtype=float)
    v = np.asarray(com_velocity_m_per_s, dtype=float)
    acceleration = np.asarray(grf_N, dtype=float) / mass_kg - np.array([0.0, gravity_m_per_s2])
    steps = 0.5 * (acceleration[1:] + acceleration[:-1]) * np.diff(t)[:, None]
    from_plate = v[0] + np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)])
    return v - from_plate


def impulse_report(times_s: np.ndarray, com_velocity_m_per_s: np.ndarray, grf_N: np.ndarray, mass_kg: float,
                   gravity_m_per_s2: float, release_time_s: float) -> dict[str, object] | None:
    """:func:`impulse_residual` summed up, JSON-ready: its largest size and when (s after
    the first frame), its RMS, and its components at release; None without a plate."""
    grf = np.asarray(grf_N, dtype=float)
    if grf.size == 0 or not np.all(np.isfinite(grf)):
        return None
    t = np.asarray(times_s, dtype=float)
    residual = impulse_residual(t, com_velocity_m_per_s, grf, mass_kg, gravity_m_per_s2)
    size = np.linalg.norm(residual, axis=1)
    worst = int(np.argmax(size))
    at_release = [float(np.interp(release_time_s, t, residual[:, k])) for k in range(2)]
    return {"max_m_per_s": float(size[worst]), "max_at_s_after_contact": float(t[worst] - t[0]),
            "rms_m_per_s": float(np.sqrt(np.mean(size ** 2))), "at_release_m_per_s": at_release,
            "note_above_m_per_s": NEWTON_NOTE_M_PER_S}
