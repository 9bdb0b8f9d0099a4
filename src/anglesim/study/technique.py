"""How could this bowler bowl faster? The determination a match needs, the match, the
optimisation (SPEC §8), from one configuration.

A TOML file (every key optional)::

    [technique]
    delivery = "reference:4"      # the delivery matched and optimised
    variant = "TM"
    study = ""                    # the study configuration of the determination (default: bundled)
    determination = ""            # a study's output folder (or a parameters.toml) to reuse
    torque_joints = []            # joints made torque-driven (default: front hip and knee, bowling shoulder)
    strength = ""                 # the generators' preset (default: fast_bowler_delivery_calibrated)

    [technique.joint_ranges_deg]  # anatomical ranges set on the model (constraint and passive limit)
    right_elbow = [-10.0, 10.0]   # (none by default)
    budget = "default"            # "tiny", "default" (< 30 min on 2 cores), "paper", or a number
    optimiser = ""                # "annealing" or "cma-es" (default: the budget's)
    restarts = 0                  # independent searches of each (default: the budget's)
    seed = 0

    [technique.activation]        # anglesim.search.activations.ScheduleBounds
    ramps = 2
    onset_s = [-0.05, 0.12]

    [technique.constraints]       # anglesim.score.technique.Constraints
    joint_ranges = true
    vertical_force_ratio = 1.0    # the matched delivery's peak vertical force times this; false: none
    braking_force_ratio = 1.0
    release_direction_deg = 2.0
    study_penalties = true

    [technique.robustness]
    shift_ms = 5.0
    perturbations = ["none", "all_later", "all_earlier", "proximal_later", "distal_later"]

Without ``determination``, the study's determination of ``variant`` is run into
``OUT/determination`` (the study's own folder layout, checkpointed), or reused from
there when a finished one is found.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

from anglesim.files import prepare_output, read_toml
from anglesim.model.description import ModelDescription
from anglesim.model.parameters import load_parameters
from anglesim.model.trial import RecordedTrial
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.score.technique import Constraints
from anglesim.search.activations import PERTURBATIONS, ScheduleBounds
from anglesim.search.annealing import AnnealingSettings
from anglesim.search.fit import FitResult, evaluate
from anglesim.search.settings import Checkpointing, Parallelism, SearchSettings
from anglesim.model.strength import load_strength
from anglesim.search.playback import demand_rows, playback_activations, strength_demand
from anglesim.search.technique import TechniqueFit, match, optimise
from anglesim.simulation.trials import load_trials
from anglesim.study.config import BUDGETS, StudyConfig, load_config
from anglesim.study.run import study_model


#: The strength of a technique run unless the config names one: the bundled bowler's
#: torque-driven joints calibrated to his own delivery (docs/technique.md, "Strength").
TECHNIQUE_STRENGTH = "fast_bowler_delivery_calibrated"
#: Joint ranges a technique run sets unless the config names some (the bundled model names
#: none): a torque-driven bowling elbow would want one, e.g. ``right_elbow = [-10, 10]``.
TECHNIQUE_JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {}


@dataclass(frozen=True)
class TechniqueBudget:
    """The size of a technique run: the determination's study budget, then each search's
    evaluations (an optimisation's evaluation simulates every onset perturbation)."""

    name: str
    study: str
    match_evaluations: int
    optimise_evaluations: int
    restarts: int
    optimiser: str
    annealing: AnnealingSettings = field(default_factory=AnnealingSettings)
    #: CMA-ES's first step (a fraction of each range): the match starts at the moment
    #: playback's activations and the optimisation at the match, both near their answers
    cma_sigma0: float = 0.1


TECHNIQUE_BUDGETS = {
    "tiny": TechniqueBudget("tiny", "tiny", 40, 30, 1, "annealing",
                            AnnealingSettings(initial_temperature=1.0, sweeps_per_adjustment=1,
                                              adjustments_per_temperature=1)),
    # sized on this machine's measured CPU time to end within 30 minutes on 2 cores (docs/technique.md):
    # the study's demo determination of TM (about 620 CPU-s), then 2 CMA-ES searches (one a core)
    # of 4,000 match and 1,200 optimisation evaluations (6,000 runs: each point's 5 perturbed
    # deliveries) at about 30 ms CPU a torque-driven run: about 5 min a core
    "default": TechniqueBudget("default", "demo", 4000, 1200, 2, "cma-es"),
    # the group's size of search: Corana's schedule, five searches
    "paper": TechniqueBudget("paper", "paper", 200_000, 100_000, 5, "annealing",
                             AnnealingSettings(initial_temperature=5.0, temperature_reduction=0.85,
                                               sweeps_per_adjustment=20, adjustments_per_temperature=100)),
}


def parse_technique_budget(value: str | int) -> TechniqueBudget:
    """A budget by name, or a number of match evaluations (the optimisation gets a quarter)."""
    if isinstance(value, str) and value in TECHNIQUE_BUDGETS:
        return TECHNIQUE_BUDGETS[value]
    try:
        n = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"budget {value!r}: use {', '.join(TECHNIQUE_BUDGETS)} or a number of evaluations") from None
    if isinstance(value, bool) or n < 1:
        raise ValueError(f"budget {value!r}: at least one evaluation")
    d = TECHNIQUE_BUDGETS["default"]
    return replace(d, name=str(n), match_evaluations=n, optimise_evaluations=max(1, n // 4))


@dataclass(frozen=True)
class TechniqueConfig:
    """What ``anglesim match`` and ``anglesim optimise`` run (module docstring)."""

    delivery: str = "reference:4"
    variant: str = "TM"
    study: str | None = None
    determination: str | None = None
    torque_joints: tuple[str, ...] = ()
    strength: str = TECHNIQUE_STRENGTH
    joint_ranges_deg: Mapping[str, tuple[float, float]] = field(default_factory=lambda: dict(TECHNIQUE_JOINT_RANGES_DEG))
    budget: TechniqueBudget = field(default_factory=lambda: TECHNIQUE_BUDGETS["default"])
    optimiser: str | None = None
    restarts: int | None = None
    seed: int = 0
    schedule: ScheduleBounds = field(default_factory=ScheduleBounds)
    constraints: Constraints = field(default_factory=Constraints)
    shift_ms: float = 5.0
    perturbations: tuple[str, ...] = PERTURBATIONS
    source: str = "defaults"

    @property
    def chosen_optimiser(self) -> str:
        return self.optimiser or self.budget.optimiser

    @property
    def searches(self) -> int:
        return self.restarts or self.budget.restarts

    def study_config(self) -> StudyConfig:
        """The study whose determination the match fixes: its variant alone, at the budget's size."""
        cfg = load_config(self.study)
        return replace(cfg, variants=(self.variant,), budget=BUDGETS[self.budget.study])


def _ratio(value: Any, where: str) -> float | None:
    if value is False:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ValueError(f"{where}: a positive number (or false: no constraint), not {value!r}")
    return float(value)


def load_technique_config(path: str | Path | None) -> TechniqueConfig:
    """Read a technique configuration (TOML, ``[technique]``); None gives the defaults.

    Raises
    ------
    ValueError
        An unknown key or a bad value, naming the file and the key.
    """
    if path is None:
        return TechniqueConfig()
    raw = read_toml(Path(path), ValueError, "technique configuration").get("technique", {})
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: [technique] must be a table")
    known = {"delivery", "variant", "study", "determination", "torque_joints", "strength", "budget", "optimiser",
             "restarts", "seed", "activation", "constraints", "robustness", "joint_ranges_deg"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ValueError(f"{path}: unknown key(s) in [technique]: {', '.join(unknown)}")
    changes: dict[str, Any] = {"source": str(path)}
    if isinstance(raw.get("strength"), str) and raw["strength"].endswith(".toml") and not Path(raw["strength"]).is_absolute():
        raw["strength"] = str(Path(path).parent / raw["strength"])  # a preset beside the config
    for key in ("delivery", "variant", "study", "determination", "optimiser", "strength"):
        if key in raw:
            if not isinstance(raw[key], str):
                raise ValueError(f"{path}: [technique] {key} must be a string, not {raw[key]!r}")
            changes[key] = raw[key] or None
    if changes.get("strength", "") is None:
        del changes["strength"]  # "" is the default preset
    if "torque_joints" in raw:
        changes["torque_joints"] = tuple(str(j) for j in raw["torque_joints"])
    if "budget" in raw:
        try:
            changes["budget"] = parse_technique_budget(raw["budget"])
        except ValueError as exc:
            raise ValueError(f"{path}: [technique] {exc}") from None
    for key in ("restarts", "seed"):
        if key in raw:
            if not isinstance(raw[key], int) or isinstance(raw[key], bool) or raw[key] < 0:
                raise ValueError(f"{path}: [technique] {key} must be a whole number, not {raw[key]!r}")
            changes[key] = raw[key] or (None if key == "restarts" else 0)
    if "joint_ranges_deg" in raw:
        ranges = raw["joint_ranges_deg"]
        if not isinstance(ranges, dict) or not all(isinstance(v, list) and len(v) == 2 for v in ranges.values()):
            raise ValueError(f"{path}: [technique.joint_ranges_deg] maps a joint to [lower, upper] in degrees")
        changes["joint_ranges_deg"] = {str(j): (float(v[0]), float(v[1])) for j, v in ranges.items()}
    if "activation" in raw:
        changes["schedule"] = ScheduleBounds.from_dict(raw["activation"], f"{path}: [technique.activation]")
    if "constraints" in raw:
        c = dict(raw["constraints"])
        where = f"{path}: [technique.constraints]"
        unknown = sorted(set(c) - {"joint_ranges", "vertical_force_ratio", "braking_force_ratio",
                                   "release_direction_deg", "study_penalties"})
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}")
        kwargs: dict[str, Any] = {}
        for key in ("joint_ranges", "study_penalties"):
            if key in c:
                if not isinstance(c[key], bool):
                    raise ValueError(f"{where} {key}: true or false, not {c[key]!r}")
                kwargs[key] = c[key]
        for key in ("vertical_force_ratio", "braking_force_ratio", "release_direction_deg"):
            if key in c:
                kwargs[key] = _ratio(c[key], f"{where} {key}")
        changes["constraints"] = Constraints(**kwargs)
    if "robustness" in raw:
        r = dict(raw["robustness"])
        if "shift_ms" in r:
            changes["shift_ms"] = float(r["shift_ms"])
        if "perturbations" in r:
            names = tuple(str(n) for n in r["perturbations"])
            bad = [n for n in names if n not in PERTURBATIONS]
            if bad or not names:
                raise ValueError(f"{path}: [technique.robustness] perturbations: choose from {', '.join(PERTURBATIONS)}")
            changes["perturbations"] = names
    return replace(TechniqueConfig(), **changes)


@dataclass
class TechniqueOutcome:
    """A technique run: the models and delivery, the shared parameters, the angle-driven
    evaluation of the delivery, the match and the optimisation (None for a match alone)."""

    config: TechniqueConfig
    model: ModelDescription
    torque_model: ModelDescription
    trial: RecordedTrial
    shared: dict[str, float]
    shared_source: str
    angle_driven: FitResult
    matched: TechniqueFit
    optimised: TechniqueFit | None
    elapsed_s: dict[str, float]
    strength_demand: list[dict[str, Any]] = field(default_factory=list)
    playback_start: Any = None


class TechniqueInterrupted(RuntimeError):
    """A search stopped before its end; its checkpoint in the output folder lets it resume."""


def _determination(config: TechniqueConfig, out: Path, resume: bool, progress: bool, say, workers, scheduler):  # noqa: ANN001, ANN202
    """The shared parameters, and where they came from: a given study folder or file, a
    finished determination in ``out/determination``, or one run there now."""
    from anglesim.study.run import run_study

    if config.determination:
        given = Path(config.determination)
        path = given if given.is_file() else given / "fits" / config.variant / "determination" / "parameters.toml"
        if not path.is_file():
            raise FileNotFoundError(f"determination {given}: no {path} (a study's output folder or a parameters.toml)")
        return load_parameters(path), str(path)
    folder = out / "determination"
    path = folder / "fits" / config.variant / "determination" / "parameters.toml"
    if path.is_file() and not path.read_text().startswith("# PARTIAL"):
        say(f"reusing the determination in {path}")
        return load_parameters(path), str(path)
    say(f"determination of {config.variant} at the study's {config.budget.study} budget into {folder}")
    outcome = run_study(config.study_config(), folder, resume=resume or (folder / "checkpoints").exists(),
                        progress=progress, say=say, workers=workers, scheduler=scheduler)
    outcome.variants[config.variant].determination.write(path.parent)
    return dict(outcome.variants[config.variant].determination.shared), str(path)


def _checkpoint(out: Path, name: str, resume: bool, restarts: int) -> Checkpointing:
    path = out / "checkpoints" / f"{name}.ckpt"
    exists = path.exists() if restarts == 1 else any(Path(f"{path}.{k}").exists() for k in range(restarts))
    return Checkpointing(path, resume and exists)


def _stopped(fit: TechniqueFit, what: str) -> None:
    if fit.status != "completed":
        raise TechniqueInterrupted(f"the {what} {fit.status} after {fit.nfev} evaluations; run again with --resume")


def run_technique(config: TechniqueConfig, out: str | Path, *, optimise_too: bool = True, resume: bool = False,
                  progress: bool = False, say: Callable[[str], None] = lambda s: None, workers: int | None = None,
                  scheduler: str | None = None) -> TechniqueOutcome:
    """The determination (run or reused), the angle-driven evaluation of the delivery, its
    torque-driven match and (``optimise_too``) the optimisation, checkpointed in ``out``."""
    from anglesim.search.torque_runs import torque_model, with_ranges

    out = prepare_output(out, "--out")
    elapsed: dict[str, float] = {}
    t0 = time.monotonic()
    shared, source = _determination(config, out, resume, progress, say, workers, scheduler)
    elapsed["determination_s"] = time.monotonic() - t0
    study = config.study_config()
    model = study_model(study)
    specs = [*study.determination, study.evaluation]
    extra = [] if config.delivery in specs else [config.delivery]
    trials = load_trials(specs + extra, model=model, options=study.recording_options)
    model = model_with_landmarks(model, trials[:len(specs)])  # as the study placed the contact points
    trial = trials[specs.index(config.delivery)] if not extra else trials[-1]
    tm = torque_model(model, config.torque_joints)
    ranges = config.joint_ranges_deg
    if ranges == TECHNIQUE_JOINT_RANGES_DEG:  # the default is the bundled bowler's: other models may lack the joint
        ranges = {j: r for j, r in ranges.items() if any(x.name == j and x.drive == "torque" for x in tm.joints)}
    tm = with_ranges(tm, ranges)
    n = config.searches
    search = SearchSettings(config.chosen_optimiser, config.budget.match_evaluations, config.seed, config.budget.annealing)
    t1 = time.monotonic()
    say(f"angle-driven evaluation of {trial.name} ({config.variant}) with the determination's parameters")
    angle = evaluate(model, config.variant, trial, shared, search=replace(search, optimiser="annealing",
                                                                          budget=BUDGETS[config.budget.study].evaluation_evaluations),
                     checkpoint=_checkpoint(out, "angle-evaluation", resume, 1), progress=progress)
    values = angle.per_trial[trial.name]
    say(f"angle-driven F = {angle.objective:.2f} %; its net joint moments played back as activations "
        f"({config.strength}): the match's start")
    demand = strength_demand(tm, config.variant, trial, shared, values, config.strength)
    start = playback_activations(demand, config.schedule)
    say(f"torque-driven match of {trial.name}: joints {', '.join(j.name for j in tm.joints if j.drive == 'torque')}, "
        f"{n} searches x {search.budget} evaluations")
    matched = match(tm, config.variant, trial, shared, schedule=config.schedule, search=search,
                    parallel=Parallelism(n, workers, scheduler), checkpoint=_checkpoint(out, "match", resume, n),
                    progress=progress, strength=config.strength, start=start, start_values=values,
                    cma_sigma0=config.budget.cma_sigma0)
    _stopped(matched, "match")
    elapsed["match_s"] = time.monotonic() - t1
    say(f"matched: score {matched.score.score:.2f} % (angle-driven {angle.objective:.2f} %)")
    optimised = None
    if optimise_too:
        t2 = time.monotonic()
        say(f"optimisation of ball speed: {n} searches x {config.budget.optimise_evaluations} evaluations, "
            f"each {len(config.perturbations)} perturbed deliveries (±{config.shift_ms:g} ms)")
        optimised = optimise(matched, constraints=config.constraints, shift_ms=config.shift_ms,
                             perturbation_names=config.perturbations, schedule=config.schedule,
                             search=replace(search, budget=config.budget.optimise_evaluations),
                             parallel=Parallelism(n, workers, scheduler),
                             checkpoint=_checkpoint(out, "optimise", resume, n), progress=progress)
        _stopped(optimised, "optimisation")
        elapsed["optimise_s"] = time.monotonic() - t2
    elapsed["total_s"] = time.monotonic() - t0
    return TechniqueOutcome(config, model, tm, trial, shared, source, angle, matched, optimised, elapsed,
                            demand_rows(demand, load_strength(config.strength, model=tm)), start)


__all__ = ["TECHNIQUE_BUDGETS", "TechniqueBudget", "TechniqueConfig", "TechniqueInterrupted", "TechniqueOutcome",
           "load_technique_config", "parse_technique_budget", "run_technique"]
