"""The mechanism table: each variant's link system placed on the recorded mid-hip and trunk
angle, against the 3D truth, with no dynamics (anglesim.study.mechanism).

Physical expectations, on the first bundled delivery (bowl_36) and on the same delivery rebuilt at
separation scale 0 (about 1 s, needs mujoco):

- PM puts both hips at the mid-hip, so its hip error is half the projected hip
  separation (RMS over contact to release) up to the recording's error on the mid-hip;
  HM places the hips on the recorded pelvis, so its error is of the markers' noise.
- The legs are equal in mass and the pelvis is centred on the mid-hip, so widening the
  hips does not move the mass centre: PM and HM's mass centres are the same.
- At K = 0 the projected separations are under 1 cm, so PM, HM and TM agree on the hips.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from anglesim.recording.landmarks import model_with_landmarks
from anglesim.simulation.trials import load_trials
from anglesim.study.config import StudyConfig
from anglesim.study.mechanism import (
    COLUMNS,
    mechanism_csv,
    mechanism_markdown,
    mechanism_rows,
    phase_frames,
    truth_path,
    truth_points,
)
from anglesim.study.run import study_model

DATA = Path(str(resources.files("anglesim.data") / "reference"))
MANIFEST = json.loads((DATA / "manifest.json").read_text())

# Marker noise (anglesim.reference.recording.MARKER_NOISE_M, ~1 mm a coordinate) through
# the mid-hip and trunk angle, and the spline's smoothing: 5 mm is generous for HM's hips.
NOISE_MM = 5.0


def _rows(spec: str):
    model = study_model(StudyConfig())
    trials = load_trials([spec], model=model)
    model = model_with_landmarks(model, trials)
    return {r["variant"]: r for r in mechanism_rows(model, ("PM", "HM", "TM"), trials)}, trials[0]


def _half_separation_rms_mm(trial) -> float:
    with np.load(truth_path(trial)) as truth:
        hips = truth_points(trial, {k: truth[k] for k in truth.files})["hips"][phase_frames(trial)]
    half = 0.5 * np.linalg.norm(hips[:, 0] - hips[:, 1], axis=-1)
    return 1000.0 * float(np.sqrt(np.mean(half ** 2)))


def test_pm_hip_error_is_half_the_separation_and_hm_places_the_hips() -> None:
    rows, trial = _rows("reference:1")
    half = _half_separation_rms_mm(trial)
    assert half > 20.0  # the bundled bowler's hips are separated in projection
    assert rows["PM"]["hip_centres_mm"] == pytest.approx(half, abs=NOISE_MM)
    assert rows["HM"]["hip_centres_mm"] < NOISE_MM < rows["PM"]["hip_centres_mm"]
    assert rows["TM"]["hip_centres_mm"] < NOISE_MM
    # TM's shoulder girdle is driven: its shoulders are nearer the truth than PM's and HM's
    assert rows["TM"]["shoulder_centres_mm"] < rows["HM"]["shoulder_centres_mm"]
    # equal legs on a pelvis centred at the mid-hip: the hip width does not move the mass centre
    assert rows["PM"]["com_position_mm"] == pytest.approx(rows["HM"]["com_position_mm"], abs=0.1)
    assert all(np.isfinite(rows[v][c]) for v in rows for c in COLUMNS)
    md, csv = mechanism_markdown(list(rows.values())), mechanism_csv(list(rows.values()))
    assert md.count("| bowl_36 |") == 3 and len(csv.strip().splitlines()) == 4


def test_at_separation_scale_zero_the_variants_agree_on_the_hips(tmp_path: Path) -> None:
    pytest.importorskip("mujoco", reason="install anglesim[reference] to rebuild the reference bowler")
    from anglesim.reference import build_reference

    first = MANIFEST["trials"][0]
    build_reference(tmp_path, seed=MANIFEST["seed"], draws=[first["delivery"]], separation_scale=0.0)
    rows, trial = _rows(str(tmp_path / first["c3d"]))
    assert _half_separation_rms_mm(trial) < 5.0  # under 1 cm apart, so under 5 mm from the mid-hip
    assert rows["PM"]["hip_centres_mm"] == pytest.approx(rows["HM"]["hip_centres_mm"], abs=NOISE_MM)
    assert rows["PM"]["hip_centres_mm"] < NOISE_MM + 5.0
