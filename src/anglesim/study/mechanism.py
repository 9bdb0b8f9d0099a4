"""The mechanism, from the truth: how far each variant's link system is from the 3D body.

No dynamics. For each variant and trial the planar link system is placed on the
recorded mid-hip (the mean of the projected hip centres) and the recorded trunk angle,
and shaped by the trial's driven angles and lengths (the prescribed shape of
:func:`anglesim.simulation.kinematics.shape`). Its hip centres, shoulder centres, front
MTP, ball point and whole-body mass centre are compared, frame by frame from contact to
release, with the reference bowler's 3D truth (``<trial>_truth.npz``: noise-free joint
centres, mass centre and its velocity), projected into the trial's plane as the
recording side projects (components along the plane's forward and up axes, from its
origin).

The paper explains its result by a better mass-centre location in the variants with
hip and shoulder widths; the table shows whether that holds on a trial.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from anglesim.model.description import ModelDescription, wobbling_split
from anglesim.model.trial import RecordedTrial
from anglesim.recording.plane import Layout, add_mid_points, trunk_orientation
from anglesim.recording.splines import fit_quintic
from anglesim.simulation.kinematics import Shape, shape

# The table's columns: RMS error (2D distance) over contact to release.
COLUMNS = ("hip_centres_mm", "shoulder_centres_mm", "front_mtp_mm", "ball_mm", "com_position_mm",
           "com_velocity_m_per_s")

# The truth file's marker of each compared point, by side (L/R prefix).
_TRUTH_MARKER = {"hip": "HJC", "shoulder": "SJC", "mtp": "MTP"}


def truth_path(trial: RecordedTrial) -> Path:
    """The truth file beside a reference trial's C3D (``bowl_NN.c3d`` -> ``bowl_NN_truth.npz``)."""
    source = Path(trial.source)
    return source.with_name(f"{source.stem}_truth.npz")


def project(points: np.ndarray, plane: Mapping[str, object]) -> np.ndarray:
    """Lab points (..., 3), m, as (forward, up) components from the plane's origin, m."""
    origin, forward, up = (np.asarray(plane[k], dtype=float) for k in ("origin_m", "forward", "up"))
    rel = np.asarray(points, dtype=float) - origin
    return np.stack([rel @ forward, rel @ up], axis=-1)


def project_vector(vectors: np.ndarray, plane: Mapping[str, object]) -> np.ndarray:
    """Lab vectors (..., 3) as (forward, up) components (no origin)."""
    forward, up = (np.asarray(plane[k], dtype=float) for k in ("forward", "up"))
    v = np.asarray(vectors, dtype=float)
    return np.stack([v @ forward, v @ up], axis=-1)


def to_global(relative: np.ndarray, origin: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Root-frame points (n, 2) relative to the root origin, placed at ``origin`` (n, 2)
    turned by the root's global angle (n,), rad."""
    c, s = np.cos(angle), np.sin(angle)
    return origin + np.stack([c * relative[:, 0] - s * relative[:, 1], s * relative[:, 0] + c * relative[:, 1]], -1)


def mass_centre(model: ModelDescription, sh: Shape) -> np.ndarray:
    """The whole-body mass centre (rigid part and wobbling masses at their attachments)
    relative to the root origin, root frame, (n, 2) m."""
    total = sh.rigid_mass * sh.G[0]
    mass = sh.rigid_mass
    for w in model.wobbling_masses:
        mw = wobbling_split(model.segments[w.segment], w)["wobbling_mass_kg"]
        total = total + mw * (sh.points[f"attachment:{w.name}"][0] + sh.G[0])
        mass += mw
    return total / mass


def phase_frames(trial: RecordedTrial) -> np.ndarray:
    """Indices into ``trial.times_s`` from contact to release (both included)."""
    t = trial.times_s
    half = 0.5 * trial.frame_interval_s
    return np.flatnonzero((t >= trial.t_start - half) & (t <= trial.events["ball_release"] + half))


def root_placement(model: ModelDescription, trial: RecordedTrial) -> tuple[np.ndarray, np.ndarray]:
    """The recorded root origin (n, 2) m and root orientation (n,) rad at the trial's frames:
    the mid-hip and the trunk angle for the one-piece trunk; the root's proximal landmark
    and its axis's angle where the scored trunk line is not the root's (the two-segment
    trunk's thorax, from the lumbar landmark)."""
    if model.metadata.get("trunk_line") is None:
        return 0.5 * (trial.projected_points["left_hip"] + trial.projected_points["right_hip"]), \
            trial.trunk_orientation_rad
    layout = Layout.from_model(model)
    points = add_mid_points(trial.projected_points)
    return points[layout.segments[model.root][0]], trunk_orientation(points, layout)


def placed_points(model: ModelDescription, variant: str, trial: RecordedTrial) -> dict[str, np.ndarray]:
    """The variant's link system on the recorded mid-hip and trunk angle at the trial's
    frames: ``hips`` and ``shoulders`` (n, 2, 2: left then right), ``front_mtp``,
    ``ball``, ``com`` (n, 2) m, and ``com_velocity`` (n, 2) m/s (the quintic smoothing
    spline the recording fits to its mass centre, differentiated)."""
    t = trial.times_s
    sh = shape(model, variant, trial.drive, t)
    hip_mid, theta = root_placement(model, trial)
    front = trial.metadata.get("front_foot", "left")
    imp = model.implement

    def place(vec: np.ndarray) -> np.ndarray:
        return to_global(vec, hip_mid, theta)

    child = {j.name: j.child for j in model.joints}
    out = {
        "hips": np.stack([place(sh.origins[child[f"{side}_hip"]][0]) for side in ("left", "right")], axis=1),
        "shoulders": np.stack([place(sh.origins[child[f"{side}_shoulder"]][0]) for side in ("left", "right")],
                              axis=1),
        "front_mtp": place(sh.origins[child[f"{front}_mtp"]][0]),
        "ball": place(sh.segment_points[imp.segment][imp.point][0]),
        "com": place(mass_centre(model, sh)),
    }
    out["com_velocity"] = np.stack([fit_quintic(t, out["com"][:, k], name=f"com_{'xy'[k]}").velocity(t)
                                    for k in range(2)], axis=-1)
    return out


def truth_points(trial: RecordedTrial, truth: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The 3D truth at the trial's frames, projected as the recording projects: the
    keys of :func:`placed_points`."""
    plane = trial.metadata["plane"]
    times = np.asarray(truth["t_points"])
    rows = np.array([int(np.argmin(np.abs(times - ti))) for ti in trial.times_s])
    if np.max(np.abs(times[rows] - trial.times_s)) > 1e-6:
        raise ValueError(f"{trial.name}: the truth file's frames do not match the recording's")
    labels = [str(x) for x in truth["marker_labels"]]
    markers = np.asarray(truth["markers"])[rows]

    def marker(name: str) -> np.ndarray:
        return project(markers[:, labels.index(name)], plane)

    front = trial.metadata.get("front_foot", "left")[0].upper()
    return {
        "hips": np.stack([marker("LHJC"), marker("RHJC")], axis=1),
        "shoulders": np.stack([marker("LSJC"), marker("RSJC")], axis=1),
        "front_mtp": marker(f"{front}MTP"),
        "ball": marker("BALL"),
        "com": project(np.asarray(truth["com"])[rows], plane),
        "com_velocity": project_vector(np.asarray(truth["com_vel"])[rows], plane),
    }


def rms_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Root mean square of the 2D distances between ``a`` and ``b`` (..., 2), over all points."""
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=-1))))


def mechanism_row(model: ModelDescription, variant: str, trial: RecordedTrial,
                  truth: Mapping[str, np.ndarray]) -> dict:
    """One variant's placement errors on one trial, RMS over contact to release (:data:`COLUMNS`)."""
    frames = phase_frames(trial)
    placed, true = placed_points(model, variant, trial), truth_points(trial, truth)
    err = {key: rms_distance(placed[key][frames], true[key][frames]) for key in placed}
    row = {"variant": variant, "trial": trial.name, "frames": int(frames.size)}
    for column, key in zip(COLUMNS, ("hips", "shoulders", "front_mtp", "ball", "com", "com_velocity")):
        row[column] = err[key] if key == "com_velocity" else 1000.0 * err[key]
    return row


def mechanism_rows(model: ModelDescription, variants: Sequence[str], trials: Sequence[RecordedTrial]) -> list[dict]:
    """:func:`mechanism_row` for each variant and each trial that has a truth file (others are skipped)."""
    rows = []
    for trial in trials:
        path = truth_path(trial)
        if not path.is_file():
            continue
        with np.load(path) as truth:
            data = {k: truth[k] for k in ("t_points", "marker_labels", "markers", "com", "com_vel")}
        rows.extend(mechanism_row(model, v, trial, data) for v in variants)
    return rows


MECHANISM_NOTE = ("Each variant's link system placed on the recorded mid-hip and trunk angle with the trial's driven "
                  "angles and lengths, no dynamics, against the 3D truth projected into the trial's plane: RMS over "
                  "contact to release of the 2D distance (both hips, both shoulders), mm; mass-centre velocity m/s "
                  "(the placed mass centre's quintic smoothing spline, against the truth's).")


def mechanism_markdown(rows: Sequence[dict]) -> str:
    """The table as Markdown (one line per variant and trial)."""
    head = ["variant", "trial", *COLUMNS]
    lines = [MECHANISM_NOTE, "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        cells = [r["variant"], r["trial"], *(f"{r[c]:.1f}" if c.endswith("_mm") else f"{r[c]:.3f}" for c in COLUMNS)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def mechanism_csv(rows: Sequence[dict]) -> str:
    """The table as CSV (full precision)."""
    head = ["variant", "trial", "frames", *COLUMNS]
    return "\n".join([",".join(head), *(",".join(str(r[c]) for c in head) for r in rows)]) + "\n"
