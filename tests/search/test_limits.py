"""A fitted value at a limit of its search is flagged: in the space, in ``fit.json``, in
Table 2 and in the report (issue 9: the bounds, not the data, may have decided it)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from anglesim.search.annealing import AnnealingSettings
from anglesim.search.fit import determine, evaluate
from anglesim.search.space import LIMIT_FRACTION, build_space, load_bounds
from anglesim.study.config import StudyConfig
from anglesim.study.report import AT_LIMIT_MARK, at_limits_html, table2_csv, table2_markdown
from anglesim.study.run import StudyOutcome, VariantOutcome

SETTINGS = AnnealingSettings(initial_temperature=0.3, temperature_reduction=0.7, sweeps_per_adjustment=10,
                             adjustments_per_temperature=3)
NAME = "heel.natural_length"


def test_the_space_flags_values_within_two_percent_of_a_bound(bowler, synthetic_recording):
    recorded, _ = synthetic_recording
    space = build_space(bowler, [recorded], load_bounds())
    lo, hi = space.free_lower, space.free_upper
    k = space.free_names.index(NAME)
    x = space.free_start.copy()
    assert space.at_limits(x) == {}  # the default start is inside every range
    for fraction, flagged in ((0.0, True), (0.5 * LIMIT_FRACTION, True), (2.5 * LIMIT_FRACTION, False)):
        x[k] = hi[k] - fraction * (hi[k] - lo[k])
        flags = space.at_limits(x)
        assert (NAME in flags) is flagged, fraction
        if flagged:
            assert flags[NAME]["limit"] == "upper" and flags[NAME]["bound"] == space.upper[space.names.index(NAME)]
    # a log-scaled kind is judged in the logarithm the search moves in
    j = space.free_names.index("heel.vertical_stiffness")
    x = space.free_start.copy()
    x[j] = lo[j] + 0.01 * (hi[j] - lo[j])
    flags = space.at_limits(x)
    assert flags["heel.vertical_stiffness"]["limit"] == "lower"
    assert flags["heel.vertical_stiffness"]["value"] == pytest.approx(np.exp(x[j]))
    # per-trial values too, by their trial-qualified names
    r = space.free_names.index("synthetic1:ball_release_time")
    x = space.free_start.copy()
    x[r] = lo[r]
    assert space.at_limits(x)["synthetic1:ball_release_time"]["limit"] == "lower"


def test_a_fit_pushed_onto_a_bound_says_so_in_fit_json_table2_and_the_report(bowler, truth, synthetic_recording,
                                                                              tmp_path):
    """The heel's natural length is searched above its true value only, every other value
    held at the truth: the best point lies on the lower bound."""
    recorded, true_trial = synthetic_recording
    bounds = load_bounds()
    t = truth[NAME]
    bounds["parameter"] = {NAME: {"lower": t + 0.004, "upper": t + 0.02, "start": t + 0.012}}
    for p in true_trial:
        bounds["parameter"][f"{recorded.name}:{p}"] = {"fixed": true_trial[p]}
    fixed = {k: v for k, v in truth.items() if k != NAME}
    det = determine(bowler, "TM", [recorded], bounds=bounds, fixed=fixed, budget=200, seed=0, settings=SETTINGS)
    assert set(det.at_limits) == {NAME}
    assert det.at_limits[NAME]["limit"] == "lower" and det.at_limits[NAME]["bound"] == pytest.approx(t + 0.004)
    paths = det.write(tmp_path / "determination")
    assert json.loads(paths["json"].read_text())["at_limits"][NAME]["limit"] == "lower"
    ev = evaluate(bowler, "TM", recorded, det.shared, budget=20, seed=0, settings=SETTINGS)
    outcome = StudyOutcome(StudyConfig(), bowler, {recorded.name: recorded}, {"TM": VariantOutcome("TM", det, ev)},
                           0.0)
    md = table2_markdown(outcome)
    row = next(line for line in md.splitlines() if line.startswith(f"| {NAME} "))
    assert f"{AT_LIMIT_MARK}lower" in row
    assert sum(AT_LIMIT_MARK in line for line in md.splitlines() if line.startswith("| ")) == 1 + len(ev.at_limits)
    assert f"{NAME},m," in table2_csv(outcome) and ",lower" in table2_csv(outcome).split(f"{NAME},")[1].split("\n")[0]
    page = at_limits_html(outcome)
    assert f"TM determination: {NAME}" in page and "at its lower bound" in page
