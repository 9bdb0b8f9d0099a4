"""The dose-response study: the three variants on each member of the known-answer family.

The family (``anglesim reference build --separation-scale K``) is the bundled bowler's
deliveries with the rotations that separate the projected hip and shoulder centres
scaled by K. Expected by the paper's mechanism, to be found or refuted: at K = 0 the
variants agree within the spread of independent searches, and PM's excess over TM
grows with K.

Each member is built once into ``out/family/K<k>`` and reused while its manifest says
the same K and its files are there; each member's study (the config's protocol, with
``reference:N`` standing for the member's N-th recording) is written whole into
``out/K<k>`` (its own report, mechanism table included); the table and figure of every
member together go to ``out/dose_response.{md,csv,png}``.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

from anglesim.files import atomic_write_text, prepare_output
from anglesim.model.names import TrialSpec
from anglesim.study.config import StudyConfig
from anglesim.study.report import COMPONENTS, table1_rows, write_report
from anglesim.study.run import StudyOutcome, run_study

DEFAULT_SCALES = (0.0, 0.5, 1.0, 1.5)


def parse_scales(text: str) -> tuple[float, ...]:
    """``"0,0.5,1,1.5"`` as separation scales (each finite and at least 0, no repeats).

    Raises
    ------
    ValueError
        Naming the entry that is not a scale.
    """
    scales = []
    for part in (p.strip() for p in str(text).split(",")):
        try:
            k = float(part)
        except ValueError:
            raise ValueError(f"--scales: {part!r} is not a number (write e.g. 0,0.5,1,1.5)") from None
        if not k >= 0.0 or k == float("inf"):
            raise ValueError(f"--scales: {part!r} must be a finite number of at least 0")
        if k in scales:
            raise ValueError(f"--scales: {part!r} is given twice")
        scales.append(k)
    return tuple(scales)


def member_dir(out: str | Path, scale: float) -> Path:
    """Where the family member of separation scale ``scale`` is built: ``out/family/K<k>``."""
    return Path(out) / "family" / f"K{scale:g}"


def member_is_built(folder: Path, scale: float) -> bool:
    """Whether ``folder`` holds a whole family member of separation scale ``scale``."""
    manifest = folder / "manifest.json"
    if not manifest.is_file():
        return False
    try:
        man = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return False
    return (float(man.get("separation_scale", float("nan"))) == scale and bool(man.get("trials"))
            and all((folder / t["c3d"]).is_file() and (folder / t["truth"]).is_file() for t in man["trials"]))


def member_config(config: StudyConfig, folder: Path, scale: float) -> StudyConfig:
    """``config`` on a family member: each ``reference:N`` becomes the member's N-th recording.

    Raises
    ------
    ValueError
        If a trial of the config is not a ``reference:N``, or N is beyond the member's recordings.
    """
    recordings = sorted(folder.glob("*.c3d"))

    def resolve(spec: str) -> str:
        try:
            parsed = TrialSpec.parse(spec)
        except ValueError:
            parsed = None
        if parsed is None or not parsed.is_reference:
            raise ValueError(f"--dose-response runs the study on the reference bowler's family: trial {spec!r} "
                             "is not a reference:N")
        if parsed.number > len(recordings):
            raise ValueError(f"trial {spec!r}: the family member in {folder} has {len(recordings)} recording(s)")
        return str(recordings[parsed.number - 1])

    return replace(config, name=f"{config.name}, separation scale K = {scale:g}",
                   determination=tuple(resolve(s) for s in config.determination), evaluation=resolve(config.evaluation))


def run_dose_response(config: StudyConfig, out: str | Path, scales: Sequence[float],
                      build: Callable[[Path, float], object], *, resume: bool = False, progress: bool = False,
                      say: Callable[[str], None] = lambda s: None, workers: int | None = None,
                      scheduler: str | None = None) -> dict[float, StudyOutcome]:
    """Build (or reuse) each family member and run the study of ``config`` on it.

    ``build(folder, K)`` writes a member (``anglesim.reference.build_family_member``: the
    command line passes it, the analysis side does not import the reference bowler).
    Each member's study and report go to ``out/K<k>``.
    """
    out = prepare_output(out, "--out")
    outcomes: dict[float, StudyOutcome] = {}
    for k in scales:
        folder = member_dir(out, k)
        if member_is_built(folder, k):
            say(f"K = {k:g}: reusing the family member in {folder}")
        else:
            say(f"K = {k:g}: building the family member in {folder}")
            build(folder, k)
        study_out = out / f"K{k:g}"
        outcomes[k] = run_study(member_config(config, folder, k), study_out, resume=resume, progress=progress,
                                say=lambda s, k=k: say(f"K = {k:g}: {s}"), workers=workers, scheduler=scheduler)
        write_report(outcomes[k], study_out)
    return outcomes


def dose_rows(outcomes: dict[float, StudyOutcome]) -> list[dict]:
    """One row per scale and variant: combined F and F1-F4 (means over all trials, and
    their SDs over trials), the determination's objective and its range over the
    independent searches (each search's best)."""
    rows = []
    for k, outcome in outcomes.items():
        for r in table1_rows(outcome):
            if r["stage"] != "combined":
                continue
            det = outcome.variants[r["variant"]].determination
            best = [s.fun for s in det.searches]
            row = {"K": k, "variant": r["variant"], "n_trials": r["n_trials"]}
            row.update({c: r[c] for c in COMPONENTS})
            row["F_sd_trials"] = r["F_sd"]
            row.update(determination_F=det.objective, searches=len(best), searches_F_min=min(best),
                       searches_F_max=max(best))
            rows.append(row)
    return rows


DOSE_NOTE = ("K: the family's separation scale (0: projected hip and shoulder centres within 1 cm; 1: the bundled "
             "bowler). F, F1-F4: combined means over the determination and evaluation trials (%, F3 in degrees); "
             "determination F: the best search's objective; searches: its range over the independent searches "
             "(each search's best).")


def dose_markdown(rows: Sequence[dict], budget: str) -> str:
    """The dose-response table as Markdown."""
    head = ["K", "variant", "F", "F1 (%)", "F2 (%)", "F3 (°)", "F4 (%)", "determination F", "searches' range"]
    lines = [f"Budget {budget}. {DOSE_NOTE}", "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        sd = "" if r["F_sd_trials"] is None else f" ± {r['F_sd_trials']:.2f}"
        cells = [f"{r['K']:g}", r["variant"], f"{r['F']:.2f}{sd}", *(f"{r[c]:.2f}" for c in ("F1", "F2", "F3", "F4")),
                 f"{r['determination_F']:.2f}",
                 f"{r['searches_F_min']:.2f}-{r['searches_F_max']:.2f} ({r['searches']})"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def dose_csv(rows: Sequence[dict]) -> str:
    """The dose-response table as CSV (full precision; F3 in degrees, the others %)."""
    head = ["K", "variant", "n_trials", "F_percent", "F1_percent", "F2_percent", "F3_deg", "F4_percent",
            "F_sd_trials", "determination_F", "searches", "searches_F_min", "searches_F_max"]
    keys = ["K", "variant", "n_trials", "F", "F1", "F2", "F3", "F4", "F_sd_trials", "determination_F", "searches",
            "searches_F_min", "searches_F_max"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    for r in rows:
        w.writerow(["" if r[k] is None else r[k] for k in keys])
    return buf.getvalue()


def write_dose_response(outcomes: dict[float, StudyOutcome], out: str | Path) -> dict[str, Path]:
    """``dose_response.md``, ``.csv`` and ``.png`` in ``out``; returns their paths."""
    from anglesim.plots import dose_response

    out = Path(out)
    rows = dose_rows(outcomes)
    budget = next(iter(outcomes.values())).config.budget.name if outcomes else "-"
    paths = {"dose_md": out / "dose_response.md", "dose_csv": out / "dose_response.csv",
             "dose_png": out / "dose_response.png"}
    atomic_write_text(paths["dose_md"], dose_markdown(rows, budget))
    atomic_write_text(paths["dose_csv"], dose_csv(rows))
    dose_response(rows, paths["dose_png"])
    return paths
