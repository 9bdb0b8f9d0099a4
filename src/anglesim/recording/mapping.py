"""Mapping files: from a lab's labels to anglesim joint-centre names.

A mapping is a TOML file::

    vertical_axis = "z"          # optional: declare the lab vertical axis
    optional = ["ball"]          # optional: names that may be absent

    [joint_centres]
    left_knee = "LKJC"                                   # a marker
    left_hip = { midpoint = ["LASI", "LPSI"] }           # mid-point of markers
    head_top = { marker = "HEAD", offset_m = [0, 0, 0.05] }  # marker + fixed lab offset (m)

    [markers]
    ball = "BALL"

    [events]                     # optional: the lab's own event labels
    front_foot_contact = "Left Foot Strike"
    ball_release = "Release"

``midpoint`` may also take ``offset_m``. Offsets are fixed vectors in the lab
frame, in metres. A rule naming a label absent from the file is a
:class:`RecordingError` naming the file, the label and the mapping, unless
the anglesim name is listed in ``optional``.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping as MappingABC
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from os import PathLike
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .errors import RecordingError
from .events import EVENT_NAMES
from .series import PointSeries

__all__ = [
    "JointCentreRule",
    "Mapping",
    "apply_mapping",
    "axis_index",
    "default_mapping",
    "default_mapping_path",
    "load_mapping",
]

DEFAULT_MAPPING_NAME = "anglesim-default.toml"


def axis_index(axis: str | int, *, path: str | PathLike[str] | None = None, series: str = "vertical_axis") -> int:
    """Index 0, 1, 2 of an axis given as ``"x"``/``"y"``/``"z"`` (any case) or an int."""
    if isinstance(axis, bool):
        raise RecordingError(path, series, None, f"must be 'x', 'y' or 'z', not {axis!r}")
    if isinstance(axis, int | np.integer) and int(axis) in (0, 1, 2):
        return int(axis)
    if isinstance(axis, str) and axis.strip().lower() in ("x", "y", "z"):
        return "xyz".index(axis.strip().lower())
    raise RecordingError(path, series, None, f"must be 'x', 'y' or 'z', not {axis!r}")


@dataclass(frozen=True)
class JointCentreRule:
    """How one anglesim point is obtained from the file's labels.

    Attributes
    ----------
    kind : str
        ``"marker"`` (one label) or ``"midpoint"`` (mean of the labels).
    labels : tuple of str
        The file labels used.
    offset_m : tuple of float
        Fixed offset added in the lab frame (m), three components.
    """

    kind: str
    labels: tuple[str, ...]
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def describe(self) -> str:
        """The rule in words, for messages."""
        if self.kind == "marker":
            text = f"marker {self.labels[0]!r}"
        else:
            text = "midpoint of " + ", ".join(repr(label) for label in self.labels)
        if any(self.offset_m):
            text += f" + offset {list(self.offset_m)} m"
        return text


@dataclass(frozen=True)
class Mapping:
    """A parsed mapping file.

    Attributes
    ----------
    joint_centres : Mapping[str, JointCentreRule]
        anglesim joint-centre name -> rule.
    markers : Mapping[str, JointCentreRule]
        Other anglesim points (the ball) -> rule.
    vertical_axis : int or None
        Declared lab vertical axis.
    optional : frozenset of str
        anglesim names that may be absent from a file.
    source : pathlib.Path or None
        The mapping file.
    events : Mapping[str, str]
        anglesim event name (``front_foot_contact``, ``ball_release``) -> the lab's own
        event label, as the recording names it (a C3D event is ``"<context> <label>"``,
        or the label alone).
    """

    joint_centres: MappingABC[str, JointCentreRule]
    markers: MappingABC[str, JointCentreRule] = field(default_factory=dict)
    vertical_axis: int | None = None
    optional: frozenset[str] = frozenset()
    source: Path | None = None
    events: MappingABC[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_centres", MappingProxyType(dict(self.joint_centres)))
        object.__setattr__(self, "markers", MappingProxyType(dict(self.markers)))
        object.__setattr__(self, "events", MappingProxyType(dict(self.events)))
        object.__setattr__(self, "optional", frozenset(self.optional))

    @property
    def rules(self) -> dict[str, JointCentreRule]:
        """Every anglesim name (joint centres, then markers) -> rule."""
        return {**self.joint_centres, **self.markers}

    @property
    def labels(self) -> set[str]:
        """Every file label any rule uses."""
        return {label for rule in self.rules.values() for label in rule.labels}


def _parse_rule(path: Path, name: str, value: object) -> JointCentreRule:
    def bad(problem: str) -> RecordingError:
        return RecordingError(path, name, None, problem)

    if isinstance(value, str):
        return JointCentreRule("marker", (value,))
    if not isinstance(value, dict):
        raise bad(f"has a rule of type {type(value).__name__}; expected a label or a table")
    unknown = set(value) - {"marker", "midpoint", "offset_m"}
    if unknown:
        raise bad(f"has unknown keys {sorted(unknown)} (allowed: marker, midpoint, offset_m)")
    if ("marker" in value) == ("midpoint" in value):
        raise bad("needs exactly one of 'marker' or 'midpoint'")
    offset = value.get("offset_m", [0.0, 0.0, 0.0])
    try:
        offset_array = np.asarray(offset, dtype=float)
    except (TypeError, ValueError):
        raise bad(f"has offset_m {offset!r}; expected three numbers in metres") from None
    if offset_array.shape != (3,):
        raise bad(f"has offset_m {offset!r}; expected three numbers in metres")
    offset_m = tuple(float(v) for v in offset_array)
    if "marker" in value:
        if not isinstance(value["marker"], str):
            raise bad(f"has marker {value['marker']!r}; expected a label")
        return JointCentreRule("marker", (value["marker"],), offset_m)
    labels = value["midpoint"]
    if not isinstance(labels, list) or len(labels) < 2 or not all(isinstance(x, str) for x in labels):
        raise bad(f"has midpoint {labels!r}; expected a list of at least two labels")
    return JointCentreRule("midpoint", tuple(labels), offset_m)


def parse_mapping(document: MappingABC[str, object], source: str | PathLike[str] | None = None) -> Mapping:
    """Build a Mapping from a TOML document already parsed into a dict."""
    path = Path(source) if source is not None else None
    unknown = set(document) - {"joint_centres", "markers", "vertical_axis", "optional", "events"}
    if unknown:
        raise RecordingError(path, sorted(unknown)[0], None,
                             "is not a mapping key (allowed: joint_centres, markers, vertical_axis, optional, events)")
    events = document.get("events", {})
    if not isinstance(events, dict) or not all(isinstance(v, str) for v in events.values()):
        raise RecordingError(path, "events", None, "must be a table of anglesim event name = \"lab label\"")
    for name in events:
        if name not in EVENT_NAMES:
            raise RecordingError(path, f"events.{name}", None, f"is not an event anglesim uses ({', '.join(EVENT_NAMES)})")
    sections = {}
    for section in ("joint_centres", "markers"):
        table = document.get(section, {})
        if not isinstance(table, dict):
            raise RecordingError(path, section, None, "must be a table")
        sections[section] = {name: _parse_rule(path, f"{section}.{name}", value) for name, value in table.items()}
    both = set(sections["joint_centres"]) & set(sections["markers"])
    if both:
        raise RecordingError(path, sorted(both)[0], None, "is defined in both [joint_centres] and [markers]")
    vertical = document.get("vertical_axis")
    optional = document.get("optional", [])
    if not isinstance(optional, list) or not all(isinstance(x, str) for x in optional):
        raise RecordingError(path, "optional", None, "must be a list of anglesim names")
    return Mapping(
        joint_centres=sections["joint_centres"],
        markers=sections["markers"],
        vertical_axis=None if vertical is None else axis_index(vertical, path=path),
        optional=frozenset(optional),
        source=path,
        events=events,
    )


def load_mapping(path: str | PathLike[str]) -> Mapping:
    """Read a TOML mapping file.

    Parameters
    ----------
    path
        The mapping file.

    Returns
    -------
    Mapping
    """
    path = Path(path)
    try:
        with path.open("rb") as handle:
            document = tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise RecordingError(path, "<toml>", None, f"is not valid TOML: {error}") from None
    except UnicodeDecodeError as error:
        raise RecordingError(path, "<toml>", None, f"is not UTF-8 text (byte {error.start}); TOML files are UTF-8") \
            from None
    except IsADirectoryError:
        raise RecordingError(path, "<toml>", None, "is a folder, not a mapping file") from None
    return parse_mapping(document, path)


def default_mapping_path() -> Path:
    """Path of the mapping for the project's own C3D convention (``anglesim-default.toml``)."""
    resource = resources.files("anglesim").joinpath("data", "mappings", DEFAULT_MAPPING_NAME)
    return Path(str(resource))


def default_mapping() -> Mapping:
    """The mapping for the project's own C3D convention, loaded."""
    return load_mapping(default_mapping_path())


def _resolve_label(label: str, available: MappingABC[str, np.ndarray], prefixes: Sequence[str]) -> str | None:
    if label in available:
        return label
    # Nexus and Motive prefix labels with the subject name ("Derrick:C7"); a
    # mapping written for bare labels should still match.
    for prefix in prefixes:
        if prefix + label in available:
            return prefix + label
    return None


def apply_mapping(
    mapping: Mapping,
    points: PointSeries,
    *,
    prefixes: Sequence[str] = (),
) -> PointSeries:
    """Compute the anglesim points of ``mapping`` from a series of file labels.

    Parameters
    ----------
    mapping
        The mapping.
    points
        Trajectories under the file's labels (m, lab frame).
    prefixes
        Label prefixes to try when a label is not found as written (e.g. the
        C3D ``SUBJECTS:LABEL_PREFIXES``).

    Returns
    -------
    PointSeries
        The anglesim names (m, lab frame). A gap in any label used by a rule
        is a gap (NaN) in the result: nothing is filled.

    Raises
    ------
    RecordingError
        A rule names a label absent from the file (and its anglesim name is
        not optional); the message names the recording file, the label, the
        anglesim name and the mapping file.
    """
    result = {}
    mapping_name = mapping.source.name if mapping.source is not None else "<in memory>"
    for name, rule in mapping.rules.items():
        resolved = [_resolve_label(label, points.points, prefixes) for label in rule.labels]
        missing = [label for label, found in zip(rule.labels, resolved) if found is None]
        if missing:
            if name in mapping.optional:
                continue
            raise RecordingError(
                points.source, missing[0], None,
                f"is absent from the file but mapping {mapping_name} uses it for {name!r} ({rule.describe()})",
            )
        stacked = np.stack([points.points[label] for label in resolved])
        value = stacked[0] if rule.kind == "marker" else stacked.mean(axis=0)
        result[name] = value + np.asarray(rule.offset_m)
    note = points.units_note
    if mapping.source is not None:
        note = (note + "; " if note else "") + f"mapped by {mapping_name}"
    return replace(points, points=result, units_note=note)
