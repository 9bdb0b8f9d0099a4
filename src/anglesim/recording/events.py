"""Events of a trial: foot contact from force, ball release from markers.

SPEC §3: front-foot contact is the first frame where the vertical force
exceeds 25 N; ball release is the first frame where the ball marker is farther
from the wrist centre than the hand length; the recorded release velocity is
the mean velocity over the first ten frames after release.

Pure functions of arrays (or of a :class:`ForceSeries`). Missing samples
(NaN) are never skipped silently: a gap where the answer could lie is a
:class:`RecordingError`.
"""

from __future__ import annotations

from os import PathLike

import numpy as np

from .errors import RecordingError
from .series import ForceSeries, find_gaps

__all__ = [
    "CONTACT_THRESHOLD_N",
    "EVENT_NAMES",
    "named_events",
    "ball_release",
    "ball_release_velocity",
    "contact_intervals",
    "front_foot_contact",
]

#: SPEC §3 contact threshold on the vertical ground reaction (N).
CONTACT_THRESHOLD_N = 25.0

#: The events anglesim uses, as named in an events file, a mapping's ``[events]`` and a C3D.
EVENT_NAMES = ("front_foot_contact", "ball_release")


def named_events(available: dict[str, "list[float] | tuple[float, ...] | float"],
                 labels: dict[str, str] | None = None) -> dict[str, float]:
    """The anglesim events found among a recording's or a file's named events.

    Parameters
    ----------
    available : mapping of str to float or sequence of float
        Event label -> time(s), s (a Recording's ``events``, or :func:`anglesim.recording.lab_events.read_events_file`).
    labels : mapping of str to str, optional
        anglesim event name -> the lab's own label (a mapping's ``[events]``); without
        one, the anglesim names themselves are looked for.

    Returns
    -------
    dict of str to float
        ``front_foot_contact`` and/or ``ball_release`` -> time (s): the first time of the
        label, for the release the first at or after the contact.
    """
    labels = dict(labels or {})
    found: dict[str, float] = {}
    for name in EVENT_NAMES:
        label = labels.get(name, name)
        if label not in available:
            continue
        times = sorted(np.atleast_1d(np.asarray(available[label], dtype=float)).tolist())
        if name == "ball_release" and "front_foot_contact" in found:
            later = [t for t in times if t >= found["front_foot_contact"]]
            times = later or times
        if times:
            found[name] = float(times[0])
    return found


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    padded = np.concatenate(([False], mask, [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def contact_intervals(
    force: ForceSeries,
    threshold_N: float = CONTACT_THRESHOLD_N,
    *,
    min_duration_s: float = 0.0,
) -> list[tuple[float, float]]:
    """Intervals where a plate's vertical force exceeds a threshold.

    Parameters
    ----------
    force
        One plate or a total (:func:`~anglesim.recording.series.total_grf`).
    threshold_N
        Vertical force threshold (N); contact while the force is strictly above.
    min_duration_s
        Drop intervals shorter than this (s), e.g. spikes of noise.

    Returns
    -------
    list of (float, float)
        ``(first, last)`` times (s) of the samples above the threshold, both
        inclusive. An interval touching the start or the end of the series
        may have begun before or continue after it.
    """
    vertical = force.vertical_N
    above = np.nan_to_num(vertical, nan=-np.inf) > threshold_N
    intervals = []
    for a, b in _runs(above):
        t_on, t_off = float(force.time_s[a]), float(force.time_s[b])
        if t_off - t_on >= min_duration_s:
            intervals.append((t_on, t_off))
    return intervals


def front_foot_contact(
    force: ForceSeries,
    threshold_N: float = CONTACT_THRESHOLD_N,
    *,
    after_s: float | None = None,
) -> float:
    """Time of the first sample whose vertical force exceeds ``threshold_N``.

    Parameters
    ----------
    force
        The front-foot plate, or the total over plates.
    threshold_N
        Threshold on the vertical ground reaction (N); SPEC §3: 25 N.
    after_s
        Search only samples at or after this time (s), e.g. to skip an
        earlier contact on the same plate.

    Returns
    -------
    float
        Contact time (s, on the series' time base).

    Raises
    ------
    RecordingError
        The force never exceeds the threshold; it already exceeds it at the
        first sample searched (the onset is not in the recording); or a gap
        (NaN) lies before the first sample above the threshold.
    """
    vertical = force.vertical_N
    start = 0 if after_s is None else int(np.searchsorted(force.time_s, after_s - 1e-9))
    series = f"{force.name} vertical force"
    if start >= vertical.size:
        raise RecordingError(force.source, series, None, f"has no sample after t = {after_s:.4f} s")
    searched = vertical[start:]
    above = np.flatnonzero(np.nan_to_num(searched, nan=-np.inf) > threshold_N)
    if above.size == 0:
        if np.all(np.isnan(searched)):
            peak_text = "every sample is missing"
        else:
            peak = int(np.nanargmax(searched))
            peak_text = f"peak {searched[peak]:.1f} N at sample {force.first_index + start + peak}"
        raise RecordingError(
            force.source, series, (force.first_index + start, force.first_index + vertical.size - 1),
            f"never exceeds {threshold_N:g} N ({peak_text})",
            time_s=(float(force.time_s[start]), float(force.time_s[-1])), context="no front-foot contact",
        )
    first = int(above[0])
    gaps = find_gaps(searched[: first + 1])
    if gaps:
        a, b = gaps[0]
        raise RecordingError(
            force.source, series, (force.first_index + start + a, force.first_index + start + b),
            "has a gap before the force exceeds the threshold",
            time_s=(float(force.time_s[start + a]), float(force.time_s[start + b])),
            context="the contact could lie in it",
        )
    if first == 0:
        raise RecordingError(
            force.source, series, force.first_index + start,
            f"already exceeds {threshold_N:g} N at the first sample searched, so the contact onset is not recorded",
            time_s=float(force.time_s[start]),
        )
    return float(force.time_s[start + first])


def _as_points(values: np.ndarray, n: int, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != (n, 3):
        raise ValueError(f"{name} must have shape ({n}, 3) to match times; got {array.shape}")
    return array


def ball_release(
    ball: np.ndarray,
    wrist: np.ndarray,
    hand_length_m: float,
    times: np.ndarray,
    *,
    source: str | PathLike[str] | None = None,
    series: str = "ball",
) -> float:
    """Time of the first frame where the ball is farther from the wrist than the hand length.

    Parameters
    ----------
    ball, wrist
        Ball marker and wrist joint centre (m), shape ``(n, 3)``.
    hand_length_m
        Hand length (m): wrist centre to the tip of the middle finger.
    times
        Frame times (s), shape ``(n,)``.
    source, series
        File and series named in errors.

    Returns
    -------
    float
        Release time (s).

    Raises
    ------
    RecordingError
        The ball is never farther than the hand length; it is already beyond
        it at the first frame (the ball is not held when the series starts);
        or a gap in ball or wrist lies before the release frame.
    """
    times = np.asarray(times, dtype=float)
    n = times.size
    with np.errstate(invalid="ignore"):  # inf - inf in a damaged marker: NaN, treated as a gap below
        distance = np.linalg.norm(_as_points(ball, n, "ball") - _as_points(wrist, n, "wrist"), axis=1)
    beyond = np.flatnonzero(np.nan_to_num(distance, nan=-np.inf) > hand_length_m)
    last_searched = int(beyond[0]) if beyond.size else n - 1
    gaps = find_gaps(distance[: last_searched + 1])
    if gaps:
        a, b = gaps[0]
        raise RecordingError(
            source, f"{series} or wrist", (a, b), "has a gap before the ball leaves the hand",
            context=f"t = {times[a]:.3f}-{times[b]:.3f} s; the release could lie in it",
        )
    if beyond.size == 0:
        farthest = int(np.nanargmax(distance))
        raise RecordingError(
            source, series, (0, n - 1),
            f"never gets farther than the hand length {hand_length_m:.3f} m from the wrist "
            f"(largest distance {distance[farthest]:.3f} m, at frame {farthest})",
            time_s=(float(times[0]), float(times[-1])), context="no ball release",
        )
    first = int(beyond[0])
    if first == 0:
        raise RecordingError(
            source, series, 0,
            f"is already {distance[0]:.3f} m from the wrist, beyond the hand length {hand_length_m:.3f} m",
            context=f"t = {times[0]:.3f} s; the ball is not in the hand at the start",
        )
    return float(times[first])


def ball_release_velocity(
    ball_positions: np.ndarray,
    times: np.ndarray,
    release_time: float,
    n_frames: int = 10,
    *,
    source: str | PathLike[str] | None = None,
    series: str = "ball",
) -> np.ndarray:
    """Mean ball velocity over the first ``n_frames`` frames after release.

    With ``r`` the release frame (the first frame at or after
    ``release_time``), the mean velocity over frames ``r+1 ... r+n`` is
    ``(x[r+n] - x[r]) / (t[r+n] - t[r])``: the mean of the ``n`` frame-to-frame
    velocities. Its norm is the recorded release speed (m/s).

    Parameters
    ----------
    ball_positions
        Ball marker (m), shape ``(n, 3)``.
    times
        Frame times (s), shape ``(n,)``.
    release_time
        Release time (s), from :func:`ball_release`.
    n_frames
        Frames after release to average over (SPEC §3: ten).
    source, series
        File and series named in errors.

    Returns
    -------
    numpy.ndarray
        Mean velocity vector (m/s), shape ``(3,)``, lab frame.

    Raises
    ------
    RecordingError
        Fewer than ``n_frames`` frames follow the release frame, or a gap
        lies among the frames used.
    """
    times = np.asarray(times, dtype=float)
    ball = _as_points(ball_positions, times.size, "ball_positions")
    if n_frames < 1:
        raise ValueError(f"n_frames must be at least 1; got {n_frames}")
    release = int(np.searchsorted(times, release_time - 1e-9))
    if release + n_frames >= times.size:
        remaining = max(times.size - 1 - release, 0)
        raise RecordingError(
            source, series, release,
            f"has {remaining} frames after the release, fewer than the {n_frames} needed for the release velocity",
            context=f"release at t = {release_time:.4f} s",
        )
    used = ball[release : release + n_frames + 1]
    gaps = find_gaps(used)
    if gaps:
        a, b = gaps[0]
        raise RecordingError(
            source, series, (release + a, release + b), "has a gap in the frames after release",
            context=f"needed for the release velocity; release at t = {release_time:.4f} s",
        )
    elapsed = times[release + n_frames] - times[release]
    return (used[-1] - used[0]) / elapsed
