"""Modules a reader can hold in mind: no module under ``anglesim/`` above 600 lines and no
function above 100, except those listed here with the reason each is larger today.

Read from the source (lines of the file; a function from its ``def`` to its last line). An
exception that no longer needs its place must leave the list, so that the list stays a
true account of what is left to split.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "anglesim"
MODULE_LINES = 600
FUNCTION_LINES = 100

#: Modules above the limit today, and why.
LARGE_MODULES = {
    "recording/plane.py": "the movement plane, the projection and every drive channel of any model (massless "
                          "segments on any host, the scored trunk line); not yet split into plane and channels",
    "simulation/simulate.py": "Simulator (tabulation, placement, runs, scored series) and SimulationResult in "
                              "one module; not yet split",
    "model/description.py": "every table of the model description's TOML, its type and its validating reader; "
                            "not yet split into types and readers",
}

#: Functions above the limit today, and why.
LONG_FUNCTIONS = {
    "recording/c3d.py:read_c3d": "reads every group of a C3D file (points, analogs, plates, events, "
                                 "processing) and checks each in one pass; not yet split",
    "model/description.py:_validate": "every cross-table rule of a model description (segments, joints and "
                                      "their drives, points, contacts, wobbling masses, implement) in one pass; "
                                      "not yet split by table",
    "simulation/kinematics.py:shape": "the linkage's positions, velocities and accelerations from the drive "
                                      "in one vectorised pass over the segments; not yet split",
    "reference/model.py:build_mjcf": "writes the 3D reference bowler's MuJoCo XML element by element, in "
                                     "document order",
    "reference/simulate.py:run": "the reference bowler's MuJoCo run with its controllers and recorded "
                                 "channels; not yet split",
    "reference/technique.py:design": "the reference technique's key poses and timings, one table of "
                                     "numbers set out as code; not yet split",
}


def _modules() -> dict[str, Path]:
    return {p.relative_to(PACKAGE).as_posix(): p for p in sorted(PACKAGE.rglob("*.py"))}


def _module_lines() -> dict[str, int]:
    return {name: len(p.read_text(encoding="utf-8").splitlines()) for name, p in _modules().items()}


def _function_lines() -> dict[str, int]:
    out = {}
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                key = f"{name}:{node.name}"
                out[key] = max(out.get(key, 0), node.end_lineno - node.lineno + 1)
    return out


def test_no_module_is_longer_than_600_lines_but_those_listed():
    long = {m: n for m, n in _module_lines().items() if n > MODULE_LINES and m not in LARGE_MODULES}
    assert not long, f"modules over {MODULE_LINES} lines: {long}"


def test_no_function_is_longer_than_100_lines_but_those_listed():
    long = {f: n for f, n in _function_lines().items() if n > FUNCTION_LINES and f not in LONG_FUNCTIONS}
    assert not long, f"functions over {FUNCTION_LINES} lines: {long}"


def test_every_exception_still_needs_its_place():
    modules, functions = _module_lines(), _function_lines()
    stale = [m for m in LARGE_MODULES if modules.get(m, 0) <= MODULE_LINES]
    stale += [f for f in LONG_FUNCTIONS if functions.get(f, 0) <= FUNCTION_LINES]
    assert not stale, f"no longer over the limit (remove from the list): {stale}"
    assert all(reason.strip() for reason in {**LARGE_MODULES, **LONG_FUNCTIONS}.values())
