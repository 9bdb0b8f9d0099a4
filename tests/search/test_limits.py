"""A fitted value at a limit of its search is flagged: in the space, in ``fit.json``, in
Table 2 and in the report (issue 9: the bounds, not the data, may have decided it)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from anglesim.search.annealing import AnnealingSettings
from anglesim.search.fit import determine, evaluate
from anglesim.search.settings import ProblemSettings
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
    """The recording's release time put 8 ms after the true one, its release-time search
    (5 ms either side) the only free value: a later release throws the ball faster, so the
    best point lies on the lower bound."""
    recorded, true_trial = synthetic_recording
    late = dataclasses.replace(recorded, ball_release_time_s=recorded.ball_release_time_s + 0.008)
    name = f"{recorded.name}:ball_release_time"
    bounds = load_bounds()
    bounds["parameter"] = {f"{recorded.name}:{p}": {"fixed": v} for p, v in true_trial.items() if p != "ball_release_time"}
    det = determine(bowler, "TM", [late], problem=ProblemSettings(bounds=bounds, fixed=truth), budget=100, seed=0,
                    annealing=SETTINGS)
    assert set(det.at_limits) == {name}
    half = bounds["trial"]["ball_release_time"]["half_width"]
    assert det.at_limits[name]["limit"] == "lower"
    assert det.at_limits[name]["bound"] == pytest.approx(late.ball_release_time_s - half)
    paths = det.write(tmp_path / "determination")
    assert json.loads(paths["json"].read_text())["at_limits"][name]["limit"] == "lower"
    ev = evaluate(bowler, "TM", recorded, det.shared, budget=20, seed=0, annealing=SETTINGS)
    outcome = StudyOutcome(StudyConfig(), bowler, {recorded.name: recorded}, {"TM": VariantOutcome("TM", det, ev)},
                           0.0)
    md = table2_markdown(outcome)
    row = next(line for line in md.splitlines() if line.startswith(f"| TM | {recorded.name} |") and "0.11" in line)
    assert row.rstrip(" |").endswith(f"{AT_LIMIT_MARK}lower")  # the release time, the table's last column
    assert sum(AT_LIMIT_MARK in line for line in md.splitlines() if line.startswith("| ")) == 1 + bool(ev.at_limits)
    assert ",lower" not in table2_csv(outcome)  # no shared parameter was searched, none at a limit
    page = at_limits_html(outcome)
    assert f"TM determination: {name}" in page and "at its lower bound" in page
