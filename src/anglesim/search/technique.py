"""Matching the torque-driven model to a delivery, then optimising its technique (SPEC §8).

- :func:`match`: the study's viscoelastic parameters fixed, one delivery matched by
  varying the activations of every torque-driven joint's generators (and the trial's own
  four values within the study's tight evaluation bounds); the score is
  :class:`anglesim.score.technique.MatchScore` (F1–F4 plus each torque-driven joint's
  angle RMS, with the study's penalties).
- :func:`optimise`: from a match, the ball's release speed maximised over the same
  activation parameters, worst over onset perturbations (±5 ms by default), with the
  constraints a user sets (``anglesim.score.technique.Constraints``) as penalties.

Both are problems of the existing searches (:func:`anglesim.search.fit.run_searches`):
annealing or CMA-ES, checkpoints and resume, progress bars, restarts on local processes or
a Dask cluster. A :class:`TechniqueProblem` is plain data like a fit's
:class:`~anglesim.search.objective.Problem`, so workers build its runner themselves.
"""

from __future__ import annotations

import hashlib
import math
import pickle
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Mapping, Sequence

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.strength import DEFAULT_STRENGTH
from anglesim.model.names import TrialParameterName, trial_parameter
from anglesim.model.trial import TRIAL_VALUE_NAMES, RecordedTrial, TrialValues
from anglesim.score.score import DIVERGED_SCORE, ScoringTarget, TrialScore, score_result
from anglesim.score.technique import (Constraints, DeliveryMeasures, MatchScore, OptimisationScore,
                                      delivery_measures, match_score, worst_over)
from anglesim.model.activations import ActivationHistory
from anglesim.search.activations import (Activations, ScheduleBounds, activation_entries, activations_from_values, changes,
                                         generator_names, history_dict, perturbations)
from anglesim.search.fit import run_searches
from anglesim.search.objective import Problem
from anglesim.search.result import SearchResult
from anglesim.search.settings import Checkpointing, Parallelism, ProblemSettings, SearchSettings
from anglesim.search.space import ParameterSpace, build_space, load_bounds
from anglesim.search.torque_runs import TorqueRunner, joint_limits_rad, recorded_joint_angles, torque_joints

TASKS = ("match", "optimise")


@dataclass(frozen=True)
class TechniqueProblem(Problem):
    """A match or an optimisation of one delivery: plain data, sent to workers.

    Beside a fit's fields: ``task`` (``"match"`` or ``"optimise"``), the fixed shared
    viscoelastic parameters, the generators searched and their ramps per chain; for an
    optimisation the constraints, the matched delivery's measures they compare with, and
    the onset perturbations (names, shift in s). ``cma_sigma0``: CMA-ES's first step, a
    fraction of each range (0.25 a fit's; smaller from a good start).
    """

    task: str = "match"
    shared: Mapping[str, float] = field(default_factory=dict)
    generators: tuple[str, ...] = ()
    ramps: int = 2
    constraints: Constraints = field(default_factory=Constraints)
    matched: DeliveryMeasures | None = None
    #: the matched delivery under each perturbation: what each perturbed delivery's constraints compare with
    matched_perturbed: tuple[DeliveryMeasures, ...] = ()
    perturbation_names: tuple[str, ...] = ("none",)
    shift_s: float = 0.005
    strength: str = DEFAULT_STRENGTH
    cma_sigma0: float = 0.25

    @cached_property
    def key(self) -> str:
        return hashlib.sha1(pickle.dumps((super().key, self.task, sorted(self.shared.items()), self.generators,
                                          self.ramps, self.constraints, self.matched,
                                          *((self.matched_perturbed,) if self.matched_perturbed else ()),
                                          self.perturbation_names,
                                          self.shift_s, self.space.names, self.space.start.tolist(),
                                          str(self.strength), self.cma_sigma0))).hexdigest()[:16]

    @property
    def joints(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(g.rsplit(".", 1)[0] for g in self.generators))

    def split(self, free: np.ndarray) -> tuple[dict[str, ActivationHistory], TrialValues]:
        """The activations and the trial's own values of a point of the search."""
        named = self.space.values(np.asarray(free, dtype=float))
        trial = self.trials[0].name
        values = TrialValues(**{p: named[trial_parameter(trial, p)] for p in TRIAL_VALUE_NAMES})
        return activations_from_values(self.generators, self.ramps, named), values

    def scorer(self, threads: int | None = None) -> "TechniqueScorer":
        return TechniqueScorer(self)


class TechniqueScorer:
    """A technique problem's runner in this process: scores a point (a match's
    :class:`MatchScore`, an optimisation's :class:`OptimisationScore`) behind a fit's
    scorer interface."""

    def __init__(self, problem: TechniqueProblem):
        self.problem = problem
        trial = problem.trials[0]
        self.runner = TorqueRunner(problem.model, problem.variant, trial, problem.max_step_s, problem.placement,
                                   problem.strength)
        self.target = ScoringTarget.of(trial, self.runner.output_times, problem.scoring_window)
        self.recorded = recorded_joint_angles(trial, problem.joints, self.runner.output_times)
        self.joint_limits = joint_limits_rad(problem.model)
        self.perturbations = perturbations(problem.joints, problem.shift_s, problem.perturbation_names)

    def run(self, free: np.ndarray, activations: Activations | None = None):  # noqa: ANN201
        """The simulation of a point (with other ``activations`` where given)."""
        acts, values = self.problem.split(free)
        return self.runner.run(self.problem.shared, values, activations if activations is not None else acts)

    def _match(self, result) -> MatchScore:  # noqa: ANN001
        base = score_result(result, self.target, self.runner.limits)
        return match_score(base, self.runner.joint_angles(result), self.recorded, self.target.n)

    def measures(self, result) -> DeliveryMeasures:  # noqa: ANN001
        """What the optimisation reads of a simulated delivery."""
        if not result.success:
            study = {}
        else:
            study = {k: v for k, v in score_result(result, self.target, self.runner.limits).penalties.items()}
        return delivery_measures(result.time_s, result.grf_N, result.ball_release_time_s,
                                 result.ball_release_velocity_m_per_s, self.runner.joint_angles(result), study,
                                 result.success)

    def score(self, index: int, free: np.ndarray):  # noqa: ANN201
        acts, values = self.problem.split(free)
        trial = self.problem.trials[0]
        try:
            if self.problem.task == "match":
                return self._match(self.runner.run(self.problem.shared, values, acts))
            measured = [self.measures(self.runner.run(self.problem.shared, values, p.apply(acts)))
                        for p in self.perturbations]
        except (ValueError, FloatingPointError) as exc:  # a point the engine refuses
            return _refused(self.problem, trial.name, exc)
        return worst_over(trial.name, measured, self.problem.matched_perturbed or self.problem.matched,
                          self.problem.constraints, self.joint_limits)

    def score_points(self, points: Sequence[np.ndarray]) -> list[list[Any]]:
        return [[self.score(0, p)] for p in points]

    def close(self) -> None:
        self.runner.close()


def _refused(problem: TechniqueProblem, trial: str, exc: Exception):  # noqa: ANN202
    base = TrialScore(trial, math.nan, math.nan, math.nan, math.nan, DIVERGED_SCORE, {f"refused: {exc}": 0.0})
    if problem.task == "match":
        return MatchScore(base, {j: math.nan for j in problem.joints})
    nan = DeliveryMeasures(math.nan, math.nan, math.nan, math.nan, {}, {}, diverged=True)
    return OptimisationScore(trial, (math.nan,), (nan,), ((),))


def _space(entries, trial_space: ParameterSpace, free_trial: bool) -> ParameterSpace:
    """The activation parameters followed by the trial's own four values (free within the
    evaluation bounds, or held at their start)."""
    keep = [k for k, n in enumerate(trial_space.names) if TrialParameterName.is_per_trial(n)]
    fixed = trial_space.fixed[keep] if free_trial else np.ones(len(keep), dtype=bool)
    return ParameterSpace(
        tuple(e.name for e in entries) + tuple(trial_space.names[k] for k in keep),
        np.array([e.lower for e in entries] + [trial_space.lower[k] for k in keep]),
        np.array([e.upper for e in entries] + [trial_space.upper[k] for k in keep]),
        np.array([e.start for e in entries] + [trial_space.start[k] for k in keep]),
        np.concatenate([np.array([e.lower == e.upper for e in entries], dtype=bool), fixed]),
        tuple(e.unit for e in entries) + tuple(trial_space.units[k] for k in keep),
        trial_space.trials, np.full(len(entries) + len(keep), math.nan))


@dataclass
class TechniqueFit:
    """A match or an optimisation, explained: the best point's activations, the trial's
    own values, its score and the searches that found it.

    Attributes
    ----------
    task : {"match", "optimise"}
    activations : dict generator -> ActivationHistory
    values : TrialValues
    score : MatchScore or OptimisationScore
    search : SearchResult
        The best search; ``restarts`` holds every independent one.
    at_limits : dict
        Every searched value within 2 % of its range of a bound.
    problem : TechniqueProblem
        What was searched (to simulate the answer again).
    """

    task: str
    trial: str
    activations: dict[str, ActivationHistory]
    values: TrialValues
    score: Any
    search: SearchResult
    restarts: list[SearchResult]
    at_limits: dict[str, dict[str, Any]]
    problem: TechniqueProblem = field(repr=False)

    @property
    def searches(self) -> list[SearchResult]:
        return self.restarts or [self.search]

    @property
    def status(self) -> str:
        statuses = {r.status for r in self.searches}
        return next((s for s in ("interrupted", "paused") if s in statuses), "completed")

    @property
    def nfev(self) -> int:
        return sum(r.nfev for r in self.searches)

    def simulate(self, activations: Activations | None = None):  # noqa: ANN201
        """``(runner, result)``: the answer simulated again (with other ``activations`` where given)."""
        runner = TorqueRunner(self.problem.model, self.problem.variant, self.problem.trials[0],
                              self.problem.max_step_s, self.problem.placement, self.problem.strength)
        acts = self.activations if activations is None else activations
        return runner, runner.run(self.problem.shared, self.values, acts)

    def as_dict(self) -> dict[str, Any]:
        return {"task": self.task, "trial": self.trial, "status": self.status, "evaluations": self.nfev,
                "optimiser": self.search.optimiser, "message": self.search.message,
                "elapsed_s": sum(r.elapsed_s for r in self.searches), "score": self.score.as_dict(),
                "activations": {g: history_dict(h) for g, h in self.activations.items()}, "values": dict(self.values),
                "at_limits": self.at_limits,
                "searches": [{"seed": r.seed, "objective": r.fun, "evaluations": r.nfev, "status": r.status}
                             for r in self.searches],
                "history": [[int(n), float(v)] for n, v in self.search.history]}


def _fit(problem: TechniqueProblem, searches: list[SearchResult]) -> TechniqueFit:
    best = min(searches, key=lambda r: (r.fun if math.isfinite(r.fun) else math.inf, r.seed))
    acts, values = problem.split(best.x)
    score = best.detail[0] if best.detail else None
    return TechniqueFit(problem.task, problem.trials[0].name, acts, values, score, best,
                        searches if len(searches) > 1 else [], problem.space.at_limits(best.x), problem)


def match(model: ModelDescription, variant: str, trial: RecordedTrial, shared: Mapping[str, float], *,
          schedule: ScheduleBounds | None = None, start: Activations | None = None,
          search: SearchSettings | None = None, parallel: Parallelism | None = None,
          checkpoint: Checkpointing | None = None, problem: ProblemSettings | None = None, progress: bool = False,
          free_trial_values: bool = True, strength: str = DEFAULT_STRENGTH, start_values: TrialValues | None = None,
          cma_sigma0: float = 0.25, **search_fields: Any) -> TechniqueFit:
    """Match the torque-driven ``model`` to one delivery.

    Parameters
    ----------
    model : ModelDescription
        With at least one ``drive = "torque"`` joint.
    variant : {"PM", "HM", "TM"}
    trial : RecordedTrial
    shared : mapping
        The viscoelastic parameters, fixed (a study's determination).
    schedule : ScheduleBounds, optional
        Ramps per generator and the bounds of each activation parameter.
    start : activations, optional
        Where the search starts (default: the schedule's start values; a good start is
        :func:`anglesim.search.playback.playback_activations`, the moment playback's).
    start_values : TrialValues, optional
        Where the trial's own four values start (default: the recorded ones), clipped
        into their bounds: an angle-driven evaluation's, say.
    cma_sigma0 : float
        CMA-ES's first step, a fraction of each parameter's range (smaller from a good start).
    search, parallel, checkpoint, problem
        As :func:`anglesim.search.fit.determine` (budget default 4,000 evaluations).
    free_trial_values : bool
        Vary the trial's own four values within the bounds file's evaluation half-widths.
    strength : str or path
        The generators' strength preset (``anglesim.model.strength``).

    Raises
    ------
    ParameterError
        A model with no torque-driven joint; bounds that exclude their start.
    """
    settings = problem or ProblemSettings()
    schedule = schedule or ScheduleBounds()
    search = (search or SearchSettings(budget=4000)).with_fields(search_fields)
    joints = torque_joints(model)
    generators = generator_names(joints)
    bounds = settings.bounds if isinstance(settings.bounds, Mapping) else load_bounds(settings.bounds)
    trial_space = build_space(model, [trial], bounds, shared_fixed=shared, evaluation=True)
    if start_values is not None:
        trial_space = _started(trial_space, trial.name, start_values)
    space = _space(activation_entries(generators, schedule, start), trial_space, free_trial_values)
    space.check_start()
    step = {"max_step_s": settings.max_step_s} if settings.max_step_s else {}
    tp = TechniqueProblem(model, variant, (trial,), space, scoring_window=settings.scoring_window,
                          placement=settings.placement, task="match", shared=dict(shared), generators=generators,
                          ramps=schedule.ramps, strength=str(strength), cma_sigma0=cma_sigma0, **step)
    searches = run_searches(tp, search, parallel or Parallelism(), checkpoint or Checkpointing(), progress)
    return _fit(tp, searches)


def _started(space: ParameterSpace, trial: str, values: TrialValues) -> ParameterSpace:
    """``space`` with the trial's own values starting at ``values`` (clipped into the bounds)."""
    start = space.start.copy()
    for k, n in enumerate(space.names):
        name = TrialParameterName.parse(n) if TrialParameterName.is_per_trial(n) else None
        p = name.value if name is not None and name.trial == trial else None
        if p is not None and math.isfinite(float(values[p])):
            start[k] = min(max(float(values[p]), space.lower[k]), space.upper[k])
    return replace(space, start=start)


def _trial_values_space(trial: RecordedTrial, values: TrialValues) -> ParameterSpace:
    """The trial's own four values held at ``values``."""
    v = [float(values[p]) for p in TRIAL_VALUE_NAMES]
    n = len(v)
    return ParameterSpace(tuple(trial_parameter(trial.name, p) for p in TRIAL_VALUE_NAMES), np.array(v), np.array(v), np.array(v),
                          np.ones(n, dtype=bool), ("m/s", "m/s", "rad/s", "s"), (trial.name,), np.full(n, math.nan))


def optimisation_problem(model: ModelDescription, variant: str, trial: RecordedTrial, shared: Mapping[str, float],
                         activations: Activations, values: TrialValues, *, schedule: ScheduleBounds | None = None,
                         constraints: Constraints | None = None, shift_ms: float = 5.0,
                         perturbation_names: Sequence[str] | None = None,
                         problem: ProblemSettings | None = None, strength: str = DEFAULT_STRENGTH) -> TechniqueProblem:
    """The optimisation of a delivery (``activations`` and the trial's ``values``, which
    stay as they are): its space starts at ``activations``, and its constraints compare
    with this delivery's measures."""
    from anglesim.search.activations import PERTURBATIONS

    settings = problem or ProblemSettings()
    generators = generator_names(torque_joints(model))
    schedule = schedule or ScheduleBounds(ramps=len(next(iter(activations.values())).ramps))
    space = _space(activation_entries(generators, schedule, activations), _trial_values_space(trial, values), False)
    space.check_start()
    step = {"max_step_s": settings.max_step_s} if settings.max_step_s else {}
    names = tuple(perturbation_names) if perturbation_names is not None else PERTURBATIONS
    tp = TechniqueProblem(model, variant, (trial,), space, scoring_window=settings.scoring_window,
                          placement=settings.placement, task="optimise", shared=dict(shared), generators=generators,
                          ramps=schedule.ramps, constraints=constraints or Constraints(),
                          perturbation_names=names, shift_s=shift_ms * 1e-3, strength=str(strength), **step)
    scorer = TechniqueScorer(tp)
    try:
        measured = scorer.measures(scorer.runner.run(tp.shared, values, activations))
        # the match's own perturbed deliveries are the limits of the optimum's: the match is feasible
        perturbed = tuple(scorer.measures(scorer.runner.run(tp.shared, values, p.apply(activations)))
                          for p in scorer.perturbations)
    finally:
        scorer.close()
    return replace(tp, matched=measured, matched_perturbed=perturbed)


def optimise_problem(tp: TechniqueProblem, *, search: SearchSettings | None = None, parallel: Parallelism | None = None,
                     checkpoint: Checkpointing | None = None, progress: bool = False,
                     **search_fields: Any) -> TechniqueFit:
    """Run the searches of an optimisation problem (:func:`optimisation_problem`)."""
    search = (search or SearchSettings(budget=1500)).with_fields(search_fields)
    searches = run_searches(tp, search, parallel or Parallelism(), checkpoint or Checkpointing(), progress)
    return _fit(tp, searches)


def optimise(matched: TechniqueFit, *, constraints: Constraints | None = None, shift_ms: float = 5.0,
             perturbation_names: Sequence[str] | None = None, schedule: ScheduleBounds | None = None,
             search: SearchSettings | None = None, parallel: Parallelism | None = None,
             checkpoint: Checkpointing | None = None, progress: bool = False, cma_sigma0: float | None = None,
             **search_fields: Any) -> TechniqueFit:
    """Maximise the ball's release speed from the match ``matched``.

    The activations of the match are the start; the trial's own values (the run-up's
    velocities and the release time) are held at the match's. The objective is the
    worst speed over ``perturbation_names`` (``anglesim.search.activations.PERTURBATIONS``,
    default all five: the delivery itself, all onsets ``shift_ms`` later or earlier, the
    proximal half later and the distal earlier or the reverse) with the penalties of
    ``constraints`` at the worst-penalised perturbation; the constraints compare with the
    matched delivery. ``cma_sigma0``: CMA-ES's first step (default: the match's).
    """
    base = matched.problem
    settings = ProblemSettings(max_step_s=base.max_step_s, scoring_window=base.scoring_window,
                               placement=base.placement)
    tp = optimisation_problem(base.model, base.variant, base.trials[0], base.shared, matched.activations,
                              matched.values, schedule=schedule or ScheduleBounds(ramps=base.ramps),
                              constraints=constraints, shift_ms=shift_ms, perturbation_names=perturbation_names,
                              problem=settings, strength=base.strength)
    tp = replace(tp, cma_sigma0=base.cma_sigma0 if cma_sigma0 is None else cma_sigma0)
    return optimise_problem(tp, search=search, parallel=parallel, checkpoint=checkpoint, progress=progress,
                            **search_fields)


def activation_changes(matched: TechniqueFit, optimised: TechniqueFit) -> list[dict[str, Any]]:
    """What the optimisation changed, generator by generator (tidy rows)."""
    return changes(matched.activations, optimised.activations)


__all__ = ["TASKS", "TechniqueFit", "TechniqueProblem", "TechniqueScorer", "activation_changes", "match",
           "optimisation_problem", "optimise", "optimise_problem"]
