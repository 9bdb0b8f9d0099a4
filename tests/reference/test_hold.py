"""The family member's correction search (issue 18 item 5): what it scores and where it searches."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="install anglesim[reference] to rebuild the reference bowler")

DATA = Path(str(resources.files("anglesim.data") / "reference"))


def test_the_search_keeps_to_the_tuners_ranges() -> None:
    """The searched design values and servo settings range as the mean technique's search
    (``tune.DESIGN``, ``tune.SERVO``), and a candidate is simulated as far past release."""
    from anglesim.reference import hold, tune

    for name, (step, lo, hi) in hold.SEARCHED.items():
        assert (lo, hi) == tune.DESIGN[name] and step > 0.0, name
    for name, (step, lo, hi) in hold.SEARCHED_SERVO.items():
        assert (lo, hi) == tune.SERVO[name] and step > 0.0, name
    assert hold.QUICK_LOOK_S == tune.QUICK_LOOK_S


def test_the_score_is_zero_only_for_the_delivery_itself_with_the_foot_loaded() -> None:
    """A delivery held against itself has ratios of exactly 1 and differences of exactly 0,
    so it scores only the loaded foot's shortfall below the aim, in 0.1 BW squared; each
    figure moved by one half of its tolerance adds exactly 1."""
    from anglesim.reference.build import HEEL_AIM_M
    from anglesim.reference.family import held_figures
    from anglesim.reference.hold import HOLD_TOLERANCES, LOADED_AIM_BW, hold_score
    from anglesim.reference.metrics import loaded_minimum_bw
    from anglesim.reference.recording import PLATE_CENTRE_M
    from anglesim.reference.simulate import simulate_trial
    from anglesim.reference.technique import sample_trials

    man = json.loads((DATA / "manifest.json").read_text())
    p = sample_trials(man["trials"][0]["delivery"], man["seed"])[-1]
    r = simulate_trial(p, PLATE_CENTRE_M[:2] + HEEL_AIM_M + np.array([p.plate_target_dx, p.plate_target_dy]),
                       stop_after_release=0.012)
    held, misses = held_figures(r, r, 1.0)
    assert misses == []
    assert hold_score(held, LOADED_AIM_BW) == 0.0
    assert hold_score(held, LOADED_AIM_BW - 0.2) == pytest.approx(4.0)
    # the truth's own least force from 10 ms to release, as the screen measures it
    assert loaded_minimum_bw(r) == pytest.approx(man["trials"][0]["metrics"]["fz_min_loaded_bw"], abs=1e-9)
    for name, (lo, hi) in HOLD_TOLERANCES.items():
        moved = dict(held)
        moved[name] += 0.5 * (hi - lo) if lo < 0.0 or name.endswith("ratio") else hi
        assert hold_score(moved, LOADED_AIM_BW) == pytest.approx(1.0), name
