"""What the benchmarks share: writing their rows."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any


def write_runs(out: Path, rows: list[dict[str, Any]]) -> None:
    """``out/runs.csv`` of ``rows`` (the columns every row has any of, in first-seen order),
    ``out`` made where missing."""
    out.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
