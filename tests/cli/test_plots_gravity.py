"""Plots for people: each takes the public objects, returns a Figure, and divides by the
athlete's weight under the gravity of the model that simulated (read from the objects, not
passed in); importing the module leaves the backend to the user.

Real simulations throughout: one of the bundled bowler on Earth and one on the Moon
(1.62 m/s^2), of the same synthetic trial.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from anglesim import plots
from anglesim.model.description import load_model
from anglesim.simulation.run import simulate
from anglesim.simulation.synthetic import penalty_free_parameters, recorded_from_simulation, synthetic_simulator

MOON = 1.62  # m/s^2


@pytest.fixture(scope="module")
def trial():
    model = load_model()
    truth = penalty_free_parameters("TM")
    sim = synthetic_simulator(model, "TM", truth)
    return recorded_from_simulation(sim, sim.run(truth), "synthetic1", seed=1)


@pytest.fixture(scope="module")
def on_the_moon(trial):
    return simulate(replace(load_model(), gravity_m_per_s2=MOON), trial, "TM")


def _line(fig: Figure, axis: int, label: str) -> np.ndarray:
    (line,) = [ln for ln in fig.axes[axis].lines if ln.get_label() == label]
    return np.asarray(line.get_ydata(), dtype=float)


def test_ground_reaction_is_drawn_in_the_body_weights_of_the_model_that_simulated(on_the_moon, trial, tmp_path):
    png = tmp_path / "grf.png"
    fig = plots.ground_reaction(on_the_moon, trial, png)
    assert isinstance(fig, Figure) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    weight = on_the_moon.result.athlete_mass_kg * MOON  # not 9.81: 6.06 times more body weights
    np.testing.assert_array_equal(_line(fig, 1, "TM simulated"), on_the_moon.result.grf_N[:, 1] / weight)
    np.testing.assert_array_equal(_line(fig, 1, "recorded"), trial.grf_N[:, 1] / weight)


def test_simulations_under_two_gravities_are_not_drawn_in_one_body_weight(on_the_moon, trial):
    on_earth = simulate(load_model(), trial, "PM")
    with pytest.raises(ValueError, match="different gravities"):
        plots.ground_reaction({"PM": on_earth, "TM": on_the_moon}, trial)


def test_every_simulation_figure_is_a_figure_and_saved_where_asked(on_the_moon, trial, tmp_path):
    for name, draw in (("kinematics", lambda p: plots.kinematics(on_the_moon, trial, p)),
                       ("contact", lambda p: plots.contact_forces(on_the_moon, p)),
                       ("moments", lambda p: plots.joint_moments(on_the_moon, p))):
        assert isinstance(draw(None), Figure), name
        path = tmp_path / f"{name}.png"
        assert isinstance(draw(path), Figure) and path.stat().st_size > 1000, name
    gif = tmp_path / "stick.gif"
    plots.stick_figure(on_the_moon, gif, trial=trial, every=20)
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_a_notebook_keeps_its_backend_and_gets_a_figure(trial, tmp_path):
    """In a fresh interpreter with MPLBACKEND unset and another backend chosen (svg, as a
    notebook chooses its inline one), importing and drawing leaves that backend; the figure
    is pyplot's (so a notebook shows it)."""
    script = textwrap.dedent("""
        import matplotlib
        matplotlib.use("svg")
        import matplotlib.pyplot as plt
        from matplotlib.figure import Figure
        from anglesim import plots
        from anglesim.model.description import load_model
        from anglesim.simulation.run import simulate
        from anglesim.simulation.synthetic import (penalty_free_parameters, recorded_from_simulation,
                                                   synthetic_simulator)
        model = load_model()
        truth = penalty_free_parameters("TM")
        sim = synthetic_simulator(model, "TM", truth)
        trial = recorded_from_simulation(sim, sim.run(truth), "synthetic1", seed=1)
        simulation = simulate(model, trial, "TM")
        fig = plots.ground_reaction(simulation, trial)
        assert isinstance(fig, Figure), type(fig)
        assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
        assert fig.number in plt.get_fignums()
        print("ok", matplotlib.get_backend())
    """)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2] / "src")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ok svg"



def test_the_recordings_and_the_reference_bowlers_figures_leave_the_backend_too(tmp_path):
    """``inspect``'s stick figure and the reference bowler's pictures draw under whatever
    backend the session chose (svg here); only the command line picks Agg."""
    script = textwrap.dedent(f"""
        import matplotlib
        matplotlib.use("svg")
        from anglesim.recording.inspect import plot_trial
        from anglesim.recording.trial import reference_trials
        from anglesim.reference.figures import make_figures
        from anglesim.simulation.trials import load_trial
        png = plot_trial(load_trial("reference:1"), {str(tmp_path / "stick.png")!r})
        assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
        written = make_figures(reference_trials()[0].parent, {str(tmp_path / "reference")!r})
        assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
        print("ok", matplotlib.get_backend(), png.stat().st_size > 0, len(written))
    """)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2] / "src")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[:3] == ["ok", "svg", "True"] and int(run.stdout.split()[3]) == 3, run.stdout


def test_no_module_of_the_package_picks_a_backend_on_import():
    """Importing every module of anglesim (the technique figures, the study's report, the
    plots) leaves the backend the session chose: only a command picks Agg when it runs.
    A module whose optional dependency is absent is passed over by name."""
    script = textwrap.dedent("""
        import importlib, pkgutil
        import matplotlib
        matplotlib.use("svg")
        import anglesim
        skipped = []
        for info in pkgutil.walk_packages(anglesim.__path__, "anglesim."):
            if info.name.endswith("__main__"):  # the command line itself: it runs, and picks Agg
                continue
            try:
                importlib.import_module(info.name)
            except ModuleNotFoundError as error:  # an optional extra (mujoco, dask, cma) not installed
                skipped.append(f"{info.name} ({error.name})")
            assert matplotlib.get_backend() == "svg", (info.name, matplotlib.get_backend())
        print("ok", matplotlib.get_backend(), len(skipped))
    """)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2] / "src")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[:2] == ["ok", "svg"], run.stdout
