"""The engine's equations of motion at one instant, in physical coordinates.

For checks against other formulations (the SymPy derivation in ``tests/derivation``)
and for users who want the accelerations of a given state without integrating.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.drive import Drive
from anglesim.model.compiled import compile_model, kernel_model
from anglesim.simulation import engine
from anglesim.simulation.kinematics import perp, shape
from anglesim.simulation.simulate import shape_table


@dataclass(frozen=True)
class PhysicalState:
    """A state of the free coordinates, global frame, SI.

    Attributes
    ----------
    root_position, root_velocity : (2,)
        The root frame's origin (the bowler's mid-hip point), m and m/s.
    trunk_orientation, trunk_angular_velocity : float
        The root's orientation, rad, and its rate, rad/s.
    wobbling_position, wobbling_velocity : dict name -> (2,)
        Each wobbling mass centre, m and m/s.
    ball_position, ball_velocity : (2,)
    ball_held : bool
    touch_x : dict contact name -> float
        Where each contact point first touched (X, m). NaN for a point that has not:
        above its spring's natural length it feels no force; below it, it is taken to
        touch at this instant, at its current X (what the integrator does within the step
        in which a point first crosses).
    """

    root_position: np.ndarray
    root_velocity: np.ndarray
    trunk_orientation: float
    trunk_angular_velocity: float
    wobbling_position: Mapping[str, np.ndarray]
    wobbling_velocity: Mapping[str, np.ndarray]
    ball_position: np.ndarray
    ball_velocity: np.ndarray
    ball_held: bool
    touch_x: Mapping[str, float]


def accelerations(model: ModelDescription, variant: str, drive: Drive, t: float, state: PhysicalState,
                  shared: Mapping[str, float]) -> dict[str, object]:
    """The accelerations the engine computes for ``state`` at time ``t``.

    Returns
    -------
    dict
        ``root_acceleration`` (2,), ``trunk_angular_acceleration`` (float),
        ``wobbling_acceleration`` {name: (2,)}, ``ball_acceleration`` (2,),
        ``contact_force`` {name: (2,)}, all SI.
    """
    compiled = compile_model(model, variant)
    at = compiled.state
    sh = shape(model, variant, drive, np.array([float(t)]))
    th, w = float(state.trunk_orientation), float(state.trunk_angular_velocity)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    g, dg, ddg = (v[0] for v in sh.G)
    G = np.asarray(state.root_position, float) + rot @ g
    Gv = np.asarray(state.root_velocity, float) + rot @ (dg + w * perp(g))
    y = np.empty(at.size)
    y[at.root_position], y[at.root_orientation], y[at.root_velocity], y[at.root_angular_velocity] = G, th, Gv, w
    for j, wm in enumerate(model.wobbling_masses):
        y[at.wobbling_position(j)] = state.wobbling_position[wm.name]
        y[at.wobbling_velocity(j)] = state.wobbling_velocity[wm.name]
    y[at.ball_position], y[at.ball_velocity] = state.ball_position, state.ball_velocity
    table = shape_table(model, sh)
    kernel = kernel_model(compiled, sh.rigid_mass)
    touch = np.array([state.touch_x.get(c.name, np.nan) for c in model.contact_points], dtype=float)
    touched = np.isfinite(touch)
    data = engine.kernel_data(kernel, table, table, compiled.parameters.vector(shared), y, math.inf)
    # an untouched point is treated as touching where it is now (zero horizontal spring)
    x_now = np.array([G[0] + (rot @ sh.points[f"contact:{c.name}"][0][0])[0] for c in model.contact_points])
    data.touched[:], data.anchor_x[:], data.x0[:], data.yc0[:] = touched, np.where(touched, touch, 0.0), x_now, 0.0
    dy = np.empty_like(y)
    engine.derivatives(kernel, data, table[0], y, bool(state.ball_held), dy)
    forces = data.forces
    Ga, alpha = dy[at.root_velocity], dy[at.root_angular_velocity]
    root_acc = Ga - rot @ (ddg + 2 * w * perp(dg) + alpha * perp(g) - w * w * g)
    return {
        "root_acceleration": root_acc,
        "trunk_angular_acceleration": float(alpha),
        "wobbling_acceleration": {x.name: dy[at.wobbling_velocity(j)].copy()
                                  for j, x in enumerate(model.wobbling_masses)},
        "ball_acceleration": dy[at.ball_velocity].copy(),
        "contact_force": {c.name: forces[at.contact_force(i)].copy() for i, c in enumerate(model.contact_points)},
    }
