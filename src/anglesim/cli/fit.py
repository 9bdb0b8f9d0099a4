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
    add_quiet_option,
    add_recording_options,
    model_from_args,
    trial_from_args,
    trials_from_args,
)


def _settings(args: argparse.Namespace) -> dict:
    """The fit's settings objects from the parsed options (:mod:`anglesim.search.settings`)."""
    from anglesim.search.annealing import AnnealingSettings
    from anglesim.search.settings import Checkpointing, Parallelism, ProblemSettings, SearchSettings

    return {
        "search": SearchSettings(optimiser=args.optimiser, budget=args.budget, seed=args.seed,
                                 annealing=AnnealingSettings(initial_temperature=args.temperature)),
        "parallel": Parallelism(restarts=getattr(args, "restarts", 1), workers=getattr(args, "workers", None),
                                scheduler=args.scheduler),
        "checkpoint": Checkpointing(path=args.checkpoint, resume=args.resume),
        "problem": ProblemSettings(bounds=args.bounds),
        "progress": not args.quiet,
    }


def run_fit(args: argparse.Namespace) -> int:
    """Parameter determination on the trials of ``args``; return the exit code."""
    from anglesim.search.fit import determine

    model = model_from_args(args, args.trials)
    trials = trials_from_args(args, args.trials, model)
    fit = determine(model, args.variant, trials, **_settings(args))
    return _report_fit(fit, args, "fit", trials)


def run_evaluate(args: argparse.Namespace) -> int:
    """Model evaluation on the trial of ``args``; return the exit code."""
    from anglesim.model.parameters import check_shared, load_parameters
    from anglesim.search.fit import evaluate

    model = model_from_args(args, [args.trial])
    trial = trial_from_args(args, args.trial, model)
    shared = check_shared(model, load_parameters(args.parameters), where=str(args.parameters))
    fit = evaluate(model, args.variant, trial, shared, **_settings(args))
    return _report_fit(fit, args, "evaluate", [trial])


def _report_fit(fit, args: argparse.Namespace, command: str, trials=()) -> int:  # noqa: ANN001
    """Write a fit's files (and ``recordings.json``: where each trial's input came from), print
    its table, and choose the exit code."""
    import json

    from anglesim.files import atomic_write_text
    from anglesim.recording.trial import recording_notes, recording_report

    paths = fit.write(args.out)
    reports = [r for r in (recording_report(t) for t in trials) if r]
    if reports:
        paths["recordings"] = Path(args.out) / "recordings.json"
        atomic_write_text(paths["recordings"], json.dumps(reports, indent=2, default=float) + "\n")
    if not args.quiet:
        for trial in trials:
            for note in recording_notes(trial):
                print(note)
        print_fit(fit)
        print(f"-> {', '.join(str(p) for p in paths.values())}")
    if fit.search.status in ("interrupted", "paused"):
        print(f"anglesim {command}: {fit.search.message}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if fit.success else EXIT_FAILED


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


def _add_search_options(p: argparse.ArgumentParser, budget: int) -> None:
    add_model_options(p)
    add_recording_options(p)
    p.add_argument("--bounds", default=None, help="bounds TOML (default: the bundled data/bounds/default.toml)")
    p.add_argument("--optimiser", default="annealing", choices=["annealing", "cma-es"],
                   help="simulated annealing (Corana et al. 1987) or CMA-ES (default annealing)")
    p.add_argument("--budget", type=int, default=budget, help=f"objective evaluations per search (default {budget})")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--temperature", type=float, default=2.0, help="annealing's initial temperature, score points")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786): run there")
    p.add_argument("--checkpoint", default=None, help="checkpoint file, written every minute and on Ctrl-C")
    p.add_argument("--resume", action="store_true", help="continue the search saved in --checkpoint")
    p.add_argument("--out", default="fit-output", help="output folder (default ./fit-output)")
    add_quiet_option(p, "no progress bar, print nothing but errors")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``fit`` and ``evaluate`` to the command line."""
    fit = sub.add_parser("fit", help="determine one parameter set for several trials at once",
                         description="Parameter determination (SPEC 5): one common set of viscoelastic "
                                     "parameters for the trials, each trial's own four values free. Trials: "
                                     "C3D files, reference:N (the bundled bowler) or synthetic:K.")
    fit.add_argument("trials", nargs="+", help="the trials fitted together (the paper: three)")
    _add_search_options(fit, budget=20000)
    fit.add_argument("--restarts", type=int, default=1, help="independent searches in parallel; the best is kept")
    fit.add_argument("--workers", type=int, default=None, help="local processes (default: one per restart)")
    fit.set_defaults(func=run_fit)

    ev = sub.add_parser("evaluate", help="match a further trial with the shared parameters fixed",
                        description="Model evaluation (SPEC 5): the shared parameters fixed, the trial's own "
                                    "four values varied within tight bounds.")
    ev.add_argument("trial", help="the trial to evaluate on")
    ev.add_argument("--parameters", required=True, help="the shared parameters (a fit's parameters.toml)")
    _add_search_options(ev, budget=2000)
    ev.set_defaults(func=run_evaluate)
