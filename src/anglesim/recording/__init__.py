"""From a motion-capture recording to model input (SPEC §3).

The short way: ``prepare_trial("delivery.c3d", "athlete_measurements.txt")`` gives a
:class:`~anglesim.model.trial.RecordedTrial` (drive, phase, initial conditions, recorded
targets) and ``athlete_model("athlete_measurements.txt")`` the matching model
description. The steps are public too, one module each: ``c3d``/``tables`` (reading),
``mapping`` (joint-centre names), ``series`` (the time-series containers), ``events``,
``plane`` (projection and drive channels), ``splines``, ``inertia`` (Yeadon segments),
``athlete``, ``trial`` and ``inspect`` (what ``anglesim inspect`` reports).
"""

from importlib import import_module
from typing import Any

# Public name -> submodule. Imported on first use, so that importing one step (say
# ``anglesim.recording.c3d``) does not import every other (yeadon, scipy.interpolate).
_EXPORTS = {
    "athlete_model": "athlete", "regenerate_bundled_model": "athlete", "write_model": "athlete",
    "model_for": "athlete", "body_for": "body", "Layout": "plane",
    "RecordingOptions": "read", "read_recording": "read", "recording_report": "trial",
    "read_c3d": "c3d",
    "RecordingError": "errors",
    "ball_release": "events", "ball_release_velocity": "events", "front_foot_contact": "events",
    "WOBBLING_MASS_FRACTIONS": "inertia", "planar_segments": "inertia", "whole_body_mass_centre": "inertia",
    "default_mapping": "mapping", "load_mapping": "mapping",
    "drive_channels": "plane", "movement_plane": "plane", "project": "plane", "trunk_orientation": "plane",
    "ForceSeries": "series", "PointSeries": "series", "Recording": "series", "total_grf": "series",
    "SplineDrive": "splines", "error_estimate": "splines", "fit_many": "splines",
    "read_joint_centre_csv": "tables", "read_mot": "tables", "read_trc": "tables",
    "load_recorded_trial": "trial", "prepare_trial": "trial", "reference_trials": "trial",
}


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


__all__ = [
    "ForceSeries",
    "Layout",
    "RecordingOptions",
    "PointSeries",
    "Recording",
    "RecordingError",
    "SplineDrive",
    "WOBBLING_MASS_FRACTIONS",
    "athlete_model",
    "ball_release",
    "body_for",
    "ball_release_velocity",
    "default_mapping",
    "drive_channels",
    "error_estimate",
    "fit_many",
    "front_foot_contact",
    "load_mapping",
    "load_recorded_trial",
    "model_for",
    "movement_plane",
    "planar_segments",
    "prepare_trial",
    "project",
    "read_c3d",
    "read_joint_centre_csv",
    "read_mot",
    "read_recording",
    "read_trc",
    "recording_report",
    "reference_trials",
    "regenerate_bundled_model",
    "total_grf",
    "trunk_orientation",
    "whole_body_mass_centre",
    "write_model",
]
