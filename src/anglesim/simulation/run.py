"""One trial simulated, as a user meets it: :func:`simulate` and its :class:`Simulation`.

``simulate(model, trial, "TM", parameters="paper")`` builds the trial's
:class:`~anglesim.simulation.simulate.Simulator` (its per-trial values default to the
recorded ones, the ball release time included), runs it once and returns a
:class:`Simulation`: the result's time histories, its status and message, the figures a
biomechanist asks for first, and its files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from anglesim.files import atomic_write_text
from anglesim.model.activations import ActivationSet, load_activations
from anglesim.model.description import ModelDescription
from anglesim.model.strength import DEFAULT_STRENGTH, Strength
from anglesim.model.parameters import check_shared, load_parameters, paper_parameters
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.model.release_time import check_release_time
from anglesim.simulation.output import summary, timeseries_columns, timeseries_csv, write_result
from anglesim.simulation.simulate import DEFAULT_MAX_STEP_S, SimulationResult, Simulator
from anglesim.simulation.torque import TorqueSimulator


@dataclass(frozen=True)
class Simulation:
    """A simulated trial: the result, the simulator that made it and what it was given.

    Attributes
    ----------
    result : SimulationResult
        The time histories (global frame, SI), status and message (a
        :class:`~anglesim.simulation.torque.TorqueSimulationResult` for a torque-driven model).
    simulator : Simulator or TorqueSimulator
        For further runs of the same trial, and for the joint moments of the files.
    parameters : dict
        The shared viscoelastic parameters simulated.
    values : TrialValues
        The per-trial values simulated (initial velocities, release time).
    trial_name : str
        The recorded trial's name (:attr:`~anglesim.model.trial.RecordedTrial.name`).
    """

    result: SimulationResult
    simulator: Simulator | TorqueSimulator
    parameters: dict[str, float]
    values: TrialValues
    trial_name: str

    @property
    def success(self) -> bool:
        """True when the run completed (did not diverge)."""
        return self.result.success

    @property
    def status(self) -> int:
        """``COMPLETED`` (0) or ``DIVERGED`` (1): :mod:`anglesim.status`."""
        return self.result.status

    @property
    def message(self) -> str:
        """What happened, in words ("completed", "diverged at t = ... s")."""
        return self.result.message

    @property
    def body_weight_N(self) -> float:
        """The athlete's weight, N: the unit of the ``_bw`` figures."""
        return self.result.athlete_mass_kg * self.simulator.model.gravity_m_per_s2

    @property
    def peak_vertical_force_bw(self) -> float:
        """The peak vertical ground reaction force, body weights (NaN for a diverged run)."""
        fy = self.result.grf_N[:, 1]
        return float(np.nanmax(fy)) / self.body_weight_N if np.isfinite(fy).any() else math.nan

    @property
    def ball_release_velocity(self) -> np.ndarray:
        """The ball's velocity at release, (2,) m/s, global (NaN where not released)."""
        return self.result.ball_release_velocity_m_per_s

    @property
    def ball_release_speed(self) -> float:
        """Its magnitude, m/s."""
        return float(np.hypot(*self.ball_release_velocity))

    def columns(self) -> dict[str, np.ndarray]:
        """The time histories as named columns, units in the names (``timeseries.csv``)."""
        return timeseries_columns(self.simulator, self.result)

    def summary(self) -> dict[str, Any]:
        """The key figures, JSON-ready, units in the keys (``summary.json``)."""
        return summary(self.simulator, self.result, {"trial": self.trial_name})

    def to_csv(self, path: str | PathLike[str]) -> Path:
        """Write :meth:`columns` as CSV (written whole or not at all); return the path."""
        path = Path(path)
        atomic_write_text(path, timeseries_csv(self.simulator, self.result))
        return path

    def write(self, folder: str | PathLike[str], extra: Mapping[str, Any] | None = None) -> dict[str, Path]:
        """``timeseries.csv`` and ``summary.json`` in ``folder``; return their paths."""
        return write_result(self.simulator, self.result, folder, {"trial": self.trial_name, **(extra or {})})


def shared_parameters(model: ModelDescription, variant: str,
                      parameters: str | PathLike[str] | Mapping[str, float]) -> dict[str, float]:
    """The shared parameters meant by ``"paper"`` (Table 2 of the variant), a TOML file, or
    a mapping, checked against the model (a missing or unknown name is refused)."""
    if isinstance(parameters, Mapping):
        return check_shared(model, parameters)
    if str(parameters) == "paper":
        return check_shared(model, paper_parameters(variant), where=f"Table 2 of {variant}")
    return check_shared(model, load_parameters(parameters), where=str(parameters))


def simulate(model: ModelDescription, trial: RecordedTrial, variant: str = "TM", *,
             parameters: str | PathLike[str] | Mapping[str, float] = "paper",
             values: Mapping[str, float] | None = None, output_interval_s: float | None = None,
             max_step_s: float = DEFAULT_MAX_STEP_S,
             activations: ActivationSet | str | PathLike[str] | None = None,
             strength: str | PathLike[str] | Strength = DEFAULT_STRENGTH) -> Simulation:
    """Simulate one trial for one model variant and one parameter set.

    A model with torque-driven joints (``drive = "torque"``, or those an activation set
    names in its ``torque_driven``) is simulated by a
    :class:`~anglesim.simulation.torque.TorqueSimulator` with ``activations``.

    Parameters
    ----------
    model : ModelDescription
    trial : RecordedTrial
        From :func:`anglesim.simulation.trials.load_trial` (``reference:N``, a file...).
    variant : {"PM", "HM", "TM"}
    parameters : "paper", path or mapping
        The shared viscoelastic parameters (:func:`shared_parameters`).
    values : TrialValues or mapping, optional
        Per-trial values (some or all, by name) instead of the recorded ones.
    output_interval_s : float, optional
        Spacing of the output samples, s (default: the recording's frame interval).
    max_step_s : float
        Largest integration step, s.
    activations : ActivationSet or path, optional
        The torque generators' activations (``anglesim.model.activations``; a TOML file).
    strength : str, path or Strength
        The generators' strength preset (``anglesim.model.strength``).

    Raises
    ------
    anglesim.recording.trial.ReleaseTimeError
        A ``ball_release_time`` in ``values`` outside the trial's simulated phase (``math.inf``,
        held throughout, is let through).
    """
    if activations is not None and not isinstance(activations, ActivationSet):
        activations = load_activations(activations)
    driven = activations.torque_driven if activations is not None else ()
    if activations is not None or any(j.drive == "torque" for j in model.joints):
        tsim = TorqueSimulator.for_trial(model, variant, trial, torque_driven=driven, strength=strength,
                                         output_interval_s=output_interval_s, max_step_s=max_step_s)
        shared = shared_parameters(tsim.model, variant, parameters)
        chosen = tsim.angle.trial_values(values)
        if values is not None and "ball_release_time" in values and model.implement is not None:
            check_release_time(trial, chosen.ball_release_time, "values['ball_release_time']")
        return Simulation(tsim.run(activations, shared, chosen), tsim, shared, chosen, trial.name)
    sim = Simulator.for_trial(model, variant, trial, output_interval_s=output_interval_s, max_step_s=max_step_s)
    shared = shared_parameters(model, variant, parameters)
    chosen = sim.trial_values(values)
    if values is not None and "ball_release_time" in values and model.implement is not None:
        # outside the phase the ball would be held throughout or let go before contact (as the commands refuse)
        check_release_time(trial, chosen.ball_release_time, "values['ball_release_time']")
    return Simulation(sim.run(shared, chosen), sim, shared, chosen, trial.name)
