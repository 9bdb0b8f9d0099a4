"""Options and recordings a human body cannot have made: refused, naming the value.

A user's option is never silently ignored or taken when implausible, and a file whose
clock or units are off is caught by the physics it then implies. Each refusal is a
:class:`~anglesim.recording.errors.RecordingError` (exit 2) naming the file, the option or
series and the value:

=================================  =========================================================
what                               refused when
=================================  =========================================================
ball release speed                 outside 5-75 m/s (``RELEASE_SPEED_RANGE_M_PER_S``; a
                                   tennis serve reaches ~65 m/s, a fast bowler ~45), given
                                   or from the ball marker (a clock 10 times fast gives 400)
given ball speed or velocity with  it wins over the marker, but is refused when the
a ball marker                      marker's speed differs by more than 25 % or its direction
                                   by more than 15 degrees (``BALL_CONFLICT_*``)
plane direction                    against the mass centre's travel over the phase (a
                                   negative component along it)
ground height                      more than 2 cm (``GROUND_ABOVE_FOOT_M``) above the
                                   lowest contact point at contact: the foot would start
                                   inside the ground
the clock (mass centre)            the mass centre faster than 13 m/s in the phase
                                   (``MASS_CENTRE_SPEED_MAX_M_PER_S``; a sprinter's peak is
                                   12.4 m/s, the bundled bowler's 4.9-5.1)
the clock (segments)               a drive channel's angle faster than 250 rad/s
                                   (``ANGULAR_VELOCITY_MAX_RAD_PER_S``; the bundled bowler's
                                   fastest 64-89 rad/s, a pitcher's shoulder ~160)
the clock (the hand)               a given ball speed without a ball marker, where the
                                   hand's end at the release frame moves at under 0.15 or
                                   over 1.5 times it (``HAND_TO_BALL_SPEED_RANGE``; the
                                   bundled bowler's 0.99-1.02, a tennis serve's hand 0.23
                                   of the racket's ball): a clock labelled 10 times slow
                                   gives 0.1 and, without forces, nothing else shows it
peak vertical force                outside 0.5-15 body weights over the phase
                                   (``PEAK_VERTICAL_RANGE_BW``; the bundled bowler's 6.0-6.5):
                                   forces in another unit, or another athlete's
=================================  =========================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .errors import RecordingError

__all__ = [
    "ANGULAR_VELOCITY_MAX_RAD_PER_S",
    "BALL_CONFLICT_ANGLE_DEG",
    "BALL_CONFLICT_SPEED_FRACTION",
    "GROUND_ABOVE_FOOT_M",
    "HAND_TO_BALL_SPEED_RANGE",
    "MASS_CENTRE_SPEED_MAX_M_PER_S",
    "PEAK_VERTICAL_RANGE_BW",
    "RELEASE_SPEED_RANGE_M_PER_S",
    "check_against_marker",
    "check_clock",
    "check_ground_height",
    "check_hand_against_speed",
    "check_peak_vertical",
    "check_plane_direction",
    "check_release_speed",
]

RELEASE_SPEED_RANGE_M_PER_S = (5.0, 75.0)
BALL_CONFLICT_SPEED_FRACTION = 0.25
BALL_CONFLICT_ANGLE_DEG = 15.0
GROUND_ABOVE_FOOT_M = 0.02
MASS_CENTRE_SPEED_MAX_M_PER_S = 13.0
ANGULAR_VELOCITY_MAX_RAD_PER_S = 250.0
PEAK_VERTICAL_RANGE_BW = (0.5, 15.0)
#: The hand's end at release over the ball's speed: a thrown ball leaves with the hand's
#: velocity (1.0; a marker at the wrist gives less), a struck one up to ~4-5 times it
#: (a racket), so 0.15-1.5 holds both and refuses a clock 10 times off either way.
HAND_TO_BALL_SPEED_RANGE = (0.15, 1.5)


def _rate_hint(rate_hz: float) -> str:
    return f"the recording's clock ({rate_hz:g} Hz) or its units are off, or the event or the marker is wrong"


def check_release_speed(velocity: np.ndarray, source: Path | None, series: str, given: bool, rate_hz: float) -> None:
    """Refuse a release speed outside :data:`RELEASE_SPEED_RANGE_M_PER_S` (m/s)."""
    speed = float(np.linalg.norm(velocity))
    low, high = RELEASE_SPEED_RANGE_M_PER_S
    if np.isfinite(speed) and not low <= speed <= high:
        raise RecordingError(source, series, None, f"gives a release speed of {speed:.1f} m/s, outside {low:g}-{high:g} "
                             "m/s", context="give the speed in m/s" if given else _rate_hint(rate_hz))


def check_hand_against_speed(hand_speed: float, ball_speed: float, source: Path | None, hand_end: str, frame: int,
                             time_s: float, rate_hz: float) -> None:
    """Refuse a given ball speed (m/s) that the hand's end at the release frame (m/s) does
    not bear out: a ratio outside :data:`HAND_TO_BALL_SPEED_RANGE`."""
    low, high = HAND_TO_BALL_SPEED_RANGE
    ratio = hand_speed / ball_speed if ball_speed > 0 else np.inf
    if np.isfinite(hand_speed) and not low <= ratio <= high:
        raise RecordingError(source, hand_end, frame,
                             f"moves at {hand_speed:.1f} m/s at release, {ratio:.2f} of the given ball speed "
                             f"({ball_speed:.1f} m/s), outside {low:g}-{high:g}", time_s=time_s,
                             context=_rate_hint(rate_hz))


def check_against_marker(given: np.ndarray, marker: np.ndarray, source: Path | None, option: str,
                         marker_name: str) -> None:
    """Refuse a given release velocity (or a speed along the marker's direction) that the
    ball marker contradicts: speeds more than 25 % or directions more than 15 deg apart."""
    speed, measured = float(np.linalg.norm(given)), float(np.linalg.norm(marker))
    cosine = float(np.dot(given, marker)) / (speed * measured) if speed > 0 and measured > 0 else 1.0
    angle = float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
    if abs(speed - measured) > BALL_CONFLICT_SPEED_FRACTION * measured or angle > BALL_CONFLICT_ANGLE_DEG:
        raise RecordingError(
            source, option, None,
            f"gives {speed:.1f} m/s at {np.degrees(np.arctan2(given[1], given[0])):+.0f} deg, but the {marker_name} "
            f"marker flies at {measured:.1f} m/s at {np.degrees(np.arctan2(marker[1], marker[0])):+.0f} deg",
            context=f"more than {100 * BALL_CONFLICT_SPEED_FRACTION:g} % or {BALL_CONFLICT_ANGLE_DEG:g} deg apart: "
                    "leave the option out to use the marker, or check the marker")


def check_plane_direction(direction: np.ndarray, travel: np.ndarray, up: np.ndarray, source: Path | None,
                          value: tuple[float, ...], path_name: str) -> None:
    """Refuse a declared direction of movement against the mass centre's horizontal travel."""
    travel = travel - np.dot(travel, up) * up
    along = direction - np.dot(direction, up) * up
    if np.linalg.norm(travel) > 0.05 and float(np.dot(along, travel)) < 0.0:
        angle = float(np.degrees(np.arccos(np.clip(np.dot(along, travel) / np.linalg.norm(along)
                                                   / np.linalg.norm(travel), -1.0, 1.0))))
        raise RecordingError(source, "plane_direction", None,
                             f"{','.join(f'{v:g}' for v in value)} points {angle:.0f} deg from the {path_name}'s "
                             f"travel ({np.linalg.norm(travel):.2f} m over the phase), against the movement",
                             context="the plane's forward axis is the direction the athlete moves in")


def check_ground_height(ground_m: float, lowest_m: float, lowest_name: str, source: Path | None) -> None:
    """Refuse a given ground more than :data:`GROUND_ABOVE_FOOT_M` above the lowest contact point."""
    if ground_m - lowest_m > GROUND_ABOVE_FOOT_M:
        raise RecordingError(source, "ground_height", None,
                             f"{ground_m:g} m is {100 * (ground_m - lowest_m):.1f} cm above the front foot's lowest "
                             f"contact point ({lowest_name}, {lowest_m:.3f} m) at contact",
                             context=f"more than {100 * GROUND_ABOVE_FOOT_M:g} cm: the foot would start inside the "
                                     "ground; give the height in m on the vertical axis")


def check_clock(com_velocity: np.ndarray, angular: Mapping[str, np.ndarray], times: np.ndarray,
                source: Path | None, rate_hz: float, first_frame: int) -> None:
    """Refuse a mass centre or an angle moving faster than a human body can over the phase."""
    speed = np.linalg.norm(com_velocity, axis=1)
    k = int(np.argmax(speed))
    if speed[k] > MASS_CENTRE_SPEED_MAX_M_PER_S:
        raise RecordingError(source, "whole-body mass centre", first_frame + k,
                             f"moves at {speed[k]:.1f} m/s, faster than a human body "
                             f"({MASS_CENTRE_SPEED_MAX_M_PER_S:g} m/s)", time_s=float(times[k]),
                             context=_rate_hint(rate_hz))
    for name, velocity in angular.items():
        k = int(np.argmax(np.abs(velocity)))
        if abs(velocity[k]) > ANGULAR_VELOCITY_MAX_RAD_PER_S:
            raise RecordingError(source, name, first_frame + k,
                                 f"turns at {abs(velocity[k]):.0f} rad/s, faster than a human joint "
                                 f"({ANGULAR_VELOCITY_MAX_RAD_PER_S:g} rad/s)", time_s=float(times[k]),
                                 context=_rate_hint(rate_hz))


def check_peak_vertical(vertical_N: np.ndarray, weight_N: float, source: Path | None, series: str) -> None:
    """Refuse a recorded peak vertical force outside :data:`PEAK_VERTICAL_RANGE_BW`."""
    if not np.isfinite(vertical_N).any():
        return
    peak = float(np.nanmax(vertical_N)) / weight_N
    low, high = PEAK_VERTICAL_RANGE_BW
    if not low <= peak <= high:
        raise RecordingError(source, series, None,
                             f"peaks at {peak * weight_N:.0f} N over the phase, {peak:.2f} body weights, outside "
                             f"{low:g}-{high:g}", context="forces in N on this athlete (pound-force, kN or another "
                                                         "athlete's plate?)")
