"""``anglesim fit`` and ``anglesim evaluate``: the two searches of SPEC 5."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from anglesim.cli.options import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_model_options,
    add_output_option,
    add_quiet_option,
    add_recording_options,
    add_search_run_options,
    model_from_args,
    positive_float,
    positive_int,
    prepare_output,
    trial_from_args,
    trials_from_args,
)


def checkpoint_path(args: argparse.Namespace, command: str) -> Path | None:
    """The search's checkpoint: ``--checkpoint``, else ``OUT/COMMAND.ckpt``; none with
    ``--no-checkpoint`` (then ``--resume`` is refused)."""
    if args.no_checkpoint:
        if args.resume:
            raise ValueError("--resume needs a checkpoint: drop --no-checkpoint")
        if args.checkpoint:
            raise ValueError("--checkpoint and --no-checkpoint contradict each other: choose one")
        return None
    return Path(args.checkpoint) if args.checkpoint else Path(args.out) / f"{command}.ckpt"


def _settings(args: argparse.Namespace, checkpoint: Path | None) -> dict:
    """The fit's settings objects from the parsed options (:mod:`anglesim.search.settings`)."""
    from anglesim.search.annealing import AnnealingSettings
    from anglesim.search.settings import Checkpointing, Parallelism, ProblemSettings, SearchSettings

    return {
        "search": SearchSettings(optimiser=args.optimiser, budget=args.budget, seed=args.seed,
                                 annealing=AnnealingSettings(initial_temperature=args.temperature)),
        "parallel": Parallelism(restarts=getattr(args, "restarts", 1), workers=getattr(args, "workers", None),
                                scheduler=args.scheduler),
        "checkpoint": Checkpointing(path=checkpoint, resume=args.resume),
        "problem": ProblemSettings(bounds=args.bounds),
        "progress": not args.quiet,
    }


def run_fit(args: argparse.Namespace) -> int:
    """Parameter determination on the trials of ``args``; return the exit code."""
    from anglesim.search.fit import determine

    from anglesim.recording.landmarks import model_with_landmarks

    checkpoint = checkpoint_path(args, "fit")
    prepare_output(args)
    model = model_from_args(args, args.trials)
    trials = trials_from_args(args, args.trials, model)
    model = model_with_landmarks(model, trials)  # the seat and contact points the recordings measure
    fit = determine(model, args.variant, trials, **_settings(args, checkpoint))
    return _report_fit(fit, args, "fit", checkpoint, trials)


def run_evaluate(args: argparse.Namespace) -> int:
    """Model evaluation on the trial of ``args``; return the exit code."""
    from anglesim.model.parameters import check_shared, load_parameters
    from anglesim.search.fit import evaluate
    from anglesim.recording.landmarks import model_with_landmarks

    checkpoint = checkpoint_path(args, "evaluate")
    prepare_output(args)
    model = model_from_args(args, [args.trial])
    trial = trial_from_args(args, args.trial, model)
    model = model_with_landmarks(model, [trial])  # the seat and contact points the recording measures
    shared = check_shared(model, load_parameters(args.parameters), where=str(args.parameters))
    fit = evaluate(model, args.variant, trial, shared, **_settings(args, checkpoint))
    return _report_fit(fit, args, "evaluate", checkpoint, [trial])


def _report_fit(fit, args: argparse.Namespace, command: str, checkpoint: Path | None, trials=()) -> int:  # noqa: ANN001
    """Write a fit's files (and ``recordings.json``: where each trial's input came from), print
    its table, and choose the exit code: 130 when a search was stopped (it resumes from its
    checkpoint), 1 with the reasons when the fit is not a success (printed with ``--quiet``
    too)."""
    from anglesim.files import OutputError
    from anglesim.recording.trial import recording_notes, write_recording_reports

    try:
        paths = fit.write(args.out)
    except OutputError as exc:
        saved = [p for p in (checkpoint, *(Path(f"{checkpoint}.{k}") for k in range(len(fit.restarts))))
                 if p is not None and p.exists()]
        if saved:
            raise OutputError(exc.path, f"{exc.reason}; the search is saved in {', '.join(map(str, saved))}: make "
                                        "room and run again with --resume") from None
        raise
    recordings = write_recording_reports(trials, args.out)
    if recordings is not None:
        paths["recordings"] = recordings
    if not args.quiet:
        for trial in trials:
            for note in recording_notes(trial):
                print(note)
        print_fit(fit)
        print(f"-> {', '.join(str(p) for p in paths.values())}")
    if fit.status.resumable:
        stopped = "; ".join(r.message for r in fit.searches if r.status.resumable)
        print(f"anglesim {command}: {fit.status}, the result is partial ({stopped}); run again with --resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    if not fit.success:
        print(f"anglesim {command}: not a success: {'; '.join(fit.problems)}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def print_fit(fit) -> None:  # noqa: ANN001
    """A fit's objective and its per-trial score table."""
    print(f"{fit.stage} of {fit.variant} on {', '.join(fit.trials)}: objective {fit.objective:.3f} "
          f"after {fit.nfev} evaluations ({fit.search.message})")
    print(f"{'trial':<14}{'F1 %':>8}{'F2 %':>8}{'F3 deg':>8}{'F4 %':>8}{'F':>8}  penalties")
    def cell(score, name: str) -> str:  # a component the recording cannot give is shown as "-"
        return f"{'-':>8}" if name in getattr(score, "omitted", ()) else f"{getattr(score, name):8.2f}"

    for s in fit.scores:
        print(f"{s.trial:<14}{cell(s, 'F1')}{cell(s, 'F2')}{cell(s, 'F3')}{cell(s, 'F4')}{s.F:8.2f}  "
              f"{', '.join(sorted(s.penalties)) or '-'}")


def _add_search_options(p: argparse.ArgumentParser, budget: int, command: str, out: str) -> None:
    add_model_options(p)
    add_recording_options(p)
    p.add_argument("--bounds", default=None, help="bounds TOML (default: the bundled data/bounds/default.toml)")
    p.add_argument("--budget", type=positive_int, default=budget,
                   help=f"objective evaluations per search (default {budget})")
    p.add_argument("--temperature", type=positive_float, default=2.0,
                   help="annealing's initial temperature, score points")
    p.add_argument("--checkpoint", default=None,
                   help=f"checkpoint file, written every minute and on Ctrl-C or SIGTERM (default OUT/{command}.ckpt; "
                        "several searches add .0, .1, ...)")
    p.add_argument("--no-checkpoint", action="store_true", help="write no checkpoint (a stopped search is lost)")
    add_search_run_options(p, optimiser="annealing", seed=0, restarts=1 if command == "fit" else False,
                           restarts_help="independent searches in parallel; the best is kept",
                           resume_help="continue the search saved in the checkpoint")
    add_output_option(p, out)
    add_quiet_option(p, "no progress bar, print nothing but errors")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``fit`` and ``evaluate`` to the command line."""
    fit = sub.add_parser("fit", help="determine one parameter set for several trials at once",
                         description="Parameter determination (SPEC 5): one common set of viscoelastic "
                                     "parameters for the trials, each trial's own four values free. Trials: "
                                     "C3D files, reference:N (the bundled bowler) or synthetic:K.")
    fit.add_argument("trials", nargs="+", help="the trials fitted together (the paper: three)")
    _add_search_options(fit, budget=20000, command="fit", out="fit-output")
    fit.set_defaults(func=run_fit)

    ev = sub.add_parser("evaluate", help="match a further trial with the shared parameters fixed",
                        description="Model evaluation (SPEC 5): the shared parameters fixed, the trial's own "
                                    "four values varied within tight bounds.")
    ev.add_argument("trial", help="the trial to evaluate on")
    ev.add_argument("--parameters", required=True, help="the shared parameters (a fit's parameters.toml)")
    _add_search_options(ev, budget=2000, command="evaluate", out="evaluate-output")
    ev.set_defaults(func=run_evaluate)
