"""What a search returns, and the progress bar it shows."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from anglesim.status import Status


@dataclass
class SearchResult:
    """A search's outcome, in the manner of ``scipy.optimize.OptimizeResult``.

    Attributes
    ----------
    x : array
        The best free parameter vector found.
    fun : float
        Its objective value.
    detail : object
        What the objective returned beside the value at ``x`` (each trial's score).
    nfev : int
        Objective evaluations used, over all resumed runs.
    status : Status
        ``COMPLETED`` (0), ``PAUSED`` (2) or ``INTERRUPTED`` (3): :mod:`anglesim.status`.
    success : bool
        True when the search ended by its own rule (converged or budget spent).
    message : str
        Why it stopped.
    history : list of (nfev, best value)
        Each improvement of the best value.
    """

    optimiser: str
    x: np.ndarray
    fun: float
    detail: Any
    nfev: int
    status: Status
    success: bool
    message: str
    seed: int
    history: list = field(default_factory=list)
    elapsed_s: float = 0.0
    extra: dict = field(default_factory=dict)

    def evaluations_to_reach(self, target: float) -> int | None:
        """The evaluations after which the best value was first at or below ``target``."""
        for nfev, value in self.history:
            if value <= target:
                return int(nfev)
        return None


class _Bar:
    def __init__(self, total: int, initial: int, label: str, enabled: bool, report=None):
        self.enabled = enabled
        self.report = report
        self.count = initial
        self.t0 = time.monotonic()
        self.done_here = 0
        self.before_t0 = 0
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, desc=label, unit="eval", dynamic_ncols=True,
                            mininterval=0.5)

    def update(self, n: int, **postfix: float) -> None:
        if self.done_here == 0:
            # the rate counts from the first report, not the workers' start-up, and not the
            # evaluations that report brings (they were done before it)
            self.t0 = time.monotonic()
            self.before_t0 = n
        self.done_here += n
        self.count += n
        if self.report is not None and (self.done_here % 50 < n):
            self.report(self.count, postfix.get("best", float("nan")))
        if self.enabled:
            self.bar.update(n)
            elapsed = time.monotonic() - self.t0
            if self.done_here % 25 == 0 and elapsed > 0.2:
                rate = (self.done_here - self.before_t0) / elapsed
                self.bar.set_postfix({k: f"{v:.3g}" for k, v in postfix.items()} | {"eval/s": f"{rate:.0f}"},
                                     refresh=False)

    def close(self) -> None:
        if self.enabled:
            self.bar.close()


def progress_bar(total: int, initial: int, label: str, enabled: bool, report=None) -> _Bar:
    """A tqdm bar (best score, temperature, evaluations per second, time left) or nothing.

    ``report(evaluations, best)``, if given, is called every 50 evaluations: how a search
    in a worker process tells the parent's bar how far it is.
    """
    return _Bar(total, initial, label, enabled, report)


class interruption:
    """A context in which Ctrl-C (SIGINT) and SIGTERM only set ``requested``.

    A search checks the flag between two proposals, so that it stops at a point its
    checkpoint describes exactly. Outside the main thread signals cannot be caught and
    only ``also`` can stop the search.

    Parameters
    ----------
    also : callable, optional
        Asked too whether to stop: a search in a worker process is stopped by its parent
        (which caught the signal) this way.
    on_signal : callable, optional
        Called (in the main thread) when a signal arrives: a parent passes the stop on to
        its workers.
    """

    def __init__(self, also: Callable[[], bool] | None = None, on_signal: Callable[[], None] | None = None) -> None:
        self.signalled = False
        self.also = also
        self.on_signal = on_signal
        self._previous: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        return self.signalled or (self.also is not None and self.also())

    def _handler(self, signum, frame) -> None:  # noqa: ARG002 - the signal module's signature
        self.signalled = True
        if self.on_signal is not None:
            self.on_signal()

    def __enter__(self) -> "interruption":
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        import signal

        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def stop_now(state: dict[str, Any], budget: int, stop: interruption, pause_after: int | None,
             evaluations_here: int) -> Status | None:
    """Whether a search loop stops before its next proposal, and with what status.

    A spent budget ends the search (``state["done"]``); Ctrl-C and a pause leave it to be
    resumed from its checkpoint.
    """
    if state["nfev"] >= budget:
        state["done"], state["message"] = True, f"evaluation budget of {budget} spent"
        state["stopped_by"] = "budget"
        return Status.COMPLETED
    if stop.requested:
        return Status.INTERRUPTED
    if pause_after is not None and evaluations_here >= pause_after:
        return Status.PAUSED
    return None


def run_until_stopped(state: dict[str, Any], budget: int, should_stop: Callable[[], bool] | None,
                      pause_after: int | None, evaluations_here: Callable[[], int],
                      step: Callable[[], None], bar: Any) -> Status:
    """A search loop: ``step()`` (one proposal, or one generation) until the search is done
    (``state["done"]``, set by the budget or by ``step``) or stops between two steps on a
    signal or a pause; returns the status it ended with. The progress bar is closed
    whatever happens."""
    with interruption(also=should_stop) as stop:
        try:
            while not state["done"]:
                reason = stop_now(state, budget, stop, pause_after, evaluations_here())
                if reason is not None:
                    return reason
                step()
        finally:
            bar.close()
    return Status.COMPLETED


def finished(optimiser: str, state: dict[str, Any], status: Status, checkpoint, elapsed_s: float,
             extra: dict[str, Any]) -> SearchResult:
    """The :class:`SearchResult` of a search loop's final state."""
    if state["done"]:
        status = Status.COMPLETED
    message = state["message"] if status == Status.COMPLETED else (
        f"{status} after {state['nfev']} evaluations" + (f"; resume from {checkpoint}" if checkpoint else ""))
    return SearchResult(optimiser=optimiser, x=np.asarray(state["best_x"]), fun=float(state["best_f"]),
                        detail=state["best_detail"], nfev=int(state["nfev"]), status=status, message=message,
                        success=status == Status.COMPLETED, seed=int(state["seed"]), history=list(state["history"]),
                        elapsed_s=elapsed_s, extra=extra)
