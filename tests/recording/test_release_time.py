"""A ball release time outside the trial's simulated phase is refused, naming the value, the
trial and the phase; the phase's own ends and the library's 'held throughout' (inf) are not."""

from __future__ import annotations

import math

import pytest

from anglesim.recording.trial import ReleaseTimeError, check_release_time, load_recorded_trial


@pytest.fixture(scope="module")
def trial():
    return load_recorded_trial("reference:1")


def test_the_phase_and_holding_throughout_are_admissible(trial):
    for t in (trial.t_start, trial.ball_release_time_s - 0.005, trial.ball_release_time_s + 0.005, trial.t_end,
              math.inf):
        assert check_release_time(trial, t, "--release-time") == t


@pytest.mark.parametrize("shift_s, side", [(-1e-4, "before front-foot contact"), (5.0, "after the phase ends")])
def test_a_release_outside_the_phase_names_value_trial_and_phase(trial, shift_s, side):
    t = (trial.t_start if shift_s < 0 else trial.t_end) + shift_s
    with pytest.raises(ReleaseTimeError) as caught:
        check_release_time(trial, t, "--release-time", also="fit searches the recorded release ± 5 ms")
    message = str(caught.value)
    assert message.startswith(f"--release-time: ball release time {t:g} s is outside trial {trial.name}'s "
                              f"simulated phase, {trial.t_start:.4f}-{trial.t_end:.4f} s ({side};")
    frames = round((trial.t_end - trial.ball_release_time_s) / trial.frame_interval_s)
    assert f"{frames} frames after the recorded release at {trial.ball_release_time_s:.4f} s" in message
    assert message.endswith("; fit searches the recorded release ± 5 ms")
    assert isinstance(caught.value, ValueError)  # exit 2 on the command line


@pytest.mark.parametrize("t", [-math.inf, math.nan])
def test_minus_infinity_and_nan_are_refused(trial, t):
    with pytest.raises(ReleaseTimeError, match=f"trial {trial.name}"):
        check_release_time(trial, t, "values")


def test_the_librarys_simulate_refuses_it_too(trial):
    """``anglesim.simulate`` with a release time outside the phase: the same refusal as the
    commands' (it used to simulate the ball held throughout); inf still holds it."""
    from anglesim.model.description import load_model
    from anglesim.simulation.run import simulate

    model = load_model()
    with pytest.raises(ReleaseTimeError, match=r"values\['ball_release_time'\]: ball release time 5 s"):
        simulate(model, trial, "TM", values={"ball_release_time": 5.0})
    held = simulate(model, trial, "TM", values={"ball_release_time": math.inf})
    assert held.result.success and "held throughout" in held.result.message
