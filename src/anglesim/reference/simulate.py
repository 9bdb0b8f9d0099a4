"""Forward dynamics of one reference trial in MuJoCo.

Every driven hinge follows its designed angle through a stiff PD servo computed here
(``tau = kp (q_ref - q) + kd (qdot_ref - qdot)``, gains from the joint's effective
inertia so that each servo has the same bandwidth). The front ankle and MTP are
deliberately compliant (a muscle-tendon-like quasi-stiffness): the shank rotates
over the planted foot as the momentum dictates, which is what a recorded bowler
does; the recordings are of what the athlete actually did, not of the design.

Front-foot contact (heel, MTP, toe of the left foot), our own law, not the planar
model's: Hunt & Crossley (1975) normal force ``Fn = k d^1.5 (1 + c d')`` (``d``
penetration, clipped at zero) and an elastic-plastic ("bristle") Coulomb friction:
a horizontal spring-damper ``-kt (x - a) - ct x'`` to an anchor ``a`` laid where the
point touched, its magnitude capped at ``mu Fn``; when capped the anchor is dragged
along (the foot slides). It is Coulomb friction regularised by the bristle's
stiffness rather than by a velocity threshold, which lets a planted foot stick
without the stiff velocity damping that makes explicit integration unstable.
MuJoCo's own contacts are disabled.

The ball is a free body held at a point of the right hand by a stiff linear
spring-damper until the release time.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation as Rot

from .athlete import Athlete, load_athlete
from .model import BodyVariant, Geometry, build_mjcf
from .technique import GirdleTurns, Technique, TrialParameters, design

POINT_RATE_HZ = 300
ANALOG_PER_POINT = 4  # 1200 Hz plate
STEPS_PER_ANALOG = 20  # 24 kHz integration
#: Every delivery is simulated from this time (s, relative to the nominal contact).
SIM_START_S = -0.03
SIM_RATE_HZ = POINT_RATE_HZ * ANALOG_PER_POINT * STEPS_PER_ANALOG
G = 9.81


@dataclass(frozen=True)
class ContactLaw:
    """Front-foot contact law (per contact point).

    Attributes: ``k`` (N m^-1.5), ``c`` (s/m), ``mu`` (-), ``kt`` (N/m), ``ct`` (N s/m);
    the torsional (spin) friction of each point's contact patch: a rotational bristle
    ``kspin`` (N m/rad), ``cspin`` (N m s/rad) capped at ``mu Fn spin_radius`` (m),
    which stands for the width of the foot that three collinear points do not have;
    for the same reason a rolling bristle about the foot's long axis, ``kroll``
    (N m/rad), ``croll`` (N m s/rad), capped at ``Fn half_width`` (m): the centre of
    pressure moving across the sole.
    """

    k: float = 2.4863e+05
    c: float = 2.356
    mu: float = 1.0
    kt: float = 1.5e5
    ct: float = 600.0
    spin_radius: float = 0.03
    kspin: float = 10000.0
    cspin: float = 50.0
    half_width: float = 0.04
    kroll: float = 5000.0
    croll: float = 20.0


@dataclass(frozen=True)
class ServoSettings:
    """Servo bandwidths (rad/s), damping ratio and the compliant front ankle and MTP (N m/rad)."""

    omega: float = 2 * np.pi * 60.0
    zeta: float = 1.0
    ankle_kp: float = 17457
    ankle_kd: float = 7.4911
    mtp_kp: float = 150.0
    mtp_kd: float = 1.0
    ankle_floor: float = 20000.0
    stance_floor: float = 40000.0


BALL_K = 1.0e5  # N/m: ~2.5 mm stretch at release's centripetal load
BALL_C = 150.0  # N s/m: about 0.6 of critical for 0.156 kg
#: The ball is held in the fingers and rolls out to the fingertips before release: its
#: seat (ball centre, hand frame) is ``BALL_PALMAR_M`` in front of the hand's long axis
#: and ``s(t)`` along it, where ``s`` puts the ball ``SEAT_GAP_M`` short of the hand
#: length from the wrist centre at release and ``SEAT_ROLL_M`` further in while held;
#: the roll-out takes the last ``SEAT_ROLL_S`` before release (``s`` quadratic in
#: time: it starts at rest and leaves at ``2 SEAT_ROLL_M / SEAT_ROLL_S`` along the
#: fingers). The lab rule (ball farther from the wrist than the hand length) then
#: fires within a frame of the true release.
BALL_PALMAR_M = 0.0484
SEAT_GAP_M = 0.002
SEAT_ROLL_M = 0.02
SEAT_ROLL_S = 0.015
CONTACT_POINTS = ("L_heel_contact", "L_mtp_contact", "L_toe_contact")
MARKERS = ("LTOE", "LMTP", "LAJC", "LKJC", "LHJC", "LSJC", "LEJC", "LWJC", "LHND",
           "RTOE", "RMTP", "RAJC", "RKJC", "RHJC", "RSJC", "REJC", "RWJC", "RHND",
           "HEADTOP", "BALL", "LHEE", "LMT1", "LHLX", "RHEE", "RMT1", "RHLX", "LJC")


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` costs more than the physics here)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


@lru_cache(maxsize=4)
def _compiled(measurements: str | None, body: BodyVariant = BodyVariant()) -> tuple[mujoco.MjModel, Geometry, Athlete]:
    ath = load_athlete(measurements)
    xml, geo = build_mjcf(ath, 1.0 / SIM_RATE_HZ, body)
    return mujoco.MjModel.from_xml_string(xml), geo, ath


def _same_foot_placement(p: TrialParameters, ath: Athlete, hip_scale: float) -> TrialParameters:
    """The technique with the front leg turned across (``front_leg_across``) so that, with
    the hip half-width scaled by ``hip_scale`` != 1, the front foot lands where it does
    with the athlete's own relative to the pelvis centre (the hip centre moved by
    (hip_scale - 1) times the hip half-width)."""
    if hip_scale == 1.0:
        return p
    leg = ath.bodies["thigh_l"].length + ath.bodies["shank_l"].length
    lateral = leg * np.sin(np.radians(p.front_leg_across)) - (hip_scale - 1.0) * ath.hip_half_width
    return replace(p, front_leg_across=float(np.degrees(np.arcsin(lateral / leg))))


def qpos_labels(m: mujoco.MjModel) -> list[str]:
    """A name for every ``qpos`` entry (free joints: ``_x _y _z _qw _qx _qy _qz``)."""
    out = [""] * m.nq
    for j in range(m.njnt):
        name, adr = m.joint(j).name, m.jnt_qposadr[j]
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            for i, suf in enumerate(("x", "y", "z", "qw", "qx", "qy", "qz")):
                out[adr + i] = f"{name}_{suf}"
        else:
            out[adr] = name
    return out


def model_xml(measurements: str | None = None) -> str:
    """MJCF text of the reference bowler (for inspection)."""
    ath = load_athlete(measurements)
    return build_mjcf(ath, 1.0 / SIM_RATE_HZ)[0]


@dataclass
class TrialResult:
    """Everything recorded from one simulated trial (SI, lab frame, z up).

    Point-rate arrays have one row per frame at ``t_points``; analog-rate arrays at
    ``t_analog``. Times are from the first recorded frame.
    """

    params: TrialParameters
    t_points: np.ndarray
    markers: dict[str, np.ndarray]
    qpos: np.ndarray
    qvel: np.ndarray
    com: np.ndarray
    com_vel: np.ndarray
    t_analog: np.ndarray
    point_forces: np.ndarray  # (n_analog, 3 points, 3)
    point_pos: np.ndarray  # (n_analog, 3 points, 3)
    point_torques: np.ndarray  # (n_analog, 3 points) free moments about z (N m)
    ffc_time: float
    release_time: float
    release_velocity: np.ndarray  # ball velocity at the release instant (m/s)
    release_velocity_10: np.ndarray  # mean over the first ten frames after release (m/s)
    ball_vel: np.ndarray
    wobble: np.ndarray  # (n_points, n_wobble_dof) displacements (m)
    joint_names: list[str] = field(default_factory=list)
    wobble_names: list[str] = field(default_factory=list)
    design_t: np.ndarray | None = None
    design_angles: dict[str, np.ndarray] | None = None
    mass: float = 0.0
    height: float = 0.0
    hand_length: float = 0.0
    qpos_labels: list[str] = field(default_factory=list)
    #: Mass (kg) of the wobbling mass of each of ``wobble_names``' slide joints.
    wobble_masses: list[float] = field(default_factory=list)


class _Runner:
    """One trial's integration loop (state kept here, nothing global)."""

    def __init__(self, p: TrialParameters, law: ContactLaw, servo: ServoSettings,
                 measurements: str | None, turns: GirdleTurns | None = None,
                 body: BodyVariant = BodyVariant()) -> None:
        self.m, self.geo, self.ath = _compiled(measurements, body)
        self.p, self.law, self.servo = p, law, servo
        m = self.m
        self.dt = 1.0 / SIM_RATE_HZ
        # long enough past release for the lab rule's release frame (which fires some 4
        # frames late) and the ten frames of the release velocity after it
        self.t_end = p.t_release + 0.095
        self.n_steps = int(round((self.t_end - p.t_start) * SIM_RATE_HZ))
        self.n_steps -= self.n_steps % (STEPS_PER_ANALOG * ANALOG_PER_POINT)
        # legs that reach for their designed ankle paths land the foot where it did already
        reaching = turns is not None and turns.legs is not None
        placed = p if reaching else _same_foot_placement(p, self.ath, body.hip_scale)
        self.tech: Technique = design(placed, self.t_end + 0.01, turns=turns)
        t = p.t_start + np.arange(self.n_steps + 1) * self.dt
        self.joints = list(self.geo.joints)
        spl = self.tech.splines()
        self.q_ref = np.column_stack([spl[j](t) for j in self.joints])
        self.qd_ref = np.column_stack([spl[j](t, 1) for j in self.joints])
        self.qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.joints])
        self.dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in self.joints])
        self.wob_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.geo.wobble_joints], dtype=int)
        self.pts = [(m.body(self.geo.points[n][0]).id, self.geo.points[n][1]) for n in CONTACT_POINTS]
        self.hand = m.body("hand_r").id
        s1 = float(np.sqrt((self.ath.hand_length - SEAT_GAP_M) ** 2 - BALL_PALMAR_M**2))
        self.seat_s = (s1 - SEAT_ROLL_M, s1)
        self.ball = m.body("ball").id
        self.ball_q = m.jnt_qposadr[m.joint("ball").id]
        self.ball_d = m.jnt_dofadr[m.joint("ball").id]

    # -- state helpers ---------------------------------------------------------------
    def initial_state(self, d: mujoco.MjData, shift: np.ndarray) -> None:
        """Pose and velocities at the first step (root position shifted by ``shift``)."""
        m, p = self.m, self.p
        mujoco.mj_resetData(m, d)
        d.time = p.t_start
        R0 = self._pelvis_rot(p.t_start)
        q = R0.as_quat()  # x y z w
        d.qpos[0:3] = np.array([0.0, 0.0, 1.0]) + shift
        d.qpos[3:7] = [q[3], q[0], q[1], q[2]]
        d.qpos[self.qadr] = self.q_ref[0]
        d.qvel[self.dadr] = self.qd_ref[0]
        h = 1e-4
        dR = self._pelvis_rot(p.t_start + h) * self._pelvis_rot(p.t_start - h).inv()
        w_world = dR.as_rotvec() / (2 * h)
        d.qvel[3:6] = R0.inv().apply(w_world)  # free joint: angular velocity in the body frame
        d.qvel[0:3] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        v_target = np.array([p.approach_speed, 0.0, -p.descent_speed - G * p.t_start])
        d.qvel[0:3] += v_target - d.subtree_linvel[1]
        mujoco.mj_forward(m, d)
        self._place_ball(d)

    def _pelvis_rot(self, t: float) -> Rot:
        tt = self.tech.t
        i = int(np.clip(np.searchsorted(tt, t) - 1, 0, len(tt) - 2))
        a = (t - tt[i]) / (tt[i + 1] - tt[i])
        r0, r1 = self.tech.pelvis[i], self.tech.pelvis[i + 1]
        return Rot.from_rotvec(a * (r1 * r0.inv()).as_rotvec()) * r0

    def _point_vel(self, d: mujoco.MjData, body: int, pos: np.ndarray) -> np.ndarray:
        res = np.zeros(6)
        mujoco.mj_objectVelocity(self.m, d, mujoco.mjtObj.mjOBJ_XBODY, body, res, 0)
        return res[3:] + _cross(res[:3], pos - d.xpos[body])

    def _body_omega(self, d: mujoco.MjData, body: int) -> np.ndarray:
        res = np.zeros(6)
        mujoco.mj_objectVelocity(self.m, d, mujoco.mjtObj.mjOBJ_XBODY, body, res, 0)
        return res[:3]

    def seat(self, d: mujoco.MjData, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Lab position and velocity (m, m/s) of the ball's seat in the right hand at ``t``."""
        s0, s1 = self.seat_s
        x = min(max((t - self.p.t_release + SEAT_ROLL_S) / SEAT_ROLL_S, 0.0), 1.0)
        s, sd = s0 + (s1 - s0) * x * x, 2.0 * (s1 - s0) * x / SEAT_ROLL_S
        R = d.xmat[self.hand].reshape(3, 3)
        pos = d.xpos[self.hand] + R @ np.array([BALL_PALMAR_M, 0.0, -s])
        return pos, self._point_vel(d, self.hand, pos) + R @ np.array([0.0, 0.0, -sd])

    def _place_ball(self, d: mujoco.MjData) -> None:
        hp, hv = self.seat(d, float(d.time))
        d.qpos[self.ball_q:self.ball_q + 3] = hp
        d.qpos[self.ball_q + 3:self.ball_q + 7] = [1, 0, 0, 0]
        d.qvel[self.ball_d:self.ball_d + 3] = hv
        d.qvel[self.ball_d + 3:self.ball_d + 6] = 0.0
        mujoco.mj_forward(self.m, d)

    def gains(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Servo gains from each joint's effective inertia 1/(M^-1)_ii at the start."""
        m = self.m
        inv = np.zeros((m.nv, m.nv))
        mujoco.mj_solveM(m, d, inv, np.eye(m.nv))
        ieff = 1.0 / np.diag(inv)[self.dadr]
        w, z = self.servo.omega, self.servo.zeta
        kp = ieff * w**2
        for i, j in enumerate(self.joints):
            # A planted foot's joints carry the whole body, not the foot's own
            # inertia: their servos need a stiffness floor.
            if j in ("ankle_l_x", "ankle_l_z"):
                kp[i] = max(kp[i], self.servo.ankle_floor)
            elif j.startswith(("hip_l", "knee_l", "lumbar")):
                kp[i] = max(kp[i], self.servo.stance_floor)
        kd = 2 * z * np.sqrt(kp * ieff)
        for i, j in enumerate(self.joints):
            if j == "ankle_l_y":
                kp[i], kd[i] = self.servo.ankle_kp, self.servo.ankle_kd
            elif j == "mtp_l":
                kp[i], kd[i] = self.servo.mtp_kp, self.servo.mtp_kd
        return kp, kd

    # -- the loop -----------------------------------------------------------------------
    def run(self, shift: np.ndarray, contact: bool, stop_time: float | None = None) -> dict:
        m = self.m
        d = mujoco.MjData(m)
        self.initial_state(d, shift)
        kp, kd = self.gains(d)
        law = self.law
        rec: dict[str, list] = {k: [] for k in ("t", "mk", "qpos", "qvel", "com", "comv", "ta",
                                              "F", "P", "bv", "Tz")}
        released = False
        ffc = None
        n = self.n_steps if stop_time is None else int(round((stop_time - self.p.t_start) * SIM_RATE_HZ))
        pts_names = [self.geo.points[k] for k in MARKERS]
        pts_ids = [(m.body(b).id, off) for b, off in pts_names]
        anchors: list[np.ndarray | None] = [None, None, None]
        spin_anchor: list[float | None] = [None, None, None]
        roll_anchor: list[float | None] = [None, None, None]
        for k in range(n + 1):
            mujoco.mj_step1(m, d)
            t = self.p.t_start + k * self.dt
            qfrc = np.zeros(m.nv)
            qfrc[self.dadr] = kp * (self.q_ref[k] - d.qpos[self.qadr]) + kd * (self.qd_ref[k] - d.qvel[self.dadr])
            forces = np.zeros((3, 3))
            torques = np.zeros(3)
            ppos = np.zeros((3, 3))
            for i, (b, off) in enumerate(self.pts):
                pos = d.xpos[b] + d.xmat[b].reshape(3, 3) @ off
                ppos[i] = pos
                pen = -pos[2]
                if not (contact and pen > 0.0):
                    anchors[i] = None
                    spin_anchor[i] = None
                    roll_anchor[i] = None
                else:
                    v = self._point_vel(d, b, pos)
                    fn = max(law.k * pen**1.5 * (1.0 + law.c * (-v[2])), 0.0)
                    if anchors[i] is None:
                        anchors[i] = pos[:2].copy()
                    ft = -law.kt * (pos[:2] - anchors[i]) - law.ct * v[:2]
                    cap = law.mu * fn
                    mag = float(np.hypot(ft[0], ft[1]))
                    if mag > cap:
                        ft *= cap / mag
                        anchors[i] = pos[:2] + ft / law.kt
                    f = np.array([ft[0], ft[1], fn])
                    forces[i] = f
                    xm = d.xmat[b].reshape(3, 3)
                    yaw = float(np.arctan2(xm[1, 0], xm[0, 0]))
                    if spin_anchor[i] is None:
                        spin_anchor[i] = yaw
                    wz = self._body_omega(d, b)[2]
                    tz = -law.kspin * _wrap(yaw - spin_anchor[i]) - law.cspin * wz
                    tcap = law.mu * fn * law.spin_radius
                    if abs(tz) > tcap:
                        tz = np.sign(tz) * tcap
                        spin_anchor[i] = yaw + tz / law.kspin
                    torques[i] = tz
                    roll = float(np.arctan2(xm[2, 1], xm[2, 2]))
                    if roll_anchor[i] is None:
                        roll_anchor[i] = roll
                    axis = xm[:, 0]
                    wr = float(self._body_omega(d, b) @ axis)
                    tr_ = -law.kroll * _wrap(roll - roll_anchor[i]) - law.croll * wr
                    rcap = fn * law.half_width
                    if abs(tr_) > rcap:
                        tr_ = np.sign(tr_) * rcap
                        roll_anchor[i] = roll + tr_ / law.kroll
                    tq = np.array([0.0, 0.0, tz]) + tr_ * axis
                    mujoco.mj_applyFT(m, d, f, tq, pos, b, qfrc)
            if ffc is None and forces[:, 2].sum() > 0.0:
                ffc = t
            if not released and t >= self.p.t_release - 1e-12:
                released = True
                rec["vrel"] = [d.qvel[self.ball_d:self.ball_d + 3].copy()]
            if not released:
                hp, hv = self.seat(d, t)
                bq = d.qpos[self.ball_q:self.ball_q + 3]
                u = bq - hp
                ud = d.qvel[self.ball_d:self.ball_d + 3] - hv
                fb = -BALL_K * u - BALL_C * ud
                mujoco.mj_applyFT(m, d, fb, np.zeros(3), bq.copy(), self.ball, qfrc)
                mujoco.mj_applyFT(m, d, -fb, np.zeros(3), hp.copy(), self.hand, qfrc)
            if k % STEPS_PER_ANALOG == 0:
                rec["ta"].append(t)
                rec["F"].append(forces)
                rec["Tz"].append(torques)
                rec["P"].append(ppos)
            if k % (STEPS_PER_ANALOG * ANALOG_PER_POINT) == 0:
                mujoco.mj_subtreeVel(m, d)
                rec["t"].append(t)
                rec["mk"].append([d.xpos[b] + d.xmat[b].reshape(3, 3) @ off for b, off in pts_ids])
                rec["qpos"].append(d.qpos.copy())
                rec["qvel"].append(d.qvel.copy())
                rec["com"].append(d.subtree_com[1].copy())
                rec["comv"].append(d.subtree_linvel[1].copy())
                rec["bv"].append(d.qvel[self.ball_d:self.ball_d + 3].copy())
            if k == n:
                break
            d.qfrc_applied[:] = qfrc
            mujoco.mj_step2(m, d)
            if not np.all(np.isfinite(d.qpos)):
                raise FloatingPointError(f"simulation diverged at t={t:.4f} s")
        out = {k: np.asarray(v) for k, v in rec.items()}
        if "vrel" not in rec:
            out["vrel"] = np.full((1, 3), np.nan)
        out["ffc"] = ffc
        return out


def simulate_trial(p: TrialParameters, plate_target_xy: np.ndarray,
                   law: ContactLaw = ContactLaw(), servo: ServoSettings = ServoSettings(),
                   measurements: str | None = None, stop_after_release: float | None = None,
                   turns: GirdleTurns | None = None, body: BodyVariant = BodyVariant(),
                   sink_m: float = 0.0) -> TrialResult:
    """Simulate one trial so that the front heel lands at ``plate_target_xy`` at t = 0.

    Parameters
    ----------
    p : TrialParameters
        Technique of the trial.
    plate_target_xy : ndarray, shape (2,)
        Lab position (m) where the left heel should first touch.
    law, servo : ContactLaw, ServoSettings
        Contact law and servo settings.
    measurements : str, optional
        Yeadon measurement file (default: the bundled bowler).
    stop_after_release : float, optional
        End this long (s) after the release instead of at the recording's end (a
        search's quick look; the ten-frame release velocity is then NaN).
    turns : GirdleTurns, optional
        Lab rotations of the designed pelvis and thorax (a family member's).
    body : BodyVariant
        A family member's girdle widths (default: the athlete's).
    sink_m : float
        How far (m) below the ground the lowest foot point would be at t = 0 without
        contact (0: it just reaches it; a family member's landing, see
        :mod:`anglesim.reference.family`).

    Returns
    -------
    TrialResult
    """
    if not SIM_START_S <= p.t_start < 0.0:
        raise ValueError(f"t_start {p.t_start} s: the recording starts between {SIM_START_S} s and contact")
    # Every delivery is simulated from SIM_START_S (the mean technique was searched from
    # there: the flight before contact changes the landing) and recorded from p.t_start.
    run = _Runner(replace(p, t_start=SIM_START_S), law, servo, measurements, turns, body)
    # Flight before contact is translation invariant: a contact-free run to the
    # nominal FFC tells where the foot would be, and the start is shifted so that
    # the lowest foot point reaches the ground at t = 0 above the target.
    pre = run.run(np.zeros(3), contact=False, stop_time=0.0)
    last = pre["P"][-1]
    low = int(np.argmin(last[:, 2]))
    heel = last[0]
    shift = np.array([plate_target_xy[0] - heel[0], plate_target_xy[1] - heel[1], -last[low, 2] - sink_m])
    stop = None if stop_after_release is None else p.t_release + stop_after_release
    rec = run.run(shift, contact=True, stop_time=stop)
    k0 = int(np.searchsorted(rec["t"], p.t_start - 1e-9))  # the first recorded frame
    for key in ("t", "mk", "qpos", "qvel", "com", "comv", "bv"):
        rec[key] = rec[key][k0:]
    for key in ("ta", "F", "P", "Tz"):
        rec[key] = rec[key][k0 * ANALOG_PER_POINT:]
    t0 = float(rec["t"][0])
    names = list(MARKERS)
    mk = rec["mk"]
    markers = {n: mk[:, i, :] for i, n in enumerate(names)}
    tr = p.t_release
    kb = int(np.searchsorted(rec["t"], tr - 1e-12))
    bv = rec["bv"]
    wob = rec["qpos"][:, run.wob_qadr]
    return TrialResult(
        params=p, t_points=rec["t"] - t0, markers=markers, qpos=rec["qpos"], qvel=rec["qvel"],
        com=rec["com"], com_vel=rec["comv"], t_analog=rec["ta"] - t0, point_forces=rec["F"],
        point_pos=rec["P"], point_torques=rec["Tz"], ffc_time=(rec["ffc"] - t0) if rec["ffc"] is not None else float("nan"),
        release_time=tr - t0, release_velocity=rec["vrel"][0],
        release_velocity_10=bv[kb + 1:kb + 11].mean(axis=0) if len(bv) >= kb + 11 else np.full(3, np.nan),
        ball_vel=bv,
        wobble=wob, joint_names=run.joints, wobble_names=list(run.geo.wobble_joints),
        design_t=run.tech.t - t0, design_angles=run.tech.angles, mass=run.ath.mass,
        height=run.ath.height, hand_length=run.ath.hand_length, qpos_labels=qpos_labels(run.m),
        wobble_masses=[float(run.m.body_mass[run.m.jnt_bodyid[run.m.joint(j).id]]) for j in run.geo.wobble_joints],
    )
