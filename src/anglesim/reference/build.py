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
from pathlib import Path

import numpy as np

from .defaults import DEFAULT_SEED, DEFAULT_TRIALS
from .athlete import load_athlete
from .metrics import trial_metrics
from .recording import PLATE_CENTRE_M, write_trial
from .simulate import simulate_trial
from .technique import sample_trials

#: Deliveries drawn at most.
MAX_DRAWS = 100
#: Where the left heel is aimed, relative to the plate centre (m): the foot then
#: lies across the middle of the plate.
HEEL_AIM_M = np.array([-0.12, 0.0])
#: A delivery is kept when its truth lies inside these (published elite ranges, with a
#: margin for the noise of the recording).
SCREEN = {
    "peak_vertical_bw": (5.2, 8.3), "peak_vertical_time": (0.017, 0.043),
    "peak_braking_bw": (3.1, 5.8), "peak_braking_time": (0.017, 0.043),
    "release_speed": (33.5, 41.5), "compression": (0.0, 0.048), "slide": (0.0, 0.075),
    "release_azimuth": (-0.14, 0.14), "hip_sep_change": (0.106, 1.0),
    "knee_flexion_after_ffc": (6.0, 90.0), "knee_extension_before_release": (6.0, 90.0),
}


def bundled_reference_dir() -> Path:
    """The package's bundled recordings (``anglesim/data/reference``)."""
    from importlib import resources

    return Path(str(resources.files("anglesim.data") / "reference"))


def passes_screen(metrics: dict[str, float]) -> bool:
    """Whether a delivery's realism figures are inside :data:`SCREEN`."""
    return all(lo <= metrics[k] <= hi for k, (lo, hi) in SCREEN.items())


def build_reference(out_dir: str | Path, seed: int = DEFAULT_SEED, n_trials: int = DEFAULT_TRIALS,
                    draws: list[int] | None = None) -> list[dict]:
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
        (quick checks); the manifest then lists only them.

    Returns
    -------
    list of dict
        Per written delivery: file names, truth summary and realism metrics.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ath = load_athlete()
    params = sample_trials(MAX_DRAWS, seed)
    seeds = np.random.SeedSequence(seed).spawn(MAX_DRAWS)
    todo = range(1, MAX_DRAWS + 1) if draws is None else draws
    rows, tried = [], []
    for num in todo:
        p = params[num - 1]
        target = PLATE_CENTRE_M[:2] + HEEL_AIM_M + np.array([p.plate_target_dx, p.plate_target_dy])
        r = simulate_trial(p, target)
        m = trial_metrics(r)
        tried.append(num)
        if draws is None and not passes_screen(m):
            continue
        name = f"bowl_{num:02d}"
        truth = write_trial(r, out / f"{name}.c3d", out / f"{name}_truth.npz",
                            np.random.default_rng(seeds[num - 1]), ath.hand_length, name)
        rows.append({"name": name, "delivery": num, "c3d": f"{name}.c3d",
                     "truth": f"{name}_truth.npz", "truth_summary": truth, "metrics": m})
        if draws is None and len(rows) == n_trials:
            break
    manifest = {"seed": seed, "deliveries_simulated": tried, "screen": SCREEN,
                "athlete": "athletes/bowler_measurements.txt", "trials": rows}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return rows
