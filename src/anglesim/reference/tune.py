"""Tune the mean technique by a search, with the 3D simulation as the function.

Hand-tuned keyframes traded one realism figure against another. Here the screen's
figures are the objective: CMA-ES (the ``cma`` package) over the technique's design
parameters (:data:`DESIGN`, each mapped from [0, 1] onto its range), each candidate
simulated in MuJoCo and scored by how far its figures lie outside :data:`TARGETS`
(inner ranges of the screen, so that the trial-to-trial variation around the result
stays inside the screen often enough). The result is the default
:class:`~anglesim.reference.technique.TrialParameters`; the search is reproducible
from its seed (``python -m anglesim.reference.tune --seed N --evals M --out FILE``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from .metrics import trial_metrics
from .simulate import ContactLaw, ServoSettings, simulate_trial
from .technique import TrialParameters

#: Design parameters searched and their ranges (technique units: deg, s, m/s).
DESIGN: dict[str, tuple[float, float]] = {
    "approach_speed": (5.0, 6.2), "descent_speed": (0.5, 1.0),
    "thigh_ffc": (25.0, 52.0), "thigh_mid_frac": (0.5, 1.0), "thigh_release": (0.0, 40.0),
    "knee_ffc": (5.0, 15.0), "knee_peak": (14.0, 40.0), "knee_peak_time": (0.03, 0.07),
    "knee_release": (5.0, 25.0), "trunk_flex_mid": (-5.0, 30.0), "trunk_flex_release": (25.0, 60.0),
    "pelvis_lead": (5.0, 50.0), "pelvis_yaw_ffc": (-60.0, -30.0), "pelvis_yaw_release": (-10.0, 35.0),
    "shoulder_yaw_ffc": (-112.0, -80.0), "shoulder_yaw_release": (-30.0, 20.0),
    "shoulder_counter": (-5.0, 5.0), "front_leg_across": (0.0, 20.0),
    "foot_flat_time": (0.004, 0.03), "heel_rise": (0.0, 15.0), "toe_up_ffc": (0.0, 20.0),
    "arm_release": (15.0, 40.0), "t_release": (0.092, 0.112),
    "back_thigh_release": (0.0, 45.0), "back_knee_mid": (60.0, 110.0),
    "trunk_flex_late_frac": (0.4, 0.97), "trunk_flex_follow": (-10.0, 15.0),
    "trunk_flex_ffc": (-10.0, 15.0), "trunk_lat_release": (-40.0, -15.0),
    "pelvis_tilt_ffc": (0.0, 20.0), "pelvis_tilt_release": (10.0, 45.0),
    "pelvis_obliquity_release": (-25.0, 5.0),
}
#: Contact-law parameters searched with the technique (:class:`ContactLaw` fields):
#: the normal stiffness (N m^-1.5) and damping (s/m) of the heel, MTP and toe points.
LAW: dict[str, tuple[float, float]] = {"k": (2.0e5, 3.0e6), "c": (0.2, 4.0)}
#: Servo settings searched (:class:`ServoSettings` fields): the front ankle's
#: plantar/dorsiflexion quasi-stiffness (N m/rad) and damping (N m s/rad).
SERVO: dict[str, tuple[float, float]] = {"ankle_kp": (2000.0, 40000.0), "ankle_kd": (2.0, 80.0)}

#: Inner target ranges (SI; forces in BW, times in s after contact) and the scale of a
#: unit violation; ``None`` is an open end.
TARGETS: dict[str, tuple[float | None, float | None, float]] = {
    "fz_release_bw": (0.8, None, 0.3), "fz_min_loaded_bw": (0.65, None, 0.1),
    "thorax_tilt_change": (math.radians(43.0), math.radians(52.0), math.radians(2.0)),
    "pelvis_tilt_change": (math.radians(15.0), None, math.radians(3.0)),
    "lumbar_rate_max": (None, math.radians(450.0), math.radians(50.0)),
    "landmark_demand_min_bw": (0.15, None, 0.1), "landmark_impulse_gap": (None, 0.4, 0.05),
    "landmark2_impulse_gap": (None, 0.22, 0.03),
    "com_vz_release": (None, -0.05, 0.1), "unload_margin": (0.005, None, 0.01),
    "peak_vertical_bw": (5.9, 7.5, 0.4), "peak_vertical_time": (0.024, 0.036, 0.004),
    "peak_braking_bw": (4.0, 5.0, 0.3), "peak_braking_time": (0.024, 0.036, 0.004),
    "braking_second_hump_bw": (None, 0.3, 0.2), "propulsive_max_bw": (None, 0.005, 0.02),
    "knee_extension_loaded": (8.0, None, 2.0), "knee_flexion_after_ffc": (4.0, None, 2.0),
    "release_speed": (36.5, 41.5, 1.0), "release_azimuth": (-0.1, 0.1, 0.05),
    "free_moment_max": (None, 110.0, 30.0), "ffc_to_release": (0.095, 0.115, 0.005),
    "hip_sep_change": (0.115, None, 0.01), "shoulder_sep_change": (0.17, None, 0.02),
    "release_rule_lag": (-0.0015, 0.0015, 0.001), "compression": (None, 0.045, 0.005),
    "slide": (None, 0.06, 0.01),
}


#: A candidate is simulated to this long after its release (the figures need no more).
QUICK_LOOK_S = 0.012


def decode(x: np.ndarray) -> tuple[TrialParameters, ContactLaw, ServoSettings]:
    """Technique, contact law and servo settings from search coordinates ``x`` in [0, 1]
    (clipped), one per :data:`DESIGN`, :data:`LAW` then :data:`SERVO` entry."""
    xs = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    ranges = {**DESIGN, **LAW, **SERVO}
    kw = {k: lo + float(v) * (hi - lo) for (k, (lo, hi)), v in zip(ranges.items(), xs)}
    return (replace(TrialParameters(), **{k: kw[k] for k in DESIGN}),
            replace(ContactLaw(), **{k: kw[k] for k in LAW}),
            replace(ServoSettings(), **{k: kw[k] for k in SERVO}))


def encode(p: TrialParameters, law: ContactLaw, servo: ServoSettings) -> np.ndarray:
    """Search coordinates of a technique, law and servo settings (inverse of :func:`decode`)."""
    return np.array([(getattr(obj, k) - lo) / (hi - lo)
                     for obj, ranges in ((p, DESIGN), (law, LAW), (servo, SERVO))
                     for k, (lo, hi) in ranges.items()])


def violation(metrics: dict[str, float]) -> float:
    """Sum of squared scaled violations of :data:`TARGETS` (0 when every figure is inside)."""
    total = 0.0
    for k, (lo, hi, scale) in TARGETS.items():
        v = metrics[k]
        if not math.isfinite(v):
            total += 100.0
            continue
        if lo is not None and v < lo:
            total += ((lo - v) / scale) ** 2
        if hi is not None and v > hi:
            total += ((v - hi) / scale) ** 2
    return total


def score(p: TrialParameters, law: ContactLaw, servo: ServoSettings,
          target_xy: np.ndarray) -> tuple[float, dict[str, float]]:
    """Violation of one simulated delivery (a diverged one scores 1e4)."""
    try:
        m = trial_metrics(simulate_trial(p, target_xy, law, servo, stop_after_release=QUICK_LOOK_S))
    except FloatingPointError:
        return 1.0e4, {}
    return violation(m), m


def tune(seed: int, evals: int, out: str | Path, start: TrialParameters | None = None,
         start_law: ContactLaw | None = None, start_servo: ServoSettings | None = None,
         sigma0: float = 0.12, popsize: int = 12) -> dict:
    """Run CMA-ES from ``start`` and write the best technique found to ``out`` (JSON).

    Parameters
    ----------
    seed : int
        CMA-ES seed (the simulation itself is deterministic).
    evals : int
        Simulations at most.
    out : path
        JSON written after every generation: best score, its parameters and figures.
    start, start_law, start_servo : TrialParameters, ContactLaw, ServoSettings, optional
        Starting point (default: the current defaults).
    sigma0, popsize : float, int
        CMA-ES initial step (in [0, 1] coordinates) and population.
    """
    import cma

    from .build import HEEL_AIM_M
    from .recording import PLATE_CENTRE_M

    target = PLATE_CENTRE_M[:2] + HEEL_AIM_M
    x0 = np.clip(encode(start or TrialParameters(), start_law or ContactLaw(), start_servo or ServoSettings()),
                 0.02, 0.98)
    es = cma.CMAEvolutionStrategy(list(x0), sigma0, {
        "seed": seed, "popsize": popsize, "bounds": [0.0, 1.0], "maxfevals": evals, "verbose": -9})
    best: dict = {"score": float("inf")}
    n = 0
    while not es.stop():
        xs = es.ask()
        fs = []
        for x in xs:
            p, law, servo = decode(x)
            f, m = score(p, law, servo, target)
            n += 1
            fs.append(f)
            if f < best["score"]:
                best = {"score": f, "evals": n, "params": p.as_dict(), "law": asdict(law),
                        "servo": asdict(servo), "metrics": m}
        es.tell(xs, fs)
        best["evals_total"] = n
        Path(out).write_text(json.dumps(best, indent=1, sort_keys=True) + "\n")
        sys.stdout.write(f"{n} evals: best {best['score']:.4g}, generation min {min(fs):.4g}\n")
        sys.stdout.flush()
        if best["score"] == 0.0:
            break
    return best


def main(argv: list[str] | None = None) -> int:
    """``python -m anglesim.reference.tune --seed N --evals M --out FILE``."""
    ap = argparse.ArgumentParser(prog="python -m anglesim.reference.tune")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--evals", type=int, default=400)
    ap.add_argument("--out", required=True)
    ap.add_argument("--start", help="JSON with 'params' to start from")
    ap.add_argument("--sigma", type=float, default=0.12, help="initial CMA-ES step in [0, 1] coordinates")
    a = ap.parse_args(argv)
    start, law, servo = None, None, None
    if a.start:
        doc = json.loads(Path(a.start).read_text())
        start = replace(TrialParameters(), **doc["params"])
        law = replace(ContactLaw(), **doc.get("law", {}))
        servo = replace(ServoSettings(), **doc.get("servo", {}))
    tune(a.seed, a.evals, a.out, start, law, servo, sigma0=a.sigma)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
