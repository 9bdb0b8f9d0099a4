"""Events: foot contact from force (real plates), ball release and release velocity.

No public recording in ../shared/data holds a ball, so release is tested on
trajectories whose answer is known in closed form, and the "no release"
error on a real hand (tennis serve finger marker, which never leaves the
wrist by more than a hand length).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from anglesim.recording.c3d import read_c3d
from anglesim.recording.errors import RecordingError
from anglesim.recording.events import (
    ball_release,
    ball_release_velocity,
    contact_intervals,
    front_foot_contact,
)

RATE_HZ = 250.0
GRAVITY = np.array([0.0, 0.0, -9.81])


def _throw(n: int = 60, release_frame: int = 20) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A wrist moving at constant velocity holding the ball 0.10 m ahead until
    ``release_frame``; from then on the ball flies ballistically with 30 m/s
    forward plus the wrist velocity, the wrist stopping.

    Returns times (s), wrist, ball (m) and the ball's initial flight velocity (m/s).
    """
    times = np.arange(n) / RATE_HZ
    wrist_velocity = np.array([2.0, 0.0, 1.0])
    wrist = np.outer(times, wrist_velocity)
    ball = wrist + [0.10, 0.0, 0.0]
    t_r = times[release_frame - 1]
    start = ball[release_frame - 1]
    flight_velocity = wrist_velocity + [30.0, 0.0, 0.0]
    dt = times[release_frame - 1 :] - t_r
    ball[release_frame - 1 :] = start + np.outer(dt, flight_velocity) + 0.5 * np.outer(dt**2, GRAVITY)
    wrist[release_frame - 1 :] = wrist[release_frame - 1]
    return times, wrist, ball, flight_velocity


def test_ball_release_and_velocity():
    times, wrist, ball, flight = _throw()
    hand = 0.19
    distance = np.linalg.norm(ball - wrist, axis=1)
    expected_frame = int(np.flatnonzero(distance > hand)[0])
    release = ball_release(ball, wrist, hand, times)
    assert release == times[expected_frame]
    velocity = ball_release_velocity(ball, times, release)
    # Ballistic flight from t_r - 1/250 s: the mean velocity over [t, t + 10 dt]
    # is the velocity at the interval's middle, exactly.
    t_mid = times[expected_frame] + 5 / RATE_HZ - times[19]
    np.testing.assert_allclose(velocity, flight + GRAVITY * t_mid, atol=1e-9)
    assert np.linalg.norm(velocity) == pytest.approx(np.linalg.norm(flight + GRAVITY * t_mid))


def test_release_velocity_needs_ten_frames():
    times, wrist, ball, _ = _throw(n=30, release_frame=20)
    release = ball_release(ball, wrist, 0.19, times)
    frame = int(np.searchsorted(times, release))
    with pytest.raises(RecordingError) as caught:
        ball_release_velocity(ball, times, release, source="trial03.c3d")
    assert str(caught.value).startswith(
        f"trial03.c3d: series 'ball' has {29 - frame} frames after the release, fewer than the 10 needed"
    )
    assert caught.value.frame == frame
    assert ball_release_velocity(ball, times, release, n_frames=29 - frame).shape == (3,)


def test_release_velocity_gap():
    times, wrist, ball, _ = _throw()
    release = ball_release(ball, wrist, 0.19, times)
    frame = int(np.searchsorted(times, release))
    ball[frame + 4] = np.nan
    with pytest.raises(RecordingError, match=rf"series 'ball' has a gap in the frames after release at frame {frame + 4}"):
        ball_release_velocity(ball, times, release)


def test_release_errors():
    times, wrist, ball, _ = _throw()
    with pytest.raises(RecordingError) as caught:
        ball_release(ball, wrist, 50.0, times, source="bowl.c3d")
    assert str(caught.value).startswith(
        "bowl.c3d: series 'ball' never gets farther than the hand length 50.000 m from the wrist"
    )
    with pytest.raises(RecordingError, match=r"series 'ball' is already 0\.100 m from the wrist.*at frame 0"):
        ball_release(ball, wrist, 0.05, times, source="bowl.c3d")
    ball[5:8] = np.nan
    with pytest.raises(RecordingError, match=r"'ball or wrist' has a gap before the ball leaves the hand at frames 5-7"):
        ball_release(ball, wrist, 0.19, times, source="bowl.c3d")


def test_no_release_on_a_real_hand(tennis_path):
    # The right finger marker stays within 0.25 m of the wrist centre all
    # serve long: a "ball" that is never released.
    recording = read_c3d(tennis_path)
    points = recording.points
    wrist = 0.5 * (points["Derrick:RWRA"] + points["Derrick:RWRB"])
    with pytest.raises(RecordingError) as caught:
        ball_release(points["Derrick:RFIN"], wrist, 0.25, points.time_s, source=tennis_path, series="Derrick:RFIN")
    assert str(caught.value).startswith(
        "kinematics_tennis_serve.c3d: series 'Derrick:RFIN' never gets farther than the hand length 0.250 m"
    )
    n = points.time_s.size
    assert f"at frames 0-{n - 1} (t = {points.time_s[0]:.3f}-{points.time_s[-1]:.3f} s) (no ball release)" in str(caught.value)
    assert "largest distance" in str(caught.value) and ", at frame " in str(caught.value)


def test_front_foot_contact_on_total(running):
    # Plate 1 carries < 1 N: the total crosses 25 N at the same sample.
    assert front_foot_contact(running.total_grf()) == front_foot_contact(running.plates[0])
    assert front_foot_contact(running.plates[0], 500.0) > front_foot_contact(running.plates[0])


def test_front_foot_contact_after(bts):
    # Plate 0 is loaded once (3.515-4.072 s at 25 N); searching after it
    # finds nothing.
    onset = front_foot_contact(bts.plates[0])
    assert onset == contact_intervals(bts.plates[0])[0][0]
    with pytest.raises(RecordingError, match="never exceeds 25 N") as caught:
        front_foot_contact(bts.plates[0], after_s=4.2)
    plate = bts.plates[0]
    first = plate.first_index + int(np.searchsorted(plate.time_s, 4.2 - 1e-9))
    assert caught.value.frame == (first, plate.first_index + plate.time_s.size - 1)  # the samples searched
    assert f"at frames {first}-" in str(caught.value)


def test_front_foot_contact_gap_before_onset(running):
    plate = running.plates[0]
    vertical = plate.force_N.copy()
    vertical[40:61] = np.nan  # 0.020-0.030 s, before the 0.038 s onset
    gapped = replace(plate, force_N=vertical)
    with pytest.raises(RecordingError) as caught:
        front_foot_contact(gapped)
    assert str(caught.value).startswith(
        "Running_0002.c3d: series 'plate 0 vertical force' has a gap before the force exceeds the threshold "
        "at frames 40-60 (t = 0.020-0.030 s)"
    )


def test_contact_intervals_minimum_duration(qualisys):
    plate = qualisys.plates[0]
    assert len(contact_intervals(plate, min_duration_s=0.5)) == 1
    assert contact_intervals(plate, min_duration_s=0.6) == []


def test_no_message_says_every_frame_where_no_frame_is_involved():
    """A problem of no frame (a unit, a header, an option) says what is wrong and names no
    frame; a problem in frames names them."""
    from anglesim.recording.errors import RecordingError, describe_frames

    assert describe_frames(None) == ""
    plain = RecordingError("trial.c3d", "POINT:UNITS", None, "is missing")
    assert str(plain) == "trial.c3d: series 'POINT:UNITS' is missing"
    framed = RecordingError("trial.c3d", "LTOE", (3, 5), "holds NaN (a gap)", rate_hz=100.0)
    assert str(framed) == "trial.c3d: series 'LTOE' holds NaN (a gap) at frames 3-5 (t = 0.030-0.050 s)"
