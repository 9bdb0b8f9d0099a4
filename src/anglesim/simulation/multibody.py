"""The compiled planar tree: forward dynamics of a model whose joints may be torque-driven.

Generalised coordinates ``q = [X, Y, theta, q_1 ... q_k]``: the root frame's origin (the
bowler's mid-hip point, global, m), the root's orientation (rad) and the angle of each
torque-driven joint (rad, in model order). Prescribed joints, massless segments and
driven lengths follow their drive tables; their accelerations enter the bias. Each stage
solves ``M(q, t) qddot = Q - h`` by a sparse Cholesky factorisation in the tree's order
(``M`` from the bodies' Jacobians, ``h`` the bias of gravity, prescribed motion and velocity
products, ``Q`` the generalised forces of the ground, the wobbling masses, the ball and the
joint torques). Wobbling masses and the ball are free point masses (2 DOF each) coupled
to their host segment by their laws. Segments that move with a torque-driven joint's child
(or the root) but for prescribed joints are lumped into it (a composite body,
:mod:`anglesim.simulation.tree`).

State ``y = [q, qdot, (x, y, vx, vy) per wobbling mass, (x, y, vx, vy) of the ball,
W_torque, W_ground, W_damper]``; the last three integrate the power of the joint torques,
of the ground forces and of the dampers of Eq. 5 and 6 (J), for the energy balance.

The compiled model (:class:`Tree`) holds the constants, the per-trial data
(:class:`TreeData`) the drive table (one row per half step: the RK4 stage times), the
parameters, generators and activations; :func:`integrate` takes the two and the step.
The laws are those of :mod:`anglesim.simulation.laws` and
:mod:`anglesim.simulation.generators`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from anglesim.model.parameters import D2, D4, D6, L0, S1, S3, S5
from anglesim.simulation.engine import COMPLETED, DIVERGED
from anglesim.simulation.generators import activations_at, generator_table, joint_torques, stage_activations
from anglesim.simulation.interpolation import interpolate_row
from anglesim.simulation.laws import (FASTMATH, foot_ground_force, implement_force, rate_seen, touch_down_fraction,
                                      touch_down_x, wobbling_force)

ROOT_COORDINATES = 3  # X, Y, theta
WORK_STATES = 3  # torque, ground, damper
#: Columns of a tabulated point or joint offset: x, y, rate x, rate y, acceleration x, y.
POINT_COLUMNS = 6
#: Columns of a body's inertia: I about its mass centre, its rate, and the rate of the
#: angular momentum of its parts' motion relative to its frame (kg m², kg m²/s, N m;
#: nonzero for a composite body only).
INERTIA_COLUMNS = 3
_POSITION_LIMIT_M = 1.0e3
_ANGULAR_VELOCITY_LIMIT = 1.0e3


class Tree(NamedTuple):
    """The compiled tree (module docstring): a model and variant's constants.

    Segments are in model order (root first, parents before children). Table columns
    (``*_col``) index :attr:`TreeData.table`; ``-1`` where there is none.
    """

    parent: np.ndarray  # (nb,) int, -1 for the root
    free_coordinate: np.ndarray  # (nb,) int: the coordinate of a torque-driven joint, else -1
    angle_col: np.ndarray  # (nb,) int: the prescribed angle from the parent's frame, its rate and acceleration
    offset_col: np.ndarray  # (nb,) int: the joint centre on the parent (POINT_COLUMNS, parent frame)
    com_col: np.ndarray  # (nb,) int: the body's mass centre (POINT_COLUMNS, own frame)
    inertia_col: np.ndarray  # (nb,) int: INERTIA_COLUMNS
    mass: np.ndarray  # (nb,) kg (a wobbling segment's fixed part)
    chain_coordinate: np.ndarray  # (nb, depth) int: the coordinates that move a segment
    chain_pivot: np.ndarray  # (nb, depth) int: the segment whose origin each turns about (-1: a translation)
    chain_length: np.ndarray  # (nb,) int
    coordinate_parent: np.ndarray  # (nq,) int: the coordinate before each in its chains (-1 for X)
    point_segment: np.ndarray  # (np,) int: contacts, then wobbling attachments, then the ball's seat
    point_col: np.ndarray  # (np,) int (POINT_COLUMNS, own frame)
    point_rate_col: np.ndarray  # (np,) int: the point's own segment's angular velocity relative to the body (-1: 0)
    free_segment: np.ndarray  # (k,) int: the child segment of each torque-driven joint
    limits: np.ndarray  # (k, 2) rad: the anatomical range (-inf, inf where none)
    wobbling_mass: np.ndarray  # (nw,) kg
    wobbling_law: np.ndarray  # (nw,) int
    ball_law: int
    ball_mass: float
    gravity: float


class TreeData(NamedTuple):
    """One trial's data for a :class:`Tree`: the table, parameters, generators and activations."""

    table: np.ndarray  # (rows, columns), a row per half step
    contact: np.ndarray  # (nc, ...) the contact parameters (anglesim.model.parameters columns)
    wobbling: np.ndarray  # (nw, ...) each mass's coefficients
    ball: np.ndarray  # (3,) s7 (N/m), d8 (N s/m), release time from the phase's start (s)
    generators: np.ndarray  # (2k, GENERATOR_COLUMNS): extensor, flexor of each torque-driven joint
    extension_sign: np.ndarray  # (k,) +1 or -1: the direction of each joint angle that is extension
    initial_activation: np.ndarray  # (2k,)
    ramps: np.ndarray  # (2k, max ramps, 3)
    n_ramps: np.ndarray  # (2k,) int
    passive: np.ndarray  # (2,) stiffness (N m/rad) and damping (N m s/rad) beyond a joint's range
    torque_col: int  # first of k table columns of torques added to the generators' (-1: none)


class TreeOutput(NamedTuple):
    """What :func:`integrate` writes, a row per output sample (SI, global)."""

    y: np.ndarray
    dy: np.ndarray
    forces: np.ndarray  # each contact's force, each wobbling force on its mass, the force on the ball
    touched: np.ndarray  # (n, nc) bool
    torque: np.ndarray  # (n, k) the net torque on each torque-driven joint (generators and passive)
    activation: np.ndarray  # (n, 2k)
    share: np.ndarray  # (n, 2k) each generator's torque over its Tmax
    com: np.ndarray  # (n, 6) the athlete's mass centre: position, velocity, acceleration
    seat: np.ndarray  # (n, 4) the ball's seat: position, velocity
    wobbling_displacement: np.ndarray  # (n, nw, 2)
    contact_displacement: np.ndarray  # (n, nc, 2) x from where it last landed, compression
    touch_x: np.ndarray  # (nc,) where each point first touched (NaN: never)
    touch_time: np.ndarray  # (nc,) s from the phase's start
    contact_starts: np.ndarray  # (nc,) int


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _frame_point(row, col, ox, oy, vx, vy, ax, ay, c, s, w, al):
    """A point tabulated in a frame (``col``: local x, y and their rates) in global terms:
    position, velocity and bias acceleration, from the frame's origin motion and its
    orientation (cos, sin), angular velocity and bias angular acceleration."""
    rx, ry, rdx, rdy, rddx, rddy = row[col], row[col + 1], row[col + 2], row[col + 3], row[col + 4], row[col + 5]
    dx = c * rx - s * ry
    dy = s * rx + c * ry
    ddx = c * rdx - s * rdy
    ddy = s * rdx + c * rdy
    px = ox + dx
    py = oy + dy
    pvx = vx + ddx - w * dy
    pvy = vy + ddy + w * dx
    pax = ax + (c * rddx - s * rddy) - 2.0 * w * ddy - al * dy - w * w * dx
    pay = ay + (s * rddx + c * rddy) + 2.0 * w * ddx + al * dx - w * w * dy
    return px, py, pvx, pvy, pax, pay


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def kinematics(tree, row, y, nq, phi, w, al, o):
    """Every segment's orientation, angular velocity and bias angular acceleration, and its
    origin's position, velocity and bias acceleration (``o[i]``: x, y, vx, vy, ax, ay,
    cos phi, sin phi)."""
    phi[0] = y[2]
    o[0, 6] = math.cos(y[2])
    o[0, 7] = math.sin(y[2])
    w[0] = y[nq + 2]
    al[0] = 0.0
    o[0, 0], o[0, 1], o[0, 2], o[0, 3], o[0, 4], o[0, 5] = y[0], y[1], y[nq], y[nq + 1], 0.0, 0.0
    for i in range(1, tree.parent.shape[0]):
        p = tree.parent[i]
        px, py, vx, vy, ax, ay = _frame_point(row, tree.offset_col[i], o[p, 0], o[p, 1], o[p, 2], o[p, 3], o[p, 4],
                                              o[p, 5], o[p, 6], o[p, 7], w[p], al[p])
        o[i, 0], o[i, 1], o[i, 2], o[i, 3], o[i, 4], o[i, 5] = px, py, vx, vy, ax, ay
        ph, wi, ai = phi[p], w[p], al[p]
        c = tree.angle_col[i]
        if c >= 0:  # prescribed: a joint's angle, or a composite's turn from its frame to the joint's parent
            ph += row[c]
            wi += row[c + 1]
            ai += row[c + 2]
        f = tree.free_coordinate[i]
        if f >= 0:
            ph += y[f]
            wi += y[nq + f]
        phi[i], w[i], al[i] = ph, wi, ai
        o[i, 6] = math.cos(ph)
        o[i, 7] = math.sin(ph)


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def segment_point(tree, row, col, i, phi, w, al, o):
    """A point tabulated on segment ``i`` (``col``), global: position, velocity, bias acceleration."""
    return _frame_point(row, col, o[i, 0], o[i, 1], o[i, 2], o[i, 3], o[i, 4], o[i, 5], o[i, 6], o[i, 7], w[i], al[i])


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _apply_force(tree, i, px, py, fx, fy, o, q_force):
    """Add the generalised force of a force (fx, fy) at (px, py) on segment ``i``."""
    for a in range(tree.chain_length[i]):
        c = tree.chain_coordinate[i, a]
        pv = tree.chain_pivot[i, a]
        if pv < 0:
            q_force[c] += fx if c == 0 else fy
        else:
            q_force[c] += -(py - o[pv, 1]) * fx + (px - o[pv, 0]) * fy


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def mass_matrix(tree, row, nq, phi, w, al, o, m_out, h_out, jx, jy, com):
    """``M`` (its lower triangle) and the bias ``h`` (gravity, prescribed accelerations,
    velocity products) of the rigid bodies; ``com`` gets the bodies' mass-weighted position
    and velocity sums. Every chain starts with ``X``, ``Y`` (translations: the Jacobian's
    columns are constant) and the rest are rotations about the origins of ``chain_pivot``."""
    g = tree.gravity
    for a in range(nq):
        h_out[a] = 0.0
        for b in range(a + 1):
            m_out[a, b] = 0.0
    for k in range(4):
        com[k] = 0.0
    for i in range(tree.parent.shape[0]):
        m = tree.mass[i]
        px, py, vx, vy, ax, ay = segment_point(tree, row, tree.com_col[i], i, phi, w, al, o)
        com[0] += m * px
        com[1] += m * py
        com[2] += m * vx
        com[3] += m * vy
        inertia = row[tree.inertia_col[i]]
        # d/dt of I w, but for the coordinates' accelerations, with a composite's inner motion
        spin = inertia * al[i] + row[tree.inertia_col[i] + 1] * w[i] + row[tree.inertia_col[i] + 2]
        fx = m * ax
        fy = m * (ay + g)
        h_out[0] += fx
        h_out[1] += fy
        m_out[0, 0] += m
        m_out[1, 1] += m
        for a in range(2, tree.chain_length[i]):
            pv = tree.chain_pivot[i, a]
            c = tree.chain_coordinate[i, a]
            jx[a] = -(py - o[pv, 1])
            jy[a] = px - o[pv, 0]
            h_out[c] += jx[a] * fx + jy[a] * fy + spin
            m_out[c, 0] += m * jx[a]
            m_out[c, 1] += m * jy[a]
            for b in range(2, a + 1):
                d = tree.chain_coordinate[i, b]
                # the lower triangle only (what the factorisation reads): along a chain the
                # coordinates grow from the root, so c >= d
                m_out[c, d] += m * (jx[a] * jx[b] + jy[a] * jy[b]) + inertia


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def tree_solve(m, parent, rhs, n, x):
    """``x = m^-1 rhs`` for a tree's mass matrix ``m`` (its lower triangle; overwritten, as is
    ``rhs``) by the factorisation ``m = L^T L`` in the tree's order (Featherstone 2005, Int J
    Robotics Research 24:487; Rigid Body Dynamics Algorithms, 2008, section 6.5):
    ``m[i, j]`` is zero unless ``j`` is ``i`` or before it in a chain (``parent``: the
    coordinate before each), and so is ``L``: two branches' coordinates never meet."""
    for k in range(n - 1, -1, -1):
        d = math.sqrt(m[k, k])
        m[k, k] = d
        i = parent[k]
        while i >= 0:
            m[k, i] /= d
            i = parent[i]
        i = parent[k]
        while i >= 0:
            j = i
            while j >= 0:
                m[i, j] -= m[k, i] * m[k, j]
                j = parent[j]
            i = parent[i]
    for i in range(n - 1, -1, -1):  # L^T z = rhs
        x[i] = rhs[i] / m[i, i]
        j = parent[i]
        while j >= 0:
            rhs[j] -= m[i, j] * x[i]
            j = parent[j]
    for i in range(n):  # L x = z
        s = x[i]
        j = parent[i]
        while j >= 0:
            s -= m[i, j] * x[j]
            j = parent[j]
        x[i] = s / m[i, i]


class Work(NamedTuple):
    """The scratch arrays of one integration (made once per run)."""

    phi: np.ndarray
    w: np.ndarray
    al: np.ndarray
    o: np.ndarray
    m: np.ndarray
    q_force: np.ndarray
    h: np.ndarray
    qdd: np.ndarray
    jx: np.ndarray
    jy: np.ndarray
    com: np.ndarray  # mass-weighted sums: bodies' x, y, vx, vy
    torque: np.ndarray
    act: np.ndarray
    share: np.ndarray
    in_contact: np.ndarray  # bool, at the start of the step
    x_touch: np.ndarray  # where each point last landed
    x0: np.ndarray  # each point's X at the start of the step
    yc0: np.ndarray  # and its compression coordinate
    point: np.ndarray  # (np, 4) each force point's position and velocity at the last evaluation
    constants: np.ndarray  # (2k, CONSTANT_COLUMNS) each generator's derived constants
    stage_act: np.ndarray  # (rows, 2k) each generator's activation at each row's time
    split_act: np.ndarray  # (5, 2k) the same at the stages of a step split at release


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _dynamics(tree, data, ws, row, a, y, held, dy, forces):
    """The state's derivatives (module docstring) into ``dy``, after :func:`kinematics` at
    ``(row, y)`` (in ``ws``); ``a``: the generators' activations. ``forces`` gets each
    contact's force, each wobbling force on its mass and the force on the ball (N, global)."""
    nq = ROOT_COORDINATES + tree.free_segment.shape[0]
    nc = data.contact.shape[0]
    nw = tree.wobbling_mass.shape[0]
    g = tree.gravity
    mass_matrix(tree, row, nq, ws.phi, ws.w, ws.al, ws.o, ws.m, ws.h, ws.jx, ws.jy, ws.com)
    qf = ws.q_force
    for a_ in range(nq):
        qf[a_] = 0.0
    ground_power = 0.0
    damper_power = 0.0
    for i in range(nc):
        seg = tree.point_segment[i]
        px, py, vx, vy, _, _ = segment_point(tree, row, tree.point_col[i], seg, ws.phi, ws.w, ws.al, ws.o)
        ws.point[i, 0], ws.point[i, 1], ws.point[i, 2], ws.point[i, 3] = px, py, vx, vy
        yc = py - data.contact[i, L0]
        rx = 0.0
        ry = 0.0
        if yc < 0.0:
            if ws.in_contact[i]:
                xt = ws.x_touch[i]
            else:  # landing during this step: where the compression coordinate crossed zero
                xt = touch_down_x(ws.x0[i], ws.yc0[i], px, yc)
            rx, ry = foot_ground_force(yc, vy, px - xt, vx, data.contact[i, S1], data.contact[i, D2],
                                       data.contact[i, S3], data.contact[i, D4])
            _apply_force(tree, seg, px, py, rx, ry, ws.o, qf)
            ground_power += rx * vx + ry * vy
        forces[2 * i] = rx
        forces[2 * i + 1] = ry
    base = 2 * nq
    for j in range(nw + 1):
        k = base + 4 * j
        dy[k] = y[k + 2]
        dy[k + 1] = y[k + 3]
        fx = 0.0
        fy = 0.0
        pi = nc + j
        seg = tree.point_segment[pi]
        px, py, vx, vy, _, _ = segment_point(tree, row, tree.point_col[pi], seg, ws.phi, ws.w, ws.al, ws.o)
        ws.point[pi, 0], ws.point[pi, 1], ws.point[pi, 2], ws.point[pi, 3] = px, py, vx, vy
        ux, uy = y[k] - px, y[k + 1] - py
        host = ws.w[seg]  # the angular velocity of the point's own segment
        if tree.point_rate_col[pi] >= 0:
            host += row[tree.point_rate_col[pi]]
        # the rate the host sees at the body's location (the damper then never does positive work)
        udx, udy = rate_seen(ux, uy, y[k + 2] - vx, y[k + 3] - vy, host)
        if j < nw:
            fx, fy = wobbling_force(ux, uy, udx, udy, data.wobbling[j, S5], data.wobbling[j, D6], tree.wobbling_law[j])
            sx, sy = wobbling_force(ux, uy, 0.0, 0.0, data.wobbling[j, S5], 0.0, tree.wobbling_law[j])
            mass = tree.wobbling_mass[j]
        else:
            mass = tree.ball_mass
            sx = sy = 0.0
            if held:
                fx, fy = implement_force(ux, uy, udx, udy, data.ball[0], data.ball[1], tree.ball_law)
                sx, sy = implement_force(ux, uy, 0.0, 0.0, data.ball[0], 0.0, tree.ball_law)
        damper_power += (fx - sx) * udx + (fy - sy) * udy
        _apply_force(tree, seg, y[k], y[k + 1], -fx, -fy, ws.o, qf)  # the reaction, where the body is
        forces[2 * pi] = fx
        forces[2 * pi + 1] = fy
        dy[k + 2] = fx / mass
        dy[k + 3] = fy / mass - g
    joint_torques(tree, data, ws.constants, a, row, y, nq, ws.torque, ws.act, ws.share)
    torque_power = 0.0
    for j in range(tree.free_segment.shape[0]):
        qf[ROOT_COORDINATES + j] += ws.torque[j]
        torque_power += ws.torque[j] * y[nq + ROOT_COORDINATES + j]
    for a_ in range(nq):
        qf[a_] -= ws.h[a_]
    tree_solve(ws.m, tree.coordinate_parent, qf, nq, ws.qdd)
    for a_ in range(nq):
        dy[a_] = y[nq + a_]
        dy[nq + a_] = ws.qdd[a_]
    w0 = base + 4 * (nw + 1)
    dy[w0] = torque_power
    dy[w0 + 1] = ground_power
    dy[w0 + 2] = damper_power


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _rhs(tree, data, ws, row, a, y, held, dy, forces):
    """:func:`_dynamics` with its :func:`kinematics`."""
    kinematics(tree, row, y, ROOT_COORDINATES + tree.free_segment.shape[0], ws.phi, ws.w, ws.al, ws.o)
    _dynamics(tree, data, ws, row, a, y, held, dy, forces)


def derivatives(tree: Tree, data: TreeData, ws: Work, row: np.ndarray, t: float, y: np.ndarray, held: bool,
                dy: np.ndarray, forces: np.ndarray) -> None:
    """The state's derivatives at one instant (the kernel's own right-hand side), for checks.

    ``ws`` (:func:`work_arrays`): ``ws.in_contact``, ``ws.x_touch``, ``ws.x0`` and ``ws.yc0``
    say where each contact point stands (:class:`Work`); ``t`` is the time from the phase's
    start, s."""
    a = np.zeros(data.initial_activation.shape[0])
    activations_at(data, t, a)
    _rhs(tree, data, ws, row, a, y, held, dy, forces)


@njit(cache=True, inline="always", error_model="numpy")
def _contact_coordinates(tree, data, ws, row, y, i):
    """Contact point ``i``'s X and compression coordinate (after :func:`kinematics`)."""
    seg = tree.point_segment[i]
    px, py, _, _, _, _ = segment_point(tree, row, tree.point_col[i], seg, ws.phi, ws.w, ws.al, ws.o)
    return px, py - data.contact[i, L0]


@njit(cache=True, error_model="numpy")
def _write(tree, data, ws, y, k1, forces, out, r, athlete_mass):
    """Output row ``r`` from the state and the evaluation at it (``k1``, ``forces``)."""
    nq = ROOT_COORDINATES + tree.free_segment.shape[0]
    nc = data.contact.shape[0]
    nw = tree.wobbling_mass.shape[0]
    for i in range(y.shape[0]):
        out.y[r, i] = y[i]
        out.dy[r, i] = k1[i]
    for i in range(forces.shape[0]):
        out.forces[r, i] = forces[i]
    for j in range(tree.free_segment.shape[0]):
        out.torque[r, j] = ws.torque[j]
    for gi in range(ws.act.shape[0]):
        out.activation[r, gi] = ws.act[gi]
        out.share[r, gi] = ws.share[gi]
    cx, cy, cvx, cvy = ws.com[0], ws.com[1], ws.com[2], ws.com[3]
    base = 2 * nq
    for j in range(nw):
        k = base + 4 * j
        m = tree.wobbling_mass[j]
        cx, cy, cvx, cvy = cx + m * y[k], cy + m * y[k + 1], cvx + m * y[k + 2], cvy + m * y[k + 3]
        out.wobbling_displacement[r, j, 0] = y[k] - ws.point[nc + j, 0]
        out.wobbling_displacement[r, j, 1] = y[k + 1] - ws.point[nc + j, 1]
    fx = 0.0
    fy = 0.0
    for i in range(nc):
        fx += forces[2 * i]
        fy += forces[2 * i + 1]
        out.touched[r, i] = ws.in_contact[i]
        anchor = ws.x_touch[i] if math.isfinite(out.touch_x[i]) else math.nan
        out.contact_displacement[r, i, 0] = ws.point[i, 0] - anchor
        out.contact_displacement[r, i, 1] = ws.point[i, 1] - data.contact[i, L0]
    fb = 2 * (nc + nw)
    out.com[r, 0], out.com[r, 1] = cx / athlete_mass, cy / athlete_mass
    out.com[r, 2], out.com[r, 3] = cvx / athlete_mass, cvy / athlete_mass
    # the athlete's external forces: the ground, gravity and the ball's reaction on the hand
    out.com[r, 4] = (fx - forces[fb]) / athlete_mass
    out.com[r, 5] = (fy - forces[fb + 1]) / athlete_mass - tree.gravity
    for c in range(4):
        out.seat[r, c] = ws.point[nc + nw, c]


@njit(cache=True, inline="always", error_model="numpy")
def _start_contacts(tree, data, ws, row, y, out):
    """Each contact point at the first row (after :func:`kinematics`): one already
    compressed touched there."""
    for i in range(data.contact.shape[0]):
        out.touch_x[i] = np.nan
        out.touch_time[i] = np.nan
        out.contact_starts[i] = 0
        x, yc = _contact_coordinates(tree, data, ws, row, y, i)
        ws.x0[i], ws.yc0[i] = x, yc
        if yc < 0.0:
            ws.in_contact[i] = True
            ws.x_touch[i] = x
            out.touch_x[i] = x
            out.touch_time[i] = 0.0
            out.contact_starts[i] = 1


@njit(cache=True, inline="always", error_model="numpy")
def _end_step_contacts(tree, data, ws, row, y, out, t, h):
    """Each contact point after a step from ``t`` over ``h`` ending at ``row`` (after
    :func:`kinematics` there): one that landed in the step is anchored where it landed."""
    for i in range(data.contact.shape[0]):
        x, yc = _contact_coordinates(tree, data, ws, row, y, i)
        if yc < 0.0 and not ws.in_contact[i]:
            f = touch_down_fraction(ws.yc0[i], yc)
            ws.x_touch[i] = touch_down_x(ws.x0[i], ws.yc0[i], x, yc)
            out.contact_starts[i] += 1
            if not math.isfinite(out.touch_x[i]):
                out.touch_x[i] = ws.x_touch[i]
                out.touch_time[i] = t + f * h
        ws.in_contact[i] = yc < 0.0
        ws.x0[i], ws.yc0[i] = x, yc


@njit(cache=True, inline="always", error_model="numpy")
def _diverged(y, nq):
    """The state is not finite or out of bounds (``_POSITION_LIMIT_M``, ``_ANGULAR_VELOCITY_LIMIT``)."""
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]) or abs(y[i]) > _POSITION_LIMIT_M * 1e3:
            return True
    for a in range(nq):
        if abs(y[nq + a]) > _POSITION_LIMIT_M or abs(y[a]) > _POSITION_LIMIT_M:
            return True
    return abs(y[nq + 2]) > _ANGULAR_VELOCITY_LIMIT


@njit(cache=True, nogil=True, error_model="numpy")
def integrate(tree, data, h, n_steps, out_every, y0, out):
    """Integrate from row 0 for ``n_steps`` RK4 steps of ``h`` s, writing every
    ``out_every``-th state to the next row of ``out`` (:class:`TreeOutput`); the ball's
    force stops at ``data.ball[2]`` s (the step is split there). Returns ``(status,
    rows_written)``; a diverged run leaves NaN in the rows it did not reach."""
    n = y0.shape[0]
    nq = ROOT_COORDINATES + tree.free_segment.shape[0]
    nc = data.contact.shape[0]
    table = data.table
    release = data.ball[2]
    athlete_mass = tree.mass.sum() + tree.wobbling_mass.sum()
    ws = work_arrays(tree, data, nq, 2 * n_steps + 1)
    stage_activations(h, n_steps, data.initial_activation, data.ramps, data.n_ramps, ws.stage_act)
    act, split_act = ws.stage_act, ws.split_act
    y = y0.copy()
    ks = np.empty((5, n))
    forces = np.empty(out.forces.shape[1])
    rows = np.empty((5, table.shape[1]))  # a split step's: its start, the release's and its end with midpoints
    kinematics(tree, table[0], y, nq, ws.phi, ws.w, ws.al, ws.o)
    _start_contacts(tree, data, ws, table[0], y, out)
    n_out = out.y.shape[0]
    written = 0
    status = COMPLETED
    n_rows = table.shape[0]
    k1, tmp = ks[0], ks[4]
    for step in range(n_steps + 1):
        t = step * h
        r0 = 2 * step
        last = step == n_steps
        # a step over the release is split there so that the ball's force switches off
        # exactly then: two RK4 steps on rows interpolated within it
        split = not last and t < release < t + h
        if split:
            h1 = release - t
            h2 = h - h1
            s0 = 2.0 * step
            rows[0, :] = table[r0]
            interpolate_row(table, s0 + h1 / h, rows[1])
            interpolate_row(table, s0 + 2.0 * h1 / h, rows[2])
            interpolate_row(table, s0 + 2.0 * h1 / h + h2 / h, rows[3])
            rows[4, :] = table[r0 + 2]
            split_act[0, :] = act[r0]
            activations_at(data, t + 0.5 * h1, split_act[1])
            activations_at(data, release, split_act[2])
            activations_at(data, release + 0.5 * h2, split_act[3])
            split_act[4, :] = act[r0 + 2]
        # one call site of each right-hand side (the stages' and the first), so that each is
        # inlined once: a call with the model's and the run's tuples costs more than the call
        for part in range(2 if split else 1):
            if split:
                stage_rows, stage_act = rows[2 * part:2 * part + 3], split_act[2 * part:2 * part + 3]
                hp = h1 if part == 0 else h2
                held = part == 0
            else:
                stage_rows, stage_act = table[r0:min(r0 + 3, n_rows)], act[r0:min(r0 + 3, n_rows)]
                hp = h
                held = t < release
            if part == 1:
                kinematics(tree, stage_rows[0], y, nq, ws.phi, ws.w, ws.al, ws.o)
            # else ws holds the kinematics at (table[r0], y) (the last step's end)
            _dynamics(tree, data, ws, stage_rows[0], stage_act[0], y, held, k1, forces)
            if part == 0 and step % out_every == 0 and written < n_out:
                _write(tree, data, ws, y, k1, forces, out, written, athlete_mass)
                written += 1
            if last:
                break
            for stage in range(3):
                c = hp if stage == 2 else 0.5 * hp
                previous = ks[stage]
                for i in range(n):
                    tmp[i] = y[i] + c * previous[i]
                at = 1 if stage < 2 else 2
                _rhs(tree, data, ws, stage_rows[at], stage_act[at], tmp, held, ks[stage + 1], forces)
            for i in range(n):
                y[i] += hp / 6.0 * (k1[i] + 2.0 * ks[1][i] + 2.0 * ks[2][i] + ks[3][i])
        if last:
            break
        if _diverged(y, nq):
            status = DIVERGED
            break
        kinematics(tree, table[r0 + 2], y, nq, ws.phi, ws.w, ws.al, ws.o)  # the contacts' and the next first stage's
        _end_step_contacts(tree, data, ws, table[r0 + 2], y, out, t, h)
    for r in range(written, n_out):
        for i in range(n):
            out.y[r, i] = np.nan
            out.dy[r, i] = np.nan
        for i in range(out.forces.shape[1]):
            out.forces[r, i] = np.nan
        for i in range(6):
            out.com[r, i] = np.nan
    return status, written


@njit(cache=True)
def work_arrays(tree, data, nq, rows=1):
    """The scratch arrays of a run (:class:`Work`) with ``rows`` rows of stage activations
    (the integrator makes its own), its generators' constants computed."""
    nb = tree.parent.shape[0]
    nc = data.contact.shape[0]
    k = tree.free_segment.shape[0]
    depth = tree.chain_coordinate.shape[1]
    ng = data.initial_activation.shape[0]
    return Work(np.zeros(nb), np.zeros(nb), np.zeros(nb), np.zeros((nb, 8)), np.zeros((nq, nq)), np.zeros(nq),
                np.zeros(nq), np.zeros(nq), np.zeros(depth), np.zeros(depth), np.zeros(4),
                np.zeros(k), np.zeros(2 * k), np.zeros(2 * k), np.zeros(nc, dtype=np.bool_), np.zeros(nc),
                np.zeros(nc), np.zeros(nc), np.zeros((tree.point_segment.shape[0], 4)), generator_table(data),
                np.zeros((rows, ng)), np.zeros((5, ng)))
