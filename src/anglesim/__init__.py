"""anglesim: subject-specific planar angle-driven forward dynamics of maximal-effort movements.

The short way::

    import anglesim as an
    model = an.load_model()                                   # or a TOML path
    trial = an.load_trial("reference:1")                      # or synthetic:K, or a C3D path
    result = an.simulate(model, trial, "TM", parameters="paper")
    fit = an.determine(model, "TM", [an.load_trial(f"reference:{i}") for i in (1, 2, 3)], budget=2000)

The data flow, one subpackage a step: ``model`` (what a model is) -> ``recording`` (a
lab recording becomes model input) -> ``simulation`` (a model, its drive and its
parameters become a simulation) -> ``score`` -> ``search`` -> ``study`` -> ``cli``.
The names here are imported on first use, so ``import anglesim`` stays light.
"""

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

# Public name -> the module that defines it (a module itself where the two are the same).
_FACE = {
    "load_model": "anglesim.model.description",
    "paper_parameters": "anglesim.model.parameters",
    "load_parameters": "anglesim.model.parameters",
    "TrialValues": "anglesim.model.trial",
    "RecordedTrial": "anglesim.model.trial",
    "load_trial": "anglesim.simulation.trials",
    "Simulator": "anglesim.simulation.simulate",
    "TorqueSimulator": "anglesim.simulation.torque",
    "load_activations": "anglesim.model.activations",
    "Simulation": "anglesim.simulation.run",
    "simulate": "anglesim.simulation.run",
    "determine": "anglesim.search.fit",
    "evaluate": "anglesim.search.fit",
    "match": "anglesim.search.technique",
    "optimise": "anglesim.search.technique",
    "plots": "anglesim.plots",
}

__all__ = ["__version__", *sorted(_FACE)]


def __getattr__(name: str) -> Any:
    if name not in _FACE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = import_module(_FACE[name])
    value = module if module.__name__.rsplit(".", 1)[-1] == name else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_FACE))
