"""A body from mass and height: the bundled Yeadon measurement set, scaled (an approximation).

A lab rarely has an athlete's 95 Yeadon (1990) measurements; it has the body mass and the
stature. :func:`scaled_measurements` then scales the bundled athlete's set (yeadon's
sample ``male3.txt`` already scaled to 85.0 kg and 1.94 m, ``data/athletes``):

* every length (keys ending in ``L``) by the stature ratio ``r = height / 1.94``;
* every perimeter, width and depth (keys ending in ``p``, ``w``, ``d``) by
  ``s = sqrt(mass / (85.0 r))``.

Each Yeadon solid's volume is its height times a cross-section quadratic in its
perimeter and width, so at yeadon's densities the mass scales exactly as ``85 r s^2``:
the scaled body has the mass asked for (tests/recording/test_body.py checks it through
yeadon) and the stature asked for (by the same stature rule as the bundled set). Its
proportions, however, are the bundled athlete's, not the athlete's own: segment masses,
lengths and moments of inertia are **an approximation**, and every output that uses it
says so (``APPROXIMATION``, in the trial's metadata ``body`` and the model's
``segment_parameters``). Give ``--measurements`` where the measurements exist.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

from anglesim.files import atomic_write_text
from anglesim.recording.errors import RecordingError

__all__ = ["APPROXIMATION", "BUNDLED_HEIGHT_M", "BUNDLED_MASS_KG", "Body", "body_for", "body_options",
           "scaled_measurements"]

#: The bundled athlete's mass (kg) and stature (m): the header of bowler_measurements.txt.
BUNDLED_MASS_KG = 85.0
BUNDLED_HEIGHT_M = 1.94

#: The words every output carries when the body is scaled rather than measured.
APPROXIMATION = ("approximation: the bundled athlete's Yeadon measurements scaled to this mass and height "
                 "(lengths by the height ratio, girths so that the mass matches); the segment masses, lengths "
                 "and inertias keep the bundled athlete's proportions, not this athlete's")

#: The range of plausible adult athletes: outside it the scaling is refused.
MASS_RANGE_KG = (30.0, 200.0)
HEIGHT_RANGE_M = (1.0, 2.5)


@dataclass(frozen=True)
class Body:
    """Where the athlete's segments come from.

    Attributes
    ----------
    measurement_file : Path
        The Yeadon measurement file used (the athlete's, the bundled one, or the scaled one).
    source : str
        ``"measured"`` (a file given), ``"bundled"`` or ``"scaled"``.
    mass_kg, height_m : float or None
        The mass and height asked for (scaled bodies).
    note : str
        In words, for every output: for a scaled body it starts with ``approximation:``.
    """

    measurement_file: Path
    source: str
    mass_kg: float | None = None
    height_m: float | None = None
    note: str = ""

    @property
    def approximate(self) -> bool:
        """True when the segments are scaled, not measured."""
        return self.source == "scaled"

    def report(self) -> dict[str, object]:
        """For reports (JSON-ready)."""
        return {"source": self.source, "measurement_file": str(self.measurement_file), "mass_kg": self.mass_kg,
                "height_m": self.height_m, "approximate": self.approximate, "note": self.note}


def _bundled_file() -> Path:
    from importlib import resources

    return Path(str(resources.files("anglesim").joinpath("data", "athletes", "bowler_measurements.txt")))


def _check_range(value: float, limits: tuple[float, float], series: str, unit: str) -> None:
    if not (math.isfinite(value) and limits[0] <= value <= limits[1]):
        raise RecordingError(None, series, None, f"is {value:g} {unit}, outside {limits[0]:g}-{limits[1]:g} {unit}",
                             context="give the athlete's mass in kg and height in m")


def scaled_measurements(mass_kg: float, height_m: float) -> tuple[str, float, float]:
    """The bundled measurement set scaled to a mass and a height (module docstring).

    Returns
    -------
    (str, float, float)
        The measurement file's text (yeadon format, licence notice and scaling in its
        header), the length factor ``r`` and the girth factor ``s``.
    """
    _check_range(mass_kg, MASS_RANGE_KG, "mass_kg", "kg")
    _check_range(height_m, HEIGHT_RANGE_M, "height_m", "m")
    r = height_m / BUNDLED_HEIGHT_M
    s = math.sqrt(mass_kg / (BUNDLED_MASS_KG * r))
    header: list[str] = [f"# Scaled by anglesim.recording.body to {mass_kg:g} kg and {height_m:g} m from the bundled",
                         f"# athlete ({BUNDLED_MASS_KG:g} kg, {BUNDLED_HEIGHT_M:g} m): lengths x {r:.6f}, "
                         f"perimeters/widths/depths x {s:.6f}.",
                         f"# {APPROXIMATION}.", "#"]
    body: list[str] = []
    for line in _bundled_file().read_text(encoding="utf-8").splitlines():
        key, sep, value = line.partition(":")
        key = key.strip()
        if line.startswith("#"):
            header.append(line)
        elif sep and re.fullmatch(r"L[a-z]+\d+[Lpwd]", key):
            factor = r if key.endswith("L") else s
            body.append(f"{key}: {float(value) * factor:.6f}")
        elif line.strip():
            body.append(line)
    return "\n".join(header + [""] + body) + "\n", r, s


def body_for(measurement_file: str | Path | None = None, mass_kg: float | None = None,
             height_m: float | None = None, *, folder: str | Path | None = None) -> Body:
    """The athlete's body: measured (a file), scaled (mass and height) or the bundled athlete.

    Parameters
    ----------
    measurement_file : path, optional
        The athlete's Yeadon measurement file; refused together with mass and height.
    mass_kg, height_m : float, optional
        Both, to scale the bundled set (:func:`scaled_measurements`).
    folder : path, optional
        Where the scaled file is written (default: a folder ``anglesim-bodies`` in the
        system's temporary directory; the name holds the mass and height, so it is reused).

    Raises
    ------
    RecordingError
        Only one of mass and height, both with a measurement file, or values out of range.
    FileNotFoundError
        The measurement file is absent.
    """
    if (mass_kg is None) != (height_m is None):
        given = "mass" if mass_kg is not None else "height"
        raise RecordingError(None, "mass_kg and height_m", None, f"are needed together: only the {given} is given",
                             context="a body is scaled from both")
    if measurement_file is not None:
        if mass_kg is not None:
            raise RecordingError(measurement_file, "measurements", None,
                                 "are given together with a mass and height: give one or the other")
        path = Path(measurement_file)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such measurement file; pass the athlete's Yeadon measurement file")
        return Body(path, "measured", note=f"Yeadon measurements of the athlete ({path.name})")
    if mass_kg is None:
        path = _bundled_file()
        return Body(path, "bundled", BUNDLED_MASS_KG, BUNDLED_HEIGHT_M,
                    note=f"the bundled athlete ({BUNDLED_MASS_KG:g} kg, {BUNDLED_HEIGHT_M:g} m)")
    text, _, _ = scaled_measurements(float(mass_kg), float(height_m))
    where = Path(folder) if folder is not None else Path(tempfile.gettempdir()) / "anglesim-bodies"
    where.mkdir(parents=True, exist_ok=True)
    path = where / f"scaled_{float(mass_kg):.3f}kg_{float(height_m):.4f}m.txt"
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        atomic_write_text(path, text)
    return Body(path, "scaled", float(mass_kg), float(height_m),
                note=f"{APPROXIMATION} ({float(mass_kg):g} kg, {float(height_m):g} m)")


def _is_bundled(mass_kg: float, height_m: float) -> bool:
    # The bundled athlete as a file states him (PROCESSING in float32): the bundled body itself.
    return abs(mass_kg - BUNDLED_MASS_KG) < 1e-3 * BUNDLED_MASS_KG and abs(height_m - BUNDLED_HEIGHT_M) < 1e-3


def body_options(measurements: str | None, mass_kg: float | None, height_m: float | None, model: str | None,
                 file_mass_kg: float | None, file_height_m: float | None, source: str | Path | None
                 ) -> tuple[float | None, float | None, str]:
    """The mass and height that scale the body, and where they came from (for the body's note).

    Given ones (``--mass-kg``, ``--height-m``) win; without them, a measurement file or a
    model description, the recording's own (C3D ``PROCESSING:Bodymass`` and ``Height``)
    scale the bundled body, unless they are the bundled athlete's (his own body then).

    Returns
    -------
    (float or None, float or None, str)
        Mass (kg), height (m), and ``"given"``, ``"PROCESSING of <file>"`` or ``""``.
    """
    if mass_kg is not None or height_m is not None:
        return mass_kg, height_m, "given"
    if measurements is not None or model is not None or file_mass_kg is None or file_height_m is None:
        return None, None, ""
    if _is_bundled(float(file_mass_kg), float(file_height_m)):
        return None, None, ""
    name = Path(source).name if source is not None else "the recording"
    return float(file_mass_kg), float(file_height_m), f"PROCESSING of {name}"
