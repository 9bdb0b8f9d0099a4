"""Simulated annealing as this field uses it (Corana, Marchesi, Martini & Ridella 1987).

Each parameter is perturbed in turn by a uniform step within its own step length; a
worse point is accepted with the Metropolis probability ``exp(-dF / T)``. Every ``NS``
sweeps each step length is adapted so that about half of its proposals are accepted;
every ``NT`` adaptations the temperature falls geometrically (``T <- rT T``) and the
search restarts from the best point found. It stops when the last ``N_eps`` temperatures
ended within ``eps`` of the best, or when the evaluation budget is spent.

The search is a state machine whose whole state (including the random generator's) is
saved between two proposals, so a run stopped and resumed from its checkpoint ends
exactly where an uninterrupted run with the same seed ends.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from anglesim.search.checkpoint import Checkpointer, resume_state, search_configuration
from anglesim.search.result import SearchResult, finished, progress_bar, run_until_stopped


@dataclass(frozen=True)
class AnnealingSettings:
    """Corana et al.'s controls (their recommended values where they give them)."""

    initial_temperature: float = 5.0  # score points: a typical difference between good and poor fits
    temperature_reduction: float = 0.85  # rT
    sweeps_per_adjustment: int = 20  # NS
    adjustments_per_temperature: int = 5  # NT (Corana: max(100, 5n); smaller keeps budgets affordable)
    step_adjustment: float = 2.0  # c
    tolerance: float = 1e-3  # eps, score points
    tolerance_temperatures: int = 4  # N_eps
    initial_step_fraction: float = 0.25  # of each parameter's range


def _new_state(start: np.ndarray, lower: np.ndarray, upper: np.ndarray, settings: AnnealingSettings,
               seed: int) -> dict[str, Any]:
    rng = np.random.Generator(np.random.PCG64(seed))
    return {
        "x": start.copy(), "f": None, "best_x": start.copy(), "best_f": math.inf, "best_detail": None,
        "steps": settings.initial_step_fraction * (upper - lower), "temperature": settings.initial_temperature,
        "accepted": np.zeros(start.size, dtype=np.int64), "sweep": 0, "adjustment": 0, "coordinate": 0,
        "temperatures_done": 0, "ends": [], "nfev": 0, "rng": rng.bit_generator.state, "history": [],
        "seed": seed, "done": False, "message": "",
    }


def anneal(objective: Callable[[np.ndarray], tuple[float, Any]], lower: np.ndarray, upper: np.ndarray,
           start: np.ndarray, *, budget: int, seed: int = 0, settings: AnnealingSettings = AnnealingSettings(),
           checkpoint: str | Path | None = None, resume: bool = False, checkpoint_every_s: float = 60.0,
           pause_after: int | None = None, progress: bool = False, report=None,
           should_stop: Callable[[], bool] | None = None, label: str = "annealing",
           configuration: Mapping[str, Any] | None = None) -> SearchResult:
    """Minimise ``objective`` within bounds by Corana's simulated annealing.

    Parameters
    ----------
    objective : callable
        ``objective(x) -> (value, detail)``; ``detail`` (e.g. each trial's score) is kept
        for the best point.
    lower, upper, start : arrays
    budget : int
        Objective evaluations at most.
    seed : int
    checkpoint : path, optional
        Written at least every ``checkpoint_every_s`` seconds, at the end, and when the
        run is interrupted (Ctrl-C) or paused.
    resume : bool
        Continue from ``checkpoint`` instead of starting afresh.
    pause_after : int, optional
        Stop (with a checkpoint) after this many evaluations in this run: for schedulers
        that grant a search slices of time.
    progress : bool
        Show a progress bar with the best score, temperature, evaluations per second and
        time left.
    report : callable, optional
        ``report(evaluations, best)`` every 50 evaluations (a parent's progress bar).
    should_stop : callable, optional
        Asked between two proposals whether to stop as if interrupted (a worker's parent
        caught the signal).
    configuration : mapping, optional
        What else the checkpoint records and a resumed one must match
        (:func:`anglesim.search.checkpoint.problem_configuration`), beside the settings,
        seed, budget and bounds given here.
    """
    lower, upper, start = (np.asarray(a, dtype=float) for a in (lower, upper, start))
    configuration = search_configuration("annealing", seed, budget, settings.__dict__, lower, upper, start,
                                         configuration)
    if resume:
        state = resume_state(checkpoint, configuration)
    else:
        state = _new_state(start, lower, upper, settings, seed)
        state["optimiser"] = "annealing"
        state["settings"] = settings.__dict__
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = state["rng"]
    n = start.size
    t0 = time.monotonic()
    evaluations_here = 0
    bar = progress_bar(budget, state["nfev"], label, enabled=progress, report=report)

    def evaluate(x: np.ndarray) -> tuple[float, Any]:
        nonlocal evaluations_here
        value, detail = objective(x)
        state["nfev"] += 1
        evaluations_here += 1
        if not math.isfinite(value):
            value = math.inf
        if value < state["best_f"]:
            state["best_f"], state["best_x"], state["best_detail"] = value, x.copy(), detail
            state["history"].append((state["nfev"], value))
        bar.update(1, best=state["best_f"], temperature=state["temperature"])
        return value, detail

    saver = Checkpointer(checkpoint, checkpoint_every_s, configuration)

    def save() -> None:
        state["rng"] = rng.bit_generator.state
        saver.save(state)

    def step() -> None:
        if state["f"] is None:  # the start point, once
            state["f"], _ = evaluate(state["x"])
            return
        _propose(state, rng, lower, upper, evaluate)
        _advance(state, settings, lower, upper, n)
        if saver.due():
            save()  # the generator's state goes with it

    status = run_until_stopped(state, budget, should_stop, pause_after, lambda: evaluations_here, step, bar)
    save()
    return finished("annealing", state, status, checkpoint, time.monotonic() - t0,
                    {"temperature": state["temperature"], "temperatures": state["temperatures_done"]})


def _propose(state: dict[str, Any], rng: np.random.Generator, lower: np.ndarray, upper: np.ndarray,
             evaluate: Callable[[np.ndarray], tuple[float, Any]]) -> None:
    """One Metropolis proposal along the current coordinate."""
    h = state["coordinate"]
    x = state["x"]
    proposal = x.copy()
    proposal[h] = x[h] + rng.uniform(-1.0, 1.0) * state["steps"][h]
    if not lower[h] <= proposal[h] <= upper[h]:
        proposal[h] = lower[h] + rng.uniform() * (upper[h] - lower[h])
    fp, _ = evaluate(proposal)
    u = rng.uniform()  # drawn every time, so that the sequence does not depend on the branch
    if fp <= state["f"] or u < math.exp(-(fp - state["f"]) / state["temperature"]):
        state["x"], state["f"] = proposal, fp
        state["accepted"][h] += 1


def _advance(state: dict[str, Any], s: AnnealingSettings, lower: np.ndarray, upper: np.ndarray, n: int) -> None:
    """Move the loop counters on by one proposal, adapting steps and temperature."""
    state["coordinate"] += 1
    if state["coordinate"] < n:
        return
    state["coordinate"] = 0
    state["sweep"] += 1
    if state["sweep"] < s.sweeps_per_adjustment:
        return
    state["sweep"] = 0
    ratio = state["accepted"] / s.sweeps_per_adjustment
    steps = state["steps"]
    up = ratio > 0.6
    down = ratio < 0.4
    steps[up] *= 1.0 + s.step_adjustment * (ratio[up] - 0.6) / 0.4
    steps[down] /= 1.0 + s.step_adjustment * (0.4 - ratio[down]) / 0.4
    np.minimum(steps, upper - lower, out=steps)
    state["accepted"][:] = 0
    state["adjustment"] += 1
    if state["adjustment"] < s.adjustments_per_temperature:
        return
    state["adjustment"] = 0
    state["temperatures_done"] += 1
    state["ends"].append(state["f"])
    recent = state["ends"][-s.tolerance_temperatures:]
    if (len(recent) == s.tolerance_temperatures and abs(state["f"] - state["best_f"]) <= s.tolerance
            and all(abs(e - state["f"]) <= s.tolerance for e in recent)):
        state["done"] = True
        state["message"] = (f"converged: the last {s.tolerance_temperatures} temperatures ended within "
                            f"{s.tolerance} of the best")
        return
    state["temperature"] *= s.temperature_reduction
    state["x"], state["f"] = state["best_x"].copy(), state["best_f"]
