"""Scores of two versions of the code on the same points: `dump` under each, then `compare`.

    PYTHONPATH=<old>/src python benchmarks/compare_scores.py dump old.npz [points]
    PYTHONPATH=<new>/src python benchmarks/compare_scores.py dump new.npz [points]
    python benchmarks/compare_scores.py compare old.npz new.npz

`dump` scores, for each variant (PM, HM, TM) on the three bundled reference trials, the
start of the default search space and ``points - 1`` random points within its bounds
(the search's own path: ``TrialScorer.score_points``, one thread), and runs Table 2's
parameters on each trial (``Simulator.run``: peak vertical and horizontal ground force,
release speed). `compare` prints, per quantity, how many values are equal to the bit
and the largest relative difference.
"""

from __future__ import annotations

import sys

import numpy as np

TRIALS = ("reference:1", "reference:2", "reference:3")
VARIANTS = ("PM", "HM", "TM")
FIELDS = ("F1", "F2", "F3", "F4", "F", "score")


def dump(path: str, n_points: int) -> None:
    from anglesim.model.description import load_model
    from anglesim.model.parameters import paper_parameters
    from anglesim.search.objective import Problem, TrialScorer
    from anglesim.search.space import build_space, load_bounds
    from anglesim.simulation.simulate import Simulator
    from anglesim.simulation.trials import load_trials

    model = load_model()
    trials = load_trials(TRIALS, model=model)
    out: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        space = build_space(model, trials, load_bounds(None))
        rng = np.random.default_rng(7)
        lo, hi = space.free_lower, space.free_upper
        points = [space.free_start] + [lo + (hi - lo) * rng.uniform(0.1, 0.9, lo.size) for _ in range(n_points - 1)]
        scorer = TrialScorer(Problem(model, variant, tuple(trials), space), threads=1)
        scores = scorer.score_points(points)
        for f in FIELDS:
            out[f"{variant}:{f}"] = np.array([[getattr(s, f) for s in row] for row in scores])
        shared = paper_parameters(variant)
        table2 = []
        for trial, sim in zip(trials, scorer.simulators):
            r = sim.run(shared, trial.values)
            table2.append([np.nanmax(r.grf_N[:, 1]), np.nanmax(np.abs(r.grf_N[:, 0])),
                           float(np.hypot(*r.ball_release_velocity_m_per_s)), float(sum(r.contact_starts.values()))])
        out[f"{variant}:table2"] = np.array(table2)
        scorer.close()
    np.savez(path, **out)


def compare(a_path: str, b_path: str) -> None:
    a, b = np.load(a_path), np.load(b_path)
    for key in a.files:
        x, y = a[key], b[key]
        same = (x == y) | (np.isnan(x) & np.isnan(y))
        scale = np.maximum(np.abs(x), np.abs(y))
        rel = np.where(same, 0.0, np.abs(x - y) / np.where(scale > 0, scale, 1.0))
        print(f"{key:12s} {same.sum():5d} of {x.size:5d} equal to the bit; largest relative difference "
              f"{np.nanmax(rel):.2e}")
        if key.endswith("table2"):
            for row_a, row_b in zip(x, y):
                print("    peak Fy %.1f -> %.1f N, peak |Fx| %.1f -> %.1f N, release %.3f -> %.3f m/s, "
                      "touch-downs %d -> %d" % (row_a[0], row_b[0], row_a[1], row_b[1], row_a[2], row_b[2],
                                                 row_a[3], row_b[3]))


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 100)
    else:
        compare(sys.argv[2], sys.argv[3])
