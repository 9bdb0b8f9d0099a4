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
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from anglesim.model.description import ModelDescription, check_variant
from anglesim.model.parameters import dump_parameters
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.score.score import TrialScore
from anglesim.search.annealing import AnnealingSettings, anneal
from anglesim.search.cmaes import cma_es
from anglesim.search.objective import Objective, Problem, make_evaluator
from anglesim.search.result import SearchResult
from anglesim.search.space import build_space, load_bounds

OPTIMISERS = ("annealing", "cma-es")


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
    searches_shared : list of dict
        Each independent search's shared parameters (the order of :attr:`searches`).
    bounds : dict name -> (lower, upper)
        The bounds searched within, SI (fixed values have equal bounds).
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
    searches_shared: list[dict[str, float]] = field(default_factory=list)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def searches(self) -> list[SearchResult]:
        """Every independent search, the best among them."""
        return self.restarts or [self.search]

    @property
    def searches_F(self) -> list[float]:
        """Each search's final F: the mean over the trials of F (Eq. 7, without
        penalties) at the best point that search found."""
        return [float(np.mean([s.F for s in r.detail])) if r.detail else math.nan for r in self.searches]

    @property
    def success(self) -> bool:
        return self.search.success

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
            "success": self.success, "message": self.search.message, "optimiser": self.search.optimiser,
            "seed": self.search.seed, "evaluations": self.nfev, "elapsed_s": self.search.elapsed_s,
            "shared": self.shared, "per_trial": {k: dict(v) for k, v in self.per_trial.items()},
            "scores": [s.as_dict() for s in self.scores], "penalties": self.penalties, "searches": self.searches_F,
            "restarts": [{"seed": r.seed, "objective": r.fun, "evaluations": r.nfev, "message": r.message}
                         for r in self.restarts],
            "history": [[int(n), float(v)] for n, v in self.search.history],
        }

    def write(self, folder: str | Path) -> dict[str, Path]:
        """``fit.json`` (everything) and ``parameters.toml`` (shared, then per trial)."""
        from anglesim.files import atomic_write_text

        folder = Path(folder)
        paths = {"json": folder / "fit.json", "parameters": folder / "parameters.toml"}
        atomic_write_text(paths["json"], json.dumps(self.as_dict(), indent=2, default=float) + "\n")
        text = f"# {self.stage} of variant {self.variant} on {', '.join(self.trials)}: F = {self.objective:.3f}\n"
        text += dump_parameters(self.shared)
        for trial, values in self.per_trial.items():
            text += f"\n# trial {trial}\n" + "\n".join(f"# {k} = {v!r}" for k, v in values.items()) + "\n"
        atomic_write_text(paths["parameters"], text)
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
               scheduler: str | None = None, label: str | None = None, progress_queue=None) -> SearchResult:
    """One search of ``problem``'s space (run here, or as a task on a worker).

    ``progress_queue`` (a multiprocessing queue) receives ``(seed, evaluations, best)``
    every 50 evaluations, for a progress bar in the parent process.
    """
    if optimiser not in OPTIMISERS:
        raise ValueError(f"unknown optimiser {optimiser!r}: choose {', '.join(OPTIMISERS)}")
    objective = Objective(problem, make_evaluator(problem, workers, scheduler))
    single, many = _objective_functions(objective)
    space = problem.space
    label = label or f"{problem.variant} {optimiser}"
    report = None if progress_queue is None else (lambda n, best: progress_queue.put((seed, n, best)))
    try:
        if optimiser == "annealing":
            return anneal(single, space.free_lower, space.free_upper, space.free_start, budget=budget, seed=seed,
                          settings=settings or AnnealingSettings(), checkpoint=checkpoint, resume=resume,
                          pause_after=pause_after, progress=progress, report=report, label=label)
        return cma_es(many, space.free_lower, space.free_upper, space.free_start, budget=budget, seed=seed,
                      checkpoint=checkpoint, resume=resume, pause_after=pause_after, progress=progress,
                      report=report, label=label)
    finally:
        objective.close()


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
    if scheduler:
        from distributed import Client

        client = Client(scheduler)
        try:
            futures = [client.submit(run_search, problem, optimiser, pure=False, **kw) for kw in kwargs]
            return client.gather(futures)
        finally:
            client.close()
    with ProcessPoolExecutor(max_workers=min(restarts, workers or restarts), initializer=one_thread_per_process) as pool:
        if not progress:
            futures = [pool.submit(run_search, problem, optimiser, **kw) for kw in kwargs]
            return [f.result() for f in futures]
        with multiprocessing.Manager() as manager:
            queue = manager.Queue()
            futures = [pool.submit(run_search, problem, optimiser, progress_queue=queue, **kw) for kw in kwargs]
            _follow(futures, queue, restarts * budget, f"{problem.variant} {optimiser} x{restarts}")
            return [f.result() for f in futures]


def _follow(futures, queue, total: int, label: str) -> None:
    """One progress bar over several searches in worker processes, fed by their reports."""
    from concurrent.futures import wait

    from anglesim.search.result import progress_bar

    done: dict[int, int] = {}
    best = math.inf
    bar = progress_bar(total, 0, label, enabled=True)
    try:
        while True:
            finished_all = all(f.done() for f in futures)
            while not queue.empty():
                seed, n, value = queue.get()
                bar.update(n - done.get(seed, 0), best=min(best, value))
                best = min(best, value)
                done[seed] = n
            if finished_all:
                break
            wait(futures, timeout=0.5)
    finally:
        bar.close()


def one_thread_per_process() -> None:
    """A pool worker's compiled kernels run on one thread: the processes share the cores."""
    import numba

    numba.set_num_threads(1)


def _fit_result(problem: Problem, stage: str, searches: list[SearchResult]) -> FitResult:
    best = min(searches, key=lambda r: (r.fun if math.isfinite(r.fun) else math.inf, r.seed))
    shared, per_trial = problem.space.split(best.x)
    scores = list(best.detail) if best.detail is not None else []
    return FitResult(problem.variant, stage, [t.name for t in problem.trials], shared,
                     {t.name: v for t, v in zip(problem.trials, per_trial)}, scores, float(best.fun), best,
                     searches if len(searches) > 1 else [], [problem.space.split(r.x)[0] for r in searches],
                     {n: (float(lo), float(hi)) for n, lo, hi in zip(problem.space.names, problem.space.lower,
                                                                     problem.space.upper)})


def determine(model: ModelDescription, variant: str, trials: Sequence[RecordedTrial], *,
              bounds: Mapping[str, Any] | str | Path | None = None, optimiser: str = "annealing",
              budget: int = 20000, seed: int = 0, restarts: int = 1, settings: AnnealingSettings | None = None,
              workers: int | None = None, scheduler: str | None = None, checkpoint: str | Path | None = None,
              resume: bool = False, pause_after: int | None = None, progress: bool = False,
              fixed: Mapping[str, float] | None = None, max_step_s: float | None = None) -> FitResult:
    """Determine one common parameter set for ``trials`` (paper: three) at once.

    Parameters
    ----------
    budget : int
        Objective evaluations per search (each simulates every trial once).
    restarts : int
        Independent searches (seeds ``seed``, ``seed + 1``, ...) run in parallel; the best
        is kept.
    workers : int, optional
        Local processes (default: one search per process, up to the restarts).
    scheduler : str, optional
        A Dask scheduler address (``tcp://host:8786``): the searches run on its workers.
    fixed : mapping, optional
        Shared parameters held at given values (the rest are searched).
    """
    check_variant(variant)
    bounds = load_bounds(bounds) if not isinstance(bounds, Mapping) else bounds
    space = build_space(model, trials, bounds, shared_fixed=fixed)
    problem = Problem(model, variant, tuple(trials), space, **({"max_step_s": max_step_s} if max_step_s else {}))
    searches = _searches(problem, optimiser, budget, seed, restarts, settings, checkpoint, resume, pause_after,
                         progress, workers, scheduler)
    return _fit_result(problem, "determination", searches)


def evaluate(model: ModelDescription, variant: str, trial: RecordedTrial, shared: Mapping[str, float], *,
             bounds: Mapping[str, Any] | str | Path | None = None, optimiser: str = "annealing", budget: int = 2000,
             seed: int = 0, settings: AnnealingSettings | None = None, checkpoint: str | Path | None = None,
             resume: bool = False, progress: bool = False, scheduler: str | None = None,
             max_step_s: float | None = None) -> FitResult:
    """Match a further trial with the shared set fixed: only its own four values vary,
    within the bounds file's tight (``evaluation_half_width``) bounds."""
    check_variant(variant)
    bounds = load_bounds(bounds) if not isinstance(bounds, Mapping) else bounds
    space = build_space(model, [trial], bounds, shared_fixed=shared, evaluation=True)
    problem = Problem(model, variant, (trial,), space, **({"max_step_s": max_step_s} if max_step_s else {}))
    result = run_search(problem, optimiser, budget=budget, seed=seed, settings=settings, checkpoint=checkpoint,
                        resume=resume, progress=progress, scheduler=scheduler)
    return _fit_result(problem, "evaluation", [result])


__all__ = ["FitResult", "OPTIMISERS", "determine", "evaluate", "one_thread_per_process", "run_search"]
