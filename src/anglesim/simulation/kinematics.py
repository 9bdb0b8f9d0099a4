"""The prescribed shape: everything about a model that depends on its drive alone.

In an angle-driven model the motion of every segment relative to the root is a known
function of time. This module computes it once per trial and variant, vectorised over
the sample times: each body's mass centre and orientation relative to the root (with
first and second derivatives), the mass centre G of the rigid part, the rigid part's
angular-momentum terms ``A`` and ``B`` of ``H_G = A thetadot + B`` (docs/model.md) and
the positions of the points where forces act, relative to G. All of it is expressed in
the root frame; the engine turns it into global quantities with the free trunk angle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anglesim.model.description import ModelDescription, check_variant, wobbling_split
from anglesim.model.drive import Drive, check_drive

# A planar vector function of time: value, first and second derivative, each (n, 2).
Vec = tuple[np.ndarray, np.ndarray, np.ndarray]
# A scalar function of time: value, first and second derivative, each (n,).
Scalar = tuple[np.ndarray, np.ndarray, np.ndarray]


def perp(v: np.ndarray) -> np.ndarray:
    """``v`` turned 90 degrees anticlockwise (the planar ``J v``)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The planar cross product ``a_x b_y - a_y b_x``."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise planar dot product.

    Written out rather than with ``einsum``, whose vectorised paths depend on memory
    alignment: the same trial must tabulate to the same bits in every process, or
    searches on workers drift from searches here.
    """
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def rotate(angle: Scalar, vector: Vec) -> Vec:
    """``R(phi) c`` with its time derivatives, for a rotation and a vector both varying."""
    phi, dphi, ddphi = angle
    c, dc, ddc = vector
    cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]

    def rot(v: np.ndarray) -> np.ndarray:
        return np.stack([cos[:, 0] * v[:, 0] - sin[:, 0] * v[:, 1], sin[:, 0] * v[:, 0] + cos[:, 0] * v[:, 1]], axis=-1)

    w, dw = dphi[:, None], ddphi[:, None]
    value = rot(c)
    first = rot(dc + w * perp(c))
    second = rot(ddc + dw * perp(c) - w * w * c + 2.0 * w * perp(dc))
    return value, first, second


def _add(a: Vec, b: Vec) -> Vec:
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def _constant_vec(v: tuple[float, float], n: int) -> Vec:
    value = np.tile(np.asarray(v, dtype=float), (n, 1))
    return value, np.zeros((n, 2)), np.zeros((n, 2))


@dataclass(frozen=True)
class Body:
    """One rigid body of the rigid part: a segment, or a segment's fixed part.

    ``inertia`` includes the rotational inertia of the segment's wobbling mass, which
    turns with it (docs/model.md).
    """

    segment: str
    mass: float
    com: Vec  # relative to the root origin, root frame, m
    angle: Scalar  # orientation relative to the root, rad
    inertia: Scalar  # kg m², and its derivatives


@dataclass(frozen=True)
class Shape:
    """The prescribed shape of one model variant at the sample times ``t``.

    Attributes
    ----------
    t : (n,) array, s
    rigid_mass : float
        Mass of the rigid part (segments less their wobbling masses), kg.
    G : Vec
        Mass centre of the rigid part relative to the root origin, root frame, m.
    A, A_dot, B, B_dot : (n,) arrays
        ``H_G = A thetadot + B`` (kg m², kg m²/s) and their rates.
    bodies : tuple of Body
    origins : dict[str, Vec]
        Each segment's frame origin (proximal joint centre) relative to the root origin.
    angles : dict[str, Scalar]
        Each segment's orientation relative to the root.
    points : dict[str, Vec]
        Named force-application points relative to G: ``contact:<name>``,
        ``attachment:<wobbling mass>``, ``implement``.
    lengths : dict[str, Scalar]
        Driven lengths used (massless segments and the root), m.
    segment_points : dict[str, dict[str, Vec]]
        Every named point of every segment relative to the root origin, root frame.
    trunk_line_angle : (n,) array or None
        Where the model declares a ``trunk_line`` other than its root's axis (docs/model.md,
        "The scored trunk line"), the angle of that line relative to the root, rad.
    """

    t: np.ndarray
    rigid_mass: float
    G: Vec
    A: np.ndarray
    A_dot: np.ndarray
    B: np.ndarray
    B_dot: np.ndarray
    bodies: tuple[Body, ...]
    origins: dict[str, Vec]
    angles: dict[str, Scalar]
    points: dict[str, Vec]
    lengths: dict[str, Scalar]
    segment_points: dict[str, dict[str, Vec]]
    trunk_line_angle: np.ndarray | None = None


def trunk_line(model: ModelDescription) -> tuple[tuple[str, str], tuple[str, str]] | None:
    """The model's scored trunk line as ((segment, point), (segment, point)), from its
    ``[model] trunk_line = ["<segment>.<point>", "<segment>.<point>"]``; None where it
    declares none (the line is then the root's own axis)."""
    line = model.metadata.get("trunk_line")
    if line is None:
        return None
    first, second = (tuple(str(end).split(".", 1)) for end in line)
    return (first[0], first[1]), (second[0], second[1])


def point_on_segment(model: ModelDescription, segment: str, local: tuple[float, float], origins: dict[str, Vec],
                     angles: dict[str, Scalar], root_length: Scalar | None) -> Vec:
    """A segment-frame point relative to the root origin, in the root frame.

    A driven-length root scales the along-coordinate of its points by ``L/L0``.
    """
    n = origins[model.root][0].shape[0]
    if segment == model.root and root_length is not None:
        L, dL, ddL = root_length
        L0 = model.segments[segment].length_m
        a, b = local
        value = np.stack([a * L / L0, np.full(n, b)], axis=-1)
        first = np.stack([a * dL / L0, np.zeros(n)], axis=-1)
        second = np.stack([a * ddL / L0, np.zeros(n)], axis=-1)
        return _add(origins[segment], rotate(angles[segment], (value, first, second)))
    return _add(origins[segment], rotate(angles[segment], _constant_vec(local, n)))


def shape(model: ModelDescription, variant: str, drive: Drive, t: np.ndarray) -> Shape:
    """Tabulate the prescribed shape of ``model`` in ``variant`` at times ``t``.

    Parameters
    ----------
    model : ModelDescription
    variant : {"PM", "HM", "TM"}
    drive : Drive
        Must provide ``model.drive_channels(variant)`` over ``[t[0], t[-1]]``.
    t : array, s

    Raises
    ------
    ValueError
        If the drive lacks a channel or does not cover the times.
    """
    check_variant(variant)
    t = np.asarray(t, dtype=float)
    n = t.size
    check_drive(drive, model.drive_channels(variant), float(t[0]), float(t[-1]), f"model {model.name!r} {variant}")
    channels = drive.evaluate(t)
    zero = np.zeros(n)
    zeros = (zero, zero, zero)

    root = model.root
    root_seg = model.segments[root]
    root_length = channels[f"length:{root}"] if model.length_driven(root_seg, variant) else None
    origins: dict[str, Vec] = {root: (np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)))}
    angles: dict[str, Scalar] = {root: zeros}
    lengths: dict[str, Scalar] = {}
    if root_length is not None:
        lengths[f"length:{root}"] = root_length

    ends: dict[str, Vec] = {}

    def place_massless(m) -> None:
        # its host is placed already: joints are stored parent-first and the host is a parent
        mid = point_on_segment(model, m.on, model.segments[m.on].points[m.at], origins, angles, root_length)
        if model.massless_driven(m, variant):
            L, dL, ddL = channels[f"length:{m.name}"]
            alpha = channels[f"orientation:{m.name}"]
            lengths[f"length:{m.name}"] = (L, dL, ddL)
            lengths[f"orientation:{m.name}"] = alpha
            half = (np.stack([0.5 * L, zero], -1), np.stack([0.5 * dL, zero], -1), np.stack([0.5 * ddL, zero], -1))
            if m.on != root:  # alpha is relative to its host, which turns relative to the root
                host = angles[m.on]
                alpha = (alpha[0] + host[0], alpha[1] + host[1], alpha[2] + host[2])
            offset = rotate(alpha, half)  # root frame
        else:
            offset = (np.zeros((n, 2)),) * 3
        ends[f"{m.name}.{m.ends[0]}"] = (mid[0] - offset[0], mid[1] - offset[1], mid[2] - offset[2])
        ends[f"{m.name}.{m.ends[1]}"] = _add(mid, offset)

    for m in model.massless_segments:
        if m.on == root:
            place_massless(m)
    by_end = {f"{m.name}.{e}": m for m in model.massless_segments for e in m.ends}

    for j in model.joints:
        q = channels[f"angle:{j.name}"]
        pa = angles[j.parent]
        angles[j.child] = (pa[0] + q[0], pa[1] + q[1], pa[2] + q[2])
        if j.at in by_end and j.at not in ends:
            place_massless(by_end[j.at])
        if j.at in ends:
            origins[j.child] = ends[j.at]
        else:
            origins[j.child] = point_on_segment(model, j.parent, model.segments[j.parent].points[j.at], origins, angles,
                                                root_length)

    scale2: Scalar = zeros
    if root_length is not None:
        L, dL, ddL = root_length
        L0 = root_seg.length_m
        s = L / L0
        scale2 = (s * s, 2 * s * dL / L0, 2 * (dL / L0) ** 2 + 2 * s * ddL / L0)

    wobbling_of = {w.segment: w for w in model.wobbling_masses}
    bodies = []
    attachments: dict[str, Vec] = {}
    for name in model.segment_order():
        seg = model.segments[name]
        scaled_len = root_length if name == root else None
        if name in wobbling_of:
            split = wobbling_split(seg, wobbling_of[name])
            mass, com = split["fixed_mass_kg"], split["fixed_com_m"]
            inertia0 = split["fixed_inertia_kg_m2"] + split["wobbling_inertia_kg_m2"]
            attachments[wobbling_of[name].name] = point_on_segment(model, name, split["attachment_m"], origins, angles,
                                                                   scaled_len)
        else:
            mass, com, inertia0 = seg.mass_kg, seg.com_m, seg.inertia_kg_m2
        if name == root and root_length is not None and seg.length_inertia == "radius_of_gyration_proportional":
            inertia = (inertia0 * scale2[0], inertia0 * scale2[1], inertia0 * scale2[2])
        else:
            inertia = (np.full(n, inertia0), zero, zero)
        com_vec = point_on_segment(model, name, com, origins, angles, scaled_len)
        bodies.append(Body(name, mass, com_vec, angles[name], inertia))

    rigid_mass = sum(b.mass for b in bodies)
    G = tuple(sum(b.mass * b.com[k] for b in bodies) / rigid_mass for k in range(3))
    A = np.zeros(n)
    A_dot = np.zeros(n)
    B = np.zeros(n)
    B_dot = np.zeros(n)
    for b in bodies:
        rho, drho, ddrho = (b.com[k] - G[k] for k in range(3))
        A += b.inertia[0] + b.mass * dot(rho, rho)
        A_dot += b.inertia[1] + 2.0 * b.mass * dot(rho, drho)
        B += b.inertia[0] * b.angle[1] + b.mass * cross(rho, drho)
        B_dot += b.inertia[1] * b.angle[1] + b.inertia[0] * b.angle[2] + b.mass * cross(rho, ddrho)

    def rel(v: Vec) -> Vec:
        return v[0] - G[0], v[1] - G[1], v[2] - G[2]

    segment_points: dict[str, dict[str, Vec]] = {}
    for name, seg in model.segments.items():
        scaled_len = root_length if name == root else None
        segment_points[name] = {p: point_on_segment(model, name, xy, origins, angles, scaled_len)
                                for p, xy in seg.points.items()}
    points: dict[str, Vec] = {}
    for c in model.contact_points:
        points[f"contact:{c.name}"] = rel(segment_points[c.segment][c.point])
    for w in model.wobbling_masses:
        points[f"attachment:{w.name}"] = rel(attachments[w.name])
    if model.implement is not None:
        imp = model.implement
        points["implement"] = rel(segment_points[imp.segment][imp.point])
    line = trunk_line(model)
    line_angle = None
    if line is not None:
        (s0, p0), (s1, p1) = line
        d = segment_points[s1][p1][0] - segment_points[s0][p0][0]
        line_angle = np.arctan2(d[:, 1], d[:, 0])
    return Shape(t=t, rigid_mass=rigid_mass, G=G, A=A, A_dot=A_dot, B=B, B_dot=B_dot, bodies=tuple(bodies),
                 origins=origins, angles=angles, points=points, lengths=lengths, segment_points=segment_points,
                 trunk_line_angle=line_angle)
