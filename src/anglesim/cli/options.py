"""What the commands share: exit codes, ``--quiet``, the recording options and the model.

A command adds the options it needs to its own subparser (:func:`add_recording_options`,
:func:`add_model_options`) and turns the parsed arguments into model input with
:func:`model_from_args` and :func:`trial_from_args`. An option that every recording
needs is added here once, so every command that reads a recording takes it.
"""

from __future__ import annotations

import argparse
from typing import Any, Sequence

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

#: The optional extras (``pip install 'anglesim[EXTRA]'``) by the top-level module they bring.
EXTRAS = {"mujoco": "reference", "dask": "cluster", "distributed": "cluster", "cma": "optimizers"}

VARIANT_CHOICES = ("PM", "HM", "TM")


def add_quiet_option(parser: argparse.ArgumentParser, what: str = "print nothing but errors") -> None:
    """``--quiet``: every command has it."""
    parser.add_argument("--quiet", action="store_true", help=what)


def add_recording_options(parser: argparse.ArgumentParser) -> None:
    """The options that say how a recording becomes model input (and which athlete it is).

    They are read back by :func:`recording_options`; a new option of
    :func:`anglesim.recording.trial.prepare_trial` is added here and there, once.
    """
    parser.add_argument("--measurements", metavar="F", default=None,
                        help="the athlete's Yeadon measurement file (default: the bundled athlete's)")
    parser.add_argument("--mapping", metavar="M", default=None,
                        help="joint-centre mapping TOML of the lab's labels (default: anglesim-default.toml)")
    parser.add_argument("--bowling-arm", default="right", choices=["right", "left"],
                        help="the arm that carries the ball (default right)")


def recording_options(args: argparse.Namespace) -> dict[str, Any]:
    """The parsed recording options as :func:`anglesim.recording.trial.prepare_trial`'s keywords."""
    return {"measurement_file": args.measurements, "mapping": args.mapping, "bowling_arm": args.bowling_arm}


def add_model_options(parser: argparse.ArgumentParser, variants: Sequence[str] = VARIANT_CHOICES) -> None:
    """``--model`` and ``--variant`` (the athlete's measurements are a recording option)."""
    parser.add_argument("--model", default=None,
                        help="model description TOML (default: the athlete's, from --measurements; "
                             "else the bundled fast bowler)")
    parser.add_argument("--variant", default="TM", choices=list(variants), help="model variant (default TM)")


def model_from_args(args: argparse.Namespace, trials: Sequence[str] = ()):  # noqa: ANN201
    """The model the parsed arguments select (:func:`anglesim.recording.athlete.select_model`)."""
    from anglesim.recording.athlete import select_model

    return select_model(args.model, args.measurements, trials, bowling_arm=args.bowling_arm)


def trial_from_args(args: argparse.Namespace, spec: str, model: Any):  # noqa: ANN201
    """The recorded trial ``spec`` names (``reference:N``, ``synthetic:K`` or a file),
    prepared with the parsed recording options."""
    from anglesim.simulation.trials import load_trial

    return load_trial(spec, model=model, **recording_options(args))


def trials_from_args(args: argparse.Namespace, specs: Sequence[str], model: Any) -> list:
    """The trials of ``specs`` (:func:`trial_from_args`), each named once."""
    from anglesim.simulation.trials import load_trials

    return load_trials(specs, model=model, **recording_options(args))


def missing_extra(error: ModuleNotFoundError) -> str | None:
    """What to install for a module of an optional extra that is absent, else None."""
    top = (error.name or "").split(".", 1)[0]
    if top not in EXTRAS:
        return None
    return f"this needs the optional package {top!r}, which is not installed: pip install 'anglesim[{EXTRAS[top]}]'"
