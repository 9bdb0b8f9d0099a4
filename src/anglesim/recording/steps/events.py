"""Step 2, events: front-foot contact and ball release, given or by the rules, the phase.

Writes ``contact_frame``, ``release_frame``, ``end_frame``, ``force_onset_s``,
``hand_length_m``, ``events_from``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from anglesim.model.description import ModelDescription

from ..errors import RecordingError
from ..events import CONTACT_THRESHOLD_N, ball_release, front_foot_contact
from ..lab_events import given_events as lab_given_events
from ..plane import Layout
from ..read import RecordingOptions
from ..series import Recording
from ..splines import QUINTIC_DEGREE
from . import Phase, Preparation

__all__ = ["BALL", "PHASE_MIN_FRAMES", "ball_release_frame", "contact", "contact_frame", "given_events",
           "hand_length", "minimum_rate_hz", "release_and_phase"]

#: The fewest frames from front-foot contact to ball release, inclusive, that resolve the
#: phase: the frames of F1 and F3, over which every driven series must be determined by
#: its quintic spline, which needs six samples (degree 5 + 1). A lower point rate is
#: refused (:func:`minimum_rate_hz`: 47 Hz for the bundled bowler's 0.107 s, 6.1 Hz for
#: the 0.82 s of the real tennis serve at 50 Hz).
PHASE_MIN_FRAMES = QUINTIC_DEGREE + 1

BALL = "ball"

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
           needed: list[str], release_series: str) -> Phase:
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
    return Phase(contact, release, end, onset)


def contact(ctx: Preparation) -> None:
    """The front-foot contact frame and the force onset: given (an events file, the EVENT
    group) or by the 25 N rule."""
    ctx.given, ctx.origin = given_events(ctx.recording, ctx.options, ctx.labels, ctx.labels_source, ctx.foot)
    ctx.contact, ctx.onset_s = _contact_event(ctx.recording, ctx.given, ctx.origin)


def release_and_phase(ctx: Preparation) -> None:
    """The release frame (given or by the hand-length rule), the point rate against the
    phase, and the simulated phase with every needed landmark complete in it."""
    recording, model, options = ctx.recording, ctx.model, ctx.options
    measured_body = ctx.body.measurement_file if model.metadata.get("body") is not None or options.model is None \
        else None
    release, hand = _release_event(recording, ctx.given, ctx.origin, ctx.contact, ctx.layout, ctx.ball,
                                   lambda: _hand_length(measured_body, model, ctx.arm))
    _check_rate(recording, ctx.contact, release, ctx.onset_s, ctx.given.get("ball_release"))
    ctx.phase = phase = _phase(recording, ctx.contact, release, ctx.onset_s, ctx.settings.phase_after_release_frames,
                               ctx.names + ([ctx.ball] if ctx.ball else []), ctx.ball or "frames")
    ctx.metadata.update(contact_frame=phase.contact, release_frame=phase.release, end_frame=phase.end,
                        force_onset_s=phase.onset_s, hand_length_m=hand,
                        events_from={k: ctx.origin[k] for k in ("front_foot_contact", "ball_release")})
