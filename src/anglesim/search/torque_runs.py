"""How a match or an optimisation runs the torque-driven engine: the one place the
technique layer meets ``anglesim.simulation``'s torque drive (docs/model.md, "Torque drive").

A :class:`TorqueRunner` is one delivery's simulator, built once per process and run for
each point of a search with that point's activations.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.parameters import ParameterError
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.simulation.simulate import SimulationResult, Simulator


def torque_joints(model: ModelDescription) -> tuple[str, ...]:
    """The model's torque-driven joints, parent first.

    Raises
    ------
    ParameterError
        The model has none (a match needs at least one joint to activate).
    """
    joints = tuple(j.name for j in model.joints if j.drive == "torque")
    if not joints:
        raise ParameterError(f"{model.source}: no joint has drive = \"torque\": a match varies the activations of "
                             "torque-driven joints (docs/technique.md)")
    return joints


def joint_limits_rad(model: ModelDescription) -> dict[str, tuple[float, float]]:
    """The anatomical range (lower, upper), rad, of each torque-driven joint that names one."""
    return {j.name: tuple(j.range_rad) for j in model.joints if j.drive == "torque" and j.range_rad is not None}


def recorded_joint_angles(trial: RecordedTrial, joints: Sequence[str], times_s: np.ndarray) -> dict[str, np.ndarray]:
    """Each joint's recorded relative angle (the trial's spline of it) at ``times_s``, rad."""
    channels = trial.drive.evaluate(np.asarray(times_s, dtype=float))
    missing = [j for j in joints if f"angle:{j}" not in channels]
    if missing:
        raise ParameterError(f"trial {trial.name}: no recorded angle of {', '.join(missing)}")
    return {j: np.asarray(channels[f"angle:{j}"][0], dtype=float) for j in joints}


class TorqueRunner:
    """One delivery of a torque-driven model, ready to run any activations.

    Attributes
    ----------
    simulator : Simulator
        The engine's simulator of the trial (for outputs and figures).
    output_times : (n,) array, s
    limits : PenaltyLimits
        The study's foot and wobbling-mass limits of the model.
    """

    def __init__(self, model: ModelDescription, variant: str, trial: RecordedTrial, max_step_s: float,
                 placement: str = "front_foot"):
        self.simulator = Simulator.for_trial(model, variant, trial, max_step_s=max_step_s, placement=placement)
        self.output_times = self.simulator.output_times
        self.limits = self.simulator.compiled.penalty_limits
        self.joints = torque_joints(model)

    def run(self, shared: Mapping[str, float], values: TrialValues, activations: Mapping) -> SimulationResult:
        """Simulate the delivery with ``activations`` (generator ``"<joint>.<direction>"``
        -> :class:`anglesim.search.activations.ActivationHistory`)."""
        return self.simulator.run(shared, values, activations=engine_activations(activations))

    def joint_angles(self, result: SimulationResult) -> dict[str, np.ndarray]:
        """Each torque-driven joint's simulated relative angle at the output samples, rad."""
        return {j: result.joint_angle_rad[j] for j in self.joints}

    def close(self) -> None:
        """Nothing is held beyond the simulator's tables."""


def engine_activations(activations: Mapping) -> dict:
    """The engine's form of activation histories: joint -> direction -> (initial, ramps (n, 3))."""
    out: dict = {}
    for name, h in activations.items():
        joint, direction = name.rsplit(".", 1)
        ramps = np.array([[r.onset_s, r.duration_s, r.level] for r in h.ramps], dtype=float).reshape(-1, 3)
        out.setdefault(joint, {})[direction] = (float(h.initial), ramps)
    return out
