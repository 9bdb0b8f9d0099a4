"""From a recorded delivery to model input: :func:`prepare_trial` builds a RecordedTrial.

The steps (SPEC §3), each done by a colleague module and put together here:

1. read the C3D file with a mapping to the anglesim joint-centre names (``c3d``, ``mapping``);
2. the athlete's planar segments from a Yeadon measurement file (``inertia``), with the
   file's ``PROCESSING:Bodymass`` checked against their total;
3. front-foot contact: the first frame whose time is at or after the first plate sample
   with total vertical force above 25 N (``events.front_foot_contact`` on the summed
   plates); ball release: the first frame, from contact on, where the ball marker is
   farther from the bowling wrist centre than the athlete's hand length (the bowling
   hand's wrist-to-fingernail length as measured, :func:`hand_length`);
4. the simulated phase: contact frame to release frame + 10 (the frames of the ball
   release velocity), every joint centre and the ball complete inside it;
5. the plane of the movement from the mid-hip over the phase, projected joint centres,
   the 18 drive channels of the TM variant (``plane.drive_channels``);
6. quintic smoothing splines (``splines.fit_many``) over the phase widened by
   ``spline_margin_frames`` on each side where the data allow: a smoothing spline's
   last few samples are biased (natural end conditions), so the ends are kept outside
   the simulated phase;
7. the recorded targets in the plane at the phase's frame times: ground reaction force
   (horizontal along the plane's forward axis, vertical), trunk orientation, athlete
   mass centre (same segment parameters) and its velocity (from a quintic spline of the
   mass centre), the mass-centre velocity at release, the ball release velocity (mean
   over the ten frames after release, projected), initial conditions at contact.

Times are seconds from the first frame of the file; SI units; angles in radians.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from anglesim.model.trial import InitialConditions, RecordedTrial
from anglesim.recording.c3d import read_c3d
from anglesim.recording.errors import RecordingError
from anglesim.recording.events import CONTACT_THRESHOLD_N, ball_release, ball_release_velocity, front_foot_contact
from anglesim.recording.inertia import planar_segments, whole_body_mass_centre
from anglesim.recording.landmarks import BALL_SEAT_POINT, HEEL_POINT, ball_seat, heel_landmark
from anglesim.recording.mapping import Mapping as JointCentreMapping
from anglesim.recording.mapping import apply_mapping, default_mapping, load_mapping
from anglesim.recording.plane import (
    MovementPlane,
    drive_channels,
    movement_plane,
    project,
    segment_ends,
    trunk_orientation,
)
from anglesim.recording.series import ForceSeries, Recording
from anglesim.recording.splines import QuinticSeries, SplineDrive, fit_many, fit_quintic

__all__ = [
    "AthleteMassWarning",
    "FrontFootWarning",
    "MASS_TOLERANCE",
    "RELEASE_VELOCITY_FRAMES",
    "athlete_measurements",
    "ball_release_frame",
    "contact_frame",
    "hand_length",
    "joint_centre_names",
    "load_recorded_trial",
    "prepare_trial",
    "reference_trials",
]

#: SPEC §3: the ball release velocity is the mean over the ten frames after release.
RELEASE_VELOCITY_FRAMES = 10

#: Largest relative disagreement between the file's body mass and the segments' total.
MASS_TOLERANCE = 0.05

BALL = "ball"


class AthleteMassWarning(UserWarning):
    """The file's body mass and the Yeadon segments' total disagree by more than the tolerance."""


class FrontFootWarning(UserWarning):
    """The plate is first loaded nearer the other foot than the declared front foot."""


def _bundled(*parts: str) -> Path:
    return Path(str(resources.files("anglesim").joinpath("data", *parts)))


def athlete_measurements(measurement_file: str | PathLike[str] | None = None) -> Path:
    """The measurement file to use: the one given, else the bundled athlete's.

    Raises
    ------
    FileNotFoundError
        The file (or, with none given, the bundled ``bowler_measurements.txt``) is absent.
    """
    path = Path(measurement_file) if measurement_file is not None else _bundled("athletes", "bowler_measurements.txt")
    if not path.is_file():
        what = "measurement file" if measurement_file is not None else "bundled measurement file"
        raise FileNotFoundError(f"{path}: no such {what}; pass the athlete's Yeadon measurement file")
    return path


def reference_trials() -> list[Path]:
    """The bundled reference recordings (``data/reference/*.c3d``), sorted by name."""
    folder = _bundled("reference")
    return sorted(folder.glob("*.c3d")) if folder.is_dir() else []


# Yeadon's wrist-to-fingernail length of each hand (A: left arm, B: right arm).
_HAND_LENGTH_KEY = {"left": "La7L", "right": "Lb7L"}


def hand_length(measurement_file: str | PathLike[str], bowling_arm: str = "right") -> float:
    """The bowling hand's own length (m): Yeadon's wrist-to-fingernail ``Lb7L`` (right) or ``La7L``.

    Read from the file as measured: the planar segments average the left and right limbs
    (yeadon's ``symmetric`` option), but the release rule is about the hand that holds
    the ball.

    Raises
    ------
    RecordingError
        The file lacks the measurement or the conversion factor.
    """
    path = Path(measurement_file)
    values: dict[str, float] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        key, sep, value = line.split("#", 1)[0].partition(":")
        if sep:
            try:
                values[key.strip()] = float(value)
            except ValueError:
                continue
    key = _HAND_LENGTH_KEY[bowling_arm]
    for needed in (key, "measurementconversionfactor"):
        if needed not in values:
            raise RecordingError(path, needed, None, "is absent from the measurement file",
                                 context="needed for the hand length of the ball-release rule")
    return values[key] * values["measurementconversionfactor"]


def joint_centre_names(bowling_arm: str = "right") -> list[str]:
    """The joint centres the bowling model needs (recording vocabulary of ``plane``)."""
    names: list[str] = []
    for proximal, distal in segment_ends(bowling_arm).values():
        for name in (proximal, distal):
            if name == "hip_mid":
                names += ["left_hip", "right_hip"]
            elif name not in names:
                names.append(name)
    return list(dict.fromkeys(names))


def contact_frame(recording: Recording, threshold_N: float = CONTACT_THRESHOLD_N) -> tuple[int, float]:
    """Front-foot contact: ``(frame, force onset time in s)`` from the summed plates.

    The frame is the first point frame at or after the first plate sample whose vertical
    force exceeds ``threshold_N`` (N); the onset time is that sample's time.

    Raises
    ------
    RecordingError
        No plate, a force that never exceeds the threshold, or an onset after the last frame.
    """
    total = recording.total_grf()
    onset = front_foot_contact(total, threshold_N)
    times = recording.points.time_s
    slack = 1e-6 / recording.points.rate_hz
    after = np.flatnonzero(times >= onset - slack)
    if after.size == 0:
        raise RecordingError(recording.source, f"{total.name} vertical force", None,
                             f"first exceeds {threshold_N:g} N at t = {onset:.4f} s, after the last frame")
    return int(after[0]), float(onset)


def ball_release_frame(recording: Recording, hand_length_m: float, from_frame: int = 0,
                       bowling_arm: str = "right") -> int:
    """Ball release: the first frame from ``from_frame`` on with the ball beyond the hand length.

    Parameters
    ----------
    recording : Recording
        With the anglesim names ``ball`` and ``<bowling_arm>_wrist``.
    hand_length_m : float
        Wrist centre to fingertip, m.
    from_frame : int
        First frame searched (the contact frame: this delivery's release follows it).

    Raises
    ------
    RecordingError
        Ball or wrist absent, a gap before the release, the ball never (or already at
        ``from_frame``) farther than the hand length.
    """
    points = recording.points
    ball = np.array(points[BALL])
    wrist = np.array(points[f"{bowling_arm}_wrist"])
    # Frames before the search are given distance zero (not NaN, which is a gap), so that
    # the frames ball_release names stay those of the file.
    ball[:from_frame] = 0.0
    wrist[:from_frame] = 0.0
    t = ball_release(ball, wrist, hand_length_m, points.time_s, source=recording.source, series=BALL)
    frame = int(np.searchsorted(points.time_s, t - 1e-9))
    if frame == from_frame and from_frame > 0:
        distance = float(np.linalg.norm(points[BALL][frame] - points[f"{bowling_arm}_wrist"][frame]))
        raise RecordingError(
            recording.source, BALL, points.first_index + frame,
            f"is already {distance:.3f} m from the wrist at front-foot contact, beyond the hand length "
            f"{hand_length_m:.3f} m", rate_hz=points.rate_hz, context="the ball is not in the hand at contact",
        )
    return frame


def _read(path_or_recording: str | PathLike[str] | Recording,
          mapping: JointCentreMapping | str | PathLike[str] | None) -> Recording:
    if isinstance(path_or_recording, Recording):
        recording = path_or_recording
        if mapping is not None:
            mapping = load_mapping(mapping) if not isinstance(mapping, JointCentreMapping) else mapping
            raw = recording.raw_points if recording.raw_points is not None else recording.points
            recording = replace(recording, points=apply_mapping(mapping, raw), raw_points=raw)
        return recording
    return read_c3d(path_or_recording, mapping if mapping is not None else default_mapping())


def _check_mass(recording: Recording, segments_kg: float, measurements: Path, tolerance: float,
                on_mismatch: str) -> dict[str, Any]:
    check: dict[str, Any] = {"file_body_mass_kg": recording.mass_kg, "segments_mass_kg": segments_kg}
    if recording.mass_kg is None:
        check["status"] = "no PROCESSING:Bodymass in the file"
        return check
    relative = abs(recording.mass_kg - segments_kg) / segments_kg
    check["relative_difference"] = relative
    check["status"] = "ok" if relative <= tolerance else "mismatch"
    if relative > tolerance:
        problem = (f"is {recording.mass_kg:.2f} kg but the Yeadon segments of {measurements.name} total "
                   f"{segments_kg:.2f} kg ({100 * relative:.1f} % apart, more than {100 * tolerance:g} %)")
        if on_mismatch == "raise":
            raise RecordingError(recording.source, "PROCESSING:Bodymass", None, problem,
                                 context="the segments' masses are used")
        name = recording.source.name if recording.source is not None else "<no file>"
        warnings.warn(f"{name}: PROCESSING:Bodymass {problem}; the segments' masses are used",
                      AthleteMassWarning, stacklevel=3)
    return check


def _complete(points: Mapping[str, np.ndarray], names: list[str]) -> np.ndarray:
    return np.all([np.all(np.isfinite(points[n]), axis=1) for n in names], axis=0)


def _spline_window(complete: np.ndarray, first: int, last: int, margin: int) -> tuple[int, int]:
    """The phase ``first..last`` widened by up to ``margin`` complete frames on each side."""
    lo = first
    while lo > max(0, first - margin) and complete[lo - 1]:
        lo -= 1
    hi = last
    while hi < min(complete.size - 1, last + margin) and complete[hi + 1]:
        hi += 1
    return lo, hi


def _in_plane(vectors: np.ndarray, plane: MovementPlane) -> np.ndarray:
    """Components (forward, up) of lab-frame vectors (..., 3); NaN passes through."""
    return np.stack([vectors @ plane.forward, vectors @ plane.up], axis=-1)


def _front_foot_check(recording: Recording, total: ForceSeries, frame: int, front_foot: str,
                      plane: MovementPlane) -> dict[str, Any]:
    """Horizontal distance of the centre of pressure from each foot at contact (m)."""
    t = float(recording.points.time_s[frame])
    cop = total.resample([t]).cop_m[0]
    distances = {}
    for side in ("left", "right"):
        foot = np.mean([recording.points[f"{side}_{p}"][frame] for p in ("ankle", "mtp", "toe")], axis=0)
        offset = foot - cop
        horizontal = offset - np.dot(offset, plane.up) * plane.up
        distances[side] = float(np.linalg.norm(horizontal))
    other = "right" if front_foot == "left" else "left"
    check = {"cop_to_foot_m": distances, "front_foot": front_foot}
    if np.isfinite(distances[front_foot]) and distances[other] < distances[front_foot]:
        name = recording.source.name if recording.source is not None else "<no file>"
        warnings.warn(
            f"{name}: at front-foot contact (frame {frame}) the centre of pressure is "
            f"{distances[other]:.2f} m from the {other} foot and {distances[front_foot]:.2f} m from the "
            f"declared front foot ({front_foot}); is the first plate contact the back foot?",
            FrontFootWarning, stacklevel=3,
        )
    return check


def _report(series: Mapping[str, QuinticSeries]) -> dict[str, dict[str, float]]:
    return {name: {"error": s.error, "residual_rms": s.residual_rms, "n_samples": s.n_samples}
            for name, s in series.items()}


@dataclass(frozen=True)
class _Phase:
    contact: int
    release: int
    end: int
    onset_s: float


def prepare_trial(
    path_or_recording: str | PathLike[str] | Recording,
    measurement_file: str | PathLike[str] | None = None,
    mapping: JointCentreMapping | str | PathLike[str] | None = None,
    *,
    bowling_arm: str = "right",
    front_foot: str = "left",
    phase_after_release_frames: int = RELEASE_VELOCITY_FRAMES,
    spline_margin_frames: int = 15,
    mass_tolerance: float = MASS_TOLERANCE,
    on_mass_mismatch: str = "warn",
) -> RecordedTrial:
    """One recorded delivery as model input and score target (module docstring).

    Parameters
    ----------
    path_or_recording : path or Recording
        A C3D file (read with ``mapping``), or a Recording already read (with the
        anglesim names, or raw labels and a ``mapping`` to apply).
    measurement_file : path, optional
        The athlete's Yeadon measurement file; default: the bundled athlete's.
    mapping : Mapping or path, optional
        Joint-centre mapping; default: ``anglesim-default.toml`` (virtual joint-centre
        markers ``LHJC``... and ``BALL``).
    bowling_arm, front_foot : {"right", "left"}
        The arm that carries the ball; the foot that lands on the plate (checked against
        the centre of pressure at contact, :class:`FrontFootWarning`).
    phase_after_release_frames : int
        Frames after the release frame in the phase, and in the release-velocity mean
        (SPEC §3: 10).
    spline_margin_frames : int
        Extra frames fitted on each side of the phase where the data allow.
    mass_tolerance : float
        Largest relative difference between ``PROCESSING:Bodymass`` and the segments'
        total mass (0.05 = 5 %).
    on_mass_mismatch : {"warn", "raise"}
        Beyond the tolerance: an :class:`AthleteMassWarning`, or a RecordingError.

    Returns
    -------
    RecordedTrial
        Drive over the widened window (covers ``[t_start, t_end]``), the phase's frame
        times and recorded targets, initial conditions at contact, events, spline report
        (channel -> error estimate and residual RMS, in channel units; also
        ``trunk_orientation``, ``com_x``, ``com_y``) and ``metadata`` (frames, plane,
        mass check, file events...).

    Raises
    ------
    RecordingError
        Naming the file, series and frames: an absent joint centre or ball, no plate or
        no contact, no release, too few frames after release, a gap inside the phase.
    FileNotFoundError
        The C3D or measurement file is absent.
    """
    if front_foot not in ("left", "right"):
        raise ValueError(f"front_foot must be 'left' or 'right', not {front_foot!r}")
    if on_mass_mismatch not in ("warn", "raise"):
        raise ValueError(f"on_mass_mismatch must be 'warn' or 'raise', not {on_mass_mismatch!r}")
    recording = _read(path_or_recording, mapping)
    source = recording.source
    measurements = athlete_measurements(measurement_file)
    segments = planar_segments(measurements, bowling_arm)
    athlete_mass = float(sum(s.mass_kg for s in segments.values()))
    mass_check = _check_mass(recording, athlete_mass, measurements, mass_tolerance, on_mass_mismatch)

    points = recording.points
    names = joint_centre_names(bowling_arm)
    missing = [name for name in names + [BALL] if name not in points]
    if missing:
        held = sorted(points.names)
        shown = ", ".join(held[:8]) + (f" and {len(held) - 8} more" if len(held) > 8 else "")
        raise RecordingError(source, missing[0], None, f"is absent (the recording holds {shown})",
                             context="read the file with a mapping to the anglesim joint-centre names")
    times = points.time_s
    hand = hand_length(measurements, bowling_arm)

    contact, onset = contact_frame(recording)
    release = ball_release_frame(recording, hand, contact, bowling_arm)
    # Raises, naming the file, when fewer frames follow the release.
    ball_velocity = ball_release_velocity(points[BALL], times, float(times[release]), phase_after_release_frames,
                                          source=source, series=BALL)
    phase = _Phase(contact, release, release + phase_after_release_frames, onset)
    recording.check_phase(float(times[phase.contact]), float(times[phase.end]), names + [BALL])

    complete = _complete(points.points, names)
    lo, hi = _spline_window(complete, phase.contact, phase.end, spline_margin_frames)
    window = {name: np.asarray(points[name][lo:hi + 1]) for name in names}
    in_phase = slice(phase.contact - lo, phase.end - lo + 1)
    try:
        plane = movement_plane({n: v[in_phase] for n, v in window.items()}, vertical_axis=recording.vertical_axis)
    except ValueError as error:  # the mid-hip hardly moves: no direction of movement
        raise RecordingError(source, "hip_mid", (phase.contact, phase.end), str(error),
                             rate_hz=points.rate_hz) from None
    projected = project(window, plane)
    window_times = np.asarray(times[lo:hi + 1])

    fits = fit_many(window_times, drive_channels(projected, bowling_arm))
    drive = SplineDrive(fits)
    trunk = trunk_orientation(projected)
    com = whole_body_mass_centre(segments, projected)
    extra = {
        "trunk_orientation": fit_quintic(window_times, trunk, name="trunk_orientation", angle=True),
        "com_x": fit_quintic(window_times, com[:, 0], name="com_x"),
        "com_y": fit_quintic(window_times, com[:, 1], name="com_y"),
    }

    phase_times = window_times[in_phase]
    t_start, t_release, t_end = float(times[phase.contact]), float(times[phase.release]), float(times[phase.end])
    total = recording.total_grf()
    grf = _in_plane(total.resample(phase_times).force_N, plane)

    def com_velocity(t: np.ndarray | float) -> np.ndarray:
        return np.stack([extra["com_x"].velocity(t), extra["com_y"].velocity(t)], axis=-1)

    initial = InitialConditions(
        com_position_m=(float(extra["com_x"].value(t_start)), float(extra["com_y"].value(t_start))),
        com_velocity_m_per_s=tuple(float(v) for v in com_velocity(t_start)),
        trunk_orientation_rad=float(extra["trunk_orientation"].value(t_start)),
        trunk_angular_velocity_rad_per_s=float(extra["trunk_orientation"].velocity(t_start)),
    )
    projected_points = {name: values[in_phase] for name, values in projected.items()}
    projected_points[BALL] = _in_plane(np.asarray(points[BALL][phase.contact:phase.end + 1]) - plane.origin, plane)
    for side in ("left", "right"):  # heel landmarks, where the mapping and the file have them
        if f"{side}_heel" in points:
            projected_points[f"{side}_heel"] = _in_plane(
                np.asarray(points[f"{side}_heel"][phase.contact:phase.end + 1]) - plane.origin, plane)
    landmarks = {f"{bowling_arm}_hand.{BALL_SEAT_POINT}": ball_seat(projected_points, phase.release - phase.contact,
                                                                    bowling_arm)}
    landmarks.update({f"{side}_rearfoot.{HEEL_POINT}": heel_landmark(projected_points, side)
                      for side in ("left", "right")})

    report = _report(fits)
    report.update(_report(extra))
    name = source.stem if source is not None else "recording"
    metadata = {
        "rate_hz": points.rate_hz,
        "plate_rate_hz": total.rate_hz,
        "n_frames": points.n_frames,
        "plates": len(recording.plates),
        "contact_frame": phase.contact,
        "release_frame": phase.release,
        "end_frame": phase.end,
        "spline_window_frames": (lo, hi),
        "force_onset_s": phase.onset_s,
        "hand_length_m": hand,
        "ball_release_velocity_lab_m_per_s": tuple(float(v) for v in ball_velocity),
        "plane": {"origin_m": plane.origin.tolist(), "forward": plane.forward.tolist(), "up": plane.up.tolist()},
        "vertical_axis": "xyz"[recording.vertical_axis],
        "vertical_axis_source": recording.vertical_axis_source,
        "measurement_file": str(measurements),
        "mass_check": mass_check,
        "front_foot_check": _front_foot_check(recording, total, phase.contact, front_foot, plane),
        "file_events": {k: list(v) for k, v in recording.events.items()},
        "bowling_arm": bowling_arm,
        "front_foot": front_foot,
        "height_m": recording.height_m,
        "landmarks_m": landmarks,
    }
    return RecordedTrial(
        name=name,
        source=str(source) if source is not None else "",
        drive=drive,
        t_start=t_start,
        t_end=t_end,
        frame_interval_s=1.0 / points.rate_hz,
        initial=initial,
        times_s=phase_times,
        grf_N=grf,
        trunk_orientation_rad=trunk[in_phase],
        com_position_m=com[in_phase],
        com_velocity_m_per_s=com_velocity(phase_times),
        ball_release_time_s=t_release,
        ball_release_velocity_m_per_s=_in_plane(ball_velocity, plane),
        com_velocity_at_release_m_per_s=com_velocity(t_release),
        athlete_mass_kg=athlete_mass,
        projected_points=projected_points,
        # the recorded release velocity is a mean over the frames after release: for a ball
        # in free flight, its velocity at their middle (anglesim.score compares there)
        events={"front_foot_contact": t_start, "ball_release": t_release,
                "ball_release_velocity": 0.5 * (t_release + float(times[phase.release + phase_after_release_frames]))},
        spline_report=report,
        metadata=metadata,
    )


def load_recorded_trial(spec: str | PathLike[str], **options: Any) -> RecordedTrial:
    """Resolve a trial named on the command line and prepare it.

    Parameters
    ----------
    spec : str or path
        ``reference:N`` for the N-th (1-based, by file name) bundled reference recording
        (``data/reference/*.c3d``), or the path of a C3D file.
    **options
        Passed to :func:`prepare_trial`.

    Raises
    ------
    ValueError
        A malformed ``reference:`` name or an N beyond the bundled trials.
    FileNotFoundError
        An absent file.
    """
    return prepare_trial(trial_path(spec), **options)


def trial_path(spec: str | PathLike[str]) -> Path:
    """The file a trial name stands for: ``reference:N`` (the N-th bundled reference
    recording, by file name) or a path.

    Raises
    ------
    ValueError
        A malformed ``reference:`` name or an N beyond the bundled trials.
    """
    text = str(spec)
    if text.startswith("reference:"):
        number = text.split(":", 1)[1]
        if not number.isdigit() or int(number) < 1:
            raise ValueError(f"{text!r}: write reference:N with N = 1, 2, ...")
        trials = reference_trials()
        if int(number) > len(trials):
            raise ValueError(f"{text!r}: {len(trials)} bundled reference trial(s) in {_bundled('reference')}")
        return trials[int(number) - 1]
    return Path(text)
