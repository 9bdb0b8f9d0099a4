"""What follows from a simulated motion: net joint moments, energy, momentum, stick figures.

All of it is computed after the run, vectorised over the output samples, from the
state, its rate and the prescribed shape, by an inverse-dynamics recursion (Newton–Euler
from the distal segments to the root) that is independent of the forward equations: the
force and moment left over at the root (``root_residual``) is zero only if the forward
dynamics satisfied Newton's and Euler's laws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from anglesim.model.parameters import S1, S5
from anglesim.simulation.kinematics import Vec, cross, dot, perp
from anglesim.simulation.simulate import SimulationResult, Simulator


def _rotate(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], -1)


@dataclass(frozen=True)
class PointMotion:
    """Global position, velocity and acceleration of a point of the rigid part, (n, 2) each."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def point_motion(sim: Simulator, result: SimulationResult, relative_to_root_origin: Vec) -> PointMotion:
    """Global motion of a point given relative to the root origin in the root frame."""
    sh = sim.output_shape
    rho = [relative_to_root_origin[k] - sh.G[k] for k in range(3)]
    y, dy = result.state, result.state_rate
    at = sim.compiled.state
    th, w, alpha = y[:, at.root_orientation], y[:, [at.root_angular_velocity]], dy[:, [at.root_angular_velocity]]
    pos = y[:, at.root_position] + _rotate(th, rho[0])
    vel = y[:, at.root_velocity] + _rotate(th, rho[1] + w * perp(rho[0]))
    acc = dy[:, at.root_velocity] + _rotate(th, rho[2] + 2 * w * perp(rho[1]) + alpha * perp(rho[0]) - w * w * rho[0])
    return PointMotion(pos, vel, acc)


@dataclass(frozen=True)
class JointLoads:
    """Net joint loads the drive requires, from the parent onto the child's subtree.

    Attributes
    ----------
    moment_Nm : dict joint -> (n,)
    force_N : dict joint -> (n, 2), global
    power_W : dict joint -> (n,)
        The power the joint's drive delivers (moment times relative angular velocity,
        plus force times the joint centre's driven motion on a massless segment).
    deformation_power_W : (n,)
        Power of the root's driven length change (TM), zero otherwise.
    root_residual_force_N, root_residual_moment_Nm : (n, 2), (n,)
        What the recursion leaves at the root: zero for motion obeying Newton and Euler.
    """

    moment_Nm: dict[str, np.ndarray]
    force_N: dict[str, np.ndarray]
    power_W: dict[str, np.ndarray]
    deformation_power_W: np.ndarray
    root_residual_force_N: np.ndarray
    root_residual_moment_Nm: np.ndarray


def _external_forces(sim: Simulator, result: SimulationResult) -> dict[str, list[tuple[str, np.ndarray, np.ndarray]]]:
    """Per segment, the external forces on its rigid part: (shape point key, global point
    of action (n, 2), force (n, 2)).

    A wobbling mass's and the ball's reaction act where that body is (docs/model.md); the
    key names the attachment (or seat), from which the spring's stretch is measured.
    """
    model = sim.model
    sh = sim.output_shape
    out: dict[str, list[tuple[str, np.ndarray, np.ndarray]]] = {s: [] for s in model.segments}
    for c in model.contact_points:
        key = f"contact:{c.name}"
        at = point_motion(sim, result, tuple(v + G for v, G in zip(sh.points[key], sh.G))).position
        out[c.segment].append((key, at, result.contact_grf_N[c.name]))
    forces_on_wobbling = _wobbling_forces(sim, result)
    for j, w in enumerate(model.wobbling_masses):
        out[w.segment].append((f"attachment:{w.name}", result.state[:, sim.compiled.state.wobbling_position(j)],
                               -forces_on_wobbling[w.name]))
    if model.implement is not None:
        out[model.implement.segment].append(("implement", result.ball_position_m, -result.ball_force_N))
    return out


def _wobbling_forces(sim: Simulator, result: SimulationResult) -> dict[str, np.ndarray]:
    """The spring-damper force on each wobbling mass: its mass times its acceleration plus weight."""
    g = sim.model.gravity_m_per_s2
    out = {}
    for j, (w, m) in enumerate(zip(sim.model.wobbling_masses, sim.wobbling_mass)):
        acc = result.state_rate[:, sim.compiled.state.wobbling_velocity(j)]
        out[w.name] = m * (acc + np.array([0.0, g]))
    return out


def joint_loads(sim: Simulator, result: SimulationResult) -> JointLoads:
    """Net joint forces and moments by Newton–Euler from the leaves to the root."""
    model = sim.model
    sh = sim.output_shape
    g = np.array([0.0, model.gravity_m_per_s2])
    y, dy = result.state, result.state_rate
    at = sim.compiled.state
    th, w, alpha = y[:, at.root_orientation], y[:, at.root_angular_velocity], dy[:, at.root_angular_velocity]
    n = th.size
    ext = _external_forces(sim, result)
    # each point of the rigid part relative to the root origin (root frame)
    G_root = sh.G
    point_rel_root = {name: tuple(v[k] + G_root[k] for k in range(3)) for name, v in sh.points.items()}
    # per segment: required force and moment about the global origin, for its own body
    force_sum: dict[str, np.ndarray] = {}
    moment_sum: dict[str, np.ndarray] = {}
    omega: dict[str, np.ndarray] = {}
    for body in sh.bodies:
        motion = point_motion(sim, result, body.com)
        om = w + body.angle[1]
        al = alpha + body.angle[2]
        omega[body.segment] = om
        f = body.mass * (motion.acceleration + g)
        mo = body.inertia[0] * al + body.inertia[1] * om + cross(motion.position, f)
        for _, pos, fe in ext[body.segment]:
            f = f - fe
            mo = mo - cross(pos, fe)
        force_sum[body.segment] = f
        moment_sum[body.segment] = mo
    moment, force, power = {}, {}, {}
    origin_motion = {s: point_motion(sim, result, sh.origins[s]) for s in model.segments}
    ends_on_massless = {f"{m.name}.{e}" for m in model.massless_segments for e in m.ends}
    root_len = sh.lengths.get(f"length:{model.root}")
    for joint in reversed(model.joints):
        c = joint.child
        J = origin_motion[c].position
        F = force_sum[c]
        M = moment_sum[c] - cross(J, F)
        force[joint.name], moment[joint.name] = F, M
        p = M * (omega[c] - omega[joint.parent])
        if joint.at in ends_on_massless:
            # the joint centre is carried by the driven massless segment relative to its mid-point
            m = next(ms for ms in model.massless_segments if joint.at.startswith(ms.name + "."))
            mid = model.segments[m.on].points[m.at]
            mid_rate = np.zeros((n, 2))
            if m.on != model.root:
                # the host's material point under the joint centre, turning with the (rigid) host
                host = sh.origins[m.on]
                mid_rate = host[1] + sh.angles[m.on][1][:, None] * perp(sh.origins[c][0] - host[0])
            elif root_len is not None:
                mid_rate[:, 0] = mid[0] * root_len[1] / model.segments[model.root].length_m
            rel_rate = sh.origins[c][1] - mid_rate
            p = p + dot(F, _rotate(th, rel_rate))
        power[joint.name] = p
        force_sum[joint.parent] = force_sum[joint.parent] + F
        moment_sum[joint.parent] = moment_sum[joint.parent] + moment_sum[c]
    deformation = np.zeros(n)
    if root_len is not None:
        deformation = _root_deformation_power(sim, result, force, ext, point_rel_root, root_len)
    return JointLoads(moment, force, power, deformation, force_sum[model.root], moment_sum[model.root])


def _root_deformation_power(sim, result, joint_force, ext, point_rel_root, root_len) -> np.ndarray:
    """Power of the root's driven length change: ``-1/2 Idot omega^2`` less the work of the
    forces on it over the stretch velocity of their points relative to its mass centre."""
    model = sim.model
    sh = sim.output_shape
    root = model.segments[model.root]
    body = next(b for b in sh.bodies if b.segment == model.root)
    th = result.state[:, 2]
    omega = result.state[:, 5]
    L0 = root.length_m
    rate = root_len[1] / L0
    # the root body's nominal mass-centre along-coordinate (fixed part, if it wobbles)
    com_rel = body.com[0]  # root frame relative to the root origin, scaled
    com_along = com_rel[:, 0] / (root_len[0] / L0)

    def stretch_velocity(nominal_along: np.ndarray | float) -> np.ndarray:
        v = np.zeros((th.size, 2))
        v[:, 0] = (nominal_along - com_along) * rate
        return _rotate(th, v)

    p = -0.5 * body.inertia[1] * omega**2
    for key, _, fe in ext[model.root]:
        along = point_rel_root[key][0][:, 0] / (root_len[0] / L0)
        p = p - dot(fe, stretch_velocity(along))
    for joint in model.joints:
        if joint.parent != model.root:
            continue
        if any(joint.at.startswith(m.name + ".") for m in model.massless_segments):
            m = next(ms for ms in model.massless_segments if joint.at.startswith(ms.name + "."))
            along = model.segments[m.on].points[m.at][0]
        else:
            along = root.points[joint.at][0]
        # the child's joint force acts on the root (through a massless segment) at that point
        p = p + dot(joint_force[joint.name], stretch_velocity(along))
    return p


def mechanical_energy(sim: Simulator, result: SimulationResult, shared: Mapping[str, float]) -> dict[str, np.ndarray]:
    """Kinetic, gravitational and elastic energy of athlete and ball, J (each (n,)).

    Elastic: the wobbling springs (``s5 |v|^4 / 4``), the ball's spring while held
    (``s7 |u|^2 / 2``) and the foot's vertical springs (``s1 y^2 / 2`` in contact).
    """
    model = sim.model
    sh = sim.output_shape
    gy = model.gravity_m_per_s2
    y = result.state
    at = sim.compiled.state
    contact, wobbling = sim.compiled.engine_arrays(shared)
    kinetic = np.zeros(y.shape[0])
    potential = np.zeros(y.shape[0])
    for body in sh.bodies:
        motion = point_motion(sim, result, body.com)
        om = y[:, at.root_angular_velocity] + body.angle[1]
        kinetic += 0.5 * body.mass * dot(motion.velocity, motion.velocity)
        kinetic += 0.5 * body.inertia[0] * om**2
        potential += body.mass * gy * motion.position[:, 1]
    elastic = np.zeros(y.shape[0])
    for j, (w, m) in enumerate(zip(model.wobbling_masses, sim.wobbling_mass)):
        v = y[:, at.wobbling_velocity(j)]
        kinetic += 0.5 * m * dot(v, v)
        potential += m * gy * y[:, at.wobbling_position(j)][:, 1]
        r = np.linalg.norm(result.wobbling_displacement_m[w.name], axis=1)
        elastic += wobbling[j, S5] * r**4 / 4.0
    if model.implement is not None:
        vb = y[:, at.ball_velocity]
        kinetic += 0.5 * sim.ball_mass * dot(vb, vb)
        potential += sim.ball_mass * gy * y[:, at.ball_position][:, 1]
        hand = point_motion(sim, result, tuple(v + G for v, G in zip(sh.points["implement"], sh.G)))
        u = np.linalg.norm(y[:, at.ball_position] - hand.position, axis=1)
        held = result.time_s < result.ball_release_time_s
        elastic += np.where(held, 0.5 * sim.s7 * u**2, 0.0)
    for i, c in enumerate(model.contact_points):
        comp = result.contact_displacement_m[c.name][:, 1]
        elastic += np.where(result.in_contact[c.name], 0.5 * contact[i, S1] * comp**2, 0.0)
    return {"kinetic": kinetic, "gravitational": potential, "elastic": elastic,
            "total": kinetic + potential + elastic}


def system_momentum(sim: Simulator, result: SimulationResult) -> dict[str, np.ndarray]:
    """Linear momentum (n, 2) and angular momentum about the system mass centre (n,) of
    athlete and ball together, and that mass centre's position (n, 2)."""
    model = sim.model
    sh = sim.output_shape
    y = result.state
    at = sim.compiled.state
    masses, positions, velocities = [], [], []
    spin = np.zeros(y.shape[0])
    for body in sh.bodies:
        motion = point_motion(sim, result, body.com)
        masses.append(body.mass)
        positions.append(motion.position)
        velocities.append(motion.velocity)
        spin += body.inertia[0] * (y[:, at.root_angular_velocity] + body.angle[1])
    for j, m in enumerate(sim.wobbling_mass):
        masses.append(m)
        positions.append(y[:, at.wobbling_position(j)])
        velocities.append(y[:, at.wobbling_velocity(j)])
    if model.implement is not None:
        masses.append(sim.ball_mass)
        positions.append(y[:, at.ball_position])
        velocities.append(y[:, at.ball_velocity])
    total = sum(masses)
    C = sum(m * p for m, p in zip(masses, positions)) / total
    P = sum(m * v for m, v in zip(masses, velocities))
    Vc = P / total
    H = spin + sum(m * cross(p - C, v - Vc) for m, p, v in zip(masses, positions, velocities))
    return {"mass_centre": C, "linear": P, "angular": H, "mass": np.full(y.shape[0], total)}


def stick_figure(sim: Simulator, result: SimulationResult) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each segment's proximal and distal joint centres, global, (n, 2) each, for plots.

    The distal end is the segment's declared point farthest along its axis.
    """
    sh = sim.output_shape
    out = {}
    for name, seg in sim.model.segments.items():
        prox = point_motion(sim, result, sh.origins[name]).position
        far = max(seg.points, key=lambda p: seg.points[p][0]) if seg.points else None
        dist = point_motion(sim, result, sh.segment_points[name][far]).position if far else prox
        out[name] = (prox, dist)
    for m in sim.model.massless_segments:
        a, b = (f"{m.name}.{e}" for e in m.ends)
        children = {j.at: j.child for j in sim.model.joints}
        if a in children and b in children:
            out[m.name] = (point_motion(sim, result, sh.origins[children[a]]).position,
                           point_motion(sim, result, sh.origins[children[b]]).position)
    return out


def segment_angles_deg(sim: Simulator, result: SimulationResult) -> dict[str, np.ndarray]:
    """Each segment's orientation in the global frame, degrees (for tables and plots)."""
    th = result.state[:, 2]
    return {b.segment: np.degrees(th + b.angle[0]) for b in sim.output_shape.bodies}


def released_speed(v: np.ndarray) -> float:
    """Resultant of a velocity pair, m/s (NaN stays NaN)."""
    return float(math.hypot(v[0], v[1])) if np.all(np.isfinite(v)) else float("nan")
