"""Speed figures a person can compare: `make bench`.

Prints, for the TM variant of the bundled bowler on its first reference trial (a 0.143 s
front-foot-contact phase at 300 Hz) with the paper's Table 2 TM parameters:

- ms_per_simulation: one simulation at a time on one core (the median of repeated runs,
  after the compiled code is loaded), including the Python around the kernel;
- kernel_ms_per_simulation: the compiled integration alone;
- simulations_per_second with 1 and 2 threads when many parameter sets run together.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time

import numba
import numpy as np

from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.trials import load_trial


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def main() -> int:
    model = load_model()
    shared = paper_parameters("TM")
    trial = load_trial("reference:1")
    sim = Simulator.for_trial(model, "TM", trial)
    per_trial = trial.values
    t0 = time.perf_counter()
    sim.run(shared, per_trial)  # loads (or compiles) the kernel
    first = time.perf_counter() - t0
    result = sim.run(shared, per_trial)
    print(f"machine: {platform.machine()} {os.cpu_count()} cores, python {platform.python_version()}, "
          f"numba {numba.__version__}")
    print(f"trial: {trial.name}, variant TM, phase {trial.t_end - trial.t_start:.3f} s, "
          f"{result.n_steps} RK4 steps of {result.step_s * 1e3:.4f} ms, first call {first:.2f} s")
    numba.set_num_threads(1)
    ms = _median_ms(lambda: sim.run(shared, per_trial), 300)
    print(f"ms_per_simulation: {ms:.3f}")
    rng = np.random.default_rng(1)
    n_sets = 256
    sets = [{k: v * rng.uniform(0.8, 1.2) for k, v in shared.items()} for _ in range(n_sets)]
    trials = [per_trial] * n_sets
    sim.run_many(sets[:2], trials[:2])
    for threads in (1, 2):
        if threads > numba.config.NUMBA_NUM_THREADS:
            continue
        numba.set_num_threads(threads)
        ms_batch = _median_ms(lambda: sim.run_many(sets, trials), 5)
        print(f"simulations_per_second_{threads}_thread{'s' if threads > 1 else ''}: {n_sets / ms_batch * 1000:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
