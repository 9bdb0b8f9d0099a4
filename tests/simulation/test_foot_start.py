"""The front foot starts where the recording says: contact points at the recording's foot
landmarks, natural lengths as landmark heights (Table 2 in centimetres), and a start the
recorded force explains (issue 9, item 2)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from anglesim.model.parameters import paper_parameters
from anglesim.model.trial import contact_point_heights
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.search.space import load_bounds
from anglesim.simulation.simulate import START_FORCE_TOLERANCE_BW, Simulator

VARIANTS = ("PM", "HM", "TM")


@pytest.fixture(scope="module")
def study_model(bowler, reference_recordings):
    """The model a study of the bundled trials runs: its seat and landmarks from them."""
    return model_with_landmarks(bowler, reference_recordings)


def test_the_first_sample_with_table_2_values_against_the_recorded(study_model, reference_recordings):
    """With the contact points at the recording's landmarks, the foot started on them and
    Table 2's values, the first sample's vertical force is within 0.5 BW of the recorded
    (the issue's tolerance) in every variant; and the simulation says "starts compressed"
    every time it is more than 0.5 BW above, and only then."""
    if not all(t.metadata["landmarks_m"].get("left_rearfoot.heel") for t in reference_recordings):
        pytest.skip("the bundled recordings carry no heel landmark (LHEE): the heel is the model's own rule")
    bw = study_model.athlete_mass_kg * study_model.gravity_m_per_s2
    for trial in reference_recordings:
        for variant in VARIANTS:
            result = Simulator.for_trial(study_model, variant, trial).run(paper_parameters(variant))
            assert result.success, (trial.name, variant, result.message)
            simulated, recorded = result.grf_N[0, 1] / bw, trial.grf_N[0, 1] / bw
            print(f"{trial.name} {variant}: first sample {simulated:.2f} BW, recorded {recorded:.2f} BW")
            assert abs(simulated - recorded) <= 0.5, (trial.name, variant, simulated, recorded)
            said = any("starts compressed" in n for n in result.notes)
            assert said == (simulated - recorded > START_FORCE_TOLERANCE_BW), (trial.name, variant, result.notes)


def _contact_heights(simulator):
    """The model's contact-point heights (m) at the first instant, from its initial state."""
    y0 = simulator.initial_state()
    c, s = np.cos(y0[2]), np.sin(y0[2])
    return {p.name: y0[1] + s * rho[0] + c * rho[1]
            for p in simulator.model.contact_points
            for rho in [simulator.output_shape.points[f"contact:{p.name}"][0][0]]}


def test_the_foot_starts_on_its_recorded_landmarks_and_the_mass_centre_start_is_kept(study_model,
                                                                                     reference_recordings):
    """``front_foot`` placement puts the model's contact points on their recorded heights
    (least squares: the mean miss is zero, each within 5 mm: the model's foot is rigid, its
    points are the trials' median landmarks); ``mass_centre`` puts the athlete's mass centre
    at its recorded height, and its foot then starts 0.5-2.5 cm low (the model's limbs keep
    their Yeadon lengths, the recording's are projections: 1-2.5 cm on the set before
    issue 18, from 9.8 mm on its set, whose front leg lands less across the line)."""
    for trial in reference_recordings:
        # the study model's own contact points on the trial's landmarks at contact (its
        # points are its trials' medians, not those the trial was prepared with)
        recorded = contact_point_heights(study_model, trial.metadata["landmark_layout"]["segments"],
                                         trial.projected_points, 0)
        assert recorded.keys() == trial.initial.contact_point_heights_m.keys()
        for variant in VARIANTS:
            on_foot = Simulator.for_trial(study_model, variant, trial)
            misses = {k: v - recorded[k] for k, v in _contact_heights(on_foot).items()}
            assert np.mean(list(misses.values())) == pytest.approx(0.0, abs=1e-9), (trial.name, variant)
            assert max(abs(v) for v in misses.values()) < 0.005, (trial.name, variant, misses)
            by_com = Simulator.for_trial(study_model, variant, trial, placement="mass_centre")
            assert by_com.start_offset_m == 0.0
            com0 = by_com.run(paper_parameters(variant)).com_position_m[0]
            assert com0 == pytest.approx(trial.initial.com_position_m, abs=1e-9)
            assert 0.005 < on_foot.start_offset_m < 0.025, (trial.name, variant, on_foot.start_offset_m)
            lifted = on_foot.run(paper_parameters(variant)).com_position_m[0]
            assert lifted[1] - com0[1] == pytest.approx(on_foot.start_offset_m, abs=1e-12)
            assert lifted[0] == pytest.approx(com0[0], abs=1e-12)


def test_a_start_deeper_than_the_recorded_force_explains_is_reported(study_model, reference_recordings):
    trial = reference_recordings[0]
    shared = paper_parameters("TM")
    shared["heel.natural_length"] += 0.04  # 4 cm more spring than the landmark's height: deep in the ground
    result = Simulator.for_trial(study_model, "TM", trial).run(shared)
    bw = study_model.athlete_mass_kg * study_model.gravity_m_per_s2
    assert (result.grf_N[0, 1] - trial.grf_N[0, 1]) / bw > START_FORCE_TOLERANCE_BW
    assert len(result.notes) == 1 and "starts compressed (" in result.notes[0] and "heel" in result.notes[0]
    assert "a natural length above the contact point's height" in result.notes[0]
    assert result.notes[0] in result.message and result.success


def test_a_start_below_the_ground_is_blamed_on_the_ground(study_model, reference_recordings):
    """Where the recording's own foot landmarks are below the ground at contact, the note
    names them and the ground, not a natural length (a landmark on a shoe cannot be there)."""
    trial = reference_recordings[0]
    heights = dict(trial.initial.contact_point_heights_m)
    lowered = replace(trial, initial=replace(trial.initial, contact_point_heights_m={k: v - 0.08 for k, v in heights.items()}))
    sim = Simulator(study_model, "TM", trial.drive, trial.t_start, trial.t_end, lowered.initial, trial.frame_interval_s,
                    defaults=trial.values, recorded_start_force_N=float(trial.grf_N[0, 1]))
    result = sim.run(paper_parameters("TM"))
    assert len(result.notes) == 1 and "starts compressed (" in result.notes[0], result.notes
    assert "below the ground at contact: check the ground height" in result.notes[0]
    assert all(name in result.notes[0] for name, h in heights.items() if h - 0.08 < 0.0)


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
