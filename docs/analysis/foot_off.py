"""Why PM's front foot stays on the plate and HM's and TM's leave it: the measurements.

Run on a study's output folder (``anglesim study --out FOLDER``; the variants whose
determination and evaluation fits are there are used, the others skipped)::

    python docs/analysis/foot_off.py FOLDER

It prints the figures ``docs/foot-off.md`` quotes, from single simulations of the
bundled reference trials (a few hundred of about a millisecond each, 20 s in all after
numba's first compilation) and from the package's prescribed-shape kinematics. Nothing
is written.

1. Each variant as fitted: when its front foot leaves, how high it flies, the force at release.
2. The link systems against the parameter sets: every link system run with every
   variant's fitted shared parameters and per-trial values (a), with its own shared
   parameters but another variant's per-trial values (b), TM's link system with parts
   held still (c), and HM's with its pelvis scaled (d).
3. Which parameters: one link system with its own fit, one group of another variant's
   fitted shared parameters put in at a time (natural lengths, vertical foot springs
   and dampers, horizontal ones, wobbling masses).
4. The demand of each link system: the vertical ground force the whole-body mass centre
   needs when the model follows the recorded trunk angle with its front foot pinned where
   it touched down, and the difference the pelvis, shoulder girdle and trunk length make.
5. What the fits chose for the foot: natural lengths against the landmarks' recorded
   heights, the springs, and the share of the vertical impulse each contact point carries.
6. The launch: the mass centre's vertical velocity 50 ms after contact, simulated, from
   the plate's impulse and from the landmarks.
7. The front MTP's rise from 50 ms to release, split into the mass centre's own rise,
   the drive's and the simulated trunk angle's departure from the recorded one.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

import anglesim as an
from anglesim.model.description import wobbling_split
from anglesim.model.names import trial_parameter
from anglesim.model.parameters import load_trial_values
from anglesim.recording.landmarks import model_with_landmarks
from anglesim.recording.splines import fit_quintic
from anglesim.score.score import score_trial
from anglesim.search.annealing import AnnealingSettings, anneal
from anglesim.search.space import build_space
from anglesim.study.mechanism import placed_points
from anglesim.simulation.kinematics import rotate, shape
from anglesim.model.trial import RecordedTrial
from anglesim.simulation.simulate import SimulationResult, Simulator
from anglesim.simulation.trials import load_trials

VARIANTS = ("PM", "HM", "TM")
TRIALS = ("reference:1", "reference:2", "reference:3", "reference:4")
#: A foot is "off" once no contact point is compressed; the first samples after contact
#: are skipped (a point may touch a few ms after the first).
SETTLE_S = 0.010
#: The demand's window after contact, s: where HM's and TM's feet leave the plate.
DEMAND_WINDOW_S = (0.040, 0.060)
#: The instant after contact, s, from which the launch and the foot's rise are measured:
#: just before the first foot leaves on these trials.
FROM_S = 0.050
#: The last part of the phase whose mean vertical force is reported, s.
LATE_S = 0.020
#: Points added to a trial's score, in the constrained searches, when its foot leaves the
#: plate at any instant (the size of the study's own penalties).
FLIGHT_PENALTY = 10.0
#: The demo budget's annealing schedule (``anglesim.study.config``).
DEMO_SCHEDULE = AnnealingSettings(initial_temperature=2.0, temperature_reduction=0.85, sweeps_per_adjustment=10,
                                  adjustments_per_temperature=3)


# -- reading the study ------------------------------------------------------------------

def read_fits(folder: Path) -> dict[str, dict]:
    """Each variant's fitted shared parameters and per-trial values (determination's
    three trials and evaluation's one), for the variants whose two fits are there."""
    fits = {}
    for variant in VARIANTS:
        det = folder / "fits" / variant / "determination" / "parameters.toml"
        ev = folder / "fits" / variant / "evaluation" / "parameters.toml"
        if not (det.is_file() and ev.is_file()):
            print(f"# {variant}: no finished fit in {det.parent.parent} yet, skipped")
            continue
        heads = [path.read_text().split("\n", 1)[0] for path in (det, ev)]
        if any("PARTIAL" in h or "NOT A SUCCESS" in h for h in heads):
            print(f"# {variant}: a fit there is headed partial or not a success, skipped")
            continue
        shared = {k: v for k, v in an.load_parameters(det).items() if "." in k}
        values = {**load_trial_values(det), **load_trial_values(ev)}
        values.pop("", None)
        fits[variant] = {"shared": shared, "values": values}
    return fits


# -- what a simulated foot does -----------------------------------------------------------

def foot_story(result: SimulationResult, trial: RecordedTrial, gravity: float) -> dict:
    """The front foot's contact in one simulation, over contact to the lab's release.

    ``off_ms``: first time after contact (ms) at which no contact point is compressed
    (NaN: never); ``back_ms``: when a point is compressed again after that (NaN: not
    before release); ``lift_mm``: the lowest point's greatest height above its spring's
    natural length; ``zero_ms``: first time the total vertical force is zero (clipped), and
    ``reload_ms`` when it is positive again (NaN: not before release);
    ``fy_release_bw``: vertical force at the release frame; ``fy_late_bw``: its mean
    over the last 20 ms before release.
    """
    t = result.time_s - trial.t_start
    release = trial.events["ball_release"] - trial.t_start
    phase = (t >= SETTLE_S) & (t <= release + 1e-9)
    compression = np.stack([d[:, 1] for d in result.contact_displacement_m.values()], axis=1)
    on = (compression < 0.0).any(axis=1)
    bw = result.athlete_mass_kg * gravity
    fy = result.grf_N[:, 1] / bw
    off = np.flatnonzero(phase & ~on)
    off_ms = back_ms = math.nan
    if off.size:
        off_ms = 1e3 * t[off[0]]
        back = np.flatnonzero(phase & on & (np.arange(t.size) > off[0]))
        back_ms = 1e3 * t[back[0]] if back.size else math.nan
    zero = np.flatnonzero(phase & (fy <= 0.0))
    reload_ms = math.nan
    if zero.size:
        again = np.flatnonzero(phase & (fy > 0.0) & (np.arange(t.size) > zero[0]))
        reload_ms = 1e3 * t[again[0]] if again.size else math.nan
    i_rel = int(np.argmin(np.abs(t - release)))
    late = (t >= release - LATE_S) & (t <= release + 1e-9)
    return {"off_ms": off_ms, "back_ms": back_ms,
            "lift_mm": 1e3 * float(np.max(compression[phase].min(axis=1))),
            "zero_ms": 1e3 * t[zero[0]] if zero.size else math.nan, "reload_ms": reload_ms,
            "fy_release_bw": float(fy[i_rel]), "fy_late_bw": float(fy[late].mean()),
            "off_at_release": bool(not on[i_rel])}


def zero_span(s: dict) -> str:
    """When the vertical force is clipped to zero: from when, to when it loads again."""
    if math.isnan(s["zero_ms"]):
        return "never      "
    end = "release" if math.isnan(s["reload_ms"]) else f"{s['reload_ms']:.0f} ms"
    return f"{s['zero_ms']:3.0f}-{end:7s}"


def story_line(s: dict) -> str:
    def ms(x: float) -> str:
        return "   -" if math.isnan(x) else f"{x:4.0f}"
    return (f"off {ms(s['off_ms'])} ms, back {ms(s['back_ms'])} ms, lift {s['lift_mm']:6.1f} mm, "
            f"Fy zero {zero_span(s)}, Fy release {s['fy_release_bw']:5.2f} BW, "
            f"last 20 ms {s['fy_late_bw']:5.2f} BW")


# -- link systems, and link systems with a part taken out ---------------------------------

class WithoutParts:
    """A trial's drive with some of the TM link system's driven parts held still: the
    pelvis or the shoulder girdle at zero length (its centres coincident), the trunk at
    its nominal length. ``TM`` with all three is ``PM``; with the shoulder girdle and the
    trunk length, ``HM``. With ``scale`` between 0 and 1 the parts are scaled instead: a
    massless segment's length times ``scale``, the trunk's length ``L0 + scale (L - L0)``."""

    def __init__(self, drive, model, parts: tuple[str, ...], scale: float = 0.0):
        self._drive = drive
        self._scaled = {}  # channel -> (the value it is scaled towards, scale)
        for part in parts:
            if part == "trunk_length":
                self._scaled[f"length:{model.root}"] = (model.segments[model.root].length_m, scale)
            else:
                self._scaled[f"length:{part}"] = (0.0, scale)

    @property
    def channels(self):
        return self._drive.channels

    @property
    def t_start(self):
        return self._drive.t_start

    @property
    def t_end(self):
        return self._drive.t_end

    def evaluate(self, t):
        out = dict(self._drive.evaluate(t))
        for channel, (still, k) in self._scaled.items():
            q, dq, ddq = out[channel]
            out[channel] = (still + k * (q - still), k * dq, k * ddq)
        return out


PARTS = ("pelvis", "shoulder_girdle", "trunk_length")


def simulator(model, variant: str, trial: RecordedTrial, without: tuple[str, ...] = (),
              scale: float = 0.0) -> Simulator:
    """The study's simulator of ``trial`` (``Simulator.for_trial``), or the same with some
    of the link system's parts held still or scaled (:class:`WithoutParts`)."""
    sim = Simulator.for_trial(model, variant, trial)
    if not without:
        return sim
    return Simulator(model, variant, WithoutParts(trial.drive, model, without, scale), sim.t_start, sim.t_end,
                     sim.initial, sim.output_interval_s, defaults=sim.defaults,
                     recorded_start_force_N=sim.recorded_start_force_N, placement=sim.placement)


# -- what a link system demands of the ground ---------------------------------------------

def whole_body_com(model, sh) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], float]:
    """The whole-body mass centre (rigid part, wobbling masses at their attachments; the
    ball left out) relative to the root origin in the root frame, with its first and
    second time derivatives, and the athlete's mass, kg."""
    mass = sh.rigid_mass
    total = [sh.rigid_mass * sh.G[k] for k in range(3)]
    for w in model.wobbling_masses:
        mw = wobbling_split(model.segments[w.segment], w)["wobbling_mass_kg"]
        att = sh.points[f"attachment:{w.name}"]
        for k in range(3):
            total[k] = total[k] + mw * (att[k] + sh.G[k])
        mass += mw
    return tuple(x / mass for x in total), mass


# -- the experiments ----------------------------------------------------------------------

GROUPS = {
    "natural lengths": lambda name: name.endswith(".natural_length"),
    "vertical springs+dampers (s1, d2)": lambda name: name.endswith((".vertical_stiffness", ".vertical_damping")),
    "horizontal (s3, d4)": lambda name: name.endswith((".horizontal_stiffness", ".horizontal_damping")),
    "all foot parameters": lambda name: name.split(".")[0] in ("toe", "mtp", "heel"),
    "vertical stiffnesses s1": lambda name: name.endswith(".vertical_stiffness"),
    "vertical dampings d2": lambda name: name.endswith(".vertical_damping"),
    "toe and MTP s1, d2": lambda name: name.split(".")[0] in ("toe", "mtp") and ".vertical_" in name,
    "heel s1, d2": lambda name: name.split(".")[0] == "heel" and ".vertical_" in name,
    "wobbling masses (s5, d6)": lambda name: ".wobbling_" in name,
}


class Study:
    """The default study's model and trials (the bundled bowler, ``reference:1`` to ``4``),
    prepared as ``anglesim study`` prepares them, and the simulators of each link system,
    built once. Section 0 of the output checks them against the study's own simulations."""

    def __init__(self, folder: Path, specs=TRIALS):
        self.fits = read_fits(folder)
        model = an.load_model()
        self.trials = load_trials(list(specs), model=model)
        self.model = model_with_landmarks(model, self.trials)
        self._sims: dict = {}

    def sim(self, link: str, trial: RecordedTrial, without: tuple[str, ...] = (), scale: float = 0.0) -> Simulator:
        key = (link, trial.name, without, scale)
        if key not in self._sims:
            self._sims[key] = simulator(self.model, link, trial, without, scale)
        return self._sims[key]

    def run(self, link: str, trial: RecordedTrial, shared: dict, values: dict, without: tuple[str, ...] = (),
            scale: float = 0.0) -> dict:
        sim = self.sim(link, trial, without, scale)
        result = sim.run(shared, values)
        if not result.success:
            raise RuntimeError(f"{link} on {trial.name}: {result.message}")
        score = score_trial(result, trial, sim.compiled.penalty_limits)
        return {**foot_story(result, trial, self.model.gravity_m_per_s2),
                "F1": score.F1, "F3": score.F3, "F": score.F, "penalty": score.penalty}


def summary(stories: list[dict]) -> str:
    """One cell of a table over trials: how many feet are off at release, the mean
    foot-off time of those that left, the mean force over the last 20 ms."""
    off = [s["off_ms"] for s in stories if not math.isnan(s["off_ms"])]
    stay = sum(s["off_at_release"] for s in stories)
    left = f"left in {len(off)} at {min(off):3.0f}-{max(off):3.0f} ms" if off else "left in 0           "
    return (f"off at release {stay}/{len(stories)}, {left}, "
            f"lift {np.mean([s['lift_mm'] for s in stories]):5.1f} mm, "
            f"last 20 ms {np.mean([s['fy_late_bw'] for s in stories]):4.2f} BW; "
            f"F1 {np.mean([s['F1'] for s in stories]):4.1f} %, F3 {np.mean([s['F3'] for s in stories]):4.1f} deg, "
            f"F {np.mean([s['F'] for s in stories]):4.2f} (+{np.mean([s['penalty'] for s in stories]):.0f} penalty)")


def check_reproduction(study: Study, folder: Path) -> None:
    """The script's simulations against the study's own (``simulations/V/T/timeseries.csv``)."""
    print("\n## 0. The study's simulations reproduced (vertical force, largest difference)")
    for variant, fit in study.fits.items():
        worst = 0.0
        for trial in study.trials:
            path = folder / "simulations" / variant / trial.name / "timeseries.csv"
            if not path.is_file():
                continue
            table = np.genfromtxt(path, delimiter=",", names=True)
            result = study.sim(variant, trial).run(fit["shared"], fit["values"][trial.name])
            worst = max(worst, float(np.max(np.abs(result.grf_N[:, 1] - table["grf_y_N"]))))
        print(f"{variant}: {worst:.2e} N")


def as_fitted(study: Study) -> None:
    print("\n## 1. Each variant as fitted (times after contact; release 107-110 ms)")
    g = study.model.gravity_m_per_s2
    for trial in study.trials:
        t = trial.times_s - trial.t_start
        release = trial.events["ball_release"] - trial.t_start
        fy = trial.grf_N[:, 1] / (trial.athlete_mass_kg * g)
        phase = t <= release + 1e-9
        print(f"recorded {trial.name}: vertical force {fy[int(np.argmin(np.abs(t - release)))]:.2f} BW at release, "
              f"lowest {fy[phase].min():.2f} BW (at {1e3 * t[phase][np.argmin(fy[phase])]:.0f} ms)")
    for variant, fit in study.fits.items():
        for trial in study.trials:
            s = study.run(variant, trial, fit["shared"], fit["values"][trial.name])
            print(f"{variant} {trial.name}: {story_line(s)}; F1 {s['F1']:.1f} %, F {s['F']:.2f}")


def link_against_parameters(study: Study) -> None:
    print("\n## 2a. Link system (rows) x fitted parameter set, shared and per-trial (columns), over the 4 trials")
    for link in VARIANTS:
        for source, fit in study.fits.items():
            stories = [study.run(link, t, fit["shared"], fit["values"][t.name]) for t in study.trials]
            print(f"link {link}, {source}'s fit: {summary(stories)}")
    print("\n## 2b. Own shared parameters, another variant's per-trial values")
    for link, own in study.fits.items():
        for source, fit in study.fits.items():
            if source == link:
                continue
            stories = [study.run(link, t, own["shared"], fit["values"][t.name]) for t in study.trials]
            print(f"link {link}, own shared, {source}'s per-trial values: {summary(stories)}")
    print("\n## 2c. The TM link system with parts held still (pelvis, shoulder girdle at zero length; "
          "trunk at its nominal length), each fitted parameter set")
    pairs = [(a, b) for i, a in enumerate(PARTS) for b in PARTS[i + 1:]]
    for without in [(), *((p,) for p in PARTS), *pairs, PARTS]:
        for source, fit in study.fits.items():
            stories = [study.run("TM", t, fit["shared"], fit["values"][t.name], without) for t in study.trials]
            label = "TM" if not without else "TM without " + " + ".join(without)
            print(f"{label:45s} {source}'s fit: {summary(stories)}")


def pelvis_dose(study: Study) -> None:
    print("\n## 2d. The HM link system with its pelvis scaled (projected hip separation x k), "
          "each fitted parameter set")
    for k in (0.0, 0.25, 0.5, 0.75, 1.0):
        for source, fit in study.fits.items():
            stories = [study.run("HM", t, fit["shared"], fit["values"][t.name], ("pelvis",), k)
                       for t in study.trials]
            print(f"pelvis x {k:4.2f}, {source}'s fit: {summary(stories)}")


def parameter_groups(study: Study) -> None:
    print("\n## 3. One group of another variant's fitted shared parameters in a link system's own fit")
    for link, own in study.fits.items():
        for source, fit in study.fits.items():
            if source == link:
                continue
            for group, member in GROUPS.items():
                shared = {k: (fit["shared"][k] if member(k) else v) for k, v in own["shared"].items()}
                stories = [study.run(link, t, shared, own["values"][t.name]) for t in study.trials]
                print(f"link {link}, own fit with {source}'s {group:34s}: {summary(stories)}")


def foot_below_com(model, variant: str, trial: RecordedTrial, drive=None, pin: str = "mtp",
                   step_s: float = 0.0005) -> tuple:
    """How far the front-foot point ``pin`` is below the whole-body mass centre (m) when
    the link system of ``variant`` is shaped by the trial's drive and turned by the
    recorded trunk angle, and the pelvis half-vector's vertical part (front hip above the
    mid-hip, m): what the drive alone does to the foot relative to the mass centre."""
    t = np.arange(trial.t_start, trial.t_end + 1e-12, step_s)
    sh = shape(model, variant, trial.drive if drive is None else drive, t)
    com, _ = whole_body_com(model, sh)
    point = next(c for c in model.contact_points if c.name == pin)
    p = sh.segment_points[point.segment][point.point]
    theta = fit_quintic(trial.times_s, trial.trunk_orientation_rad, name="trunk_orientation",
                        angle=True).evaluate(t)
    below = rotate(theta, tuple(com[k] - p[k] for k in range(3)))
    front_hip = next(j.child for j in model.joints if j.name == f"{trial.metadata.get('front_foot', 'left')}_hip")
    half = rotate(theta, sh.origins[front_hip])  # the root origin is the mid-hip
    return t - trial.t_start, below, half


def demand(study: Study) -> None:
    g = study.model.gravity_m_per_s2
    print("\n## 4. What the drive demands: the vertical force M (y'' + g) of each link system's mass centre, BW, "
          "mean over 40-60 ms (where HM's and TM's feet leave), no dynamics, the recorded trunk angle; (i) placed "
          "on the recorded mid-hip path, (ii) with its front-foot MTP pinned where it is at contact; HM - PM "
          "beside the pelvis term -y''(front hip - mid-hip)/g; how far the drive raises the pinned foot towards "
          "the mass centre from 50 ms to release, mm")
    systems = [("PM", "PM", ()), ("HM", "HM", ()), ("TM", "TM", ()),
               ("TM without pelvis", "TM", ("pelvis",)), ("TM without trunk length", "TM", ("trunk_length",)),
               ("TM without shoulder girdle", "TM", ("shoulder_girdle",))]
    for trial in study.trials:
        release = trial.events["ball_release"] - trial.t_start
        line, rises = [], []
        needed = {}
        for label, variant, without in systems:
            drive = WithoutParts(trial.drive, study.model, without) if without else None
            t, below, half = foot_below_com(study.model, variant, trial, drive)
            fy = (below[2][:, 1] + g) / g
            window = (t >= DEMAND_WINDOW_S[0]) & (t <= DEMAND_WINDOW_S[1])
            needed[label] = fy
            i50, irel = int(np.argmin(np.abs(t - FROM_S))), int(np.argmin(np.abs(t - release)))
            drop = 1e3 * (below[0][irel, 1] - below[0][i50, 1])  # COM above the foot: its change
            line.append(f"{label} {fy[window].mean():5.2f}")
            rises.append(f"{label} {-drop:+5.1f}")
            if label == "HM":
                pelvis_term = -half[2][:, 1] / g
                hm_pm = (needed["HM"] - needed["PM"])[window].mean()
                hip = 1e3 * half[0][:, 1]
                i_min = int(np.argmin(np.where(t <= release, hip, np.inf)))
        placed = []
        tr = trial.times_s - trial.t_start
        frames = (tr >= DEMAND_WINDOW_S[0] - 1e-9) & (tr <= DEMAND_WINDOW_S[1] + 1e-9)
        for variant in VARIANTS:
            com = placed_points(study.model, variant, trial)["com"]
            spline = fit_quintic(trial.times_s, com[:, 1], name=f"{variant} mass centre height")
            a = spline.acceleration(trial.times_s)
            placed.append(f"{variant} {((a + g) / g)[frames].mean():5.2f}")
        a = fit_quintic(trial.times_s, trial.com_position_m[:, 1], name="recorded mass centre height").acceleration(
            trial.times_s)
        plate = trial.grf_N[frames, 1].mean() / (trial.athlete_mass_kg * g)
        print(f"{trial.name}: on the recorded mid-hip path (no pinned foot) Fy needed " + ", ".join(placed)
              + f"; the recording's mass centre {((a + g) / g)[frames].mean():5.2f}; the plate {plate:5.2f}")
        print(f"{trial.name}: front foot pinned, Fy needed " + ", ".join(line))
        print(f"   HM - PM {hm_pm:5.2f} BW against the pelvis term {pelvis_term[window].mean():5.2f} BW; "
              f"front hip above mid-hip {hip[0]:+.0f} mm at contact, {hip[i_min]:+.0f} at {1e3 * t[i_min]:.0f} ms, "
              f"{hip[irel]:+.0f} at release")
        print("   foot rises towards the mass centre, 50 ms -> release (mm): " + ", ".join(rises))


def landmark_heights(study: Study) -> dict[str, tuple[float, float, float]]:
    """Each contact landmark's recorded height, m, mean over the trials: at contact, its
    lowest from contact to release, and at release (the ground is at zero)."""
    out = {}
    for point in ("toe", "mtp", "heel"):
        rows = []
        for trial in study.trials:
            front = trial.metadata.get("front_foot", "left")
            y = trial.projected_points[f"{front}_{point}_landmark"][:, 1]
            t = trial.times_s - trial.t_start
            release = trial.events["ball_release"] - trial.t_start
            phase = t <= release + 1e-9
            rows.append((y[0], y[phase].min(), y[int(np.argmin(np.abs(t - release)))]))
        out[point] = tuple(np.mean(rows, axis=0))
    return out


def what_the_fits_chose(study: Study) -> None:
    print("\n## 5. The fitted foot: natural length l0 against the landmark's recorded height (mean of the "
          "4 trials), vertical stiffness s1 and damping d2, horizontal s3 and d4; share of the vertical "
          "impulse per point")
    for point, (first, lowest, last) in landmark_heights(study).items():
        print(f"recorded {point:4s} landmark: {100 * first:5.2f} cm at contact, lowest {100 * lowest:5.2f} cm, "
              f"{100 * last:5.2f} cm at release")
    for variant, fit in study.fits.items():
        shared = fit["shared"]
        for point in ("toe", "mtp", "heel"):
            print(f"{variant} {point:4s}: l0 {100 * shared[f'{point}.natural_length']:5.2f} cm, "
                  f"s1 {shared[f'{point}.vertical_stiffness']:8.0f} N/m, "
                  f"d2 {shared[f'{point}.vertical_damping']:8.0f} N s/m2, "
                  f"s3 {shared[f'{point}.horizontal_stiffness']:7.2f} 1/m, "
                  f"d4 {shared[f'{point}.horizontal_damping']:5.2f} s/m")
        shares = {p: [] for p in ("toe", "mtp", "heel")}
        late = {p: [] for p in ("toe", "mtp", "heel")}
        for trial in study.trials:
            r = study.sim(variant, trial).run(shared, fit["values"][trial.name])
            t = r.time_s - trial.t_start
            release = trial.events["ball_release"] - trial.t_start
            for window, store in (((t <= FROM_S), shares), (((t > FROM_S) & (t <= release + 1e-9)), late)):
                total = r.grf_N[window, 1].sum()
                for p in store:
                    store[p].append(r.contact_grf_N[p][window, 1].sum() / total if total > 0 else math.nan)
        def listed(store: dict) -> str:
            if all(math.isnan(x) for v in store.values() for x in v):
                return "no vertical force"
            return ", ".join(f"{p} {100 * np.nanmean(v):.0f} %" for p, v in store.items())
        print(f"{variant} vertical impulse share 0-50 ms: {listed(shares)}; 50 ms-release: {listed(late)}")


def launch(study: Study) -> None:
    print("\n## 6. The launch: the mass centre's vertical velocity 50 ms after contact (m/s, mean of the 4 trials): "
          "simulated, the recording's landmark estimate, and the plate's (the fitted initial velocity plus the "
          "recorded vertical impulse less weight)")
    for link in VARIANTS:
        for source, fit in study.fits.items():
            sim_v, plate_v, landmark_v, start = [], [], [], []
            for trial in study.trials:
                values = fit["values"][trial.name]
                r = study.sim(link, trial).run(fit["shared"], values)
                t = r.time_s - trial.t_start
                i = int(np.argmin(np.abs(t - FROM_S)))
                sim_v.append(r.com_velocity_m_per_s[i, 1])
                tr = trial.times_s - trial.t_start
                j = int(np.argmin(np.abs(tr - FROM_S)))
                g = study.model.gravity_m_per_s2
                net = trial.grf_N[: j + 1, 1] / r.athlete_mass_kg - g
                impulse = float(np.sum(0.5 * (net[1:] + net[:-1]) * np.diff(tr[: j + 1])))  # trapezoid, m/s
                plate_v.append(values["initial_com_velocity_y"] + impulse)
                landmark_v.append(trial.com_velocity_m_per_s[j, 1])
                start.append(values["initial_com_velocity_y"])
            print(f"link {link}, {source}'s fit: start {np.mean(start):+.2f}, simulated {np.mean(sim_v):+.2f} "
                  f"({min(sim_v):+.2f} to {max(sim_v):+.2f}), plate {np.mean(plate_v):+.2f}, "
                  f"landmarks {np.mean(landmark_v):+.2f}")


def rise_parts(study: Study) -> None:
    print("\n## 7. Where the simulated front MTP's rise from 50 ms to release comes from (mm, mean of the 4 trials): "
          "the mass centre's own rise + the drive's (the link system shaped by the trial's drive, turned by the "
          "recorded trunk angle) + the simulated trunk's departure from the recorded angle; the trunk's "
          "difference from the recorded angle at release")
    for link in VARIANTS:
        for source, fit in study.fits.items():
            rows = []
            for trial in study.trials:
                sim = study.sim(link, trial)
                r = sim.run(fit["shared"], fit["values"][trial.name])
                com, _ = whole_body_com(study.model, sim.output_shape)
                point = next(c for c in study.model.contact_points if c.name == "mtp")
                p = sim.output_shape.segment_points[point.segment][point.point][0]
                rel = p - com[0]  # the MTP from the mass centre, root frame

                def height(theta: np.ndarray) -> np.ndarray:
                    return np.sin(theta) * rel[:, 0] + np.cos(theta) * rel[:, 1]

                recorded = np.interp(r.time_s, trial.times_s, trial.trunk_orientation_rad)
                t = r.time_s - trial.t_start
                i0 = int(np.argmin(np.abs(t - FROM_S)))
                i1 = int(np.argmin(np.abs(t - (trial.events["ball_release"] - trial.t_start))))
                y_com = r.com_position_m[:, 1]
                by_drive = height(recorded)
                simulated = height(r.trunk_orientation_rad)
                rows.append((y_com[i1] + simulated[i1] - y_com[i0] - simulated[i0], y_com[i1] - y_com[i0],
                             by_drive[i1] - by_drive[i0], simulated[i1] - simulated[i0] - (by_drive[i1] - by_drive[i0]),
                             math.degrees(r.trunk_orientation_rad[i1] - recorded[i1])))
            m = np.mean(rows, axis=0)
            print(f"link {link}, {source}'s fit: MTP rises {1e3 * m[0]:+5.1f} = mass centre {1e3 * m[1]:+5.1f} "
                  f"+ drive {1e3 * m[2]:+5.1f} + trunk {1e3 * m[3]:+5.1f}; trunk at release {m[4]:+4.1f} deg")


def constrained_search(study: Study, link: str, start: str, budget: int, seed: int = 0) -> None:
    """A determination on ``link``'s link system, from ``start``'s fit, whose objective adds
    :data:`FLIGHT_PENALTY` for each trial whose foot leaves the plate: can this link system
    keep its foot on, and at what cost in F?"""
    trials = study.trials[:3]
    fit = study.fits[start]
    space = build_space(study.model, trials, shared_start=fit["shared"])
    named = dict(zip(space.names, space.start))
    for trial in trials:
        named.update({trial_parameter(trial.name, k): v for k, v in fit["values"][trial.name].items()})
    x0 = np.clip(space.internal(np.array([named[n] for n in space.names])), space.free_lower, space.free_upper)
    sims = [study.sim(link, t) for t in trials]
    limits = sims[0].compiled.penalty_limits
    g = study.model.gravity_m_per_s2

    def evaluate(x: np.ndarray) -> tuple[float, list]:
        shared, per_trial = space.split(x)
        total, rows = 0.0, []
        for sim, trial, values in zip(sims, trials, per_trial):
            result = sim.run(shared, values)
            if not result.success:
                return 1e3, []
            score = score_trial(result, trial, limits)
            story = foot_story(result, trial, g)
            left = not math.isnan(story["off_ms"])
            total += score.score + (FLIGHT_PENALTY if left else 0.0)
            rows.append((trial.name, score, story))
        return total / len(trials), rows

    found = anneal(evaluate, space.free_lower, space.free_upper, x0, budget=budget, seed=seed,
                   settings=DEMO_SCHEDULE)
    value, rows = evaluate(found.x)
    own = study.fits[link]
    own_F = np.mean([study.run(link, t, own["shared"], own["values"][t.name])["F"] for t in trials])
    print(f"link {link}, from {start}'s fit, {found.nfev} evaluations (seed {seed}): objective {value:.2f}, "
          f"F {np.mean([r[1].F for r in rows]):.2f} (the study's own fit, foot off: {own_F:.2f})")
    for name, score, story in rows:
        print(f"   {name}: F1 {score.F1:4.1f} %, F2 {score.F2:4.2f} %, F3 {score.F3:4.2f} deg, F4 {score.F4:4.2f} %, "
              f"F {score.F:4.2f}, penalties {score.penalty:.0f}; {story_line(story)}")
    shared, _ = space.split(found.x)
    print("   foot: " + "; ".join(f"{p} l0 {100 * shared[f'{p}.natural_length']:.2f} cm, "
                                    f"s1 {shared[f'{p}.vertical_stiffness']:.0f} N/m, "
                                    f"d2 {shared[f'{p}.vertical_damping']:.0f} N s/m2" for p in ("toe", "mtp", "heel")))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a study's output folder (anglesim study --out FOLDER)")
    parser.add_argument("--search", type=int, default=0, metavar="N",
                        help="also run the constrained searches (foot kept on), N evaluations each "
                             "(the demo's 28000: about 2.5 min each, four searches)")
    args = parser.parse_args(argv)
    if not (args.folder / "fits").is_dir():
        print(f"{args.folder}: no fits/ folder; give the folder of anglesim study --out", file=sys.stderr)
        return 2
    study = Study(args.folder)
    if not study.fits:
        print(f"{args.folder}: no variant's fit is finished yet", file=sys.stderr)
        return 1
    for variant, fit in study.fits.items():
        missing = [t.name for t in study.trials if t.name not in fit["values"]]
        if missing:
            print(f"{args.folder / 'fits' / variant}: no per-trial values for {', '.join(missing)}; this script "
                  f"reruns the default study ({', '.join(TRIALS)})", file=sys.stderr)
            return 2
    check_reproduction(study, args.folder)
    as_fitted(study)
    link_against_parameters(study)
    pelvis_dose(study)
    parameter_groups(study)
    demand(study)
    what_the_fits_chose(study)
    launch(study)
    rise_parts(study)
    if args.search:
        print("\n## 8. Searches that keep the foot on: a determination on bowl_02, bowl_09, bowl_11 whose objective "
              f"adds {FLIGHT_PENALTY:.0f} points for each trial whose foot leaves the plate at any instant "
              "(demo schedule)")
        for link in ("HM", "TM"):
            for start in ("PM", link):
                if link in study.fits and start in study.fits:
                    constrained_search(study, link, start, args.search)
    return 0


if __name__ == "__main__":
    sys.exit(main())
