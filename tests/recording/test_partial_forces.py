"""Partial forces (issue 22 item 4): a force file with the vertical component only is read,
F1 is the vertical force's RMS difference alone and every output says so; a gap in a
recorded component is refused naming the forces file; a second plate under the rear foot
is reported at contact."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from anglesim.cli import main
from anglesim.model.description import load_model
from anglesim.recording.errors import RecordingError
from anglesim.recording.read import RecordingOptions
from anglesim.recording.trial import prepare_trial
from anglesim.score.score import score_trial
from anglesim.simulation.run import simulate

from .lab_files import reference_recording, write_events, write_trc


def _mot(path: Path, times: np.ndarray, columns: dict[str, np.ndarray]) -> Path:
    header = ["time", *columns]
    rows = ["\t".join(repr(float(v)) for v in (t, *(c[k] for c in columns.values()))) for k, t in enumerate(times)]
    path.write_text("\n".join([path.name, "version=1", f"nRows={times.size}", "endheader", "\t".join(header), *rows])
                    + "\n")
    return path


@pytest.fixture(scope="module")
def lab(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("partial")
    reference = reference_recording(1)
    plate = reference.plates[0]
    write_trc(folder / "bowl.trc", reference.points.time_s, {n: np.asarray(reference.points[n])
                                                              for n in reference.points.names},
              rate_hz=reference.points.rate_hz, units="m")
    vertical = np.asarray(plate.force_N[:, 2])
    files = {"trc": folder / "bowl.trc",
             "vertical": _mot(folder / "vertical.mot", plate.time_s, {"ground_force_vz": vertical})}
    gap = vertical.copy()
    k = int(np.searchsorted(plate.time_s, 0.06))
    gap[k:k + 5] = np.nan
    files["gap"] = _mot(folder / "gap.mot", plate.time_s, {"ground_force_vz": gap})
    # A second plate under the rear (right) foot: 400 N, centre of pressure at the right ankle.
    right = np.asarray(reference.points["right_ankle"])
    cop = np.array([np.interp(plate.time_s, reference.points.time_s, right[:, j]) for j in range(3)]).T
    columns = {f"ground_force_v{a}": plate.force_N[:, j] for j, a in enumerate("xyz")}
    columns.update({f"ground_force_p{a}": np.nan_to_num(plate.cop_m[:, j]) for j, a in enumerate("xyz")})
    columns.update({"1_ground_force_vx": 0 * vertical, "1_ground_force_vy": 0 * vertical,
                    "1_ground_force_vz": np.full(vertical.size, 400.0)})
    columns.update({f"1_ground_force_p{a}": cop[:, j] for j, a in enumerate("xyz")})
    files["two"] = _mot(folder / "two.mot", plate.time_s, columns)
    # The rear foot loads the second plate before the front foot lands: the 25 N rule on the
    # total cannot date the contact, the lab's events do (the reference's rule-made times).
    files["events"] = write_events(folder / "events.csv", {"front_foot_contact": 0.0233333, "ball_release": 0.13})
    return files


def _options(lab, forces: str) -> RecordingOptions:
    return RecordingOptions(forces=str(lab[forces]), vertical_axis="z")


def test_a_vertical_only_force_file_scores_f1_on_the_vertical_alone(lab):
    full = prepare_trial(reference_recording(1))
    trial = prepare_trial(lab["trc"], options=_options(lab, "vertical"))
    assert trial.metadata["score_components_omitted"] == ["F1 horizontal"]
    assert np.isnan(trial.grf_N[:, 0]).all()
    np.testing.assert_allclose(trial.grf_N[:, 1], full.grf_N[:, 1], rtol=0, atol=1e-6)  # the same vertical force
    run = simulate(load_model(), trial, "TM", parameters="paper")
    score = score_trial(run.result, trial, run.simulator.compiled.penalty_limits)
    assert score.omitted == ("F1 horizontal",)
    # F1 is the vertical RMS difference over contact to release, % of the recorded peak vertical force.
    n = int(np.searchsorted(trial.times_s, trial.ball_release_time_s + 1e-9))
    difference = run.result.grf_N[:n, 1] - trial.grf_N[:n, 1]
    expected = np.sqrt(np.mean(difference**2)) / np.max(trial.grf_N[:n, 1]) * 100.0
    assert score.F1 == pytest.approx(expected, rel=1e-9)


def test_inspect_says_the_horizontal_force_is_not_recorded(lab, capsys):
    code = main(["inspect", str(lab["trc"]), "--forces", str(lab["vertical"]), "--vertical-axis", "z"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "horizontal not recorded (F1 on the vertical force alone)" in text
    assert "score       left out (this recording cannot give them): F1 horizontal" in text
    main(["inspect", str(lab["trc"]), "--forces", str(lab["vertical"]), "--vertical-axis", "z", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert summary["score_components_omitted"] == ["F1 horizontal"] and summary["peak_grf_N"]["horizontal"] is None


def test_a_gap_in_a_recorded_force_component_is_refused_naming_the_forces_file(lab):
    with pytest.raises(RecordingError, match=r"^gap\.mot: series 'total force z' has a gap inside the simulated phase"):
        prepare_trial(lab["trc"], options=_options(lab, "gap"))


def test_a_second_plates_rear_foot_load_at_contact_is_reported(lab):
    trial = prepare_trial(lab["trc"], options=replace(_options(lab, "two"), events=str(lab["events"])))
    rear = trial.metadata["rear_foot"]
    assert rear["front_foot_plate"] == 0
    assert [p["plate"] for p in rear["plates"]] == [1]
    assert rear["plates"][0]["vertical_N"] == pytest.approx(400.0)
    weight = trial.athlete_mass_kg * 9.81
    assert rear["plates"][0]["bw"] == pytest.approx(400.0 / weight, rel=1e-3)
    assert "rear" in rear["note"]
