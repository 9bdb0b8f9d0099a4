"""The torque-driven kernel's shortcuts against what they replace: the activations tabulated
once a run against the activation law at each stage's time, and the composite bodies (the
segments lumped per table row into the nearest torque-driven joint's child or the root)
against a body per segment: mass matrix, bias, force points and a whole run."""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest

from anglesim.model.activations import load_activations
from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.model.strength import GENERATOR_COLUMNS
from anglesim.simulation import multibody
from anglesim.simulation.generators import activation, stage_activations
from anglesim.simulation.torque import TorqueSimulator
from anglesim.simulation.trials import load_trial
from anglesim.simulation.tree import compile_tree, tree_table

ACTIVATIONS = resources.files("anglesim") / "data" / "activations" / "fast_bowler_front_leg_arm.toml"


@pytest.fixture(scope="module")
def bowler():
    acts = load_activations(ACTIVATIONS)
    return acts, TorqueSimulator.for_trial(load_model(), "TM", load_trial("reference:1"),
                                           torque_driven=acts.torque_driven)


def test_tabulated_activations_are_the_law_at_each_stage_time(bowler):
    acts, tsim = bowler
    initial, ramps, counts = tsim.activation_arrays(acts)
    h, n_steps = 0.98e-4, 1462
    table = np.empty((2 * n_steps + 1, initial.size))
    stage_activations(h, n_steps, initial, ramps, counts, table)
    for r in range(table.shape[0]):
        t = (r // 2) * h + (0.5 * h if r % 2 else 0.0)
        for g in range(initial.size):
            assert abs(table[r, g] - activation(t, initial[g], ramps[g], counts[g])) <= 1e-15
    assert np.ptp(table, axis=0).max() > 0.5  # the ramps move within the phase


def _bodies(layout, table, r, y, nq):
    tree = layout.tree
    nw = tree.wobbling_mass.size
    data = multibody.TreeData(table, np.zeros((3, 5)), np.zeros((nw, 2)), np.zeros(3),
                              np.zeros((0, GENERATOR_COLUMNS)), np.ones(nq - 3), np.zeros(0), np.zeros((0, 1, 3)),
                              np.zeros(0, dtype=np.int64), np.zeros(2), -1)
    ws = multibody.work_arrays(tree, data, nq)
    multibody.kinematics(tree, table[r], y, nq, ws.phi, ws.w, ws.al, ws.o)
    multibody.mass_matrix(tree, table[r], nq, ws.phi, ws.w, ws.al, ws.o, ws.m, ws.h, ws.jx, ws.jy, ws.com)
    points = np.array([multibody.segment_point(tree, table[r], tree.point_col[p], tree.point_segment[p], ws.phi, ws.w,
                                               ws.al, ws.o) for p in range(tree.point_col.size)])
    spin = np.array([ws.w[s] + (table[r, c] if c >= 0 else 0.0) for s, c in zip(tree.point_segment,
                                                                              tree.point_rate_col)])
    m = np.tril(ws.m)
    return m + np.tril(m, -1).T, ws.h.copy(), ws.com.copy(), points, spin


def test_composite_bodies_have_the_segments_mass_matrix_bias_and_points(bowler):
    _, tsim = bowler
    model, sim = tsim.model, tsim.angle
    segments, composite = compile_tree(model, "TM", composite=False), compile_tree(model, "TM")
    assert composite.tree.parent.size < segments.tree.parent.size  # some were lumped
    t = np.linspace(sim.t_start, sim.t_end, 5)
    tables = [np.ascontiguousarray(tree_table(model, "TM", lay, sim.drive, t)) for lay in (segments, composite)]
    rng = np.random.default_rng(11)
    nq = segments.n_coordinates
    for r in range(t.size):
        y = np.zeros(2 * nq + 4 * (segments.tree.wobbling_mass.size + 1) + multibody.WORK_STATES)
        y[:nq] = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi, nq - 2)]
        y[nq:2 * nq] = rng.uniform(-5.0, 5.0, nq)
        for a, b in zip(_bodies(segments, tables[0], r, y, nq), _bodies(composite, tables[1], r, y, nq)):
            # the same sums in another grouping: rounding only (1e-16 observed)
            assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()


def test_a_run_on_composite_bodies_is_the_run_on_a_body_per_segment(bowler):
    acts, tsim = bowler
    shared = paper_parameters("TM")
    composite = tsim.run(acts, shared)
    tsim.layout = compile_tree(tsim.model, "TM", composite=False)
    tsim._tables.clear()
    try:
        segments = tsim.run(acts, shared)
    finally:
        tsim.layout = compile_tree(tsim.model, "TM")
        tsim._tables.clear()
    assert composite.success and segments.success
    # rounding grown over 1462 steps of a stiff system; a wrong inertia or bias term moves the
    # angles by degrees
    for j in tsim.free_joints:
        assert np.abs(composite.joint_angle_rad[j] - segments.joint_angle_rad[j]).max() < 1e-9
    assert np.abs(composite.grf_N - segments.grf_N).max() < 1e-6 * np.abs(segments.grf_N).max()
