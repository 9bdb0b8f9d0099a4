"""Implausible recordings refused: each check names the file, the series and the frames.

Run by :func:`~anglesim.recording.trial.prepare_trial` before anything is fitted: the
axes, units and sides around front-foot contact (before the release rule, which wrong
units or swapped sides would fail first), the markers and segment lengths over the frames
the splines are fitted to (the phase and its margins). Each failure is a
:class:`~anglesim.recording.errors.RecordingError` (exit 2 on the command line):

=========================  ==================================================================
check                      refused when
=========================  ==================================================================
segment lengths            over the scored phase (front-foot contact to ball release, the
                           frames of F1 and F3), a rigid segment's 3D length (its two
                           landmarks' distance) differs from its median there by more than
                           ``SEGMENT_LENGTH_TOLERANCE`` (10 %) of that median, or
                           ``SEGMENT_LENGTH_FLOOR_M`` (20 mm) on short segments (markers on a
                           foot move by a centimetre against each other); driven-length
                           segments (the trunk) are exempt. Frames outside the phase (the
                           splines' margins) are reported, never refused: a lab's filtered
                           joint centres of the releasing arm lengthen by 12-33 % some 25
                           frames after release, where nothing is scored
vertical axis              the head is not above the feet along the declared vertical: the
                           mean of (top landmark - feet) . up is below ``UPRIGHT_FRACTION``
                           (0.5) of their mean distance (an axis that points down, or two
                           axes swapped); a plate whose largest loading force is along
                           another axis
frozen or zero markers     a landmark at exactly (0, 0, 0) at any frame (the writer's
                           "missing"), or holding exactly the same coordinates for
                           ``FROZEN_FRAMES`` (5) frames in a row (real markers always move
                           by some micrometres)
sides crossing             at front-foot contact the centre of pressure is nearer the other
                           foot than the declared front foot (left and right swapped, or the
                           wrong front foot declared)
body size                  the stature estimated from the median segment lengths (the
                           model's front leg between root and foot, thigh + shank whatever
                           their names, + hip to head top, plus an ankle height of 3.9 % of
                           stature) is below 1 m or above 2.5 m: the length units are wrong.
                           A model whose leg cannot be followed is not checked, and its
                           trial's ``stature_check`` says why
=========================  ==================================================================

Frames stored fewer than declared (C3D header, TRC ``NumFrames``, MOT ``nRows``) and point
and analog rates that disagree are refused where the files are read (``c3d``, ``tables``,
``read``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .errors import RecordingError
from .plane import Layout, add_mid_points
from .series import ForceSeries

__all__ = [
    "FROZEN_FRAMES",
    "SEGMENT_LENGTH_FLOOR_M",
    "SEGMENT_LENGTH_TOLERANCE",
    "STATURE_RANGE_M",
    "UPRIGHT_FRACTION",
    "check_front_foot",
    "check_frozen",
    "check_segment_lengths",
    "check_stature",
    "check_vertical",
    "leg_segments",
    "segment_length_changes",
    "median_lengths",
    "stature_estimate",
]

#: A rigid segment's length may differ from its median by this fraction (marker noise and
#: skin movement stay well inside it; swapped labels, a jumping marker do not).
SEGMENT_LENGTH_TOLERANCE = 0.10
#: ... but never less than this (m): skin markers on short segments (a rearfoot of 0.14 m)
#: move against each other by up to about 15 mm in real running (pyorerun's Running_0002).
SEGMENT_LENGTH_FLOOR_M = 0.02

#: The head must be above the feet by at least this fraction of their distance, on average.
UPRIGHT_FRACTION = 0.5

#: Identical coordinates in this many consecutive frames make a marker frozen.
FROZEN_FRAMES = 5

#: A human body's stature (m) lies in this range.
STATURE_RANGE_M = (1.0, 2.5)

#: Ankle height as a fraction of stature (Winter 2009, Table 4.1).
_ANKLE_FRACTION = 0.039


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    padded = np.concatenate(([False], mask, [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _point(points: Mapping[str, np.ndarray], name: str) -> np.ndarray:
    return np.asarray(points[name], dtype=float)


def _lengths(points: Mapping[str, np.ndarray], layout: Layout) -> dict[str, tuple[np.ndarray, str, str]]:
    full = add_mid_points(points)
    out = {}
    for segment, (proximal, distal) in layout.segments.items():
        if proximal in full and distal in full:
            out[segment] = (np.linalg.norm(_point(full, distal) - _point(full, proximal), axis=1), proximal, distal)
    return out


def median_lengths(points: Mapping[str, np.ndarray], layout: Layout) -> dict[str, float]:
    """Each segment's median 3D landmark distance (m) over the frames given."""
    return {segment: float(np.nanmedian(length)) for segment, (length, _, _) in _lengths(points, layout).items()}


def check_segment_lengths(points: Mapping[str, np.ndarray], layout: Layout, source: Path | None,
                          first_frame: int = 0, tolerance: float = SEGMENT_LENGTH_TOLERANCE) -> dict[str, float]:
    """Refuse rigid segments whose 3D length is not constant; return the median lengths (m).

    Parameters
    ----------
    points : mapping of str to ndarray, shape (n, 3)
        Landmarks over the frames checked (m).
    layout : Layout
    source : path or None
        The file, for messages.
    first_frame : int
        File frame number of ``points``' first row.
    tolerance : float
        Largest relative deviation from the median length.
    """
    lengths: dict[str, float] = {}
    for segment, (length, proximal, distal) in _lengths(points, layout).items():
        median = float(np.nanmedian(length))
        lengths[segment] = median
        if segment in layout.driven_lengths or not median > 0:
            continue
        deviation = np.abs(length - median) / median
        allowed = max(tolerance, SEGMENT_LENGTH_FLOOR_M / median)
        bad = np.flatnonzero(deviation > allowed)
        if bad.size:
            worst = int(bad[np.argmax(deviation[bad])])
            raise RecordingError(
                source, f"{segment} length ({proximal} to {distal})",
                (first_frame + int(bad[0]), first_frame + int(bad[-1])),
                f"is not constant: {length[worst]:.3f} m at frame {first_frame + worst} against a median "
                f"{median:.3f} m ({100 * deviation[worst]:.0f} % off, tolerance {100 * tolerance:g} % or "
                f"{1000 * SEGMENT_LENGTH_FLOOR_M:g} mm)",
                context=f"{bad.size} frame(s); swapped or mislabelled markers, or a marker jumping",
            )
    return lengths


def segment_length_changes(points: Mapping[str, np.ndarray], layout: Layout, medians: Mapping[str, float],
                           first_frame: int = 0, tolerance: float = SEGMENT_LENGTH_TOLERANCE
                           ) -> dict[str, dict[str, float | int]]:
    """Rigid segments whose length departs from ``medians`` (the scored phase's, m) beyond
    the tolerance of :func:`check_segment_lengths` in frames outside the phase: reported,
    never refused (the model does not use those frames but at the splines' margins).

    Returns
    -------
    dict
        Segment -> ``largest_change`` (fraction of the median), ``frame`` (file frame),
        ``length_m``, ``median_m``.
    """
    out: dict[str, dict[str, float | int]] = {}
    for segment, (length, _, _) in _lengths(points, layout).items():
        median = medians.get(segment)
        if segment in layout.driven_lengths or median is None or not median > 0 or not np.isfinite(length).any():
            continue
        deviation = np.abs(length - median) / median
        worst = int(np.nanargmax(deviation))
        if deviation[worst] > max(tolerance, SEGMENT_LENGTH_FLOOR_M / median):
            out[segment] = {"largest_change": float(deviation[worst]), "frame": first_frame + worst,
                            "length_m": float(length[worst]), "median_m": float(median)}
    return out


def check_frozen(points: Mapping[str, np.ndarray], names: Sequence[str], source: Path | None,
                 first_frame: int = 0, frames: int = FROZEN_FRAMES) -> None:
    """Refuse a landmark at exactly zero, or frozen for ``frames`` consecutive frames."""
    for name in names:
        values = _point(points, name)
        zero = np.all(values == 0.0, axis=1)
        if zero.any():
            runs = _runs(zero)
            a, b = runs[0]
            raise RecordingError(source, name, (first_frame + a, first_frame + b),
                                 "is exactly at (0, 0, 0)", context="the writer's mark of a missing marker; "
                                 "a gap must be NaN (or a negative residual in C3D)")
        same = np.all(np.diff(values, axis=0) == 0.0, axis=1)
        for a, b in _runs(same):
            if b - a + 2 >= frames:
                raise RecordingError(source, name, (first_frame + a, first_frame + b + 1),
                                     f"is frozen: the same coordinates in {b - a + 2} consecutive frames",
                                     context="a marker that stopped being tracked")


def check_vertical(points: Mapping[str, np.ndarray], layout: Layout, up: np.ndarray, axis_text: str,
                   source: Path | None, plates: Sequence[ForceSeries] = (), first_frame: int = 0) -> None:
    """Refuse a vertical axis that the body or a plate contradicts (module docstring)."""
    full = add_mid_points(points)
    root_top = layout.segments[layout.root][1]
    feet = [n for n in layout.front_foot_landmarks if n in full]
    if root_top in full and feet:
        top = _point(full, root_top)
        low = np.mean([_point(full, n) for n in feet], axis=0)
        rise = (top - low) @ up
        distance = np.linalg.norm(top - low, axis=1)
        mean_rise, mean_distance = float(np.mean(rise)), float(np.mean(distance))
        if mean_rise < UPRIGHT_FRACTION * mean_distance:
            worst = int(np.argmin(rise))
            raise RecordingError(
                source, f"vertical axis {axis_text}", (first_frame, first_frame + rise.size - 1),
                f"is against the body: {root_top} is on average {mean_rise:+.2f} m above the feet along it, "
                f"of {mean_distance:.2f} m between them (least {rise[worst]:+.2f} m at frame {first_frame + worst})",
                context="an axis pointing down or two axes swapped; declare the vertical axis",
            )
    for plate in plates:
        if not np.isfinite(plate.vertical_N).any():
            continue  # a partial file without the vertical component: nothing to check it by
        loaded = np.linalg.norm(np.nan_to_num(plate.force_N), axis=1)
        if loaded.size == 0 or loaded.max() <= 100.0:
            continue
        heavy = loaded > 0.5 * loaded.max()
        largest = int(np.argmax(np.abs(np.nan_to_num(plate.force_N[heavy])).mean(axis=0)))
        if largest != int(np.argmax(np.abs(up))):
            first = int(np.flatnonzero(heavy)[0])
            raise RecordingError(
                plate.source, f"{plate.name} force", plate.first_index + first,
                f"is largest along {'xyz'[largest]} under load, not along the vertical axis {axis_text}",
                context="the plate and the declared vertical axis disagree",
            )


def leg_segments(layout: Layout) -> tuple[str, ...]:
    """The model's front leg between its root and its foot, whatever the segments are named:
    from the first segment carrying a contact point up the joints' parents to the root,
    without the foot's own segments and the root (the bowler's and the pitcher's
    ``left_thigh``, ``left_shank``). Empty when the model has no contact point or the
    joints do not lead from it to the root."""
    if not layout.contact_segments:
        return ()
    parent_of = {child: parent for parent, child in layout.joints.values()}
    chain, segment = [], layout.contact_segments[0]
    while segment != layout.root:
        if segment not in parent_of or segment in chain:
            return ()
        chain.append(segment)
        segment = parent_of[segment]
    return tuple(reversed([s for s in chain if s not in layout.contact_segments]))


def stature_estimate(lengths: Mapping[str, float], layout: Layout) -> tuple[float | None, str]:
    """Stature (m) from median segment lengths, and how it was made (or why it could not be).

    The front leg's segments (:func:`leg_segments`: thigh and shank) plus the root (hip to
    head top), plus an ankle height of 3.9 % of stature; the longer of the front leg and
    its mirror image (``left`` and ``right`` exchanged) where both are recorded. None, and
    the reason, for a model whose leg cannot be followed or whose lengths are not recorded.
    """
    from anglesim.model.handedness import swap_sides

    leg = leg_segments(layout)
    if not leg:
        return None, (f"not made: the model's joints lead from no contact segment to its root {layout.root!r}, "
                      "so its leg is unknown")
    missing = [s for s in (*leg, layout.root) if s not in lengths]
    if missing:
        return None, f"not made: no recorded length of {', '.join(missing)}"
    legs = [leg] + ([tuple(swap_sides(s) for s in leg)] if all(swap_sides(s) in lengths for s in leg) else [])
    longest = max(legs, key=lambda names: sum(lengths[s] for s in names))
    total = sum(lengths[s] for s in longest) + lengths[layout.root]
    return total / (1.0 - _ANKLE_FRACTION), f"{' + '.join(longest)} + {layout.root}, plus an ankle height of " \
                                            f"{100 * _ANKLE_FRACTION:g} % of stature"


def check_stature(lengths: Mapping[str, float], layout: Layout, source: Path | None,
                  units_note: str = "") -> tuple[float | None, str]:
    """Refuse a body shorter than 1 m or taller than 2.5 m; return the estimate (m) and how
    it was made, or None and why the check could not be made (:func:`stature_estimate`)."""
    stature, how = stature_estimate(lengths, layout)
    if stature is not None and not STATURE_RANGE_M[0] <= stature <= STATURE_RANGE_M[1]:
        raise RecordingError(
            source, "length units", None,
            f"make the body {stature:.3g} m tall ({how}), outside {STATURE_RANGE_M[0]:g}-{STATURE_RANGE_M[1]:g} m",
            context=f"{units_note or 'units as read'}; are the units mm, cm or m?",
        )
    return stature, how


def check_front_foot(points: Mapping[str, np.ndarray], frame: int, cop: np.ndarray, up: np.ndarray,
                     layout: Layout, front_foot: str, source: Path | None, file_frame: int) -> dict[str, object]:
    """Refuse a contact whose centre of pressure is nearer the other foot than the front foot.

    The front foot is the mean of the landmarks of the model's contact segments
    (:attr:`Layout.front_foot_landmarks`: ankle, MTP and toe for the bowler), the other foot
    that of their mirror images (``left`` and ``right`` exchanged). Returns the horizontal
    distances (m) of the centre of pressure from each.
    """
    from anglesim.model.handedness import swap_sides

    other = "right" if front_foot == "left" else "left"
    distances: dict[str, float] = {}
    for side, names in ((front_foot, layout.front_foot_landmarks),
                        (other, tuple(swap_sides(n) for n in layout.front_foot_landmarks))):
        present = [n for n in names if n in points]
        if not present or set(present) == set(layout.front_foot_landmarks) and side == other:
            continue
        foot = np.mean([_point(points, n)[frame] for n in present], axis=0)
        offset = foot - cop
        distances[side] = float(np.linalg.norm(offset - np.dot(offset, up) * up))
    check: dict[str, object] = {"cop_to_foot_m": distances, "front_foot": front_foot}
    if front_foot in distances and other in distances and np.isfinite(distances[front_foot]) \
            and distances[other] < distances[front_foot]:
        raise RecordingError(
            source, f"{front_foot} foot", file_frame,
            f"is {distances[front_foot]:.2f} m from the centre of pressure at front-foot contact, the {other} foot "
            f"{distances[other]:.2f} m: the sides cross the plate foot",
            context=f"left and right labels swapped, or the front foot is the {other} (declare it)",
        )
    return check
