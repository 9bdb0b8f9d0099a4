"""Fits: recovery of known parameters, determinism, resume equality, the optimisers'
common interface, evaluation with tight bounds, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from anglesim.status import Status

from anglesim.model.drive import FunctionDrive
from anglesim.model.parameters import ParameterError
from anglesim.search.annealing import AnnealingSettings
from anglesim.search.fit import determine, evaluate
from anglesim.search.settings import Checkpointing, Parallelism, ProblemSettings
from anglesim.search.space import build_space, load_bounds

from .conftest import FREE

# a short, cool schedule: the start is near the answer and the budget small
SETTINGS = AnnealingSettings(initial_temperature=0.3, temperature_reduction=0.7, sweeps_per_adjustment=10,
                             adjustments_per_temperature=3)


def test_annealing_recovers_known_parameters_from_a_noisy_recording(bowler, truth, synthetic_recording, fixed):
    """Recording-like noise (15 N plate, 0.2 deg trunk, 0.02 m/s velocities) on a trial the
    engine made: the fit's score reaches the truth's (the noise's own score, 0.68) and
    its parameters come back within what that noise allows: vertical stiffnesses 15 %,
    natural lengths 5 mm, initial velocities 0.1 m/s, trunk angular velocity 0.2 rad/s,
    release time 1 ms. Three independent searches, as a field study would run: one
    search in four of this cool, short schedule settles in a local minimum (MTP and
    toe trading the load)."""
    recorded, true_trial = synthetic_recording
    fit = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=3000, seed=0, parallel=Parallelism(restarts=3), annealing=SETTINGS)
    assert fit.success and fit.nfev == 3 * 3000
    assert fit.scores[0].penalties == {}
    assert fit.objective < 0.68
    for name in FREE:
        if name.endswith("stiffness"):
            assert fit.shared[name] == pytest.approx(truth[name], rel=0.15), name
        else:
            assert fit.shared[name] == pytest.approx(truth[name], abs=0.005), name
    got = fit.per_trial["synthetic1"]
    assert got["initial_com_velocity_x"] == pytest.approx(true_trial["initial_com_velocity_x"], abs=0.1)
    assert got["initial_com_velocity_y"] == pytest.approx(true_trial["initial_com_velocity_y"], abs=0.1)
    assert got["initial_trunk_angular_velocity"] == pytest.approx(true_trial["initial_trunk_angular_velocity"], abs=0.2)
    assert got["ball_release_time"] == pytest.approx(true_trial["ball_release_time"], abs=0.001)
    # the fixed parameters stayed where they were put
    assert all(fit.shared[k] == v for k, v in fixed.items())


def test_same_seed_same_fit(bowler, synthetic_recording, fixed):
    recorded, _ = synthetic_recording
    a = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=300, seed=7, annealing=SETTINGS)
    b = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=300, seed=7, annealing=SETTINGS)
    c = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=300, seed=8, annealing=SETTINGS)
    assert a.objective == b.objective and a.shared == b.shared and a.search.history == b.search.history
    assert c.search.history != a.search.history


@pytest.mark.parametrize("optimiser", ["annealing", "cma-es"])
def test_a_stopped_and_resumed_fit_ends_where_an_uninterrupted_one_does(bowler, synthetic_recording, fixed, tmp_path,
                                                                         optimiser):
    recorded, _ = synthetic_recording
    kwargs = dict(problem=ProblemSettings(fixed=fixed), budget=400, seed=3, annealing=SETTINGS, optimiser=optimiser)
    whole = determine(bowler, "TM", [recorded], **kwargs)
    checkpoint = tmp_path / "fit.ckpt"
    part = determine(bowler, "TM", [recorded], checkpoint=Checkpointing(checkpoint, pause_after=170), **kwargs)
    assert part.search.status == Status.PAUSED == 2 and not part.success and checkpoint.exists()
    assert "resume from" in part.search.message
    resumed = determine(bowler, "TM", [recorded], checkpoint=Checkpointing(checkpoint, resume=True), **kwargs)
    assert resumed.success
    assert resumed.nfev == whole.nfev
    assert resumed.objective == whole.objective
    assert resumed.shared == whole.shared and resumed.per_trial == whole.per_trial


def test_cma_es_behind_the_same_interface(bowler, synthetic_recording, fixed):
    recorded, _ = synthetic_recording
    fit = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=600, seed=2, optimiser="cma-es")
    assert fit.search.optimiser == "cma-es" and fit.nfev >= 600
    start = determine(bowler, "TM", [recorded], problem=ProblemSettings(fixed=fixed), budget=1, seed=2).objective
    assert fit.objective < start


def test_evaluation_varies_only_the_trials_own_values_within_tight_bounds(bowler, truth, synthetic_recording):
    recorded, true_trial = synthetic_recording
    fit = evaluate(bowler, "TM", recorded, truth, budget=400, seed=0, annealing=SETTINGS)
    assert fit.stage == "evaluation" and fit.shared == truth
    bounds = load_bounds()["trial"]
    for name, value in fit.per_trial["synthetic1"].items():
        assert abs(value - true_trial[name]) <= bounds[name]["evaluation_half_width"] + 1e-12
    assert fit.objective < 1.5


def test_bounds_that_exclude_the_start_are_refused(bowler, synthetic_recording):
    recorded, _ = synthetic_recording
    bounds = load_bounds()
    bounds["parameter"] = {"heel.natural_length": {"lower": 0.07, "upper": 0.1, "start": 0.05}}
    with pytest.raises(ParameterError, match=r"bounds of heel.natural_length \(0.07 to 0.1 m\) exclude its start 0.05"):
        build_space(bowler, [recorded], bounds)


def test_an_unknown_parameter_name_is_refused(bowler, synthetic_recording):
    recorded, _ = synthetic_recording
    bounds = load_bounds()
    bounds["parameter"] = {"knee.vertical_stiffness": {"fixed": 1.0}}
    with pytest.raises(ParameterError, match="unknown parameter 'knee.vertical_stiffness'"):
        build_space(bowler, [recorded], bounds)


def test_a_trial_whose_drive_does_not_cover_the_phase_is_refused(bowler, synthetic_recording, fixed):
    recorded, _ = synthetic_recording
    short = FunctionDrive(recorded.drive.functions, 0.0, 0.08)
    broken = type(recorded)(**{**recorded.__dict__, "drive": short, "name": "short"})
    with pytest.raises(ValueError, match="covers 0.0000-0.0800 s, not the simulated phase"):
        determine(bowler, "TM", [broken], problem=ProblemSettings(fixed=fixed), budget=5)


def test_a_diverging_simulation_is_a_penalised_score_not_a_crash(bowler, truth, synthetic_recording, fixed):
    recorded, true_trial = synthetic_recording
    from anglesim.score.score import DIVERGED_SCORE, score_trial
    from anglesim.search.objective import Problem, TrialScorer
    from anglesim.simulation.simulate import Simulator

    sim = Simulator(bowler, "TM", recorded.drive, recorded.t_start, recorded.t_end, recorded.initial,
                    recorded.frame_interval_s)
    diverged = sim.run(truth, true_trial, substeps=1)  # a 3.3 ms step: the ball's damper explodes
    assert not diverged.success
    score = score_trial(diverged, recorded, sim.compiled.penalty_limits)
    assert score.score == DIVERGED_SCORE and "diverged" in score.penalties
    # and a parameter set the engine refuses (not finite) scores the same, with the reason
    space = build_space(bowler, [recorded], shared_fixed=fixed)
    scorer = TrialScorer(Problem(bowler, "TM", (recorded,), space))
    x = space.free_start.copy()
    x[0] = np.nan
    refused = scorer.score(0, x)
    assert refused.score == DIVERGED_SCORE and any(k.startswith("refused:") for k in refused.penalties)
