"""``anglesim study --models``: every variant on the paper's one-piece trunk and on the
two-segment trunk, side by side (issue 19, items 2 and 5), with a tiny budget on the
engine's own synthetic trials (each model's trials are its own simulations)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from anglesim.cli import main

from tests.study.helpers import fit_failures

TRIALS = "synthetic:1,synthetic:2,synthetic:3"
MODELS = ("fast_bowler", "fast_bowler_two_segment_trunk")
LABELS = [f"{v} {m}" for m in MODELS for v in ("PM", "HM", "TM")]


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("two_models")
    code = main(["study", "--trials", TRIALS, "--budget", "tiny", "--models", ",".join(MODELS), "--out", str(out),
                 "--quiet"])
    # every fit on both models finishes (exit 0): a diverged or unfinished one fails here
    assert fit_failures(out) == {} and code == 0
    return out


def test_table1_has_six_columns_of_results_per_stage(study):
    md = (study / "table1.md").read_text()
    header = md.splitlines()[0]
    for stage in ("determination", "evaluation", "combined"):
        assert [label for label in LABELS if f" {stage} {label} |" in header] == LABELS
    row = next(line for line in md.splitlines() if line.startswith("| F (%)"))
    cells = [c.strip() for c in row.strip("|").split("|")][1:]
    # a spread over the trials in every determination and combined column (evaluation: one trial)
    assert len(cells) == 18 and all("±" in c for c in cells[:6] + cells[12:])
    searches = next(line for line in md.splitlines() if line.startswith("| F over searches"))
    assert all("±" in c for c in [c.strip() for c in searches.strip("|").split("|")][1:])
    with (study / "table1.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {r["variant"] for r in rows} == set(LABELS) and len(rows) == 18


def test_every_small_fit_succeeds_with_a_finite_score(study):
    results = json.loads((study / "results.json").read_text())
    assert results["models"] == list(MODELS)
    assert list(results["variants"]) == LABELS
    for label, fits in results["variants"].items():
        assert results["labels"][label] == {"model": label.split(" ")[1], "variant": label.split(" ")[0]}
        for stage in ("determination", "evaluation"):
            fit = fits[stage]
            assert fit["status"] == 0 and fit["status_name"] == "completed" and not fit["failures"], (label, stage, fit["failures"])
            assert math.isfinite(fit["objective"]) and 0.0 < fit["objective"] < 100.0, (label, stage)
    for row in results["table1"]:
        assert math.isfinite(row["F"]) and math.isfinite(row["F_search_mean"])


def test_the_comparison_is_measured_from_the_searches(study):
    """results.json's comparison: per model and variant the combined F over searches (the
    Table 1 row's mean and SD), and each assumption's cost as their difference."""
    results = json.loads((study / "results.json").read_text())
    comparison = results["comparison"]
    table = {r["variant"]: r for r in results["table1"] if r["stage"] == "combined"}
    for model in MODELS:
        for variant in ("PM", "HM", "TM"):
            row, own = table[f"{variant} {model}"], comparison["scores"][model][variant]
            assert own["F_mean"] == pytest.approx(row["F_search_mean"], rel=1e-12)
            assert own["F_sd"] == pytest.approx(row["F_search_sd"], rel=1e-12)
        scores = comparison["scores"][model]
        assert comparison["coincident_centres"][model]["PM-TM"]["cost_F"] == \
            pytest.approx(scores["PM"]["F_mean"] - scores["TM"]["F_mean"], rel=1e-12)
    for variant in ("PM", "HM", "TM"):
        cost = comparison["rigid_trunk"][MODELS[1]][variant]
        assert cost["cost_F"] == pytest.approx(comparison["scores"][MODELS[0]][variant]["F_mean"]
                                               - comparison["scores"][MODELS[1]][variant]["F_mean"], rel=1e-12)
    assert comparison["larger"] in ("rigid trunk", "coincident centres")
    t, c = comparison["rigid_trunk_F"], comparison["coincident_centres_F"]
    assert comparison["larger"] == ("rigid trunk" if abs(t) > abs(c) else "coincident centres")
    assert f"{t:+.2f}" in comparison["sentence"] and f"{c:+.2f}" in comparison["sentence"]
    assert comparison["sentence"] in (study / "comparison.md").read_text()


def test_the_report_shows_both_models(study):
    html = (study / "report.html").read_text()
    assert "Which assumption costs more" in html
    for label in LABELS:
        assert f"combined {label}" in html
    for v in ("PM", "HM", "TM"):
        for m in MODELS:
            assert (study / f"kinematics_{v}_{m}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert (study / "fits" / m / v / "determination" / "fit.json").is_file()
            assert (study / "simulations" / m / v / "synthetic3" / "summary.json").is_file()
    assert html.count("data:image/png;base64,") >= 8


def test_a_model_named_twice_is_refused(tmp_path, capsys):
    code = main(["study", "--trials", TRIALS, "--budget", "tiny", "--models", "fast_bowler,fast_bowler",
                 "--out", str(tmp_path / "out"), "--quiet"])
    assert code != 0
    assert "--models names a model twice" in capsys.readouterr().err


def test_the_config_names_the_models(tmp_path):
    from anglesim.study.config import load_config

    path = tmp_path / "study.toml"
    path.write_text('[study]\nmodels = ["fast_bowler", "fast_bowler_two_segment_trunk"]\n')
    assert load_config(path).model_specs == MODELS
    assert load_config(None).model_specs == (None,)  # the paper's one model by default
    path.write_text('[study]\nmodels = ["fast_bowler", "fast_bowler"]\n')
    with pytest.raises(ValueError, match="names a model twice"):
        load_config(path)
