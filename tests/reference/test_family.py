"""The known-answer family: ``--separation-scale K`` scales the projected hip and shoulder
separations of the same deliveries by K.

Two of the bundled deliveries are rebuilt at K = 0 and K = 1.5 (about 10 s on one core).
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
FIRST = MANIFEST["trials"][:2]


def _separations(truth_path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Projected (lab x-z) hip and shoulder separations (m) of the truth markers, all frames,
    and the contact-to-release mask."""
    tr = np.load(truth_path)
    labels = list(tr["marker_labels"])
    mk = tr["markers"]
    t = tr["t_points"]
    ph = (t >= float(tr["ffc_time"])) & (t <= float(tr["release_time"]))

    def sep(a: str, b: str) -> np.ndarray:
        d = mk[:, labels.index(a)] - mk[:, labels.index(b)]
        return np.hypot(d[:, 0], d[:, 2])

    return sep("LHJC", "RHJC"), sep("LSJC", "RSJC"), ph


@pytest.fixture(scope="module")
def family(tmp_path_factory: pytest.TempPathFactory) -> dict[float, Path]:
    from anglesim.reference import build_reference

    out = {}
    for k in (0.0, 1.5):
        d = tmp_path_factory.mktemp(f"k{k}")
        build_reference(d, seed=MANIFEST["seed"], draws=[t["delivery"] for t in FIRST], separation_scale=k)
        out[k] = d
    return out


@pytest.mark.parametrize("row", FIRST, ids=[t["name"] for t in FIRST])
def test_scale_zero_makes_the_centres_coincide_in_projection(family: dict[float, Path], row: dict) -> None:
    hip, sho, _ = _separations(family[0.0] / row["truth"])
    assert hip.max() < 0.01 and sho.max() < 0.01  # truth, every frame
    c = ezc3d.c3d(str(family[0.0] / row["c3d"]))
    labels = list(c["parameters"]["POINT"]["LABELS"]["value"])
    pts = c["data"]["points"][:3] / 1000.0
    for a, b in (("LHJC", "RHJC"), ("LSJC", "RSJC")):
        d = pts[:, labels.index(a), :] - pts[:, labels.index(b), :]
        assert np.hypot(d[0], d[2]).max() < 0.01  # the recording, with its 1 mm noise


@pytest.mark.parametrize("row", FIRST, ids=[t["name"] for t in FIRST])
def test_scale_one_and_a_half_gives_one_and_a_half_times_the_ranges(family: dict[float, Path], row: dict) -> None:
    """Ranges over the whole recording (the frames the K = 0 test covers). Over contact to
    release alone the ratios are 1.38-1.58 (bowl_02, bowl_09): the wider body turns a
    little differently, and a range that ends near front-on is sensitive to it."""
    hip1, sho1, _ = _separations(DATA / row["truth"])
    hip, sho, _ = _separations(family[1.5] / row["truth"])
    assert np.ptp(hip) / np.ptp(hip1) == pytest.approx(1.5, abs=0.1)
    assert np.ptp(sho) / np.ptp(sho1) == pytest.approx(1.5, abs=0.1)


def test_a_family_member_is_built_from_a_sets_manifest(tmp_path: Path) -> None:
    """``build_family_member`` rebuilds the deliveries a manifest names; K = 1 rebuilds the
    bundled files bit for bit from the manifest's seed."""
    from anglesim.reference import build_family_member

    src = tmp_path / "set"
    src.mkdir()
    (src / "manifest.json").write_text(json.dumps({"seed": MANIFEST["seed"], "trials": FIRST[:1]}))
    rows = build_family_member(tmp_path / "k1", 1.0, reference_dir=src)
    assert [r["name"] for r in rows] == [FIRST[0]["name"]]
    name = FIRST[0]["name"]
    for f in (f"{name}.c3d", f"{name}_truth.npz"):  # bit for bit
        assert (tmp_path / "k1" / f).read_bytes() == (DATA / f).read_bytes()
    man = json.loads((tmp_path / "k1" / "manifest.json").read_text())
    assert man["separation_scale"] == 1.0

