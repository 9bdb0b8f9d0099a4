"""Run the reference protocol: for each variant, determination on three trials and
evaluation on a fourth; then simulate every trial with its fitted values.

Fits checkpoint into the output folder, so a stopped study resumes (``resume=True``)
with nothing lost and ends where an uninterrupted one would.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

from anglesim.files import prepare_output
from anglesim.model.description import ModelDescription
from anglesim.model.trial import RecordedTrial
from anglesim.recording.athlete import select_model
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.search.fit import FitResult, determine, evaluate
from anglesim.simulation.output import write_result
from anglesim.search.settings import Checkpointing, Parallelism, SearchSettings
from anglesim.simulation.simulate import SimulationResult, Simulator
from anglesim.simulation.trials import load_trials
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
    model: str = ""  # the model's name (a study of several models labels its variants by model)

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
    """A study's fits: ``variants`` by label (the variant, or ``"<variant> <model>"`` in a
    study of several models, :func:`variant_label`); ``model`` and ``trials`` are the first
    model's, ``models`` and ``model_trials`` every model's by name (its trials carry its drive)."""

    config: StudyConfig
    model: ModelDescription
    trials: dict[str, RecordedTrial]
    variants: dict[str, VariantOutcome]
    elapsed_s: float
    sensitivity: list[dict] | None = None  # anglesim.study.sensitivity rows, when asked for
    models: dict[str, ModelDescription] = field(default_factory=dict)
    model_trials: dict[str, dict[str, RecordedTrial]] = field(default_factory=dict)

    def model_of(self, label: str) -> ModelDescription:
        """The model a variant label was fitted on."""
        return self.models.get(self.variants[label].model, self.model)

    def trials_of(self, label: str) -> dict[str, RecordedTrial]:
        """The trials as prepared for the model of a variant label."""
        return self.model_trials.get(self.variants[label].model, self.trials)


def variant_label(variant: str, model: ModelDescription, several: bool) -> str:
    """A variant's column label: ``PM``, or in a study of several models ``PM fast_bowler``."""
    return f"{variant} {model.name}" if several else variant


def study_model(config: StudyConfig) -> ModelDescription:
    """The model of the study (:func:`anglesim.recording.athlete.select_model`)."""
    common = config.recording
    return select_model(config.model, config.measurements, [*config.determination, config.evaluation],
                        bowling_arm=common.get("bowling_arm"), front_foot=common.get("front_foot"),
                        mass_kg=common.get("mass_kg"), height_m=common.get("height_m"))


def refuse_partial_scores(trials, allowed: bool) -> None:
    """Refuse to compare variants on fewer score components than the paper's four, unless allowed.

    Raises
    ------
    ValueError
        Naming each trial and the components it lacks (F1 without force plates, F4
        without a ball release velocity), and the setting that allows it.
    """
    from anglesim.score.score import omitted_components

    lacking = {t.name: omitted_components(t) for t in trials}
    lacking = {name: c for name, c in lacking.items() if c}
    if lacking and not allowed:
        listed = "; ".join(f"{name} has no {', '.join(c)}" for name, c in lacking.items())
        raise ValueError(f"the variants would be compared on fewer score components than the paper's F1-F4 "
                         f"({listed}); set allow_partial_score = true in [study] to compare them anyway")


def run_study(config: StudyConfig, out: str | Path, *, resume: bool = False, progress: bool = False,
              say: Callable[[str], None] = lambda s: None, workers: int | None = None,
              scheduler: str | None = None) -> StudyOutcome:
    """Run the study of ``config``, checkpointing into ``out/checkpoints``.

    ``out`` is made and checked writable first. Each fit is written to
    ``out/fits/VARIANT/STAGE`` (a stopped one too, headed partial, before
    :class:`StudyInterrupted`), and each fitted simulation's time series and summary to
    ``out/simulations/VARIANT/TRIAL``; in a study of several models (``config.models``)
    under ``MODEL/VARIANT`` and with checkpoints ``MODEL-VARIANT-STAGE.ckpt``.
    """
    t0 = time.monotonic()
    out = prepare_output(out, "--out")
    specs = config.model_specs
    several = len(specs) > 1
    models: dict[str, ModelDescription] = {}
    model_trials: dict[str, dict[str, RecordedTrial]] = {}
    variants: dict[str, VariantOutcome] = {}
    for spec in specs:
        model, trials = _model_and_trials(config, spec, say)
        if model.name in models:
            raise ValueError(f"the study names the model {model.name!r} twice")
        models[model.name], model_trials[model.name] = model, trials
        for variant in config.variants:
            label = variant_label(variant, model, several)
            variants[label] = _run_variant(config, model, variant, trials, out, several, resume, progress, say,
                                           workers, scheduler)
    first = next(iter(models))
    return StudyOutcome(config, models[first], model_trials[first], variants, time.monotonic() - t0,
                        models=models if several else {}, model_trials=model_trials if several else {})


def _model_and_trials(config: StudyConfig, spec: str | None, say: Callable[[str], None]
                      ) -> tuple[ModelDescription, dict[str, RecordedTrial]]:
    """One model of the study and the study's trials prepared for it (its drive channels)."""
    part = replace(config, model=spec) if config.models else config
    model = study_model(part)
    say(f"model {model.name}: {len(model.segments)} segments, athlete {model.athlete_mass_kg:.1f} kg")
    specs = list(config.determination) + [config.evaluation]
    trials = {t.name: t for t in load_trials(specs, model=model, options=part.recording_options)}
    model = model_with_landmarks(model, list(trials.values()))
    refuse_partial_scores(trials.values(), config.allow_partial_score)
    names = list(trials)
    say(f"trials: determination {', '.join(names[:-1])}; evaluation {names[-1]}")
    return model, trials


def _run_variant(config: StudyConfig, model: ModelDescription, variant: str, trials: dict[str, RecordedTrial],
                 out: Path, several: bool, resume: bool, progress: bool, say: Callable[[str], None],
                 workers: int | None, scheduler: str | None) -> VariantOutcome:
    """One variant of one model: its independent determinations, their evaluations, and the
    simulations of every trial with the fitted values (written into ``out``)."""
    names = list(trials)
    det_trials = [trials[n] for n in names[:-1]]
    ev_trial = trials[names[-1]]
    checkpoints = out / "checkpoints"
    tag = f"{model.name}-{variant}" if several else variant
    name = f"{model.name} {variant}" if several else variant
    det_ckpt = checkpoints / f"{tag}-determination.ckpt"
    ev_ckpt = checkpoints / f"{tag}-evaluation.ckpt"
    b = config.budget
    n = config.searches
    say(f"{name}: determination, {n} independent searches x {b.determination_evaluations} evaluations "
        f"({config.chosen_optimiser}, seeds {config.seed} to {config.seed + n - 1})")
    det = determine(model, variant, det_trials,
                    search=SearchSettings(config.chosen_optimiser, b.determination_evaluations, config.seed,
                                          b.annealing),
                    parallel=Parallelism(n, workers, scheduler),
                    checkpoint=Checkpointing(det_ckpt, resume and _exists(det_ckpt, n)),
                    progress=progress)
    folder = Path(model.name) / variant if several else Path(variant)
    fit_dir = out / "fits" / folder
    _stopped(det, "determination", name, fit_dir)
    say(f"{name}: determination F = {det.objective:.2f} (searches: "
        f"{', '.join(f'{f:.2f}' for f in det.searches_F)}); evaluation on {ev_trial.name}")
    evs = _evaluations(model, variant, ev_trial, det, config, ev_ckpt, resume, progress, scheduler)
    for e in evs:
        _stopped(e, "evaluation", name, fit_dir)
    ev = evs[next(k for k, r in enumerate(det.searches) if r is det.search)]
    outcome = VariantOutcome(variant, det, ev, evaluations=evs, model=model.name)
    for fit in (det, ev):
        for trial_name, values in fit.per_trial.items():
            sim = Simulator.for_trial(model, variant, trials[trial_name])
            outcome.simulators[trial_name] = sim
            outcome.simulations[trial_name] = sim.run(fit.shared, values)
            write_result(sim, outcome.simulations[trial_name], out / "simulations" / folder / trial_name,
                         extra={"trial": trial_name, "variant": variant, "model": model.name, "stage": fit.stage,
                                "parameters": str(fit_dir / fit.stage / "parameters.toml")})
    det.write(fit_dir / "determination")
    ev.write(fit_dir / "evaluation")
    say(f"{name}: evaluation F = {ev.objective:.2f}")
    return outcome


def _evaluations(model: ModelDescription, variant: str, trial: RecordedTrial, det: FitResult, config: StudyConfig,
                 checkpoint: Path, resume: bool, progress: bool, scheduler: str | None) -> list[FitResult]:
    """One evaluation per independent determination search, with that search's shared
    parameters (seeds follow the searches'). One after another: an evaluation fits only
    four values on one trial, seconds each."""
    b = config.budget
    n = len(det.searches_shared)
    out = []
    for k, shared in enumerate(det.searches_shared):
        ckpt = checkpoint if n == 1 else Path(f"{checkpoint}.{k}")
        out.append(evaluate(model, variant, trial, shared,
                            search=SearchSettings(config.chosen_optimiser, b.evaluation_evaluations, config.seed + k,
                                                  b.annealing),
                            parallel=Parallelism(scheduler=scheduler),
                            checkpoint=Checkpointing(ckpt, resume and ckpt.exists()), progress=progress))
    return out


def _exists(checkpoint: Path, restarts: int) -> bool:
    """Whether a fit has a checkpoint to resume (of several searches, a missing one was
    stopped before it began, and begins afresh)."""
    if restarts == 1:
        return checkpoint.exists()
    return any(Path(f"{checkpoint}.{k}").exists() for k in range(restarts))


class StudyInterrupted(RuntimeError):
    """A fit stopped before its end; its checkpoint lets the study resume."""


def _stopped(fit: FitResult, stage: str, variant: str, fit_dir: Path) -> None:
    """Raise :class:`StudyInterrupted` if a search of ``fit`` was stopped, after writing
    the partial fit (headed so) where the finished one would go."""
    if fit.status.resumable:
        paths = fit.write(fit_dir / stage)
        stopped = "; ".join(r.message for r in fit.searches if r.status.resumable)
        raise StudyInterrupted(f"{variant} {stage} {fit.status} ({stopped}); the partial fit is in "
                               f"{paths['json'].parent}; run again with --resume")

