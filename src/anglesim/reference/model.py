"""A 3D MuJoCo model of the reference bowler, generated as MJCF from yeadon parameters.

Frames: lab z up, gravity -z, run-up along +x. In the zero pose the athlete stands
facing +x, arms hanging, every body frame parallel to the lab frame (x anterior,
y left, z up). Limb segments extend along -z from their proximal joint centre, the
thorax along +z from the lumbar joint, the feet forward.

Joints are hinges only, so that every driven joint angle is one coordinate:
3-DOF joints (hips, lumbar, shoulders, ankles) are three hinges in one body, applied
in the listed order (intrinsic rotations). The root (pelvis) has a free joint.
Each wobbling mass is a body on three slide joints inside its host with a linear
spring-damper; host and wobbling mass share the segment's mass centre, so the pair
at zero displacement is exactly the Yeadon segment. MuJoCo's own contacts are off:
the foot-ground forces are applied by :mod:`anglesim.reference.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .athlete import Athlete, Body

#: Wobbling-mass fraction of the segment mass (soft tissue share; Pain & Challis
#: 2001 used 0.5-0.8 of segment mass for such models).
WOBBLE_FRACTION = {"pelvis": 0.5, "thorax": 0.5, "thigh": 0.6, "shank": 0.5}
#: Natural frequency (Hz) and damping ratio of each wobbling mass on its spring.
WOBBLE_FREQ_HZ = {"pelvis": 9.0, "thorax": 8.0, "thigh": 12.0, "shank": 15.0}
WOBBLE_ZETA = 0.45
#: Hinge sequences (axes in the body frame) of the 3-DOF joints.
SEQ_DEFAULT = "yxz"
SEQ_SHOULDER = "xyz"
#: Joint armature (kg m^2): reflected inertia that keeps stiff servos stable.
ARMATURE = 0.002
BALL_MASS_KG = 0.156
BALL_RADIUS_M = 0.0364
#: Height of the MTP joint centre above the sole (m).
MTP_HEIGHT_M = 0.025
#: Heel contact point behind the ankle joint centre (m, for a 1.94 m athlete).
HEEL_BEHIND_M = 0.055
#: Heights over the sole (foot flat, m) of the foot landmark markers ``?HEE`` (back of
#: the heel), ``?MT1`` (dorsum over the first metatarsal head) and ``?HLX`` (top of the
#: hallux), each directly above its contact point: the heights of the planar model's
#: natural lengths in Felton et al.'s Table 2 (heel 5.1-6.1, MTP 6.0, toe 2.6 cm).
LANDMARK_HEIGHT_M = {"HEE": 0.056, "MT1": 0.060, "HLX": 0.026}

#: C3D label of the lumbar joint centre, the spine landmark: "LJC" as Dumas, Cheze &
#: Verriest (2007, J Biomech 40:543-553) name the lumbar joint centre; here it is the
#: joint of Yeadon's pelvis P and thorax T (the lowest front rib level), not L5/S1.
LUMBAR_MARKER = "LJC"

_AXIS = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}


@dataclass(frozen=True)
class BodyVariant:
    """How a family member's model differs from the athlete's (the default: not at all).

    Attributes: ``hip_scale`` and ``shoulder_scale``, factors (-) on the distances of the
    hip centres and of the shoulder centres from the mid-line (masses and inertias kept;
    above 1 only where a member at K > 1 needs a girdle wider than the athlete's, see
    :mod:`anglesim.reference.family`).
    """

    hip_scale: float = 1.0
    shoulder_scale: float = 1.0
    #: A check's body, not a bowler's: the lumbar joint welded straight (the pelvis and
    #: thorax one rigid trunk) and the wobbling masses welded at rest to their hosts, so
    #: that the athlete is exactly the recording's rigid landmark model.
    lock_lumbar: bool = False
    rigid_wobble: bool = False


@dataclass
class Geometry:
    """Joint-centre offsets and named points of the generated model (SI, body frames)."""

    points: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)
    joints: list[str] = field(default_factory=list)
    wobble_joints: list[str] = field(default_factory=list)
    lengths: dict[str, float] = field(default_factory=dict)


def _inertial(b: Body, mass: float, com: np.ndarray, long_axis: str, scale: float = 1.0) -> str:
    """MJCF <inertial> for a Yeadon body; ``long_axis`` is its axis in the body frame.

    The Yeadon frame has x to the left, y backwards, z along the segment; in the
    body frame the perpendicular moments go to the anterior (yeadon y) and lateral
    (yeadon x) axes.
    """
    i_lat, i_ap, i_long = b.inertia  # yeadon x (lateral), y (antero-posterior), z (long)
    i_lat, i_ap, i_long = (scale * i_lat, scale * i_ap, scale * i_long)
    if long_axis == "z":
        diag = (i_ap, i_lat, i_long)
    else:  # along x (feet): long axis anterior, lateral stays y, vertical gets a-p
        diag = (i_long, i_lat, i_ap)
    pos = " ".join(f"{v:.6f}" for v in com)
    return (f'<inertial pos="{pos}" mass="{mass:.6f}" '
            f'diaginertia="{diag[0]:.7f} {diag[1]:.7f} {diag[2]:.7f}"/>')


def _hinges(name: str, seq: str) -> str:
    return "".join(
        f'<joint name="{name}_{ax}" type="hinge" axis="{_AXIS[ax]}" armature="{ARMATURE}"/>'
        for ax in seq)


def _wobble(host: str, b: Body, kind: str, com: np.ndarray, geo: Geometry, rigid: bool = False) -> tuple[str, str]:
    """Return (host inertial, wobbling child body) MJCF for a segment with a wobbling mass
    (``rigid``: the wobbling mass welded at rest to its host)."""
    f = WOBBLE_FRACTION[kind]
    m_w = f * b.mass
    omega = 2 * np.pi * WOBBLE_FREQ_HZ[kind]
    k = m_w * omega**2
    c = 2 * WOBBLE_ZETA * m_w * omega
    pos = " ".join(f"{v:.6f}" for v in com)
    joints = "".join(
        f'<joint name="{host}_wob_{ax}" type="slide" axis="{_AXIS[ax]}" stiffness="{k:.3f}" '
        f'damping="{c:.4f}"/>' for ax in "xyz") if not rigid else ""
    if not rigid:
        geo.wobble_joints += [f"{host}_wob_{ax}" for ax in "xyz"]
    child = (f'<body name="{host}_wob" pos="{pos}">{joints}'
             f'{_inertial(b, m_w, np.zeros(3), "z", f)}'
             f'<geom type="sphere" size="0.03" rgba="0.9 0.5 0.5 0.4"/></body>')
    return _inertial(b, (1 - f) * b.mass, com, "z", 1 - f), child


def build_mjcf(ath: Athlete, timestep: float, body: BodyVariant = BodyVariant()) -> tuple[str, Geometry]:
    """Generate the MJCF text of the reference bowler.

    Parameters
    ----------
    ath : Athlete
        Segment parameters (from :func:`anglesim.reference.athlete.load_athlete`).
    timestep : float
        Integration step (s).
    body : BodyVariant
        A family member's girdle widths (default: the athlete's).

    Returns
    -------
    xml : str
        The model.
    geo : Geometry
        Named points (body, offset in m) used for markers and contacts.
    """
    B = ath.bodies
    geo = Geometry()
    scale = ath.height / 1.94
    hw, sw = body.hip_scale * ath.hip_half_width, body.shoulder_scale * ath.shoulder_half_width
    l_pelvis = B["pelvis"].length  # hip centres to lowest rib: the lumbar joint
    shoulder_z = ath.shoulder_height  # hip centres to shoulder centres
    head_top_z = ath.head_top_height
    ha = ath.ankle_height
    geo.lengths.update(ankle_height=ha, lumbar_z=l_pelvis, shoulder_z=shoulder_z)

    def limb_inertial(b: Body, wob: str | None, name: str) -> tuple[str, str]:
        com = np.array([0.0, 0.0, -b.com_along])
        if wob is None:
            return _inertial(b, b.mass, com, "z"), ""
        return _wobble(name, b, wob, com, geo, body.rigid_wobble)

    # -- legs ---------------------------------------------------------------------
    def leg(side: str, y: float) -> str:
        th, sh = B[f"thigh_{side}"], B[f"shank_{side}"]
        rf, ff = B[f"rearfoot_{side}"], B[f"forefoot_{side}"]
        drop = ha - MTP_HEIGHT_M
        x_mtp = float(np.sqrt(max(rf.length**2 - drop**2, 1e-4)))
        d = np.array([x_mtp, 0.0, -drop]) / rf.length
        th_in, th_w = limb_inertial(th, "thigh", f"thigh_{side}")
        sh_in, sh_w = limb_inertial(sh, "shank", f"shank_{side}")
        rf_com = d * rf.com_along
        pitch = np.degrees(np.arctan2(d[0], d[2]))
        rf_in = _inertial(rf, rf.mass, rf_com, "z").replace("/>", f' euler="0 {pitch:.4f} 0"/>')
        ff_in = _inertial(ff, ff.mass, np.array([ff.com_along, 0, 0]), "x")
        heel = np.array([-HEEL_BEHIND_M * scale, 0.0, -ha])
        mtp_c = np.array([x_mtp, 0.0, -ha])
        toe_c = np.array([ff.length, 0.0, -MTP_HEIGHT_M])
        toe_m = np.array([ff.length, 0.0, -0.5 * MTP_HEIGHT_M])
        S = side.upper()
        geo.points.update({
            f"{S}HJC": (f"thigh_{side}", np.zeros(3)), f"{S}KJC": (f"shank_{side}", np.zeros(3)),
            f"{S}AJC": (f"rearfoot_{side}", np.zeros(3)), f"{S}MTP": (f"forefoot_{side}", np.zeros(3)),
            f"{S}TOE": (f"forefoot_{side}", toe_m),
            f"{S}_heel_contact": (f"rearfoot_{side}", heel),
            f"{S}_mtp_contact": (f"rearfoot_{side}", mtp_c),
            f"{S}_toe_contact": (f"forefoot_{side}", toe_c),
            f"{S}HEE": (f"rearfoot_{side}", heel + [0.0, 0.0, LANDMARK_HEIGHT_M["HEE"] * scale]),
            f"{S}MT1": (f"rearfoot_{side}", mtp_c + [0.0, 0.0, LANDMARK_HEIGHT_M["MT1"] * scale]),
            f"{S}HLX": (f"forefoot_{side}", toe_c + [0.0, 0.0, LANDMARK_HEIGHT_M["HLX"] * scale]),
        })
        geo.lengths[f"x_mtp_{side}"] = x_mtp
        geo.joints += [f"hip_{side}_{a}" for a in SEQ_DEFAULT] + [f"knee_{side}"]
        geo.joints += [f"ankle_{side}_{a}" for a in SEQ_DEFAULT] + [f"mtp_{side}"]
        cap = 'type="capsule" size="0.045" rgba="0.3 0.5 0.8 1"'
        return (
            f'<body name="thigh_{side}" pos="0 {y:.6f} 0">{_hinges(f"hip_{side}", SEQ_DEFAULT)}{th_in}'
            f'<geom {cap} fromto="0 0 0 0 0 {-th.length:.6f}"/>{th_w}'
            f'<body name="shank_{side}" pos="0 0 {-th.length:.6f}">'
            f'<joint name="knee_{side}" type="hinge" axis="0 1 0" armature="{ARMATURE}"/>{sh_in}'
            f'<geom {cap} fromto="0 0 0 0 0 {-sh.length:.6f}"/>{sh_w}'
            f'<body name="rearfoot_{side}" pos="0 0 {-sh.length:.6f}">'
            f'{_hinges(f"ankle_{side}", SEQ_DEFAULT)}{rf_in}'
            f'<geom type="capsule" size="0.03" fromto="{heel[0]:.4f} 0 {heel[2] + 0.03:.4f} '
            f'{x_mtp:.4f} 0 {-drop:.4f}" rgba="0.3 0.5 0.8 1"/>'
            f'<body name="forefoot_{side}" pos="{x_mtp:.6f} 0 {-drop:.6f}">'
            f'<joint name="mtp_{side}" type="hinge" axis="0 1 0" armature="{ARMATURE}"/>{ff_in}'
            f'<geom type="capsule" size="0.02" fromto="0 0 0 {ff.length:.4f} 0 0" rgba="0.3 0.5 0.8 1"/>'
            f'</body></body></body></body>')

    # -- arms ---------------------------------------------------------------------
    def arm(side: str, y: float) -> str:
        ua, fa, ha_ = B[f"upperarm_{side}"], B[f"forearm_{side}"], B[f"hand_{side}"]
        S = side.upper()
        # the hand marker where the planar model's hand ends: Yeadon's fingernail level
        geo.points.update({
            f"{S}SJC": (f"upperarm_{side}", np.zeros(3)), f"{S}EJC": (f"forearm_{side}", np.zeros(3)),
            f"{S}WJC": (f"hand_{side}", np.zeros(3)), f"{S}HND": (f"hand_{side}", np.array([0, 0, -ha_.length])),
        })
        geo.joints += [f"shoulder_{side}_{a}" for a in SEQ_SHOULDER] + [f"elbow_{side}", f"wrist_{side}"]
        cap = 'type="capsule" size="0.035" rgba="0.8 0.6 0.3 1"'
        return (
            f'<body name="upperarm_{side}" pos="0 {y:.6f} {shoulder_z - l_pelvis:.6f}">'
            f'{_hinges(f"shoulder_{side}", SEQ_SHOULDER)}{limb_inertial(ua, None, "")[0]}'
            f'<geom {cap} fromto="0 0 0 0 0 {-ua.length:.6f}"/>'
            f'<body name="forearm_{side}" pos="0 0 {-ua.length:.6f}">'
            f'<joint name="elbow_{side}" type="hinge" axis="0 -1 0" armature="{ARMATURE}"/>'
            f'{limb_inertial(fa, None, "")[0]}<geom {cap} fromto="0 0 0 0 0 {-fa.length:.6f}"/>'
            f'<body name="hand_{side}" pos="0 0 {-fa.length:.6f}">'
            f'<joint name="wrist_{side}" type="hinge" axis="0 -1 0" armature="{ARMATURE}"/>'
            f'{limb_inertial(ha_, None, "")[0]}<geom {cap} fromto="0 0 0 0 0 {-ha_.length:.6f}"/>'
            f'</body></body></body>')

    pel, tho = B["pelvis"], B["thorax"]
    pel_in, pel_w = _wobble("pelvis", pel, "pelvis", np.array([0, 0, pel.com_along]), geo, body.rigid_wobble)
    tho_in, tho_w = _wobble("thorax", tho, "thorax", np.array([0, 0, tho.com_along]), geo, body.rigid_wobble)
    geo.points["HEADTOP"] = ("thorax", np.array([0, 0, head_top_z - l_pelvis]))
    # the joint of Yeadon's pelvis and thorax (the lumbar hinges' centre)
    geo.points[LUMBAR_MARKER] = ("thorax", np.zeros(3))
    geo.joints = [] if body.lock_lumbar else [f"lumbar_{a}" for a in SEQ_DEFAULT]
    legs = leg("l", hw) + leg("r", -hw)
    arms = arm("l", sw) + arm("r", -sw)
    xml = f"""<mujoco model="reference_bowler">
<compiler angle="degree" inertiafromgeom="false"/>
<option timestep="{timestep:.10f}" gravity="0 0 -9.81" integrator="Euler">
  <flag contact="disable"/>
</option>
<default><geom contype="0" conaffinity="0" density="0"/></default>
<worldbody>
<geom name="floor" type="plane" size="10 10 0.1" rgba="0.8 0.8 0.8 1"/>
<body name="pelvis" pos="0 0 1">
<freejoint name="root"/>{pel_in}
<geom type="capsule" size="0.06" fromto="0 {max(hw, 0.01):.4f} 0 0 {-max(hw, 0.01):.4f} 0" rgba="0.5 0.7 0.5 1"/>{pel_w}
<body name="thorax" pos="0 0 {l_pelvis:.6f}">{"" if body.lock_lumbar else _hinges("lumbar", SEQ_DEFAULT)}{tho_in}
<geom type="capsule" size="0.08" fromto="0 0 0 0 0 {shoulder_z - l_pelvis:.4f}" rgba="0.5 0.7 0.5 1"/>
<geom type="sphere" size="0.1" pos="0 0 {head_top_z - l_pelvis - 0.11:.4f}" rgba="0.5 0.7 0.5 1"/>
{tho_w}{arms}
</body>
{legs}
</body>
<body name="ball" pos="0 0 2"><freejoint name="ball"/>
<inertial pos="0 0 0" mass="{BALL_MASS_KG}" diaginertia="{0.4 * BALL_MASS_KG * BALL_RADIUS_M**2:.3e} {0.4 * BALL_MASS_KG * BALL_RADIUS_M**2:.3e} {0.4 * BALL_MASS_KG * BALL_RADIUS_M**2:.3e}"/>
<geom type="sphere" size="{BALL_RADIUS_M}" rgba="0.8 0.1 0.1 1"/></body>
</worldbody>
</mujoco>
"""
    geo.points["BALL"] = ("ball", np.zeros(3))
    return xml, geo
