"""The public face: a few names, one trial resolver, per-trial values that default to the recorded."""

from __future__ import annotations

import math

import pytest

import anglesim as an


def test_the_face_is_small_and_every_name_resolves():
    """Each public name is the very object its module defines (or that module), and an
    unknown name is refused."""
    import importlib
    import types

    names = [n for n in an.__all__ if n != "__version__"]
    assert 8 <= len(names) <= 16  # 16 with match and optimise (issue 21 names an.match, an.optimise)
    for name in names:
        value = getattr(an, name)
        if isinstance(value, types.ModuleType):
            assert value.__name__ == f"anglesim.{name}", name
        else:
            assert value is getattr(importlib.import_module(value.__module__), name), name
            assert value.__name__ == name and value.__module__.startswith("anglesim."), name
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        an.simulat  # noqa: B018


@pytest.mark.parametrize(("spec", "message"), [
    ("synthetic", "synthetic:1, synthetic:2"),
    ("synthetic:0", "synthetic:1, synthetic:2"),
    ("synthetic:x", "synthetic:1, synthetic:2"),
    ("reference:0", "reference:N"),
    ("reference:999", "bundled reference trial"),
])
def test_one_grammar_for_trial_names(spec, message):
    with pytest.raises(ValueError, match=message):
        an.load_trial(spec)


def test_an_absent_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="absent.c3d"):
        an.load_trial(tmp_path / "absent.c3d")


def test_synthetic_trials_are_recorded_trials_with_their_release():
    trial = an.load_trial("synthetic:2")
    assert isinstance(trial, an.RecordedTrial) and trial.name == "synthetic2"
    assert trial.values.ball_release_time == trial.ball_release_time_s
    assert dict(trial.values) == {
        "initial_com_velocity_x": trial.initial.com_velocity_m_per_s[0],
        "initial_com_velocity_y": trial.initial.com_velocity_m_per_s[1],
        "initial_trunk_angular_velocity": trial.initial.trunk_angular_velocity_rad_per_s,
        "ball_release_time": trial.ball_release_time_s,
    }


def test_values_given_replace_the_recorded_ones_by_name():
    model = an.load_model()
    trial = an.load_trial("synthetic:1")
    later = trial.ball_release_time_s + 0.003
    recorded = an.simulate(model, trial, "TM")
    changed = an.simulate(model, trial, "TM", values={"ball_release_time": later})
    assert recorded.result.ball_release_time_s == trial.ball_release_time_s
    assert changed.result.ball_release_time_s == later
    assert changed.values.initial_com_velocity_x == trial.values.initial_com_velocity_x
    assert changed.ball_release_speed != recorded.ball_release_speed
    held = an.simulate(model, trial, "TM", values={"ball_release_time": math.inf})
    assert "held throughout" in held.message
    with pytest.raises(ValueError, match="unknown per-trial value"):
        an.simulate(model, trial, "TM", values={"release": 0.1})


def test_run_many_returns_results():
    model = an.load_model()
    trial = an.load_trial("synthetic:1")
    sim = an.Simulator.for_trial(model, "TM", trial)
    shared = an.paper_parameters("TM")
    results = sim.run_many([shared, shared], [None, {"ball_release_time": trial.ball_release_time_s + 0.002}])
    assert [r.ball_release_time_s for r in results] == [trial.ball_release_time_s, trial.ball_release_time_s + 0.002]
    assert all(r.success for r in results)
