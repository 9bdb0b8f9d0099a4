"""The compiled inner loop: fixed-step RK4 of the free coordinates over a tabulated shape.

The kernel takes two things (MuJoCo's ``MjModel`` and ``MjData``): a
:class:`~anglesim.model.compiled.KernelModel`, the constants of one model variant (masses,
laws and their codes, gravity, the state layout, the index arrays from the parameter
schema to the laws' coefficients), immutable and shared by every run on any thread; and a
:class:`KernelData` (:func:`kernel_data`), one run's drive tables, parameter set, state,
work buffers and outputs. :func:`integrate` runs the one on the other.

State vector ``y`` (all global, SI; named entries and slices:
:class:`anglesim.model.compiled.StateLayout`, whose constants ``GX ... OMEGA``, ``PX ... PVY``
are the only spelling of an index): the rigid part's mass centre, the root orientation and
their rates, then position and velocity of each wobbling mass centre, then of the
implement (always present; a model without one carries a massless dummy that feels no
force).

The shape table holds one row per half step (the RK4 stage times) with columns
``A, Adot, Bdot``; for every force point, ``rho_x, rho_y, rhodot_x, rhodot_y``
(root frame, relative to G): contact points first, then wobbling attachments, then the
implement's point; then the angular velocity relative to the root of each wobbling
mass's segment and of the implement's (its dampers act on the rate that segment sees).
The laws are in :mod:`anglesim.simulation.laws`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from anglesim.model.compiled import FORCE, GVX, GVY, GX, GY, OMEGA, PVX, PVY, PX, PY, THETA, KernelModel
from anglesim.model.parameters import D2, D4, D6, L0, S1, S3, S5  # the columns of the parameter arrays
from anglesim.simulation.interpolation import interpolate_row
from anglesim.simulation.laws import (FASTMATH, foot_ground_force, implement_force, rate_seen, touch_down_fraction,
                                     touch_down_x, wobbling_force)

# Status codes of a run.
COMPLETED, DIVERGED = 0, 1
# Beyond these the run is called diverged (a body 1 km away, or spinning at 160 rev/s).
_POSITION_LIMIT_M = 1.0e3
_ANGULAR_VELOCITY_LIMIT = 1.0e3
# The shape table's layout (module docstring): A, Adot, Bdot, then four columns a force point.
_A, _A_DOT, _B_DOT = 0, 1, 2
_FIRST_POINT_COLUMN = 3
_POINT_COLUMNS = 4


class KernelData(NamedTuple):
    """One run of the kernel: what it reads that is not the model's, and what it writes
    (:func:`kernel_data` makes one). SI units; ``n`` state entries, ``nc`` contact points,
    ``nw`` wobbling masses, ``n_out`` output samples.

    Attributes
    ----------
    table : (2 n_steps + 1, columns) array
        The shape at every half step (module docstring).
    output_table : (n_out, columns) array
        The shape at the output times, for the derived outputs.
    shared : (n_shared,) array
        The parameter set: the shared values in the schema's order
        (:meth:`anglesim.model.parameters.ParameterSchema.vector`).
    release : float
        The ball's release time from the first row, s (inf: held throughout).
    y : (n,) array
        The state: the initial state in, the last one reached out.
    contact, wobbling : (nc, 5), (nw, 2) arrays
        The run's coefficients of each contact point and each wobbling mass, gathered
        from ``shared`` by the model's index arrays.
    k1, k2, k3, k4, tmp : (n,) arrays
        RK4's stages.
    forces : (n_forces,) array
        The forces of the last right-hand side (the force vector of ``StateLayout``).
    rows : (3, columns) array
        The shape interpolated within a step split at release.
    touched, in_contact : (nc,) bool arrays
        Whether a point has touched; whether it is in contact (compressed) at the step's start.
    anchor_x, x0, yc0 : (nc,) arrays
        Where each point's horizontal spring is anchored (where it last touched down,
        ``laws.touch_down_x``), m; its X and compression coordinate at the step's start, m.
    out_y, out_dy, out_forces : (n_out, ...) arrays
        The state, its rate and the forces at each output sample.
    out_touched : (n_out, nc) bool array
        Each point in contact at each output sample.
    touch_x, touch_time : (nc,) arrays
        Where (m) and when (s from the first row) each point first touched; NaN if never.
    contact_starts : (nc,) int array
        How many times each point touched down.
    com : (n_out, 6) array
        The athlete's mass centre: position, velocity, acceleration (x, y each).
    wobbling_displacement : (n_out, nw, 2) array
        Each wobbling mass centre from its attachment, m.
    contact_displacement : (n_out, nc, 2) array
        Each contact point: x from where it first touched, its compression coordinate, m.
    seat : (n_out, 4) array
        The implement's point on the hand: x, y, vx, vy.
    grf : (n_out, 2) array
        The total ground force, N.
    outcome : (2,) int array
        The run's status (``COMPLETED``, ``DIVERGED``) and the output rows it wrote.
    """

    table: np.ndarray
    output_table: np.ndarray
    shared: np.ndarray
    release: float
    y: np.ndarray
    contact: np.ndarray
    wobbling: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    tmp: np.ndarray
    forces: np.ndarray
    rows: np.ndarray
    touched: np.ndarray
    in_contact: np.ndarray
    anchor_x: np.ndarray
    x0: np.ndarray
    yc0: np.ndarray
    out_y: np.ndarray
    out_dy: np.ndarray
    out_forces: np.ndarray
    out_touched: np.ndarray
    touch_x: np.ndarray
    touch_time: np.ndarray
    contact_starts: np.ndarray
    com: np.ndarray
    wobbling_displacement: np.ndarray
    contact_displacement: np.ndarray
    seat: np.ndarray
    grf: np.ndarray
    outcome: np.ndarray


def kernel_data(model: KernelModel, table: np.ndarray, output_table: np.ndarray, shared: np.ndarray,
                y0: np.ndarray, release_s: float) -> KernelData:
    """A run's data (:class:`KernelData`): the drive's tables, the shared vector, the
    initial state (copied) and the release time from the first row (s), with fresh work
    buffers and outputs. ``model`` gives the sizes."""
    n = y0.size
    nc = model.contact_parameter.shape[0]
    nw = model.wobbling_mass.shape[0]
    n_out = output_table.shape[0]
    cols = table.shape[1]
    n_forces = FORCE * (nc + nw + 1)
    e = np.empty
    return KernelData(
        table, output_table, shared, float(release_s), np.array(y0, dtype=float), e((nc, L0 + 1)), e((nw, D6 + 1)),
        e(n), e(n), e(n), e(n), e(n), e(n_forces), e((3, cols)),
        np.zeros(nc, dtype=np.bool_), np.zeros(nc, dtype=np.bool_), e(nc), e(nc), e(nc),
        e((n_out, n)), e((n_out, n)), e((n_out, n_forces)), np.zeros((n_out, nc), dtype=np.bool_),
        e(nc), e(nc), np.zeros(nc, dtype=np.int64),
        e((n_out, 6)), e((n_out, nw, 2)), e((n_out, nc, 2)), e((n_out, 4)), e((n_out, 2)),
        np.zeros(2, dtype=np.int64),
    )

@njit(cache=True, inline="always")
def _point_column(k):
    """The first shape-table column of force point ``k`` (contacts, attachments, implement)."""
    return _FIRST_POINT_COLUMN + _POINT_COLUMNS * k


@njit(cache=True, inline="always")
def _host_rate_column(nc, nw, j):
    """The shape-table column of the relative angular velocity of the segment of wobbling
    mass ``j`` (``j = nw``: the implement's)."""
    return _FIRST_POINT_COLUMN + _POINT_COLUMNS * (nc + nw + 1) + j


@njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")
def _moving_point(row, col, c, s, w):
    """A force point's position and velocity relative to G, global, from its table
    columns (root frame) and the root's orientation (cos, sin) and angular velocity."""
    rx, ry, rdx, rdy = row[col], row[col + 1], row[col + 2], row[col + 3]
    px = c * rx - s * ry
    py = s * rx + c * ry
    return px, py, c * rdx - s * rdy - w * py, s * rdx + c * rdy + w * px


@njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")
def _rhs(m, d, row, y, held, dy):
    """Derivatives of the state ``y`` at shape ``row`` into ``dy``; ``d.forces`` gets each
    contact's (Rx, Ry), each wobbling force on its mass, and the force on the ball (all N,
    global). The readings of Eq. 5 and 6 are the model's codes (``laws.RADIAL``, ``laws.VECTOR``)."""
    _rates(m, row, y, held, dy, d.contact, d.wobbling, d.forces, d.in_contact, d.anchor_x, d.x0, d.yc0)


@njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")
def _rates(m, row, y, held, dy, contact, wobbling, forces, in_contact, anchor_x, x0, yc0):
    """:func:`_rhs` on the arrays of the run's data it reads: the RK4 step passes them,
    unpacked once a step, because an inlined call with the whole data tuple costs time
    (measured against the previous kernel on a loaded machine: 1.32 times its run time
    with ``d`` passed to each right-hand side, 1.14-1.19 times with the arrays)."""
    nc = contact.shape[0]
    nw = m.wobbling_mass.shape[0]
    g = m.gravity
    gx, gy, th, gvx, gvy, w = y[GX], y[GY], y[THETA], y[GVX], y[GVY], y[OMEGA]
    c = math.cos(th)
    s = math.sin(th)
    fx = 0.0
    fy = -m.rigid_mass * g
    tau = 0.0
    col = _point_column(0)
    for i in range(nc):
        px, py, vx, vy = _moving_point(row, col, c, s, w)
        col += _POINT_COLUMNS
        X = gx + px
        yc = gy + py - contact[i, L0]
        Rx = 0.0
        Ry = 0.0
        if yc < 0.0:
            # in contact since the step began: its anchor; else it touches down in this step
            xt = anchor_x[i] if in_contact[i] else touch_down_x(x0[i], yc0[i], X, yc)
            Rx, Ry = foot_ground_force(yc, gvy + vy, X - xt, gvx + vx, contact[i, S1], contact[i, D2], contact[i, S3],
                                       contact[i, D4])
        forces[FORCE * i] = Rx
        forces[FORCE * i + 1] = Ry
        fx += Rx
        fy += Ry
        tau += px * Ry - py * Rx
    for j in range(nw):
        px, py, vx, vy = _moving_point(row, col, c, s, w)
        col += _POINT_COLUMNS
        k = m.wobbling_state[j]
        ux, uy = y[k + PX] - gx - px, y[k + PY] - gy - py
        host = w + row[_host_rate_column(nc, nw, j)]  # the segment's angular velocity
        udx, udy = rate_seen(ux, uy, y[k + PVX] - gvx - vx, y[k + PVY] - gvy - vy, host)
        Rx, Ry = wobbling_force(ux, uy, udx, udy, wobbling[j, S5], wobbling[j, D6], m.wobbling_law[j])
        f = m.wobbling_force[j]
        forces[f] = Rx
        forces[f + 1] = Ry
        dy[k + PX] = y[k + PVX]
        dy[k + PY] = y[k + PVY]
        dy[k + PVX] = Rx / m.wobbling_mass[j]
        dy[k + PVY] = Ry / m.wobbling_mass[j] - g
        fx -= Rx
        fy -= Ry
        # the reaction acts on the segment's material point where the mass is, whose velocity
        # the damper's rate is taken from: the pair turns nothing and does no positive work
        tau -= (y[k + PX] - gx) * Ry - (y[k + PY] - gy) * Rx
    k = m.ball_state
    Rx = 0.0
    Ry = 0.0
    if held:
        px, py, vx, vy = _moving_point(row, col, c, s, w)
        ux, uy = y[k + PX] - gx - px, y[k + PY] - gy - py
        hand = w + row[_host_rate_column(nc, nw, nw)]
        udx, udy = rate_seen(ux, uy, y[k + PVX] - gvx - vx, y[k + PVY] - gvy - vy, hand)
        Rx, Ry = implement_force(ux, uy, udx, udy, m.ball_stiffness, m.ball_damping, m.ball_law)
        fx -= Rx
        fy -= Ry
        tau -= (y[k + PX] - gx) * Ry - (y[k + PY] - gy) * Rx  # on the hand where the ball is
    forces[m.ball_force] = Rx
    forces[m.ball_force + 1] = Ry
    dy[k + PX] = y[k + PVX]
    dy[k + PY] = y[k + PVY]
    dy[k + PVX] = Rx / m.ball_mass
    dy[k + PVY] = Ry / m.ball_mass - g
    dy[GX] = gvx
    dy[GY] = gvy
    dy[THETA] = w
    dy[GVX] = fx / m.rigid_mass
    dy[GVY] = fy / m.rigid_mass
    dy[OMEGA] = (tau - row[_A_DOT] * w - row[_B_DOT]) / row[_A]


def derivatives(model: KernelModel, data: KernelData, row: np.ndarray, y: np.ndarray, held: bool,
                dy: np.ndarray) -> None:
    """The state's derivatives at one instant (the kernel's own right-hand side), into
    ``dy``; ``data.forces`` gets each contact's force, each wobbling force on its mass and
    the force on the ball (N, global). ``row`` is one row of the shape table; ``data``'s
    contact state (``in_contact``, ``anchor_x``, ``x0``, ``yc0``) is that of the instant; its
    coefficients are gathered here from ``data.shared``. For checks and for the
    accelerations of a given state (:mod:`anglesim.simulation.dynamics`)."""
    _gather(model, data)
    _rhs(model, data, row, y, held, dy)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _rk4_step(m, d, r0, r_mid, r1, h, held, k1_ready):
    """One RK4 step of ``d.y``; ``k1_ready``: ``d.k1`` already holds the derivative at ``(r0, y)``."""
    y, k1, k2, k3, k4, tmp = d.y, d.k1, d.k2, d.k3, d.k4, d.tmp
    c, w, f, on, anchor, x0, yc0 = d.contact, d.wobbling, d.forces, d.in_contact, d.anchor_x, d.x0, d.yc0
    n = y.shape[0]
    if not k1_ready:
        _rates(m, r0, y, held, k1, c, w, f, on, anchor, x0, yc0)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _rates(m, r_mid, tmp, held, k2, c, w, f, on, anchor, x0, yc0)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    _rates(m, r_mid, tmp, held, k3, c, w, f, on, anchor, x0, yc0)
    for i in range(n):
        tmp[i] = y[i] + h * k3[i]
    _rates(m, r1, tmp, held, k4, c, w, f, on, anchor, x0, yc0)
    for i in range(n):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, error_model="numpy", inline="always")
def _contact_coordinates(row, y, contact, i, c, s):
    """Global X of contact point ``i`` and its compression coordinate, given the root's
    orientation (cos, sin)."""
    col = _point_column(i)
    px = c * row[col] - s * row[col + 1]
    py = s * row[col] + c * row[col + 1]
    return y[GX] + px, y[GY] + py - contact[i, L0]


@njit(cache=True, error_model="numpy", inline="always")
def _gather(m, d):
    """The run's coefficients from its shared vector, by the model's index arrays."""
    for i in range(d.contact.shape[0]):
        for c in range(d.contact.shape[1]):
            d.contact[i, c] = d.shared[m.contact_parameter[i, c]]
    for j in range(d.wobbling.shape[0]):
        for c in range(d.wobbling.shape[1]):
            d.wobbling[j, c] = d.shared[m.wobbling_parameter[j, c]]


@njit(cache=True, error_model="numpy", inline="always")
def _start_contacts(m, d):
    """Each contact point's state at the first row: a point already compressed touched there."""
    y = d.y
    for i in range(d.contact.shape[0]):
        d.touch_x[i] = np.nan
        d.touch_time[i] = np.nan
        d.contact_starts[i] = 0
        d.touched[i] = False
        d.in_contact[i] = False
        d.anchor_x[i] = 0.0
        X, yc = _contact_coordinates(d.table[0], y, d.contact, i, math.cos(y[THETA]), math.sin(y[THETA]))
        d.x0[i], d.yc0[i] = X, yc
        if yc < 0.0:
            d.touched[i] = True
            d.in_contact[i] = True
            d.anchor_x[i] = X
            d.touch_x[i] = X
            d.touch_time[i] = 0.0
            d.contact_starts[i] = 1


@njit(cache=True, error_model="numpy", inline="always")
def _end_step_contacts(d, row, t, h):
    """Each contact point after a step ending at ``row`` (``t`` the step's start, s): a
    point that crossed into compression touched down where and when the crossing was, and
    its horizontal spring is anchored there (the first touch-down is kept apart: the
    penalty's displacement is from it)."""
    y = d.y
    c = math.cos(y[THETA])
    s = math.sin(y[THETA])
    for i in range(d.contact.shape[0]):
        X, yc = _contact_coordinates(row, y, d.contact, i, c, s)
        now = yc < 0.0
        if now and not d.in_contact[i]:
            d.anchor_x[i] = touch_down_x(d.x0[i], d.yc0[i], X, yc)
            d.contact_starts[i] += 1
            if not d.touched[i]:
                d.touched[i] = True
                d.touch_x[i] = d.anchor_x[i]
                d.touch_time[i] = t + touch_down_fraction(d.yc0[i], yc) * h
        d.in_contact[i] = now
        d.x0[i], d.yc0[i] = X, yc  # where the next step starts


@njit(cache=True, error_model="numpy", inline="always")
def _write_output(d, r):
    """Output row ``r``: the state, its rate (in ``k1``), the forces and the contacts."""
    for i in range(d.y.shape[0]):
        d.out_y[r, i] = d.y[i]
        d.out_dy[r, i] = d.k1[i]
    for i in range(d.forces.shape[0]):
        d.out_forces[r, i] = d.forces[i]
    for i in range(d.in_contact.shape[0]):
        d.out_touched[r, i] = d.in_contact[i]


@njit(cache=True, error_model="numpy", inline="always")
def _diverged(y):
    """The state left the bounds (``_POSITION_LIMIT_M``, ``_ANGULAR_VELOCITY_LIMIT``) or is not finite."""
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]) or abs(y[i]) > _POSITION_LIMIT_M:
            return True
    return abs(y[OMEGA]) > _ANGULAR_VELOCITY_LIMIT


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _steps(m, d, h, n_steps, out_every):
    """:func:`integrate`'s steps, under the laws' licences (the inlined RK4 step and its
    right-hand sides take their caller's): ``(status, rows_written)``."""
    table, y, rows = d.table, d.y, d.rows
    n_out = d.out_y.shape[0]
    release = d.release
    written = 0
    status = COMPLETED
    for step in range(n_steps + 1):
        t = step * h
        k1_ready = False
        if step % out_every == 0 and written < n_out:
            _rhs(m, d, table[2 * step], y, t < release, d.k1)
            _write_output(d, written)
            written += 1
            k1_ready = True  # the output's derivative is the step's first stage
        if step == n_steps:
            break
        # a step over the release is split there so that the ball's force switches off
        # exactly then: two RK4 steps on rows interpolated within it. One call site, so
        # that the step (with its four right-hand sides) is inlined once, its tuples unpacked
        split = t < release < t + h
        h1 = h
        if split:
            h1 = release - t
            h2 = h - h1
            s0 = 2.0 * step
            interpolate_row(table, s0 + h1 / h, rows[0])
            interpolate_row(table, s0 + 2.0 * h1 / h, rows[1])
            interpolate_row(table, s0 + 2.0 * h1 / h + h2 / h, rows[2])
        for part in range(2 if split else 1):
            if not split:
                r0, r_mid, r1, hp, held = table[2 * step], table[2 * step + 1], table[2 * step + 2], h, t < release
            elif part == 0:
                r0, r_mid, r1, hp, held = table[2 * step], rows[0], rows[1], h1, True
            else:
                r0, r_mid, r1, hp, held = rows[1], rows[2], table[2 * step + 2], h - h1, False
            _rk4_step(m, d, r0, r_mid, r1, hp, held, k1_ready and part == 0)
        if _diverged(y):
            status = DIVERGED
            break
        _end_step_contacts(d, table[2 * step + 2], t, h)
    return status, written


@njit(cache=True, nogil=True, error_model="numpy")
def integrate(m, d, h, n_steps, out_every):
    """Integrate run ``d`` of model ``m`` from row 0 of ``d.table`` for ``n_steps`` steps
    of ``h`` seconds, then derive its outputs (:func:`derive`).

    Every ``out_every`` steps the state, its derivative, the forces and the contacts are
    written to the next row of ``d.out_y``, ``d.out_dy``, ``d.out_forces`` and
    ``d.out_touched``. Returns ``(status, rows_written)`` (also in ``d.outcome``); a
    diverged run leaves NaN in the rows it did not reach.
    """
    _gather(m, d)
    _start_contacts(m, d)
    status, written = _steps(m, d, h, n_steps, out_every)
    y = d.y
    for r in range(written, d.out_y.shape[0]):
        for i in range(y.shape[0]):
            d.out_y[r, i] = np.nan
            d.out_dy[r, i] = np.nan
        for i in range(d.out_forces.shape[1]):
            d.out_forces[r, i] = np.nan
    derive(m, d)
    d.outcome[0] = status
    d.outcome[1] = written
    return status, written


@njit(cache=True, error_model="numpy")
def derive(m, d):
    """What the output samples say beside the state, from the state, its rate and the
    shape at the output times (``d.output_table``: a row per sample, the shape table's columns).

    Writes ``d.com`` (the athlete's mass centre: position, velocity, acceleration, each x,
    y; m, m/s, m/s²), ``d.wobbling_displacement`` (each wobbling mass centre from its
    attachment, m), ``d.contact_displacement`` (each contact point: x from where it first
    touched, and its compression coordinate, m), ``d.seat`` (the implement's point: x, y,
    vx, vy; m, m/s) and ``d.grf`` (the total ground force, N). The arithmetic is that of
    the numpy expressions it replaced, operation for operation (no fast-math licence
    here), so the values are the same to the bit. Rows the run did not reach come out NaN.
    """
    y, dy, forces = d.out_y, d.out_dy, d.out_forces
    com, wob_disp, contact_disp, seat, grf = d.com, d.wobbling_displacement, d.contact_displacement, d.seat, d.grf
    nc = d.contact.shape[0]
    nw = m.wobbling_mass.shape[0]
    rigid_mass, total_mass = m.rigid_mass, m.total_mass
    for r in range(y.shape[0]):
        row = d.output_table[r]
        gx, gy, gvx, gvy, w = y[r, GX], y[r, GY], y[r, GVX], y[r, GVY], y[r, OMEGA]
        c = math.cos(y[r, THETA])
        s = math.sin(y[r, THETA])
        px, py = rigid_mass * gx, rigid_mass * gy
        vx, vy = rigid_mass * gvx, rigid_mass * gvy
        ax, ay = rigid_mass * dy[r, GVX], rigid_mass * dy[r, GVY]
        for j in range(nw):
            k = m.wobbling_state[j]
            mj = m.wobbling_mass[j]
            px, py = px + mj * y[r, k + PX], py + mj * y[r, k + PY]
            vx, vy = vx + mj * y[r, k + PVX], vy + mj * y[r, k + PVY]
            ax, ay = ax + mj * dy[r, k + PVX], ay + mj * dy[r, k + PVY]
            col = _point_column(nc + j)
            wob_disp[r, j, 0] = y[r, k + PX] - (gx + (c * row[col] - s * row[col + 1]))
            wob_disp[r, j, 1] = y[r, k + PY] - (gy + (s * row[col] + c * row[col + 1]))
        com[r, 0], com[r, 1] = px / total_mass, py / total_mass
        com[r, 2], com[r, 3] = vx / total_mass, vy / total_mass
        com[r, 4], com[r, 5] = ax / total_mass, ay / total_mass
        fx = 0.0
        fy = 0.0
        for i in range(nc):
            col = _point_column(i)
            contact_disp[r, i, 0] = gx + c * row[col] - s * row[col + 1] - d.touch_x[i]
            contact_disp[r, i, 1] = gy + s * row[col] + c * row[col + 1] - d.contact[i, L0]
            fx = fx + forces[r, FORCE * i]
            fy = fy + forces[r, FORCE * i + 1]
        grf[r, 0], grf[r, 1] = fx, fy
        col = _point_column(nc + nw)
        qx = c * row[col] - s * row[col + 1]
        qy = s * row[col] + c * row[col + 1]
        dqx = c * row[col + 2] - s * row[col + 3]
        dqy = s * row[col + 2] + c * row[col + 3]
        seat[r, 0], seat[r, 1] = gx + qx, gy + qy
        seat[r, 2], seat[r, 3] = gvx + dqx + w * -qy, gvy + dqy + w * qx
