"""The ball held as the paper meant it: Eq. 6's readings on the bundled reference trials.

With Table 2's s7 = 1000 N/m and d8 = 1000 N s/m the damper dominates the hold (the
spring's time constant d8/s7 is 1 s, ten times the phase). Integrating the ball's motion
from the start, where it sits at its seat moving with it, gives
``m (v_ball(t) - v_ball(0)) = -d8 u(t) - s7 ∫u dt``; with the ball moving with its seat,
``|u(t)| ≈ m |v_seat(t) - v_seat(0)| / d8``: the least drift any damper of this size
allows. In the ``vector`` reading the ball keeps within that bound and leaves with its
seat's velocity; in the ``radial`` one the damper acts only on the rate of ``|u|``, the
ball swings across ``u`` on the spring alone, some three times as far.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from anglesim.model.parameters import paper_parameters
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.simulation.simulate import Simulator

# Tolerances: the hold's drift within 5 % (and 0.2 mm) of the analytic bound above (the
# spring's share, s7 ∫u dt, is under 1 % of d8 u over 0.1 s); the release velocity within
# 1 % of the seat's (the figure); the radial ball strays beyond twice the bound.
DRIFT_FACTOR, DRIFT_FLOOR_M = 1.05, 2e-4
RELEASE_TOLERANCE = 0.01


def _hold(model, trial, law):
    model = dataclasses.replace(model, implement=dataclasses.replace(model.implement, law=law))
    sim = Simulator(model, "TM", trial.drive, trial.t_start, trial.t_end, trial.initial, trial.frame_interval_s)
    r = sim.run(paper_parameters("TM"), {"ball_release_time": trial.ball_release_time_s})
    assert r.success, r.message
    held = r.time_s < r.ball_release_time_s
    drift = np.linalg.norm(r.ball_position_m - r.ball_seat_position_m, axis=1)[held]
    dv = np.linalg.norm(r.ball_seat_velocity_m_per_s[held] - r.ball_seat_velocity_m_per_s[0], axis=1)
    bound = model.implement.mass_kg * dv.max() / model.implement.damping_N_s_per_m
    seat_v = np.array([np.interp(r.ball_release_time_s, r.time_s, r.ball_seat_velocity_m_per_s[:, k])
                       for k in range(2)])
    miss = np.linalg.norm(r.ball_release_velocity_m_per_s - seat_v) / np.linalg.norm(seat_v)
    return drift.max(), bound, miss


def test_the_vector_reading_holds_the_ball_and_the_radial_one_does_not(bowler, reference_recordings):
    model = model_with_landmarks(bowler, reference_recordings)
    assert model.implement.law == "vector"  # the default
    for trial in reference_recordings:
        drift, bound, miss = _hold(model, trial, "vector")
        print(f"{trial.name}: vector drift {1e3 * drift:.2f} mm (bound {1e3 * bound:.2f} mm), "
              f"release velocity off the seat's by {100 * miss:.2f} %")
        assert drift <= DRIFT_FACTOR * bound + DRIFT_FLOOR_M, trial.name
        assert miss <= RELEASE_TOLERANCE, trial.name
        # the radial reading lets the ball swing across u: it strays three times as far, and
        # how far its release velocity is off depends on where in its swing it is let go
        drift_r, _, miss_r = _hold(model, trial, "radial")
        print(f"{trial.name}: radial drift {1e3 * drift_r:.2f} mm, release velocity off by {100 * miss_r:.2f} %")
        assert drift_r > 2 * bound, (trial.name, drift_r, miss_r)


def test_the_seat_is_the_recordings_ball_marker(bowler, reference_recordings):
    model = model_with_landmarks(bowler, reference_recordings)
    seat = model.segments["right_hand"].points["ball_seat"]
    measured = [t.metadata["landmarks_m"]["right_hand.ball_seat"] for t in reference_recordings]
    assert seat == pytest.approx(tuple(np.median(measured, axis=0)))
    # within the hand, and moved from the paper's default (its distal end) where the marker says so
    assert 0.0 < seat[0] <= 1.2 * bowler.segments["right_hand"].length_m
    line = next(x for x in model.metadata["measured_points"] if x.startswith("right_hand.ball_seat"))
    assert all(t.name in line for t in reference_recordings)
