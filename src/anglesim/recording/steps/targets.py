"""Step 7, targets: what a simulation is scored against and starts from, and the trial.

The ground reaction in the plane at the phase's frames, the ball's release velocity (and
the instant it stands for), the initial conditions at contact, the projected landmarks
and the points the recording measures; writes ``ground``, ``ball_release_velocity_from``,
``mass_centre_against_plate``, ``landmarks_m``, ``score_components_omitted``, ``options``.
"""

from __future__ import annotations

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.trial import InitialConditions, RecordedTrial

from ..events import ball_release_velocity
from ..landmarks import contact_landmark, measured_points
from ..newton import impulse_report
from ..plane import Layout, MovementPlane, add_mid_points
from ..plates import F1_HORIZONTAL, check_force_gaps
from ..plausibility import check_against_marker, check_hand_against_speed, check_peak_vertical, check_release_speed
from ..read import RecordingOptions
from ..series import Recording
from ..splines import SplineDrive
from . import Phase, Preparation
from .ground import ground_report
from .splines import com_velocity_of

__all__ = ["in_plane", "targets"]


def in_plane(vectors: np.ndarray, plane: MovementPlane) -> np.ndarray:
    """Components (forward, up) of lab-frame vectors (..., 3); NaN passes through, but a
    lab component the plane's axis does not use (a horizontal force not recorded, for the
    vertical) does not make it NaN."""
    vectors = np.asarray(vectors, dtype=float)

    def along(axis: np.ndarray) -> np.ndarray:
        out = vectors @ axis
        if np.isnan(out).any():  # NaN in a component the axis does not use leaves it defined
            used = [i for i in range(3) if axis[i] != 0.0]
            out = np.where(np.isnan(out), sum(vectors[..., i] * axis[i] for i in used), out)
        return out

    return np.stack([along(plane.forward), along(plane.up)], axis=-1)


def _ball_release_velocity(recording: Recording, model: ModelDescription, layout: Layout, plane: MovementPlane,
                           phase: Phase, options: RecordingOptions, ball_name: str | None,
                           frames: int) -> tuple[np.ndarray, str]:
    """The ball's release velocity in the plane, m/s, and where it came from: given, from
    the ball marker over ``frames`` frames, or a given speed along the hand's path."""
    points, times = recording.points, recording.points.time_s
    t_release = float(times[phase.release])
    source, rate = recording.source, points.rate_hz
    marker = None
    if ball_name is not None:
        lab = ball_release_velocity(points[ball_name], times, t_release, frames, source=source, series=ball_name)
        marker = in_plane(lab, plane)
    if options.ball_release_velocity is not None:  # given: it wins, unless the marker contradicts it
        given = np.asarray(options.ball_release_velocity, dtype=float)
        if marker is not None:
            check_against_marker(given, marker, source, "ball_release_velocity", ball_name)
        check_release_speed(given, source, "ball_release_velocity", True, rate)
        return given, "given" if marker is None else f"given (the {ball_name} marker agrees)"
    if marker is not None:
        if options.ball_speed is not None:
            given = float(options.ball_speed) * marker / np.linalg.norm(marker)
            check_against_marker(given, marker, source, "ball_speed", ball_name)
            check_release_speed(given, source, "ball_speed", True, rate)
            return given, f"the given speed along the {ball_name} marker's direction over {frames} frames"
        check_release_speed(marker, source, ball_name, False, rate)
        return marker, f"the {ball_name} marker over {frames} frames"
    if options.ball_speed is not None and model.implement is not None:
        # The ball leaves along the hand's path: the direction of the hand end's velocity
        # at the release frame (central difference), the size given.
        hand_end = layout.segments[model.implement.segment][1]
        k = phase.release
        lab = (np.asarray(points[hand_end][k + 1]) - np.asarray(points[hand_end][k - 1])) / (times[k + 1] - times[k - 1])
        along = in_plane(lab, plane)
        given = float(options.ball_speed) * along / np.linalg.norm(along)
        check_release_speed(given, source, "ball_speed", True, rate)
        check_hand_against_speed(float(np.linalg.norm(lab)), float(options.ball_speed), source, hand_end, k,
                                 float(times[k]), rate)
        return given, f"the given speed along {hand_end}'s velocity at the release frame"
    return np.full(2, np.nan), "none (no ball marker and no velocity given)"


def _forces(ctx: Preparation, times: np.ndarray) -> np.ndarray:
    """The plates' total in the plane at ``times`` (N; NaN without a plate), checked."""
    total, model = ctx.total, ctx.model
    if total is None:
        return np.full((times.size, 2), np.nan)
    check_force_gaps(total, float(times[0]), float(times[-1]))
    grf = in_plane(total.resample(times).force_N, ctx.plane)
    check_peak_vertical(grf[:, 1], model.athlete_mass_kg * model.gravity_m_per_s2, total.source,
                        f"{total.name} vertical force")
    return grf


def _projected_points(ctx: Preparation) -> dict[str, np.ndarray]:
    """The landmarks in the plane over the phase, with the ball and the contact points'
    own landmarks where recorded."""
    points, phase, plane = ctx.recording.points, ctx.phase, ctx.plane
    out = {name: values[ctx.in_phase] for name, values in ctx.projected.items()}
    extra = [ctx.ball] if ctx.ball else []
    extra += [contact_landmark(c.segment, c.point) for c in ctx.model.contact_points]
    for name in extra:
        if name in points and name not in out:
            out[name] = in_plane(np.asarray(points[name][phase.contact:phase.end + 1]) - plane.origin, plane)
    return out


def _initial(ctx: Preparation, t_start: float) -> InitialConditions:
    extra = ctx.extra
    return InitialConditions(
        com_position_m=(float(extra["com_x"].value(t_start)), float(extra["com_y"].value(t_start))),
        com_velocity_m_per_s=tuple(float(v) for v in com_velocity_of(extra, t_start)),
        trunk_orientation_rad=float(extra["trunk_orientation"].value(t_start)),
        trunk_angular_velocity_rad_per_s=float(extra["trunk_orientation"].velocity(t_start)),
        contact_point_heights_m=dict(ctx.at_contact) or None,
    )


def _omitted(grf: np.ndarray, ball_velocity: np.ndarray) -> list[str]:
    """The score components the recording cannot give."""
    vertical, horizontal = bool(np.isfinite(grf[:, 1]).all()), bool(np.isfinite(grf[:, 0]).all())
    return [c for c, ok in (("F1", vertical), (F1_HORIZONTAL, horizontal or not vertical),
                            ("F4", bool(np.all(np.isfinite(ball_velocity))))) if not ok]


def targets(ctx: Preparation) -> RecordedTrial:
    """The recorded targets and the trial."""
    points, phase, model, source = ctx.recording.points, ctx.phase, ctx.model, ctx.source
    times, after = ctx.window_times[ctx.in_phase], ctx.settings.phase_after_release_frames
    t_start, t_release, t_end = (float(points.time_s[k]) for k in (phase.contact, phase.release, phase.end))
    grf = _forces(ctx, times)
    ball, ball_from = _ball_release_velocity(ctx.recording, model, ctx.layout, ctx.plane, phase, ctx.options,
                                             ctx.ball, after)
    # A mean over the frames after release is, for a ball in free flight, its velocity at
    # their middle; a given velocity is the release's own (anglesim.score compares there).
    t_ball = t_release if ctx.options.ball_release_velocity is not None or not ctx.ball else \
        0.5 * (t_release + float(points.time_s[phase.release + after]))
    projected = _projected_points(ctx)
    demand = 1.0 + float(ctx.extra["com_y"].acceleration(t_start)) / model.gravity_m_per_s2
    ctx.metadata.update(
        ground=ground_report(ctx.recording, model, phase, ctx.ground_m, ctx.ground_from, ctx.at_contact, grf, demand),
        ball_release_velocity_from=ball_from, score_components_omitted=_omitted(grf, ball),
        mass_centre_against_plate=impulse_report(times, com_velocity_of(ctx.extra, times), grf, model.athlete_mass_kg,
                                                 model.gravity_m_per_s2, t_release),
        landmarks_m=measured_points(model, ctx.layout.segments, add_mid_points(projected),
                                    phase.release - phase.contact, ctx.ball),
        options=ctx.options.as_dict())
    return RecordedTrial(
        name=source.stem if source is not None else "recording", source=str(source) if source is not None else "",
        drive=SplineDrive(ctx.fits), t_start=t_start, t_end=t_end, frame_interval_s=1.0 / points.rate_hz,
        initial=_initial(ctx, t_start), times_s=times, grf_N=grf, trunk_orientation_rad=ctx.trunk[ctx.in_phase],
        com_position_m=ctx.com[ctx.in_phase], com_velocity_m_per_s=com_velocity_of(ctx.extra, times),
        ball_release_time_s=t_release, ball_release_velocity_m_per_s=ball,
        com_velocity_at_release_m_per_s=com_velocity_of(ctx.extra, t_release), athlete_mass_kg=model.athlete_mass_kg,
        projected_points=projected,
        events={"front_foot_contact": t_start, "ball_release": t_release, "ball_release_velocity": t_ball},
        spline_report=ctx.spline_report, metadata=ctx.metadata)
