"""Step 6, splines: the drive channels, the trunk orientation and the model's mass centre
from the projected landmarks, each a quintic smoothing spline; the clock checked by them.

Writes the trial's ``spline_report`` (each series' error estimate and residual).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from anglesim.model.description import ModelDescription

from ..inertia import model_mass_centre
from ..plane import Layout, drive_channels, trunk_orientation
from ..plausibility import check_clock
from ..splines import QuinticSeries, fit_many, fit_quintic
from . import Preparation

__all__ = ["com_velocity_of", "splines"]


def _splines(window_times: np.ndarray, projected: Mapping[str, np.ndarray], model: ModelDescription,
             layout: Layout, error_scale: float = 1.0
             ) -> tuple[dict[str, QuinticSeries], np.ndarray, np.ndarray, dict[str, QuinticSeries]]:
    """Angles and splines: the drive channels, the trunk orientation and the model's mass
    centre from the projected landmarks, each fitted by a quintic smoothing spline (of its
    own error estimate times ``error_scale``).

    Returns the drive's fits, the trunk orientation (rad) and mass centre (m) per frame,
    and the fits of those (``trunk_orientation``, ``com_x``, ``com_y``).
    """
    channels = drive_channels(projected, layout)
    fits = fit_many(window_times, channels)
    if error_scale != 1.0:
        fits = fit_many(window_times, channels, {k: error_scale * f.error for k, f in fits.items()})
    trunk = trunk_orientation(projected, layout)
    com = model_mass_centre(model, layout, projected)
    extra = {
        "trunk_orientation": _fit_scaled(window_times, trunk, "trunk_orientation", error_scale, angle=True),
        "com_x": _fit_scaled(window_times, com[:, 0], "com_x", error_scale),
        "com_y": _fit_scaled(window_times, com[:, 1], "com_y", error_scale),
    }
    return fits, trunk, com, extra


def _fit_scaled(times: np.ndarray, values: np.ndarray, name: str, scale: float, angle: bool = False) -> QuinticSeries:
    """A quintic smoothing spline of its own error estimate times ``scale``."""
    fit = fit_quintic(times, values, name=name, angle=angle)
    return fit if scale == 1.0 else fit_quintic(times, values, scale * fit.error, name=name, angle=angle)


def _report(series: Mapping[str, QuinticSeries]) -> dict[str, dict[str, float]]:
    return {name: {"error": s.error, "residual_rms": s.residual_rms, "n_samples": s.n_samples}
            for name, s in series.items()}


def com_velocity_of(extra: Mapping[str, QuinticSeries], t: np.ndarray | float) -> np.ndarray:
    """The mass centre's velocity (m/s, plane) from its splines ``com_x``, ``com_y``."""
    return np.stack([extra["com_x"].velocity(t), extra["com_y"].velocity(t)], axis=-1)


def splines(ctx: Preparation) -> None:
    """Fit the window's splines; refuse a clock the motion contradicts over the phase."""
    points = ctx.recording.points
    ctx.window_times = np.asarray(points.time_s[ctx.lo:ctx.hi + 1])
    ctx.fits, ctx.trunk, ctx.com, ctx.extra = _splines(ctx.window_times, ctx.projected, ctx.model, ctx.layout,
                                                       ctx.settings.spline_error_scale)
    ctx.spline_report = {**_report(ctx.fits), **_report(ctx.extra)}
    times = ctx.window_times[ctx.in_phase]
    check_clock(com_velocity_of(ctx.extra, times), {c: ctx.fits[c].velocity(times) for c in ctx.fits
                                                    if c.startswith(("angle:", "orientation:"))},
                times, ctx.source, points.rate_hz, points.first_index + ctx.phase.contact)
