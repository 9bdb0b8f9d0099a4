"""CMA-ES (Hansen's ``cma`` package) behind the same interface as the annealing.

The search runs in coordinates scaled to ``[0, 1]`` per parameter (so one step size
suits parameters of any unit), with ``cma``'s own bound handling. Each generation's
candidates are evaluated together, so an evaluator with workers runs them in parallel.

A checkpoint holds the values told to the strategy, generation by generation, not the
strategy object: resuming builds the strategy afresh from its seed and replays them
(``cma`` draws its samples from numpy's global generator, seeded by the strategy, so
the replay asks for the same candidates and ends in the same state, in any process). The
replayed mean and step size are checked against the saved ones.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from anglesim.search.checkpoint import CheckpointError, Checkpointer, resume_state, search_configuration
from anglesim.search.result import SearchResult, finished, progress_bar, run_until_stopped


def cma_es(objective_many: Callable[[Sequence[np.ndarray]], list[tuple[float, Any]]], lower: np.ndarray,
           upper: np.ndarray, start: np.ndarray, *, budget: int, seed: int = 0, sigma0: float = 0.25,
           population: int | None = None, checkpoint: str | Path | None = None, resume: bool = False,
           checkpoint_every_s: float = 60.0, pause_after: int | None = None, progress: bool = False, report=None,
           should_stop: Callable[[], bool] | None = None,
           label: str = "cma-es", configuration: Mapping[str, Any] | None = None) -> SearchResult:
    """Minimise by CMA-ES within bounds; arguments as :func:`anglesim.search.annealing.anneal`.

    ``objective_many(points) -> [(value, detail), ...]``. ``sigma0`` is the initial step
    as a fraction of each parameter's range.
    """
    try:
        import cma
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ModuleNotFoundError("CMA-ES needs the 'cma' package: pip install 'anglesim[optimizers]'",
                                  name="cma") from exc
    lower, upper, start = (np.asarray(a, dtype=float) for a in (lower, upper, start))
    span = np.where(upper > lower, upper - lower, 1.0)

    def to_unit(x: np.ndarray) -> np.ndarray:
        return (x - lower) / span

    def from_unit(u: np.ndarray) -> np.ndarray:
        return np.clip(lower + np.asarray(u) * span, lower, upper)

    settings = {"sigma0": sigma0, "population": population, "cma": cma.__version__}
    configuration = search_configuration("cma-es", seed, budget, settings, lower, upper, start, configuration)
    options = {"bounds": [0.0, 1.0], "seed": seed + 1, "verbose": -9, "maxfevals": budget}
    if population:
        options["popsize"] = population
    es = cma.CMAEvolutionStrategy(to_unit(start), sigma0, options)
    if resume:
        state = resume_state(checkpoint, configuration)
        _replay(es, state, checkpoint)
    else:
        state = {"optimiser": "cma-es", "generations": [], "mean": [], "sigma": sigma0, "nfev": 0,
                 "best_x": start.copy(), "best_f": math.inf, "best_detail": None, "history": [], "seed": seed,
                 "done": False, "message": ""}
    bar = progress_bar(budget, state["nfev"], label, enabled=progress, report=report)
    t0 = time.monotonic()
    evaluations_here = 0

    saver = Checkpointer(checkpoint, checkpoint_every_s, configuration)

    def generation() -> None:
        nonlocal evaluations_here
        if es.stop():
            state["done"], state["message"] = True, f"cma stopped: {dict(es.stop())}"
            return
        candidates = es.ask()
        points = [from_unit(u) for u in candidates]
        values = objective_many(points)
        fs = []
        for p, (value, detail) in zip(points, values):
            value = value if math.isfinite(value) else 1e9
            state["nfev"] += 1
            evaluations_here += 1
            if value < state["best_f"]:
                state["best_f"], state["best_x"], state["best_detail"] = value, p.copy(), detail
                state["history"].append((state["nfev"], value))
            fs.append(value)
        es.tell(candidates, fs)
        state["generations"].append(fs)
        state["mean"], state["sigma"] = [float(m) for m in es.mean], float(es.sigma)
        bar.update(len(fs), best=state["best_f"], sigma=es.sigma)
        saver.save_if_due(state)

    status = run_until_stopped(state, budget, should_stop, pause_after, lambda: evaluations_here, generation, bar)
    saver.save(state)
    return finished("cma-es", state, status, checkpoint, time.monotonic() - t0, {"sigma": float(es.sigma)})


def _replay(es: Any, state: dict[str, Any], checkpoint: str | Path | None) -> None:
    """Bring a fresh strategy to the saved state by telling it the saved values again."""
    for fs in state["generations"]:
        candidates = es.ask()
        if len(candidates) != len(fs):
            raise CheckpointError(f"{checkpoint}: its generations of {len(fs)} candidates do not match the "
                                  f"strategy's {len(candidates)}; start afresh without --resume")
        es.tell(candidates, list(fs))
    if state["generations"] and (not np.array_equal(np.asarray(es.mean, dtype=float), np.asarray(state["mean"]))
                                 or float(es.sigma) != float(state["sigma"])):
        raise CheckpointError(f"{checkpoint}: replaying its {len(state['generations'])} generations does not "
                              "reproduce the saved CMA-ES state (another cma version or machine?); start afresh "
                              "without --resume")
