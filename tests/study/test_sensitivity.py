"""``anglesim study --sensitivity`` on a tiny budget: every change is a row of the table,
in Markdown, CSV, results.json and the HTML report (issue 9, item 5)."""

from __future__ import annotations

import csv
import json
import math

import pytest

from anglesim.cli import main
from anglesim.study.sensitivity import changes

from tests.study.helpers import fit_failures

TRIALS = "reference:1,reference:2,reference:3,reference:4"
EXPECTED = ("release time -5 ms", "release time +5 ms", "ball seat -2 cm", "ball seat +2 cm", "ball law",
            "wobbling fraction -0.1", "wobbling fraction +0.1", "scoring window", "spline error estimate x0.5",
            "spline error estimate x2", "plane direction -5°", "plane direction +5°", "start: mass centre",
            "front foot start -2 mm", "front foot start +2 mm")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from anglesim.recording.trial import reference_trials

    if len(reference_trials()) < 4:
        pytest.skip("fewer than four bundled reference recordings")
    out = tmp_path_factory.mktemp("sensitivity")
    code = main(["study", "--trials", TRIALS, "--budget", "tiny", "--restarts", "1", "--sensitivity",
                 "--out", str(out), "--quiet"])
    # every fit of the tiny budget finishes (exit 0): a diverged or unfinished one fails here
    assert fit_failures(out) == {} and code == 0
    return out


def test_the_sensitivity_table_has_every_row(study):
    assert len(changes()) == len(EXPECTED)
    for change, expected in zip(changes(), EXPECTED):
        assert change.description.startswith(expected)
    with (study / "sensitivity.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {(r["variant"], r["change"]) for r in rows} == {(v, c.key) for v in ("PM", "HM", "TM") for c in changes()}
    for r in rows:  # a recording can be prepared again, so every change was made
        assert r["note"] == "" and math.isfinite(float(r["dF_percent"])), r
    md = (study / "sensitivity.md").read_text()
    for expected in EXPECTED:
        assert md.count(f"| {expected}") == 3, expected
    results = json.loads((study / "results.json").read_text())
    assert len(results["sensitivity"]) == 3 * len(EXPECTED)
    html = (study / "report.html").read_text()
    assert "id='sensitivity'" in html and html.count("plane direction +5°") == 3


def test_a_change_moves_what_it_should(study):
    rows = {(r["variant"], r["change"]): r for r in json.loads((study / "results.json").read_text())["sensitivity"]}
    results = json.loads((study / "results.json").read_text())
    for v in ("PM", "HM", "TM"):
        # F1 over more frames; the release-time search moved by 5 ms moves F4. (On the
        # first round's set, with the ball in the palm and the lab release 12 ms late, it moved
        # F4 by more than a point; on the rebuilt set, the release rule within a frame of the
        # true release, HM moved it by 0.2: the bound is that it moves.)
        assert abs(rows[(v, "scoring_window")]["dF1"]) > 0.1, rows[(v, "scoring_window")]
        for key in ("release_time_minus", "release_time_plus"):
            assert abs(rows[(v, key)]["dF4"]) > 0.05, rows[(v, key)]
        # the start 1-2 cm lower compresses the heel by that much more: the forces move
        assert abs(rows[(v, "mass_centre_start")]["dF1"]) > 0.1, rows[(v, "mass_centre_start")]
        # 2 mm of the foot's start moves the first samples' force, and with it F1, both ways
        low, high = rows[(v, "start_height_minus")]["dF1"], rows[(v, "start_height_plus")]["dF1"]
        assert low != 0.0 and high != 0.0 and low != high, (low, high)
