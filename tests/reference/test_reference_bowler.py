"""The bundled reference-bowler recordings are believable and reproducible.

The C3D files are read with ezc3d directly (not anglesim's reader).
"""

from __future__ import annotations

import json
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

ezc3d = pytest.importorskip("ezc3d")

DATA = Path(str(resources.files("anglesim.data") / "reference"))
ATHLETE = Path(str(resources.files("anglesim.data") / "athletes" / "bowler_measurements.txt"))
MANIFEST = json.loads((DATA / "manifest.json").read_text())
TRIALS = [t["name"] for t in MANIFEST["trials"]]
LABELS = [f"{s}{j}" for s in "LR" for j in ("TOE", "MTP", "AJC", "KJC", "HJC", "SJC", "EJC", "WJC", "HND")]
LABELS += ["HEADTOP", "BALL", "LHEE", "LMT1", "LHLX", "RHEE", "RMT1", "RHLX", "LJC"]
G = 9.81


def _need_mujoco() -> None:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        pytest.skip("mujoco is not importable: install anglesim[reference] to run this test")


class Trial:
    """One bundled trial read with ezc3d."""

    def __init__(self, name: str) -> None:
        c = ezc3d.c3d(str(DATA / f"{name}.c3d"), extract_forceplat_data=True)
        self.c = c
        p = c["parameters"]
        self.rate = float(p["POINT"]["RATE"]["value"][0])
        self.labels = list(p["POINT"]["LABELS"]["value"])
        pts = c["data"]["points"][:3] / 1000.0
        self.mk = {lab: pts[:, i, :].T for i, lab in enumerate(self.labels)}
        self.t = np.arange(pts.shape[2]) / self.rate
        pf = c["data"]["platform"][0]
        self.grf = pf["force"].T  # the reaction on the foot, lab frame (as real lab files)
        self.arate = float(p["ANALOG"]["RATE"]["value"][0])
        self.ta = np.arange(self.grf.shape[0]) / self.arate
        self.mass = float(p["PROCESSING"]["Bodymass"]["value"][0])
        self.height_mm = float(p["PROCESSING"]["Height"]["value"][0])
        ev = p["EVENT"]
        times = np.asarray(ev["TIMES"]["value"])
        ev_t = times[0] * 60.0 + times[1]
        self.events = dict(zip(list(ev["LABELS"]["value"]), ev_t))
        self.ffc = self.events["Front Foot Contact"]
        self.release = self.events["Ball Release"]
        self.truth = np.load(DATA / f"{name}_truth.npz")


@pytest.fixture(scope="module")
def trials() -> dict[str, Trial]:
    return {n: Trial(n) for n in TRIALS}


def test_bundle_is_small_and_complete() -> None:
    assert len(TRIALS) >= 6
    size = sum(f.stat().st_size for f in DATA.iterdir())
    assert size < 10e6
    for n in TRIALS:
        assert (DATA / f"{n}.c3d").exists() and (DATA / f"{n}_truth.npz").exists()


def test_athlete_measurements_load_at_85_kg() -> None:
    import yeadon

    text = ATHLETE.read_text()
    assert "yeadon Authors" in text and "Redistribution" in text  # BSD-3 notice kept
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = yeadon.Human(str(ATHLETE))
    assert h.mass == pytest.approx(85.0, abs=0.1)


@pytest.mark.parametrize("name", TRIALS)
def test_c3d_structure(trials: dict[str, Trial], name: str) -> None:
    tr = trials[name]
    p = tr.c["parameters"]
    assert tr.rate == 300.0
    assert p["POINT"]["UNITS"]["value"][0] == "mm"
    assert set(LABELS) <= set(tr.labels)
    assert tr.arate >= 1000.0
    fp = p["FORCE_PLATFORM"]
    assert int(fp["TYPE"]["value"][0]) == 2
    assert np.asarray(fp["CORNERS"]["value"]).shape[:2] == (3, 4)
    assert list(np.asarray(fp["CHANNEL"]["value"]).ravel()) == [1, 2, 3, 4, 5, 6]
    assert tr.mass == pytest.approx(85.0, abs=0.05)
    assert tr.height_mm == pytest.approx(1940.0, abs=1.0)
    assert tr.ffc > 0.015 and tr.ffc < 0.045  # the recording starts 20-40 ms before contact
    # the plate is read back consistently: its vertical force matches the truth
    true_fz = tr.truth["point_forces"].sum(axis=1)[:, 2]
    n = min(len(true_fz), len(tr.grf))
    assert np.max(np.abs(tr.grf[:n, 2] - true_fz[:n])) < 30.0


@pytest.mark.parametrize("name", TRIALS)
def test_front_foot_compression_and_slide(trials: dict[str, Trial], name: str) -> None:
    """Over contact to the true release (after release the foot may slide on)."""
    truth = trials[name].truth
    fn = truth["point_forces"][:, :, 2]
    pos = truth["point_pos"]
    ta = truth["t_analog"]
    phase = (ta >= float(truth["ffc_time"])) & (ta <= float(truth["release_time"]))
    comp, slide = 0.0, 0.0
    for i in range(fn.shape[1]):
        on = (fn[:, i] > 0) & phase
        comp = max(comp, float(-pos[on, i, 2].min()))
        xy = pos[on, i, :2]
        slide = max(slide, float(np.linalg.norm(xy - xy[0], axis=1).max()))
    assert 0.0 < comp <= 0.05
    assert slide <= 0.08


@pytest.mark.parametrize("name", TRIALS)
def test_front_knee_flexes_then_extends_before_release(trials: dict[str, Trial], name: str) -> None:
    """Front (left) knee, hip-knee-ankle angle from the C3D joint centres: it flexes by
    at least 5 deg after FFC to a peak, then extends by at least 5 deg before the true
    release (Portus et al. 2004; Worthington et al. 2013)."""
    tr = trials[name]
    t_release = float(tr.truth["release_time"])
    ph = (tr.t >= tr.ffc) & (tr.t <= t_release)
    a = tr.mk["LHJC"][ph] - tr.mk["LKJC"][ph]
    b = tr.mk["LAJC"][ph] - tr.mk["LKJC"][ph]
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    knee = 180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    ik = int(np.argmax(knee))
    assert knee[ik] - knee[0] >= 5.0
    assert knee[ik] - knee[-1] >= 5.0
    assert 0 < ik < len(knee) - 1


def test_trials_differ_by_more_than_the_noise(trials: dict[str, Trial]) -> None:
    names = list(trials)
    peaks = [trials[n].grf[:, 2].max() for n in names]
    assert np.ptp(peaks) > 50.0  # N; plate noise is 2 N
    for a, b in zip(names, names[1:]):
        ta, tb = trials[a], trials[b]
        # joint-centre paths relative to the FFC frame, over the phase
        ka, kb = int(round(ta.ffc * 300)), int(round(tb.ffc * 300))
        n = 25
        da = ta.mk["RWJC"][ka:ka + n] - ta.mk["LAJC"][ka]
        db = tb.mk["RWJC"][kb:kb + n] - tb.mk["LAJC"][kb]
        assert np.sqrt(np.mean((da - db) ** 2)) > 0.005  # 5x the 1 mm marker noise


def test_model_masses_come_from_yeadon() -> None:
    _need_mujoco()
    import mujoco

    from anglesim.reference.simulate import model_xml

    m = mujoco.MjModel.from_xml_string(model_xml())
    ball = m.body_mass[m.body("ball").id]
    assert ball == pytest.approx(0.156)
    assert m.body_subtreemass[m.body("pelvis").id] == pytest.approx(85.0, abs=0.01)


def test_cli_registers_reference_build() -> None:
    from anglesim.cli import build_parser

    args = build_parser().parse_args(["reference", "build", "--seed", "3", "--out", "x"])
    assert args.seed == 3 and args.out == "x" and callable(args.func)
    assert args.separation_scale is None  # the screened build
    args = build_parser().parse_args(["reference", "build", "--out", "x", "--separation-scale", "0.5"])
    assert args.separation_scale == 0.5


@pytest.mark.parametrize("bad", ["-0.5", "nan", "inf", "half"])
def test_a_bad_separation_scale_is_refused_with_exit_2(bad: str, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture) -> None:
    """K is a finite number of at least 0; anything else is refused before any simulation."""
    from anglesim.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["reference", "build", "--out", str(tmp_path / "o"), "--separation-scale", bad])
    assert stop.value.code == 2
    assert "--separation-scale" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_technique_search_coordinates_and_objective() -> None:
    """The search's coordinates map the defaults back to themselves, and its objective is
    zero inside every target and grows with the square of a violation."""
    from anglesim.reference.simulate import ContactLaw, ServoSettings
    from anglesim.reference.technique import TrialParameters
    from anglesim.reference.tune import TARGETS, decode, encode, violation

    p, law, servo = TrialParameters(), ContactLaw(), ServoSettings()
    p2, law2, servo2 = decode(encode(p, law, servo))
    for a, b in ((p, p2), (law, law2), (servo, servo2)):
        for k, v in vars(a).items():
            assert getattr(b, k) == pytest.approx(v, rel=1e-12, abs=1e-12), k
    inside = {k: (lo if lo is not None else hi) for k, (lo, hi, _) in TARGETS.items()}
    assert violation(inside) == 0.0
    lo, hi, scale = TARGETS["peak_vertical_bw"]
    assert violation({**inside, "peak_vertical_bw": hi + scale}) == pytest.approx(1.0)
    assert violation({**inside, "peak_vertical_bw": hi + 2 * scale}) == pytest.approx(4.0)
