"""Issue 18's checks of a reference set, read with ezc3d and numpy alone (no anglesim code).

    python tests/reference/standalone_check.py DIR                 # items 1, 3 and 4
    python tests/reference/standalone_check.py DIR --family K1DIR  # and item 5 against K = 1

DIR holds ``bowl_NN.c3d``, ``bowl_NN_truth.npz`` and ``manifest.json`` (the bundled set
is ``src/anglesim/data/reference``). Everything is recomputed from the files: the C3D's
markers, plate and events as a lab reads them, and the truth file's true events, mass
centre, wobbling-mass displacements and the recording's landmark models (each segment's
end markers, mass and mass-centre fraction, written by the build).

Smoothing: the C3D markers carry 1 mm of noise; they are smoothed as a quintic smoothing
spline does (the recording's splines minimise the residual plus the integrated squared
third derivative): a discrete Whittaker smoother with a third-difference penalty, its
weight chosen so that the residual's RMS equals the noise estimated from the data
(neighbour differences, as Wood & Jennings 1979), derivatives by central differences.
Tolerances for noisy figures are stated beside each check.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

G = 9.81
#: A force figure read from the C3D: the plate's 2 N noise and constant offsets of a few N.
FORCE_TOL_N = 15.0
#: The landmark mass centre's velocity from smoothed noisy markers, against the truth's
#: markers (m/s), and its vertical acceleration (BW) (measured on the bundled set:
#: at most 0.02 m/s and 0.06 BW).
VELOCITY_TOL = 0.03
DEMAND_TOL_BW = 0.1
#: Tilts and the lumbar rate from 1 mm noise on 0.3-0.6 m segment axes (deg, deg/s).
TILT_TOL_DEG = 1.0
RATE_TOL_DEG_S = 40.0
LOADED_FROM_S = 0.010


def whittaker(y: np.ndarray, residual_rms: float) -> np.ndarray:
    """Smooth ``y`` (n, ...) by the third-difference Whittaker smoother whose residual RMS
    is ``residual_rms`` (bisection on the log of the penalty weight)."""
    n = y.shape[0]
    d = np.diff(np.eye(n), 3, axis=0)
    p = d.T @ d
    flat = y.reshape(n, -1)

    def fit(lam: float) -> np.ndarray:
        return np.linalg.solve(np.eye(n) + lam * p, flat)

    lo, hi = -6.0, 12.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        rms = np.sqrt(np.mean((fit(10.0**mid) - flat) ** 2))
        lo, hi = (mid, hi) if rms < residual_rms else (lo, mid)
    return fit(10.0 ** (0.5 * (lo + hi))).reshape(y.shape)


def noise_estimate(y: np.ndarray) -> float:
    """Noise SD of a smooth series sampled densely: RMS of ``y_i - (y_{i-1} + y_{i+1}) / 2``
    over sqrt(1.5) (Wood & Jennings 1979)."""
    dd = y[1:-1] - 0.5 * (y[:-2] + y[2:])
    return float(np.sqrt(np.mean(dd**2)) / np.sqrt(1.5))


@dataclass
class Trial:
    """One trial as the files give it (SI, lab frame)."""

    name: str
    markers: dict[str, np.ndarray]
    t: np.ndarray
    grf: np.ndarray
    ta: np.ndarray
    mass: float
    events: dict[str, float]
    truth: dict[str, np.ndarray]
    smooth: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def ffc(self) -> float:
        return float(self.truth["ffc_time"])

    @property
    def release(self) -> float:
        return float(self.truth["release_time"])

    @property
    def bw(self) -> float:
        return self.mass * G


def read_trial(directory: Path, name: str) -> Trial:
    """A trial's C3D (ezc3d) and truth file (numpy); the C3D's markers smoothed."""
    import ezc3d

    c = ezc3d.c3d(str(directory / f"{name}.c3d"), extract_forceplat_data=True)
    p = c["parameters"]
    rate = float(p["POINT"]["RATE"]["value"][0])
    pts = c["data"]["points"][:3] / 1000.0
    markers = {lab: pts[:, i, :].T for i, lab in enumerate(p["POINT"]["LABELS"]["value"])}
    grf = c["data"]["platform"][0]["force"].T
    times = np.asarray(p["EVENT"]["TIMES"]["value"])
    events = dict(zip(list(p["EVENT"]["LABELS"]["value"]), times[0] * 60.0 + times[1]))
    with np.load(directory / f"{name}_truth.npz") as z:
        truth = {k: z[k] for k in z.files}
    trial = Trial(name, markers, np.arange(pts.shape[2]) / rate, grf,
                  np.arange(grf.shape[0]) / float(p["ANALOG"]["RATE"]["value"][0]),
                  float(p["PROCESSING"]["Bodymass"]["value"][0]), events, truth)
    noise = float(np.median([noise_estimate(m[:, i]) for m in markers.values() for i in range(3)]))
    trial.smooth = {k: whittaker(v, noise) for k, v in markers.items()}
    return trial


def truth_markers(trial: Trial) -> dict[str, np.ndarray]:
    """The truth file's noise-free markers (m)."""
    return {str(k): trial.truth["markers"][:, i, :] for i, k in enumerate(trial.truth["marker_labels"])}


def landmark_mass_centre(trial: Trial, markers: dict[str, np.ndarray], model: str) -> np.ndarray:
    """The mass centre (n, 3) of a landmark model stored in the truth file (``landmark``:
    one-piece trunk; ``landmark2``: the trunk split at the spine landmark)."""
    tr = trial.truth

    def at(names: str) -> np.ndarray:
        parts = names.split("+")
        return sum(markers[p] for p in parts) / len(parts)

    mass = tr[f"{model}_mass"]
    total = np.zeros_like(markers["HEADTOP"])
    for prox, dist, m, f in zip(tr[f"{model}_proximal"], tr[f"{model}_distal"], mass, tr[f"{model}_fraction"]):
        a = at(str(prox))
        total = total + m * (a + f * (at(str(dist)) - a))
    return total / mass.sum()


def phase(trial: Trial, t: np.ndarray) -> np.ndarray:
    return (t >= trial.ffc) & (t <= trial.release)


def delivery_plane(trial: Trial) -> np.ndarray:
    """In-plane axes (2, 3): the mass centre's horizontal path from true contact to true
    release, and the vertical (the plane the recording projects onto)."""
    com, t = trial.truth["com"], trial.truth["t_points"]
    i, j = np.searchsorted(t, [trial.ffc - 1e-9, trial.release - 1e-9])  # the frames at or after them
    d = np.array([com[j, 0] - com[i, 0], com[j, 1] - com[i, 1], 0.0])
    return np.vstack([d / np.linalg.norm(d), [0.0, 0.0, 1.0]])


def impulse_velocity(trial: Trial) -> tuple[np.ndarray, np.ndarray]:
    """Frames from the last one before the true contact, and the mass centre's velocity there
    from the C3D plate's impulse (trapezoid, with gravity) from the truth's velocity at
    that frame."""
    t, ta = trial.t, trial.ta
    per = int(round((t[1] - t[0]) / (ta[1] - ta[0])))
    k0 = int(np.searchsorted(t, trial.ffc, side="right")) - 1
    acc = trial.grf / trial.mass - np.array([0.0, 0.0, G])
    seg = acc[k0 * per:]
    cum = np.vstack([np.zeros(3), np.cumsum(0.5 * (seg[1:] + seg[:-1]) * (ta[1] - ta[0]), axis=0)])
    frames = np.arange(k0, min(len(t), k0 + (len(cum) - 1) // per + 1))
    return frames, trial.truth["com_vel"][k0] + cum[(frames - k0) * per]


def trunk_angles(markers: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Pelvis (mid-hip -> LJC) and thorax (LJC -> mid-shoulder) tilts from the vertical and
    the lumbar flexion in the pelvis's sagittal plane (deg)."""
    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    hip = 0.5 * (markers["LHJC"] + markers["RHJC"])
    p = unit(markers["LJC"] - hip)
    u = unit(0.5 * (markers["LSJC"] + markers["RSJC"]) - markers["LJC"])
    lateral = unit(markers["LHJC"] - markers["RHJC"])
    anterior = unit(np.cross(lateral, p))
    up = unit(np.cross(anterior, lateral))
    return {"pelvis_tilt": np.degrees(np.arccos(np.clip(p[:, 2], -1, 1))),
            "thorax_tilt": np.degrees(np.arccos(np.clip(u[:, 2], -1, 1))),
            "lumbar_flexion": np.degrees(np.unwrap(np.arctan2(np.sum(u * anterior, 1), np.sum(u * up, 1))))}


def one_body(trial: Trial) -> dict[str, float]:
    """Item 1 from the files: the two-segment-trunk landmark model on the truth's markers
    is the simulated athlete but for the wobbling masses, so its distance from the truth's
    mass centre is at most sum(m_w |d_w|) / M (each wobbling mass's displacement from rest,
    whatever its host's orientation) plus 1 mm for the non-bowling wrist's servo."""
    tr = trial.truth
    gap = np.linalg.norm(landmark_mass_centre(trial, truth_markers(trial), "landmark2") - tr["com"], axis=1)
    w, mw = tr["wobble"], tr["wobble_masses"]
    bound = sum(mw[i] * np.linalg.norm(w[:, i:i + 3], axis=1) for i in range(0, w.shape[1], 3)) / trial.mass
    return {"model_mass_kg": float(tr["landmark_mass"].sum()), "model2_mass_kg": float(tr["landmark2_mass"].sum()),
            "one_body_excess_m": float(np.max(gap - bound))}


def trunk_and_centre(trial: Trial) -> dict[str, float]:
    """Item 3 from the C3D: the trunk's bend and the landmark mass centre against the plate."""
    ph = phase(trial, trial.t)
    k0, k1 = np.nonzero(ph)[0][[0, -1]]
    ang = trunk_angles(trial.smooth)
    dt = float(trial.t[1] - trial.t[0])
    rate = np.gradient(ang["lumbar_flexion"], dt)
    out = {"thorax_tilt_change_deg": float(ang["thorax_tilt"][k1] - ang["thorax_tilt"][k0]),
           "pelvis_tilt_change_deg": float(ang["pelvis_tilt"][k1] - ang["pelvis_tilt"][k0]),
           "lumbar_rate_max_deg_s": float(np.abs(rate[ph]).max())}
    frames, v_imp = impulse_velocity(trial)
    plane = delivery_plane(trial)
    inside = ph[frames]
    for model in ("landmark", "landmark2"):
        c = landmark_mass_centre(trial, trial.smooth, model)
        v = np.gradient(c, dt, axis=0)
        a_z = np.gradient(v[:, 2], dt)
        out[f"{model}_demand_min_bw"] = float(((a_z[ph] + G) / G).min())
        out[f"{model}_impulse_gap"] = float(np.linalg.norm((v[frames[inside]] - v_imp[inside]) @ plane.T, axis=1).max())
    return out


def foot_loaded(trial: Trial) -> dict[str, float]:
    """Item 4: the least vertical force (BW) from 10 ms after the true contact to the true
    release, on the C3D plate and in the truth."""
    on = (trial.ta >= trial.ffc + LOADED_FROM_S) & (trial.ta <= trial.release)
    tz = trial.truth["point_forces"].sum(axis=1)[:, 2]
    ta_true = trial.truth["t_analog"]
    on_true = (ta_true >= trial.ffc + LOADED_FROM_S) & (ta_true <= trial.release)
    return {"fz_min_loaded_bw": float(trial.grf[on, 2].min() / trial.bw),
            "fz_min_loaded_true_bw": float(tz[on_true].min() / trial.bw)}


def trial_failures(f: dict[str, float], bw: float) -> list[str]:
    """Items 1, 3 and 4's bounds on one trial's figures (the tolerances of the module)."""
    tol = FORCE_TOL_N / bw
    bounds = {
        "model_mass_kg": (85.0 - 0.01, 85.0 + 0.01), "model2_mass_kg": (85.0 - 0.01, 85.0 + 0.01),
        "one_body_excess_m": (-np.inf, 1e-3),
        "thorax_tilt_change_deg": (40.0 - TILT_TOL_DEG, 55.0 + TILT_TOL_DEG),
        "pelvis_tilt_change_deg": (10.0 - TILT_TOL_DEG, np.inf),
        "lumbar_rate_max_deg_s": (0.0, 600.0 + RATE_TOL_DEG_S),
        "landmark_demand_min_bw": (0.0 - DEMAND_TOL_BW, np.inf),
        "landmark2_demand_min_bw": (0.0 - DEMAND_TOL_BW, np.inf),
        "landmark_impulse_gap": (0.0, 0.5 + VELOCITY_TOL), "landmark2_impulse_gap": (0.0, 0.3 + VELOCITY_TOL),
        "fz_min_loaded_bw": (0.5 - tol, np.inf), "fz_min_loaded_true_bw": (0.5, np.inf),
    }
    return [k for k, (lo, hi) in bounds.items() if not lo <= f[k] <= hi]


def check_trial(trial: Trial) -> tuple[dict[str, float], list[str]]:
    """Items 1, 3 and 4 on one trial: its figures and the names of those out of bounds."""
    f = {**one_body(trial), **trunk_and_centre(trial), **foot_loaded(trial)}
    return f, trial_failures(f, trial.bw)


def trunk_angle_in_plane(trial: Trial) -> np.ndarray:
    """The projected trunk angle (deg): mid-hip -> head top in the plane of the delivery,
    from the vertical (truth markers), at every frame."""
    mk = truth_markers(trial)
    d = (mk["HEADTOP"] - 0.5 * (mk["LHJC"] + mk["RHJC"])) @ delivery_plane(trial).T
    return np.degrees(np.arctan2(d[:, 0], d[:, 1]))


def separations(trial: Trial) -> tuple[np.ndarray, np.ndarray]:
    """Projected hip and shoulder separations (m) in the plane of the delivery (truth markers)."""
    mk, plane = truth_markers(trial), delivery_plane(trial)
    return tuple(np.linalg.norm((mk[a] - mk[b]) @ plane.T, axis=1) for a, b in (("LHJC", "RHJC"), ("LSJC", "RSJC")))


def force_figures(trial: Trial) -> dict[str, float]:
    """Peak vertical and braking forces (BW) and their times after contact (s), the mean
    vertical force 40-80 ms after contact (BW) and the mass-centre velocity at contact and
    at release (m/s, 3D), from the truth."""
    tr = trial.truth
    f = tr["point_forces"].sum(axis=1)
    ta = tr["t_analog"]
    ph = (ta >= trial.ffc) & (ta <= trial.release + 1e-9)
    iz, ix = (int(np.argmax(np.where(ph, f[:, 2], -np.inf))), int(np.argmax(np.where(ph, -f[:, 0], -np.inf))))
    mid = (ta >= trial.ffc + 0.040) & (ta <= trial.ffc + 0.080)

    def v_at(t: float) -> np.ndarray:
        return np.array([np.interp(t, tr["t_points"], tr["com_vel"][:, i]) for i in range(3)])

    return {"peak_vertical_bw": float(f[iz, 2] / trial.bw), "peak_vertical_time": float(ta[iz] - trial.ffc),
            "peak_braking_bw": float(-f[ix, 0] / trial.bw), "peak_braking_time": float(ta[ix] - trial.ffc),
            "mean_vertical_40_80_bw": float(f[mid, 2].mean() / trial.bw),
            "v_ffc": v_at(trial.ffc), "v_release": v_at(trial.release)}


def check_member(member: Trial, reference: Trial, k: float) -> tuple[dict[str, float], list[str]]:
    """Item 5: a family member at K against the same delivery at K = 1 (issue 18's tolerances)."""
    fm, fr = force_figures(member), force_figures(reference)
    out = {"peak_vertical_ratio": fm["peak_vertical_bw"] / fr["peak_vertical_bw"],
           "peak_braking_ratio": fm["peak_braking_bw"] / fr["peak_braking_bw"],
           "peak_vertical_dt": fm["peak_vertical_time"] - fr["peak_vertical_time"],
           "peak_braking_dt": fm["peak_braking_time"] - fr["peak_braking_time"],
           "mean_vertical_diff_bw": fm["mean_vertical_40_80_bw"] - fr["mean_vertical_40_80_bw"],
           "v_ffc_diff": float(np.linalg.norm(fm["v_ffc"] - fr["v_ffc"])),
           "v_release_diff": float(np.linalg.norm(fm["v_release"] - fr["v_release"]))}
    # at the reference's frames from contact to release, the member's angle at the same time after contact
    t_ref = reference.truth["t_points"]
    frames = phase(reference, t_ref)
    at_member = np.interp(t_ref[frames] - reference.ffc, member.truth["t_points"] - member.ffc,
                          trunk_angle_in_plane(member))
    out["trunk_angle_rms_deg"] = float(np.sqrt(np.mean((at_member - trunk_angle_in_plane(reference)[frames]) ** 2)))
    for label, sm, sr in zip(("hip", "shoulder"), separations(member), separations(reference)):
        pm, pr = phase(member, member.truth["t_points"]), phase(reference, reference.truth["t_points"])
        out[f"{label}_range_ratio"] = float(np.ptp(sm[pm]) / np.ptp(sr[pr]))
        out[f"{label}_max_m"] = float(sm.max())
    loaded = foot_loaded(member)
    out["fz_min_loaded_true_bw"] = loaded["fz_min_loaded_true_bw"]
    bounds = {"peak_vertical_ratio": (0.9, 1.1), "peak_braking_ratio": (0.9, 1.1),
              "peak_vertical_dt": (-0.003, 0.003), "peak_braking_dt": (-0.003, 0.003),
              "mean_vertical_diff_bw": (-0.3, 0.3), "trunk_angle_rms_deg": (0.0, 2.0),
              "v_ffc_diff": (0.0, 0.1), "v_release_diff": (0.0, 0.1), "fz_min_loaded_true_bw": (0.5, np.inf),
              "hip_range_ratio": (k - 0.05, k + 0.05), "shoulder_range_ratio": (k - 0.05, k + 0.05)}
    if k == 0.0:
        bounds.update(hip_max_m=(0.0, 0.01), shoulder_max_m=(0.0, 0.01))
        bounds.pop("hip_range_ratio")
        bounds.pop("shoulder_range_ratio")
    return out, [n for n, (lo, hi) in bounds.items() if not lo <= out[n] <= hi]


def trial_names(directory: Path) -> list[str]:
    return [t["name"] for t in json.loads((directory / "manifest.json").read_text())["trials"]]


def main(argv: list[str] | None = None) -> int:
    """Print every trial's figures and misses; exit 1 if any trial misses."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("directory", type=Path)
    ap.add_argument("--family", type=Path, help="the K = 1 set to compare a family member's set with")
    a = ap.parse_args(argv)
    missed = 0
    k = float(json.loads((a.directory / "manifest.json").read_text()).get("separation_scale", 1.0))
    for name in trial_names(a.directory):
        trial = read_trial(a.directory, name)
        figures, failures = check_trial(trial)
        if a.family is not None:
            more, fam_failures = check_member(trial, read_trial(a.family, name), k)
            figures, failures = {**figures, **more}, failures + fam_failures
        missed += bool(failures)
        shown = {n: round(v, 4) for n, v in figures.items()}
        print(f"{name}: {'ok' if not failures else 'MISSES ' + ', '.join(failures)}\n  {shown}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
