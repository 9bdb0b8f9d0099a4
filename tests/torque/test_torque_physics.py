"""The torque-driven engine against physics: moment playback, energy, Newton's impulse law.

Every test runs the bundled bowler on a bundled reference trial at a fine output rate
(every RK4 step, 0.1 ms), so that the angle-driven run's net joint moments are known at
every step and the impulse quadrature is accurate.
"""

from __future__ import annotations

import math
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.simulation.mechanics import joint_loads
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.torque import TorqueSimulator
from anglesim.simulation.trials import load_trial
from anglesim.simulation.tree import with_drive

STEP_S = 1.0e-4


def _playback(variant: str, torque_driven=None, release: float | None = None):
    model = load_model()
    trial = load_trial("reference:1")
    shared = dict(paper_parameters(variant))
    values = None if release is None else {"ball_release_time": release}
    angle = Simulator.for_trial(model, variant, trial, output_interval_s=STEP_S)
    reference = angle.run(shared, values)
    moments = joint_loads(angle, reference).moment_Nm
    joints = torque_driven or [j.name for j in model.joints]
    tsim = TorqueSimulator(Simulator.for_trial(with_drive(model, joints), variant, trial, output_interval_s=STEP_S))
    splines = {j: CubicSpline(reference.time_s, moments[j]) for j in joints}
    result = tsim.run(None, shared, values, torques=splines, substeps=1, generators=False)
    return angle, reference, tsim, result, shared


@pytest.fixture(scope="module")
def playback_tm():
    return _playback("TM")


def test_moment_playback_reproduces_the_angle_driven_run(playback_tm):
    angle, reference, tsim, result, _ = playback_tm
    assert reference.success and result.success
    drive = angle.drive.evaluate(reference.time_s)
    worst = max(np.abs(result.joint_angle_rad[j] - drive[f"angle:{j}"][0]).max() for j in tsim.free_joints)
    assert math.degrees(worst) < 0.1
    peak = np.abs(reference.grf_N).max()
    assert np.abs(result.grf_N - reference.grf_N).max() < 0.01 * peak
    assert np.abs(result.trunk_orientation_rad - reference.trunk_orientation_rad).max() < math.radians(0.1)


def test_work_of_torques_ground_and_dampers_is_the_change_of_mechanical_energy():
    # any torques will do: those of an angle-driven run keep the motion a bowler's
    _, _, tsim, result, shared = _playback("PM", release=math.inf)
    assert result.work_J["damper"][-1] < -100.0  # the dampers are at work, and take energy out
    assert result.success
    energy = tsim.mechanical_energy(result, shared)
    change = energy["total"] - energy["total"][0]
    work = sum(result.work_J.values())
    scale = np.abs(energy["kinetic"]).max()
    # what is left is RK4's truncation (work and state integrated together): measured 4.9e-10
    # of the scale at these 0.1 ms steps, 2.4e-11 at 0.05 ms, 1.3e-12 at 0.025 ms (h^4); a
    # work term missing or integrated to lower order than the state stands far above 1e-8
    assert np.abs(change - work).max() < 1e-8 * scale


def test_newtons_impulse_law_at_a_fine_output_rate(playback_tm):
    _, _, tsim, result, _ = playback_tm
    g = tsim.model.gravity_m_per_s2
    m, mb = result.athlete_mass_kg, result.ball_mass_kg
    momentum = m * result.com_velocity_m_per_s + mb * result.ball_velocity_m_per_s
    external = result.grf_N - np.array([0.0, (m + mb) * g])
    t = result.time_s
    impulse = np.vstack([np.zeros(2), np.cumsum(0.5 * (external[1:] + external[:-1]) * np.diff(t)[:, None], axis=0)])
    # trapezoid error: a step's h^3 f''/12 with f'' ~ 5 kN over 10 ms per (10 ms), times 1400 steps
    scale = np.abs(momentum - momentum[0]).max()
    assert np.abs(momentum - momentum[0] - impulse).max() < 1e-4 * scale
