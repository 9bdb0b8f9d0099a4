"""3D technique of the front-foot-contact phase of a right-arm fast bowler.

The technique is designed as lab-frame orientations of the segments (pelvis,
thorax, thighs, feet) and lab-frame directions of the upper arms, through
keyframes; the driven joint angles are the relative rotations, decomposed into the
model's hinge sequences. Only the shape is imposed this way: the athlete's position
and orientation in the lab come out of the dynamics (free root).

Shapes and magnitudes, for an elite male fast bowler, front foot = left foot:

* approach (mass-centre horizontal) speed about 5 m/s at front-foot contact (FFC),
  descending at about 0.5-1 m/s (Worthington, King & Ranson 2013, J Appl Biomech
  29:78-84; Felton, Yeadon & King 2019);
* front knee about 10 deg flexed at FFC, yielding little while the braking force
  peaks (~20 ms), flexing to ~20 deg by ~45 ms, then extending to ~13 deg by release
  (Portus et al. 2004, J Sports Sci 22:835-847, the "flexor-extender" pattern;
  Worthington et al. 2013, "front knee extension");
* pelvis about 50-60 deg from front-on at FFC turning to front-on by release; shoulders
  counter-rotated to ~100 deg (hip-shoulder separation of 35-50 deg, Portus et al.
  2004; Ferdinands, Kersting & Marshall 2009, Sports Biomech 8:180-193), counter-
  rotating a few degrees more just after FFC, then driving through to ~25 deg past
  front-on at release;
* trunk flexing forward by ~40-50 deg and laterally (to the non-bowling side) by
  ~30-40 deg from FFC to release (Ferdinands et al. 2009; Worthington et al. 2013);
* bowling arm circumducting from pointing down-back at FFC to release ~10 deg past
  vertical, peak angular speed ~2000 deg/s near release (Ferdinands et al. 2009;
  Felton et al. 2019); straight elbow; wrist flexing through release;
* non-bowling arm pulled down from pointing at the batsman to the side, elbow
  flexing; back leg swinging through.
FFC to release about 0.1 s (Felton et al. 2019; Worthington et al. 2013).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.spatial.transform import Rotation as Rot

from .model import SEQ_DEFAULT, SEQ_SHOULDER


#: The front knee yields only slowly over the first ~22 ms (1 deg): it flexes
#: while the braking force peaks, then flexes to its peak and extends before release.
KNEE_HOLD = 0.022
KNEE_HOLD_RISE = 1.0


@dataclass(frozen=True)
class TrialParameters:
    """Parameters of one trial's technique (angles in degrees, times in s after nominal FFC)."""

    approach_speed: float = 5.0811
    descent_speed: float = 0.83823
    t_start: float = -0.03
    t_release: float = 0.11159
    knee_ffc: float = 7.7557
    knee_peak: float = 14.136
    knee_peak_time: float = 0.054698
    knee_release: float = 5.5611
    thigh_ffc: float = 33.352
    thigh_mid_frac: float = 0.99911
    thigh_release: float = 20.758
    trunk_flex_mid: float = 15.785
    trunk_flex_late_frac: float = 0.7453
    trunk_flex_follow: float = 6.8914
    pelvis_yaw_ffc: float = -54.941
    pelvis_yaw_release: float = 5.5598
    shoulder_yaw_ffc: float = -88.322
    shoulder_yaw_release: float = -25.439
    shoulder_counter: float = 2.1618
    trunk_flex_release: float = 46.738
    trunk_lat_release: float = -26.024
    arm_release: float = 15.074
    wrist_release: float = 5.0
    arm_plane_yaw: float = 27.0
    front_leg_across: float = 9.118
    pelvis_lead: float = 29.94
    pelvis_obliquity_ffc: float = 0.0
    pelvis_obliquity_release: float = -8.1557
    pelvis_tilt_ffc: float = 8.6235
    pelvis_tilt_release: float = 44.984
    trunk_flex_ffc: float = -5.6082
    toe_up_ffc: float = 14.357
    foot_flat_time: float = 0.029982
    heel_rise: float = 4.7916
    back_thigh_release: float = 44.009
    back_knee_mid: float = 108.3
    plate_target_dx: float = 0.0
    plate_target_dy: float = 0.0
    #: K of the known-answer family: the pelvis and shoulder-girdle rotations are
    #: turned so that the projected hip and shoulder separations are K times those of
    #: the delivery at K = 1 (see :mod:`anglesim.reference.family`); recorded here so
    #: that a truth file names its member.
    separation_scale: float = 1.0

    def as_dict(self) -> dict[str, float]:
        """Parameters as a plain dict."""
        return asdict(self)


#: Trial-to-trial standard deviations (same units as the parameters): a bowler's
#: deliveries in one session, half the spread of the previous round's set (the mean
#: technique found by the search lies close to several edges of the screen).
VARIATION = {
    "approach_speed": 0.06, "descent_speed": 0.03, "t_release": 0.0015,
    "knee_ffc": 0.5, "knee_peak": 1.0, "knee_peak_time": 0.0025, "knee_release": 1.0,
    "thigh_ffc": 0.5, "pelvis_yaw_ffc": 1.5, "pelvis_yaw_release": 1.5,
    "shoulder_yaw_ffc": 1.5, "shoulder_yaw_release": 2.0, "trunk_flex_release": 2.0,
    "trunk_lat_release": 2.0, "arm_release": 1.25, "wrist_release": 2.0, "pelvis_lead": 1.5,
    "plate_target_dx": 0.02, "plate_target_dy": 0.015,
}


def sample_trials(n: int, seed: int, base: TrialParameters | None = None) -> list[TrialParameters]:
    """Draw ``n`` trials' technique parameters around ``base`` (trial-to-trial variation).

    Each parameter of :data:`VARIATION` gets an independent Gaussian deviation; the
    recording start (20-30 ms before contact) is drawn uniformly.
    """
    base = TrialParameters() if base is None else base
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        kw = {k: getattr(base, k) + float(rng.normal(0.0, sd)) for k, sd in VARIATION.items()}
        kw["knee_peak"] = max(kw["knee_peak"], kw["knee_ffc"] + 6.0)
        kw["knee_release"] = min(kw["knee_release"], kw["knee_peak"] - 6.0)
        kw["t_start"] = -float(rng.uniform(0.02, 0.03))
        out.append(replace(base, **kw))
    return out


def _spline(times: list[float], values: list[float]) -> CubicSpline:
    return CubicSpline(np.asarray(times), np.radians(values), bc_type="natural")


def _rz(a: np.ndarray) -> Rot:
    return Rot.from_euler("z", np.asarray(a)[:, None])


def _ry(a: np.ndarray) -> Rot:
    return Rot.from_euler("y", np.asarray(a)[:, None])


def _zyx(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> Rot:
    return Rot.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))


def _direction(psi: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Lab unit vector at angle psi from +z towards +x, tilted by lam towards +y."""
    return np.column_stack([np.sin(psi) * np.cos(lam), np.sin(lam), np.cos(psi) * np.cos(lam)])


def _arm_angles(parent: Rot, d_lab: np.ndarray, axial: np.ndarray) -> np.ndarray:
    """Shoulder hinge angles (x, y, z sequence) that point the upper arm along d_lab."""
    d = parent.inv().apply(d_lab)
    # arm axis -z after Rx(b) Ry(a): (-sin a, sin b cos a, -cos b cos a)
    a = -np.arcsin(np.clip(d[:, 0], -1, 1))
    b = np.unwrap(np.arctan2(d[:, 1], -d[:, 2]))
    return np.column_stack([b, a, axial])


def _relative(parent: Rot, child: Rot, seq: str) -> np.ndarray:
    ang = (parent.inv() * child).as_euler(seq.upper())
    return np.unwrap(ang, axis=0)


@dataclass(frozen=True)
class GirdleTurns:
    """Lab-frame rotations applied to the designed pelvis and thorax (the family's turns).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times (s after the nominal front-foot contact), increasing.
    pelvis, thorax : ndarray, shape (n, 3)
        Rotation vectors (rad, lab frame) pre-multiplying the designed lab orientation
        of the pelvis and of the thorax at ``t``; held at the end values outside ``t``.
    """

    t: np.ndarray
    pelvis: np.ndarray
    thorax: np.ndarray
    #: The legs' dimensions (m) when the legs keep their ankles' designed paths from the
    #: mid-hip (:func:`leg_reaching`); None keeps the legs' designed lab orientations.
    legs: "LegGeometry | None" = None

    def at(self, t: np.ndarray) -> tuple[Rot, Rot]:
        """The pelvis and thorax turns at times ``t`` (s), cubic in each rotation-vector
        component between the samples."""
        tc = np.clip(t, self.t[0], self.t[-1])
        return (Rot.from_rotvec(CubicSpline(self.t, self.pelvis)(tc)),
                Rot.from_rotvec(CubicSpline(self.t, self.thorax)(tc)))


@dataclass(frozen=True)
class LegGeometry:
    """The legs' dimensions for :func:`leg_reaching` (m): the designed (K = 1) and the
    member's hip half-widths, thigh and shank lengths (the left leg's; the legs are equal)."""

    hip_half_width: float
    member_hip_half_width: float
    thigh: float
    shank: float
    #: How the front (loaded) leg reaches: "reach" (the ankle's designed path, the knee
    #: from the distance), "knee" (the designed knee angle, pointed at the designed ankle),
    #: "level" (the designed knee angle and the ankle's designed horizontal path; the
    #: ankle's height relative to the mid-hip follows from the leg's length), "hip" (the
    #: designed thigh orientation and knee: the ankle's path kept from the hip centre).
    front: str = "reach"


def leg_reaching(pel1: Rot, thigh1: Rot, knee1: np.ndarray, pel: Rot, y1: float, y: float,
                 g: LegGeometry, mode: str = "reach", stance: np.ndarray | None = None) -> tuple[Rot, np.ndarray]:
    """Thigh lab orientations and knee angles (rad) that put the ankle where the design puts
    it relative to the mid-hip, with the hip centre at ``y`` (m, pelvis frame) of the
    turned pelvis ``pel`` instead of ``y1`` of the designed ``pel1``.

    Why: turning a side-on pelvis front-on moves the front hip centre back by up to the
    hip half-width (7.7 cm at contact); with the thigh's lab orientation kept, the foot
    lands that much nearer the mass centre, the heel grazes the plate and the leg is loaded
    only 40 ms later. Keeping the ankle's path keeps the foot's placement, its velocity at
    contact and the leg's line of force. The knee's hinge axis is the design's turned by
    the least rotation from the designed hip-to-ankle line to the new one; a leg that
    cannot reach is straight, towards the ankle.
    """
    lt, ls = g.thigh, g.shank
    down = np.array([0.0, 0.0, -lt])
    shank_vec = np.column_stack([-ls * np.sin(knee1), np.zeros_like(knee1), -ls * np.cos(knee1)])
    hip1 = pel1.apply([0.0, y1, 0.0])
    ankle = hip1 + thigh1.apply(down + shank_vec)
    hip = pel.apply([0.0, y, 0.0])
    d1, d = ankle - hip1, ankle - hip
    if mode == "hip":
        return thigh1, knee1
    if mode == "lift":
        # the whole ankle path raised by the least height that lets the leg reach it with
        # the knee at least as flexed as designed at every frame of ``stance``
        reach = np.linalg.norm(d1, axis=1)
        horiz = np.sum(d[:, :2] ** 2, axis=1)
        need = -d[:, 2] - np.sqrt(np.clip(reach**2 - horiz, 0.0, None))
        w = np.ones(len(d), dtype=bool) if stance is None else stance
        d = d + np.array([0.0, 0.0, max(0.0, float(need[w].max()))])
    if mode == "level":
        reach = np.linalg.norm(d1, axis=1)
        d = d.copy()
        d[:, 2] = -np.sqrt(np.clip(reach**2 - d[:, 0] ** 2 - d[:, 1] ** 2, 1e-6, None))
    dist = np.linalg.norm(d, axis=1)
    if mode in ("knee", "level"):
        knee = np.asarray(knee1, dtype=float)
    else:
        c = np.clip((dist**2 - lt**2 - ls**2) / (2.0 * lt * ls), -1.0, 1.0)
        knee = np.arccos(c)
    n = _least_turn(d1, d).apply(thigh1.apply([0.0, 1.0, 0.0]))
    e_d = d / dist[:, None]
    n = n - np.sum(n * e_d, axis=1, keepdims=True) * e_d
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = np.column_stack([-ls * np.sin(knee), np.zeros_like(knee), -lt - ls * np.cos(knee)])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    yy = np.tile([0.0, 1.0, 0.0], (len(knee), 1))
    local = np.stack([v, yy, np.cross(yy, v)], axis=2)
    lab = np.stack([e_d, n, np.cross(n, e_d)], axis=2)
    return Rot.from_matrix(lab @ np.transpose(local, (0, 2, 1))), knee


def _least_turn(a: np.ndarray, b: np.ndarray) -> Rot:
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(s, np.sum(a * b, axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        rv = np.where(s[:, None] > 1e-12, axis / s[:, None] * angle[:, None], 0.0)
    return Rot.from_rotvec(rv)


@dataclass
class Technique:
    """Designed joint-angle histories of one trial on a time grid.

    Attributes
    ----------
    t : ndarray
        Times (s) relative to the nominal front-foot contact.
    angles : dict
        Joint name (the model's hinge names) to angle (rad) at ``t``.
    pelvis : Rotation
        Designed lab orientation of the pelvis at ``t`` (used for the initial state).
    """

    t: np.ndarray
    angles: dict[str, np.ndarray]
    pelvis: Rot
    params: TrialParameters

    def splines(self) -> dict[str, CubicSpline]:
        """Cubic splines of each joint angle (rad) in time (s)."""
        return {k: CubicSpline(self.t, v) for k, v in self.angles.items()}


def design(p: TrialParameters, t_end: float, dt: float = 0.001, turns: GirdleTurns | None = None) -> Technique:
    """Joint-angle histories of one trial from its parameters.

    Parameters
    ----------
    p : TrialParameters
        The trial's technique.
    t_end : float
        Last time (s after nominal FFC) to cover.
    dt : float
        Grid step (s).
    turns : GirdleTurns, optional
        Lab rotations of the designed pelvis and thorax (the known-answer family); the
        arms' lab directions are designed as without them, and the legs' lab orientations
        too unless ``turns.legs`` is given, when the legs reach for their designed ankle
        paths from the mid-hip (:func:`leg_reaching`).
    """
    t0 = p.t_start - 0.02
    t = np.arange(t0, t_end + 0.02 + dt / 2, dt)
    tr = p.t_release
    T0, T1 = t0, t_end + 0.02

    def key(times: list[float], values: list[float]) -> np.ndarray:
        return _spline(times, values)(t)

    # -- pelvis and thorax (lab frame) --------------------------------------------
    py0, py1 = p.pelvis_yaw_ffc, p.pelvis_yaw_release
    # Proximal-to-distal sequencing: the pelvis arrives turning fast and slows
    # down through the phase, handing its angular momentum on to the thorax.
    dp = py1 - py0
    pel = _zyx(key([T0, 0.0, 0.02, 0.5 * tr, tr, T1],
                   [py0 - p.pelvis_lead, py0, py0 + 0.5 * p.pelvis_lead, py0 + 0.66 * dp, py1, py1 + 3]),
               key([T0, 0.0, tr, T1], [p.pelvis_tilt_ffc - 1, p.pelvis_tilt_ffc, p.pelvis_tilt_release,
                                       p.pelvis_tilt_release + 3]),
               key([T0, 0.0, tr, T1], [p.pelvis_obliquity_ffc, p.pelvis_obliquity_ffc, p.pelvis_obliquity_release,
                                       p.pelvis_obliquity_release - 1]))
    sy0, sy1 = p.shoulder_yaw_ffc, p.shoulder_yaw_release
    tho = _zyx(key([T0, 0.0, 0.15 * tr, 0.6 * tr, tr, T1],
                   [sy0 + p.shoulder_counter, sy0, sy0 - p.shoulder_counter,
                    sy0 + 0.45 * (sy1 - sy0), sy1, sy1 + 15]),
               key([T0, 0.0, 0.35 * tr, 0.8 * tr, tr, T1],
                   [p.trunk_flex_ffc - 1, p.trunk_flex_ffc, p.trunk_flex_mid,
                    p.trunk_flex_late_frac * p.trunk_flex_release, p.trunk_flex_release,
                    p.trunk_flex_release + p.trunk_flex_follow]),
               key([T0, 0.0, 0.4 * tr, 0.8 * tr, tr, T1],
                   [0, 0, 0.3 * p.trunk_lat_release, 0.85 * p.trunk_lat_release,
                    p.trunk_lat_release, p.trunk_lat_release]))
    pel1 = pel
    if turns is not None:
        turn_p, turn_t = turns.at(t)
        pel, tho = turn_p * pel, turn_t * tho
    legs = None if turns is None else turns.legs
    angles: dict[str, np.ndarray] = {}
    lum = _relative(pel, tho, SEQ_DEFAULT)
    for i, ax in enumerate(SEQ_DEFAULT):
        angles[f"lumbar_{ax}"] = lum[:, i]

    # -- front (left) leg ---------------------------------------------------------
    yaw_f = np.zeros_like(t)  # the leg swings in the line of the run-up...
    th_f = p.thigh_ffc
    # The front foot lands across the line of the mass centre (towards +y): the
    # braking force then acts beside the mass centre and turns the body front-on.
    # The thigh stays well forward through mid-phase (70 % of its contact angle at
    # half-time; 55 % made the body vault over the leg and the foot leave the plate at
    # 68-76 ms), which keeps the front foot loaded until ~75 ms.
    thigh_l = (_rz(yaw_f) * _ry(-key([T0, 0.0, 0.5 * tr, tr, T1],
                                              [th_f + 12, th_f, p.thigh_mid_frac * th_f, p.thigh_release,
                                               p.thigh_release - 7]))
               * Rot.from_euler("x", np.radians(p.front_leg_across) * np.ones((len(t), 1))))
    # Flexing after contact to a peak, then extending before release (Portus et al.'s
    # "flexor-extender"); shape-preserving so that the peak is the designed one.
    knee_l = np.radians(PchipInterpolator(
        [T0, 0.0, KNEE_HOLD, p.knee_peak_time, tr, T1],
        [p.knee_ffc - 2, p.knee_ffc, p.knee_ffc + KNEE_HOLD_RISE, p.knee_peak, p.knee_release,
         p.knee_release - 3])(t))
    if legs is not None:
        thigh_l, knee_l = leg_reaching(pel1, thigh_l, knee_l, pel, legs.hip_half_width,
                                       legs.member_hip_half_width, legs, legs.front, (t >= 0.0) & (t <= tr))
    shank_l = thigh_l * _ry(knee_l)
    foot_l = _rz(np.radians(-12.0) * np.ones_like(t)) * _ry(  # ...the foot lands a little open
        -key([T0, 0.0, p.foot_flat_time, 0.5 * tr, tr, T1],
             [p.toe_up_ffc + 4, p.toe_up_ffc, 0, 0, -p.heel_rise, -p.heel_rise - 5]))
    hip = _relative(pel, thigh_l, SEQ_DEFAULT)
    ank = _relative(shank_l, foot_l, SEQ_DEFAULT)
    for i, ax in enumerate(SEQ_DEFAULT):
        angles[f"hip_l_{ax}"] = hip[:, i]
        angles[f"ankle_l_{ax}"] = ank[:, i]
    angles["knee_l"] = knee_l
    angles["mtp_l"] = key([T0, 0.0, 0.5 * tr, tr, T1], [0, 0, 0, -p.heel_rise, -p.heel_rise - 5])

    # -- back (right) leg swinging through ------------------------------------------
    yaw_b = key([T0, 0.0, tr, T1], [-12, -10, -4, 0])  # the back leg swings along the run-up line
    bt = p.back_thigh_release
    thigh_r = _rz(yaw_b) * _ry(-key([T0, 0.0, 0.5 * tr, tr, T1], [-38, -34, 5, bt, bt + 12]))
    # the back foot clears the ground
    knee_r = key([T0, 0.0, 0.5 * tr, tr, T1], [38, 50, p.back_knee_mid, 0.84 * p.back_knee_mid, 60])
    if legs is not None:
        thigh_r, knee_r = leg_reaching(pel1, thigh_r, knee_r, pel, -legs.hip_half_width,
                                       -legs.member_hip_half_width, legs)
    shank_r = thigh_r * _ry(knee_r)
    foot_r = shank_r * _ry(key([T0, tr, T1], [30, 25, 20]))
    hip = _relative(pel, thigh_r, SEQ_DEFAULT)
    ank = _relative(shank_r, foot_r, SEQ_DEFAULT)
    for i, ax in enumerate(SEQ_DEFAULT):
        angles[f"hip_r_{ax}"] = hip[:, i]
        angles[f"ankle_r_{ax}"] = ank[:, i]
    angles["knee_r"] = knee_r
    angles["mtp_r"] = np.zeros_like(t)

    # -- arms ---------------------------------------------------------------------
    ar = p.arm_release
    psi_b = key([T0, 0.0, 0.4 * tr, 0.65 * tr, 0.85 * tr, tr, T1],
                [-168, -152, -125, ar - 86, ar - 42, ar, ar + 110])
    # the plane of circumduction is yawed so that the ball goes down the pitch (+x)
    d_b = _rz(np.radians(p.arm_plane_yaw) * np.ones_like(t)).apply(
        _direction(psi_b, np.radians(-8.0) * np.ones_like(t)))
    sh = _arm_angles(tho, d_b, np.zeros_like(t))
    psi_n = key([T0, 0.0, 0.5 * tr, tr, T1], [48, 60, 125, 172, 190])
    d_n = _direction(psi_n, key([T0, tr, T1], [22, 12, 10]))
    shn = _arm_angles(tho, d_n, np.zeros_like(t))
    for i, ax in enumerate(SEQ_SHOULDER):
        angles[f"shoulder_r_{ax}"] = sh[:, i]
        angles[f"shoulder_l_{ax}"] = shn[:, i]
    angles["elbow_r"] = key([T0, tr, T1], [14, 9, 12])
    angles["elbow_l"] = key([T0, 0.0, tr, T1], [20, 25, 95, 110])
    angles["wrist_r"] = key([T0, 0.0, 0.7 * tr, tr, T1],
                            [-45, -45, -40, p.wrist_release, p.wrist_release + 30])
    angles["wrist_l"] = np.zeros_like(t)
    return Technique(t=t, angles=angles, pelvis=pel, params=p)
