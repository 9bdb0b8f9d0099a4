"""Issue 18 items 1, 3 and 4 on every bundled trial, checked by ``standalone_check.py``,
which reads the C3D and truth files with ezc3d and numpy alone (no anglesim code).

Also runnable as a script: ``python tests/reference/standalone_check.py DIR``.
"""

from __future__ import annotations

import ast
import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ezc3d")

from tests.reference import standalone_check as check  # noqa: E402

DATA = Path(str(resources.files("anglesim.data") / "reference"))
TRIALS = [t["name"] for t in json.loads((DATA / "manifest.json").read_text())["trials"]]


def test_the_check_imports_nothing_of_anglesim() -> None:
    tree = ast.parse(Path(check.__file__).read_text())
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert not {n for n in names if n.split(".")[0] == "anglesim"}
    assert {n.split(".")[0] for n in names} <= {"__future__", "argparse", "json", "sys", "dataclasses",
                                                 "pathlib", "numpy", "ezc3d"}


def test_the_smoother_recovers_a_known_curve_from_noise() -> None:
    """The Whittaker smoother on a quintic-like curve with 1 mm noise: the residual is the
    noise, and the second derivative, which the mass centre's demand needs, comes back
    to within 10 % of its range (at 300 Hz, 40 frames)."""
    t = np.arange(40) / 300.0
    y = 0.5 * np.sin(2 * np.pi * 4 * t)
    rng = np.random.default_rng(1)
    noisy = y + rng.normal(0, 0.001, t.size)
    assert check.noise_estimate(noisy) == pytest.approx(0.001, rel=0.35)
    s = check.whittaker(noisy[:, None], 0.001)[:, 0]
    assert np.sqrt(np.mean((s - noisy) ** 2)) == pytest.approx(0.001, rel=0.01)
    acc = np.gradient(np.gradient(s, t), t)
    true = -0.5 * (2 * np.pi * 4) ** 2 * np.sin(2 * np.pi * 4 * t)
    inner = slice(5, -5)
    assert np.abs(acc[inner] - true[inner]).max() < 0.1 * np.ptp(true)


@pytest.fixture(scope="module")
def results() -> dict[str, tuple[dict[str, float], list[str]]]:
    return {name: check.check_trial(check.read_trial(DATA, name)) for name in TRIALS}


@pytest.mark.parametrize("name", TRIALS)
def test_one_body_trunk_and_loaded_foot(results: dict, name: str) -> None:
    figures, failures = results[name]
    assert not failures, {k: figures[k] for k in failures}


def test_the_script_passes_the_bundled_set(capsys: pytest.CaptureFixture) -> None:
    assert check.main([str(DATA)]) == 0
    out = capsys.readouterr().out
    assert all(f"{name}: ok" in out for name in TRIALS)
