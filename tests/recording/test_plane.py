"""The sagittal plane and the model's angles from 3D joint centres (anglesim.recording.plane)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from anglesim.model.description import load_model
import pytest

from anglesim.recording.errors import RecordingError
from anglesim.recording.plane import (
    MovementPlane,
    drive_channels,
    joint_angles,
    joint_definitions,
    massless_segments,
    movement_plane,
    project,
    segment_ends,
    segment_orientations,
    trunk_length,
    trunk_orientation,
)

DATA = Path(__file__).resolve().parents[3] / "shared" / "data"
TENNIS = DATA / "kineticstoolkit_tennis_serve" / "kinematics_tennis_serve.c3d"

# Rounding only: every synthetic expectation below is exact in real arithmetic.
EXACT = 1e-12

N = 41
TAU = np.linspace(0.0, 1.0, N)

# Absolute sagittal orientations (rad) of the synthetic figure's segments, per frame.
SAGITTAL = {
    "trunk": 1.9 - 0.4 * TAU,
    "left_thigh": -1.2 + 0.5 * TAU,
    "right_thigh": -1.9 - 0.3 * TAU,
    "left_shank": -1.6 + 0.2 * TAU,
    "right_shank": -2.6 + 0.9 * TAU,
    "left_rearfoot": -0.3 + 0.1 * TAU,
    "right_rearfoot": -1.2 + 0.6 * TAU,
    "left_forefoot": 0.1 * TAU,
    "right_forefoot": -0.8 + 0.5 * TAU,
    "left_upper_arm": -1.0 + 2.0 * TAU,
    "right_upper_arm": -2.0 + 4.0 * TAU,  # passes through +/- pi: continuity matters
    "left_forearm_hand": -0.5 + 2.5 * TAU,
    "right_forearm": -1.5 + 4.2 * TAU,
    "right_hand": -1.2 + 4.4 * TAU,
}
LENGTHS = {"trunk": 0.9, "thigh": 0.45, "shank": 0.45, "rearfoot": 0.15, "forefoot": 0.06,
           "upper_arm": 0.3, "forearm": 0.28, "hand": 0.1, "forearm_hand": 0.4}
SHOULDER_ALONG_TRUNK = 0.6


def _sagittal(angle: np.ndarray, length: float) -> np.ndarray:
    """A vector of the given length in the lab's x-z plane (forward = +x, up = +z)."""
    return length * np.stack([np.cos(angle), np.zeros_like(angle), np.sin(angle)], axis=1)


def _left(yaw: np.ndarray, tilt: np.ndarray | float = 0.0) -> np.ndarray:
    """Unit vector to the athlete's left after turning by ``yaw`` about the vertical (lab z)
    and raising the left side by ``tilt`` (rad)."""
    tilt = np.broadcast_to(tilt, yaw.shape)
    return np.stack([-np.sin(yaw) * np.cos(tilt), np.cos(yaw) * np.cos(tilt), np.sin(tilt)], axis=1)


def stick_figure(pelvis_yaw, shoulder_yaw, pelvis_width=0.2, shoulder_width=0.36,
                 pelvis_tilt=0.0, shoulder_tilt=0.0, speed=2.0) -> dict[str, np.ndarray]:
    """3D joint centres (lab: x forward, z up) of a figure moving along +x.

    Every segment lies in a plane parallel to the sagittal plane, so its projected angle
    is exactly SAGITTAL[segment]; the pelvis and shoulders turn about the vertical by
    the given yaw angles and tilt by the given angles.
    """
    hip_mid = np.stack([speed * TAU, np.zeros(N), np.full(N, 0.95)], axis=1)
    p = {"hip_mid": hip_mid}
    p["left_hip"] = hip_mid + 0.5 * pelvis_width * _left(pelvis_yaw, pelvis_tilt)
    p["right_hip"] = hip_mid - 0.5 * pelvis_width * _left(pelvis_yaw, pelvis_tilt)
    p["head_top"] = hip_mid + _sagittal(SAGITTAL["trunk"], LENGTHS["trunk"])
    shoulder_mid = hip_mid + _sagittal(SAGITTAL["trunk"], SHOULDER_ALONG_TRUNK)
    p["left_shoulder"] = shoulder_mid + 0.5 * shoulder_width * _left(shoulder_yaw, shoulder_tilt)
    p["right_shoulder"] = shoulder_mid - 0.5 * shoulder_width * _left(shoulder_yaw, shoulder_tilt)
    for side in ("left", "right"):
        p[f"{side}_knee"] = p[f"{side}_hip"] + _sagittal(SAGITTAL[f"{side}_thigh"], LENGTHS["thigh"])
        p[f"{side}_ankle"] = p[f"{side}_knee"] + _sagittal(SAGITTAL[f"{side}_shank"], LENGTHS["shank"])
        p[f"{side}_mtp"] = p[f"{side}_ankle"] + _sagittal(SAGITTAL[f"{side}_rearfoot"], LENGTHS["rearfoot"])
        p[f"{side}_toe"] = p[f"{side}_mtp"] + _sagittal(SAGITTAL[f"{side}_forefoot"], LENGTHS["forefoot"])
        p[f"{side}_elbow"] = p[f"{side}_shoulder"] + _sagittal(SAGITTAL[f"{side}_upper_arm"], LENGTHS["upper_arm"])
    p["left_hand"] = p["left_elbow"] + _sagittal(SAGITTAL["left_forearm_hand"], LENGTHS["forearm_hand"])
    p["right_wrist"] = p["right_elbow"] + _sagittal(SAGITTAL["right_forearm"], LENGTHS["forearm"])
    p["right_hand"] = p["right_wrist"] + _sagittal(SAGITTAL["right_hand"], LENGTHS["hand"])
    del p["hip_mid"]  # the recording gives left and right hips only
    return p


def _turned(points: dict[str, np.ndarray], angle: float, shift: np.ndarray) -> dict[str, np.ndarray]:
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return {k: v @ rotation.T + shift for k, v in points.items()}


def _wrapped_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * (a - b)))


# ---------------------------------------------------------------- the plane


def test_plane_from_the_mid_hip_displacement():
    points = stick_figure(np.zeros(N), np.zeros(N))
    plane = movement_plane(points, "z")
    np.testing.assert_allclose(plane.forward, [1.0, 0.0, 0.0], atol=EXACT)
    np.testing.assert_allclose(plane.up, [0.0, 0.0, 1.0], atol=EXACT)
    np.testing.assert_allclose(plane.lateral, [0.0, -1.0, 0.0], atol=EXACT)  # viewed from the right
    assert not plane.declared
    projected = project(points, plane)
    # X from the first frame's mid-hip, Y = height above the lab floor.
    mid0 = 0.5 * (projected["left_hip"][0] + projected["right_hip"][0])
    np.testing.assert_allclose(mid0, [0.0, 0.95], atol=EXACT)


def test_plane_is_invariant_to_the_lab_heading_and_axes():
    points = stick_figure(0.3 * np.sin(3 * TAU), -0.5 + TAU)
    reference = drive_channels(project(points, movement_plane(points, "z")))
    turned = _turned(points, 2.4, np.array([3.0, -7.0, 0.0]))
    plane = movement_plane(turned, "+z")
    np.testing.assert_allclose(plane.forward, [np.cos(2.4), np.sin(2.4), 0.0], atol=EXACT)
    for name, values in drive_channels(project(turned, plane)).items():
        np.testing.assert_allclose(values, reference[name], atol=1e-10, err_msg=name)
    # A Y-up lab (x forward, y up, z = x cross y): the same figure with axes renamed.
    y_up = {k: np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1) for k, v in points.items()}
    for name, values in drive_channels(project(y_up, movement_plane(y_up, "y"))).items():
        np.testing.assert_allclose(values, reference[name], atol=1e-10, err_msg=name)


def test_declared_direction_and_refusals():
    still = {k: np.repeat(v[:1], N, axis=0) for k, v in stick_figure(np.zeros(N), np.zeros(N)).items()}
    with pytest.raises(ValueError, match="declare"):
        movement_plane(still, "z")
    plane = movement_plane(still, "z", direction=[0.0, -2.0, 0.3])
    assert plane.declared
    np.testing.assert_allclose(plane.forward, [0.0, -1.0, 0.0], atol=EXACT)
    with pytest.raises(ValueError, match="vertical"):
        movement_plane(still, "z", direction=[0.0, 0.0, 1.0])
    with pytest.raises(ValueError):
        movement_plane(still, "w")


def test_missing_or_gappy_joint_centres_are_named():
    points = stick_figure(np.zeros(N), np.zeros(N))
    plane = movement_plane(points, "z")
    projected = project(points, plane)
    del projected["left_knee"]
    with pytest.raises(RecordingError, match="left_knee"):
        segment_orientations(projected)
    points["right_toe"][5:8] = np.nan
    with pytest.raises(RecordingError, match="right_toe.*5-7"):
        project(points, plane)


# ---------------------------------------------------------------- angles


def test_segment_orientations_and_joint_angles_of_a_known_figure():
    points = stick_figure(0.4 * TAU, -0.7 + 1.5 * TAU, pelvis_tilt=0.1, shoulder_tilt=-0.2)
    projected = project(points, movement_plane(points, "z"))
    orientations = segment_orientations(projected)
    assert list(orientations) == list(segment_ends())
    for segment, expected in SAGITTAL.items():
        # Same angle modulo 2 pi, and continuous (unwrapped) over the frames.
        np.testing.assert_allclose(_wrapped_difference(orientations[segment], expected), 0.0, atol=EXACT)
        assert np.max(np.abs(np.diff(orientations[segment]))) < 0.5
        assert -np.pi < orientations[segment][0] <= np.pi
    np.testing.assert_allclose(trunk_orientation(projected), orientations["trunk"], atol=EXACT)
    np.testing.assert_allclose(trunk_length(projected), LENGTHS["trunk"], atol=EXACT)

    angles = joint_angles(orientations)
    # The joints of the model description, in its order: the TOML declares them.
    expected_joints = [j.name for j in load_model().joints]
    assert sorted(expected_joints) == sorted(["left_hip", "right_hip", "left_knee", "right_knee", "left_ankle",
                                              "right_ankle", "left_mtp", "right_mtp", "left_shoulder",
                                              "right_shoulder", "left_elbow", "right_elbow", "right_wrist"])
    assert list(angles) == [f"angle:{j}" for j in expected_joints]
    for joint, (parent, child) in joint_definitions().items():
        relative = SAGITTAL[child] - SAGITTAL[parent]
        np.testing.assert_allclose(_wrapped_difference(angles[f"angle:{joint}"], relative), 0.0, atol=EXACT)
        assert np.max(np.abs(np.diff(angles[f"angle:{joint}"]))) < 0.5


def test_left_arm_bowler_swaps_the_split_arm():
    ends = segment_ends("left")
    assert ends["left_forearm"] == ("left_elbow", "left_wrist")
    assert ends["right_forearm_hand"] == ("right_elbow", "right_hand")
    assert "left_wrist" in joint_definitions("left")
    with pytest.raises(ValueError):
        segment_ends("both")


# ---------------------------------------------------------------- massless segments


def _reconstruct(channels, projected, name, mid):
    """The (first, second) ends rebuilt from the channels: mid -/+ (L/2) e."""
    trunk = trunk_orientation(projected)
    phi = trunk + channels[f"orientation:{name}"]
    unit = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    half = 0.5 * channels[f"length:{name}"][:, None] * unit
    return _projected_mid(projected, mid) - half, _projected_mid(projected, mid) + half


def _projected_mid(projected, base):
    return 0.5 * (projected[f"left_{base}"] + projected[f"right_{base}"])


@pytest.mark.parametrize("yaw_deg", [0.0, 15.0, 45.0, 90.0, 130.0])
def test_turning_pelvis_gives_w_sin_yaw(yaw_deg: float):
    # Pelvis of width w turned by a constant yaw about the vertical: the projected hip
    # separation is w |sin(yaw)| (facing the movement, yaw 0, the hips coincide).
    width = 0.22
    yaw = np.full(N, np.radians(yaw_deg))
    points = stick_figure(yaw, np.zeros(N) + 0.5, pelvis_width=width)
    projected = project(points, movement_plane(points, "z"))
    channels = massless_segments(projected)
    np.testing.assert_allclose(np.abs(channels["length:pelvis"]), width * abs(np.sin(yaw[0])), atol=EXACT)


def test_pelvis_turning_through_front_on_changes_the_sign_of_its_length():
    # Level hips turning from 60 deg through 0 (front-on, centres coincident) to -60 deg:
    # the separation passes exactly through zero along one line. The orientation stays
    # constant and the signed length follows w sin(yaw).
    width = 0.2
    yaw = np.radians(60.0) * (1.0 - 2.0 * TAU)
    points = stick_figure(yaw, np.zeros(N) + 0.4, pelvis_width=width)
    projected = project(points, movement_plane(points, "z"))
    channels = massless_segments(projected)
    length = channels["length:pelvis"]
    np.testing.assert_allclose(length, width * np.sin(yaw), atol=EXACT)
    assert length[0] > 0.0 > length[-1]
    # Absolute direction constant (along -X: the left hip is behind at yaw > 0).
    absolute = channels["orientation:pelvis"] + trunk_orientation(projected)
    np.testing.assert_allclose(_wrapped_difference(absolute, np.pi), 0.0, atol=EXACT)
    assert np.ptp(channels["orientation:pelvis"] - (np.pi - SAGITTAL["trunk"])) < EXACT
    right, left = _reconstruct(channels, projected, "pelvis", "hip")
    np.testing.assert_allclose(left, projected["left_hip"], atol=EXACT)
    np.testing.assert_allclose(right, projected["right_hip"], atol=EXACT)


def test_tilted_shoulders_turning_through_front_on_keep_a_positive_length():
    # The bowling-arm shoulder dropped 0.3 rad: at front-on the projected separation is
    # vertical (w sin 0.3 = 0.106 m), not zero. The line of the separation turns through
    # the vertical by ~pi continuously and the length stays positive.
    width = 0.36
    yaw = np.radians(70.0) * (1.0 - 2.0 * TAU)
    points = stick_figure(np.zeros(N) + 0.5, yaw, shoulder_width=width, shoulder_tilt=0.3)
    projected = project(points, movement_plane(points, "z"))
    channels = massless_segments(projected)
    assert np.all(channels["length:shoulder_girdle"] > 0.1)
    absolute = channels["orientation:shoulder_girdle"] + trunk_orientation(projected)
    assert np.max(np.abs(np.diff(absolute))) < 0.2  # continuous: no half-turn jumps
    # From the line's angle at the ends, atan(tan(0.3) / sin(70 deg)) above the horizontal,
    # through the vertical, to the mirror angle on the other side.
    end_angle = np.arctan2(np.sin(0.3), np.cos(0.3) * np.sin(np.radians(70.0)))
    assert np.ptp(absolute) == pytest.approx(np.pi - 2.0 * end_angle, abs=1e-9)
    right, left = _reconstruct(channels, projected, "shoulder_girdle", "shoulder")
    np.testing.assert_allclose(left, projected["left_shoulder"], atol=EXACT)
    np.testing.assert_allclose(right, projected["right_shoulder"], atol=EXACT)


def test_a_near_miss_of_zero_is_treated_as_a_crossing():
    # Hips tilted so that the separation misses zero by w sin(tilt) = 2 mm (< 10 mm, the
    # default min_separation_m): no spurious half-turn; the length changes sign and the
    # centres are reproduced to within half the miss.
    width, tilt = 0.2, np.arcsin(0.002 / 0.2)
    yaw = np.radians(40.0) * (1.0 - 2.0 * (np.arange(N) + 0.5) / N)  # no frame exactly at 0
    points = stick_figure(yaw, np.zeros(N) + 0.4, pelvis_width=width, pelvis_tilt=tilt)
    projected = project(points, movement_plane(points, "z"))
    channels = massless_segments(projected)
    # The reliable frames next to the crossing already lean by up to atan(2/10) = 0.2 rad,
    # so the interpolated orientation moves by < 0.1 rad a frame there (observed 0.083);
    # a half-turn would make its range ~pi (the trunk itself turns 0.4 rad).
    assert np.max(np.abs(np.diff(channels["orientation:pelvis"]))) < 0.15
    absolute = channels["orientation:pelvis"] + trunk_orientation(projected)
    assert np.ptp(absolute) < 0.5
    assert channels["length:pelvis"][0] > 0.0 > channels["length:pelvis"][-1]
    right, left = _reconstruct(channels, projected, "pelvis", "hip")
    assert np.max(np.linalg.norm(left - projected["left_hip"], axis=1)) <= 0.5 * 0.002 + EXACT


def test_drive_channels_are_the_models_channels():
    points = stick_figure(0.3 * TAU, 0.2 - TAU)
    channels = drive_channels(project(points, movement_plane(points, "z")))
    massless = ["length:pelvis", "orientation:pelvis", "length:shoulder_girdle", "orientation:shoulder_girdle",
                "length:trunk"]
    assert list(channels)[-5:] == massless
    assert len(channels) == 13 + 5
    assert all(v.shape == (N,) and np.all(np.isfinite(v)) for v in channels.values())


# ---------------------------------------------------------------- a real serve


@pytest.fixture(scope="module")
def tennis_joint_centres() -> dict[str, np.ndarray]:
    """Approximate joint centres (m, lab: z up) from the tennis-serve markers.

    Declared rule (approximations for a projection test, not a joint-centre model): hip =
    midpoint of the same side's ASIS and PSIS; knee, ankle, shoulder, elbow = the lateral
    markers KNE, ANK, SHO (acromion), ELB; MTP = TOE (Plug-in-Gait places it on the
    second metatarsal head); toe = TOE + 0.3 (TOE - HEE); wrist = midpoint of WRA and WRB;
    hand = FIN; head top = mean of the four head markers.
    """
    ezc3d = pytest.importorskip("ezc3d")
    if not TENNIS.exists():
        pytest.skip(f"shared data folder absent: {TENNIS}")
    c3d = ezc3d.c3d(str(TENNIS))
    assert c3d["parameters"]["POINT"]["UNITS"]["value"][0] == "m"
    assert c3d["parameters"]["POINT"]["RATE"]["value"][0] == pytest.approx(50.0)
    labels = [label.split(":")[-1] for label in c3d["parameters"]["POINT"]["LABELS"]["value"]]
    data = c3d["data"]["points"]

    def marker(label: str) -> np.ndarray:
        return data[:3, labels.index(label), :].T

    centres = {"head_top": np.mean([marker(m) for m in ("LFHD", "RFHD", "LBHD", "RBHD")], axis=0)}
    for side, s in (("left", "L"), ("right", "R")):
        centres[f"{side}_hip"] = 0.5 * (marker(f"{s}ASI") + marker(f"{s}PSI"))
        centres[f"{side}_knee"] = marker(f"{s}KNE")
        centres[f"{side}_ankle"] = marker(f"{s}ANK")
        centres[f"{side}_mtp"] = marker(f"{s}TOE")
        centres[f"{side}_toe"] = marker(f"{s}TOE") + 0.3 * (marker(f"{s}TOE") - marker(f"{s}HEE"))
        centres[f"{side}_shoulder"] = marker(f"{s}SHO")
        centres[f"{side}_elbow"] = marker(f"{s}ELB")
        centres[f"{side}_wrist"] = 0.5 * (marker(f"{s}WRA") + marker(f"{s}WRB"))
        centres[f"{side}_hand"] = marker(f"{s}FIN")
    return centres


# The first serve: the right wrist's speed peaks near frame 381 (README); the mid-hip
# travels ~0.8 m towards the lab's -y over frames 300-420.
SERVE = slice(300, 420)


def test_tennis_serve_plane_and_shoulder_separation(tennis_joint_centres):
    serve = {k: v[SERVE] for k, v in tennis_joint_centres.items()}
    plane = movement_plane(serve, "z")
    assert isinstance(plane, MovementPlane)
    assert abs(np.dot(plane.forward, plane.up)) < EXACT
    # Found, not declared: within 25 deg of the lab's -y (observed 17 deg).
    assert np.degrees(np.arccos(np.dot(plane.forward, [0.0, -1.0, 0.0]))) < 25.0

    projected = project(serve, plane)
    for name in serve:  # projection never lengthens a vector
        three_d = np.linalg.norm(serve[name] - serve["head_top"], axis=1)
        two_d = np.linalg.norm(projected[name] - projected["head_top"], axis=1)
        assert np.all(two_d <= three_d + EXACT)

    channels = drive_channels(projected)
    assert all(np.all(np.isfinite(v)) for v in channels.values())
    for name, values in channels.items():
        if not name.startswith("length:"):
            assert np.max(np.abs(np.diff(values))) < np.pi, name  # unwrapped
    shoulder = channels["length:shoulder_girdle"]
    width_3d = np.linalg.norm(serve["left_shoulder"] - serve["right_shoulder"], axis=1)
    assert np.all(np.abs(shoulder) <= width_3d + EXACT)
    # The projected shoulder separation varies over the serve: its length (observed
    # 0.18-0.33 m against a 3D width of 0.22-0.35 m) and, as the shoulders tip over
    # shoulder, its line turns continuously through the vertical (observed ~180 deg,
    # at most ~13 deg per 50 Hz frame).
    assert np.ptp(np.abs(shoulder)) > 0.10
    orientation = channels["orientation:shoulder_girdle"]
    assert np.ptp(orientation) > 0.5 * np.pi
    assert np.max(np.abs(np.diff(orientation))) < np.radians(30.0)
    # The pelvis separation varies as well (observed 0.05-0.18 m).
    assert np.ptp(channels["length:pelvis"]) > 0.08
    # Mid-hip to the head markers' centre (observed 0.39-0.68 m: the trunk leans out of
    # the plane in the follow-through).
    assert 0.3 < np.min(channels["length:trunk"]) < np.max(channels["length:trunk"]) < 0.8


def test_tennis_serve_channels_make_a_spline_drive(tennis_joint_centres):
    # The chain joint centres -> plane -> channels -> quintic splines -> drive.
    from anglesim.model.drive import Drive
    from anglesim.recording.splines import SplineDrive, fit_many

    serve = {k: v[SERVE] for k, v in tennis_joint_centres.items()}
    channels = drive_channels(project(serve, movement_plane(serve, "z")))
    times = np.arange(SERVE.stop - SERVE.start) / 50.0
    drive = SplineDrive(fit_many(times, channels))
    assert isinstance(drive, Drive)
    assert drive.channels == tuple(channels)
    out = drive.evaluate(times)
    for name, (value, velocity, acceleration) in out.items():
        series = drive[name]
        # The residual condition holds channel by channel (natural spline: to ~1e-8).
        assert np.sqrt(np.mean((value - channels[name]) ** 2)) == pytest.approx(series.error, rel=1e-6)
        assert np.all(np.isfinite(velocity)) and np.all(np.isfinite(acceleration))
