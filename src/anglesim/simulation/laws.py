"""The viscoelastic laws of the model, each written once (paper Eq. 1–2, 5, 6; SPEC §2).

Compiled with numba so that the engine's inner loop calls them directly; they are plain
functions of floats and can be called from Python as well (the penalty and report code
uses the very same laws).
"""

from __future__ import annotations

import math

from numba import njit

# Floating-point licences that keep NaN and infinity meaningful (the engine tests for them).
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@njit(cache=True, inline="always", fastmath=FASTMATH)
def touch_down_fraction(y0: float, y1: float) -> float:
    """Where in a step a contact point's compression coordinate crossed zero, from its
    values at the step's start ``y0 >= 0`` and end ``y1 < 0`` (m): the fraction of the step
    (linear interpolation)."""
    return y0 / (y0 - y1)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def touch_down_x(x0: float, y0: float, x1: float, y1: float) -> float:
    """Where a contact point touches down within a step, m: its X where its compression
    coordinate crossed zero between ``(x0, y0)`` at the step's start and ``(x1, y1)``
    (:func:`touch_down_fraction`). Its horizontal spring (Eq. 2) is anchored there, at
    every touch-down: a point that leaves the ground and lands again is anchored where it
    lands again (docs/model.md)."""
    return x0 + (x1 - x0) * touch_down_fraction(y0, y1)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def foot_ground_force(y: float, ydot: float, x: float, xdot: float, s1: float, d2: float, s3: float,
                      d4: float) -> tuple[float, float]:
    """Ground reaction at one contact point, paper Eq. 1 and 2.

    Parameters
    ----------
    y, ydot : float
        Vertical compression coordinate (point height less the spring's natural length;
        negative in contact), m, and its rate, m/s.
    x, xdot : float
        Horizontal displacement from where the point touched down (its spring's anchor,
        :func:`touch_down_x`), m, and its rate, m/s.
    s1, d2 : float
        Vertical stiffness (N/m) and damping (N s/m²), Eq. 1.
    s3, d4 : float
        Horizontal stiffness (1/m) and damping (s/m), Eq. 2.

    Returns
    -------
    (Rx, Ry) : floats, N
        Zero while ``y >= 0``; ``Ry`` never negative (the ground does not pull).
    """
    if y >= 0.0:
        return 0.0, 0.0
    ry = -s1 * y - d2 * ydot * abs(y)  # Eq. 1
    if ry <= 0.0:
        return 0.0, 0.0
    rx = (-s3 * x - d4 * xdot) * ry  # Eq. 2
    return rx, ry


@njit(cache=True, inline="always", fastmath=FASTMATH)
def rate_seen(ux: float, uy: float, udx: float, udy: float, omega: float) -> tuple[float, float]:
    """The rate of ``u`` (from a point of a body to an attached mass, m) that the body sees,
    m/s: ``udot - omega x u``, with ``udot`` its rate in the global frame (m/s) and
    ``omega`` the body's angular velocity (rad/s); in the plane ``omega x u = omega (-uy, ux)``.

    It is the mass's velocity relative to the body's material point where the mass is. A
    damper of Eq. 5 or 6 on this rate, its reaction on the body at that point, has power
    ``-d |rate|^2 <= 0`` at every instant (the spring's share is ``-d/dt`` of its energy, as
    ``omega x u`` is across ``u``), and the pair, on one line of action, turns nothing:
    angular momentum is kept (docs/model.md)."""
    return udx + omega * uy, udy - omega * ux


# The readings of Eq. 5 and 6 (docs/model.md): the engine's codes, in the order of
# anglesim.model.description.LAW_READINGS.
RADIAL, VECTOR = 0, 1


@njit(cache=True, inline="always", fastmath=FASTMATH)
def spring_damper(vx: float, vy: float, vdx: float, vdy: float, stiffness: float, exponent: int, damping: float,
                  reading: int) -> tuple[float, float]:
    """Paper Eq. 5 (``n = 3``) and 6 (``n = 1``) in either reading: the force on the attached body, N.

    ``reading == RADIAL``: ``R = -(s |v|^n + d d|v|/dt) v_hat`` with
    ``d|v|/dt = v . vdot / |v|`` (SPEC §2): the damper acts on the rate of the distance
    only, so motion across ``v`` is undamped. Zero where ``|v|`` is zero; the damping
    term's size does not shrink with ``|v|``, so this reading is discontinuous at
    ``v = 0`` when the bodies move apart.

    ``reading == VECTOR``: ``R = -s |v|^n v_hat - d vdot``: the same spring, the damper
    on the whole relative velocity. Continuous everywhere (``-d vdot`` at ``v = 0``).

    Parameters
    ----------
    vx, vy : float
        From the attachment point to the attached body, m.
    vdx, vdy : float
        Its rate as the body of the attachment sees it (:func:`rate_seen`), m/s.
    stiffness, damping : float
        ``s`` (N/m^n) and ``d`` (N s/m).
    exponent : int
        ``n``.
    reading : int
        ``RADIAL`` or ``VECTOR``.
    """
    r = math.sqrt(vx * vx + vy * vy)
    spring = stiffness
    for _ in range(exponent - 1):  # an integer power: far cheaper than pow() in the inner loop
        spring *= r
    # s |v|^n v_hat = s |v|^(n-1) v: no division, and zero at v = 0
    if reading == VECTOR:
        return -spring * vx - damping * vdx, -spring * vy - damping * vdy
    if r == 0.0:
        return 0.0, 0.0
    rate = damping * (vx * vdx + vy * vdy) / (r * r)
    return -(spring + rate) * vx, -(spring + rate) * vy


@njit(cache=True, inline="always", fastmath=FASTMATH)
def wobbling_force(vx: float, vy: float, vdx: float, vdy: float, s5: float, d6: float,
                   reading: int) -> tuple[float, float]:
    """Paper Eq. 5: the force on a wobbling mass, v from its attachment to its centre, N.

    ``s5`` in N/m³, ``d6`` in N s/m; ``reading`` as in :func:`spring_damper`.
    """
    return spring_damper(vx, vy, vdx, vdy, s5, 3, d6, reading)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def implement_force(ux: float, uy: float, udx: float, udy: float, s7: float, d8: float,
                    reading: int) -> tuple[float, float]:
    """Paper Eq. 6: the force on the held ball, u from its seat on the hand to the ball, N.

    ``s7`` in N/m, ``d8`` in N s/m; ``reading`` as in :func:`spring_damper`.
    """
    return spring_damper(ux, uy, udx, udy, s7, 1, d8, reading)
