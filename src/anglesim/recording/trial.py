"""From a recorded delivery to model input: :func:`prepare_trial` builds a RecordedTrial.

The steps (SPEC §3), each done by a colleague module and put together here, each a named
function of this module in :func:`prepare_trial`'s order (read and inertia,
``_mapped_landmarks``, ``_contact_event``, ``_check_axes_and_units``, ``_release_event``,
``_phase``, ``_check_markers``, ``_plane``, ``_ground``, ``_splines``,
``_ball_release_velocity``, ``_ground_report``):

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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.trial import (START_FORCE_TOLERANCE_BW, InitialConditions, RecordedTrial,
                                  contact_point_heights)
from anglesim.recording.athlete import model_for
from anglesim.recording.body import body_for, body_options
from anglesim.recording.checks import (
    check_front_foot,
    check_frozen,
    check_segment_lengths,
    check_stature,
    segment_length_changes,
    check_vertical,
    median_lengths,
)
from anglesim.recording.errors import RecordingError
from anglesim.recording.events import (
    CONTACT_THRESHOLD_N,
    ball_release,
    ball_release_velocity,
    front_foot_contact,
)
from anglesim.recording.lab_events import given_events as lab_given_events
from anglesim.recording.inertia import model_mass_centre
from anglesim.recording.landmarks import contact_landmark, measured_points
from anglesim.recording.mapping import Mapping as JointCentreMapping
from anglesim.recording.mapping import apply_mapping, load_mapping
from anglesim.recording.newton import impulse_report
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
from anglesim.recording.plates import F1_HORIZONTAL, check_force_gaps, landing_plate, rear_foot_load
from anglesim.recording.plausibility import (
    check_against_marker,
    check_clock,
    check_ground_height,
    check_peak_vertical,
    check_plane_direction,
    check_release_speed,
)
from anglesim.recording.read import RecordingOptions, read_recording
from anglesim.recording.series import ForceSeries, PointSeries, Recording
from anglesim.recording.splines import QUINTIC_DEGREE, QuinticSeries, SplineDrive, fit_many, fit_quintic

__all__ = [
    "AthleteMassWarning",
    "GROUND_PENETRATION_TOLERANCE_M",
    "GroundWarning",
    "MASS_TOLERANCE",
    "PHASE_MIN_FRAMES",
    "RELEASE_VELOCITY_FRAMES",
    "START_FORCE_TOLERANCE_BW",
    "ReleaseTimeError",
    "athlete_measurements",
    "ball_release_frame",
    "check_release_time",
    "contact_frame",
    "hand_length",
    "joint_centre_names",
    "load_recorded_trial",
    "minimum_rate_hz",
    "recording_notes",
    "recording_report",
    "write_recording_reports",
    "prepare_trial",
    "reference_trials",
]

#: SPEC §3: the ball release velocity is the mean over the ten frames after release.
RELEASE_VELOCITY_FRAMES = 10

#: The fewest frames from front-foot contact to ball release, inclusive, that resolve the
#: phase: the frames of F1 and F3, over which every driven series must be determined by
#: its quintic spline, which needs six samples (degree 5 + 1). A lower point rate is
#: refused (:func:`minimum_rate_hz`: 47 Hz for the bundled bowler's 0.107 s, 6.1 Hz for
#: the 0.82 s of the real tennis serve at 50 Hz).
PHASE_MIN_FRAMES = QUINTIC_DEGREE + 1

#: Largest relative disagreement between the file's body mass and the segments' total.
MASS_TOLERANCE = 0.05

BALL = "ball"

#: The landmark of a lab's own whole-body mass centre (a mapping's ``mass_centre``): where
#: given, the plane follows it.
MASS_CENTRE = "mass_centre"



#: A model contact point this far below the ground at the first sample (m) starts
#: compressed by its natural length and more, whatever the parameters: a landmark (on
#: the shoe, above the sole) cannot be below the ground, so the ground or the markers are
#: off. Beyond marker noise and a shoe's compression: reported as a :class:`GroundWarning`
#: and in the metadata's ``ground``.
GROUND_PENETRATION_TOLERANCE_M = 0.02


class GroundWarning(UserWarning):
    """Contact points below the ground at the first sample: the simulation starts them
    compressed, beyond what the recorded force explains."""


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
    """Components (forward, up) of lab-frame vectors (..., 3); NaN passes through, but a
    lab component the plane's axis does not use (a horizontal force not recorded, for the
    vertical) does not make it NaN."""
    vectors = np.asarray(vectors, dtype=float)

    def along(axis: np.ndarray) -> np.ndarray:
        out = vectors @ axis
        if np.isnan(out).any():  # NaN in a component the axis does not use leaves it defined
            used = [i for i in range(3) if axis[i] != 0.0]
            out = np.where(np.isnan(out), sum(vectors[..., i] * axis[i] for i in used), out)
        return out

    return np.stack([along(plane.forward), along(plane.up)], axis=-1)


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


def given_events(recording: Recording, options: RecordingOptions, labels: Mapping[str, str],
                 mapping_source: Path | None = None, front_foot: str = "left"
                 ) -> tuple[dict[str, float], dict[str, str]]:
    """Event times given by an events file or the file's EVENT group, and where each came
    from (:func:`anglesim.recording.lab_events.given_events`)."""
    return lab_given_events(recording.events, recording.source, options.events, labels, front_foot, mapping_source)


def _hand_length(body_file: Path | None, model: ModelDescription, bowling_arm: str) -> float:
    if body_file is not None:
        return hand_length(body_file, bowling_arm)
    if model.implement is None:
        raise ValueError("the model has no implement, so there is no release rule")
    return model.segments[model.implement.segment].length_m


def _contact_points_height(model: ModelDescription, layout: Layout, projected: Mapping[str, np.ndarray],
                           frame: int) -> dict[str, float]:
    """Height (m, plane Y) of each model contact point at a frame, from the projected
    landmarks (:func:`anglesim.model.trial.contact_point_heights`)."""
    return contact_point_heights(model, layout.segments, add_mid_points(projected), frame) or {}


def _horizontal_direction(direction: tuple[float, ...], up: np.ndarray) -> np.ndarray:
    if len(direction) == 3:
        return np.asarray(direction, dtype=float)
    axes = [i for i in range(3) if abs(up[i]) < 0.5]
    vector = np.zeros(3)
    vector[axes[0]], vector[axes[1]] = direction
    return vector


def com_velocity_of(extra: Mapping[str, QuinticSeries], t: np.ndarray | float) -> np.ndarray:
    """The mass centre's velocity (m/s, plane) from its splines ``com_x``, ``com_y``."""
    return np.stack([extra["com_x"].velocity(t), extra["com_y"].velocity(t)], axis=-1)


def _fit_scaled(times: np.ndarray, values: np.ndarray, name: str, scale: float, angle: bool = False) -> QuinticSeries:
    """A quintic smoothing spline of its own error estimate times ``scale``."""
    fit = fit_quintic(times, values, name=name, angle=angle)
    return fit if scale == 1.0 else fit_quintic(times, values, scale * fit.error, name=name, angle=angle)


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
    spline_error_scale: float = 1.0,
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
    spline_error_scale : float
        Every quintic spline's error estimate multiplied by this (1: the estimates of
        Wood & Jennings as they are; for sensitivity studies).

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
    # read, and the athlete's body and model (inertia): the recording's own mass and height
    # scale the body where nothing else is given
    recording = _read(path_or_recording, mapping, options)
    source = recording.source
    if model is None:
        mass_kg, height_m, body_from = body_options(options.measurements, options.mass_kg, options.height_m,
                                                    options.model, recording.mass_kg, recording.height_m, source)
        options = replace(options, mass_kg=mass_kg, height_m=height_m)
    elif options.mass_kg is not None and (options.mass_kg, options.height_m) == (recording.mass_kg, recording.height_m):
        body_from = f"PROCESSING of {source.name if source is not None else 'the recording'}"
    else:
        body_from = "given" if options.mass_kg is not None else ""
    body = body_for(options.measurements, options.mass_kg, options.height_m)
    if body_from:
        body = replace(body, note=f"{body.note}; mass and height {body_from}")
    if model is None:
        model = model_for(options.measurements, model=options.model, bowling_arm=options.bowling_arm,
                          front_foot=options.front_foot, mass_kg=options.mass_kg, height_m=options.height_m)
    arm = str(model.metadata.get("bowling_arm", "right"))
    foot = str(model.metadata.get("front_foot", "left"))
    layout = Layout.from_model(model)
    mass_check = _check_mass(recording, model.athlete_mass_kg, body.measurement_file, mass_tolerance,
                             on_mass_mismatch)
    # map: the model's landmarks in the recording
    points = recording.points
    names, ball_name, has_ball = _mapped_landmarks(points, layout, source)
    times = points.time_s
    total = recording.total_grf() if recording.plates else None
    up = np.zeros(3)
    up[recording.vertical_axis] = 1.0
    # events, with the plausibility checks before the release rule
    if options.mapping is not None or isinstance(mapping, (str, PathLike)):
        event_mapping = load_mapping(options.mapping if options.mapping is not None else mapping)
    else:
        event_mapping = mapping if isinstance(mapping, JointCentreMapping) else None
    labels = event_mapping.events if event_mapping is not None else {}
    given, origin = given_events(recording, options, labels, event_mapping.source if event_mapping else None, foot)
    contact, onset = _contact_event(recording, given, origin)
    tolerance = ({} if options.segment_length_tolerance is None
                 else {"tolerance": float(options.segment_length_tolerance)})
    front_foot_check, stature = _check_axes_and_units(recording, layout, names, contact, spline_margin_frames, up,
                                                      foot, total, tolerance)
    measured_body = body.measurement_file if model.metadata.get("body") is not None or options.model is None else None
    release, hand = _release_event(recording, given, origin, contact, layout, ball_name if has_ball else None,
                                   lambda: _hand_length(measured_body, model, arm))
    _check_rate(recording, contact, release, onset, given.get("ball_release"))
    phase = _phase(recording, contact, release, onset, phase_after_release_frames,
                   names + ([ball_name] if has_ball else []), ball_name if has_ball else "frames")
    # plane, ground and projection
    complete = _complete(points.points, names)
    lo, hi = _spline_window(complete, phase.contact, phase.end, spline_margin_frames)
    window = {name: np.asarray(points[name][lo:hi + 1]) for name in names}
    in_phase = slice(phase.contact - lo, phase.end - lo + 1)
    lengths, length_changes = _check_markers(recording, layout, window, ball_name if has_ball else None, lo, phase,
                                             tolerance)
    plane, mid_hip_plane = _plane(recording, model, layout, window, in_phase, phase, options, up)
    ground, ground_from = _ground(recording, model, layout, window, plane, phase, lo, options, total)
    plane = plane.at_ground(ground)
    projected = project(window, plane)
    at_contact = _contact_points_height(model, layout, projected, phase.contact - lo)
    # angles and splines
    window_times = np.asarray(times[lo:hi + 1])
    fits, trunk, com, extra = _splines(window_times, projected, model, layout, spline_error_scale)
    # the recorded targets
    phase_times = window_times[in_phase]
    t_start, t_release, t_end = float(times[phase.contact]), float(times[phase.release]), float(times[phase.end])
    check_clock(com_velocity_of(extra, phase_times), {c: fits[c].velocity(phase_times) for c in fits
                                                       if c.startswith(("angle:", "orientation:"))},
                phase_times, source, points.rate_hz, points.first_index + phase.contact)
    if total is not None:
        check_force_gaps(total, t_start, t_end)
        grf = _in_plane(total.resample(phase_times).force_N, plane)
        check_peak_vertical(grf[:, 1], model.athlete_mass_kg * model.gravity_m_per_s2, total.source,
                            f"{total.name} vertical force")
    else:
        grf = np.full((phase_times.size, 2), np.nan)
    ball_velocity_plane, ball_from = _ball_release_velocity(recording, model, layout, plane, phase, options,
                                                            ball_name if has_ball else None,
                                                            phase_after_release_frames)

    # The instant the recorded release velocity stands for (anglesim.score compares there):
    # a mean over the frames after release is, for a ball in free flight, its velocity at
    # their middle; a given velocity is the release's own.
    t_ball_velocity = t_release
    if options.ball_release_velocity is None and has_ball:
        t_ball_velocity = 0.5 * (t_release + float(times[phase.release + phase_after_release_frames]))

    def com_velocity(t: np.ndarray | float) -> np.ndarray:
        return com_velocity_of(extra, t)

    initial = InitialConditions(
        com_position_m=(float(extra["com_x"].value(t_start)), float(extra["com_y"].value(t_start))),
        com_velocity_m_per_s=tuple(float(v) for v in com_velocity(t_start)),
        trunk_orientation_rad=float(extra["trunk_orientation"].value(t_start)),
        trunk_angular_velocity_rad_per_s=float(extra["trunk_orientation"].velocity(t_start)),
        contact_point_heights_m=dict(at_contact) or None,
    )
    projected_points = {name: values[in_phase] for name, values in projected.items()}
    if has_ball:
        projected_points[ball_name] = _in_plane(
            np.asarray(points[ball_name][phase.contact:phase.end + 1]) - plane.origin, plane)
    for landmark in (contact_landmark(c.segment, c.point) for c in model.contact_points):
        if landmark in points and landmark not in projected_points:  # a contact point's landmark (optional)
            projected_points[landmark] = _in_plane(
                np.asarray(points[landmark][phase.contact:phase.end + 1]) - plane.origin, plane)
    landmarks = measured_points(model, layout.segments, add_mid_points(projected_points),
                                phase.release - phase.contact, ball_name if has_ball else None)

    report = _report(fits)
    report.update(_report(extra))
    omitted = [c for c, ok in (("F1", bool(np.isfinite(grf[:, 1]).all())),
                               (F1_HORIZONTAL, bool(np.isfinite(grf[:, 0]).all() or not np.isfinite(grf[:, 1]).all())),
                               ("F4", bool(np.all(np.isfinite(ball_velocity_plane))))) if not ok]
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
        "ground": _ground_report(recording, model, phase, ground, ground_from, at_contact, grf,
                                 1.0 + float(extra["com_y"].acceleration(t_start)) / model.gravity_m_per_s2),
        "rear_foot": rear_foot_load(recording, model, phase.contact, foot),
        "mass_centre_against_plate": impulse_report(phase_times, com_velocity(phase_times), grf, model.athlete_mass_kg,
                                                    model.gravity_m_per_s2, t_release),
        "vertical_axis": "xyz"[recording.vertical_axis],
        "vertical_axis_source": recording.vertical_axis_source,
        "body": body.report(),
        "measurement_file": str(body.measurement_file),
        "mass_check": mass_check,
        "front_foot_check": front_foot_check,
        "segment_lengths_m": lengths,
        "segment_lengths_outside_phase": length_changes,
        "stature_estimate_m": stature[0],
        "stature_check": stature[1],
        "file_events": {k: list(v) for k, v in recording.events.items()},
        "bowling_arm": arm,
        "front_foot": foot,
        "height_m": recording.height_m,
        "landmarks_m": landmarks,
        "model": model.name,
        "landmark_layout": {"segments": {k: list(v) for k, v in layout.segments.items()},
                            "massless": {k: list(v) for k, v in layout.massless.items()}},
        "score_components_omitted": omitted,
        "options": options.as_dict(),
    }
    return RecordedTrial(
        name=source.stem if source is not None else "recording",
        source=str(source) if source is not None else "",
        drive=SplineDrive(fits),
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
        athlete_mass_kg=model.athlete_mass_kg,
        projected_points=projected_points,
        events={"front_foot_contact": t_start, "ball_release": t_release, "ball_release_velocity": t_ball_velocity},
        spline_report=report,
        metadata=metadata,
    )


# --- the steps of prepare_trial, in its order -------------------------------------------


def _mapped_landmarks(points: PointSeries, layout: Layout, source: Path | None) -> tuple[list[str], str | None, bool]:
    """Map: the model's landmarks (every one needed) and the ball's, if recorded."""
    names = layout.landmark_names()
    ball_name = layout.implement
    missing = [name for name in names if name not in points]
    if missing:
        held = sorted(points.names)
        shown = ", ".join(held[:8]) + (f" and {len(held) - 8} more" if len(held) > 8 else "")
        raise RecordingError(source, missing[0], None, f"is absent (the recording holds {shown})",
                             context="read the file with a mapping to the landmark names of the model")
    return names, ball_name, ball_name is not None and ball_name in points


def _contact_event(recording: Recording, given: Mapping[str, float], origin: dict[str, str]) -> tuple[int, float]:
    """Events: the front-foot contact frame and the force onset, given or by the 25 N rule."""
    if "front_foot_contact" in given:
        contact = _frame_at(recording, given["front_foot_contact"], "front_foot_contact", origin["front_foot_contact"])
        return contact, given["front_foot_contact"]
    if recording.plates:
        origin["front_foot_contact"] = f"the {CONTACT_THRESHOLD_N:g} N rule on the plates"
        return contact_frame(recording)
    raise RecordingError(recording.source, "front_foot_contact", None,
                         "is not given and cannot be found: the recording has no force plate",
                         context="give the event (an events file, or the C3D EVENT group named by the mapping)")


def _check_axes_and_units(recording: Recording, layout: Layout, names: list[str], contact: int, margin: int,
                          up: np.ndarray, foot: str, total: ForceSeries | None,
                          tolerance: Mapping[str, float]) -> tuple[dict[str, Any], float | None]:
    """Checks of axes and units (:mod:`anglesim.recording.checks`), before the release rule:
    the front foot on the plate, the vertical axis, segment lengths and stature around the
    contact. Returns the front-foot check and the stature estimate (m, or None) with how it
    was made or why not (:func:`anglesim.recording.checks.check_stature`)."""
    points, source = recording.points, recording.source
    if total is not None:  # the plate the front foot lands on, not a rear-foot plate's
        cop = landing_plate(recording, contact).resample([float(points.time_s[contact])]).cop_m[0]
        front_foot_check = check_front_foot(points.points, contact, cop, up, layout, foot, source,
                                            points.first_index + contact)
    else:
        front_foot_check = {"front_foot": foot, "status": "no plate"}
    start, stop = max(0, contact - margin), min(points.n_frames, contact + margin + 1)
    around = {name: np.asarray(points[name][start:stop]) for name in names}
    check_vertical(around, layout, up, "xyz"[recording.vertical_axis], source, recording.plates,
                   points.first_index + start)
    # Swapped labels lengthen segments at once: judged before the stature (which they would
    # fail as wrong units) over the phase's first frames, from contact (the release unknown yet).
    first = {name: values[contact - start:] for name, values in around.items()}
    check_segment_lengths(first, layout, source, points.first_index + contact, **tolerance)
    return front_foot_check, check_stature(median_lengths(around, layout), layout, source, points.units_note)


def _check_markers(recording: Recording, layout: Layout, window: Mapping[str, np.ndarray], ball_name: str | None,
                   lo: int, phase: _Phase, tolerance: Mapping[str, float]
                   ) -> tuple[dict[str, float], dict[str, dict[str, float | int]]]:
    """Checks of markers and segments over what the model uses: no frozen marker over the
    simulated phase, segment lengths steady over the scored phase (contact to release).
    Returns the segment lengths (m, the scored phase's medians) and the segments whose
    length departs from them beyond the tolerance in the window's other frames (reported,
    never refused: :func:`anglesim.recording.checks.segment_length_changes`)."""
    points, source = recording.points, recording.source
    simulated = slice(phase.contact - lo, phase.end - lo + 1)
    checked = {n: v[simulated] for n, v in window.items()}
    if ball_name:
        checked[ball_name] = np.asarray(points[ball_name][phase.contact:phase.end + 1])
    check_frozen(checked, list(checked), source, points.first_index + phase.contact)
    scored = {n: v[phase.contact - lo:phase.release - lo + 1] for n, v in window.items()}
    lengths = check_segment_lengths(scored, layout, source, points.first_index + phase.contact, **tolerance)
    outside = {n: np.concatenate([v[:phase.contact - lo], np.full((1, v.shape[1]), np.nan),
                                  v[phase.release - lo + 1:]]) for n, v in window.items()}
    changes = segment_length_changes(outside, layout, lengths, 0, **tolerance)
    for change in changes.values():  # the frame in the file: before the phase, or after its release
        k = int(change["frame"])
        change["frame"] = points.first_index + (lo + k if k < phase.contact - lo else phase.release + k - (phase.contact - lo))
    return lengths, changes


def _release_event(recording: Recording, given: Mapping[str, float], origin: dict[str, str], contact: int,
                   layout: Layout, ball_name: str | None, hand_length_m) -> tuple[int, float | None]:  # noqa: ANN001
    """Events: the ball release frame, given or by the hand-length rule (``hand_length_m()``
    gives the length), and the hand length used (None when given)."""
    points, source = recording.points, recording.source
    if "ball_release" in given:
        release = _frame_at(recording, given["ball_release"], "ball_release", origin["ball_release"])
        if release <= contact:
            raise RecordingError(source, "ball_release", points.first_index + release,
                                 f"is not after front-foot contact (frame {points.first_index + contact})",
                                 rate_hz=points.rate_hz)
        return release, None
    if ball_name is not None and layout.release_landmark is not None:
        hand = hand_length_m()
        release = ball_release_frame(recording, hand, contact, layout.release_landmark, ball_name)
        origin["ball_release"] = f"the hand-length rule ({hand:.3f} m from {layout.release_landmark})"
        return release, hand
    raise RecordingError(source, "ball_release", None,
                         f"is not given and cannot be found: the recording has no {layout.implement or 'ball'} marker",
                         context="give the event (an events file, or the C3D EVENT group named by the mapping)")


def minimum_rate_hz(contact_s: float, release_s: float) -> float:
    """The lowest point rate (Hz) that resolves a phase from front-foot contact to ball
    release (s): one that puts :data:`PHASE_MIN_FRAMES` frames in it (module docstring)."""
    span = release_s - contact_s
    return (PHASE_MIN_FRAMES - 1) / span if span > 0 else np.inf


def _check_rate(recording: Recording, contact: int, release: int, contact_s: float,
                release_s: float | None) -> None:
    """Refuse a point rate too low for the phase: fewer than :data:`PHASE_MIN_FRAMES`
    frames from contact to release, inclusive."""
    points = recording.points
    frames = release - contact + 1
    if frames >= PHASE_MIN_FRAMES:
        return
    release_s = float(points.time_s[release]) if release_s is None else float(release_s)
    needed = minimum_rate_hz(contact_s, release_s)
    raise RecordingError(
        recording.source, "point rate", (points.first_index + contact, points.first_index + release),
        f"is {points.rate_hz:g} Hz, too low for the phase: front-foot contact to ball release holds {frames} "
        f"frame(s)", rate_hz=points.rate_hz, time_s=(float(points.time_s[contact]), float(points.time_s[release])),
        context=f"a quintic spline needs {PHASE_MIN_FRAMES} frames there, where F1 and F3 are scored: this phase, "
                f"{contact_s:.4f}-{release_s:.4f} s, needs at least {needed:.3g} Hz; record at a higher rate, "
                "or check the events and the file's rate")


def _phase(recording: Recording, contact: int, release: int, onset: float, after_release: int,
           needed: list[str], release_series: str) -> _Phase:
    """The simulated phase: contact to release + ``after_release`` frames (too few after
    release is an error on ``release_series``), every needed landmark complete inside it."""
    points = recording.points
    end = release + after_release
    if end >= points.n_frames:
        raise RecordingError(
            recording.source, release_series, points.first_index + release,
            f"has {points.n_frames - 1 - release} frames after the release, fewer than the "
            f"{after_release} needed", rate_hz=points.rate_hz)
    recording.check_phase(float(points.time_s[contact]), float(points.time_s[end]), needed)
    return _Phase(contact, release, end, onset)


def _plane(recording: Recording, model: ModelDescription, layout: Layout, window: Mapping[str, np.ndarray],
           in_phase: slice, phase: _Phase, options: RecordingOptions,
           up: np.ndarray) -> tuple[MovementPlane, MovementPlane | None]:
    """Plane: the vertical plane of the mass centre's path over the phase (or of a given
    direction), and the mid-hip's, for comparison."""
    in_window = {n: v[in_phase] for n, v in window.items()}
    points = recording.points
    if MASS_CENTRE in points:  # the lab's own whole-body mass centre: its path is the movement's
        com_3d = np.asarray(points[MASS_CENTRE][phase.contact:phase.end + 1])
        path_name = f"lab's mass centre ({MASS_CENTRE})"
        if not np.all(np.isfinite(com_3d)):
            bad = np.flatnonzero(~np.all(np.isfinite(com_3d), axis=1))
            raise RecordingError(recording.source, MASS_CENTRE, (points.first_index + phase.contact + int(bad[0]),
                                                                 points.first_index + phase.contact + int(bad[-1])),
                                 "has a gap inside the phase", rate_hz=points.rate_hz,
                                 context="the plane follows the lab's mass centre")
    else:
        com_3d, path_name = model_mass_centre(model, layout, in_window), "whole-body mass centre"
    direction = None if options.plane_direction is None else _horizontal_direction(options.plane_direction, up)
    if direction is not None:
        check_plane_direction(direction, com_3d[-1] - com_3d[0], up, recording.source, options.plane_direction,
                              path_name)
    try:
        plane = movement_plane(in_window, vertical_axis=up, direction=direction, path=com_3d, path_name=path_name)
    except ValueError as error:  # the mass centre hardly moves: no direction of movement
        raise RecordingError(recording.source, "whole-body mass centre", (phase.contact, phase.end), str(error),
                             rate_hz=recording.points.rate_hz) from None
    mid_hip = (movement_plane(in_window, vertical_axis=up, min_displacement_m=0.0)
               if "left_hip" in window and "right_hip" in window else None)
    return plane, mid_hip


#: Where the ground without a plate takes the springs' natural lengths from.
NATURAL_LENGTHS_FROM = "the paper's Table 2 (TM)"


def natural_lengths(model: ModelDescription) -> dict[str, float]:
    """The vertical springs' natural lengths (m) by contact point: the paper's Table 2 (TM)
    for the points it names, zero (the point at the ground) for any other.

    Without a plate the ground is laid where the lowest spring just touches at contact
    (:func:`_ground`): a joint centre or a landmark on the shoe stands its natural length
    above the ground with the foot flat (docs/model.md), so a ground at the lowest
    landmark would start every spring compressed by its natural length (3-6 cm, 5-8 BW)."""
    from anglesim.model.parameters import paper_parameters

    table = paper_parameters("TM")
    return {c.name: float(table.get(f"{c.name}.natural_length", 0.0)) for c in model.contact_points}


def _ground(recording: Recording, model: ModelDescription, layout: Layout, window: Mapping[str, np.ndarray],
            plane: MovementPlane, phase: _Phase, lo: int, options: RecordingOptions,
            total: ForceSeries | None) -> tuple[float, str]:
    """The ground's height on the lab's vertical axis, m, and where it came from: given, the
    plates' surface, or the lowest model contact point at contact."""
    at_contact = _contact_points_height(model, layout, project(window, plane), phase.contact - lo)
    if options.ground_height is not None:
        if at_contact:
            name = min(at_contact, key=at_contact.get)
            check_ground_height(float(options.ground_height), at_contact[name] + plane.ground_height_m, name,
                                recording.source)
        return float(options.ground_height), "given"
    if total is not None:
        times = recording.points.time_s
        phase_force = total.window(float(times[phase.contact]), float(times[phase.end]))
        surface = phase_force.cop_m[:, recording.vertical_axis]
        loaded = np.isfinite(surface) & (phase_force.vertical_N > CONTACT_THRESHOLD_N)
        if loaded.any():
            return float(np.median(surface[loaded])), "the plates' surface (centre of pressure)"
        if np.isfinite(surface).any() or not at_contact:
            raise RecordingError(total.source, f"{total.name} centre of pressure", None,
                                 "is never defined in the phase, so the plate's surface is unknown",
                                 context="give the ground height")
        # a force file without the centre of pressure: the ground as without a plate
    if at_contact:
        natural = natural_lengths(model)
        clearance = {name: h - natural.get(name, 0.0) for name, h in at_contact.items()}
        lengths = ", ".join(f"{name} {1e3 * natural.get(name, 0.0):.0f} mm" for name in at_contact)
        return (min(clearance.values()) + plane.ground_height_m,
                f"the front foot at its natural lengths at contact (the lowest spring just touching; {lengths}, "
                f"{NATURAL_LENGTHS_FROM})")
    return 0.0, "the lab's zero (the model has no contact point)"


def _splines(window_times: np.ndarray, projected: Mapping[str, np.ndarray], model: ModelDescription,
             layout: Layout, error_scale: float = 1.0
             ) -> tuple[dict[str, QuinticSeries], np.ndarray, np.ndarray, dict[str, QuinticSeries]]:
    """Angles and splines: the drive channels, the trunk orientation and the model's mass
    centre from the projected landmarks, each fitted by a quintic smoothing spline (of its
    own error estimate times ``error_scale``).

    Returns the drive's fits, the trunk orientation (rad) and mass centre (m) per frame,
    and the fits of those (``trunk_orientation``, ``com_x``, ``com_y``).
    """
    channels = drive_channels(projected, layout)
    fits = fit_many(window_times, channels)
    if error_scale != 1.0:
        fits = fit_many(window_times, channels, {k: error_scale * f.error for k, f in fits.items()})
    trunk = trunk_orientation(projected, layout)
    com = model_mass_centre(model, layout, projected)
    extra = {
        "trunk_orientation": _fit_scaled(window_times, trunk, "trunk_orientation", error_scale, angle=True),
        "com_x": _fit_scaled(window_times, com[:, 0], "com_x", error_scale),
        "com_y": _fit_scaled(window_times, com[:, 1], "com_y", error_scale),
    }
    return fits, trunk, com, extra


def _ball_release_velocity(recording: Recording, model: ModelDescription, layout: Layout, plane: MovementPlane,
                           phase: _Phase, options: RecordingOptions, ball_name: str | None,
                           frames: int) -> tuple[np.ndarray, str]:
    """The ball's release velocity in the plane, m/s, and where it came from: given, from
    the ball marker over ``frames`` frames, or a given speed along the hand's path."""
    points, times = recording.points, recording.points.time_s
    t_release = float(times[phase.release])
    source, rate = recording.source, points.rate_hz
    marker = None
    if ball_name is not None:
        lab = ball_release_velocity(points[ball_name], times, t_release, frames, source=source, series=ball_name)
        marker = _in_plane(lab, plane)
    if options.ball_release_velocity is not None:  # given: it wins, unless the marker contradicts it
        given = np.asarray(options.ball_release_velocity, dtype=float)
        if marker is not None:
            check_against_marker(given, marker, source, "ball_release_velocity", ball_name)
        check_release_speed(given, source, "ball_release_velocity", True, rate)
        return given, "given" if marker is None else f"given (the {ball_name} marker agrees)"
    if marker is not None:
        if options.ball_speed is not None:
            given = float(options.ball_speed) * marker / np.linalg.norm(marker)
            check_against_marker(given, marker, source, "ball_speed", ball_name)
            check_release_speed(given, source, "ball_speed", True, rate)
            return given, f"the given speed along the {ball_name} marker's direction over {frames} frames"
        check_release_speed(marker, source, ball_name, False, rate)
        return marker, f"the {ball_name} marker over {frames} frames"
    if options.ball_speed is not None and model.implement is not None:
        # The ball leaves along the hand's path: the direction of the hand end's velocity
        # at the release frame (central difference), the size given.
        hand_end = layout.segments[model.implement.segment][1]
        k = phase.release
        lab = (np.asarray(points[hand_end][k + 1]) - np.asarray(points[hand_end][k - 1])) / (times[k + 1] - times[k - 1])
        along = _in_plane(lab, plane)
        given = float(options.ball_speed) * along / np.linalg.norm(along)
        check_release_speed(given, source, "ball_speed", True, rate)
        return given, f"the given speed along {hand_end}'s velocity at the release frame"
    return np.full(2, np.nan), "none (no ball marker and no velocity given)"


def landmarks_start_force_N(model: ModelDescription, heights: Mapping[str, float]) -> float:
    """The vertical force the recorded contact points demand at the first sample (N): each
    spring (paper's Table 2, TM: its stiffness and natural length) compressed by as much
    as its point stands below its natural length over the ground, at rest (Eq. 1 without
    its damping, which needs the compression's rate). Zero with the foot at its natural
    lengths; what a simulation started on the landmarks then carries, the rest of the
    recorded body's weight being on the other foot or in the air."""
    from anglesim.model.parameters import paper_parameters

    table = paper_parameters("TM")
    natural = natural_lengths(model)
    return float(sum(table.get(f"{name}.vertical_stiffness", 0.0) * max(0.0, natural.get(name, 0.0) - h)
                     for name, h in heights.items()))


def _ground_report(recording: Recording, model: ModelDescription, phase: _Phase, ground: float, ground_from: str,
                   at_contact: Mapping[str, float], grf: np.ndarray, demand_bw: float) -> dict[str, Any]:
    """The ground as found, the vertical force the landmarks' mass centre demands at the
    first sample (``demand_bw``: m (g + a_y) in body weights, from the mass centre's
    spline), and a :class:`GroundWarning` when the model starts compressed beyond what
    the recorded force explains."""
    lowest_now = min(at_contact.values()) if at_contact else None
    weight = model.athlete_mass_kg * model.gravity_m_per_s2
    report: dict[str, Any] = {
        "height_m": ground, "from": ground_from, "contact_points_height_at_contact_m": dict(at_contact),
        "first_sample_penetration_m": None if lowest_now is None else max(0.0, -lowest_now),
        "landmarks_start_force_bw": landmarks_start_force_N(model, at_contact) / weight,
        "mass_centre_start_force_bw": demand_bw}
    if lowest_now is not None and -lowest_now > GROUND_PENETRATION_TOLERANCE_M:
        below = sorted((h, name) for name, h in at_contact.items() if h < 0.0)
        deep = ", ".join(f"{name} {-1e3 * h:.1f} mm" for h, name in below)
        axis_text = "xyz"[recording.vertical_axis]
        recorded = (f"{float(grf[0, 1]) / weight:.2f} BW recorded" if np.isfinite(grf[0, 1])
                    else "no force recorded")
        # The simulation's note says "starts compressed (<point> <mm>, ...): <x> BW at the
        # first sample against <y> BW recorded" when it is START_FORCE_TOLERANCE_BW over;
        # this says the same of the recording, before any parameter: by how much the points
        # start below the ground, against the force recorded there.
        text = (f"starts compressed ({deep} below the ground: {ground_from}, {ground:.3f} m on {axis_text}) at the "
                f"first sample, against {recorded}: these contact points start compressed by more than their "
                f"natural lengths, whatever the parameters, and a simulation says so (its note 'starts compressed') when its first-sample "
                f"force exceeds the recorded by more than {START_FORCE_TOLERANCE_BW:g} BW")
        report["warning"] = text
        source = recording.source
        where = source.name if source is not None else "<no file>"
        warnings.warn(f"{where}: series 'ground' at frame {recording.points.first_index + phase.contact}: {text}; "
                      "give the ground height", GroundWarning, stacklevel=3)
    return report


class ReleaseTimeError(ValueError):
    """A ball release time outside the trial's simulated phase (:func:`check_release_time`)."""


def check_release_time(trial: RecordedTrial, release_time_s: float, where: str, also: str = "") -> float:
    """Refuse a ball release time the trial's simulation cannot use; return it.

    The admissible times are the simulated phase itself, ``trial.t_start`` (front-foot
    contact) to ``trial.t_end`` (the recorded release plus the ten frames of the ball's
    release velocity): only there does the hand let the ball go while the model is
    simulated, so that its flight, F2 at the release and F4 over the ten frames can be
    measured. F1 and F3 end at the recorded release whatever the release time; a fit
    searches the recorded release plus or minus its bounds' half-width (5 ms in the
    bundled bounds, inside the phase at point rates up to 2 kHz). ``math.inf`` is the
    documented "held throughout" value of the library
    (:class:`anglesim.model.trial.TrialValues`) and is let through.

    Parameters
    ----------
    trial : RecordedTrial
    release_time_s : float
        The release time asked for, s on the trial's clock.
    where : str
        What gave it (``"--release-time"``, a parameter file's table), for the message.
    also : str
        More to say in the message (what the command's search would do).

    Raises
    ------
    ReleaseTimeError
        Naming the value, the trial and the phase.
    """
    t = float(release_time_s)
    if t == np.inf or trial.t_start <= t <= trial.t_end:
        return t
    if np.isnan(t):
        raise ReleaseTimeError(f"{where}: the ball release time of trial {trial.name} is not a number")
    after = int(round((trial.t_end - trial.ball_release_time_s) / trial.frame_interval_s))
    side = "before front-foot contact" if t < trial.t_start else "after the phase ends"
    raise ReleaseTimeError(
        f"{where}: ball release time {t:g} s is outside trial {trial.name}'s simulated phase, "
        f"{trial.t_start:.4f}-{trial.t_end:.4f} s ({side}; the phase runs from front-foot contact to {after} "
        f"frames after the recorded release at {trial.ball_release_time_s:.4f} s): give a release time in the "
        f"phase (s on the recording's clock), where the ball's flight and release velocity can be simulated"
        f"{'; ' + also if also else ''}")


def recording_report(trial: RecordedTrial) -> dict[str, Any]:
    """Where a recorded trial's model input came from, JSON-ready, for every output that uses it.

    The body (and ``approximation:`` when scaled from mass and height), where each event
    and the ball's release velocity came from, the plane with its angles to the lab axes,
    the ground (and a first sample compressed beyond what the force explains), and the
    score components the recording cannot give. Empty for a trial not from a recording
    (the engine's own ``synthetic:K``).
    """
    meta = trial.metadata
    if "body" not in meta:
        return {}
    return {"trial": trial.name, "source": trial.source, "body": meta["body"], "events_from": meta["events_from"],
            "ball_release_velocity_from": meta["ball_release_velocity_from"], "plane": meta["plane"],
            "ground": meta["ground"], "rear_foot": meta.get("rear_foot"), "mass_centre_against_plate": meta.get("mass_centre_against_plate"),
            "score_components_omitted": meta["score_components_omitted"],
            "segment_lengths_outside_phase": meta.get("segment_lengths_outside_phase", {}),
            "options": meta["options"]}


def recording_notes(trial: RecordedTrial) -> list[str]:
    """The lines a command prints about a trial's recording: a scaled body, omitted components, the ground."""
    report = recording_report(trial)
    notes = []
    if report.get("body"):  # every output names the body used
        notes.append(f"{trial.name}: body {report['body']['note']}")
    if report.get("score_components_omitted"):
        notes.append(f"{trial.name}: left out of the score (this recording cannot give them): "
                     f"{', '.join(report['score_components_omitted'])}")
    changes = report.get("segment_lengths_outside_phase") or {}
    if changes:
        notes.append(f"{trial.name}: outside the scored phase (not used, not refused): " + "; ".join(
            f"{segment} {100 * c['largest_change']:.0f} % off its phase median at frame {c['frame']}"
            for segment, c in changes.items()))
    if report.get("ground", {}).get("warning"):
        notes.append(f"{trial.name}: {report['ground']['warning']}")
    newton = report.get("mass_centre_against_plate")
    if newton and newton["max_m_per_s"] > newton["note_above_m_per_s"]:
        vx, vy = newton["at_release_m_per_s"]
        notes.append(f"{trial.name}: the landmarks' mass-centre velocity departs from the plate's impulse by up to "
                     f"{newton['max_m_per_s']:.2f} m/s ({1e3 * newton['max_at_s_after_contact']:.0f} ms after contact; "
                     f"{vx:+.2f}, {vy:+.2f} m/s at release): more than the fit's initial-velocity bounds "
                     f"(±{newton['note_above_m_per_s']:g} m/s) can absorb")
    return notes


def write_recording_reports(trials: Sequence[RecordedTrial], folder: str | PathLike[str]) -> Path | None:
    """``recordings.json`` in ``folder``: :func:`recording_report` of each recorded trial.

    Returns the file written, or None when no trial came from a recording.
    """
    import json

    from anglesim.files import atomic_write_text

    reports = [r for r in (recording_report(t) for t in trials) if r]
    if not reports:
        return None
    path = Path(folder) / "recordings.json"
    atomic_write_text(path, json.dumps(reports, indent=2, default=float) + "\n")
    return path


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
