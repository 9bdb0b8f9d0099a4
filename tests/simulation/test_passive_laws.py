"""Passive dampers (Eq. 5 and 6 do no positive work) and a foot that lands again (its
horizontal spring anchored where it lands), on the bundled trials with Table 2's values."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from anglesim.model.parameters import D4, S3, paper_parameters
from anglesim.simulation.mechanics import point_motion
from anglesim.simulation.simulate import Simulator

VARIANTS = ("PM", "HM", "TM")


def _host_point(sim: Simulator, key: str):
    """A shape point (relative to G) as point_motion wants it: relative to the root origin."""
    sh = sim.output_shape
    return tuple(v + G for v, G in zip(sh.points[key], sh.G))


def _damper_powers(sim: Simulator, r) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """For each wobbling mass and the held ball: the power of its damper's pair (W) on the
    rate the host segment sees, and on the global rate of the offset, at every sample.

    Independent of the engine's law code: the force on the mass is its mass times its
    acceleration plus its weight (the ball's is the result's), the spring's share is
    ``-s |u|^(n-1) u`` and the damper's the rest; the pair's power is the force on the mass
    dotted with its velocity relative to the host's material point where it is."""
    model, at, sh = sim.model, sim.compiled.state, sim.output_shape
    y, dy, g = r.state, r.state_rate, model.gravity_m_per_s2
    omega_root = y[:, at.root_angular_velocity]
    shared = paper_parameters(sim.variant)
    bodies = [(w.name, w.segment, f"attachment:{w.name}", at.wobbling_position(j), at.wobbling_velocity(j),
               sim.wobbling_mass[j] * (dy[:, at.wobbling_velocity(j)] + [0.0, g]),
               shared[f"{w.group}.wobbling_stiffness"], 3, np.ones(y.shape[0], bool))
              for j, w in enumerate(model.wobbling_masses)]
    imp = model.implement
    bodies.append(("ball", imp.segment, "implement", at.ball_position, at.ball_velocity, r.ball_force_N,
                   imp.stiffness_N_per_m, 1, r.time_s < r.ball_release_time_s))
    out = {}
    for name, segment, key, pos, vel, force, stiffness, n, on in bodies:
        host = point_motion(sim, r, _host_point(sim, key))
        u = y[:, pos] - host.position
        udot = y[:, vel] - host.velocity
        omega = omega_root + sh.angles[segment][1]
        seen = udot - omega[:, None] * np.stack([-u[:, 1], u[:, 0]], -1)
        spring = -stiffness * np.linalg.norm(u, axis=1)[:, None] ** (n - 1) * u
        damper = force - spring
        out[name] = (np.where(on, (damper * seen).sum(1), 0.0), np.where(on, (damper * udot).sum(1), 0.0))
    return out


@pytest.mark.parametrize("variant", VARIANTS)
def test_dampers_never_do_positive_work(bowler, reference_recordings, variant):
    """At every sample of every bundled trial, each damper's power is at most rounding
    (1e-9 of the largest damper power of the run) above zero; measured on the global rate
    of the offset instead (the old law's rate), the same forces put energy in somewhere,
    so the check sees the frame."""
    shared = paper_parameters(variant)
    positive_on_global_rate = 0
    for trial in reference_recordings:
        sim = Simulator.for_trial(bowler, variant, trial)
        r = sim.run(shared, trial.values)
        assert r.success, r.message
        for name, (seen, global_rate) in _damper_powers(sim, r).items():
            scale = np.abs(seen).max()
            assert scale > 0.0, (trial.name, name)
            assert seen.max() <= 1e-9 * scale, (trial.name, name, seen.max(), scale)
            positive_on_global_rate += global_rate.max() > 1e-6 * scale
    assert positive_on_global_rate > 0


def test_a_point_that_lands_again_is_anchored_where_it_lands(bowler, reference_recordings):
    """TM with Table 2's values on the first bundled trial, its initial vertical velocity
    0.6 m/s less downward (the bundled deliveries' loaded feet land once; so started, the
    heel lands, leaves and lands again), sampled at every step: a point touches down twice; after each touch-down its horizontal force stays within
    the spring's reach of where it landed that time, ``|Rx| <= (s3 |X - X_land| + d4
    |Xdot|) Ry`` (Eq. 2), where the first landing's anchor would not hold it; and the
    run says it bounced (the score's penalty counts every landing)."""
    trial = reference_recordings[0]
    model = bowler
    base = Simulator.for_trial(model, "TM", trial)
    shared = paper_parameters("TM")
    step = base.output_interval_s / base.substeps_for(shared)
    sim = Simulator.for_trial(model, "TM", trial, output_interval_s=step)
    values = replace(trial.values, initial_com_velocity_y=trial.values.initial_com_velocity_y + 0.6)
    r = sim.run(shared, values)
    assert r.success and r.step_s == pytest.approx(step)
    assert r.scored_series().bounced
    schema = sim.compiled.parameters
    landed_again = 0
    for i, c in enumerate(model.contact_points):
        contact = sim.kernel.contact_parameter[i]
        s3, d4 = (schema.vector(shared)[contact[k]] for k in (S3, D4))
        on = r.in_contact[c.name]
        landings = np.flatnonzero(on[1:] & ~on[:-1]) + 1
        assert r.contact_starts[c.name] == len(landings) + on[0]
        x, yc = r.contact_displacement_m[c.name][:, 0], r.contact_displacement_m[c.name][:, 1]  # x from the first
        xdot = point_motion(sim, r, _host_point(sim, f"contact:{c.name}")).velocity[:, 0]
        Rx, Ry = r.contact_grf_N[c.name][:, 0], r.contact_grf_N[c.name][:, 1]
        first_anchor = 0.0 if on[0] else None
        for k in landings:
            # where it crossed within the step from sample k-1 to k (the engine's steps are the samples)
            anchor = x[k - 1] + (x[k] - x[k - 1]) * yc[k - 1] / (yc[k - 1] - yc[k])
            first_anchor = anchor if first_anchor is None else first_anchor
            end = k + np.argmax(~on[k:]) if (~on[k:]).any() else on.size
            span = slice(k, end)
            reach = (s3 * np.abs(x[span] - anchor) + d4 * np.abs(xdot[span])) * Ry[span]
            # to rounding: the anchor and the velocity to 1e-15 m and m/s, times s3, d4 and kN
            assert np.all(np.abs(Rx[span]) <= reach * (1 + 1e-9) + 1e-6), (c.name, k)
            if anchor is not first_anchor:
                landed_again += 1
                old = (s3 * np.abs(x[span] - first_anchor) - d4 * np.abs(xdot[span])) * Ry[span]
                assert np.any(old > reach), (c.name, k)  # the first anchor's force would not fit
    assert landed_again > 0
