"""Step 1, read: the recording in landmark names, the athlete's body and model, the mass check.

Writes ``body``, ``measurement_file``, ``mass_check``, ``model``, ``bowling_arm``,
``front_foot``, ``vertical_axis``, ``vertical_axis_source``, ``rate_hz``, ``n_frames``,
``plates``, ``plate_rate_hz``, ``file_events``, ``height_m``, ``landmark_layout``.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from anglesim.model.description import ModelDescription

from ..athlete import model_for
from ..body import body_for, body_options
from ..errors import RecordingError
from ..mapping import Mapping as JointCentreMapping
from ..mapping import apply_mapping, load_mapping
from ..plane import Layout
from ..read import RecordingOptions, read_recording
from ..series import PointSeries, Recording
from . import Preparation

__all__ = ["AthleteMassWarning", "read"]


class AthleteMassWarning(UserWarning):
    """The file's body mass and the Yeadon segments' total disagree by more than the tolerance."""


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
                      AthleteMassWarning, stacklevel=5)
    return check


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


def _body(ctx: Preparation, given_model: bool) -> None:
    """The body: given measurements, given (or the recording's PROCESSING) mass and height, else
    the bundled athlete; named in the metadata with where its mass and height came from."""
    options, recording, source = ctx.options, ctx.recording, ctx.recording.source
    if not given_model:
        mass_kg, height_m, body_from = body_options(options.measurements, options.mass_kg, options.height_m,
                                                    options.model, recording.mass_kg, recording.height_m, source)
        ctx.options = options = replace(options, mass_kg=mass_kg, height_m=height_m)
    elif options.mass_kg is not None and (options.mass_kg, options.height_m) == (recording.mass_kg, recording.height_m):
        body_from = f"PROCESSING of {source.name if source is not None else 'the recording'}"
    else:
        body_from = "given" if options.mass_kg is not None else ""
    body = body_for(options.measurements, options.mass_kg, options.height_m)
    ctx.body = replace(body, note=f"{body.note}; mass and height {body_from}") if body_from else body
    ctx.metadata.update(body=ctx.body.report(), measurement_file=str(ctx.body.measurement_file))


def _labels(ctx: Preparation, mapping: JointCentreMapping | str | PathLike[str] | None) -> None:
    """The mapping's event labels, and the mapping file, for the events step."""
    if ctx.options.mapping is not None or isinstance(mapping, (str, PathLike)):
        event_mapping = load_mapping(ctx.options.mapping if ctx.options.mapping is not None else mapping)
    else:
        event_mapping = mapping if isinstance(mapping, JointCentreMapping) else None
    ctx.labels = dict(event_mapping.events) if event_mapping is not None else {}
    ctx.labels_source = event_mapping.source if event_mapping is not None else None


def read(ctx: Preparation, path_or_recording: str | PathLike[str] | Recording,
         mapping: JointCentreMapping | str | PathLike[str] | None, model: ModelDescription | None) -> None:
    """Read the recording (with the mapping), make the body and the model, check the file's mass."""
    ctx.recording = recording = _read(path_or_recording, mapping, ctx.options)
    _body(ctx, model is not None)
    options = ctx.options
    if model is None:
        model = model_for(options.measurements, model=options.model, bowling_arm=options.bowling_arm,
                          front_foot=options.front_foot, mass_kg=options.mass_kg, height_m=options.height_m)
    ctx.model, ctx.layout = model, Layout.from_model(model)
    settings = ctx.settings
    ctx.metadata["mass_check"] = _check_mass(recording, model.athlete_mass_kg, ctx.body.measurement_file,
                                             settings.mass_tolerance, settings.on_mass_mismatch)
    ctx.names, ball_name, has_ball = _mapped_landmarks(recording.points, ctx.layout, recording.source)
    ctx.ball = ball_name if has_ball else None
    ctx.total = recording.total_grf() if recording.plates else None
    ctx.up = np.zeros(3)
    ctx.up[recording.vertical_axis] = 1.0
    _labels(ctx, mapping)
    points = recording.points
    ctx.metadata.update(
        rate_hz=points.rate_hz, n_frames=points.n_frames, plates=len(recording.plates),
        plate_rate_hz=ctx.total.rate_hz if ctx.total is not None else None,
        vertical_axis="xyz"[recording.vertical_axis], vertical_axis_source=recording.vertical_axis_source,
        file_events={k: list(v) for k, v in recording.events.items()}, height_m=recording.height_m,
        model=model.name, bowling_arm=ctx.arm, front_foot=ctx.foot,
        landmark_layout={"segments": {k: list(v) for k, v in ctx.layout.segments.items()},
                         "massless": {k: list(v) for k, v in ctx.layout.massless.items()}})
