"""The grammar of the names a user writes: trial specs and per-trial parameter names.

A **trial spec** (:class:`TrialSpec`) is what names a trial on the command line, in a
study's config or in ``anglesim.load_trial``:

- ``reference:N``: the N-th (1-based, by file name) bundled recording of the reference bowler;
- ``synthetic:K``: the engine's own simulation of the synthetic phase, seeded by K;
- anything else: the path of a lab recording (C3D, TRC or CSV).

A **per-trial parameter name** (:class:`TrialParameterName`) is ``<trial>:<value>``, the
name of one trial's own value in a search's vector, its bounds, its checkpoint and its
results (``bowl_02:initial_com_velocity_x``). The trial is the recorded trial's name
(:attr:`~anglesim.model.trial.RecordedTrial.name`, a file's stem), the value one of
:data:`~anglesim.model.trial.TRIAL_VALUE_NAMES`. A trial's name may itself hold a colon
(a file ``a:b.c3d``); a value's never does, so the name splits at its last colon.

This module is the one place either is split or put together
(``tests/architecture/test_name_grammar.py`` holds every other module to it).
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike, fspath
from pathlib import Path
from typing import Literal

from anglesim.model.trial import TRIAL_VALUE_NAMES

#: The forms of a trial spec that are not a path, by prefix.
REFERENCE, SYNTHETIC = "reference", "synthetic"
_NUMBERED = {REFERENCE: "reference:N is the N-th bundled reference recording, by file name",
             SYNTHETIC: "synthetic:K is the K-th variation of the synthetic phase, its own seed"}


@dataclass(frozen=True)
class TrialSpec:
    """A trial as a user names it (module docstring): a bundled, a synthetic or a file's trial.

    Attributes
    ----------
    kind : {"reference", "synthetic", "file"}
        Which of the three forms.
    number : int
        N of ``reference:N``, K of ``synthetic:K`` (1, 2, ...); 0 for a file.
    path : str
        The file's path as given; empty for the other two.
    """

    kind: Literal["reference", "synthetic", "file"]
    number: int = 0
    path: str = ""

    @classmethod
    def parse(cls, spec: "str | PathLike[str] | TrialSpec") -> "TrialSpec":
        """The spec ``spec`` writes.

        Raises
        ------
        ValueError
            Naming the spec: ``reference:`` or ``synthetic:`` without a whole number of at
            least 1 after it (``reference:0``, ``synthetic:x``), or either word alone.
        """
        if isinstance(spec, TrialSpec):
            return spec
        if isinstance(spec, PathLike):
            return cls("file", path=fspath(spec))
        text = str(spec)
        head, colon, number = text.partition(":")
        if head in _NUMBERED and (colon or not Path(text).exists()):
            if not (number.isascii() and number.isdigit()) or int(number) < 1:
                raise ValueError(f"trial {text!r}: write {head}:1, {head}:2, ... ({_NUMBERED[head]})")
            return cls(head, int(number))  # type: ignore[arg-type]
        if not text:
            raise ValueError("trial '': name a file, reference:N or synthetic:K")
        return cls("file", path=text)

    def __str__(self) -> str:
        return self.path if self.kind == "file" else f"{self.kind}:{self.number}"

    @property
    def is_synthetic(self) -> bool:
        """True for ``synthetic:K``, a trial with no recording behind it."""
        return self.kind == SYNTHETIC

    @property
    def is_reference(self) -> bool:
        """True for ``reference:N``, a bundled recording."""
        return self.kind == REFERENCE


def is_synthetic_spec(spec: "str | PathLike[str] | TrialSpec") -> bool:
    """Whether ``spec`` names a synthetic trial; a malformed spec is not one (it is refused
    where the trial is read)."""
    try:
        return TrialSpec.parse(spec).is_synthetic
    except ValueError:
        return False


@dataclass(frozen=True)
class TrialParameterName:
    """``<trial>:<value>``: one trial's own value by name (module docstring).

    Attributes
    ----------
    trial : str
        The recorded trial's name.
    value : str
        One of :data:`~anglesim.model.trial.TRIAL_VALUE_NAMES`.
    """

    trial: str
    value: str

    def __post_init__(self) -> None:
        if self.value not in TRIAL_VALUE_NAMES:
            raise ValueError(f"per-trial parameter {self.trial}:{self.value}: {self.value!r} is not a per-trial "
                             f"value (they are {', '.join(TRIAL_VALUE_NAMES)})")
        if not self.trial:
            raise ValueError(f"per-trial parameter :{self.value}: no trial before the colon")

    @classmethod
    def parse(cls, name: str) -> "TrialParameterName":
        """The per-trial parameter ``name`` writes.

        Raises
        ------
        ValueError
            Naming ``name``: no colon, no trial before it, or a value that is not a per-trial one.
        """
        trial, colon, value = name.rpartition(":")
        if not colon:
            raise ValueError(f"per-trial parameter {name!r}: write <trial>:<value> "
                             f"(the values are {', '.join(TRIAL_VALUE_NAMES)})")
        return cls(trial, value)

    @staticmethod
    def is_per_trial(name: str) -> bool:
        """Whether ``name`` is a per-trial parameter's (a shared one, ``<point>.<kind>``,
        has no colon)."""
        try:
            TrialParameterName.parse(name)
        except ValueError:
            return False
        return True

    def __str__(self) -> str:
        return f"{self.trial}:{self.value}"


def trial_parameter(trial: str, value: str) -> str:
    """The name of trial ``trial``'s own ``value`` (``str(TrialParameterName(trial, value))``)."""
    return str(TrialParameterName(trial, value))


def value_of(name: str) -> str:
    """The kind of value a parameter name is of: a per-trial name's value
    (``bowl_02:ball_release_time`` -> ``ball_release_time``), else the name itself."""
    return TrialParameterName.parse(name).value if TrialParameterName.is_per_trial(name) else name
