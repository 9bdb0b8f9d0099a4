"""The technique layer's arithmetic: the match score's combination, the optimisation's
constraints and their binding, the activation space and its onset perturbations.

Each expected value is worked by hand from the definitions in the module docstrings
(anglesim.score.technique, anglesim.search.activations)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.parameters import ParameterError
from anglesim.score.score import PENALTY_BASE, TrialScore
from anglesim.score.technique import (Constraints, DeliveryMeasures, constraint_checks, delivery_measures, match_score,
                                      worst_over)
from anglesim.search.activations import (ScheduleBounds, activation_entries, activations_from_values, changes,
                                         generator_names, perturbations)


def _measures(speed=30.0, direction_deg=0.0, fy=5000.0, brake=3000.0, knee=(-1.0, -0.2), penalties=None):
    return DeliveryMeasures(speed, math.radians(direction_deg), fy, brake, {"knee": knee}, penalties or {})


def test_match_score_is_the_rms_of_every_component_and_joint():
    base = TrialScore("t", 3.0, 4.0, 0.0, 0.0, math.sqrt(25 / 4), {})
    t = np.linspace(0, 0.1, 11)
    sim = {"knee": np.full(11, math.radians(2.0)), "elbow": np.zeros(11)}
    rec = {"knee": np.zeros(11), "elbow": np.zeros(11)}
    s = match_score(base, sim, rec, n=11)
    assert s.joint_rms_deg["knee"] == pytest.approx(2.0)
    assert s.joint_rms_deg["elbow"] == 0.0
    # (9 + 16 + 0 + 0 + 4 + 0) / 6
    assert s.F == pytest.approx(math.sqrt(29 / 6))
    assert s.score == s.F
    assert t.size == 11


def test_match_score_leaves_out_what_the_recording_lacks_and_adds_penalties():
    base = TrialScore("t", math.nan, 4.0, 2.0, 0.0, math.sqrt(20 / 3), {"bounce": PENALTY_BASE}, omitted=("F1",))
    s = match_score(base, {"knee": np.full(3, math.radians(1.0))}, {"knee": np.zeros(3)}, n=3)
    assert s.F == pytest.approx(math.sqrt((16 + 4 + 0 + 1) / 4))
    assert s.score == pytest.approx(s.F + PENALTY_BASE)


def test_constraints_penalise_overshoot_and_bind_at_the_edge():
    matched = _measures()
    limits = {"knee": (-2.0, 0.0)}
    # 5 % more vertical force, 1 % less braking, 2.5 deg off in direction, knee inside its range
    m = _measures(fy=5250.0, brake=2970.0, direction_deg=2.5)
    checks = {c.name: c for c in constraint_checks(m, matched, Constraints(), limits)}
    assert checks["peak_vertical_force"].penalty == pytest.approx(PENALTY_BASE + 5.0)
    assert checks["peak_braking_force"].penalty == 0.0 and checks["peak_braking_force"].binding  # 1 % of slack
    assert checks["release_direction"].penalty == pytest.approx(PENALTY_BASE + 0.5)
    assert checks["knee_highest_angle"].slack == pytest.approx(math.degrees(0.2))
    assert not checks["knee_highest_angle"].binding and checks["knee_lowest_angle"].penalty == 0.0
    relaxed = Constraints(vertical_force_ratio=1.1, release_direction_deg=None)
    names = {c.name: c for c in constraint_checks(m, matched, relaxed, limits)}
    assert "release_direction" not in names and names["peak_vertical_force"].penalty == 0.0


def test_the_objective_is_the_worst_speed_and_the_worst_penalised_perturbation():
    matched = _measures()
    ok = _measures(speed=31.0)
    slow = _measures(speed=30.5)
    heavy = _measures(speed=32.0, fy=5100.0)
    s = worst_over("t", [ok, slow, heavy], matched, Constraints(), {})
    assert s.worst_speed_m_per_s == 30.5
    assert s.penalty == pytest.approx(PENALTY_BASE + 2.0)
    assert s.score == pytest.approx(-30.5 + PENALTY_BASE + 2.0)
    assert [c.name for c in s.binding()] == ["peak_braking_force", "peak_vertical_force"]  # the matched forces are the limits


def test_each_perturbed_delivery_is_held_to_the_matched_one_under_the_same_perturbation():
    # a perturbed match lands harder than the match itself: against the unperturbed
    # limits the match would be infeasible; against its own perturbed deliveries it is not
    matched, heavy = _measures(), _measures(speed=32.0, fy=5100.0)
    assert worst_over("t", [matched, heavy], matched, Constraints(), {}).penalty > 0
    assert worst_over("t", [matched, heavy], [matched, heavy], Constraints(), {}).penalty == 0.0
    with pytest.raises(ValueError, match="against 1 matched"):
        worst_over("t", [matched, heavy], [matched], Constraints(), {})


def test_delivery_measures_read_up_to_release():
    t = np.linspace(0.0, 0.1, 11)
    grf = np.stack([-np.linspace(0, 1000, 11), np.linspace(0, 2000, 11)], axis=1)
    m = delivery_measures(t, grf, 0.05, np.array([30.0, 3.0]), {"knee": np.linspace(-1, 0, 11)}, {})
    assert m.peak_vertical_N == pytest.approx(1000.0) and m.peak_braking_N == pytest.approx(500.0)
    assert m.ball_speed_m_per_s == pytest.approx(math.hypot(30, 3))
    assert m.joint_range_rad["knee"] == pytest.approx((-1.0, -0.5))


def test_activation_space_round_trips_and_keeps_ramps_in_order():
    gens = generator_names(["knee", "elbow"])
    b = ScheduleBounds(ramps=2, fixed={"elbow.flexor.1.level": 0.0})
    entries = activation_entries(gens, b)
    named = {e.name: e.start for e in entries}
    assert named["elbow.flexor.1.level"] == 0.0
    acts = activations_from_values(gens, 2, named)
    for h in acts.values():
        assert h.ramps[1].onset_s >= h.ramps[0].onset_s + h.ramps[0].duration_s
    again = {e.name: e.start for e in activation_entries(gens, ScheduleBounds(ramps=2), start=acts)}
    assert again == pytest.approx({**named})
    with pytest.raises(ParameterError, match="name no parameter"):
        activation_entries(gens, ScheduleBounds(fixed={"hip.extensor.1.level": 1.0}))


def test_perturbations_shift_onsets_by_the_stated_amount():
    gens = generator_names(["hip", "knee", "elbow"])
    acts = activations_from_values(gens, 1, {e.name: e.start for e in activation_entries(gens, ScheduleBounds(ramps=1))})
    ps = {p.name: p.apply(acts) for p in perturbations(["hip", "knee", "elbow"], 0.005)}
    assert ps["none"] == acts
    for g in gens:
        assert ps["all_later"][g].ramps[0].onset_s - acts[g].ramps[0].onset_s == pytest.approx(0.005)
    # the proximal half (hip, knee) later, the distal (elbow) earlier
    assert ps["proximal_later"]["knee.flexor"].ramps[0].onset_s - acts["knee.flexor"].ramps[0].onset_s == pytest.approx(0.005)
    assert ps["proximal_later"]["elbow.extensor"].ramps[0].onset_s - acts["elbow.extensor"].ramps[0].onset_s == pytest.approx(-0.005)
    rows = changes(acts, ps["all_earlier"])
    first = [r for r in rows if r["quantity"] == "first_onset_ms"]
    assert all(r["change"] == pytest.approx(-5.0) for r in first) and len(first) == 6
    with pytest.raises(ParameterError, match="unknown onset perturbation"):
        perturbations(["hip"], 0.005, ["sideways"])


def test_joint_ranges_are_set_on_the_model_and_constrain_the_optimisation():
    from anglesim.model.description import load_model
    from anglesim.search.torque_runs import joint_limits_rad, torque_model, with_ranges
    model = with_ranges(torque_model(load_model(), ("left_knee", "right_elbow")), {"right_elbow": (-10.0, 10.0)})
    lo, hi = joint_limits_rad(model)["right_elbow"]
    assert (math.degrees(lo), math.degrees(hi)) == pytest.approx((-10.0, 10.0))
    with pytest.raises(ParameterError, match="no such joint"):
        with_ranges(model, {"right_wrist_x": (-1.0, 1.0)})
    with pytest.raises(ParameterError, match="lower < upper"):
        with_ranges(model, {"right_elbow": (5.0, -5.0)})
