"""The strength check and the match's start (anglesim.search.playback, issue 21 item 1).

1. Ramps fitted to an activation history made by known ramps recover them.
2. On the bundled bowler's delivery (reference:4, the paper's TM parameters) the
   representative preset cannot give the bowling shoulder's moment (its generators act
   100-150 deg from their optimum angles and slower than the arm turns): the need exceeds
   the maximum at more than 90 % of the instants; the calibrated preset gives it at 90 %
   of them by construction (its 90th percentile ratio is 1).
3. Started from the playback's activations with the calibrated preset, the torque-driven
   bowler (front hip and knee, bowling shoulder and elbow) throws within 10 % of the
   recorded release speed (42.3 m/s measured; the angle-driven run 41.4) and keeps each
   torque-driven joint within 6 deg RMS of the recording (1.3-4.4 deg measured): the
   match starts near the delivery, where the schedule's default ramps threw at 5.5 m/s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.activations import ActivationHistory, Ramp
from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.search.activations import ScheduleBounds
from anglesim.search.playback import fit_history, playback_activations, strength_demand
from anglesim.search.torque_runs import TorqueRunner, recorded_joint_angles, torque_model
from anglesim.simulation.generators import activation_series
from anglesim.simulation.simulate import DEFAULT_MAX_STEP_S
from anglesim.simulation.trials import load_trial
from anglesim.study.technique import TECHNIQUE_STRENGTH


def test_fitted_ramps_recover_known_ramps():
    truth = ActivationHistory(0.2, (Ramp(0.02, 0.03, 0.9), Ramp(0.07, 0.02, 0.3)))
    t = np.linspace(0.0, 0.12, 121)
    found = fit_history(t, activation_series(t, truth.initial, truth.arrays()[1]), ScheduleBounds())
    assert abs(found.initial - truth.initial) < 0.01
    for f, r in zip(found.ramps, truth.ramps):
        assert abs(f.onset_s - r.onset_s) < 1e-3 and abs(f.duration_s - r.duration_s) < 1e-3
        assert abs(f.level - r.level) < 0.01


@pytest.fixture(scope="module")
def bowler():
    joints = ("left_hip", "left_knee", "right_shoulder", "right_elbow")  # the calibrated preset's
    return torque_model(load_model(), joints), load_trial("reference:4"), dict(paper_parameters("TM"))


def test_the_representative_preset_cannot_give_the_bowling_shoulders_moment(bowler):
    model, trial, shared = bowler
    rep = strength_demand(model, "TM", trial, shared)["right_shoulder.extensor"].summary()
    assert rep["needed_share"] > 0.5 and rep["beyond_maximum_share"] > 0.9, rep
    cal = strength_demand(model, "TM", trial, shared, strength=TECHNIQUE_STRENGTH)["right_shoulder.extensor"].summary()
    assert cal["p90_ratio"] == pytest.approx(1.0, abs=0.02), cal


def test_the_playback_start_throws_near_the_recorded_speed(bowler):
    model, trial, shared = bowler
    demand = strength_demand(model, "TM", trial, shared, strength=TECHNIQUE_STRENGTH)
    runner = TorqueRunner(model, "TM", trial, DEFAULT_MAX_STEP_S, strength=TECHNIQUE_STRENGTH)
    result = runner.run(shared, trial.values, playback_activations(demand))
    assert result.success, result.message
    speed = math.hypot(*result.ball_release_velocity_m_per_s)
    recorded_speed = math.hypot(*trial.ball_release_velocity_m_per_s)
    assert abs(speed - recorded_speed) < 0.1 * recorded_speed, (speed, recorded_speed)
    recorded = recorded_joint_angles(trial, runner.joints, runner.output_times)
    upto = runner.output_times <= result.ball_release_time_s
    for j, q in runner.joint_angles(result).items():
        rms = math.degrees(float(np.sqrt(np.mean((q[upto] - recorded[j][upto]) ** 2))))
        assert rms < 6.0, (j, rms)
