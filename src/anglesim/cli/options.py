"""What the commands share: exit codes, ``--quiet``, the recording options and the model.

A command adds the options it needs to its own subparser (:func:`add_recording_options`,
:func:`add_model_options`) and turns the parsed arguments into model input with
:func:`model_from_args` and :func:`trial_from_args`. An option that every recording
needs is added here once, so every command that reads a recording takes it.
"""

from __future__ import annotations

import argparse
import math
from typing import Any, Sequence

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

#: The optional extras (``pip install 'anglesim[EXTRA]'``) by the top-level module they bring.
EXTRAS = {"mujoco": "reference", "dask": "cluster", "distributed": "cluster", "cma": "optimizers"}

VARIANT_CHOICES = ("PM", "HM", "TM")


def positive_int(text: str) -> int:
    """An argparse type: a whole number of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not allowed: at least 1")
    return value


def _float(text: str, positive: bool) -> float:
    """A finite number from an option's text (greater than 0 where ``positive``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or (positive and value <= 0):
        raise argparse.ArgumentTypeError(
            f"{value} is not allowed: a finite number{' greater than 0' if positive else ''}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number greater than 0."""
    return _float(text, positive=True)


def finite_float(text: str) -> float:
    """An argparse type: a finite number."""
    return _float(text, positive=False)


def add_output_option(parser: argparse.ArgumentParser, default: str) -> None:
    """``--out``: the output folder, created and checked writable before any work."""
    parser.add_argument("--out", default=default, help=f"output folder (default ./{default}); made and checked "
                                                       "writable before any work starts")


def prepare_output(args: argparse.Namespace) -> None:
    """Create ``args.out`` and prove it writable (bad input, exit 2, if it is not)."""
    from anglesim.files import prepare_output as prepare

    prepare(args.out, "--out")


def add_search_run_options(parser: argparse.ArgumentParser, *, optimiser: str | None = None, seed: int | None = None,
                           restarts: int | None | bool = None, restarts_help: str = "independent searches",
                           resume_help: str = "continue from the checkpoints in the output folder") -> None:
    """How a command's searches run, the options of ``fit``, ``evaluate``, ``study``,
    ``match`` and ``optimise`` alike: ``--optimiser``, ``--seed``, ``--restarts`` and
    ``--workers`` (unless ``restarts`` is False), ``--scheduler``, ``--resume``. A default
    of None leaves the choice to the command's config or budget."""
    parser.add_argument("--optimiser", default=optimiser, choices=["annealing", "cma-es"],
                        help="simulated annealing (Corana et al. 1987) or CMA-ES"
                             + (f" (default {optimiser})" if optimiser else " (default: the budget's)"))
    parser.add_argument("--seed", type=int, default=seed,
                        help=f"random seed (default {seed})" if seed is not None else "random seed (default: the config's)")
    if restarts is not False:
        parser.add_argument("--restarts", type=positive_int, default=restarts, help=restarts_help)
        parser.add_argument("--workers", type=positive_int, default=None, help="local processes (default: one per restart)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786): run the searches there")
    parser.add_argument("--resume", action="store_true", help=resume_help)


def add_quiet_option(parser: argparse.ArgumentParser, what: str = "print nothing but errors") -> None:
    """``--quiet``: every command has it."""
    parser.add_argument("--quiet", action="store_true", help=what)


def add_recording_options(parser: argparse.ArgumentParser) -> None:
    """The options that say how a recording becomes model input (and which athlete it is).

    They are read back by :func:`recording_options` into one
    :class:`anglesim.recording.read.RecordingOptions`; a new option of the recording side is
    added here and there, once, and every command that takes a recording (``inspect``,
    ``simulate``, ``fit``, ``evaluate``) has it. A study's per-trial entries take the same
    names (``docs/recordings.md``).
    """
    g = parser.add_argument_group("recording", "how a lab's recording becomes model input (docs/recordings.md)")
    g.add_argument("--format", choices=["c3d", "trc", "csv"], default=None,
                   help="the recording's format (default: from the extension)")
    g.add_argument("--forces", metavar="FILE", default=None,
                   help="ground reactions in a separate file (OpenSim .mot, or .csv with the same columns)")
    g.add_argument("--mapping", metavar="M", default=None,
                   help="TOML mapping of the lab's labels (and event labels) to landmarks "
                        "(default for C3D: anglesim-default.toml; TRC/CSV: the labels are the landmarks)")
    g.add_argument("--vertical-axis", choices=["x", "y", "z"], default=None,
                   help="the lab's vertical axis (default: the mapping's, the file's, or found from the plates)")
    g.add_argument("--events", metavar="FILE", default=None,
                   help="events CSV 'event,time_s' (front_foot_contact, ball_release, or the mapping's labels); "
                        "default: the C3D EVENT group, else the rules (25 N, hand length)")
    g.add_argument("--front-foot", choices=["left", "right"], default=None,
                   help="the foot that lands (default: the model's, left)")
    g.add_argument("--bowling-arm", choices=["left", "right"], default=None,
                   help="the arm that carries the ball (default: the model's, right); the model is mirrored")
    ball = g.add_mutually_exclusive_group()
    ball.add_argument("--ball-release-velocity", metavar="VX,VY", default=None,
                      help="the ball's release velocity in the movement plane (forward, up), m/s, "
                           "for a recording without a ball marker")
    ball.add_argument("--ball-speed", metavar="M_PER_S", type=float, default=None,
                      help="the ball's release speed, m/s (its direction: the hand's at release)")
    g.add_argument("--plane-direction", metavar="DX,DY[,DZ]", default=None,
                   help="the direction of movement in the lab frame (default: the mass centre's path)")
    g.add_argument("--ground-height", metavar="M", type=float, default=None,
                   help="the ground's height on the vertical axis, m (default: the plate's surface, "
                        "else the front foot at contact)")
    g.add_argument("--mass-kg", type=float, default=None,
                   help="the athlete's mass: with --height-m, the bundled body scaled (an approximation)")
    g.add_argument("--height-m", type=float, default=None, help="the athlete's height, m (with --mass-kg)")
    g.add_argument("--measurements", metavar="F", default=None,
                   help="the athlete's Yeadon measurement file (default: the bundled athlete's)")
    g.add_argument("--segment-length-tolerance", metavar="FRACTION", type=float, default=None,
                   help="largest relative change of a rigid segment's length before the recording is refused "
                        "(default 0.10, or 20 mm; more for skin markers used as joint centres)")


_RECORDING_OPTIONS = ("format", "forces", "mapping", "vertical_axis", "events", "front_foot", "bowling_arm",
                      "ball_release_velocity", "ball_speed", "plane_direction", "ground_height", "mass_kg",
                      "height_m", "measurements", "segment_length_tolerance")


def recording_options(args: argparse.Namespace) -> dict[str, Any]:
    """The parsed recording options as the keyword ``options`` of
    :func:`anglesim.recording.trial.prepare_trial` (a RecordingOptions)."""
    from anglesim.recording.read import RecordingOptions

    values = {name: getattr(args, name, None) for name in _RECORDING_OPTIONS}
    values["model"] = getattr(args, "model", None)
    return {"options": RecordingOptions(**values)}


def add_model_options(parser: argparse.ArgumentParser, variants: Sequence[str] = VARIANT_CHOICES) -> None:
    """``--model`` and ``--variant`` (the athlete's measurements are a recording option)."""
    parser.add_argument("--model", default=None,
                        help="model description TOML (default: the athlete's, from --measurements; "
                             "else the bundled fast bowler)")
    parser.add_argument("--variant", default="TM", choices=list(variants), help="model variant (default TM)")


def body_from_recordings(args: argparse.Namespace, specs: Sequence[str]) -> None:
    """Without ``--measurements``, ``--mass-kg``/``--height-m`` or ``--model``, the first C3D
    trial's ``PROCESSING:Bodymass`` and ``Height`` scale the body (put into ``args``, so that
    the model and every trial use them); the bundled athlete's own are his body."""
    from anglesim.model.names import TrialSpec
    from anglesim.recording.body import body_options
    from anglesim.recording.c3d import subject_of
    from anglesim.recording.trial import trial_path

    if any(getattr(args, name, None) is not None for name in ("measurements", "mass_kg", "height_m", "model")):
        return
    for spec in specs:
        try:
            parsed = TrialSpec.parse(spec)
        except ValueError:
            return  # a malformed spec: refused where the trial is read
        if parsed.is_synthetic:
            continue
        try:
            path = trial_path(parsed)
        except ValueError:
            return  # reference:N beyond the bundled ones: refused where the trial is read
        mass, height = subject_of(path)
        if mass is not None and height is not None:
            args.mass_kg, args.height_m, _ = body_options(None, None, None, None, mass, height, path)
            return


def model_from_args(args: argparse.Namespace, specs: Sequence[str] = ()):  # noqa: ANN201
    """The model the parsed arguments select (:func:`anglesim.recording.athlete.select_model`),
    with the recordings' own mass and height where nothing else is given
    (:func:`body_from_recordings`)."""
    from anglesim.recording.athlete import select_model

    body_from_recordings(args, specs)
    return select_model(args.model, args.measurements, specs, bowling_arm=args.bowling_arm,
                        front_foot=args.front_foot, mass_kg=args.mass_kg, height_m=args.height_m)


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
