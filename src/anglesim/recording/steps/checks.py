"""Step 3, checks: axes, units and sides around contact; markers and segment lengths over
what the model uses (:mod:`anglesim.recording.checks` holds the checks themselves).

Writes ``front_foot_check``, ``stature_estimate_m``, ``stature_check``,
``segment_lengths_m``, ``segment_lengths_outside_phase``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..checks import (check_front_foot, check_frozen, check_segment_lengths, check_stature, check_vertical,
                      median_lengths, segment_length_changes)
from ..plane import Layout
from ..plates import landing_plate
from ..series import ForceSeries, Recording
from . import Phase, Preparation

__all__ = ["axes_and_units", "markers"]


def _check_axes_and_units(recording: Recording, layout: Layout, names: list[str], contact: int, margin: int,
                          up: np.ndarray, foot: str, total: ForceSeries | None,
                          tolerance: Mapping[str, float]) -> tuple[dict[str, Any], float | None]:
    """Checks of axes and units (:mod:`anglesim.recording.checks`), before the release rule:
    the front foot on the plate, the vertical axis, segment lengths and stature around the
    contact. Returns the front-foot check and the stature estimate (m, or None) with how it
    was made or why not (:func:`anglesim.recording.checks.check_stature`)."""
    points, source = recording.points, recording.source
    if total is not None:  # the plate the front foot lands on, not a rear-foot plate's
        cop = landing_plate(recording, contact).resample([float(points.time_s[contact])]).cop_m[0]
        front_foot_check = check_front_foot(points.points, contact, cop, up, layout, foot, source,
                                            points.first_index + contact)
    else:
        front_foot_check = {"front_foot": foot, "status": "no plate"}
    start, stop = max(0, contact - margin), min(points.n_frames, contact + margin + 1)
    around = {name: np.asarray(points[name][start:stop]) for name in names}
    check_vertical(around, layout, up, "xyz"[recording.vertical_axis], source, recording.plates,
                   points.first_index + start)
    # Swapped labels lengthen segments at once: judged before the stature (which they would
    # fail as wrong units) over the phase's first frames, from contact (the release unknown yet).
    first = {name: values[contact - start:] for name, values in around.items()}
    check_segment_lengths(first, layout, source, points.first_index + contact, **tolerance)
    return front_foot_check, check_stature(median_lengths(around, layout), layout, source, points.units_note)


def _check_markers(recording: Recording, layout: Layout, window: Mapping[str, np.ndarray], ball_name: str | None,
                   lo: int, phase: Phase, tolerance: Mapping[str, float]
                   ) -> tuple[dict[str, float], dict[str, dict[str, float | int]]]:
    """Checks of markers and segments over what the model uses: no frozen marker over the
    simulated phase, segment lengths steady over the scored phase (contact to release).
    Returns the segment lengths (m, the scored phase's medians) and the segments whose
    length departs from them beyond the tolerance in the window's other frames (reported,
    never refused: :func:`anglesim.recording.checks.segment_length_changes`)."""
    points, source = recording.points, recording.source
    simulated = slice(phase.contact - lo, phase.end - lo + 1)
    checked = {n: v[simulated] for n, v in window.items()}
    if ball_name:
        checked[ball_name] = np.asarray(points[ball_name][phase.contact:phase.end + 1])
    check_frozen(checked, list(checked), source, points.first_index + phase.contact)
    scored = {n: v[phase.contact - lo:phase.release - lo + 1] for n, v in window.items()}
    lengths = check_segment_lengths(scored, layout, source, points.first_index + phase.contact, **tolerance)
    outside = {n: np.concatenate([v[:phase.contact - lo], np.full((1, v.shape[1]), np.nan),
                                  v[phase.release - lo + 1:]]) for n, v in window.items()}
    changes = segment_length_changes(outside, layout, lengths, 0, **tolerance)
    for change in changes.values():  # the frame in the file: before the phase, or after its release
        k = int(change["frame"])
        change["frame"] = points.first_index + (lo + k if k < phase.contact - lo else phase.release + k - (phase.contact - lo))
    return lengths, changes


def axes_and_units(ctx: Preparation) -> None:
    """Before the release rule (which wrong units or swapped sides would fail first)."""
    front_foot_check, stature = _check_axes_and_units(ctx.recording, ctx.layout, ctx.names, ctx.contact,
                                                      ctx.settings.spline_margin_frames, ctx.up, ctx.foot, ctx.total,
                                                      ctx.tolerance)
    ctx.metadata.update(front_foot_check=front_foot_check, stature_estimate_m=stature[0], stature_check=stature[1])


def markers(ctx: Preparation) -> None:
    """Over the spline window the plane step chose: frozen markers, segment lengths."""
    lengths, changes = _check_markers(ctx.recording, ctx.layout, ctx.window, ctx.ball, ctx.lo, ctx.phase,
                                      ctx.tolerance)
    ctx.metadata.update(segment_lengths_m=lengths, segment_lengths_outside_phase=changes)
