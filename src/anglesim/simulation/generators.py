"""Torque generators and their activation histories, each law written once (docs/model.md, "Torque drive").

A joint that is torque-driven carries two generators, an extensor and a flexor; the net
torque on the joint angle is ``sign * (T_extensor - T_flexor)``, ``sign`` the direction of
the joint angle that is extension. Each generator is the nine-parameter maximum-voluntary
form of Yeadon, King & Wilson (2006, J Biomech 39:476) times its activation ``a(t)``:

    T = a(t) * T_w(omega) * a_d(omega) * f(theta)

- ``T_w``: the tetanic torque-angular velocity hyperbolas (T0, Tmax, omega_max, omega_c,
  with the eccentric slope at ``omega = 0`` ``k`` times the concentric one; ``k = 4.3``);
- ``a_d``: the differential activation ``amin + (1 - amin) / (1 + exp(-(omega - omega_1) / omega_r))``;
- ``f``: the torque-angle factor about ``theta_opt``: Gaussian (biorbd's Gauss3p form) or
  quadratic with the same curvature at the optimum (King, Wilson & Yeadon 2006 used a
  quadratic).

``omega`` is the generator's own concentric angular velocity (positive while it
shortens), ``theta`` the joint's relative angle, both in rad and rad/s. The activation
history is a chain of quintic ramps (C2 at every join) from an initial level.

The functions are compiled with numba (the torque-driven engine calls them in its inner
loop) and are plain functions of floats from Python as well.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from anglesim.model.strength import (AMIN, FORM, K, OMEGA_1, OMEGA_C, OMEGA_MAX, OMEGA_R, QUADRATIC, T0,
                                     THETA_OPT, TMAX, WIDTH)

#: The columns of one ramp: onset (s from the phase's start), duration (s), end level.
ONSET, DURATION, LEVEL = 0, 1, 2


@njit(cache=True, inline="always")
def tetanic_torque(omega: float, t0: float, tmax: float, omega_max: float, omega_c: float, k: float) -> float:
    """The tetanic torque at concentric angular velocity ``omega`` (rad/s), N m.

    Concentric (``omega >= 0``): ``C / (omega_c + omega) - Tc`` with ``Tc = T0 omega_c / omega_max``
    and ``C = Tc (omega_max + omega_c)``, so ``T(0) = T0`` and ``T(omega_max) = 0``
    (negative beyond it: the generator cannot keep up). Eccentric (``omega < 0``):
    ``E / (omega_e - omega) + Tmax`` with ``omega_e = (Tmax - T0) omega_max omega_c / (k T0 (omega_max + omega_c))``
    and ``E = -(Tmax - T0) omega_e``: continuous at 0, its slope there ``k`` times the
    concentric one, rising to ``Tmax`` as ``omega -> -inf``.
    """
    if omega >= 0.0:
        tc = t0 * omega_c / omega_max
        return tc * (omega_max + omega_c) / (omega_c + omega) - tc
    omega_e = (tmax - t0) * omega_max * omega_c / (k * t0 * (omega_max + omega_c))
    return -(tmax - t0) * omega_e / (omega_e - omega) + tmax


@njit(cache=True, inline="always")
def differential_activation(omega: float, amin: float, omega_r: float, omega_1: float) -> float:
    """The ratio of maximum voluntary to tetanic torque at ``omega`` (rad/s): ``amin`` far
    into the eccentric range, 1 far into the concentric range, mid-way at ``omega_1``."""
    return amin + (1.0 - amin) / (1.0 + math.exp(-(omega - omega_1) / omega_r))


@njit(cache=True, inline="always")
def torque_angle_factor(theta: float, theta_opt: float, width: float, form: int) -> float:
    """The torque-angle factor at joint angle ``theta`` (rad): 1 at ``theta_opt``.

    ``GAUSSIAN``: ``exp(-(theta - theta_opt)^2 / (2 width^2))``; ``QUADRATIC``:
    ``max(0, 1 - (theta - theta_opt)^2 / (2 width^2))``, the Gaussian's Taylor polynomial
    of degree 2 (the same curvature at the optimum), zero beyond ``sqrt(2) width``.
    """
    d = theta - theta_opt
    # a joint angle is known only up to whole turns (an unwrapped series may sit a turn away)
    d = d - 2.0 * math.pi * math.floor((d + math.pi) / (2.0 * math.pi))
    x = d * d / (2.0 * width * width)
    if form == QUADRATIC:
        return max(0.0, 1.0 - x)
    return math.exp(-x)


@njit(cache=True, inline="always")
def maximum_voluntary_torque(theta: float, omega: float, p: np.ndarray) -> float:
    """The generator's torque at full activation (row ``p``, columns above), N m: never
    negative (beyond ``omega_max`` a generator exerts nothing rather than pulling back)."""
    tw = tetanic_torque(omega, p[T0], p[TMAX], p[OMEGA_MAX], p[OMEGA_C], p[K])
    if tw <= 0.0:
        return 0.0
    return (tw * differential_activation(omega, p[AMIN], p[OMEGA_R], p[OMEGA_1])
            * torque_angle_factor(theta, p[THETA_OPT], p[WIDTH], int(p[FORM])))


@njit(cache=True, inline="always")
def quintic_step(s: float) -> float:
    """``10 s^3 - 15 s^4 + 6 s^5`` on [0, 1] (0 and 1 outside): from 0 to 1 with zero first
    and second derivatives at both ends."""
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@njit(cache=True, inline="always")
def activation(t: float, initial: float, ramps: np.ndarray, n: int) -> float:
    """The activation at ``t`` (s from the phase's start) of a chain of ``n`` ramps (rows of
    ``ramps``: onset, duration, end level; in time order, not overlapping) from ``initial``."""
    a = initial
    for i in range(n):
        onset = ramps[i, ONSET]
        if t <= onset:
            break
        target = ramps[i, LEVEL]
        duration = ramps[i, DURATION]
        if duration <= 0.0 or t >= onset + duration:
            a = target
        else:
            a = a + (target - a) * quintic_step((t - onset) / duration)
            break
    return a


def activation_series(t: np.ndarray, initial: float, ramps: np.ndarray) -> np.ndarray:
    """:func:`activation` at each time of ``t`` (s), for checks and plots."""
    ramps = np.asarray(ramps, dtype=float).reshape(-1, 3)
    return np.array([activation(float(x), float(initial), ramps, ramps.shape[0]) for x in np.asarray(t, float)])
