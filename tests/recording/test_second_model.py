"""A second model needs a TOML and a mapping, not code: the bundled ``pitcher`` description.

The engine simulates the pitcher (its own segments: one foot segment a side, no wrist, no
shoulder girdle) under a formula drive; its joint centres, placed in 3D in a lab whose
throwing direction is 30 deg from the lab's x axis, with the left side 0.12 m to the left
of the plane and the right side 0.12 m to the right, are written as a lab would export
them (TRC under the lab's labels, a MOT of the ground reaction, an events file under the
lab's event labels). Read back through the pitcher's ``[landmarks]`` and the example
mapping, the recording gives the engine's drive, trunk orientation, plane and force.
"""

from __future__ import annotations

import math
from dataclasses import replace
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from anglesim.model.description import load_model
from anglesim.model.drive import FunctionDrive
from anglesim.model.parameters import paper_parameters
from anglesim.model.trial import TrialValues
from anglesim.recording.mapping import load_mapping
from anglesim.recording.plane import Layout
from anglesim.recording.read import RecordingOptions
from anglesim.recording.series import ForceSeries
from anglesim.recording.trial import prepare_trial
from anglesim.simulation.mechanics import stick_figure
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.synthetic import synthetic_initial_conditions, transition

from .lab_files import write_events, write_mot, write_trc

RATE_HZ = 500.0
HEADING = math.radians(30.0)
HALF_WIDTH_M = 0.12
PHASE_S = 0.15
RELEASE_S = 0.11


def _drive() -> FunctionDrive:
    deg = math.radians
    return FunctionDrive({
        "angle:left_hip": transition(deg(-150), deg(-120), 0.0, PHASE_S),
        "angle:right_hip": transition(deg(-230), deg(-150), 0.0, PHASE_S),
        "angle:left_knee": transition(deg(-8), deg(-3), 0.0, PHASE_S),
        "angle:right_knee": transition(deg(-60), deg(-90), 0.0, PHASE_S),
        "angle:left_ankle": transition(deg(75), deg(55), 0.0, PHASE_S),
        "angle:right_ankle": transition(deg(95), deg(80), 0.0, PHASE_S),
        "angle:left_shoulder": transition(deg(20), deg(-120), 0.0, PHASE_S),
        "angle:right_shoulder": transition(deg(160), deg(10), -0.01, RELEASE_S + 0.02),
        "angle:left_elbow": transition(deg(10), deg(60), 0.0, PHASE_S),
        "angle:right_elbow": transition(deg(60), deg(10), 0.0, RELEASE_S),
        "length:pelvis": transition(0.16, 0.08, 0.0, PHASE_S),
        "orientation:pelvis": transition(deg(-95), deg(-80), 0.0, PHASE_S),
    }, -0.01, PHASE_S + 0.01)


@pytest.fixture(scope="module")
def engine_recording(tmp_path_factory):
    """The pitcher simulated by the engine and written as a lab's files."""
    folder = tmp_path_factory.mktemp("pitcher")
    model = load_model("pitcher")
    drive = _drive()
    shared = paper_parameters("TM")
    natural = {c.name: shared[f"{c.name}.natural_length"] for c in model.contact_points}
    initial = synthetic_initial_conditions(model, "TM", drive, natural)
    sim = Simulator(model, "TM", drive, 0.0, PHASE_S, initial, 1.0 / RATE_HZ,
                    defaults=TrialValues.starting_from(initial, RELEASE_S))
    result = sim.run(shared)
    assert result.success

    forward = np.array([math.cos(HEADING), math.sin(HEADING), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    lateral = np.cross(forward, up)  # to the athlete's right
    origin = np.array([1.5, -0.7, 0.0])

    def lab(planar: np.ndarray, side: float = 0.0) -> np.ndarray:
        return origin + planar[:, :1] * forward + planar[:, 1:2] * up + side * HALF_WIDTH_M * lateral

    layout = Layout.from_model(model)
    ends = stick_figure(sim, result)
    planar: dict[str, np.ndarray] = {}
    for segment, (proximal, distal) in layout.segments.items():
        planar.setdefault(proximal, ends[segment][0])
        planar.setdefault(distal, ends[segment][1])
    planar["left_hip"], planar["right_hip"] = ends["left_thigh"][0], ends["right_thigh"][0]
    planar["ball"] = result.ball_position_m
    landmarks = {name: lab(p, -1.0 if name.startswith("left_") else 1.0 if name.startswith("right_") else 0.0)
                 for name, p in planar.items() if name != "hip_mid"}
    mapping = load_mapping(Path(str(resources.files("anglesim") / "data" / "mappings" / "pitcher-example.toml")))
    labels = {rule.labels[0]: landmarks[name] for name, rule in mapping.rules.items()}
    trc = write_trc(folder / "pitch.trc", result.time_s, labels, rate_hz=RATE_HZ)

    force = result.grf_N[:, :1] * forward + result.grf_N[:, 1:2] * up
    toe = landmarks["left_toe"].copy()
    toe[:, 2] = 0.0
    plate = ForceSeries(result.time_s, force, np.cross(toe, force), toe, RATE_HZ)
    mot = write_mot(folder / "pitch_grf.mot", [plate])
    touch = float(np.nanmin(list(result.touch_down_time_s.values())))
    events = write_events(folder / "events.csv", {"Foot Plant": touch, "Release": result.ball_release_time_s})
    return model, sim, result, trc, mot, events, mapping.source


def test_a_second_model_reads_its_recording_from_its_toml_and_mapping(engine_recording):
    model, sim, result, trc, mot, events, mapping = engine_recording
    options = RecordingOptions(model="pitcher", mapping=str(mapping), forces=str(mot), events=str(events),
                               vertical_axis="z")
    trial = prepare_trial(trc, options=options)
    assert trial.metadata["model"] == "pitcher"
    assert trial.metadata["events_from"]["front_foot_contact"] == "events file events.csv"
    # The plane: 30 deg from the lab's x axis, found from the mass centre's path.
    assert trial.metadata["plane"]["forward_angle_to_lab_axes_deg"]["x"] == pytest.approx(30.0, abs=0.05)
    assert trial.metadata["ground"]["height_m"] == pytest.approx(0.0, abs=1e-9)

    # The drive: the engine's channels, to within the smoothing splines' own error.
    t = trial.times_s
    recorded = trial.drive.evaluate(t)
    truth = sim.drive.evaluate(t)
    assert set(recorded) == set(model.drive_channels("TM"))
    for channel, (value, _, _) in recorded.items():
        difference = value - truth[channel][0]
        if not channel.startswith("length:"):  # an angle is the same modulo a whole turn
            difference = np.angle(np.exp(1j * difference))
        error = np.max(np.abs(difference))
        if channel.startswith("length:"):
            assert error < 2e-3, channel  # m
        else:
            assert math.degrees(error) < 0.3, channel
    frames = np.searchsorted(result.time_s, t - 1e-9)
    trunk = np.angle(np.exp(1j * (trial.trunk_orientation_rad - result.trunk_orientation_rad[frames])))
    assert math.degrees(np.max(np.abs(trunk))) < 0.05
    np.testing.assert_allclose(trial.grf_N, result.grf_N[frames], atol=1e-6)
    # Its stick figure is drawn from the pitcher's own segments.
    from anglesim.recording.inspect import plot_trial

    png = plot_trial(trial, trc.with_name("pitch.png"))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert trial.metadata["landmark_layout"]["segments"]["left_foot"] == ["left_ankle", "left_toe"]
    # The ball's release velocity over the ten frames after release: the engine's ball. In
    # free flight that mean is the velocity at the frames' middle: the horizontal the same,
    # the vertical lower by g times that interval (five frames: 0.098 m/s), the speed 4.5e-4 lower.
    recorded_v, simulated_v = trial.ball_release_velocity_m_per_s, result.ball_release_velocity_m_per_s
    assert recorded_v[0] == pytest.approx(simulated_v[0], abs=1e-6)
    assert simulated_v[1] - recorded_v[1] == pytest.approx(model.gravity_m_per_s2 * 5 / RATE_HZ, rel=0.01)
    assert np.linalg.norm(recorded_v) == pytest.approx(np.linalg.norm(simulated_v), rel=1e-3)


def _renamed_pitcher(folder: Path) -> Path:
    """The pitcher with its leg segments named as another lab might (femur, tibia)."""
    text = (resources.files("anglesim") / "data" / "models" / "pitcher.toml").read_text(encoding="utf-8")
    renamed = text.replace("_thigh", "_femur").replace("_shank", "_tibia")
    path = folder / "pitcher_renamed.toml"
    path.write_text(renamed, encoding="utf-8")
    return path


def test_the_stature_check_follows_the_models_own_leg_whatever_its_names(engine_recording, tmp_path):
    from anglesim.recording.errors import RecordingError

    model, sim, result, trc, mot, events, mapping = engine_recording
    options = RecordingOptions(model="pitcher", mapping=str(mapping), forces=str(mot), events=str(events),
                               vertical_axis="z")
    named = prepare_trial(trc, options=options)
    renamed = prepare_trial(trc, options=replace(options, model=str(_renamed_pitcher(tmp_path))))
    assert named.metadata["stature_estimate_m"] is not None
    assert renamed.metadata["stature_estimate_m"] == pytest.approx(named.metadata["stature_estimate_m"], rel=1e-12)
    assert renamed.metadata["stature_check"].startswith("left_femur + left_tibia + trunk") or \
        renamed.metadata["stature_check"].startswith("right_femur + right_tibia + trunk")
    # The same file with its metres declared as centimetres: a body of a few centimetres, refused.
    centimetres = tmp_path / "pitch_cm.trc"
    lines = trc.read_text().splitlines()
    values = lines[2].split("\t")
    values[4] = "cm"
    lines[2] = "\t".join(values)
    centimetres.write_text("\n".join(lines) + "\n")
    with pytest.raises(RecordingError, match=r"pitch_cm.trc: series 'length units' make the body 0\.0\d+ m tall "
                                             r"\((left|right)_femur \+ (left|right)_tibia \+ trunk"):
        prepare_trial(centimetres, options=replace(options, model=str(_renamed_pitcher(tmp_path))))


def test_a_model_whose_leg_cannot_be_followed_says_the_stature_is_not_checked():
    from anglesim.recording.checks import leg_segments, stature_estimate

    layout = Layout.from_model(load_model("pitcher"))
    assert leg_segments(layout) == ("left_thigh", "left_shank")
    footless = Layout(layout.root, layout.segments, layout.joints, layout.massless)  # no contact segment
    estimate, why = stature_estimate({"trunk": 0.8, "left_thigh": 0.45, "left_shank": 0.43}, footless)
    assert estimate is None and why.startswith("not made: the model's joints lead from no contact segment")
    estimate, why = stature_estimate({"trunk": 0.8}, layout)
    assert estimate is None and why == "not made: no recorded length of left_thigh, left_shank"
