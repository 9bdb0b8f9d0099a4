"""The one error raised for bad recordings.

Every problem found while reading or checking a recording (an absent label, a
gap inside the phase, a plate that is never loaded, rates that do not divide,
unknown units...) is a :class:`RecordingError`. Its message always names the
file, the series (marker label, joint centre, channel or parameter) and, where
the problem lies in frames, the frame or frames, so that a user can open the
file at the right place without a debugger. A problem of no frame (a parameter,
a header, a unit, an absent label) names none: its message says what is wrong.

Frame numbers are sample indices counted from the first frame of the file
(0 = first frame stored in the file), in the series' own rate: point frames
for markers, analog samples for force channels.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

__all__ = ["RecordingError", "describe_frames"]

Frame = int | tuple[int, int] | None


def describe_frames(
    frame: Frame, rate_hz: float | None = None, time_s: float | tuple[float, float] | None = None
) -> str:
    """Describe a frame or an inclusive frame range in words.

    Parameters
    ----------
    frame
        A frame index, an inclusive ``(first, last)`` range, or ``None`` for a
        problem that lies in no frame (a parameter, a header, an absent label).
    rate_hz
        Sampling rate of the series (Hz). When given (and ``time_s`` is not),
        the time ``frame / rate_hz`` from the first frame of the file is added.
    time_s
        The time (s) of the frame, or of the first and last frames of the
        range, when it is not ``frame / rate_hz`` (table files keep their
        own time origin).

    Returns
    -------
    str
        For example ``"at frames 212-215 (t = 1.060-1.075 s)"``; empty for ``None``.
    """
    if frame is None:
        return ""
    if isinstance(frame, tuple):
        first, last = int(frame[0]), int(frame[1])
        if time_s is None and rate_hz:
            time_s = (first / rate_hz, last / rate_hz)
        if first == last:
            return describe_frames(first, None, None if time_s is None else np.ravel(time_s)[0])
        text = f"at frames {first}-{last}"
        if time_s is not None:
            t0, t1 = np.ravel(time_s)[0], np.ravel(time_s)[-1]
            text += f" (t = {t0:.3f}-{t1:.3f} s)"
        return text
    text = f"at frame {int(frame)}"
    if time_s is None and rate_hz:
        time_s = int(frame) / rate_hz
    if time_s is not None:
        text += f" (t = {float(np.ravel(time_s)[0]):.3f} s)"
    return text


class RecordingError(ValueError):
    """A recording that cannot be used as it stands.

    Parameters
    ----------
    path
        The file the problem is in (``None`` only for arrays that came from
        no file; the message then says ``<no file>``).
    series
        The series the problem is in: a marker label, a joint-centre name, a
        channel such as ``"plate 0 vertical force"`` or a parameter such as
        ``"POINT:UNITS"``.
    frame
        Frame index, inclusive ``(first, last)`` range, or ``None`` when the
        problem lies in no frame (the message then names none).
    problem
        What is wrong, as the predicate of a sentence whose subject is the
        series (``"has a gap"``, ``"is absent"``).
    rate_hz
        Sampling rate of the series (Hz), to add times to the message.
    time_s
        Time (s) of the frame or of the ends of the range, when it is not
        ``frame / rate_hz``.
    context
        Extra information appended in parentheses, e.g.
        ``"inside the phase 200-260"``.

    Attributes
    ----------
    path : pathlib.Path or None
    series : str
    frame : int, tuple of int, or None
    problem : str
    """

    def __init__(
        self,
        path: str | PathLike[str] | None,
        series: str,
        frame: Frame,
        problem: str,
        *,
        rate_hz: float | None = None,
        time_s: float | tuple[float, float] | None = None,
        context: str | None = None,
    ) -> None:
        self.path = Path(path) if path is not None else None
        self.series = str(series)
        self.frame = frame
        self.problem = problem
        file = self.path.name if self.path is not None else "<no file>"
        where = describe_frames(frame, rate_hz, time_s)
        message = f"{file}: series '{self.series}' {problem}" + (f" {where}" if where else "")
        if context:
            message += f" ({context})"
        super().__init__(message)
