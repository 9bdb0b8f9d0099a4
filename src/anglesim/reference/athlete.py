"""The reference athlete: a scaled Yeadon (1990) measurement set and its segments.

The study's bowler (Felton, Yeadon & King 2019) was 85.0 kg and 1.94 m tall.
``male3.txt`` of the yeadon package's sample measurements (80.1 kg, about 1.80 m,
the closest build) is scaled to that athlete:

* every length (keys ending in ``L``) by the stature ratio ``r = 1.94 / H0``;
* every perimeter, width and depth (keys ending in ``p``, ``w``, ``d``) by one
  factor ``s`` chosen so that the mass is 85.0 kg. Each Yeadon solid has a volume
  proportional to its height times its cross-section area, and a stadium's area is
  quadratic in its perimeter and width, so at the default densities the mass scales
  exactly as ``m0 * r * s**2`` and ``s = sqrt(85 / (m0 r))``.

The stature ``H0`` of a Yeadon set is not one of the 95 measurements; it is taken as
hip-to-vertex (``Ls5L + Ls8L``) plus hip-to-ankle (mean of ``Lj5L``, ``Lk5L``) plus
an ankle height of 0.039 H (Winter 2009, Table 4.1).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from anglesim.model.segments import SegmentGroup, segment_groups

#: Target athlete (the study's bowler).
TARGET_MASS_KG = 85.0
TARGET_HEIGHT_M = 1.94
#: Ankle height as a fraction of stature (Winter 2009).
ANKLE_HEIGHT_FRACTION = 0.039

_LICENCE_HEADER = """\
# Derived by anglesim.reference.athlete from yeadon's sample measurement file
# male3.txt (yeadon 2.0.1, misc/samplemeasurements), scaled to 85.0 kg and 1.94 m:
# lengths x {r:.6f} (stature ratio), perimeters/widths/depths x {s:.6f} (mass).
#
# Original measurements: Copyright (c) 2011-2026, yeadon Authors. All rights reserved.
# Redistribution and use in source and binary forms, with or without modification,
# are permitted provided that the following conditions are met:
# * Redistributions of source code must retain the above copyright notice, this list
#   of conditions and the following disclaimer.
# * Redistributions in binary form must reproduce the above copyright notice, this
#   list of conditions and the following disclaimer in the documentation and/or other
#   materials provided with the distribution.
# * Neither the name of this project nor the names of its contributors may be used to
#   endorse or promote products derived from this software without specific prior
#   written permission.
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS" AND ANY
# EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED WARRANTIES
# OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE DISCLAIMED. IN NO EVENT
# SHALL CHRISTOPHER LEE DEMBIA BE LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL,
# EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT,
# STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT
# OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
#
"""


def bundled_measurements_path() -> Path:
    """Path of the bundled scaled measurement file ``bowler_measurements.txt``."""
    return Path(str(resources.files("anglesim.data") / "athletes" / "bowler_measurements.txt"))


def read_measurements(path: str | Path) -> tuple[dict[str, float], float, str | None]:
    """Read a yeadon measurement file.

    Returns
    -------
    meas : dict
        Measurement name to value, in the file's units.
    conversion : float
        The file's ``measurementconversionfactor`` (to metres).
    totalmass : str or None
        The ``totalmass`` entry as written, if any.
    """
    meas: dict[str, float] = {}
    conversion = 1.0
    totalmass = None
    for line in Path(path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or ":" not in line:
            continue
        key, value = (x.strip() for x in line.split(":", 1))
        if key == "measurementconversionfactor":
            conversion = float(value)
        elif key == "totalmass":
            totalmass = value
        else:
            meas[key] = float(value)
    return meas, conversion, totalmass


def stature_m(meas: dict[str, float], conversion: float) -> float:
    """Stature (m) of a Yeadon measurement set (see the module docstring)."""
    hip_to_vertex = meas["Ls5L"] + meas["Ls8L"]
    hip_to_ankle = 0.5 * (meas["Lj5L"] + meas["Lk5L"])
    return (hip_to_vertex + hip_to_ankle) * conversion / (1.0 - ANKLE_HEIGHT_FRACTION)


def _yeadon_mass(meas: dict[str, float], conversion: float) -> float:
    import yeadon

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # yeadon applies no conversion factor to a dict: give it metres.
        human = yeadon.Human({k: v * conversion for k, v in meas.items()})
    return float(human.mass)


def scale_measurements(
    meas: dict[str, float], conversion: float, mass_kg: float = TARGET_MASS_KG,
    height_m: float = TARGET_HEIGHT_M,
) -> tuple[dict[str, float], float, float]:
    """Scale a measurement set to a stature and a mass.

    Returns
    -------
    scaled : dict
        Scaled measurements (file units).
    r, s : float
        Length factor and cross-section (perimeter, width, depth) factor.
    """
    r = height_m / stature_m(meas, conversion)
    lengths = {k: v * r if k.endswith("L") else v for k, v in meas.items()}
    m_r = _yeadon_mass(lengths, conversion)
    s = float(np.sqrt(mass_kg / m_r))
    scaled = {k: (v * s if re.search(r"[pwd]$", k) else v) for k, v in lengths.items()}
    return scaled, r, s


def write_scaled_file(source: str | Path, out: str | Path) -> tuple[float, float]:
    """Write the scaled measurement file (yeadon format, licence notice kept).

    Returns the factors ``(r, s)``.
    """
    meas, conversion, _ = read_measurements(source)
    scaled, r, s = scale_measurements(meas, conversion)
    lines = [_LICENCE_HEADER.format(r=r, s=s), f"measurementconversionfactor: {conversion}",
             "totalmass: -1"]
    lines += [f"{k}: {v:.4f}" for k, v in scaled.items()]
    Path(out).write_text("\n".join(lines) + "\n")
    return r, s


@dataclass(frozen=True)
class Body:
    """Mass properties of one 3D segment (SI), from :func:`anglesim.model.segments.segment_groups`.

    ``com_along`` is the distance (m) of the mass centre from the proximal joint
    along the segment's long axis; ``inertia`` the principal moments (kg m^2) about
    the mass centre as ``(I_x, I_y, I_z)`` in yeadon's axes (x lateral to the left, y
    backwards, z up: for a limb hanging in the zero pose, z is the long axis);
    ``length`` proximal to distal (m).
    """

    mass: float
    com_along: float
    inertia: tuple[float, float, float]
    length: float


#: Off-diagonal inertia (relative to the largest moment) above which a group is not
#: principal in yeadon's axes (Yeadon's solids are symmetric about their stack's axis,
#: so each group's tensor is diagonal to rounding).
_PRINCIPAL_TOLERANCE = 1e-9


def body_from_group(group: SegmentGroup) -> Body:
    """A MuJoCo segment's mass properties from the shared regrouping of yeadon's solids.

    Raises
    ------
    ValueError
        If the group's mass centre is off its proximal -> distal axis or its inertia
        tensor is not diagonal in yeadon's axes (the MJCF places both on the axis).
    """
    tensor = group.inertia_kg_m2
    off = tensor - np.diag(np.diag(tensor))
    if np.abs(off).max() > _PRINCIPAL_TOLERANCE * np.abs(tensor).max():
        raise ValueError(f"{group.name}: the inertia tensor is not diagonal in yeadon's axes")
    axis = (group.distal - group.proximal) / group.length_m
    if np.linalg.norm(group.com_m - group.com_along_m * axis) > 1e-9:
        raise ValueError(f"{group.name}: the mass centre is off the segment's axis")
    return Body(group.mass_kg, group.com_along_m, tuple(float(v) for v in np.diag(tensor)), group.length_m)


@dataclass(frozen=True)
class Athlete:
    """Segment parameters of the reference athlete (SI)."""

    mass: float
    height: float
    bodies: dict[str, Body]
    hip_half_width: float
    shoulder_half_width: float
    shoulder_height: float
    head_top_height: float
    ankle_height: float
    hand_length: float
    foot_length: float
    meas: dict[str, float]


def load_athlete(path: str | Path | None = None) -> Athlete:
    """Segment parameters from a yeadon measurement file (default: the bundled one).

    Left and right limbs are averaged (yeadon's symmetric default, as the recording's
    model). The pelvis is Yeadon's P (hip centres
    to lowest rib), the thorax Yeadon's T + C (lowest rib to vertex, head included).
    The forearm is solids a2-a3, the hand a4-a6; the rearfoot is j5-j7 (ankle to
    ball of the foot, i.e. MTP), the forefoot j8 (MTP to toe).
    """
    import yeadon

    path = bundled_measurements_path() if path is None else Path(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = yeadon.Human(str(path))
    meas, conv, _ = read_measurements(path)
    groups = segment_groups(h)
    bodies: dict[str, Body] = {"pelvis": body_from_group(groups["pelvis"]),
                               "thorax": body_from_group(groups["thorax_head"])}
    for side, name in (("l", "left"), ("r", "right")):
        for mine, shared in (("upperarm", "upper_arm"), ("forearm", "forearm"), ("hand", "hand"),
                             ("thigh", "thigh"), ("shank", "shank"), ("rearfoot", "rearfoot"),
                             ("forefoot", "forefoot")):
            bodies[f"{mine}_{side}"] = body_from_group(groups[f"{name}_{shared}"])
    torso = groups["trunk"].points
    height = stature_m(meas, conv)
    return Athlete(
        mass=float(h.mass), height=height, bodies=bodies,
        hip_half_width=float(h.J1.pos[0, 0]), shoulder_half_width=float(h.A1.pos[0, 0]),
        shoulder_height=float(torso["shoulder_mid"][2] - torso["hip_mid"][2]),
        head_top_height=float(torso["head_top"][2] - torso["hip_mid"][2]),
        ankle_height=ANKLE_HEIGHT_FRACTION * height,
        hand_length=float(meas["Lb7L"] * conv),
        foot_length=float(meas["Lj9L"] * conv),
        meas={k: v * conv for k, v in meas.items()},
    )


#: The recording's landmark model of the athlete: each planar segment's C3D markers at its
#: proximal and distal ends (a tuple is their mid-point) and its group in
#: :func:`anglesim.model.segments.segment_groups`; the paper's one-piece trunk, or
#: (``two_segment_trunk``) the pelvis and thorax + head split at the spine landmark.
_LIMB_LANDMARKS = (
    ("left_upper_arm", "LSJC", "LEJC"), ("right_upper_arm", "RSJC", "REJC"),
    ("left_forearm_hand", "LEJC", "LHND"), ("right_forearm", "REJC", "RWJC"), ("right_hand", "RWJC", "RHND"),
    ("left_thigh", "LHJC", "LKJC"), ("right_thigh", "RHJC", "RKJC"),
    ("left_shank", "LKJC", "LAJC"), ("right_shank", "RKJC", "RAJC"),
    ("left_rearfoot", "LAJC", "LMTP"), ("right_rearfoot", "RAJC", "RMTP"),
    ("left_forefoot", "LMTP", "LTOE"), ("right_forefoot", "RMTP", "RTOE"),
)
_HIP_MID = ("LHJC", "RHJC")


@dataclass(frozen=True)
class LandmarkSegment:
    """One segment of the landmark model: mass (kg) and mass centre as a fraction of the
    way from its proximal to its distal landmark (-)."""

    name: str
    proximal: tuple[str, ...]
    distal: tuple[str, ...]
    mass: float
    fraction: float


def landmark_model(two_segment_trunk: bool = False, path: str | Path | None = None,
                   lumbar_marker: str = "LJC") -> list[LandmarkSegment]:
    """The recording's landmark model of the athlete (right-arm bowler), from the same
    regrouping of yeadon's solids as the MuJoCo bodies, so that with the lumbar joint
    straight and the wobbling masses at rest its mass centre is the athlete's."""
    import yeadon

    path = bundled_measurements_path() if path is None else Path(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        groups = segment_groups(yeadon.Human(str(path)))
    trunk = ([("pelvis", _HIP_MID, (lumbar_marker,)), ("thorax_head", (lumbar_marker,), ("HEADTOP",))]
             if two_segment_trunk else [("trunk", _HIP_MID, ("HEADTOP",))])
    limbs = [(name, (p,), (d,)) for name, p, d in _LIMB_LANDMARKS]
    return [LandmarkSegment(name, p, d, groups[name].mass_kg, groups[name].com_along_m / groups[name].length_m)
            for name, p, d in trunk + limbs]


def landmark_mass_centre(markers: dict[str, np.ndarray], segments: list[LandmarkSegment]) -> np.ndarray:
    """Mass centre (n, 3) of a landmark model from marker trajectories (n, 3) (m)."""
    def at(names: tuple[str, ...]) -> np.ndarray:
        return sum(markers[n] for n in names) / len(names)

    total = sum(s.mass for s in segments)
    return sum(s.mass * (at(s.proximal) + s.fraction * (at(s.distal) - at(s.proximal))) for s in segments) / total
