"""The same fit on a local process pool and on a real Dask cluster (scheduler and two
workers on loopback) gives the same answer as in one process.

"The same" is the same search (the same evaluations, accepted moves and history) ending
at values equal to 1e-9 relative: numpy may round a reduction differently in the last
bit in another process (its vectorised loops depend on memory alignment), which is far
below anything a fit can resolve but would make a bit-for-bit comparison fail by chance.
"""

from __future__ import annotations

import pytest

from anglesim.search.annealing import AnnealingSettings
from anglesim.search.fit import determine
from anglesim.search.settings import Parallelism, ProblemSettings

distributed = pytest.importorskip("distributed", reason="Dask distributed is not installed: pip install 'anglesim[cluster]'")

SETTINGS = AnnealingSettings(initial_temperature=0.3, temperature_reduction=0.7, sweeps_per_adjustment=10,
                             adjustments_per_temperature=3)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=40) as c:
        yield c


def _same(a, b):
    assert a.nfev == b.nfev
    assert [n for n, _ in a.search.history] == [n for n, _ in b.search.history]
    assert a.objective == pytest.approx(b.objective, rel=1e-9)
    assert a.shared == pytest.approx(b.shared, rel=1e-9)
    for trial in a.per_trial:
        assert a.per_trial[trial] == pytest.approx(b.per_trial[trial], rel=1e-9)


def test_independent_searches_agree_on_a_pool_and_on_dask(bowler, synthetic_recording, fixed, cluster):
    recorded, _ = synthetic_recording
    kwargs = dict(problem=ProblemSettings(fixed=fixed), budget=150, seed=11, annealing=SETTINGS)
    pool = determine(bowler, "TM", [recorded], parallel=Parallelism(restarts=2, workers=2), **kwargs)
    dask = determine(bowler, "TM", [recorded], parallel=Parallelism(restarts=2, scheduler=cluster.scheduler_address),
                     **kwargs)
    _same(pool, dask)
    assert [r.seed for r in dask.restarts] == [11, 12]
    # and the best of the two is what one process finds with the better seed
    alone = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=150, seed=dask.search.seed, annealing=SETTINGS)
    assert alone.objective == pytest.approx(dask.objective, rel=1e-9)


def test_one_search_with_its_trials_on_dask_workers_equals_one_in_process(bowler, synthetic_recording, fixed, cluster):
    recorded, _ = synthetic_recording
    local = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=60, seed=5, annealing=SETTINGS)
    remote = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=60, seed=5, annealing=SETTINGS,
                       parallel=Parallelism(scheduler=cluster.scheduler_address))
    pooled = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=60, seed=5, annealing=SETTINGS, parallel=Parallelism(workers=2))
    _same(local, remote)
    _same(local, pooled)
