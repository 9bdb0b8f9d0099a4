"""The two-segment trunk model (issue 19, item 1): the one-piece trunk split at the lumbar
joint, its parameters from the same Yeadon solids, and the same physics checks as the
paper's model (Newton, energy with the drive's work, the inverse dynamics closing)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.recording.trunk import TWO_SEGMENT_TRUNK, two_segment_trunk_model
from anglesim.simulation import mechanics
from anglesim.simulation.kinematics import shape
from anglesim.simulation.synthetic import RELEASE_S, synthetic_drive

from .conftest import conservative
from .test_physics import _simulator, newton_residual

VARIANTS = ("PM", "HM", "TM")


@pytest.fixture(scope="module")
def two_segment():
    return load_model(TWO_SEGMENT_TRUNK)


@pytest.fixture(scope="module")
def split_drive(two_segment):
    return synthetic_drive(two_segment)


def test_the_bundled_file_is_the_regenerated_model(two_segment):
    """The shipped file is what anglesim.recording.trunk makes of the bundled one-piece
    model and athlete, to the file's six significant digits."""
    made = two_segment_trunk_model()
    assert list(made.segments) == list(two_segment.segments)
    for name, seg in made.segments.items():
        other = two_segment.segments[name]
        assert other.mass_kg == pytest.approx(seg.mass_kg, rel=1e-5)
        assert other.inertia_kg_m2 == pytest.approx(seg.inertia_kg_m2, rel=1e-5)
        assert other.length_m == pytest.approx(seg.length_m, rel=1e-5)
    assert [(j.name, j.parent, j.child, j.at) for j in made.joints] == \
        [(j.name, j.parent, j.child, j.at) for j in two_segment.joints]


def test_the_pieces_add_up_to_the_one_piece_trunk(bowler, two_segment):
    """Standing straight (the pieces in line, as in Yeadon's zero posture) the pelvis and the
    thorax+head have the one-piece trunk's mass, mass centre, and moment of inertia about
    it (parallel axes), and its mid-hip, shoulder and head-top points; to the files' six
    significant digits (relative 1e-5)."""
    trunk = bowler.segments["trunk"]
    lower, upper = two_segment.segments["lower_trunk"], two_segment.segments["upper_trunk"]
    assert two_segment.joint_of("lower_trunk").at == "lumbar" and upper.points["lumbar"] == (0.0, 0.0)
    pelvis = lower.length_m
    # positions along the one-piece axis, from the mid-hip (the pelvis's frame points down)
    lower_c, upper_c = pelvis - lower.com_m[0], pelvis + upper.com_m[0]
    mass = lower.mass_kg + upper.mass_kg
    com = (lower.mass_kg * lower_c + upper.mass_kg * upper_c) / mass
    inertia = (lower.inertia_kg_m2 + lower.mass_kg * (lower_c - com) ** 2
               + upper.inertia_kg_m2 + upper.mass_kg * (upper_c - com) ** 2)
    assert mass == pytest.approx(trunk.mass_kg, rel=1e-5)
    assert com == pytest.approx(trunk.com_m[0], rel=1e-5)
    assert inertia == pytest.approx(trunk.inertia_kg_m2, rel=1e-5)
    assert lower.points["hip_mid"][0] == pytest.approx(pelvis)
    assert pelvis + upper.points["shoulder_mid"][0] == pytest.approx(trunk.points["shoulder_mid"][0], rel=1e-5)
    assert pelvis + upper.length_m == pytest.approx(trunk.length_m, rel=1e-5)
    assert two_segment.athlete_mass_kg == pytest.approx(bowler.athlete_mass_kg, rel=1e-5)
    # the wobbling masses: the one-piece trunk's fraction of each piece, so they add to its
    wobbling = {w.segment: w.fraction for w in two_segment.wobbling_masses}
    one_piece = next(w.fraction for w in bowler.wobbling_masses if w.segment == "trunk")
    assert wobbling["lower_trunk"] * lower.mass_kg + wobbling["upper_trunk"] * upper.mass_kg == \
        pytest.approx(one_piece * trunk.mass_kg, rel=1e-5)


def test_the_hips_sit_on_the_pelvis_and_the_shoulders_on_the_thorax(two_segment, split_drive):
    """In HM the hip centres turn with the pelvis (their massless segment's orientation is
    relative to it) and lie the driven half-length either side of the mid-hip."""
    t = np.linspace(0.0, 0.15, 7)
    sh = shape(two_segment, "TM", split_drive, t)
    ch = split_drive.evaluate(t)
    hip_mid = sh.segment_points["lower_trunk"]["hip_mid"][0]
    child = {j.at: j.child for j in two_segment.joints}
    left = sh.origins[child["pelvis.left"]][0]
    right = sh.origins[child["pelvis.right"]][0]
    np.testing.assert_allclose(0.5 * (left + right), hip_mid, atol=1e-12)
    direction = sh.angles["lower_trunk"][0] + ch["orientation:pelvis"][0]
    expected = np.stack([np.cos(direction), np.sin(direction)], -1) * ch["length:pelvis"][0][:, None]
    np.testing.assert_allclose(left - right, expected, atol=1e-12)
    shoulder_mid = sh.segment_points["upper_trunk"]["shoulder_mid"][0]
    ls, rs = sh.origins[child["shoulder_girdle.left"]][0], sh.origins[child["shoulder_girdle.right"]][0]
    np.testing.assert_allclose(0.5 * (ls + rs), shoulder_mid, atol=1e-12)
    # the scored line runs from the mid-hip to the head top, not along the root
    head = sh.segment_points["upper_trunk"]["head_top"][0]
    d = head - hip_mid
    np.testing.assert_allclose(sh.trunk_line_angle, np.arctan2(d[:, 1], d[:, 0]), atol=1e-12)
    assert np.abs(sh.trunk_line_angle).max() > math.radians(1.0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_newton_for_the_whole_system(two_segment, split_drive, variant):
    """External force = d(momentum)/dt to 0.5 % of peak vertical force, as for the paper's
    model (tests/simulation/test_physics.py gives the tolerance's reasoning)."""
    shared = paper_parameters(variant)
    sim = _simulator(two_segment, split_drive, variant, shared, rate_hz=10000.0)
    r = sim.run(shared, {"ball_release_time": RELEASE_S})
    assert r.success
    error, peak, _ = newton_residual(sim, r, two_segment.gravity_m_per_s2)
    assert peak > 3 * two_segment.athlete_mass_kg * 9.81
    assert np.all(error < 0.005 * peak), f"worst {error.max():.1f} N at t = {r.time_s[error.argmax()]:.4f} s"


@pytest.mark.parametrize("variant", VARIANTS)
def test_energy_change_equals_the_work_of_the_drive(two_segment, split_drive, variant):
    """Dampers and contact off: the energy changes by the work of the joint moments (the
    lumbar's included), the massless segments' forces on their moving hosts and (TM) the
    thorax's length change, to 0.1 % of the largest kinetic energy (as for the paper's model)."""
    model, shared = conservative(two_segment, paper_parameters(variant))
    sim = _simulator(model, split_drive, variant, shared, clearance_m=3.0, rate_hz=3000.0, max_step_s=2e-5)
    r = sim.run(shared, {"ball_release_time": math.inf})
    assert r.success
    energy = mechanics.mechanical_energy(sim, r, shared)
    loads = mechanics.joint_loads(sim, r)
    power = sum(loads.power_W.values()) + loads.deformation_power_W
    work = cumulative_simpson(power, x=r.time_s, initial=0.0)
    change = energy["total"] - energy["total"][0]
    scale = energy["kinetic"].max()
    assert np.abs(work).max() > 0.2 * scale
    assert np.abs(cumulative_simpson(loads.power_W["lumbar"], x=r.time_s)).max() > 1e-3 * scale
    assert np.max(np.abs(change - work)) < 1e-3 * scale


def test_inverse_dynamics_closes_at_the_root(two_segment, split_drive):
    """No force or moment left at the root (to rounding), the lumbar joint between."""
    shared = paper_parameters("TM")
    sim = _simulator(two_segment, split_drive, "TM", shared)
    r = sim.run(shared, {"ball_release_time": RELEASE_S})
    loads = mechanics.joint_loads(sim, r)
    peak = np.max(r.grf_N[:, 1])
    assert np.abs(loads.root_residual_force_N).max() < 1e-9 * peak
    assert np.abs(loads.root_residual_moment_Nm).max() < 1e-9 * peak
    assert np.abs(loads.moment_Nm["lumbar"]).max() > 10.0
