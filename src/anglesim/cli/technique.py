"""``anglesim match`` and ``anglesim optimise``: the torque-driven model matched to a
delivery, then its technique optimised for ball speed (docs/technique.md)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from anglesim.cli.options import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, add_output_option, add_quiet_option,
                                  add_search_run_options)


def _config(args: argparse.Namespace):  # noqa: ANN202
    from anglesim.study.technique import load_technique_config, parse_technique_budget

    config = load_technique_config(args.config)
    changes = {}
    if args.budget is not None:
        try:
            changes["budget"] = parse_technique_budget(args.budget)
        except ValueError as exc:
            raise ValueError(f"--budget: {exc}") from None
    for key in ("delivery", "determination", "optimiser", "restarts", "seed"):
        value = getattr(args, key)
        if value is not None:
            changes[key] = value
    return replace(config, **changes)


def _run(args: argparse.Namespace, optimise_too: bool) -> int:
    import matplotlib

    matplotlib.use("Agg")  # the command line only writes figures: no display needed
    from anglesim.study.run import StudyInterrupted
    from anglesim.study.technique import TechniqueInterrupted, run_technique
    from anglesim.study.technique_report import write_technique_report

    config = _config(args)
    say = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    try:
        outcome = run_technique(config, args.out, optimise_too=optimise_too, resume=args.resume,
                                progress=not args.quiet, say=say, workers=args.workers, scheduler=args.scheduler)
    except (TechniqueInterrupted, StudyInterrupted) as exc:  # the determination's, too: both resume
        print(f"anglesim {args.command}: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    say("writing the report (figures and the stick-figure animation)")
    paths = write_technique_report(outcome, args.out, animate=not args.no_animation)
    m = outcome.matched.score
    say(f"matched {outcome.trial.name}: score {m.score:.2f} % (angle-driven {outcome.angle_driven.objective:.2f} %)")
    if outcome.optimised is not None:
        import json

        data = json.loads(paths["results"].read_text())
        say(f"ball speed {data['matched']['ball_speed_m_per_s']:.2f} -> {data['optimised']['ball_speed_m_per_s']:.2f} m/s "
            f"({data['speed_gain_m_per_s']:+.2f} m/s, {data['speed_gain_percent']:+.1f} %); binding: "
            f"{', '.join(data['binding_constraints']) or 'none'}")
    say(f"report: {paths['report']} (and results.json, CSVs, figures in {args.out})")
    fits = [outcome.matched] + ([outcome.optimised] if outcome.optimised is not None else [])
    failed = [f"{f.task}: {r.message}" for f in fits for r in f.searches if not r.success]
    if failed:
        print(f"anglesim {args.command}: not a success: {' | '.join(failed)}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _common(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("config", nargs="?", default=None, help="technique TOML (default: the bundled bowler's)")
    p.add_argument("--budget", default=None,
                   help="tiny, default (match and optimisation < 30 min on 2 cores), paper, or a number of evaluations")
    p.add_argument("--delivery", default=None, help="the delivery to match (default: the config's, reference:4)")
    p.add_argument("--determination", default=None,
                   help="a study's output folder (or parameters.toml) whose shared parameters to fix "
                        "(default: run or reuse OUT/determination)")
    add_search_run_options(p, restarts_help="independent searches (default: the budget's)")
    p.add_argument("--no-animation", action="store_true", help="skip the stick-figure GIF")
    add_output_option(p, default_out)
    add_quiet_option(p, "no progress, print nothing but errors")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``match`` and ``optimise`` to the command line."""
    m = sub.add_parser("match", help="match the torque-driven model to one delivery",
                       description="Fix the shared viscoelastic parameters of a study's determination (run or reused), "
                                   "then match the torque-driven model to the delivery by its activations; writes "
                                   "results.json, report.html, CSVs and figures.")
    _common(m, "match-output")
    m.set_defaults(func=lambda a: _run(a, optimise_too=False))
    o = sub.add_parser("optimise", help="match a delivery, then optimise its technique for ball speed",
                       description="The match, then ball release speed maximised over the activations, worst over "
                                   "onset perturbations, within the constraints of the config (joint ranges, ground "
                                   "forces, release direction, foot and wobbling limits).")
    _common(o, "optimise-output")
    o.set_defaults(func=lambda a: _run(a, optimise_too=True))
