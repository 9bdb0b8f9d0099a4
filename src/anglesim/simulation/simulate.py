"""A simulation: a model, a variant and one trial's drive, compiled once, run many times.

``Simulator`` tabulates everything that depends on the drive alone (the prescribed shape,
``anglesim.simulation.kinematics``) when it is built; ``Simulator.run`` then integrates
the free coordinates for one parameter set in about a millisecond, and
``Simulator.run_many`` (and :class:`SimulatorGroup`, for several trials) does so for
many in parallel threads. A run returns a
:class:`SimulationResult` that explains itself (status, message, steps, the time
histories of SPEC §4).
"""

from __future__ import annotations

import itertools
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Callable, Mapping, NamedTuple, Sequence

import numba
import numpy as np
from numba import njit

from anglesim.model.compiled import compile_model, kernel_model, wobbling_masses_kg
from anglesim.model.description import ModelDescription, check_variant
from anglesim.model.drive import Drive
from anglesim.model.parameters import D6, ParameterError
from anglesim.status import Status
from anglesim.model.trial import (START_FORCE_TOLERANCE_BW, InitialConditions, RecordedTrial, TrialValues,
                                  contact_point_heights)
from anglesim.simulation import engine
from anglesim.simulation.kinematics import Shape, perp, shape

DEFAULT_MAX_STEP_S = 1.0e-4
#: How a simulation places the model vertically at its first instant (:class:`Simulator`).
PLACEMENTS = ("front_foot", "mass_centre")
# RK4 is stable for a real eigenvalue down to h*lambda = -2.79; keep a margin.
_STABLE_H_LAMBDA = 1.5


@dataclass
class SimulationResult:
    """Time histories of one simulation (SPEC §4), global frame, SI units.

    Arrays have one row per output sample (``time_s``). ``status`` is ``COMPLETED`` (0) or
    ``DIVERGED`` (1) (:mod:`anglesim.status`); ``success`` is False when the run diverged;
    ``message`` says why, and the samples it did not reach are NaN.
    """

    variant: str
    time_s: np.ndarray
    success: bool
    status: int  # a Status
    message: str
    n_steps: int
    step_s: float
    trunk_orientation_rad: np.ndarray  # F3's line: the root's, or the model's trunk_line (docs/model.md)
    trunk_angular_velocity_rad_per_s: np.ndarray  # the root's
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
    ball_seat_position_m: np.ndarray  # (n, 2) the implement's seat on the hand
    ball_seat_velocity_m_per_s: np.ndarray  # (n, 2)
    ball_release_time_s: float
    ball_release_velocity_m_per_s: np.ndarray  # (2,)
    athlete_mass_kg: float
    ball_mass_kg: float
    state: np.ndarray = field(repr=False)
    state_rate: np.ndarray = field(repr=False)
    notes: list[str] = field(default_factory=list)  # what the run says about itself (also in message)
    #: The series of ``contact_displacement_m``, ``in_contact`` and ``wobbling_displacement_m``
    #: as arrays (sample, point, ...), in the dicts' order, where the engine made them (the
    #: dicts' values are views of them): for code that reads them all at once.
    stacked: dict[str, np.ndarray] | None = field(default=None, repr=False)

    def scored_series(self) -> "ScoredSeries":
        """What a score reads of this result (:class:`ScoredSeries`)."""
        def stacked(name: str, shape: tuple[int, ...], dtype=float) -> np.ndarray:
            if self.stacked is not None:
                return self.stacked[name]
            series = getattr(self, name)
            if not series:
                return np.zeros((self.time_s.size, 0, *shape), dtype=dtype)
            return np.stack([np.asarray(v, dtype=dtype) for v in series.values()], axis=1)

        return ScoredSeries(self.success, self.time_s, self.grf_N, self.trunk_orientation_rad,
                            self.com_velocity_m_per_s, self.com_acceleration_m_per_s2, self.ball_velocity_m_per_s,
                            float(self.ball_release_time_s), np.asarray(self.ball_release_velocity_m_per_s, dtype=float),
                            stacked("contact_displacement_m", (2,)), stacked("in_contact", (), bool),
                            stacked("wobbling_displacement_m", (2,)), tuple(self.wobbling_displacement_m),
                            any(k > 1 for k in self.contact_starts.values()))

    def com_velocity_at(self, t: float) -> np.ndarray:
        """The athlete's mass-centre velocity at time ``t`` (s), m/s: cubic Hermite
        interpolation between output samples, where velocity and acceleration are known."""
        return hermite_velocity(self.time_s, self.com_velocity_m_per_s, self.com_acceleration_m_per_s2, float(t),
                                HERMITE_POWERS)


class ScoredSeries(NamedTuple):
    """The part of a run a score reads (``anglesim.score.score``), without the rest of a
    :class:`SimulationResult`: a search scores every run and keeps none, so its threads
    build only this (:meth:`SimulatorGroup.results` with ``series=True``). The arrays are
    the result's own (sample first; the displacement ones sample, point, ...), SI units."""

    success: bool
    time_s: np.ndarray
    grf_N: np.ndarray
    trunk_orientation_rad: np.ndarray
    com_velocity_m_per_s: np.ndarray
    com_acceleration_m_per_s2: np.ndarray
    ball_velocity_m_per_s: np.ndarray
    ball_release_time_s: float
    ball_release_velocity_m_per_s: np.ndarray
    contact_displacement_m: np.ndarray
    in_contact: np.ndarray
    wobbling_displacement_m: np.ndarray
    wobbling_names: tuple[str, ...]
    bounced: bool  # a contact point touched down more than once


#: The exponents of :func:`hermite_velocity`'s basis, passed at run time: numpy's ``s**2``
#: is the C library's ``pow``, which the compiler would turn into ``s * s`` (a different
#: last bit in about one case in a thousand) were the exponent a constant it can see.
HERMITE_POWERS = np.array([2.0, 3.0])


@njit(cache=True, nogil=True, error_model="numpy")
def hermite_velocity(times: np.ndarray, v: np.ndarray, a: np.ndarray, t: float, powers: np.ndarray) -> np.ndarray:
    """``v`` (n, 2) at time ``t`` by cubic Hermite interpolation with its rate ``a`` (n, 2),
    on the samples ``times`` around ``t`` (extrapolated from the end intervals outside
    them); ``powers``: :data:`HERMITE_POWERS`. The arithmetic of the numpy expressions it
    replaced, operation for operation (a search asks at every evaluation)."""
    n = times.size
    i = min(max(np.searchsorted(times, t) - 1, 0), n - 2)
    h = times[i + 1] - times[i]
    s = (t - times[i]) / h
    s2 = math.pow(s, powers[0])
    s3 = math.pow(s, powers[1])
    h00, h10, h01, h11 = 2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2
    out = np.empty(2)
    for k in range(2):
        out[k] = h00 * v[i, k] + h10 * h * a[i, k] + h01 * v[i + 1, k] + h11 * h * a[i + 1, k]
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def release_velocity(times: np.ndarray, ball_v: np.ndarray, release: float, g: float) -> np.ndarray:
    """The ball's velocity at ``release`` (s), m/s, from its first sample at or after it
    in free flight (exact, whatever the output spacing); NaN if it has none."""
    out = np.full(2, np.nan)
    for i in range(times.size):
        if times[i] >= release and math.isfinite(ball_v[i, 0]):
            out[0] = ball_v[i, 0] + 0.0
            out[1] = ball_v[i, 1] + g * (times[i] - release)
            break
    return out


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
    # the angular velocity relative to the root of each wobbling mass's segment and the hand
    cols += [sh.angles[w.segment][1] for w in model.wobbling_masses]
    cols.append(sh.angles[model.implement.segment][1] if model.implement is not None else np.zeros_like(sh.A))
    return np.ascontiguousarray(np.stack(cols, axis=1))


class PreparedRun(NamedTuple):
    """One run's inputs, checked (:meth:`Simulator.prepare`)."""

    substeps: int  # RK4 steps per output interval
    values: TrialValues
    release_s: float  # drive time; inf: held throughout
    shared: np.ndarray  # the shared vector (``ParameterSchema.vector``), SI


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
    recorded_start_force_N : float, optional
        The recorded vertical ground reaction force at the first sample, N (:meth:`for_trial`
        passes it): a run whose first-sample force exceeds it by more than
        ``START_FORCE_TOLERANCE_BW`` says which points start compressed and by how much.
    placement : {"front_foot", "mass_centre"}
        How the model is placed vertically at ``t_start``. ``"front_foot"`` (where
        ``initial`` carries the recorded contact-point heights): the front foot's contact
        points start on their recorded heights (the least-squares vertical fit of all of
        them), so a natural length is compressed by what the recording says at the first
        sample. ``"mass_centre"``: the
        athlete's mass centre starts at its recorded height (the paper's input, taken
        literally). They differ because the model's limbs keep their Yeadon lengths while
        the recorded ones are projections, shorter by the out-of-plane part: on the
        bundled trials the front leg is 1.8 cm longer than its projection at contact and a
        mass-centre start puts the heel 1.3-1.7 cm below its recorded height, starting
        Table 2's heel springs 1-2 BW above the recorded force. The horizontal placement
        is by the mass centre either way (a contact's horizontal spring starts at its
        touch-down point). :attr:`start_offset_m` is the vertical shift from the mass-centre
        start.
    """

    def __init__(self, model: ModelDescription, variant: str, drive: Drive, t_start: float, t_end: float,
                 initial: InitialConditions, output_interval_s: float, max_step_s: float = DEFAULT_MAX_STEP_S,
                 defaults: TrialValues | None = None, recorded_start_force_N: float | None = None,
                 placement: str = "front_foot"):
        check_variant(variant)
        if placement not in PLACEMENTS:
            raise ValueError(f"placement must be one of {', '.join(PLACEMENTS)}, not {placement!r}")
        if not t_end > t_start:
            raise ValueError(f"the phase must end after it starts ({t_start} to {t_end} s)")
        if not output_interval_s > 0:
            raise ValueError("output_interval_s must be positive")
        self.model = model
        self.variant = variant
        self.compiled = compile_model(model, variant)
        self.drive = drive
        self.initial = initial
        self.defaults = defaults if defaults is not None else TrialValues.starting_from(initial, math.nan)
        self.recorded_start_force_N = None if recorded_start_force_N is None else float(recorded_start_force_N)
        #: What ``recorded_start_force_N`` is, for the start note.
        self.start_force_basis = "recorded"
        self.placement = placement
        self.t_start = float(t_start)
        self.n_out = int(round((t_end - t_start) / output_interval_s)) + 1
        self.output_interval_s = float(output_interval_s)
        self.t_end = self.t_start + (self.n_out - 1) * self.output_interval_s
        self.max_step_s = float(max_step_s)
        self.output_times = self.t_start + self.output_interval_s * np.arange(self.n_out)
        self._tables: dict[int, tuple[np.ndarray, Shape]] = {}
        self._group: SimulatorGroup | None = None
        self._start_cache = None
        self.base_substeps = max(1, math.ceil(self.output_interval_s / self.max_step_s - 1e-9))
        self.wobbling_mass = wobbling_masses_kg(model)
        self.output_shape = shape(model, variant, drive, self.output_times)
        self.rigid_mass = self.output_shape.rigid_mass
        #: The engine's constants (``anglesim.model.compiled.KernelModel``), shared by every run.
        self.kernel = kernel_model(self.compiled, self.rigid_mass)
        self.total_mass = self.kernel.total_mass
        self.ball_mass, self.s7, self.d8 = self.kernel.ball_mass, self.kernel.ball_stiffness, self.kernel.ball_damping
        # the shape at the output times, for the derived outputs (engine.derive)
        self.output_table = shape_table(model, self.output_shape)
        self._table(self.base_substeps)

    @classmethod
    def for_trial(cls, model: ModelDescription, variant: str, trial: RecordedTrial,
                  output_interval_s: float | None = None, max_step_s: float = DEFAULT_MAX_STEP_S,
                  placement: str = "front_foot") -> "Simulator":
        """The simulator of a recorded trial: its drive, phase and initial conditions,
        output at its frames (or every ``output_interval_s``), and its recorded per-trial
        values (release time included) as the defaults of a run.

        The front foot's recorded heights are those of ``model``'s own contact points on
        the trial's landmarks at contact (a study's model places its points from its
        trials after they were prepared), where the trial has the landmarks."""
        initial = trial.initial
        layout = trial.metadata.get("landmark_layout", {}).get("segments") if trial.metadata else None
        heights = contact_point_heights(model, layout, trial.projected_points, 0) if layout else None
        if heights:
            initial = replace(initial, contact_point_heights_m=heights)
        simulator = cls(model, variant, trial.drive, trial.t_start, trial.t_end, initial,
                        trial.frame_interval_s if output_interval_s is None else output_interval_s,
                        max_step_s=max_step_s, defaults=trial.values,
                        recorded_start_force_N=_start_force_N(trial, model), placement=placement)
        if not np.isfinite(trial.grf_N[0, 1]):
            simulator.start_force_basis = "the recorded contact points demand (no force recorded)"
        return simulator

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
        return self._substeps(self.compiled.parameters.vector(shared))

    def _substeps(self, shared: np.ndarray) -> int:
        """:meth:`substeps_for` from the shared vector."""
        damping = shared[self.kernel.wobbling_parameter[:, D6]]
        rates = [self.d8 / self.ball_mass, math.sqrt(self.s7 / self.ball_mass), *(damping / self.wobbling_mass)]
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
        _, dp, _, dd = self._start_points
        G, rot, pos, perp_p, perp_d = self._start_placement
        Gv = vc - rot @ (dd + w * perp_d)
        vel = Gv + (dp + w * perp_p) @ rot.T
        return np.concatenate([[G[0], G[1], ic.trunk_orientation_rad, Gv[0], Gv[1], w], np.hstack([pos, vel]).ravel()])

    @cached_property
    def _start_placement(self) -> tuple[np.ndarray, ...]:
        """What of :meth:`initial_state` no velocity changes (a fit asks for it at every
        evaluation): the rigid part's mass centre, the root's rotation, every moving point
        (wobbling attachments, then the implement's) and the perpendiculars of the points
        and of the athlete's mass centre."""
        ic = self.initial
        th = ic.trunk_orientation_rad
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        p, _, d, _ = self._start_points
        G = np.asarray(ic.com_position_m, dtype=float) - rot @ d + (0.0, self.start_offset_m)
        return G, rot, G + p @ rot.T, perp(p), perp(d)

    @cached_property
    def start_offset_m(self) -> float:
        """How far the model starts above its mass-centre start, m (``placement``): zero
        for ``"mass_centre"`` or where the trial carries no contact-point heights."""
        heights = self.initial.contact_point_heights_m or {}
        names = [c.name for c in self.model.contact_points if c.name in heights]
        if self.placement == "mass_centre" or not names:
            return 0.0
        ic = self.initial
        th = ic.trunk_orientation_rad
        d = self._start_points[2]
        misses = []
        for name in names:
            rho = self.output_shape.points[f"contact:{name}"][0][0]
            # the point's height with the mass centre at its recorded height
            placed = ic.com_position_m[1] + math.sin(th) * (rho[0] - d[0]) + math.cos(th) * (rho[1] - d[1])
            misses.append(heights[name] - placed)
        return float(np.mean(misses))  # the least-squares vertical fit of the foot's points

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

    def run(self, shared: Mapping[str, float] | np.ndarray, values: Mapping[str, float] | None = None,
            substeps: int | None = None) -> SimulationResult:
        """Simulate one parameter set.

        Parameters
        ----------
        shared : mapping or array
            The shared viscoelastic parameters (``anglesim.model.parameters``), by name or
            as the shared vector (:meth:`~anglesim.model.parameters.ParameterSchema.vector`).
        values : TrialValues or mapping, optional
            The trial's own values (:meth:`trial_values`): ``initial_com_velocity_x``,
            ``initial_com_velocity_y`` (m/s), ``initial_trunk_angular_velocity`` (rad/s),
            ``ball_release_time`` (s, drive time). Those left out take the simulator's
            defaults (a recorded trial's own values).
        substeps : int, optional
            RK4 steps per output interval (default: the stable choice of
            :meth:`substeps_for`). For convergence studies.
        """
        run = self.prepare(self._shared_vector(shared), values, substeps)
        return self._result(run, self._simulate(run))

    def _shared_vector(self, shared: Mapping[str, float] | np.ndarray) -> np.ndarray:
        schema = self.compiled.parameters
        return schema.check_vector(shared) if isinstance(shared, np.ndarray) else schema.vector(shared)

    def _simulate(self, run: PreparedRun) -> engine.KernelData:
        """The compiled integration and its derived outputs for a prepared run (:meth:`prepare`).
        Holds the GIL only to enter the compiled code, so that threads can run several at
        once (and builds the initial state here, on the thread that integrates)."""
        values, k = run.values, run.substeps
        y0 = self.initial_state((values.initial_com_velocity_x, values.initial_com_velocity_y),
                                values.initial_trunk_angular_velocity)
        table, _ = self._table(k)
        data = engine.kernel_data(self.kernel, table, self.output_table, run.shared, y0, run.release_s - self.t_start)
        engine.integrate(self.kernel, data, self.output_interval_s / k, k * (self.n_out - 1), k)
        return data

    def prepare(self, shared: np.ndarray, values: Mapping[str, float] | None = None,
                substeps: int | None = None) -> PreparedRun:
        """The inputs of one run (:class:`PreparedRun`) of a checked shared vector
        (``compiled.parameters.vector`` or ``check_vector``)."""
        chosen = self.trial_values(values)
        return PreparedRun(substeps or self._substeps(shared), chosen, _release(chosen), shared)

    def run_many(self, shared_sets: Sequence[Mapping[str, float]],
                 values: Sequence[Mapping[str, float] | None]) -> list[SimulationResult]:
        """Simulate many parameter sets at once, spread over threads (:class:`SimulatorGroup`);
        each result is bit for bit the one :meth:`run` gives.

        ``values`` holds each set's per-trial values (as :meth:`run`'s ``values``).
        """
        if len(shared_sets) != len(values):
            raise ValueError("one per-trial mapping is needed for each parameter set")
        if self._group is None:
            self._group = SimulatorGroup([self])
        return self._group.run([(0, s, t) for s, t in zip(shared_sets, values)])

    # -- output -----------------------------------------------------------------------

    def _result(self, run: PreparedRun, d: engine.KernelData) -> SimulationResult:
        model = self.model
        at = self.compiled.state
        t = self.output_times
        y, dy, forces, com = d.out_y, d.out_dy, d.out_forces, d.com
        touched = d.out_touched
        status, written = int(d.outcome[0]), int(d.outcome[1])
        k, release, touch_time, starts = run.substeps, run.release_s, d.touch_time, d.contact_starts
        if model.implement is not None:
            seat, seat_v = d.seat[:, 0:2], d.seat[:, 2:4]
        else:
            seat = seat_v = np.full((t.size, 2), np.nan)
        contact_grf = {c.name: forces[:, at.contact_force(i)] for i, c in enumerate(model.contact_points)}
        displacement = {c.name: d.contact_displacement[:, i] for i, c in enumerate(model.contact_points)}
        grf = d.grf
        ball_v = y[:, at.ball_velocity]
        release_v = self._release_velocity(ball_v, release)
        if status == engine.DIVERGED:
            message = f"diverged at t = {t[max(written - 1, 0)]:.4f} s (state not finite or out of bounds)"
        elif not math.isfinite(release) or release > self.t_end:
            message = "completed; the ball was held throughout (release after the phase)"
        else:
            message = "completed"
        notes = self._start_notes(grf, displacement, touched, self.total_mass * model.gravity_m_per_s2)
        if notes:
            message = "; ".join([message] + notes)
        return SimulationResult(
            variant=self.variant, time_s=t, success=status == engine.COMPLETED, status=Status(int(status)), message=message,
            n_steps=k * (self.n_out - 1), step_s=self.output_interval_s / k,
            trunk_orientation_rad=self._trunk_line(y[:, at.root_orientation]),
            trunk_angular_velocity_rad_per_s=y[:, at.root_angular_velocity],
            com_position_m=com[:, 0:2], com_velocity_m_per_s=com[:, 2:4], com_acceleration_m_per_s2=com[:, 4:6],
            grf_N=grf, contact_grf_N=contact_grf, contact_displacement_m=displacement,
            in_contact={c.name: touched[:, i] for i, c in enumerate(model.contact_points)},
            touch_down_time_s={c.name: float(self.t_start + touch_time[i]) for i, c in enumerate(model.contact_points)},
            contact_starts={c.name: int(starts[i]) for i, c in enumerate(model.contact_points)},
            wobbling_displacement_m={w.name: d.wobbling_displacement[:, j]
                                     for j, w in enumerate(model.wobbling_masses)},
            ball_position_m=y[:, at.ball_position], ball_velocity_m_per_s=ball_v,
            ball_force_N=forces[:, at.ball_force], ball_seat_position_m=seat, ball_seat_velocity_m_per_s=seat_v,
            ball_release_time_s=release,
            ball_release_velocity_m_per_s=release_v, athlete_mass_kg=self.total_mass, ball_mass_kg=self.ball_mass,
            state=y, state_rate=dy, notes=notes,
            stacked={"contact_displacement_m": d.contact_displacement, "in_contact": touched,
                     "wobbling_displacement_m": d.wobbling_displacement},
        )

    def _series(self, run: PreparedRun, d: engine.KernelData) -> ScoredSeries:
        """:meth:`SimulationResult.scored_series` of the result :meth:`_result` would make
        of the same outputs, without making it."""
        at = self.compiled.state
        t = self.output_times
        y = d.out_y
        ball_v = y[:, at.ball_velocity]
        release = run.release_s
        return ScoredSeries(int(d.outcome[0]) == engine.COMPLETED, t, d.grf, self._trunk_line(y[:, at.root_orientation]),
                            d.com[:, 2:4], d.com[:, 4:6], ball_v, float(release),
                            self._release_velocity(ball_v, release), d.contact_displacement, d.out_touched,
                            d.wobbling_displacement, self._wobbling_names, bool((d.contact_starts > 1).any()))

    def _trunk_line(self, root_orientation: np.ndarray) -> np.ndarray:
        """The scored trunk orientation (rad): the root's, turned by the angle of the model's
        ``trunk_line`` relative to the root where it declares one (docs/model.md)."""
        offset = self.output_shape.trunk_line_angle
        return root_orientation if offset is None else root_orientation + offset

    def _release_velocity(self, ball_v: np.ndarray, release: float) -> np.ndarray:
        """The ball's release velocity from its sampled velocity (:func:`release_velocity`), m/s;
        NaN for a model without one."""
        if self.model.implement is None:
            return np.full(2, np.nan)
        return release_velocity(self.output_times, ball_v, release, self.model.gravity_m_per_s2)

    @cached_property
    def _wobbling_names(self) -> tuple[str, ...]:
        return tuple(w.name for w in self.model.wobbling_masses)

    def _start_notes(self, grf: np.ndarray, displacement: dict, touched: np.ndarray, body_weight_N: float) -> list[str]:
        """What the first sample says against the recorded force there (class docstring)."""
        if self.recorded_start_force_N is None or not np.isfinite(grf[0, 1]):
            return []
        excess = (grf[0, 1] - self.recorded_start_force_N) / body_weight_N
        if not excess > START_FORCE_TOLERANCE_BW:
            return []
        deep = [f"{c.name} {-1e3 * displacement[c.name][0, 1]:.1f} mm" for i, c in enumerate(self.model.contact_points)
                if touched[0, i]]
        heights = self.initial.contact_point_heights_m or {}
        below = [c.name for i, c in enumerate(self.model.contact_points) if touched[0, i] and heights.get(c.name, 0.0) < 0.0]
        # a landmark on the shoe cannot be below the ground: then it is the ground, not a natural length
        cause = (f"the recording's {', '.join(below)} below the ground at contact: check the ground height" if below
                 else "a natural length above the contact point's height at contact")
        return [f"starts compressed ({', '.join(deep)}): {grf[0, 1] / body_weight_N:.2f} BW at the first sample "
                f"against {self.recorded_start_force_N / body_weight_N:.2f} BW {self.start_force_basis} ({cause})"]


def _start_force_N(trial: RecordedTrial, model: ModelDescription) -> float:
    """The first sample's vertical force a run is held to (N): the recorded one; with no
    force recorded, the one the recorded contact points demand over the ground (the
    recording's ``ground.landmarks_start_force_bw``, zero with the foot laid at its
    natural lengths), so that the start note fires on the simulated force alone."""
    recorded = float(trial.grf_N[0, 1])
    if np.isfinite(recorded):
        return recorded
    demand = (trial.metadata or {}).get("ground", {}).get("landmarks_start_force_bw")
    return float(demand or 0.0) * trial.athlete_mass_kg * model.gravity_m_per_s2


#: The interpreter's thread switch interval while a group's threads run, s.
_SWITCH_INTERVAL_S = 2.0e-5


def kernel_threads() -> int:
    """The threads a :class:`SimulatorGroup` runs its tasks on: numba's thread count for
    the calling thread (``NUMBA_NUM_THREADS``, or ``numba.set_num_threads``)."""
    return numba.get_num_threads()


class SimulatorGroup:
    """Simulators of one model variant (a fit's trials) run together: any number of
    (trial, parameter set) tasks, spread over :func:`kernel_threads` threads.

    Each task is the very compiled call of :meth:`Simulator.run` (which releases the
    GIL while it integrates), so a result is bit for bit what a serial run gives,
    whatever the number of threads. Python prepares the next tasks and turns finished
    ones into results while the threads integrate.
    """

    def __init__(self, simulators: Sequence[Simulator]):
        self.simulators = list(simulators)
        if not self.simulators:
            raise ValueError("a simulator group needs at least one simulator")
        first = self.simulators[0]
        for sim in self.simulators[1:]:
            if sim.variant != first.variant or sim.model != first.model:
                raise ValueError("the simulators of a group must share one model and variant")
        self._pool: ThreadPoolExecutor | None = None
        self._pool_threads = 0

    def _executor(self, threads: int) -> ThreadPoolExecutor:
        if self._pool is None or self._pool_threads != threads:
            self.close()
            self._pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="anglesim-kernel")
            self._pool_threads = threads
        return self._pool

    def close(self) -> None:
        """Stop the group's threads (a later run starts them again)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def prepare(self, tasks: Sequence[tuple[int, Mapping[str, float] | np.ndarray, Mapping[str, float] | None]]
                ) -> list[tuple[int, PreparedRun]]:
        """Each task's engine inputs (:meth:`Simulator.prepare`); ``shared`` by name or as
        the shared vector. Tasks that share one ``shared`` object have it checked once.

        Raises
        ------
        ParameterError
            A task's values are refused (as :meth:`Simulator.run` would).
        """
        first = self.simulators[0]
        checked: dict[int, np.ndarray] = {}
        prepared = []
        for index, shared, trial in tasks:
            if id(shared) not in checked:
                checked[id(shared)] = first._shared_vector(shared)
            prepared.append((index, self.simulators[index].prepare(checked[id(shared)], trial)))
        return prepared

    def results(self, prepared: Sequence[tuple], threads: int | None = None,
                then: Callable[[int, Any], Any] | None = None, series: bool = False) -> list[Any]:
        """The results of prepared tasks (:meth:`prepare`), in order, over ``threads``
        threads (:meth:`map`; default :func:`kernel_threads`). ``then(simulator index,
        result)``, where given, is applied to each result on the thread that simulated it,
        and its value is returned instead (a search's score: so that the scoring, too, runs
        on every core). ``series``: make each run's :class:`ScoredSeries` instead of its
        :class:`SimulationResult` (what a score reads, at a fraction of the cost)."""
        for index, p in prepared:
            # tabulated before the threads start, so that they only read the tables (called on
            # one of them, for one point's trials, a new table is made there, under the GIL)
            self.simulators[index]._table(p.substeps)
        return self.map(lambda task: self._task(task[0], task[1], then, series), prepared, threads)

    def map(self, work: Callable[[Any], Any], items: Sequence[Any], threads: int | None = None) -> list[Any]:
        """``[work(item) for item in items]`` on ``threads`` threads (default
        :func:`kernel_threads`), in order; ``work`` runs the group's simulations (whose
        compiled calls release the GIL).

        The calling thread works too, beside ``threads - 1`` of the group's: each takes the
        next item as it finishes one, so that no thread waits for another to hand it work
        or take its results (each hand-over of the GIL wakes the other core: on this
        2-core virtual machine a per-task hand-over to a collecting thread cost 10-15 %).
        The first exception stops the threads and is raised here.
        """
        threads = kernel_threads() if threads is None else threads
        if threads <= 1 or len(items) <= 1:
            return [work(item) for item in items]
        out: list[Any] = [None] * len(items)
        following = itertools.count()  # next() is atomic under the GIL, which a thread holds between items
        failed: list[BaseException] = []

        def worker() -> None:
            for i in following:
                if i >= len(items) or failed:
                    return
                try:
                    out[i] = work(items[i])
                except BaseException as exc:  # re-raised by the calling thread
                    failed.append(exc)
                    return

        pool = self._executor(threads - 1)
        # A thread whose compiled call has ended waits for the GIL while another one runs
        # Python: by default up to 5 ms, six integrations' time. Hand the GIL over within
        # 20 us while the items run (measured: at 0.1 ms the two threads kept 1.5 cores busy).
        interval = sys.getswitchinterval()
        sys.setswitchinterval(min(interval, _SWITCH_INTERVAL_S))
        try:
            helpers = [pool.submit(worker) for _ in range(threads - 1)]
            worker()
            for h in helpers:
                h.result()
        finally:
            sys.setswitchinterval(interval)
        if failed:
            raise failed[0]
        return out

    def _task(self, index: int, run: PreparedRun, then: Callable[[int, Any], Any] | None,
              series: bool = False) -> Any:
        sim = self.simulators[index]
        data = sim._simulate(run)
        result = sim._series(run, data) if series else sim._result(run, data)
        return result if then is None else then(index, result)

    def run(self, tasks: Sequence[tuple[int, Mapping[str, float], Mapping[str, float] | None]],
            threads: int | None = None) -> list[SimulationResult]:
        """Simulate ``tasks``, each ``(simulator index, shared, per-trial)``; one result each,
        bit for bit what that simulator's :meth:`Simulator.run` gives."""
        return self.results(self.prepare(tasks), threads)
