"""``anglesim study --dose-response`` at a tiny budget on two separation scales: the family
members are built into the output folder (needs mujoco; ~0.5 s a delivery), each member's
study is written whole, and the table and figure have a row per scale and variant.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from anglesim.cli import main
from anglesim.study.config import StudyConfig
from anglesim.study.dose import member_config, member_dir, member_is_built, parse_scales

from tests.study.helpers import fit_failures

# The module's fixture builds its family members (K = 0 with the per-member technique
# search) and runs their studies before its first test: 645 s measured under load, near
# the suite's 900 s.
pytestmark = pytest.mark.timeout(3000)

SCALES = (0.0, 1.0)


@pytest.fixture(scope="module")
def dose(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    # only the tests of a built family need these: the config and the scales' checks do not
    pytest.importorskip("ezc3d")
    pytest.importorskip("mujoco", reason="install anglesim[reference] to build the known-answer family")
    out = tmp_path_factory.mktemp("dose")
    code = main(["study", "--dose-response", "--scales", "0,1", "--trials", "reference:1,reference:2",
                 "--budget", "tiny", "--restarts", "2", "--out", str(out), "--quiet"])
    return out, code


def test_the_table_and_figure_have_every_scale_and_variant(dose: tuple[Path, int]) -> None:
    out, code = dose
    # every fit on both family members finishes (exit 0): a diverged or unfinished one fails here
    assert {k: fit_failures(out / f"K{k:g}") for k in SCALES} == {k: {} for k in SCALES} and code == 0
    with (out / "dose_response.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {(float(r["K"]), r["variant"]) for r in rows} == {(k, v) for k in SCALES for v in ("PM", "HM", "TM")}
    assert len(rows) == 6
    for r in rows:
        for c in ("F_percent", "F1_percent", "F2_percent", "F3_deg", "F4_percent", "determination_F",
                  "searches_F_min", "searches_F_max"):
            assert math.isfinite(float(r[c])), (r["K"], r["variant"], c)
        assert int(r["searches"]) == 2 and float(r["searches_F_min"]) <= float(r["searches_F_max"])
        # the determination's objective is its best search's
        assert float(r["determination_F"]) == pytest.approx(float(r["searches_F_min"]))
    md = (out / "dose_response.md").read_text()
    assert md.startswith("Budget tiny.") and md.count("\n| 0 |") == 3 and md.count("\n| 1 |") == 3
    assert (out / "dose_response.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_each_member_is_built_once_and_its_study_reports_the_mechanism(dose: tuple[Path, int]) -> None:
    out, _ = dose
    for k in SCALES:
        folder = member_dir(out, k)
        assert member_is_built(folder, k) and not member_is_built(folder, k + 0.5)
        assert json.loads((folder / "manifest.json").read_text())["separation_scale"] == k
        html = (out / f"K{k:g}" / "report.html").read_text()
        assert "id='mechanism'" in html
        with (out / f"K{k:g}" / "mechanism.csv").open() as f:
            assert len(list(csv.DictReader(f))) == 6  # three variants on two trials


def test_the_config_runs_on_the_members_recordings(tmp_path: Path) -> None:
    (tmp_path / "bowl_02.c3d").write_bytes(b"")
    (tmp_path / "bowl_09.c3d").write_bytes(b"")
    cfg = member_config(StudyConfig(determination=("reference:2",), evaluation="reference:1"), tmp_path, 0.5)
    assert cfg.determination == (str(tmp_path / "bowl_09.c3d"),) and cfg.evaluation == str(tmp_path / "bowl_02.c3d")
    with pytest.raises(ValueError, match="not a reference:N"):
        member_config(StudyConfig(determination=("synthetic:1",)), tmp_path, 0.5)
    with pytest.raises(ValueError, match="has 2 recording"):
        member_config(StudyConfig(evaluation="reference:3"), tmp_path, 0.5)


def test_bad_scales_are_refused_naming_the_entry(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert parse_scales("0, 0.5,1") == (0.0, 0.5, 1.0)
    for text, says in (("0,x", "'x' is not a number"), ("0,-1", "at least 0"), ("1,1", "given twice")):
        with pytest.raises(ValueError, match=says):
            parse_scales(text)
    assert main(["study", "--dose-response", "--scales", "0,nope", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "'nope' is not a number" in capsys.readouterr().err
