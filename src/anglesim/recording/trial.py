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

from anglesim.model.description import ModelDescription
from anglesim.model.trial import InitialConditions, RecordedTrial
from anglesim.recording.athlete import model_for
from anglesim.recording.body import body_for
from anglesim.recording.checks import (
    check_front_foot,
    check_frozen,
    check_segment_lengths,
    check_stature,
    check_vertical,
)
from anglesim.recording.errors import RecordingError
from anglesim.recording.events import (
    CONTACT_THRESHOLD_N,
    ball_release,
    ball_release_velocity,
    front_foot_contact,
    named_events,
    read_events_csv,
)
from anglesim.recording.inertia import model_mass_centre
from anglesim.recording.mapping import Mapping as JointCentreMapping
from anglesim.recording.mapping import apply_mapping, load_mapping
from anglesim.recording.plane import (
    Layout,
    MovementPlane,
    add_mid_points,
    bowler_layout,
    drive_channels,
    movement_plane,
    project,
    trunk_orientation,
)
from anglesim.recording.read import RecordingOptions, read_recording
from anglesim.recording.series import Recording
from anglesim.recording.splines import QuinticSeries, SplineDrive, fit_many, fit_quintic

__all__ = [
    "AthleteMassWarning",
    "GROUND_PENETRATION_TOLERANCE_M",
    "GroundWarning",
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


#: A model contact point this far below the ground at the first sample (m), where the
#: recorded vertical force is below one body weight, starts the simulation compressed
#: beyond what the force explains (a spring of the paper's stiffness would push several
#: body weights): reported as a :class:`GroundWarning` and in the metadata's ``ground``.
GROUND_PENETRATION_TOLERANCE_M = 0.02


class GroundWarning(UserWarning):
    """The first sample starts compressed beyond what the recorded force explains."""


class AthleteMassWarning(UserWarning):
    """The file's body mass and the Yeadon segments' total disagree by more than the tolerance."""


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
    """The landmarks the bundled bowling model needs (its ``[landmarks]``)."""
    return bowler_layout(bowling_arm).landmark_names()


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
                       wrist: str = "right_wrist", ball: str = BALL) -> int:
    """Ball release: the first frame from ``from_frame`` on with the ball beyond the hand length.

    Parameters
    ----------
    recording : Recording
        With the landmarks ``ball`` and ``wrist``.
    hand_length_m : float
        Wrist centre to fingertip, m.
    from_frame : int
        First frame searched (the contact frame: this delivery's release follows it).
    wrist, ball : str
        The landmarks (the model's: the proximal end of the implement's segment, and the
        implement's own).

    Raises
    ------
    RecordingError
        Ball or wrist absent, a gap before the release, the ball never (or already at
        ``from_frame``) farther than the hand length.
    """
    points = recording.points
    ball_name, wrist_name = ball, wrist
    ball_xyz = np.array(points[ball_name])
    wrist_xyz = np.array(points[wrist_name])
    # Frames before the search are given distance zero (not NaN, which is a gap), so that
    # the frames ball_release names stay those of the file.
    ball_xyz[:from_frame] = 0.0
    wrist_xyz[:from_frame] = 0.0
    t = ball_release(ball_xyz, wrist_xyz, hand_length_m, points.time_s, source=recording.source, series=ball_name)
    frame = int(np.searchsorted(points.time_s, t - 1e-9))
    if frame == from_frame and from_frame > 0:
        distance = float(np.linalg.norm(points[ball_name][frame] - points[wrist_name][frame]))
        raise RecordingError(
            recording.source, ball_name, points.first_index + frame,
            f"is already {distance:.3f} m from the wrist at front-foot contact, beyond the hand length "
            f"{hand_length_m:.3f} m", rate_hz=points.rate_hz, context="the ball is not in the hand at contact",
        )
    return frame


def _read(path_or_recording: str | PathLike[str] | Recording,
          mapping: JointCentreMapping | str | PathLike[str] | None,
          options: RecordingOptions) -> Recording:
    if isinstance(path_or_recording, Recording):
        recording = path_or_recording
        if mapping is not None:
            mapping = load_mapping(mapping) if not isinstance(mapping, JointCentreMapping) else mapping
            raw = recording.raw_points if recording.raw_points is not None else recording.points
            recording = replace(recording, points=apply_mapping(mapping, raw), raw_points=raw)
        return recording
    if mapping is not None and options.mapping is None:
        if isinstance(mapping, JointCentreMapping):
            recording = read_recording(path_or_recording, replace(options, mapping=None))
            raw = recording.raw_points if recording.raw_points is not None else recording.points
            return replace(recording, points=apply_mapping(mapping, raw), raw_points=raw)
        options = replace(options, mapping=str(mapping))
    return read_recording(path_or_recording, options)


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


def _report(series: Mapping[str, QuinticSeries]) -> dict[str, dict[str, float]]:
    return {name: {"error": s.error, "residual_rms": s.residual_rms, "n_samples": s.n_samples}
            for name, s in series.items()}


@dataclass(frozen=True)
class _Phase:
    contact: int
    release: int
    end: int
    onset_s: float


def _frame_at(recording: Recording, time_s: float, event: str, source_text: str) -> int:
    times = recording.points.time_s
    slack = 1e-6 / recording.points.rate_hz
    after = np.flatnonzero(times >= time_s - slack)
    if after.size == 0 or time_s < times[0] - 0.5 / recording.points.rate_hz:
        raise RecordingError(recording.source, event, None,
                             f"is at t = {time_s:.4f} s ({source_text}), outside the recording's "
                             f"{times[0]:.4f}-{times[-1]:.4f} s")
    return int(after[0])


def given_events(recording: Recording, options: RecordingOptions, labels: Mapping[str, str]
                  ) -> tuple[dict[str, float], dict[str, str]]:
    """Event times given by an events file or the file's EVENT group, and where each came from."""
    found: dict[str, float] = {}
    origin: dict[str, str] = {}
    if options.events is not None:
        from_file = named_events(read_events_csv(options.events), dict(labels))
        found.update(from_file)
        origin.update({k: f"events file {Path(options.events).name}" for k in from_file})
    from_recording = named_events({k: list(v) for k, v in recording.events.items()}, dict(labels))
    for name, time in from_recording.items():
        if name not in found:
            found[name] = time
            origin[name] = "the recording's EVENT group"
    return found, origin


def _hand_length(body_file: Path | None, model: ModelDescription, bowling_arm: str) -> float:
    if body_file is not None:
        return hand_length(body_file, bowling_arm)
    if model.implement is None:
        raise ValueError("the model has no implement, so there is no release rule")
    return model.segments[model.implement.segment].length_m


def _contact_points_height(model: ModelDescription, layout: Layout, projected: Mapping[str, np.ndarray],
                           frame: int) -> dict[str, float]:
    """Height (m, plane Y) of each model contact point at a frame, from the projected landmarks.

    A point ``[along, across]`` of a segment is ``P + along e + across n`` with ``e`` the
    unit vector from the proximal to the distal landmark and ``n`` its anticlockwise normal.
    """
    points = add_mid_points(projected)
    heights = {}
    for contact in model.contact_points:
        proximal, distal = layout.segments[contact.segment]
        p, d = points[proximal][frame], points[distal][frame]
        e = (d - p) / np.linalg.norm(d - p)
        n = np.array([-e[1], e[0]])
        along, across = model.segments[contact.segment].points[contact.point]
        heights[contact.name] = float((p + along * e + across * n)[1])
    return heights


def _horizontal_direction(direction: tuple[float, ...], up: np.ndarray) -> np.ndarray:
    if len(direction) == 3:
        return np.asarray(direction, dtype=float)
    axes = [i for i in range(3) if abs(up[i]) < 0.5]
    vector = np.zeros(3)
    vector[axes[0]], vector[axes[1]] = direction
    return vector


def prepare_trial(
    path_or_recording: str | PathLike[str] | Recording,
    measurement_file: str | PathLike[str] | None = None,
    mapping: JointCentreMapping | str | PathLike[str] | None = None,
    *,
    options: RecordingOptions | None = None,
    model: ModelDescription | None = None,
    bowling_arm: str | None = None,
    front_foot: str | None = None,
    phase_after_release_frames: int = RELEASE_VELOCITY_FRAMES,
    spline_margin_frames: int = 15,
    mass_tolerance: float = MASS_TOLERANCE,
    on_mass_mismatch: str = "warn",
) -> RecordedTrial:
    """One recorded trial as model input and score target (module docstring).

    Parameters
    ----------
    path_or_recording : path or Recording
        A C3D, TRC or CSV file (read with the options), or a Recording already read (with
        the landmark names, or raw labels and a ``mapping`` to apply).
    measurement_file : path, optional
        The athlete's Yeadon measurement file (or ``options.measurements``); with
        ``options.mass_kg`` and ``options.height_m`` instead, the bundled set scaled (an
        approximation, said so in the metadata); default: the bundled athlete's.
    mapping : Mapping or path, optional
        Lab labels to landmarks (or ``options.mapping``); default for C3D:
        ``anglesim-default.toml``.
    options : RecordingOptions, optional
        Everything else a user may say (format, forces, events, sides, ball velocity,
        plane direction, ground height, body).
    model : ModelDescription, optional
        The model whose ``[landmarks]`` say which landmarks make which segment ends;
        default: :func:`anglesim.recording.athlete.model_for` of the options.
    bowling_arm, front_foot : {"right", "left"}, optional
        Override the options' (and the model's).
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
        times and recorded targets (``grf_N`` NaN without forces, the ball release
        velocity NaN without ball marker or given velocity), initial conditions at
        contact, events, spline report and ``metadata`` (frames, plane and its angles to
        the lab axes, ground, body, events and where each came from, checks...).

    Raises
    ------
    RecordingError
        Naming the file, series and frames: an absent landmark, no contact or no release
        (neither given nor found by the rules), too few frames after release, a gap
        inside the phase, an implausible recording (:mod:`anglesim.recording.checks`).
    FileNotFoundError
        A recording, forces, events or measurement file is absent.
    """
    options = options or RecordingOptions()
    changes = {k: v for k, v in (("bowling_arm", bowling_arm), ("front_foot", front_foot),
                                 ("measurements", None if measurement_file is None else str(measurement_file)))
               if v is not None}
    options = replace(options, **changes)
    if on_mass_mismatch not in ("warn", "raise"):
        raise ValueError(f"on_mass_mismatch must be 'warn' or 'raise', not {on_mass_mismatch!r}")
    body = body_for(options.measurements, options.mass_kg, options.height_m)
    if model is None:
        model = model_for(options.measurements, model=options.model, bowling_arm=options.bowling_arm,
                          front_foot=options.front_foot, mass_kg=options.mass_kg, height_m=options.height_m)
    arm = str(model.metadata.get("bowling_arm", "right"))
    foot = str(model.metadata.get("front_foot", "left"))
    layout = Layout.from_model(model)
    recording = _read(path_or_recording, mapping, options)
    source = recording.source
    athlete_mass = model.athlete_mass_kg
    mass_check = _check_mass(recording, athlete_mass, body.measurement_file, mass_tolerance, on_mass_mismatch)

    points = recording.points
    names = layout.landmark_names()
    ball_name = layout.implement
    missing = [name for name in names if name not in points]
    if missing:
        held = sorted(points.names)
        shown = ", ".join(held[:8]) + (f" and {len(held) - 8} more" if len(held) > 8 else "")
        raise RecordingError(source, missing[0], None, f"is absent (the recording holds {shown})",
                             context="read the file with a mapping to the landmark names of the model")
    has_ball = ball_name is not None and ball_name in points
    has_plates = bool(recording.plates)
    times = points.time_s
    labels = load_mapping(options.mapping).events if options.mapping is not None else (
        mapping.events if isinstance(mapping, JointCentreMapping) else {})
    given, origin = given_events(recording, options, labels)
    measured_body = body.measurement_file if model.metadata.get("body") is not None or options.model is None else None
    hand = None

    if "front_foot_contact" in given:
        contact = _frame_at(recording, given["front_foot_contact"], "front_foot_contact", origin["front_foot_contact"])
        onset = given["front_foot_contact"]
    elif has_plates:
        contact, onset = contact_frame(recording)
        origin["front_foot_contact"] = f"the {CONTACT_THRESHOLD_N:g} N rule on the plates"
    else:
        raise RecordingError(source, "front_foot_contact", None,
                             "is not given and cannot be found: the recording has no force plate",
                             context="give the event (an events file, or the C3D EVENT group named by the mapping)")
    up = np.zeros(3)
    up[recording.vertical_axis] = 1.0
    axis_text = "xyz"[recording.vertical_axis]
    total = recording.total_grf() if has_plates else None
    if total is not None:
        cop = total.resample([float(times[contact])]).cop_m[0]
        front_foot_check = check_front_foot(points.points, contact, cop, up, foot, source,
                                            points.first_index + contact)
    else:
        front_foot_check = {"front_foot": foot, "status": "no plate"}
    # Plausibility (checks module), before the release rule and anything fitted: over the
    # frames from the earliest spline frame to the end of the recording.
    start = max(0, contact - spline_margin_frames)
    checked = {name: np.asarray(points[name][start:]) for name in names}
    if has_ball:
        checked[ball_name] = np.asarray(points[ball_name][start:])
    check_frozen(checked, list(checked), source, points.first_index + start)
    check_vertical(checked, layout, up, axis_text, source, recording.plates, points.first_index + start)
    lengths = check_segment_lengths(checked, layout, source, points.first_index + start)
    stature = check_stature(lengths, source, points.units_note)

    if "ball_release" in given:
        release = _frame_at(recording, given["ball_release"], "ball_release", origin["ball_release"])
        if release <= contact:
            raise RecordingError(source, "ball_release", points.first_index + release,
                                 f"is not after front-foot contact (frame {points.first_index + contact})",
                                 rate_hz=points.rate_hz)
    elif has_ball and layout.release_landmark is not None:
        hand = _hand_length(measured_body, model, arm)
        release = ball_release_frame(recording, hand, contact, layout.release_landmark, ball_name)
        origin["ball_release"] = f"the hand-length rule ({hand:.3f} m from {layout.release_landmark})"
    else:
        raise RecordingError(source, "ball_release", None,
                             f"is not given and cannot be found: the recording has no {ball_name or 'ball'} marker",
                             context="give the event (an events file, or the C3D EVENT group named by the mapping)")
    end = release + phase_after_release_frames
    if end >= points.n_frames:
        raise RecordingError(
            source, ball_name if has_ball else "frames", points.first_index + release,
            f"has {points.n_frames - 1 - release} frames after the release, fewer than the "
            f"{phase_after_release_frames} needed", rate_hz=points.rate_hz)
    phase = _Phase(contact, release, end, onset)
    needed = names + ([ball_name] if has_ball else [])
    recording.check_phase(float(times[phase.contact]), float(times[phase.end]), needed)

    complete = _complete(points.points, names)
    lo, hi = _spline_window(complete, phase.contact, phase.end, spline_margin_frames)
    window = {name: np.asarray(points[name][lo:hi + 1]) for name in names}
    in_phase = slice(phase.contact - lo, phase.end - lo + 1)

    com_3d = model_mass_centre(model, layout, {n: v[in_phase] for n, v in window.items()})
    direction = (None if options.plane_direction is None
                 else _horizontal_direction(options.plane_direction, up))
    try:
        plane = movement_plane({n: v[in_phase] for n, v in window.items()}, vertical_axis=up,
                               direction=direction, path=com_3d)
    except ValueError as error:  # the mass centre hardly moves: no direction of movement
        raise RecordingError(source, "whole-body mass centre", (phase.contact, phase.end), str(error),
                             rate_hz=points.rate_hz) from None
    mid_hip_plane = movement_plane({n: v[in_phase] for n, v in window.items()}, vertical_axis=up,
                                   min_displacement_m=0.0) if "left_hip" in window and "right_hip" in window else None

    # The ground: given, the plates' surface, or the lowest model contact point at contact.
    at_contact = _contact_points_height(model, layout, project(window, plane), phase.contact - lo)
    lowest = min(at_contact.values()) if at_contact else None
    if options.ground_height is not None:
        ground, ground_from = float(options.ground_height), "given"
    elif total is not None:
        phase_force = total.window(float(times[phase.contact]), float(times[phase.end]))
        surface = phase_force.cop_m[:, recording.vertical_axis]
        loaded = np.isfinite(surface) & (phase_force.vertical_N > CONTACT_THRESHOLD_N)
        if not loaded.any():
            raise RecordingError(total.source, f"{total.name} centre of pressure", None,
                                 "is never defined in the phase, so the plate's surface is unknown",
                                 context="give the ground height")
        ground, ground_from = float(np.median(surface[loaded])), "the plates' surface (centre of pressure)"
    elif lowest is not None:
        ground = lowest + plane.ground_height_m
        ground_from = "the front foot's lowest contact point at contact"
    else:
        ground, ground_from = 0.0, "the lab's zero (the model has no contact point)"
    plane = plane.at_ground(ground)
    projected = project(window, plane)
    at_contact = _contact_points_height(model, layout, projected, phase.contact - lo)
    window_times = np.asarray(times[lo:hi + 1])

    fits = fit_many(window_times, drive_channels(projected, layout))
    drive = SplineDrive(fits)
    trunk = trunk_orientation(projected, layout)
    com = model_mass_centre(model, layout, projected)
    extra = {
        "trunk_orientation": fit_quintic(window_times, trunk, name="trunk_orientation", angle=True),
        "com_x": fit_quintic(window_times, com[:, 0], name="com_x"),
        "com_y": fit_quintic(window_times, com[:, 1], name="com_y"),
    }

    phase_times = window_times[in_phase]
    t_start, t_release, t_end = float(times[phase.contact]), float(times[phase.release]), float(times[phase.end])
    if total is not None:
        grf = _in_plane(total.resample(phase_times).force_N, plane)
    else:
        grf = np.full((phase_times.size, 2), np.nan)

    # The ball's release velocity: given, from the ball marker, or a given speed along the hand.
    if options.ball_release_velocity is not None:
        ball_velocity_plane = np.asarray(options.ball_release_velocity, dtype=float)
        ball_from = "given"
    elif has_ball:
        lab = ball_release_velocity(points[ball_name], times, t_release, phase_after_release_frames,
                                    source=source, series=ball_name)
        ball_velocity_plane = _in_plane(lab, plane)
        ball_from = f"the {ball_name} marker over {phase_after_release_frames} frames"
    elif options.ball_speed is not None and model.implement is not None:
        # The ball leaves along the hand's path: the direction of the hand end's velocity
        # at the release frame (central difference), the size given.
        hand_end = layout.segments[model.implement.segment][1]
        k = phase.release
        lab = (np.asarray(points[hand_end][k + 1]) - np.asarray(points[hand_end][k - 1])) / (times[k + 1] - times[k - 1])
        along = _in_plane(lab, plane)
        ball_velocity_plane = float(options.ball_speed) * along / np.linalg.norm(along)
        ball_from = f"the given speed along {hand_end}'s velocity at the release frame"
    else:
        ball_velocity_plane = np.full(2, np.nan)
        ball_from = "none (no ball marker and no velocity given)"

    def com_velocity(t: np.ndarray | float) -> np.ndarray:
        return np.stack([extra["com_x"].velocity(t), extra["com_y"].velocity(t)], axis=-1)

    initial = InitialConditions(
        com_position_m=(float(extra["com_x"].value(t_start)), float(extra["com_y"].value(t_start))),
        com_velocity_m_per_s=tuple(float(v) for v in com_velocity(t_start)),
        trunk_orientation_rad=float(extra["trunk_orientation"].value(t_start)),
        trunk_angular_velocity_rad_per_s=float(extra["trunk_orientation"].velocity(t_start)),
    )
    projected_points = {name: values[in_phase] for name, values in projected.items()}
    if has_ball:
        projected_points[ball_name] = _in_plane(
            np.asarray(points[ball_name][phase.contact:phase.end + 1]) - plane.origin, plane)

    report = _report(fits)
    report.update(_report(extra))
    name = source.stem if source is not None else "recording"
    lowest_now = min(at_contact.values()) if at_contact else None
    ground_report: dict[str, Any] = {
        "height_m": ground, "from": ground_from, "contact_points_height_at_contact_m": at_contact,
        "first_sample_penetration_m": None if lowest_now is None else max(0.0, -lowest_now)}
    force_at_start = float(grf[0, 1]) if np.isfinite(grf[0, 1]) else 0.0
    weight = athlete_mass * model.gravity_m_per_s2
    if lowest_now is not None and -lowest_now > GROUND_PENETRATION_TOLERANCE_M and force_at_start < weight:
        lowest_point = min(at_contact, key=at_contact.get)
        text = (f"the model's {lowest_point} contact point is {-1000 * lowest_now:.0f} mm below the ground "
                f"({ground_from}, {ground:.3f} m on {axis_text}) at the first sample, where the recorded vertical "
                f"force is {force_at_start:.0f} N ({force_at_start / weight:.2f} BW): the simulation starts "
                f"compressed beyond what the force explains")
        ground_report["warning"] = text
        where = source.name if source is not None else "<no file>"
        warnings.warn(f"{where}: series 'ground' at frame {points.first_index + phase.contact}: {text}; "
                      "give the ground height", GroundWarning, stacklevel=2)
    omitted = [c for c, ok in (("F1", total is not None), ("F4", bool(np.all(np.isfinite(ball_velocity_plane)))))
               if not ok]
    metadata = {
        "rate_hz": points.rate_hz,
        "plate_rate_hz": total.rate_hz if total is not None else None,
        "n_frames": points.n_frames,
        "plates": len(recording.plates),
        "contact_frame": phase.contact,
        "release_frame": phase.release,
        "end_frame": phase.end,
        "spline_window_frames": (lo, hi),
        "force_onset_s": phase.onset_s,
        "hand_length_m": hand,
        "events_from": {k: origin[k] for k in ("front_foot_contact", "ball_release")},
        "ball_release_velocity_from": ball_from,
        "plane": plane.report(),
        "mid_hip_plane_angle_deg": None if mid_hip_plane is None else float(np.degrees(np.arccos(np.clip(
            abs(float(mid_hip_plane.forward @ plane.forward)), -1.0, 1.0)))),
        "ground": ground_report,
        "vertical_axis": axis_text,
        "vertical_axis_source": recording.vertical_axis_source,
        "body": body.report(),
        "measurement_file": str(body.measurement_file),
        "mass_check": mass_check,
        "front_foot_check": front_foot_check,
        "segment_lengths_m": lengths,
        "stature_estimate_m": stature,
        "file_events": {k: list(v) for k, v in recording.events.items()},
        "bowling_arm": arm,
        "front_foot": foot,
        "height_m": recording.height_m,
        "model": model.name,
        "score_components_omitted": omitted,
        "options": options.as_dict(),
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
        ball_release_velocity_m_per_s=ball_velocity_plane,
        com_velocity_at_release_m_per_s=com_velocity(t_release),
        athlete_mass_kg=athlete_mass,
        projected_points=projected_points,
        events={"front_foot_contact": t_start, "ball_release": t_release},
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
