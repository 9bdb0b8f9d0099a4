"""The body from what a lab gives (issue 22 item 6): a C3D's PROCESSING mass and height
scale the bundled body where no measurement file, mass and height or model is given, and
every output names the body used; the bundled athlete's own file keeps his body."""

from __future__ import annotations

import json

import ezc3d
import pytest

from anglesim.cli import main
from anglesim.recording.trial import prepare_trial, trial_path


@pytest.fixture(scope="module")
def lighter(tmp_path_factory):
    """reference:1 with PROCESSING 72 kg, 1.80 m (the bundled athlete is 85 kg, 1.94 m)."""
    c3d = ezc3d.c3d(str(trial_path("reference:1")))
    c3d["parameters"]["PROCESSING"]["Bodymass"]["value"] = [72.0]
    c3d["parameters"]["PROCESSING"]["Height"]["value"] = [1.80]
    path = tmp_path_factory.mktemp("body") / "lighter.c3d"
    c3d.write(str(path))
    return path


def test_processing_mass_and_height_scale_the_body(lighter):
    trial = prepare_trial(lighter)
    body = trial.metadata["body"]
    assert body["approximate"] is True and body["mass_kg"] == 72.0
    assert body["height_m"] == pytest.approx(1.80, abs=1e-6)  # float32 in the file
    assert "mass and height PROCESSING of lighter.c3d" in body["note"]
    assert trial.athlete_mass_kg == pytest.approx(72.0, rel=1e-4)  # yeadon's segments total the mass asked
    assert trial.metadata["mass_check"]["status"] == "ok"


def test_given_mass_and_height_win_and_the_bundled_file_keeps_the_bundled_body(lighter):
    from anglesim.recording.read import RecordingOptions
    from anglesim.recording.trial import AthleteMassWarning

    with pytest.warns(AthleteMassWarning, match="PROCESSING:Bodymass is 72.00 kg"):  # the file's mass disagrees
        given = prepare_trial(lighter, options=RecordingOptions(mass_kg=90.0, height_m=1.90))
    assert given.metadata["body"]["mass_kg"] == 90.0 and "mass and height given" in given.metadata["body"]["note"]
    bundled = prepare_trial(trial_path("reference:1"))
    assert bundled.metadata["body"]["source"] == "bundled"


def test_every_command_names_the_body(lighter, capsys, tmp_path):
    assert main(["inspect", str(lighter)]) == 0
    text = capsys.readouterr().out
    assert "subject     72.0 kg, 1.800 m (the file's PROCESSING)" in text
    assert "body        approximation:" in text and "PROCESSING of lighter.c3d" in text
    code = main(["simulate", "--trial", str(lighter), "--no-plots", "--out", str(tmp_path / "s")])
    text = capsys.readouterr().out
    assert code == 0 and "lighter: body approximation:" in text
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["recording"]["body"]["mass_kg"] == 72.0
    assert summary["athlete_mass_kg"] == pytest.approx(72.0, rel=1e-4)
    main(["inspect", "reference:1"])
    assert "body        the bundled athlete (85 kg, 1.94 m)" in capsys.readouterr().out
