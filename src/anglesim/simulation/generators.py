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
from anglesim.simulation.laws import FASTMATH

#: The columns of one ramp: onset (s from the phase's start), duration (s), end level.
ONSET, DURATION, LEVEL = 0, 1, 2


#: The columns of a generator's derived constants (:func:`generator_constants`): what the
#: laws below compute from the nine parameters before they read an angle or a velocity, so
#: that the engine's inner loop computes them once a run and divides less.
(C_T0, C_TMAX, C_TC, C_C, C_OMEGA_C, C_OMEGA_E, C_E, C_AMIN, C_RATE, C_OMEGA_1, C_THETA_OPT, C_CURVATURE,
 C_FORM) = range(13)
CONSTANT_COLUMNS = 13
_TWO_PI = 2.0 * math.pi
_ONE_OVER_TWO_PI = 1.0 / (2.0 * math.pi)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _tetanic_constants(t0: float, tmax: float, omega_max: float, omega_c: float, k: float) -> tuple:
    """``Tc``, ``C``, ``omega_e`` and ``E`` of :func:`tetanic_torque`."""
    tc = t0 * omega_c / omega_max
    omega_e = (tmax - t0) * omega_max * omega_c / (k * t0 * (omega_max + omega_c))
    return tc, tc * (omega_max + omega_c), omega_e, -(tmax - t0) * omega_e


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _tetanic(omega: float, tmax: float, tc: float, c: float, omega_c: float, omega_e: float, e: float) -> float:
    """:func:`tetanic_torque` from its constants."""
    if omega >= 0.0:
        return c / (omega_c + omega) - tc
    return e / (omega_e - omega) + tmax


@njit(cache=True, inline="always", fastmath=FASTMATH)
def tetanic_torque(omega: float, t0: float, tmax: float, omega_max: float, omega_c: float, k: float) -> float:
    """The tetanic torque at concentric angular velocity ``omega`` (rad/s), N m.

    Concentric (``omega >= 0``): ``C / (omega_c + omega) - Tc`` with ``Tc = T0 omega_c / omega_max``
    and ``C = Tc (omega_max + omega_c)``, so ``T(0) = T0`` and ``T(omega_max) = 0``
    (negative beyond it: the generator cannot keep up). Eccentric (``omega < 0``):
    ``E / (omega_e - omega) + Tmax`` with ``omega_e = (Tmax - T0) omega_max omega_c / (k T0 (omega_max + omega_c))``
    and ``E = -(Tmax - T0) omega_e``: continuous at 0, its slope there ``k`` times the
    concentric one, rising to ``Tmax`` as ``omega -> -inf``.
    """
    tc, c, omega_e, e = _tetanic_constants(t0, tmax, omega_max, omega_c, k)
    return _tetanic(omega, tmax, tc, c, omega_c, omega_e, e)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _differential(omega: float, amin: float, rate: float, omega_1: float) -> float:
    """:func:`differential_activation` with ``rate = 1 / omega_r``."""
    return amin + (1.0 - amin) / (1.0 + math.exp((omega_1 - omega) * rate))


@njit(cache=True, inline="always", fastmath=FASTMATH)
def differential_activation(omega: float, amin: float, omega_r: float, omega_1: float) -> float:
    """The ratio of maximum voluntary to tetanic torque at ``omega`` (rad/s): ``amin`` far
    into the eccentric range, 1 far into the concentric range, mid-way at ``omega_1``:
    ``amin + (1 - amin) / (1 + exp(-(omega - omega_1) / omega_r))``."""
    return _differential(omega, amin, 1.0 / omega_r, omega_1)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _angle_factor(theta: float, theta_opt: float, curvature: float, form: int) -> float:
    """:func:`torque_angle_factor` with ``curvature = 1 / (2 width^2)``."""
    d = theta - theta_opt
    # a joint angle is known only up to whole turns (an unwrapped series may sit a turn away)
    d = d - _TWO_PI * math.floor((d + math.pi) * _ONE_OVER_TWO_PI)
    x = d * d * curvature
    if form == QUADRATIC:
        return max(0.0, 1.0 - x)
    return math.exp(-x)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def torque_angle_factor(theta: float, theta_opt: float, width: float, form: int) -> float:
    """The torque-angle factor at joint angle ``theta`` (rad): 1 at ``theta_opt``.

    ``GAUSSIAN``: ``exp(-(theta - theta_opt)^2 / (2 width^2))``; ``QUADRATIC``:
    ``max(0, 1 - (theta - theta_opt)^2 / (2 width^2))``, the Gaussian's Taylor polynomial
    of degree 2 (the same curvature at the optimum), zero beyond ``sqrt(2) width``.
    """
    return _angle_factor(theta, theta_opt, 1.0 / (2.0 * width * width), form)


@njit(cache=True, fastmath=FASTMATH)
def generator_constants(p: np.ndarray, out: np.ndarray) -> None:
    """A generator's derived constants (columns ``C_*``) from its parameter row ``p``, into ``out``."""
    tc, c, omega_e, e = _tetanic_constants(p[T0], p[TMAX], p[OMEGA_MAX], p[OMEGA_C], p[K])
    out[C_T0], out[C_TMAX], out[C_TC], out[C_C] = p[T0], p[TMAX], tc, c
    out[C_OMEGA_C], out[C_OMEGA_E], out[C_E] = p[OMEGA_C], omega_e, e
    out[C_AMIN], out[C_RATE], out[C_OMEGA_1] = p[AMIN], 1.0 / p[OMEGA_R], p[OMEGA_1]
    out[C_THETA_OPT], out[C_CURVATURE], out[C_FORM] = p[THETA_OPT], 1.0 / (2.0 * p[WIDTH] * p[WIDTH]), p[FORM]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def voluntary_torque(theta: float, omega: float, c: np.ndarray) -> float:
    """:func:`maximum_voluntary_torque` from the generator's constants ``c`` (:func:`generator_constants`)."""
    tw = _tetanic(omega, c[C_TMAX], c[C_TC], c[C_C], c[C_OMEGA_C], c[C_OMEGA_E], c[C_E])
    if tw <= 0.0:
        return 0.0
    return (tw * _differential(omega, c[C_AMIN], c[C_RATE], c[C_OMEGA_1])
            * _angle_factor(theta, c[C_THETA_OPT], c[C_CURVATURE], int(c[C_FORM])))


@njit(cache=True)
def maximum_voluntary_torque(theta: float, omega: float, p: np.ndarray) -> float:
    """The generator's torque at full activation (row ``p``, columns above), N m: never
    negative (beyond ``omega_max`` a generator exerts nothing rather than pulling back)."""
    c = np.empty(CONSTANT_COLUMNS)
    generator_constants(p, c)
    return voluntary_torque(theta, omega, c)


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


@njit(cache=True)
def stage_activations(h: float, n_steps: int, initial: np.ndarray, ramps: np.ndarray, n_ramps: np.ndarray,
                      out: np.ndarray) -> None:
    """Every generator's :func:`activation` at every RK4 stage time of ``n_steps`` steps of
    ``h`` s, into ``out`` (a row per half step, a column per generator): row ``2 s`` at
    ``s h``, row ``2 s + 1`` at ``s h + h / 2``, the times the engine's stages are at,
    computed as it computes them. Activations depend on time alone, so a run evaluates
    them once here rather than at each of the four stages (two of which share a time)."""
    for r in range(2 * n_steps + 1):
        step = r // 2
        t = step * h
        if r % 2 == 1:
            t = t + 0.5 * h
        for g in range(initial.shape[0]):
            out[r, g] = activation(t, initial[g], ramps[g], n_ramps[g])


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def joint_torques(tree, data, constants, a, row, y, nq, torque, act, share):
    """The torque on each torque-driven joint (generators and passive limits), N m, with the
    generators' activations ``a`` (the stage's, :func:`~anglesim.simulation.generators.stage_activations`)
    and derived constants (``constants``, :func:`generator_constants`);
    each generator's activation and its torque over its ``Tmax`` into ``act`` and ``share``."""
    k = tree.free_segment.shape[0]
    use_generators = data.generators.shape[0] == 2 * k
    for j in range(k):
        f = nq - k + j  # the joints' coordinates are the last
        q = y[f]
        qd = y[nq + f]
        tau = 0.0
        if use_generators:
            sign = data.extension_sign[j]
            for side in range(2):
                gi = 2 * j + side
                direction = 1.0 if side == 0 else -1.0  # the flexor shortens while the joint flexes
                c = constants[gi]
                tg = a[gi] * voluntary_torque(q, direction * sign * qd, c) if a[gi] > 0.0 else 0.0
                act[gi] = a[gi]
                share[gi] = tg / c[C_TMAX]
                tau += direction * sign * tg
        if data.torque_col >= 0:
            tau += row[data.torque_col + j]
        lo = tree.limits[j, 0]
        hi = tree.limits[j, 1]
        if q > hi:
            tau -= data.passive[0] * (q - hi) + data.passive[1] * qd
        elif q < lo:
            tau -= data.passive[0] * (q - lo) + data.passive[1] * qd
        torque[j] = tau


@njit(cache=True)
def generator_table(data):
    """Each generator's derived constants (a row each), once a run."""
    out = np.zeros((data.generators.shape[0], CONSTANT_COLUMNS))
    for g in range(data.generators.shape[0]):
        generator_constants(data.generators[g], out[g])
    return out


@njit(cache=True)
def activations_at(data, t, out):
    """Each generator's activation at ``t`` (s from the phase's start), into ``out``."""
    for g in range(out.shape[0]):
        out[g] = activation(t, data.initial_activation[g], data.ramps[g], data.n_ramps[g])


def activation_series(t: np.ndarray, initial: float, ramps: np.ndarray) -> np.ndarray:
    """:func:`activation` at each time of ``t`` (s), for checks and plots."""
    ramps = np.asarray(ramps, dtype=float).reshape(-1, 3)
    return np.array([activation(float(x), float(initial), ramps, ramps.shape[0]) for x in np.asarray(t, float)])
