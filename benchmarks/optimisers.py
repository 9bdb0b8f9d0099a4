"""Which optimiser converges fastest at equal simulations: `make bench` (a short run) or
`python benchmarks/optimisers.py BUDGET SEEDS VARIANT` (the README's figure).

Runs Corana annealing (the demo's schedule) and CMA-ES, each from the same start with
``SEEDS`` independent seeds and ``BUDGET`` objective evaluations (3 simulations each), on
the 3-trial determination of the bundled reference bowler, and prints for each:

- the best score after 10 %, 25 %, 50 % and 100 % of the budget (median over seeds);
- the spread of the final scores over seeds (mean ± SD, min, max);
- the simulations each seed needed to come within 0.5 points of the best score any
  search found (median over seeds; "-" if a seed never did).
"""

from __future__ import annotations

import statistics
import sys
import time

from anglesim.model.description import load_model
from anglesim.search.fit import determine
from anglesim.search.settings import Parallelism, SearchSettings
from anglesim.simulation.trials import load_trials
from anglesim.study.config import BUDGETS

TRIALS = ("reference:1", "reference:2", "reference:3")


def best_at(history: list, evaluations: int) -> float:
    """The best score a search had found after ``evaluations`` evaluations."""
    value = float("inf")
    for n, v in history:
        if n > evaluations:
            break
        value = v
    return value


def main(budget: int = 3000, seeds: int = 3, variant: str = "TM") -> int:
    model = load_model()
    trials = load_trials(TRIALS, model=model)
    searches = {}
    for optimiser in ("annealing", "cma-es"):
        t0 = time.perf_counter()
        fit = determine(model, variant, trials, parallel=Parallelism(restarts=seeds),
                        search=SearchSettings(optimiser=optimiser, budget=budget, seed=0,
                                              annealing=BUDGETS["demo"].annealing))
        searches[optimiser] = (fit.restarts or [fit.search], time.perf_counter() - t0)
    best = min(r.fun for runs, _ in searches.values() for r in runs)
    print(f"optimisers on {variant}, {seeds} seeds x {budget} evaluations (x3 simulations), "
          f"best score any found {best:.3f}:")
    fractions = (0.1, 0.25, 0.5, 1.0)
    for optimiser, (runs, seconds) in searches.items():
        finals = [r.fun for r in runs]
        at = [statistics.median(best_at(r.history, int(f * budget)) for r in runs) for f in fractions]
        reach = [r.evaluations_to_reach(best + 0.5) for r in runs]
        hit = sorted(3 * n for n in reach if n is not None)
        median_reach = f"{statistics.median(hit):.0f}" if len(hit) * 2 > len(reach) else "-"
        sd = statistics.stdev(finals) if len(finals) > 1 else 0.0
        progress = ", ".join(f"{int(f * 100)}% {a:.3f}" for f, a in zip(fractions, at))
        print(f"  {optimiser}: median best after {progress}; final {statistics.mean(finals):.3f} ± {sd:.3f} "
              f"(min {min(finals):.3f}, max {max(finals):.3f}); simulations to within 0.5 of the best: "
              f"median {median_reach} ({len(hit)}/{len(reach)} seeds); {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    args = sys.argv[1:]
    sys.exit(main(int(args[0]) if args else 3000, int(args[1]) if len(args) > 1 else 3,
                  args[2] if len(args) > 2 else "TM"))
