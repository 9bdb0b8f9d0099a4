"""What a study's exit code must be, read from what it wrote."""

from __future__ import annotations

import json
from pathlib import Path


def expected_exit_code(out: Path) -> int:
    """1 when a fit did not finish or diverged, else 0: a tiny budget may leave a fit's best
    point penalised, which the study reports as one of its answers (exit 0)."""
    fits = json.loads((Path(out) / "results.json").read_text())["variants"]
    return 1 if any(f["failures"] for v in fits.values() for f in v.values()) else 0
