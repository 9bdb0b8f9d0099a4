"""Trials named on the command line, as model input for fits.

- ``synthetic:K``: the engine's own simulation with known parameters
  (:func:`anglesim.simulation.synthetic.synthetic_recording`), for checking a fit;
- ``reference:N``: the N-th bundled recording of the 3D reference bowler;
- a path to a C3D file: a lab recording, through :mod:`anglesim.recording`.
"""

from __future__ import annotations

from typing import Any, Sequence

from anglesim.model.description import ModelDescription
from anglesim.model.trial import RecordedTrial
from anglesim.simulation.synthetic import synthetic_recording


def resolve_trial(spec: str, model: ModelDescription, **recording_options: Any) -> RecordedTrial:
    """One trial from its command-line name (see the module docstring); a recording is
    prepared with ``recording_options`` (:func:`anglesim.recording.trial.prepare_trial`'s
    keywords: ``measurement_file``, ``mapping``, ``bowling_arm``, ...)."""
    if spec.startswith("synthetic:"):
        try:
            index = int(spec.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"{spec!r}: a synthetic trial is named synthetic:1, synthetic:2, ...") from None
        return synthetic_recording(model, index)
    from anglesim.recording.trial import load_recorded_trial

    return load_recorded_trial(spec, **recording_options)


def resolve_trials(specs: Sequence[str], model: ModelDescription, **recording_options: Any) -> list[RecordedTrial]:
    """The trials of ``specs`` (:func:`resolve_trial`), each named once."""
    trials = [resolve_trial(s, model, **recording_options) for s in specs]
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise ValueError(f"a trial is named twice: {', '.join(names)}")
    return trials
