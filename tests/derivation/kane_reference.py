"""An independent derivation of anglesim's equations of motion with Kane's method.

This module rebuilds, from ``docs/model.md`` and the model description alone, the
planar multibody system that the engine integrates, and derives its equations of motion
with ``sympy.physics.mechanics.KanesMethod``. It shares nothing with the engine's
kinematics or dynamics: the only things it takes from the package are the model
description (``load_model``), the fixed-part / wobbling-mass split of a segment
(``wobbling_split``, which is data: the mass, mass centre and inertia of each part) and,
at evaluation time, the values of a drive.

The system is walked generically from the ``ModelDescription``:

Generalized coordinates (all global, inertial frame ``N``: X forward, Y up)
    ``x, y`` the root frame's origin (the bowler's mid-hip), ``theta`` the root's
    orientation, ``(x, y)`` of every wobbling mass centre, ``(x, y)`` of the implement
    (ball). Generalized speeds are their time derivatives (``q' = u``), so the Kane
    equations ``M(q, t) u' = f(q, u, t)`` give the accelerations directly in the
    coordinates the engine reports.

Prescribed motion
    Every drive channel of the variant (``angle:<joint>``, ``length:<massless>``,
    ``orientation:<massless>``, ``length:<root>`` in TM) is a ``dynamicsymbols`` function
    of time. After Kane's method has formed ``M`` and ``f`` (in which the channels and
    their first and second derivatives appear), every channel ``c(t)``, ``c'(t)``,
    ``c''(t)`` is replaced by a plain symbol, and the drive's numerical values are
    substituted at the instant of interest. Massless segments that a variant freezes
    are of zero length (their ends coincide with their mid-point), and the root length
    is the nominal one except in TM.

Frames and points
    The root frame is oriented by ``theta`` from ``N``; each child's frame is oriented
    from its parent's by the joint's relative angle, walking the joints parent-first.
    A child's origin is the parent's point ``at`` or an end of a massless segment,
    ``mid -/+ (L/2) e`` with ``e`` at ``beta_on + alpha``. A point ``[a, b]`` of a
    driven-length root is at ``[a L/L0, b]``. Every point's velocity is its parent
    point's velocity plus the inertial-frame time derivative of the relative position
    vector (``Vector.dt(N)``), which is exact also for the scaled points of the root.

Bodies
    * Each segment's fixed part (the whole segment if it has no wobbling mass) as a
      ``RigidBody`` of its mass, at its mass centre, with its central inertia.
    * Each wobbling mass as a ``Particle`` at its free mass centre, plus its rotational
      inertia as a massless ``RigidBody`` in its host's frame: docs/model.md locks the
      wobbling mass's orientation to the segment, so this inertia turns with the host
      (a pure moment of inertia carries angular momentum ``I omega`` wherever it sits,
      so no mass centre needs to be attached to it).
    * The implement as a ``Particle``.

Time-varying inertia of a driven-length root (TM)
    The root's moment of inertia is ``I(t) = I0 (L/L0)^2`` and docs/model.md asks that
    the moment on it equals ``d(I omega)/dt``. The reference does not rely on how a
    particular SymPy version treats a time-varying ``RigidBody`` inertia (whether the
    ``dI/dt`` term enters Kane's inertia torque has changed between versions). Instead
    the root's fixed part is a *dumbbell*: two particles of mass ``m/2`` at the fixed
    part's mass centre ``C`` plus and minus ``k(t)`` along the root axis, with
    ``k(t)^2 = I_rot(t) / m``. This is exact:

    - total mass ``m`` and mass centre ``C`` (the two offsets cancel), so the linear
      momentum is ``m v_C`` and gravity acts as on ``m`` at ``C``;
    - the angular momentum about ``C`` is ``sum (m/2) (+-k e) x d/dt(+-k e)
      = m k e x (k' e + k omega e_perp) = m k^2 omega = I(t) omega``: the stretch
      ``k'`` is along ``e`` and contributes nothing, so the dumbbell's resultant moment of
      inertia forces about ``C`` is exactly ``-d(I omega)/dt``;
    - Kane's generalized inertia forces of a set of particles are
      ``-sum m_i a_i . dv_i/du_r`` with ``dv_i/du_r = dv_C/du_r + domega/du_r x rho_i``,
      i.e. ``-(m a_C . dv_C/du_r + dH_C/dt . domega/du_r)``, which is exactly the
      contribution of a body of mass ``m`` at ``C`` with ``H_C = I(t) omega``.

    The (kinetic energy of the) length change itself is not modelled, as docs/model.md
    says; the dumbbell's radial motion ``k''`` cancels between its two particles. The
    rotational inertia of the root's wobbling mass turns with the root, so it is folded
    into the same dumbbell: ``I_rot = (I_fixed + I_wobbling) (L/L0)^2`` (each part's
    radius of gyration scales with the length, which keeps the pair at zero displacement
    identical to the scaled segment, as docs/model.md requires of the split).

Forces (applied as equal and opposite point forces)
    * gravity ``-m g`` along Y on every mass (the dumbbell's halves included);
    * foot-ground (paper Eq. 1-2): on each contact point;
    * wobbling (paper Eq. 5): on the wobbling mass centre, and the reaction on the
      host segment's material point where the mass is (:func:`_material_point_at`);
    * ball (paper Eq. 6) while held: on the ball, and the reaction on the hand's
      material point where the ball is.

    The dampers of Eq. 5 and 6 act on the rate the host segment sees, ``vdot - omega x v``
    (:func:`seen_from`), with ``omega`` the host frame's angular velocity in ``N`` from
    the SymPy kinematics (``host_rates``), so that with the reaction where it is their
    power is ``-d |rate|^2``.

    The forces enter Kane's method as symbolic point forces ``F`` (two components per
    force), so ``f`` is linear in them; their values are computed at run time by the laws
    written below (:func:`contact_force`, :func:`wobbling_force`, :func:`ball_force`)
    from the application points' positions and velocities, which come from the same
    SymPy kinematics. This keeps the switching laws (contact or not, clipping, held or
    released) out of the symbolic derivation without approximating anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np
import sympy as sp
from sympy.physics.mechanics import (KanesMethod, Particle, Point, ReferenceFrame, RigidBody, dynamicsymbols,
                                     inertia)

from anglesim.model.description import ModelDescription, wobbling_split


def _safe(name: str) -> str:
    return name.replace(":", "__").replace(".", "_")


# --- the laws, written from docs/model.md ---------------------------------------------


def contact_force(position: np.ndarray, velocity: np.ndarray, touch_x: float, s1: float, d2: float, s3: float,
                  d4: float, l0: float) -> np.ndarray:
    """Paper Eq. 1-2 on a contact point (global position and velocity), N.

    ``y = Y - l0`` (compression coordinate), in contact while ``y < 0`` after touch-down
    (``touch_x`` finite). ``Ry = -s1 y - d2 ydot |y|`` clipped at zero;
    ``Rx = (-s3 x - d4 xdot) Ry`` with ``x = X - X_touch``.
    """
    yc = position[1] - l0
    if not (yc < 0.0) or not math.isfinite(touch_x):
        return np.zeros(2)
    ry = -s1 * yc - d2 * velocity[1] * abs(yc)
    ry = max(ry, 0.0)
    rx = (-s3 * (position[0] - touch_x) - d4 * velocity[0]) * ry
    return np.array([rx, ry])


def seen_from(v: np.ndarray, vdot: np.ndarray, omega: float) -> np.ndarray:
    """The rate of ``v`` (from a segment's point to the attached mass) that the segment,
    turning at ``omega`` (rad/s), sees: ``vdot - omega x v`` (docs/model.md), m/s."""
    return np.asarray(vdot, dtype=float) - np.cross([0.0, 0.0, omega], [v[0], v[1], 0.0])[:2]


def spring_damper(v: np.ndarray, vdot: np.ndarray, s: float, n: int, d: float, reading: str) -> np.ndarray:
    """Paper Eq. 5 (n = 3) and 6 (n = 1) in the model's reading, on the attached body, N.

    ``vdot`` is the rate the segment of the attachment sees (:func:`seen_from`).
    ``radial``: ``-(s |v|^n + d d|v|/dt) v_hat``, zero at ``v = 0``;
    ``vector``: ``-s |v|^n v_hat - d vdot``.
    """
    r = math.sqrt(v[0] ** 2 + v[1] ** 2)
    spring = -s * r**n * v / r if r > 0.0 else np.zeros(2)
    if reading == "vector":
        return spring - d * np.asarray(vdot, dtype=float)
    if r == 0.0:
        return np.zeros(2)
    rate = (v[0] * vdot[0] + v[1] * vdot[1]) / r
    return spring - d * rate * v / r


def wobbling_force(v: np.ndarray, vdot: np.ndarray, s5: float, d6: float, reading: str) -> np.ndarray:
    """Paper Eq. 5 on the wobbling mass (``s5`` N/m^3, ``d6`` N s/m)."""
    return spring_damper(v, vdot, s5, 3, d6, reading)


def ball_force(u: np.ndarray, udot: np.ndarray, s7: float, d8: float, reading: str) -> np.ndarray:
    """Paper Eq. 6 on the held ball (``s7`` N/m, ``d8`` N s/m)."""
    return spring_damper(u, udot, s7, 1, d8, reading)


# --- the derivation -------------------------------------------------------------------


@dataclass
class KaneReference:
    """The lambdified Kane equations of one model and variant (see the module docstring).

    Build with :func:`build_reference`; evaluate with :meth:`accelerations`.
    """

    model: ModelDescription
    variant: str
    coordinates: tuple[str, ...]
    channels: tuple[str, ...]
    mass_matrix: Callable
    forcing: Callable
    kinematics: Callable
    host_rates: Callable
    point_names: tuple[str, ...]
    force_names: tuple[str, ...]
    derivation_seconds: float = 0.0
    notes: dict = field(default_factory=dict)

    def accelerations(self, drive, t: float, state, shared: Mapping[str, float]) -> dict[str, object]:
        """Accelerations and contact forces of ``state`` (an engine ``PhysicalState``) at ``t``."""
        model = self.model
        ev = drive.evaluate(np.array([float(t)]))
        d0 = [float(ev[c][0][0]) for c in self.channels]
        d1 = [float(ev[c][1][0]) for c in self.channels]
        d2 = [float(ev[c][2][0]) for c in self.channels]
        q = [*state.root_position, state.trunk_orientation]
        u = [*state.root_velocity, state.trunk_angular_velocity]
        for wm in model.wobbling_masses:
            q += list(state.wobbling_position[wm.name])
            u += list(state.wobbling_velocity[wm.name])
        if model.implement is not None:
            q += list(state.ball_position)
            u += list(state.ball_velocity)
        q = [float(v) for v in q]
        u = [float(v) for v in u]
        kin = np.asarray(self.kinematics(q, u, d0, d1), dtype=float).reshape(-1, 4)
        pts = {name: (kin[i, :2], kin[i, 2:]) for i, name in enumerate(self.point_names)}
        # the angular velocity of each wobbling mass's segment, then of the hand
        omega = np.asarray(self.host_rates(q, u, d0, d1), dtype=float).reshape(-1)
        forces: dict[str, np.ndarray] = {}
        contact = {}
        for c in model.contact_points:
            p, v = pts[f"contact:{c.name}"]
            f = contact_force(p, v, float(state.touch_x.get(c.name, math.nan)),
                              shared[f"{c.name}.vertical_stiffness"], shared[f"{c.name}.vertical_damping"],
                              shared[f"{c.name}.horizontal_stiffness"], shared[f"{c.name}.horizontal_damping"],
                              shared[f"{c.name}.natural_length"])
            forces[f"contact:{c.name}"] = f
            contact[c.name] = f
        for j, wm in enumerate(model.wobbling_masses):
            a, va = pts[f"attachment:{wm.name}"]
            w = np.asarray(state.wobbling_position[wm.name], float)
            vw = np.asarray(state.wobbling_velocity[wm.name], float)
            forces[f"wobbling:{wm.name}"] = wobbling_force(w - a, seen_from(w - a, vw - va, omega[j]),
                                                           shared[f"{wm.group}.wobbling_stiffness"],
                                                           shared[f"{wm.group}.wobbling_damping"], wm.law)
        if model.implement is not None:
            h, vh = pts["implement"]
            if state.ball_held:
                b = np.asarray(state.ball_position, float)
                vb = np.asarray(state.ball_velocity, float)
                forces["implement"] = ball_force(b - h, seen_from(b - h, vb - vh, omega[-1]),
                                                 model.implement.stiffness_N_per_m,
                                                 model.implement.damping_N_s_per_m, model.implement.law)
            else:
                forces["implement"] = np.zeros(2)
        F = [float(x) for name in self.force_names for x in forces[name]]
        M = np.asarray(self.mass_matrix(q, d0), dtype=float)
        rhs = np.asarray(self.forcing(q, u, d0, d1, d2, F), dtype=float).reshape(-1)
        udot = np.linalg.solve(M, rhs)
        out: dict[str, object] = {
            "root_acceleration": udot[0:2].copy(),
            "trunk_angular_acceleration": float(udot[2]),
            "wobbling_acceleration": {},
            "contact_force": contact,
            "ball_acceleration": np.zeros(2),
        }
        k = 3
        for wm in model.wobbling_masses:
            out["wobbling_acceleration"][wm.name] = udot[k:k + 2].copy()
            k += 2
        if model.implement is not None:
            out["ball_acceleration"] = udot[k:k + 2].copy()
        return out

    def point_states(self, drive, t: float, state) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Global position and velocity of the contact, attachment and hand points."""
        ev = drive.evaluate(np.array([float(t)]))
        d0 = [float(ev[c][0][0]) for c in self.channels]
        d1 = [float(ev[c][1][0]) for c in self.channels]
        q = [*state.root_position, state.trunk_orientation]
        u = [*state.root_velocity, state.trunk_angular_velocity]
        for wm in self.model.wobbling_masses:
            q += list(state.wobbling_position[wm.name])
            u += list(state.wobbling_velocity[wm.name])
        if self.model.implement is not None:
            q += list(state.ball_position)
            u += list(state.ball_velocity)
        kin = np.asarray(self.kinematics([float(v) for v in q], [float(v) for v in u], d0, d1), float).reshape(-1, 4)
        return {name: (kin[i, :2].copy(), kin[i, 2:].copy()) for i, name in enumerate(self.point_names)}


def _material_point_at(N: ReferenceFrame, base: Point, frame: ReferenceFrame, where: Point, name: str) -> Point:
    """The point of the body of ``frame`` (moving with ``base``) that is at ``where`` now.

    docs/model.md: the reaction of Eq. 5 or 6 acts on the segment where the attached
    body is, so that in the vector reading (R not along v) the pair is torque-free. Only
    the partial velocities of this point enter Kane's equations: those of ``base`` plus
    the frame's rotation about it.
    """
    r = where.pos_from(base)
    P = base.locatenew(name, r)
    P.set_vel(N, base.vel(N) + frame.ang_vel_in(N).cross(r))
    return P


def build_reference(model: ModelDescription, variant: str,
                    perturb: Mapping[str, float] | None = None) -> KaneReference:
    """Derive and lambdify the Kane equations of ``model`` in ``variant``.

    Parameters
    ----------
    perturb : mapping, optional
        Multiplicative changes of description data on the reference side only, for
        showing that a comparison can fail: ``{"wobbling_inertia:<name>": factor,
        "mass:<segment>": factor, "inertia:<segment>": factor}``.
    """
    import time

    start = time.perf_counter()
    perturb = dict(perturb or {})
    t = dynamicsymbols._t
    g = float(model.gravity_m_per_s2)
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)

    # generalized coordinates and speeds
    names = ["x", "y", "theta"]
    for wm in model.wobbling_masses:
        names += [f"{wm.name}_x", f"{wm.name}_y"]
    if model.implement is not None:
        names += ["ball_x", "ball_y"]
    q = [dynamicsymbols(f"q_{_safe(n)}") for n in names]
    u = [dynamicsymbols(f"u_{_safe(n)}") for n in names]
    qd_u = {qi.diff(t): ui for qi, ui in zip(q, u)}

    # drive channels
    channels = tuple(model.drive_channels(variant))
    ch = {c: dynamicsymbols(f"c_{_safe(c)}") for c in channels}

    root = model.root
    root_seg = model.segments[root]
    scale = ch[f"length:{root}"] / root_seg.length_m if f"length:{root}" in ch else sp.Integer(1)

    frames: dict[str, ReferenceFrame] = {}
    origins: dict[str, Point] = {}

    def locate(base: Point, name: str, rel) -> Point:
        P = base.locatenew(name, rel)
        P.set_vel(N, base.vel(N) + rel.dt(N))
        return P

    def seg_vec(seg: str, xy) -> object:
        a, b = float(xy[0]), float(xy[1])
        F = frames[seg]
        along = a * scale if seg == root else sp.Float(a)
        return along * F.x + b * F.y

    def seg_point(seg: str, xy, name: str) -> Point:
        return locate(origins[seg], name, seg_vec(seg, xy))

    R = ReferenceFrame(f"F_{_safe(root)}")
    R.orient_axis(N, N.z, q[2])
    R.set_ang_vel(N, u[2] * N.z)
    frames[root] = R
    P0 = O.locatenew(f"P_{_safe(root)}", q[0] * N.x + q[1] * N.y)
    P0.set_vel(N, u[0] * N.x + u[1] * N.y)
    origins[root] = P0

    # massless segment ends
    ends: dict[str, Point] = {}
    for m in model.massless_segments:
        mid = seg_point(m.on, model.segments[m.on].points[m.at], f"mid_{_safe(m.name)}")
        if model.massless_driven(m, variant):
            E = ReferenceFrame(f"E_{_safe(m.name)}")
            E.orient_axis(frames[m.on], frames[m.on].z, ch[f"orientation:{m.name}"])
            L = ch[f"length:{m.name}"]
            ends[f"{m.name}.{m.ends[0]}"] = locate(mid, f"{_safe(m.name)}_{m.ends[0]}", -(L / 2) * E.x)
            ends[f"{m.name}.{m.ends[1]}"] = locate(mid, f"{_safe(m.name)}_{m.ends[1]}", (L / 2) * E.x)
        else:
            ends[f"{m.name}.{m.ends[0]}"] = mid
            ends[f"{m.name}.{m.ends[1]}"] = mid

    # the tree of joints, parent first
    for j in model.joints:
        Fp = frames[j.parent]
        Fc = ReferenceFrame(f"F_{_safe(j.child)}")
        Fc.orient_axis(Fp, Fp.z, ch[f"angle:{j.name}"])
        frames[j.child] = Fc
        if j.at in ends:
            origins[j.child] = ends[j.at]
        else:
            origins[j.child] = seg_point(j.parent, model.segments[j.parent].points[j.at], f"P_{_safe(j.child)}")

    bodies = []
    loads = []
    wob_of = {wm.segment: wm for wm in model.wobbling_masses}
    wob_points: dict[str, Point] = {}
    attach_points: dict[str, Point] = {}
    k = 3
    for wm in model.wobbling_masses:
        W = O.locatenew(f"W_{_safe(wm.name)}", q[k] * N.x + q[k + 1] * N.y)
        W.set_vel(N, u[k] * N.x + u[k + 1] * N.y)
        wob_points[wm.name] = W
        k += 2

    for name in model.segment_order():
        seg = model.segments[name]
        F = frames[name]
        m_seg = seg.mass_kg * perturb.get(f"mass:{name}", 1.0)
        I_seg = seg.inertia_kg_m2 * perturb.get(f"inertia:{name}", 1.0)
        if name in wob_of:
            wm = wob_of[name]
            split = wobbling_split(replace(seg, mass_kg=m_seg, inertia_kg_m2=I_seg), wm)
            mf, cf, If = split["fixed_mass_kg"], split["fixed_com_m"], split["fixed_inertia_kg_m2"]
            mw, aw = split["wobbling_mass_kg"], split["attachment_m"]
            Iw = split["wobbling_inertia_kg_m2"] * perturb.get(f"wobbling_inertia:{wm.name}", 1.0)
        else:
            wm = None
            mf, cf, If = m_seg, seg.com_m, I_seg
        C = seg_point(name, cf, f"C_{_safe(name)}")
        if name == root and f"length:{root}" in ch:
            # dumbbell: exact I(t) omega angular momentum (module docstring)
            I_rot = If + (Iw if wm is not None else 0.0)
            kk = math.sqrt(I_rot / mf) * scale
            for sign, tag in ((1, "a"), (-1, "b")):
                D = locate(C, f"D{tag}_{_safe(name)}", sign * kk * F.x)
                bodies.append(Particle(f"dumbbell_{tag}_{_safe(name)}", D, mf / 2))
                loads.append((D, -(mf / 2) * g * N.y))
        else:
            bodies.append(RigidBody(f"B_{_safe(name)}", C, F, mf, (inertia(F, 0, 0, If), C)))
            loads.append((C, -mf * g * N.y))
            if wm is not None:
                W = wob_points[wm.name]
                bodies.append(RigidBody(f"Irot_{_safe(wm.name)}", W, F, 0, (inertia(F, 0, 0, Iw), W)))
        if wm is not None:
            W = wob_points[wm.name]
            bodies.append(Particle(f"P_{_safe(wm.name)}", W, mw))
            loads.append((W, -mw * g * N.y))
            attach_points[wm.name] = seg_point(name, aw, f"A_{_safe(wm.name)}")

    point_names: list[str] = []
    point_objs: list[Point] = []
    force_names: list[str] = []
    force_syms: list[sp.Symbol] = []

    def force_symbols(tag: str):
        fx, fy = sp.symbols(f"F_{_safe(tag)}_x F_{_safe(tag)}_y")
        force_names.append(tag)
        force_syms.extend([fx, fy])
        return fx * N.x + fy * N.y

    for c in model.contact_points:
        P = seg_point(c.segment, model.segments[c.segment].points[c.point], f"contact_{_safe(c.name)}")
        point_names.append(f"contact:{c.name}")
        point_objs.append(P)
        loads.append((P, force_symbols(f"contact:{c.name}")))
    for wm in model.wobbling_masses:
        A = attach_points[wm.name]
        point_names.append(f"attachment:{wm.name}")
        point_objs.append(A)
        Fv = force_symbols(f"wobbling:{wm.name}")
        loads.append((wob_points[wm.name], Fv))
        loads.append((_material_point_at(N, A, frames[wm.segment], wob_points[wm.name], f"AW_{_safe(wm.name)}"), -Fv))
    if model.implement is not None:
        imp = model.implement
        H = seg_point(imp.segment, model.segments[imp.segment].points[imp.point], "hand_point")
        point_names.append("implement")
        point_objs.append(H)
        B = O.locatenew("ball", q[-2] * N.x + q[-1] * N.y)
        B.set_vel(N, u[-2] * N.x + u[-1] * N.y)
        bodies.append(Particle("ball", B, imp.mass_kg))
        loads.append((B, -imp.mass_kg * g * N.y))
        Fb = force_symbols("implement")
        loads.append((B, Fb))
        loads.append((_material_point_at(N, H, frames[imp.segment], B, "hand_at_ball"), -Fb))

    kane = KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=[qi.diff(t) - ui for qi, ui in zip(q, u)])
    kane.kanes_equations(bodies, loads)
    MM = kane.mass_matrix
    ff = kane.forcing

    # replace the channels and their derivatives, then q and u, by plain symbols
    c0 = sp.symbols([f"c0_{i}" for i in range(len(channels))]) if channels else []
    c1 = sp.symbols([f"c1_{i}" for i in range(len(channels))]) if channels else []
    c2 = sp.symbols([f"c2_{i}" for i in range(len(channels))]) if channels else []
    qs = sp.symbols([f"q{i}" for i in range(len(q))])
    us = sp.symbols([f"u{i}" for i in range(len(u))])
    rep2 = {ch[c].diff(t, 2): c2[i] for i, c in enumerate(channels)}
    rep2.update({ui.diff(t): sp.Symbol(f"ud{i}") for i, ui in enumerate(u)})
    rep1 = {ch[c].diff(t): c1[i] for i, c in enumerate(channels)}
    rep1.update(qd_u)
    rep0 = {ch[c]: c0[i] for i, c in enumerate(channels)}
    rep0.update({qi: qs[i] for i, qi in enumerate(q)})
    rep0.update({ui: us[i] for i, ui in enumerate(u)})

    def plain(expr):
        expr = expr.xreplace(rep2).xreplace(rep1).xreplace(rep0)
        return expr

    MMp = plain(MM)
    ffp = plain(ff)
    leftover = (MMp.free_symbols | ffp.free_symbols) - set(qs) - set(us) - set(c0) - set(c1) - set(c2) - set(force_syms)
    if leftover or MMp.atoms(sp.Derivative) or ffp.atoms(sp.Derivative) or MMp.atoms(sp.core.function.AppliedUndef) \
            or ffp.atoms(sp.core.function.AppliedUndef):
        raise RuntimeError(f"unexpected symbols left after substitution: {leftover}")

    kin_rows = []
    for P in point_objs:
        p = P.pos_from(O).to_matrix(N)
        v = P.vel(N).to_matrix(N)
        kin_rows += [p[0], p[1], v[0], v[1]]
    kin = plain(sp.Matrix(kin_rows))
    hosts = [wm.segment for wm in model.wobbling_masses]
    hosts += [model.implement.segment] if model.implement is not None else []
    host_rates = plain(sp.Matrix([frames[h].ang_vel_in(N).dot(N.z) for h in hosts] or [0]))

    mass_matrix = sp.lambdify([qs, c0], MMp, modules="numpy", cse=True)
    forcing = sp.lambdify([qs, us, c0, c1, c2, force_syms], ffp, modules="numpy", cse=True)
    kinematics = sp.lambdify([qs, us, c0, c1], kin, modules="numpy", cse=True)
    host_rates = sp.lambdify([qs, us, c0, c1], host_rates, modules="numpy", cse=True)
    return KaneReference(model=model, variant=variant, coordinates=tuple(names), channels=channels,
                         mass_matrix=mass_matrix, forcing=forcing, kinematics=kinematics, host_rates=host_rates,
                         point_names=tuple(point_names), force_names=tuple(force_names),
                         derivation_seconds=time.perf_counter() - start)
