"""The torque-driven model from the public API and the command line."""

from __future__ import annotations

import csv
import json
from importlib import resources

import numpy as np
import pytest

import anglesim as an
from anglesim.cli import main
from anglesim.model.activations import ActivationError, ActivationHistory, ActivationLayout, ActivationSet
from anglesim.model.description import ModelError

ACTIVATIONS = str(resources.files("anglesim") / "data" / "activations" / "fast_bowler_front_leg_arm.toml")


def test_simulate_runs_a_torque_driven_model_from_an_activation_file():
    s = an.simulate(an.load_model(), an.load_trial("reference:1"), "TM", activations=ACTIVATIONS)
    r = s.result
    assert s.success and set(r.joint_torque_Nm) == set(an.load_activations(ACTIVATIONS).torque_driven)
    knee = r.generator_share["left_knee.extensor"]
    assert np.all((knee >= 0) & (knee <= 1)) and knee.max() > 0.05
    assert r.activation["left_knee.extensor"][0] == pytest.approx(0.6)
    # the prescribed joints follow their splines; the torque-driven ones leave them
    drive = s.simulator.angle.drive.evaluate(r.time_s)
    assert np.abs(r.joint_angle_rad["left_knee"] - drive["angle:left_knee"][0]).max() > 1e-3
    assert "left_knee_torque_Nm" in s.columns() and "right_wrist.flexor_share_of_Tmax" in s.columns()


def test_the_same_activations_from_a_search_vector_give_the_same_run():
    acts = an.load_activations(ACTIVATIONS)
    sim = an.TorqueSimulator.for_trial(an.load_model(), "TM", an.load_trial("reference:1"),
                                       torque_driven=acts.torque_driven)
    layout = ActivationLayout.for_joints(sim.free_joints, n_ramps=2)
    again = layout.activations(layout.vector(acts))
    a, b = sim.run(acts), sim.run(again)
    assert np.array_equal(a.state, b.state)


def test_unknown_generators_and_joints_are_refused_by_name():
    model, trial = an.load_model(), an.load_trial("reference:1")
    sim = an.TorqueSimulator.for_trial(model, "TM", trial, torque_driven=["left_knee"])
    with pytest.raises(ActivationError, match="right_elbow.extensor"):
        sim.run(ActivationSet({"right_elbow.extensor": ActivationHistory(1.0)}))
    with pytest.raises(ModelError, match="left_kneee"):
        an.TorqueSimulator.for_trial(model, "TM", trial, torque_driven=["left_kneee"])


def test_cli_simulate_with_activations_writes_torques(tmp_path):
    code = main(["simulate", "--trial", "reference:1", "--variant", "TM", "--activations", ACTIVATIONS,
                 "--no-plots", "--quiet", "--out", str(tmp_path)])
    assert code == 0
    with (tmp_path / "timeseries.csv").open() as f:
        row = next(csv.DictReader(f))
    assert {"left_knee_torque_Nm", "left_knee.extensor_activation", "left_knee.extensor_share_of_Tmax",
            "work_torque_J"} <= set(row)
    assert json.loads((tmp_path / "summary.json").read_text())["activations"] == ACTIVATIONS


def test_joint_drive_and_range_are_read_checked_and_written_back():
    from anglesim.model.description import description_to_dict, model_from_dict

    raw = description_to_dict(an.load_model())
    knee = next(j for j in raw["joint"] if j["name"] == "left_knee")
    knee.update(drive="torque", range_deg=[-150.0, 5.0])
    model = model_from_dict(raw, "bowler.toml")
    joint = next(j for j in model.joints if j.name == "left_knee")
    assert joint.drive == "torque" and joint.range_rad == pytest.approx((np.radians(-150.0), np.radians(5.0)))
    again = next(j for j in description_to_dict(model)["joint"] if j["name"] == "left_knee")
    assert again["drive"] == "torque" and again["range_deg"] == pytest.approx([-150.0, 5.0])
    knee["drive"] = "torqe"
    with pytest.raises(ModelError, match="joint 'left_knee': 'drive' must be one of angle, torque"):
        model_from_dict(raw, "bowler.toml")
    knee.update(drive="torque", range_deg=[5.0, -150.0])
    with pytest.raises(ModelError, match="joint 'left_knee': 'range_deg'"):
        model_from_dict(raw, "bowler.toml")


def test_beyond_its_range_a_joint_meets_the_passive_spring_damper():
    from dataclasses import replace

    model, trial = an.load_model(), an.load_trial("reference:1")
    q0 = float(trial.drive.evaluate(np.array([trial.t_start]))["angle:left_knee"][0][0])
    qd0 = float(trial.drive.evaluate(np.array([trial.t_start]))["angle:left_knee"][1][0])
    limit = q0 - 0.1  # the knee starts 0.1 rad beyond its upper limit
    joints = tuple(replace(j, range_rad=(limit - 1.0, limit)) if j.name == "left_knee" else j for j in model.joints)
    sim = an.TorqueSimulator.for_trial(replace(model, joints=joints), "TM", trial, torque_driven=["left_knee"])
    r = sim.run(None, generators=False)
    k, d = sim.strength.passive_stiffness_N_m_per_rad, sim.strength.passive_damping_N_m_s_per_rad
    assert r.joint_torque_Nm["left_knee"][0] == pytest.approx(-k * 0.1 - d * qd0, rel=1e-12)
