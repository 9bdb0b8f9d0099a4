"""The compiled inner loop: fixed-step RK4 of the free coordinates over a tabulated shape.

State vector ``y`` (all global, SI; named slices: :class:`anglesim.model.compiled.StateLayout`):
``[Gx, Gy, theta, Gvx, Gvy, thetadot]`` (mass centre of the rigid part, root orientation),
then ``[zx, zy, zvx, zvy]`` for each wobbling mass centre, then ``[bx, by, bvx, bvy]`` for
the implement (always present; a model without one carries a massless dummy that feels
no force).

The shape table holds one row per half step (the RK4 stage times) with columns
``A, Adot, Bdot`` and, for every force point, ``rho_x, rho_y, rhodot_x, rhodot_y``
(root frame, relative to G): contact points first, then wobbling attachments, then the
implement's point. The laws are in :mod:`anglesim.simulation.laws`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from anglesim.model.compiled import FORCE, POINT_STATE, ROOT_STATE  # the state layout (StateLayout)
from anglesim.model.parameters import D2, D4, D6, L0, S1, S3, S5  # the columns of the parameter arrays
from anglesim.simulation.laws import FASTMATH, foot_ground_force, implement_force, wobbling_force
# Status codes of a run.
COMPLETED, DIVERGED = 0, 1
# Beyond these the run is called diverged (a body 1 km away, or spinning at 160 rev/s).
_POSITION_LIMIT_M = 1.0e3
# The shape table's layout (module docstring): A, Adot, Bdot, then four columns a force point.
_FIRST_POINT_COLUMN = 3
_POINT_COLUMNS = 4
_ANGULAR_VELOCITY_LIMIT = 1.0e3


@njit(cache=True, inline="always")
def _point_column(k):
    """The first shape-table column of force point ``k`` (contacts, attachments, implement)."""
    return _FIRST_POINT_COLUMN + _POINT_COLUMNS * k


@njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")
def _moving_point(row, col, c, s, w):
    """A force point's position and velocity relative to G, global, from its table
    columns (root frame) and the root's orientation (cos, sin) and angular velocity."""
    rx, ry, rdx, rdy = row[col], row[col + 1], row[col + 2], row[col + 3]
    px = c * rx - s * ry
    py = s * rx + c * ry
    return px, py, c * rdx - s * rdy - w * py, s * rdx + c * rdy + w * px


@njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")
def _rhs(row, y, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
         ball_mass, s7, d8, ball_law, g, dy, forces):
    """Derivatives of the state; ``forces`` gets each contact's (Rx, Ry), each wobbling
    force on its mass, and the force on the ball (all N, global). ``wob_law`` (per mass)
    and ``ball_law`` are the readings of Eq. 5 and 6 (``laws.RADIAL``, ``laws.VECTOR``)."""
    nc = contact_params.shape[0]
    nw = wob_mass.shape[0]
    gx, gy, th, gvx, gvy, w = y[0], y[1], y[2], y[3], y[4], y[5]
    c = math.cos(th)
    s = math.sin(th)
    fx = 0.0
    fy = -rigid_mass * g
    tau = 0.0
    col = _point_column(0)
    for i in range(nc):
        px, py, vx, vy = _moving_point(row, col, c, s, w)
        col += _POINT_COLUMNS
        X = gx + px
        yc = gy + py - contact_params[i, L0]
        Rx = 0.0
        Ry = 0.0
        if yc < 0.0:
            if touched[i]:
                xt = x_touch[i]
            else:
                # touched during this step: where the compression coordinate crossed zero
                xt = x0[i] + (X - x0[i]) * yc0[i] / (yc0[i] - yc)
            Rx, Ry = foot_ground_force(yc, gvy + vy, X - xt, gvx + vx, contact_params[i, S1],
                                       contact_params[i, D2], contact_params[i, S3], contact_params[i, D4])
        forces[FORCE * i] = Rx
        forces[FORCE * i + 1] = Ry
        fx += Rx
        fy += Ry
        tau += px * Ry - py * Rx
    for j in range(nw):
        px, py, vx, vy = _moving_point(row, col, c, s, w)
        col += _POINT_COLUMNS
        k = ROOT_STATE + POINT_STATE * j
        Rx, Ry = wobbling_force(y[k] - gx - px, y[k + 1] - gy - py, y[k + 2] - gvx - vx, y[k + 3] - gvy - vy,
                                wob_params[j, S5], wob_params[j, D6], wob_law[j])
        forces[FORCE * (nc + j)] = Rx
        forces[FORCE * (nc + j) + 1] = Ry
        dy[k] = y[k + 2]
        dy[k + 1] = y[k + 3]
        dy[k + 2] = Rx / wob_mass[j]
        dy[k + 3] = Ry / wob_mass[j] - g
        fx -= Rx
        fy -= Ry
        # the reaction acts on the fixed part where the mass is (docs/model.md): in the
        # vector reading R is not along v, and the pair then turns nothing as a whole
        tau -= (y[k] - gx) * Ry - (y[k + 1] - gy) * Rx
    k = ROOT_STATE + POINT_STATE * nw
    Rx = 0.0
    Ry = 0.0
    if held:
        px, py, vx, vy = _moving_point(row, col, c, s, w)
        Rx, Ry = implement_force(y[k] - gx - px, y[k + 1] - gy - py, y[k + 2] - gvx - vx, y[k + 3] - gvy - vy, s7, d8,
                                 ball_law)
        fx -= Rx
        fy -= Ry
        tau -= (y[k] - gx) * Ry - (y[k + 1] - gy) * Rx  # on the hand where the ball is
    forces[FORCE * (nc + nw)] = Rx
    forces[FORCE * (nc + nw) + 1] = Ry
    dy[k] = y[k + 2]
    dy[k + 1] = y[k + 3]
    dy[k + 2] = Rx / ball_mass
    dy[k + 3] = Ry / ball_mass - g
    dy[0] = gvx
    dy[1] = gvy
    dy[2] = w
    dy[3] = fx / rigid_mass
    dy[4] = fy / rigid_mass
    dy[5] = (tau - row[1] * w - row[2]) / row[0]


def derivatives(row, y, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
                ball_mass, s7, d8, ball_law, g, dy, forces) -> None:
    """The state's derivatives at one instant (the kernel's own right-hand side), into
    ``dy``; ``forces`` gets each contact's force, each wobbling force on its mass and the
    force on the ball (N, global). ``row`` is one row of the shape table; ``wob_law`` and
    ``ball_law`` are the readings of Eq. 5 and 6. For checks and for the accelerations of
    a given state (:mod:`anglesim.simulation.dynamics`)."""
    _rhs(row, y, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
         ball_mass, s7, d8, ball_law, g, dy, forces)


@njit(cache=True, error_model="numpy")
def _interpolate_row(table, s, out):
    """The shape at fractional row ``s``: degree-5 Lagrange interpolation on 6 rows.

    The rows are half a step apart and the shape is smooth, so the interpolation error
    (of order (h/2)^6 times the sixth derivative) is far below the integration error.
    """
    n = table.shape[0]
    base = int(math.floor(s)) - 2
    if base < 0:
        base = 0
    if base > n - 6:
        base = n - 6
    for c in range(table.shape[1]):
        out[c] = 0.0
    for i in range(6):
        wi = 1.0
        for j in range(6):
            if j != i:
                wi *= (s - (base + j)) / (i - j)
        for c in range(table.shape[1]):
            out[c] += wi * table[base + i, c]


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _rk4_step(r0, r_mid, r1, h, y, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass,
              rigid_mass, ball_mass, s7, d8, ball_law, g, k1, k2, k3, k4, tmp, forces, k1_ready):
    """One RK4 step; ``k1_ready``: ``k1`` already holds the derivative at ``(r0, y)``."""
    n = y.shape[0]
    if not k1_ready:
        _rhs(r0, y, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
             ball_mass, s7, d8, ball_law, g, k1, forces)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _rhs(r_mid, tmp, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
         ball_mass, s7, d8, ball_law, g, k2, forces)
    for i in range(n):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    _rhs(r_mid, tmp, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
         ball_mass, s7, d8, ball_law, g, k3, forces)
    for i in range(n):
        tmp[i] = y[i] + h * k3[i]
    _rhs(r1, tmp, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass, rigid_mass,
         ball_mass, s7, d8, ball_law, g, k4, forces)
    for i in range(n):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, error_model="numpy", inline="always")
def _contact_coordinates(row, y, contact_params, i, c, s):
    """Global X of contact point ``i`` and its compression coordinate, given the root's
    orientation (cos, sin)."""
    col = _point_column(i)
    px = c * row[col] - s * row[col + 1]
    py = s * row[col] + c * row[col + 1]
    return y[0] + px, y[1] + py - contact_params[i, L0]


@njit(cache=True, nogil=True, error_model="numpy")
def integrate(table, h, n_steps, out_every, y0, contact_params, wob_params, wob_law, wob_mass, rigid_mass, ball_mass,
              s7, d8, ball_law, release_offset, g, out_y, out_dy, out_forces, out_touched, touch_x, touch_time, contact_starts):
    """Integrate from row 0 for ``n_steps`` steps of ``h`` seconds.

    ``release_offset`` is the ball release time from the first row, s. Every
    ``out_every`` steps the state, its derivative and the forces are written to the
    next row of ``out_y``, ``out_dy``, ``out_forces`` and ``out_touched``. Returns
    ``(status, rows_written)``; a diverged run leaves NaN in the rows it did not reach.
    """
    n = y0.shape[0]
    nc = contact_params.shape[0]
    y = y0.copy()
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    forces = np.empty(out_forces.shape[1])
    touched = np.zeros(nc, dtype=np.bool_)
    in_contact = np.zeros(nc, dtype=np.bool_)
    x_touch = np.zeros(nc)
    x0 = np.zeros(nc)
    yc0 = np.zeros(nc)
    row_a = np.empty(table.shape[1])
    row_b = np.empty(table.shape[1])
    row_c = np.empty(table.shape[1])
    for i in range(nc):
        touch_x[i] = np.nan
        touch_time[i] = np.nan
        contact_starts[i] = 0
        X, yc = _contact_coordinates(table[0], y, contact_params, i, math.cos(y[2]), math.sin(y[2]))
        x0[i], yc0[i] = X, yc
        if yc < 0.0:  # already compressed at the start: it touched here
            touched[i] = True
            in_contact[i] = True
            x_touch[i] = X
            touch_x[i] = X
            touch_time[i] = 0.0
            contact_starts[i] = 1
    n_out = out_y.shape[0]
    written = 0
    status = COMPLETED
    for step in range(n_steps + 1):
        t = step * h
        k1_ready = False
        if step % out_every == 0 and written < n_out:
            held = t < release_offset
            _rhs(table[2 * step], y, held, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass,
                 rigid_mass, ball_mass, s7, d8, ball_law, g, k1, forces)
            for i in range(n):
                out_y[written, i] = y[i]
                out_dy[written, i] = k1[i]
            for i in range(forces.shape[0]):
                out_forces[written, i] = forces[i]
            for i in range(nc):
                out_touched[written, i] = in_contact[i]
            written += 1
            k1_ready = True  # the output's derivative is the step's first stage
        if step == n_steps:
            break
        t_next = t + h
        if t < release_offset < t_next:
            # split the step at release so that the ball's force switches off exactly then
            h1 = release_offset - t
            s0 = 2.0 * step
            _interpolate_row(table, s0 + h1 / h, row_a)
            _interpolate_row(table, s0 + 2.0 * h1 / h, row_b)
            _rk4_step(table[2 * step], row_a, row_b, h1, y, True, contact_params, touched, x_touch, x0, yc0,
                      wob_params, wob_law, wob_mass, rigid_mass, ball_mass, s7, d8, ball_law, g, k1, k2, k3, k4, tmp,
                      forces, k1_ready)
            h2 = h - h1
            _interpolate_row(table, s0 + 2.0 * h1 / h + h2 / h, row_c)
            _rk4_step(row_b, row_c, table[2 * step + 2], h2, y, False, contact_params, touched, x_touch, x0,
                      yc0, wob_params, wob_law, wob_mass, rigid_mass, ball_mass, s7, d8, ball_law, g, k1, k2, k3, k4,
                      tmp, forces, False)
        else:
            _rk4_step(table[2 * step], table[2 * step + 1], table[2 * step + 2], h, y,
                      t < release_offset, contact_params, touched, x_touch, x0, yc0, wob_params, wob_law, wob_mass,
                      rigid_mass, ball_mass, s7, d8, ball_law, g, k1, k2, k3, k4, tmp, forces, k1_ready)
        ok = True
        for i in range(n):
            if not math.isfinite(y[i]) or abs(y[i]) > _POSITION_LIMIT_M:
                ok = False
        if abs(y[5]) > _ANGULAR_VELOCITY_LIMIT:
            ok = False
        if not ok:
            status = DIVERGED
            break
        c = math.cos(y[2])
        s = math.sin(y[2])
        for i in range(nc):
            X, yc = _contact_coordinates(table[2 * step + 2], y, contact_params, i, c, s)
            if yc < 0.0 and not touched[i]:
                f = yc0[i] / (yc0[i] - yc)
                touched[i] = True
                x_touch[i] = x0[i] + (X - x0[i]) * f
                touch_x[i] = x_touch[i]
                touch_time[i] = t + f * h
            now = touched[i] and yc < 0.0
            if now and not in_contact[i]:
                contact_starts[i] += 1
            in_contact[i] = now
            x0[i], yc0[i] = X, yc  # where the next step starts
    for r in range(written, n_out):
        for i in range(n):
            out_y[r, i] = np.nan
            out_dy[r, i] = np.nan
        for i in range(out_forces.shape[1]):
            out_forces[r, i] = np.nan
    return status, written


@njit(cache=True, error_model="numpy")  # a few microseconds: keeping the GIL spares a wait for it
def derive(out_table, y, dy, forces, nc, natural_length, touch_x, wob_mass, rigid_mass, total_mass, com, wob_disp,
           contact_disp, seat, grf):
    """What the output samples say beside the state, from the state, its rate and the
    shape at the output times (``out_table``: a row per sample, the shape table's columns).

    Writes ``com`` (the athlete's mass centre: position, velocity, acceleration, each x, y;
    m, m/s, m/s²), ``wob_disp`` (each wobbling mass centre from its attachment, m),
    ``contact_disp`` (each contact point: x from where it first touched, and its
    compression coordinate, m), ``seat`` (the implement's point: x, y, vx, vy; m, m/s)
    and ``grf`` (the total ground force, N). The arithmetic is that of the numpy
    expressions it replaced, operation for operation (no fast-math licence here), so the
    values are the same to the bit. Rows the run did not reach come out NaN.
    """
    nw = wob_mass.shape[0]
    for r in range(y.shape[0]):
        row = out_table[r]
        gx, gy, gvx, gvy, w = y[r, 0], y[r, 1], y[r, 3], y[r, 4], y[r, 5]
        c = math.cos(y[r, 2])
        s = math.sin(y[r, 2])
        px, py = rigid_mass * gx, rigid_mass * gy
        vx, vy = rigid_mass * gvx, rigid_mass * gvy
        ax, ay = rigid_mass * dy[r, 3], rigid_mass * dy[r, 4]
        for j in range(nw):
            k = ROOT_STATE + POINT_STATE * j
            m = wob_mass[j]
            px, py = px + m * y[r, k], py + m * y[r, k + 1]
            vx, vy = vx + m * y[r, k + 2], vy + m * y[r, k + 3]
            ax, ay = ax + m * dy[r, k + 2], ay + m * dy[r, k + 3]
            col = _point_column(nc + j)
            wob_disp[r, j, 0] = y[r, k] - (gx + (c * row[col] - s * row[col + 1]))
            wob_disp[r, j, 1] = y[r, k + 1] - (gy + (s * row[col] + c * row[col + 1]))
        com[r, 0], com[r, 1] = px / total_mass, py / total_mass
        com[r, 2], com[r, 3] = vx / total_mass, vy / total_mass
        com[r, 4], com[r, 5] = ax / total_mass, ay / total_mass
        fx = 0.0
        fy = 0.0
        for i in range(nc):
            col = _point_column(i)
            contact_disp[r, i, 0] = gx + c * row[col] - s * row[col + 1] - touch_x[i]
            contact_disp[r, i, 1] = gy + s * row[col] + c * row[col + 1] - natural_length[i]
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
