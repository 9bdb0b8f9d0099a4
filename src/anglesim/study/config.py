"""A study's configuration: which trials, which variants, what search budget.

A TOML file::

    [study]
    name = "bundled reference bowler"
    determination = ["reference:1", "reference:2", "reference:3"]
    evaluation = "reference:4"
    variants = ["PM", "HM", "TM"]
    budget = "demo"          # "demo", "paper", "tiny", or a number of evaluations
    optimiser = "annealing"  # or "cma-es" (default: the budget's, annealing)
    restarts = 3             # independent searches per variant (default: the budget's)
    seed = 0
    measurements = ""        # Yeadon file; empty: the bundled athlete's
    models = ["fast_bowler", "fast_bowler_two_segment_trunk"]  # compare models (default: the one `model`)
    allow_partial_score = false  # compare variants on fewer components than F1-F4 (no plate, no ball)

    [study.recording]        # the recording options of every trial (docs/recordings.md)
    mapping = "pitch.toml"
    mass_kg = 110.0
    height_m = 1.88

    [study.trial."pitch_01.trc"]  # one trial's own options, over [study.recording]
    forces = "pitch_01.mot"
    events = "pitch_01_events.csv"

Recording options are those of the command line without the dashes (``forces``,
``events``, ``vertical_axis``, ``ball_speed``...); paths are as given (relative to the
working directory, as the trials are).

Budgets: ``demo`` finishes the whole study within 15 minutes on a 2-core machine;
``paper`` is a search of the size this field runs (Corana et al.'s recommended
schedule, hours per variant); ``tiny`` is for tests. Each variant is determined by
independent searches (3 at ``demo``, 5 at ``paper``), each followed by its own
evaluation, so that every answer comes with its spread over searches.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from anglesim.files import read_toml
from anglesim.model.description import VARIANTS
from anglesim.model.names import TrialSpec
from anglesim.search.annealing import AnnealingSettings


@dataclass(frozen=True)
class Budget:
    """The size of a study's searches."""

    name: str
    determination_evaluations: int
    evaluation_evaluations: int
    annealing: AnnealingSettings
    searches: int = 3  # independent searches per variant
    optimiser: str = "annealing"  # the study's optimiser unless one is chosen


BUDGETS = {
    "tiny": Budget("tiny", 40, 20, AnnealingSettings(initial_temperature=2.0, sweeps_per_adjustment=1,
                                                     adjustments_per_temperature=1), searches=2),
    # ~28 temperatures of 990 evaluations for 33 parameters, cooling from 2 to ~0.02 points;
    # 3 searches per variant on 2 cores: about 10 minutes for the study (README)
    "demo": Budget("demo", 28000, 3000, AnnealingSettings(initial_temperature=2.0, temperature_reduction=0.85,
                                                          sweeps_per_adjustment=10, adjustments_per_temperature=3)),
    # Corana et al.'s schedule: NS = 20, NT = 100, rT = 0.85, until the last four
    # temperatures agree to 1e-3 (or two million evaluations, some hours a search)
    "paper": Budget("paper", 2_000_000, 100_000, AnnealingSettings(initial_temperature=5.0, temperature_reduction=0.85,
                                                                   sweeps_per_adjustment=20,
                                                                   adjustments_per_temperature=100),
                    searches=5),
}


@dataclass(frozen=True)
class StudyConfig:
    """What ``anglesim study`` runs."""

    name: str = "bundled reference bowler"
    determination: tuple[str, ...] = ("reference:1", "reference:2", "reference:3")
    evaluation: str = "reference:4"
    variants: tuple[str, ...] = VARIANTS
    budget: Budget = field(default_factory=lambda: BUDGETS["demo"])
    optimiser: str | None = None  # None: the budget's (Corana annealing, which converges fastest: README)
    restarts: int | None = None  # independent searches per variant; None: the budget's
    seed: int = 0
    measurements: str | None = None
    model: str | None = None
    #: The models the study compares (bundled names or TOML files), each with every variant;
    #: empty: the one ``model`` (the paper's one-piece trunk by default).
    models: tuple[str, ...] = ()
    allow_partial_score: bool = False
    recording: dict[str, Any] = field(default_factory=dict)
    trial_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    source: str = "defaults"

    @property
    def chosen_optimiser(self) -> str:
        """The optimiser the study runs: the one chosen, else the budget's."""
        return self.optimiser or self.budget.optimiser

    @property
    def model_specs(self) -> tuple[str | None, ...]:
        """The model of each part of the study: ``models``, else the one ``model`` (None: the bundled bowler)."""
        return tuple(self.models) if self.models else (self.model,)

    @property
    def searches(self) -> int:
        """Independent searches per variant (each a determination and its evaluation)."""
        return self.restarts if self.restarts is not None else self.budget.searches

    def options_for(self, spec: str):  # noqa: ANN201
        """The RecordingOptions of one trial: ``[study.recording]`` under its own ``[study.trial."<spec>"]``."""
        from anglesim.recording.read import RecordingOptions

        values = {"measurements": self.measurements, "model": self.model, **self.recording,
                  **self.trial_options.get(spec, {})}
        return RecordingOptions.from_dict({k: v for k, v in values.items() if v is not None},
                                          where=f"{self.source}: trial {spec!r}")

    @property
    def recording_options(self):  # noqa: ANN201
        """:meth:`options_for` as a function of the trial's spec (for ``load_trials``)."""
        return self.options_for

    def with_budget(self, name_or_number: str | int) -> "StudyConfig":
        return replace(self, budget=parse_budget(name_or_number))


def parse_budget(value: str | int) -> Budget:
    """A budget preset by name, or a number of determination evaluations (evaluation
    gets a tenth, at least 100), with the demo's searches, optimiser and annealing schedule."""
    if isinstance(value, str) and value in BUDGETS:
        return BUDGETS[value]
    if isinstance(value, bool) or isinstance(value, float):
        raise ValueError(f"budget {value!r}: use {', '.join(BUDGETS)} or a whole number of evaluations")
    try:
        n = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"budget {value!r}: use {', '.join(BUDGETS)} or a number of evaluations") from None
    if n < 1:
        raise ValueError(f"budget {n}: at least one evaluation")
    demo = BUDGETS["demo"]
    return Budget(str(n), n, max(100, n // 10), demo.annealing, demo.searches, demo.optimiser)


def load_config(path: str | Path | None) -> StudyConfig:
    """Read a study configuration (TOML, ``[study]`` table); None gives the defaults."""
    if path is None:
        return StudyConfig()
    path = Path(path)
    raw: dict[str, Any] = read_toml(path, ValueError, "study configuration").get("study", {})
    known = {"name", "determination", "evaluation", "variants", "budget", "optimiser", "restarts", "seed",
             "measurements", "model", "models", "allow_partial_score", "recording", "trial"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ValueError(f"{path}: unknown key(s) in [study]: {', '.join(unknown)}")
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: [study] must be a table")
    cfg = StudyConfig(source=str(path))
    changes: dict[str, Any] = {}
    for key in ("name", "evaluation", "optimiser", "measurements", "model"):
        if key in raw:
            if not isinstance(raw[key], str):
                raise ValueError(f"{path}: [study] {key} must be a string, not {raw[key]!r}")
            changes[key] = raw[key] or None
    for key in ("determination", "variants", "models"):
        if key in raw:
            value = raw[key]
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise ValueError(f"{path}: [study] {key} must be a list of strings (e.g. [\"reference:1\", "
                                 f"\"reference:2\"]), not {value!r}")
            changes[key] = tuple(value)
    for key, least in (("restarts", 1), ("seed", 0)):
        if key in raw:
            value = raw[key]
            if not isinstance(value, int) or isinstance(value, bool) or value < least:
                raise ValueError(f"{path}: [study] {key} must be a whole number of at least {least}, not {value!r}")
            changes[key] = value
    if raw.get("optimiser", "annealing") not in ("annealing", "cma-es"):
        raise ValueError(f"{path}: [study] optimiser must be \"annealing\" or \"cma-es\", not {raw['optimiser']!r}")
    if "budget" in raw:
        try:
            changes["budget"] = parse_budget(raw["budget"])
        except ValueError as exc:
            raise ValueError(f"{path}: [study] {exc}") from None
    for key, field_name in (("recording", "recording"), ("trial", "trial_options")):
        if key in raw:
            if not isinstance(raw[key], dict):
                raise ValueError(f"{path}: [study.{key}] must be a table")
            changes[field_name] = dict(raw[key])
    if "allow_partial_score" in raw:
        if not isinstance(raw["allow_partial_score"], bool):
            raise ValueError(f"{path}: allow_partial_score must be true or false")
        changes["allow_partial_score"] = raw["allow_partial_score"]
    cfg = replace(cfg, **changes)
    bad = [v for v in cfg.variants if v not in VARIANTS]
    if bad:
        raise ValueError(f"{path}: unknown variant(s) {', '.join(bad)}")
    if not cfg.determination:
        raise ValueError(f"{path}: at least one determination trial is needed")
    if len(set(cfg.models)) != len(cfg.models):
        raise ValueError(f"{path}: [study] models names a model twice: {list(cfg.models)}")
    specs = [*cfg.determination, cfg.evaluation]
    stray = [spec for spec in cfg.trial_options if spec not in specs]
    if stray:
        raise ValueError(f"{path}: [study.trial.{stray[0]!r}] names no trial of the study ({', '.join(specs)})")
    for spec in specs:
        try:
            TrialSpec.parse(spec)
        except ValueError as exc:
            raise ValueError(f"{path}: [study] {exc}") from None
        cfg.options_for(spec)  # refuses an unknown option now, naming the file and the trial
    return cfg
