"""Step 4, plane: the spline window around the phase and the vertical plane of the movement.

Writes ``spline_window_frames``, ``plane``, ``mid_hip_plane_angle_deg``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from anglesim.model.description import ModelDescription

from ..errors import RecordingError
from ..inertia import model_mass_centre
from ..plane import Layout, MovementPlane, movement_plane
from ..plausibility import check_plane_direction
from ..read import RecordingOptions
from ..series import Recording
from . import Phase, Preparation

__all__ = ["MASS_CENTRE", "plane", "window"]

#: The landmark of a lab's own whole-body mass centre (a mapping's ``mass_centre``): where
#: given, the plane follows it.
MASS_CENTRE = "mass_centre"


def _complete(points: Mapping[str, np.ndarray], names: list[str]) -> np.ndarray:
    return np.all([np.all(np.isfinite(points[n]), axis=1) for n in names], axis=0)


def _spline_window(complete: np.ndarray, first: int, last: int, margin: int) -> tuple[int, int]:
    """The phase ``first..last`` widened by up to ``margin`` complete frames on each side."""
    lo = first
    while lo > max(0, first - margin) and complete[lo - 1]:
        lo -= 1
    hi = last
    while hi < min(complete.size - 1, last + margin) and complete[hi + 1]:
        hi += 1
    return lo, hi


def _horizontal_direction(direction: tuple[float, ...], up: np.ndarray) -> np.ndarray:
    if len(direction) == 3:
        return np.asarray(direction, dtype=float)
    axes = [i for i in range(3) if abs(up[i]) < 0.5]
    vector = np.zeros(3)
    vector[axes[0]], vector[axes[1]] = direction
    return vector


def _plane(recording: Recording, model: ModelDescription, layout: Layout, window: Mapping[str, np.ndarray],
           in_phase: slice, phase: Phase, options: RecordingOptions,
           up: np.ndarray) -> tuple[MovementPlane, MovementPlane | None]:
    """Plane: the vertical plane of the mass centre's path over the phase (or of a given
    direction), and the mid-hip's, for comparison."""
    in_window = {n: v[in_phase] for n, v in window.items()}
    points = recording.points
    if MASS_CENTRE in points:  # the lab's own whole-body mass centre: its path is the movement's
        com_3d = np.asarray(points[MASS_CENTRE][phase.contact:phase.end + 1])
        path_name = f"lab's mass centre ({MASS_CENTRE})"
        if not np.all(np.isfinite(com_3d)):
            bad = np.flatnonzero(~np.all(np.isfinite(com_3d), axis=1))
            raise RecordingError(recording.source, MASS_CENTRE, (points.first_index + phase.contact + int(bad[0]),
                                                                 points.first_index + phase.contact + int(bad[-1])),
                                 "has a gap inside the phase", rate_hz=points.rate_hz,
                                 context="the plane follows the lab's mass centre")
    else:
        com_3d, path_name = model_mass_centre(model, layout, in_window), "whole-body mass centre"
    direction = None if options.plane_direction is None else _horizontal_direction(options.plane_direction, up)
    if direction is not None:
        check_plane_direction(direction, com_3d[-1] - com_3d[0], up, recording.source, options.plane_direction,
                              path_name)
    try:
        plane = movement_plane(in_window, vertical_axis=up, direction=direction, path=com_3d, path_name=path_name)
    except ValueError as error:  # the mass centre hardly moves: no direction of movement
        raise RecordingError(recording.source, "whole-body mass centre", (phase.contact, phase.end), str(error),
                             rate_hz=recording.points.rate_hz) from None
    mid_hip = (movement_plane(in_window, vertical_axis=up, min_displacement_m=0.0)
               if "left_hip" in window and "right_hip" in window else None)
    return plane, mid_hip


def window(ctx: Preparation) -> None:
    """The frames the splines are fitted to: the phase widened by the spline margin on each
    side where every landmark is recorded."""
    points = ctx.recording.points
    complete = _complete(points.points, ctx.names)
    ctx.lo, ctx.hi = _spline_window(complete, ctx.phase.contact, ctx.phase.end, ctx.settings.spline_margin_frames)
    ctx.window = {name: np.asarray(points[name][ctx.lo:ctx.hi + 1]) for name in ctx.names}
    ctx.metadata["spline_window_frames"] = (ctx.lo, ctx.hi)


def plane(ctx: Preparation) -> None:
    """The plane of the mass centre's path over the phase (or of a declared direction), and
    the mid-hip path's angle from it."""
    ctx.plane, mid_hip = _plane(ctx.recording, ctx.model, ctx.layout, ctx.window, ctx.in_phase, ctx.phase,
                                ctx.options, ctx.up)
    ctx.metadata["mid_hip_plane_angle_deg"] = None if mid_hip is None else float(np.degrees(np.arccos(np.clip(
        abs(float(mid_hip.forward @ ctx.plane.forward)), -1.0, 1.0))))
