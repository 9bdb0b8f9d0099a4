"""Which assumption costs more: a rigid trunk or coincident joint centres (issue 19).

A study of several models (``[study] models``, ``--models``) fits every variant on each. Two
simplifications can then be priced on the same trials, each as the change of combined F
(mean over the independent searches, with its spread) that dropping it brings:

- **coincident centres**, on each model: PM (hip and shoulder centres coincident, trunk
  length constant) against TM (none of the three), and against HM (the hips only);
- **a rigid trunk**, in each variant: the study's first model (the paper's one-piece
  head+trunk) against each other model (the two-segment trunk).

A cost is ``F(with the assumption) - F(without it)``: positive where the assumption makes
the match to the recording worse. Its spread is the sum of the two SDs over searches (as
:func:`anglesim.study.report.ranking` counts a difference as real only beyond that). Every
number is read from the outcome; nothing is assumed of its sign.
"""

from __future__ import annotations

import math

import numpy as np

from anglesim.study.run import StudyOutcome

__all__ = ["assumption_comparison", "comparison_markdown"]


def _searches(outcome: StudyOutcome, model: str, variant: str) -> dict | None:
    for o in outcome.variants.values():
        if o.model == model and o.variant == variant:
            values = o.searches_F("combined")
            sd = float(np.std(values, ddof=1)) if len(values) > 1 else None
            return {"F_mean": float(np.mean(values)), "F_sd": sd, "F_searches": [float(v) for v in values]}
    return None


def _cost(a: dict | None, b: dict | None) -> dict | None:
    if a is None or b is None:
        return None
    spread = a["F_sd"] + b["F_sd"] if a["F_sd"] is not None and b["F_sd"] is not None else None
    delta = a["F_mean"] - b["F_mean"]
    return {"cost_F": delta, "spread_F": spread, "beyond_spread": None if spread is None else abs(delta) > spread}


def assumption_comparison(outcome: StudyOutcome) -> dict:
    """Per model and variant the combined F and its spread over searches, each assumption's
    costs, and a sentence saying which costs more, as measured (module docstring).

    Returns
    -------
    dict
        ``scores`` (model -> variant -> ``F_mean``, ``F_sd``, ``F_searches``; % as F),
        ``coincident_centres`` (model -> ``PM-TM``/``PM-HM`` -> cost), ``rigid_trunk``
        (other model -> variant -> cost against the first model), ``coincident_centres_F``
        and ``rigid_trunk_F`` (the mean of each assumption's costs), ``larger`` (which) and
        ``sentence``.
    """
    models = list(outcome.models) or [outcome.model.name]
    variants = list(dict.fromkeys(o.variant for o in outcome.variants.values()))
    scores = {m: {v: _searches(outcome, m, v) for v in variants} for m in models}
    centres = {m: {f"PM-{v}": _cost(scores[m].get("PM"), scores[m].get(v)) for v in ("TM", "HM")} for m in models}
    reference = models[0]
    trunk = {m: {v: _cost(scores[reference][v], scores[m][v]) for v in variants} for m in models[1:]}
    centre_costs = [c["cost_F"] for m in models for c in [centres[m]["PM-TM"]] if c is not None]
    trunk_costs = [c["cost_F"] for m in models[1:] for c in trunk[m].values() if c is not None]
    out = {"scores": scores, "coincident_centres": centres, "rigid_trunk": trunk,
           "coincident_centres_F": float(np.mean(centre_costs)) if centre_costs else None,
           "rigid_trunk_F": float(np.mean(trunk_costs)) if trunk_costs else None}
    out["larger"], out["sentence"] = _verdict(out, models, variants)
    return out


def _show(cost: dict | None) -> str:
    if cost is None:
        return "—"
    spread = cost["spread_F"]
    return f"{cost['cost_F']:+.2f}" + (f" ± {spread:.2f}" if spread is not None else "")


def _verdict(out: dict, models: list[str], variants: list[str]) -> tuple[str | None, str]:
    c, t = out["coincident_centres_F"], out["rigid_trunk_F"]
    parts = []
    if c is not None:
        parts.append("coincident centres (PM against TM) cost combined F "
                     + "; ".join(f"{_show(out['coincident_centres'][m]['PM-TM'])} on {m}" for m in models))
    if t is not None:
        parts.append(f"the rigid trunk ({models[0]} against "
                     + ", ".join(models[1:]) + ") costs "
                     + "; ".join(f"{_show(out['rigid_trunk'][m][v])} in {v}" for m in models[1:] for v in variants))
    if c is None or t is None:
        measured = ("Measured: " + "; ".join(parts) + ". ") if parts else ""
        return None, measured + "Which costs more is not priced: that needs PM and TM on at least two models."
    larger = "rigid trunk" if abs(t) > abs(c) else "coincident centres"
    said = {"rigid trunk": "the rigid trunk costs", "coincident centres": "coincident centres cost"}[larger]
    spreads = [x["spread_F"] for m in models for x in [out["coincident_centres"][m]["PM-TM"]] if x] + \
              [x["spread_F"] for m in models[1:] for x in out["rigid_trunk"][m].values() if x]
    typical = float(np.mean([s for s in spreads if s is not None])) if any(s is not None for s in spreads) \
        else math.nan
    real = math.isfinite(typical) and abs(abs(t) - abs(c)) > typical
    sentence = (f"Measured on these trials (F in %, positive: the assumption makes the match worse; ± the sum of "
                f"the two SDs over searches): {parts[0]}; {parts[1]}. On average the rigid trunk costs {t:+.2f} and "
                f"coincident centres {c:+.2f}: {said} more"
                + (", by more than the typical spread" if real else
                   ", but by less than the typical spread" + (f" ({typical:.2f})" if math.isfinite(typical) else "")
                   + ", so the study does not tell them apart") + ".")
    return larger, sentence


def comparison_markdown(outcome: StudyOutcome) -> str:
    """The comparison as a Markdown table (one row per model and variant) and its sentence."""
    data = assumption_comparison(outcome)
    models = list(data["scores"])
    lines = ["| model | variant | combined F (%), mean ± SD over searches | coincident centres: PM − this "
             "(%) | rigid trunk: first model − this (%) |", "|---|---|---|---|---|"]
    for m in models:
        for v, row in data["scores"][m].items():
            if row is None:
                continue
            f = f"{row['F_mean']:.2f}" + (f" ± {row['F_sd']:.2f}" if row["F_sd"] is not None else "")
            centres = _show(data["coincident_centres"][m].get(f"PM-{v}")) if v != "PM" else "—"
            trunk = _show(data["rigid_trunk"][m][v]) if m in data["rigid_trunk"] else "—"
            lines.append(f"| {m} | {v} | {f} | {centres} | {trunk} |")
    return "\n".join(lines + ["", data["sentence"]]) + "\n"
