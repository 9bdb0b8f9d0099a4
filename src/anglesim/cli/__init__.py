"""The ``anglesim`` command line: every command's parser, one module a command.

Exit codes: 0 done; 1 a simulation or fit did not succeed (it diverged, say, or a file
could not be written), with the reason on stderr; 2 bad input (a file, a parameter or an
option) or an optional extra that is not installed, with a message that names it and
says what to do; 3 an internal error (one line asking for a report, the traceback in a
log file); 130 interrupted (the checkpoint is written: run again with ``--resume``).
Errors are printed with ``--quiet`` too.

The options that several commands share (``--quiet``, the recording options, the model)
are written once, in :mod:`anglesim.cli.options`.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
from typing import Sequence

from anglesim import __version__
from anglesim.cli import athlete, fit, inspect, reference, simulate, study, technique
from anglesim.cli.options import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    missing_extra,
)

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_OK", "build_parser", "main",
           "run_command"]


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command."""
    parser = argparse.ArgumentParser(
        prog="anglesim",
        description="Subject-specific planar angle-driven simulation of maximal-effort movements.",
    )
    parser.add_argument("--version", action="version", version=f"anglesim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in (inspect, simulate, fit, study, technique, athlete, reference):
        command.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    return run_command(args)


def run_command(args: argparse.Namespace) -> int:
    """Carry out a parsed command; every error becomes a message and an exit code."""
    from anglesim.files import OutputError
    from anglesim.search.fit import SearchFailed

    command = " ".join(c for c in (args.command, getattr(args, "reference_command", None)) if c)

    def say(message: object) -> None:
        print(f"anglesim {command}: {message}", file=sys.stderr, flush=True)

    try:
        with _terminate_as_interrupt():
            return args.func(args)
    except (ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        say(exc)  # bad input: every reader names the file (ModelError, RecordingError... are ValueErrors)
        return EXIT_BAD_INPUT
    except (OutputError, SearchFailed) as exc:
        say(exc)
        return EXIT_FAILED
    except OSError as exc:
        if not exc.filename:
            return internal_error(say)
        say(f"{exc.filename}: {exc.strerror or exc}")
        return EXIT_FAILED
    except ModuleNotFoundError as exc:
        advice = missing_extra(exc)
        if advice is None:
            return internal_error(say)
        say(advice)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        say("interrupted")
        return EXIT_INTERRUPTED
    except Exception:  # noqa: BLE001 - the last line of defence: no traceback for the user
        return internal_error(say)


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM, like Ctrl-C, interrupts a command wherever it is (exit 130, files whole):
    a search catches both itself, stops between two proposals and checkpoints."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):  # noqa: ANN001, ARG001 - the signal module's signature
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def internal_error(say) -> int:  # noqa: ANN001
    """Write the current exception's traceback to a log file; say one line about it."""
    import tempfile
    import traceback

    text = f"anglesim {__version__}, python {sys.version.split()[0]}, argv {sys.argv!r}\n" + traceback.format_exc()
    try:
        fd, log = tempfile.mkstemp(prefix="anglesim-error-", suffix=".log")
        with open(fd, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError:
        log = None
    exc = sys.exc_info()[1]
    where = f"the traceback is in {log}" if log else "the traceback could not be saved"
    say(f"internal error ({type(exc).__name__}: {exc}); please report it with the command you ran; {where}")
    return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
