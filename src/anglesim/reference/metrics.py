"""Realism figures of a reference trial, from its simulated truth (SI)."""

from __future__ import annotations

import numpy as np

from .simulate import TrialResult

G = 9.81


def projected_separation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Length (m) of the projection onto the lab x-z plane of ``a - b`` (rows: frames)."""
    d = a - b
    return np.hypot(d[:, 0], d[:, 2])


def knee_flexion(hip: np.ndarray, knee: np.ndarray, ankle: np.ndarray) -> np.ndarray:
    """Knee flexion (deg, 0 = straight) from hip, knee and ankle joint centres (rows: frames)."""
    a, b = hip - knee, ankle - knee
    c = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return 180.0 - np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def plate_free_moment(forces: np.ndarray, points: np.ndarray, torques: np.ndarray) -> np.ndarray:
    """Free moment about the vertical at the centre of pressure (N m), per sample.

    Parameters
    ----------
    forces, points : ndarray (n, k, 3)
        Ground reaction on the foot at each of k points (N) and where it acts (m, lab).
    torques : ndarray (n, k)
        Torsional moments about the vertical applied at the points (N m).

    Returns
    -------
    ndarray (n,)
        ``sum((r - cop) x F)_z + sum(torques)``; NaN where the vertical force is zero.
    """
    fz = forces[:, :, 2].sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.einsum("nk,nkj->nj", forces[:, :, 2], points[:, :, :2]) / fz[:, None]
    d = points[:, :, :2] - cop[:, None, :]
    tz = (d[:, :, 0] * forces[:, :, 1] - d[:, :, 1] * forces[:, :, 0]).sum(axis=1) + torques.sum(axis=1)
    return np.where(fz > 0.0, tz, np.nan)


def braking_second_hump(braking: np.ndarray) -> float:
    """Largest rise of a braking-force history after its main peak above the lowest value
    reached since the peak (same units): zero for one braking peak that only falls."""
    b = braking[int(np.argmax(braking)):]
    return float(np.max(b - np.minimum.accumulate(b)))


def trial_metrics(r: TrialResult) -> dict[str, float]:
    """Realism figures of a trial from its truth, over the phase from the true contact (FFC)
    to the true release: peak forces (BW) and their times (s after FFC), front-foot
    compression and slide (m), projected hip and shoulder separation ranges (m) and the
    front knee's flexion (deg, hip-knee-ankle centres) at FFC, at its peak and at release;
    release speed (m/s), vertical angle and azimuth (rad, from +x towards +y), FFC to
    release (s), the front foot's last loaded sample (s after FFC, whole recording) and the
    figures of issue 13's screen (see :data:`anglesim.reference.build.SCREEN`).
    """
    bw = r.mass * G
    F = r.point_forces.sum(axis=1)
    ta = r.t_analog - r.ffc_time
    pa = (r.t_analog >= r.ffc_time) & (r.t_analog <= r.release_time + 1e-9)
    iz = int(np.argmax(np.where(pa, F[:, 2], -np.inf)))
    ix = int(np.argmin(np.where(pa, F[:, 0], np.inf)))
    fn = r.point_forces[:, :, 2]
    comp, slide = 0.0, 0.0
    for i in range(fn.shape[1]):
        on = (fn[:, i] > 0) & pa
        if on.any():
            comp = max(comp, float(-r.point_pos[on, i, 2].min()))
            xy = r.point_pos[on, i, :2]
            slide = max(slide, float(np.max(np.linalg.norm(xy - xy[0], axis=1))))
    loaded = np.nonzero(F[:, 2] > 25.0)[0]
    off = float(ta[loaded[-1]]) if len(loaded) else float("nan")
    ph = (r.t_points >= r.ffc_time) & (r.t_points <= r.release_time)
    mk = r.markers
    hip = projected_separation(mk["LHJC"], mk["RHJC"])[ph]
    sho = projected_separation(mk["LSJC"], mk["RSJC"])[ph]
    kn = knee_flexion(mk["LHJC"], mk["LKJC"], mk["LAJC"])[ph]
    ik = int(np.argmax(kn))
    # from true contact through the true release, at the plate's samples
    # the lab rules on the noise-free markers and forces (the C3D's events add the noise)
    i25 = int(np.argmax(F[:, 2] > 25.0))
    dist = np.linalg.norm(mk["BALL"] - mk["RWJC"], axis=1)
    out = np.nonzero((dist > r.hand_length) & (r.t_points > r.t_analog[i25]))[0]
    rule_release = float(r.t_points[out[0]]) if len(out) else float("nan")
    loaded_phase = (np.arange(len(F)) >= i25) & (r.t_analog <= r.release_time + 1e-9)
    drop = np.nonzero((np.arange(len(F)) > i25) & (F[:, 2] < 25.0))[0]
    first_unload = float(ta[drop[0]]) if len(drop) else float(ta[-1])
    fz_rel = float(np.interp(r.release_time, r.t_analog, F[:, 2]))
    brake = -F[:, 0]
    tz = plate_free_moment(r.point_forces, r.point_pos, r.point_torques)
    on = F[:, 2] > 25.0
    return {
        "fz_release_bw": fz_rel / bw, "fz_min_phase": float(F[loaded_phase, 2].min()),
        "unload_margin": first_unload - (r.release_time - r.ffc_time),
        "ffc_rule_lag": float(r.t_analog[i25] - r.ffc_time), "release_rule_lag": rule_release - r.release_time,
        "com_vz_release": float(np.interp(r.release_time, r.t_points, r.com_vel[:, 2])),
        "com_vz_ffc": float(np.interp(r.ffc_time, r.t_points, r.com_vel[:, 2])),
        "com_vx_ffc": float(np.interp(r.ffc_time, r.t_points, r.com_vel[:, 0])),
        "com_vx_release": float(np.interp(r.release_time, r.t_points, r.com_vel[:, 0])),
        "braking_second_hump_bw": braking_second_hump(brake[pa]) / bw,
        "propulsive_max_bw": float(max(0.0, -brake[pa].min())) / bw,
        "free_moment_max": float(np.nanmax(np.abs(tz[on]))) if on.any() else 0.0,
        "knee_extension_loaded": float(kn[ik] - kn[-1]),
        "knee_ffc": float(kn[0]), "knee_peak": float(kn[ik]),
        "knee_peak_time": float(r.t_points[ph][ik] - r.ffc_time), "knee_release": float(kn[-1]),
        "knee_flexion_after_ffc": float(kn[ik] - kn[0]), "knee_extension_before_release": float(kn[ik] - kn[-1]),
        "peak_vertical_bw": float(F[iz, 2] / bw), "peak_vertical_time": float(ta[iz]),
        "peak_braking_bw": float(-F[ix, 0] / bw), "peak_braking_time": float(ta[ix]),
        "release_speed": float(np.linalg.norm(r.release_velocity)),
        "release_angle": float(np.arcsin(r.release_velocity[2] / np.linalg.norm(r.release_velocity))),
        "release_azimuth": float(np.arctan2(r.release_velocity[1], r.release_velocity[0])),
        "ffc_to_release": float(r.release_time - r.ffc_time),
        "compression": comp, "slide": slide, "lift_off": off,
        "hip_sep_min": float(hip.min()), "hip_sep_max": float(hip.max()),
        "hip_sep_change": float(np.ptp(hip)), "shoulder_sep_change": float(np.ptp(sho)),
        "shoulder_sep_min": float(sho.min()), "shoulder_sep_max": float(sho.max()),
        "wobble_max": float(np.abs(r.wobble).max()),
    }
