"""One set of recording options on every command that takes a recording, and in a study's trials.

A lab's foreign recording (TRC markers in mm, a MOT of the plate, an events file, the
athlete's mass and height, no ball marker) goes through ``inspect``, ``simulate``, ``fit``
and ``evaluate`` end to end, as the README's "Using it" shows; so does one with neither
plate nor ball.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from anglesim.cli import main
from anglesim.study.config import load_config

from .lab_files import reference_recording, write_events, write_mot, write_trc

OPTIONS = ["--format", "--forces", "--mapping", "--vertical-axis", "--events", "--front-foot", "--bowling-arm",
           "--ball-release-velocity", "--ball-speed", "--plane-direction", "--ground-height", "--mass-kg",
           "--height-m", "--measurements"]


@pytest.fixture(scope="module")
def lab(tmp_path_factory) -> Path:
    """A foreign lab's files: pitch.trc (mm, no ball), pitch_grf.mot, events.csv."""
    folder = tmp_path_factory.mktemp("lab")
    reference = reference_recording(1)
    points = {n: np.asarray(reference.points[n]) for n in reference.points.names if n != "ball"}
    write_trc(folder / "pitch.trc", reference.points.time_s, points, rate_hz=reference.points.rate_hz,
              units="mm", scale=1000.0)
    write_mot(folder / "pitch_grf.mot", reference.plates)
    write_events(folder / "events.csv", {"front_foot_contact": 0.0267, "ball_release": 0.128})
    return folder


def _run(capsys, *args: object) -> tuple[int, str]:
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _fit_code(folder) -> int:  # noqa: ANN001
    """The exit code ``fit.json`` says the fit should have given: 0 for a success, else 1.
    Each fit here must be a success: a dozen CMA-ES evaluations on these recordings end
    without a penalty at the best point (measured), and a diverged one would fail."""
    return 0 if json.loads((folder / "fit.json").read_text())["success"] else 1


@pytest.mark.parametrize("command", ["inspect", "simulate", "fit", "evaluate"])
def test_every_command_that_takes_a_recording_has_every_recording_option(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = capsys.readouterr().out
    for option in OPTIONS:
        assert option in text, (command, option)


def test_a_foreign_recording_end_to_end(lab, capsys, tmp_path):
    given = ["--forces", lab / "pitch_grf.mot", "--events", lab / "events.csv", "--vertical-axis", "z",
             "--mass-kg", 110, "--height-m", 1.88, "--ball-speed", 38]
    code, text = _run(capsys, "inspect", lab / "pitch.trc", *given)
    assert code == 0, text
    assert "events from front_foot_contact: events file events.csv" in text
    assert "body        approximation:" in text

    code, text = _run(capsys, "simulate", "--trial", lab / "pitch.trc", *given, "--no-plots", "--out", tmp_path / "sim")
    assert code == 0, text
    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    assert summary["recording"]["body"]["note"].startswith("approximation:")
    assert summary["recording"]["events_from"]["ball_release"] == "events file events.csv"

    code, text = _run(capsys, "fit", lab / "pitch.trc", *given, "--budget", 12, "--optimiser", "cma-es",
                      "--quiet", "--out", tmp_path / "fit")
    assert (code, _fit_code(tmp_path / "fit")) == (0, 0), text
    recordings = json.loads((tmp_path / "fit" / "recordings.json").read_text())
    assert recordings[0]["body"]["approximate"] is True and recordings[0]["score_components_omitted"] == []

    code, text = _run(capsys, "evaluate", lab / "pitch.trc", *given, "--parameters", tmp_path / "fit" / "parameters.toml",
                      "--budget", 6, "--optimiser", "cma-es", "--out", tmp_path / "eval")
    assert (code, _fit_code(tmp_path / "eval")) == (0, 0), text
    assert "approximation:" in text


def test_a_recording_without_plate_or_ball_is_inspected_simulated_and_fitted(lab, capsys, tmp_path):
    given = ["--events", lab / "events.csv", "--vertical-axis", "z"]
    code, text = _run(capsys, "inspect", lab / "pitch.trc", *given)
    assert code == 0, text
    assert "force       none recorded (F1 left out of the score)" in text
    assert "score       left out (this recording cannot give them): F1, F4" in text
    code, text = _run(capsys, "simulate", "--trial", lab / "pitch.trc", *given, "--no-plots", "--out", tmp_path / "s")
    assert code == 0, text
    assert "left out of the score (this recording cannot give them): F1, F4" in text
    code, text = _run(capsys, "fit", lab / "pitch.trc", *given, "--budget", 12, "--optimiser", "cma-es",
                      "--out", tmp_path / "f")
    assert (code, _fit_code(tmp_path / "f")) == (0, 0), text
    fit = json.loads((tmp_path / "f" / "fit.json").read_text())
    assert fit["scores"][0]["omitted"] == ["F1", "F4"]


def test_a_study_takes_recording_options_per_trial_and_refuses_partial_scores(lab, capsys, tmp_path):
    trc = str(lab / "pitch.trc")
    config = tmp_path / "study.toml"
    config.write_text(f"""
[study]
determination = ["reference:1", "reference:2"]
evaluation = {json.dumps(trc)}

[study.recording]
vertical_axis = "z"

[study.trial.{json.dumps(trc)}]
events = {json.dumps(str(lab / "events.csv"))}
""")
    options = load_config(config).options_for(trc)
    assert options.vertical_axis == "z" and options.events == str(lab / "events.csv")
    code, text = _run(capsys, "study", config, "--budget", "tiny", "--out", tmp_path / "study")
    assert code == 2
    assert "fewer score components than the paper's F1-F4 (pitch has no F1, F4); set allow_partial_score = true" in text
    bad = tmp_path / "bad.toml"
    bad.write_text(config.read_text().replace("vertical_axis", "vertical_axes"))
    with pytest.raises(ValueError, match=r"bad.toml: trial 'reference:1': unknown recording option 'vertical_axes'"):
        load_config(bad)


def test_a_study_on_recordings_writes_where_each_trials_input_came_from(capsys, tmp_path):
    # The smallest study the configuration allows: one variant, one determination trial, one
    # search of the tiny budget (40 evaluations, then 20 in the evaluation).
    config = tmp_path / "study.toml"
    config.write_text('[study]\ndetermination = ["reference:1"]\nevaluation = "reference:2"\nvariants = ["TM"]\n'
                      'budget = "tiny"\nrestarts = 1\n')
    out = tmp_path / "study"
    code, text = _run(capsys, "study", config, "--out", out, "--quiet")
    from tests.study.helpers import fit_failures

    assert fit_failures(out) == {} and code == 0, text  # both fits finish on the tiny budget
    reports = json.loads((out / "recordings.json").read_text())
    assert [r["trial"] for r in reports] == ["bowl_36", "bowl_45"]
    for report in reports:
        assert report["source"].endswith(f"{report['trial']}.c3d")
        assert set(report["events_from"]) == {"front_foot_contact", "ball_release"}
        assert report["body"] and report["plane"] and report["ground"]
        assert report["mass_centre_against_plate"]["max_m_per_s"] > 0
    results = json.loads((out / "results.json").read_text())
    assert set(results["variants"]) == {"TM"}
