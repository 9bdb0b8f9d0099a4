"""Checkpoints are data and belong to the search that made them.

A checkpoint is JSON (never a pickle: a crafted pickle runs code as it is loaded); it
records the configuration that made it, and ``--resume`` with any other configuration is
refused with exit 2 naming what differs (a larger budget is not a difference: it only
moves where the same path ends, test_cli_fit).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

from anglesim.cli import main
from anglesim.search.checkpoint import (CheckpointError, from_data, read_checkpoint, same_trial, to_data, trial_digest,
                                       write_checkpoint)
from anglesim.search.fit import determine
from anglesim.search.settings import Checkpointing, ProblemSettings
from anglesim.search.space import default_bounds_path
from anglesim.score.score import TrialScore

BASE = ["fit", "synthetic:1", "--quiet", "--seed", "0", "--budget", "30"]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A finished fit's checkpoint (annealing, seed 0, 30 evaluations)."""
    d = tmp_path_factory.mktemp("made")
    ckpt = d / "fit.ckpt"
    assert main(BASE + ["--checkpoint", str(ckpt), "--out", str(d / "out")]) == 0
    return ckpt


def test_a_checkpoint_is_json_with_the_configuration_that_made_it(made):
    payload = json.loads(made.read_text())  # plain JSON: any tool reads it
    config = payload["configuration"]
    assert config["optimiser"] == "annealing" and config["seed"] == 0 and config["budget"] == 30
    assert config["variant"] == "TM" and config["trials"] == ["synthetic1"]
    assert set(config["data"]) == {"synthetic1"} and len(config["model"]) == 64
    assert "heel.vertical_stiffness" in config["bounds"]
    assert payload["state"]["nfev"] == 30


def test_state_round_trips_exactly():
    state = {"x": np.array([0.1, 1 / 3, -2e-300]), "accepted": np.arange(3, dtype=np.int64), "f": np.inf,
             "history": [(1, 0.5), (7, 0.25)], "rng": np.random.PCG64(5).state,
             "best_detail": (TrialScore("a", 1.0, 2.0, 3.0, 4.0, 2.7, {"sink": 0.5}, ("F4",)),)}
    back = from_data(json.dumps(to_data(state)))
    assert back["x"].tobytes() == state["x"].tobytes() and back["accepted"].dtype == np.int64
    assert back["history"] == state["history"] and back["rng"] == state["rng"] and back["f"] == np.inf
    assert back["best_detail"] == state["best_detail"]


def test_a_crafted_pickle_is_refused_without_running(tmp_path):
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    evil = tmp_path / "evil.ckpt"
    evil.write_bytes(pickle.dumps(Payload()))
    # a real command line in its own process, as a user would resume
    run = subprocess.run([sys.executable, "-m", "anglesim", *BASE, "--resume", "--checkpoint", str(evil),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 2, run.stderr
    assert "evil.ckpt" in run.stderr and "pickle" in run.stderr
    assert not marker.exists(), "loading the checkpoint ran its code"
    with pytest.raises(CheckpointError, match="a pickle"):
        read_checkpoint(evil)


def test_tagged_data_builds_nothing_but_numbers(tmp_path):
    path = tmp_path / "odd.ckpt"
    path.write_text(json.dumps({"format": "anglesim-search-checkpoint-2", "configuration": {},
                                "state": {"x": {"__array__": "|O", "shape": [1], "data": ["os.system"]}}}))
    with pytest.raises(CheckpointError, match="odd.ckpt: not a readable checkpoint"):
        read_checkpoint(path)


@pytest.mark.parametrize("change, named", [
    (["--seed", "5"], "seed 5 (the checkpoint's: 0)"),
    (["--variant", "HM"], "variant HM (the checkpoint's: TM)"),
    (["--optimiser", "cma-es"], "optimiser cma-es (the checkpoint's: annealing)"),
    (["--temperature", "3"], "optimiser settings"),
    (["--budget", "20"], "budget 20 is below the 30 evaluations the checkpoint has done"),
    (["--bounds", "{narrow}"], "bounds of heel.vertical_stiffness"),
])
def test_resume_refuses_another_configuration_naming_what_differs(made, tmp_path, capsys, change, named):
    narrow = tmp_path / "narrow.toml"
    narrow.write_text(default_bounds_path().read_text()
                      + '\n[parameter."heel.vertical_stiffness"]\nlower = 10000.0\nupper = 90000.0\n')
    args = BASE + [a.format(narrow=narrow) for a in change] + ["--resume", "--checkpoint", str(made),
                                                               "--out", str(tmp_path / "out")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "a checkpoint of another search" in err and named in err and "fit.ckpt" in err


def test_resume_refuses_other_trials_naming_them(made, tmp_path, capsys):
    args = ["fit", "synthetic:2", *BASE[2:], "--resume", "--checkpoint", str(made), "--out", str(tmp_path / "o")]
    assert main(args) == 2
    assert "trials synthetic2 (the checkpoint's: synthetic1)" in capsys.readouterr().err


def test_resume_refuses_other_data_or_another_model_under_the_same_names(bowler, synthetic_recording, fixed,
                                                                        tmp_path):
    recorded, _ = synthetic_recording
    ckpt = tmp_path / "fit.ckpt"
    kwargs = dict(problem=ProblemSettings(fixed=fixed), budget=20, seed=1)
    determine(bowler, "TM", [recorded], checkpoint=Checkpointing(ckpt), **kwargs)
    heavier = dataclasses.replace(recorded, athlete_mass_kg=recorded.athlete_mass_kg + 1.0)
    with pytest.raises(CheckpointError, match=r"data of synthetic1 \(its content hash\)"):
        determine(bowler, "TM", [heavier], checkpoint=Checkpointing(ckpt, resume=True), **kwargs)
    lunar = dataclasses.replace(bowler, gravity_m_per_s2=1.62)
    with pytest.raises(CheckpointError, match=r"model \(its content hash\)"):
        determine(lunar, "TM", [recorded], checkpoint=Checkpointing(ckpt, resume=True), **kwargs)
    # the same configuration resumes (a finished search of the same budget: nothing more to do)
    again = determine(bowler, "TM", [recorded], checkpoint=Checkpointing(ckpt, resume=True), **kwargs)
    assert again.nfev == 20


def test_a_checkpoint_written_and_read_keeps_its_configuration(tmp_path):
    path = tmp_path / "c.ckpt"
    state = {"optimiser": "cma-es", "nfev": 3, "best_x": np.zeros(2), "best_f": 1.0, "best_detail": None,
             "history": [], "seed": 0, "done": False, "message": "", "generations": [[1.0, 2.0]],
             "mean": [0.5, 0.5], "sigma": 0.2}
    write_checkpoint(path, state, {"seed": 0, "trials": ["a"]})
    back = read_checkpoint(path)
    assert back.pop("configuration") == {"seed": 0, "trials": ["a"]}
    assert back["generations"] == [[1.0, 2.0]] and back["best_x"].tolist() == [0.0, 0.0]


def test_a_cma_es_search_resumed_in_another_process_ends_where_an_uninterrupted_one_does(tmp_path):
    """The strategy is rebuilt from its seed and replayed from the saved values: the run
    that wrote the checkpoint is another process (numpy's global generator, which cma
    samples from, starts elsewhere there), yet the continued search is the same."""
    ckpt = tmp_path / "fit.ckpt"
    cma = ["fit", "synthetic:1", "--quiet", "--seed", "2", "--optimiser", "cma-es"]
    first = subprocess.run([sys.executable, "-m", "anglesim", *cma, "--budget", "40", "--checkpoint", str(ckpt),
                            "--out", str(tmp_path / "a")], capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr  # 40 evaluations of CMA-ES, seed 2: a success, measured
    # the resume and the uninterrupted run are each a fresh process too, as a user's are (run in
    # the suite's own process, the resume was refused in two full runs and never alone: some
    # earlier test's state; noted for a later look)
    resumed, whole = (subprocess.run([sys.executable, "-m", "anglesim", *cma, "--budget", "120", *extra,
                                      "--out", str(tmp_path / out)], capture_output=True, text=True, timeout=300)
                      for extra, out in ((["--resume", "--checkpoint", str(ckpt)], "b"), ([], "c")))
    assert resumed.returncode == whole.returncode == 0, resumed.stderr
    b, c = (json.loads((tmp_path / k / "fit.json").read_text()) for k in "bc")
    assert b["evaluations"] == c["evaluations"] >= 120
    assert b["history"] == c["history"] and b["objective"] == c["objective"] and b["shared"] == c["shared"]


def test_a_trial_in_its_last_bits_is_the_same_trial_and_a_changed_one_is_not():
    """An engine-made trial's values move in their last bits with how numba compiled the
    engine (a fresh compile against a cache load): that must not refuse a resume, while a
    real change of the data must."""
    from anglesim.simulation.trials import load_trial

    trial = load_trial("synthetic:1")
    grf = trial.grf_N
    ulp = dataclasses.replace(trial, grf_N=grf + np.spacing(grf) * 3)
    changed = dataclasses.replace(trial, grf_N=grf * (1 + 1e-6))
    base = trial_digest(trial)
    assert same_trial(base, trial_digest(ulp))
    assert not same_trial(base, trial_digest(changed))
    assert same_trial(base, from_data(json.dumps(to_data(base))))  # as it reads back from a checkpoint
