"""The known-answer family: the same deliveries with the separating rotations scaled.

The projected (lab x-z: the plane of the delivery) hip separation is the hip line
``LHJC - RHJC`` seen from the side: the pelvis width times the sine of the hip line's
angle from the lab y axis, which the pelvis's rotation about the vertical (front-on to
side-on) and its obliquity make; the shoulder separation is the same of the shoulder
line, turned by the thorax's rotation and lateral flexion. Front-on (the girdle line
along lab y) is the neutral orientation where the projected separation is zero.

A member of separation scale K turns, at every frame, each girdle line of the delivery
recorded at K = 1 (``u``) to the line ``u_K`` whose x and z components are K times
``u``'s, on the front-on side (``u_K`` has a non-negative y component, so the line moves
continuously from front-on at K = 0): the projected separations are then K times the
recorded ones at every frame, in size and direction. The turn is the smallest rotation
taking ``u`` to ``u_K`` (about an axis perpendicular to both: the pelvis's forward tilt and
the trunk's flexion, rotations about the girdle lines, are kept). A girdle whose K times
projection would exceed its width (K > 1 where the recorded line is near side-on) is
widened by the least factor that lets the rotation reach it (``width_scale``); no girdle
is widened for K <= 1.

The turns are applied to the designed pelvis and thorax (:class:`GirdleTurns`), the arms
keeping their designed lab directions and the legs reaching for their designed ankle
paths from the mid-hip (:func:`anglesim.reference.technique.leg_reaching`: a side-on
pelvis turned front-on moves the front hip centre 7.7 cm back, and a thigh kept at its
lab orientation put the foot that much nearer the mass centre). Because the pelvis is
the free root and every joint a servo, the recorded girdles do not follow the design
exactly, so the turns are corrected from each simulation's record until the recorded
projected separations are within :data:`TOLERANCE_M` of their targets at every frame:
for K <= 1 by the rotation from the recorded girdle orientation to the designed one
(the line and the tilt about it: a front-on girdle's sagittal tilt is a rotation about
its own line, which a correction of the line alone left to drift, the free pelvis
pitched and the front heel grazed the plate for 30 ms at K = 0); for K > 1 (widened
girdles, lines held at K = 1's) by the smallest rotation of the line, which held the
delivery better there.

A member that then misses issue 18 item 5's figures (:func:`held_figures`) or leaves the
foot unloaded is corrected by a search of its technique (:mod:`anglesim.reference.hold`:
the front leg's angles, the foot's landing and the front ankle, the girdle turns held),
followed by up to :data:`RECORRECTIONS` corrections of the turns; of those whose
separations hold, the one that holds the delivery best is kept if it beats the first.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation as Rot

from .hold import HOLD_TOLERANCES, SEARCHED, SEARCHED_SERVO, hold_score, search_member
from .metrics import loaded_minimum_bw
from .model import SEQ_DEFAULT, BodyVariant
from .simulate import SIM_START_S, ContactLaw, ServoSettings, TrialResult, simulate_trial
from .technique import GirdleTurns, LegGeometry, TrialParameters

#: Corrections of the turns at most (each one simulation of the delivery).
MAX_CORRECTIONS = 14
#: Each correction turns the design by this times the recorded error (-): the recorded
#: lines follow a turn of the design by about 0.6 of it (the free pelvis and the servos
#: give), so the full error would be corrected too slowly.
CORRECTION_GAIN = 1.6
#: A member's recorded projected hip and shoulder separations lie within this of their
#: targets (K times the delivery's at K = 1) at every frame (m): a fifth of the 1 cm the
#: issue allows at K = 0, twice the marker noise.
TOLERANCE_M = 0.002
GIRDLES = (("LHJC", "RHJC"), ("LSJC", "RSJC"))
#: The names of :func:`held_figures` that are separations (held by the corrections, not the search).
SEPARATION_FIGURES = ("_range_ratio", "_max_m")
#: How the front leg reaches from its turned hip centre (:class:`LegGeometry`'s ``front``).
FRONT_LEG = "reach"
#: Whether a member that misses item 5's figures is corrected by a search of its technique
#: (:mod:`anglesim.reference.hold`).
SEARCH = True
#: Corrections of the turns after the search (the searched technique moves the girdles a little).
RECORRECTIONS = 8


def girdle_lines(markers: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Unit hip and shoulder lines (left minus right joint centre), lab frame, rows: frames."""
    out = []
    for a, b in GIRDLES:
        d = markers[a] - markers[b]
        out.append(d / np.linalg.norm(d, axis=1, keepdims=True))
    return out[0], out[1]


def width_scale(k: float) -> float:
    """The factor on both girdles' widths of the member of separation scale ``k``: 1 for
    K <= 1 (rotation alone), K above (a girdle cannot project longer than it is)."""
    return max(1.0, float(k))


def scaled_line(line: np.ndarray, k: float) -> np.ndarray:
    """The girdle line of the member of separation scale ``k`` from the recorded ``line``
    at K = 1 (unit rows, lab): for K <= 1 the unit line whose lab x and z components are K
    times ``line``'s, with a non-negative y component (the front-on side, so that it
    moves continuously from front-on at K = 0); for K > 1 ``line`` itself (the girdle is
    widened by K instead)."""
    if k > 1.0:
        return np.array(line, dtype=float)
    xz = k * line[:, [0, 2]]
    y = np.sqrt(np.clip(1.0 - np.sum(xz**2, axis=1), 0.0, 1.0))
    return np.column_stack([xz[:, 0], y, xz[:, 1]])


def turn_between(a: np.ndarray, b: np.ndarray) -> Rot:
    """The smallest rotations taking unit vectors ``a`` to ``b`` (rows)."""
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=1)
    c = np.sum(a * b, axis=1)
    angle = np.arctan2(s, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        rv = np.where(s[:, None] > 1e-12, axis / s[:, None] * angle[:, None], 0.0)
    return Rot.from_rotvec(rv)


def girdle_orientations(r: TrialResult) -> tuple[Rot, Rot]:
    """Recorded lab orientations of the pelvis (the free root) and of the thorax (the pelvis
    turned by the lumbar hinges) at ``r``'s frames."""
    lab = r.qpos_labels
    q = r.qpos[:, [lab.index(f"root_q{c}") for c in "xyzw"]]
    pelvis = Rot.from_quat(q)
    lumbar = r.qpos[:, [lab.index(f"lumbar_{a}") for a in SEQ_DEFAULT]]
    return pelvis, pelvis * Rot.from_euler(SEQ_DEFAULT.upper(), lumbar)


def scaled_orientation(orientation: Rot, line: np.ndarray) -> Rot:
    """The orientation whose y axis (the girdle line) is ``line`` (unit rows) and whose
    long (z) axis, seen in the lab x-z plane, points as ``orientation``'s does: the girdle
    turned to its scaled line with its lean in the plane of the delivery kept."""
    z0 = orientation.apply([0.0, 0.0, 1.0])
    e1 = z0 - np.sum(z0 * line, axis=1, keepdims=True) * line
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(line, e1)
    alpha = np.arctan2(z0[:, 0], z0[:, 2])  # the long axis's angle in x-z, from vertical
    ca, sa = np.cos(alpha), np.sin(alpha)
    a = e1[:, 0] * ca - e1[:, 2] * sa  # z = cos(phi) e1 + sin(phi) e2 has x cos(alpha) = z sin(alpha)
    b = e2[:, 0] * ca - e2[:, 2] * sa
    phi = np.arctan2(-a, b)
    z = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    wrong = z[:, 0] * sa + z[:, 2] * ca < 0.0  # the other root points the long axis backwards
    z[wrong] *= -1.0
    x = np.cross(line, z)
    return Rot.from_matrix(np.stack([x, line, z], axis=2))


def design_times(r: TrialResult) -> np.ndarray:
    """Times of ``r``'s frames (s after the nominal front-foot contact, the design's clock)."""
    assert r.design_t is not None
    return r.t_points + (SIM_START_S - 0.02) - r.design_t[0]


def delivery_heading(r: TrialResult) -> float:
    """Direction (rad, from lab +x towards +y) of the plane of the delivery: the vertical
    plane of the whole-body mass centre's horizontal displacement from the true contact to
    the true release (the rule the study's recording uses, applied to the truth)."""
    i = int(np.searchsorted(r.t_points, r.ffc_time - 1e-9))
    j = int(np.searchsorted(r.t_points, r.release_time - 1e-9))
    d = r.com[j] - r.com[i]
    return float(np.arctan2(d[1], d[0]))


def _yaw(angle: float) -> Rot:
    return Rot.from_euler("z", angle)


#: The largest per-frame separation error (m) that a member corrected by the search may keep:
#: the 1 cm the issue allows at K = 0 (the technique found by the search moves the girdles,
#: and on bowl_36 at K = 0 none of the :data:`RECORRECTIONS` corrections after it came within
#: the 5 mm that the unsearched members keep); the ranges are held to K +- 0.05 of K = 1's besides.
SEARCHED_SEPARATION_M = 0.010


def separation_error(lines: tuple[np.ndarray, np.ndarray], targets: tuple[np.ndarray, np.ndarray],
                     widths: tuple[float, float], half_widths: tuple[float, float]) -> float:
    """Largest distance (m), any frame, hips or shoulders, between the projected separations
    (x-z components of the unit girdle ``lines`` times the girdle's width, rows: frames) and
    those of the ``targets``, both in the plane's coordinates."""
    worst = 0.0
    for line, target, c, hw in zip(lines, targets, widths, half_widths):
        d = 2.0 * c * hw * (line - target)[:, [0, 2]]
        worst = max(worst, float(np.max(np.hypot(d[:, 0], d[:, 1]))))
    return worst


def _in_plane(r: TrialResult, v: np.ndarray) -> np.ndarray:
    """Forward and vertical components (..., 2) of lab vectors in ``r``'s plane of the delivery."""
    psi = delivery_heading(r)
    return np.stack([v[..., 0] * np.cos(psi) + v[..., 1] * np.sin(psi), v[..., 2]], axis=-1)


def _held_figures(r: TrialResult) -> dict[str, object]:
    from .metrics import G

    F = r.point_forces.sum(axis=1)
    ta = r.t_analog - r.ffc_time
    ph = (ta >= 0.0) & (r.t_analog <= r.release_time + 1e-9)
    iz, ix = int(np.argmax(np.where(ph, F[:, 2], -np.inf))), int(np.argmax(np.where(ph, -F[:, 0], -np.inf)))
    bw = r.mass * G
    mid = (ta >= 0.040) & (ta <= 0.080)
    mk = r.markers
    trunk = _in_plane(r, mk["HEADTOP"] - 0.5 * (mk["LHJC"] + mk["RHJC"]))
    seps = [np.linalg.norm(_in_plane(r, mk[a] - mk[b]), axis=1) for a, b in GIRDLES]
    fr = (r.t_points >= r.ffc_time) & (r.t_points <= r.release_time)

    def v_at(t: float) -> np.ndarray:
        return np.array([np.interp(t, r.t_points, r.com_vel[:, i]) for i in range(3)])

    return {"fz": F[iz, 2] / bw, "tz": ta[iz], "fx": -F[ix, 0] / bw, "tx": ta[ix], "mean": F[mid, 2].mean() / bw,
            "trunk": np.arctan2(trunk[:, 0], trunk[:, 1]), "t": r.t_points - r.ffc_time, "frames": fr,
            "v0": v_at(r.ffc_time), "v1": v_at(r.release_time), "seps": seps}


def held_figures(r: TrialResult, ref: TrialResult, k: float) -> tuple[dict[str, float], list[str]]:
    """How far a member ``r`` at ``k`` holds the delivery ``ref`` (K = 1) apart from its
    separations (issue 18 item 5): the figures of :data:`HOLD_TOLERANCES` and the
    separation ranges' ratios to K = 1's (``hip_range_ratio``, ``shoulder_range_ratio``;
    at K = 0 the largest separations, ``hip_max_m``, ``shoulder_max_m``), and the names
    of those outside their tolerances."""
    a, b = _held_figures(r), _held_figures(ref)
    t = b["t"][b["frames"]]
    trunk = np.interp(t, a["t"], a["trunk"]) - b["trunk"][b["frames"]]
    out = {"peak_vertical_ratio": a["fz"] / b["fz"], "peak_braking_ratio": a["fx"] / b["fx"],
           "peak_vertical_dt": a["tz"] - b["tz"], "peak_braking_dt": a["tx"] - b["tx"],
           "mean_vertical_diff_bw": a["mean"] - b["mean"], "trunk_angle_rms": float(np.sqrt(np.mean(trunk**2))),
           "v_ffc_diff": float(np.linalg.norm(a["v0"] - b["v0"])),
           "v_release_diff": float(np.linalg.norm(a["v1"] - b["v1"]))}
    bounds = dict(HOLD_TOLERANCES)
    for name, sa, sb in zip(("hip", "shoulder"), a["seps"], b["seps"]):
        out[f"{name}_range_ratio"] = float(np.ptp(sa[a["frames"]]) / np.ptp(sb[b["frames"]]))
        out[f"{name}_max_m"] = float(sa.max())
        if k == 0.0:
            bounds[f"{name}_max_m"] = (0.0, 0.01)
        else:
            bounds[f"{name}_range_ratio"] = (k - 0.05, k + 0.05)
    out = {n: float(v) for n, v in out.items()}
    return out, [n for n, (lo, hi) in bounds.items() if not lo <= out[n] <= hi]


def simulate_member_trial(p: TrialParameters, plate_target_xy: np.ndarray, k: float,
                          law: ContactLaw = ContactLaw(), servo: ServoSettings = ServoSettings(),
                          ) -> tuple[TrialResult, dict[str, float]]:
    """Simulate one delivery of the family member of separation scale ``k``.

    Parameters
    ----------
    p : TrialParameters
        The delivery (its ``separation_scale`` is ignored: ``k`` is used).
    plate_target_xy : ndarray, shape (2,)
        Lab position (m) where the left heel first touches.
    k : float
        K (>= 0).
    law, servo : ContactLaw, ServoSettings
        As :func:`anglesim.reference.simulate.simulate_trial`.

    Returns
    -------
    result : TrialResult
        The member's delivery (``params.separation_scale`` is ``k``).
    info : dict
        ``hip_width_scale`` and ``shoulder_width_scale`` (-); ``separation_error_m``, the
        largest distance, any frame, hips or shoulders, of a projected separation from its
        target (m); ``heading_deg`` and ``reference_heading_deg``, the planes of the
        member's and of the K = 1 delivery (:func:`delivery_heading`, deg); and
        ``corrections`` (simulations after the first); ``held`` and ``held_misses``, how far
        it holds the K = 1 delivery (:func:`held_figures`); where the search ran,
        ``search_evals``, ``search_score_start`` (the first stage's
        :func:`~anglesim.reference.hold.hold_score`), ``search_score`` (its best candidate),
        ``search_score_corrected`` (the best corrected member whose separations hold, None if
        none), ``corrections_before_search``, ``search_kept`` and, if kept, ``searched_params``
        (``corrections`` is then the kept one's among the corrections after the search). The corrections stop at
        :data:`TOLERANCE_M`, after :data:`MAX_CORRECTIONS` or at a simulation that
        diverges, keeping the closest.
    """
    if not (np.isfinite(k) and k >= 0.0):
        raise ValueError(f"separation scale {k!r}: must be a finite number of at least 0")
    from .athlete import load_athlete

    ref = simulate_trial(replace(p, separation_scale=1.0), plate_target_xy, law, servo)
    pk = replace(p, separation_scale=float(k))
    body = BodyVariant(hip_scale=width_scale(k), shoulder_scale=width_scale(k))
    widths = (body.hip_scale, body.shoulder_scale)
    ath = load_athlete(None)
    half = (ath.hip_half_width, ath.shoulder_half_width)
    legs = LegGeometry(ath.hip_half_width, body.hip_scale * ath.hip_half_width,
                       ath.bodies["thigh_l"].length, ath.bodies["shank_l"].length, FRONT_LEG)
    # the K = 1 delivery in the coordinates of its plane (x forward, y lateral, z up)
    psi1 = delivery_heading(ref)
    to_plane = _yaw(-psi1)
    targets = tuple(scaled_line(to_plane.apply(line), k) for line in girdle_lines(ref.markers))
    goal = [scaled_orientation(to_plane * o, line) for o, line in zip(girdle_orientations(ref), targets)]
    t = design_times(ref)
    turn = [_yaw(psi1) * g * o.inv() for g, o in zip(goal, girdle_orientations(ref))]

    def correct(q: TrialParameters, sv: ServoSettings, turn: list[Rot], most: int) -> list[_Corrected]:
        return _correct(q, plate_target_xy, k, law, sv, body, legs, t, turn, targets, goal, widths, half, most)

    best = min(correct(pk, servo, turn, MAX_CORRECTIONS), key=lambda c: c.error)
    held, misses = held_figures(best.result, ref, k)
    info: dict[str, object] = {}
    missed = [m for m in misses if not m.endswith(SEPARATION_FIGURES)]
    if SEARCH and (missed or loaded_minimum_bw(best.result) < 0.5):
        first = hold_score(held, loaded_minimum_bw(best.result))
        held_turns = best.turns

        def simulate(q: TrialParameters, sv: ServoSettings, stop_after_release: float) -> TrialResult:
            return simulate_trial(q, plate_target_xy, law, sv, turns=held_turns, body=body,
                                  stop_after_release=stop_after_release)

        q, sv, info = search_member(pk, servo, simulate,
                                    lambda r: hold_score(held_figures(r, ref, k)[0], loaded_minimum_bw(r)))
        # of the corrections after the search, the one that holds the delivery best among
        # those whose separations are as the family promises (the closest if none is)
        tried = []
        for c in correct(q, sv, best.turn, RECORRECTIONS):
            h, ms = held_figures(c.result, ref, k)
            seps_ok = not [m for m in ms if m.endswith(SEPARATION_FIGURES)] and c.error <= SEARCHED_SEPARATION_M
            tried.append((not seps_ok, hold_score(h, loaded_minimum_bw(c.result)) if seps_ok else c.error, c, h, ms))
        bad, score2, again, held2, misses2 = min(tried, key=lambda x: (x[0], x[1]))
        info["search_score_corrected"] = None if bad else float(score2)
        info["corrections_before_search"] = best.corrections
        info["search_score_uncorrected_first"] = first
        info["search_kept"] = bool(not bad and score2 < first)
        if info["search_kept"]:
            best, held, misses = again, held2, misses2
            info["searched_params"] = {**{n: float(getattr(q, n)) for n in SEARCHED},
                                       **{n: float(getattr(sv, n)) for n in SEARCHED_SERVO}}
    return best.result, {"hip_width_scale": widths[0], "shoulder_width_scale": widths[1],
                         "separation_error_m": best.error, "heading_deg": float(np.degrees(best.heading)),
                         "reference_heading_deg": float(np.degrees(psi1)), "corrections": best.corrections,
                         "held": held, "held_misses": misses, **info}


@dataclass
class _Corrected:
    """The closest member found by :func:`_correct`."""

    error: float
    result: TrialResult
    corrections: int
    heading: float
    turn: list[Rot]
    turns: GirdleTurns


def _correct(pk: TrialParameters, plate_target_xy: np.ndarray, k: float, law: ContactLaw, servo: ServoSettings,
             body: BodyVariant, legs: LegGeometry, t: np.ndarray, turn: list[Rot], targets: tuple, goal: list[Rot],
             widths: tuple[float, float], half: tuple[float, float], most: int) -> list[_Corrected]:
    """Simulate ``pk`` with the girdle ``turn`` and correct the turn from each record (at most
    ``most`` times) until the projected separations are within :data:`TOLERANCE_M` of the
    ``targets``; every member simulated, in order."""
    out: list[_Corrected] = []
    for n in range(most + 1):
        turns = GirdleTurns(t=t, pelvis=turn[0].as_rotvec(), thorax=turn[1].as_rotvec(), legs=legs)
        try:
            r = simulate_trial(pk, plate_target_xy, law, servo, turns=turns, body=body)
        except FloatingPointError:
            if not out:
                raise
            break  # a correction that makes the servos diverge: keep the closest so far
        psi = delivery_heading(r)  # the member's own plane of the delivery
        now = tuple(_yaw(-psi).apply(line) for line in girdle_lines(r.markers))
        err = separation_error(now, targets, widths, half)
        out.append(_Corrected(err, r, n, psi, list(turn), turns))
        if err <= TOLERANCE_M:
            break
        # the whole orientation, not only the line: a front-on girdle's tilt is a rotation
        # about its own line, which the line does not see, and the free pelvis's pitch
        # decides where the front foot goes (corrected on the line alone it drifted so
        # that the heel grazed the plate for 30 ms at K = 0)
        rec = [_yaw(-psi) * o for o in girdle_orientations(r)]
        miss = [goal[i] * rec[i].inv() if k <= 1.0 else turn_between(now[i], targets[i]) for i in (0, 1)]
        turn = [_yaw(psi) * Rot.from_rotvec(CORRECTION_GAIN * miss[i].as_rotvec()) * _yaw(-psi) * turn[i]
                for i in (0, 1)]
    return out
