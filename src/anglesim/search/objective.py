"""The objective of a fit: the mean penalised score over the trials fitted together.

A :class:`Problem` (model, variant, recorded trials, search space) is plain data that can
be sent to other processes or machines; each process builds its simulators from it once
(tabulating every trial's shape) and keeps them. Evaluators say where the trials of one
objective run: in this process, on a local process pool, or on a Dask cluster — the same
code for all three.
"""

from __future__ import annotations

import hashlib
import math
import multiprocessing
import os
import pickle
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import cached_property
from typing import Sequence

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.trial import RecordedTrial
from anglesim.score.score import DIVERGED_SCORE, ScoringTarget, TrialScore, combine, score_result, score_series
from anglesim.search.space import ParameterSpace
from anglesim.simulation.simulate import DEFAULT_MAX_STEP_S, Simulator, SimulatorGroup, kernel_threads


@dataclass(frozen=True)
class Problem:
    """What one fit is about: a model variant, its trials and the space searched."""

    model: ModelDescription
    variant: str
    trials: tuple[RecordedTrial, ...]
    space: ParameterSpace
    max_step_s: float = DEFAULT_MAX_STEP_S
    scoring_window: str = "release"  # F1 and F3 over contact to release (anglesim.score.score)
    placement: str = "front_foot"  # the model's start (anglesim.simulation.simulate.Simulator)

    @cached_property
    def key(self) -> str:
        """A content hash: processes that receive the same problem share its simulators.

        Cached: a Dask worker asks for it with every task."""
        return hashlib.sha1(pickle.dumps((self.model, self.variant, [t.name for t in self.trials],
                                          self.space.names, self.max_step_s, self.scoring_window,
                                          self.placement))).hexdigest()[:16]

    def scorer(self, threads: int | None = None) -> "TrialScorer":
        """What scores this problem's points in a process (a problem of another kind, a
        technique's match say, scores its own way behind the same interface)."""
        return TrialScorer(self, threads)


@dataclass(frozen=True)
class ObjectiveValue:
    """The objective at one point: its value and each trial's score."""

    value: float
    scores: tuple[TrialScore, ...]


class TrialScorer:
    """The simulators of one problem in this process; scores one trial, or every trial of
    many points with the simulations spread over threads (:class:`SimulatorGroup`)."""

    def __init__(self, problem: Problem, threads: int | None = None):
        self.problem = problem
        self.simulators = [
            Simulator.for_trial(problem.model, problem.variant, t, max_step_s=problem.max_step_s,
                                placement=problem.placement)
            for t in problem.trials
        ]
        self.limits = self.simulators[0].compiled.penalty_limits if self.simulators else None
        self.targets = [ScoringTarget.of(t, sim.output_times, problem.scoring_window)
                        for t, sim in zip(problem.trials, self.simulators)]
        self.group = SimulatorGroup(self.simulators) if self.simulators else None
        self.threads = threads
        self._shared_names = self.simulators[0].compiled.parameters.names if self.simulators else ()

    def _split(self, free: np.ndarray):
        """A point's shared vector and per-trial values (``ParameterSpace.engine_values``)."""
        return self.problem.space.engine_values(np.asarray(free, dtype=float), self._shared_names)

    def score(self, index: int, free: np.ndarray) -> TrialScore:
        shared, per_trial = self._split(free)
        trial = self.problem.trials[index]
        try:
            result = self.simulators[index].run(shared, per_trial[index])
        except (ValueError, FloatingPointError) as exc:  # a parameter set the engine refuses
            return _refused(trial, exc)
        return score_result(result, self.targets[index], self.limits)

    def score_points(self, points: Sequence[np.ndarray]) -> list[list[TrialScore]]:
        """Every trial's score at each point, the points spread over ``threads`` threads
        (default ``anglesim.simulation.simulate.kernel_threads``), each preparing, simulating
        and scoring its point's trials.

        The scores are those of :meth:`score` one by one, bit for bit; a point the engine
        refuses is scored alone, so that it does not stop the others. Fewer points than
        threads (an annealing search asks for one at a time) spread their trials instead."""
        points = [np.asarray(p, dtype=float) for p in points]
        threads = kernel_threads() if self.threads is None else self.threads
        if len(points) >= threads:
            return self.group.map(self._score_point, points, threads)
        n = len(self.problem.trials)
        tasks = []
        for p in points:
            shared, per_trial = self._split(p)
            tasks += [(i, shared, per_trial[i]) for i in range(n)]
        try:
            prepared = self.group.prepare(tasks)
        except (ValueError, FloatingPointError):
            return [self._score_point(p) for p in points]
        scores = self.group.results(prepared, threads, then=self._score, series=True)
        return [scores[k * n:(k + 1) * n] for k in range(len(points))]

    def _score_point(self, point: np.ndarray) -> list[TrialScore]:
        n = len(self.problem.trials)
        shared, per_trial = self._split(point)
        try:
            prepared = self.group.prepare([(i, shared, per_trial[i]) for i in range(n)])
        except (ValueError, FloatingPointError):
            return [self.score(i, point) for i in range(n)]
        return self.group.results(prepared, threads=1, then=self._score, series=True)

    def _score(self, index: int, series) -> TrialScore:
        return score_series(series, self.targets[index], self.limits)

    def close(self) -> None:
        if self.group is not None:
            self.group.close()


def _refused(trial: RecordedTrial, exc: Exception) -> TrialScore:
    """The score of a parameter set the engine refuses."""
    return TrialScore(trial.name, math.nan, math.nan, math.nan, math.nan, DIVERGED_SCORE, {f"refused: {exc}": 0.0})


_WORKER_SCORERS: dict[str, TrialScorer] = {}


def _worker_scorer(problem: Problem) -> TrialScorer:
    key = problem.key
    if key not in _WORKER_SCORERS:
        _WORKER_SCORERS.clear()  # one problem at a time per worker keeps memory bounded
        _WORKER_SCORERS[key] = problem.scorer()
    return _WORKER_SCORERS[key]


def _pool_initialiser(problem: Problem, parent: int) -> None:
    import signal

    from anglesim.search.workers import die_with_parent

    # Ctrl-C is for the search in the parent, which stops between proposals and
    # checkpoints; a worker killed mid-evaluation would only lose the evaluation. It
    # holds no state of its own, so it exits at once when the search's process dies.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)
    _worker_scorer(problem)


def _pool_score(key: str, index: int, free: np.ndarray) -> TrialScore:
    return _WORKER_SCORERS[key].score(index, free)


def score_task(problem: Problem, index: int, free: np.ndarray) -> TrialScore:
    """Score one trial of ``problem`` in whatever process runs this (a Dask task)."""
    return _worker_scorer(problem).score(index, free)


class LocalEvaluator:
    """Every trial in this process, the simulations spread over threads.

    ``threads``: default numba's thread count (``NUMBA_NUM_THREADS``,
    ``numba.set_num_threads``), or 1 in a worker process of several searches, which
    spread over the cores already.
    """

    def __init__(self, problem: Problem, threads: int | None = None):
        self.problem = problem
        if threads is None and multiprocessing.parent_process() is not None:
            threads = 1
        self.scorer = problem.scorer(threads)

    def scores(self, free: np.ndarray) -> list[TrialScore]:
        return self.scorer.score_points([free])[0]

    def scores_many(self, points: Sequence[np.ndarray]) -> list[list[TrialScore]]:
        return self.scorer.score_points(points)

    def close(self) -> None:
        self.scorer.close()


class PoolEvaluator:
    """The trials of each evaluation spread over a local process pool.

    Each worker builds the problem's simulators once, when it starts.
    """

    def __init__(self, problem: Problem, workers: int):
        self.problem = problem
        self.key = problem.key
        self.pool = ProcessPoolExecutor(max_workers=workers, initializer=_pool_initialiser,
                                        initargs=(problem, os.getpid()))

    def scores(self, free: np.ndarray) -> list[TrialScore]:
        return self.scores_many([free])[0]

    def scores_many(self, points: Sequence[np.ndarray]) -> list[list[TrialScore]]:
        n = len(self.problem.trials)
        futures = [[self.pool.submit(_pool_score, self.key, i, p) for i in range(n)] for p in points]
        return [[f.result() for f in row] for row in futures]

    def close(self) -> None:
        self.pool.shutdown(cancel_futures=True)


class DaskEvaluator:
    """The trials of each evaluation spread over a Dask distributed cluster.

    Parameters
    ----------
    problem : Problem
    client : distributed.Client
        Connected to the cluster's scheduler; the problem is scattered to every worker
        once and each worker builds its simulators from it on first use.
    """

    def __init__(self, problem: Problem, client, owns_client: bool = False):
        self.problem = problem
        self.client = client
        self.owns_client = owns_client
        self.problem_future = client.scatter(problem, broadcast=True)

    def scores(self, free: np.ndarray) -> list[TrialScore]:
        return self.scores_many([free])[0]

    def scores_many(self, points: Sequence[np.ndarray]) -> list[list[TrialScore]]:
        n = len(self.problem.trials)
        futures = [self.client.submit(score_task, self.problem_future, i, np.asarray(p), pure=False)
                   for p in points for i in range(n)]
        flat = self.client.gather(futures)
        return [flat[k * n:(k + 1) * n] for k in range(len(points))]

    def close(self) -> None:
        if self.owns_client:
            self.client.close()


class Objective:
    """The fit's objective: ``F`` of SPEC §5, the mean penalised score over the trials."""

    def __init__(self, problem: Problem, evaluator=None):
        self.problem = problem
        self.evaluator = evaluator or LocalEvaluator(problem)
        self.evaluations = 0

    def evaluate(self, free: np.ndarray) -> ObjectiveValue:
        scores = tuple(self.evaluator.scores(np.asarray(free, dtype=float)))
        self.evaluations += 1
        return ObjectiveValue(combine(scores), scores)

    def evaluate_many(self, points: Sequence[np.ndarray]) -> list[ObjectiveValue]:
        """Several points at once: an evaluator with workers runs them all in parallel."""
        rows = self.evaluator.scores_many([np.asarray(p, dtype=float) for p in points])
        self.evaluations += len(rows)
        return [ObjectiveValue(combine(r), tuple(r)) for r in rows]

    def __call__(self, free: np.ndarray) -> float:
        return self.evaluate(free).value

    def close(self) -> None:
        self.evaluator.close()


def make_evaluator(problem: Problem, workers: int | None = None, scheduler: str | None = None):
    """The evaluator for a place: a Dask scheduler address, several local workers, or here.

    ``workers=None`` means here (one process); the fits parallelise independent searches
    instead, which costs no communication per evaluation.
    """
    if scheduler:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - depends on the installation
            raise ModuleNotFoundError("a Dask scheduler was given but dask.distributed is not installed: "
                                      "pip install 'anglesim[cluster]'", name="distributed") from exc
        return DaskEvaluator(problem, Client(scheduler), owns_client=True)
    if workers and workers > 1:
        return PoolEvaluator(problem, workers)
    return LocalEvaluator(problem)



__all__ = ["DaskEvaluator", "LocalEvaluator", "Objective", "ObjectiveValue", "PoolEvaluator", "Problem",
           "TrialScorer", "make_evaluator", "score_task"]

