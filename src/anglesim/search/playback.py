"""What the torque generators must give for a delivery, and the activations that give it.

The angle-driven run of a delivery (its recorded joint angles prescribed) has net joint
moments (``anglesim.simulation.mechanics.joint_loads``); the moment playback test shows
that the torque-driven engine fed those moments reproduces the run. A generator can give
its share of that moment only if its maximum voluntary torque at the recorded angle and
angular velocity is at least as large:

- :func:`strength_demand`: for each generator of each torque-driven joint, the moment it
  must give (the net moment in its direction, N m, zero when the other generator's
  direction is needed), its maximum at full activation at the recorded kinematics, and
  their ratio: the activation the moment needs (above 1: the preset is too weak there);
- :func:`fit_history`: a chain of quintic ramps fitted by least squares to an activation
  time history (that ratio, clipped to the schedule's level bounds): the match's start,
  so that it begins from the playback's torques rather than from arbitrary ramps.

Conventions (docs/model.md, "Torque drive"): the net torque on a joint angle is
``extension * (T_extensor - T_flexor)``; a generator's velocity is its own concentric
one (positive while it shortens). Times are seconds from the phase's start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from scipy.optimize import least_squares

from anglesim.model.activations import ActivationHistory, ActivationSet, Ramp
from anglesim.model.description import ModelDescription
from anglesim.model.strength import DEFAULT_STRENGTH, Strength, load_strength
from anglesim.model.trial import RecordedTrial, TrialValues
from anglesim.search.activations import ScheduleBounds
from anglesim.simulation.generators import activation_series, maximum_voluntary_torque
from anglesim.simulation.mechanics import joint_loads
from anglesim.simulation.simulate import Simulator


@dataclass(frozen=True)
class GeneratorDemand:
    """What one generator must give over a delivery (SI), sample by sample.

    Attributes
    ----------
    time_s : (n,) array
        From the phase's start, up to the release.
    angle_rad, concentric_velocity_rad_per_s : (n,) arrays
        The joint's recorded angle; the generator's own shortening velocity.
    need_N_m : (n,) array
        The net joint moment in this generator's direction (0 where the other's is needed).
    maximum_N_m : (n,) array
        Its maximum voluntary torque at full activation at the recorded kinematics.
    """

    time_s: np.ndarray
    angle_rad: np.ndarray
    concentric_velocity_rad_per_s: np.ndarray
    need_N_m: np.ndarray
    maximum_N_m: np.ndarray

    @property
    def activation(self) -> np.ndarray:
        """The activation the need asks for (inf where the generator can give nothing)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.need_N_m > 0, self.need_N_m / self.maximum_N_m, 0.0)

    def summary(self) -> dict[str, float]:
        """The figures of a strength check: the share of the phase the generator is
        needed, the peak and median need (N m), the median maximum when needed, the share
        of those instants beyond the maximum and the median and 90th percentile ratio."""
        on = self.need_N_m > 0
        if not on.any():
            return {"needed_share": 0.0, "peak_need_N_m": 0.0, "median_need_N_m": 0.0,
                    "median_maximum_N_m": float(np.median(self.maximum_N_m)), "beyond_maximum_share": 0.0,
                    "median_ratio": 0.0, "p90_ratio": 0.0}
        r = self.activation[on]
        return {"needed_share": float(on.mean()), "peak_need_N_m": float(self.need_N_m.max()),
                "median_need_N_m": float(np.median(self.need_N_m[on])),
                "median_maximum_N_m": float(np.median(self.maximum_N_m[on])),
                "beyond_maximum_share": float(np.mean(r > 1.0)), "median_ratio": float(np.median(r)),
                "p90_ratio": float(np.percentile(r, 90, method="higher"))}


def strength_demand(model: ModelDescription, variant: str, trial: RecordedTrial, shared: Mapping[str, float],
                    values: TrialValues | Mapping[str, float] | None = None,
                    strength: str | Strength = DEFAULT_STRENGTH, output_interval_s: float = 1e-3,
                    ) -> dict[str, GeneratorDemand]:
    """Each generator's demand (:class:`GeneratorDemand`) over the angle-driven run of
    ``trial`` with ``shared`` and ``values``, for every ``drive = "torque"`` joint of
    ``model`` (the angle-driven run prescribes them at their recorded angles).

    Raises
    ------
    ValueError
        The angle-driven run diverged (its moments would mean nothing).
    """
    sim = Simulator.for_trial(model, variant, trial, output_interval_s=output_interval_s)
    result = sim.run(dict(shared), None if values is None else dict(values))
    if not result.success:
        raise ValueError(f"trial {trial.name}: the angle-driven run {result.message}; no moments to play back")
    moments = joint_loads(sim, result).moment_Nm
    st = strength if isinstance(strength, Strength) else load_strength(strength, model=model)
    t = result.time_s
    upto = t <= result.ball_release_time_s + 1e-12 if math.isfinite(result.ball_release_time_s) else np.ones(t.size, bool)
    channels = sim.drive.evaluate(t[upto])
    out = {}
    for joint in (j.name for j in model.joints if j.drive == "torque"):
        q, qd = channels[f"angle:{joint}"][0], channels[f"angle:{joint}"][1]
        js = st.of(joint)
        net = js.extension * moments[joint][upto]  # positive: extension needed
        for direction, gen, need in (("extensor", js.extensor, net), ("flexor", js.flexor, -net)):
            w = (1.0 if direction == "extensor" else -1.0) * js.extension * qd
            row = gen.row()
            cap = np.array([maximum_voluntary_torque(float(a), float(v), row) for a, v in zip(q, w)])
            out[f"{joint}.{direction}"] = GeneratorDemand(t[upto] - sim.t_start, q, w, np.maximum(need, 0.0), cap)
    return out


def _names(ramps: int) -> list[str]:
    return ["initial"] + [k for r in range(ramps) for k in (("onset" if r == 0 else "gap"), "duration", "level")]


def _history(x: np.ndarray, ramps: int) -> ActivationHistory:
    chain, end = [], None
    for r in range(ramps):
        o, d, lv = x[1 + 3 * r:4 + 3 * r]
        onset = o if r == 0 else end + o
        chain.append(Ramp(float(onset), float(d), float(lv)))
        end = onset + d
    return ActivationHistory(float(x[0]), tuple(chain))


def fit_history(time_s: np.ndarray, target: np.ndarray, schedule: ScheduleBounds | None = None) -> ActivationHistory:
    """The chain of ``schedule.ramps`` quintic ramps within ``schedule``'s bounds closest
    (least squares over the samples) to the activation history ``target`` (clipped to the
    level bounds), from a few starts (the ramps spread over the phase)."""
    schedule = schedule or ScheduleBounds()
    t = np.asarray(time_s, dtype=float)
    a = np.clip(np.nan_to_num(np.asarray(target, dtype=float), posinf=schedule.level[1]), *schedule.level)
    n = schedule.ramps
    bounds = [schedule.initial] + [b for r in range(n) for b in
                                   ((schedule.onset_s if r == 0 else schedule.gap_s), schedule.duration_s,
                                    schedule.level)]
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])

    def residual(x: np.ndarray) -> np.ndarray:
        h = _history(x, n)
        return activation_series(t, h.initial, h.arrays()[1]) - a

    span = float(t[-1] - t[0]) if t.size > 1 else 0.1
    best = None
    for first in (0.0, 0.25, 0.5):
        x0 = [float(a[0])]
        for r in range(n):
            onset = t[0] + first * span if r == 0 else 0.0
            level = float(np.mean(a[int(a.size * r / n):max(int(a.size * (r + 1) / n), 1)]))
            x0 += [onset, span / (n + 1), level]
        x0 = np.clip(np.array(x0), lo, hi)
        fit = least_squares(residual, x0, bounds=(lo, hi), diff_step=1e-3)
        if best is None or fit.cost < best.cost:
            best = fit
    return _history(best.x, n)


def playback_activations(demand: Mapping[str, GeneratorDemand], schedule: ScheduleBounds | None = None,
                         ) -> ActivationSet:
    """Every generator's ramps fitted to the activation its demand asks for (:func:`fit_history`)."""
    return ActivationSet({g: fit_history(d.time_s, d.activation, schedule) for g, d in demand.items()},
                         where="moment playback")


def demand_rows(demand: Mapping[str, GeneratorDemand], strength: Strength) -> list[dict[str, Any]]:
    """A strength check's table: one row per generator (:meth:`GeneratorDemand.summary`
    with the preset's T0 and omega_max and the recorded ranges)."""
    rows = []
    for g, d in demand.items():
        joint, direction = g.rsplit(".", 1)
        gen = getattr(strength.of(joint), direction)
        rows.append({"generator": g, **d.summary(), "T0_N_m": gen.T0_N_m,
                     "omega_max_rad_per_s": gen.omega_max_rad_per_s,
                     "theta_opt_deg": math.degrees(gen.theta_opt_rad),
                     "angle_range_deg": [math.degrees(float(d.angle_rad.min())), math.degrees(float(d.angle_rad.max()))],
                     "peak_concentric_velocity_rad_per_s": float(d.concentric_velocity_rad_per_s.max())})
    return rows


def calibrated_generator(demand: GeneratorDemand, base: Mapping[str, Any], mass_kg: float, quantile: float = 90.0,
                         velocity_margin: float = 2.0) -> dict[str, float]:
    """A preset's generator entry (per kg, degrees) placed and scaled so that, at full
    activation, it gives ``demand`` at ``quantile`` % of the instants it is needed.

    From the base entry ``base`` (keys of a preset's generator table, defaults merged):
    ``theta_opt`` moves to the need-weighted mean recorded angle, ``width`` widens to half
    the recorded range if that is wider, ``omega_max`` rises to ``velocity_margin`` times
    the fastest shortening it meets while needed if that is faster, and ``T0`` is
    multiplied by the ``quantile`` of the need over that maximum (never below the base's).
    A generator never needed is kept as it is.
    """
    on = demand.need_N_m > 0
    entry = {k: float(base[k]) for k in ("T0_N_m_per_kg", "omega_max_rad_per_s", "theta_opt_deg", "width_deg")}
    if not on.any():
        return entry
    w = demand.need_N_m[on]
    q = np.unwrap(demand.angle_rad)[on]
    entry["theta_opt_deg"] = math.degrees(float(np.sum(w * q) / np.sum(w)))
    entry["width_deg"] = max(entry["width_deg"], 0.5 * math.degrees(float(q.max() - q.min())))
    entry["omega_max_rad_per_s"] = max(entry["omega_max_rad_per_s"],
                                       velocity_margin * float(demand.concentric_velocity_rad_per_s[on].max()))
    t0 = entry["T0_N_m_per_kg"] * mass_kg
    ratio_max = float(base.get("Tmax_over_T0", 1.4))
    wmax = entry["omega_max_rad_per_s"]
    from anglesim.model.strength import Generator
    gen = Generator(t0, ratio_max * t0, wmax, float(base.get("omega_c_over_omega_max", 0.25)) * wmax,
                    float(base["amin"]), float(base["omega_r_rad_per_s"]), float(base["omega_1_rad_per_s"]),
                    math.radians(entry["theta_opt_deg"]), math.radians(entry["width_deg"]),
                    str(base.get("form", "gaussian")))
    row = gen.row()
    cap = np.array([maximum_voluntary_torque(float(a), float(v), row)
                    for a, v in zip(demand.angle_rad[on], demand.concentric_velocity_rad_per_s[on])])
    with np.errstate(divide="ignore"):
        ratio = np.where(cap > 0, w / cap, np.inf)
    entry["T0_N_m_per_kg"] *= max(1.0, float(np.percentile(ratio, quantile, method="higher")))
    return entry


def calibrated_preset(model: ModelDescription, variant: str, trial: RecordedTrial, shared: Mapping[str, float],
                      base: str = DEFAULT_STRENGTH, quantile: float = 90.0) -> dict[str, Any]:
    """A strength preset (its TOML structure) that is ``base`` with each torque-driven
    joint of ``model`` given its own entry (``[joint.<joint name>]``) calibrated to the
    angle-driven run of ``trial`` (:func:`calibrated_generator`): the athlete assumed as
    strong as the reproduction of his delivery needs."""
    from anglesim.files import read_toml
    from anglesim.model.strength import StrengthError, strength_path

    path = strength_path(base) if not str(base).endswith(".toml") else base
    raw = read_toml(path, StrengthError, "strength preset")
    demand = strength_demand(model, variant, trial, shared, strength=base)
    st = load_strength(base, model=model)
    defaults = raw.get("defaults", {})
    given = {name: dict(table) for name, table in raw["joint"].items()}
    for g, d in demand.items():
        joint, direction = g.rsplit(".", 1)
        key = joint if joint in given else joint.split("_", 1)[-1]
        entry = {**defaults, **given[key][direction]}
        table = raw["joint"].setdefault(joint, {"extension": st.of(joint).extension})
        table[direction] = {k: round(v, 3) for k, v in
                            calibrated_generator(d, entry, model.athlete_mass_kg, quantile).items()}
    return raw


__all__ = ["GeneratorDemand", "calibrated_generator", "calibrated_preset", "demand_rows", "fit_history", "playback_activations",
           "strength_demand"]
