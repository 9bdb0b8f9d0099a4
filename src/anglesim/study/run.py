"""Run the reference protocol: for each variant, determination on three trials and
evaluation on a fourth; then simulate every trial with its fitted values.

Fits checkpoint into the output folder, so a stopped study resumes (``resume=True``)
with nothing lost and ends where an uninterrupted one would.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from anglesim.model.description import ModelDescription
from anglesim.model.trial import RecordedTrial
from anglesim.recording.athlete import select_model
from anglesim.search.fit import FitResult, determine, evaluate
from anglesim.search.trials import resolve_trials
from anglesim.simulation.simulate import SimulationResult, Simulator
from anglesim.study.config import StudyConfig


@dataclass
class VariantOutcome:
    """One variant's fits and the simulations they give.

    ``determination`` holds every independent search (the best one's values are the
    answer); ``evaluations`` holds one evaluation per search, with that search's shared
    parameters, and ``evaluation`` is the best search's.
    """

    variant: str
    determination: FitResult
    evaluation: FitResult
    simulators: dict[str, Simulator] = field(default_factory=dict)
    simulations: dict[str, SimulationResult] = field(default_factory=dict)
    evaluations: list[FitResult] = field(default_factory=list)

    @property
    def scores(self) -> list:
        return list(self.determination.scores) + list(self.evaluation.scores)

    def searches_F(self, stage: str) -> list[float]:
        """Each independent search's final F (mean over the stage's trials) in ``stage``:
        determination, evaluation, or combined (all the trials, weighted as Table 1)."""
        det = self.determination.searches_F
        ev = [e.searches_F[0] for e in self.evaluations] if self.evaluations else [self.evaluation.searches_F[0]]
        if stage == "determination":
            return det
        if stage == "evaluation":
            return ev
        n_det, n_ev = len(self.determination.trials), len(self.evaluation.trials)
        return [(d * n_det + e * n_ev) / (n_det + n_ev) for d, e in zip(det, ev)]


@dataclass
class StudyOutcome:
    config: StudyConfig
    model: ModelDescription
    trials: dict[str, RecordedTrial]
    variants: dict[str, VariantOutcome]
    elapsed_s: float


def study_model(config: StudyConfig) -> ModelDescription:
    """The model of the study (:func:`anglesim.recording.athlete.select_model`)."""
    return select_model(config.model, config.measurements, [*config.determination, config.evaluation])


def run_study(config: StudyConfig, out: str | Path, *, resume: bool = False, progress: bool = False,
              say: Callable[[str], None] = lambda s: None, workers: int | None = None,
              scheduler: str | None = None) -> StudyOutcome:
    """Run the study of ``config``, checkpointing into ``out/checkpoints``."""
    t0 = time.monotonic()
    out = Path(out)
    model = study_model(config)
    say(f"model {model.name}: {len(model.segments)} segments, athlete {model.athlete_mass_kg:.1f} kg")
    specs = list(config.determination) + [config.evaluation]
    trials = {t.name: t for t in resolve_trials(specs, model, measurement_file=config.measurements)}
    names = list(trials)
    det_trials = [trials[n] for n in names[:-1]]
    ev_trial = trials[names[-1]]
    say(f"trials: determination {', '.join(names[:-1])}; evaluation {names[-1]}")
    checkpoints = out / "checkpoints"
    variants: dict[str, VariantOutcome] = {}
    b = config.budget
    for variant in config.variants:
        det_ckpt = checkpoints / f"{variant}-determination.ckpt"
        ev_ckpt = checkpoints / f"{variant}-evaluation.ckpt"
        n = config.searches
        say(f"{variant}: determination, {n} independent searches x {b.determination_evaluations} evaluations "
            f"({config.optimiser}, seeds {config.seed} to {config.seed + n - 1})")
        det = determine(model, variant, det_trials, optimiser=config.optimiser, budget=b.determination_evaluations,
                        seed=config.seed, restarts=n, settings=b.annealing, workers=workers,
                        scheduler=scheduler, checkpoint=det_ckpt, resume=resume and _exists(det_ckpt, n),
                        progress=progress)
        _stopped(det, "determination", variant)
        say(f"{variant}: determination F = {det.objective:.2f} (searches: "
            f"{', '.join(f'{f:.2f}' for f in det.searches_F)}); evaluation on {ev_trial.name}")
        evs = _evaluations(model, variant, ev_trial, det, config, ev_ckpt, resume, progress, workers, scheduler)
        for e in evs:
            _stopped(e, "evaluation", variant)
        ev = evs[next(k for k, r in enumerate(det.searches) if r is det.search)]
        outcome = VariantOutcome(variant, det, ev, evaluations=evs)
        for fit in (det, ev):
            for name, values in fit.per_trial.items():
                t = trials[name]
                sim = Simulator(model, variant, t.drive, t.t_start, t.t_end, t.initial, t.frame_interval_s)
                outcome.simulators[name] = sim
                outcome.simulations[name] = sim.run(fit.shared, values)
        variants[variant] = outcome
        fit_dir = out / "fits" / variant
        det.write(fit_dir / "determination")
        ev.write(fit_dir / "evaluation")
        say(f"{variant}: evaluation F = {ev.objective:.2f}")
    return StudyOutcome(config, model, trials, variants, time.monotonic() - t0)


def _evaluations(model: ModelDescription, variant: str, trial: RecordedTrial, det: FitResult, config: StudyConfig,
                 checkpoint: Path, resume: bool, progress: bool, workers: int | None,
                 scheduler: str | None) -> list[FitResult]:
    """One evaluation per independent determination search, with that search's shared
    parameters (seeds follow the searches'); in parallel on local processes."""
    b = config.budget
    n = len(det.searches_shared)

    def kwargs(k: int) -> dict:
        ckpt = checkpoint if n == 1 else Path(f"{checkpoint}.{k}")
        return dict(optimiser=config.optimiser, budget=b.evaluation_evaluations, seed=config.seed + k,
                    settings=b.annealing, checkpoint=ckpt, resume=resume and ckpt.exists(), scheduler=scheduler)

    if n == 1 or scheduler:
        return [evaluate(model, variant, trial, shared, progress=progress and n == 1, **kwargs(k))
                for k, shared in enumerate(det.searches_shared)]
    from concurrent.futures import ProcessPoolExecutor

    from anglesim.search.fit import one_thread_per_process

    with ProcessPoolExecutor(max_workers=min(n, workers or n), initializer=one_thread_per_process) as pool:
        futures = [pool.submit(evaluate, model, variant, trial, shared, **kwargs(k))
                   for k, shared in enumerate(det.searches_shared)]
        return [f.result() for f in futures]


def _exists(checkpoint: Path, restarts: int) -> bool:
    if restarts == 1:
        return checkpoint.exists()
    return all(Path(f"{checkpoint}.{k}").exists() for k in range(restarts))


class StudyInterrupted(RuntimeError):
    """A fit stopped before its end; its checkpoint lets the study resume."""


def _stopped(fit: FitResult, stage: str, variant: str) -> None:
    statuses = [r.status for r in (fit.restarts or [fit.search])]
    if any(s in ("interrupted", "paused") for s in statuses):
        raise StudyInterrupted(f"{variant} {stage} stopped ({fit.search.message}); run again with --resume")


def outcome_json(outcome: StudyOutcome) -> dict:
    """Everything of a study as JSON-ready data (without the time histories)."""
    from anglesim.study.report import table1_rows, table2_rows

    variants = {}
    for v, o in outcome.variants.items():
        det, ev = o.determination.as_dict(), o.evaluation.as_dict()
        ev["searches"] = o.searches_F("evaluation")  # every search's evaluation, not only the best's
        variants[v] = {"determination": det, "evaluation": ev, "combined": {"searches": o.searches_F("combined")},
                       "evaluations": [e.as_dict() for e in o.evaluations]}
    return {
        "study": outcome.config.name,
        "budget": outcome.config.budget.name,
        "optimiser": outcome.config.optimiser,
        "seed": outcome.config.seed,
        "searches": outcome.config.searches,
        "model": outcome.model.name,
        "athlete_mass_kg": outcome.model.athlete_mass_kg,
        "trials": {"determination": list(outcome.trials)[:-1], "evaluation": list(outcome.trials)[-1]},
        "table1": table1_rows(outcome),
        "table2": table2_rows(outcome),
        "variants": variants,
        "elapsed_s": outcome.elapsed_s,
    }


def write_json(outcome: StudyOutcome, path: Path) -> Path:
    from anglesim.files import atomic_write_text

    atomic_write_text(path, json.dumps(outcome_json(outcome), indent=2, default=float) + "\n")
    return path
