"""How a match or an optimisation runs the torque-driven engine: the one place the
technique layer meets ``anglesim.simulation``'s torque drive (docs/model.md, "Torque drive").

A :class:`TorqueRunner` is one delivery's simulator, built once per process and run for
each point of a search with that point's activations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.parameters import ParameterError
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.model.strength import DEFAULT_STRENGTH
from anglesim.simulation.torque import TorqueSimulationResult, TorqueSimulator
from anglesim.simulation.kinematics import shape
from anglesim.simulation.tree import with_drive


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
    """One delivery of a torque-driven model, ready to run any activations
    (:class:`anglesim.simulation.torque.TorqueSimulator`, built once).

    Attributes
    ----------
    simulator : TorqueSimulator
        For outputs and figures.
    output_times : (n,) array, s
    limits : PenaltyLimits
        The study's foot and wobbling-mass limits of the model.
    """

    def __init__(self, model: ModelDescription, variant: str, trial: RecordedTrial, max_step_s: float,
                 placement: str = "front_foot", strength: str = DEFAULT_STRENGTH):
        self.simulator = TorqueSimulator.for_trial(model, variant, trial, max_step_s=max_step_s, placement=placement,
                                                   strength=strength)
        self.output_times = self.simulator.angle.output_times
        self.limits = self.simulator.compiled.penalty_limits
        self.joints = torque_joints(model)

    def run(self, shared: Mapping[str, float], values: TrialValues, activations: Mapping) -> TorqueSimulationResult:
        """Simulate the delivery with ``activations`` (generator ``"<joint>.<direction>"``
        -> :class:`anglesim.model.activations.ActivationHistory`)."""
        return self.simulator.run(activations, shared, values)

    def joint_angles(self, result: TorqueSimulationResult) -> dict[str, np.ndarray]:
        """Each torque-driven joint's simulated relative angle at the output samples, rad."""
        return {j: result.joint_angle_rad[j] for j in self.joints}

    def close(self) -> None:
        """Nothing is held beyond the simulator's tables."""


#: The bundled bowler's joints a technique run drives by torque unless told otherwise:
#: the front (left) leg's hip and knee, the front-foot-contact technique of Felton, Yeadon
#: & King (2020), and the bowling (right) shoulder, so that the ball's speed comes from
#: generators that can change it. The bowling elbow stays prescribed as recorded: the
#: laws of cricket limit its straightening to 15 deg, and with it torque-driven the
#: optimum straightened it to 12.4 deg beyond the recorded 5.6 (docs/technique.md). The
#: one-piece trunk is the root, free in every model. (The representative preset cannot
#: drive the arm: its shoulder generators act 100-150 deg from their optimum angles on
#: these recordings and the arm turns faster than their omega_max; a technique run uses
#: the calibrated preset, docs/technique.md.)
DEFAULT_TORQUE_JOINTS = ("left_hip", "left_knee", "right_shoulder")


def torque_model(model: ModelDescription, joints: Sequence[str] = ()) -> ModelDescription:
    """``model`` with ``joints`` (default: those the model drives by torque already, else
    :data:`DEFAULT_TORQUE_JOINTS`) torque-driven."""
    if not joints and any(j.drive == "torque" for j in model.joints):
        return model
    return with_drive(model, tuple(joints) or DEFAULT_TORQUE_JOINTS)


def with_ranges(model: ModelDescription, ranges_deg: Mapping[str, Sequence[float]]) -> ModelDescription:
    """``model`` with the anatomical ranges ``ranges_deg`` (joint -> (lower, upper), degrees)
    set on those joints: the optimisation's joint-range constraint, and the passive limit
    beyond which a torque-driven joint meets its spring-damper.

    Raises
    ------
    ParameterError
        An unknown joint, or a range whose lower end is not below its upper.
    """
    import math
    from dataclasses import replace

    names = {j.name for j in model.joints}
    for joint, r in ranges_deg.items():
        if joint not in names:
            raise ParameterError(f"joint range of {joint!r}: the model has no such joint ({', '.join(sorted(names))})")
        if len(r) != 2 or not float(r[0]) < float(r[1]):
            raise ParameterError(f"joint range of {joint}: [lower, upper] in degrees with lower < upper, not {r!r}")
    return replace(model, joints=tuple(replace(j, range_rad=(math.radians(float(ranges_deg[j.name][0])),
                                                             math.radians(float(ranges_deg[j.name][1]))))
                                       if j.name in ranges_deg else j for j in model.joints))


@dataclass(frozen=True)
class DriveWithAngles:
    """A trial's drive whose torque-driven joints' channels are a run's simulated angles
    (linear between its samples, rates by central differences): the prescribed shape of
    a torque-driven run, for its stick figure."""

    base: object
    times_s: np.ndarray
    angles_rad: Mapping[str, np.ndarray]

    @property
    def channels(self) -> tuple[str, ...]:
        return self.base.channels

    @property
    def t_start(self) -> float:
        return self.base.t_start

    @property
    def t_end(self) -> float:
        return self.base.t_end

    def evaluate(self, t: np.ndarray) -> dict:
        out = dict(self.base.evaluate(t))
        for j, q in self.angles_rad.items():
            rate = np.gradient(q, self.times_s)
            out[f"angle:{j}"] = (np.interp(t, self.times_s, q), np.interp(t, self.times_s, rate),
                                 np.interp(t, self.times_s, np.gradient(rate, self.times_s)))
        return out


def stick_figure(runner: TorqueRunner, result: TorqueSimulationResult) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each segment's proximal joint centre and farthest declared point, global, (n, 2)
    each, of a torque-driven run: the prescribed joints' angles from the trial's drive,
    the torque-driven ones as simulated, placed by the run's root origin and orientation
    (the tree kernel's first three coordinates)."""
    sim = runner.simulator
    model, t = sim.model, result.time_s
    drive = DriveWithAngles(sim.angle.drive, t, {j: result.joint_angle_rad[j] for j in runner.joints})
    sh = shape(model, sim.variant, drive, t)
    origin, theta = result.state[:, 0:2], result.state[:, 2]

    c, s = np.cos(theta), np.sin(theta)

    def place(v) -> np.ndarray:  # noqa: ANN001 - a kinematics Vec: (value, rate, acceleration) in the root frame
        p = v[0]
        return np.stack([origin[:, 0] + c * p[:, 0] - s * p[:, 1], origin[:, 1] + s * p[:, 0] + c * p[:, 1]], axis=1)

    out = {}
    for name, seg in model.segments.items():
        far = max(seg.points, key=lambda p: seg.points[p][0]) if seg.points else None
        prox = place(sh.origins[name])
        out[name] = (prox, place(sh.segment_points[name][far]) if far else prox)
    return out
