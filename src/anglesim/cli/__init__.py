"""The ``anglesim`` command line: every command's parser, one module a command.

Exit codes: 0 done; 1 a simulation or fit did not succeed (it diverged, say); 2 bad
input (a file, a parameter or an option) or an optional extra that is not installed,
with a message that says what to do; 130 interrupted (the checkpoint is written).

The options that several commands share (``--quiet``, the recording options, the model)
are written once, in :mod:`anglesim.cli.options`.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from anglesim import __version__
from anglesim.cli import athlete, fit, inspect, reference, simulate, study
from anglesim.cli.options import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, missing_extra

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command."""
    parser = argparse.ArgumentParser(
        prog="anglesim",
        description="Subject-specific planar angle-driven simulation of maximal-effort movements.",
    )
    parser.add_argument("--version", action="version", version=f"anglesim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in (inspect, simulate, fit, study, athlete, reference):
        command.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    from anglesim.model.description import ModelError
    from anglesim.model.parameters import ParameterError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return args.func(args)
    except (ModelError, ParameterError, ValueError, FileNotFoundError) as exc:
        print(f"anglesim {args.command}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ModuleNotFoundError as exc:
        advice = missing_extra(exc)
        if advice is None:
            raise
        print(f"anglesim {args.command}: {advice}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"anglesim {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
