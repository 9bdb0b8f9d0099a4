"""Trials made by the engine itself from known parameters, for fits with a known answer."""

from __future__ import annotations

import pytest

from anglesim.model.description import load_model
from anglesim.simulation.synthetic import penalty_free_parameters, recorded_from_simulation, synthetic_simulator

FREE = ("heel.vertical_stiffness", "heel.natural_length", "mtp.vertical_stiffness", "mtp.natural_length")


@pytest.fixture(scope="session")
def bowler():
    return load_model()


@pytest.fixture(scope="session")
def truth():
    return penalty_free_parameters("TM")


@pytest.fixture(scope="session")
def synthetic_recording(bowler, truth):
    sim = synthetic_simulator(bowler, "TM", truth)
    result = sim.run(truth)
    return recorded_from_simulation(sim, result, "synthetic1", seed=1), dict(sim.defaults)


@pytest.fixture(scope="session")
def fixed(truth):
    return {k: v for k, v in truth.items() if k not in FREE}
