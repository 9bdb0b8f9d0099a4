"""Speed figures a person can compare: `make bench`.

Prints, for the TM variant of the bundled bowler on its first reference trial (a 0.147 s
front-foot-contact phase at 300 Hz) with the paper's Table 2 TM parameters:

- ms_per_simulation: one ``Simulator.run`` at a time on one core (numba on one
  thread), including the Python around the kernel: the median over repeated runs of the
  CPU time the run took (``time.thread_time``), which another program's load on the
  machine does not inflate; ``ms_per_simulation_wall`` is the same median in wall-clock
  time (equal to it on a quiet machine);
- objective_overhead_ratio: one evaluation of the 3-trial TM objective (simulations,
  scores, penalties) over the sum of its 3 trials' ``Simulator.run`` (CPU time, one
  thread; the median of 60 of each, taken alternately, five times);
- two_core_speedup: the wall-clock throughput of ``Objective.evaluate_many`` with its
  (trial, point) tasks on 2 threads over 1 thread, the two timed in alternation (31 pairs;
  the median ratio and its quartiles) (``numba.set_num_threads``, which
  ``anglesim.simulation.simulate.kernel_threads`` follows), for what a CMA-ES generation
  asks (16 points x 3 trials); two_core_speedup_one_evaluation: the same for a single
  evaluation (3 tasks on 2 threads: at most 1.5). Wall-clock, so it needs both cores
  free: rerun on a quiet machine. ``two_core_cpu_use`` says how many cores the 2-thread
  runs kept busy (process CPU time over wall time): below 2 the machine was shared;
- ms_per_torque_simulation: one ``TorqueSimulator.run`` (CPU time, one thread, median) of
  the same trial with the front leg (left hip, knee, ankle, MTP: the trunk turns on the hip
  generators) and the bowling arm (right shoulder, elbow, wrist) torque-driven, the
  bundled activation set ``fast_bowler_front_leg_arm.toml``; ``ms_per_torque_simulation_least``
  the least of its 60 timings (a neighbour's load on a shared machine inflates even CPU time);
- simulations_per_second with 1 and 2 threads for 256 parameter sets of one trial, and
  two_core_speedup_simulations_only, their ratio: what two threads of simulations alone
  get from the machine at that moment (a shared or throttled machine lowers it, and
  two_core_speedup with it).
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
from anglesim.search.objective import Objective, Problem
from anglesim.search.space import build_space, load_bounds
from anglesim.simulation.simulate import Simulator
from anglesim.simulation.trials import load_trial, load_trials

TRIALS = ("reference:1", "reference:2", "reference:3")


def _median_ms(fn, repeats: int, clock=time.perf_counter) -> float:
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append((clock() - t0) * 1000.0)
    return statistics.median(times)


def _torque_figures(model, trial, shared) -> None:
    """ms_per_torque_simulation (module docstring)."""
    from importlib import resources

    from anglesim.model.activations import load_activations
    from anglesim.simulation.torque import TorqueSimulator

    acts = load_activations(resources.files("anglesim") / "data" / "activations" / "fast_bowler_front_leg_arm.toml")
    tsim = TorqueSimulator.for_trial(model, "TM", trial, torque_driven=acts.torque_driven)
    t0 = time.perf_counter()
    result = tsim.run(acts, shared)
    first = time.perf_counter() - t0
    print(f"torque-driven: {', '.join(tsim.free_joints)}; {result.n_steps} RK4 steps, first call {first:.2f} s, "
          f"{result.message}")
    times = []
    for _ in range(60):
        t0 = time.thread_time()
        tsim.run(acts, shared)
        times.append((time.thread_time() - t0) * 1000.0)
    print(f"ms_per_torque_simulation: {statistics.median(times):.3f}")
    # on a shared 2-core virtual machine a neighbour on the other core inflates even CPU time
    # (measured: 12 to 23 ms within one minute at load 8.7); the least is the nearest to an idle machine's figure
    print(f"ms_per_torque_simulation_least: {min(times):.3f} (the least of the 60; quartiles "
          f"{statistics.quantiles(times, n=4)[0]:.3f}-{statistics.quantiles(times, n=4)[2]:.3f})")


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
    print(f"load average at start: {' '.join(f'{x:.1f}' for x in os.getloadavg())} (timings on a loaded machine "
          "are slower and noisier; CPU-time figures less so)")
    print(f"trial: {trial.name}, variant TM, phase {trial.t_end - trial.t_start:.3f} s, "
          f"{result.n_steps} RK4 steps of {result.step_s * 1e3:.4f} ms, first call {first:.2f} s")
    numba.set_num_threads(1)
    run = lambda: sim.run(shared, per_trial)  # noqa: E731
    print(f"ms_per_simulation: {_median_ms(run, 400, time.thread_time):.3f}")
    print(f"ms_per_simulation_wall: {_median_ms(run, 400):.3f}")
    _torque_figures(model, trial, shared)

    trials = load_trials(TRIALS, model=model)
    space = build_space(model, trials, load_bounds(None))
    objective = Objective(Problem(model, "TM", tuple(trials), space))
    x = space.free_start
    objective.evaluate(x)
    sims = objective.evaluator.scorer.simulators
    shared_x, values_x = space.split(x)
    ratios = []
    for _ in range(5):
        # evaluation and simulations alternate, so that a change of load meets both alike
        whole, parts = [], []
        for _ in range(60):
            whole.append(_median_ms(lambda: objective.evaluate(x), 1, time.thread_time))
            parts.append(sum(_median_ms(lambda s=s, v=v: s.run(shared_x, v), 1, time.thread_time)
                             for s, v in zip(sims, values_x)))
        ratios.append(statistics.median(whole) / statistics.median(parts))
    print(f"objective_overhead_ratio: {statistics.median(ratios):.3f} (3-trial evaluation over its 3 simulations; "
          f"repeats {', '.join(f'{r:.3f}' for r in ratios)})")

    rng = np.random.default_rng(2)
    lower, upper = space.free_lower, space.free_upper
    points = [x + 0.05 * (upper - lower) * rng.uniform(-1, 1, x.size) for _ in range(16)]
    points = [np.clip(p, lower, upper) for p in points]
    objective.evaluate_many(points)
    cpu_use = []
    for label, work, pairs in (("two_core_speedup", lambda: objective.evaluate_many(points), 31),
                               ("two_core_speedup_one_evaluation", lambda: objective.evaluate(x), 61)):
        # 1 and 2 threads timed in alternation, pair by pair, so that a neighbour's load
        # (this is a shared virtual machine) meets both alike; the median of the pairs' ratios
        speedups = []
        for _ in range(pairs):
            timed = {}
            for threads in (1, 2):
                numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
                cpu0, wall0 = time.process_time(), time.perf_counter()
                work()
                timed[threads] = time.perf_counter() - wall0
                if threads == 2 and label == "two_core_speedup":
                    cpu_use.append((time.process_time() - cpu0) / timed[threads])
            speedups.append(timed[1] / timed[2])
        numba.set_num_threads(1)
        q1, q2, q3 = statistics.quantiles(speedups, n=4)
        print(f"{label}: {q2:.2f} (wall clock, 2 threads over 1; median of {pairs} alternated pairs, "
              f"quartiles {q1:.2f}-{q3:.2f})")
    print(f"two_core_cpu_use: {statistics.median(cpu_use):.2f} cores busy on 2 threads (median; load average now "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())})")

    n_sets = 256
    sets = [{k: v * rng.uniform(0.8, 1.2) for k, v in shared.items()} for _ in range(n_sets)]
    values = [per_trial] * n_sets
    sim.run_many(sets[:2], values[:2])
    if numba.config.NUMBA_NUM_THREADS >= 2:
        pairs, rates = [], {1: [], 2: []}
        for _ in range(9):
            timed = {}
            for threads in (1, 2):
                numba.set_num_threads(threads)
                t0 = time.perf_counter()
                sim.run_many(sets, values)
                timed[threads] = time.perf_counter() - t0
                rates[threads].append(n_sets / timed[threads])
            pairs.append(timed[1] / timed[2])
        numba.set_num_threads(1)
        for threads in (1, 2):
            print(f"simulations_per_second_{threads}_thread{'s' if threads > 1 else ''}: "
                  f"{statistics.median(rates[threads]):.0f}")
        # what the machine gives two threads of simulations with no score: two_core_speedup's ceiling now
        print(f"two_core_speedup_simulations_only: {statistics.median(pairs):.2f} (median of 9 alternated pairs)")
    print("threads: Python threads, each entering the compiled integration (which releases the GIL)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
