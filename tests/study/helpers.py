"""What a study wrote about its fits."""

from __future__ import annotations

import json
from pathlib import Path


def fit_failures(out: Path) -> dict[str, list[str]]:
    """Each fit of the study in ``out`` that did not finish or diverged, with why (from
    ``results.json``); empty when every fit finished. A penalty at a fit's best point is
    not among them: on a tiny budget it is one of the study's answers (exit 0)."""
    fits = json.loads((Path(out) / "results.json").read_text())["variants"]
    return {f"{v} {stage}": f["failures"] for v, stages in fits.items() for stage, f in stages.items()
            if f["failures"]}
