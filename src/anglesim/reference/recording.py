"""Write a simulated trial as a lab would record it: C3D (ezc3d) plus a truth file.

C3D content:

* ``POINT``: the joint-centre virtual markers ``LTOE LMTP LAJC LKJC LHJC LSJC LEJC
  LWJC LHND`` and the same with ``R``, ``HEADTOP`` and ``BALL``; 300 Hz, mm, lab
  frame (z up, run-up along +x), Gaussian noise of 1 mm per coordinate.
* ``ANALOG``: one Type-2 force platform (Kistler 9287B size, 900 x 600 mm) at
  1200 Hz, channels ``Fx1 Fy1 Fz1 Mx1 My1 Mz1`` in N and N mm, ``SCALE`` 1,
  ``OFFSET`` 0, ``GEN_SCALE`` 1 (the stored numbers are the physical values).
  Platform frame: x along lab x, y along lab -y, z down (the usual plate frame);
  the channels carry the reaction on the foot (the negated load on the plate), the moments are about the
  transducer origin 40 mm below the surface centre. ``FORCE_PLATFORM:ORIGIN`` is the
  surface centre relative to the transducer origin in the plate frame (0, 0, -40)
  mm. Plate noise: 2 N and 1 N m (Gaussian), plus a small constant offset per channel.
* ``EVENT``: ``Front Foot Contact`` (first analog sample with Fz > 25 N) and ``Ball
  Release`` (first frame where BALL is farther from RWJC than the hand length), the
  rules of Felton et al. (2019); the true times are in the truth file.
* ``PROCESSING:Bodymass`` (kg) and ``PROCESSING:Height`` (mm), as Vicon Nexus writes
  them; ``SUBJECTS:NAMES``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .simulate import ANALOG_PER_POINT, MARKERS, POINT_RATE_HZ, TrialResult

PLATE_SIZE_M = (0.9, 0.6)
#: Lab position of the plate's surface centre (m): lab origin at a plate corner.
PLATE_CENTRE_M = np.array([0.45, 0.30, 0.0])
PLATE_DEPTH_M = 0.040
MARKER_NOISE_M = 0.001
FORCE_NOISE_N = 2.0
MOMENT_NOISE_NM = 1.0
FFC_THRESHOLD_N = 25.0
#: Lab-to-plate rotation (plate axes as rows in lab coordinates).
R_PLATE = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def plate_corners_m() -> np.ndarray:
    """Plate corners (3 x 4, lab, m) in the C3D order: plate quadrants (+x,+y), (-x,+y),
    (-x,-y), (+x,-y) of the plate frame."""
    a, b = PLATE_SIZE_M[0] / 2, PLATE_SIZE_M[1] / 2
    local = np.array([[a, b, 0], [-a, b, 0], [-a, -b, 0], [a, -b, 0]])
    return (PLATE_CENTRE_M[:, None] + R_PLATE.T @ local.T)


def plate_channels(forces: np.ndarray, points: np.ndarray, free_moment: np.ndarray) -> np.ndarray:
    """Type-2 plate channels from contact-point forces.

    Parameters
    ----------
    forces : ndarray (n, k, 3)
        Ground reaction force on the foot at each of k points (N, lab).
    points : ndarray (n, k, 3)
        Where each acts (m, lab).
    free_moment : ndarray (n, k)
        Free moments about the vertical on the foot (N m).

    Returns
    -------
    ndarray (n, 6)
        Fx, Fy, Fz (N) and Mx, My, Mz (N m) applied to the plate, plate frame,
        about the transducer origin.
    """
    origin_lab = PLATE_CENTRE_M + R_PLATE.T @ np.array([0.0, 0.0, PLATE_DEPTH_M])
    f_on_plate = -forces
    r = points - origin_lab
    m_lab = np.cross(r, f_on_plate).sum(axis=1)
    m_lab[:, 2] += -free_moment.sum(axis=1)
    f_lab = f_on_plate.sum(axis=1)
    return np.hstack([f_lab @ R_PLATE.T, m_lab @ R_PLATE.T])


def _add_int(c: object, group: str, name: str, values: list[int], shape: list[int]) -> None:
    """Add an INT parameter (ezc3d's python ``add_parameter`` stores numbers as floats,
    and its force-platform reader wants USED, TYPE and CHANNEL as INT)."""
    from ezc3d import ezc3d as swig

    param = swig.Parameter(name, "")
    param.set(swig.VecInt([int(v) for v in values]), swig.VecUInt([int(s) for s in shape]))
    c["parameters"].add_parameter(group, param)


def detect_events(t_points: np.ndarray, markers: dict[str, np.ndarray], t_analog: np.ndarray,
                  fz: np.ndarray, hand_length: float) -> tuple[float, float]:
    """Lab-rule events (s from the first frame): FFC and ball release."""
    on = np.nonzero(fz > FFC_THRESHOLD_N)[0]
    ffc = float(t_analog[on[0]]) if len(on) else float("nan")
    dist = np.linalg.norm(markers["BALL"] - markers["RWJC"], axis=1)
    out = np.nonzero((dist > hand_length) & (t_points > ffc))[0]
    rel = float(t_points[out[0]]) if len(out) else float("nan")
    return ffc, rel


@dataclass
class Measured:
    """A trial as the lab measured it: noisy markers (m), plate channels and the rule events.

    ``ffc`` and ``release`` are the lab rules' times (s from the first frame).
    """

    n_frames: int
    markers: dict[str, np.ndarray]
    channels: np.ndarray  # (n_analog, 6) Fx Fy Fz (N) Mx My Mz (N mm), reaction on the foot
    t_analog: np.ndarray
    ffc: float
    release: float


def measure(r: TrialResult, rng: np.random.Generator) -> Measured:
    """Add the lab's noise to a simulated trial and find its events by the lab's rules."""
    # C3D wants ANALOG_PER_POINT analog samples per frame: the last simulated frame
    # (which has only its first analog sample) is dropped.
    n = len(r.t_points) - 1
    na = n * ANALOG_PER_POINT
    mk_m = {k: r.markers[k][:n] + rng.normal(0.0, MARKER_NOISE_M, (n, 3)) for k in MARKERS}
    # The channels carry the reaction on the foot (the negated load on the plate), the
    # convention of the lab files ezc3d reads with an upward vertical force, such as the
    # Kistler recording in ../shared/data, and the one anglesim's reader expects.
    ch = -plate_channels(r.point_forces[:na], r.point_pos[:na], r.point_torques[:na])
    offsets = rng.normal(0.0, [1.0, 1.0, 2.0, 0.5, 0.5, 0.3])
    noise = rng.normal(0.0, 1.0, ch.shape) * np.array([FORCE_NOISE_N] * 3 + [MOMENT_NOISE_NM] * 3)
    ch = ch + offsets + noise
    ch[:, 3:] *= 1000.0  # N m -> N mm
    t_analog = r.t_analog[:na]
    # plate z is down and the channel is the reaction on the foot: -Fz1 is the vertical GRF
    ffc, rel = detect_events(r.t_points[:n], mk_m, t_analog, -ch[:, 2], r.hand_length)
    return Measured(n, mk_m, ch, t_analog, ffc, rel)


def write_trial(r: TrialResult, meas: Measured, c3d_path: str | Path, truth_path: str | Path,
                name: str, metrics: dict[str, float] | None = None) -> dict:
    """Write one measured trial's C3D and truth files; returns the truth summary (dict)."""
    import ezc3d

    from .metrics import plate_free_moment

    n, na, mk_m, ch = meas.n_frames, len(meas.t_analog), meas.markers, meas.channels
    ffc, rel = meas.ffc, meas.release
    pts = np.ones((4, len(MARKERS), n))
    for i, k in enumerate(MARKERS):
        pts[:3, i, :] = mk_m[k].T * 1000.0

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(POINT_RATE_HZ)]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(MARKERS)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["data"]["points"] = pts
    c["parameters"]["ANALOG"]["RATE"]["value"] = [float(POINT_RATE_HZ * ANALOG_PER_POINT)]
    labels = ["Fx1", "Fy1", "Fz1", "Mx1", "My1", "Mz1"]
    c["parameters"]["ANALOG"]["LABELS"]["value"] = labels
    c["parameters"]["ANALOG"]["UNITS"]["value"] = ["N", "N", "N", "Nmm", "Nmm", "Nmm"]
    c["parameters"]["ANALOG"]["SCALE"]["value"] = [1.0] * 6
    c["parameters"]["ANALOG"]["OFFSET"]["value"] = [0] * 6
    c["parameters"]["ANALOG"]["GEN_SCALE"]["value"] = [1.0]
    c["data"]["analogs"] = ch.T[None, :, :]
    _add_int(c, "FORCE_PLATFORM", "USED", [1], [1])
    _add_int(c, "FORCE_PLATFORM", "TYPE", [2], [1])
    _add_int(c, "FORCE_PLATFORM", "ZERO", [1, 0], [2])
    c.add_parameter("FORCE_PLATFORM", "CORNERS", (plate_corners_m() * 1000.0)[:, :, None])
    c.add_parameter("FORCE_PLATFORM", "ORIGIN", np.array([[0.0], [0.0], [-PLATE_DEPTH_M * 1000.0]]))
    _add_int(c, "FORCE_PLATFORM", "CHANNEL", list(range(1, 7)), [6, 1])
    c.add_parameter("PROCESSING", "Bodymass", [round(r.mass, 2)])
    c.add_parameter("PROCESSING", "Height", [round(r.height * 1000.0, 1)])
    c.add_parameter("SUBJECTS", "NAMES", ["ReferenceBowler"])
    _add_int(c, "SUBJECTS", "USED", [1], [1])
    c.add_event([0, ffc], "Left", "Front Foot Contact", "first plate sample with Fz > 25 N",
                "ReferenceBowler", 1)
    c.add_event([0, rel], "Right", "Ball Release", "BALL farther from RWJC than the hand length",
                "ReferenceBowler", 2)
    c.write(str(c3d_path))

    ph = (r.t_points >= r.ffc_time) & (r.t_points <= r.release_time)
    truth = {
        "name": name,
        "params": r.params.as_dict(),
        "ffc_time_s": r.ffc_time,
        "release_time_s": r.release_time,
        "release_velocity_m_s": r.release_velocity.tolist(),
        "release_speed_m_s": float(np.linalg.norm(r.release_velocity)),
        "release_velocity_10frame_mean_m_s": r.release_velocity_10.tolist(),
        "ffc_event_s": ffc, "release_event_s": rel,
        "mass_kg": r.mass, "height_m": r.height,
        "n_frames_in_phase": int(ph.sum()),
        "separation_scale": r.params.separation_scale,
        "metrics": metrics or {},
    }
    save_npz_deterministic(
        truth_path,
        t_points=r.t_points, t_analog=r.t_analog[:na],
        markers=np.stack([r.markers[k] for k in MARKERS], axis=1), marker_labels=np.array(MARKERS),
        qpos=r.qpos, qvel=r.qvel, com=r.com, com_vel=r.com_vel, ball_vel=r.ball_vel,
        point_forces=r.point_forces[:na], point_pos=r.point_pos[:na],
        point_free_moments=r.point_torques[:na],
        free_moment=plate_free_moment(r.point_forces[:na], r.point_pos[:na], r.point_torques[:na]),
        point_labels=np.array(["heel", "mtp", "toe"]),
        wobble=r.wobble, wobble_labels=np.array(r.wobble_names),
        joint_labels=np.array(r.joint_names), qpos_labels=np.array(r.qpos_labels),
        release_velocity=r.release_velocity, release_velocity_10frame_mean=r.release_velocity_10,
        ffc_time=r.ffc_time, release_time=r.release_time, hand_length=r.hand_length,
        wobble_masses=np.array(r.wobble_masses), **_landmark_arrays(),
        summary=np.array(json.dumps(truth)),
    )
    return truth


def _landmark_arrays() -> dict[str, np.ndarray]:
    """The recording's landmark models as arrays, so that a check reading the files with
    numpy alone can rebuild the landmark mass centre: per model (``landmark``: the paper's
    one-piece trunk; ``landmark2``: the trunk split at the spine landmark) each segment's
    name, proximal and distal markers (``A+B`` a mid-point), mass (kg) and mass-centre
    fraction from proximal to distal."""
    from .metrics import landmark_models

    out = {}
    for key, segments in landmark_models().items():
        out[f"{key}_segments"] = np.array([s.name for s in segments])
        out[f"{key}_proximal"] = np.array(["+".join(s.proximal) for s in segments])
        out[f"{key}_distal"] = np.array(["+".join(s.distal) for s in segments])
        out[f"{key}_mass"] = np.array([s.mass for s in segments])
        out[f"{key}_fraction"] = np.array([s.fraction for s in segments])
    return out


def save_npz_deterministic(path: str | Path, **arrays: np.ndarray) -> None:
    """``np.savez_compressed`` without the zip timestamps, so rebuilds are bit-identical."""
    import io
    import zipfile

    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue())
