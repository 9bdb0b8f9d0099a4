"""Yeadon's (1990) solids regrouped into the bowler's segments: one regrouping for every body.

The `yeadon` package builds Yeadon's inertia model (stadium solids and a semi-ellipsoid
from 95 measurements). Both the recording's planar model
(:mod:`anglesim.recording.inertia`) and the 3D reference bowler in MuJoCo
(:mod:`anglesim.reference.athlete`) take their segments' mass, mass centre and inertia
from here, so that the virtual athlete and the model that analyses its recordings are
one body.

Every quantity is read from yeadon's *global* values of each solid (``center_of_mass``
and ``inertia``, in the zero configuration), not from the solid's own frame: a limb
solid's local frame is measured from its bottom (its ``pos`` is its distal end, the
stack runs downwards), a torso solid's from its top-going base, and summing heights
along the stack from the wrong end misplaces a limb's mass centre by centimetres.

Frames
------
yeadon's global frame, zero (standing) configuration: x to the athlete's left, y
backwards, z up, origin at the mid-point of the hip joint centres; arms hang, and the
foot is a stack along the shank's axis ("pointed"). A group's **segment frame** has
its origin at the group's proximal joint centre and its axes parallel to yeadon's
global ones. A limb therefore runs along -z of its frame from the proximal joint, the
trunk groups along +z.

Groups (solids), proximal -> distal
-----------------------------------
=====================  ==================================================================
pelvis                 P: s0-s1, hip-centre level to the lowest front rib (the lumbar joint)
thorax_head            T and C: s2-s7, the lowest front rib to the top of the head
trunk                  P, T and C (the planar model's one-piece trunk), mid-hip to head top
<side>_upper_arm       A1 / B1: shoulder to elbow
<side>_forearm         A2 / B2's first two solids: elbow to wrist
<side>_hand            A2 / B2's last three: wrist to fingernails
<side>_forearm_hand    A2 / B2: elbow to fingernails
<side>_thigh           J1 / K1: hip to knee
<side>_shank           J2 / K2's first two solids: knee to ankle
<side>_rearfoot        J2 / K2's j5-j7 / k5-k7: ankle to the ball of the foot (MTP)
<side>_forefoot        J2 / K2's j8 / k8: MTP to the toe nails
=====================  ==================================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

__all__ = ["SIDES", "SegmentGroup", "joint_centres", "segment_groups", "lumbar_joint_centre"]

SIDES = ("left", "right")


@dataclass(frozen=True)
class SegmentGroup:
    """Mass properties and joint centres of one group of yeadon solids (SI).

    Attributes
    ----------
    name : str
        Group name (see the module docstring).
    mass_kg : float
        Mass, kg.
    com_m : ndarray, shape (3,)
        Mass centre in the segment frame (origin at the proximal joint centre, axes
        parallel to yeadon's global x left, y backwards, z up), m.
    inertia_kg_m2 : ndarray, shape (3, 3)
        Inertia tensor about the mass centre in the segment frame, kg m^2.
    proximal, distal : ndarray, shape (3,)
        Joint centres at the two ends, yeadon global frame, m.
    points : mapping of str to ndarray (3,)
        Named points, yeadon global frame, m.
    solids : tuple
        yeadon's solids of the group.
    """

    name: str
    mass_kg: float
    com_m: np.ndarray
    inertia_kg_m2: np.ndarray
    proximal: np.ndarray
    distal: np.ndarray
    points: Mapping[str, np.ndarray] = field(default_factory=dict)
    solids: tuple = ()

    @property
    def length_m(self) -> float:
        """Proximal to distal joint centre (m)."""
        return float(np.linalg.norm(self.distal - self.proximal))

    @property
    def com_along_m(self) -> float:
        """Distance (m) of the mass centre from the proximal joint centre along the
        proximal -> distal axis."""
        axis = (self.distal - self.proximal) / self.length_m
        return float(self.com_m @ axis)


def _vector(column: np.ndarray) -> np.ndarray:
    return np.asarray(column, dtype=float).reshape(3)


def _group(name: str, solids: tuple, proximal: np.ndarray, distal: np.ndarray,
           points: dict[str, np.ndarray] | None = None) -> SegmentGroup:
    masses = np.array([float(s.mass) for s in solids])
    centres = np.array([_vector(s.center_of_mass) for s in solids])
    mass = float(masses.sum())
    com = masses @ centres / mass
    inertia = np.zeros((3, 3))
    for m, c, s in zip(masses, centres, solids):
        d = c - com
        # parallel-axis theorem, each solid's own tensor already in the global axes
        inertia += np.asarray(s.inertia, dtype=float) + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return SegmentGroup(name, mass, com - proximal, inertia, proximal, distal,
                        MappingProxyType(dict(points or {})), tuple(solids))


def lumbar_joint_centre(human: object) -> np.ndarray:
    """The joint between yeadon's pelvis P and thorax T (yeadon global frame, m): the top
    of P, at the level of the lowest front rib (Yeadon's Ls2), on the trunk's axis."""
    return _vector(human.P.end_pos)


def joint_centres(human: object) -> dict[str, np.ndarray]:
    """Yeadon's joint centres and the trunk's landmarks in the human's current configuration
    (yeadon global frame, m): ``hip_mid``, ``lumbar``, ``shoulder_mid``, ``head_top`` and, for
    ``left`` and ``right``, ``_shoulder``, ``_elbow``, ``_wrist``, ``_hand_end`` (the
    fingernails), ``_hip``, ``_knee``, ``_ankle``, ``_mtp``, ``_toe`` (the toe nails).

    Unlike :func:`segment_groups` this holds in any configuration: it reads positions only.
    """
    points = {
        "hip_mid": _vector(human.P.pos),
        "lumbar": lumbar_joint_centre(human),
        # C.solids[0] runs from the nipple level to the shoulder-joint-centre level (Ls4);
        # torso solids are stacked upwards, so its .end_pos is at Ls4.
        "shoulder_mid": _vector(human.C.solids[0].end_pos),
        "head_top": _vector(human.C.end_pos),
    }
    for side, upper, lower, thigh, shank_foot in (("left", human.A1, human.A2, human.J1, human.J2),
                                                  ("right", human.B1, human.B2, human.K1, human.K2)):
        # lower.solids: elbow->max forearm, ->wrist, ->base of thumb, ->knuckles, ->nails;
        # arm solids are stacked downwards, so a solid's .pos is its distal end.
        points.update({f"{side}_shoulder": _vector(upper.pos), f"{side}_elbow": _vector(upper.end_pos),
                       f"{side}_wrist": _vector(lower.solids[1].pos), f"{side}_hand_end": _vector(lower.end_pos)})
        # shank_foot.solids: knee->max calf, ->ankle, ->heel, ->arch, ->ball, ->toe nails.
        points.update({f"{side}_hip": _vector(thigh.pos), f"{side}_knee": _vector(thigh.end_pos),
                       **{f"{side}_{n}": _vector(shank_foot.solids[i].pos)
                          for n, i in (("ankle", 1), ("mtp", 4), ("toe", 5))}})
    return points


def segment_groups(human: object) -> dict[str, SegmentGroup]:
    """Each segment group's mass, mass centre and inertia tensor, from a yeadon.Human.

    Parameters
    ----------
    human : yeadon.Human
        In its zero (standing) configuration.

    Returns
    -------
    dict of str to SegmentGroup
        ``pelvis``, ``thorax_head``, ``trunk`` and, for ``left`` and ``right``,
        ``_upper_arm``, ``_forearm``, ``_hand``, ``_forearm_hand``, ``_thigh``,
        ``_shank``, ``_rearfoot``, ``_forefoot`` (see the module docstring). The
        pelvis and thorax_head together are the trunk: their masses add to its mass and
        their mass centres average to its mass centre.

    Raises
    ------
    ValueError
        If the human is not in yeadon's zero configuration, in which the frames are read.
    """
    bent = [k for k, v in human.CFG.items() if v != 0.0]
    if bent:
        raise ValueError(f"segment groups are read in yeadon's zero configuration; non-zero: {bent}")
    p = joint_centres(human)
    torso = {k: p[k] for k in ("hip_mid", "lumbar", "shoulder_mid", "head_top")}
    upper_torso = tuple(human.T.solids) + tuple(human.C.solids)
    groups = {
        "pelvis": _group("pelvis", tuple(human.P.solids), p["hip_mid"], p["lumbar"], torso),
        "thorax_head": _group("thorax_head", upper_torso, p["lumbar"], p["head_top"], torso),
        "trunk": _group("trunk", tuple(human.P.solids) + upper_torso, p["hip_mid"], p["head_top"], torso),
    }
    for side, upper, lower, thigh, shank_foot in (("left", human.A1, human.A2, human.J1, human.J2),
                                                  ("right", human.B1, human.B2, human.K1, human.K2)):
        shoulder, elbow, wrist, hand_end = (p[f"{side}_{n}"] for n in ("shoulder", "elbow", "wrist", "hand_end"))
        arm = {"shoulder": shoulder, "elbow": elbow, "wrist": wrist, "hand_end": hand_end}
        groups[f"{side}_upper_arm"] = _group(f"{side}_upper_arm", tuple(upper.solids), shoulder, elbow, arm)
        groups[f"{side}_forearm"] = _group(f"{side}_forearm", tuple(lower.solids[:2]), elbow, wrist, arm)
        groups[f"{side}_hand"] = _group(f"{side}_hand", tuple(lower.solids[2:]), wrist, hand_end, arm)
        groups[f"{side}_forearm_hand"] = _group(f"{side}_forearm_hand", tuple(lower.solids), elbow, hand_end, arm)
        hip, knee, ankle, mtp, toe = (p[f"{side}_{n}"] for n in ("hip", "knee", "ankle", "mtp", "toe"))
        leg = {"hip": hip, "knee": knee, "ankle": ankle, "mtp": mtp, "toe": toe}
        groups[f"{side}_thigh"] = _group(f"{side}_thigh", tuple(thigh.solids), hip, knee, leg)
        groups[f"{side}_shank"] = _group(f"{side}_shank", tuple(shank_foot.solids[:2]), knee, ankle, leg)
        groups[f"{side}_rearfoot"] = _group(f"{side}_rearfoot", tuple(shank_foot.solids[2:5]), ankle, mtp, leg)
        groups[f"{side}_forefoot"] = _group(f"{side}_forefoot", tuple(shank_foot.solids[5:]), mtp, toe, leg)
    return groups
