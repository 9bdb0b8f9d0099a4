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
from anglesim.simulation.multibody import INERTIA_COLUMNS, POINT_COLUMNS, ROOT_COORDINATES, Tree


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
class Lumping:
    """How a composite layout's bodies are made of the segments of its ``base`` (indices
    of the base tree's segments): ``host[s]``, the body segment ``s`` is part of (itself for
    the root and the child of a torque-driven joint; else its parent's host); ``kept``, the
    segments that are bodies, in order."""

    base: "TreeLayout"
    host: tuple[int, ...]
    kept: tuple[int, ...]


@dataclass(frozen=True)
class TreeLayout:
    """A compiled tree and what its table's columns hold (:func:`tree_table`); a composite
    tree's columns are made from its ``lumping.base``'s."""

    tree: Tree
    free_joints: tuple[str, ...]
    columns: int
    entries: tuple[tuple[int, str, tuple], ...]  # (first column, kind, what)
    lumping: Lumping | None = None

    @property
    def n_coordinates(self) -> int:
        return ROOT_COORDINATES + len(self.free_joints)


class _Columns:
    """The drive table's columns as they are handed out: each entry's first column, kind and
    what it is of (one allocator for the tree and its composite)."""

    def __init__(self) -> None:
        self.entries: list[tuple[int, str, tuple]] = []
        self.width = 0

    def take(self, width: int, kind: str, what: tuple) -> int:
        """The first of ``width`` new columns for ``kind`` of ``what``."""
        self.entries.append((self.width, kind, what))
        self.width += width
        return self.width - width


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


def compile_tree(model: ModelDescription, variant: str, composite: bool = True) -> TreeLayout:
    """The compiled tree of ``model`` in ``variant``, its torque-driven joints free.

    ``composite``: each segment whose joints up to the nearest torque-driven joint (or the
    root) are all prescribed is lumped into the body of that joint's child (or the root),
    a composite body whose mass centre, inertia and inner motion the table gives at each
    row (docs/model.md, "Composite bodies"): the same dynamics with fewer bodies to move
    at each stage. ``False``: a body per segment.
    """
    base = _segment_tree(model, variant)
    return _composite_tree(base) if composite else base


def _segment_tree(model: ModelDescription, variant: str) -> TreeLayout:
    """:func:`compile_tree`, a body per segment."""
    compiled = compile_model(model, variant)
    order = model.segment_order()
    index = {s: i for i, s in enumerate(order)}
    nb = len(order)
    free = [j.name for j in model.joints if j.drive == "torque"]
    columns = _Columns()
    take = columns.take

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
        inertia_col[i] = take(INERTIA_COLUMNS, "inertia", (name,))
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
    coordinate_parent = np.full(ROOT_COORDINATES + len(free), -1, dtype=np.int64)
    coordinate_parent[1:ROOT_COORDINATES] = np.arange(ROOT_COORDINATES - 1)
    for chain in chains:
        for (before, _), (c, _) in zip(chain[:-1], chain[1:]):
            coordinate_parent[c] = before
    wob_mass = np.array([model.segments[w.segment].mass_kg * w.fraction for w in model.wobbling_masses])
    tree = Tree(parent, free_coordinate, angle_col, offset_col, com_col, inertia_col, mass, chain_coordinate,
                chain_pivot, np.array([len(c) for c in chains], dtype=np.int64), coordinate_parent, point_segment,
                point_col,
                np.full(point_col.size, -1, dtype=np.int64),
                np.array(free_segment, dtype=np.int64), np.array(limits, dtype=float).reshape(-1, 2), wob_mass,
                compiled.wobbling_laws, int(compiled.implement_law), float(imp.mass_kg if imp is not None else 1.0),
                float(model.gravity_m_per_s2))
    return TreeLayout(tree, tuple(free), columns.width, tuple(columns.entries))


def _composite_tree(base: TreeLayout) -> TreeLayout:
    """``base`` with its lumped segments in composite bodies (:func:`compile_tree`)."""
    bt = base.tree
    nb = bt.parent.size
    host = list(range(nb))
    for i in range(1, nb):
        if bt.free_coordinate[i] < 0:
            host[i] = host[bt.parent[i]]
    kept = [i for i in range(nb) if host[i] == i]
    body = {s: k for k, s in enumerate(kept)}
    columns = _Columns()
    take = columns.take

    nk = len(kept)
    offset_col = np.full(nk, -1, dtype=np.int64)
    angle_col = np.full(nk, -1, dtype=np.int64)
    for k, s in enumerate(kept[1:], start=1):
        offset_col[k] = take(POINT_COLUMNS, "offset", (s,))
        if host[bt.parent[s]] != bt.parent[s]:  # its joint is on a lumped segment: that segment's turn
            angle_col[k] = take(3, "turn", (bt.parent[s],))
    com_col = np.array([take(POINT_COLUMNS, "com", (s,)) for s in kept], dtype=np.int64)
    inertia_col = np.array([take(INERTIA_COLUMNS, "inertia", (s,)) for s in kept], dtype=np.int64)
    point_col = np.array([take(POINT_COLUMNS, "point", (p,)) for p in range(bt.point_segment.size)], dtype=np.int64)
    point_rate_col = np.array([take(1, "spin", (int(s),)) if host[s] != s else -1 for s in bt.point_segment],
                              dtype=np.int64)
    pivot = np.array([[body[int(v)] if v >= 0 else -1 for v in row] for row in bt.chain_pivot[kept]], dtype=np.int64)
    tree = bt._replace(
        parent=np.array([-1] + [body[host[bt.parent[s]]] for s in kept[1:]], dtype=np.int64),
        free_coordinate=bt.free_coordinate[kept].copy(), angle_col=angle_col, offset_col=offset_col, com_col=com_col,
        inertia_col=inertia_col, mass=np.array([bt.mass[[i for i in range(nb) if host[i] == s]].sum() for s in kept]),
        chain_coordinate=bt.chain_coordinate[kept].copy(), chain_pivot=pivot, chain_length=bt.chain_length[kept].copy(),
        point_segment=np.array([body[host[s]] for s in bt.point_segment], dtype=np.int64), point_col=point_col,
        point_rate_col=point_rate_col, free_segment=np.array([body[s] for s in bt.free_segment], dtype=np.int64))
    return TreeLayout(tree, base.free_joints, columns.width, tuple(columns.entries),
                      Lumping(base, tuple(host), tuple(kept)))


def _in_frame(turn: np.ndarray, origin: np.ndarray, local: np.ndarray) -> np.ndarray:
    """A point given in a frame (``local``: x, y, their rates and accelerations, a row per
    time) in the frame of a body, from the frame's turn from the body's (angle, rate,
    acceleration) and its origin (as ``local``, in the body's frame)."""
    c, s = np.cos(turn[:, 0]), np.sin(turn[:, 0])
    w, al = turn[:, 1], turn[:, 2]
    dx, dy = c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]
    ddx, ddy = c * local[:, 2] - s * local[:, 3], s * local[:, 2] + c * local[:, 3]
    out = np.empty_like(local)
    out[:, 0], out[:, 1] = origin[:, 0] + dx, origin[:, 1] + dy
    out[:, 2], out[:, 3] = origin[:, 2] + ddx - w * dy, origin[:, 3] + ddy + w * dx
    out[:, 4] = origin[:, 4] + (c * local[:, 4] - s * local[:, 5]) - 2.0 * w * ddy - al * dy - w * w * dx
    out[:, 5] = origin[:, 5] + (s * local[:, 4] + c * local[:, 5]) + 2.0 * w * ddx + al * dx - w * w * dy
    return out


def _composite_table(layout: TreeLayout, base_table: np.ndarray) -> np.ndarray:
    """The table of a composite ``layout`` from its base layout's (:func:`_composite_tree`).

    Each segment's pose in its body's frame follows its prescribed joints; a composite body
    of parts ``i`` (mass ``m_i``, mass centre ``r_i``, inertia ``I_i``, turning at ``w_i``,
    ``a_i`` relative to the body) has ``m = sum m_i``, ``r = sum m_i r_i / m``,
    ``I = sum (I_i + m_i |d_i|^2)`` with ``d_i = r_i - r``, its rate, and the rate of the
    parts' angular momentum about ``r`` relative to the body's frame,
    ``H = sum (m_i d_i x d_i'' + I_i a_i + I_i' w_i)``: with them the body's share of the
    mass matrix and the bias is its parts' sum (docs/model.md, "Composite bodies")."""
    lump = layout.lumping
    bt, ct = lump.base.tree, layout.tree
    n = base_table.shape[0]
    turn: list[np.ndarray] = []
    origin: list[np.ndarray] = []
    for s in range(bt.parent.size):
        if lump.host[s] == s:
            turn.append(np.zeros((n, 3)))
            origin.append(np.zeros((n, POINT_COLUMNS)))
            continue
        p, a, o = bt.parent[s], bt.angle_col[s], bt.offset_col[s]
        turn.append(turn[p] + base_table[:, a:a + 3])
        origin.append(_in_frame(turn[p], origin[p], base_table[:, o:o + POINT_COLUMNS]))
    table = np.zeros((n, layout.columns))
    for k, s in enumerate(lump.kept):
        if k > 0:
            p, o = bt.parent[s], bt.offset_col[s]
            table[:, ct.offset_col[k]:ct.offset_col[k] + POINT_COLUMNS] = _in_frame(
                turn[p], origin[p], base_table[:, o:o + POINT_COLUMNS])
            if ct.angle_col[k] >= 0:
                table[:, ct.angle_col[k]:ct.angle_col[k] + 3] = turn[p]
        parts = [i for i in range(bt.parent.size) if lump.host[i] == s]
        coms = [_in_frame(turn[i], origin[i], base_table[:, bt.com_col[i]:bt.com_col[i] + POINT_COLUMNS])
                for i in parts]
        mass = ct.mass[k]
        centre = sum(bt.mass[i] * r for i, r in zip(parts, coms)) / (mass if mass > 0.0 else 1.0)
        inertia, rate, inner = np.zeros(n), np.zeros(n), np.zeros(n)
        for i, r in zip(parts, coms):
            d = r - centre
            m, c = bt.mass[i], bt.inertia_col[i]
            inertia += base_table[:, c] + m * (d[:, 0] ** 2 + d[:, 1] ** 2)
            rate += base_table[:, c + 1] + 2.0 * m * (d[:, 0] * d[:, 2] + d[:, 1] * d[:, 3])
            inner += (base_table[:, c + 2] + m * (d[:, 0] * d[:, 5] - d[:, 1] * d[:, 4])
                      + base_table[:, c] * turn[i][:, 2] + base_table[:, c + 1] * turn[i][:, 1])
        c = ct.com_col[k]
        table[:, c:c + POINT_COLUMNS] = centre
        c = ct.inertia_col[k]
        table[:, c], table[:, c + 1], table[:, c + 2] = inertia, rate, inner
    for p, s in enumerate(bt.point_segment):
        c = bt.point_col[p]
        table[:, ct.point_col[p]:ct.point_col[p] + POINT_COLUMNS] = _in_frame(turn[s], origin[s],
                                                                              base_table[:, c:c + POINT_COLUMNS])
        if ct.point_rate_col[p] >= 0:
            table[:, ct.point_rate_col[p]] = turn[s][:, 1]
    return table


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
    if layout.lumping is not None:
        return _composite_table(layout, tree_table(model, variant, layout.lumping.base, drive, t))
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
