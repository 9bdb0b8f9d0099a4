"""From a recorded delivery to model input: :func:`prepare_trial` builds a RecordedTrial.

Preparing a trial is a pipeline of named steps (SPEC §3), each in its own module of
:mod:`anglesim.recording.steps`, passing one :class:`~anglesim.recording.steps.Preparation`:

1. **read** (``steps.read``): the file (C3D, TRC, CSV) through a mapping to the model's
   landmarks, the athlete's body (measurements; given, or the file's PROCESSING, mass and
   height; the bundled athlete) and model, the file's body mass against the segments';
2. **events** (``steps.events``): front-foot contact (given, or the first frame at or after
   the first plate sample above 25 N) and ball release (given, or the first frame with
   the ball farther from the bowling wrist than the hand's length), the phase (contact to
   release + 10 frames) with every landmark complete in it;
3. **checks** (``steps.checks``): axes, units and sides around contact, before the release
   rule; frozen markers over the phase, segment lengths over contact to release;
4. **plane** (``steps.plane``): the spline window (the phase widened by
   ``spline_margin_frames``), the vertical plane of the mass centre's path;
5. **ground** (``steps.ground``): the ground, the projection, the contact points at contact;
6. **splines** (``steps.splines``): quintic smoothing splines of the drive channels, the
   trunk orientation and the mass centre; the clock checked by the motion;
7. **targets** (``steps.targets``): the ground reaction in the plane, the ball's release
   velocity, the initial conditions, the trial.

Times are seconds from the first frame of the file; SI units; angles in radians.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any

from anglesim.files import atomic_write_text
from anglesim.model.description import ModelDescription
from anglesim.model.names import TrialSpec
from anglesim.model.release_time import ReleaseTimeError, check_release_time
from anglesim.model.trial import START_FORCE_TOLERANCE_BW, RecordedTrial
from anglesim.recording.mapping import Mapping as JointCentreMapping
from anglesim.recording.plane import bowler_layout
from anglesim.recording.read import RecordingOptions
from anglesim.recording.series import Recording
from anglesim.recording.steps import Preparation, Settings, checks, events, ground, plane, read, splines, targets
from anglesim.recording.steps.events import (PHASE_MIN_FRAMES, ball_release_frame, contact_frame, given_events,
                                             hand_length, minimum_rate_hz)
from anglesim.recording.steps.ground import GROUND_PENETRATION_TOLERANCE_M, GroundWarning, natural_lengths
from anglesim.recording.steps.plane import MASS_CENTRE
from anglesim.recording.steps.read import AthleteMassWarning

__all__ = [
    "AthleteMassWarning",
    "GROUND_PENETRATION_TOLERANCE_M",
    "GroundWarning",
    "MASS_CENTRE",
    "MASS_TOLERANCE",
    "PHASE_MIN_FRAMES",
    "RELEASE_VELOCITY_FRAMES",
    "START_FORCE_TOLERANCE_BW",
    "ReleaseTimeError",
    "athlete_measurements",
    "ball_release_frame",
    "check_release_time",
    "contact_frame",
    "given_events",
    "hand_length",
    "joint_centre_names",
    "load_recorded_trial",
    "minimum_rate_hz",
    "natural_lengths",
    "recording_notes",
    "recording_report",
    "write_recording_reports",
    "prepare_trial",
    "reference_trials",
    "trial_path",
]

#: SPEC §3: the ball release velocity is the mean over the ten frames after release.
RELEASE_VELOCITY_FRAMES = 10

#: Largest relative disagreement between the file's body mass and the segments' total.
MASS_TOLERANCE = 0.05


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


def joint_centre_names(bowling_arm: str = "right") -> list[str]:
    """The landmarks the bundled bowling model needs (its ``[landmarks]``)."""
    return bowler_layout(bowling_arm).landmark_names()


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
    """One recorded trial as model input and score target: the steps of the module docstring.

    ``path_or_recording`` is a C3D, TRC or CSV file (read with the ``options``,
    :class:`~anglesim.recording.read.RecordingOptions`) or a Recording already read (with a
    ``mapping`` to apply, or the landmark names); ``measurement_file``, ``bowling_arm`` and
    ``front_foot`` override the options'; ``model`` is the model whose ``[landmarks]`` make
    the segments (default: the options'). ``phase_after_release_frames`` (10) frames follow
    the release; ``spline_margin_frames`` more are fitted on each side where the data allow;
    the file's body mass may differ from the segments' by ``mass_tolerance`` (a warning, or
    an error with ``on_mass_mismatch="raise"``); every spline's error estimate is multiplied
    by ``spline_error_scale``.

    Returns the RecordedTrial (``grf_N`` NaN where not recorded, the ball's release velocity
    NaN where not known; ``metadata``: each step's, :mod:`anglesim.recording.steps`).
    Raises a RecordingError naming the file, series and frames, or FileNotFoundError.
    """
    changes = {k: v for k, v in (("bowling_arm", bowling_arm), ("front_foot", front_foot),
                                 ("measurements", None if measurement_file is None else str(measurement_file)))
               if v is not None}
    if on_mass_mismatch not in ("warn", "raise"):
        raise ValueError(f"on_mass_mismatch must be 'warn' or 'raise', not {on_mass_mismatch!r}")
    ctx = Preparation(replace(options or RecordingOptions(), **changes),
                      Settings(phase_after_release_frames, spline_margin_frames, mass_tolerance, on_mass_mismatch,
                               spline_error_scale))
    read.read(ctx, path_or_recording, mapping, model)
    events.contact(ctx)
    checks.axes_and_units(ctx)
    events.release_and_phase(ctx)
    plane.window(ctx)
    checks.markers(ctx)
    plane.plane(ctx)
    ground.ground(ctx)
    splines.splines(ctx)
    return targets.targets(ctx)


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
    reports = [r for r in (recording_report(t) for t in trials) if r]
    if not reports:
        return None
    path = Path(folder) / "recordings.json"
    atomic_write_text(path, json.dumps(reports, indent=2, default=float) + "\n")
    return path


def load_recorded_trial(spec: str | PathLike[str] | TrialSpec, **options: Any) -> RecordedTrial:
    """Resolve a trial named on the command line and prepare it.

    Parameters
    ----------
    spec : str, path or TrialSpec
        ``reference:N`` for the N-th (1-based, by file name) bundled reference recording
        (``data/reference/*.c3d``), or the path of a C3D file.
    **options
        Passed to :func:`prepare_trial`.

    Raises
    ------
    ValueError
        A malformed ``reference:`` name, an N beyond the bundled trials, or a
        ``synthetic:K`` (no recording: :func:`anglesim.simulation.trials.load_trial` makes it).
    FileNotFoundError
        An absent file.
    """
    return prepare_trial(trial_path(spec), **options)


def trial_path(spec: str | PathLike[str] | TrialSpec) -> Path:
    """The file a trial spec (:class:`~anglesim.model.names.TrialSpec`) stands for:
    ``reference:N`` (the N-th bundled reference recording, by file name) or a path.

    Raises
    ------
    ValueError
        A malformed spec, an N beyond the bundled trials, or a ``synthetic:K`` (which has no file).
    """
    parsed = TrialSpec.parse(spec)
    if parsed.is_synthetic:
        raise ValueError(f"trial {str(parsed)!r}: a synthetic trial has no recording file")
    if parsed.is_reference:
        trials = reference_trials()
        if parsed.number > len(trials):
            raise ValueError(f"trial {str(parsed)!r}: {len(trials)} bundled reference trial(s) in "
                             f"{_bundled('reference')}")
        return trials[parsed.number - 1]
    return Path(parsed.path)
