"""Checks of the compiled tree against other formulations: its mass matrix and forward
dynamics alone (:func:`tree_dynamics`, for biorbd) and the mechanical energy of its states
(:func:`tree_energy`, for the energy balance of :mod:`anglesim.simulation.multibody`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from anglesim.model.parameters import S5
from anglesim.simulation.generators import activations_at, joint_torques
from anglesim.simulation.multibody import (ROOT_COORDINATES, kinematics, mass_matrix, segment_point, tree_solve,
                                           work_arrays)


@njit(cache=True)
def tree_dynamics(tree, data, row, t, y, m_out, qdd_out):
    """The mass matrix and the accelerations of the tree alone (no ground, wobbling or
    ball forces; joint torques included) at state ``y``, for checks against other
    formulations: ``m_out`` (nq x nq), ``qdd_out`` (nq)."""
    nq = ROOT_COORDINATES + tree.free_segment.shape[0]
    ws = work_arrays(tree, data, nq)
    kinematics(tree, row, y, nq, ws.phi, ws.w, ws.al, ws.o)
    mass_matrix(tree, row, nq, ws.phi, ws.w, ws.al, ws.o, ws.m, ws.h, ws.jx, ws.jy, ws.com)
    for a in range(nq):
        for b in range(nq):
            m_out[a, b] = ws.m[max(a, b), min(a, b)]
    a = np.zeros(data.initial_activation.shape[0])
    activations_at(data, t, a)
    joint_torques(tree, data, ws.constants, a, row, y, nq, ws.torque, ws.act, ws.share)
    for a in range(nq):
        ws.q_force[a] = -ws.h[a]
    for j in range(tree.free_segment.shape[0]):
        ws.q_force[ROOT_COORDINATES + j] += ws.torque[j]
    tree_solve(ws.m, tree.coordinate_parent, ws.q_force, nq, qdd_out)


@njit(cache=True, error_model="numpy")
def tree_energy(tree, data, rows, y, held, out):
    """The mechanical energy of each state ``y[r]`` (with the table row ``rows[r]``), J:
    ``out[r]`` = kinetic, gravitational, elastic (the wobbling springs ``s5 |v|^4 / 4`` and
    the held ball's ``s7 |u|^2 / 2``; the ground's springs are counted in its work)."""
    nq = ROOT_COORDINATES + tree.free_segment.shape[0]
    nc = data.contact.shape[0]
    nw = tree.wobbling_mass.shape[0]
    g = tree.gravity
    ws = work_arrays(tree, data, nq)
    for r in range(y.shape[0]):
        row = rows[r]
        yr = y[r]
        kinematics(tree, row, yr, nq, ws.phi, ws.w, ws.al, ws.o)
        kinetic = 0.0
        potential = 0.0
        elastic = 0.0
        for i in range(tree.parent.shape[0]):
            px, py, vx, vy, _, _ = segment_point(tree, row, tree.com_col[i], i, ws.phi, ws.w, ws.al, ws.o)
            kinetic += 0.5 * tree.mass[i] * (vx * vx + vy * vy) + 0.5 * row[tree.inertia_col[i]] * ws.w[i] * ws.w[i]
            potential += tree.mass[i] * g * py
        base = 2 * nq
        for j in range(nw + 1):
            k = base + 4 * j
            m = tree.wobbling_mass[j] if j < nw else tree.ball_mass
            kinetic += 0.5 * m * (yr[k + 2] * yr[k + 2] + yr[k + 3] * yr[k + 3])
            potential += m * g * yr[k + 1]
            pi = nc + j
            px, py, _, _, _, _ = segment_point(tree, row, tree.point_col[pi], tree.point_segment[pi], ws.phi, ws.w,
                                                ws.al, ws.o)
            u2 = (yr[k] - px) ** 2 + (yr[k + 1] - py) ** 2
            if j < nw:
                elastic += data.wobbling[j, S5] * u2 * u2 / 4.0
            elif held[r]:
                elastic += data.ball[0] * u2 / 2.0
        out[r, 0] = kinetic
        out[r, 1] = potential
        out[r, 2] = elastic
