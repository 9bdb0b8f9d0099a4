"""Reading table files: joint-centre CSV, TRC markers, MOT ground reactions.

* :func:`read_joint_centre_csv` -- a CSV of joint centres with columns
  ``<name>_x, <name>_y, <name>_z`` and either a ``time_s`` column or a rate;
  units declared by argument or in a header comment (``# units: mm``).
* :func:`read_trc` -- OpenSim / Vicon TRC marker files.
* :func:`read_mot` -- OpenSim storage (``.mot``) ground-reaction files with
  ``ground_force_v*``, ``ground_force_p*`` and ``ground_torque_*`` columns per
  plate (``1_ground_force_vx``...).

The axes of the file are kept (OpenSim files are Y-up); the vertical axis is
recorded in the returned series. Times are the file's own, sampled on a
regular grid whose agreement with the file's time column is checked.
Empty cells are gaps (NaN) and are never filled.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence
from os import PathLike
from pathlib import Path

import numpy as np

from .c3d import length_scale
from .errors import RecordingError
from .mapping import axis_index
from .series import ForceSeries, PointSeries, require_upward

__all__ = ["read_joint_centre_csv", "read_mot", "read_trc"]

OPENSIM_VERTICAL_AXIS = 1

# A time column is accepted as regular when every time is within this fraction
# of a period of t0 + k / rate: files round times to 3-4 decimals (0.017 for
# 1/60 s), an error well under a quarter period.
_TIME_TOLERANCE = 0.25


def _number(text: str, path: Path, series: str, row: int) -> float:
    text = text.strip()
    if text == "" or text.lower() == "nan":
        return float("nan")
    try:
        return float(text)
    except ValueError:
        raise RecordingError(path, series, row, f"has the non-numeric value {text!r}") from None


def _snap_rate(rate: float) -> float:
    # An estimated rate within 0.1 % of a whole number of Hz is that number:
    # the estimate only suffers from the rounding of the written times.
    nearest = round(rate)
    return float(nearest) if nearest > 0 and abs(rate - nearest) < 1e-3 * rate else rate


def _regular_time(
    file_time: np.ndarray, rate_hz: float | None, path: Path, series: str = "time"
) -> tuple[np.ndarray, float]:
    """Times ``t0 + k / rate`` checked against a file's time column."""
    n = file_time.size
    if n == 0:
        raise RecordingError(path, series, None, "has no samples")
    if np.isnan(file_time).any():
        raise RecordingError(path, series, int(np.flatnonzero(np.isnan(file_time))[0]), "is empty")
    if rate_hz is None:
        if n < 2 or file_time[-1] <= file_time[0]:
            raise RecordingError(path, series, None, "does not increase, so no sampling rate can be found")
        rate_hz = _snap_rate((n - 1) / (file_time[-1] - file_time[0]))
    grid = file_time[0] + np.arange(n) / rate_hz
    deviation = np.abs(file_time - grid)
    worst = int(np.argmax(deviation))
    if deviation[worst] > _TIME_TOLERANCE / rate_hz:
        raise RecordingError(
            path, series, worst,
            f"is {file_time[worst]:.6f} s where a regular {rate_hz:g} Hz sampling gives {grid[worst]:.6f} s",
        )
    return grid, float(rate_hz)


def _comment_options(lines: Sequence[str]) -> dict[str, str]:
    options = {}
    for line in lines:
        match = re.match(r"#\s*([A-Za-z_ ]+?)\s*[:=]\s*(.+?)\s*$", line)
        if match:
            options[match.group(1).strip().lower().replace(" ", "_")] = match.group(2)
    return options


def read_joint_centre_csv(
    path: str | PathLike[str],
    *,
    rate_hz: float | None = None,
    units: str | None = None,
    vertical_axis: str | int | None = None,
) -> PointSeries:
    """Read a CSV of joint centres.

    The file may start with ``#`` comment lines declaring ``units: mm`` (or
    cm, m), ``rate_hz: 200`` and ``vertical_axis: z``. The header row names a
    ``time_s`` column (optional when a rate is declared) and
    ``<name>_x, <name>_y, <name>_z`` for each joint centre. Other columns
    are ignored. Empty cells are gaps.

    Parameters
    ----------
    path
        The CSV file.
    rate_hz
        Sampling rate (Hz); needed when there is no ``time_s`` column, and
        checked against it otherwise.
    units
        Length units of the coordinates (``"mm"``, ``"cm"``, ``"m"``);
        overrides the header comment. One of the two must be given.
    vertical_axis
        Lab vertical axis; overrides the header comment.

    Returns
    -------
    PointSeries
        Positions in metres; times from ``time_s`` (s) or ``k / rate_hz``.
    """
    path = Path(path)
    lines = path.read_text(encoding="utf-8-sig").splitlines()
    comments = [line for line in lines if line.lstrip().startswith("#")]
    body = [line for line in lines if line.strip() and not line.lstrip().startswith("#")]
    options = _comment_options(comments)
    unit = units or options.get("units")
    if unit is None:
        raise RecordingError(path, "units", None, "are not declared (pass units= or add '# units: mm')")
    scale = length_scale(unit, path, "units")
    if rate_hz is None and "rate_hz" in options:
        rate_hz = _number(options["rate_hz"], path, "rate_hz", 0)
    axis_text = vertical_axis if vertical_axis is not None else options.get("vertical_axis")
    axis = None if axis_text is None else axis_index(axis_text, path=path)

    rows = list(csv.reader(body))
    if not rows:
        raise RecordingError(path, "header", None, "is missing: the file has no rows")
    header = [name.strip() for name in rows[0]]
    data_rows = rows[1:]
    columns = {name: i for i, name in enumerate(header)}
    names = []
    for name in header:
        match = re.fullmatch(r"(.+)_([xyz])", name)
        if match and match.group(1) not in names:
            names.append(match.group(1))
    if not names:
        raise RecordingError(path, "header", None, "has no <name>_x, <name>_y, <name>_z columns")

    def column(name: str) -> np.ndarray:
        index = columns[name]
        # Data rows are numbered from 0 (the first row after the header).
        return np.array(
            [_number(row[index] if index < len(row) else "", path, name, k) for k, row in enumerate(data_rows)]
        )

    points = {}
    for name in names:
        absent = [f"{name}_{a}" for a in "xyz" if f"{name}_{a}" not in columns]
        if absent:
            raise RecordingError(path, absent[0], None, f"is missing while other coordinates of {name!r} are present")
        points[name] = np.column_stack([column(f"{name}_{a}") for a in "xyz"]) * scale

    n = len(data_rows)
    if "time_s" in columns:
        time, rate = _regular_time(column("time_s"), rate_hz, path, "time_s")
    elif rate_hz is not None:
        time, rate = np.arange(n) / rate_hz, float(rate_hz)
    else:
        raise RecordingError(path, "time_s", None, "is missing and no rate is declared (pass rate_hz=)")
    return PointSeries(
        time_s=time,
        points=points,
        rate_hz=rate,
        source=path,
        units_note=f"CSV units {unit} -> m",
        vertical_axis=axis,
    )


def read_trc(path: str | PathLike[str]) -> PointSeries:
    """Read an OpenSim / Vicon TRC marker file.

    Parameters
    ----------
    path
        The TRC file: a ``PathFileType`` line, a line of keys and a line of
        values (``DataRate``, ``NumFrames``, ``NumMarkers``, ``Units``...),
        a line ``Frame# Time <marker> ...`` and a line ``X1 Y1 Z1 ...``, then
        tab-separated data. Empty cells are gaps.

    Returns
    -------
    PointSeries
        Marker positions (m) in the file's axes, ``vertical_axis = 1``
        (OpenSim's Y-up), times from the file's first time at ``DataRate``.
    """
    path = Path(path)
    lines = path.read_text(encoding="utf-8-sig").splitlines()
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise RecordingError(path, "header", None, "is not a TRC header (first line must be PathFileType)")
    keys = lines[1].split("\t")
    values = lines[2].split("\t")
    header = {k.strip(): v.strip() for k, v in zip(keys, values)}
    for required in ("DataRate", "NumMarkers", "Units"):
        if required not in header:
            raise RecordingError(path, required, None, "is missing from the TRC header")
    rate = _number(header["DataRate"], path, "DataRate", 0)
    if not rate > 0:
        raise RecordingError(path, "DataRate", None, f"is {header['DataRate']!r}; a positive rate is needed")
    scale = length_scale(header["Units"], path, "Units")
    n_markers = int(_number(header["NumMarkers"], path, "NumMarkers", 0))

    name_fields = lines[3].split("\t")
    if len(name_fields) < 2 or name_fields[0].strip() != "Frame#":
        raise RecordingError(path, "header", None, "has no 'Frame# Time <markers>' line")
    names = [field.strip() for field in name_fields[2:] if field.strip()]
    if len(names) != n_markers:
        raise RecordingError(path, "NumMarkers", None, f"is {n_markers} but the header names {len(names)} markers")
    if len(set(names)) != len(names):
        duplicate = next(name for name in names if names.count(name) > 1)
        raise RecordingError(path, duplicate, None, "is named twice in the TRC header")

    expected = 2 + 3 * n_markers
    data = []
    for line in lines[5:]:
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) < expected:
            # Writers drop trailing empty cells of a row whose last markers are missing.
            fields += [""] * (expected - len(fields))
        row = len(data)
        data.append([_number(field, path, "Time" if j == 1 else "Frame#" if j == 0 else names[(j - 2) // 3], row)
                     for j, field in enumerate(fields[:expected])])
    if not data:
        raise RecordingError(path, "data", None, "is empty: the TRC file has no frames")
    declared = header.get("NumFrames", "")
    if declared.isdigit() and int(declared) > len(data):
        raise RecordingError(path, "NumFrames", (len(data), int(declared) - 1),
                             f"declares {int(declared)} frames but the file stores {len(data)}",
                             context="the file is truncated")
    table = np.array(data)
    time, rate = _regular_time(table[:, 1], rate, path, "Time")
    points = {name: table[:, 2 + 3 * m : 5 + 3 * m] * scale for m, name in enumerate(names)}
    return PointSeries(
        time_s=time,
        points=points,
        rate_hz=rate,
        source=path,
        units_note=f"TRC Units {header['Units']} -> m",
        vertical_axis=OPENSIM_VERTICAL_AXIS,
    )


_FORCE_COLUMN = re.compile(r"^(?P<pre>.*?)ground_force_(?P<mid>.*?)v(?P<axis>[xyz])$")


def read_mot(path: str | PathLike[str], *, vertical_axis: str | int = "y") -> list[ForceSeries]:
    """Read ground reactions from an OpenSim storage (``.mot``) file.

    Each plate is a set of columns ``<pre>ground_force_<mid>v{x,y,z}`` (N),
    ``<pre>ground_force_<mid>p{x,y,z}`` (centre of pressure, m) and
    ``<pre>ground_torque_<mid>{x,y,z}`` (free moment at the centre of
    pressure, N m); OpenSim's usual prefixes are ``""``, ``"1_"``, ``"2_"``.

    The same columns in a CSV file (``.csv``: optional ``#`` comment lines, a header row
    with ``time`` or ``time_s``, comma-separated rows) are read alike.

    Parameters
    ----------
    path
        The MOT file (header up to ``endheader``, then a ``time`` column), or a CSV.
    vertical_axis
        Lab vertical axis; OpenSim's is Y.

    Returns
    -------
    list of ForceSeries
        One per plate, in column order: force on the subject (N), moment
        about the lab origin (N m, ``p x F + T``), centre of pressure (m).
    """
    path = Path(path)
    lines = path.read_text(encoding="utf-8-sig").splitlines()
    comma = path.suffix.lower() == ".csv"
    if comma:
        # The CSV form: optional '#' comment lines, a header row, comma-separated rows.
        body = [line for line in lines if line.strip() and not line.lstrip().startswith("#")]
        if not body:
            raise RecordingError(path, "header", None, "is missing: the file has no rows")
    else:
        try:
            end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
        except StopIteration:
            raise RecordingError(path, "header", None, "has no 'endheader' line") from None
        body = [line for line in lines[end + 1 :] if line.strip()]
        if not body:
            raise RecordingError(path, "header", None, "is followed by no column names")
        options = _comment_options([f"# {line}" for line in lines[:end]])
        declared = options.get("nrows", options.get("datarows"))
        if declared is not None and declared.strip().isdigit() and int(declared) > len(body) - 1:
            raise RecordingError(path, "nRows", (len(body) - 1, int(declared) - 1),
                                 f"declares {int(declared)} rows but the file stores {len(body) - 1}",
                                 context="the file is truncated")
    header = [name.strip() for name in (body[0].split(",") if comma else re.split(r"\t|\s+", body[0].strip()))]
    if "time_s" in header and "time" not in header:
        header[header.index("time_s")] = "time"
    if "time" not in header:
        raise RecordingError(path, "time", None, "column is missing")
    columns = {name: i for i, name in enumerate(header)}
    rows = []
    for k, line in enumerate(body[1:]):
        fields = line.split(",") if comma else line.split("\t") if "\t" in line else line.split()
        if len(fields) < len(header):
            raise RecordingError(path, header[len(fields)], k, f"is missing: the row has {len(fields)} of {len(header)} values")
        rows.append([_number(f, path, header[j], k) for j, f in enumerate(fields[: len(header)])])
    if not rows:
        raise RecordingError(path, "time", None, "has no samples")
    table = np.array(rows)
    time, rate = _regular_time(table[:, columns["time"]], None, path, "time")
    axis = axis_index(vertical_axis, path=path)

    plates: list[tuple[str, str]] = []
    for name in header:
        match = _FORCE_COLUMN.match(name)
        if match and (match["pre"], match["mid"]) not in plates:
            plates.append((match["pre"], match["mid"]))
    if not plates:
        raise RecordingError(path, "ground_force_vx", None, "is missing: the file has no ground-force columns")

    result = []
    for k, (pre, mid) in enumerate(plates):
        # A partial file (the vertical force alone, say) is read as it is: an absent column
        # is NaN throughout (a component not recorded, which F1 then leaves out), an absent
        # free moment zero; a gap inside a recorded column is refused where it is used.
        def block(names: list[str], absent_value: float = np.nan) -> np.ndarray:
            return np.column_stack([table[:, columns[name]] if name in columns else np.full(len(table), absent_value)
                                    for name in names])

        force = block([f"{pre}ground_force_{mid}v{a}" for a in "xyz"])
        cop = block([f"{pre}ground_force_{mid}p{a}" for a in "xyz"])
        torque = block([f"{pre}ground_torque_{mid}{a}" for a in "xyz"], 0.0)
        plate = ForceSeries(
            time_s=time,
            force_N=force,
            moment_Nm=np.cross(cop, force) + torque,
            cop_m=cop,
            rate_hz=rate,
            plate=k,
            source=path,
            vertical_axis=axis,
        )
        require_upward(plate)
        result.append(plate)
    return result

