"""The two-segment trunk on the bundled reference recordings, with their spine landmark
(issue 19): its landmark mass centre keeps to the plate's impulse."""

from __future__ import annotations

import numpy as np

from anglesim.model.description import load_model
from anglesim.recording.trunk import TWO_SEGMENT_TRUNK


def _plate_gaps(paths, model) -> dict[str, float]:
    import warnings

    from anglesim.recording.newton import impulse_residual
    from anglesim.recording.trial import prepare_trial

    gaps = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for path in paths:
            trial = prepare_trial(path, model=model)
            residual = impulse_residual(trial.times_s, trial.com_velocity_m_per_s, trial.grf_N,
                                        model.athlete_mass_kg, model.gravity_m_per_s2)
            to_release = trial.times_s <= trial.ball_release_time_s + 0.5 * trial.frame_interval_s
            gaps[trial.name] = float(np.linalg.norm(residual[to_release], axis=1).max())
    return gaps


def test_the_landmark_mass_centre_keeps_to_the_plate_on_the_bundled_trials():
    """With the spine landmark, the two-segment model's landmark mass centre stays within
    0.3 m/s of the plate's impulse (the recording's own residual, anglesim.recording.newton)
    at every frame from contact to release on every bundled reference trial (issue 19); the
    one-piece trunk's strays further."""
    from anglesim.recording.trial import reference_trials

    paths = reference_trials()
    assert paths
    split = _plate_gaps(paths, load_model(TWO_SEGMENT_TRUNK))
    one_piece = _plate_gaps(paths, load_model())
    assert max(split.values()) < 0.3, split
    assert max(one_piece.values()) > max(split.values()), (one_piece, split)
