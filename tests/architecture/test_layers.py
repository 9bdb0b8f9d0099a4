"""The package's layout is its data flow: a module imports only from the steps before it.

Read from the source (AST), every import counted, those inside functions too (a lazy
import still ties two modules): the order is files -> model -> recording -> simulation
-> score -> search -> study -> cli; within a step any direction, but no circle; the 3D
reference bowler imports nothing of the analysis side but the shared segment regrouping
(``anglesim.model.segments``, which imports nothing of anglesim), and only the command line
imports it; no module reaches into another's private (``_name``) definitions.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "anglesim"

#: The steps of the data flow, lowest first. The package's face (``anglesim/__init__.py``)
#: is at the bottom: it defines the version and hands other names on lazily, by name.
LAYERS = ["files", "model", "recording", "simulation", "score", "search", "study", "cli"]
PLACE = {"anglesim": "files", "anglesim.files": "files", "anglesim.status": "files", "anglesim.plots": "simulation",
         "anglesim.__main__": "cli"}
REFERENCE = "reference"
#: The one module of the analysis side the reference bowler may import, and why: the
#: MuJoCo athlete and the recording's model must be one body, so both take their
#: segments' mass, mass centre and inertia from the same regrouping of yeadon's solids
#: (issue 18); it imports nothing of anglesim itself.
SHARED_WITH_REFERENCE = {"anglesim.model.segments": "one body: the segments both the 3D bowler and the "
                                                    "recording's model are built from"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _step(module: str) -> str:
    if module in PLACE:
        return PLACE[module]
    return module.split(".")[1]


def _resolve(importer: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = importer.split(".")
    base = base if is_package else base[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str, path: Path, known: set[str]) -> list[tuple[str, str, int]]:
    """(imported anglesim module, name taken or '', line) for every import of the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, "", node.lineno) for a in node.names if a.name.split(".")[0] == "anglesim"]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, path.name == "__init__.py", node)
            if target.split(".")[0] != "anglesim":
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.append((sub, "", node.lineno) if sub in known else (target, alias.name, node.lineno))
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {m: {t for t, _, _ in _imports(m, p, known) if t in known and t != m} for m, p in modules.items()}


def test_every_module_has_a_step():
    for module in _modules():
        step = _step(module)
        assert step in LAYERS or step == REFERENCE, f"{module}: in no step of the data flow"


def test_no_module_imports_a_later_step():
    modules = _modules()
    known = set(modules)
    wrong = []
    for module, path in modules.items():
        mine = _step(module)
        for target, _, line in _imports(module, path, known):
            theirs = _step(target) if target in known else None
            if theirs is None or target == "anglesim" and mine != "files":
                continue  # the face is read for its version only (checked below)
            if mine == REFERENCE or theirs == REFERENCE:
                if mine == REFERENCE and target in SHARED_WITH_REFERENCE:
                    continue
                if (mine == REFERENCE) != (theirs == REFERENCE) and not (theirs == REFERENCE and mine == "cli"):
                    wrong.append(f"{path.relative_to(PACKAGE)}:{line} {module} -> {target} (the reference bowler "
                                 "and the analysis side are apart; only the command line runs the reference build)")
                continue
            if LAYERS.index(theirs) > LAYERS.index(mine):
                wrong.append(f"{path.relative_to(PACKAGE)}:{line} {module} ({mine}) -> {target} ({theirs})")
    assert not wrong, "imports against the data flow:\n" + "\n".join(wrong)


def test_the_face_is_read_for_its_version_only():
    modules = _modules()
    known = set(modules)
    for module, path in modules.items():
        for target, name, line in _imports(module, path, known):
            if target == "anglesim" and module != "anglesim":
                assert name == "__version__", f"{path.relative_to(PACKAGE)}:{line} takes {name!r} from the face"


def test_no_circle_of_imports():
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not circles, "modules that import each other (a lazy import counts): " + "; ".join(map(" <-> ".join, circles))


def test_no_module_uses_another_modules_private_names():
    modules = _modules()
    known = set(modules)
    wrong = []
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        bound = {}  # local name -> anglesim module it stands for
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = _resolve(module, path.name == "__init__.py", node)
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    if sub in known:
                        bound[alias.asname or alias.name] = sub
                    elif target in known and alias.name.startswith("_") and not alias.name.startswith("__") \
                            and not sub.startswith(module):
                        wrong.append(f"{path.relative_to(PACKAGE)}:{node.lineno} imports {target}.{alias.name}")
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.asname and alias.name in known:
                        bound[alias.asname] = alias.name
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound \
                    and node.attr.startswith("_") and not node.attr.startswith("__"):
                wrong.append(f"{path.relative_to(PACKAGE)}:{node.lineno} uses {bound[node.value.id]}.{node.attr}")
    assert not wrong, "private names used across modules:\n" + "\n".join(wrong)


@pytest.mark.parametrize("rule", ["later step", "circle", "private"])
def test_the_checks_can_fail(rule, tmp_path):
    """Each rule, run on a small package that breaks it, fails."""
    pkg = tmp_path / "anglesim"
    for sub in ("model", "simulation", "search"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("__version__ = '0'\n")
    if rule == "later step":
        (pkg / "model" / "a.py").write_text("from anglesim.search import b\n")
        (pkg / "search" / "b.py").write_text("")
        check = test_no_module_imports_a_later_step
    elif rule == "circle":
        (pkg / "simulation" / "a.py").write_text("def f():\n    from anglesim.simulation import b\n")
        (pkg / "simulation" / "b.py").write_text("from anglesim.simulation.a import f\n")
        check = test_no_circle_of_imports
    else:
        (pkg / "simulation" / "a.py").write_text("def _rhs():\n    pass\n")
        (pkg / "simulation" / "b.py").write_text("from anglesim.simulation import a\na._rhs()\n")
        check = test_no_module_uses_another_modules_private_names
    globals()["PACKAGE"], saved = pkg, PACKAGE
    try:
        with pytest.raises(AssertionError):
            check()
    finally:
        globals()["PACKAGE"] = saved


def test_the_module_shared_with_the_reference_imports_nothing_of_anglesim():
    """The exception stays narrow: what the reference bowler may import from the analysis
    side must itself import no anglesim module (so nothing else comes in with it)."""
    modules = _modules()
    known = set(modules)
    for module in SHARED_WITH_REFERENCE:
        assert module in modules, f"{module} is named as shared but does not exist"
        assert not _imports(module, modules[module], known), f"{module} imports anglesim modules"
