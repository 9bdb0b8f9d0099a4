"""Worker processes that die with their parent.

A worker of a process pool waits on its parent for work; if the parent is killed
outright (SIGKILL, the OOM killer), nothing tells it, and it waits for ever, holding the
caller's stdout open. :func:`die_with_parent` starts a watch in the worker: the kernel's
parent-death signal (``prctl(PR_SET_PDEATHSIG)`` on Linux) and, everywhere, a thread
that polls the parent's pid. Once orphaned, a worker lets the search it runs stop at its
next proposal and write its checkpoint (at most ``grace_s``), then exits.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
from collections.abc import Iterator

#: How often the watch looks at the parent's pid, s (the signal, where there is one, is at once).
POLL_S = 0.2
#: prctl's option number for the parent-death signal (linux/prctl.h).
PR_SET_PDEATHSIG = 1
#: The exit code of a worker that outlived its parent.
ORPHAN_EXIT = 3


class ParentWatch:
    """The watch on this worker's parent (one per process: see :func:`die_with_parent`)."""

    def __init__(self, parent: int, grace_s: float):
        self.parent = parent
        self.grace_s = grace_s
        self.orphaned = threading.Event()
        self.idle = threading.Event()
        self.idle.set()

    def parent_gone(self) -> bool:
        """Whether the parent died (this process was handed to another)."""
        return os.getppid() != self.parent

    def should_stop(self) -> bool:
        """For a search to ask between two proposals."""
        return self.orphaned.is_set() or self.parent_gone()

    @contextlib.contextmanager
    def busy(self) -> Iterator[None]:
        """While a search runs: an orphaned worker waits (up to ``grace_s``) for it to
        stop and write its checkpoint before exiting."""
        self.idle.clear()
        try:
            yield
        finally:
            self.idle.set()

    def _signalled(self, signum, frame) -> None:  # noqa: ARG002 - the signal module's signature
        # the signal also comes when the parent's thread that started this process ends:
        # only a parent that is gone counts
        if self.parent_gone():
            self.orphaned.set()

    def _watch(self) -> None:
        while not self.orphaned.wait(POLL_S):
            if self.parent_gone():
                self.orphaned.set()
        self.idle.wait(self.grace_s)
        sys.stdout.flush()
        os._exit(ORPHAN_EXIT)  # not sys.exit: the pool's queues would wait for a reader that is gone

    def start(self) -> "ParentWatch":
        _parent_death_signal(signal.SIGUSR1)
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGUSR1, self._signalled)
        threading.Thread(target=self._watch, name="anglesim-parent-watch", daemon=True).start()
        if self.parent_gone():  # died before the signal was asked for
            self.orphaned.set()
        return self


def _parent_death_signal(signum: int) -> bool:
    """Ask Linux to send ``signum`` to this process when its parent dies; False elsewhere."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


_WATCH: ParentWatch | None = None


def die_with_parent(parent: int, grace_s: float = 0.0) -> ParentWatch:
    """Start this worker process's watch on ``parent`` (once; later calls return it).

    ``grace_s``: how long an orphaned worker waits for the search it runs (see
    :meth:`ParentWatch.busy`) to stop and checkpoint; 0 for workers that hold no state of
    their own.
    """
    global _WATCH
    if _WATCH is None or _WATCH.parent != parent:
        _WATCH = ParentWatch(parent, grace_s).start()
    return _WATCH


__all__ = ["ORPHAN_EXIT", "ParentWatch", "die_with_parent"]
