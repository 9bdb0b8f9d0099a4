"""Preparing a recorded trial, step by step: read -> events -> checks -> plane -> ground ->
splines -> targets (:func:`anglesim.recording.trial.prepare_trial` runs them in order).

Each step is a module with one public function of the :class:`Preparation` it is given,
which it reads and adds to; the metadata a step writes (the trial's ``metadata``) is
written by that step, under the names it owns:

=========  =================================================================================
step       writes
=========  =================================================================================
read       ``body``, ``measurement_file``, ``mass_check``, ``model``, ``bowling_arm``,
           ``front_foot``, ``vertical_axis``, ``vertical_axis_source``, ``rate_hz``,
           ``n_frames``, ``plates``, ``plate_rate_hz``, ``file_events``, ``height_m``,
           ``landmark_layout``, ``options``
events     ``contact_frame``, ``release_frame``, ``end_frame``, ``force_onset_s``,
           ``hand_length_m``, ``events_from``
checks     ``front_foot_check``, ``stature_estimate_m``, ``stature_check``,
           ``segment_lengths_m``, ``segment_lengths_outside_phase``
plane      ``spline_window_frames``, ``plane``, ``mid_hip_plane_angle_deg``
ground     ``plane`` (at the ground), ``rear_foot``
splines    (the spline report, the trial's ``spline_report``)
targets    ``ground`` (with the first sample's force), ``ball_release_velocity_from``,
           ``mass_centre_against_plate``, ``landmarks_m``, ``score_components_omitted``,
           ``options``
=========  =================================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from anglesim.model.description import ModelDescription

from ..body import Body
from ..plane import Layout, MovementPlane
from ..read import RecordingOptions
from ..series import ForceSeries, Recording
from ..splines import QuinticSeries

__all__ = ["Phase", "Preparation", "Settings"]


@dataclass(frozen=True)
class Settings:
    """How a trial is prepared (:func:`anglesim.recording.trial.prepare_trial`'s keywords)."""

    phase_after_release_frames: int = 10
    spline_margin_frames: int = 15
    mass_tolerance: float = 0.05
    on_mass_mismatch: str = "warn"
    spline_error_scale: float = 1.0


@dataclass(frozen=True)
class Phase:
    """The simulated phase: frames of contact, release and end (release + the frames of the
    ball's release velocity), and the force onset (s)."""

    contact: int
    release: int
    end: int
    onset_s: float


@dataclass
class Preparation:
    """What the steps pass on. Filled in step order; a step reads only what an earlier one wrote."""

    options: RecordingOptions
    settings: Settings
    metadata: dict[str, Any] = field(default_factory=dict)
    # read
    recording: Recording = None  # type: ignore[assignment]
    model: ModelDescription = None  # type: ignore[assignment]
    layout: Layout = None  # type: ignore[assignment]
    body: Body = None  # type: ignore[assignment]
    names: list[str] = field(default_factory=list)
    ball: str | None = None
    total: ForceSeries | None = None
    up: np.ndarray = field(default_factory=lambda: np.zeros(3))
    labels: dict[str, str] = field(default_factory=dict)
    labels_source: Any = None
    # events
    given: dict[str, float] = field(default_factory=dict)
    origin: dict[str, str] = field(default_factory=dict)
    contact: int = 0
    onset_s: float = 0.0
    phase: Phase = None  # type: ignore[assignment]
    # plane
    lo: int = 0
    hi: int = 0
    window: dict[str, np.ndarray] = field(default_factory=dict)
    plane: MovementPlane = None  # type: ignore[assignment]
    # ground
    ground_m: float = 0.0
    ground_from: str = ""
    projected: dict[str, np.ndarray] = field(default_factory=dict)
    at_contact: dict[str, float] = field(default_factory=dict)
    # splines
    window_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fits: dict[str, QuinticSeries] = field(default_factory=dict)
    trunk: np.ndarray = field(default_factory=lambda: np.zeros(0))
    com: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    extra: dict[str, QuinticSeries] = field(default_factory=dict)
    spline_report: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def source(self):  # noqa: ANN201 - Path or None
        """The recording's file."""
        return self.recording.source

    @property
    def in_phase(self) -> slice:
        """The simulated phase's frames in the spline window."""
        return slice(self.phase.contact - self.lo, self.phase.end - self.lo + 1)

    @property
    def arm(self) -> str:
        return str(self.model.metadata.get("bowling_arm", "right"))

    @property
    def foot(self) -> str:
        return str(self.model.metadata.get("front_foot", "left"))

    @property
    def tolerance(self) -> dict[str, float]:
        """The segment-length tolerance given, as the checks' keyword."""
        value = self.options.segment_length_tolerance
        return {} if value is None else {"tolerance": float(value)}
