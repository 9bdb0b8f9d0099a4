"""``anglesim study``: the reference protocol for PM, HM and TM, and its report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from anglesim.cli.options import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_output_option,
    add_quiet_option,
    add_search_run_options,
)


def run(args: argparse.Namespace) -> int:
    """Run the study of ``args``, write its report; return the exit code."""
    from dataclasses import replace

    import matplotlib

    matplotlib.use("Agg")  # the command line only writes figures: no display needed
    from anglesim.model.names import TrialSpec
    from anglesim.recording.trial import recording_notes, write_recording_reports
    from anglesim.study.config import load_config
    from anglesim.study.report import write_report
    from anglesim.study.run import StudyInterrupted, run_study

    config = load_config(args.config)
    if args.budget is not None:
        try:
            config = config.with_budget(args.budget)
        except ValueError as exc:
            raise ValueError(f"--budget: {exc}") from None
    changes = {k: v for k, v in (("seed", args.seed), ("optimiser", args.optimiser), ("restarts", args.restarts))
               if v is not None}
    if args.models:
        models = tuple(m.strip() for m in args.models.split(",") if m.strip())
        if len(set(models)) != len(models):
            raise ValueError(f"--models names a model twice: {args.models}")
        changes["models"] = models
    if args.trials:
        specs = [s.strip() for s in args.trials.split(",") if s.strip()]
        if len(specs) < 2:
            raise ValueError("--trials needs at least two trials: determination first, evaluation last")
        for spec in specs:
            try:
                TrialSpec.parse(spec)
            except ValueError as exc:
                raise ValueError(f"--trials: {exc}") from None
        changes.update(determination=tuple(specs[:-1]), evaluation=specs[-1], name=f"trials {', '.join(specs)}")
    config = replace(config, **changes)
    if args.sensitivity and len(config.model_specs) > 1:
        raise ValueError("--sensitivity runs on a study of one model: drop --models (or [study] models)")
    say = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    if args.dose_response:
        return _dose_response(config, args, say)
    try:
        outcome = run_study(config, args.out, resume=args.resume, progress=not args.quiet, say=say,
                            workers=args.workers, scheduler=args.scheduler)
    except StudyInterrupted as exc:
        print(f"anglesim study: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.sensitivity:
        from anglesim.study.sensitivity import run_sensitivity

        outcome.sensitivity = run_sensitivity(outcome, say=say)
    paths = write_report(outcome, args.out)
    write_recording_reports(list(outcome.trials.values()), args.out)
    if not args.quiet:
        for trial in outcome.trials.values():
            for note in recording_notes(trial):
                print(note)
        print(Path(paths["table1_md"]).read_text())
        print(f"report: {paths['report']} (and results.json, tables, figures in {args.out})")
    return _exit_code({"": outcome})


def _exit_code(outcomes: dict) -> int:
    """Exit 1 when a fit did not finish or diverged; a penalty at a fit's best point is an
    answer of the study (the variant cannot meet its limits on that trial), so it is said
    on stderr and in the tables, and the study still exits 0."""
    fits = [(f"{k}{v} {fit.stage}", fit) for k, o in outcomes.items() for v, vo in o.variants.items()
            for fit in (vo.determination, vo.evaluation)]
    penalised = [f"{name}: {'; '.join(fit.problems)}" for name, fit in fits if fit.problems and not fit.failures]
    if penalised:
        print(f"anglesim study: penalised best points (in scores.csv, table1.csv and the report): "
              f"{' | '.join(penalised)}", file=sys.stderr)
    failed = [f"{name}: {'; '.join(fit.failures)}" for name, fit in fits if fit.failures]
    if failed:
        print(f"anglesim study: not a success: {' | '.join(failed)}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _dose_response(config, args: argparse.Namespace, say) -> int:  # noqa: ANN001
    """``--dose-response``: the study on each family member, then its table and figure."""
    from anglesim.reference import build_family_member
    from anglesim.study.dose import parse_scales, run_dose_response, write_dose_response
    from anglesim.study.run import StudyInterrupted

    scales = parse_scales(args.scales)
    try:
        outcomes = run_dose_response(config, args.out, scales, build_family_member, resume=args.resume,
                                     progress=not args.quiet, say=say, workers=args.workers,
                                     scheduler=args.scheduler)
    except StudyInterrupted as exc:
        print(f"anglesim study: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    paths = write_dose_response(outcomes, args.out)
    if not args.quiet:
        print(Path(paths["dose_md"]).read_text())
        print(f"dose response: {paths['dose_md']}, {paths['dose_png']} (each member's study in {args.out}/K<k>)")
    return _exit_code({f"K = {k:g} ": o for k, o in outcomes.items()})


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``study`` to the command line."""
    st = sub.add_parser("study", help="run the reference study (PM, HM, TM) and write its report",
                        description="For PM, HM and TM: determination on three trials, evaluation on a fourth; "
                                    "then Table 1, Table 2, Figure 4, kinematics, an animation, results.json "
                                    "and report.html in the output folder.")
    st.add_argument("config", nargs="?", default=None, help="study TOML (default: the bundled reference bowler)")
    st.add_argument("--budget", default=None, help="demo (default, < 15 min on 2 cores), paper, tiny, or a number")
    st.add_argument("--trials", default=None,
                    help="comma-separated trials, the last for evaluation (default: the config's)")
    st.add_argument("--models", default=None,
                    help="comma-separated models to compare, each with every variant (bundled names or TOML files), "
                         "e.g. fast_bowler,fast_bowler_two_segment_trunk: Table 1, Figure 4, the mechanism table, "
                         "results.json and the report show them side by side, with comparison.md (which assumption "
                         "costs more); default: the config's models, else its one model (the paper's)")
    add_search_run_options(st, restarts_help="independent searches per variant, each with its own evaluation "
                                             "(default: the budget's, 3 at demo, 5 at paper)")
    st.add_argument("--sensitivity", action="store_true",
                    help="then rerun each variant's evaluation with one thing changed at a time (release time "
                         "±5 ms, ball seat ±2 cm, ball law, wobbling fraction ±0.1, scoring window, spline error "
                         "x0.5/x2, plane ±5°) and tabulate the change of F1-F4 (sensitivity.md, .csv, report)")
    st.add_argument("--dose-response", action="store_true",
                    help="run the study on each member of the reference bowler's known-answer family (built, or "
                         "reused, in OUT/family/K<k>; needs anglesim[reference]) and write dose_response.md, "
                         ".csv and .png: combined F and F1-F4 per variant against the separation scale K")
    st.add_argument("--scales", default="0,0.5,1,1.5",
                    help="the family's separation scales K for --dose-response (default 0,0.5,1,1.5)")
    add_output_option(st, "study-output")
    add_quiet_option(st, "no progress, print nothing but errors")
    st.set_defaults(func=run)
    return st
