"""prepare_trial end to end: a C3D written here, the bundled reference trials, bad input.

The C3D is a kinematic stick figure of a right-arm bowler built from the bundled
athlete's segment lengths: the mid-hip moves forward and decelerates, the trunk flexes,
the front (left) foot lands on a force plate at a known frame and stays planted, the
bowling arm circles over the top and the ball leaves the hand at a known time with a
flick of the fingers. Everything is written by ezc3d and read back by the package.
"""

from __future__ import annotations

import math
from pathlib import Path

import ezc3d
import numpy as np
import pytest

from anglesim.model.trial import RecordedTrial
from anglesim.recording.athlete import athlete_model, bundled_measurements_path
from anglesim.recording.c3d import read_c3d
from anglesim.recording.errors import RecordingError
from anglesim.recording.inertia import planar_segments
from anglesim.recording.trial import (
    AthleteMassWarning,
    hand_length,
    joint_centre_names,
    load_recorded_trial,
    prepare_trial,
    reference_trials,
)

RATE_HZ = 300.0
ANALOG_PER_FRAME = 4
CONTACT_FRAME = 45
RELEASE_FRAME = 75
N_FRAMES = 130
HEADING_RAD = math.radians(20.0)  # the run-up is not along a lab axis
BODY_MASS_KG = 85.0
G = 9.81

LABELS = {
    "left_toe": "LTOE", "left_mtp": "LMTP", "left_ankle": "LAJC", "left_knee": "LKJC", "left_hip": "LHJC",
    "left_shoulder": "LSJC", "left_elbow": "LEJC", "left_wrist": "LWJC", "left_hand": "LHND",
    "right_toe": "RTOE", "right_mtp": "RMTP", "right_ankle": "RAJC", "right_knee": "RKJC", "right_hip": "RHJC",
    "right_shoulder": "RSJC", "right_elbow": "REJC", "right_wrist": "RWJC", "right_hand": "RHND",
    "head_top": "HEADTOP", "ball": "BALL",
}


def _softplus(z: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, z)


def _unit(angle: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def _planar_figure(t: np.ndarray, tc: float, tr: float, seg: dict) -> tuple[dict, dict]:
    """Joint centres in the movement plane (X forward, Y up) and their lateral offsets (m)."""
    L = {name: s.length_m for name, s in seg.items()}
    s = t - tc
    hip_mid = np.stack([4.5 * t - 8.0 * s**2, 0.95 + 0.02 * np.cos(2 * np.pi * 2.0 * t)], axis=-1)
    theta = np.pi / 2 + 0.2 - 3.0 * s - 2.0 * s**2
    trunk_length = L["trunk"] * (1.0 + 0.01 * np.sin(2 * np.pi * 3.0 * t))
    shoulder_fraction = seg["trunk"].points["shoulder_mid"][0] / L["trunk"]
    pelvis_turn, shoulder_turn = 0.9 - 1.5 * s, 1.2 - 3.0 * s
    planar: dict[str, np.ndarray] = {"head_top": hip_mid + trunk_length[:, None] * _unit(theta)}
    shoulder_mid = hip_mid + (shoulder_fraction * trunk_length)[:, None] * _unit(theta)
    lateral: dict[str, np.ndarray] = {"head_top": np.zeros_like(t)}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        # Lab: x forward, y to the left; a turn of the hip line about the vertical moves the
        # left hip back (X) as it turns.
        planar[f"{side}_hip"] = hip_mid + sign * 0.09 * np.stack([-np.sin(pelvis_turn), 0 * t], axis=-1)
        lateral[f"{side}_hip"] = sign * 0.09 * np.cos(pelvis_turn)
        planar[f"{side}_shoulder"] = shoulder_mid + sign * 0.19 * np.stack([-np.sin(shoulder_turn), 0 * t], axis=-1)
        lateral[f"{side}_shoulder"] = sign * 0.19 * np.cos(shoulder_turn)

    # Front leg: the ankle approaches and stops where the foot lands (two-link inverse kinematics).
    tau = 0.01
    ankle_at_contact = planar["left_hip"][np.argmin(np.abs(s))] + np.array([0.33, 0.0])
    ankle = np.stack([ankle_at_contact[0] - 4.5 * tau * _softplus(-s / tau),
                      0.10 + 1.0 * tau * _softplus(-s / tau)], axis=-1)
    d = ankle - planar["left_hip"]
    reach = np.linalg.norm(d, axis=1)
    assert np.all(reach < L["left_thigh"] + L["left_shank"]), "the front leg cannot reach the ankle"
    alpha = np.arccos((L["left_thigh"] ** 2 + reach**2 - L["left_shank"] ** 2) / (2 * L["left_thigh"] * reach))
    planar["left_knee"] = planar["left_hip"] + L["left_thigh"] * _unit(np.arctan2(d[:, 1], d[:, 0]) + alpha)
    planar["left_ankle"] = ankle
    rearfoot = -0.25 + 0.15 * np.tanh(-s / 0.03)
    planar["left_mtp"] = ankle + L["left_rearfoot"] * _unit(rearfoot)
    planar["left_toe"] = planar["left_mtp"] + L["left_forefoot"] * _unit(rearfoot + 0.05)

    # Back leg swings through; angles prescribed directly.
    thigh = -np.pi / 2 - 0.6 + 3.0 * s
    shank = thigh - 1.0 + 0.5 * s
    planar["right_knee"] = planar["right_hip"] + L["right_thigh"] * _unit(thigh)
    planar["right_ankle"] = planar["right_knee"] + L["right_shank"] * _unit(shank)
    planar["right_mtp"] = planar["right_ankle"] + L["right_rearfoot"] * _unit(shank + 1.3)
    planar["right_toe"] = planar["right_mtp"] + L["right_forefoot"] * _unit(shank + 1.6)

    # Arms: the bowling arm circles forward over the top, vertical-ish at release.
    upper = -np.pi / 2 + 1.8 - 6.0 * s
    planar["left_elbow"] = planar["left_shoulder"] + L["left_upper_arm"] * _unit(upper)
    planar["left_hand"] = planar["left_elbow"] + L["left_forearm_hand"] * _unit(upper + 0.5)
    planar["left_wrist"] = planar["left_elbow"] + 0.62 * (planar["left_hand"] - planar["left_elbow"])
    bowling = np.pi / 2 + 0.2 - 30.0 * (t - tr)
    planar["right_elbow"] = planar["right_shoulder"] + L["right_upper_arm"] * _unit(bowling)
    planar["right_wrist"] = planar["right_elbow"] + L["right_forearm"] * _unit(bowling - 0.15)
    planar["right_hand"] = planar["right_wrist"] + L["right_hand"] * _unit(bowling - 0.35)
    for name in planar:
        if name not in lateral:
            side = name.split("_")[0]
            lateral[name] = lateral[f"{side}_shoulder" if name.split("_")[1] in ("elbow", "wrist", "hand")
                                    else f"{side}_hip"]
    return planar, lateral


def _to_lab(planar: np.ndarray, lateral: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Planar (X, Y) and lateral (to the left) coordinates to the lab (z up), m."""
    forward = np.array([math.cos(HEADING_RAD), math.sin(HEADING_RAD), 0.0])
    left = np.array([-math.sin(HEADING_RAD), math.cos(HEADING_RAD), 0.0])
    return origin + planar[..., :1] * forward + lateral[..., None] * left + planar[..., 1:2] * np.array([0, 0, 1.0])


def synthetic_points(n_frames: int = N_FRAMES, contact_frame: int = CONTACT_FRAME,
                     release_frame: int = RELEASE_FRAME, noise_m: float = 3e-4) -> tuple[dict, dict]:
    """Lab-frame joint centres and ball (m) of the stick figure, and the truth."""
    seg = planar_segments(bundled_measurements_path())
    t = np.arange(n_frames) / RATE_HZ
    tc, tr = contact_frame / RATE_HZ, (release_frame - 0.5) / RATE_HZ
    origin = np.array([2.0, -1.0, 0.0])

    def figure(times: np.ndarray) -> dict:
        planar, lateral = _planar_figure(times, tc, tr, seg)
        return {name: _to_lab(planar[name], lateral[name], origin) for name in planar}

    points = figure(t)
    # The ball is held just inside the release rule's distance from the wrist, along the hand.
    grip = 0.97 * hand_length(bundled_measurements_path(), "right") / seg["right_hand"].length_m
    wrist, hand = points["right_wrist"], points["right_hand"]
    held = wrist + grip * (hand - wrist)
    # The held point's state at the true release, by central differences of the figure.
    h = 1e-5
    at = figure(np.array([tr - h, tr, tr + h]))
    held_at = at["right_wrist"] + grip * (at["right_hand"] - at["right_wrist"])
    velocity = (held_at[2] - held_at[0]) / (2 * h)
    flick = 4.0 * (held_at[1] - at["right_wrist"][1]) / np.linalg.norm(held_at[1] - at["right_wrist"][1])
    free = t > tr
    dt = (t[free] - tr)[:, None]
    ball = held.copy()
    ball[free] = held_at[1] + (velocity + flick) * dt + 0.5 * np.array([0, 0, -G]) * dt**2
    points["ball"] = ball
    rng = np.random.default_rng(7)
    points = {name: p + rng.normal(0.0, noise_m, p.shape) for name, p in points.items()}
    truth = {"contact_frame": contact_frame, "release_frame": release_frame, "release_time_s": tr,
             "ball_velocity_lab": velocity + flick, "heading_rad": HEADING_RAD,
             "left_ankle_at_contact": points["left_ankle"][contact_frame]}
    return points, truth


def _int_parameter(c3d: ezc3d.c3d, group: str, name: str, value: np.ndarray | list) -> None:
    c3d.add_parameter(group, name, np.asarray(value, dtype=float))
    c3d["parameters"][group][name]["type"] = ezc3d.ezc3d.INT  # add_parameter stores numbers as floats


def plate_force(n_samples: int, onset_sample: int, rate_hz: float, scale: float = 1.0) -> np.ndarray:
    """Ground reaction on the subject (N) in the plane: (forward, vertical), shape (n, 2)."""
    tau = (np.arange(n_samples) - (onset_sample - 0.5)) / rate_hz
    loaded = tau > 0
    tau = np.where(loaded, tau, 0.0)
    weight = BODY_MASS_KG * G
    vertical = weight * (5.0 * (tau / 0.03) * np.exp(1 - tau / 0.03) + 1.5 * (1 - np.exp(-tau / 0.02)))
    forward = -0.5 * vertical * (1 - np.exp(-tau / 0.01))
    return scale * np.where(loaded[:, None], np.stack([forward, vertical], axis=1), 0.0)


def write_bowling_c3d(path: Path, *, points: dict | None = None, truth: dict | None = None,
                      drop: tuple[str, ...] = (), gap: tuple[str, int, int] | None = None,
                      plate_scale: float = 1.0, body_mass_kg: float = BODY_MASS_KG,
                      n_frames: int = N_FRAMES, release_frame: int = RELEASE_FRAME) -> tuple[Path, dict]:
    """Write the stick figure with a force plate under the front foot; return path and truth."""
    if points is None:
        points, truth = synthetic_points(n_frames=n_frames, release_frame=release_frame)
    points = {name: p.copy() for name, p in points.items() if name not in drop}
    if gap is not None:
        name, first, last = gap
        points[name][first:last + 1] = np.nan
    c3d = ezc3d.c3d()
    labels = [LABELS[name] for name in points]
    n = next(iter(points.values())).shape[0]
    data = np.ones((4, len(labels), n))
    for i, values in enumerate(points.values()):
        data[:3, i, :] = values.T * 1000.0
    c3d["parameters"]["POINT"]["RATE"]["value"] = [RATE_HZ]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c3d["data"]["points"] = data
    residuals = np.zeros((1, len(labels), n))
    residuals[np.isnan(data[:1])] = -1.0
    c3d["data"]["meta_points"] = {"residuals": residuals}

    n_samples = n * ANALOG_PER_FRAME
    analog_rate = RATE_HZ * ANALOG_PER_FRAME
    grf = plate_force(n_samples, ANALOG_PER_FRAME * truth["contact_frame"], analog_rate, plate_scale)
    heading = truth["heading_rad"]
    fx, fy, fz = grf[:, 0] * math.cos(heading), grf[:, 0] * math.sin(heading), grf[:, 1]
    centre = truth["left_ankle_at_contact"] * 1000.0 + np.array([150.0, -40.0, 0.0])
    centre[2] = 0.0
    cop = truth["left_ankle_at_contact"] * 1000.0 + np.array([60.0, 0.0, 0.0]) - centre  # mm, plate frame
    px, py = cop[0], cop[1]
    analogs = np.stack([fx, fy, fz, py * fz, -px * fz, px * fy - py * fx])[None]
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [analog_rate]
    c3d["parameters"]["ANALOG"]["USED"]["value"] = [6]
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    c3d["parameters"]["ANALOG"]["SCALE"]["value"] = [1.0] * 6
    c3d["parameters"]["ANALOG"]["OFFSET"]["value"] = [0] * 6
    c3d["parameters"]["ANALOG"]["UNITS"]["value"] = ["N"] * 3 + ["Nmm"] * 3
    c3d["data"]["analogs"] = analogs
    half = np.array([300.0, 200.0, 0.0])
    corners = np.stack([centre + half * np.array(c) for c in ((1, 1, 0), (-1, 1, 0), (-1, -1, 0), (1, -1, 0))], 1)
    _int_parameter(c3d, "FORCE_PLATFORM", "USED", [1])
    _int_parameter(c3d, "FORCE_PLATFORM", "TYPE", [2])
    _int_parameter(c3d, "FORCE_PLATFORM", "ZERO", [1, 0])
    c3d.add_parameter("FORCE_PLATFORM", "CORNERS", corners.reshape(3, 4, 1))
    c3d.add_parameter("FORCE_PLATFORM", "ORIGIN", np.zeros((3, 1)))
    _int_parameter(c3d, "FORCE_PLATFORM", "CHANNEL", np.arange(1, 7).reshape(6, 1))
    c3d.add_parameter("FORCE_PLATFORM", "CAL_MATRIX", np.zeros((6, 6, 1)))
    c3d.add_parameter("PROCESSING", "Bodymass", [body_mass_kg])
    c3d.add_parameter("PROCESSING", "Height", [1940.0])
    c3d.add_event([0, truth["contact_frame"] / RATE_HZ], context="General", label="Front Foot Contact")
    c3d.add_event([0, truth["release_frame"] / RATE_HZ], context="General", label="Ball Release")
    c3d.write(str(path))
    return path, truth


@pytest.fixture(scope="module")
def bowling_c3d(tmp_path_factory) -> tuple[Path, dict]:
    return write_bowling_c3d(tmp_path_factory.mktemp("bowling") / "synthetic_delivery.c3d")


@pytest.fixture(scope="module")
def trial(bowling_c3d) -> RecordedTrial:
    return prepare_trial(bowling_c3d[0])


# --- the synthetic delivery -------------------------------------------------------------


def test_file_reads_back_as_written(bowling_c3d):
    path, truth = bowling_c3d
    recording = read_c3d(path)
    assert recording.vertical_axis == 2 and recording.mass_kg == pytest.approx(BODY_MASS_KG)
    vertical = recording.plates[0].vertical_N
    assert vertical[ANALOG_PER_FRAME * CONTACT_FRAME - 1] == 0.0 and vertical[ANALOG_PER_FRAME * CONTACT_FRAME] > 25.0


def test_events_and_phase_match_what_was_written(trial, bowling_c3d):
    _, truth = bowling_c3d
    frame = 1.0 / RATE_HZ
    assert trial.events["front_foot_contact"] == pytest.approx(CONTACT_FRAME * frame, abs=frame)
    assert trial.ball_release_time_s == pytest.approx(truth["release_time_s"], abs=frame)
    assert trial.metadata["contact_frame"] == CONTACT_FRAME
    assert abs(trial.metadata["release_frame"] - RELEASE_FRAME) <= 1
    assert trial.t_start == trial.events["front_foot_contact"]
    assert trial.t_end == pytest.approx(trial.ball_release_time_s + 10 * frame)
    assert trial.times_s.size == trial.metadata["end_frame"] - CONTACT_FRAME + 1
    assert trial.frame_interval_s == pytest.approx(frame)


def test_drive_covers_the_phase_with_a_margin(trial):
    frame = trial.frame_interval_s
    assert trial.drive.t_start == pytest.approx(trial.t_start - 15 * frame)
    assert trial.drive.t_end == pytest.approx(trial.t_end + 15 * frame)
    model = athlete_model(bundled_measurements_path())
    assert set(model.drive_channels("TM")) <= set(trial.drive.channels)
    assert len(trial.drive.channels) == 18
    values = trial.drive.evaluate(trial.times_s)
    assert all(np.all(np.isfinite(v)) for triple in values.values() for v in triple)


def test_plane_and_targets(trial, bowling_c3d):
    _, truth = bowling_c3d
    forward = np.array(trial.metadata["plane"]["forward"])
    np.testing.assert_allclose(forward, [math.cos(HEADING_RAD), math.sin(HEADING_RAD), 0.0], atol=2e-3)
    # The written force, resampled at frames: forward braking and vertical load.
    written = plate_force(N_FRAMES * ANALOG_PER_FRAME, ANALOG_PER_FRAME * CONTACT_FRAME,
                          RATE_HZ * ANALOG_PER_FRAME)[::ANALOG_PER_FRAME]
    frames = np.arange(CONTACT_FRAME, trial.metadata["end_frame"] + 1)
    np.testing.assert_allclose(trial.grf_N, written[frames], atol=0.5, rtol=1e-2)
    # Trunk orientation as written: pi/2 + 0.2 - 3 s - 2 s^2 (s from contact).
    s = trial.times_s - CONTACT_FRAME / RATE_HZ
    np.testing.assert_allclose(trial.trunk_orientation_rad, np.pi / 2 + 0.2 - 3.0 * s - 2.0 * s**2, atol=5e-3)
    assert trial.initial.trunk_orientation_rad == pytest.approx(np.pi / 2 + 0.2, abs=5e-3)
    assert trial.initial.trunk_angular_velocity_rad_per_s == pytest.approx(-3.0, abs=0.15)
    # Mass centre: about hip height-ish, moving forward at roughly the mid-hip's speed (4.5 - 16 s m/s).
    assert 0.8 < trial.initial.com_position_m[1] < 1.3
    assert trial.initial.com_velocity_m_per_s[0] == pytest.approx(4.5, abs=1.0)
    np.testing.assert_allclose(np.gradient(trial.com_position_m[:, 0], trial.times_s),
                               trial.com_velocity_m_per_s[:, 0], atol=0.15)
    assert trial.com_velocity_at_release_m_per_s.shape == (2,)
    assert trial.athlete_mass_kg == pytest.approx(85.0, abs=0.01)
    assert set(trial.projected_points) >= set(joint_centre_names()) | {"ball"}


def test_ball_release_velocity_is_the_written_one_projected(trial, bowling_c3d):
    _, truth = bowling_c3d
    v = truth["ball_velocity_lab"]
    forward = np.array([math.cos(HEADING_RAD), math.sin(HEADING_RAD), 0.0])
    # Mean over ten frames of a ballistic flight: the release velocity plus g over 5 frames.
    expected = np.array([v @ forward, v[2] - G * 5 / RATE_HZ])
    np.testing.assert_allclose(trial.ball_release_velocity_m_per_s, expected, atol=0.1)
    assert 15.0 < np.linalg.norm(expected) < 40.0


def test_spline_report_per_channel(trial):
    for name in list(trial.drive.channels) + ["trunk_orientation", "com_x", "com_y"]:
        entry = trial.spline_report[name]
        assert entry["error"] >= 0.0 and entry["residual_rms"] >= 0.0
        assert entry["residual_rms"] <= entry["error"] * 1.0001 + 1e-12


def test_simulation_completes(trial):
    from anglesim.model.parameters import paper_parameters
    from anglesim.simulation.simulate import Simulator

    model = athlete_model(bundled_measurements_path())
    sim = Simulator(model, "TM", trial.drive, trial.t_start, trial.t_end, trial.initial, trial.frame_interval_s)
    result = sim.run(paper_parameters("TM"), {"ball_release_time": trial.ball_release_time_s})
    assert result.time_s.size == trial.times_s.size
    np.testing.assert_allclose(result.time_s, trial.times_s, atol=1e-9)
    assert result.success, result.message
    # The simulation starts where the recording does: the mass centre's horizontal position,
    # and its front foot on the recorded landmarks (the height moved by the start offset);
    # placed by its mass centre, at the recorded mass centre.
    np.testing.assert_allclose(result.com_position_m[0],
                               np.add(trial.initial.com_position_m, (0.0, sim.start_offset_m)), atol=1e-6)
    assert abs(sim.start_offset_m) < 0.03  # the planar leg's length against its projection
    by_com = Simulator(model, "TM", trial.drive, trial.t_start, trial.t_end, trial.initial, trial.frame_interval_s,
                       placement="mass_centre")
    com0 = by_com.run(paper_parameters("TM"), {"ball_release_time": trial.ball_release_time_s}).com_position_m[0]
    np.testing.assert_allclose(com0, trial.initial.com_position_m, atol=1e-6)
    assert result.trunk_orientation_rad[0] == pytest.approx(trial.initial.trunk_orientation_rad)


def test_load_recorded_trial_resolves_a_path(bowling_c3d):
    trial = load_recorded_trial(str(bowling_c3d[0]))
    assert trial.name == "synthetic_delivery"
    with pytest.raises(ValueError, match="reference:N"):
        load_recorded_trial("reference:zero")
    with pytest.raises(ValueError, match="bundled reference trial"):
        load_recorded_trial(f"reference:{len(reference_trials()) + 1}")
    with pytest.raises(FileNotFoundError):
        load_recorded_trial(str(bowling_c3d[0].with_name("absent.c3d")))


# --- bad input --------------------------------------------------------------------------


def _raises(path: Path, series: str, match: str, **options) -> RecordingError:
    with pytest.raises(RecordingError, match=match) as caught:
        prepare_trial(path, **options)
    message = str(caught.value)
    assert message.startswith(path.name), message
    assert series in message, message
    return caught.value


def test_missing_joint_centre(tmp_path):
    path, _ = write_bowling_c3d(tmp_path / "no_knee.c3d", drop=("left_knee",))
    _raises(path, "LKJC", "is absent")


def test_recording_given_directly(bowling_c3d):
    path = bowling_c3d[0]
    with pytest.raises(RecordingError, match="synthetic_delivery.c3d: series 'left_hip' is absent"):
        prepare_trial(read_c3d(path))  # file labels, not anglesim names
    from anglesim.recording.mapping import default_mapping_path

    trial = prepare_trial(read_c3d(path), mapping=default_mapping_path())
    assert trial.metadata["contact_frame"] == CONTACT_FRAME


def test_gap_inside_the_phase(tmp_path):
    path, _ = write_bowling_c3d(tmp_path / "gap.c3d", gap=("right_elbow", 60, 62))
    error = _raises(path, "right_elbow", "has a gap")
    assert error.frame == (60, 62) and "frames 60-62" in str(error)


def test_gap_outside_the_phase_shortens_the_spline_window(tmp_path):
    path, _ = write_bowling_c3d(tmp_path / "early_gap.c3d", gap=("right_elbow", 35, 38))
    trial = prepare_trial(path)
    assert trial.metadata["spline_window_frames"][0] == 39
    assert trial.drive.t_start == pytest.approx(39 / RATE_HZ)


def test_plate_never_loaded(tmp_path):
    path, _ = write_bowling_c3d(tmp_path / "light.c3d", plate_scale=0.003)
    _raises(path, "total vertical force", "never exceeds 25 N")


def test_no_release(tmp_path):
    points, truth = synthetic_points()
    points["ball"] = points["right_wrist"] + 0.5 * (points["right_hand"] - points["right_wrist"])
    path, _ = write_bowling_c3d(tmp_path / "held.c3d", points=points, truth=truth)
    # Without the file's events (its 'General Ball Release' dates the release as labs write
    # it), the hand-length rule finds no release.
    c3d = ezc3d.c3d(str(path))
    c3d["parameters"]["EVENT"]["USED"]["value"] = [0]
    c3d.write(str(path))
    _raises(path, "ball", "never gets farther than the hand length")


def test_too_few_frames_after_release(tmp_path):
    path, _ = write_bowling_c3d(tmp_path / "short.c3d", n_frames=RELEASE_FRAME + 6)
    error = _raises(path, "ball", "fewer than the 10 needed")
    assert error.frame == RELEASE_FRAME


def test_body_mass_disagreement(tmp_path):
    # With the athlete's measurements given, the file's mass is checked against them (without,
    # the file's mass and height would scale the body: tests/recording/test_lab_body.py).
    path, _ = write_bowling_c3d(tmp_path / "heavy.c3d", body_mass_kg=95.0)
    measured = bundled_measurements_path()
    with pytest.warns(AthleteMassWarning, match="heavy.c3d: PROCESSING:Bodymass is 95.00 kg"):
        trial = prepare_trial(path, measured)
    assert trial.metadata["mass_check"]["status"] == "mismatch"
    _raises(path, "PROCESSING:Bodymass", "more than 5 %", on_mass_mismatch="raise", measurement_file=measured)


def test_recording_without_plates_is_refused(running_path):
    # A real running trial with markers under its own labels: no joint-centre names.
    with pytest.raises(RecordingError, match="Running_0002.c3d"):
        prepare_trial(running_path)


# --- the bundled reference trials -----------------------------------------------------


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5, 6])
def test_reference_trial(number):
    trials = reference_trials()
    if len(trials) < number:
        pytest.skip(f"reference trial {number} is not bundled (src/anglesim/data/reference/)")
    from anglesim.model.parameters import paper_parameters
    from anglesim.simulation.simulate import Simulator

    trial = load_recorded_trial(f"reference:{number}")
    recording = read_c3d(trials[number - 1])
    frame = trial.frame_interval_s
    for key, label in (("front_foot_contact", "Front Foot Contact"), ("ball_release", "Ball Release")):
        written = [t for name, times in recording.events.items() if name.endswith(label) for t in times]
        if written:
            assert trial.events[key] == pytest.approx(written[0], abs=1.5 * frame), key
    assert 0.05 < trial.ball_release_time_s - trial.t_start < 0.2
    assert 25.0 < np.linalg.norm(trial.ball_release_velocity_m_per_s) < 50.0
    assert trial.metadata["mass_check"]["status"] in ("ok", "no PROCESSING:Bodymass in the file")

    truth_path = trials[number - 1].with_name(trials[number - 1].stem + "_truth.npz")
    if truth_path.is_file():
        # The 3D reference bowler's own mass centre and ball, in the trial's plane.
        truth = np.load(truth_path)
        plane = trial.metadata["plane"]
        forward, up, origin = (np.array(plane[k]) for k in ("forward", "up", "origin_m"))
        k = int(np.argmin(np.abs(truth["t_points"] - trial.t_start)))
        com = np.array([(truth["com"][k] - origin) @ forward, (truth["com"][k] - origin) @ up])
        com_velocity = np.array([truth["com_vel"][k] @ forward, truth["com_vel"][k] @ up])
        np.testing.assert_allclose(trial.initial.com_position_m, com, atol=0.02)
        # 0.35 m/s: at contact the rebuilt bowler's trunk flexes at ~13 rad/s, and the planar
        # segment model's trunk mass centre (joint centres and Yeadon fractions) is a few cm
        # from the 3D model's thorax and head: 0.31 m/s on bowl_02.
        np.testing.assert_allclose(trial.initial.com_velocity_m_per_s, com_velocity, atol=0.35)
        # The ball marker's ten-frame mean after release, projected, against the truth's 3D
        # mean projected on the same plane: 0.030-0.075 m/s apart on the five bundled
        # trials (the C3D's float32 positions differenced over frames); twice the worst.
        ball = np.asarray(truth["release_velocity_10frame_mean"])
        np.testing.assert_allclose(trial.ball_release_velocity_m_per_s, [ball @ forward, ball @ up], atol=0.15)

    model = athlete_model(bundled_measurements_path())
    sim = Simulator(model, "TM", trial.drive, trial.t_start, trial.t_end, trial.initial, trial.frame_interval_s)
    result = sim.run(paper_parameters("TM"), {"ball_release_time": trial.ball_release_time_s})
    assert result.success, result.message  # Table 2's TM values run the whole phase on every bundled trial
    assert result.time_s.size == trial.times_s.size


# --- a real recording with a lab's own marker set ---------------------------------------

RUNNING_MAPPING = """
[joint_centres]
left_toe = "LPHAL1"
left_mtp = { midpoint = ["LMT1", "LMT5"] }
left_ankle = "LAnkleLat"
left_knee = "LKneeLat"
left_hip = { midpoint = ["LASIS", "LBackAsis"] }
left_shoulder = "LAcromium"
left_elbow = "LElbowLat"
left_wrist = { midpoint = ["LWristLat", "LWristMed"] }
left_hand = "LFinger"
right_toe = "RPHAL1"
right_mtp = { midpoint = ["RMT1", "RMT5"] }
right_ankle = "RAnkleLat"
right_knee = "RKneeLat"
right_hip = { midpoint = ["RASIS", "RBackAsis"] }
right_shoulder = "RAcromium"
right_elbow = "RElbowLat"
right_wrist = { midpoint = ["RWristLat", "RWristMed"] }
right_hand = "RFinger"
head_top = { midpoint = ["LHeadTamp", "RHeadTamp", "LHeadBack", "RHeadBack"], offset_m = [0, 0, 0.08] }

[markers]
ball = "RFinger"
"""


def test_running_stance_has_a_contact_but_no_release(running_path, tmp_path):
    # Everything up to the release works on a real stance with the lab's markers as joint
    # centres; a runner's finger never leaves the hand, and the error says so.
    mapping = tmp_path / "running.toml"
    mapping.write_text(RUNNING_MAPPING)
    from anglesim.recording.trial import contact_frame

    recording = read_c3d(running_path, mapping)
    frame, onset = contact_frame(recording)
    assert onset == pytest.approx(0.037, abs=0.003) and frame == 8  # 200 Hz frames: 0.040 s
    # The runner lands on the right foot: declared the left, the sides cross the plate foot.
    with pytest.raises(RecordingError, match="Running_0002.c3d: series 'left foot' .* the sides cross the plate foot"):
        prepare_trial(running_path, mapping=mapping)
    with pytest.raises(RecordingError, match="Running_0002.c3d: series 'ball' never gets farther"):
        prepare_trial(running_path, mapping=mapping, front_foot="right")


def test_plate_loaded_under_the_back_foot_is_refused(tmp_path):
    points, truth = synthetic_points()
    truth = dict(truth, left_ankle_at_contact=points["right_ankle"][CONTACT_FRAME])
    path, _ = write_bowling_c3d(tmp_path / "back_foot.c3d", points=points, truth=truth)
    with pytest.raises(RecordingError, match=r"back_foot.c3d: series 'left foot' .*the sides cross the plate foot"):
        prepare_trial(path)


def test_hand_length_is_the_bowling_hand_as_measured():
    # bowler_measurements.txt: Lb7L 17.3402 cm (right), La7L 15.9401 cm (left); the planar
    # segments average the two (yeadon's symmetric option).
    assert hand_length(bundled_measurements_path(), "right") == pytest.approx(0.173402)
    assert hand_length(bundled_measurements_path(), "left") == pytest.approx(0.159401)
