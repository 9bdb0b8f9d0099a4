"""The objective's evaluations: every trial of many points spread over threads, each score
bit for bit the score of that trial's own serial run."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from anglesim.score.score import DIVERGED_SCORE
from anglesim.search.objective import LocalEvaluator, Objective, Problem
from anglesim.search.space import build_space, load_bounds
from anglesim.simulation.synthetic import recorded_from_simulation, synthetic_simulator


@pytest.fixture(scope="module")
def problem(bowler, truth, synthetic_recording):
    """Two trials of one bowler (two noisy recordings of one simulation, each its own
    release time), the whole space of a determination free."""
    sim = synthetic_simulator(bowler, "TM", truth)
    second = recorded_from_simulation(sim, sim.run(truth), "synthetic2", seed=2)
    trials = (synthetic_recording[0], second)
    return Problem(bowler, "TM", trials, build_space(bowler, list(trials), load_bounds()))


def _points(space, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    lo, hi = space.free_lower, space.free_upper
    return [space.free_start] + [lo + (hi - lo) * rng.uniform(0.2, 0.8, lo.size) for _ in range(n - 1)]


def test_evaluations_on_threads_are_the_serial_scores_bit_for_bit(problem):
    objective = Objective(problem)
    scorer = objective.evaluator.scorer
    points = _points(problem.space, 7)
    serial = [[scorer.score(i, p).as_dict() for i in range(len(problem.trials))] for p in points]
    before = numba.get_num_threads()
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            many = objective.evaluate_many(points)
            assert [[s.as_dict() for s in v.scores] for v in many] == serial
            assert [v.value for v in many] == [objective(p) for p in points]
            one = objective.evaluate(points[1])
            assert [s.as_dict() for s in one.scores] == serial[1]
    finally:
        numba.set_num_threads(before)
        objective.close()
    rounds = len({1, numba.config.NUMBA_NUM_THREADS})
    assert objective.evaluations == rounds * (2 * len(points) + 1)


def test_a_refused_point_does_not_stop_the_others(problem):
    """A point the engine refuses (a stiffness that is not a number) scores as diverged;
    the others in the same batch keep their own scores."""
    evaluator = LocalEvaluator(problem, threads=2)
    points = _points(problem.space, 3)
    bad = points[1].copy()
    bad[problem.space.free_names.index("heel.vertical_stiffness")] = np.nan
    try:
        good = evaluator.scores_many([points[0], points[2]])
        mixed = evaluator.scores_many([points[0], bad, points[2]])
    finally:
        evaluator.close()
    assert all(s.score == DIVERGED_SCORE and "refused" in next(iter(s.penalties)) for s in mixed[1])
    assert [[s.as_dict() for s in row] for row in (mixed[0], mixed[2])] == [[s.as_dict() for s in row] for row in good]


def test_the_compiled_rms_is_numpys_to_the_bit():
    """F1's and F3's root mean square, compiled in numpy's own summation order (pairwise
    above 128 samples), against numpy for every length to 700 and a few longer."""
    from anglesim.score.score import rms_difference

    rng = np.random.default_rng(5)
    for n in [*range(1, 700), 1000, 1027, 4099, 65537]:
        a = rng.normal(0.0, rng.uniform(0.01, 3000.0), (n + 3, 2))[:, 0]  # strided, longer than n
        b = rng.normal(0.0, 100.0, n + 1)
        assert rms_difference(a, b, n) == float(np.sqrt(np.mean(np.square(a[:n] - b[:n])))), n


def test_the_compiled_hermite_velocity_is_the_numpy_formula_to_the_bit():
    """F2's simulated mass-centre velocity at an instant, compiled, against the cubic
    Hermite formula on numpy scalars that it replaced (``s**2`` and ``s**3`` are the C
    library's ``pow``, which a compiler would turn into products), at 20,000 instants."""
    from anglesim.simulation.simulate import HERMITE_POWERS, hermite_velocity

    rng = np.random.default_rng(11)
    times = np.cumsum(rng.uniform(0.002, 0.004, 60))
    v, a = rng.normal(0.0, 5.0, (60, 2)), rng.normal(0.0, 200.0, (60, 2))
    for t in rng.uniform(times[0] - 0.01, times[-1] + 0.01, 20_000):
        i = min(max(int(np.searchsorted(times, t)) - 1, 0), times.size - 2)
        h = times[i + 1] - times[i]
        s = (t - times[i]) / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        expected = [h00 * v[i, k] + h10 * h * a[i, k] + h01 * v[i + 1, k] + h11 * h * a[i + 1, k] for k in (0, 1)]
        assert hermite_velocity(times, v, a, float(t), HERMITE_POWERS).tolist() == expected, t
