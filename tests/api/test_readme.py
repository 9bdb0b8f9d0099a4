"""The README's Python example runs as it is written there, and says what it claims."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[2] / "README.md"


def _python_example() -> str:
    text = README.read_text(encoding="utf-8")
    section = text[text.index("From Python:"):]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, "README: no python block after 'From Python:'"
    return match.group(1)


def test_the_readme_example_runs_verbatim(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(_python_example(), str(README), "exec"), namespace)  # noqa: S102 - the README's own code
    result, trial, fit, check = (namespace[k] for k in ("result", "trial", "fit", "check"))
    printed = capsys.readouterr().out.split()
    # what it prints is the peak vertical force in body weights and the release velocity
    assert float(printed[0]) == result.peak_vertical_force_bw
    assert 2.0 < result.peak_vertical_force_bw < 12.0  # a fast bowler's front foot: several body weights
    assert result.success and result.message.startswith("completed") and "held" not in result.message
    assert result.values.ball_release_time == trial.ball_release_time_s  # the recorded release, not held
    assert 20.0 < float(np.hypot(*result.ball_release_velocity)) < 50.0  # a fast delivery, m/s
    header = (tmp_path / "tm.csv").read_text().splitlines()[0].split(",")
    assert {"time_s", "grf_y_N", "ball_vx_m_per_s"} <= set(header)
    assert (tmp_path / "grf.png").stat().st_size > 10_000
    assert fit.stage == "determination" and fit.nfev == 2000 and math.isfinite(fit.objective)
    assert check.stage == "evaluation" and check.shared == fit.parameters and check.nfev == 500
