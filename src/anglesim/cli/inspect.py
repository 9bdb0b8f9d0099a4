"""``anglesim inspect FILE``: what a recording holds and what the model would get from it.

A table (angles in degrees, lengths in mm) or, with ``--json``, JSON in SI units
(:func:`anglesim.recording.inspect.inspect_file`). Exit code 0 when the trial could be
prepared, 2 when it could not (what was found is still printed, with the problem).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from anglesim.cli.options import EXIT_BAD_INPUT, EXIT_OK, add_quiet_option, add_recording_options, recording_options


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def run(args: argparse.Namespace) -> int:
    """Carry out ``inspect`` for parsed arguments; print; return the exit code."""
    from anglesim.recording.inspect import format_summary, inspect_file, plot_trial
    from anglesim.recording.trial import trial_path

    path = trial_path(args.file)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such recording file")
    summary, trial = inspect_file(path, **recording_options(args))
    if args.plot is not None:
        if trial is None:
            summary["problems"].append(f"no plot: the trial could not be prepared, so {args.plot} was not drawn")
        else:
            import matplotlib

            matplotlib.use("Agg")  # the command line only writes figures: no display needed
            summary["plot"] = str(plot_trial(trial, args.plot))
    if trial is None:  # on stderr, with --quiet too
        problems = "; ".join(str(p) for p in summary.get("problems", [])) or "the trial could not be prepared"
        print(f"anglesim inspect: {problems}", file=sys.stderr)
    if args.quiet:
        pass
    elif args.json:
        print(json.dumps(_jsonable(summary), indent=2))
    else:
        print(format_summary(summary))
        if "plot" in summary:
            print(f"plot        {summary['plot']}")
    return EXIT_OK if trial is not None else EXIT_BAD_INPUT


def register(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``inspect FILE [--json] [--plot OUT.png]`` and the recording options."""
    p = sub.add_parser(
        "inspect", help="show what a recording holds and what the model would get from it",
        description="Print the points, plates, rates, events, phase, ball release velocity and spline "
                    "residuals of a recording (C3D, TRC or CSV, with its forces and events files).",
    )
    p.add_argument("file", metavar="FILE", help="a recording (C3D, TRC or CSV), or reference:N")
    p.add_argument("--json", action="store_true", help="print JSON (SI units, radians) instead of a table")
    p.add_argument("--plot", metavar="OUT.png", default=None,
                   help="draw the projected stick figure over the phase beside the force")
    add_recording_options(p)
    add_quiet_option(p, "print nothing but the problems of a trial that cannot be prepared")
    p.set_defaults(func=run)
    return p
