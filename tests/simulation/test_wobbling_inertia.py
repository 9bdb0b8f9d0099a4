"""The wobbling split's moment of inertia, checked independently of ``wobbling_split``.

The engine and the Kane reference both take a segment's fixed part and its wobbling mass
from ``wobbling_split``, so a wrong parallel-axis term there would pass every comparison
between them. Here the split is checked against arithmetic done apart from it: a worked
example by hand, and, for every wobbling mass of the bundled models, the two parts'
moment of inertia about the segment's own origin (its proximal joint) summed point by
point from a rigid lamina of point masses built to have each part's mass, centre and
inertia, against the whole segment's about the same point.
"""

from __future__ import annotations

import numpy as np
import pytest

from anglesim.model.description import Segment, WobblingMass, bundled_model_path, load_model, wobbling_split


def test_a_worked_example_by_hand():
    # 10 kg, centre (0.20, 0), 0.5 kg m^2; 30 % wobbles, attached at (0.25, 0.01), with 30 % of the inertia.
    # By hand: m_w = 3, m_f = 7; c_f = ((2.0 - 0.75) / 7, -0.03 / 7) = (0.178571.., -0.0042857..);
    # I_w = 0.15; |a - c|^2 = 0.05^2 + 0.01^2 = 0.0026; |c_f - c|^2 = (0.15 / 7)^2 + (0.03 / 7)^2 = 0.0234 / 49;
    # I_f = 0.5 - 0.15 - 3 (0.0026) - 7 (0.0234 / 49) = 0.3422 - 0.0234 / 7 = 0.33885714...
    segment = Segment("thigh", 10.0, (0.20, 0.0), 0.5, 0.45)
    wobbling = WobblingMass("thigh_wobble", "thigh", 0.3, "legs", attachment_m=(0.25, 0.01))
    split = wobbling_split(segment, wobbling)
    assert split["wobbling_mass_kg"] == pytest.approx(3.0, rel=1e-15)
    assert split["fixed_mass_kg"] == pytest.approx(7.0, rel=1e-15)
    assert split["fixed_com_m"] == pytest.approx((1.25 / 7, -0.03 / 7), rel=1e-14)
    assert split["wobbling_inertia_kg_m2"] == pytest.approx(0.15, rel=1e-14)
    assert split["fixed_inertia_kg_m2"] == pytest.approx(0.3422 - 0.0234 / 7, rel=1e-13)


def _lamina(mass: float, centre: np.ndarray, inertia: float) -> tuple[np.ndarray, np.ndarray]:
    """Four equal point masses on a cross about ``centre`` whose moment of inertia about
    ``centre`` is ``inertia``: arm r with 4 (m/4) r^2 = I."""
    r = np.sqrt(inertia / mass)
    offsets = np.array([[r, 0.0], [-r, 0.0], [0.0, r], [0.0, -r]])
    return np.full(4, mass / 4), centre + offsets


def _about(point: np.ndarray, masses: np.ndarray, positions: np.ndarray) -> float:
    return float(np.sum(masses * np.sum((positions - point) ** 2, axis=1)))


MODELS = sorted(p.stem for p in bundled_model_path().parent.glob("*.toml"))


@pytest.mark.parametrize("name", MODELS)
def test_the_two_parts_have_the_segments_inertia_about_its_joint(name):
    model = load_model(bundled_model_path().parent / f"{name}.toml")
    if not model.wobbling_masses:
        pytest.skip(f"{name} has no wobbling mass")
    origin = np.zeros(2)  # the segment frame's origin: its proximal joint centre
    for w in model.wobbling_masses:
        seg = model.segments[w.segment]
        split = wobbling_split(seg, w)
        assert split["fixed_inertia_kg_m2"] > 0 and split["wobbling_inertia_kg_m2"] > 0, w.name
        fixed = _lamina(split["fixed_mass_kg"], np.asarray(split["fixed_com_m"]), split["fixed_inertia_kg_m2"])
        wobbling = _lamina(split["wobbling_mass_kg"], np.asarray(split["attachment_m"]),
                           split["wobbling_inertia_kg_m2"])
        masses = np.concatenate([fixed[0], wobbling[0]])
        positions = np.concatenate([fixed[1], wobbling[1]])
        whole = _lamina(seg.mass_kg, np.asarray(seg.com_m), seg.inertia_kg_m2)
        assert masses.sum() == pytest.approx(seg.mass_kg, rel=1e-12), w.name
        np.testing.assert_allclose(masses @ positions / masses.sum(), seg.com_m, atol=1e-12)
        # about the joint, not the centre: a wrong parallel-axis term shows under either
        assert _about(origin, masses, positions) == pytest.approx(_about(origin, *whole), rel=1e-12), w.name
        assert _about(np.asarray(seg.com_m), masses, positions) == pytest.approx(seg.inertia_kg_m2, rel=1e-12)
        fraction = w.fraction if w.inertia_fraction is None else w.inertia_fraction
        assert split["wobbling_inertia_kg_m2"] == pytest.approx(fraction * seg.inertia_kg_m2, rel=1e-14)
