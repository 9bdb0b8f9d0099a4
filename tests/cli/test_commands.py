"""The command-line package: one parser for every command, ``--quiet`` on each, the shared
recording options, and an optional extra that is absent told as an install message."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from anglesim.cli import build_parser, main
from anglesim.cli.options import EXTRAS


def _leaf_parsers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """Every runnable command's parser, with the words that name it."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
    for action in subs:
        for name, child in action.choices.items():
            yield from _leaf_parsers(child, (*path, name))


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings}


def test_every_command_is_there_and_has_quiet():
    commands = dict(_leaf_parsers(build_parser()))
    assert set(commands) == {("inspect",), ("simulate",), ("fit",), ("evaluate",), ("study",), ("match",), ("optimise",), ("athlete",),
                             ("reference", "build")}
    assert all("--quiet" in _options(p) for p in commands.values()), \
        [c for c, p in commands.items() if "--quiet" not in _options(p)]


def test_recording_commands_share_the_recording_options():
    commands = dict(_leaf_parsers(build_parser()))
    for name in ("inspect", "simulate", "fit", "evaluate"):
        assert {"--measurements", "--mapping", "--bowling-arm"} <= _options(commands[(name,)]), name


def test_quiet_inspect_prints_nothing_and_keeps_the_exit_code(tmp_path, capsys):
    assert main(["inspect", "reference:1", "--quiet"]) == 0
    assert capsys.readouterr().out == ""


def test_athlete_writes_a_model_description(tmp_path, capsys):
    from anglesim.model.description import load_model

    out = tmp_path / "athlete.toml"
    assert main(["athlete", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    assert load_model(out).athlete_mass_kg == pytest.approx(load_model().athlete_mass_kg, rel=1e-5)


def _without(module: str, argv: list[str]) -> subprocess.CompletedProcess:
    """Run the command line in a fresh interpreter in which ``module`` cannot be imported
    (``sys.modules[name] = None`` is Python's own way to make an import fail)."""
    code = (f"import sys; sys.modules[{module!r}] = None\n"
            f"from anglesim.cli import main\nsys.exit(main({argv!r}))")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(("module", "argv"), [
    ("mujoco", ["reference", "build", "--out", "never-written"]),
    ("cma", ["fit", "synthetic:1", "--optimiser", "cma-es", "--budget", "4", "--quiet", "--out", "never-written"]),
    ("distributed", ["fit", "synthetic:1", "--scheduler", "tcp://127.0.0.1:1", "--budget", "4", "--quiet",
                     "--out", "never-written"]),
])
def test_a_missing_extra_is_an_install_message(module, argv, tmp_path):
    argv = [a if a != "never-written" else str(tmp_path / "out") for a in argv]
    result = _without(module, argv)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert f"pip install 'anglesim[{EXTRAS[module]}]'" in result.stderr
