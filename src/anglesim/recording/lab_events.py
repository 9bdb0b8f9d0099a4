"""Events as labs write them: an events file, a C3D EVENT group, a mapping's labels.

The two events anglesim uses (``front_foot_contact``, ``ball_release``) are found, in
this order of precedence:

1. an events file (``event,time_s``) under the anglesim names or the mapping's labels;
2. the recording's EVENT group under the mapping's ``[events]`` labels, or the
   anglesim names themselves;
3. the EVENT group under the labels the usual lab software writes (Vicon Nexus,
   Visual3D, Qualisys): ``<Front> Foot Strike`` (context ``Left``/``Right`` of the front
   foot) for the contact, and ``General Ball Release`` or ``General Release`` for the
   release; ``Foot Off`` events are known (listed, never refused) but date nothing the
   model uses.

Nothing falls back silently: a name in an events file that is none of these, an event
given twice at different times, and a mapping's label that neither the events file nor
the recording holds are refused, naming the file and the names it knows. A C3D group
with several front-foot strikes gives the last one before the release (a gait trial's
earlier strikes precede the delivery's); several releases at different times are
refused.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .errors import RecordingError
from .events import EVENT_NAMES

__all__ = ["USUAL_C3D_LABELS", "given_events", "read_events_file", "usual_c3d_labels"]

#: The labels (``context label``) the usual lab software writes, by anglesim event;
#: ``{front}`` is the front foot's side (``Left``, ``Right``).
USUAL_C3D_LABELS = {
    "front_foot_contact": ("{front} Foot Strike",),
    "ball_release": ("General Ball Release", "General Release"),
}

# Two times of one event closer than this (s) are one event written twice.
_SAME_TIME_S = 1e-6


def usual_c3d_labels(front_foot: str) -> dict[str, tuple[str, ...]]:
    """:data:`USUAL_C3D_LABELS` with the front foot's side filled in (``"left"`` -> ``Left``)."""
    front = front_foot.capitalize()
    return {name: tuple(label.format(front=front) for label in labels) for name, labels in USUAL_C3D_LABELS.items()}


def _name(path: Path | None) -> str:
    return path.name if path is not None else "<no file>"


def read_events_file(path: str | Path, labels: Mapping[str, str]) -> dict[str, float]:
    """The anglesim events of an events file (``event,time_s``), by anglesim name.

    Parameters
    ----------
    path : path
        The events file.
    labels : mapping of str to str
        anglesim event name -> the lab's label (a mapping's ``[events]``).

    Raises
    ------
    RecordingError
        Naming the events file: a header other than ``event,time_s``, a non-numeric
        time, a name that is neither an anglesim event nor one of the mapping's labels
        (the names it knows listed), an event given twice at different times.
    FileNotFoundError
        The file is absent.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such events file")
    rows = [line for line in path.read_text(encoding="utf-8-sig").splitlines()
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows or [c.strip() for c in rows[0].split(",")][:2] != ["event", "time_s"]:
        raise RecordingError(path, "header", 0, "must be 'event,time_s' (an events file)")
    by_label = {label: name for name, label in labels.items()}
    known = sorted(set(EVENT_NAMES) | set(by_label))
    found: dict[str, tuple[float, int]] = {}
    for k, line in enumerate(rows[1:], start=1):
        cells = [c.strip() for c in line.split(",")]
        if len(cells) < 2 or not cells[0]:
            raise RecordingError(path, "event", k, f"row {line!r} needs a name and a time")
        try:
            time = float(cells[1])
        except ValueError:
            raise RecordingError(path, cells[0], k, f"has the non-numeric time {cells[1]!r}") from None
        if not np.isfinite(time):
            raise RecordingError(path, cells[0], k, f"has the time {cells[1]!r}")
        name = by_label.get(cells[0], cells[0] if cells[0] in EVENT_NAMES else None)
        if name is None:
            raise RecordingError(path, cells[0], k, "is not an event this events file can name",
                                 context=f"the names it knows: {', '.join(known)}")
        if name in found and abs(found[name][0] - time) > _SAME_TIME_S:
            raise RecordingError(path, cells[0], k, f"is given twice, at {found[name][0]:.4f} s (row "
                                 f"{found[name][1]}) and {time:.4f} s", context="one delivery a file: keep one")
        found.setdefault(name, (time, k))
    if not found:
        raise RecordingError(path, "event", None, "is empty: the file names no event")
    return {name: time for name, (time, _) in found.items()}


def _times(events: Mapping[str, object], label: str) -> list[float]:
    return sorted(float(t) for t in np.atleast_1d(np.asarray(events[label], dtype=float)))


def _distinct(times: list[float]) -> list[float]:
    out: list[float] = []
    for t in times:
        if not out or t - out[-1] > _SAME_TIME_S:
            out.append(t)
    return out


def _from_group(events: Mapping[str, object], candidates: Mapping[str, tuple[str, ...]],
                source: Path | None) -> tuple[dict[str, float], dict[str, str]]:
    """Release first (unique), then the last front-foot contact before it."""
    found: dict[str, float] = {}
    label_of: dict[str, str] = {}
    for name in ("ball_release", "front_foot_contact"):
        for label in candidates.get(name, ()):
            if label not in events:
                continue
            times = _distinct(_times(events, label))
            if name == "ball_release":
                if len(times) > 1:
                    raise RecordingError(source, f"EVENT {label!r}", None,
                                         f"is written {len(times)} times ({', '.join(f'{t:.4f}' for t in times)} s)",
                                         context="one delivery a file: which release is this one's?")
                chosen = times[0]
            else:
                before = [t for t in times if "ball_release" not in found or t < found["ball_release"]]
                if not before:
                    continue
                chosen = before[-1]
            found[name], label_of[name] = chosen, label
            break
    return found, label_of


def given_events(recording_events: Mapping[str, object], source: Path | None, events_file: str | None,
                 labels: Mapping[str, str], front_foot: str, mapping_source: Path | None = None
                 ) -> tuple[dict[str, float], dict[str, str]]:
    """Event times given by an events file or the recording's EVENT group, and where each came from.

    Parameters
    ----------
    recording_events : mapping of str to times
        The recording's EVENT group (``"<context> <label>"`` -> times, s).
    source : path or None
        The recording, for messages.
    events_file : path, optional
        An events file (:func:`read_events_file`).
    labels : mapping of str to str
        The mapping's ``[events]``.
    front_foot : {"left", "right"}
    mapping_source : path, optional
        The mapping file, for messages.

    Raises
    ------
    RecordingError
        The events file's problems (naming it), two releases in the EVENT group, and a
        mapping's label found nowhere (naming the mapping and the names each file holds).
    """
    found: dict[str, float] = {}
    origin: dict[str, str] = {}
    file_path = Path(events_file) if events_file is not None else None
    if file_path is not None:
        for name, time in read_events_file(file_path, labels).items():
            found[name], origin[name] = time, f"events file {file_path.name}"
    mapped = {name: (labels[name],) if name in labels else (name,) for name in EVENT_NAMES}
    group, label_of = _from_group(recording_events, mapped, source)
    usual, usual_label = _from_group(recording_events, {n: usual_c3d_labels(front_foot)[n] for n in EVENT_NAMES
                                                        if n not in group and n not in labels}, source)
    group.update(usual)
    label_of.update(usual_label)
    for name in EVENT_NAMES:
        if name in found or name not in group:
            continue
        found[name] = group[name]
        origin[name] = f"the recording's EVENT group ({label_of[name]!r})"
    for name, label in labels.items():
        if name not in found:
            held = sorted(recording_events)
            in_file = f"; the events file {file_path.name} names none of it" if file_path is not None else ""
            raise RecordingError(
                mapping_source, f"events.{name}", None,
                f"names the label {label!r}, which {_name(source)} does not hold{in_file}",
                context=f"the recording's events: {', '.join(held) if held else 'none'}; give the label as the "
                        "file writes it, or remove it from the mapping to date the event by the rules")
    return found, origin

