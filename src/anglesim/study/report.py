"""The study's report: Table 1 and Table 2 (Markdown and CSV), Figure 4 and the other
figures, a stick-figure animation, ``results.json`` and one self-contained HTML page."""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
from pathlib import Path

import numpy as np

from anglesim import plots
from anglesim.model.names import trial_parameter
from anglesim.model.parameters import paper_parameters, parameter_unit, shared_parameter_names
from anglesim.files import atomic_write_text
from anglesim.study.compare import assumption_comparison, comparison_markdown
from anglesim.study.mechanism import mechanism_csv, mechanism_markdown, mechanism_rows
from anglesim.study.sensitivity import sensitivity_csv, sensitivity_markdown
from anglesim.simulation.run import Simulation
from anglesim.study.run import StudyOutcome

COMPONENTS = ("F1", "F2", "F3", "F4", "F")
UNITS = {"F1": "%", "F2": "%", "F3": "°", "F4": "%", "F": "%"}
STAGES = ("determination", "evaluation", "combined")


def _stage_scores(outcome: StudyOutcome, variant: str, stage: str) -> list:
    o = outcome.variants[variant]
    if stage == "determination":
        return list(o.determination.scores)
    if stage == "evaluation":
        return list(o.evaluation.scores)
    return o.scores


def table1_rows(outcome: StudyOutcome) -> list[dict]:
    """One row per variant and stage: the mean of each component (and its SD over trials)."""
    rows = []
    for variant in outcome.variants:
        for stage in STAGES:
            scores = _stage_scores(outcome, variant, stage)
            row = {"variant": variant, "stage": stage, "n_trials": len(scores)}
            for c in COMPONENTS:
                values = np.array([getattr(s, c) for s in scores], dtype=float)
                row[c] = float(np.mean(values))
                row[f"{c}_sd"] = float(np.std(values, ddof=1)) if values.size > 1 else None
            row["penalties"] = sorted({p for s in scores for p in s.penalties})
            searches = outcome.variants[variant].searches_F(stage)
            row["n_searches"] = len(searches)
            row["F_searches"] = searches
            row["F_search_mean"] = float(np.mean(searches))
            row["F_search_sd"] = float(np.std(searches, ddof=1)) if len(searches) > 1 else None
            rows.append(row)
    return rows


def ranking(outcome: StudyOutcome) -> tuple[str, list[tuple[str, str]]]:
    """The variants ordered by combined F (mean over independent searches), and the pairs
    that differ by less than their spread: the sum of their SDs over searches.

    Returns the ordering sentence and the pairs the study cannot order.
    """
    rows = sorted((r for r in table1_rows(outcome) if r["stage"] == "combined"), key=lambda r: r["F_search_mean"])

    def spread(r: dict) -> float:
        return r["F_search_sd"] or 0.0

    def show(r: dict) -> str:
        sd = r["F_search_sd"]
        return f"{r['variant']} {r['F_search_mean']:.2f}" + (f" ± {sd:.2f}" if sd is not None else "")

    sentence = " < ".join(show(r) for r in rows)
    close = [(a["variant"], b["variant"]) for i, a in enumerate(rows) for b in rows[i + 1:]
             if abs(b["F_search_mean"] - a["F_search_mean"]) < spread(a) + spread(b)]
    n = rows[0]["n_searches"] if rows else 0
    text = f"Ordered by combined F, mean ± SD over {n} independent searches: {sentence}."
    if n < 2:
        text += " One search per variant: the spread over searches is unknown, so no difference is shown to be real."
    elif close:
        text += " " + "; ".join(f"{a} and {b} differ by less than their spread (the sum of their SDs)"
                                for a, b in close) + ": the study does not order them."
    else:
        text += " Every difference is larger than the spread over searches."
    return text, close


def _cell(row: dict, c: str) -> str:
    digits = 1 if c in ("F1",) else 2
    mean = row[c]
    if not math.isfinite(mean):
        return "—"
    sd = row.get(f"{c}_sd")
    return f"{mean:.{digits}f} ± {sd:.{digits}f}" if sd is not None else f"{mean:.{digits}f}"


def table1_markdown(outcome: StudyOutcome) -> str:
    rows = {(r["variant"], r["stage"]): r for r in table1_rows(outcome)}
    variants = list(outcome.variants)
    header = ["score component"] + [f"{stage} {v}" for stage in STAGES for v in variants]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for c in COMPONENTS:
        cells = [f"{c} ({UNITS[c]})"] + [_cell(rows[(v, stage)], c) for stage in STAGES for v in variants]
        lines.append("| " + " | ".join(cells) + " |")
    cells = ["F over searches (%)"] + [_search_cell(rows[(v, stage)]) for stage in STAGES for v in variants]
    lines.append("| " + " | ".join(cells) + " |")
    det, ev = outcome.config.determination, outcome.config.evaluation
    n = outcome.config.searches
    lines += ["", f"Determination: mean ± SD of {len(det)} trials ({', '.join(det)}) at the best of {n} independent "
              f"searches; evaluation: {ev}; combined: mean ± SD of all {len(det) + 1}. F over searches: the final F "
              f"of each of the {n} independent searches (each with its own evaluation), mean ± SD (n). "
              "F1: mean of horizontal and vertical force RMS "
              "differences, % of peak vertical force; F2: mass-centre velocity difference at release, %; "
              "F3: trunk orientation RMS difference, degrees; F4: ball release velocity difference, %.",
              "", ranking(outcome)[0]]
    return "\n".join(lines) + "\n"


def _search_cell(row: dict) -> str:
    sd = row["F_search_sd"]
    return f"{row['F_search_mean']:.2f}" + (f" ± {sd:.2f}" if sd is not None else "") + f" ({row['n_searches']})"


def per_trial_rows(outcome: StudyOutcome) -> list[dict]:
    """Every trial's score at the best search: one row per variant and trial."""
    rows = []
    for v, o in outcome.variants.items():
        for stage, fit in (("determination", o.determination), ("evaluation", o.evaluation)):
            for sc in fit.scores:
                rows.append({"variant": v, "stage": stage, **sc.as_dict()})
    return rows


def scores_csv(outcome: StudyOutcome) -> str:
    """Every trial's score components at the best search (one row per variant and trial)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["variant", "stage", "trial", "F1_percent", "F2_percent", "F3_deg", "F4_percent", "F_percent",
                "score", "penalties"])
    for r in per_trial_rows(outcome):
        w.writerow([r["variant"], r["stage"], r["trial"]] + [f"{r[c]:.6g}" for c in COMPONENTS]
                   + [f"{r['score']:.6g}", ";".join(f"{k}={p:.6g}" for k, p in r["penalties"].items())])
    return buf.getvalue()


def per_trial_markdown(outcome: StudyOutcome) -> str:
    lines = ["| variant | stage | trial | F1 (%) | F2 (%) | F3 (°) | F4 (%) | F (%) | penalties |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in per_trial_rows(outcome):
        values = " | ".join("—" if not math.isfinite(r[c]) else f"{r[c]:.2f}" for c in COMPONENTS)
        pen = ", ".join(f"{k} +{p:.1f}" for k, p in r["penalties"].items()) or "none"
        lines.append(f"| {r['variant']} | {r['stage']} | {r['trial']} | {values} | {pen} |")
    return "\n".join(lines) + "\n"


def table1_csv(outcome: StudyOutcome) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["variant", "stage", "n_trials"] + [f"{c}{'_deg' if c == 'F3' else '_percent'}" for c in COMPONENTS]
               + [f"{c}_sd" for c in COMPONENTS] + ["penalties", "n_searches", "F_search_mean_percent",
                                                    "F_search_sd_percent", "F_searches_percent"])
    for r in table1_rows(outcome):
        w.writerow([r["variant"], r["stage"], r["n_trials"]] + [f"{r[c]:.6g}" for c in COMPONENTS]
                   + ["" if r[f"{c}_sd"] is None else f"{r[f'{c}_sd']:.6g}" for c in COMPONENTS]
                   + [";".join(r["penalties"]), r["n_searches"], f"{r['F_search_mean']:.6g}",
                      "" if r["F_search_sd"] is None else f"{r['F_search_sd']:.6g}",
                      ";".join(f"{f:.6g}" for f in r["F_searches"])])
    return buf.getvalue()


def table2_rows(outcome: StudyOutcome) -> list[dict]:
    """One row per shared parameter: its unit, and per variant the fitted value (best
    search), ``<variant>_at_limit`` ("lower", "upper" or None: within 2 % of a bound), the
    bounds searched, the paper's Table 2 value and the SD of the value over the searches."""
    rows = []
    for name in shared_parameter_names(outcome.model):
        row = {"parameter": name, "unit": parameter_unit(name)}
        for v, o in outcome.variants.items():
            det = o.determination
            row[v] = det.shared[name]
            row[f"{v}_at_limit"] = det.at_limits.get(name, {}).get("limit")
            lower, upper = det.bounds.get(name, (math.nan, math.nan))
            row[f"{v}_lower"], row[f"{v}_upper"] = lower, upper
            row[f"{v}_paper"] = _paper_value(o.variant, name)
            values = [s[name] for s in det.searches_shared]
            row[f"{v}_searches"] = values
            row[f"{v}_sd"] = float(np.std(values, ddof=1)) if len(values) > 1 else None
        rows.append(row)
    return rows


def _paper_value(variant: str, name: str) -> float:
    try:
        return float(paper_parameters(variant).get(name, math.nan))
    except (KeyError, ValueError):
        return math.nan


AT_LIMIT_MARK = "†"
AT_LIMIT_NOTE = (f"{AT_LIMIT_MARK} within 2 % of its range of a bound of the search (the bound, not the data, "
                 "may have decided it; see fit.json `at_limits`).")


def _fmt(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def _flag(text: str, limit: str | None) -> str:
    return f"{text} {AT_LIMIT_MARK}{limit}" if limit else text


def at_limit_rows(outcome: StudyOutcome) -> list[dict]:
    """Every fitted value within 2 % of a bound: variant, stage, parameter, value, limit, bound."""
    rows = []
    for v, o in outcome.variants.items():
        for fit in (o.determination, o.evaluation):
            for name, flag in fit.at_limits.items():
                rows.append({"variant": v, "stage": fit.stage, "parameter": name, **flag})
    return rows


def table2_markdown(outcome: StudyOutcome) -> str:
    variants = list(outcome.variants)
    header = ["parameter", "unit"] + [f"{v} {k}" for v in variants for k in ("fitted ± SD", "paper", "bounds")]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in table2_rows(outcome):
        cells = [r["parameter"], r["unit"]]
        for v in variants:
            sd = r[f"{v}_sd"]
            cells += [_flag(_fmt(r[v]), r[f"{v}_at_limit"]) + (f" ± {_fmt(sd)}" if sd is not None else ""),
                      _fmt(r[f"{v}_paper"]), f"{_fmt(r[f'{v}_lower'])} to {_fmt(r[f'{v}_upper'])}"]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(f"Fitted: the best of {outcome.config.searches} independent searches, ± the SD of the "
                 "searches' values; paper: Table 2 of the reference study; bounds: the range searched.")
    lines.append("")
    lines.append("Per-trial values (initial mass-centre velocity, m/s; initial trunk angular velocity, rad/s; "
                 "ball release time, s):")
    lines.append("")
    lines.append("| variant | trial | vx | vy | trunk ω | release |")
    lines.append("|---|---|---|---|---|---|")
    for v, o in outcome.variants.items():
        for fit in (o.determination, o.evaluation):
            for t, p in fit.per_trial.items():
                cells = [_flag(f"{p[k]:{f}}", fit.at_limits.get(trial_parameter(t, k), {}).get("limit"))
                         for k, f in (("initial_com_velocity_x", ".3f"), ("initial_com_velocity_y", ".3f"),
                                      ("initial_trunk_angular_velocity", ".3f"), ("ball_release_time", ".4f"))]
                lines.append(f"| {v} | {t} | " + " | ".join(cells) + " |")
    lines += ["", AT_LIMIT_NOTE]
    return "\n".join(lines) + "\n"


def table2_csv(outcome: StudyOutcome) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    variants = list(outcome.variants)
    w.writerow(["parameter", "unit"] + variants + [f"{v}_at_limit" for v in variants]
               + [f"{v}_{k}" for v in variants for k in ("sd", "paper", "lower", "upper")])
    for r in table2_rows(outcome):
        w.writerow([r["parameter"], r["unit"]] + [f"{r[v]:.9g}" for v in variants]
                   + [r[f"{v}_at_limit"] or "" for v in variants]
                   + ["" if r[f"{v}_{k}"] is None else f"{r[f'{v}_{k}']:.9g}" for v in variants
                      for k in ("sd", "paper", "lower", "upper")])
    return buf.getvalue()


def write_figures(outcome: StudyOutcome, out: Path) -> dict[str, Path]:
    figures = {"figure4": out / "figure4_ground_reaction_force.png", "convergence": out / "convergence.png",
               "release_velocity": out / "release_velocity.png"}
    plots.figure4(outcome, figures["figure4"])
    for v, o in outcome.variants.items():
        name = plots.representative_trial(outcome, v)
        figures[f"kinematics_{v}"] = out / f"kinematics_{_file_label(v)}.png"
        plots.kinematics({v: o.simulations[name]}, outcome.trials_of(v)[name], figures[f"kinematics_{v}"])
    plots.convergence(outcome, figures["convergence"])
    for name in outcome.trials:
        figures[f"forces_{name}"] = out / f"forces_{name}.png"
        plots.trial_forces(outcome, name, figures[f"forces_{name}"])
    plots.release_velocities(outcome, figures["release_velocity"])
    v = next((label for label in outcome.variants if label.split(" ")[0] == "TM"), next(iter(outcome.variants)))
    o = outcome.variants[v]
    name = plots.representative_trial(outcome, v)
    fit = o.determination if name in o.determination.per_trial else o.evaluation
    figures["animation"] = out / f"stick_figure_{_file_label(v)}_{name}.gif"
    plots.stick_figure(Simulation(o.simulations[name], o.simulators[name], fit.shared, fit.per_trial[name], name),
                       figures["animation"], trial=outcome.trials_of(v)[name])
    return figures


def _file_label(label: str) -> str:
    """A variant label as part of a file name (``PM fast_bowler`` -> ``PM_fast_bowler``)."""
    return label.replace(" ", "_")


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    return f'<img src="data:{mime};base64,{data}" alt="{html.escape(path.stem)}">'


def _md_table_html(md: str) -> str:
    """Markdown tables and paragraphs (as this module writes them) to HTML."""
    out: list[str] = []
    rows: list[str] = []

    def flush() -> None:
        if rows:
            out.append("<table>")
            for i, ln in enumerate(rows):
                if set(ln.replace("|", "").strip()) <= {"-"}:
                    continue
                tag = "th" if i == 0 else "td"
                cells = [c.strip() for c in ln.strip().strip("|").split("|")]
                out.append("<tr>" + "".join(f"<{tag}>{html.escape(c)}</{tag}>" for c in cells) + "</tr>")
            out.append("</table>")
            rows.clear()

    for ln in md.splitlines():
        if ln.startswith("|"):
            rows.append(ln)
        else:
            flush()
            if ln.strip():
                out.append(f"<p>{html.escape(ln)}</p>")
    flush()
    return "\n".join(out)


def at_limits_html(outcome: StudyOutcome) -> str:
    """The report's section listing every fitted value within 2 % of a bound."""
    flagged = at_limit_rows(outcome)
    items = ("<ul>" + "".join(
        f"<li>{html.escape(f['variant'])} {html.escape(f['stage'])}: {html.escape(f['parameter'])} = "
        f"{f['value']:.4g} at its {html.escape(f['limit'])} bound {f['bound']:.4g}</li>" for f in flagged)
        + "</ul>") if flagged else "<p>None.</p>"
    return f"<h2 id='at-limits'>Fitted values at a limit</h2><p class='note'>{html.escape(AT_LIMIT_NOTE)}</p>{items}"


def html_report(outcome: StudyOutcome, figures: dict[str, Path], t1: str, t2: str,
                sensitivity: str | None = None, mechanism: str | None = None) -> str:
    cfg = outcome.config
    rows = [r for r in table1_rows(outcome) if r["stage"] == "combined"]
    by_f1 = " < ".join(r["variant"] for r in sorted(rows, key=lambda r: r["F1"]))
    ranked, _ = ranking(outcome)
    penalties = sorted({p for r in table1_rows(outcome) for p in r["penalties"]})
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>anglesim study: {html.escape(cfg.name)}</title>",
        "<style>body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #ccc;padding:4px 8px;"
        "text-align:right}th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}"
        "img{max-width:100%;margin:0.5em 0}.note{color:#555}</style></head><body>",
        f"<h1>Coincident joint centres: {html.escape(cfg.name)}</h1>",
        f"<p class='note'>Model {html.escape(', '.join(outcome.models) or outcome.model.name)} "
        f"({outcome.model.athlete_mass_kg:.1f} kg); "
        f"determination on {html.escape(', '.join(cfg.determination))}, evaluation on {html.escape(cfg.evaluation)}; "
        f"{html.escape(cfg.chosen_optimiser)}, budget {html.escape(cfg.budget.name)}, {cfg.searches} independent "
        f"searches per variant, seeds from {cfg.seed}; "
        f"{outcome.elapsed_s / 60:.1f} min.</p>",
        "<h2>What it says</h2>",
        f"<p>{html.escape(ranked)} Lower is closer to the recording. By F1 (ground reaction force, best "
        f"searches): <b>{by_f1}</b>. Penalties fired: {html.escape(', '.join(penalties) or 'none')}.</p>",
        *(["<h2 id='assumptions'>Which assumption costs more: a rigid trunk or coincident centres</h2>",
           _md_table_html(comparison_markdown(outcome))] if outcome.models else []),
        "<h2>Table 1: score components</h2>", _md_table_html(t1),
        "<h2>Every trial's score (best search)</h2>", _md_table_html(per_trial_markdown(outcome)),
        "<h2>Convergence of every search</h2>",
        "<p class='note'>The best score each independent search had found against the simulations it had run "
        "(determination: three per evaluation; evaluation: one).</p>", _img(figures["convergence"]),
        "<h2>Figure 4: ground reaction force, simulated and recorded</h2>", _img(figures["figure4"]),
        "<h2>Every trial's ground reaction force</h2>",
        "<p class='note'>Grey lines: contact, the lab's release (the recorded event) and, where known, the true "
        "release; in each variant's colour: its simulated (fitted) release, dotted, and foot-off, dash-dotted.</p>",
        *[_img(p) for k, p in figures.items() if k.startswith("forces_")],
        "<h2>Ball release velocity, simulated and recorded</h2>", _img(figures["release_velocity"]),
        "<h2>Trunk orientation and mass-centre velocity</h2>",
        *[_img(p) for k, p in figures.items() if k.startswith("kinematics_")],
        "<h2>Stick figure: simulation over recording</h2>", _img(figures["animation"]),
        "<h2>Table 2: fitted viscoelastic parameters, with the paper's and the bounds</h2>", _md_table_html(t2),
        at_limits_html(outcome),
        *(["<h2 id='sensitivity'>Sensitivity of the evaluation</h2>", _md_table_html(sensitivity)]
          if sensitivity else []),
        *(["<h2 id='mechanism'>The mechanism, from the truth (no dynamics)</h2>", _md_table_html(mechanism)]
          if mechanism else []),
        "</body></html>",
    ]
    return "\n".join(parts)


def study_mechanism_rows(outcome: StudyOutcome) -> list[dict]:
    """The mechanism table's rows for every variant label, each on its own model and the
    trials as prepared for it (:func:`anglesim.study.mechanism.mechanism_rows`)."""
    rows = []
    for label, o in outcome.variants.items():
        for row in mechanism_rows(outcome.model_of(label), [o.variant], list(outcome.trials_of(label).values())):
            rows.append({**row, "variant": label})
    return rows


def outcome_json(outcome: StudyOutcome) -> dict:
    """Everything of a study as JSON-ready data (without the time histories).

    Per variant and stage, ``searches`` holds the final F of every independent search (the
    combined stage's are in ``table1``, with every stage's mean and SD)."""
    variants = {}
    for v, o in outcome.variants.items():
        det, ev = o.determination.as_dict(), o.evaluation.as_dict()
        ev["searches"] = o.searches_F("evaluation")  # every search's evaluation, not only the best's
        ev["search_evaluations"] = [e.as_dict() for e in o.evaluations]
        variants[v] = {"determination": det, "evaluation": ev}
    return {
        "study": outcome.config.name,
        "budget": outcome.config.budget.name,
        "optimiser": outcome.config.chosen_optimiser,
        "seed": outcome.config.seed,
        "searches": outcome.config.searches,
        "model": outcome.model.name,
        "models": list(outcome.models) or [outcome.model.name],
        "labels": {v: {"model": o.model or outcome.model.name, "variant": o.variant}
                   for v, o in outcome.variants.items()},
        "athlete_mass_kg": outcome.model.athlete_mass_kg,
        **({"comparison": assumption_comparison(outcome)} if outcome.models else {}),
        "trials": {"determination": list(outcome.trials)[:-1], "evaluation": list(outcome.trials)[-1]},
        "table1": table1_rows(outcome),
        "table2": table2_rows(outcome),
        "variants": variants,
        "elapsed_s": outcome.elapsed_s,
        **({"sensitivity": outcome.sensitivity} if outcome.sensitivity is not None else {}),
    }


def write_json(outcome: StudyOutcome, path: Path) -> Path:
    """``results.json``: :func:`outcome_json`, written whole or not at all."""
    atomic_write_text(path, json.dumps(outcome_json(outcome), indent=2, default=float) + "\n")
    return path


def write_report(outcome: StudyOutcome, out: str | Path) -> dict[str, Path]:
    """Write every output of a study into ``out``; return their paths."""
    out = Path(out)
    t1, t2 = table1_markdown(outcome), table2_markdown(outcome)
    paths = {
        "table1_md": out / "table1.md", "table1_csv": out / "table1.csv",
        "table2_md": out / "table2.md", "table2_csv": out / "table2.csv",
    }
    atomic_write_text(paths["table1_md"], t1)
    atomic_write_text(paths["table1_csv"], table1_csv(outcome))
    atomic_write_text(paths["table2_md"], t2)
    atomic_write_text(paths["table2_csv"], table2_csv(outcome))
    paths["scores_csv"] = out / "scores.csv"
    atomic_write_text(paths["scores_csv"], scores_csv(outcome))
    figures = write_figures(outcome, out)
    paths.update(figures)
    paths["results"] = write_json(outcome, out / "results.json")
    sensitivity = None
    if outcome.sensitivity is not None:
        sensitivity = sensitivity_markdown(outcome.sensitivity,
                                           {v: o.evaluation.scores[0] for v, o in outcome.variants.items()})
        paths["sensitivity_md"], paths["sensitivity_csv"] = out / "sensitivity.md", out / "sensitivity.csv"
        atomic_write_text(paths["sensitivity_md"], sensitivity)
        atomic_write_text(paths["sensitivity_csv"], sensitivity_csv(outcome.sensitivity))
    mechanism = None
    rows = study_mechanism_rows(outcome)
    if rows:  # trials with a 3D truth file (the reference bowler's)
        mechanism = mechanism_markdown(rows)
        paths["mechanism_md"], paths["mechanism_csv"] = out / "mechanism.md", out / "mechanism.csv"
        atomic_write_text(paths["mechanism_md"], mechanism)
        atomic_write_text(paths["mechanism_csv"], mechanism_csv(rows))
    if outcome.models:
        paths["comparison_md"] = out / "comparison.md"
        atomic_write_text(paths["comparison_md"], comparison_markdown(outcome))
    paths["report"] = out / "report.html"
    atomic_write_text(paths["report"], html_report(outcome, figures, t1, t2, sensitivity, mechanism))
    return paths
