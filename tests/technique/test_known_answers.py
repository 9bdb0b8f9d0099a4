"""Known answers of matching and optimisation (issue 21, item 3), at a small budget.

1. A delivery made by the torque-driven bowler itself with chosen activations (its front
   knee and bowling elbow torque-driven, the rest of the synthetic phase prescribed, the
   penalty-free viscoelastic parameters: no penalty fires at the truth) is matched
   back: score < 1 % and each chosen onset recovered within 5 ms. The "recording" is the
   engine's own histories with recording-like noise (anglesim.simulation.synthetic
   .recorded_from_simulation: force 15 N, trunk angle 0.2 deg, release velocities
   0.02 m/s SD), its torque-driven joints' recorded angles the simulated ones; at the
   truth the score is that noise's (0.14 %, measured), so < 1 % leaves the search room and
   still tells a wrong onset (5 ms moves a driven joint by degrees).
2. A two-segment throwing arm on a heavy base (tests/technique/data/throwing_arm.toml):
   the shoulder's swing prescribed, a 40 ms burst of the elbow extensor whose onset is
   the one thing varied; brute force over a 1 ms grid gives the fastest onset (an
   interior one: too early and the elbow has opened and closed again by release, too
   late and it has not opened); the optimisation finds a speed within 1 % of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from anglesim.model.activations import ActivationHistory, ActivationSet, Ramp
from anglesim.model.description import load_model
from anglesim.model.drive import FunctionDrive
from anglesim.model.trial import InitialConditions, TrialValues
from anglesim.score.technique import Constraints
from anglesim.search.activations import ScheduleBounds
from anglesim.search.technique import match, optimisation_problem, optimise_problem
from anglesim.search.torque_runs import torque_model
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.synthetic import (penalty_free_parameters, recorded_from_simulation, synthetic_simulator,
                                           transition)
from anglesim.simulation.torque import TorqueSimulator

DATA = Path(__file__).parent / "data"
JOINTS = ("left_hip", "left_knee")


@dataclass(frozen=True)
class DriveWithAngles:
    """A recorded drive whose torque-driven joints' channels are a simulation's angles
    (linear between its samples: the match reads only their values)."""

    base: object
    times: np.ndarray
    angles: dict

    @property
    def channels(self):
        return self.base.channels

    @property
    def t_start(self):
        return self.base.t_start

    @property
    def t_end(self):
        return self.base.t_end

    def evaluate(self, t):
        out = dict(self.base.evaluate(t))
        for j, q in self.angles.items():
            value = np.interp(t, self.times, q)
            out[f"angle:{j}"] = (value, *out[f"angle:{j}"][1:])
        return out


# Front hip and knee: within the phase both joints stay where their extensors act (a 5 ms
# shift of either onset moves both angles by about 1 deg RMS), so the onsets are
# identifiable; the bowling arm's are not on this phase (its elbow swings far from the
# generators' optimum angles, and a 15 ms shift moves it by 0.01 deg).
TRUTH = {
    "left_hip.extensor": ActivationHistory(0.3, (Ramp(0.020, 0.040, 0.9),)),
    "left_hip.flexor": ActivationHistory(0.1, (Ramp(0.0, 0.05, 0.1),)),
    "left_knee.extensor": ActivationHistory(0.3, (Ramp(0.045, 0.040, 0.8),)),
    "left_knee.flexor": ActivationHistory(0.1, (Ramp(0.0, 0.05, 0.1),)),
}


@pytest.fixture(scope="module")
def torque_delivery():
    model = torque_model(load_model(), JOINTS)
    shared = penalty_free_parameters("TM")
    sim = TorqueSimulator(synthetic_simulator(model, "TM", shared))
    result = sim.run(ActivationSet(TRUTH), shared, None)
    assert result.success, result.message
    recorded = recorded_from_simulation(sim.angle, result, "torque_truth", seed=3)
    drive = DriveWithAngles(recorded.drive, result.time_s.copy(), {j: result.joint_angle_rad[j].copy() for j in JOINTS})
    return model, shared, replace(recorded, drive=drive)


def test_a_torque_driven_delivery_is_matched_back(torque_delivery):
    model, shared, recorded = torque_delivery
    fixed = {f"{g}.{k}": v for g, h in TRUTH.items() if g.endswith("flexor")
             for k, v in (("initial", h.initial), ("1.onset", h.ramps[0].onset_s), ("1.duration", h.ramps[0].duration_s),
                          ("1.level", h.ramps[0].level))}
    fixed |= {f"{g}.initial": TRUTH[g].initial for g in ("left_hip.extensor", "left_knee.extensor")}
    fixed |= {f"{g}.1.{k}": getattr(TRUTH[g].ramps[0], f"{k}_s" if k == "duration" else k)
              for g in ("left_hip.extensor", "left_knee.extensor") for k in ("duration", "level")}
    # the onsets alone are searched (with the levels free as well, 480 evaluations ended
    # in the valley where a weaker, earlier knee ramp nearly matches: score 0.23 %, the
    # knee 9 ms early); the search starts 15 ms late on both
    start = {g: ActivationHistory(h.initial, (Ramp(h.ramps[0].onset_s + 0.015, h.ramps[0].duration_s,
                                                   h.ramps[0].level),)) for g, h in TRUTH.items()}
    schedule = ScheduleBounds(ramps=1, onset_s=(0.0, 0.08), fixed=fixed)
    fit = match(model, "TM", recorded, shared, schedule=schedule, start=start, free_trial_values=False,
                optimiser="cma-es", budget=150, seed=1)
    assert fit.score.score < 1.0, fit.score.as_dict()
    for g in ("left_hip.extensor", "left_knee.extensor"):
        found = fit.activations[g].ramps[0].onset_s
        assert abs(found - TRUTH[g].ramps[0].onset_s) <= 0.005, (g, found)


@pytest.fixture(scope="module")
def arm():
    model = load_model(DATA / "throwing_arm.toml")
    elbow = math.radians(-90.0)
    drive = FunctionDrive({"angle:elbow": transition(elbow, elbow, 0.0, 0.15),
                           "angle:shoulder": transition(math.radians(-90.0), math.radians(90.0), 0.0, 0.15)}, 0.0, 0.15)
    ic = InitialConditions((0.0, 1.5), (0.0, 0.0), 0.0, 0.0)
    sim = Simulator(model, "PM", drive, 0.0, 0.15, ic, 1 / 300, defaults=TrialValues.starting_from(ic, 0.1))
    return model, recorded_from_simulation(sim, sim.run({}), "arm")


def _burst(onset: float) -> ActivationSet:
    return ActivationSet({"elbow.extensor": ActivationHistory(0.0, (Ramp(onset, 0.01, 1.0), Ramp(onset + 0.03, 0.01, 0.0))),
                          "elbow.flexor": ActivationHistory(0.0, (Ramp(0.0, 0.01, 0.0), Ramp(0.01, 0.01, 0.0)))})


def test_the_throwing_arms_brute_force_optimum_is_found(arm):
    model, trial = arm
    strength = str(DATA / "throwing_arm_strength.toml")
    sim = TorqueSimulator.for_trial(model, "PM", trial, strength=strength)
    grid = np.arange(0.0, 0.09 + 1e-9, 0.001)
    speeds = np.array([np.hypot(*sim.run(_burst(float(t)), {}, None).ball_release_velocity_m_per_s) for t in grid])
    best = float(speeds.max())
    # an interior optimum, well above both ends of the range searched
    assert 0 < int(speeds.argmax()) < grid.size - 1
    assert speeds[0] < 0.95 * best and speeds[-1] < 0.95 * best
    fixed = {"elbow.extensor.initial": 0.0, "elbow.extensor.1.duration": 0.01, "elbow.extensor.1.level": 1.0,
             "elbow.extensor.2.gap": 0.02, "elbow.extensor.2.duration": 0.01, "elbow.extensor.2.level": 0.0,
             "elbow.flexor.initial": 0.0, "elbow.flexor.1.onset": 0.0, "elbow.flexor.1.duration": 0.01,
             "elbow.flexor.1.level": 0.0, "elbow.flexor.2.gap": 0.0, "elbow.flexor.2.duration": 0.01,
             "elbow.flexor.2.level": 0.0}
    schedule = ScheduleBounds(ramps=2, onset_s=(0.0, 0.09), duration_s=(0.0, 0.1), fixed=fixed)
    tp = optimisation_problem(model, "PM", trial, {}, _burst(0.0), trial.values, schedule=schedule,
                              constraints=Constraints(joint_ranges=False, vertical_force_ratio=None,
                                                      braking_force_ratio=None, release_direction_deg=None,
                                                      study_penalties=False),
                              perturbation_names=["none"], strength=strength)
    assert tp.space.free_names == ("elbow.extensor.1.onset",)
    fit = optimise_problem(tp, optimiser="annealing", budget=60, seed=0)
    found = fit.score.worst_speed_m_per_s
    assert found >= 0.99 * best, (found, best, fit.activations["elbow.extensor"].ramps[0].onset_s)
    assert found <= 1.01 * best  # the grid's neighbourhood, not another answer
