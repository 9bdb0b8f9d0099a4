"""Any lab's recording: formats, forces, events, plane, ground, body from mass and height.

The recordings are written here from a bundled reference trial (C3D), in the formats
other labs use (TRC + MOT, CSV), changed where a test needs it; the plane and events are
also checked on a real recording of ``../shared/data`` (the tennis serve).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from anglesim.recording.body import APPROXIMATION, body_for, scaled_measurements
from anglesim.recording.errors import RecordingError
from anglesim.recording.inertia import load_human, model_mass_centre
from anglesim.recording.plane import bowler_layout, movement_plane
from anglesim.recording.read import RecordingOptions, read_recording
from anglesim.recording.series import PointSeries
from anglesim.recording.trial import GroundWarning, prepare_trial, trial_path

from .lab_files import reference_recording, write_csv, write_events, write_mot, write_trc

EQUAL = 1e-9  # the same numbers through another file format: rounding only


def _model_input(trial) -> dict[str, np.ndarray]:
    """What the model is given and scored against, as arrays."""
    t = trial.times_s
    out = {"times": t, "phase": np.array([trial.t_start, trial.t_end, trial.ball_release_time_s]),
           "grf": trial.grf_N, "trunk": trial.trunk_orientation_rad, "com": trial.com_position_m,
           "com_velocity": trial.com_velocity_m_per_s, "ball": trial.ball_release_velocity_m_per_s,
           "com_release": trial.com_velocity_at_release_m_per_s,
           "initial": np.array([*trial.initial.com_position_m, *trial.initial.com_velocity_m_per_s,
                                trial.initial.trunk_orientation_rad, trial.initial.trunk_angular_velocity_rad_per_s])}
    for channel, triple in trial.drive.evaluate(t).items():
        out[channel] = np.stack(triple)
    return out


def _assert_same_input(a, b) -> None:
    first, second = _model_input(a), _model_input(b)
    assert first.keys() == second.keys()
    for key in first:
        np.testing.assert_allclose(second[key], first[key], rtol=EQUAL, atol=EQUAL, err_msg=key)


@pytest.fixture(scope="module")
def reference():
    return reference_recording(1)


def test_the_same_trial_as_c3d_as_trc_and_mot_and_as_csv_gives_the_same_model_input(tmp_path, reference):
    c3d = prepare_trial(trial_path("reference:1"))
    points = {n: np.asarray(reference.points[n]) for n in reference.points.names}
    times = reference.points.time_s
    trc = write_trc(tmp_path / "bowl.trc", times, points, rate_hz=reference.points.rate_hz)
    mot = write_mot(tmp_path / "bowl_grf.mot", reference.plates)
    from_trc = prepare_trial(trc, options=RecordingOptions(forces=str(mot), vertical_axis="z"))
    _assert_same_input(c3d, from_trc)
    assert from_trc.metadata["vertical_axis_source"] == "declared"

    csv = write_csv(tmp_path / "bowl.csv", times, points)
    forces_csv = write_mot(tmp_path / "bowl_grf.csv", reference.plates)
    from_csv = prepare_trial(csv, options=RecordingOptions(forces=str(forces_csv)))
    _assert_same_input(c3d, from_csv)


def test_format_is_taken_from_the_extension_or_declared(tmp_path, reference):
    points = {n: np.asarray(reference.points[n]) for n in reference.points.names}
    path = write_csv(tmp_path / "bowl.txt", reference.points.time_s, points)
    with pytest.raises(RecordingError, match=r"bowl.txt: series 'format' cannot be told from the extension"):
        read_recording(path)
    recording = read_recording(path, RecordingOptions(format="csv"))
    assert recording.points.names == reference.points.names


def test_events_from_the_c3d_event_group_named_by_the_mapping(tmp_path, reference):
    # The reference files carry the lab's own labels; a mapping names them.
    assert set(reference.events) == {"Left Front Foot Contact", "Right Ball Release"}
    from anglesim.recording.mapping import default_mapping_path

    mapping = tmp_path / "with_events.toml"
    mapping.write_text(default_mapping_path().read_text()
                       + '\n[events]\nfront_foot_contact = "Left Front Foot Contact"\nball_release = "Right Ball Release"\n')
    trial = prepare_trial(trial_path("reference:1"), options=RecordingOptions(mapping=str(mapping)))
    contact, release = reference.events["Left Front Foot Contact"][0], reference.events["Right Ball Release"][0]
    period = 1.0 / reference.points.rate_hz
    # The first frame at or after each event (the file stores event times in float32).
    assert -1e-6 <= trial.t_start - contact < period
    assert -1e-6 <= trial.ball_release_time_s - release < period
    assert trial.metadata["events_from"] == {
        "front_foot_contact": "the recording's EVENT group ('Left Front Foot Contact')",
        "ball_release": "the recording's EVENT group ('Right Ball Release')"}
    # Without the names the rules (25 N, hand length) date them, as the paper did.
    ruled = prepare_trial(trial_path("reference:1"))
    assert ruled.metadata["events_from"]["front_foot_contact"].startswith("the 25 N rule")
    assert ruled.metadata["events_from"]["ball_release"].startswith("the hand-length rule")


def test_events_from_an_events_file_come_before_the_rules(tmp_path):
    times = reference_recording(1).points.time_s
    events = write_events(tmp_path / "events.csv", {"front_foot_contact": float(times[12]),
                                                    "ball_release": float(times[40])})
    trial = prepare_trial(trial_path("reference:1"), options=RecordingOptions(events=str(events)))
    assert trial.t_start == times[12] and trial.ball_release_time_s == times[40]
    assert trial.metadata["events_from"]["ball_release"] == "events file events.csv"
    bad = tmp_path / "bad.csv"
    bad.write_text("name,time\nfront_foot_contact,0.1\n")
    with pytest.raises(RecordingError, match=r"bad.csv: series 'header' must be 'event,time_s'"):
        prepare_trial(trial_path("reference:1"), options=RecordingOptions(events=str(bad)))
    late = write_events(tmp_path / "late.csv", {"front_foot_contact": 9.0, "ball_release": 9.1})
    with pytest.raises(RecordingError, match=r"series 'front_foot_contact' is at t = 9.0000 s \(events file late.csv\)"):
        prepare_trial(trial_path("reference:1"), options=RecordingOptions(events=str(late)))


def _rotate_lower_body(points: dict[str, np.ndarray], pivot: np.ndarray, angle: np.ndarray) -> dict[str, np.ndarray]:
    """The legs and hips turned about the vertical through ``pivot`` by ``angle`` (rad, per frame)."""
    c, s = np.cos(angle), np.sin(angle)
    out = dict(points)
    for name, values in points.items():
        if name.split("_", 1)[-1] in ("hip", "knee", "ankle", "mtp", "toe"):
            d = values - pivot
            out[name] = np.column_stack([pivot[0] + c * d[:, 0] - s * d[:, 1], pivot[1] + s * d[:, 0] + c * d[:, 1],
                                         values[:, 2]])
    return out


def test_the_plane_of_a_recording_whose_hips_rotate_strongly_follows_the_mass_centre(reference):
    base = prepare_trial(trial_path("reference:1"))
    contact, end = base.metadata["contact_frame"], base.metadata["end_frame"]
    n = reference.points.n_frames
    # Hips and legs turn 40 deg over the phase about the vertical through the mid-hip at
    # contact (the pelvis rotation of a pitch), and the upper body leans the other way so
    # that the mass centre keeps to its path: the mid-hip swings sideways along an arc, the
    # mass centre does not.
    angle = np.radians(40.0) * np.clip((np.arange(n) - contact) / (end - contact), 0.0, 1.0)
    pivot = 0.5 * np.asarray(reference.points["left_hip"][contact] + reference.points["right_hip"][contact])
    original = {k: np.asarray(reference.points[k]) for k in reference.points.names}
    points = _rotate_lower_body(original, pivot, angle)
    from anglesim.recording.athlete import model_for

    model, layout = model_for(), bowler_layout("right")
    upper = [k for k in points if k.split("_", 1)[-1] in ("shoulder", "elbow", "wrist", "hand", "top") or k == "ball"]
    lean = {k: (v + np.array([0.0, 1.0, 0.0]) if k in upper else v) for k, v in points.items()}
    weight = (model_mass_centre(model, layout, lean) - model_mass_centre(model, layout, points))[0, 1]
    drift = model_mass_centre(model, layout, points) - model_mass_centre(model, layout, original)
    drift[:, 2] = 0.0
    points = {k: (v - drift / weight if k in upper else v) for k, v in points.items()}
    turned = replace(reference, points=PointSeries(reference.points.time_s, points, reference.points.rate_hz,
                                                   source=reference.points.source, vertical_axis=2))
    trial = prepare_trial(turned)
    forward = np.asarray(trial.metadata["plane"]["forward"])[:2]

    # The mass centre's horizontal path over the phase, and its principal direction.
    com = model_mass_centre(model, layout, {k: v[contact:end + 1] for k, v in points.items()})[:, :2]
    centred = com - com.mean(axis=0)
    path = np.linalg.svd(centred, full_matrices=False)[2][0]
    angle_to_path = math.degrees(math.acos(min(1.0, abs(float(path @ forward)))))
    assert angle_to_path < 2.0
    # The mid-hip's path is far off it: the plane of the first round would have been wrong.
    assert trial.metadata["mid_hip_plane_angle_deg"] > 10.0, trial.metadata["mid_hip_plane_angle_deg"]
    angles = trial.metadata["plane"]["forward_angle_to_lab_axes_deg"]
    assert angles["z"] == pytest.approx(90.0)
    assert angles["x"] == pytest.approx(math.degrees(math.acos(abs(forward[0]))), abs=1e-9)


def test_a_declared_plane_direction_is_used(reference):
    trial = prepare_trial(trial_path("reference:1"), options=RecordingOptions(plane_direction=(1.0, 0.0)))
    assert trial.metadata["plane"]["forward"] == [1.0, 0.0, 0.0]
    assert trial.metadata["plane"]["from"] == "declared direction"


def test_the_plane_of_the_tennis_serve_is_reported_against_the_lab_axes(tennis_path):
    from anglesim.recording.c3d import read_c3d

    recording = read_c3d(tennis_path)
    # Markers only, so the mass-centre path needs landmarks: the plane of the hips' midpoint
    # over one serve is reported with its angles to the lab axes.
    labels = {n.split(":")[-1]: n for n in recording.points.names}
    hips = {"left_hip": np.asarray(recording.points[labels["LASI"]]), "right_hip": np.asarray(recording.points[labels["RASI"]])}
    plane = movement_plane({k: v[300:400] for k, v in hips.items()}, vertical_axis=recording.vertical_axis,
                           min_displacement_m=0.0)
    angles = plane.angles_to_lab_axes_deg()
    assert angles["xyz"[recording.vertical_axis]] == pytest.approx(90.0)


# ---------------------------------------------------------------- the ground


def _shifted(recording, dz: float, *, plates: bool = True):
    points = {k: np.asarray(recording.points[k]) + np.array([0.0, 0.0, dz]) for k in recording.points.names}
    return replace(recording, points=PointSeries(recording.points.time_s, points, recording.points.rate_hz,
                                                 source=recording.points.source, vertical_axis=2),
                   plates=recording.plates if plates else ())


def test_the_ground_is_the_plates_surface(reference):
    trial = prepare_trial(reference)
    assert trial.metadata["ground"]["from"].startswith("the plates' surface")
    assert abs(trial.metadata["ground"]["height_m"]) < 1e-3  # the reference plate lies at the lab's zero


def test_without_a_plate_the_ground_is_where_the_front_foot_lands(tmp_path, reference):
    events = write_events(tmp_path / "events.csv", {"front_foot_contact": float(reference.points.time_s[8]),
                                                    "ball_release": float(reference.points.time_s[39])})
    options = RecordingOptions(events=str(events), ball_release_velocity=(36.0, -5.0))
    level = prepare_trial(_shifted(reference, 0.0, plates=False), options=options)
    mound = prepare_trial(_shifted(reference, -0.1, plates=False), options=options)  # a mound 0.1 m below zero
    assert mound.metadata["ground"]["from"].startswith("the front foot at its natural lengths at contact")
    assert mound.metadata["ground"]["height_m"] == pytest.approx(level.metadata["ground"]["height_m"] - 0.1, abs=1e-9)
    np.testing.assert_allclose(mound.com_position_m, level.com_position_m, atol=1e-9)
    # The lowest spring just touches: its point stands its natural length over the ground.
    from anglesim.model.description import load_model
    from anglesim.recording.trial import natural_lengths

    natural = natural_lengths(load_model())
    heights = mound.metadata["ground"]["contact_points_height_at_contact_m"]
    assert min(h - natural[name] for name, h in heights.items()) == pytest.approx(0.0, abs=1e-9)
    assert mound.metadata["ground"]["landmarks_start_force_bw"] == pytest.approx(0.0, abs=1e-9)
    given = prepare_trial(_shifted(reference, -0.1, plates=False), options=replace(options, ground_height=-0.1))
    assert given.metadata["ground"] == {**given.metadata["ground"], "height_m": -0.1, "from": "given"}
    at_zero = prepare_trial(_shifted(reference, 0.0, plates=False), options=replace(options, ground_height=0.0))
    np.testing.assert_allclose(given.com_position_m, at_zero.com_position_m, atol=1e-9)


def test_a_first_sample_compressed_beyond_the_recorded_force_is_reported(reference):
    # The markers 0.1 m below the plate's surface: the foot lands inside the ground.
    with pytest.warns(GroundWarning, match=r"series 'ground' at frame \d+: starts compressed \(heel \d+\.\d mm, "
                                           r"toe \d+\.\d mm below the ground: the plates' surface .*\) at the first "
                                           r"sample, against 0\.\d\d BW recorded: .*more than 0\.5 BW"):
        trial = prepare_trial(_shifted(reference, -0.1))
    # 0.1 m less the lowest contact point's height at contact (the heel landmark, ~5 cm)
    assert trial.metadata["ground"]["first_sample_penetration_m"] > 0.04
    with warnings.catch_warnings():
        warnings.simplefilter("error", GroundWarning)
        assert "warning" not in prepare_trial(reference).metadata["ground"]


# ---------------------------------------------------------------- a body from mass and height


def test_a_body_from_mass_and_height_has_that_mass_and_stature(tmp_path):
    from anglesim.reference.athlete import read_measurements, stature_m

    body = body_for(mass_kg=110.0, height_m=1.88, folder=tmp_path)
    assert body.approximate and body.note.startswith("approximation:")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        human = load_human(body.measurement_file)
    assert human.mass == pytest.approx(110.0, rel=1e-5)  # written to six decimals
    meas, conversion, _ = read_measurements(body.measurement_file)
    assert stature_m(meas, conversion) == pytest.approx(1.88, rel=1e-5)
    assert APPROXIMATION in body.measurement_file.read_text()
    text, r, s = scaled_measurements(85.0, 1.94)
    assert r == 1.0 and s == 1.0


def test_a_scaled_body_is_named_an_approximation_in_the_trial_and_the_model():
    trial = prepare_trial(trial_path("reference:1"), options=RecordingOptions(mass_kg=110.0, height_m=1.88),
                          mass_tolerance=1.0)
    assert trial.athlete_mass_kg == pytest.approx(110.0, rel=1e-5)
    assert trial.metadata["body"]["approximate"] is True
    assert trial.metadata["body"]["note"].startswith("approximation:")
    from anglesim.recording.athlete import model_for

    model = model_for(mass_kg=110.0, height_m=1.88)
    assert "approximation:" in model.metadata["segment_parameters"]


def test_a_body_needs_both_mass_and_height_and_plausible_values():
    with pytest.raises(RecordingError, match="mass_kg and height_m.*only the mass is given"):
        body_for(mass_kg=80.0)
    with pytest.raises(RecordingError, match=r"series 'height_m' is 1880 m"):
        body_for(mass_kg=80.0, height_m=1880.0)


# ---------------------------------------------------------------- real recordings of other labs


def test_a_real_c3d_event_group_named_by_a_mapping_agrees_with_the_plate(qualisys):
    # Qualisys walking: the lab's own labels LHS/RTO, named as a mapping's [events] would.
    from anglesim.recording.events import front_foot_contact, named_events

    events = named_events({k: list(v) for k, v in qualisys.events.items()},
                          {"front_foot_contact": "LHS", "ball_release": "RTO"})
    assert events["front_foot_contact"] == pytest.approx(0.070, abs=1e-3)
    assert events["ball_release"] == pytest.approx(0.165, abs=1e-3)  # the first toe-off after the strike
    # The lab's heel strike and the 25 N rule on plate 0 agree within two frames (200 Hz).
    assert abs(front_foot_contact(qualisys.plates[0]) - events["front_foot_contact"]) < 2.0 / qualisys.points.rate_hz


def test_a_real_trc_and_mot_are_read_together(gait_folder):
    recording = read_recording(gait_folder / "subject01_walk1.trc",
                               RecordingOptions(forces=str(gait_folder / "subject01_walk1_grf.mot")))
    assert recording.vertical_axis == 1 and recording.vertical_axis_source == "file convention"  # OpenSim: Y up
    assert len(recording.plates) == 2 and recording.plates[0].rate_hz == 600.0 and recording.points.rate_hz == 60.0
    peaks = [float(np.max(p.vertical_N)) for p in recording.plates]
    assert all(600.0 < peak < 1200.0 for peak in peaks)  # about a body weight and a quarter while walking
    # Declared otherwise, the plates' forces point down along it: refused, naming the file.
    with pytest.raises(RecordingError, match=r"subject01_walk1_grf.mot: series 'plate 0 vertical force' is negative"):
        read_recording(gait_folder / "subject01_walk1.trc",
                       RecordingOptions(forces=str(gait_folder / "subject01_walk1_grf.mot"), vertical_axis="z"))


TENNIS_MAPPING = """
vertical_axis = "z"
optional = ["ball"]

[joint_centres]
left_toe = "LTOE"
left_mtp = { midpoint = ["LTOE", "LTOE", "LHEE"] }
left_ankle = "LANK"
left_knee = "LKNE"
left_hip = { midpoint = ["LASI", "LPSI"] }
left_shoulder = "LSHO"
left_elbow = "LELB"
left_wrist = { midpoint = ["LWRA", "LWRB"] }
left_hand = "LFIN"
right_toe = "RTOE"
right_mtp = { midpoint = ["RTOE", "RTOE", "RHEE"] }
right_ankle = "RANK"
right_knee = "RKNE"
right_hip = { midpoint = ["RASI", "RPSI"] }
right_shoulder = "RSHO"
right_elbow = "RELB"
right_wrist = { midpoint = ["RWRA", "RWRB"] }
right_hand = "RFIN"
head_top = { midpoint = ["LFHD", "RFHD", "LBHD", "RBHD"], offset_m = [0, 0, 0.08] }

[markers]
ball = "BALL"
"""


def test_a_real_serve_with_markers_only_is_inspected_on_what_it_has(tennis_path, tmp_path):
    # OptiTrack markers at 50 Hz, no plate, no ball, no events: the lab's events file and a
    # radar ball speed; skin markers as joint centres.
    from anglesim.recording.inspect import inspect_file

    mapping = tmp_path / "tennis.toml"
    mapping.write_text(TENNIS_MAPPING)
    events = write_events(tmp_path / "events.csv", {"front_foot_contact": 6.8, "ball_release": 7.62})
    options = RecordingOptions(mapping=str(mapping), events=str(events), ball_speed=50.0)
    # An acromion marker is no shoulder centre: overhead, its distance to the elbow marker
    # changes by 13 %, beyond the default tolerance, and the message says where.
    summary, trial = inspect_file(tennis_path, options=options)
    assert trial is None
    assert "series 'left_upper_arm length (left_shoulder to left_elbow)' is not constant" in summary["problems"][0]
    # Over the scored phase (contact to release) the right forearm's markers move by 21 %
    # against the phase's median at the release frame (the racket arm at full speed).
    summary, trial = inspect_file(tennis_path, options=replace(options, segment_length_tolerance=0.25))
    assert trial is not None, summary["problems"]
    assert summary["score_components_omitted"] == ["F1"]
    assert summary["ground"]["from"].startswith("the front foot at its natural lengths at contact")
    assert summary["ball_release_speed_m_per_s"] == pytest.approx(50.0)
    # The server moves along the lab's -y: the plane says so, against each lab axis.
    angles = summary["plane"]["forward_angle_to_lab_axes_deg"]
    assert angles["y"] > 150.0 and angles["z"] == pytest.approx(90.0)
