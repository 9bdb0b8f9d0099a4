"""Parameter determination and evaluation (SPEC §5), on one core, a pool or a cluster.

- :func:`determine`: one common set of viscoelastic parameters for several trials at
  once, with each trial's own four values (initial mass-centre velocity, initial trunk
  angular velocity, ball release time) free within their bounds.
- :func:`evaluate`: the shared set fixed, a further trial matched by its own four values
  only, within tight bounds.

Independent searches (``restarts``) run in parallel on local processes or, given a
scheduler address, on a Dask cluster; the best is kept. A single search can instead
spread each evaluation's trials over workers.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from anglesim.model.description import ModelDescription, check_variant
from anglesim.model.parameters import dump_parameters, dump_trial_values
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.score.score import DIVERGED_SCORE, TrialScore
from anglesim.search.annealing import AnnealingSettings, anneal
from anglesim.search.checkpoint import CheckpointError, problem_configuration
from anglesim.search.cmaes import cma_es
from anglesim.search.objective import Objective, Problem, make_evaluator
from anglesim.search.result import SearchResult, interruption
from anglesim.status import Status
from anglesim.search.settings import OPTIMISERS, Checkpointing, Parallelism, ProblemSettings, SearchSettings
from anglesim.search.space import build_space, load_bounds

# How a penalised best point is named among a fit's problems.
PENALISED = "penalties fired at the best point found"


@dataclass
class FitResult:
    """A determination or an evaluation, explained.

    Attributes
    ----------
    stage : {"determination", "evaluation"}
    shared : dict
        The shared viscoelastic parameters (fitted, or fixed for an evaluation).
    per_trial : dict trial -> TrialValues
        Each trial's own four values.
    scores : list of TrialScore
        Each trial's F1–F4, F and penalties at the best point.
    objective : float
        The mean penalised score (what was minimised).
    search : SearchResult
        The best search (its nfev, history, message); ``restarts`` holds all of them.
    at_limits : dict name -> dict
        Every fitted value within 2 % of its range of a bound
        (:meth:`anglesim.search.space.ParameterSpace.at_limits`): per-trial ones are
        named ``<trial>:<parameter>``.
    searches_shared : list of dict
        Each independent search's shared parameters (the order of :attr:`searches`).
    bounds : dict name -> (lower, upper)
        The bounds searched within, SI (fixed values have equal bounds).
    status, success, message
        As every result's (:mod:`anglesim.status`): ``status`` the searches' (completed,
        paused, interrupted), ``success`` also judges the answer (:attr:`problems`).
    """

    variant: str
    stage: str
    trials: list[str]
    shared: dict[str, float]
    per_trial: dict[str, TrialValues]
    scores: list[TrialScore]
    objective: float
    search: SearchResult
    restarts: list[SearchResult] = field(default_factory=list)
    at_limits: dict[str, dict[str, Any]] = field(default_factory=dict)
    searches_shared: list[dict[str, float]] = field(default_factory=list)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def searches(self) -> list[SearchResult]:
        return self.restarts or [self.search]

    @property
    def searches_F(self) -> list[float]:
        """Each independent search's final F: the mean over the trials of F (Eq. 7,
        without penalties) at the best point that search found."""
        return [sum(s.F for s in r.detail) / len(r.detail) if r.detail else math.nan for r in self.searches]

    @property
    def status(self) -> Status:
        """``INTERRUPTED`` or ``PAUSED`` if any search was, else ``COMPLETED``
        (:mod:`anglesim.status`)."""
        statuses = {r.status for r in self.searches}
        return next((s for s in (Status.INTERRUPTED, Status.PAUSED) if s in statuses), Status.COMPLETED)

    @property
    def message(self) -> str:
        """Why the fit ended, in words: its best search's message, then any problem."""
        return "; ".join([self.search.message, *self.problems])

    def _diverged(self) -> list[str]:
        return [s.trial for s in self.scores if not math.isfinite(s.F) or s.F >= DIVERGED_SCORE]

    @property
    def failures(self) -> list[str]:
        """Why the work itself did not finish or cannot be trusted: a search that did not
        end by its own rule, no point evaluated, a trial whose simulation diverged or was
        refused at the best point. Penalties at the best point are not among them: those
        are an answer (the model cannot meet its limits there), which a study reports
        beside its scores rather than treating as a failed run."""
        out = [f"search of seed {r.seed} {r.message}" for r in self.searches if not r.success]
        if not self.scores:
            out.append("no point was evaluated")
        diverged = self._diverged()
        if diverged:
            out.append(f"the simulation of {', '.join(diverged)} diverged or was refused at the best point found")
        return out

    @property
    def problems(self) -> list[str]:
        """Why this fit is not a success (empty when it is): its :attr:`failures`, and a
        penalty that fired at the best point (the answer breaks the model's limits)."""
        diverged = self._diverged()
        penalised = {t: p for t, p in self.penalties.items() if t not in diverged}
        out = self.failures
        if penalised:
            out.append(PENALISED + " (" +
                       "; ".join(f"{t}: {', '.join(p)}" for t, p in penalised.items()) + ")")
        return out

    @property
    def success(self) -> bool:
        """Every search ended by its own rule and the best point is a valid answer."""
        return not self.problems

    @property
    def parameters(self) -> dict[str, float]:
        """The shared parameters: what :func:`evaluate` and a simulation take."""
        return self.shared

    @property
    def nfev(self) -> int:
        return sum(r.nfev for r in self.restarts) if self.restarts else self.search.nfev

    @property
    def penalties(self) -> dict[str, list[str]]:
        return {s.trial: sorted(s.penalties) for s in self.scores if s.penalties}

    def as_dict(self) -> dict[str, Any]:
        return {
            "variant": self.variant, "stage": self.stage, "trials": self.trials, "objective": self.objective,
            "success": self.success, "status": int(self.status), "problems": self.problems, "failures": self.failures,
            "status_name": str(self.status), "message": self.message, "optimiser": self.search.optimiser,
            "seed": self.search.seed, "evaluations": self.nfev, "elapsed_s": self.search.elapsed_s,
            "shared": self.shared, "per_trial": {k: dict(v) for k, v in self.per_trial.items()},
            "scores": [s.as_dict() for s in self.scores],
            "penalties": self.penalties,
            "at_limits": self.at_limits,
            "searches": self.searches_F,
            "restarts": [{"seed": r.seed, "objective": r.fun, "evaluations": r.nfev, "status": int(r.status),
                          "message": r.message} for r in self.restarts],
            "history": [[int(n), float(v)] for n, v in self.search.history],
        }

    def write(self, folder: str | Path) -> dict[str, Path]:
        """``fit.json`` (everything) and ``parameters.toml`` (shared, then per trial),
        both or neither. A result that is not a success says so in both files' heads."""
        from anglesim.files import atomic_write_many

        folder = Path(folder)
        paths = {"json": folder / "fit.json", "parameters": folder / "parameters.toml"}
        head = f"# {self.stage} of variant {self.variant} on {', '.join(self.trials)}: F = {self.objective:.3f}\n"
        if self.status != Status.COMPLETED:
            head = (f"# PARTIAL: {self.status} after {self.nfev} evaluations, not the end of the search; "
                    "resume it from its checkpoint\n") + head
        elif not self.success:
            head = f"# NOT A SUCCESS: {'; '.join(self.problems)}\n" + head
        text = head + dump_parameters(self.shared) + dump_trial_values(self.per_trial)
        atomic_write_many({paths["json"]: json.dumps(self.as_dict(), indent=2, default=float) + "\n",
                           paths["parameters"]: text})
        return paths


def _objective_functions(objective: Objective):
    def single(x):
        v = objective.evaluate(x)
        return v.value, v.scores

    def many(points):
        return [(v.value, v.scores) for v in objective.evaluate_many(points)]

    return single, many


def run_search(problem: Problem, optimiser: str = "annealing", *, budget: int, seed: int = 0,
               settings: AnnealingSettings | None = None, checkpoint: str | Path | None = None,
               resume: bool = False, pause_after: int | None = None, progress: bool = False, workers: int | None = None,
               scheduler: str | None = None, label: str | None = None, progress_queue=None,
               should_stop: Callable[[], bool] | None = None) -> SearchResult:
    """One search of ``problem``'s space (run here, or as a task on a worker).

    ``progress_queue`` (a multiprocessing queue) receives ``(seed, evaluations, best)``
    every 50 evaluations, for a progress bar in the parent process. ``should_stop`` is
    asked between two proposals whether to stop as if interrupted.
    """
    if optimiser not in OPTIMISERS:
        raise ValueError(f"unknown optimiser {optimiser!r}: choose {', '.join(OPTIMISERS)}")
    if resume and checkpoint is not None and not Path(checkpoint).exists() and _never_started(checkpoint):
        resume = False  # one of several searches stopped before it began: it begins now
    objective = Objective(problem, make_evaluator(problem, workers, scheduler))
    single, many = _objective_functions(objective)
    space = problem.space
    label = label or f"{problem.variant} {optimiser}"
    report = None if progress_queue is None else (lambda n, best: progress_queue.put((seed, n, best)))
    common = dict(budget=budget, seed=seed, checkpoint=checkpoint, resume=resume, pause_after=pause_after,
                  progress=progress, report=report, label=label, should_stop=should_stop,
                  configuration=problem_configuration(problem) if checkpoint is not None else None)
    try:
        if optimiser == "annealing":
            return anneal(single, space.free_lower, space.free_upper, space.free_start,
                          settings=settings or AnnealingSettings(), **common)
        # a problem may start near its answer (a technique match from the moment playback): a smaller first step
        return cma_es(many, space.free_lower, space.free_upper, space.free_start,
                      sigma0=getattr(problem, "cma_sigma0", 0.25), **common)
    finally:
        objective.close()


def _never_started(checkpoint: str | Path) -> bool:
    """Whether the searches beside ``checkpoint`` (``name.0``, ``name.1``, ...) were
    stopped, some before they began: then a missing one is a search to begin afresh."""
    path = Path(checkpoint)
    stem, _, k = path.name.rpartition(".")
    return bool(stem) and k.isdigit() and any(path.parent.glob(f"{stem}.[0-9]*"))


class SearchFailed(RuntimeError):
    """A search of several failed (its worker died, say); the others were stopped and
    checkpointed."""


# A worker process's link to the parent that runs the searches: set by the pool's initialiser.
_WORKER: dict[str, Any] = {}

#: How long a search worker whose parent died waits for its search to stop at the next
#: proposal and write its checkpoint before it exits, s (a proposal takes milliseconds).
ORPHAN_GRACE_S = 4.0


def _search_worker_start(stop, queue, parent: int) -> None:
    """Initialise a search worker: the parent stops it through ``stop`` (a signal to the
    whole process group is caught by each search in its own loop; idle, it is ignored),
    and it dies with its parent (:func:`anglesim.search.workers.die_with_parent`),
    checkpointing first."""
    from anglesim.search.workers import die_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _WORKER.update(stop=stop, queue=queue, parent=parent, watch=die_with_parent(parent, ORPHAN_GRACE_S))


def _worker_should_stop() -> bool:
    # a worker whose parent died (killed outright) stops and checkpoints rather than
    # running on unseen
    return _WORKER["stop"].is_set() or _WORKER["watch"].should_stop()


def _worker_search(problem: Problem, optimiser: str, **kwargs) -> SearchResult:
    with _WORKER["watch"].busy():
        return run_search(problem, optimiser, progress_queue=_WORKER["queue"], should_stop=_worker_should_stop,
                          **kwargs)


def _searches(problem: Problem, optimiser: str, budget: int, seed: int, restarts: int, settings, checkpoint,
              resume: bool, pause_after, progress: bool, workers: int | None, scheduler: str | None) -> list[SearchResult]:
    def checkpoint_of(k: int):
        if checkpoint is None:
            return None
        return checkpoint if restarts == 1 else Path(f"{checkpoint}.{k}")

    if restarts == 1:
        return [run_search(problem, optimiser, budget=budget, seed=seed, settings=settings,
                           checkpoint=checkpoint_of(0), resume=resume, pause_after=pause_after, progress=progress,
                           workers=workers, scheduler=scheduler)]
    kwargs = [dict(budget=budget, seed=seed + k, settings=settings, checkpoint=checkpoint_of(k), resume=resume,
                   pause_after=pause_after) for k in range(restarts)]
    if resume and checkpoint is not None and not any(Path(kw["checkpoint"]).exists() for kw in kwargs):
        raise CheckpointError(f"{checkpoint}.0 ... .{restarts - 1}: no checkpoint to resume from")
    if scheduler:
        return _cluster_searches(problem, optimiser, kwargs, scheduler)
    return _pool_searches(problem, optimiser, kwargs, min(restarts, workers or restarts), progress)


def _pool_searches(problem: Problem, optimiser: str, kwargs: list[dict], workers: int,
                   progress: bool) -> list[SearchResult]:
    """Several searches on a local process pool, all stopped together.

    SIGINT or SIGTERM to this process stops every search between two proposals, each
    writing its checkpoint (one not yet begun stops at once); the pool then ends with
    no process left behind. A search that fails stops the others the same way, and
    :class:`SearchFailed` names it.
    """
    context = multiprocessing.get_context()
    stop = context.Event()
    queue = context.Queue() if progress else None
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_search_worker_start,
                               initargs=(stop, queue, os.getpid()))
    with interruption(on_signal=stop.set):
        try:
            futures = [pool.submit(_worker_search, problem, optimiser, **kw) for kw in kwargs]
            if progress:
                _follow(futures, queue, sum(kw["budget"] for kw in kwargs),
                        f"{problem.variant} {optimiser} x{len(kwargs)}", stop)
            else:
                _wait_all(futures, stop)
        finally:
            stop.set()  # whatever ended the wait (an error here too), no search runs on
            pool.shutdown(wait=True)
            if queue is not None:
                queue.close()
                queue.join_thread()
    results, failures = [], []
    for kw, f in zip(kwargs, futures):
        try:
            results.append(f.result())
        except BaseException as exc:  # noqa: BLE001 - reported below, with which search it was
            failures.append(f"the search of seed {kw['seed']} failed ({type(exc).__name__}: {exc})")
    if failures:
        saved = [str(kw["checkpoint"]) for kw in kwargs if kw["checkpoint"] and Path(kw["checkpoint"]).exists()]
        raise SearchFailed("; ".join(failures) + (f"; the checkpoints {', '.join(saved)} let it resume"
                                                  if saved else ""))
    return results


def _cluster_stop(name: str) -> Callable[[], bool]:
    """Whether the parent set the cluster event ``name``: asked between two proposals,
    the scheduler is asked at most once a second (a round trip per proposal would cost
    more than the proposal)."""
    from distributed import Event

    event = Event(name)
    seen = {"at": -math.inf, "set": False}

    def should_stop() -> bool:
        now = time.monotonic()
        if now - seen["at"] >= 1.0:
            seen["at"], seen["set"] = now, event.is_set()
        return seen["set"]

    return should_stop


def _cluster_search(problem: Problem, optimiser: str, stop_name: str, **kwargs) -> SearchResult:
    """One search as a task on a Dask worker, stopped by the parent's cluster event."""
    return run_search(problem, optimiser, should_stop=_cluster_stop(stop_name), **kwargs)


def _cluster_searches(problem: Problem, optimiser: str, kwargs: list[dict], scheduler: str) -> list[SearchResult]:
    """Several searches on a Dask cluster, stopped together as on a local pool: SIGINT or
    SIGTERM here sets a cluster event that every search checks (within a second) between
    two proposals, and each writes its checkpoint; a search that fails stops the others."""
    import threading
    import uuid

    from distributed import Client, Event

    client = Client(scheduler)
    stop = Event(f"anglesim-stop-{uuid.uuid4().hex}", client=client)
    signalled = threading.Event()
    try:
        with interruption(on_signal=signalled.set):  # the handler only flags: the client is not re-entrant
            futures = [client.submit(_cluster_search, problem, optimiser, stop.name, pure=False, **kw)
                       for kw in kwargs]
            stopping = False
            while not all(f.done() for f in futures):
                if not stopping and (signalled.is_set() or any(f.status == "error" for f in futures)):
                    stop.set()
                    stopping = True
                time.sleep(0.2)
            results, failures = [], []
            for kw, f in zip(kwargs, futures):
                try:
                    results.append(f.result())
                except Exception as exc:  # noqa: BLE001 - reported with which search it was
                    failures.append(f"the search of seed {kw['seed']} failed ({type(exc).__name__}: {exc})")
    finally:
        client.close()
    if failures:
        raise SearchFailed("; ".join(failures))
    return results


def _wait_all(futures, stop) -> None:
    """Wait for every search; the first that fails stops the others."""
    from concurrent.futures import FIRST_EXCEPTION, wait

    pending = futures
    while pending:
        done, pending = wait(pending, return_when=FIRST_EXCEPTION)
        if any(f.exception() is not None for f in done):
            stop.set()


def _follow(futures, queue, total: int, label: str, stop) -> None:
    """One progress bar over several searches in worker processes, fed by their reports;
    the first search that fails stops the others."""
    import queue as queues
    from concurrent.futures import wait

    from anglesim.search.result import progress_bar

    done: dict[int, int] = {}
    best = math.inf
    bar = progress_bar(total, 0, label, enabled=True)
    try:
        while True:
            finished_all = all(f.done() for f in futures)
            if any(f.done() and f.exception() is not None for f in futures):
                stop.set()
            while True:
                try:
                    seed, n, value = queue.get_nowait()
                except queues.Empty:
                    break
                bar.update(n - done.get(seed, 0), best=min(best, value))
                best = min(best, value)
                done[seed] = n
            if finished_all:
                break
            wait(futures, timeout=0.5)
    finally:
        bar.close()


def _fit_result(problem: Problem, stage: str, searches: list[SearchResult]) -> FitResult:
    best = min(searches, key=lambda r: (r.fun if math.isfinite(r.fun) else math.inf, r.seed))
    shared, per_trial = problem.space.split(best.x)
    scores = list(best.detail) if best.detail is not None else []
    return FitResult(problem.variant, stage, [t.name for t in problem.trials], shared,
                     {t.name: v for t, v in zip(problem.trials, per_trial)}, scores, float(best.fun), best,
                     searches if len(searches) > 1 else [], problem.space.at_limits(best.x),
                     [problem.space.split(r.x)[0] for r in searches],
                     {n: (float(lo), float(hi)) for n, lo, hi in zip(problem.space.names, problem.space.lower,
                                                                     problem.space.upper)})


def _search(search: SearchSettings | None, fields: Mapping[str, Any], budget: int) -> SearchSettings:
    """The search settings asked for: ``search`` (default: ``budget`` evaluations) with the
    fields given as keywords."""
    return (search or SearchSettings(budget=budget)).with_fields(fields)


def _problem(model: ModelDescription, variant: str, trials: Sequence[RecordedTrial], settings: ProblemSettings,
             shared_fixed: Mapping[str, float] | None, evaluation: bool) -> Problem:
    check_variant(variant)
    bounds = settings.bounds if isinstance(settings.bounds, Mapping) else load_bounds(settings.bounds)
    space = build_space(model, trials, bounds, shared_fixed=shared_fixed, evaluation=evaluation)
    _check_release_bounds(space, trials, str(bounds.get("_source", "bounds")) if isinstance(bounds, Mapping) else "bounds")
    step = {"max_step_s": settings.max_step_s} if settings.max_step_s else {}
    return Problem(model, variant, tuple(trials), space, scoring_window=settings.scoring_window,
                   placement=settings.placement, **step)


def _check_release_bounds(space, trials: Sequence[RecordedTrial], source: str) -> None:  # noqa: ANN001
    """Refuse release-time bounds (or a fixed release time) that reach outside a trial's
    simulated phase (:func:`anglesim.recording.trial.check_release_time`): there the
    ball would leave before contact or be held throughout, and the search would spend
    its budget on a release the score cannot measure."""
    from anglesim.recording.trial import check_release_time

    for trial in trials:
        name = f"{trial.name}:ball_release_time"
        if name not in space.names:
            continue
        k = space.names.index(name)
        values = (("fixed value", space.start[k]),) if space.fixed[k] else (
            ("lower bound", space.lower[k]), ("upper bound", space.upper[k]))
        for what, value in values:
            check_release_time(trial, float(value), f"{source}: the {what} of {name}",
                               also="narrow its half_width (or evaluation_half_width) in [trial.ball_release_time] "
                                    f"or [parameter.\"{name}\"]")


def determine(model: ModelDescription, variant: str, trials: Sequence[RecordedTrial], *,
              search: SearchSettings | None = None, parallel: Parallelism | None = None,
              checkpoint: Checkpointing | None = None, problem: ProblemSettings | None = None,
              progress: bool = False, **search_fields: Any) -> FitResult:
    """Determine one common parameter set for ``trials`` (paper: three) at once.

    Parameters
    ----------
    model : ModelDescription
    variant : {"PM", "HM", "TM"}
    trials : sequence of RecordedTrial
    search : SearchSettings, optional
        Optimiser, budget (default 20,000 evaluations per search), seed, annealing schedule.
    parallel : Parallelism, optional
        Restarts, local workers or a Dask scheduler (default: one search, here).
    checkpoint : Checkpointing, optional
        A checkpoint file, resuming, pausing (default: none).
    problem : ProblemSettings, optional
        Bounds, fixed shared values, the integration step.
    progress : bool
        Show a progress bar.
    **search_fields
        Fields of ``search`` given by name (``budget=2000, seed=0``).
    """
    search = _search(search, search_fields, budget=20000)
    parallel, checkpoint, problem = parallel or Parallelism(), checkpoint or Checkpointing(), problem or ProblemSettings()
    fitted = _problem(model, variant, trials, problem, problem.fixed, evaluation=False)
    searches = _searches(fitted, search.optimiser, search.budget, search.seed, parallel.restarts, search.annealing,
                         checkpoint.path, checkpoint.resume, checkpoint.pause_after, progress, parallel.workers,
                         parallel.scheduler)
    return _fit_result(fitted, "determination", searches)


def evaluate(model: ModelDescription, variant: str, trial: RecordedTrial, shared: Mapping[str, float], *,
             search: SearchSettings | None = None, parallel: Parallelism | None = None,
             checkpoint: Checkpointing | None = None, problem: ProblemSettings | None = None,
             progress: bool = False, **search_fields: Any) -> FitResult:
    """Match a further trial with the shared set fixed: only its own four values vary,
    within the bounds file's tight (``evaluation_half_width``) bounds.

    Arguments as :func:`determine` (the budget's default: 2,000 evaluations; one search,
    whose trials a Dask ``parallel.scheduler`` may run).
    """
    search = _search(search, search_fields, budget=2000)
    parallel, checkpoint, problem = parallel or Parallelism(), checkpoint or Checkpointing(), problem or ProblemSettings()
    fitted = _problem(model, variant, [trial], problem, shared, evaluation=True)
    result = run_search(fitted, search.optimiser, budget=search.budget, seed=search.seed, settings=search.annealing,
                        checkpoint=checkpoint.path, resume=checkpoint.resume, pause_after=checkpoint.pause_after,
                        progress=progress, scheduler=parallel.scheduler)
    return _fit_result(fitted, "evaluation", [result])


def run_searches(problem: Problem, search: SearchSettings, parallel: Parallelism, checkpoint: Checkpointing,
                 progress: bool = False) -> list[SearchResult]:
    """The independent searches of any problem (a fit's, or a technique's match or
    optimisation): ``parallel.restarts`` of them on local processes or a Dask cluster,
    checkpointed and stopped together as a determination's are."""
    return _searches(problem, search.optimiser, search.budget, search.seed, parallel.restarts, search.annealing,
                     checkpoint.path, checkpoint.resume, checkpoint.pause_after, progress, parallel.workers,
                     parallel.scheduler)


__all__ = ["Checkpointing", "FitResult", "OPTIMISERS", "Parallelism", "ProblemSettings", "SearchSettings",
           "determine", "evaluate", "run_search", "run_searches"]
