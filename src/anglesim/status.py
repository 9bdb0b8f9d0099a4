"""One status vocabulary for every result, as ``scipy.optimize.OptimizeResult`` has it.

Every result (:class:`~anglesim.simulation.simulate.SimulationResult`,
:class:`~anglesim.search.result.SearchResult`, :class:`~anglesim.search.fit.FitResult`)
carries an integer ``status`` (a :class:`Status`), ``success`` and a ``message`` in words:

======  ===========  ==========================================================  ========================
status  name         meaning                                                     results
======  ===========  ==========================================================  ========================
0       completed    ran to its own end: a simulation over its whole phase; a    all
                     search converged or spent its budget
1       diverged     a simulation's state left the finite numbers before the     SimulationResult
                     end of its phase (its outputs are NaN from there)
2       paused       a search stopped after the evaluations asked for            SearchResult, FitResult
                     (``pause_after``); it resumes from its checkpoint
3       interrupted  a search stopped by a signal (Ctrl-C, SIGTERM, its          SearchResult, FitResult
                     parent's death); it resumes from its checkpoint
======  ===========  ==========================================================  ========================

``success`` says more than ``status == 0`` where a result judges its answer too: a fit
that completed with a penalty at its best point is not a success (``FitResult.problems``).
A status prints as its name (``f"{status}"`` is ``"paused"``) and is written to JSON as
its number.
"""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    """A result's status (the table above)."""

    COMPLETED = 0
    DIVERGED = 1
    PAUSED = 2
    INTERRUPTED = 3

    def __str__(self) -> str:
        return self.name.lower()

    def __format__(self, spec: str) -> str:
        return format(str(self), spec)

    @property
    def resumable(self) -> bool:
        """A search stopped before its end, which its checkpoint continues."""
        return self in (Status.PAUSED, Status.INTERRUPTED)


__all__ = ["Status"]
