"""The score of paper Eq. 7 equals a hand computation; penalties fire by name."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from anglesim.model.compiled import PenaltyLimits
from anglesim.model.trial import InitialConditions, RecordedTrial
from anglesim.score.score import DIVERGED_SCORE, PENALTY_BASE, score_trial
from anglesim.simulation.simulate import SimulationResult

T = np.array([0.0, 0.01, 0.02, 0.03])
LIMITS = PenaltyLimits(0.06, 0.09, {"shank_w": ("shank", 0.045), "trunk_w": ("trunk", 0.10)})


def _result(**changes) -> SimulationResult:
    n = T.size
    fields = dict(
        variant="TM", time_s=T, success=True, status=0, message="completed", n_steps=30, step_s=1e-3,
        trunk_orientation_rad=np.radians([90.0, 89.0, 88.0, 87.0]),
        trunk_angular_velocity_rad_per_s=np.zeros(n), com_position_m=np.zeros((n, 2)),
        com_velocity_m_per_s=np.array([[4.0, -1.0], [3.8, -0.8], [3.6, -0.6], [3.4, -0.4]]),
        com_acceleration_m_per_s2=np.array([[-20.0, 20.0]] * n),
        grf_N=np.array([[0.0, 100.0], [-300.0, 3000.0], [-500.0, 5000.0], [-200.0, 2000.0]]),
        contact_grf_N={}, contact_displacement_m={"heel": np.array([[0.0, 0.0], [0.001, -0.01], [0.002, -0.03],
                                                                    [0.002, -0.02]])},
        in_contact={"heel": np.array([False, True, True, True])}, touch_down_time_s={"heel": 0.005},
        contact_starts={"heel": 1},
        wobbling_displacement_m={"shank_w": np.zeros((n, 2)), "trunk_w": np.zeros((n, 2))},
        ball_position_m=np.zeros((n, 2)), ball_force_N=np.zeros((n, 2)),
        # held until 0.02 s, then in free flight from (30, 5) m/s
        ball_velocity_m_per_s=np.array([[0.0, 0.0], [0.0, 0.0], [30.0, 5.0], [30.0, 5.0 - 9.81 * 0.01]]),
        ball_seat_position_m=np.zeros((n, 2)), ball_seat_velocity_m_per_s=np.zeros((n, 2)),
        ball_release_time_s=0.02, ball_release_velocity_m_per_s=np.array([30.0, 5.0]), athlete_mass_kg=85.0,
        ball_mass_kg=0.156, state=np.zeros((n, 30)), state_rate=np.zeros((n, 30)))
    fields.update(changes)
    return SimulationResult(**fields)


RECORDED = RecordedTrial(
    name="t1", source="hand", drive=None, t_start=0.0, t_end=0.03, frame_interval_s=0.01,
    initial=InitialConditions((0.0, 1.0), (4.0, -1.0), math.pi / 2, 0.0), times_s=T,
    grf_N=np.array([[0.0, 0.0], [-400.0, 3200.0], [-400.0, 4800.0], [-200.0, 2400.0]]),
    trunk_orientation_rad=np.radians([90.0, 90.0, 89.0, 88.0]), com_position_m=np.zeros((4, 2)),
    com_velocity_m_per_s=np.array([[3.9, -0.9], [3.7, -0.7], [3.5, -0.5], [3.3, -0.3]]), ball_release_time_s=0.02,
    ball_release_velocity_m_per_s=np.array([32.0, 4.0]), com_velocity_at_release_m_per_s=np.array([3.5, -0.5]),
    athlete_mass_kg=85.0)


def test_score_is_a_hand_computation_of_eq_7():
    s = score_trial(_result(), RECORDED, LIMITS)
    # F1 and F3 over contact to the recorded release (0.02 s): the first three frames.
    # F1: horizontal differences 0, 100, -100 -> RMS sqrt(20000/3); vertical 100, -200, 200
    # -> RMS sqrt(90000/3); the recorded peak vertical force there is 4800 N
    f1 = 0.5 * (math.sqrt(20000.0 / 3.0) + math.sqrt(30000.0)) / 4800.0 * 100.0
    # F2 at the simulated release (0.02 s), both: (3.6, -0.6) against the recorded (3.5, -0.5)
    f2 = (0.1 + 0.1) / math.hypot(3.5, -0.5) * 100.0
    # F3: trunk differences 0, -1, -1 degrees
    f3 = math.sqrt(2.0 / 3.0)
    # F4: (30, 5) against (32, 4), at the recorded velocity's instant (here the release)
    f4 = (2.0 + 1.0) / math.hypot(32.0, 4.0) * 100.0
    assert (s.F1, s.F2, s.F3, s.F4) == pytest.approx((f1, f2, f3, f4), rel=1e-12)
    assert s.F == pytest.approx(math.sqrt((f1**2 + f2**2 + f3**2 + f4**2) / 4.0), rel=1e-12)
    assert s.penalties == {} and s.score == s.F
    # the whole phase (to release + 10 frames, earlier versions): all four frames
    whole = score_trial(_result(), RECORDED, LIMITS, window="phase")
    assert whole.F1 == pytest.approx(0.5 * (math.sqrt(5000.0) + 250.0) / 4800.0 * 100.0, rel=1e-12)
    assert whole.F3 == pytest.approx(math.sqrt(3.0 / 4.0), rel=1e-12)


def test_f2_and_f4_compare_the_same_instant():
    # a simulated release at 0.015 s: the recorded mass-centre velocity is taken there too
    # (cubic interpolation of its frames: exact for this linear history), not at 0.02 s
    s = score_trial(_result(ball_release_time_s=0.015), RECORDED, LIMITS)
    simulated = np.array([3.8 - 20 * 0.005, -0.8 + 20 * 0.005])
    assert s.F2 == pytest.approx((abs(simulated[0] - 3.6) + abs(simulated[1] + 0.6)) / math.hypot(3.6, -0.6) * 100,
                                 rel=1e-9)
    # the recorded ball velocity is a mean over the frames after release: the simulated
    # ball is taken at their middle (here 0.025 s), in free flight from 0.02 s
    events = dict(RECORDED.events, ball_release_velocity=0.025)
    later = score_trial(_result(), dataclasses.replace(RECORDED, events=events), LIMITS)
    ball = np.array([30.0, 5.0 - 9.81 * 0.005])
    assert later.F4 == pytest.approx((2.0 + abs(ball[1] - 4.0)) / math.hypot(32.0, 4.0) * 100.0, rel=1e-12)
    # an instant before the simulated release: the flight's line extended back
    events = dict(RECORDED.events, ball_release_velocity=0.015)
    earlier = score_trial(_result(), dataclasses.replace(RECORDED, events=events), LIMITS)
    ball = np.array([30.0, 5.0 + 9.81 * 0.005])
    assert earlier.F4 == pytest.approx((2.0 + abs(ball[1] - 4.0)) / math.hypot(32.0, 4.0) * 100.0, rel=1e-12)


def test_mass_centre_velocity_between_samples_uses_its_acceleration():
    # constant acceleration (-20, 20) m/s^2: the Hermite interpolation is exact
    r = _result(ball_release_time_s=0.015)
    assert r.com_velocity_at(0.015) == pytest.approx([3.8 - 20 * 0.005, -0.8 + 20 * 0.005], abs=1e-12)


@pytest.mark.parametrize("change, name", [
    ({"contact_displacement_m": {"heel": np.array([[0, 0], [0, -0.03], [0, -0.065], [0, -0.02]], float)}},
     "foot_vertical_displacement"),
    ({"contact_displacement_m": {"heel": np.array([[0, 0], [0.03, -0.01], [0.095, -0.01], [0.1, -0.01]], float)}},
     "foot_horizontal_displacement"),
    ({"contact_starts": {"heel": 2}}, "bounce"),
    ({"contact_displacement_m": {"heel": np.array([[0, 0], [0.01, -0.01], [0.02, -0.01], [0.03, -0.01]], float)}},
     "continuous_slide"),
    ({"wobbling_displacement_m": {"shank_w": np.array([[0, 0], [0, 0.05], [0, 0], [0, 0]], float),
                                  "trunk_w": np.zeros((4, 2))}}, "wobbling_shank"),
])
def test_each_penalty_fires_by_name(change, name):
    s = score_trial(_result(**change), RECORDED, LIMITS)
    assert name in s.penalties
    assert s.penalties[name] >= PENALTY_BASE
    assert s.score == pytest.approx(s.F + sum(s.penalties.values()))


def test_penalty_grows_with_the_excess():
    near = {"heel": np.array([[0, 0], [0, -0.03], [0, -0.061], [0, -0.02]], float)}
    far = {"heel": np.array([[0, 0], [0, -0.03], [0, -0.080], [0, -0.02]], float)}
    a = score_trial(_result(contact_displacement_m=near), RECORDED, LIMITS).penalties["foot_vertical_displacement"]
    b = score_trial(_result(contact_displacement_m=far), RECORDED, LIMITS).penalties["foot_vertical_displacement"]
    assert b - a == pytest.approx(19.0)  # one point per millimetre


def test_a_diverged_simulation_is_a_penalised_score():
    s = score_trial(_result(success=False, status=1, message="diverged"), RECORDED, LIMITS)
    assert s.score == DIVERGED_SCORE and "diverged" in s.penalties
