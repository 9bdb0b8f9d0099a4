"""Writers of the file formats other labs use, for tests: TRC, MOT, CSV, events, C3D variants.

Every number is written with ``repr`` (17 significant digits), so a file read back holds
exactly what was written.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import ezc3d
import numpy as np

from anglesim.recording.c3d import read_c3d
from anglesim.recording.mapping import default_mapping
from anglesim.recording.series import ForceSeries, Recording
from anglesim.recording.trial import trial_path


def reference_recording(number: int = 1) -> Recording:
    """A bundled reference trial read with the default mapping (landmark names)."""
    return read_c3d(trial_path(f"reference:{number}"), default_mapping())


def write_trc(path: Path, times: np.ndarray, points: Mapping[str, np.ndarray], *, rate_hz: float,
              units: str = "m", scale: float = 1.0, num_frames: int | None = None) -> Path:
    """A TRC file of ``points`` (m, multiplied by ``scale`` as written) under their own names."""
    names = list(points)
    n = times.size
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate_hz!r}\t{rate_hz!r}\t{num_frames or n}\t{len(names)}\t{units}\t{rate_hz!r}\t1\t{num_frames or n}",
             "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
             "\t\t" + "\t".join(f"{a}{i + 1}" for i in range(len(names)) for a in "XYZ")]
    for k in range(n):
        cells = [str(k + 1), repr(float(times[k]))]
        for name in names:
            cells += ["" if not np.isfinite(v) else repr(float(v) * scale) for v in points[name][k]]
        lines.append("\t".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def _force_columns(plates: Sequence[ForceSeries]) -> tuple[list[str], list[np.ndarray]]:
    header, columns = [], []
    for k, plate in enumerate(plates):
        pre = "" if k == 0 else f"{k}_"
        cop = np.where(np.isfinite(plate.cop_m), plate.cop_m, 0.0)
        # The free moment at the centre of pressure, so that p x F + T is the plate's moment.
        torque = plate.moment_Nm - np.cross(cop, plate.force_N)
        for label, values in (("ground_force_v", plate.force_N), ("ground_force_p", cop)):
            for j, a in enumerate("xyz"):
                header.append(f"{pre}{label}{a}")
                columns.append(values[:, j])
        for j, a in enumerate("xyz"):
            header.append(f"{pre}ground_torque_{a}")
            columns.append(torque[:, j])
    return header, columns


def write_mot(path: Path, plates: Sequence[ForceSeries], *, rows: int | None = None) -> Path:
    """An OpenSim .mot (tab-separated) or, for a ``.csv`` path, the CSV form, of the plates."""
    header, columns = _force_columns(plates)
    times = plates[0].time_s
    n = times.size
    body = [[repr(float(times[k]))] + [repr(float(c[k])) for c in columns] for k in range(n)]
    if path.suffix == ".csv":
        lines = [",".join(["time_s"] + header)] + [",".join(r) for r in body]
    else:
        lines = [path.name, "version=1", f"nRows={rows or n}", f"nColumns={len(header) + 1}", "inDegrees=yes",
                 "endheader", "\t".join(["time"] + header)] + ["\t".join(r) for r in body]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_csv(path: Path, times: np.ndarray, points: Mapping[str, np.ndarray], *, vertical_axis: str = "z") -> Path:
    """A joint-centre CSV (``time_s``, ``<name>_x, _y, _z``), metres."""
    names = list(points)
    lines = ["# units: m", f"# vertical_axis: {vertical_axis}",
             ",".join(["time_s"] + [f"{n}_{a}" for n in names for a in "xyz"])]
    for k in range(times.size):
        cells = [repr(float(times[k]))] + ["" if not np.isfinite(v) else repr(float(v))
                                           for n in names for v in points[n][k]]
        lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_events(path: Path, events: Mapping[str, float]) -> Path:
    """An events CSV (``event,time_s``)."""
    path.write_text("event,time_s\n" + "".join(f"{k},{v!r}\n" for k, v in events.items()))
    return path


def rewrite_c3d(source: Path, out: Path, change: Callable[[dict[str, int], np.ndarray], None]) -> Path:
    """A copy of a C3D file with its points changed in place by ``change(labels, data)``.

    ``labels`` maps each POINT label to its index; ``data`` is ezc3d's (4, labels, frames)
    array in the file's units.
    """
    c3d = ezc3d.c3d(str(source))
    labels = {label: i for i, label in enumerate(c3d["parameters"]["POINT"]["LABELS"]["value"])}
    data = np.array(c3d["data"]["points"])
    change(labels, data)
    c3d["data"]["points"] = data
    c3d.write(str(out))
    return out
