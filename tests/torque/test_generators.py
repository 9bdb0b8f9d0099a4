"""The torque generator's defining properties (Yeadon, King & Wilson 2006) and the activation ramps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.activations import (ActivationError, ActivationHistory, ActivationLayout, ActivationSet, Ramp,
                                        activation_set_from_dict, load_activations, write_activations)
from anglesim.model.strength import GAUSSIAN, QUADRATIC, SLOPE_RATIO, load_strength
from anglesim.simulation.generators import (activation_series, differential_activation, maximum_voluntary_torque,
                                            quintic_step, tetanic_torque, torque_angle_factor)

# a knee extensor of the bundled preset's order of size (N m, rad/s)
T0, TMAX, WMAX, WC = 290.0, 406.0, 25.0, 6.25


def test_tetanic_torque_at_zero_velocity_is_T0_and_vanishes_at_omega_max():
    assert tetanic_torque(0.0, T0, TMAX, WMAX, WC, SLOPE_RATIO) == pytest.approx(T0, rel=1e-14)
    assert abs(tetanic_torque(WMAX, T0, TMAX, WMAX, WC, SLOPE_RATIO)) < 1e-12 * T0
    assert tetanic_torque(1.2 * WMAX, T0, TMAX, WMAX, WC, SLOPE_RATIO) < 0.0


def test_eccentric_torque_rises_monotonically_towards_Tmax():
    omegas = -np.geomspace(1e-3, 1e7, 200)
    values = np.array([tetanic_torque(w, T0, TMAX, WMAX, WC, SLOPE_RATIO) for w in omegas])
    assert np.all(np.diff(values) > 0) and np.all(values < TMAX)
    assert values[-1] == pytest.approx(TMAX, rel=1e-6)


def test_eccentric_slope_at_zero_is_k_times_the_concentric_slope():
    d = 1e-6  # one-sided differences; their error (order d * T'') is below 1e-5 of the slope here
    concentric = (tetanic_torque(d, T0, TMAX, WMAX, WC, SLOPE_RATIO) - T0) / d
    eccentric = (T0 - tetanic_torque(-d, T0, TMAX, WMAX, WC, SLOPE_RATIO)) / d
    assert eccentric / concentric == pytest.approx(SLOPE_RATIO, rel=1e-5)
    assert concentric == pytest.approx(-T0 * (WMAX + WC) / (WMAX * WC), rel=1e-5)


def test_differential_activation_spans_amin_to_one_with_its_midpoint_at_omega_1():
    amin, wr, w1 = 0.8, 1.0, -0.5
    assert differential_activation(-1e3, amin, wr, w1) == pytest.approx(amin, abs=1e-12)
    assert differential_activation(1e3, amin, wr, w1) == pytest.approx(1.0, abs=1e-12)
    assert differential_activation(w1, amin, wr, w1) == pytest.approx(0.5 * (1 + amin), rel=1e-14)


def test_torque_angle_forms_peak_at_theta_opt_share_their_curvature_and_wrap_whole_turns():
    opt, width = -1.1, 0.7
    for form in (GAUSSIAN, QUADRATIC):
        assert torque_angle_factor(opt, opt, width, form) == 1.0
        assert torque_angle_factor(opt + 0.3, opt, width, form) == pytest.approx(
            torque_angle_factor(opt + 0.3 + 2 * math.pi, opt, width, form), rel=1e-12)
    d = 1e-4
    curv = [(torque_angle_factor(opt + d, opt, width, f) - 2 + torque_angle_factor(opt - d, opt, width, f)) / d**2
            for f in (GAUSSIAN, QUADRATIC)]
    assert curv[0] == pytest.approx(-1 / width**2, rel=1e-6) and curv[1] == pytest.approx(-1 / width**2, rel=1e-6)
    assert torque_angle_factor(opt + 1.5 * width, opt, width, QUADRATIC) == 0.0


def test_full_activation_torque_never_pulls_back_beyond_omega_max():
    p = load_strength(body_mass_kg=85.0).of("left_knee").extensor.row()
    assert maximum_voluntary_torque(p[8], 2 * p[2], p) == 0.0
    assert maximum_voluntary_torque(p[8], 0.0, p) == pytest.approx(
        p[0] * differential_activation(0.0, p[5], p[6], p[7]), rel=1e-14)


def test_quintic_ramp_joins_are_C2_and_levels_stay_within_the_ramp_ends():
    ramps = np.array([[0.01, 0.03, 1.0], [0.06, 0.02, 0.25]])
    t = np.linspace(0.0, 0.1, 2001)
    a = activation_series(t, 0.1, ramps)
    assert a.min() >= 0.1 - 1e-15 and a.max() <= 1.0 + 1e-15
    assert a[0] == 0.1 and a[-1] == pytest.approx(0.25, abs=1e-15)
    h = 1e-5
    level = 0.1
    for onset, duration, target in ramps:
        step = abs(target - level)
        # near either end of a quintic ramp |a'| <= 30 step s^2 / D and |a''| <= 60 step s / D^2
        # (s the distance from the end over D, here at most 2h/D): both vanish at the join (C2)
        s_max = 2 * h / duration
        for join in (onset, onset + duration):
            for side in (np.array([join - 2 * h, join - h, join]), np.array([join, join + h, join + 2 * h])):
                v = activation_series(side, 0.1, ramps)
                assert abs(np.diff(v)).max() / h <= 30 * step * s_max**2 / duration + 1e-9
                assert abs(np.diff(v, 2))[0] / h**2 <= 60 * step * s_max / duration**2 + 1e-5
        level = target
    mid = activation_series(np.array([0.025]), 0.1, ramps)[0]
    assert mid == pytest.approx(0.1 + 0.9 * quintic_step(0.5), rel=1e-14)


def test_activation_set_refuses_levels_outside_0_1_and_overlapping_ramps():
    with pytest.raises(ActivationError, match=r"left_knee.extensor: ramp 1 level"):
        ActivationSet({"left_knee.extensor": ActivationHistory(0.0, (Ramp(0.0, 0.01, 1.2),))})
    with pytest.raises(ActivationError, match="before ramp 1 ends"):
        ActivationSet({"left_knee.flexor": ActivationHistory(0.0, (Ramp(0.0, 0.05, 1.0), Ramp(0.03, 0.01, 0.0)))})
    with pytest.raises(ActivationError, match="must be '<joint>.extensor'"):
        ActivationSet({"left_knee.bender": ActivationHistory()})


def test_activation_file_and_search_vector_round_trip(tmp_path):
    raw = {"torque_driven": ["left_knee"],
           "left_knee": {"extensor": {"initial": 0.2, "ramps": [{"onset_s": 0.01, "duration_s": 0.03, "level": 1.0}]},
                         "flexor": {"initial": 0.05}}}
    acts = activation_set_from_dict(raw)
    back = load_activations(write_activations(acts, tmp_path / "a.toml"))
    assert back.to_dict() == raw and back.torque_driven == ("left_knee",)
    layout = ActivationLayout.for_joints(["left_knee"], n_ramps=2)
    x = layout.vector(acts)
    assert x.size == layout.size == 14 and len(layout.names()) == 14
    again = layout.activations(x)
    t = np.linspace(0, 0.1, 101)
    for g in layout.generators:
        initial, ramps = acts[g].arrays()
        i2, r2 = again[g].arrays()
        assert np.array_equal(activation_series(t, initial, ramps), activation_series(t, i2, r2))
