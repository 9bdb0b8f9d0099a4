"""The engine's equations of motion against an independent Kane's-method derivation.

What is compared
    For each variant (PM, HM, TM) of the bundled fast bowler, at 8 random instants of
    the synthetic drive's range and 8 random states, the engine's
    ``anglesim.simulation.dynamics.accelerations`` against :mod:`.kane_reference`
    (a SymPy ``KanesMethod`` model built from docs/model.md and the model description
    only): the root (mid-hip) acceleration, the trunk angular acceleration, every
    wobbling mass's acceleration, the ball's acceleration, and every contact point's
    ground reaction force. The states cover the foot above and below the ground (each of
    the three contact points in contact in some state, a point that has touched and lifted
    off again, a contact whose vertical force is clipped at zero because the point moves
    up fast), wobbling masses displaced by 0.5-4 cm with relative velocities (and one
    at rest at its attachment, where Eq. 5's force is zero), the ball held (displaced
    with a relative velocity, and at rest at the hand) and released.

    A mass exactly at its attachment is compared only at rest relative to it: in the
    ``radial`` reading Eq. 5 and 6 are discontinuous at ``|v| = 0`` (the damping term ``d d|v|/dt v_hat`` has magnitude
    ``d |vdot.v_hat|`` however small ``|v|`` is, along a direction ``v`` decides), so a
    one-ulp difference between the two formulations' attachment points changes the force
    there by ``O(d |vdot|)``: neither answer is wrong, the law is singular.

Tolerance
    Each vector (or scalar) must agree to 1e-8 of its magnitude in the reference, with an
    absolute floor: ``|a_engine - a_ref| <= 1e-8 * max(|a_ref|, floor)``. The floors are
    the natural scales of each quantity: ``g`` for a linear acceleration, ``g / L_root``
    (g over the root's nominal length) for the angular one, and the athlete's weight
    for a contact force. They only matter where a quantity is near zero (a released
    ball's X acceleration, a contact point not touching: both sides then give exactly
    0), because the round-off of either formulation is of the order of double precision
    times the terms that cancel there, which are of the order of ``g`` (or of the body
    weight): the two independent formulations agree to about 1e-12 relative in
    practice, so 1e-8 leaves four orders of magnitude for round-off and still catches any
    modelling difference (a 1 % change of one wobbling mass's moment of inertia moves the
    trunk angular acceleration by about 1e-3 relative: see
    :func:`test_comparison_detects_a_perturbed_inertia`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from anglesim.model.description import load_model
from anglesim.model.parameters import paper_parameters
from anglesim.simulation.dynamics import PhysicalState, accelerations
from anglesim.simulation.synthetic import synthetic_drive

from .kane_reference import build_reference

RTOL = 1e-8
N_STATES = 8
VARIANTS = ("PM", "HM", "TM")

MODEL = load_model()
DRIVE = synthetic_drive(MODEL)
_REFERENCES: dict = {}


def reference(variant: str):
    """The lambdified Kane model of a variant, derived once per session."""
    if variant not in _REFERENCES:
        _REFERENCES[variant] = build_reference(MODEL, variant)
    return _REFERENCES[variant]


def random_states(ref, shared, rng, n=N_STATES):
    """``n`` pairs ``(t, PhysicalState)`` spanning the regimes listed in the module docstring."""
    model = MODEL
    contacts = [c.name for c in model.contact_points]
    out = []
    for i in range(n):
        t = float(rng.uniform(DRIVE.t_start, DRIVE.t_end))
        th = math.radians(100.0 + rng.uniform(-20.0, 20.0))
        w = float(rng.uniform(-10.0, 3.0))
        vel = np.array([4.5, -1.0]) + rng.uniform(-1.5, 1.5, 2)
        zeros = {wm.name: np.zeros(2) for wm in model.wobbling_masses}
        probe = PhysicalState(np.zeros(2), vel, th, w, zeros, zeros, np.zeros(2), np.zeros(2), True, {})
        pts = ref.point_states(DRIVE, t, probe)
        if i == 5:  # the contact point moves up at 10 m/s: Eq. 1's force is clipped at zero
            vel[1] += 10.0 - pts[f"contact:{contacts[i % len(contacts)]}"][1][1]
        # place the root so that one contact point (cycling) has the chosen compression
        rel = {c: pts[f"contact:{c}"][0][1] - shared[f"{c}.natural_length"] for c in contacts}
        if i % 4 == 3:  # airborne: the lowest point above touching
            y_rel, depth = min(rel.values()), rng.uniform(0.002, 0.03)
        else:
            y_rel, depth = rel[contacts[i % len(contacts)]], rng.uniform(-0.015, -0.001)
        root = np.array([rng.uniform(-1.0, 1.0), depth - y_rel])
        probe = PhysicalState(root, vel, th, w, zeros, zeros, np.zeros(2), np.zeros(2), True, {})
        pts = ref.point_states(DRIVE, t, probe)
        touch = {}
        for c in contacts:
            p = pts[f"contact:{c}"][0]
            if p[1] - shared[f"{c}.natural_length"] < 0.0:
                touch[c] = float(p[0] - rng.uniform(-0.02, 0.02))
            elif i % 3 == 1:
                touch[c] = float(p[0] - rng.uniform(-0.02, 0.02))  # touched, now lifted off
            else:
                touch[c] = math.nan
        wp, wv = {}, {}
        for k, wm in enumerate(model.wobbling_masses):
            a, va = pts[f"attachment:{wm.name}"]
            d = rng.normal(size=2)
            d *= rng.uniform(0.005, 0.04) / np.linalg.norm(d)
            dv = rng.uniform(-0.5, 0.5, 2)
            if i == 1 and k == 0:
                d, dv = np.zeros(2), np.zeros(2)  # at rest at the attachment (|v| = 0: no force)
            wp[wm.name] = a + d
            wv[wm.name] = va + dv
        h, vh = pts["implement"]
        held = i % 2 == 0 or i == 3
        bp = h + (np.zeros(2) if i == 3 else rng.uniform(-0.01, 0.01, 2))
        bv = vh + (np.zeros(2) if i == 3 else rng.uniform(-1.0, 1.0, 2))
        out.append((t, PhysicalState(root, vel, th, w, wp, wv, bp, bv, held, touch)))
    return out


def relative_errors(engine, ref):
    """``{quantity: |engine - ref| / max(|ref|, floor)}`` (module docstring)."""
    g = MODEL.gravity_m_per_s2
    floors = {"linear": g, "angular": g / MODEL.segments[MODEL.root].length_m,
              "force": MODEL.athlete_mass_kg * g}

    def rel(a, b, floor):
        a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
        assert a.shape == b.shape
        return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))

    out = {
        "root_acceleration": rel(engine["root_acceleration"], ref["root_acceleration"], floors["linear"]),
        "trunk_angular_acceleration": rel(engine["trunk_angular_acceleration"], ref["trunk_angular_acceleration"],
                                          floors["angular"]),
        "ball_acceleration": rel(engine["ball_acceleration"], ref["ball_acceleration"], floors["linear"]),
    }
    for wm in MODEL.wobbling_masses:
        out[f"wobbling_acceleration:{wm.name}"] = rel(engine["wobbling_acceleration"][wm.name],
                                                      ref["wobbling_acceleration"][wm.name], floors["linear"])
    for c in MODEL.contact_points:
        out[f"contact_force:{c.name}"] = rel(engine["contact_force"][c.name], ref["contact_force"][c.name],
                                             floors["force"])
    return out


def compare(variant, ref, seed, model=MODEL):
    shared = paper_parameters(variant)
    rng = np.random.default_rng(seed)
    worst = {}
    regimes = {"in_contact": set(), "clipped": 0, "lifted_off": 0, "airborne": 0, "held": 0, "released": 0}
    for t, state in random_states(ref, shared, rng):
        engine = accelerations(model, variant, DRIVE, t, state, shared)
        kane = ref.accelerations(DRIVE, t, state, shared)
        for name, e in relative_errors(engine, kane).items():
            worst[name] = max(worst.get(name, 0.0), e)
        pts = ref.point_states(DRIVE, t, state)
        below = False
        for c in MODEL.contact_points:
            y = pts[f"contact:{c.name}"][0][1] - shared[f"{c.name}.natural_length"]
            if y < 0:
                below = True
                if np.any(kane["contact_force"][c.name] != 0):
                    regimes["in_contact"].add(c.name)
                else:
                    regimes["clipped"] += 1
            elif math.isfinite(state.touch_x[c.name]):
                regimes["lifted_off"] += 1
        regimes["airborne"] += not below
        regimes["held" if state.ball_held else "released"] += 1
    return worst, regimes


@pytest.mark.parametrize("variant", VARIANTS)
def test_engine_accelerations_match_kane(variant):
    ref = reference(variant)
    worst, regimes = compare(variant, ref, seed=20190 + VARIANTS.index(variant))
    # the states exercise every regime of the laws
    assert regimes["in_contact"] == {c.name for c in MODEL.contact_points}, regimes
    assert regimes["clipped"] and regimes["lifted_off"] and regimes["airborne"], regimes
    assert regimes["held"] and regimes["released"], regimes
    bad = {k: v for k, v in worst.items() if not v <= RTOL}
    assert not bad, f"{variant}: engine and Kane reference differ (relative): {bad}"
    print(f"{variant}: max relative difference {max(worst.values()):.2e} ({max(worst, key=worst.get)})")


def test_engine_matches_kane_in_the_radial_reading():
    """The other reading of Eq. 5 and 6 (docs/model.md), on the same derivation: the
    laws are evaluated at run time on each side, from the model's ``law`` fields."""
    radial = dataclasses.replace(
        MODEL, wobbling_masses=tuple(dataclasses.replace(w, law="radial") for w in MODEL.wobbling_masses),
        implement=dataclasses.replace(MODEL.implement, law="radial"))
    ref = dataclasses.replace(reference("TM"), model=radial)
    worst, _ = compare("TM", ref, seed=20193, model=radial)
    bad = {k: v for k, v in worst.items() if not v <= RTOL}
    assert not bad, f"radial reading: engine and Kane reference differ (relative): {bad}"
    # and the readings differ: the comparison sees which one each side uses
    worst_mixed, _ = compare("TM", ref, seed=20193, model=MODEL)
    assert worst_mixed["ball_acceleration"] > 1e3 * RTOL, worst_mixed


def test_comparison_detects_a_perturbed_inertia():
    """The comparison can fail: a 1 % change of one wobbling mass's moment of inertia on the
    reference side puts the trunk angular acceleration far outside the tolerance."""
    wm = MODEL.wobbling_masses[0].name
    perturbed = build_reference(MODEL, "PM", perturb={f"wobbling_inertia:{wm}": 1.01})
    worst, _ = compare("PM", perturbed, seed=20190)
    assert worst["trunk_angular_acceleration"] > 1e3 * RTOL, worst
