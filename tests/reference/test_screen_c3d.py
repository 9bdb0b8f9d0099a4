"""Every screen figure of issue 13, checked on the bundled files as a lab would see them.

Each C3D is read with ezc3d alone (plate forces, events, markers); the truth file
gives the true events, the mass centre and the free moment. The figures and their
ranges are those of ``anglesim.reference.build.SCREEN`` (written out again here, so
that a change of the screen has to be made in both places). Tolerances on C3D
figures are stated where the plate or marker noise enters: the plate channels carry
2 N of Gaussian noise and a constant offset of a few N (``recording.FORCE_NOISE_N``),
so a force bound is relaxed by 15 N (about 4 sigma of the noise plus 3 sigma of the
offset); markers carry 1 mm per coordinate.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

ezc3d = pytest.importorskip("ezc3d")

DATA = Path(str(resources.files("anglesim.data") / "reference"))
MANIFEST = json.loads((DATA / "manifest.json").read_text())
TRIALS = [t["name"] for t in MANIFEST["trials"]]
G = 9.81
FORCE_TOL_N = 15.0
FRAME_S = 1.0 / 300.0


class Lab:
    """One bundled trial read with ezc3d alone, and its truth file."""

    def __init__(self, name: str) -> None:
        c = ezc3d.c3d(str(DATA / f"{name}.c3d"), extract_forceplat_data=True)
        p = c["parameters"]
        self.rate = float(p["POINT"]["RATE"]["value"][0])
        labels = list(p["POINT"]["LABELS"]["value"])
        pts = c["data"]["points"][:3] / 1000.0
        self.mk = {lab: pts[:, i, :].T for i, lab in enumerate(labels)}
        self.t = np.arange(pts.shape[2]) / self.rate
        pf = c["data"]["platform"][0]
        self.grf = pf["force"].T  # reaction on the foot, lab frame, N
        self.tz = np.asarray(pf["Tz"])[2] / 1000.0  # free moment, N m
        self.ta = np.arange(self.grf.shape[0]) / float(p["ANALOG"]["RATE"]["value"][0])
        self.bw = float(p["PROCESSING"]["Bodymass"]["value"][0]) * G
        times = np.asarray(p["EVENT"]["TIMES"]["value"])
        self.events = dict(zip(list(p["EVENT"]["LABELS"]["value"]), times[0] * 60.0 + times[1]))
        self.truth = np.load(DATA / f"{name}_truth.npz")
        self.t_ffc = float(self.truth["ffc_time"])
        self.t_rel = float(self.truth["release_time"])


@pytest.fixture(scope="module")
def labs() -> dict[str, Lab]:
    return {n: Lab(n) for n in TRIALS}


def _phase(lab: Lab, t: np.ndarray) -> np.ndarray:
    return (t >= lab.t_ffc) & (t <= lab.t_rel)


@pytest.mark.parametrize("name", TRIALS)
def test_front_foot_loaded_through_the_true_release(labs: dict[str, Lab], name: str) -> None:
    lab = labs[name]
    fz = lab.grf[:, 2]
    assert np.interp(lab.t_rel, lab.ta, fz) >= 0.5 * lab.bw - FORCE_TOL_N
    k0 = int(np.searchsorted(lab.ta, lab.events["Front Foot Contact"] - 1e-9))
    loaded = (np.arange(len(fz)) >= k0) & (lab.ta <= lab.t_rel)
    assert fz[loaded].min() >= 25.0 - FORCE_TOL_N
    # issue 18: loaded, >= 0.5 BW, from 10 ms after the true contact to the true release
    from_10ms = (lab.ta >= lab.t_ffc + 0.010) & (lab.ta <= lab.t_rel)
    assert fz[from_10ms].min() >= 0.5 * lab.bw - FORCE_TOL_N
    # the truth: the same without noise
    true_fz = lab.truth["point_forces"].sum(axis=1)[:, 2]
    ta = lab.truth["t_analog"]
    assert np.interp(lab.t_rel, ta, true_fz) >= 0.5 * lab.bw
    assert true_fz[(ta >= lab.t_ffc + 0.010) & (ta <= lab.t_rel)].min() >= 0.5 * lab.bw


@pytest.mark.parametrize("name", TRIALS)
def test_peak_forces_and_their_timing(labs: dict[str, Lab], name: str) -> None:
    lab = labs[name]
    ph = _phase(lab, lab.ta)
    fz, brake = lab.grf[ph, 2], -lab.grf[ph, 0]
    t = lab.ta[ph] - lab.t_ffc
    tol = FORCE_TOL_N / lab.bw
    assert 5.3 - tol <= fz.max() / lab.bw <= 8.1 + tol
    assert 3.7 - tol <= brake.max() / lab.bw <= 5.3 + tol
    # timing: the noise can move the maximum of a flat peak by a sample or two
    assert 0.020 - 0.002 <= t[int(np.argmax(fz))] <= 0.040 + 0.002
    assert 0.020 - 0.002 <= t[int(np.argmax(brake))] <= 0.040 + 0.002
    # one main braking peak: no second hump of 0.5 BW, no propulsive force before release
    b = brake[int(np.argmax(brake)):]
    assert np.max(b - np.minimum.accumulate(b)) <= 0.5 * lab.bw + 2 * FORCE_TOL_N
    assert -brake.min() <= 0.02 * lab.bw + FORCE_TOL_N


@pytest.mark.parametrize("name", TRIALS)
def test_front_knee_extends_while_loaded(labs: dict[str, Lab], name: str) -> None:
    """Hip-knee-ankle angle of the C3D joint centres; 1 mm marker noise on ~0.45 m
    segments moves it by about 0.2 deg, so 0.5 deg of tolerance."""
    lab = labs[name]
    ph = _phase(lab, lab.t)
    a = lab.mk["LHJC"][ph] - lab.mk["LKJC"][ph]
    b = lab.mk["LAJC"][ph] - lab.mk["LKJC"][ph]
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    knee = 180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    assert knee.max() - knee[-1] >= 6.0 - 0.5


@pytest.mark.parametrize("name", TRIALS)
def test_lab_rules_land_within_a_frame_of_the_true_events(labs: dict[str, Lab], name: str) -> None:
    lab = labs[name]
    ffc, rel = lab.events["Front Foot Contact"], lab.events["Ball Release"]
    assert abs(ffc - lab.t_ffc) <= FRAME_S + 1e-9
    assert abs(rel - lab.t_rel) <= FRAME_S + 1e-9
    # the events are the rules applied to the C3D itself
    k25 = int(np.argmax(lab.grf[:, 2] > 25.0))
    assert lab.ta[k25] == pytest.approx(ffc, abs=1e-6)  # C3D event times are float32
    hand_length = float(np.load(DATA / f"{name}_truth.npz")["hand_length"])
    d = np.linalg.norm(lab.mk["BALL"] - lab.mk["RWJC"], axis=1)
    k = int(np.nonzero((d > hand_length) & (lab.t > ffc))[0][0])
    assert lab.t[k] == pytest.approx(rel, abs=1e-6)
    # the ball is in the fingers: within 3 cm of the hand length from the wrist while held
    held = (lab.t > ffc) & (lab.t < lab.t_rel - 0.02)
    assert np.all(d[held] > hand_length - 0.035) and np.all(d[held] < hand_length)


@pytest.mark.parametrize("name", TRIALS)
def test_ball_speed_and_phase_duration(labs: dict[str, Lab], name: str) -> None:
    lab = labs[name]
    k = int(np.argmin(np.abs(lab.t - lab.events["Ball Release"])))
    v = np.diff(lab.mk["BALL"][k:k + 11], axis=0).mean(axis=0) * lab.rate  # ten frames after
    assert 35.0 - 0.5 <= float(np.linalg.norm(v)) <= 43.0 + 0.5  # 0.5 m/s: the 1 mm noise and drag-free flight
    assert 35.0 <= float(np.linalg.norm(lab.truth["release_velocity"])) <= 43.0
    assert 0.09 <= lab.t_rel - lab.t_ffc <= 0.12
    ev = lab.events["Ball Release"] - lab.events["Front Foot Contact"]
    assert 0.09 - 2 * FRAME_S <= ev <= 0.12 + 2 * FRAME_S


@pytest.mark.parametrize("name", TRIALS)
def test_free_moment_is_one_a_spiked_foot_can_transmit(labs: dict[str, Lab], name: str) -> None:
    lab = labs[name]
    true_tz = lab.truth["free_moment"]
    fz_true = lab.truth["point_forces"].sum(axis=1)[:, 2]
    assert np.nanmax(np.abs(true_tz[fz_true > 25.0])) < 150.0
    # ezc3d's Tz agrees where the centre of pressure is well defined (Fz > 0.1 BW)
    n = min(len(true_tz), len(lab.tz))
    on = fz_true[:n] > 0.1 * lab.bw
    assert np.max(np.abs(lab.tz[:n][on] - true_tz[:n][on])) < 10.0
    assert np.max(np.abs(lab.tz[:n][on])) < 150.0 + 10.0


@pytest.mark.parametrize("name", TRIALS)
def test_projected_centres_separate(labs: dict[str, Lab], name: str) -> None:
    """Ranges over contact to release of the hip and shoulder vectors projected onto the
    lab x-z plane; 1 mm noise per coordinate, so 3 mm of tolerance."""
    lab = labs[name]
    ph = _phase(lab, lab.t)
    for a, b, least in (("LHJC", "RHJC", 0.10), ("LSJC", "RSJC", 0.15)):
        d = lab.mk[a][ph] - lab.mk[b][ph]
        assert np.ptp(np.hypot(d[:, 0], d[:, 2])) >= least - 0.003


@pytest.mark.parametrize("name", TRIALS)
def test_foot_landmarks_at_their_heights_when_the_foot_is_flat(labs: dict[str, Lab], name: str) -> None:
    """LHEE, LMT1, LHLX (heel, first metatarsal head, hallux) over the ground at the
    frame the front foot is flattest (heel and toe landmarks' heights closest to their
    flat-foot difference): 5.6, 6.0 and 2.6 cm, less the sole's compression (< 5 cm)
    and the 1 mm noise."""
    lab = labs[name]
    ph = _phase(lab, lab.t)
    tilt = np.abs((lab.mk["LHEE"][ph, 2] - lab.mk["LHLX"][ph, 2]) - (0.056 - 0.026))
    k = int(np.argmin(tilt))
    for label, h in (("LHEE", 0.056), ("LMT1", 0.060), ("LHLX", 0.026)):
        z = lab.mk[label][ph][k, 2]
        assert h - 0.05 <= z <= h + 0.004, (label, z)
    for side in "LR":
        for label in ("HEE", "MT1", "HLX"):
            assert f"{side}{label}" in lab.mk
