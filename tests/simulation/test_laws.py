"""The viscoelastic laws against hand computations of paper Eq. 1, 2, 5 and 6."""

from __future__ import annotations

import math

import pytest

from anglesim.simulation.laws import RADIAL, VECTOR, foot_ground_force, implement_force, wobbling_force


def test_foot_ground_force_is_eq_1_and_2():
    # 2 cm compressed, moving down at 0.5 m/s, 1 cm slid forward moving at 0.2 m/s
    y, ydot, x, xdot = -0.02, -0.5, 0.01, 0.2
    s1, d2, s3, d4 = 30000.0, 8000.0, 15.0, 0.2
    ry = -s1 * y - d2 * ydot * abs(y)  # 600 + 80 = 680 N
    rx = (-s3 * x - d4 * xdot) * ry  # (-0.15 - 0.04) * 680 = -129.2 N
    assert foot_ground_force(y, ydot, x, xdot, s1, d2, s3, d4) == pytest.approx((rx, ry), rel=1e-14)
    assert ry == pytest.approx(680.0) and rx == pytest.approx(-129.2)


def test_no_ground_force_out_of_contact_and_the_ground_never_pulls():
    assert foot_ground_force(0.001, -1.0, 0.0, 0.0, 3e4, 8e3, 15.0, 0.2) == (0.0, 0.0)
    assert foot_ground_force(0.0, -1.0, 0.0, 0.0, 3e4, 8e3, 15.0, 0.2) == (0.0, 0.0)
    # lifting off fast from a shallow compression: the damper would pull; the ground does not
    assert foot_ground_force(-0.001, 10.0, 0.0, 0.0, 3e4, 8e3, 15.0, 0.2) == (0.0, 0.0)


def test_wobbling_force_is_eq_5_with_the_rate_of_the_distance():
    vx, vy, vdx, vdy = 0.03, -0.04, 0.1, 0.2  # |v| = 0.05 m
    s5, d6 = 2000.0, 700.0
    r = 0.05
    rdot = (vx * vdx + vy * vdy) / r  # (0.003 - 0.008) / 0.05 = -0.1 m/s
    magnitude = -(s5 * r**3 + d6 * rdot)  # -(0.25 - 70) = 69.75 N, away from the attachment
    fx, fy = wobbling_force(vx, vy, vdx, vdy, s5, d6, RADIAL)
    assert (fx, fy) == pytest.approx((magnitude * vx / r, magnitude * vy / r), rel=1e-14)
    assert math.hypot(fx, fy) == pytest.approx(69.75)


def test_wobbling_force_in_the_vector_reading_damps_the_whole_relative_velocity():
    vx, vy, vdx, vdy = 0.03, -0.04, 0.1, 0.2
    s5, d6 = 2000.0, 700.0
    # spring s5 |v|^3 v_hat = s5 |v|^2 v = 2000 * 0.0025 * v = 5 v; damper 700 * vdot
    fx, fy = wobbling_force(vx, vy, vdx, vdy, s5, d6, VECTOR)
    assert (fx, fy) == pytest.approx((-5.0 * vx - 70.0, -5.0 * vy - 140.0), rel=1e-14)
    # motion across v is damped too (the radial reading leaves it free)
    across = wobbling_force(0.05, 0.0, 0.0, 1.0, s5, d6, VECTOR)
    assert across[1] == pytest.approx(-700.0)
    assert wobbling_force(0.05, 0.0, 0.0, 1.0, s5, d6, RADIAL)[1] == pytest.approx(0.0, abs=1e-12)


def test_implement_force_is_eq_6_in_both_readings():
    fx, fy = implement_force(0.0, 0.002, 0.0, 0.5, 1000.0, 1000.0, RADIAL)
    assert (fx, fy) == pytest.approx((0.0, -(1000.0 * 0.002 + 1000.0 * 0.5)))
    assert implement_force(0.0, 0.0, 3.0, 4.0, 1000.0, 1000.0, RADIAL) == (0.0, 0.0)
    # vector: -s7 u - d8 udot, continuous at u = 0
    assert implement_force(0.01, 0.002, 0.3, 0.5, 1000.0, 1000.0, VECTOR) == pytest.approx((-310.0, -502.0))
    assert implement_force(0.0, 0.0, 3.0, 4.0, 1000.0, 1000.0, VECTOR) == pytest.approx((-3000.0, -4000.0))
