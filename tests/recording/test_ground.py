"""The recording's GroundWarning and the simulation's start note speak of one cause on one
basis: a first sample compressed beyond what the recorded force explains."""

from __future__ import annotations

import re
import warnings
from dataclasses import replace

import numpy as np
import pytest

from anglesim.model.trial import START_FORCE_TOLERANCE_BW
from anglesim.recording.athlete import select_model
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.recording.series import PointSeries
from anglesim.recording.trial import GroundWarning, prepare_trial
from anglesim.simulation.run import simulate

from .lab_files import reference_recording


def _lowered(recording, dz: float, force_scale: float = 1.0):
    """The recording with its markers ``dz`` (m) up and its plate's force scaled."""
    points = {k: np.asarray(recording.points[k]) + np.array([0.0, 0.0, dz]) for k in recording.points.names}
    plates = tuple(replace(p, force_N=p.force_N * force_scale, moment_Nm=p.moment_Nm * force_scale)
                   for p in recording.plates)
    return replace(recording, points=PointSeries(recording.points.time_s, points, recording.points.rate_hz,
                                                 source=recording.points.source, vertical_axis=2), plates=plates)


def _prepared(recording):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        trial = prepare_trial(recording)
    return trial, [str(w.message) for w in caught if issubclass(w.category, GroundWarning)]


def test_markers_below_the_ground_warn_in_the_simulations_words_and_the_simulation_agrees():
    trial, said = _prepared(_lowered(reference_recording(1), -0.1))
    assert len(said) == 1
    found = re.search(r"starts compressed \(([^:]*) below the ground: .*\) at the first sample, against "
                      r"([\d.]+) BW recorded", said[0])
    assert found, said[0]
    below = {part.split()[0] for part in found[1].split(", ")}
    assert below == {n for n, h in trial.metadata["ground"]["contact_points_height_at_contact_m"].items() if h < 0}
    model = model_with_landmarks(select_model(None, None, []), [trial])
    run = simulate(model, trial, "TM", parameters="paper")
    note = next(n for n in run.result.notes if n.startswith("starts compressed ("))
    compressed = {part.split()[0] for part in note[len("starts compressed ("):note.index(")")].split(", ")}
    assert below <= compressed  # every point the recording names, the simulation finds compressed
    assert f"against {found[2]} BW recorded" in note  # the same recorded force, in the same unit


def test_a_loaded_first_sample_does_not_excuse_markers_below_the_ground():
    # The same lowered markers with the plate's force 2.2 times (0.8 BW at the first sample,
    # 14.3 BW at its peak, under the 15 BW a recording may have): a landmark cannot be below
    # the ground whatever the force, so it is still said.
    trial, said = _prepared(_lowered(reference_recording(1), -0.1, force_scale=2.2))
    weight = trial.athlete_mass_kg * select_model(None, None, []).gravity_m_per_s2
    assert trial.grf_N[0, 1] / weight > START_FORCE_TOLERANCE_BW
    assert len(said) == 1 and "BW recorded" in said[0]


@pytest.mark.parametrize("dz", [0.0, -0.02])
def test_markers_above_the_ground_do_not_warn(dz):
    trial, said = _prepared(_lowered(reference_recording(1), dz))
    assert said == [] and "warning" not in trial.metadata["ground"]
