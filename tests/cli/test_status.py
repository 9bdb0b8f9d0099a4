"""Honest status and outputs a lab can use: a result that is not a success says so (exit 1,
on stderr with ``--quiet`` too, and in the file itself); files are made with the user's
umask; checkpoints are written by default; ``evaluate`` keeps to its own folder;
``simulate`` uses the per-trial values a parameter file gives its trial."""

from __future__ import annotations

import json
import os
import stat
import tomllib
from pathlib import Path

import pytest

from anglesim.cli import main
from anglesim.files import atomic_write_text
from anglesim.recording.trial import trial_path

DATA = Path(__file__).resolve().parents[2] / "src" / "anglesim" / "data"


@pytest.fixture
def diverging_bounds(tmp_path) -> Path:
    """The default bounds with every vertical stiffness at 1e11-1e12 N/m: stiffer than the
    integration step can follow, so that every simulation of a search diverges."""
    text = (DATA / "bounds" / "default.toml").read_text()
    head, rest = text.split("[kind.vertical_stiffness]", 1)
    rest = rest.split("\n[", 1)[1]
    path = tmp_path / "diverging.toml"
    path.write_text(head + '[kind.vertical_stiffness]\nlower = 1e11\nupper = 1e12\nstart = 5e11\nunit = "N/m"\n'
                    'scale = "log"\n\n[' + rest)
    return path


def test_a_fit_in_which_every_simulation_diverged_is_not_a_success(tmp_path, diverging_bounds, capsys):
    out = tmp_path / "fit"
    code = main(["fit", "synthetic:1", "--bounds", str(diverging_bounds), "--budget", "8", "--quiet",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert "not a success" in err and "synthetic1 diverged" in err
    fit = json.loads((out / "fit.json").read_text())
    assert fit["success"] is False and fit["scores"][0]["F"] == 1000.0
    assert (out / "parameters.toml").read_text().startswith("# NOT A SUCCESS: the simulation of synthetic1 diverged")


def test_a_diverged_simulation_exits_1_and_says_so_in_quiet_mode(tmp_path, capsys):
    paper = (DATA / "parameters" / "paper_table2_TM.toml").read_text()
    stiff = tmp_path / "stiff.toml"
    stiff.write_text("\n".join(line.replace("vertical_stiffness = ", "vertical_stiffness = 1e12 #")
                               for line in paper.splitlines()))
    assert main(["simulate", "--parameters", str(stiff), "--no-plots", "--quiet", "--out", str(tmp_path / "s")]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "TM did not succeed on " in captured.err and ": diverged" in captured.err
    assert "bowl_36.c3d" in captured.err  # the recording the run diverged on (reference:1)
    assert json.loads((tmp_path / "s" / "summary.json").read_text())["success"] is False


def test_simulate_takes_the_per_trial_values_a_parameter_file_gives_its_trial(tmp_path):
    paper = (DATA / "parameters" / "paper_table2_TM.toml").read_text()
    given = tmp_path / "given.toml"
    name = trial_path("reference:1").stem  # simulate's default trial
    given.write_text(paper + f'\n[trials."{name}"]\nball_release_time = 0.125\ninitial_com_velocity_x = 4.5\n')
    code = main(["simulate", "--parameters", str(given), "--no-plots", "--quiet", "--out", str(tmp_path / "s")])
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert (code, summary["success"]) == (0, True)
    assert summary["ball_release_time_s"] == pytest.approx(0.125, abs=1e-12)


def test_a_fits_parameter_file_holds_its_per_trial_values_as_tables(tmp_path):
    main(["fit", "synthetic:1", "--budget", "30", "--quiet", "--out", str(tmp_path)])
    with (tmp_path / "parameters.toml").open("rb") as f:
        written = tomllib.load(f)
    fit = json.loads((tmp_path / "fit.json").read_text())
    assert written["trials"]["synthetic1"] == fit["per_trial"]["synthetic1"]


def test_checkpoints_by_default_and_none_when_asked(tmp_path):
    main(["fit", "synthetic:1", "--budget", "20", "--quiet", "--out", str(tmp_path / "a")])
    assert (tmp_path / "a" / "fit.ckpt").is_file()
    main(["fit", "synthetic:1", "--budget", "20", "--quiet", "--no-checkpoint", "--out", str(tmp_path / "b")])
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["fit.json", "parameters.toml"]


def test_evaluate_writes_to_its_own_folder_by_default(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # 30 evaluations from the bounds' start on the two synthetic trials: a success (0), measured
    assert main(["fit", "synthetic:1", "synthetic:2", "--budget", "30", "--quiet"]) == 0
    before = (tmp_path / "fit-output" / "fit.json").read_bytes()
    main(["evaluate", "synthetic:3", "--parameters", "fit-output/parameters.toml", "--budget", "10", "--quiet"])
    assert json.loads((tmp_path / "evaluate-output" / "fit.json").read_text())["stage"] == "evaluation"
    assert (tmp_path / "fit-output" / "fit.json").read_bytes() == before


def test_outputs_are_made_with_the_users_umask(tmp_path):
    previous = os.umask(0o027)
    try:
        atomic_write_text(tmp_path / "a.txt", "text\n")
        main(["fit", "synthetic:1", "--budget", "10", "--quiet", "--out", str(tmp_path / "fit")])
    finally:
        os.umask(previous)
    for path in (tmp_path / "a.txt", tmp_path / "fit" / "fit.json", tmp_path / "fit" / "parameters.toml",
                 tmp_path / "fit" / "fit.ckpt"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o640, path


def test_an_internal_error_is_one_line_and_a_log_with_the_traceback(capsys):
    """Whatever a command raises that is not bad input (here a bug: a division by zero)
    ends as exit 3, one line asking for a report, and the traceback in a log file."""
    import argparse

    from anglesim.cli import EXIT_INTERNAL, run_command

    def broken(args: argparse.Namespace) -> int:
        return 1 // 0

    code = run_command(argparse.Namespace(command="fit", func=broken))
    err = capsys.readouterr().err
    assert code == EXIT_INTERNAL == 3
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "internal error (ZeroDivisionError" in err and "please report it" in err
    log = Path(err.rsplit("the traceback is in ", 1)[1].strip())
    text = log.read_text()
    assert "Traceback (most recent call last)" in text and "return 1 // 0" in text
    log.unlink()
