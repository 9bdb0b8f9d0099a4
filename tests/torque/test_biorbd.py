"""Independent checks with biorbd (a test-only dependency): its Gauss3p actuator against our
generator, and the bowler's planar tree, written as a .bioMod, against our mass matrix and
forward dynamics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anglesim.model.description import load_model, wobbling_split
from anglesim.model.drive import FunctionDrive
from anglesim.model.strength import GENERATOR_COLUMNS, Generator
from anglesim.simulation import multibody
from anglesim.simulation.generators import maximum_voluntary_torque
from anglesim.simulation.tree import compile_tree, tree_table, with_drive

biorbd = pytest.importorskip("biorbd")

GEN = Generator(T0_N_m=290.0, Tmax_N_m=406.0, omega_max_rad_per_s=25.0, omega_c_rad_per_s=6.25, amin=0.8,
                omega_r_rad_per_s=1.0, omega_1_rad_per_s=-0.5, theta_opt_rad=math.radians(-60.0),
                width_rad=math.radians(40.0))


def _actuator(direction: str, g: Generator) -> str:
    deg = math.degrees  # biorbd's Gauss3p reads angles and angular velocities in degrees
    return f"""actuator seg
    type Gauss3p
    dof RotZ
    direction {direction}
    Tmax {g.Tmax_N_m!r}
    T0 {g.T0_N_m!r}
    wmax {deg(g.omega_max_rad_per_s)!r}
    wc {deg(g.omega_c_rad_per_s)!r}
    amin {g.amin!r}
    wr {deg(g.omega_r_rad_per_s)!r}
    w1 {deg(g.omega_1_rad_per_s)!r}
    r {deg(g.width_rad)!r}
    qopt {deg(g.theta_opt_rad)!r}
endactuator
"""


def test_gauss3p_actuator_matches_our_generator_on_a_grid(tmp_path):
    path = tmp_path / "g3p.bioMod"
    path.write_text("version 4\ngravity 0 -9.81 0\nsegment seg\n    rotations z\n    mass 1\n"
                    "    inertia\n        1 0 0\n        0 1 0\n        0 0 1\n    com 0 0 0\nendsegment\n"
                    + _actuator("positive", GEN) + _actuator("negative", GEN))
    model = biorbd.Model(str(path))
    row = GEN.row()
    worst = 0.0
    for q in np.linspace(GEN.theta_opt_rad - 2 * GEN.width_rad, GEN.theta_opt_rad + 2 * GEN.width_rad, 9):
        for qd in np.linspace(-20.0, 20.0, 17):
            extensor = model.torque(np.array([1.0]), np.array([q]), np.array([qd])).to_array()[0]
            flexor = -model.torque(np.array([-1.0]), np.array([q]), np.array([qd])).to_array()[0]
            # the flexor shortens while the angle falls: its concentric velocity is -qd
            ours = maximum_voluntary_torque(q, qd, row), maximum_voluntary_torque(q, -qd, row)
            worst = max(worst, abs(extensor - ours[0]) / GEN.T0_N_m, abs(flexor - ours[1]) / GEN.T0_N_m)
    assert worst < 1e-12


def _biomod(model, layout, angles) -> str:
    """The PM variant's tree as a .bioMod: the root free in the plane (x, y, rotation z), each
    torque-driven joint a rotation about z, each prescribed joint fixed at ``angles``."""
    wobbling_of = {w.segment: w for w in model.wobbling_masses}
    lines = ["version 4", "gravity 0 -9.81 0", ""]
    for name in model.segment_order():
        seg = model.segments[name]
        if name in wobbling_of:
            split = wobbling_split(seg, wobbling_of[name])
            mass, com = split["fixed_mass_kg"], split["fixed_com_m"]
            inertia = split["fixed_inertia_kg_m2"] + split["wobbling_inertia_kg_m2"]
        else:
            mass, com, inertia = seg.mass_kg, seg.com_m, seg.inertia_kg_m2
        lines.append(f"segment {name}")
        if name == model.root:
            lines += ["    translations xy", "    rotations z"]
        else:
            joint = model.joint_of(name)
            if "." in joint.at:  # a massless segment's end: of zero length in PM, at its mid-point
                m = next(x for x in model.massless_segments if joint.at.startswith(x.name + "."))
                at = model.segments[m.on].points[m.at]
            else:
                at = model.segments[joint.parent].points[joint.at]
            turn = 0.0 if joint.drive == "torque" else angles[joint.name]
            lines += [f"    parent {joint.parent}", "    RTinMatrix 0", f"    RT 0 0 {turn!r} xyz {at[0]!r} {at[1]!r} 0"]
            if joint.drive == "torque":
                lines.append("    rotations z")
        lines += [f"    mass {mass!r}", "    inertia", f"        {inertia!r} 0 0", f"        0 {inertia!r} 0",
                  f"        0 0 {inertia!r}", f"    com {com[0]!r} {com[1]!r} 0", "endsegment", ""]
    return "\n".join(lines)


@pytest.mark.parametrize("free", [None, ["left_hip", "left_knee", "left_ankle", "right_shoulder", "right_elbow"]])
def test_mass_matrix_and_forward_dynamics_match_biorbd(tmp_path, free):
    rng = np.random.default_rng(7)
    base = load_model()
    model = with_drive(base, free or [j.name for j in base.joints])
    layout = compile_tree(model, "PM")
    angles = {j.name: float(rng.uniform(-1.0, 1.0)) for j in model.joints}
    # prescribed joints held at constant angles (what a fixed .bioMod joint is)
    drive = FunctionDrive({f"angle:{j}": (lambda a: lambda t: (np.full_like(t, a), 0 * t, 0 * t))(a)
                           for j, a in angles.items()}, 0.0, 1.0)
    nq = layout.n_coordinates
    torques = rng.uniform(-100.0, 100.0, nq - 3)
    table = tree_table(model, "PM", layout, drive, np.array([0.0, 0.5]))
    table = np.ascontiguousarray(np.hstack([table, np.tile(torques, (2, 1))]))
    path = tmp_path / "bowler.bioMod"
    path.write_text(_biomod(model, layout, angles))
    bio = biorbd.Model(str(path))
    assert bio.nbQ() == nq
    nc, nw = len(model.contact_points), len(model.wobbling_masses)
    data = multibody.TreeData(table, np.zeros((nc, 5)), np.zeros((nw, 2)), np.zeros(3),
                              np.zeros((0, GENERATOR_COLUMNS)), np.ones(nq - 3), np.zeros(0), np.zeros((0, 1, 3)),
                              np.zeros(0, dtype=np.int64), np.zeros(2), table.shape[1] - (nq - 3))
    for _ in range(3):
        q = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi, nq - 2)]
        qd = rng.uniform(-5.0, 5.0, nq)
        y = np.zeros(2 * nq + 4 * (nw + 1) + multibody.WORK_STATES)
        y[:nq], y[nq:2 * nq] = q, qd
        m_ours, qdd_ours = np.empty((nq, nq)), np.empty(nq)
        multibody.tree_dynamics(layout.tree, data, table[0], 0.0, y, m_ours, qdd_ours)
        m_bio = bio.massMatrix(q).to_array()
        qdd_bio = bio.ForwardDynamics(q, qd, np.r_[0.0, 0.0, 0.0, torques]).to_array()
        assert np.abs(m_ours - m_bio).max() < 1e-9 * np.abs(m_bio).max()
        assert np.abs(qdd_ours - qdd_bio).max() < 1e-9 * np.abs(qdd_bio).max()
