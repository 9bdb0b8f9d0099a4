"""How much the study's answer moves with the choices behind it: ``anglesim study --sensitivity``.

The evaluation (SPEC §5: the shared parameters fixed at the determination's, the
evaluation trial's own four values searched within their tight bounds) is run again with
one thing changed at a time, and the change of F1–F4 and F from the study's own
evaluation is tabulated, per variant:

- the recorded ball release time moved by -5 and +5 ms (the centre of the release-time
  search and the end of the F1/F3 window);
- the ball seat moved 2 cm towards the wrist and 2 cm towards the fingers, along the hand;
- the other reading of the ball's law (Eq. 6, docs/model.md);
- every wobbling-mass fraction lowered and raised by 0.1;
- the scoring window of F1 and F3 to the end of the simulated phase (release + 10
  frames) instead of to release;
- the quintic splines' error estimates halved and doubled (the recording prepared again);
- the plane of the movement turned by -5 and +5 degrees about the vertical (the
  recording prepared again);
- the model started with its mass centre at the recorded height (the paper's input
  taken literally) instead of its front foot on the recorded landmarks (which, with the
  model's Yeadon limb lengths against the recording's projected ones, is 1-2 cm higher:
  ``anglesim.simulation.simulate.Simulator``'s ``placement``);
- the front foot started 2 mm lower and 2 mm higher: its landmarks' recorded heights
  moved, as a marker's placement on the shoe or the ground's level could move them (the
  start's compression of the foot springs moves by as much; an earlier round saw the
  answer move with 1-3 mm of it).

Each run is a search of the same optimiser, budget and seed as the study's evaluation,
so a change smaller than the search's own spread (the spread over independent searches
that the study reports) is not a sensitivity but noise. A change that cannot be made (a
synthetic trial has no recording to prepare again) is a row that says so.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from anglesim.model.description import LAW_READINGS, ModelDescription
from anglesim.model.trial import RecordedTrial
from anglesim.recording.landmarks import with_point
from anglesim.search.fit import evaluate
from anglesim.search.settings import ProblemSettings, SearchSettings

COMPONENTS = ("F1", "F2", "F3", "F4", "F")
_AS_STUDIED = ProblemSettings()  # the study's own evaluation problem

RELEASE_SHIFT_S = 0.005
SEAT_SHIFT_M = 0.02
WOBBLING_FRACTION_SHIFT = 0.1
SPLINE_ERROR_FACTORS = (0.5, 2.0)
PLANE_TURN_DEG = 5.0
START_HEIGHT_SHIFT_M = 0.002


@dataclass(frozen=True)
class Change:
    """One change of the evaluation: what it is, and how it makes the model, trial and problem.

    ``make(model, trial)`` returns ``(model, trial, problem)`` (the ProblemSettings of
    the changed evaluation), or raises
    ``NotApplicable`` saying why the change cannot be made.
    """

    key: str
    description: str
    make: Callable[[ModelDescription, RecordedTrial], tuple[ModelDescription, RecordedTrial, str]]


class NotApplicable(ValueError):
    """A change that cannot be made to this trial or model; the message says why."""


def _release(shift: float):
    def make(model, trial):
        t = trial.ball_release_time_s + shift
        events = dict(trial.events, ball_release=t)
        return model, replace(trial, ball_release_time_s=t, events=events), _AS_STUDIED
    return make


def _seat(shift: float):
    def make(model, trial):
        imp = model.implement
        if imp is None:
            raise NotApplicable("the model has no implement")
        along, across = model.segments[imp.segment].points[imp.point]
        return with_point(model, imp.segment, imp.point, (along + shift, across)), trial, _AS_STUDIED
    return make


def _other_ball_law(model, trial):
    imp = model.implement
    if imp is None:
        raise NotApplicable("the model has no implement")
    other = next(r for r in LAW_READINGS if r != imp.law)
    return replace(model, implement=replace(imp, law=other)), trial, _AS_STUDIED


def _wobbling(shift: float):
    def make(model, trial):
        masses = []
        for w in model.wobbling_masses:
            f = w.fraction + shift
            if not 0.0 < f < 1.0:
                raise NotApplicable(f"{w.name}: fraction {w.fraction} {shift:+g} leaves (0, 1)")
            masses.append(replace(w, fraction=f))
        return replace(model, wobbling_masses=tuple(masses)), trial, _AS_STUDIED
    return make


def _window(model, trial):
    return model, trial, ProblemSettings(scoring_window="phase")


def _mass_centre_start(model, trial):
    if not trial.initial.contact_point_heights_m:
        raise NotApplicable("the trial carries no contact-point heights: it starts by its mass centre already")
    return model, trial, ProblemSettings(placement="mass_centre")


def _start_height(shift: float):
    def make(model, trial):
        layout = (trial.metadata or {}).get("landmark_layout", {}).get("segments", {})
        names = {name for c in model.contact_points for name in layout.get(c.segment, ())}
        if not names or not trial.initial.contact_point_heights_m:
            raise NotApplicable("the trial has no front-foot landmarks: it starts by its mass centre")
        points = {k: (np.asarray(v, dtype=float) + (0.0, shift) if k in names else v)
                  for k, v in trial.projected_points.items()}
        return model, replace(trial, projected_points=points), _AS_STUDIED
    return make


def _prepared_again(trial: RecordedTrial, model: ModelDescription, options, **changes) -> RecordedTrial:
    """The trial's recording prepared again (with the study's recording ``options``) with
    one of prepare_trial's settings changed."""
    from anglesim.recording.trial import prepare_trial

    if not trial.source or trial.is_synthetic:
        raise NotApplicable("a synthetic trial has no recording to prepare again")
    plane = changes.pop("plane_turn_deg", None)
    if plane is not None:
        forward, up = (np.asarray(trial.metadata["plane"][k], dtype=float) for k in ("forward", "up"))
        a = math.radians(plane)
        turned = math.cos(a) * forward + math.sin(a) * np.cross(up, forward)
        options = replace(options, plane_direction=tuple(float(v) for v in turned))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the study's own preparation has said them already
        return prepare_trial(trial.source, model=model, options=options, **changes)


def changes(options=None) -> tuple[Change, ...]:
    """The changes of the module docstring, in the report's order; ``options``: the
    RecordingOptions the evaluation trial was prepared with (default: none given)."""
    if options is None:
        from anglesim.recording.read import RecordingOptions

        options = RecordingOptions()

    def spline(factor):
        def make(model, trial):
            return model, _prepared_again(trial, model, options, spline_error_scale=factor), _AS_STUDIED
        return make

    def plane(turn):
        def make(model, trial):
            return model, _prepared_again(trial, model, options, plane_turn_deg=turn), _AS_STUDIED
        return make

    ms = RELEASE_SHIFT_S * 1e3
    cm = SEAT_SHIFT_M * 1e2
    out = [Change("release_time_minus", f"release time -{ms:g} ms", _release(-RELEASE_SHIFT_S)),
           Change("release_time_plus", f"release time +{ms:g} ms", _release(RELEASE_SHIFT_S)),
           Change("ball_seat_minus", f"ball seat -{cm:g} cm (towards the wrist)", _seat(-SEAT_SHIFT_M)),
           Change("ball_seat_plus", f"ball seat +{cm:g} cm (towards the fingers)", _seat(SEAT_SHIFT_M)),
           Change("ball_law", "ball law: the other reading", _other_ball_law),
           Change("wobbling_fraction_minus", f"wobbling fraction -{WOBBLING_FRACTION_SHIFT:g}",
                  _wobbling(-WOBBLING_FRACTION_SHIFT)),
           Change("wobbling_fraction_plus", f"wobbling fraction +{WOBBLING_FRACTION_SHIFT:g}",
                  _wobbling(WOBBLING_FRACTION_SHIFT)),
           Change("scoring_window", "scoring window: to release + 10 frames", _window)]
    out += [Change(f"spline_error_x{f:g}", f"spline error estimate x{f:g}", spline(f)) for f in SPLINE_ERROR_FACTORS]
    out += [Change(f"plane_{'minus' if s < 0 else 'plus'}", f"plane direction {s:+g}°", plane(s))
            for s in (-PLANE_TURN_DEG, PLANE_TURN_DEG)]
    out.append(Change("mass_centre_start", "start: mass centre at its recorded height (not the foot on its landmarks)",
                      _mass_centre_start))
    out += [Change(f"start_height_{'minus' if s < 0 else 'plus'}",
                   f"front foot start {s * 1e3:+g} mm (its landmarks' heights at contact)", _start_height(s))
            for s in (-START_HEIGHT_SHIFT_M, START_HEIGHT_SHIFT_M)]
    return tuple(out)


def run_sensitivity(outcome, say: Callable[[str], None] = lambda s: None) -> list[dict]:
    """Every change of :func:`changes` for every variant of a finished study.

    Parameters
    ----------
    outcome : anglesim.study.run.StudyOutcome

    Returns
    -------
    list of dict
        One row per variant and change: ``variant``, ``change`` (key), ``description``,
        ``F1``…``F`` of the changed evaluation, ``dF1``…``dF`` (changed less the study's),
        ``at_limits`` (the changed fit's values at a limit) and ``note`` (why a change
        could not be made, else empty).
    """
    config = outcome.config
    b = config.budget
    ev_name = list(outcome.trials)[-1]
    rows = []
    for variant, o in outcome.variants.items():
        base = o.evaluation.scores[0]
        model = outcome.model  # the study's, with its trials' seat and landmarks
        for change in changes(config.options_for(config.evaluation)):
            row = {"variant": variant, "change": change.key, "description": change.description, "note": ""}
            try:
                m, trial, problem = change.make(model, outcome.trials[ev_name])
            except NotApplicable as exc:
                row.update({c: math.nan for c in COMPONENTS}, **{f"d{c}": math.nan for c in COMPONENTS},
                           note=str(exc), at_limits=[])
                rows.append(row)
                continue
            fit = evaluate(m, variant, trial, o.determination.shared,
                           search=SearchSettings(config.chosen_optimiser, b.evaluation_evaluations, config.seed, b.annealing),
                           problem=problem)
            s = fit.scores[0]
            for c in COMPONENTS:
                row[c] = float(getattr(s, c))
                row[f"d{c}"] = float(getattr(s, c) - getattr(base, c))
            row["at_limits"] = sorted(fit.at_limits)
            rows.append(row)
            say(f"{variant} sensitivity, {change.description}: F {row['F']:.2f} ({row['dF']:+.2f})")
    return rows


def _num(x: float, digits: int = 2, sign: bool = False) -> str:
    if not math.isfinite(x):
        return "—"
    return f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"


def sensitivity_markdown(rows: list[dict], baseline: dict[str, object]) -> str:
    """The sensitivity table (one row per variant and change) and its note."""
    head = ["variant", "change", "ΔF1 (%)", "ΔF2 (%)", "ΔF3 (°)", "ΔF4 (%)", "ΔF (%)", "F (%)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["variant"], r["description"] + (f" ({r['note']})" if r["note"] else "")]
        cells += [_num(r[f"d{c}"], sign=True) for c in COMPONENTS] + [_num(r["F"])]
        lines.append("| " + " | ".join(cells) + " |")
    base = "; ".join(f"{v} F = {s.F:.2f} (F1 {s.F1:.1f}, F2 {s.F2:.2f}, F3 {s.F3:.2f}, F4 {s.F4:.2f})"
                     for v, s in baseline.items())
    lines += ["", f"The evaluation run again with one change at a time (same optimiser, budget and seed); Δ is the "
              f"change from the study's evaluation ({base}). A change within the spread of independent searches is "
              "search noise, not sensitivity."]
    return "\n".join(lines) + "\n"


def sensitivity_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = [f"{c}{'_deg' if c == 'F3' else '_percent'}" for c in COMPONENTS]
    w.writerow(["variant", "change", "description"] + names + [f"d{n}" for n in names] + ["at_limits", "note"])
    for r in rows:
        w.writerow([r["variant"], r["change"], r["description"]]
                   + ["" if not math.isfinite(r[c]) else f"{r[c]:.6g}" for c in COMPONENTS]
                   + ["" if not math.isfinite(r[f"d{c}"]) else f"{r[f'd{c}']:.6g}" for c in COMPONENTS]
                   + [";".join(r["at_limits"]), r["note"]])
    return buf.getvalue()
