"""The planar tree of a model with torque-driven joints, laid out for the compiled kernel.

:func:`compile_tree` lays a description and variant out as the compiled
:class:`~anglesim.simulation.multibody.Tree` and says which table columns hold what;
:func:`tree_table` tabulates one trial's prescribed motion for it (prescribed joint
angles, joint centres on their parents, mass centres, inertias and force points, each
with its first and second rates). :func:`with_drive` sets joints to ``drive = "torque"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from anglesim.model.compiled import compile_model
from anglesim.model.description import ModelDescription, ModelError, wobbling_split
from anglesim.model.drive import Drive, check_drive
from anglesim.simulation.kinematics import Vec, rotate
from anglesim.simulation.multibody import POINT_COLUMNS, ROOT_COORDINATES, Tree


def with_drive(model: ModelDescription, torque_driven: Sequence[str]) -> ModelDescription:
    """``model`` with the joints ``torque_driven`` set to ``drive = "torque"`` (the others as they were)."""
    names = {j.name for j in model.joints}
    unknown = sorted(set(torque_driven) - names)
    if unknown:
        raise ModelError(f"{model.source or model.name}: no joint(s) {', '.join(unknown)} to drive by torque "
                         f"(the joints are {', '.join(j.name for j in model.joints)})")
    joints = tuple(replace(j, drive="torque") if j.name in torque_driven else j for j in model.joints)
    return replace(model, joints=joints)


@dataclass(frozen=True)
class TreeLayout:
    """A compiled tree and what its table's columns hold (:func:`tree_table`)."""

    tree: Tree
    free_joints: tuple[str, ...]
    columns: int
    entries: tuple[tuple[int, str, tuple], ...]  # (first column, kind, what)

    @property
    def n_coordinates(self) -> int:
        return ROOT_COORDINATES + len(self.free_joints)


def _local_point(model: ModelDescription, variant: str, segment: str, local: tuple[float, float],
                 channels: Mapping[str, tuple], n: int) -> Vec:
    """A point fixed in its segment's frame, in that frame, with its rates (a driven-length
    root stretches its along-coordinate with its length, docs/model.md)."""
    a, b = local
    seg = model.segments[segment]
    value = np.tile(np.array([a, b], dtype=float), (n, 1))
    first, second = np.zeros((n, 2)), np.zeros((n, 2))
    if segment == model.root and model.length_driven(seg, variant):
        L, dL, ddL = channels[f"length:{segment}"]
        value[:, 0] = a * L / seg.length_m
        first[:, 0] = a * dL / seg.length_m
        second[:, 0] = a * ddL / seg.length_m
    return value, first, second


def compile_tree(model: ModelDescription, variant: str) -> TreeLayout:
    """The compiled tree of ``model`` in ``variant``, its torque-driven joints free."""
    compiled = compile_model(model, variant)
    order = model.segment_order()
    index = {s: i for i, s in enumerate(order)}
    nb = len(order)
    free = [j.name for j in model.joints if j.drive == "torque"]
    entries: list[tuple[int, str, tuple]] = []
    col = 0

    def take(width: int, kind: str, what: tuple) -> int:
        nonlocal col
        entries.append((col, kind, what))
        col += width
        return col - width

    parent = np.full(nb, -1, dtype=np.int64)
    free_coordinate = np.full(nb, -1, dtype=np.int64)
    angle_col = np.full(nb, -1, dtype=np.int64)
    offset_col = np.full(nb, -1, dtype=np.int64)
    com_col = np.zeros(nb, dtype=np.int64)
    inertia_col = np.zeros(nb, dtype=np.int64)
    mass = np.zeros(nb)
    wobbling_of = {w.segment: w for w in model.wobbling_masses}
    limits = []
    free_segment = []
    for joint in model.joints:
        i = index[joint.child]
        parent[i] = index[joint.parent]
        offset_col[i] = take(POINT_COLUMNS, "offset", (joint.name,))
        if joint.drive == "torque":
            free_coordinate[i] = ROOT_COORDINATES + free.index(joint.name)
        else:
            angle_col[i] = take(3, "angle", (joint.name,))
    for j in free:
        joint = next(x for x in model.joints if x.name == j)
        free_segment.append(index[joint.child])
        limits.append(joint.range_rad if joint.range_rad is not None else (-math.inf, math.inf))
    for name in order:
        i = index[name]
        seg = model.segments[name]
        if name in wobbling_of:
            split = wobbling_split(seg, wobbling_of[name])
            mass[i] = split["fixed_mass_kg"]
        else:
            mass[i] = seg.mass_kg
        com_col[i] = take(POINT_COLUMNS, "com", (name,))
        inertia_col[i] = take(2, "inertia", (name,))
    points = [(c.segment, "segment_point", (c.segment, c.point)) for c in model.contact_points]
    points += [(w.segment, "attachment", (w.name,)) for w in model.wobbling_masses]
    imp = model.implement
    points.append((imp.segment, "segment_point", (imp.segment, imp.point)) if imp is not None
                  else (model.root, "fixed", (0.0, 0.0)))
    point_segment = np.array([index[s] for s, _, _ in points], dtype=np.int64)
    point_col = np.array([take(POINT_COLUMNS, kind, what) for _, kind, what in points], dtype=np.int64)
    # the coordinates that move each segment, root first, and the origin each turns about
    chains = []
    for name in order:
        chain = []
        s = index[name]
        while s > 0:
            if free_coordinate[s] >= 0:
                chain.append((free_coordinate[s], s))
            s = parent[s]
        chains.append([(0, -1), (1, -1), (2, 0)] + chain[::-1])
    depth = max(len(c) for c in chains)
    chain_coordinate = np.zeros((nb, depth), dtype=np.int64)
    chain_pivot = np.full((nb, depth), -1, dtype=np.int64)
    for i, chain in enumerate(chains):
        for a, (c, p) in enumerate(chain):
            chain_coordinate[i, a], chain_pivot[i, a] = c, p
    wob_mass = np.array([model.segments[w.segment].mass_kg * w.fraction for w in model.wobbling_masses])
    tree = Tree(parent, free_coordinate, angle_col, offset_col, com_col, inertia_col, mass, chain_coordinate,
                chain_pivot, np.array([len(c) for c in chains], dtype=np.int64), point_segment, point_col,
                np.array(free_segment, dtype=np.int64), np.array(limits, dtype=float).reshape(-1, 2), wob_mass,
                compiled.wobbling_laws, int(compiled.implement_law), float(imp.mass_kg if imp is not None else 1.0),
                float(model.gravity_m_per_s2))
    return TreeLayout(tree, tuple(free), col, tuple(entries))


def _joint_offset(model: ModelDescription, variant: str, joint_name: str, channels, n: int) -> Vec:
    """A joint centre in its parent's frame (the parent's point, or a massless segment's end)."""
    joint = next(j for j in model.joints if j.name == joint_name)
    for m in model.massless_segments:
        if joint.at in (f"{m.name}.{m.ends[0]}", f"{m.name}.{m.ends[1]}"):
            mid = _local_point(model, variant, m.on, model.segments[m.on].points[m.at], channels, n)
            if not model.massless_driven(m, variant):
                return mid
            L, dL, ddL = channels[f"length:{m.name}"]
            zero = np.zeros(n)
            half = rotate(channels[f"orientation:{m.name}"], (np.stack([0.5 * L, zero], -1),
                                                              np.stack([0.5 * dL, zero], -1),
                                                              np.stack([0.5 * ddL, zero], -1)))
            sign = -1.0 if joint.at.endswith("." + m.ends[0]) else 1.0
            return tuple(mid[k] + sign * half[k] for k in range(3))
    return _local_point(model, variant, joint.parent, model.segments[joint.parent].points[joint.at], channels, n)


def tree_table(model: ModelDescription, variant: str, layout: TreeLayout, drive: Drive, t: np.ndarray) -> np.ndarray:
    """The drive table of ``layout`` at times ``t`` (s): a row per time (module docstring)."""
    t = np.asarray(t, dtype=float)
    n = t.size
    check_drive(drive, model.drive_channels(variant), float(t[0]), float(t[-1]), f"model {model.name!r} {variant}")
    channels = drive.evaluate(t)
    table = np.zeros((n, layout.columns))
    wobbling_of = {w.segment: w for w in model.wobbling_masses}
    root = model.segments[model.root]
    stretch = model.length_driven(root, variant)
    for c, kind, what in layout.entries:
        if kind == "angle":
            q = channels[f"angle:{what[0]}"]
            table[:, c], table[:, c + 1], table[:, c + 2] = q
            continue
        if kind == "inertia":
            seg = model.segments[what[0]]
            if what[0] in wobbling_of:
                split = wobbling_split(seg, wobbling_of[what[0]])
                i0 = split["fixed_inertia_kg_m2"] + split["wobbling_inertia_kg_m2"]
            else:
                i0 = seg.inertia_kg_m2
            table[:, c] = i0
            if what[0] == model.root and stretch and root.length_inertia == "radius_of_gyration_proportional":
                L, dL, _ = channels[f"length:{model.root}"]
                s = L / root.length_m
                table[:, c] = i0 * s * s
                table[:, c + 1] = i0 * 2.0 * s * dL / root.length_m
            continue
        if kind == "offset":
            v = _joint_offset(model, variant, what[0], channels, n)
        elif kind == "com":
            seg = model.segments[what[0]]
            local = wobbling_split(seg, wobbling_of[what[0]])["fixed_com_m"] if what[0] in wobbling_of else seg.com_m
            v = _local_point(model, variant, what[0], local, channels, n)
        elif kind == "attachment":
            w = next(x for x in model.wobbling_masses if x.name == what[0])
            v = _local_point(model, variant, w.segment, wobbling_split(model.segments[w.segment], w)["attachment_m"],
                             channels, n)
        elif kind == "segment_point":
            v = _local_point(model, variant, what[0], model.segments[what[0]].points[what[1]], channels, n)
        else:  # a fixed point on the root (the dummy ball's seat of a model without one)
            v = _local_point(model, variant, model.root, what, channels, n)
        table[:, c:c + 6] = np.concatenate(v, axis=1)
    return table
