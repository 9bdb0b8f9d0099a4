"""Any lab's recording in: one set of options, one reader for C3D, TRC and CSV.

:class:`RecordingOptions` holds everything a user may say about a recording (the same
on every command that takes one, and in a study's per-trial entries); :func:`read_recording`
reads the file it names into a :class:`~anglesim.recording.series.Recording` in SI units,
the lab frame and the anglesim landmark names:

* the recording: C3D (ezc3d), TRC (markers) or CSV (``<name>_x, _y, _z`` columns), by
  extension or ``format``;
* forces: the C3D's plates, or a ``forces`` file (OpenSim ``.mot``, or a ``.csv`` with the
  same columns), or none;
* a mapping from the lab's labels to landmarks (default: the labels are the names, or,
  for C3D, anglesim's own convention ``anglesim-default.toml``);
* the vertical axis: declared, the mapping's, the file's (TRC: Y), else found from the
  plates or the marker spread.

A forces file's rate must be an integer multiple of the points' rate, and its time span
must hold the points' (within one point period): a file that disagrees is refused.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .c3d import detect_vertical_axis, read_c3d, vertical_axis_from_markers
from .errors import RecordingError
from .mapping import Mapping, apply_mapping, axis_index, default_mapping, load_mapping
from .series import ForceSeries, PointSeries, Recording, require_upward
from .tables import read_joint_centre_csv, read_mot, read_trc

__all__ = ["FORMATS", "RecordingOptions", "read_recording", "recording_format"]

FORMATS = ("c3d", "trc", "csv")

_SIDES = ("left", "right")

#: A forces file may span more than the points (an analog recording started earlier or
#: stopped later), but not this many times as long: its time column is then stamped at
#: another rate than its samples' (half the rate stretches the forces twice).
FORCE_SPAN_RATIO_MAX = 1.25


def _pair_or_triple(value: Any, name: str) -> tuple[float, ...] | None:
    if value is None:
        return None
    if isinstance(value, str):
        value = [v for v in value.replace(" ", "").split(",") if v]
    try:
        numbers = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers separated by commas, not {value!r}") from None
    return numbers


@dataclass(frozen=True)
class RecordingOptions:
    """What a user may say about one recording (every field optional).

    Attributes
    ----------
    format : {"c3d", "trc", "csv"}, optional
        Default: from the file's extension.
    forces : path, optional
        Ground reactions in a separate file (``.mot``, or ``.csv`` with the same columns).
    mapping : path, optional
        Lab labels to landmarks (``docs/recordings.md``).
    vertical_axis : {"x", "y", "z"}, optional
        The lab's vertical axis.
    events : path, optional
        An events CSV (``event,time_s``).
    front_foot, bowling_arm : {"left", "right"}, optional
        Default: the model's (the bundled bowler: left foot, right arm).
    ball_release_velocity : (float, float), optional
        The ball's release velocity in the movement plane (forward, up), m/s, for a
        recording without a ball marker.
    ball_speed : float, optional
        The ball's release speed (m/s) alone: its direction is then that of the bowling
        hand's end over the release frames.
    plane_direction : tuple of float, optional
        The direction of movement in the lab frame (two horizontal or three components).
    ground_height : float, optional
        The ground's height on the lab's vertical axis (m).
    mass_kg, height_m : float, optional
        The athlete's mass and height, to scale the bundled body (an approximation).
    measurements : path, optional
        The athlete's Yeadon measurement file.
    model : path, optional
        A model description TOML (default: the bundled bowler, handed).
    segment_length_tolerance : float, optional
        The largest relative change of a rigid segment's landmark distance (default 0.10,
        :data:`anglesim.recording.checks.SEGMENT_LENGTH_TOLERANCE`): skin markers used as
        joint centres (an acromion marker for the shoulder) need more on overhead movements.
    """

    format: str | None = None
    forces: str | None = None
    mapping: str | None = None
    vertical_axis: str | None = None
    events: str | None = None
    front_foot: str | None = None
    bowling_arm: str | None = None
    ball_release_velocity: tuple[float, float] | None = None
    ball_speed: float | None = None
    plane_direction: tuple[float, ...] | None = None
    ground_height: float | None = None
    mass_kg: float | None = None
    height_m: float | None = None
    measurements: str | None = None
    model: str | None = None
    segment_length_tolerance: float | None = None

    def __post_init__(self) -> None:
        if self.format is not None and self.format.lower() not in FORMATS:
            raise ValueError(f"format must be one of {', '.join(FORMATS)}, not {self.format!r}")
        for name in ("front_foot", "bowling_arm"):
            value = getattr(self, name)
            if value is not None and value not in _SIDES:
                raise ValueError(f"{name} must be 'left' or 'right', not {value!r}")
        velocity = _pair_or_triple(self.ball_release_velocity, "ball_release_velocity")
        if velocity is not None and len(velocity) != 2:
            raise ValueError(f"ball_release_velocity is VX,VY in the movement plane (m/s), not {velocity}")
        object.__setattr__(self, "ball_release_velocity", velocity)
        if self.ball_speed is not None and velocity is not None:
            raise ValueError("give ball_release_velocity or ball_speed, not both")
        if self.ball_speed is not None and not float(self.ball_speed) > 0:
            raise ValueError(f"ball_speed must be positive (m/s), not {self.ball_speed}")
        direction = _pair_or_triple(self.plane_direction, "plane_direction")
        if direction is not None and len(direction) not in (2, 3):
            raise ValueError(f"plane_direction has two (horizontal) or three components, not {direction}")
        object.__setattr__(self, "plane_direction", direction)
        if self.vertical_axis is not None:
            axis_index(self.vertical_axis, series="vertical_axis")
        tolerance = self.segment_length_tolerance
        if tolerance is not None and not 0.0 < float(tolerance) < 1.0:
            raise ValueError(f"segment_length_tolerance is a fraction of the length in (0, 1), not {tolerance}")

    @classmethod
    def from_dict(cls, values: dict[str, Any], where: str = "options") -> RecordingOptions:
        """Options from a dict (a study's per-trial entry); unknown keys are refused."""
        known = set(cls.__dataclass_fields__)
        names = {k.replace("-", "_"): v for k, v in values.items()}
        unknown = sorted(set(names) - known)
        if unknown:
            raise ValueError(f"{where}: unknown recording option {unknown[0]!r} (known: {', '.join(sorted(known))})")
        return cls(**names)

    def as_dict(self) -> dict[str, Any]:
        """The options given (None left out), JSON-ready."""
        out = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if value is not None:
                out[name] = list(value) if isinstance(value, tuple) else value
        return out


def recording_format(path: str | PathLike[str], declared: str | None = None) -> str:
    """``c3d``, ``trc`` or ``csv``: as declared, else from the extension."""
    if declared is not None:
        return declared.lower()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        raise RecordingError(path, "format", None,
                             f"cannot be told from the extension {Path(path).suffix!r}: give the format "
                             f"({', '.join(FORMATS)})")
    return suffix


def _mapping(options: RecordingOptions, fmt: str) -> Mapping | None:
    if options.mapping is not None:
        return load_mapping(options.mapping)
    return default_mapping() if fmt == "c3d" else None


def _read_forces(path: Path, axis: int, points: PointSeries) -> list[ForceSeries]:
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such forces file")
    if path.suffix.lower() not in (".mot", ".csv", ".sto"):
        raise RecordingError(path, "format", None, "is not a forces file (.mot or .csv with ground_force_* columns)")
    plates = read_mot(path, vertical_axis="xyz"[axis])
    rate = plates[0].rate_hz
    ratio = rate / points.rate_hz
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise RecordingError(
            path, "time", None,
            f"is sampled at {rate:g} Hz, not an integer multiple of the points' {points.rate_hz:g} Hz "
            f"({points.source.name if points.source else 'points'}); the forces cannot be aligned with the frames",
        )
    period = 1.0 / points.rate_hz
    t0, t1 = float(plates[0].time_s[0]), float(plates[0].time_s[-1])
    span, points_span = t1 - t0, float(points.time_s[-1] - points.time_s[0])
    if span > FORCE_SPAN_RATIO_MAX * points_span + 2 * period:
        raise RecordingError(
            path, "time", None,
            f"spans {span:.4f} s at {rate:g} Hz ({plates[0].n_samples} samples) but the points span {points_span:.4f} s "
            f"({points.source.name if points.source else 'points'}, {points.rate_hz:g} Hz)",
            context="a time column stamped at another rate than the samples'? the forces would be stretched")
    if t0 > points.time_s[0] + period or t1 < points.time_s[-1] - period:
        raise RecordingError(
            path, "time", None,
            f"spans {t0:.4f}-{t1:.4f} s but the points span {points.time_s[0]:.4f}-{points.time_s[-1]:.4f} s",
            context="the forces and points files disagree on the trial's time",
        )
    return plates


def _table_axis(options: RecordingOptions, mapping: Mapping | None, points: PointSeries,
                forces: Path | None) -> tuple[int, str]:
    if options.vertical_axis is not None:
        return axis_index(options.vertical_axis, path=points.source), "declared"
    if mapping is not None and mapping.vertical_axis is not None:
        return mapping.vertical_axis, "declared"
    if points.vertical_axis is not None:
        return points.vertical_axis, "file convention"
    if forces is not None:
        # Read once along z only to find the axis of the largest loading force.
        raw = read_mot(forces, vertical_axis="z")
        axis = detect_vertical_axis(np.sum([p.force_N for p in raw], axis=0))
        if axis is not None:
            return axis, "force plates"
    axis = vertical_axis_from_markers(points.points)
    if axis is None:
        raise RecordingError(points.source, "vertical axis", None, "cannot be detected; declare it")
    return axis, "marker spread"


def _declared_by(options: RecordingOptions, mapping: Mapping | None, axis_source: str) -> str:
    """Who declared the vertical axis, for a message that blames the right file: the
    option, the mapping (named), else nobody (empty)."""
    if options.vertical_axis is not None:
        return f"--vertical-axis {options.vertical_axis}"
    if mapping is not None and mapping.vertical_axis is not None and axis_source == "declared":
        name = mapping.source.name if mapping.source is not None else "the mapping"
        return f"mapping {name} (vertical_axis = \"{'xyz'[mapping.vertical_axis]}\")"
    return ""


@contextmanager
def _blaming(declared: str) -> Iterator[None]:
    """A plate's force pointing down along a declared vertical axis blames the declaration
    (the mapping's or the option's), not the force's sign."""
    try:
        yield
    except RecordingError as error:
        if not declared or not error.problem.startswith("is negative along axis"):
            raise
        raise RecordingError(error.path, error.series, error.frame, f"is negative along the vertical axis {declared} "
                             "declares", context="is that axis the lab's vertical, pointing up? (or the plate reports "
                                                 "the force on the plate, not on the subject)") from None


def read_recording(path: str | PathLike[str], options: RecordingOptions | None = None) -> Recording:
    """Read a recording with its options (module docstring).

    Parameters
    ----------
    path : path
        A C3D, TRC or CSV file.
    options : RecordingOptions, optional

    Returns
    -------
    Recording
        Points under the landmark names (with ``raw_points`` under the file's labels
        when a mapping was applied), plates (from the C3D or the forces file), events
        (the C3D's EVENT group), vertical axis.

    Raises
    ------
    RecordingError
        A file the format cannot read, a mapping naming absent labels, forces that do not
        agree with the points in rate or time, a vertical force that points down.
    FileNotFoundError
        An absent file.
    """
    options = options or RecordingOptions()
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such recording file")
    fmt = recording_format(path, options.format)
    mapping = _mapping(options, fmt)
    forces = Path(options.forces) if options.forces is not None else None
    if fmt == "c3d":
        with _blaming(_declared_by(options, mapping, "declared")):
            recording = read_c3d(path, mapping, vertical_axis=options.vertical_axis)
            if forces is not None:
                plates = _read_forces(forces, recording.vertical_axis, recording.points)
                recording = replace(recording, plates=plates)
        return recording
    if fmt == "trc":
        raw = read_trc(path)
    else:
        raw = read_joint_centre_csv(path, vertical_axis=options.vertical_axis)
    axis, axis_source = _table_axis(options, mapping, raw, forces)
    raw = replace(raw, vertical_axis=axis)
    with _blaming(_declared_by(options, mapping, axis_source)):
        plates = _read_forces(forces, axis, raw) if forces is not None else []
        for plate in plates:
            require_upward(plate)
    points = apply_mapping(mapping, raw) if mapping is not None else raw
    return Recording(
        points=points,
        plates=plates,
        events={},
        vertical_axis=axis,
        vertical_axis_source=axis_source,
        source=path,
        raw_points=raw if mapping is not None else None,
    )
