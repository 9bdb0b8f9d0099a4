"""Build the bundled reference recordings: ``build_reference(out_dir, seed)``.

Like a lab session (the study's bowler bowled 12 deliveries and the four best were
processed), deliveries are drawn one after another from the seed and a delivery is kept
when it passes a screen on its simulated truth (:data:`SCREEN`); the files keep the
delivery number, so gaps in the numbering are the discarded deliveries. Each delivery's
technique and noise come from its own child of the seed, so any one of them can be
rebuilt alone.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from .defaults import DEFAULT_SEED, DEFAULT_TRIALS
from .family import simulate_member_trial
from .metrics import trial_metrics
from .recording import PLATE_CENTRE_M, measure, write_trial
from .simulate import simulate_trial
from .technique import sample_trials

#: Deliveries drawn at most.
MAX_DRAWS = 100
#: Where the left heel is aimed, relative to the plate centre (m): the foot then
#: lies across the middle of the plate.
HEEL_AIM_M = np.array([-0.12, 0.0])
#: A delivery is kept when its truth lies inside these (issue 13's screen: published
#: elite figures, see docs/reference-bowler.md). Forces in body weights (BW) and N,
#: times in s after the true contact, speeds in m/s, angles in rad, lengths in m, the
#: free moment in N m; the two ``*_event_lag`` are the C3D's rule events (noisy
#: recording) minus the true events. Issue 13's "mass centre not rising at release"
#: (``com_vz_release <= 0``, no published figure) is no longer screened: it stood for the
#: foot staying loaded, which ``fz_min_loaded_bw`` now screens directly (issue 18), and
#: the tuner still aims for it (docs/reference-bowler.md reports it).
SCREEN = {
    "fz_release_bw": (0.5, 20.0), "fz_min_phase": (25.0, 1.0e5),
    "peak_vertical_bw": (5.3, 8.1), "peak_vertical_time": (0.020, 0.040),
    "peak_braking_bw": (3.7, 5.3), "peak_braking_time": (0.020, 0.040),
    "braking_second_hump_bw": (0.0, 0.5), "propulsive_max_bw": (0.0, 0.02),
    "knee_extension_loaded": (6.0, 90.0),
    "ffc_event_lag": (-1 / 300, 1 / 300), "release_event_lag": (-1 / 300, 1 / 300),
    "release_speed": (35.0, 43.0), "release_azimuth": (-0.14, 0.14),
    "free_moment_max": (0.0, 150.0), "ffc_to_release": (0.09, 0.12),
    "hip_sep_change": (0.10, 1.0), "shoulder_sep_change": (0.15, 1.0),
    "compression": (0.0, 0.048), "slide": (0.0, 0.075),
    # issue 18: the foot loaded from the end of the landing to release; a trunk that bends
    # as bowlers do (rad; rad/s), and its consequence for the landmark mass centre
    "fz_min_loaded_bw": (0.5, 20.0),
    "thorax_tilt_change": (0.6981317007977318, 0.9599310885968813),  # 40-55 deg
    "pelvis_tilt_change": (0.17453292519943295, 1.0),  # >= 10 deg: the pelvis carries a share
    "lumbar_rate_max": (0.0, 10.471975511965976),  # < 600 deg/s
    "landmark_demand_min_bw": (0.0, 20.0), "landmark_impulse_gap": (0.0, 0.5),
    "landmark2_impulse_gap": (0.0, 0.3),
}


def bundled_reference_dir() -> Path:
    """The package's bundled recordings (``anglesim/data/reference``)."""
    from importlib import resources

    return Path(str(resources.files("anglesim.data") / "reference"))


def screen_failures(metrics: dict[str, float], screen: dict[str, tuple[float, float]] | None = None) -> list[str]:
    """The figures of ``screen`` (default :data:`SCREEN`) a delivery misses (empty when it passes)."""
    return [k for k, (lo, hi) in (SCREEN if screen is None else screen).items() if not lo <= metrics[k] <= hi]


def build_reference(out_dir: str | Path, seed: int = DEFAULT_SEED, n_trials: int = DEFAULT_TRIALS,
                    draws: list[int] | None = None, separation_scale: float = 1.0,
                    screen: dict[str, tuple[float, float]] | None = None) -> list[dict]:
    """Simulate deliveries and write the kept ones.

    Parameters
    ----------
    out_dir : path
        Directory to write ``bowl_NN.c3d``, ``bowl_NN_truth.npz`` and ``manifest.json``.
    seed : int
        Seed of the trial-to-trial variation and of the measurement noise; the same
        seed rebuilds the same files bit for bit.
    n_trials : int
        Number of deliveries to keep.
    draws : list of int, optional
        Rebuild only these delivery numbers (1-based), kept or not, without screening
        (quick checks, family members); the manifest then lists only them.
    separation_scale : float
        K: the pelvis and shoulder-girdle rotations turned so that the projected hip
        and shoulder separations are K times those of the same delivery at K = 1, at
        every frame (1: the bundled bowler; see :mod:`anglesim.reference.family`).
    screen : dict, optional
        Figure name to (low, high) that a kept delivery lies within (default :data:`SCREEN`).

    Returns
    -------
    list of dict
        Per written delivery: file names, truth summary and realism metrics.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    params = sample_trials(MAX_DRAWS, seed)
    seeds = np.random.SeedSequence(seed).spawn(MAX_DRAWS)
    todo = range(1, MAX_DRAWS + 1) if draws is None else draws
    rows, tried = [], []
    for num in todo:
        p = replace(params[num - 1], separation_scale=float(separation_scale))
        target = PLATE_CENTRE_M[:2] + HEEL_AIM_M + np.array([p.plate_target_dx, p.plate_target_dy])
        family = None
        if p.separation_scale == 1.0:
            r = simulate_trial(p, target)
        else:
            r, family = simulate_member_trial(p, target, p.separation_scale)
        meas = measure(r, np.random.default_rng(seeds[num - 1]))
        m = trial_metrics(r)
        m["ffc_event_lag"] = meas.ffc - r.ffc_time
        m["release_event_lag"] = meas.release - r.release_time
        tried.append(num)
        failures = screen_failures(m, screen)
        if draws is None and failures:
            continue
        name = f"bowl_{num:02d}"
        truth = write_trial(r, meas, out / f"{name}.c3d", out / f"{name}_truth.npz", name, m)
        row = {"name": name, "delivery": num, "c3d": f"{name}.c3d", "truth": f"{name}_truth.npz",
               "truth_summary": truth, "metrics": m, "screen_failures": failures}
        if family is not None:
            row["family"] = family
        rows.append(row)
        if draws is None and len(rows) == n_trials:
            break
    manifest = {"seed": seed, "separation_scale": float(separation_scale),
                "deliveries_simulated": tried, "screen": SCREEN if screen is None else screen,
                "athlete": "athletes/bowler_measurements.txt", "trials": rows}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return rows


def build_family_member(out_dir: str | Path, separation_scale: float,
                        reference_dir: str | Path | None = None) -> list[dict]:
    """Rebuild the deliveries of a reference set with the separating rotations scaled.

    The known-answer family: the same deliveries (delivery numbers and seed of the
    manifest in ``reference_dir``, the bundled set by default), each simulated with
    its pelvis and shoulder-girdle rotations turned so that the projected hip and
    shoulder separations are K times those at K = 1 (:mod:`anglesim.reference.family`),
    written to ``out_dir`` like the bundled set (kept whether or not it passes the
    screen; the manifest lists each one's ``screen_failures`` and, under ``family``, its
    girdle widths and how close its separations came to their targets). K = 1 rebuilds
    the set itself.

    Parameters
    ----------
    out_dir : path
        Where to write ``bowl_NN.c3d``, ``bowl_NN_truth.npz`` and ``manifest.json``.
    separation_scale : float
        K (0: the hip and shoulder lines stay along the lab y axis, front-on; 1: the bundled bowler).
    reference_dir : path, optional
        Set whose manifest names the deliveries and seed.

    Returns
    -------
    list of dict
        As :func:`build_reference`.
    """
    src = Path(reference_dir) if reference_dir is not None else bundled_reference_dir()
    man = json.loads((src / "manifest.json").read_text())
    return build_reference(out_dir, seed=int(man["seed"]), draws=[int(t["delivery"]) for t in man["trials"]],
                           separation_scale=separation_scale)
