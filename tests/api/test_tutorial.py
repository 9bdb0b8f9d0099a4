"""Every command of docs/tutorial.md runs, in order, in one folder, and succeeds.

Each ``sh`` block runs as one bash script under ``set -euo pipefail`` (so a command that
exits non-zero fails the test and names itself), with ``anglesim`` and ``python`` this
interpreter; each ``python`` block runs in this interpreter after them, in the same folder.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest



ROOT = Path(__file__).resolve().parents[2]
TUTORIAL = ROOT / "docs" / "tutorial.md"


def _blocks() -> list[tuple[str, str]]:
    return re.findall(r"```(sh|python)\n(.*?)```", TUTORIAL.read_text(encoding="utf-8"), flags=re.S)


def test_the_tutorial_has_a_study_and_a_plot():
    text = "\n".join(code for _, code in _blocks())
    for step in ("anglesim inspect", "anglesim simulate", "anglesim fit", "anglesim evaluate", "anglesim study",
                 "an.plots."):
        assert step in text, step


@pytest.mark.timeout(3600)  # a fit, an evaluation and a tiny study: minutes on a loaded machine
def test_every_command_of_the_tutorial_runs(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg"}
    prelude = (f'set -euo pipefail\nanglesim() {{ "{sys.executable}" -m anglesim "$@"; }}\n'
               f'python() {{ "{sys.executable}" "$@"; }}\nset -x\n')
    for k, (kind, code) in enumerate(_blocks()):
        if kind == "sh":
            run = subprocess.run(["bash", "-c", prelude + code], cwd=tmp_path, env=env, capture_output=True,
                                 text=True, timeout=3600)
        else:
            run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True,
                                 text=True, timeout=600)
        assert run.returncode == 0, f"block {k + 1} ({kind}) failed:\n{run.stderr[-3000:]}"
    # what the steps say they make
    assert (tmp_path / "bowl_1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "sim" / "timeseries.csv").is_file()
    assert (tmp_path / "fit" / "parameters.toml").is_file() and (tmp_path / "eval" / "fit.json").is_file()
    assert (tmp_path / "study" / "table1.md").is_file() and (tmp_path / "study" / "report.html").is_file()
    assert (tmp_path / "bowl_4_ground_reaction.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
