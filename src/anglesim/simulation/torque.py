"""A torque-driven simulation: a trial of a model whose ``drive = "torque"`` joints move under torques.

A :class:`TorqueSimulator` is built once for one recorded trial (its prescribed joints'
splines, its phase and initial conditions, the strength of the athlete) and then runs any
activation set, shared viscoelastic parameters and per-trial values in a few
milliseconds: the entry point for matching and technique optimisation, which call
:meth:`TorqueSimulator.run` thousands of times. Its :class:`TorqueSimulationResult` is a
:class:`~anglesim.simulation.simulate.SimulationResult` (the score reads it as it reads an
angle-driven run) with the joint angles, torques, activations, each generator's share of
its maximum and the work of the torques, the ground and the dampers beside it.

The torque-driven joints start at their recorded angles and angular velocities; the rest
of the initial state (mass centre, trunk, wobbling masses, ball) is the angle-driven
simulator's for the same per-trial values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from os import PathLike
from typing import Callable, Mapping, Sequence

import numpy as np

from anglesim.model.activations import DIRECTIONS, ActivationError, ActivationHistory, ActivationSet
from anglesim.model.description import ModelDescription
from anglesim.model.parameters import paper_parameters
from anglesim.model.strength import DEFAULT_STRENGTH, GENERATOR_COLUMNS, Strength, load_strength
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.simulation import engine, multibody, tree_checks
from anglesim.simulation.kinematics import perp
from anglesim.simulation.multibody import ROOT_COORDINATES, WORK_STATES, TreeData, TreeOutput
from anglesim.simulation.simulate import DEFAULT_MAX_STEP_S, SimulationResult, Simulator
from anglesim.simulation.tree import TreeLayout, compile_tree, tree_table, with_drive

#: The names of the work accumulators at the end of the state (J).
WORK_NAMES = ("torque", "ground", "damper")
#: A joint torque given as a function of time (s, drive time) -> N m, for playback.
TorqueFunction = Callable[[np.ndarray], np.ndarray]


@dataclass
class TorqueSimulationResult(SimulationResult):
    """A torque-driven run (module docstring). ``state``/``state_rate`` are the tree
    kernel's (:mod:`anglesim.simulation.multibody`), not the angle-driven engine's.

    Attributes (beside :class:`SimulationResult`'s), each series one value a sample:
    joint_angle_rad, joint_angular_velocity_rad_per_s, joint_torque_Nm : dict joint -> (n,)
        Each torque-driven joint; the torque is the generators' and the passive limits'.
    activation, generator_share : dict generator -> (n,)
        ``<joint>.extensor`` / ``.flexor``: the activation and the generator's torque over
        its ``Tmax`` (0-1).
    work_J : dict {"torque", "ground", "damper"} -> (n,)
        The work done since the start by the joint torques, the ground and the dampers of
        Eq. 5 and 6.
    """

    joint_angle_rad: dict[str, np.ndarray] = field(default_factory=dict)
    joint_angular_velocity_rad_per_s: dict[str, np.ndarray] = field(default_factory=dict)
    joint_torque_Nm: dict[str, np.ndarray] = field(default_factory=dict)
    activation: dict[str, np.ndarray] = field(default_factory=dict)
    generator_share: dict[str, np.ndarray] = field(default_factory=dict)
    work_J: dict[str, np.ndarray] = field(default_factory=dict)


class TorqueSimulator:
    """One trial of a torque-driven model variant, ready to run any activation set.

    Parameters
    ----------
    simulator : Simulator
        The trial's angle-driven simulator (its drive, phase, output times, initial
        conditions and per-trial defaults); its model names the torque-driven joints.
    strength : str, path or Strength
        The generators' preset (``anglesim.model.strength``), scaled to the model's mass.
    """

    def __init__(self, simulator: Simulator, strength: str | PathLike[str] | Strength = DEFAULT_STRENGTH):
        self.angle = simulator
        self.model = simulator.model
        self.variant = simulator.variant
        self.compiled = simulator.compiled
        self.layout: TreeLayout = compile_tree(self.model, self.variant)
        if not self.layout.free_joints:
            raise ActivationError(f"model {self.model.name!r} has no torque-driven joint: set drive = \"torque\" "
                                  "on some joints (or name them in the activation set's torque_driven)")
        self.strength = strength if isinstance(strength, Strength) else load_strength(strength, model=self.model)
        self.generator_names = tuple(f"{j}.{d}" for j in self.layout.free_joints for d in DIRECTIONS)
        rows, signs = [], []
        for j in self.layout.free_joints:
            js = self.strength.of(j)
            rows += [js.extensor.row(), js.flexor.row()]
            signs.append(float(js.extension))
        self._generators = np.array(rows).reshape(-1, GENERATOR_COLUMNS)
        self._signs = np.array(signs)
        self._passive = np.array([self.strength.passive_stiffness_N_m_per_rad,
                                  self.strength.passive_damping_N_m_s_per_rad])
        self._tables: dict[int, np.ndarray] = {}
        t0 = np.array([simulator.t_start])
        self._start_angles = {j: tuple(float(v[0]) for v in simulator.drive.evaluate(t0)[f"angle:{j}"])
                              for j in self.layout.free_joints}

    @classmethod
    def for_trial(cls, model: ModelDescription, variant: str, trial: RecordedTrial, *,
                  torque_driven: Sequence[str] = (), strength: str | PathLike[str] | Strength = DEFAULT_STRENGTH,
                  output_interval_s: float | None = None, max_step_s: float = DEFAULT_MAX_STEP_S,
                  placement: str = "front_foot") -> "TorqueSimulator":
        """The torque simulator of a recorded trial; ``torque_driven`` joints are set to
        ``drive = "torque"`` beside those the model already drives so."""
        if torque_driven:
            model = with_drive(model, torque_driven)
        return cls(Simulator.for_trial(model, variant, trial, output_interval_s, max_step_s, placement), strength)

    @property
    def output_interval_s(self) -> float:
        """Spacing of the output samples, s."""
        return self.angle.output_interval_s

    @property
    def output_times(self) -> np.ndarray:
        """The output samples' times, s (drive time)."""
        return self.angle.output_times

    @property
    def free_joints(self) -> tuple[str, ...]:
        """The torque-driven joints, in the order of the coordinates."""
        return self.layout.free_joints

    # -- tables and initial state ---------------------------------------------------

    def _table(self, substeps: int) -> np.ndarray:
        if substeps not in self._tables:
            sim = self.angle
            h = sim.output_interval_s / substeps
            n_steps = substeps * (sim.n_out - 1)
            t = sim.t_start + 0.5 * h * np.arange(2 * n_steps + 1)
            t[-1] = min(t[-1], sim.t_end)
            self._tables[substeps] = np.ascontiguousarray(tree_table(self.model, self.variant, self.layout,
                                                                     sim.drive, t))
        return self._tables[substeps]

    def table_times(self, substeps: int) -> np.ndarray:
        """The times of the table's rows for ``substeps`` steps an output interval (s, drive time)."""
        sim = self.angle
        h = sim.output_interval_s / substeps
        return sim.t_start + 0.5 * h * np.arange(2 * substeps * (sim.n_out - 1) + 1)

    def initial_state(self, values: TrialValues) -> np.ndarray:
        """The kernel's state at the phase's start (module docstring)."""
        sim = self.angle
        at = self.compiled.state
        ya = sim.initial_state((values.initial_com_velocity_x, values.initial_com_velocity_y),
                               values.initial_trunk_angular_velocity)
        th, w = ya[at.root_orientation], ya[at.root_angular_velocity]
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        g, dg = sim.output_shape.G[0][0], sim.output_shape.G[1][0]
        origin = ya[at.root_position] - rot @ g
        origin_v = ya[at.root_velocity] - rot @ (dg + w * perp(g))
        nq = self.layout.n_coordinates
        y = np.zeros(2 * nq + ya.size - 6 + WORK_STATES)
        y[0:2], y[2] = origin, th
        y[nq:nq + 2], y[nq + 2] = origin_v, w
        for k, j in enumerate(self.layout.free_joints):
            y[ROOT_COORDINATES + k], y[nq + ROOT_COORDINATES + k] = self._start_angles[j][:2]
        y[2 * nq:2 * nq + ya.size - 6] = ya[6:]
        return y

    # -- running ----------------------------------------------------------------------

    def activation_arrays(self, activations: Mapping[str, ActivationHistory] | None) -> tuple[np.ndarray, ...]:
        """The engine's activation arrays (initial levels, ramps, ramp counts) of a set, in
        generator order; a generator the set does not name stays at 0."""
        activations = activations or {}
        unknown = sorted(set(activations) - set(self.generator_names))
        if unknown:
            raise ActivationError(f"{getattr(activations, 'where', 'activations')}: generator(s) {', '.join(unknown)} "
                                  f"are not of a torque-driven joint (the generators are "
                                  f"{', '.join(self.generator_names)})")
        hist = [activations.get(g, ActivationHistory()) for g in self.generator_names]
        width = max([1] + [len(h.ramps) for h in hist])
        ramps = np.zeros((len(hist), width, 3))
        for i, h in enumerate(hist):
            ramps[i, :len(h.ramps)] = h.arrays()[1]
        return (np.array([h.initial for h in hist]), ramps, np.array([len(h.ramps) for h in hist], dtype=np.int64))

    def run(self, activations: Mapping[str, ActivationHistory] | None = None,
            shared: Mapping[str, float] | None = None, trial: Mapping[str, float] | None = None, *,
            torques: Mapping[str, TorqueFunction] | None = None, substeps: int | None = None,
            generators: bool = True) -> TorqueSimulationResult:
        """Simulate one activation set.

        Parameters
        ----------
        activations : ActivationSet or mapping generator -> ActivationHistory, optional
            Unnamed generators are not activated.
        shared : mapping, optional
            The shared viscoelastic parameters (default: the paper's Table 2 of the variant).
        trial : mapping, optional
            Per-trial values (as :meth:`Simulator.run`); the rest are the trial's.
        torques : mapping joint -> function of time, optional
            Torques (N m) added to a joint's generators', as functions of drive time
            (s): for moment playback and for external torque histories.
        substeps : int, optional
            RK4 steps per output interval (default: the angle-driven simulator's stable choice).
        generators : bool
            False: the generators exert nothing (torques and passive limits only).
        """
        sim = self.angle
        checked = self.compiled.parameters.check(paper_parameters(self.variant) if shared is None else shared)
        values = sim.trial_values(trial)
        contact, wob = self.compiled.engine_arrays(checked)
        k = substeps or sim._substeps(self.compiled.parameters.vector(checked))
        table = self._table(k)
        torque_col = -1
        if torques:
            unknown = sorted(set(torques) - set(self.free_joints))
            if unknown:
                raise ValueError(f"torques for joint(s) {', '.join(unknown)}, which are not torque-driven")
            t = self.table_times(k)
            t[-1] = min(t[-1], sim.t_end)
            extra = np.stack([np.asarray(torques[j](t), dtype=float) if j in torques else np.zeros(t.size)
                              for j in self.free_joints], axis=1)
            torque_col = table.shape[1]
            table = np.ascontiguousarray(np.hstack([table, extra]))
        initial, ramps, counts = self.activation_arrays(activations)
        release = math.inf if math.isnan(values.ball_release_time) else float(values.ball_release_time)
        data = TreeData(table, contact, wob, np.array([sim.s7, sim.d8, release - sim.t_start]),
                        self._generators if generators else np.zeros((0, GENERATOR_COLUMNS)), self._signs, initial,
                        ramps, counts, self._passive, torque_col)
        y0 = self.initial_state(values)
        out = self._outputs(y0.size, contact.shape[0])
        status, written = multibody.integrate(self.layout.tree, data, sim.output_interval_s / k, k * (sim.n_out - 1),
                                              k, y0, out)
        return self._result(out, status, written, k, release)

    def mechanical_energy(self, result: TorqueSimulationResult,
                          shared: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
        """Kinetic, gravitational and elastic energy of athlete and ball at each sample, J
        (elastic: the wobbling springs and the held ball's; the ground's springs are in the
        ground's work, ``result.work_J["ground"]``). Summed over the segments (the tree with
        a body per segment), not the run's composite bodies: an independent check of them."""
        checked = self.compiled.parameters.check(paper_parameters(self.variant) if shared is None else shared)
        contact, wob = self.compiled.engine_arrays(checked)
        k = int(round(result.n_steps / (self.angle.n_out - 1)))
        segments = self.layout.lumping.base if self.layout.lumping is not None else self.layout
        t = self.table_times(k)[::2 * k]
        t[-1] = min(t[-1], self.angle.t_end)
        rows = np.ascontiguousarray(tree_table(self.model, self.variant, segments, self.angle.drive, t))
        data = TreeData(rows, contact, wob, np.array([self.angle.s7, self.angle.d8, 0.0]),
                        np.zeros((0, GENERATOR_COLUMNS)), self._signs, np.zeros(0), np.zeros((0, 1, 3)),
                        np.zeros(0, dtype=np.int64), self._passive, -1)
        out = np.empty((result.time_s.size, 3))
        tree_checks.tree_energy(segments.tree, data, rows, np.ascontiguousarray(result.state),
                              result.time_s < result.ball_release_time_s, out)
        return {"kinetic": out[:, 0], "gravitational": out[:, 1], "elastic": out[:, 2], "total": out.sum(axis=1)}

    def _outputs(self, ny: int, nc: int) -> TreeOutput:
        n = self.angle.n_out
        nw = len(self.model.wobbling_masses)
        nj = len(self.free_joints)
        return TreeOutput(np.empty((n, ny)), np.empty((n, ny)), np.empty((n, 2 * (nc + nw + 1))),
                          np.zeros((n, nc), dtype=np.bool_), np.zeros((n, nj)), np.zeros((n, 2 * nj)),
                          np.zeros((n, 2 * nj)), np.empty((n, 6)), np.empty((n, 4)), np.empty((n, nw, 2)),
                          np.empty((n, nc, 2)), np.empty(nc), np.empty(nc), np.zeros(nc, dtype=np.int64))

    def _result(self, out: TreeOutput, status: int, written: int, k: int, release: float) -> TorqueSimulationResult:
        sim = self.angle
        model = self.model
        nq = self.layout.n_coordinates
        nc, nw = len(model.contact_points), len(model.wobbling_masses)
        y, forces = out.y, out.forces
        t = sim.output_times
        ball = 2 * nq + 4 * nw
        ball_v = y[:, ball + 2:ball + 4]
        grf = np.stack([forces[:, 0:2 * nc:2].sum(axis=1), forces[:, 1:2 * nc:2].sum(axis=1)], axis=1)
        if status == engine.DIVERGED:
            message = f"diverged at t = {t[max(written - 1, 0)]:.4f} s (state not finite or out of bounds)"
        elif not math.isfinite(release) or release > sim.t_end:
            message = "completed; the ball was held throughout (release after the phase)"
        else:
            message = "completed"
        if model.implement is not None:
            seat, seat_v = out.seat[:, 0:2], out.seat[:, 2:4]
        else:
            seat = seat_v = np.full((t.size, 2), np.nan)
        free = self.free_joints
        work0 = ball + 4
        return TorqueSimulationResult(
            variant=self.variant, time_s=t, success=status == engine.COMPLETED, status=int(status), message=message,
            n_steps=k * (sim.n_out - 1), step_s=sim.output_interval_s / k,
            trunk_orientation_rad=y[:, 2], trunk_angular_velocity_rad_per_s=y[:, nq + 2],
            com_position_m=out.com[:, 0:2], com_velocity_m_per_s=out.com[:, 2:4],
            com_acceleration_m_per_s2=out.com[:, 4:6], grf_N=grf,
            contact_grf_N={c.name: forces[:, 2 * i:2 * i + 2] for i, c in enumerate(model.contact_points)},
            contact_displacement_m={c.name: out.contact_displacement[:, i] for i, c in enumerate(model.contact_points)},
            in_contact={c.name: out.touched[:, i] for i, c in enumerate(model.contact_points)},
            touch_down_time_s={c.name: float(sim.t_start + out.touch_time[i]) for i, c in enumerate(model.contact_points)},
            contact_starts={c.name: int(out.contact_starts[i]) for i, c in enumerate(model.contact_points)},
            wobbling_displacement_m={w.name: out.wobbling_displacement[:, j] for j, w in enumerate(model.wobbling_masses)},
            ball_position_m=y[:, ball:ball + 2], ball_velocity_m_per_s=ball_v,
            ball_force_N=forces[:, 2 * (nc + nw):2 * (nc + nw) + 2], ball_seat_position_m=seat,
            ball_seat_velocity_m_per_s=seat_v, ball_release_time_s=release,
            ball_release_velocity_m_per_s=sim._release_velocity(ball_v, release), athlete_mass_kg=sim.total_mass,
            ball_mass_kg=sim.ball_mass, state=y, state_rate=out.dy, notes=[],
            stacked={"contact_displacement_m": out.contact_displacement, "in_contact": out.touched,
                     "wobbling_displacement_m": out.wobbling_displacement},
            joint_angle_rad={j: y[:, ROOT_COORDINATES + i] for i, j in enumerate(free)},
            joint_angular_velocity_rad_per_s={j: y[:, nq + ROOT_COORDINATES + i] for i, j in enumerate(free)},
            joint_torque_Nm={j: out.torque[:, i] for i, j in enumerate(free)},
            activation={g: out.activation[:, i] for i, g in enumerate(self.generator_names)},
            generator_share={g: out.share[:, i] for i, g in enumerate(self.generator_names)},
            work_J={name: y[:, work0 + i] for i, name in enumerate(WORK_NAMES)},
        )
