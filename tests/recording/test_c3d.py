"""Reading real C3D files, and the errors for bad ones.

Reference values come from the shared data READMEs (``../shared/data/*/README.txt``),
which were verified independently with ezc3d 1.7.2, and from direct
computations on the raw analog channels.
"""

from __future__ import annotations

import struct

import ezc3d
import numpy as np
import pytest

from anglesim.recording.c3d import read_c3d
from anglesim.recording.errors import RecordingError
from anglesim.recording.events import contact_intervals, front_foot_contact
from anglesim.recording.mapping import default_mapping, default_mapping_path, load_mapping
from anglesim.recording.series import ForceSeries, require_upward, total_grf

DEFAULT_LABELS = {
    label: name
    for side, s in (("left", "L"), ("right", "R"))
    for label, name in zip(
        [s + x for x in ("TOE", "MTP", "AJC", "KJC", "HJC", "SJC", "EJC", "WJC", "HND")],
        [f"{side}_{x}" for x in ("toe", "mtp", "ankle", "knee", "hip", "shoulder", "elbow", "wrist", "hand")],
    )
} | {"HEADTOP": "head_top", "BALL": "ball"}


def _plate_frame(corners: np.ndarray) -> np.ndarray:
    """Plate axes in the lab (columns), from the C3D corner convention.

    x from corner 2 to corner 1, y from corner 4 to corner 1, z = x cross y
    (corners numbered from 1 as in the C3D manual).
    """
    x = corners[:, 0] - corners[:, 1]
    y = corners[:, 0] - corners[:, 3]
    z = np.cross(x, y)
    y = np.cross(z, x)
    return np.column_stack([v / np.linalg.norm(v) for v in (x, y, z)])


# --- pyorerun running: 64 markers at 200 Hz, 2 Kistler type-3 plates at 2000 Hz ------

def test_running_points_and_rates(running):
    assert len(running.points.names) == 64
    assert running.points.rate_hz == 200.0
    assert running.points.n_frames == 80
    assert running.points.gaps() == {}
    assert len(running.plates) == 2
    assert all(p.rate_hz == 2000.0 and p.n_samples == 800 for p in running.plates)
    # Sample k of the points and sample 10 k of the plates are the same instant.
    assert running.plates[0].time_s[10 * 7] == pytest.approx(running.points.time_s[7])
    assert running.vertical_axis == 2 and running.vertical_axis_source == "force plates"
    assert running.events == {} and running.mass_kg is None and running.height_m is None
    # Positions in metres: a whole-body marker set spans about 1.6 m vertically.
    heights = np.array([running.points[n][:, 2] for n in running.points.names])
    assert 1.4 < np.median(heights.max(axis=0) - heights.min(axis=0)) < 2.0


def test_running_plate_force_from_raw_channels(running_path, running):
    raw = ezc3d.c3d(str(running_path))
    channels = raw["parameters"]["FORCE_PLATFORM"]["CHANNEL"]["value"][:, 0] - 1  # 1-based
    analog = raw["data"]["analogs"][0][channels]  # (8, samples): fx12 fx34 fy14 fy23 fz1..fz4
    force_plate = np.vstack([analog[0] + analog[1], analog[2] + analog[3], analog[4:8].sum(axis=0)])
    corners = raw["parameters"]["FORCE_PLATFORM"]["CORNERS"]["value"][:, :, 0]
    expected = (_plate_frame(corners) @ force_plate).T
    # Same arithmetic on the same float64 channels: equal to rounding.
    np.testing.assert_allclose(running.plates[0].force_N, expected, rtol=0, atol=1e-6)

    vertical = running.plates[0].vertical_N
    # README: peak Fz 1393 N, Fx -230..+203 N (quoted to 1 N).
    assert vertical.max() == pytest.approx(1393.0, abs=1.0)
    fx = running.plates[0].force_N[:, 0]
    assert fx.min() == pytest.approx(-230.0, abs=1.0) and fx.max() == pytest.approx(203.0, abs=1.0)
    # The plate lies level, so its vertical force is minus the summed Fz channels
    # (plate z points down); tilt and shear change it by well under 2 N.
    np.testing.assert_allclose(vertical, -analog[4:8].sum(axis=0), atol=2.0)

    # 25 N rule computed directly on the raw channels.
    onset = np.flatnonzero(-analog[4:8].sum(axis=0) > 25.0)[0] / 2000.0
    assert front_foot_contact(running.plates[0]) == pytest.approx(onset, abs=0.5 / 2000.0)


def test_running_contact_window(running):
    intervals = contact_intervals(running.plates[0])
    assert len(intervals) == 1
    on, off = intervals[0]
    # README: contact 0.037-0.323 s, with an unstated threshold; the 25 N rule
    # starts later and ends earlier, by a few samples on these steep edges.
    assert on == pytest.approx(0.037, abs=0.003)
    assert off == pytest.approx(0.323, abs=0.005)
    assert contact_intervals(running.plates[1]) == []


def test_running_plate_matches_ezc3d_platform(running_path, running):
    platform = ezc3d.c3d(str(running_path), extract_forceplat_data=True)["data"]["platform"][0]
    np.testing.assert_allclose(running.plates[0].force_N, platform["force"].T)
    loaded = running.plates[0].vertical_N > 10.0
    np.testing.assert_allclose(running.plates[0].cop_m[loaded], platform["center_of_pressure"].T[loaded] / 1000.0)
    # The moment is about the lab origin: ezc3d's moment (about the plate
    # centre, N mm) plus centre x F.
    centre = platform["corners"].mean(axis=1) / 1000.0
    expected = platform["moment"].T / 1000.0 + np.cross(centre, platform["force"].T)
    np.testing.assert_allclose(running.plates[0].moment_Nm, expected)


def test_running_total_grf(running):
    total = running.total_grf()
    assert total.plate == -1
    np.testing.assert_allclose(total.force_N, running.plates[0].force_N + running.plates[1].force_N)
    # Plate 1 carries < 1 N of noise: the total COP is plate 0's within 1 mm
    # wherever plate 0 carries more than 200 N.
    loaded = running.plates[0].vertical_N > 200.0
    np.testing.assert_allclose(total.cop_m[loaded], running.plates[0].cop_m[loaded], atol=1e-3)


def test_running_window_and_resample(running):
    window = running.window(0.1, 0.2)
    assert window.points.time_s[0] == pytest.approx(0.1)
    assert window.points.time_s[-1] == pytest.approx(0.2)
    assert window.points.n_frames == 21 and window.points.first_index == 20
    assert window.plates[0].n_samples == 201
    plate = running.plates[0]
    resampled = plate.resample(running.points.time_s)
    # Point frames fall on analog samples: resampling picks them exactly.
    np.testing.assert_allclose(resampled.force_N, plate.force_N[::10], atol=1e-9)
    mid = plate.resample([0.10025])
    np.testing.assert_allclose(mid.force_N[0], 0.5 * (plate.force_N[200] + plate.force_N[201]))
    with pytest.raises(RecordingError, match=r"Running_0002\.c3d: series 'plate 0' cannot be resampled at t = 0\.5"):
        plate.resample([0.1, 0.5])


def test_running_plate_1_never_loaded(running):
    with pytest.raises(RecordingError) as caught:
        front_foot_contact(running.plates[1])
    message = str(caught.value)
    assert message.startswith("Running_0002.c3d: series 'plate 1 vertical force' never exceeds 25 N")
    assert "at sample" in message
    assert caught.value.series == "plate 1 vertical force" and caught.value.path.name == "Running_0002.c3d"


def test_running_custom_mapping(running_path, tmp_path):
    mapping = tmp_path / "running.toml"
    mapping.write_text(
        'vertical_axis = "z"\n'
        "[joint_centres]\n"
        'right_wrist = { midpoint = ["RWristLat", "RWristMed"] }\n'
        'right_knee = "RKneeLat"\n'
        'head_top = { marker = "LHeadTamp", offset_m = [0, 0, 0.05] }\n'
    )
    recording = read_c3d(running_path, mapping)
    raw = recording.raw_points
    assert recording.points.names == ["right_wrist", "right_knee", "head_top"]
    assert recording.vertical_axis_source == "declared"
    np.testing.assert_allclose(recording.points["right_wrist"], 0.5 * (raw["RWristLat"] + raw["RWristMed"]))
    np.testing.assert_allclose(recording.points["right_knee"], raw["RKneeLat"])
    np.testing.assert_allclose(recording.points["head_top"], raw["LHeadTamp"] + [0.0, 0.0, 0.05])


def test_default_mapping_on_a_foreign_file_names_the_absent_label(running_path):
    with pytest.raises(RecordingError) as caught:
        read_c3d(running_path, default_mapping_path())
    message = str(caught.value)
    assert message.startswith("Running_0002.c3d: series 'LTOE' is absent")
    assert "anglesim-default.toml" in message and "left_toe" in message and "frame" not in message


# --- Qualisys: 2 type-2 plates and events ---------------------------------------------

def test_qualisys_plates(qualisys):
    assert len(qualisys.points.names) == 55 and qualisys.points.rate_hz == 200.0
    assert qualisys.vertical_axis == 2
    peaks = [p.vertical_N.max() for p in qualisys.plates]
    # README: peak Fz 808 and 840 N (quoted to 1 N).
    assert peaks == pytest.approx([808.4, 839.7], abs=1.0)
    # README: contacts 0.074-0.617 s and 0.538-1.117 s with an unstated
    # threshold. Onsets are steep (a 5 N change moves them < 2 ms); the
    # unloading at toe-off is slow, so the 25 N offset is up to 10 ms earlier.
    (on0, off0), (on1, off1) = (contact_intervals(p)[0] for p in qualisys.plates)
    assert on0 == pytest.approx(0.074, abs=0.002) and on1 == pytest.approx(0.538, abs=0.002)
    assert off0 == pytest.approx(0.617, abs=0.010) and off1 == pytest.approx(1.117, abs=0.010)


def test_qualisys_moment_reproduces_cop(qualisys):
    # Type-2 plates: the free moment is vertical and the plate surface is at
    # z = 0, so the centre of pressure follows from the moment about the lab
    # origin: p_x = -M_y / F_z, p_y = M_x / F_z.
    for plate in qualisys.plates:
        loaded = plate.vertical_N > 50.0
        force, moment = plate.force_N[loaded], plate.moment_Nm[loaded]
        cop = np.column_stack([-moment[:, 1] / force[:, 2], moment[:, 0] / force[:, 2]])
        np.testing.assert_allclose(cop, plate.cop_m[loaded][:, :2], atol=1e-6)


def test_qualisys_events(qualisys):
    # README: LHS, RTO, RHS, LTO, LHS, RTO, RHS at 3.590, 3.685, 4.050, 4.160,
    # 4.535, 4.650, 5.030 s of the trial clock, first frame 704 (0-based) at
    # 200 Hz, i.e. 3.520 s. The file stores float32: 1e-6 s.
    start = 704 / 200.0
    expected = {
        "LHS": [3.590, 4.535],
        "RTO": [3.685, 4.650],
        "RHS": [4.050, 5.030],
        "LTO": [4.160],
    }
    assert qualisys.first_frame == 704
    assert set(qualisys.events) == set(expected)
    for name, times in expected.items():
        assert qualisys.events[name] == pytest.approx([t - start for t in times], abs=1e-6)
    # The events agree with the plates: left heel strike on plate 0 and right
    # on plate 1 within 10 ms of the 25 N onsets (events are on the 5 ms frame
    # grid). Left toe-off follows the 25 N offset of plate 0 by less than
    # 40 ms, the toe-off having been marked at a lower load.
    on0, off0 = contact_intervals(qualisys.plates[0])[0]
    on1, _ = contact_intervals(qualisys.plates[1])[0]
    assert qualisys.events["LHS"][0] == pytest.approx(on0, abs=0.010)
    assert qualisys.events["RHS"][0] == pytest.approx(on1, abs=0.010)
    assert 0.0 < qualisys.events["LTO"][0] - off0 < 0.040
    assert qualisys.window(0.0, 0.6).events == {"LHS": (qualisys.events["LHS"][0],),
                                                "RTO": (qualisys.events["RTO"][0],),
                                                "RHS": (qualisys.events["RHS"][0],)}


# --- BTS: Y vertical, 6 plates, gaps -------------------------------------------------

def test_bts_vertical_axis_is_y(bts):
    assert bts.vertical_axis == 1
    assert bts.vertical_axis_source == "force plates"
    assert bts.points.vertical_axis == 1
    assert len(bts.plates) == 6 and bts.plates[0].rate_hz == 1000.0
    assert all(plate.vertical_axis == 1 for plate in bts.plates)
    peaks = [plate.vertical_N.max() for plate in bts.plates]
    # README: three loaded plates, peaks 662, 637, 589 N (quoted to 1 N).
    loaded = [k for k, peak in enumerate(peaks) if peak > 25.0]
    assert loaded == [0, 3, 4]
    assert [peaks[k] for k in loaded] == pytest.approx([662.0, 637.0, 589.0], abs=1.0)
    # Declaring the axis is honoured even when it disagrees with detection.
    assert read_c3d(bts.source, vertical_axis="y").vertical_axis_source == "declared"


def test_bts_total_grf_on_y(bts):
    total = bts.total_grf()
    assert total.vertical_axis == 1
    np.testing.assert_allclose(total.vertical_N, sum(p.vertical_N for p in bts.plates))
    # Loaded plates 3 and 4 overlap in time (double support): the total COP
    # lies between the two plates' COPs along the walk (x).
    both = (bts.plates[3].vertical_N > 100) & (bts.plates[4].vertical_N > 100)
    assert both.any()
    x3, x4, xt = bts.plates[3].cop_m[both, 0], bts.plates[4].cop_m[both, 0], total.cop_m[both, 0]
    assert np.all((xt >= np.minimum(x3, x4) - 1e-9) & (xt <= np.maximum(x3, x4) + 1e-9))


def test_bts_gaps_are_reported_not_filled(bts):
    gaps = bts.points.gaps()
    assert gaps["c7"] == [(0, 259), (567, 674)]
    assert np.isnan(bts.points["c7"][:260]).all()
    bts.check_phase(3.0, 5.0, ["c7"])  # frames 300-500: complete
    with pytest.raises(RecordingError) as caught:
        bts.check_phase(2.0, 3.0, ["c7"])
    message = str(caught.value)
    assert message.startswith("BTS.c3d: series 'c7' has a gap at frames 0-259 (t = 0.000-2.590 s)")
    assert "inside the phase 200-300" in message
    assert caught.value.frame == (0, 259)


# --- tennis serve: markers only, metres, 50 Hz ---------------------------------------

def test_tennis_markers_only(tennis_path):
    recording = read_c3d(tennis_path)
    points = recording.points
    assert len(points.names) == 39 and points.rate_hz == 50.0 and points.n_frames == 1092
    assert points.units_note == "POINT:UNITS m"
    assert recording.plates == () and recording.events == {}
    # No plates: the axis of largest marker spread, and it is the vertical:
    # the head markers are above the ankles by about a body height.
    assert recording.vertical_axis == 2 and recording.vertical_axis_source == "marker spread"
    head = points["Derrick:RFHD"][:, 2].mean()
    ankle = points["Derrick:RANK"][:, 2].mean()
    assert 1.2 < head - ankle < 1.9
    with pytest.raises(RecordingError, match="holds no force plate"):
        recording.total_grf()


def test_tennis_mapping_resolves_subject_prefix(tennis_path, tmp_path):
    mapping = tmp_path / "tennis.toml"
    mapping.write_text('[joint_centres]\nright_wrist = { midpoint = ["RWRA", "RWRB"] }\n[markers]\nfinger = "RFIN"\n')
    recording = read_c3d(tennis_path, mapping)
    raw = recording.raw_points
    np.testing.assert_allclose(
        recording.points["right_wrist"], 0.5 * (raw["Derrick:RWRA"] + raw["Derrick:RWRB"])
    )
    # README: right-wrist speed peaks of 11-13 m/s near frames 381, 557, 744.
    speed = np.linalg.norm(np.gradient(recording.points["right_wrist"], 1 / 50.0, axis=0), axis=1)
    for frame in (381, 557, 744):
        assert 10.0 < speed[frame - 5 : frame + 6].max() < 14.0


# --- the project's own convention ----------------------------------------------------

def _default_trajectories(n: int) -> dict[str, np.ndarray]:
    t = np.arange(n)[:, None]
    return {label: (i + 1) * 100.0 + np.hstack([t, 2 * t, 3 * t]) for i, label in enumerate(DEFAULT_LABELS)}


def test_default_mapping_reads_the_project_convention(write_c3d):
    trajectories = _default_trajectories(30)
    path = write_c3d(
        "bowler.c3d", trajectories, rate_hz=250.0,
        parameters={("PROCESSING", "Bodymass"): [82.5], ("PROCESSING", "Height"): [1865.0]},
    )
    recording = read_c3d(path, default_mapping())
    assert set(recording.points.names) == set(DEFAULT_LABELS.values())
    for label, name in DEFAULT_LABELS.items():
        np.testing.assert_allclose(recording.points[name], trajectories[label] / 1000.0)
    assert recording.mass_kg == pytest.approx(82.5)
    assert recording.height_m == pytest.approx(1.865)  # Nexus writes mm
    assert default_mapping_path().name == "anglesim-default.toml"
    assert load_mapping(default_mapping_path()).rules == default_mapping().rules


def test_events_with_contexts_and_actual_start_field(write_c3d):
    path = write_c3d(
        "events.c3d", {"A": np.zeros((50, 3)), "B": np.ones((50, 3)), "C": np.full((50, 3), 2.0)},
        parameters={
            ("TRIAL", "ACTUAL_START_FIELD"): [101, 0],  # 1-based frame 101 at 100 Hz: 1.00 s
            ("EVENT", "USED"): [3],
            ("EVENT", "LABELS"): ["Foot Strike", "Foot Off", "Release"],
            ("EVENT", "CONTEXTS"): ["Left", "Left", ""],
            ("EVENT", "TIMES"): np.array([[0.0, 0.0, 0.0], [1.25, 1.40, 1.33]]),
        },
    )
    recording = read_c3d(path)
    expected = {"Left Foot Strike": 0.25, "Left Foot Off": 0.40, "Release": 0.33}
    assert set(recording.events) == set(expected)
    for name, time in expected.items():
        # EVENT:TIMES is float32: 1e-6 s.
        assert recording.events[name] == pytest.approx((time,), abs=1e-6)


# --- errors --------------------------------------------------------------------------

def test_unknown_units(write_c3d):
    path = write_c3d("furlongs.c3d", {"LKJC": np.zeros((10, 3)), "RKJC": np.ones((10, 3))}, units="furlong")
    with pytest.raises(RecordingError) as caught:
        read_c3d(path)
    assert str(caught.value) == (
        "furlongs.c3d: series 'POINT:UNITS' has unknown length units 'furlong' (known: mm, cm, m)"
    )
    assert (caught.value.path, caught.value.series, caught.value.frame) == (path, "POINT:UNITS", None)


def test_centimetres(write_c3d):
    path = write_c3d("cm.c3d", {"A": np.full((5, 3), 150.0), "B": np.zeros((5, 3)), "C": np.ones((5, 3))}, units="cm")
    np.testing.assert_allclose(read_c3d(path).points["A"], 1.5)


def test_gap_inside_the_phase(write_c3d):
    trajectories = _default_trajectories(40)
    trajectories["LKJC"][12:16] = np.nan
    path = write_c3d("trial03.c3d", trajectories, rate_hz=200.0)
    recording = read_c3d(path, default_mapping_path())
    assert recording.points.gaps() == {"left_knee": [(12, 15)]}
    assert recording.raw_points.gaps() == {"LKJC": [(12, 15)]}
    recording.check_phase(0.0, 0.055)  # frames 0-11: before the gap
    with pytest.raises(RecordingError) as caught:
        recording.check_phase(0.05, 0.10)
    assert str(caught.value) == (
        "trial03.c3d: series 'left_knee' has a gap at frames 12-15 (t = 0.060-0.075 s) "
        "(inside the phase 10-20, t = 0.050-0.100 s)"
    )
    # Filling is opt-in and reported, and never touches the phase.
    untouched, none = recording.points.fill_gaps(5, keep_out=(0.05, 0.10))
    assert none == [] and np.isnan(untouched["left_knee"][12:16]).all()
    filled, report = recording.points.fill_gaps(5, keep_out=(0.10, 0.15))
    assert [(f.name, f.first_frame, f.last_frame) for f in report] == [("left_knee", 12, 15)]
    np.testing.assert_allclose(filled["left_knee"], _default_trajectories(40)["LKJC"] / 1000.0)
    assert filled.fill_gaps(5)[1] == []
    short, nothing = recording.points.fill_gaps(3)
    assert nothing == [] and np.isnan(short["left_knee"][12:16]).all()


def test_absent_label_in_custom_mapping(write_c3d, tmp_path):
    path = write_c3d("trial.c3d", {"LASI": np.zeros((5, 3)), "RASI": np.ones((5, 3)), "C7": np.ones((5, 3))})
    mapping = tmp_path / "lab.toml"
    mapping.write_text('[joint_centres]\nleft_hip = { midpoint = ["LASI", "LPSI"] }\n')
    with pytest.raises(RecordingError) as caught:
        read_c3d(path, mapping)
    assert str(caught.value) == (
        "trial.c3d: series 'LPSI' is absent from the file but mapping lab.toml uses it for 'left_hip' "
        "(midpoint of 'LASI', 'LPSI')"
    )
    mapping.write_text('optional = ["left_hip"]\n[joint_centres]\nleft_hip = { midpoint = ["LASI", "LPSI"] }\n')
    assert read_c3d(path, mapping).points.names == []


def test_rates_that_do_not_divide(tmp_path):
    # ezc3d will not write an inconsistent analog rate, so write 400 Hz analogs
    # for 200 Hz points and patch the ANALOG:RATE float to 300 Hz.
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [200.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("A",)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c3d["data"]["points"] = np.ones((4, 1, 20))
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [400.0]
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = ("Fz",)
    c3d["data"]["analogs"] = np.zeros((1, 1, 40))
    written = tmp_path / "written.c3d"
    c3d.write(str(written))
    content = bytearray(written.read_bytes())
    analog_rate = struct.pack("<f", 400.0)
    patched = 0
    start = content.find(b"RATE")
    while start >= 0:
        at = content.find(analog_rate, start, start + 16)
        if at >= 0:
            content[at : at + 4] = struct.pack("<f", 300.0)
            patched += 1
        start = content.find(b"RATE", start + 1)
    assert patched == 1
    path = tmp_path / "rates.c3d"
    path.write_bytes(bytes(content))
    with pytest.raises(RecordingError) as caught:
        read_c3d(path)
    message = str(caught.value)
    assert message.startswith("rates.c3d: series 'ANALOG:RATE' is 300 Hz, not an integer multiple of POINT:RATE 200 Hz")
    assert message.endswith("analog samples cannot be aligned with frames")


def test_not_a_c3d(tmp_path):
    path = tmp_path / "notes.c3d"
    path.write_text("not a c3d file")
    with pytest.raises(RecordingError, match=r"notes\.c3d: series 'header' is incomplete.*not a C3D file"):
        read_c3d(path)
    with pytest.raises(FileNotFoundError):
        read_c3d(tmp_path / "absent.c3d")


def test_force_series_is_immutable(running):
    plate: ForceSeries = running.plates[0]
    with pytest.raises(ValueError):
        plate.force_N[0, 0] = 1.0
    with pytest.raises(TypeError):
        running.points.points["new"] = np.zeros((80, 3))
    assert total_grf([plate]).force_N.shape == plate.force_N.shape


def test_downward_vertical_axis_is_refused(bts):
    # BTS is Y-up; its plates read as if the lab's Y pointed down would give a
    # negative vertical force, which the readers refuse rather than flip.
    plate = bts.plates[0]
    flipped = ForceSeries(
        time_s=plate.time_s, force_N=-plate.force_N, moment_Nm=-plate.moment_Nm, cop_m=plate.cop_m,
        rate_hz=plate.rate_hz, plate=0, source=plate.source, vertical_axis=1,
    )
    with pytest.raises(RecordingError) as caught:
        require_upward(flipped)
    first = int(np.flatnonzero(np.abs(plate.vertical_N) > 25.0)[0])
    assert str(caught.value).startswith(
        f"BTS.c3d: series 'plate 0 vertical force' {caught.value.problem} at frame {first} (t = {first / 1000:.3f} s)"
    )
    assert "vertical axis points down" in caught.value.problem
