"""Model input of one trial: what a recording gives a simulation and a score.

The recording pipeline (``anglesim.recording``) builds a :class:`RecordedTrial`; the
simulation needs its drive, phase and :class:`InitialConditions`; the score compares a
simulation with its recorded histories and release values. Global planar frame
(X forward, Y up), SI units, times in the drive's time base (s from the first frame of
the file).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from anglesim.model.drive import Drive


@dataclass(frozen=True)
class InitialConditions:
    """The initial state of a trial (SPEC §4), all at the first simulated instant.

    Attributes
    ----------
    com_position_m : (2,) athlete mass centre (segments and wobbling masses), global, m
    com_velocity_m_per_s : (2,) its velocity, m/s
    trunk_orientation_rad : float
    trunk_angular_velocity_rad_per_s : float
    contact_point_heights_m : mapping, optional
        The recorded height over the ground of each contact point (by the model's contact
        names) at the first instant, m. Where given, a simulation places the model
        vertically by its front foot rather than by ``com_position_m``'s height (see
        ``anglesim.simulation.simulate.Simulator``).
    """

    com_position_m: tuple[float, float]
    com_velocity_m_per_s: tuple[float, float]
    trunk_orientation_rad: float
    trunk_angular_velocity_rad_per_s: float
    contact_point_heights_m: Mapping[str, float] | None = None


#: A simulation of a recorded trial whose first sample carries more vertical force than
#: the recording's by more than this (body weights) says that it starts compressed, and
#: which points (``anglesim.simulation.simulate``); the recording words its own
#: ``GroundWarning`` on the same basis (``anglesim.recording.trial``).
START_FORCE_TOLERANCE_BW = 0.5


def contact_point_heights(model: Any, segment_landmarks: Mapping[str, Sequence[str]],
                          points: Mapping[str, np.ndarray], frame: int) -> dict[str, float] | None:
    """Height (m, the plane's Y) of each of ``model``'s contact points at a frame of the
    landmark histories ``points`` (name -> (n, 2)); None if a landmark is missing.

    A point ``[along, across]`` of a segment is ``P + along e + across n``, with ``e`` the
    unit vector from its proximal to its distal landmark (``segment_landmarks``) and ``n``
    the anticlockwise normal. The recording places the ground and the simulation starts
    the foot with this one rule.
    """
    heights = {}
    for contact in model.contact_points:
        proximal, distal = segment_landmarks.get(contact.segment, (None, None))
        if proximal not in points or distal not in points:
            return None
        p, d = np.asarray(points[proximal][frame], dtype=float), np.asarray(points[distal][frame], dtype=float)
        e = (d - p) / np.linalg.norm(d - p)
        n = np.array([-e[1], e[0]])
        along, across = model.segments[contact.segment].points[contact.point]
        heights[contact.name] = float((p + along * e + across * n)[1])
    return heights


@dataclass(frozen=True)
class TrialValues(Mapping[str, float]):
    """A trial's own four values, which a fit adjusts and a simulation starts from.

    They default to the recorded ones (:attr:`RecordedTrial.values`). The object is also a
    read-only mapping by these names, which are the names of the per-trial parameters in
    bounds and parameter files.

    Attributes
    ----------
    initial_com_velocity_x, initial_com_velocity_y : float
        The athlete's mass-centre velocity at the first simulated instant, m/s.
    initial_trunk_angular_velocity : float
        The trunk's angular velocity then, rad/s.
    ball_release_time : float
        When the hand lets the ball go, s in the drive's time base (``inf``: held
        throughout).
    """

    initial_com_velocity_x: float
    initial_com_velocity_y: float
    initial_trunk_angular_velocity: float
    ball_release_time: float

    def __getitem__(self, name: str) -> float:
        if name not in TRIAL_VALUE_NAMES:
            raise KeyError(name)
        return getattr(self, name)

    def __iter__(self) -> Iterator[str]:
        return iter(TRIAL_VALUE_NAMES)

    def __len__(self) -> int:
        return len(TRIAL_VALUE_NAMES)

    def with_changes(self, changes: Mapping[str, float] | None) -> "TrialValues":
        """These values with some of them replaced (by name); an unknown name is refused.

        Raises
        ------
        KeyError
            Naming the value that is not one of the four.
        """
        changes = dict(changes or {})
        unknown = sorted(set(changes) - set(TRIAL_VALUE_NAMES))
        if unknown:
            raise KeyError(f"unknown per-trial value(s) {', '.join(map(repr, unknown))}: "
                           f"the values are {', '.join(TRIAL_VALUE_NAMES)}")
        return replace(self, **{k: float(v) for k, v in changes.items()})

    @classmethod
    def starting_from(cls, initial: InitialConditions, ball_release_time: float = math.inf) -> "TrialValues":
        """The values that the initial conditions (and a release time, s) give."""
        v = initial.com_velocity_m_per_s
        return cls(float(v[0]), float(v[1]), float(initial.trunk_angular_velocity_rad_per_s),
                   float(ball_release_time))


TRIAL_VALUE_NAMES = tuple(f.name for f in fields(TrialValues))


@dataclass(frozen=True)
class RecordedTrial:
    """One recorded trial as model input and as the target of a score.

    Attributes
    ----------
    name, source : str
        A short name (``trial03``) and the file it came from.
    drive : Drive
        Every channel of the model's richest variant (TM), quintic splines of the recording.
    t_start, t_end : float
        The simulated phase: front-foot contact to the end of the ball-release window, s.
    frame_interval_s : float
        The recording's frame interval, s (the simulation samples at these times).
    initial : InitialConditions
        From the recording (the velocities are starting values; a fit adjusts them).
    times_s : (n,) frame times of the phase
    grf_N : (n, 2) recorded ground reaction force (horizontal along the plane, vertical)
    trunk_orientation_rad : (n,)
    com_position_m, com_velocity_m_per_s : (n, 2)
    ball_release_time_s : float
    ball_release_velocity_m_per_s : (2,) mean over the ten frames after release
    com_velocity_at_release_m_per_s : (2,)
    athlete_mass_kg : float
    projected_points : dict joint-centre name -> (n, 2), for figures
    events : dict event name -> time, s
    spline_report : dict channel -> {"error": ..., "residual_rms": ...} in channel units
    """

    name: str
    source: str
    drive: Drive
    t_start: float
    t_end: float
    frame_interval_s: float
    initial: InitialConditions
    times_s: np.ndarray
    grf_N: np.ndarray
    trunk_orientation_rad: np.ndarray
    com_position_m: np.ndarray
    com_velocity_m_per_s: np.ndarray
    ball_release_time_s: float
    ball_release_velocity_m_per_s: np.ndarray
    com_velocity_at_release_m_per_s: np.ndarray
    athlete_mass_kg: float
    projected_points: Mapping[str, np.ndarray] = field(default_factory=dict)
    events: Mapping[str, float] = field(default_factory=dict)
    spline_report: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    metadata: Mapping[str, Any] = field(default_factory=dict)

    @property
    def values(self) -> TrialValues:
        """The trial's own four values as recorded: where a simulation and a fit start."""
        return TrialValues.starting_from(self.initial, self.ball_release_time_s)

    @property
    def is_synthetic(self) -> bool:
        """True for the engine's own ``synthetic:K`` trial: no recording behind it."""
        return bool((self.metadata or {}).get("synthetic", False))
