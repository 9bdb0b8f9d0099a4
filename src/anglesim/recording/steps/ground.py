"""Step 5, ground: the model's ground (Y = 0) on the lab's vertical, the projection, the
contact points at contact, and what the first sample demands.

Writes ``plane`` (at the ground) and ``rear_foot``; the ``ground`` report
(:func:`ground_report`) is written by the targets, which know the first sample's force.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.trial import START_FORCE_TOLERANCE_BW, contact_point_heights

from ..errors import RecordingError
from ..events import CONTACT_THRESHOLD_N
from ..plane import Layout, MovementPlane, add_mid_points, project
from ..plausibility import check_ground_height
from ..plates import rear_foot_load
from ..read import RecordingOptions
from ..series import ForceSeries, Recording
from . import Phase, Preparation

__all__ = ["GROUND_PENETRATION_TOLERANCE_M", "GroundWarning", "NATURAL_LENGTHS_FROM", "ground", "ground_report",
           "landmarks_start_force_N", "natural_lengths"]

#: A model contact point this far below the ground at the first sample (m) starts
#: compressed by its natural length and more, whatever the parameters: a landmark (on
#: the shoe, above the sole) cannot be below the ground, so the ground or the markers are
#: off. Beyond marker noise and a shoe's compression: reported as a :class:`GroundWarning`
#: and in the metadata's ``ground``.
GROUND_PENETRATION_TOLERANCE_M = 0.02

#: Where the ground without a plate takes the springs' natural lengths from.
NATURAL_LENGTHS_FROM = "the paper's Table 2 (TM)"


class GroundWarning(UserWarning):
    """Contact points below the ground at the first sample: the simulation starts them
    compressed, beyond what the recorded force explains."""


def natural_lengths(model: ModelDescription) -> dict[str, float]:
    """The vertical springs' natural lengths (m) by contact point: the paper's Table 2 (TM)
    for the points it names, zero (the point at the ground) for any other.

    Without a plate the ground is laid where the lowest spring just touches at contact
    (:func:`_ground`): a joint centre or a landmark on the shoe stands its natural length
    above the ground with the foot flat (docs/model.md), so a ground at the lowest
    landmark would start every spring compressed by its natural length (3-6 cm, 5-8 BW)."""
    from anglesim.model.parameters import paper_parameters

    table = paper_parameters("TM")
    return {c.name: float(table.get(f"{c.name}.natural_length", 0.0)) for c in model.contact_points}


def _ground(recording: Recording, model: ModelDescription, layout: Layout, window: Mapping[str, np.ndarray],
            plane: MovementPlane, phase: Phase, lo: int, options: RecordingOptions,
            total: ForceSeries | None) -> tuple[float, str]:
    """The ground's height on the lab's vertical axis, m, and where it came from: given, the
    plates' surface, or the lowest model contact point at contact."""
    at_contact = _contact_points_height(model, layout, project(window, plane), phase.contact - lo)
    if options.ground_height is not None:
        if at_contact:
            name = min(at_contact, key=at_contact.get)
            check_ground_height(float(options.ground_height), at_contact[name] + plane.ground_height_m, name,
                                recording.source)
        return float(options.ground_height), "given"
    if total is not None:
        times = recording.points.time_s
        phase_force = total.window(float(times[phase.contact]), float(times[phase.end]))
        surface = phase_force.cop_m[:, recording.vertical_axis]
        loaded = np.isfinite(surface) & (phase_force.vertical_N > CONTACT_THRESHOLD_N)
        if loaded.any():
            return float(np.median(surface[loaded])), "the plates' surface (centre of pressure)"
        if np.isfinite(surface).any() or not at_contact:
            raise RecordingError(total.source, f"{total.name} centre of pressure", None,
                                 "is never defined in the phase, so the plate's surface is unknown",
                                 context="give the ground height")
        # a force file without the centre of pressure: the ground as without a plate
    if at_contact:
        natural = natural_lengths(model)
        clearance = {name: h - natural.get(name, 0.0) for name, h in at_contact.items()}
        lengths = ", ".join(f"{name} {1e3 * natural.get(name, 0.0):.0f} mm" for name in at_contact)
        return (min(clearance.values()) + plane.ground_height_m,
                f"the front foot at its natural lengths at contact (the lowest spring just touching; {lengths}, "
                f"{NATURAL_LENGTHS_FROM})")
    return 0.0, "the lab's zero (the model has no contact point)"


def _contact_points_height(model: ModelDescription, layout: Layout, projected: Mapping[str, np.ndarray],
                           frame: int) -> dict[str, float]:
    """Height (m, plane Y) of each model contact point at a frame, from the projected
    landmarks (:func:`anglesim.model.trial.contact_point_heights`)."""
    return contact_point_heights(model, layout.segments, add_mid_points(projected), frame) or {}


def landmarks_start_force_N(model: ModelDescription, heights: Mapping[str, float]) -> float:
    """The vertical force the recorded contact points demand at the first sample (N): each
    spring (paper's Table 2, TM: its stiffness and natural length) compressed by as much
    as its point stands below its natural length over the ground, at rest (Eq. 1 without
    its damping, which needs the compression's rate). Zero with the foot at its natural
    lengths; what a simulation started on the landmarks then carries, the rest of the
    recorded body's weight being on the other foot or in the air."""
    from anglesim.model.parameters import paper_parameters

    table = paper_parameters("TM")
    natural = natural_lengths(model)
    return float(sum(table.get(f"{name}.vertical_stiffness", 0.0) * max(0.0, natural.get(name, 0.0) - h)
                     for name, h in heights.items()))


def ground_report(recording: Recording, model: ModelDescription, phase: Phase, ground: float, ground_from: str,
                   at_contact: Mapping[str, float], grf: np.ndarray, demand_bw: float) -> dict[str, Any]:
    """The ground as found, the vertical force the landmarks' mass centre demands at the
    first sample (``demand_bw``: m (g + a_y) in body weights, from the mass centre's
    spline), and a :class:`GroundWarning` when the model starts compressed beyond what
    the recorded force explains."""
    lowest_now = min(at_contact.values()) if at_contact else None
    weight = model.athlete_mass_kg * model.gravity_m_per_s2
    report: dict[str, Any] = {
        "height_m": ground, "from": ground_from, "contact_points_height_at_contact_m": dict(at_contact),
        "first_sample_penetration_m": None if lowest_now is None else max(0.0, -lowest_now),
        "landmarks_start_force_bw": landmarks_start_force_N(model, at_contact) / weight,
        "mass_centre_start_force_bw": demand_bw}
    if lowest_now is not None and -lowest_now > GROUND_PENETRATION_TOLERANCE_M:
        below = sorted((h, name) for name, h in at_contact.items() if h < 0.0)
        deep = ", ".join(f"{name} {-1e3 * h:.1f} mm" for h, name in below)
        axis_text = "xyz"[recording.vertical_axis]
        recorded = (f"{float(grf[0, 1]) / weight:.2f} BW recorded" if np.isfinite(grf[0, 1])
                    else "no force recorded")
        # The simulation's note says "starts compressed (<point> <mm>, ...): <x> BW at the
        # first sample against <y> BW recorded" when it is START_FORCE_TOLERANCE_BW over;
        # this says the same of the recording, before any parameter: by how much the points
        # start below the ground, against the force recorded there.
        text = (f"starts compressed ({deep} below the ground: {ground_from}, {ground:.3f} m on {axis_text}) at the "
                f"first sample, against {recorded}: these contact points start compressed by more than their "
                f"natural lengths, whatever the parameters, and a simulation says so (its note 'starts compressed') when its first-sample "
                f"force exceeds the recorded by more than {START_FORCE_TOLERANCE_BW:g} BW")
        report["warning"] = text
        source = recording.source
        where = source.name if source is not None else "<no file>"
        warnings.warn(f"{where}: series 'ground' at frame {recording.points.first_index + phase.contact}: {text}; "
                      "give the ground height", GroundWarning, stacklevel=5)
    return report


def ground(ctx: Preparation) -> None:
    """Lay the ground, move the plane to it, project the landmarks, the contact points'
    heights at contact; the rear foot's load on a second plate."""
    height, ground_from = _ground(ctx.recording, ctx.model, ctx.layout, ctx.window, ctx.plane, ctx.phase, ctx.lo,
                                  ctx.options, ctx.total)
    ctx.plane = ctx.plane.at_ground(height)
    ctx.projected = project(ctx.window, ctx.plane)
    ctx.at_contact = _contact_points_height(ctx.model, ctx.layout, ctx.projected, ctx.phase.contact - ctx.lo)
    ctx.ground_m, ctx.ground_from = height, ground_from
    ctx.metadata.update(plane=ctx.plane.report(),
                        rear_foot=rear_foot_load(ctx.recording, ctx.model, ctx.phase.contact, ctx.foot))
