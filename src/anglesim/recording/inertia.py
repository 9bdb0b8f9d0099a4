"""Segment inertia of the planar bowling model from Yeadon's (1990) 95 measurements.

The `yeadon` package (Dembia, Moore & Hubbard 2014) builds Yeadon's (1990) inertia model
of stadium solids and a semi-ellipsoid from 95 anthropometric measurements. This module
regroups its solids into the 14 rigid segments of the planar model (SPEC §1; names and
named points as in ``anglesim/data/models/fast_bowler.toml``) and gives each the planar
parameters of docs/model.md: mass, mass centre ``[along, across]`` from the proximal
joint centre in the segment frame, moment of inertia about the mass centre about the axis
perpendicular to the sagittal plane, length and named points. It also computes a
recording's whole-body mass centre with the same parameters (SPEC §3).

yeadon's frame and the standing posture
---------------------------------------
In yeadon's zero configuration the body stands with arms hanging and feet in line with
the shanks (Yeadon's foot is a stack of solids along the leg's axis, "pointed"). Its
global frame has x to the athlete's left, y backwards (knee flexion moves the ankle to
+y) and z up, origin at the mid-point between the hip joint centres. The sagittal plane
is y-z and the axis perpendicular to it is x, so the planar moment of inertia of a
segment is the xx element of its inertia tensor about its mass centre. That element is
unchanged by any rotation about x, so it holds for the foot's actual (flexed) posture
too. The model plane's coordinates of a yeadon point are ``(X, Y) = (-y, z)``
(forward, up).

Which solids make which planar segment
--------------------------------------
=====================  ==============================================================
trunk                  P, T and C: solids s0-s7, hip centre level to top of head
<side>_upper_arm       A1 / B1: a0-a1 (b0-b1), shoulder to elbow
<other>_forearm_hand   A2 (left, for a right-arm bowler): a2-a6, elbow to fingernails
<bowling>_forearm      B2's b2-b3: elbow to wrist (Lb4)
<bowling>_hand         B2's b4-b6: wrist to fingernails (Lb7)
<side>_thigh           J1 / K1: j0-j2 (k0-k2), hip to knee
<side>_shank           J2 / K2's j3-j4: knee to ankle (Lj5)
<side>_rearfoot        J2 / K2's j5-j7: ankle to ball (Lj8, the MTP level)
<side>_forefoot        J2 / K2's j8: ball to toe nails (Lj9)
=====================  ==============================================================

Yeadon's foot is thus split at the MTP along its stadium levels: the three solids from
the ankle level (Lj5) through the heel (Lj6) and arch (Lj7) levels to the ball (Lj8) are
the rearfoot, the one solid from the ball to the toe nails (Lj9) is the forefoot. The
heel contact point is not part of Yeadon's geometry (its stack has no point behind or
below the ankle), so the rearfoot's ``heel`` point must come from the recording.

The lengths and along-coordinates are those of yeadon's geometry (its joint centres at
the stadium levels); the mass centres lie on the segment axes (``across`` = 0) because
Yeadon's solids are symmetric about them.

Wobbling masses
---------------
See :data:`WOBBLING_MASS_FRACTIONS`.
"""

from __future__ import annotations

import contextlib
import copy
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from types import MappingProxyType

import numpy as np
import yeadon
from numpy.typing import ArrayLike

from anglesim.model.description import ModelDescription
from anglesim.model.segments import SegmentGroup, joint_centres, segment_groups
from anglesim.recording.errors import RecordingError
from anglesim.recording.plane import SIDES, Layout, add_mid_points, segment_ends

__all__ = [
    "WOBBLING_MASS_FRACTIONS",
    "WOBBLING_MASS_SOURCES",
    "PlanarSegment",
    "load_human",
    "planar_segment",
    "planar_segments",
    "planar_segments_from_human",
    "yeadon_joint_centres",
    "yeadon_to_plane",
    "segment_mass_centres",
    "whole_body_mass_centre",
    "model_mass_centre",
    "scaled_trunk_inertia",
]

#: Fraction of the segment's mass in its wobbling mass, by segment kind (applies to
#: left and right alike).
#:
#: The wobbling mass stands for the soft tissue that moves relative to the bone (Gruber,
#: Ruder, Denoth & Schneider 1998, J Biomech 31:439-444, who split the shank, thigh and
#: head-arms-trunk of their model into a rigid "bone" part and a wobbling "soft tissue"
#: part using the tissue composition of cadaver segments, Clarys & Marfell-Jones 1986).
#: The angle-driven models of Yeadon's group with wobbling masses in the trunk, thigh and
#: shank (Wilson, King & Yeadon 2006 J Biomech 39:1883-1890; Allen, King & Yeadon 2010,
#: 2012; Felton, Yeadon & King 2019) follow the same idea.
#:
#: NOT VERIFIED: the exact per-segment figures of those papers could not be checked
#: while this module was written. The values below are round figures, given to one
#: decimal on purpose, for "everything but bone": bone is roughly 10-20 % of the mass of
#: a thigh or shank (about 15 % and 20 %) and a smaller part of the head+trunk, whose
#: organs, however, are not all free to wobble. Treat them as defaults to be replaced by
#: the figures of the study being reproduced, and report the ones used.
WOBBLING_MASS_FRACTIONS: Mapping[str, float] = MappingProxyType({"trunk": 0.8, "thigh": 0.8, "shank": 0.8})

#: Where each fraction comes from, in words (kept beside the numbers for reports).
WOBBLING_MASS_SOURCES: Mapping[str, str] = MappingProxyType({
    kind: "soft-tissue (non-bone) fraction, rounded; Gruber et al. 1998 J Biomech 31:439 and "
          "Clarys & Marfell-Jones 1986 for the basis; exact published figure not verified"
    for kind in ("trunk", "thigh", "shank")
})


@dataclass(frozen=True)
class PlanarSegment:
    """One rigid segment of the planar model (docs/model.md, "Segments").

    Attributes
    ----------
    name : str
        Segment name (``trunk``, ``left_thigh``, ...).
    mass_kg : float
        Mass, kg.
    com_m : tuple of float
        Mass centre ``(along, across)`` in the segment frame, m: ``along`` from the
        proximal joint centre towards the distal one, ``across`` along the axis turned
        90 deg anticlockwise.
    inertia_kg_m2 : float
        Moment of inertia about the mass centre, about the axis perpendicular to the
        sagittal plane, kg m^2 (standing posture; invariant to sagittal rotations).
    length_m : float
        Proximal to distal joint centre, m (trunk: mid-hip to top of head).
    points : mapping of str to (float, float)
        Named points ``(along, across)`` in the segment frame, m.
    proximal, distal : str
        The joint-centre names (recording vocabulary, anglesim.recording.plane) at the
        segment frame's origin and on its x-axis.
    """

    name: str
    mass_kg: float
    com_m: tuple[float, float]
    inertia_kg_m2: float
    length_m: float
    points: Mapping[str, tuple[float, float]]
    proximal: str
    distal: str

    def as_description(self) -> dict[str, object]:
        """The fields of a ``[[segment]]`` table of a model file (docs/model.md)."""
        return {
            "name": self.name,
            "mass_kg": self.mass_kg,
            "com_m": list(self.com_m),
            "inertia_kg_m2": self.inertia_kg_m2,
            "length_m": self.length_m,
            "points": {k: list(v) for k, v in self.points.items()},
        }


def load_human(
    measurement_file: str | PathLike[str],
    *,
    symmetric: bool = True,
    density_set: str = "Dempster",
) -> yeadon.Human:
    """A ``yeadon.Human`` from a measurement file, without yeadon's side effects.

    Two things yeadon 2.0.1 does are contained here: when the file declares a total mass
    it rescales the *class-level* density table (so every later Human in the process
    would be scaled too), and it prints a line to stdout for every stadium it has to
    correct. The density table is restored after construction, and the prints are
    swallowed; yeadon's ``UserWarning`` for each corrected stadium is left to propagate.

    Parameters
    ----------
    measurement_file : path
        A yeadon measurement file (95 measurements, YAML-like ``key: value`` lines).
    symmetric : bool, optional
        Average the left and right limb measurements (yeadon's default, True). With
        False the limbs keep their own measurements; note that yeadon's own check of a
        declared total mass (rounded to 0.01 kg) can then fail by rounding (it does for
        the sample file male4.txt) and raise.
    density_set : {"Dempster", "Chandler", "Clauser"}, optional
        yeadon's segmental densities.

    Returns
    -------
    yeadon.Human
        In its zero (standing) configuration.
    """
    path = Path(measurement_file)
    if not path.is_file():
        raise RecordingError(path, "<measurements>", None, "is not a file: pass the athlete's Yeadon measurement file")
    saved = copy.deepcopy(yeadon.Human.segmental_densities)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            human = yeadon.Human(str(path), symmetric=symmetric, density_set=density_set)
    except Exception as exc:  # noqa: BLE001 - yeadon raises whatever its parser meets
        raise RecordingError(path, "<measurements>", None, f"cannot be read as Yeadon measurements "
                                                           f"({type(exc).__name__}: {exc})") from None
    finally:
        yeadon.Human.segmental_densities = saved
    return human


def yeadon_to_plane(point: ArrayLike) -> np.ndarray:
    """Model-plane coordinates ``(X, Y) = (-y, z)`` (m) of yeadon-frame points (..., 3)."""
    p = np.asarray(point, dtype=float)
    return np.stack([-p[..., 1], p[..., 2]], axis=-1)


#: The named points each planar segment keeps from its group (the model file's points).
_SEGMENT_POINTS = {"trunk": ("hip_mid", "shoulder_mid", "head_top"), "upper_arm": ("elbow",),
                   "forearm": ("wrist",), "hand": ("hand_end",), "forearm_hand": ("hand_end",),
                   "thigh": ("knee",), "shank": ("ankle",), "rearfoot": ("mtp",), "forefoot": ("toe",)}


def _groups(human: yeadon.Human, bowling_arm: str) -> dict[str, SegmentGroup]:
    """The planar model's groups, from the one regrouping both bodies use
    (:func:`anglesim.model.segments.segment_groups`), in the model file's order."""
    groups = segment_groups(human)
    return {name: groups[name] for name in segment_ends(bowling_arm)}


def yeadon_joint_centres(human: yeadon.Human, bowling_arm: str = "right") -> dict[str, np.ndarray]:
    """Joint centres of a yeadon.Human in its current configuration (yeadon frame, m).

    Returns the recording vocabulary of anglesim.recording.plane: ``<side>_hip, _knee,
    _ankle, _mtp, _toe, _shoulder, _elbow, _hand`` for both sides, the bowling arm's
    ``_wrist``, and ``head_top``; each a (3,) array. ``<side>_hand`` is the fingernail
    level (Yeadon's La7/Lb7), ``<side>_toe`` the toe-nail level (Lj9/Lk9).
    """
    p = joint_centres(human)  # positions only: valid in any configuration
    centres = {"head_top": p["head_top"]}
    for side in SIDES:
        for name in ("hip", "knee", "ankle", "mtp", "toe", "shoulder", "elbow"):
            centres[f"{side}_{name}"] = p[f"{side}_{name}"]
        if side == bowling_arm:
            centres[f"{side}_wrist"] = p[f"{side}_wrist"]
        centres[f"{side}_hand"] = p[f"{side}_hand_end"]
    return centres


def planar_segment(name: str, group: SegmentGroup, ends: tuple[str, str], point_names: Sequence[str],
                   frame_from: np.ndarray | None = None, frame_to: np.ndarray | None = None) -> PlanarSegment:
    """A Yeadon group (:mod:`anglesim.model.segments`) as a planar segment.

    Its frame runs from ``frame_from`` to ``frame_to`` (yeadon frame, m; default the group's
    own proximal and distal ends), x along that line, y across it in the plane; its mass
    centre and the points ``point_names`` are in that frame, its inertia about the mass
    centre and yeadon's x axis (perpendicular to the sagittal y-z plane), kg m^2.
    """
    proximal = yeadon_to_plane(group.proximal if frame_from is None else frame_from)
    distal = yeadon_to_plane(group.distal if frame_to is None else frame_to)
    axis = distal - proximal
    length = float(np.linalg.norm(axis))
    e = axis / length
    n = np.array([-e[1], e[0]])

    def frame(point3: np.ndarray) -> tuple[float, float]:
        d = yeadon_to_plane(point3) - proximal
        return (float(d @ e), float(d @ n))

    return PlanarSegment(
        name=name,
        mass_kg=group.mass_kg,
        com_m=frame(group.proximal + group.com_m),
        inertia_kg_m2=float(group.inertia_kg_m2[0, 0]),
        length_m=length,
        points=MappingProxyType({key: frame(group.points[key]) for key in point_names}),
        proximal=ends[0],
        distal=ends[1],
    )


def _planar(name: str, group: SegmentGroup, ends: tuple[str, str]) -> PlanarSegment:
    return planar_segment(name, group, ends, _SEGMENT_POINTS[name.removeprefix("left_").removeprefix("right_")])


def planar_segments_from_human(human: yeadon.Human, bowling_arm: str = "right") -> dict[str, PlanarSegment]:
    """The planar model's 14 segments from a yeadon.Human in its zero configuration.

    Raises
    ------
    ValueError
        If the human is not in yeadon's zero (standing) configuration, in which the
        segment frames are read.
    """
    bent = [k for k, v in human.CFG.items() if v != 0.0]
    if bent:
        raise ValueError(f"planar segments are read in yeadon's zero configuration; non-zero: {bent}")
    ends = segment_ends(bowling_arm)
    return {name: _planar(name, group, ends[name]) for name, group in _groups(human, bowling_arm).items()}


def planar_segments(
    measurement_file: str | PathLike[str],
    bowling_arm: str = "right",
    *,
    symmetric: bool = True,
    density_set: str = "Dempster",
) -> dict[str, PlanarSegment]:
    """The planar bowling model's 14 rigid segments from a Yeadon measurement file.

    Parameters
    ----------
    measurement_file : path
        yeadon measurement file (see :func:`load_human`).
    bowling_arm : {"right", "left"}, optional
        The arm split into forearm and hand; the other is one forearm+hand segment.
    symmetric, density_set
        Passed to :func:`load_human`.

    Returns
    -------
    dict of str to PlanarSegment
        ``trunk, left_upper_arm, right_upper_arm, left_forearm_hand, right_forearm,
        right_hand, left_thigh, right_thigh, left_shank, right_shank, left_rearfoot,
        left_forefoot, right_rearfoot, right_forefoot`` (right-arm bowler). Their masses
        sum to yeadon's total mass (the solids are partitioned, none left out).
    """
    return planar_segments_from_human(load_human(measurement_file, symmetric=symmetric, density_set=density_set),
                                      bowling_arm)


def segment_mass_centres(
    segments: Mapping[str, PlanarSegment],
    projected: Mapping[str, ArrayLike],
) -> dict[str, np.ndarray]:
    """Each segment's mass centre in the model plane from projected joint centres.

    The along-coordinate is applied as a fraction of the nominal length to the projected
    proximal -> distal vector, ``c = P + (along / L0) (D - P) + across * n``, with ``n``
    the unit normal of ``D - P`` turned anticlockwise. Projection is linear, so a point on
    the 3D segment axis at a given fraction projects to the same fraction of the projected
    axis whatever the segment's tilt out of the plane (and whatever the recorded length);
    the across-coordinate (zero for Yeadon's segments) is kept in metres.

    Parameters
    ----------
    segments : mapping of str to PlanarSegment
    projected : mapping of str to array_like, shape (n, 2) or (2,)
        Projected joint centres (m), names as in anglesim.recording.plane;
        ``hip_mid`` is added from the hips when absent.

    Returns
    -------
    dict of str to ndarray, shape (n, 2)
    """
    points = add_mid_points({k: np.atleast_2d(np.asarray(v, dtype=float)) for k, v in projected.items()})
    out: dict[str, np.ndarray] = {}
    for name, segment in segments.items():
        for joint in (segment.proximal, segment.distal):
            if joint not in points:
                raise KeyError(f"segment {name!r} needs the joint centre {joint!r}")
        p, d = points[segment.proximal], points[segment.distal]
        axis = d - p
        size = np.linalg.norm(axis, axis=1, keepdims=True)
        normal = np.divide(np.stack([-axis[:, 1], axis[:, 0]], axis=1), size,
                           out=np.zeros_like(axis), where=size > 0.0)
        along, across = segment.com_m
        out[name] = p + (along / segment.length_m) * axis + across * normal
    return out


def whole_body_mass_centre(
    segments: Mapping[str, PlanarSegment],
    projected: Mapping[str, ArrayLike],
) -> np.ndarray:
    """The athlete's mass centre in the model plane, frame by frame.

    The mass-weighted mean of :func:`segment_mass_centres` over all given segments (with
    their wobbling masses at rest, as docs/model.md defines the pair). The ball is not
    part of the athlete.

    Returns
    -------
    ndarray, shape (n, 2)
        ``(X, Y)``, m.
    """
    centres = segment_mass_centres(segments, projected)
    total = sum(segment.mass_kg for segment in segments.values())
    return sum(segments[name].mass_kg * centre for name, centre in centres.items()) / total


def model_mass_centre(model: ModelDescription, layout: Layout, points: Mapping[str, ArrayLike]) -> np.ndarray:
    """The athlete's mass centre from a model description's segments and landmarks, frame by frame.

    Each segment's mass centre is ``P + (along / L0) (D - P)`` between its proximal and
    distal landmarks (``layout``), plus, in the plane only, ``across`` along the axis's
    anticlockwise normal; in 3D the across offset, which has no direction off the plane,
    is left out (it is zero for Yeadon's segments). Works alike on 3D lab points (n, 3),
    for the plane of movement, and on projected points (n, 2).

    Returns
    -------
    ndarray, shape (n, 3) or (n, 2)
        m; the segments' mass-weighted mean (wobbling masses at rest, the implement excluded).
    """
    full = add_mid_points({k: np.atleast_2d(np.asarray(v, dtype=float)) for k, v in points.items()})

    def landmark(name: str) -> np.ndarray:
        if name in full:
            return full[name]
        base = name.removesuffix("_mid")
        if name.endswith("_mid") and f"left_{base}" in full and f"right_{base}" in full:
            return 0.5 * (full[f"left_{base}"] + full[f"right_{base}"])
        raise KeyError(f"the mass centre needs the landmark {name!r}")

    total = 0.0
    weighted = None
    for name, segment in model.segments.items():
        proximal, distal = layout.segments[name]
        p, d = landmark(proximal), landmark(distal)
        axis = d - p
        along, across = segment.com_m
        centre = p + (along / segment.length_m) * axis
        if axis.shape[1] == 2 and across:
            size = np.linalg.norm(axis, axis=1, keepdims=True)
            normal = np.divide(np.stack([-axis[:, 1], axis[:, 0]], axis=1), size,
                               out=np.zeros_like(axis), where=size > 0.0)
            centre = centre + across * normal
        weighted = segment.mass_kg * centre if weighted is None else weighted + segment.mass_kg * centre
        total += segment.mass_kg
    return weighted / total


def scaled_trunk_inertia(I0: ArrayLike, L0: float, L: ArrayLike) -> np.ndarray:
    """Moment of inertia of a driven-length segment: ``I = I0 (L / L0)**2``.

    The radius of gyration is taken proportional to the length (docs/model.md, "Driven
    length"; Hiley et al. 2007 adjusted inertia to a driven geometry the same way).

    Parameters
    ----------
    I0 : float or array_like
        Nominal moment of inertia about the mass centre, kg m^2.
    L0 : float
        Nominal length, m (> 0).
    L : float or array_like
        Current length(s), m.

    Returns
    -------
    ndarray
        kg m^2, broadcast over ``I0`` and ``L``.
    """
    if not L0 > 0.0:
        raise ValueError(f"the nominal length must be positive, got {L0}")
    return np.asarray(I0, dtype=float) * (np.asarray(L, dtype=float) / L0) ** 2
