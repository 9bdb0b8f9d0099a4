"""The known-answer family: ``--separation-scale K`` turns the pelvis and shoulder girdle so
that the projected hip and shoulder separations of the same deliveries are K times the
bundled ones (issue 13 item 2).

The first bundled delivery is rebuilt at K = 0, 0.5 and 1.5 (each some 10 corrections of
the turns, one simulation each, and where the member misses issue 18 item 5 a search of 48
simulations and up to 9 corrections more: 7-9.5 min each on the shared machine) and the
figures are read back from the written truth and C3D files.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

ezc3d = pytest.importorskip("ezc3d")
pytest.importorskip("mujoco", reason="install anglesim[reference] to rebuild the reference bowler")

DATA = Path(str(resources.files("anglesim.data") / "reference"))
MANIFEST = json.loads((DATA / "manifest.json").read_text())
FIRST = MANIFEST["trials"][:1]
SCALES = (0.0, 0.5, 1.5)
#: The members are built in the module's fixture, which counts against the first test's
#: time (s): on the shared machine (load ~11 on 2 cores) K = 0 and 0.5 took 7 min each with
#: their searches, K = 1.5 9.5 min (the suite's 900 s stopped the fixture).
pytestmark = pytest.mark.timeout(3000)


def _plane_vectors(truth_path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Hip and shoulder separations (left minus right joint centre, m) of the truth markers
    projected onto the plane of the delivery (the vertical plane of the mass centre's
    horizontal path from the true contact to the true release, the study's rule): shape
    (2, frames, 2), forward and up; and the true contact-to-release mask."""
    tr = np.load(truth_path)
    labels, mk, t, com = list(tr["marker_labels"]), tr["markers"], tr["t_points"], tr["com"]
    ph = (t >= float(tr["ffc_time"]) - 1e-9) & (t <= float(tr["release_time"]) - 1e-9)
    i, j = np.flatnonzero(ph)[[0, -1]]
    j += 1  # the first frame at or after the true release
    forward = (com[j] - com[i])[:2] / np.linalg.norm((com[j] - com[i])[:2])
    out = []
    for a, b in (("LHJC", "RHJC"), ("LSJC", "RSJC")):
        d = mk[:, labels.index(a)] - mk[:, labels.index(b)]
        out.append(np.column_stack([d[:, :2] @ forward, d[:, 2]]))
    return np.stack(out), ph


def _separations(truth_path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Projected hip and shoulder separations (m, plane of the delivery), all frames, and
    the true contact-to-release mask."""
    v, ph = _plane_vectors(truth_path)
    sep = np.linalg.norm(v, axis=-1)
    return sep[0], sep[1], ph


@pytest.fixture(scope="module")
def family(tmp_path_factory: pytest.TempPathFactory) -> dict[float, Path]:
    from anglesim.reference import build_reference

    out = {}
    for k in SCALES:
        d = tmp_path_factory.mktemp(f"k{k}")
        build_reference(d, seed=MANIFEST["seed"], draws=[t["delivery"] for t in FIRST], separation_scale=k)
        out[k] = d
    return out


@pytest.mark.parametrize("row", FIRST, ids=[t["name"] for t in FIRST])
def test_scale_zero_makes_the_centres_coincide_in_projection(family: dict[float, Path], row: dict) -> None:
    """Issue 13: at K = 0 the projected hip and shoulder separations are under 1 cm throughout
    (the truth at every frame, and the C3D with its 1 mm marker noise, both projected onto
    the plane of the delivery)."""
    hip, sho, _ = _separations(family[0.0] / row["truth"])
    assert hip.max() < 0.01 and sho.max() < 0.01
    tr = np.load(family[0.0] / row["truth"])
    i, j = np.searchsorted(tr["t_points"], [float(tr["ffc_time"]) - 1e-9, float(tr["release_time"]) - 1e-9])
    forward = (tr["com"][j] - tr["com"][i])[:2] / np.linalg.norm((tr["com"][j] - tr["com"][i])[:2])
    c = ezc3d.c3d(str(family[0.0] / row["c3d"]))
    labels = list(c["parameters"]["POINT"]["LABELS"]["value"])
    pts = c["data"]["points"][:3] / 1000.0
    for a, b in (("LHJC", "RHJC"), ("LSJC", "RSJC")):
        d = pts[:, labels.index(a), :] - pts[:, labels.index(b), :]
        assert np.hypot(forward @ d[:2], d[2]).max() < 0.01


@pytest.mark.parametrize("k", [0.5, 1.5])
@pytest.mark.parametrize("row", FIRST, ids=[t["name"] for t in FIRST])
def test_scale_k_gives_k_times_the_ranges_from_contact_to_release(family: dict[float, Path], row: dict,
                                                                  k: float) -> None:
    """Issue 13: K gives K +- 0.1 times the K = 1 (bundled) ranges of the projected hip and
    shoulder separations, over the true contact to the true release."""
    hip1, sho1, ph1 = _separations(DATA / row["truth"])
    hip, sho, ph = _separations(family[k] / row["truth"])
    assert np.ptp(hip[ph]) / np.ptp(hip1[ph1]) == pytest.approx(k, abs=0.1)
    assert np.ptp(sho[ph]) / np.ptp(sho1[ph1]) == pytest.approx(k, abs=0.1)


@pytest.mark.parametrize("k", SCALES)
@pytest.mark.parametrize("row", FIRST, ids=[t["name"] for t in FIRST])
def test_every_frame_is_k_times_the_bundled_separation(family: dict[float, Path], row: dict, k: float) -> None:
    """Not only the ranges: the projected separation vectors (forward, up; each delivery in
    its own plane) are K times the bundled ones at every frame within the family's
    tolerance (2 mm) and 3 mm more for the corrections that stop short of it (at most 14;
    at K > 1 or for a member corrected by the search of its technique, 1 cm),
    and the manifest's ``separation_error_m`` is the largest error at any frame."""
    from anglesim.reference.family import TOLERANCE_M

    (v1, ph), (vk, _) = _plane_vectors(DATA / row["truth"]), _plane_vectors(family[k] / row["truth"])
    assert vk.shape == v1.shape
    err = np.linalg.norm(vk - k * v1, axis=-1)
    # K <= 1: the corrections hold the girdles' whole orientation (issue 18 item 5), which
    # brings the lines in less tightly than the 2 mm goal (up to 3.9 mm on bowl_36 before the
    # search); with the girdles widened (K > 1), or after the search of a member's technique,
    # within 1 cm (bowl_36: 7.5 mm at K = 0, 4.6 at 0.5, 8.8 at 1.5)
    info = json.loads((family[k] / "manifest.json").read_text())["trials"][0]["family"]
    # a member corrected by the search (issue 18 item 5) keeps its separations within 1 cm
    # (SEARCHED_SEPARATION_M: the bound at K = 0; its ranges are tested above)
    assert err.max() <= (TOLERANCE_M + 0.003 if k <= 1.0 and not info.get("search_kept") else 0.010)
    assert info["separation_error_m"] == pytest.approx(err.max(), abs=1e-5)  # unit lines x width
    # the girdles keep the athlete's widths but where K times the projection exceeds them
    assert (info["hip_width_scale"] == 1.0) == (k <= 1.0)
    assert (info["shoulder_width_scale"] == 1.0) == (k <= 1.0)


def test_a_family_member_is_built_from_a_sets_manifest(tmp_path: Path) -> None:
    """``build_family_member`` rebuilds the deliveries a manifest names; K = 1 rebuilds the
    bundled files from the manifest's seed: the same delivery parameters exactly, the C3D's
    float32 markers and forces and the truth's arrays to rounding.

    Not to the bit across machines: MuJoCo's and numpy's vectorised arithmetic follows the
    CPU's vector width, and on an AVX-512 machine the truth came out 1e-13 to 2e-10 of its
    values away from the bundled one (built on another CPU): 1e-9 relative is a thousand
    times that and a millionth of any figure the screen checks."""
    import ezc3d

    from anglesim.reference import build_family_member

    src = tmp_path / "set"
    src.mkdir()
    (src / "manifest.json").write_text(json.dumps({"seed": MANIFEST["seed"], "trials": FIRST[:1]}))
    rows = build_family_member(tmp_path / "k1", 1.0, reference_dir=src)
    assert [r["name"] for r in rows] == [FIRST[0]["name"]]
    name = FIRST[0]["name"]
    built, bundled = (ezc3d.c3d(str(d / f"{name}.c3d")) for d in (tmp_path / "k1", DATA))
    for kind in ("points", "analogs"):
        a, b = built["data"][kind], bundled["data"][kind]
        # float32 in the file: equal, or one float32 step apart where rounding fell the other way
        assert a.shape == b.shape and np.allclose(a, b, rtol=2.0 ** -22, atol=0.0, equal_nan=True), kind
    with np.load(tmp_path / "k1" / f"{name}_truth.npz") as a, np.load(DATA / f"{name}_truth.npz") as b:
        assert a.files == b.files
        for key in a.files:
            if a[key].dtype.kind == "f":
                scale = np.nanmax(np.abs(b[key])) if b[key].size else 0.0
                assert np.allclose(a[key], b[key], rtol=1e-9, atol=1e-9 * scale, equal_nan=True), key
            elif key == "summary":
                assert json.loads(str(a[key]))["params"] == json.loads(str(b[key]))["params"]
            else:
                assert np.array_equal(a[key], b[key]), key
    man = json.loads((tmp_path / "k1" / "manifest.json").read_text())
    assert man["separation_scale"] == 1.0



@pytest.mark.parametrize("k", SCALES)
@pytest.mark.parametrize("row", FIRST, ids=[t["name"] for t in FIRST])
def test_what_a_member_holds_of_the_delivery_is_reported_as_the_files_show(family: dict[float, Path], row: dict,
                                                                          k: float) -> None:
    """Issue 18 item 5: a member is the K = 1 delivery with the separations changed and
    nothing else, within the issue's tolerances; a member that misses is reported, not
    hidden. The manifest's ``family.held`` figures and ``held_misses`` are recomputed
    from the written files by the standalone check (ezc3d and numpy only) against the
    bundled delivery: the same figures (to 1e-6; the trunk angle from rad to deg) and
    the same misses, plus the loaded foot of item 4 on the member itself."""
    from tests.reference import standalone_check as check

    info = json.loads((family[k] / "manifest.json").read_text())["trials"][0]["family"]
    member, reference = check.read_trial(family[k], row["name"]), check.read_trial(DATA, row["name"])
    figures, misses = check.check_member(member, reference, k)
    for name, value in info["held"].items():
        mine = figures[name + "_deg"] if name == "trunk_angle_rms" else figures[name]
        expected = np.degrees(value) if name == "trunk_angle_rms" else value
        assert mine == pytest.approx(expected, rel=1e-6, abs=1e-6), name
    reported = {m + "_deg" if m == "trunk_angle_rms" else m for m in info["held_misses"]}
    assert set(misses) - {"fz_min_loaded_true_bw"} == reported
    row_k = json.loads((family[k] / "manifest.json").read_text())["trials"][0]
    assert ("fz_min_loaded_true_bw" in misses) == ("fz_min_loaded_bw" in row_k["screen_failures"])


#: Issue 18 item 5's figures that the first bundled delivery's members still miss, measured
#: (docs/reference-bowler.md, the family's table): strict, so that a member that comes to
#: hold a figure, or a figure that comes to be missed, fails the test until this is updated.
_FRONT_ON = "front-on girdles: the hip line stays level, so the front hip cannot drop as at K = 1"
KNOWN_MISSES = {
    0.0: {"peak_vertical_ratio": f"1.26 of K = 1's, searched ({_FRONT_ON})", "peak_vertical_dt": "+4.2 ms",
          "v_release_diff": "0.24 m/s", "foot_loaded": "0.005 BW at the least: the foot leaves the plate"},
    0.5: {"peak_vertical_dt": "+8.3 ms (searched)", "peak_braking_dt": "+8.3 ms", "v_release_diff": "0.20 m/s",
          "foot_loaded": "0.05 BW at the least"},
    1.5: {"mean_vertical_diff_bw": "-0.33 BW (searched)", "v_release_diff": "0.14 m/s",
          "foot_loaded": "0.33 BW at the least"},
}
HELD = ("peak_vertical_ratio", "peak_braking_ratio", "peak_vertical_dt", "peak_braking_dt",
        "mean_vertical_diff_bw", "trunk_angle_rms", "v_ffc_diff", "v_release_diff", "separations", "foot_loaded")


def _item5_cases() -> list:
    out = []
    for k in SCALES:
        for name in HELD:
            why = KNOWN_MISSES[k].get(name)
            marks = [pytest.mark.xfail(strict=True, reason=why)] if why else []
            out.append(pytest.param(k, name, marks=marks, id=f"K{k}-{name}"))
    return out


@pytest.mark.parametrize(("k", "figure"), _item5_cases())
def test_a_member_holds_the_k1_delivery_within_item_5s_tolerances(family: dict[float, Path], k: float,
                                                                   figure: str) -> None:
    """Issue 18 item 5 on the first bundled delivery, from the written files (the standalone
    check's expressions, ezc3d and numpy): peaks within +-10 % of K = 1's and their times
    within +-3 ms, the 40-80 ms mean vertical force within +-0.3 BW, the projected trunk
    angle within 2 deg RMS, the mass-centre velocity at contact and at release within
    0.1 m/s, separations under 1 cm at K = 0 and ranges K +- 0.05 times K = 1's, and the
    foot loaded (>= 0.5 BW, 10 ms after contact to release, truth)."""
    from tests.reference import standalone_check as check

    row = FIRST[0]
    member, reference = check.read_trial(family[k], row["name"]), check.read_trial(DATA, row["name"])
    figures, misses = check.check_member(member, reference, k)
    if figure == "separations":
        names = ["hip_max_m", "shoulder_max_m"] if k == 0.0 else ["hip_range_ratio", "shoulder_range_ratio"]
    elif figure == "foot_loaded":
        names = ["fz_min_loaded_true_bw"]
    else:
        names = [figure + "_deg" if figure == "trunk_angle_rms" else figure]
    missed = [n for n in names if n in misses]
    assert not missed, {n: figures.get(n) for n in missed}
