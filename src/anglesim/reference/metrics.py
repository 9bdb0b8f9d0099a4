"""Realism figures of a reference trial, from its simulated truth (SI)."""

from __future__ import annotations

import numpy as np

from .athlete import LandmarkSegment, landmark_mass_centre, landmark_model
from .simulate import POINT_RATE_HZ, TrialResult

G = 9.81
#: The spine landmark's C3D label (:data:`anglesim.reference.model.LUMBAR_MARKER`).
LUMBAR = "LJC"
#: The vertical force is screened from this long after the true contact (s): the foot
#: loaded from the end of the landing to release.
LOADED_FROM_S = 0.010


def trunk_angles(markers: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Pelvis and thorax tilts from the lab vertical and the lumbar flexion (rad, per frame).

    The pelvis's long axis is mid-hip -> lumbar joint centre, the thorax's lumbar joint
    centre -> mid-shoulder; tilt is each axis's 3D angle from the vertical; lumbar
    flexion is the thorax axis's angle from the pelvis axis in the pelvis's sagittal
    plane (the plane normal to the hip line), positive forwards.
    """
    hip_mid = 0.5 * (markers["LHJC"] + markers["RHJC"])
    sho_mid = 0.5 * (markers["LSJC"] + markers["RSJC"])
    lum = markers[LUMBAR]

    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    p, u = unit(lum - hip_mid), unit(sho_mid - lum)
    lateral = unit(markers["LHJC"] - markers["RHJC"])
    anterior = unit(np.cross(lateral, p))
    up = unit(np.cross(anterior, lateral))  # the pelvis axis made normal to the hip line
    return {"pelvis_tilt": np.arccos(np.clip(p[:, 2], -1.0, 1.0)),
            "thorax_tilt": np.arccos(np.clip(u[:, 2], -1.0, 1.0)),
            "lumbar_flexion": np.unwrap(np.arctan2(np.sum(u * anterior, axis=1), np.sum(u * up, axis=1)))}


def impulse_velocity(t_points: np.ndarray, com_vel: np.ndarray, t_analog: np.ndarray, force: np.ndarray,
                     mass: float, ffc_time: float) -> tuple[np.ndarray, np.ndarray]:
    """The mass centre's velocity from the plate's impulse, at the frames from contact on.

    From the truth's velocity at the last frame before the true contact, the ground
    reaction ``force`` (n_analog, 3; N, analog samples aligned with the frames, four per
    frame) integrated by the trapezoid rule with gravity: ``v(t) = v(t0) + int (F/m - g)``.

    Returns
    -------
    frames : ndarray of int
        Frame indices from the frame before contact to the end.
    velocity : ndarray, shape (len(frames), 3)
        m/s.
    """
    per = int(round((t_points[1] - t_points[0]) / (t_analog[1] - t_analog[0])))
    k0 = int(np.searchsorted(t_points, ffc_time, side="right")) - 1
    acc = force / mass - np.array([0.0, 0.0, G])
    dt = t_analog[1] - t_analog[0]
    seg = acc[k0 * per:]
    cum = np.vstack([np.zeros(3), np.cumsum(0.5 * (seg[1:] + seg[:-1]) * dt, axis=0)])
    frames = np.arange(k0, min(len(t_points), k0 + (len(cum) - 1) // per + 1))
    return frames, com_vel[k0] + cum[(frames - k0) * per]


def delivery_plane(com: np.ndarray, t_points: np.ndarray, ffc_time: float, release_time: float) -> np.ndarray:
    """The plane of the delivery's in-plane axes (2, 3): the horizontal direction of the
    mass centre's path from the true contact to the true release, and the vertical."""
    i, j = np.searchsorted(t_points, [ffc_time - 1e-9, release_time - 1e-9])  # the frames at or after them
    d = np.array([com[j, 0] - com[i, 0], com[j, 1] - com[i, 1], 0.0])
    return np.vstack([d / np.linalg.norm(d), [0.0, 0.0, 1.0]])


def landmark_figures(markers: dict[str, np.ndarray], t_points: np.ndarray, com: np.ndarray, com_vel: np.ndarray,
                     t_analog: np.ndarray, force: np.ndarray, mass: float, ffc_time: float,
                     release_time: float, models: dict[str, list[LandmarkSegment]]) -> dict[str, float]:
    """The landmark mass centre's demands against the plate, contact to release.

    For each landmark model (``models``: name -> segments), ``<name>_demand_min_bw``, the
    least vertical ground force its mass centre implies, ``m (a_z + g)`` (BW), and
    ``<name>_impulse_gap``, its velocity's largest distance (m/s) from the plate's impulse
    (:func:`impulse_velocity`) in the plane of the delivery (:func:`delivery_plane`, the
    plane the recording projects onto); derivatives by central differences of the frames.
    """
    dt = float(t_points[1] - t_points[0])
    frames, v_imp = impulse_velocity(t_points, com_vel, t_analog, force, mass, ffc_time)
    ph = (t_points >= ffc_time) & (t_points <= release_time)
    in_imp = ph[frames]
    plane = delivery_plane(com, t_points, ffc_time, release_time)
    out = {}
    for name, segments in models.items():
        c = landmark_mass_centre(markers, segments)
        v = np.gradient(c, dt, axis=0)
        a_z = np.gradient(v[:, 2], dt)
        out[f"{name}_demand_min_bw"] = float(((a_z[ph] + G) / G).min())
        out[f"{name}_impulse_gap"] = float(np.linalg.norm((v[frames[in_imp]] - v_imp[in_imp]) @ plane.T, axis=1).max())
    return out


def landmark_models() -> dict[str, list[LandmarkSegment]]:
    """The one-piece-trunk (``landmark``) and the two-segment-trunk (``landmark2``) models."""
    return {"landmark": _LANDMARK_MODELS[0], "landmark2": _LANDMARK_MODELS[1]}


_LANDMARK_MODELS = (landmark_model(False), landmark_model(True))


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


def loaded_minimum_bw(r: TrialResult) -> float:
    """The plate's least vertical force (BW) from :data:`LOADED_FROM_S` after the true contact
    to the true release (issue 18: the foot loaded from the end of the landing to release)."""
    F = r.point_forces.sum(axis=1)[:, 2]
    loaded = (r.t_analog >= r.ffc_time + LOADED_FROM_S) & (r.t_analog <= r.release_time + 1e-9)
    return float(F[loaded].min() / (r.mass * G))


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
    trunk = trunk_angles(mk)
    k_ffc, k_rel = np.nonzero(ph)[0][[0, -1]]
    rate = np.gradient(trunk["lumbar_flexion"], 1.0 / POINT_RATE_HZ)
    figures = landmark_figures(mk, r.t_points, r.com, r.com_vel, r.t_analog, F, r.mass, r.ffc_time, r.release_time,
                               landmark_models())
    return {**figures,
        "fz_min_loaded_bw": loaded_minimum_bw(r),
        "thorax_tilt_ffc": float(trunk["thorax_tilt"][k_ffc]),
        "thorax_tilt_change": float(trunk["thorax_tilt"][k_rel] - trunk["thorax_tilt"][k_ffc]),
        "pelvis_tilt_change": float(trunk["pelvis_tilt"][k_rel] - trunk["pelvis_tilt"][k_ffc]),
        "lumbar_flexion_change": float(trunk["lumbar_flexion"][k_rel] - trunk["lumbar_flexion"][k_ffc]),
        "lumbar_rate_max": float(np.abs(rate[ph]).max()),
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
