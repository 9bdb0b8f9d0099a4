"""``anglesim optimise --out DIR`` end to end at the tiny budget: it runs the determination it
needs, the angle-driven evaluation, the match and the optimisation, and writes the files
a coach opens (issue 21, "Shown by"); a second run reuses the determination."""

from __future__ import annotations

import json
import math

from anglesim.cli import main


def test_optimise_writes_its_report_and_reuses_the_determination(tmp_path, capsys):
    out = tmp_path / "opt"
    config = tmp_path / "technique.toml"
    config.write_text('[technique]\nbudget = "tiny"\n\n[technique.robustness]\nperturbations = ["none", "all_later"]\n')
    assert main(["optimise", str(config), "--out", str(out), "--no-animation", "--quiet"]) == 0
    data = json.loads((out / "results.json").read_text())
    for key in ("score", "ball_speed_m_per_s", "angle_driven_score"):
        assert math.isfinite(data["matched"][key]), key
    assert math.isfinite(data["optimised"]["ball_speed_m_per_s"])
    assert isinstance(data["binding_constraints"], list)
    assert data["speed_gain_m_per_s"] == data["optimised"]["ball_speed_m_per_s"] - data["matched"]["ball_speed_m_per_s"]
    assert set(data["optimised"]["speeds_by_perturbation_m_per_s"]) == {"none", "all_later"}
    for name in ("report.html", "changes.csv", "constraints.csv", "loads.csv", "histories.csv", "joint_angles.png",
                 "activations.png", "ground_force.png"):
        assert (out / name).stat().st_size > 0, name
    assert "reusing the determination" not in capsys.readouterr().out
    assert main(["match", str(config), "--out", str(out), "--no-animation"]) == 0
    assert "reusing the determination" in capsys.readouterr().out
