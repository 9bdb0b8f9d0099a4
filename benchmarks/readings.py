"""The evidence for the default readings of Eq. 5 and 6 (docs/model.md, "Laws").

    .venv/bin/python benchmarks/readings.py

For every bundled reference trial and each Table 2 column (PM, HM, TM), simulated with
the paper's parameters, the recorded initial values and the recorded release time, on
the bundled model with its ball seat from the recordings:

- the ball (Eq. 6): the largest distance from its seat while held, and how far its
  release velocity is from the seat's (% of the seat's speed), per reading;
- the wobbling masses (Eq. 5): the largest displacement of each group over the trials,
  per reading, beside the penalty limits (4.5 / 7 / 10 cm).

Prints Markdown tables.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from anglesim.model.description import LAW_READINGS, load_model
from anglesim.model.parameters import paper_parameters
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.recording.trial import prepare_trial, reference_trials
from anglesim.model.compiled import DEFAULT_PENALTY_LIMITS as PENALTY_LIMITS
from anglesim.simulation.simulate import Simulator


def _with_laws(model, implement: str, wobbling: str):
    return dataclasses.replace(
        model, implement=dataclasses.replace(model.implement, law=implement),
        wobbling_masses=tuple(dataclasses.replace(w, law=wobbling) for w in model.wobbling_masses))


def _run(model, trial, variant):
    sim = Simulator(model, variant, trial.drive, trial.t_start, trial.t_end, trial.initial, trial.frame_interval_s)
    return sim.run(paper_parameters(variant), {"ball_release_time": trial.ball_release_time_s})


def main() -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trials = [prepare_trial(p) for p in reference_trials()]
    base = model_with_landmarks(load_model(), trials)
    seat = base.segments[base.implement.segment].points[base.implement.point]
    print(f"ball seat {1e3 * seat[0]:.1f} mm along the hand, {1e3 * seat[1]:.1f} mm across "
          f"(median of {len(trials)} trials); s7 = {base.implement.stiffness_N_per_m:g} N/m, "
          f"d8 = {base.implement.damping_N_s_per_m:g} N s/m\n")
    print("| Eq. 6 reading | largest distance from the seat while held, mm | release velocity off the seat's, % |")
    print("| --- | --- | --- |")
    for law in LAW_READINGS:
        model = _with_laws(base, law, base.wobbling_masses[0].law)
        dist, miss = [], []
        for t in trials:
            r = _run(model, t, "TM")
            held = r.time_s < r.ball_release_time_s
            dist.append(np.linalg.norm(r.ball_position_m - r.ball_seat_position_m, axis=1)[held].max())
            sv = np.array([np.interp(r.ball_release_time_s, r.time_s, r.ball_seat_velocity_m_per_s[:, k])
                           for k in range(2)])
            miss.append(np.linalg.norm(r.ball_release_velocity_m_per_s - sv) / np.linalg.norm(sv))
        print(f"| {law} | {1e3 * min(dist):.1f}–{1e3 * max(dist):.1f} | {100 * min(miss):.2f}–{100 * max(miss):.2f} |")
    limits = PENALTY_LIMITS["wobbling_m"]
    groups = base.wobbling_groups()
    print("\n| Eq. 5 reading | Table 2 column | " + " | ".join(f"{g} (limit {100 * limits[g]:.1f} cm)" for g in groups)
          + " |")
    print("| --- | --- | " + " | ".join("---" for _ in groups) + " |")
    for law in LAW_READINGS:
        model = _with_laws(base, base.implement.law, law)
        for variant in ("PM", "HM", "TM"):
            worst = dict.fromkeys(groups, 0.0)
            for t in trials:
                r = _run(model, t, variant)
                for w in model.wobbling_masses:
                    d = float(np.max(np.linalg.norm(r.wobbling_displacement_m[w.name], axis=1)))
                    worst[w.group] = max(worst[w.group], d)
            print(f"| {law} | {variant} | " + " | ".join(f"{100 * worst[g]:.1f} cm" for g in groups) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
