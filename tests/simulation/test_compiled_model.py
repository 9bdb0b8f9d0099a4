"""The compiled model: one layout of the state, one parameter schema, every group's limit."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from anglesim.model.compiled import compile_model
from anglesim.model.description import ModelError, bundled_model_path, model_from_dict
from anglesim.model.parameters import CONTACT_KINDS, WOBBLING_KINDS, paper_parameters
from anglesim.score.score import score_trial
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.trials import load_trial


@pytest.fixture(scope="module")
def raw():
    with bundled_model_path().open("rb") as f:
        return tomllib.load(f)


def test_the_state_layout_covers_the_state_once(bowler):
    at = compile_model(bowler, "TM").state
    pieces = [at.root_position, at.root_orientation, at.root_velocity, at.root_angular_velocity]
    for j in range(len(bowler.wobbling_masses)):
        pieces += [at.wobbling_position(j), at.wobbling_velocity(j)]
    pieces += [at.ball_position, at.ball_velocity]
    covered = np.concatenate([np.atleast_1d(np.arange(at.size)[p]) for p in pieces])
    assert sorted(covered) == list(range(at.size)) and at.size == 6 + 4 * 5 + 4


def test_the_layout_reads_what_the_engine_wrote(bowler):
    """The simulator's state at the start holds the mass centre and velocities it was given."""
    trial = load_trial("synthetic:1", model=bowler)
    sim = Simulator.for_trial(bowler, "TM", trial)
    y0 = sim.initial_state()
    at = sim.compiled.state
    assert y0.size == at.size
    assert y0[at.root_orientation] == trial.initial.trunk_orientation_rad
    assert y0[at.root_angular_velocity] == trial.initial.trunk_angular_velocity_rad_per_s
    result = sim.run(paper_parameters("TM"))
    np.testing.assert_array_equal(result.ball_position_m, result.state[:, at.ball_position])
    np.testing.assert_array_equal(result.trunk_orientation_rad, result.state[:, at.root_orientation])
    wobbling = result.state[:, at.wobbling_velocity(0)]
    assert np.all(np.isfinite(wobbling)) and wobbling.shape == (result.time_s.size, 2)


def test_the_schema_puts_each_named_value_in_its_column(bowler):
    compiled = compile_model(bowler, "TM")
    values = {name: float(k) for k, name in enumerate(compiled.parameters.names)}
    contact, wobbling = compiled.engine_arrays(values)
    for i, c in enumerate(bowler.contact_points):
        for col, kind in enumerate(CONTACT_KINDS):
            assert contact[i, col] == values[f"{c.name}.{kind.name}"]
    for j, w in enumerate(bowler.wobbling_masses):
        for col, kind in enumerate(WOBBLING_KINDS):
            assert wobbling[j, col] == values[f"{w.group}.{kind.name}"]
    assert compiled.parameters.unit("heel.vertical_damping") == "N s/m^2"
    assert compiled.parameters.unit("trial03:ball_release_time") == "s"


def _with_arm_group(raw, limit=None):
    edited = copy.deepcopy(raw)
    arm = dict(edited["wobbling_mass"][0], name="arm_wobbling_mass", group="arm")
    arm["segment"] = next(s["name"] for s in edited["segment"] if "upper_arm" in s["name"])
    arm.pop("attachment_m", None)
    edited["wobbling_mass"].append(arm)
    if limit is not None:
        edited["model"]["penalty_limits"] = {"wobbling_m": {"arm": limit}}
    return edited


def test_a_wobbling_group_without_a_limit_is_refused_not_skipped(raw):
    model = model_from_dict(_with_arm_group(raw), source="arm.toml")
    with pytest.raises(ModelError, match="wobbling group 'arm' has no displacement limit"):
        compile_model(model, "TM")


def test_a_declared_limit_is_scored(raw):
    model = model_from_dict(_with_arm_group(raw, limit=1e-6), source="arm.toml")
    compiled = compile_model(model, "TM")
    assert compiled.penalty_limits.wobbling["arm_wobbling_mass"] == ("arm", 1e-6)
    trial = load_trial("synthetic:1")
    sim = Simulator.for_trial(model, "TM", trial)
    shared = dict(paper_parameters("TM"), **{"arm.wobbling_stiffness": 1e4, "arm.wobbling_damping": 50.0})
    score = score_trial(sim.run(shared), trial, compiled.penalty_limits)
    assert "wobbling_arm" in score.penalties  # a micrometre: any motion of the mass fires it
