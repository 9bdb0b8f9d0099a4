"""The report of a technique run: ``results.json``, tidy CSVs, figures and ``report.html``.

- ``results.json``: the matched delivery's score beside the angle-driven one and its ball
  speed, the optimised delivery's speed (unperturbed and worst over the onset
  perturbations), the gain in m/s and %, which constraints bind, what changed;
- ``changes.csv`` (joint, generator, quantity, matched, optimised, change),
  ``constraints.csv`` (each constraint at the optimum's worst perturbation),
  ``loads.csv`` (peak forces and joint loads, matched against optimised) and
  ``histories.csv`` (delivery, time, series, value: joint angles, activations, forces);
- figures: the deliveries side by side as stick figures over the recording, joint
  angles, activations, ground force.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from anglesim.files import atomic_write_text
from anglesim.score.technique import OptimisationScore
from anglesim.search.activations import history_dict
from anglesim.search.technique import TechniqueFit, TechniqueScorer, activation_changes
from anglesim.search.torque_runs import joint_limits_rad, recorded_joint_angles, stick_figure
from anglesim.study import technique_figures as figures
from anglesim.study.technique import TechniqueOutcome


@dataclass
class DeliveryRun:
    """One simulated delivery of the report: its runner's simulator, result, angles and
    activation levels at the output samples."""

    label: str
    runner: Any
    result: Any
    angles_rad: dict[str, np.ndarray]
    levels: dict[str, np.ndarray]


def _run(label: str, fit: TechniqueFit) -> DeliveryRun:
    runner, result = fit.simulate()
    return DeliveryRun(label, runner, result, runner.joint_angles(result), dict(result.activation))


def _robust(optimised: TechniqueFit, free: np.ndarray) -> OptimisationScore:
    scorer = TechniqueScorer(optimised.problem)
    try:
        return scorer.score(0, free)
    finally:
        scorer.close()


def _speed(run: DeliveryRun) -> float:
    v = np.asarray(run.result.ball_release_velocity_m_per_s, dtype=float)
    return float(math.hypot(*v)) if np.isfinite(v).all() else math.nan


def load_rows(matched: DeliveryRun, optimised: DeliveryRun | None) -> list[dict[str, Any]]:
    """Peak ground forces, each torque-driven joint's peak torque (generators and passive
    limits) and each generator's peak share of its maximum, matched against optimised,
    up to release (tidy rows)."""
    def peaks(run: DeliveryRun) -> dict[str, float]:
        r = run.result
        upto = r.time_s <= r.ball_release_time_s + 1e-12 if math.isfinite(r.ball_release_time_s) else slice(None)
        out = {"peak_vertical_grf_N": float(np.max(r.grf_N[upto, 1])),
               "peak_braking_grf_N": float(max(0.0, np.max(-r.grf_N[upto, 0])))}
        for j, m in r.joint_torque_Nm.items():
            out[f"{j}_peak_torque_Nm"] = float(np.max(np.abs(m[upto])))
        for g, share in r.generator_share.items():
            out[f"{g}_peak_share"] = float(np.max(share[upto]))
        return out

    a = peaks(matched)
    b = peaks(optimised) if optimised is not None else {}
    rows = []
    for q, v in a.items():
        w = b.get(q, math.nan)
        rows.append({"quantity": q, "matched": v, "optimised": w, "change": w - v,
                     "change_percent": 100.0 * (w - v) / v if v else math.nan})
    return rows


def outcome_json(o: TechniqueOutcome, matched: DeliveryRun, optimised: DeliveryRun | None,
                 robust_matched: OptimisationScore | None, loads: list[dict]) -> dict[str, Any]:
    m = o.matched
    angle = o.angle_driven.scores[0]
    rec_v = np.asarray(o.trial.ball_release_velocity_m_per_s, dtype=float)
    out: dict[str, Any] = {
        "delivery": o.trial.name, "variant": o.config.variant,
        "torque_joints": [j.name for j in o.torque_model.joints if j.drive == "torque"],
        "determination": {"source": o.shared_source},
        "budget": {"name": o.config.budget.name, "match_evaluations": o.config.budget.match_evaluations,
                   "optimise_evaluations": o.config.budget.optimise_evaluations, "searches": o.config.searches,
                   "optimiser": o.config.chosen_optimiser},
        "elapsed_s": o.elapsed_s,
        "matched": {"score": m.score.score, "F": m.score.F, **{c: getattr(m.score, c) for c in ("F1", "F2", "F3", "F4")},
                    "joint_rms_deg": dict(m.score.joint_rms_deg), "penalties": m.score.penalties,
                    "angle_driven_score": angle.score, "angle_driven": angle.as_dict(),
                    "ball_speed_m_per_s": _speed(matched),
                    "recorded_ball_speed_m_per_s": float(math.hypot(*rec_v)) if np.isfinite(rec_v).all() else None,
                    "fit": m.as_dict()},
        "loads": loads,
        "strength": {"preset": o.config.strength, "demand": o.strength_demand},
    }
    if o.playback_start is not None:
        out["matched"]["start"] = {g: history_dict(h) for g, h in o.playback_start.items()}
    if optimised is not None and o.optimised is not None:
        s: OptimisationScore = o.optimised.score
        base = _speed(matched)
        speed = _speed(optimised)
        out["optimised"] = {"ball_speed_m_per_s": speed, "worst_ball_speed_m_per_s": s.worst_speed_m_per_s,
                            "speeds_by_perturbation_m_per_s": dict(zip(o.optimised.problem.perturbation_names,
                                                                       s.speeds_m_per_s)),
                            "penalties": s.penalties, "fit": o.optimised.as_dict()}
        out["matched"]["worst_ball_speed_m_per_s"] = robust_matched.worst_speed_m_per_s if robust_matched else None
        out["speed_gain_m_per_s"] = speed - base
        out["speed_gain_percent"] = 100.0 * (speed - base) / base
        if robust_matched is not None:
            out["worst_speed_gain_m_per_s"] = s.worst_speed_m_per_s - robust_matched.worst_speed_m_per_s
        out["binding_constraints"] = [c.name for c in s.binding()]
        out["binding_detail"] = [c.as_dict() for c in s.binding()]
        out["parameters_at_bounds"] = o.optimised.at_limits
        out["changes"] = activation_changes(o.matched, o.optimised)
        out["robustness"] = {"shift_ms": o.config.shift_ms, "perturbations": list(o.optimised.problem.perturbation_names)}
    return out


def _csv(rows: list[Mapping[str, Any]], columns: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow(["" if isinstance(r[c], float) and not math.isfinite(r[c]) else
                    (f"{r[c]:.6g}" if isinstance(r[c], float) else r[c]) for c in columns])
    return buf.getvalue()


def histories_csv(runs: list[DeliveryRun], recorded: Mapping[str, np.ndarray], time_s: np.ndarray) -> str:
    """Tidy time histories: delivery, time_s, series, value (angles in deg, forces in N)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["delivery", "time_s", "series", "value"])
    for joint, q in recorded.items():
        for t, v in zip(time_s, q):
            w.writerow(["recorded", f"{t:.6f}", f"{joint}_angle_deg", f"{math.degrees(v):.6g}"])
    for run in runs:
        t = run.result.time_s
        series = {f"{j}_angle_deg": np.degrees(q) for j, q in run.angles_rad.items()}
        series |= {f"{g}_activation": a for g, a in run.levels.items()}
        series |= {"grf_x_N": run.result.grf_N[:, 0], "grf_y_N": run.result.grf_N[:, 1]}
        for name, values in series.items():
            for tk, v in zip(t, values):
                w.writerow([run.label, f"{tk:.6f}", name, "" if not math.isfinite(v) else f"{v:.6g}"])
    return buf.getvalue()


def _img(path: Path) -> str:
    import base64

    data = base64.b64encode(path.read_bytes()).decode("ascii")
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    return f'<img src="data:{mime};base64,{data}" alt="{html.escape(path.stem)}" style="max-width:100%">'


def _table(rows: list[Mapping[str, Any]], columns: list[str]) -> str:
    def cell(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else html.escape(str(v))

    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{cell(r[c])}</td>" for c in columns) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def html_report(data: dict[str, Any], figs: dict[str, Path]) -> str:
    m = data["matched"]
    parts = [f"<h1>How could {html.escape(data['delivery'])} be bowled faster?</h1>",
             f"<p>Torque-driven joints: {html.escape(', '.join(data['torque_joints']))}; variant {data['variant']}; "
             f"shared parameters from {html.escape(data['determination']['source'])}.</p>",
             f"<p>Strength preset {html.escape(str(data['strength']['preset']))}; the match started from the "
             "angle-driven run's net joint moments played back as activations.</p>",
             "<h2>Match</h2>",
             f"<p>Score {m['score']:.2f} % (torque-driven: F1-F4 and each joint's angle RMS) against "
             f"{m['angle_driven_score']:.2f} % angle-driven (F1-F4). Joint angle RMS (deg): "
             + ", ".join(f"{j} {v:.2f}" for j, v in m["joint_rms_deg"].items())
             + f". Ball speed {m['ball_speed_m_per_s']:.2f} m/s (recorded {m['recorded_ball_speed_m_per_s'] or math.nan:.2f}).</p>"]
    if "optimised" in data:
        o = data["optimised"]
        parts += ["<h2>Optimisation</h2>",
                  f"<p>Ball speed {m['ball_speed_m_per_s']:.2f} → {o['ball_speed_m_per_s']:.2f} m/s: "
                  f"{data['speed_gain_m_per_s']:+.2f} m/s ({data['speed_gain_percent']:+.1f} %); worst over the onset "
                  f"perturbations (±{data['robustness']['shift_ms']:g} ms) {o['worst_ball_speed_m_per_s']:.2f} m/s. "
                  f"Binding constraints: {html.escape(', '.join(data['binding_constraints']) or 'none')}.</p>",
                  "<h3>What changed</h3>",
                  _table([r for r in data["changes"] if r["quantity"] in ("first_onset_ms", "peak_level")],
                         ["joint", "generator", "quantity", "matched", "optimised", "change"]),
                  "<h3>Forces and joint loads</h3>",
                  _table(data["loads"], ["quantity", "matched", "optimised", "change", "change_percent"]),
                  "<h3>Constraints that bind</h3>",
                  _table(data["binding_detail"], ["constraint", "value", "limit", "slack", "unit", "penalty"])]
    parts.append("<h2>Figures</h2>")
    parts += [f"<h3>{html.escape(k.replace('_', ' '))}</h3>{_img(p)}" for k, p in figs.items()]
    style = "body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}"
    return f"<!doctype html><html><head><meta charset='utf-8'><title>anglesim technique</title><style>{style}</style></head><body>" + "\n".join(parts) + "</body></html>\n"


def write_technique_report(o: TechniqueOutcome, out: str | Path, animate: bool = True) -> dict[str, Path]:
    """Write every output of a technique run into ``out``; return their paths."""
    out = Path(out)
    matched = _run("matched", o.matched)
    optimised = _run("optimised", o.optimised) if o.optimised is not None else None
    robust = _robust(o.optimised, o.optimised.problem.space.free_start) if o.optimised is not None else None
    loads = load_rows(matched, optimised)
    data = outcome_json(o, matched, optimised, robust, loads)
    runs = [matched] + ([optimised] if optimised else [])
    t = matched.result.time_s
    recorded = recorded_joint_angles(o.trial, list(matched.angles_rad), t)
    paths: dict[str, Path] = {}
    figs: dict[str, Path] = {}
    figs["joint_angles"] = figures.plot_joint_angles(t, {"recorded": recorded, **{r.label: r.angles_rad for r in runs}},
                                                     out / "joint_angles.png", joint_limits_rad(o.torque_model))
    figs["activations"] = figures.plot_activations(t, {r.label: r.levels for r in runs}, out / "activations.png")
    bw = matched.result.athlete_mass_kg * o.torque_model.gravity_m_per_s2
    figs["ground_force"] = figures.plot_ground_force(
        {"recorded": (o.trial.times_s, o.trial.grf_N), **{r.label: (r.result.time_s, r.result.grf_N) for r in runs}},
        bw, out / "ground_force.png")
    if animate:
        points = dict(o.trial.projected_points) if o.trial.projected_points else None
        figs["stick_figures"] = figures.animate_side_by_side([(r.label, stick_figure(r.runner, r.result), r.result) for r in runs], points,
                                                             out / "stick_figures.gif")
    paths.update(figs)
    paths["results"] = atomic_write_text(out / "results.json", json.dumps(data, indent=2, default=float) + "\n")
    paths["loads_csv"] = atomic_write_text(out / "loads.csv", _csv(loads, ["quantity", "matched", "optimised", "change",
                                                                           "change_percent"]))
    paths["histories_csv"] = atomic_write_text(out / "histories.csv", histories_csv(runs, recorded, t))
    if "changes" in data:
        paths["changes_csv"] = atomic_write_text(out / "changes.csv", _csv(
            data["changes"], ["joint", "generator", "quantity", "matched", "optimised", "change"]))
        checks = [c.as_dict() for row in o.optimised.score.checks for c in row]
        names = list(o.optimised.problem.perturbation_names)
        per = [{**c, "perturbation": names[k]} for k, row in enumerate(o.optimised.score.checks)
               for c in (x.as_dict() for x in row)]
        paths["constraints_csv"] = atomic_write_text(out / "constraints.csv", _csv(
            per, ["perturbation", "constraint", "value", "limit", "slack", "unit", "binding", "penalty"])) if checks else None
    paths["report"] = atomic_write_text(out / "report.html", html_report(data, figs))
    return {k: v for k, v in paths.items() if v is not None}
