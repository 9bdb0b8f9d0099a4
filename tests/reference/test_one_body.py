"""One body: the MuJoCo bowler and the recording's model take their segments from one
regrouping of yeadon's solids (:func:`anglesim.model.segments.segment_groups`).

The check that matters is the last: with the lumbar joint welded straight and the wobbling
masses welded at rest, the MuJoCo athlete *is* the recording's rigid landmark model, so the
landmark mass centre the analysis side computes from the simulated joint centres must be
the simulated athlete's own, frame by frame.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

yeadon = pytest.importorskip("yeadon")

from anglesim.model.segments import segment_groups  # noqa: E402
from anglesim.recording.inertia import planar_segments, whole_body_mass_centre  # noqa: E402
from anglesim.reference.athlete import bundled_measurements_path  # noqa: E402


@pytest.fixture(scope="module")
def human() -> object:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return yeadon.Human(str(bundled_measurements_path()))


def test_groups_are_yeadons_own_segments(human: object) -> None:
    """yeadon computes each of its segments' global mass centre and inertia itself; the
    groups that are whole yeadon segments must equal them (to rounding), the others add up."""
    g = segment_groups(human)
    for name, seg in (("pelvis", human.P), ("left_upper_arm", human.A1), ("right_thigh", human.K1),
                      ("left_forearm_hand", human.A2)):
        np.testing.assert_allclose(g[name].proximal + g[name].com_m, np.ravel(seg.center_of_mass), atol=1e-12)
        np.testing.assert_allclose(g[name].inertia_kg_m2, np.asarray(seg.inertia), atol=1e-12)
        assert g[name].mass_kg == pytest.approx(float(seg.mass), rel=1e-12)
    # the one-piece trunk is the pelvis and thorax + head together
    trunk, pel, tho = g["trunk"], g["pelvis"], g["thorax_head"]
    assert trunk.mass_kg == pytest.approx(pel.mass_kg + tho.mass_kg, rel=1e-12)
    both = (pel.mass_kg * (pel.proximal + pel.com_m) + tho.mass_kg * (tho.proximal + tho.com_m)) / trunk.mass_kg
    np.testing.assert_allclose(trunk.proximal + trunk.com_m, both, atol=1e-12)
    # the partition of the right-arm model leaves nothing out
    parts = ["trunk"] + [f"{s}_{k}" for s in ("left", "right")
                         for k in ("upper_arm", "forearm_hand", "thigh", "shank", "rearfoot", "forefoot")]
    assert sum(g[n].mass_kg for n in parts) == pytest.approx(float(human.mass), rel=1e-12)
    # a limb's mass centre is nearer its proximal (wider) end
    for name in ("left_thigh", "right_shank", "right_upper_arm", "right_forearm"):
        assert g[name].com_along_m < 0.5 * g[name].length_m


def test_mujoco_bodies_carry_the_groups_mass_properties(human: object) -> None:
    mujoco = pytest.importorskip("mujoco")
    from anglesim.reference.athlete import load_athlete
    from anglesim.reference.model import BodyVariant, build_mjcf

    g = segment_groups(human)
    ath = load_athlete()
    m = mujoco.MjModel.from_xml_string(build_mjcf(ath, 1e-4, BodyVariant(rigid_wobble=True))[0])
    for body, group in (("thigh_l", "left_thigh"), ("shank_r", "right_shank"), ("upperarm_r", "right_upper_arm"),
                        ("forearm_r", "right_forearm"), ("hand_r", "right_hand"), ("thorax", "thorax_head")):
        i = m.body(body).id
        kids = [i] + [j for j in range(m.nbody) if m.body_parentid[j] == i and m.body(j).name.endswith("_wob")]
        mass = sum(float(m.body_mass[j]) for j in kids)
        assert mass == pytest.approx(g[group].mass_kg, rel=1e-6)
        # the mass centre along the long axis (-z for a limb, +z for the thorax), m
        sign = 1.0 if body == "thorax" else -1.0
        assert sign * float(m.body_ipos[i][2]) == pytest.approx(g[group].com_along_m, abs=1e-6)


def _projected(markers: dict[str, np.ndarray], axes: tuple[int, int]) -> dict[str, np.ndarray]:
    names = {"head_top": "HEADTOP"}
    for side, s in (("left", "L"), ("right", "R")):
        for joint, label in (("toe", "TOE"), ("mtp", "MTP"), ("ankle", "AJC"), ("knee", "KJC"), ("hip", "HJC"),
                             ("shoulder", "SJC"), ("elbow", "EJC"), ("wrist", "WJC"), ("hand", "HND")):
            names[f"{side}_{joint}"] = f"{s}{label}"
    return {k: markers[v][:, list(axes)] for k, v in names.items()}


def test_locked_bowler_is_the_recordings_landmark_model() -> None:
    """The recording's landmark mass centre (anglesim.recording.inertia, the analysis side's
    planar segments applied to the simulated joint centres, projected onto the lab x-z and
    y-z planes, which linearity lets us combine) against MuJoCo's subtree mass centre, at
    every frame: < 1 mm and < 0.01 m/s (central differences of the difference at 300 Hz).
    What is left is the left wrist's servo, which holds the non-bowling hand straight on
    the forearm only to within its stiffness."""
    pytest.importorskip("mujoco")
    from anglesim.reference.build import HEEL_AIM_M
    from anglesim.reference.model import BodyVariant
    from anglesim.reference.recording import PLATE_CENTRE_M
    from anglesim.reference.simulate import simulate_trial
    from anglesim.reference.technique import TrialParameters

    r = simulate_trial(TrialParameters(), PLATE_CENTRE_M[:2] + HEEL_AIM_M, stop_after_release=0.012,
                       body=BodyVariant(lock_lumbar=True, rigid_wobble=True))
    assert r.wobble.shape[1] == 0 and not any(j.startswith("lumbar") for j in r.joint_names)
    segments = planar_segments(bundled_measurements_path())
    xz = whole_body_mass_centre(segments, _projected(r.markers, (0, 2)))
    yz = whole_body_mass_centre(segments, _projected(r.markers, (1, 2)))
    np.testing.assert_allclose(xz[:, 1], yz[:, 1], atol=1e-12)
    com = np.column_stack([xz[:, 0], yz[:, 0], xz[:, 1]])
    err = com - r.com
    assert np.abs(err).max() < 1e-3, np.abs(err).max(axis=0)
    err_v = np.gradient(err, r.t_points, axis=0)
    assert np.abs(err_v).max() < 0.01, np.abs(err_v).max(axis=0)
