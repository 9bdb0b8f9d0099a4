"""A trial as the simulation sees it: drive, phase, initial conditions, per-trial values.

``load_trial`` resolves what a user names on the command line: ``synthetic`` (the
formula-built phase of :mod:`anglesim.simulation.synthetic`) or a recording turned into
model input by :mod:`anglesim.recording`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from anglesim.model.description import ModelDescription
from anglesim.model.drive import Drive
from anglesim.model.trial import InitialConditions, RecordedTrial
from anglesim.simulation.simulate import DEFAULT_MAX_STEP_S, Simulator
from anglesim.simulation.synthetic import PHASE_S, RELEASE_S, synthetic_drive, synthetic_initial_conditions


@dataclass(frozen=True)
class SimulationTrial:
    """Everything one simulation of a trial needs besides the shared parameters."""

    name: str
    model: ModelDescription
    variant: str
    drive: Drive
    t_start: float
    t_end: float
    initial: InitialConditions
    output_interval_s: float
    per_trial: Mapping[str, float] = field(default_factory=dict)

    def simulator(self, max_step_s: float = DEFAULT_MAX_STEP_S) -> Simulator:
        """A :class:`Simulator` for this trial (tabulates the shape once)."""
        return Simulator(self.model, self.variant, self.drive, self.t_start, self.t_end, self.initial,
                         self.output_interval_s, max_step_s=max_step_s)


def synthetic_trial(model: ModelDescription, variant: str, shared: Mapping[str, float],
                    output_rate_hz: float | None = None) -> SimulationTrial:
    """The synthetic phase, placed so that the front foot lands 4 mm after the start."""
    drive = synthetic_drive(model)
    natural = {c.name: shared[f"{c.name}.natural_length"] for c in model.contact_points}
    ic = synthetic_initial_conditions(model, variant, drive, natural)
    rate = output_rate_hz or 300.0
    return SimulationTrial("synthetic", model, variant, drive, 0.0, PHASE_S, ic, 1.0 / rate,
                           {"initial_com_velocity_x": ic.com_velocity_m_per_s[0],
                            "initial_com_velocity_y": ic.com_velocity_m_per_s[1],
                            "initial_trunk_angular_velocity": ic.trunk_angular_velocity_rad_per_s,
                            "ball_release_time": RELEASE_S})


def recorded_trial(recorded: RecordedTrial, model: ModelDescription, variant: str,
                   output_rate_hz: float | None = None) -> SimulationTrial:
    """A recording's trial, with its recorded per-trial values (release time, initial
    velocities) as the starting point a fit adjusts."""
    interval = recorded.frame_interval_s if output_rate_hz is None else 1.0 / output_rate_hz
    v = recorded.initial.com_velocity_m_per_s
    return SimulationTrial(recorded.name, model, variant, recorded.drive, recorded.t_start, recorded.t_end,
                           recorded.initial, interval,
                           {"initial_com_velocity_x": float(v[0]), "initial_com_velocity_y": float(v[1]),
                            "initial_trunk_angular_velocity": recorded.initial.trunk_angular_velocity_rad_per_s,
                            "ball_release_time": recorded.ball_release_time_s})


def load_trial(spec: str, model: ModelDescription, variant: str, shared: Mapping[str, float],
               output_rate_hz: float | None = None, **recording_options: Any) -> SimulationTrial:
    """Resolve a trial named on the command line: ``synthetic``, ``reference:N`` or a C3D path
    (prepared with ``recording_options``, :func:`anglesim.recording.trial.prepare_trial`'s keywords).

    Raises
    ------
    ValueError
        For a name that is none of these, or a recording that cannot be read
        (``RecordingError``, naming the file, the series and the frame).
    """
    if spec == "synthetic":
        return synthetic_trial(model, variant, shared, output_rate_hz)
    from anglesim.recording.trial import load_recorded_trial

    return recorded_trial(load_recorded_trial(spec, **recording_options), model, variant, output_rate_hz)
