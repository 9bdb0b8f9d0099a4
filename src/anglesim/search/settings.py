"""What a fit is asked to do, in four parts that change for different reasons.

- :class:`ProblemSettings`: what is searched (bounds, shared values held fixed, the
  integration step);
- :class:`SearchSettings`: how one search runs (optimiser, budget, seed, annealing's
  schedule);
- :class:`Parallelism`: where the searches run (independent restarts, local processes, a
  Dask scheduler);
- :class:`Checkpointing`: what survives a stop (the checkpoint file, resuming, pausing).

:func:`anglesim.search.fit.determine` and :func:`~anglesim.search.fit.evaluate` take one
of each (all optional); the search settings' fields may also be given as keywords
(``budget=2000, seed=0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from numbers import Integral
from pathlib import Path
from typing import Any, Mapping

from anglesim.search.annealing import AnnealingSettings

OPTIMISERS = ("annealing", "cma-es")


@dataclass(frozen=True)
class ProblemSettings:
    """What is searched.

    Attributes
    ----------
    bounds : mapping or path, optional
        A bounds file or its contents (default: the bundled ``data/bounds/default.toml``).
    fixed : mapping, optional
        Shared parameters held at given values (a determination searches the rest).
    max_step_s : float, optional
        The largest integration step, s (default: the simulator's).
    scoring_window : {"release", "phase"}
        The frames of F1 and F3 (:func:`anglesim.score.score.score_trial`): contact to
        the recorded release (the paper), or the whole simulated phase.
    placement : {"front_foot", "mass_centre"}
        How each simulation places the model at its first instant
        (:class:`anglesim.simulation.simulate.Simulator`).
    """

    bounds: Mapping[str, Any] | str | Path | None = None
    fixed: Mapping[str, float] | None = None
    max_step_s: float | None = None
    scoring_window: str = "release"
    placement: str = "front_foot"


@dataclass(frozen=True)
class SearchSettings:
    """How one search runs.

    Attributes
    ----------
    optimiser : {"annealing", "cma-es"}
        Corana et al.'s simulated annealing or CMA-ES.
    budget : int
        Objective evaluations per search (each simulates every trial once).
    seed : int
        The search's random seed (restarts take ``seed + 1``, ``seed + 2``...).
    annealing : AnnealingSettings
        Annealing's schedule (unused by CMA-ES).
    """

    optimiser: str = "annealing"
    budget: int = 20000
    seed: int = 0
    annealing: AnnealingSettings = field(default_factory=AnnealingSettings)

    def __post_init__(self) -> None:
        if self.optimiser not in OPTIMISERS:
            raise ValueError(f"unknown optimiser {self.optimiser!r}: choose {', '.join(OPTIMISERS)}")

    def with_fields(self, changes: Mapping[str, Any]) -> "SearchSettings":
        """These settings with some fields given by name (an unknown name is refused)."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise TypeError(f"unknown search setting(s) {', '.join(unknown)}: the settings are {', '.join(sorted(known))}")
        return replace(self, **changes)


@dataclass(frozen=True)
class Parallelism:
    """Where the searches run.

    Attributes
    ----------
    restarts : int
        Independent searches run side by side; the best is kept.
    workers : int, optional
        Local processes (default: one search per process, up to the restarts).
    scheduler : str, optional
        A Dask scheduler address (``tcp://host:8786``): the searches run on its workers.
    """

    restarts: int = 1
    workers: int | None = None
    scheduler: str | None = None

    def __post_init__(self) -> None:
        # the command line's --restarts and --workers refuse these too; a script gets the same answer
        for name, value, optional in (("restarts", self.restarts, False), ("workers", self.workers, True)):
            if value is None and optional:
                continue
            if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
                raise ValueError(f"Parallelism: {name} must be a whole number of at least 1"
                                 f"{' (or None: one process per restart)' if optional else ''}, not {value!r}")


@dataclass(frozen=True)
class Checkpointing:
    """What survives a stop.

    Attributes
    ----------
    path : path, optional
        The checkpoint file (restarts add ``.0``, ``.1``...), written every minute and on Ctrl-C.
    resume : bool
        Continue the search saved there.
    pause_after : int, optional
        Stop (and checkpoint) after this many evaluations, to be resumed later.
    """

    path: str | Path | None = None
    resume: bool = False
    pause_after: int | None = None
