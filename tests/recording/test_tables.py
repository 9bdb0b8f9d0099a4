"""Reading table files: OpenSim TRC/MOT (real), joint-centre CSV, and their errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from anglesim.recording.errors import RecordingError
from anglesim.recording.events import contact_intervals, front_foot_contact
from anglesim.recording.series import total_grf
from anglesim.recording.tables import read_joint_centre_csv, read_mot, read_trc


@pytest.fixture(scope="module")
def walk_trc(gait_folder: Path) -> Path:
    return gait_folder / "subject01_walk1.trc"


@pytest.fixture(scope="module")
def walk_mot(gait_folder: Path) -> Path:
    return gait_folder / "subject01_walk1_grf.mot"


def _mot_table(path: Path) -> tuple[list[str], np.ndarray]:
    """The MOT columns parsed independently of the reader."""
    lines = path.read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    header = lines[end + 1].split()
    return header, np.loadtxt(path, skiprows=end + 2)


# --- OpenSim gait example ------------------------------------------------------------

def test_trc_walk(walk_trc):
    markers = read_trc(walk_trc)
    assert markers.rate_hz == 60.0 and markers.n_frames == 151 and len(markers.names) == 41
    assert markers.time_s[0] == 0.0 and markers.time_s[-1] == pytest.approx(2.5)
    assert markers.vertical_axis == 1 and markers.gaps() == {}
    # First data row of the file, mm -> m.
    np.testing.assert_allclose(markers["R.ASIS"][0], [0.617247620, 1.055275020, 0.170781980])
    # Y up: the head top is the highest marker, about 1.75 m above the floor.
    assert markers["Top.Head"][:, 1].mean() == pytest.approx(1.75, abs=0.05)
    heights = {name: markers[name][:, 1].mean() for name in markers.names}
    assert max(heights, key=heights.get) == "Top.Head"


def test_trc_static(gait_folder):
    static = read_trc(gait_folder / "subject01_static.trc")
    assert static.rate_hz == 60.0 and static.n_frames == 300 and len(static.names) == 49


def test_mot_walk(walk_mot):
    plates = read_mot(walk_mot)
    header, table = _mot_table(walk_mot)
    column = {name: i for i, name in enumerate(header)}
    assert len(plates) == 2
    for plate, prefix in zip(plates, ("", "1_")):
        assert plate.rate_hz == 600.0 and plate.n_samples == 1501 and plate.vertical_axis == 1
        force = table[:, [column[f"{prefix}ground_force_v{a}"] for a in "xyz"]]
        cop = table[:, [column[f"{prefix}ground_force_p{a}"] for a in "xyz"]]
        torque = table[:, [column[f"{prefix}ground_torque_{a}"] for a in "xyz"]]
        np.testing.assert_array_equal(plate.force_N, force)
        np.testing.assert_array_equal(plate.cop_m, cop)
        np.testing.assert_allclose(plate.moment_Nm, np.cross(cop, force) + torque)
        # The file writes times to 4 decimals: within 5e-5 s of the k / 600 grid.
        np.testing.assert_allclose(plate.time_s, table[:, 0], atol=5e-5)
    assert [p.vertical_N.max() for p in plates] == pytest.approx([804.859797, 810.8403781])
    assert min(p.vertical_N.min() for p in plates) >= 0.0  # Y up, force on the subject


def test_trc_and_mot_are_synchronous(walk_trc, walk_mot):
    markers = read_trc(walk_trc)
    plates = read_mot(walk_mot)
    # 600 / 60 = 10: each marker frame is a force sample, so linear
    # resampling returns those samples (to float rounding of the times).
    resampled = plates[1].resample(markers.time_s)
    np.testing.assert_allclose(resampled.force_N, plates[1].force_N[::10], atol=1e-6)
    total = total_grf(plates).resample(markers.time_s)
    np.testing.assert_allclose(total.vertical_N, (plates[0].vertical_N + plates[1].vertical_N)[::10], atol=1e-6)
    with pytest.raises(RecordingError, match=r"subject01_walk1_grf\.mot: series 'plate 1' cannot be resampled"):
        plates[1].resample(markers.time_s + 0.1)


def test_mot_contacts(walk_mot):
    right, left = read_mot(walk_mot)
    # The first plate is already loaded at t = 0: no onset to report.
    with pytest.raises(RecordingError) as caught:
        front_foot_contact(right)
    assert str(caught.value).startswith(
        "subject01_walk1_grf.mot: series 'plate 0 vertical force' already exceeds 25 N at the first sample searched"
    )
    assert caught.value.frame == 0
    onset = front_foot_contact(left)
    assert left.vertical_N[left.time_s < onset].max() <= 25.0
    assert left.vertical_N[np.searchsorted(left.time_s, onset)] > 25.0
    assert contact_intervals(left)[0][0] == onset


# --- joint-centre CSV ----------------------------------------------------------------

def test_csv_with_time_and_header_units(tmp_path):
    path = tmp_path / "centres.csv"
    path.write_text(
        "# units: mm\n# vertical_axis: z\n"
        "time_s,left_knee_x,left_knee_y,left_knee_z,left_hip_x,left_hip_y,left_hip_z,note\n"
        "0.000,100,200,500,110,210,900,a\n"
        "0.005,101,201,501,,211,901,b\n"
        "0.010,102,202,502,112,212,902,c\n"
    )
    series = read_joint_centre_csv(path)
    assert series.names == ["left_knee", "left_hip"]
    assert series.rate_hz == 200.0 and series.vertical_axis == 2
    np.testing.assert_allclose(series["left_knee"][2], [0.102, 0.202, 0.502])
    assert series.gaps() == {"left_hip": [(1, 1)]}


def test_csv_with_declared_rate(tmp_path):
    path = tmp_path / "centres.csv"
    path.write_text("head_top_x,head_top_y,head_top_z\n1,2,3\n1.5,2,3\n")
    series = read_joint_centre_csv(path, rate_hz=250.0, units="m")
    np.testing.assert_allclose(series.time_s, [0.0, 0.004])
    np.testing.assert_allclose(series["head_top"], [[1, 2, 3], [1.5, 2, 3]])


@pytest.mark.parametrize(
    ("text", "kwargs", "expected"),
    [
        ("time_s,a_x,a_y,a_z\n0,1,2,3\n", {}, "centres.csv: series 'units' are not declared"),
        ("# units: inch\ntime_s,a_x,a_y,a_z\n0,1,2,3\n", {}, "centres.csv: series 'units' has unknown length units 'inch'"),
        ("time_s,a_x,a_y\n0,1,2\n", {"units": "m"}, "centres.csv: series 'a_z' is missing"),
        ("time_s,a_x,a_y,a_z\n0,1,2,3\n0.01,1,x,3\n", {"units": "m"}, "centres.csv: series 'a_y' has the non-numeric value 'x' at frame 1"),
        ("time_s,a_x,a_y,a_z\n0,1,2,3\n0.01,1,2,3\n0.03,1,2,3\n", {"units": "m", "rate_hz": 100.0},
         "centres.csv: series 'time_s' is 0.030000 s where a regular 100 Hz sampling gives 0.020000 s at frame 2"),
        ("a_x,a_y,a_z\n0,1,2\n", {"units": "m"}, "centres.csv: series 'time_s' is missing and no rate is declared"),
    ],
)
def test_csv_errors(tmp_path, text, kwargs, expected):
    path = tmp_path / "centres.csv"
    path.write_text(text)
    with pytest.raises(RecordingError) as caught:
        read_joint_centre_csv(path, **kwargs)
    assert str(caught.value).startswith(expected)


# --- TRC and MOT errors --------------------------------------------------------------

def _small_trc(units: str = "mm", second_time: str = "0.010000") -> str:
    return (
        "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
        f"100.00\t100.00\t2\t2\t{units}\n"
        "Frame#\tTime\tLKJC\t\t\tBALL\t\t\n"
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
        "\n"
        "1\t0.000000\t1\t2\t3\t4\t5\t6\n"
        f"2\t{second_time}\t1\t2\t3\n"
    )


def test_small_trc_with_trailing_gap(tmp_path):
    path = tmp_path / "small.trc"
    path.write_text(_small_trc())
    series = read_trc(path)
    np.testing.assert_allclose(series["BALL"][0], [0.004, 0.005, 0.006])
    assert series.gaps() == {"BALL": [(1, 1)]}


def test_trc_unknown_units(tmp_path):
    path = tmp_path / "small.trc"
    path.write_text(_small_trc(units="furlong"))
    with pytest.raises(RecordingError, match=r"^small\.trc: series 'Units' has unknown length units 'furlong'"):
        read_trc(path)


def test_trc_irregular_time(tmp_path):
    path = tmp_path / "small.trc"
    path.write_text(_small_trc(second_time="0.020000"))
    with pytest.raises(RecordingError, match=r"^small\.trc: series 'Time' is 0\.020000 s .* at frame 1"):
        read_trc(path)


def test_mot_errors(tmp_path):
    path = tmp_path / "bad.mot"
    path.write_text("bad.mot\nversion=1\ntime\tground_force_vx\n0\t1\n")
    with pytest.raises(RecordingError, match=r"^bad\.mot: series 'header' has no 'endheader' line"):
        read_mot(path)
    # A partial file is read as it is: the centre of pressure not recorded is NaN throughout,
    # the free moment zero (issue 22: a vertical-only file is a lab's usual export).
    path.write_text("endheader\ntime\tground_force_vy\n0\t2\n0.01\t3\n")
    (plate,) = read_mot(path)
    assert np.isnan(plate.cop_m).all() and np.isnan(plate.force_N[:, [0, 2]]).all()
    np.testing.assert_array_equal(plate.force_N[:, 1], [2.0, 3.0])
