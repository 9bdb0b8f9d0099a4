"""The inspect command: table, JSON and plot, from a C3D written by the trial tests' writer."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from anglesim.cli import build_parser
from anglesim.cli import main as anglesim_main

from .test_trial import CONTACT_FRAME, RATE_HZ, RELEASE_FRAME, write_bowling_c3d


def main(argv: list[str]) -> int:
    return anglesim_main(["inspect", *argv])


@pytest.fixture(scope="module")
def delivery(tmp_path_factory):
    return write_bowling_c3d(tmp_path_factory.mktemp("inspect") / "delivery.c3d")[0]


def test_json_has_the_keys(delivery, capsys):
    assert main([str(delivery), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("file", "points", "plates", "events", "phase", "ball_release_velocity_m_per_s", "splines",
                "initial_conditions", "problems"):
        assert key in summary
    events = summary["events"]
    assert events["front_foot_contact"] == pytest.approx(CONTACT_FRAME / RATE_HZ)
    assert events["ball_release"] == pytest.approx(RELEASE_FRAME / RATE_HZ, abs=1.0 / RATE_HZ)
    assert summary["points"]["rate_hz"] == RATE_HZ and summary["plates"][0]["rate_hz"] == 4 * RATE_HZ
    assert summary["phase"]["contact_frame"] == CONTACT_FRAME
    assert len([k for k in summary["splines"] if ":" in k]) == 18
    assert all({"error", "residual_rms"} <= set(v) for v in summary["splines"].values())
    assert summary["problems"] == []


def test_table_and_plot(delivery, tmp_path, capsys):
    out = tmp_path / "figure.png"
    assert main([str(delivery), "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "front-foot contact 0.1500 s" in text
    assert "angle:right_wrist" in text and "deg" in text and "residual" in text
    assert out.is_file() and out.stat().st_size > 10_000


def test_json_of_a_file_the_model_cannot_use(running_path, capsys):
    # A real running stance: plates but no joint-centre markers or ball.
    assert main([str(running_path), "--json"]) == 2
    summary = json.loads(capsys.readouterr().out)
    assert summary["events"]["ball_release"] is None
    assert summary["events"]["front_foot_contact"] == pytest.approx(0.04, abs=0.01)
    assert "phase" not in summary
    assert any("LTOE" in p for p in summary["problems"])


def test_registers_on_a_parser(delivery):
    args = build_parser().parse_args(["inspect", str(delivery), "--json", "--measurements", "m.txt"])
    assert args.command == "inspect" and args.json and args.measurements == "m.txt" and callable(args.func)


def test_runs_as_a_module(delivery):
    done = subprocess.run([sys.executable, "-m", "anglesim", "inspect", str(delivery), "--json"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["phase"]["release_frame"] in (RELEASE_FRAME - 1, RELEASE_FRAME, RELEASE_FRAME + 1)


def test_absent_file(capsys, tmp_path):
    assert main([str(tmp_path / "absent.c3d")]) == 2
    assert "absent.c3d: no such recording file" in capsys.readouterr().err
