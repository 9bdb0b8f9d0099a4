"""``anglesim study`` end to end with a tiny budget: it succeeds (exit 0, every fit a
success) and reaches a stated score on the engine's own trials; every output exists and
parses; the HTML report renders in a real headless Chromium."""

from __future__ import annotations

import csv
import itertools
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from anglesim.cli import main

TRIALS = "synthetic:1,synthetic:2,synthetic:3,synthetic:4"
#: Every Table 1 row's F at the best of the 2 searches of the tiny budget, on trials the
#: engine made from known parameters: 8.4-10.8 measured. A diverged best point scores
#: 1000 and a penalised one 10 more per penalty, so a search that fails cannot pass.
TINY_STUDY_F = 15.0


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("study")
    code = main(["study", "--trials", TRIALS, "--budget", "tiny", "--out", str(out), "--quiet"])
    assert code == 0
    return out


def test_the_tiny_study_succeeds_and_reaches_its_score(study):
    results = json.loads((study / "results.json").read_text())
    for v, fits in results["variants"].items():
        for stage, fit in fits.items():
            assert fit["success"] and not fit["failures"] and not fit["penalties"], (v, stage, fit["problems"])
            assert fit["objective"] < TINY_STUDY_F, (v, stage, fit["objective"])
    for r in results["table1"]:
        assert 0.0 < r["F"] < TINY_STUDY_F, r


def test_every_output_is_written_and_parses(study):
    results = json.loads((study / "results.json").read_text())
    rows = results["table1"]
    assert {(r["variant"], r["stage"]) for r in rows} == {(v, s) for v in ("PM", "HM", "TM")
                                                          for s in ("determination", "evaluation", "combined")}
    for r in rows:
        assert {"variant", "stage", "F1", "F2", "F3", "F4", "F"} <= set(r)
    combined = [r for r in rows if r["stage"] == "combined"]
    assert all(r["n_trials"] == 4 for r in combined)
    with (study / "table1.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 9
    with (study / "table2.csv").open() as f:
        table2 = list(csv.DictReader(f))
    assert len(table2) == 21 and {"parameter", "unit", "PM", "HM", "TM", "PM_at_limit", "HM_at_limit", "TM_at_limit",
                                  "TM_paper", "TM_lower", "TM_upper", "TM_sd"} <= set(table2[0])
    with (study / "scores.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 3 * 4  # every trial of every variant
    md = (study / "table1.md").read_text()
    assert md.startswith("| score component |") and "F3 (°)" in md
    assert (study / "table2.md").read_text().count("\n|") > 21
    for png in ("figure4_ground_reaction_force.png", "kinematics_PM.png", "kinematics_TM.png", "convergence.png",
                "release_velocity.png", "forces_synthetic1.png", "forces_synthetic4.png"):
        assert (study / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    gif = next(study.glob("stick_figure_*.gif"))
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    for v in ("PM", "HM", "TM"):
        assert json.loads((study / "fits" / v / "determination" / "fit.json").read_text())["variant"] == v
        for k in (1, 2, 3, 4):  # each fitted simulation's time series, for a lab to plot its own way
            with (study / "simulations" / v / f"synthetic{k}" / "timeseries.csv").open() as f:
                rows = list(csv.DictReader(f))
            assert len(rows) > 10 and "time_s" in rows[0]
            summary = json.loads((study / "simulations" / v / f"synthetic{k}" / "summary.json").read_text())
            assert summary["variant"] == v and summary["trial"] == f"synthetic{k}"
    html = (study / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 4 and "data:image/gif;base64," in html
    assert "Table 1" in html and "Table 2" in html


def test_every_independent_search_is_reported_with_its_spread(study):
    """The tiny budget runs 2 independent searches per variant, each with its own
    evaluation; results.json gives every search's final F per variant and stage."""
    results = json.loads((study / "results.json").read_text())
    assert results["searches"] == 2
    for v, fits in results["variants"].items():
        det = fits["determination"]
        assert len(det["searches"]) == 2 and len(det["restarts"]) == 2
        # each search's F is the mean over the trials of F at that search's best point
        # (the best search's F is at most its objective, F plus penalties)
        assert min(det["searches"]) <= det["objective"] + 1e-9
        evaluations = fits["evaluation"]["search_evaluations"]
        assert len(fits["evaluation"]["searches"]) == 2 and len(evaluations) == 2
        assert [e["seed"] for e in evaluations] == [0, 1]
        for stage in ("determination", "evaluation", "combined"):
            row = next(r for r in results["table1"] if r["variant"] == v and r["stage"] == stage)
            searches = row["F_searches"] if stage == "combined" else fits[stage]["searches"]
            assert len(searches) == 2
            assert row["F_searches"] == searches
            assert abs(row["F_search_mean"] - sum(searches) / 2) < 1e-12
            assert abs(row["F_search_sd"] - abs(searches[0] - searches[1]) / 2 ** 0.5) < 1e-9
    md = (study / "table1.md").read_text()
    assert "| F over searches (%) |" in md and "independent searches" in md
    combined = [r for r in results["table1"] if r["stage"] == "combined"]
    close = any(abs(a["F_search_mean"] - b["F_search_mean"]) < a["F_search_sd"] + b["F_search_sd"]
                for a, b in itertools.combinations(combined, 2))
    assert ("differ by less than their spread" in md) == close
    assert ("Every difference is larger than the spread" in md) == (not close)


def test_a_resumed_study_ends_where_the_first_did(study, tmp_path):
    # the checkpoints of the finished study make a resumed run reuse every fit
    copy = tmp_path / "again"
    shutil.copytree(study, copy)
    assert main(["study", "--trials", TRIALS, "--budget", "tiny", "--out", str(copy), "--quiet",
                 "--resume"]) == 0
    a = json.loads((study / "results.json").read_text())["table1"]
    b = json.loads((copy / "results.json").read_text())["table1"]
    assert a == b


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian package 'chromium'; make test "
                                                 "installs it where apt-get can)")
def test_report_renders_its_figures_and_tables_in_headless_chromium(study, tmp_path):
    """The browser loads the page from disk with the network off; the DOM it prints after
    layout must hold the tables and every image decoded (naturalWidth > 0)."""
    probe = tmp_path / "probe.html"
    page = (study / "report.html").read_text()
    script = ("<script>window.addEventListener('load',()=>{const imgs=[...document.images];"
              "const ok=imgs.filter(i=>i.complete&&i.naturalWidth>0).length;"
              "document.body.setAttribute('data-images',imgs.length+':'+ok);"
              "document.body.setAttribute('data-tables',document.querySelectorAll('table').length);});</script>")
    probe.write_text(page.replace("</body>", script + "</body>"))
    cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    assert 'data-tables="4"' in dom
    images = dom.split('data-images="', 1)[1].split('"', 1)[0]
    total, decoded = map(int, images.split(":"))
    assert total >= 5 and decoded == total
    screenshot = tmp_path / "report.png"
    subprocess.run(cmd[:-2] + [f"--screenshot={screenshot}", "--window-size=1200,2000", probe.as_uri()],
                   capture_output=True, timeout=120)
    assert screenshot.exists() and screenshot.stat().st_size > 20_000
