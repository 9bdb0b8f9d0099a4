"""Reading C3D files (markers, force plates, events, subject) through ezc3d.

:func:`read_c3d` returns a :class:`~anglesim.recording.series.Recording` in SI
units and in the lab frame of the file. What it checks, each failure being a
:class:`~anglesim.recording.errors.RecordingError` naming file, series and frame:

* ``POINT:UNITS`` is mm, cm or m;
* the analog rate is an integer multiple of the point rate;
* force plates give forces in N, and the vertical force is positive (upward)
  during loading;
* every label a mapping asks for is present.

Gaps (NaN coordinates, or a negative residual) are kept as NaN and listed by
:meth:`PointSeries.gaps`; :meth:`Recording.check_phase` rejects a gap inside
the phase.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping as MappingABC
from dataclasses import replace
from os import PathLike
from pathlib import Path
from typing import Any

import ezc3d
import numpy as np

from .c3d_structure import check_c3d_structure
from .errors import RecordingError
from .mapping import Mapping, apply_mapping, axis_index, load_mapping
from .series import ForceSeries, PointSeries, Recording, require_upward

__all__ = [
    "LENGTH_UNITS_M",
    "detect_vertical_axis",
    "read_c3d",
    "vertical_axis_from_markers",
]

#: Length units accepted in ``POINT:UNITS`` (and plate positions), in metres.
LENGTH_UNITS_M: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}

#: A summed plate force (N) above this counts as loading for axis detection;
#: the same value as the front-foot-contact threshold.
LOADED_N = 25.0

# POINT sub-groups in which Vicon and others store model outputs (angles in
# degrees, forces, moments...) as "points"; they are not positions.
_NON_POSITION_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def _parameter(parameters: MappingABC[str, Any], group: str, name: str) -> Any:
    entry = parameters.get(group, {}).get(name)
    if not isinstance(entry, dict) or "value" not in entry:
        return None
    value = entry["value"]
    if isinstance(value, list | tuple | np.ndarray) and len(value) == 0:
        return None
    return value


def _scalar(value: Any) -> float | None:
    if value is None:
        return None
    array = np.asarray(value, dtype=float).ravel()
    return float(array[0]) if array.size else None


def _strings(value: Any) -> list[str]:
    if value is None:
        return []
    if isinstance(value, str):
        return [value.strip()]
    return [str(v).strip() for v in value]


def length_scale(unit: str, path: Path | None, series: str) -> float:
    """Metres per unit for ``"mm"``, ``"cm"`` or ``"m"``; RecordingError otherwise."""
    key = unit.strip().lower()
    if key not in LENGTH_UNITS_M:
        raise RecordingError(
            path, series, None, f"has unknown length units {unit!r} (known: {', '.join(LENGTH_UNITS_M)})"
        )
    return LENGTH_UNITS_M[key]


def detect_vertical_axis(force_N: np.ndarray, loaded_N: float = LOADED_N) -> int | None:
    """The axis along which a (summed) plate force is largest during loading.

    Parameters
    ----------
    force_N
        Force (N), shape ``(n, 3)``, lab frame.
    loaded_N
        The force magnitude must exceed this somewhere (N).

    Returns
    -------
    int or None
        Axis index, or ``None`` when the plates are never loaded.
    """
    force = np.nan_to_num(np.asarray(force_N, dtype=float))
    magnitude = np.linalg.norm(force, axis=1)
    if magnitude.size == 0 or magnitude.max() <= loaded_N:
        return None
    # Samples above half the peak are unambiguously loaded; their mean
    # absolute components are dominated by body weight, far above shear.
    loading = magnitude > 0.5 * magnitude.max()
    return int(np.argmax(np.abs(force[loading]).mean(axis=0)))


def vertical_axis_from_markers(points: MappingABC[str, np.ndarray]) -> int | None:
    """The axis along which a whole-body marker cloud is most spread.

    A fallback for files without loaded plates: the per-frame extent of a
    human marker set is largest along the body's long axis (about 1.5 m
    against 0.3-0.8 m across), hence vertical for upright movements.

    Parameters
    ----------
    points
        Name -> ``(n, 3)`` trajectories (any length unit).

    Returns
    -------
    int or None
        Axis index, or ``None`` with fewer than three markers.
    """
    if len(points) < 3:
        return None
    cloud = np.stack(list(points.values()))  # (markers, frames, 3)
    with warnings.catch_warnings():
        # All-NaN frames (every marker missing) are expected and skipped.
        warnings.simplefilter("ignore", RuntimeWarning)
        extent = np.nanmax(cloud, axis=0) - np.nanmin(cloud, axis=0)  # (frames, 3)
        spread = np.nanmedian(extent, axis=0)
    if np.all(np.isnan(spread)):
        return None
    return int(np.nanargmax(spread))


def _read(path: Path) -> Any:
    check_c3d_structure(path)  # a damaged parameter section can crash ezc3d, past any except
    try:
        return ezc3d.c3d(str(path), extract_forceplat_data=True)
    except Exception as with_plates:  # ezc3d raises bare RuntimeError/ValueError
        try:
            ezc3d.c3d(str(path))
        except Exception as plain:
            raise RecordingError(path, "<c3d>", None, f"cannot be read by ezc3d: {plain}") from plain
        raise RecordingError(
            path, "FORCE_PLATFORM", None, f"cannot be extracted by ezc3d: {with_plates}"
        ) from with_plates


def declared_frames(path: Path) -> int | None:
    """The number of frames a C3D file's header declares (``last - first + 1``), or None.

    ezc3d reads a truncated file without complaint and reports the frames it found, so
    the declaration is read from the header's own words (16-bit, byte order from the
    parameter section's processor type: 84 Intel, 85 DEC little-endian, 86 MIPS big).
    """
    import struct

    with path.open("rb") as handle:
        head = handle.read(512)
        if len(head) < 10:
            return None
        block = head[0]
        handle.seek(max(block - 1, 0) * 512)
        parameters = handle.read(4)
    order = ">" if len(parameters) == 4 and parameters[3] == 86 else "<"
    first, last = struct.unpack(order + "2H", head[6:10])
    return last - first + 1 if first >= 1 and last >= first else None


def _labels(parameters: MappingABC[str, Any], count: int) -> list[str]:
    labels = _strings(_parameter(parameters, "POINT", "LABELS"))
    # More than 255 points continue in LABELS2, LABELS3...
    suffix = 2
    while len(labels) < count and _parameter(parameters, "POINT", f"LABELS{suffix}") is not None:
        labels += _strings(_parameter(parameters, "POINT", f"LABELS{suffix}"))
        suffix += 1
    return labels[:count]


def _read_points(c3d: Any, path: Path) -> tuple[PointSeries, float]:
    parameters = c3d["parameters"]
    rate = _scalar(_parameter(parameters, "POINT", "RATE")) or float(c3d["header"]["points"]["frame_rate"])
    if not rate or rate <= 0:
        raise RecordingError(path, "POINT:RATE", None, f"is {rate!r}; a positive point rate is needed")
    data = np.asarray(c3d["data"]["points"], dtype=float)  # (4, labels, frames)
    n_labels, n_frames = data.shape[1], data.shape[2]
    labels = _labels(parameters, n_labels)
    if len(labels) != n_labels:
        raise RecordingError(path, "POINT:LABELS", None, f"names {len(labels)} points but the file holds {n_labels}")
    excluded = set()
    for group in _NON_POSITION_GROUPS:
        excluded.update(_strings(_parameter(parameters, "POINT", group)))
    keep = [i for i, label in enumerate(labels) if label not in excluded]

    scale = 1.0
    note = ""
    if keep:
        units = _strings(_parameter(parameters, "POINT", "UNITS"))
        if not units:
            raise RecordingError(path, "POINT:UNITS", None, "is missing; the length unit of the points is unknown")
        scale = length_scale(units[0], path, "POINT:UNITS")
        note = f"POINT:UNITS {units[0]} -> m" if units[0].lower() != "m" else "POINT:UNITS m"

    residuals = c3d["data"].get("meta_points", {}).get("residuals")
    points: dict[str, np.ndarray] = {}
    for i in keep:
        label = labels[i]
        if label in points:
            raise RecordingError(path, label, None, "appears twice in POINT:LABELS")
        xyz = data[:3, i, :].T * scale
        if residuals is not None:
            # A negative residual is the C3D flag for "not reconstructed"; some
            # writers leave zeros rather than NaN in the coordinates.
            invalid = np.asarray(residuals)[0, i, :] < 0
            xyz[invalid] = np.nan
        points[label] = xyz
    series = PointSeries(
        time_s=np.arange(n_frames) / rate,
        points=points,
        rate_hz=rate,
        source=path,
        units_note=note,
    )
    return series, rate


def _check_rates(c3d: Any, path: Path, point_rate: float) -> float | None:
    parameters = c3d["parameters"]
    used = _scalar(_parameter(parameters, "ANALOG", "USED")) or 0
    analog_rate = _scalar(_parameter(parameters, "ANALOG", "RATE"))
    if used <= 0 or not analog_rate:
        return None
    ratio = analog_rate / point_rate
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise RecordingError(
            path, "ANALOG:RATE", None,
            f"is {analog_rate:g} Hz, not an integer multiple of POINT:RATE {point_rate:g} Hz "
            f"(ratio {ratio:.4f}); analog samples cannot be aligned with frames",
        )
    n_samples = int(np.asarray(c3d["data"]["analogs"]).shape[-1])
    n_frames = int(np.asarray(c3d["data"]["points"]).shape[2])
    if n_samples and n_frames and n_samples != round(ratio) * n_frames:
        raise RecordingError(
            path, "ANALOG:RATE", None,
            f"says {round(ratio)} analog samples per frame but the file stores {n_samples} samples "
            f"for {n_frames} frames",
        )
    return analog_rate


def _moment_scale(unit: str, force_unit: str, position_scale: float, path: Path, series: str) -> float:
    unit = unit.strip()
    if not unit.startswith(force_unit):
        raise RecordingError(path, series, None, f"has moment units {unit!r}, not {force_unit} times a length")
    rest = unit[len(force_unit):].strip().lstrip(".*")
    return length_scale(rest, path, series) if rest else position_scale


def _read_plates(c3d: Any, path: Path, analog_rate: float | None) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    platforms = c3d["data"].get("platform", [])
    if not platforms:
        return []
    if not analog_rate:
        raise RecordingError(path, "ANALOG:RATE", None, "is missing but the file declares force plates")
    plates = []
    for k, platform in enumerate(platforms):
        series = f"plate {k}"
        force_unit = str(platform["unit_force"]).strip()
        if force_unit != "N":
            raise RecordingError(path, series, None, f"has force units {force_unit!r}; only N is supported")
        position_scale = length_scale(str(platform["unit_position"]), path, f"{series} position")
        moment_scale = _moment_scale(str(platform["unit_moment"]), force_unit, position_scale, path, series)
        force = np.asarray(platform["force"], dtype=float).T
        bad = np.flatnonzero(~np.isfinite(force).all(axis=1))
        if bad.size:  # a damaged data section reads as NaN or inf: refuse, never average it in
            raise RecordingError(path, f"{series} force", (int(bad[0]), int(bad[-1])), "is not a finite number "
                                 f"({bad.size} samples)", rate_hz=analog_rate)
        # ezc3d gives the moment about the centre of the plate's corners; move
        # it to the lab origin so that plates add: M_O = M_c + c x F.
        centre = np.asarray(platform["corners"], dtype=float).mean(axis=1) * position_scale
        moment = np.asarray(platform["moment"], dtype=float).T * moment_scale + np.cross(centre, force)
        cop = np.asarray(platform["center_of_pressure"], dtype=float).T * position_scale
        plates.append((force, moment, cop))
    return plates


def _events(c3d: Any, path: Path, point_rate: float) -> dict[str, list[float]]:
    parameters = c3d["parameters"]
    used = int(_scalar(_parameter(parameters, "EVENT", "USED")) or 0)
    if used <= 0:
        return {}
    labels = _strings(_parameter(parameters, "EVENT", "LABELS"))
    contexts = _strings(_parameter(parameters, "EVENT", "CONTEXTS"))
    raw = _parameter(parameters, "EVENT", "TIMES")
    if raw is None or len(labels) < used:
        raise RecordingError(path, "EVENT", None, f"declares {used} events but not their labels and times")
    times = np.asarray(raw, dtype=float)
    # EVENT:TIMES is (2, n): minutes then seconds of the trial clock.
    times = times.reshape(-1, 2).T if times.ndim == 1 else times.reshape(2, -1)
    absolute = 60.0 * times[0, :used] + times[1, :used]
    start = _start_time(c3d, point_rate)
    events: dict[str, list[float]] = {}
    for i in range(used):
        context = contexts[i] if i < len(contexts) else ""
        name = f"{context} {labels[i]}".strip()
        events.setdefault(name, []).append(float(absolute[i] - start))
    return events


def _start_time(c3d: Any, point_rate: float) -> float:
    """Trial-clock time (s) of the first frame stored in the file."""
    field = _parameter(c3d["parameters"], "TRIAL", "ACTUAL_START_FIELD")
    if field is not None:
        words = [int(v) for v in np.asarray(field).ravel()]
        # Two 16-bit words, low then high, of a 1-based frame number.
        frame = (words[0] & 0xFFFF) + ((words[1] & 0xFFFF) << 16 if len(words) > 1 else 0)
        if frame >= 1:
            return (frame - 1) / point_rate
    return int(c3d["header"]["points"]["first_frame"]) / point_rate


def _subject(c3d: Any) -> tuple[float | None, float | None]:
    parameters = c3d["parameters"]
    mass = _scalar(_parameter(parameters, "PROCESSING", "Bodymass"))
    height = _scalar(_parameter(parameters, "PROCESSING", "Height"))
    mass = mass if mass and mass > 0 else None
    if height is not None and height > 0:
        # Nexus writes the height in mm; nobody is more than 3 m tall.
        height = height / 1000.0 if height > 3.0 else height
    else:
        height = None
    return mass, height


def subject_of(path: str | PathLike[str]) -> tuple[float | None, float | None]:
    """A C3D file's ``PROCESSING:Bodymass`` (kg) and ``Height`` (m), each None if absent;
    (None, None) for a file that is no C3D (its reading refuses it later, naming it)."""
    path = Path(path)
    if path.suffix.lower() != ".c3d" or not path.is_file():
        return None, None
    try:
        check_c3d_structure(path)
        return _subject(ezc3d.c3d(str(path)))
    except Exception:  # noqa: BLE001 - a damaged file is refused where it is read, with its reason
        return None, None


def read_c3d(
    path: str | PathLike[str],
    mapping: Mapping | str | PathLike[str] | None = None,
    *,
    vertical_axis: str | int | None = None,
    cop_threshold_N: float = 10.0,
) -> Recording:
    """Read a C3D file into a Recording (SI units, lab frame).

    Parameters
    ----------
    path
        The C3D file.
    mapping
        A :class:`~anglesim.recording.mapping.Mapping` or the path of a TOML
        mapping file. With a mapping, ``Recording.points`` holds the anglesim
        names and ``Recording.raw_points`` the file labels; without one,
        ``points`` holds the file labels.
    vertical_axis
        Declare the lab vertical axis (``"x"``, ``"y"``, ``"z"`` or 0-2);
        overrides the mapping's. Otherwise it is detected: the axis along which
        the summed plate force is largest during loading, or, without loaded
        plates, the axis of largest marker spread.
    cop_threshold_N
        The centre of pressure is set to NaN where a plate's vertical force is
        below this (N): it is undefined without load and meaningless noise
        under a few newtons.

    Returns
    -------
    Recording
        Points (m), plates (ground reaction on the subject: N, N m about the
        lab origin, m), events (s from the first frame of the file), vertical
        axis, subject mass (kg) and height (m) from ``PROCESSING:Bodymass`` and
        ``PROCESSING:Height`` when present.

    Raises
    ------
    RecordingError
        Unknown units, non-dividing rates, unsupported plates, a negative
        vertical plate force, a mapping naming an absent label.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such C3D file")
    c3d = _read(path)
    raw_points, point_rate = _read_points(c3d, path)
    declared = declared_frames(path)
    if declared is not None and declared < 65535 and raw_points.n_frames < declared:
        raise RecordingError(
            path, "POINT:FRAMES", (raw_points.n_frames, declared - 1),
            f"is {declared} in the header but the file stores only {raw_points.n_frames} frames",
            rate_hz=point_rate, context="the file is truncated",
        )
    analog_rate = _check_rates(c3d, path, point_rate)
    raw_plates = _read_plates(c3d, path, analog_rate)

    if isinstance(mapping, str | PathLike):
        mapping = load_mapping(mapping)

    if vertical_axis is not None:
        axis, axis_source = axis_index(vertical_axis, path=path), "declared"
    elif mapping is not None and mapping.vertical_axis is not None:
        axis, axis_source = mapping.vertical_axis, "declared"
    else:
        summed = np.sum([force for force, _, _ in raw_plates], axis=0) if raw_plates else np.zeros((0, 3))
        axis = detect_vertical_axis(summed)
        axis_source = "force plates"
        if axis is None:
            axis, axis_source = vertical_axis_from_markers(raw_points.points), "marker spread"
        if axis is None:
            raise RecordingError(
                path, "vertical axis", None,
                "cannot be detected (no loaded plate, fewer than three markers); declare it",
            )

    plates = []
    for k, (force, moment, cop) in enumerate(raw_plates):
        cop = cop.copy()
        cop[~(force[:, axis] >= cop_threshold_N)] = np.nan
        plate = ForceSeries(
            time_s=np.arange(force.shape[0]) / analog_rate,
            force_N=force,
            moment_Nm=moment,
            cop_m=cop,
            rate_hz=analog_rate,
            plate=k,
            source=path,
            vertical_axis=axis,
        )
        require_upward(plate, LOADED_N)
        plates.append(plate)

    raw_points = replace(raw_points, vertical_axis=axis)
    if mapping is not None:
        prefixes = _strings(_parameter(c3d["parameters"], "SUBJECTS", "LABEL_PREFIXES"))
        points = apply_mapping(mapping, raw_points, prefixes=prefixes)
    else:
        points = raw_points
    mass, height = _subject(c3d)
    return Recording(
        points=points,
        plates=plates,
        events=_events(c3d, path, point_rate),
        vertical_axis=axis,
        vertical_axis_source=axis_source,
        mass_kg=mass,
        height_m=height,
        source=path,
        first_frame=int(c3d["header"]["points"]["first_frame"]),
        raw_points=raw_points if mapping is not None else None,
    )
