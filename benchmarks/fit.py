"""Fitting speed: `make bench` (after benchmarks/run.py).

Prints, for the 3-trial TM objective on the bundled reference bowler's first three
trials:

- objective_evaluations_per_second_1_core: one search in one process, on one thread;
- objective_evaluations_per_second_2_threads: the same search, each evaluation's trials on
  two threads (annealing asks for one point at a time: 3 tasks on 2 threads), and
  cma_es_evaluations_per_second_1_thread / _2_threads: a CMA-ES search, whose
  generations' 16 points x 3 trials share the threads;
- objective_evaluations_per_second_2_cores_pool: one search, each evaluation's trials
  spread over two worker processes;
- objective_evaluations_per_second_2_searches: two independent searches side by side
  (their evaluations added up, process start-up included);
- for simulated annealing and CMA-ES with the same budget: the best score each found and
  the simulations each needed to come within 0.5 points of the best score either found.
"""

from __future__ import annotations

import sys
import time

import numba

from anglesim.model.description import load_model
from anglesim.search.annealing import AnnealingSettings
from anglesim.search.fit import determine
from anglesim.search.settings import Parallelism
from anglesim.simulation.trials import load_trials

TRIALS = ("reference:1", "reference:2", "reference:3")


def _rate(fit, seconds: float) -> float:
    return fit.nfev / seconds


def main(budget: int = 4000) -> int:
    model = load_model()
    trials = load_trials(TRIALS, model=model)
    determine(model, "TM", trials, budget=5)  # loads the compiled kernel
    for threads, label in ((1, "objective_evaluations_per_second_1_core"),
                           (2, "objective_evaluations_per_second_2_threads")):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        t0 = time.perf_counter()
        fit = determine(model, "TM", trials, budget=1500, seed=0)
        print(f"{label}: {_rate(fit, time.perf_counter() - t0):.0f}")
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        t0 = time.perf_counter()
        fit = determine(model, "TM", trials, budget=1500, seed=0, optimiser="cma-es")
        print(f"cma_es_evaluations_per_second_{threads}_thread{'s' if threads > 1 else ''}: "
              f"{_rate(fit, time.perf_counter() - t0):.0f}")
    numba.set_num_threads(1)
    t0 = time.perf_counter()
    fit = determine(model, "TM", trials, budget=1500, seed=0, parallel=Parallelism(workers=2))
    print(f"objective_evaluations_per_second_2_cores_pool: {_rate(fit, time.perf_counter() - t0):.0f}")
    t0 = time.perf_counter()
    fit = determine(model, "TM", trials, budget=1500, seed=0, parallel=Parallelism(restarts=2, workers=2))
    print(f"objective_evaluations_per_second_2_searches: {_rate(fit, time.perf_counter() - t0):.0f}")

    results = {}
    for optimiser in ("annealing", "cma-es"):
        t0 = time.perf_counter()
        results[optimiser] = determine(model, "TM", trials, budget=budget, seed=0, optimiser=optimiser,
                                       annealing=AnnealingSettings())
        results[optimiser].extra_seconds = time.perf_counter() - t0
    best = min(r.objective for r in results.values())
    print(f"optimisers, {budget} evaluations each (3 simulations per evaluation), best score found {best:.3f}:")
    for optimiser, r in results.items():
        n = r.search.evaluations_to_reach(best + 0.5)
        reached = "not within budget" if n is None else f"{3 * n} simulations ({n} evaluations)"
        print(f"  {optimiser}: best {r.objective:.3f} in {r.extra_seconds:.0f} s; within 0.5 of the best after {reached}")
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 4000))
