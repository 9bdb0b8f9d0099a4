"""Trials by name: the one resolver of what a user names on the command line or in Python
(the spec's grammar is :class:`anglesim.model.names.TrialSpec`).

- ``reference:N``: the N-th bundled recording of the 3D reference bowler;
- ``synthetic:K``: the engine's own simulation of the synthetic phase with known
  parameters and recording-like noise (:func:`anglesim.simulation.synthetic.synthetic_recording`),
  for checking a fit;
- a path: a lab recording (C3D, TRC or CSV), prepared by :func:`anglesim.recording.trial.prepare_trial`.

Every one of them is a :class:`~anglesim.model.trial.RecordedTrial`, whose
:attr:`~anglesim.model.trial.RecordedTrial.values` are the per-trial values a simulation
starts from.
"""

from __future__ import annotations

from os import PathLike
from typing import Any, Sequence

from anglesim.model.description import ModelDescription, load_model
from anglesim.model.names import TrialSpec
from anglesim.model.trial import RecordedTrial
from anglesim.recording.trial import load_recorded_trial
from anglesim.simulation.synthetic import synthetic_recording


def load_trial(spec_or_path: str | PathLike[str] | TrialSpec, *, model: ModelDescription | None = None,
               **recording_options: Any) -> RecordedTrial:
    """The trial a name stands for (module docstring), as model input and score target.

    Parameters
    ----------
    spec_or_path : str, path or TrialSpec
        ``reference:N``, ``synthetic:K`` or the path of a recording
        (:class:`~anglesim.model.names.TrialSpec`).
    model : ModelDescription, optional
        The model a ``synthetic:K`` trial is simulated with (default: the bundled bowler);
        for a recording, the model whose ``[landmarks]`` and segments it is read with
        (default: the one its options select).
    **recording_options
        :func:`anglesim.recording.trial.prepare_trial`'s keywords (``options``, a
        :class:`~anglesim.recording.read.RecordingOptions`, or ``measurement_file``,
        ``mapping``, ``bowling_arm``...), for a recording.

    Raises
    ------
    ValueError
        A malformed spec (``synthetic:x``, ``reference:0``, named in the message), or a
        recording that cannot be read (``RecordingError``, naming the file, the series and the frame).
    FileNotFoundError
        An absent file.
    """
    spec = TrialSpec.parse(spec_or_path)
    if spec.is_synthetic:
        return synthetic_recording(model if model is not None else load_model(), spec.number)
    return load_recorded_trial(spec, model=model, **recording_options)


def load_trials(specs: Sequence[str | PathLike[str] | TrialSpec], *, model: ModelDescription | None = None,
                **recording_options: Any) -> list[RecordedTrial]:
    """The trials of ``specs`` (:func:`load_trial`); two of the same name are refused.

    ``options`` may be a function of the spec giving each trial its own RecordingOptions
    (a study's per-trial entries).
    """
    options = recording_options.pop("options", None)
    trials = [load_trial(s, model=model, **recording_options,
                         **({} if options is None else {"options": options(str(s)) if callable(options) else options}))
              for s in specs]
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise ValueError(f"a trial is named twice: {', '.join(names)}")
    return trials
