"""What the benchmarks share: writing their rows and reading them back."""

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


def read_runs(dirs: list[Path]) -> list[dict[str, object]]:
    """The rows of ``runs.csv`` in each of ``dirs``, one per city (``size_m``, ``seed``): a
    later directory's row wins; values as floats, ``True`` / ``False`` as booleans, empty
    cells left out."""
    kept: dict[tuple[float, float], dict[str, object]] = {}
    for d in dirs:
        with open(d / "runs.csv", newline="") as fh:
            for r in csv.DictReader(fh):
                kept[(float(r["size_m"]), float(r["seed"]))] = {
                    k: (v == "True" if v in ("True", "False") else float(v))
                    for k, v in r.items() if v != ""}
    return list(kept.values())
