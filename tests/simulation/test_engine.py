"""The engine's behaviour: release, touch-down, divergence, batches, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.drive import FunctionDrive
from anglesim.model.parameters import paper_parameters
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.synthetic import PHASE_S, RELEASE_S, synthetic_initial_conditions


def _sim(model, drive, variant="TM", rate_hz=300.0, t_end=PHASE_S, shared=None):
    shared = shared or paper_parameters(variant)
    natural = {c.name: shared[f"{c.name}.natural_length"] for c in model.contact_points}
    ic = synthetic_initial_conditions(model, variant, drive, natural)
    return Simulator(model, variant, drive, 0.0, t_end, ic, 1.0 / rate_hz)


def test_after_release_the_ball_flies_freely(bowler, drive):
    sim = _sim(bowler, drive)
    r = sim.run(paper_parameters("TM"), {"ball_release_time": RELEASE_S})
    after = r.time_s > RELEASE_S
    assert after.sum() > 5
    v_r = r.ball_release_velocity_m_per_s
    expected = v_r + np.outer(r.time_s[after] - RELEASE_S, [0.0, -bowler.gravity_m_per_s2])
    assert np.allclose(r.ball_velocity_m_per_s[after], expected, rtol=0, atol=1e-9)
    assert np.all(r.ball_force_N[after] == 0.0)
    held = (r.time_s > 0.0) & (r.time_s < RELEASE_S - 0.01)  # at t = 0 the ball sits at its point
    assert np.all(np.abs(r.ball_force_N[held]).sum(axis=1) > 0.0)


def test_release_is_exact_within_a_step(bowler, drive):
    """The step is split at release: the release velocity varies smoothly with the release
    time, not in jumps of one step (0.1 ms)."""
    sim = _sim(bowler, drive)
    p = paper_parameters("TM")
    h = sim.output_interval_s / sim.substeps_for(p)
    times = RELEASE_S + h * np.linspace(0.0, 2.0, 9)
    speeds = np.array([math.hypot(*sim.run(p, {"ball_release_time": t}).ball_release_velocity_m_per_s)
                       for t in times])
    steps = np.diff(speeds)
    assert np.all(np.abs(steps) > 0.0)  # it moves with every quarter step
    assert np.max(np.abs(np.diff(steps))) < 0.2 * np.max(np.abs(steps))  # and smoothly


def test_touch_down_is_located_within_the_step(bowler, drive):
    sim = _sim(bowler, drive)
    r = sim.run(paper_parameters("TM"), {"ball_release_time": RELEASE_S})
    for name, t_touch in r.touch_down_time_s.items():
        assert 0.0 < t_touch < PHASE_S
        assert r.contact_starts[name] == 1
        i = np.searchsorted(r.time_s, t_touch)
        assert not r.in_contact[name][i - 1] and r.in_contact[name][i]
        # zero horizontal displacement at touch-down, by construction of x
        d = r.contact_displacement_m[name]
        assert abs(d[i, 0]) < 0.02


def test_a_step_too_large_diverges_into_a_clear_result_not_a_crash(bowler, drive):
    sim = _sim(bowler, drive)
    r = sim.run(paper_parameters("TM"), {"ball_release_time": RELEASE_S}, substeps=1)  # h = 3.3 ms
    assert not r.success
    assert r.message.startswith("diverged at t = ")
    assert np.isnan(r.com_position_m[-1]).all()


def test_the_step_follows_the_stiffest_damper(bowler, drive):
    sim = _sim(bowler, drive)
    p = paper_parameters("TM")
    base = sim.substeps_for(p)
    stiff = dict(p, **{"shank.wobbling_damping": 50 * p["shank.wobbling_damping"]})
    assert sim.substeps_for(stiff) > base
    assert sim.run(stiff, {"ball_release_time": RELEASE_S}).success


def _same(a, b) -> None:
    """Two results equal to the bit in every series and value."""
    for name, x in vars(a).items():
        y = getattr(b, name)
        if isinstance(x, dict):
            assert x.keys() == y.keys(), name
            for key in x:
                assert np.array_equal(x[key], y[key], equal_nan=True), f"{name}[{key}]"
        elif isinstance(x, np.ndarray):
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert x == y or (x != x and y != y), name


@pytest.fixture
def threads():
    """Runs the test body at 1 and at every available thread (restores numba's count)."""
    import numba

    before = numba.get_num_threads()
    yield sorted({1, numba.config.NUMBA_NUM_THREADS})
    numba.set_num_threads(before)


def test_many_parameter_sets_at_once_equal_one_at_a_time_bit_for_bit(bowler, drive, threads):
    """The threads share out whole simulations, each the serial compiled call: no tolerance,
    whatever the number of threads, with sets that need different steps in one batch."""
    import numba

    sim = _sim(bowler, drive)
    base = paper_parameters("TM")
    sets = [dict(base, **{"toe.vertical_stiffness": base["toe.vertical_stiffness"] * f,
                          "shank.wobbling_damping": base["shank.wobbling_damping"] * f ** 3})
            for f in (0.8, 1.0, 1.3, 4.0)]
    trials = [{"ball_release_time": RELEASE_S + dt, "initial_com_velocity_x": 4.5 + dt * 10}
              for dt in (0, .002, .004, .006)]
    assert len({sim.substeps_for(s) for s in sets}) > 1
    for n in threads:
        numba.set_num_threads(n)
        for s, t, many in zip(sets, trials, sim.run_many(sets, trials), strict=True):
            _same(many, sim.run(s, t))


def test_a_group_runs_several_trials_bit_for_bit(bowler, drive, threads):
    """Tasks of trials with different phases and output rates in one group: each is its
    trial's own serial run, in the order asked."""
    import numba

    from anglesim.simulation.simulate import SimulatorGroup

    sims = [_sim(bowler, drive), _sim(bowler, drive, rate_hz=250.0, t_end=0.12)]
    group = SimulatorGroup(sims)
    base = paper_parameters("TM")
    stiff = dict(base, **{"heel.vertical_stiffness": 2 * base["heel.vertical_stiffness"]})
    tasks = [(i, s, {"ball_release_time": RELEASE_S - 0.01 * i}) for s in (base, stiff) for i in (1, 0)]
    try:
        for n in threads:
            numba.set_num_threads(n)
            for (i, s, t), r in zip(tasks, group.run(tasks), strict=True):
                _same(r, sims[i].run(s, t))
    finally:
        group.close()


def test_a_group_refuses_simulators_of_different_variants(bowler, drive):
    from anglesim.simulation.simulate import SimulatorGroup

    with pytest.raises(ValueError, match="one model and variant"):
        SimulatorGroup([_sim(bowler, drive), _sim(bowler, drive, variant="PM")])


def test_the_compiled_derived_outputs_are_the_numpy_formulas(bowler, drive):
    """The mass centre, the displacements, the seat and the total force the compiled code
    derives from the state equal, to the bit, the numpy expressions of the model (one
    operation after another, in the same order)."""
    sim = _sim(bowler, drive)
    shared, trial = paper_parameters("TM"), {"ball_release_time": RELEASE_S}
    r = sim.run(shared, trial)
    # where each point first touched
    touch_x = sim._simulate(sim.prepare(sim.compiled.parameters.vector(shared), trial)).touch_x
    y, dy, at, sh = r.state, r.state_rate, sim.compiled.state, sim.output_shape
    G, Gv = y[:, at.root_position], y[:, at.root_velocity]
    th, w = y[:, at.root_orientation], y[:, at.root_angular_velocity]
    cos, sin = np.cos(th), np.sin(th)
    com, com_v, com_a = sim.rigid_mass * G, sim.rigid_mass * Gv, sim.rigid_mass * dy[:, at.root_velocity]
    for j, (wm, m) in enumerate(zip(bowler.wobbling_masses, sim.wobbling_mass)):
        z = y[:, at.wobbling_position(j)]
        com, com_v = com + m * z, com_v + m * y[:, at.wobbling_velocity(j)]
        com_a = com_a + m * dy[:, at.wobbling_velocity(j)]
        p = sh.points[f"attachment:{wm.name}"][0]
        attach = G + np.stack([cos * p[:, 0] - sin * p[:, 1], sin * p[:, 0] + cos * p[:, 1]], -1)
        assert np.array_equal(r.wobbling_displacement_m[wm.name], z - attach), wm.name
    total = sim.rigid_mass + sim.wobbling_mass.sum()
    assert np.array_equal(r.com_position_m, com / total)
    assert np.array_equal(r.com_velocity_m_per_s, com_v / total)
    assert np.array_equal(r.com_acceleration_m_per_s2, com_a / total)
    for i, c in enumerate(bowler.contact_points):
        p = sh.points[f"contact:{c.name}"][0]
        X = G[:, 0] + cos * p[:, 0] - sin * p[:, 1]
        Y = G[:, 1] + sin * p[:, 0] + cos * p[:, 1]
        natural = paper_parameters("TM")[f"{c.name}.natural_length"]
        assert np.array_equal(r.contact_displacement_m[c.name][:, 0], X - touch_x[i])
        assert np.array_equal(r.contact_displacement_m[c.name][:, 1], Y - natural)
    assert np.array_equal(r.grf_N, sum(r.contact_grf_N.values()))
    rho, drho, _ = sh.points["implement"]
    p = np.stack([cos * rho[:, 0] - sin * rho[:, 1], sin * rho[:, 0] + cos * rho[:, 1]], -1)
    dp = np.stack([cos * drho[:, 0] - sin * drho[:, 1], sin * drho[:, 0] + cos * drho[:, 1]], -1)
    assert np.array_equal(r.ball_seat_position_m, G + p)
    assert np.array_equal(r.ball_seat_velocity_m_per_s, Gv + dp + w[:, None] * np.stack([-p[:, 1], p[:, 0]], -1))


def test_initial_conditions_are_the_athletes(bowler, drive):
    sim = _sim(bowler, drive)
    r = sim.run(paper_parameters("TM"), {"initial_com_velocity_x": 5.1, "initial_com_velocity_y": -0.7,
                                         "initial_trunk_angular_velocity": -4.0, "ball_release_time": RELEASE_S})
    assert r.com_position_m[0] == pytest.approx(sim.initial.com_position_m, abs=1e-12)
    assert r.com_velocity_m_per_s[0] == pytest.approx([5.1, -0.7], abs=1e-12)
    assert r.trunk_angular_velocity_rad_per_s[0] == pytest.approx(-4.0)
    assert all(np.linalg.norm(d[0]) < 1e-12 for d in r.wobbling_displacement_m.values())
    assert r.athlete_mass_kg == pytest.approx(bowler.athlete_mass_kg)


def test_a_drive_that_does_not_cover_the_phase_is_refused(bowler, drive):
    short = FunctionDrive(drive.functions, 0.0, 0.05)
    with pytest.raises(ValueError, match="covers 0.0000-0.0500 s, not the simulated phase 0.0000-0.1500 s"):
        _sim(bowler, short)
    partial = FunctionDrive({k: f for k, f in drive.functions.items() if k != "angle:left_knee"}, -0.01, 0.16)
    with pytest.raises(ValueError, match="no channel angle:left_knee"):
        _sim(bowler, partial)


def test_unknown_per_trial_value_is_refused(bowler, drive):
    sim = _sim(bowler, drive)
    with pytest.raises(ValueError, match="unknown per-trial value\\(s\\) 'release'"):
        sim.run(paper_parameters("TM"), {"release": 0.1})


def test_a_run_of_a_model_with_a_ball_must_say_when_it_is_released(bowler, drive):
    sim = _sim(bowler, drive)  # built without a trial's recorded values
    with pytest.raises(ValueError, match="no ball release time"):
        sim.run(paper_parameters("TM"))
    held = sim.run(paper_parameters("TM"), {"ball_release_time": math.inf})
    assert "held throughout" in held.message and not np.isfinite(held.ball_release_velocity_m_per_s).any()
