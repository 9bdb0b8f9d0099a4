"""Left-handers: the mirrored model is derived, and a mirrored recording scores as the original.

A left-arm bowler landing on the right foot is the right-arm bowler seen in a mirror. The
bundled trial is mirrored here through the lab's x-z plane (y -> -y) with every left and
right label exchanged, and the athlete's measurements with it (yeadon's left and right
limbs exchanged); prepared with ``bowling_arm="left", front_foot="right"`` and simulated
with the derived (mirrored) description, it must give the original's scores.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from anglesim.model.description import load_model
from anglesim.model.handedness import handed, mirrored, swap_sides
from anglesim.model.parameters import paper_parameters
from anglesim.recording.athlete import bundled_measurements_path, model_for
from anglesim.recording.read import RecordingOptions
from anglesim.recording.series import PointSeries
from anglesim.recording.trial import prepare_trial
from anglesim.score.score import score_trial
from anglesim.simulation.simulate import Simulator

from .lab_files import reference_recording

MIRROR = np.array([1.0, -1.0, 1.0])  # the lab's y axis reversed


def _mirror_measurements(path: Path) -> Path:
    """Yeadon's left arm (La), right arm (Lb), left leg (Lj) and right leg (Lk) exchanged."""
    swap = {"La": "Lb", "Lb": "La", "Lj": "Lk", "Lk": "Lj"}
    text = bundled_measurements_path().read_text()
    path.write_text(re.sub(r"^(L[abjk])", lambda m: swap[m.group(1)], text, flags=re.M))
    return path


def _mirror_recording(recording):
    points = {swap_sides(name): np.asarray(values) * MIRROR for name, values in recording.points.points.items()}
    plates = [replace(p, force_N=p.force_N * MIRROR, cop_m=p.cop_m * MIRROR,
                      moment_Nm=-(p.moment_Nm * MIRROR)) for p in recording.plates]  # a moment is a pseudovector
    series = PointSeries(recording.points.time_s, points, recording.points.rate_hz, source=recording.points.source,
                         vertical_axis=2)
    return replace(recording, points=series, plates=plates, raw_points=None)


def test_the_mirrored_description_is_derived_name_by_name():
    bowler = load_model()
    left = handed(bowler, "left")
    assert left.metadata["bowling_arm"] == "left" and left.metadata["front_foot"] == "right"
    assert left.implement.segment == "left_hand"
    assert {c.segment for c in left.contact_points} == {"right_rearfoot", "right_forefoot"}
    assert left.joint_of("right_thigh").at == "pelvis.right"
    assert left.landmarks.segments["left_hand"] == ("left_wrist", "left_hand")
    # Mirrored twice is the original; the numbers are untouched.
    twice = mirrored(left)
    assert list(twice.segments) == list(bowler.segments)
    for name, segment in bowler.segments.items():
        assert twice.segments[name] == segment
        assert left.segments[swap_sides(name)].mass_kg == segment.mass_kg
    # A right-arm bowler landing on the right foot moves the contact points only.
    odd = handed(bowler, "right", "right")
    assert odd.implement.segment == "right_hand" and {c.segment for c in odd.contact_points} == {
        "right_rearfoot", "right_forefoot"}
    # Prose is left alone.
    assert swap_sides("heel = -Lj6d/2 (left)") == "heel = -Lj6d/2 (left)"


def test_a_left_arm_mirror_of_a_bundled_trial_gives_the_same_scores(tmp_path):
    original = reference_recording(1)
    bundled = str(bundled_measurements_path())
    trial = prepare_trial(original, options=RecordingOptions(measurements=bundled))
    model = model_for(bundled)
    measurements = _mirror_measurements(tmp_path / "mirrored_measurements.txt")
    options = RecordingOptions(bowling_arm="left", front_foot="right", measurements=str(measurements))
    mirror_trial = prepare_trial(_mirror_recording(original), options=options)
    mirror_model = model_for(str(measurements), bowling_arm="left", front_foot="right")
    assert mirror_model.implement.segment == "left_hand"
    assert mirror_trial.metadata["bowling_arm"] == "left" and mirror_trial.metadata["front_foot"] == "right"
    assert mirror_trial.t_start == trial.t_start and mirror_trial.ball_release_time_s == trial.ball_release_time_s

    for variant in ("PM", "TM"):
        shared = paper_parameters(variant)
        scores = []
        for m, t in ((model, trial), (mirror_model, mirror_trial)):
            sim = Simulator.for_trial(m, variant, t)
            scores.append(score_trial(sim.run(shared), t, sim.compiled.penalty_limits))
        a, b = scores
        assert a.F < 1000.0  # a completed simulation
        for component in ("F1", "F2", "F3", "F4", "F", "score"):
            assert getattr(b, component) == pytest.approx(getattr(a, component), rel=1e-9, abs=1e-9), component
