"""Shared fixtures of the simulation tests: the bundled model and the synthetic phase."""

from __future__ import annotations

import dataclasses

import pytest

from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.simulation.synthetic import synthetic_drive


@pytest.fixture(scope="session")
def bowler():
    return load_model()


@pytest.fixture(scope="session")
def drive(bowler):
    return synthetic_drive(bowler)


@pytest.fixture
def table2():
    """The paper's Table 2 parameters of a variant, as a fresh dict."""
    return paper_parameters


def conservative(model, shared):
    """The model and parameters with every damper off (for energy checks)."""
    model = dataclasses.replace(model, implement=dataclasses.replace(model.implement, damping_N_s_per_m=0.0))
    shared = {k: (0.0 if k.endswith(("vertical_damping", "horizontal_damping", "wobbling_damping")) else v)
              for k, v in shared.items()}
    return model, shared


@pytest.fixture(scope="session")
def reference_recordings():
    """Every bundled reference recording, prepared as model input (a few seconds each)."""
    import warnings

    from anglesim.recording.trial import prepare_trial, reference_trials

    paths = reference_trials()
    if not paths:
        pytest.skip("no bundled reference recordings")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [prepare_trial(p) for p in paths]
