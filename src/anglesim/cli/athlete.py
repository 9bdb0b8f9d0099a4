"""``anglesim athlete OUT.toml``: a subject-specific model description from Yeadon measurements."""

from __future__ import annotations

import argparse

from anglesim.cli.options import EXIT_OK, add_quiet_option


def run(args: argparse.Namespace) -> int:
    """Write the bundled structure with the athlete's segments to ``args.output``."""
    from anglesim.recording.athlete import regenerate_bundled_model

    trials = []
    if args.recordings:
        import warnings

        from anglesim.recording.trial import reference_trials
        from anglesim.simulation.trials import load_trials

        specs = [str(p) for p in reference_trials()] if args.recordings == ["reference"] else args.recordings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a recording's warnings are for its study, not the model
            trials = load_trials(specs, measurement_file=args.measurements)
    path = regenerate_bundled_model(args.output, args.measurements, trials)
    if not args.quiet:
        print(f"model description -> {path}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``athlete`` to the command line."""
    p = sub.add_parser("athlete", help="write a model description with an athlete's Yeadon segment parameters",
                       description="Write the bundled fast_bowler structure with the segment parameters of "
                                   "an athlete's Yeadon (1990) measurements (the bundled description is made so).")
    p.add_argument("output", help="the TOML file to write")
    p.add_argument("--measurements", metavar="F", default=None,
                   help="the athlete's Yeadon measurement file (default: the bundled athlete's)")
    p.add_argument("--recordings", nargs="+", metavar="TRIAL", default=None,
                   help="the athlete's recordings, whose ball marker and foot landmarks place the ball seat and "
                        "the contact points ('reference': the bundled ones, as the bundled description is made)")
    add_quiet_option(p)
    p.set_defaults(func=run)
    return p
