"""A simulation: a model, a variant and one trial's drive, compiled once, run many times.

``Simulator`` tabulates everything that depends on the drive alone (the prescribed shape,
``anglesim.simulation.kinematics``) when it is built; ``Simulator.run`` then integrates
the free coordinates for one parameter set in about a millisecond, and
``Simulator.run_many`` does so for many sets in parallel. A run returns a
:class:`SimulationResult` that explains itself (status, message, steps, the time
histories of SPEC §4).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np

from anglesim.model.description import ModelDescription, check_variant
from anglesim.model.drive import Drive
from anglesim.model.parameters import ParameterError, check_shared
from anglesim.model.trial import InitialConditions, RecordedTrial, TrialValues
from anglesim.simulation import engine
from anglesim.simulation.kinematics import Shape, perp, shape

DEFAULT_MAX_STEP_S = 1.0e-4
# RK4 is stable for a real eigenvalue down to h*lambda = -2.79; keep a margin.
_STABLE_H_LAMBDA = 1.5


@dataclass
class SimulationResult:
    """Time histories of one simulation (SPEC §4), global frame, SI units.

    Arrays have one row per output sample (``time_s``). ``success`` is False when the
    run diverged; ``message`` says why, and the samples it did not reach are NaN.
    """

    variant: str
    time_s: np.ndarray
    success: bool
    status: int
    message: str
    n_steps: int
    step_s: float
    trunk_orientation_rad: np.ndarray
    trunk_angular_velocity_rad_per_s: np.ndarray
    com_position_m: np.ndarray
    com_velocity_m_per_s: np.ndarray
    com_acceleration_m_per_s2: np.ndarray
    grf_N: np.ndarray  # (n, 2) total
    contact_grf_N: dict[str, np.ndarray]  # (n, 2) per contact point
    contact_displacement_m: dict[str, np.ndarray]  # (n, 2): x from first touch, compression y
    in_contact: dict[str, np.ndarray]
    touch_down_time_s: dict[str, float]
    contact_starts: dict[str, int]
    wobbling_displacement_m: dict[str, np.ndarray]  # (n, 2) from the attachment
    ball_position_m: np.ndarray
    ball_velocity_m_per_s: np.ndarray
    ball_force_N: np.ndarray  # on the ball, from the hand
    ball_release_time_s: float
    ball_release_velocity_m_per_s: np.ndarray  # (2,)
    athlete_mass_kg: float
    ball_mass_kg: float
    state: np.ndarray = field(repr=False)
    state_rate: np.ndarray = field(repr=False)

    def com_velocity_at(self, t: float) -> np.ndarray:
        """The athlete's mass-centre velocity at time ``t`` (s), m/s: cubic Hermite
        interpolation between output samples, where velocity and acceleration are known."""
        times = self.time_s
        i = int(np.clip(np.searchsorted(times, t) - 1, 0, times.size - 2))
        h = times[i + 1] - times[i]
        s = (t - times[i]) / h
        v0, v1 = self.com_velocity_m_per_s[i], self.com_velocity_m_per_s[i + 1]
        a0, a1 = self.com_acceleration_m_per_s2[i], self.com_acceleration_m_per_s2[i + 1]
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        return h00 * v0 + h10 * h * a0 + h01 * v1 + h11 * h * a1


def shape_table(model: ModelDescription, sh: Shape) -> np.ndarray:
    """The engine's shape table (engine module docstring): a row per sample of ``sh``."""
    cols = [sh.A, sh.A_dot, sh.B_dot]
    names = [f"contact:{c.name}" for c in model.contact_points]
    names += [f"attachment:{w.name}" for w in model.wobbling_masses]
    if model.implement is not None:
        names.append("implement")
    for p in names:
        v, dv, _ = sh.points[p]
        cols += [v[:, 0], v[:, 1], dv[:, 0], dv[:, 1]]
    if model.implement is None:
        cols += [np.zeros_like(sh.A)] * 4
    return np.ascontiguousarray(np.stack(cols, axis=1))


def shape_table_columns(model: ModelDescription) -> int:
    """Columns of the engine's shape table (engine module docstring)."""
    points = len(model.contact_points) + len(model.wobbling_masses) + 1  # the implement, or its dummy
    return 3 + 4 * points


def parameter_arrays(model: ModelDescription, shared: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """The engine's contact (s1, d2, s3, d4, l0 per point) and wobbling (s5, d6 per mass)
    parameter arrays from named shared parameters."""
    contact = np.array([[shared[f"{c.name}.vertical_stiffness"], shared[f"{c.name}.vertical_damping"],
                         shared[f"{c.name}.horizontal_stiffness"], shared[f"{c.name}.horizontal_damping"],
                         shared[f"{c.name}.natural_length"]] for c in model.contact_points],
                       dtype=float).reshape(-1, 5)
    wob = np.array([[shared[f"{w.group}.wobbling_stiffness"], shared[f"{w.group}.wobbling_damping"]]
                    for w in model.wobbling_masses], dtype=float).reshape(-1, 2)
    return contact, wob


def _release(values: TrialValues) -> float:
    """The release time a run uses, s: a model without a ball has none (inf)."""
    return math.inf if math.isnan(values.ball_release_time) else float(values.ball_release_time)


class Simulator:
    """One trial of one model variant, ready to simulate any parameter set.

    Parameters
    ----------
    model : ModelDescription
    variant : {"PM", "HM", "TM"}
    drive : Drive
        The trial's prescribed joint angles and lengths.
    t_start, t_end : float
        The simulated phase, s (times of the drive).
    initial : InitialConditions
        Mass-centre position and trunk orientation (and nominal velocities; a run may
        override the velocities, which are fitted per trial).
    output_interval_s : float
        Spacing of the output samples (the recording's frame interval, or finer), s.
    max_step_s : float
        Largest RK4 step, s. The step is ``output_interval_s / k`` for the smallest whole
        ``k`` within it; a parameter set whose dampers need a smaller step gets one
        (tabulated once and kept).
    defaults : TrialValues, optional
        The per-trial values a run takes where it gives none: the trial's recorded ones
        (:meth:`for_trial` passes them). Without them the velocities are those of
        ``initial`` and a run of a model with a ball must say when it is released.
    """

    def __init__(self, model: ModelDescription, variant: str, drive: Drive, t_start: float, t_end: float,
                 initial: InitialConditions, output_interval_s: float, max_step_s: float = DEFAULT_MAX_STEP_S,
                 defaults: TrialValues | None = None):
        check_variant(variant)
        if not t_end > t_start:
            raise ValueError(f"the phase must end after it starts ({t_start} to {t_end} s)")
        if not output_interval_s > 0:
            raise ValueError("output_interval_s must be positive")
        self.model = model
        self.variant = variant
        self.drive = drive
        self.initial = initial
        self.defaults = defaults if defaults is not None else TrialValues.starting_from(initial, math.nan)
        self.t_start = float(t_start)
        self.n_out = int(round((t_end - t_start) / output_interval_s)) + 1
        self.output_interval_s = float(output_interval_s)
        self.t_end = self.t_start + (self.n_out - 1) * self.output_interval_s
        self.max_step_s = float(max_step_s)
        self.output_times = self.t_start + self.output_interval_s * np.arange(self.n_out)
        self._tables: dict[int, tuple[np.ndarray, Shape]] = {}
        self._start_cache = None
        self._group: SimulatorGroup | None = None
        self.base_substeps = max(1, math.ceil(self.output_interval_s / self.max_step_s - 1e-9))
        imp = model.implement
        self.ball_mass = imp.mass_kg if imp is not None else 1.0
        self.s7 = imp.stiffness_N_per_m if imp is not None else 0.0
        self.d8 = imp.damping_N_s_per_m if imp is not None else 0.0
        self.wobbling_mass = np.array([model.segments[w.segment].mass_kg * w.fraction for w in model.wobbling_masses])
        self.output_shape = shape(model, variant, drive, self.output_times)
        self.rigid_mass = self.output_shape.rigid_mass
        self._table(self.base_substeps)

    @classmethod
    def for_trial(cls, model: ModelDescription, variant: str, trial: RecordedTrial,
                  output_interval_s: float | None = None, max_step_s: float = DEFAULT_MAX_STEP_S) -> "Simulator":
        """The simulator of a recorded trial: its drive, phase and initial conditions,
        output at its frames (or every ``output_interval_s``), and its recorded per-trial
        values (release time included) as the defaults of a run."""
        return cls(model, variant, trial.drive, trial.t_start, trial.t_end, trial.initial,
                   trial.frame_interval_s if output_interval_s is None else output_interval_s,
                   max_step_s=max_step_s, defaults=trial.values)

    # -- tabulation -------------------------------------------------------------------

    def _table(self, substeps: int) -> tuple[np.ndarray, Shape]:
        if substeps not in self._tables:
            h = self.output_interval_s / substeps
            n_steps = substeps * (self.n_out - 1)
            t = self.t_start + 0.5 * h * np.arange(2 * n_steps + 1)
            t[-1] = min(t[-1], self.t_end)  # rounding must not step outside the drive
            sh = shape(self.model, self.variant, self.drive, t)
            self._tables[substeps] = (shape_table(self.model, sh), sh)
        return self._tables[substeps]

    def substeps_for(self, shared: Mapping[str, float]) -> int:
        """The number of RK4 steps per output interval that this parameter set needs."""
        rates = [self.d8 / self.ball_mass, math.sqrt(self.s7 / self.ball_mass)]
        for w, m in zip(self.model.wobbling_masses, self.wobbling_mass):
            rates.append(shared[f"{w.group}.wobbling_damping"] / m)
        needed = math.ceil(self.output_interval_s * max(rates) / _STABLE_H_LAMBDA - 1e-9)
        return max(self.base_substeps, needed)

    # -- parameters -------------------------------------------------------------------

    def initial_state(self, com_velocity: Sequence[float] | None = None,
                      trunk_angular_velocity: float | None = None) -> np.ndarray:
        """The engine's state vector at ``t_start`` (engine module docstring).

        The wobbling masses start at their attachments, moving with them, and the ball
        at its hand point, moving with it; the rigid part's mass centre is placed so that
        the athlete's mass centre has the given position and velocity.
        """
        ic = self.initial
        vc = np.asarray(ic.com_velocity_m_per_s if com_velocity is None else com_velocity, dtype=float)
        w = ic.trunk_angular_velocity_rad_per_s if trunk_angular_velocity is None else float(trunk_angular_velocity)
        th = ic.trunk_orientation_rad
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        p, dp, d, dd = self._start_points
        perp_p, perp_d = self._start_perp
        G = np.asarray(ic.com_position_m, dtype=float) - rot @ d
        Gv = vc - rot @ (dd + w * perp_d)
        # every moving point (wobbling attachments, then the implement's) at once
        pos = G + p @ rot.T
        vel = Gv + (dp + w * perp_p) @ rot.T
        return np.concatenate([[G[0], G[1], th, Gv[0], Gv[1], w], np.hstack([pos, vel]).ravel()])

    @cached_property
    def _start_perp(self) -> tuple[np.ndarray, np.ndarray]:
        p, _, d, _ = self._start_points
        return perp(p), perp(d)

    @property
    def _start_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """At ``t_start``, relative to G in the root frame: the moving points (wobbling
        attachments, then the implement's point) and their rates, and the athlete's mass
        centre (wobbling masses at their attachments) and its rate. Cached: a fit asks
        for it at every evaluation."""
        if self._start_cache is None:
            sh = self.output_shape
            names = [f"attachment:{w.name}" for w in self.model.wobbling_masses]
            p = [sh.points[n][0][0] for n in names]
            dp = [sh.points[n][1][0] for n in names]
            total = self.rigid_mass + self.wobbling_mass.sum()
            d = sum((m * x for m, x in zip(self.wobbling_mass, p)), np.zeros(2)) / total
            dd = sum((m * x for m, x in zip(self.wobbling_mass, dp)), np.zeros(2)) / total
            if self.model.implement is not None:
                p.append(sh.points["implement"][0][0])
                dp.append(sh.points["implement"][1][0])
            else:  # a massless dummy that feels no force, so the state keeps its layout
                p.append(np.zeros(2))
                dp.append(np.zeros(2))
            self._start_cache = (np.array(p), np.array(dp), d, dd)
        return self._start_cache

    # -- running ----------------------------------------------------------------------

    def prepare(self, shared: Mapping[str, float], trial: Mapping[str, float] | None = None,
                substeps: int | None = None, checked: tuple | None = None) -> tuple:
        """The engine's inputs for one run: ``(substeps, y0, release_s, contact, wobbling)``.

        ``trial`` as :meth:`run`'s; ``checked`` is ``(check_shared(shared),
        parameter_arrays(...))`` when the caller already has them (the trials of one
        objective evaluation share one set).
        """
        if checked is None:
            shared = check_shared(self.model, shared)
            contact, wob = parameter_arrays(self.model, shared)
        else:
            shared, (contact, wob) = checked
        values = self.trial_values(trial)
        k = substeps or self.substeps_for(shared)
        y0 = self.initial_state((values.initial_com_velocity_x, values.initial_com_velocity_y),
                                values.initial_trunk_angular_velocity)
        return k, y0, _release(values), contact, wob

    def _outputs(self, rows: int, ny: int) -> dict[str, np.ndarray]:
        nc, nw = len(self.model.contact_points), len(self.model.wobbling_masses)
        return {"y": np.empty((rows, ny)), "dy": np.empty((rows, ny)), "forces": np.empty((rows, 2 * nc + 2 * nw + 2)),
                "touched": np.zeros((rows, nc), dtype=np.bool_), "com": np.empty((rows, 6)),
                "wob_disp": np.empty((rows, nw, 2)), "contact_disp": np.empty((rows, nc, 2))}

    def trial_values(self, values: Mapping[str, float] | None = None) -> TrialValues:
        """The per-trial values of a run: ``values`` (all four, or some by name) over the
        simulator's defaults.

        Raises
        ------
        ParameterError
            An unknown name, or no release time for a model with a ball (pass
            ``ball_release_time=math.inf`` to hold it throughout).
        """
        try:
            out = values if isinstance(values, TrialValues) else self.defaults.with_changes(values)
        except KeyError as exc:
            raise ParameterError(exc.args[0]) from None
        if math.isnan(out.ball_release_time) and self.model.implement is not None:
            raise ParameterError("no ball release time: give ball_release_time (s; math.inf holds the ball "
                                 "throughout), or build the simulator with Simulator.for_trial")
        return out

    def run(self, shared: Mapping[str, float], trial: Mapping[str, float] | None = None,
            substeps: int | None = None) -> SimulationResult:
        """Simulate one parameter set.

        Parameters
        ----------
        shared : mapping
            The shared viscoelastic parameters (``anglesim.model.parameters``).
        trial : TrialValues or mapping, optional
            The per-trial values (:meth:`trial_values`): ``initial_com_velocity_x``,
            ``initial_com_velocity_y`` (m/s), ``initial_trunk_angular_velocity`` (rad/s),
            ``ball_release_time`` (s, drive time). Those left out take the simulator's
            defaults (a recorded trial's own values).
        substeps : int, optional
            RK4 steps per output interval (default: the stable choice of
            :meth:`substeps_for`). For convergence studies.
        """
        k, y0, release, contact, wob = self.prepare(shared, trial, substeps)
        table, _ = self._table(k)
        nc = contact.shape[0]
        o = self._outputs(self.n_out, y0.size)
        touch_x, touch_time, starts = np.empty(nc), np.empty(nc), np.zeros(nc, dtype=np.int64)
        status, written = engine.simulate(table, self.output_interval_s / k, k * (self.n_out - 1), k, y0, contact, wob,
                                          self.wobbling_mass, self.rigid_mass, self.ball_mass, self.s7, self.d8,
                                          release - self.t_start, self.model.gravity_m_per_s2, o["y"], o["dy"],
                                          o["forces"], o["touched"], touch_x, touch_time, starts, o["com"],
                                          o["wob_disp"], o["contact_disp"])
        return self._result(o, touch_x, touch_time, starts, status, written, k, release)

    def run_many(self, shared_sets: Sequence[Mapping[str, float]],
                 trials: Sequence[Mapping[str, float] | None]) -> list[SimulationResult]:
        """Simulate many parameter sets at once, spread over numba's threads; one result
        each, bit for bit the one :meth:`run` gives (``trials``: each set's per-trial
        values, as :meth:`run`'s ``trial``)."""
        if len(shared_sets) != len(trials):
            raise ValueError("one per-trial mapping is needed for each parameter set")
        if self._group is None:
            self._group = SimulatorGroup([self])
        return self._group.run([(0, s, t) for s, t in zip(shared_sets, trials)])

    # -- output -----------------------------------------------------------------------

    def _result(self, o: dict[str, np.ndarray], touch_x, touch_time, starts, status, written, k,
                release) -> SimulationResult:
        model = self.model
        t = self.output_times
        nc = len(model.contact_points)
        nw = len(model.wobbling_masses)
        y, dy, forces, com = o["y"], o["dy"], o["forces"], o["com"]
        kb = 6 + 4 * nw
        contact_grf = {c.name: forces[:, 2 * i: 2 * i + 2] for i, c in enumerate(model.contact_points)}
        grf = forces[:, 0:2 * nc:2].sum(axis=1) if nc else np.zeros(t.size)
        grf = np.stack([grf, forces[:, 1:2 * nc:2].sum(axis=1) if nc else np.zeros(t.size)], -1)
        ball_v = y[:, kb + 2: kb + 4]
        release_v = np.full(2, np.nan)
        if model.implement is not None and release <= t[-1]:
            i = int(np.searchsorted(t, release))
            if math.isfinite(ball_v[i, 0]):
                # free flight from release: exact, whatever the output spacing
                release_v = ball_v[i] + np.array([0.0, model.gravity_m_per_s2 * (t[i] - release)])
        if status == engine.DIVERGED:
            message = f"diverged at t = {t[max(written - 1, 0)]:.4f} s (state not finite or out of bounds)"
        elif not math.isfinite(release) or release > self.t_end:
            message = "completed; the ball was held throughout (release after the phase)"
        else:
            message = "completed"
        touched = o["touched"]
        return SimulationResult(
            variant=self.variant, time_s=t, success=status == engine.COMPLETED, status=int(status), message=message,
            n_steps=k * (self.n_out - 1), step_s=self.output_interval_s / k,
            trunk_orientation_rad=y[:, 2], trunk_angular_velocity_rad_per_s=y[:, 5], com_position_m=com[:, 0:2],
            com_velocity_m_per_s=com[:, 2:4], com_acceleration_m_per_s2=com[:, 4:6], grf_N=grf,
            contact_grf_N=contact_grf,
            contact_displacement_m={c.name: o["contact_disp"][:, i] for i, c in enumerate(model.contact_points)},
            in_contact={c.name: touched[:, i] for i, c in enumerate(model.contact_points)},
            touch_down_time_s={c.name: float(self.t_start + touch_time[i]) for i, c in enumerate(model.contact_points)},
            contact_starts={c.name: int(starts[i]) for i, c in enumerate(model.contact_points)},
            wobbling_displacement_m={w.name: o["wob_disp"][:, j] for j, w in enumerate(model.wobbling_masses)},
            ball_position_m=y[:, kb: kb + 2], ball_velocity_m_per_s=ball_v,
            ball_force_N=forces[:, 2 * nc + 2 * nw: 2 * nc + 2 * nw + 2], ball_release_time_s=release,
            ball_release_velocity_m_per_s=release_v, athlete_mass_kg=self.rigid_mass + float(self.wobbling_mass.sum()),
            ball_mass_kg=self.ball_mass, state=y, state_rate=dy,
        )


# one launch of the parallel kernel at a time (engine module: the fork-safe layer is not thread-safe)
_LAUNCH = threading.Lock()


class SimulatorGroup:
    """Simulators of one model variant (a fit's trials) run together: one compiled call
    runs any number of (trial, parameter set) tasks, spread over numba's threads.

    The shape tables of every trial (at every step size a task has needed) are kept in
    one array, so that a call copies no table.
    """

    def __init__(self, simulators: Sequence[Simulator]):
        self.simulators = list(simulators)
        if not self.simulators:
            raise ValueError("a simulator group needs at least one simulator")
        first = self.simulators[0]
        for sim in self.simulators[1:]:
            if sim.model is not first.model and sim.model != first.model or sim.variant != first.variant:
                raise ValueError("the simulators of a group must share one model and variant")
        self._first_row: dict[tuple[int, int], int] = {}
        self._tables = np.empty((0, shape_table_columns(first.model)))

    def _table_row(self, index: int, substeps: int) -> int:
        key = (index, substeps)
        if key not in self._first_row:
            table, _ = self.simulators[index]._table(substeps)
            self._first_row[key] = self._tables.shape[0]
            self._tables = np.ascontiguousarray(np.concatenate([self._tables, table]))
        return self._first_row[key]

    def run(self, tasks: Sequence[tuple[int, Mapping[str, float], Mapping[str, float] | None]]) -> list[SimulationResult]:
        """Simulate ``tasks``, each ``(simulator index, shared, per-trial)``; one result each,
        bit for bit what that simulator's :meth:`Simulator.run` gives."""
        checked: dict[int, tuple] = {}
        prepared = []
        for index, shared, trial in tasks:
            sim = self.simulators[index]
            if id(shared) not in checked:
                s = check_shared(sim.model, shared)
                checked[id(shared)] = (s, parameter_arrays(sim.model, s))
            prepared.append((index, sim.prepare(shared, trial, checked=checked[id(shared)])))
        n = len(prepared)
        first = self.simulators[0]
        table_row = np.array([self._table_row(i, p[0]) for i, p in prepared], dtype=np.int64)
        n_out = np.array([self.simulators[i].n_out for i, _ in prepared], dtype=np.int64)
        out_row = np.concatenate([[0], np.cumsum(n_out)]).astype(np.int64)
        substeps = np.array([p[0] for _, p in prepared], dtype=np.int64)
        h = np.array([self.simulators[i].output_interval_s / p[0] for i, p in prepared])
        y0s = np.stack([p[1] for _, p in prepared])
        release = np.array([p[2] for _, p in prepared])
        offsets = release - np.array([self.simulators[i].t_start for i, _ in prepared])
        contact = np.stack([p[3] for _, p in prepared])
        wob = np.stack([p[4] for _, p in prepared])
        nc = contact.shape[1]
        o = first._outputs(int(out_row[-1]), y0s.shape[1])
        touch_x, touch_time = np.empty((n, nc)), np.empty((n, nc))
        starts = np.zeros((n, nc), dtype=np.int64)
        status, written = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        with _LAUNCH:
            engine.simulate_tasks(self._tables, table_row, h, substeps * (n_out - 1), substeps, y0s, contact, wob,
                                  first.wobbling_mass, first.rigid_mass, first.ball_mass, first.s7, first.d8, offsets,
                                  first.model.gravity_m_per_s2, out_row, o["y"], o["dy"], o["forces"], o["touched"],
                                  touch_x, touch_time, starts, o["com"], o["wob_disp"], o["contact_disp"], status, written)
        results = []
        for k, (index, _) in enumerate(prepared):
            rows = slice(out_row[k], out_row[k + 1])
            results.append(self.simulators[index]._result({key: a[rows] for key, a in o.items()}, touch_x[k],
                                                          touch_time[k], starts[k], int(status[k]), int(written[k]),
                                                          int(substeps[k]), float(release[k])))
        return results
