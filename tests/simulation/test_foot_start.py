"""The front foot starts where the recording says: contact points at the recording's foot
landmarks, natural lengths as landmark heights (Table 2 in centimetres), and a start the
recorded force explains (issue 9, item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from anglesim.model.parameters import paper_parameters
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.search.space import load_bounds
from anglesim.simulation.simulate import START_FORCE_TOLERANCE_BW, Simulator

VARIANTS = ("PM", "HM", "TM")


@pytest.fixture(scope="module")
def study_model(bowler, reference_recordings):
    """The model a study of the bundled trials runs: its seat and landmarks from them."""
    return model_with_landmarks(bowler, reference_recordings)


def test_the_first_sample_with_table_2_values_against_the_recorded(study_model, reference_recordings):
    """With the contact points at the recording's landmarks and Table 2's values, the first
    sample's vertical force is within 0.5 BW of the recorded (the issue's tolerance) for PM,
    whose heel spring (5.1 cm) is the heel landmark's height at contact. HM's and TM's
    (6.1 and 5.9 cm) are longer than the model's heel is high at contact (4.4-4.9 cm: the
    foot lands toe-up, which lowers a landmark above the heel's contact point, and the
    model's leg, with its Yeadon lengths, puts the foot 5-7 mm below the recorded one):
    they start 0.5-1.3 BW above the recording, and the simulation says so, every time it
    is more than 0.5 BW and only then."""
    if not all(t.metadata["landmarks_m"].get("left_rearfoot.heel") for t in reference_recordings):
        pytest.skip("the bundled recordings carry no heel landmark (LHEE): the heel is the model's own rule")
    bw = study_model.athlete_mass_kg * study_model.gravity_m_per_s2
    for trial in reference_recordings:
        for variant in VARIANTS:
            result = Simulator.for_trial(study_model, variant, trial).run(paper_parameters(variant))
            assert result.success, (trial.name, variant, result.message)
            simulated, recorded = result.grf_N[0, 1] / bw, trial.grf_N[0, 1] / bw
            print(f"{trial.name} {variant}: first sample {simulated:.2f} BW, recorded {recorded:.2f} BW")
            if variant == "PM":
                assert abs(simulated - recorded) <= 0.5, (trial.name, variant, simulated, recorded)
            said = any("starts compressed" in n for n in result.notes)
            assert said == (simulated - recorded > START_FORCE_TOLERANCE_BW), (trial.name, variant, result.notes)


def test_a_start_deeper_than_the_recorded_force_explains_is_reported(study_model, reference_recordings):
    trial = reference_recordings[0]
    shared = paper_parameters("TM")
    shared["heel.natural_length"] += 0.04  # 4 cm more spring than the landmark's height: deep in the ground
    result = Simulator.for_trial(study_model, "TM", trial).run(shared)
    bw = study_model.athlete_mass_kg * study_model.gravity_m_per_s2
    assert (result.grf_N[0, 1] - trial.grf_N[0, 1]) / bw > START_FORCE_TOLERANCE_BW
    assert len(result.notes) == 1 and "starts compressed (" in result.notes[0] and "heel" in result.notes[0]
    assert result.notes[0] in result.message and result.success


def test_contact_points_are_the_recordings_landmarks_where_it_has_them(study_model, reference_recordings):
    for key in ("left_rearfoot.heel", "left_rearfoot.mtp_landmark", "left_forefoot.toe_landmark"):
        measured = [t.metadata["landmarks_m"][key] for t in reference_recordings
                    if t.metadata["landmarks_m"].get(key) is not None]
        segment, point = key.split(".")
        if measured:
            assert study_model.segments[segment].points[point] == pytest.approx(tuple(np.median(measured, axis=0)))
    points = {c.name: c.point for c in study_model.contact_points}
    assert points == {"toe": "toe_landmark", "mtp": "mtp_landmark", "heel": "heel"}


def test_the_natural_length_bounds_hold_the_papers_values_in_landmark_heights():
    bounds = load_bounds()["kind"]["natural_length"]
    table2 = [paper_parameters(v)[f"{p}.natural_length"] for v in VARIANTS for p in ("toe", "mtp", "heel")]
    assert bounds["lower"] <= min(table2) and max(table2) <= bounds["upper"]
    # heights of foot landmarks over the floor: centimetres, not millimetres or decimetres
    assert 0.005 <= bounds["lower"] and bounds["upper"] <= 0.12
