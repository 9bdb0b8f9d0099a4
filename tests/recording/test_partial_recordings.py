"""A recording without plate or ball is inspected, simulated and fitted on what it has.

A bundled trial is written as a lab without plates or a ball marker would export it (TRC
without the ball, no forces, an events file, the ball speed measured by radar); the score
leaves out F1 (no force) and says so; with neither a ball marker nor a given velocity it
leaves out F4 too; a study refuses to compare variants on fewer components unless told.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.parameters import paper_parameters
from anglesim.recording.athlete import model_for
from anglesim.recording.inspect import inspect_file
from anglesim.recording.read import RecordingOptions
from anglesim.recording.trial import prepare_trial
from anglesim.score.score import score_trial
from anglesim.search.fit import determine
from anglesim.simulation.simulate import Simulator
from anglesim.study.run import refuse_partial_scores

from .lab_files import reference_recording, write_events, write_trc


@pytest.fixture(scope="module")
def lab_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plateless")
    reference = reference_recording(1)
    full = prepare_trial(reference)
    points = {n: np.asarray(reference.points[n]) for n in reference.points.names if n != "ball"}
    trc = write_trc(folder / "pitch.trc", reference.points.time_s, points, rate_hz=reference.points.rate_hz)
    # The lab's own event times: the reference bowler's true release (its truth file), which
    # the hand-length rule dates 12 ms late.
    from anglesim.recording.trial import trial_path

    first = trial_path("reference:1")
    release = float(np.load(first.with_name(f"{first.stem}_truth.npz"))["release_time"])
    events = write_events(folder / "events.csv", {"front_foot_contact": full.t_start, "ball_release": release})
    return trc, events, full, release


def test_inspect_a_recording_without_plate_or_ball(lab_files):
    trc, events, full, release = lab_files
    speed = float(np.linalg.norm(full.ball_release_velocity_m_per_s))
    summary, trial = inspect_file(trc, options=RecordingOptions(vertical_axis="z", events=str(events),
                                                                 ball_speed=speed))
    assert trial is not None, summary["problems"]
    assert summary["plates"] == [] and summary["peak_grf_N"] is None
    assert summary["score_components_omitted"] == ["F1"]
    assert summary["events"]["front_foot_contact"] == full.t_start
    assert summary["ground"]["from"].startswith("the front foot at its natural lengths at contact")
    assert summary["ball_release_speed_m_per_s"] == pytest.approx(speed, rel=1e-12)
    # Its direction is the bowling hand's at release: within a few degrees of the ball's own
    # (the mean over ten frames after release: the ball flies straight).
    cosine = np.dot(trial.ball_release_velocity_m_per_s, full.ball_release_velocity_m_per_s) / speed**2
    assert trial.ball_release_time_s == pytest.approx(release, abs=1.0 / 300.0)
    assert math.degrees(math.acos(min(1.0, cosine))) < 5.0


def test_simulate_and_score_without_plate_or_ball(lab_files):
    trc, events, full, _ = lab_files
    plain = prepare_trial(trc, options=RecordingOptions(vertical_axis="z", events=str(events)))
    given = prepare_trial(trc, options=RecordingOptions(vertical_axis="z", events=str(events),
                                                        ball_release_velocity=tuple(full.ball_release_velocity_m_per_s)))
    model = model_for()
    for trial, omitted in ((plain, ("F1", "F4")), (given, ("F1",))):
        sim = Simulator.for_trial(model, "TM", trial)
        result = sim.run(paper_parameters("TM"))
        assert result.success
        score = score_trial(result, trial, sim.compiled.penalty_limits)
        assert score.omitted == omitted
        used = [getattr(score, c) for c in ("F1", "F2", "F3", "F4") if c not in omitted]
        assert all(math.isnan(getattr(score, c)) for c in omitted)
        assert score.F == pytest.approx(math.sqrt(sum(v * v for v in used) / len(used)), rel=1e-12)
        assert score.as_dict()["omitted"] == list(omitted)


def test_a_tiny_fit_without_plate_or_ball(lab_files):
    trc, events, _, _ = lab_files
    trial = prepare_trial(trc, options=RecordingOptions(vertical_axis="z", events=str(events), ball_speed=36.0))
    fit = determine(model_for(), "PM", [trial], optimiser="annealing", budget=30, seed=1)
    assert fit.nfev >= 30 and math.isfinite(fit.objective)
    assert [s.omitted for s in fit.scores] == [("F1",)]


def test_a_study_refuses_fewer_components_than_the_paper_unless_told(lab_files):
    trc, events, full, _ = lab_files
    partial = prepare_trial(trc, options=RecordingOptions(vertical_axis="z", events=str(events)))
    with pytest.raises(ValueError, match=r"fewer score components than the paper's F1-F4 \(pitch has no F1, F4\); "
                                         r"set allow_partial_score = true"):
        refuse_partial_scores([full, partial], allowed=False)
    refuse_partial_scores([full, partial], allowed=True)
    refuse_partial_scores([full], allowed=False)
