"""A synthetic front-foot-contact phase built from formulas, for tests and benchmarks.

Each joint follows a smooth quintic transition (plus, for the front knee, a flexion bump)
between postures typical of a right-arm fast bowler's front-foot-contact phase: front
leg planted ahead with the knee nearly straight, flexing a little and extending; the
bowling arm circumducting from behind the body to just past vertical over about 0.11 s;
the non-bowling arm pulling down; the back leg swinging through; pelvis and shoulder
projections closing (the shoulders through front-on, hence a sign change). Magnitudes
are of the order reported for elite bowlers (Worthington, King & Ranson 2013) but the
trial is not a recording: the recorded trials are the 3D reference bowler's
(``anglesim.reference``). Its derivatives are exact, which the physics tests need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from anglesim.model.description import ModelDescription
from anglesim.model.drive import FunctionDrive, Triple
from anglesim.model.parameters import L0, parameter_schema
from anglesim.model.trial import InitialConditions, RecordedTrial, TrialValues
from anglesim.simulation.kinematics import shape
from anglesim.simulation.simulate import SimulationResult, Simulator

PHASE_S = 0.15
RELEASE_S = 0.11


@dataclass(frozen=True)
class transition:
    """``q0`` before ``t0``, ``q1`` after ``t1``, a quintic smoothstep between (C2).

    A small class rather than a closure so that drives built from it can be pickled and
    sent to worker processes.
    """

    q0: float
    q1: float
    t0: float
    t1: float

    def __call__(self, t: np.ndarray) -> Triple:
        d = self.t1 - self.t0
        s = np.clip((t - self.t0) / d, 0.0, 1.0)
        inside = (t > self.t0) & (t < self.t1)
        dq = self.q1 - self.q0
        value = self.q0 + dq * (10 * s**3 - 15 * s**4 + 6 * s**5)
        rate = np.where(inside, dq * (30 * s**2 - 60 * s**3 + 30 * s**4) / d, 0.0)
        accel = np.where(inside, dq * (60 * s - 180 * s**2 + 120 * s**3) / d**2, 0.0)
        return value, rate, accel


@dataclass(frozen=True)
class with_bump:
    """``base`` plus ``amplitude * sin^4`` over ``[t0, t1]``.

    The fourth power keeps the second derivative continuous at the bump's ends: a jump
    in a drive's acceleration would cost the integrator an order of accuracy.
    """

    base: transition
    amplitude: float
    t0: float
    t1: float

    def __call__(self, t: np.ndarray) -> Triple:
        q, qd, qdd = self.base(t)
        inside = (t > self.t0) & (t < self.t1)
        w = math.pi / (self.t1 - self.t0)
        s = np.where(inside, w * (t - self.t0), 0.0)
        sn, cs = np.sin(s), np.cos(s)
        a = self.amplitude
        return (q + a * sn**4, qd + np.where(inside, 4 * a * w * sn**3 * cs, 0.0),
                qdd + np.where(inside, a * w * w * (12 * sn**2 * cs**2 - 4 * sn**4), 0.0))


@dataclass(frozen=True)
class less:
    """``first - second`` of two channel functions (with their derivatives)."""

    first: object
    second: object

    def __call__(self, t: np.ndarray) -> Triple:
        a, b = self.first(t), self.second(t)
        return a[0] - b[0], a[1] - b[1], a[2] - b[2]


def _split_trunk(model: ModelDescription, f: dict) -> dict:
    """The one-piece phase's channels for a model whose trunk is split at a ``lumbar`` joint
    (anglesim.recording.trunk): the pelvis bends 10 deg against the thorax over the phase;
    whatever hangs from (or sits on) the pelvis is driven relative to it, so every limb keeps
    the one-piece phase's global orientation for the same thorax orientation."""
    lumbar = next(j for j in model.joints if j.name == "lumbar")
    spine = transition(math.radians(-175.0), math.radians(-185.0), 0.0, PHASE_S)
    f = dict(f, **{"angle:lumbar": spine})
    for j in model.joints:
        if j.parent == lumbar.child:
            f[f"angle:{j.name}"] = less(f[f"angle:{j.name}"], spine)
    for m in model.massless_segments:
        if m.on == lumbar.child and f"orientation:{m.name}" in f:
            f[f"orientation:{m.name}"] = less(f[f"orientation:{m.name}"], spine)
    root = model.segments[model.root]
    if root.driven_length:  # the thorax and head: the one-piece length less the pelvis's
        pelvis = model.segments[lumbar.child].length_m
        trunk = f.pop("length:trunk")
        f[f"length:{model.root}"] = transition(trunk.q0 - pelvis, trunk.q1 - pelvis, trunk.t0, trunk.t1)
    return f


def synthetic_drive(model: ModelDescription, speed_scale: float = 1.0) -> FunctionDrive:
    """The synthetic phase's drive for the bundled bowler (all channels of TM), or for its
    two-segment-trunk model (a ``lumbar`` joint; :func:`_split_trunk`).

    ``speed_scale`` scales the bowling arm's sweep, for trial-to-trial variation.
    """
    deg = math.radians
    T = PHASE_S
    f = {
        "angle:left_hip": transition(deg(-150), deg(-120), 0.0, T),  # the leg rotates over the planted foot
        "angle:right_hip": transition(deg(-230), deg(-150), 0.0, T),
        "angle:left_knee": with_bump(transition(deg(-5), deg(-2), 0.0, T), deg(-15), 0.0, 0.09),
        "angle:right_knee": transition(deg(-60), deg(-90), 0.0, T),
        "angle:left_ankle": transition(deg(55), deg(30), 0.0, T),
        "angle:right_ankle": transition(deg(75), deg(60), 0.0, T),
        "angle:left_mtp": transition(deg(20), deg(25), 0.0, T),
        "angle:right_mtp": transition(deg(40), deg(20), 0.0, T),
        "angle:left_shoulder": transition(deg(20), deg(-150), 0.0, T),
        "angle:right_shoulder": transition(deg(150), deg(150 - 160 * speed_scale), -0.01, RELEASE_S + 0.02),
        "angle:left_elbow": transition(deg(10), deg(60), 0.0, T),
        "angle:right_elbow": transition(deg(5), deg(0), 0.0, T),
        "angle:right_wrist": transition(deg(20), deg(-30), 0.04, RELEASE_S + 0.01),
        "length:pelvis": transition(0.16, 0.06, 0.0, T),
        "orientation:pelvis": transition(deg(-95), deg(-80), 0.0, T),
        "length:shoulder_girdle": transition(0.30, -0.15, 0.0, T),
        "orientation:shoulder_girdle": transition(deg(-90), deg(-80), 0.0, T),
        "length:trunk": transition(0.90, 0.84, 0.0, T),
    }
    if any(j.name == "lumbar" for j in model.joints):
        f = _split_trunk(model, f)
    missing = set(model.drive_channels("TM")) - set(f)
    if missing:
        raise ValueError(f"the synthetic phase has no channel for {', '.join(sorted(missing))}")
    return FunctionDrive(f, -0.01, T + 0.01)


def synthetic_initial_conditions(model: ModelDescription, variant: str, drive: FunctionDrive,
                                 natural_lengths: dict[str, float], clearance_m: float = 0.004,
                                 trunk_orientation_rad: float = math.radians(100.0)) -> InitialConditions:
    """Place the athlete so that the lowest contact point is ``clearance_m`` above touching.

    Approach velocity 4.5 m/s forward and 1.0 m/s down; the trunk rotating forward at
    5 rad/s (clockwise, hence negative).
    """
    sh = shape(model, variant, drive, np.array([0.0]))
    th = trunk_orientation_rad
    c, s = math.cos(th), math.sin(th)
    lowest = math.inf
    for cp in model.contact_points:
        p = sh.points[f"contact:{cp.name}"][0][0]
        height_rel_G = s * p[0] + c * p[1]
        lowest = min(lowest, height_rel_G - natural_lengths[cp.name])
    Gy = clearance_m - lowest
    # athlete mass centre relative to G at t0: wobbling masses sit at their attachments
    total = model.athlete_mass_kg
    d = np.zeros(2)
    for w in model.wobbling_masses:
        m = model.segments[w.segment].mass_kg * w.fraction
        d += m * sh.points[f"attachment:{w.name}"][0][0] / total
    com = np.array([0.0, Gy]) + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    return InitialConditions((float(com[0]), float(com[1])), (4.5, -1.0), th, -5.0)


def natural_lengths_of(model: ModelDescription, shared: dict[str, float]) -> dict[str, float]:
    """Each contact point's vertical-spring natural length in ``shared``, m, by point."""
    contact, _ = parameter_schema(model).arrays(shared)
    return {c.name: float(contact[i, L0]) for i, c in enumerate(model.contact_points)}


def synthetic_simulator(model: ModelDescription, variant: str, shared: dict[str, float],
                        output_interval_s: float = 1.0 / 300.0) -> Simulator:
    """The synthetic phase ready to simulate: the front foot lands 4 mm after the start
    (for the natural lengths of ``shared``), the ball leaves the hand at ``RELEASE_S``."""
    drive = synthetic_drive(model)
    natural = natural_lengths_of(model, shared)
    ic = synthetic_initial_conditions(model, variant, drive, natural)
    return Simulator(model, variant, drive, 0.0, PHASE_S, ic, output_interval_s,
                     defaults=TrialValues.starting_from(ic, RELEASE_S))


def recorded_from_simulation(sim: Simulator, result: SimulationResult, name: str, seed: int = 0,
                             force_noise_N: float = 15.0, angle_noise_rad: float = math.radians(0.2),
                             velocity_noise_m_per_s: float = 0.02) -> RecordedTrial:
    """A "recording" made by the engine itself: its histories plus recording-like noise.

    For fits whose true parameters are known (recovery tests). Noise: force plate
    ``force_noise_N`` (SD, N), trunk angle ``angle_noise_rad``, release velocities
    ``velocity_noise_m_per_s``; the initial conditions are the simulator's, exactly.
    """
    rng = np.random.default_rng(seed)
    t = result.time_s
    release = result.ball_release_time_s
    return RecordedTrial(
        name=name, source=f"simulation of {sim.model.name} {sim.variant}", drive=sim.drive, t_start=float(t[0]),
        t_end=float(t[-1]), frame_interval_s=sim.output_interval_s, initial=sim.initial, times_s=t.copy(),
        grf_N=result.grf_N + rng.normal(0.0, force_noise_N, result.grf_N.shape),
        trunk_orientation_rad=result.trunk_orientation_rad + rng.normal(0.0, angle_noise_rad, t.size),
        com_position_m=result.com_position_m.copy(), com_velocity_m_per_s=result.com_velocity_m_per_s.copy(),
        ball_release_time_s=float(release),
        ball_release_velocity_m_per_s=result.ball_release_velocity_m_per_s + rng.normal(0, velocity_noise_m_per_s, 2),
        com_velocity_at_release_m_per_s=result.com_velocity_at(release) + rng.normal(0, velocity_noise_m_per_s, 2),
        athlete_mass_kg=result.athlete_mass_kg, metadata={"synthetic": True, "seed": seed},
    )


def penalty_free_parameters(variant: str = "TM") -> dict[str, float]:
    """A shared parameter set under which the synthetic phase fires no penalty.

    The paper's Table 2 values with vertical foot springs three times as stiff and
    wobbling masses held firmly (s5 = 1e5 N/m³, d6 four times Table 2's): the synthetic
    technique lands harder than the study's bowler. For fits whose truth must be
    reachable without penalties (recovery tests).
    """
    from anglesim.model.parameters import paper_parameters

    p = paper_parameters(variant)
    for k in p:
        if k.endswith("vertical_stiffness"):
            p[k] *= 3.0
        elif k.endswith("wobbling_damping"):
            p[k] *= 4.0
        elif k.endswith("wobbling_stiffness"):
            p[k] = 1.0e5
    return p


def synthetic_recording(model: ModelDescription, index: int, variant: str = "TM") -> RecordedTrial:
    """Synthetic trial ``index`` (1, 2, ...): the engine's own simulation of the synthetic
    phase under :func:`penalty_free_parameters`, with trial-to-trial variation (bowling
    arm speed, approach velocity, release time) and recording-like noise seeded by the
    index. Its true parameters are known, which makes it the test bed of fits.
    """
    if index < 1:
        raise ValueError(f"synthetic trials are numbered from 1, not {index}")
    rng = np.random.default_rng(1000 + index)
    truth = penalty_free_parameters(variant)
    drive = synthetic_drive(model, speed_scale=1.0 + 0.05 * rng.uniform(-1, 1))
    natural = natural_lengths_of(model, truth)
    ic = synthetic_initial_conditions(model, variant, drive, natural)
    ic = InitialConditions(ic.com_position_m, (ic.com_velocity_m_per_s[0] + 0.3 * rng.uniform(-1, 1),
                                               ic.com_velocity_m_per_s[1] + 0.1 * rng.uniform(-1, 1)),
                           ic.trunk_orientation_rad, ic.trunk_angular_velocity_rad_per_s + 0.5 * rng.uniform(-1, 1))
    sim = Simulator(model, variant, drive, 0.0, PHASE_S, ic, 1.0 / 300.0)
    release = RELEASE_S + 0.004 * rng.uniform(-1, 1)
    result = sim.run(truth, {"ball_release_time": release})
    return recorded_from_simulation(sim, result, f"synthetic{index}", seed=index)
