"""``anglesim simulate`` writes the files a user expects, with the columns the issue names."""

from __future__ import annotations

import csv
import json

import pytest

from anglesim.cli import main

REQUIRED_COLUMNS = ["time_s", "com_x_m", "com_y_m", "com_vx_m_per_s", "com_vy_m_per_s", "trunk_orientation_deg",
                    "grf_x_N", "grf_y_N", "ball_x_m", "ball_y_m", "ball_vx_m_per_s", "ball_vy_m_per_s",
                    "ball_seat_x_m", "ball_seat_y_m", "ball_seat_vx_m_per_s", "ball_seat_vy_m_per_s"]


def test_simulate_writes_timeseries_and_summary(tmp_path, capsys):
    code = main(["simulate", "--trial", "synthetic:1", "--variant", "TM", "--no-plots", "--out", str(tmp_path)])
    assert code == 0
    with (tmp_path / "timeseries.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert set(REQUIRED_COLUMNS) <= set(rows[0])
    assert "left_knee_moment_Nm" in rows[0] and "grf_heel_y_N" in rows[0]
    assert len(rows) == 46  # 0.15 s at 300 Hz
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in ("variant", "athlete_mass_kg", "ball_mass_kg", "ball_release_time_s", "ball_release_velocity_m_per_s"):
        assert key in s
    assert s["variant"] == "TM" and len(s["ball_release_velocity_m_per_s"]) == 2
    assert s["athlete_mass_kg"] == pytest.approx(85.0, abs=1e-3)  # the bundled athlete (6 digits in the file)
    assert "TM: completed" in capsys.readouterr().out
    assert not list(tmp_path.glob(".*tmp"))  # no temporary files left behind


def test_simulate_all_variants_with_plots(tmp_path):
    assert main(["simulate", "--trial", "synthetic:1", "--variant", "all", "--out", str(tmp_path), "--quiet"]) == 0
    for v in ("PM", "HM", "TM"):
        assert (tmp_path / v / "timeseries.csv").exists()
        assert (tmp_path / v / "stick_figure.gif").stat().st_size > 10_000
        assert (tmp_path / v / "joint_moments.png").exists()
    assert (tmp_path / "ground_reaction_force.png").exists()


def test_bad_input_exits_2_with_a_message(tmp_path, capsys):
    bad = tmp_path / "p.toml"
    bad.write_text("[toe]\nvertical_stiffness = 1.0\n")
    assert main(["simulate", "--trial", "synthetic:1", "--parameters", str(bad), "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    assert "missing parameter(s)" in capsys.readouterr().err
