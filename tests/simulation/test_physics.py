"""Physics tested by physics: Newton for the whole system, momentum in flight, energy
balance with the drive's work, convergence under step halving (issue 2, "Shown by").

The synthetic phase (anglesim.simulation.synthetic) has exact drive derivatives, so
every error measured here is the engine's and the integrator's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from anglesim.model.parameters import paper_parameters
from anglesim.simulation import mechanics
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.synthetic import PHASE_S, RELEASE_S, synthetic_initial_conditions

from .conftest import conservative

VARIANTS = ("PM", "HM", "TM")


def _simulator(model, drive, variant, shared, clearance_m=0.004, rate_hz=1000.0, max_step_s=1e-4):
    natural = {c.name: shared[f"{c.name}.natural_length"] for c in model.contact_points}
    ic = synthetic_initial_conditions(model, variant, drive, natural, clearance_m=clearance_m)
    return Simulator(model, variant, drive, 0.0, PHASE_S, ic, 1.0 / rate_hz, max_step_s=max_step_s)


def momentum_rate(P: np.ndarray, t: np.ndarray, kinks: np.ndarray) -> np.ndarray:
    """dP/dt at every sample by second-order differences that do not straddle a kink.

    ``kinks[i]`` is True where the force's slope may jump between samples i and i+1 (a
    point touching down or lifting off: the momentum is not twice differentiable there).
    Central differences elsewhere; three-point one-sided ones on the smooth side next to
    a kink.
    """
    dt = t[1] - t[0]
    rate = np.gradient(P, t, axis=0, edge_order=2)
    for i in range(1, len(t) - 1):
        if kinks[i - 1] or kinks[i]:
            if not kinks[i] and i + 2 < len(t) and not kinks[i + 1]:
                rate[i] = (-3 * P[i] + 4 * P[i + 1] - P[i + 2]) / (2 * dt)
            elif not kinks[i - 1] and i >= 2 and not kinks[i - 2]:
                rate[i] = (3 * P[i] - 4 * P[i - 1] + P[i - 2]) / (2 * dt)
    return rate


def newton_residual(sim, r, gravity: float) -> tuple[np.ndarray, float, np.ndarray]:
    """Each sample's largest |d(momentum)/dt - external force| (N) of athlete and ball, the
    peak vertical ground force (N), and the samples beside a touch-down or lift-off."""
    momentum = mechanics.system_momentum(sim, r)
    kinks = np.zeros(r.time_s.size, dtype=bool)
    for on in r.in_contact.values():
        kinks[:-1] |= on[1:] != on[:-1]
    dPdt = momentum_rate(momentum["linear"], r.time_s, kinks)
    external = r.grf_N - np.outer(momentum["mass"], [0.0, gravity])
    return np.abs(dPdt - external).max(axis=1), float(np.max(r.grf_N[:, 1])), kinks


@pytest.mark.parametrize("variant", VARIANTS)
def test_newton_for_the_whole_system_at_every_sample(bowler, drive, variant):
    """External force = d(momentum)/dt of athlete and ball, to 0.5 % of peak vertical force.

    The momentum is summed over bodies from the output states and differentiated by
    second-order differences at 10 kHz (every RK4 step), one-sided beside a touch-down
    or lift-off, where the force's slope jumps. Their truncation error, about dt^2/6
    (central) or dt^2/3 (one-sided) times the force's second derivative, is a few newtons;
    0.5 % of the peak is some 50 N. Athlete and ball together, because the ball's pull on
    the hand stops at release.
    """
    shared = paper_parameters(variant)
    sim = _simulator(bowler, drive, variant, shared, rate_hz=10000.0)
    r = sim.run(shared, {"ball_release_time": RELEASE_S})
    assert r.success
    error, peak, kinks = newton_residual(sim, r, bowler.gravity_m_per_s2)
    assert peak > 3 * bowler.athlete_mass_kg * 9.81  # the check is made under real load
    assert kinks.sum() >= 3  # and across the touch-downs
    assert np.all(error < 0.005 * peak), f"worst {error.max():.1f} N at t = {r.time_s[error.argmax()]:.4f} s"


@pytest.mark.parametrize("variant", VARIANTS)
def test_flight_parabola_and_constant_angular_momentum(bowler, drive, variant):
    """Clear of the ground, while the drive changes the shape and the ball is released:
    the system mass centre follows the parabola of its initial state to 1e-9 m and its
    angular momentum about the mass centre stays constant to 1e-9 of its size
    (both are conserved exactly by the equations; what remains is rounding and RK4
    error on smooth motion)."""
    shared = paper_parameters(variant)
    sim = _simulator(bowler, drive, variant, shared, clearance_m=3.0)
    r = sim.run(shared, {"ball_release_time": RELEASE_S})
    assert r.success and np.all(r.grf_N == 0.0)
    m = mechanics.system_momentum(sim, r)
    t = r.time_s - r.time_s[0]
    v0 = m["linear"][0] / m["mass"][0]
    parabola = m["mass_centre"][0] + np.outer(t, v0) - np.outer(0.5 * bowler.gravity_m_per_s2 * t**2, [0.0, 1.0])
    assert np.max(np.abs(m["mass_centre"] - parabola)) < 1e-9
    H = m["angular"]
    assert abs(H[0]) > 10.0  # the bowler is turning: a real test of conservation
    assert np.max(np.abs(H - H[0])) < 1e-9 * abs(H[0])
    # the shape does change: the trunk's rotation is not uniform
    assert np.ptp(r.trunk_angular_velocity_rad_per_s) > 1.0


@pytest.mark.parametrize("variant", VARIANTS)
def test_energy_change_equals_the_work_of_the_drive(bowler, drive, variant):
    """Dampers and contact off: mechanical energy (kinetic, gravitational, springs) changes
    by the work of the net joint moments, the driven lengths' forces and (TM) the root's
    length change, to 0.1 % of the largest kinetic energy.

    The joint loads come from the inverse-dynamics recursion (mechanics.joint_loads), not
    from the forward equations; their power is integrated by Simpson's rule at 3 kHz. The
    kinetic energy is the scale (stricter than the largest energy term, since potential
    energy's size depends only on where its zero is put).
    """
    model, shared = conservative(bowler, paper_parameters(variant))
    sim = _simulator(model, drive, variant, shared, clearance_m=3.0, rate_hz=3000.0, max_step_s=2e-5)
    r = sim.run(shared, {"ball_release_time": math.inf})  # the ball held throughout: its spring stores energy
    assert r.success
    energy = mechanics.mechanical_energy(sim, r, shared)
    loads = mechanics.joint_loads(sim, r)
    power = sum(loads.power_W.values()) + loads.deformation_power_W
    work = cumulative_simpson(power, x=r.time_s, initial=0.0)
    change = energy["total"] - energy["total"][0]
    scale = energy["kinetic"].max()
    assert np.abs(work).max() > 0.2 * scale  # the drive does substantial work
    assert np.max(np.abs(change - work)) < 1e-3 * scale
    if variant == "TM":
        assert np.abs(loads.deformation_power_W).max() > 0.0


def test_inverse_dynamics_closes_at_the_root(bowler, drive):
    """The Newton–Euler recursion from the hands and feet leaves no force or moment at the
    root (to rounding): the forward equations obey Newton and Euler for the rigid part."""
    shared = paper_parameters("TM")
    sim = _simulator(bowler, drive, "TM", shared)
    r = sim.run(shared, {"ball_release_time": RELEASE_S})
    loads = mechanics.joint_loads(sim, r)
    peak = np.max(r.grf_N[:, 1])
    assert np.abs(loads.root_residual_force_N).max() < 1e-9 * peak
    assert np.abs(loads.root_residual_moment_Nm).max() < 1e-9 * peak
    # and the front knee carries a moment of a plausible size under a 5+ BW impact
    assert 50.0 < np.abs(loads.moment_Nm["left_knee"]).max() < 5000.0


@pytest.mark.parametrize("variant", VARIANTS)
def test_convergence_under_step_halving(bowler, drive, variant):
    """Halving the step (0.1 ms to 0.05 ms) changes peak vertical force and ball release
    speed by less than 0.1 %: the default step is converged for the paper's parameters."""
    shared = paper_parameters(variant)
    sim = _simulator(bowler, drive, variant, shared, rate_hz=300.0)
    base = sim.substeps_for(shared)
    coarse = sim.run(shared, {"ball_release_time": RELEASE_S}, substeps=base)
    fine = sim.run(shared, {"ball_release_time": RELEASE_S}, substeps=2 * base)
    assert coarse.step_s == pytest.approx(2 * fine.step_s)
    assert coarse.step_s <= 1e-4

    def speed(r):
        return math.hypot(*r.ball_release_velocity_m_per_s)

    peak_change = abs(coarse.grf_N[:, 1].max() / fine.grf_N[:, 1].max() - 1)
    speed_change = abs(speed(coarse) / speed(fine) - 1)
    assert peak_change < 1e-3, peak_change
    assert speed_change < 1e-3, speed_change
