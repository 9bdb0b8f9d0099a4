"""The recorded mass centre against the plate's impulse (``anglesim.recording.newton``)."""

from __future__ import annotations

import numpy as np
import pytest

from anglesim.recording.newton import NEWTON_NOTE_M_PER_S, impulse_report, impulse_residual

G = 9.81


def test_a_ballistic_mass_centre_has_no_residual_and_a_missed_impulse_shows_in_full():
    t = np.linspace(0.0, 0.1, 41)
    v0 = np.array([4.0, -0.5])
    free = v0 + np.outer(t, [0.0, -G])  # no plate force: gravity alone
    np.testing.assert_allclose(impulse_residual(t, free, np.zeros((t.size, 2)), 80.0, G), 0.0, atol=1e-12)
    # a constant 2 BW push the landmarks do not see: the residual is its whole impulse,
    # exact under the trapezoidal rule for a constant force
    push = np.tile([0.0, 2 * 80.0 * G], (t.size, 1))
    r = impulse_residual(t, free, push, 80.0, G)
    np.testing.assert_allclose(r[:, 1], -2 * G * t, atol=1e-12)
    report = impulse_report(t, free, push, 80.0, G, release_time_s=0.05)
    assert report["max_m_per_s"] == pytest.approx(2 * G * 0.1)
    assert report["max_at_s_after_contact"] == pytest.approx(0.1)
    assert report["at_release_m_per_s"] == pytest.approx([0.0, -2 * G * 0.05])
    assert impulse_report(t, free, np.full((t.size, 2), np.nan), 80.0, G, 0.05) is None


@pytest.fixture(scope="module")
def reference_trial():
    import warnings

    from anglesim.recording.trial import prepare_trial, reference_trials

    paths = reference_trials()
    if not paths:
        pytest.skip("no bundled reference recordings")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return prepare_trial(paths[0])


def test_the_bundled_bowlers_landmark_mass_centre_departs_from_the_plate_and_is_noted(reference_trial):
    from anglesim.recording.trial import recording_notes, recording_report

    report = recording_report(reference_trial)["mass_centre_against_plate"]
    # measured: 0.51-0.63 m/s some 50-53 ms after contact on every bundled trial (module docstring)
    assert report["max_m_per_s"] > 0.4 and 0.03 < report["max_at_s_after_contact"] < 0.08
    assert any("plate's impulse" in n for n in recording_notes(reference_trial))
    assert report["note_above_m_per_s"] == NEWTON_NOTE_M_PER_S
