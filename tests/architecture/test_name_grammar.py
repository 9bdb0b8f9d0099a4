"""One grammar for names: only ``anglesim.model.names`` splits or builds a trial spec or a
per-trial parameter name (``<trial>:<value>``).

Read from the source (AST), every module but the grammar's own is searched for what
taking such a name apart or putting it together by hand looks like:

- a string split at a colon: ``.split(":")``, ``.rsplit(":")``, ``.partition(":")``,
  ``.rpartition(":")``;
- a test for a colon in a string: ``":" in name``, ``":" not in name``;
- a name built by hand: an f-string that is exactly two values joined by a colon,
  ``f"{trial}:{value}"``;
- a spec sniffed by its prefix: a string constant beginning ``reference`` or ``synthetic``
  handed to ``startswith``, ``removeprefix``, ``split`` or compared with ``==``.

The colons of other grammars are listed in :data:`EXCEPTIONS`, each with its reason and the
number of places it is allowed, so that a new hand-made split in one of those modules still fails.
"""

from __future__ import annotations

import ast
from collections import Counter
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "src" / "anglesim"
OWNER = PACKAGE / "model" / "names.py"

#: Module (relative to src/anglesim) -> (places allowed, why those colons are not a trial's).
EXCEPTIONS: dict[str, tuple[int, str]] = {
    "recording/body.py": (1, "a Yeadon measurement file's 'Ls1L: 0.123' lines, key and value"),
    "recording/steps/events.py": (1, "an events file's 'foot_contact: 1.234' lines, event and time"),
    "reference/athlete.py": (2, "the reference bowler's Yeadon measurement file, 'key: value' lines "
                                "(a test for the colon, then the split)"),
    "model/description.py": (5, "an error's place, '<file>: <table>', cut back to the file before the entry "
                                 "is named (segment, joint, massless segment, wobbling mass, contact point)"),
    "recording/c3d_structure.py": (1, "a C3D parameter's name in a message, GROUP:PARAMETER as C3D writes it"),
}

_SPLITS = {"split", "rsplit", "partition", "rpartition"}
_PREFIX_METHODS = {"startswith", "removeprefix", "split", "partition"}
_SPEC_WORDS = ("reference", "synthetic")


def _is_colon(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value == ":"


def _is_spec_word(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.startswith(_SPEC_WORDS)


def hand_made_names(source: str) -> list[tuple[int, str]]:
    """The lines of ``source`` that split, test or build a colon-joined name, or sniff a
    spec by its prefix (module docstring), each with what was found."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            method, args = node.func.attr, node.args
            if method in _SPLITS and args and _is_colon(args[0]):
                found.append((node.lineno, f".{method}(':')"))
            elif method in _PREFIX_METHODS and any(_is_spec_word(a) for a in args):
                found.append((node.lineno, f".{method}() with a spec's prefix"))
        elif isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            if _is_colon(node.left) and any(isinstance(op, (ast.In, ast.NotIn)) for op in node.ops):
                found.append((node.lineno, "':' in a string"))
            elif any(isinstance(op, (ast.Eq, ast.NotEq)) for op in node.ops) and any(map(_is_spec_word, operands)):
                found.append((node.lineno, "a comparison with a spec's prefix"))
        elif isinstance(node, ast.JoinedStr) and len(node.values) == 3:
            first, middle, last = node.values
            if isinstance(first, ast.FormattedValue) and _is_colon(middle) and isinstance(last, ast.FormattedValue):
                found.append((node.lineno, "f'{...}:{...}'"))
    return sorted(found)


def _scan() -> dict[str, list[tuple[int, str]]]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == OWNER:
            continue
        hits = hand_made_names(path.read_text(encoding="utf-8"))
        if hits:
            out[path.relative_to(PACKAGE).as_posix()] = hits
    return out


def test_only_the_grammar_splits_or_builds_a_name():
    scan = _scan()
    offending = {m: hits for m, hits in scan.items() if len(hits) > EXCEPTIONS.get(m, (0, ""))[0]}
    assert not offending, ("names taken apart or built by hand (use anglesim.model.names: TrialSpec, "
                           f"TrialParameterName): {offending}")


def test_every_exception_is_still_needed():
    scan = _scan()
    stale = {m: (n, len(scan.get(m, []))) for m, (n, _) in EXCEPTIONS.items() if len(scan.get(m, [])) != n}
    assert not stale, f"exceptions whose count no longer matches the source (allowed, found): {stale}"


def test_the_scan_finds_each_hand_made_form():
    # each form the scan is for, as the code had it before the grammar was one type
    samples = {
        'key = name.split(":", 1)[-1]': 1,
        'trial, _, value = name.rpartition(":")': 1,
        'shared = {k: v for k, v in named.items() if ":" not in k}': 1,
        'names.append(f"{t.name}:{p}")': 1,
        'ok = all(str(t).split(":", 1)[0] == "synthetic" for t in trials)': 2,
        'if text.startswith("reference:"): pass': 1,
        'number = spec.removeprefix("reference:")': 1,
    }
    for code, n in samples.items():
        assert len(hand_made_names(code)) == n, code


def test_the_scan_leaves_other_colons_alone():
    unrelated = [
        'print(f"{name}: {message}")',          # a message: colon and space, more than two parts
        'h = f"{kind}:{value!r};"',             # a key with a tail
        'ls = ":"',                             # a line style
        'x = d["reference"]',                   # a subscript
        'path.with_suffix(".c3d")',
        'json.dumps(p, separators=(",", ":"))',
    ]
    for code in unrelated:
        assert hand_made_names(code) == [], code
