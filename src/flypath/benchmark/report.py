"""Tables: ``runs.csv`` (one row per run) and ``summary.md`` (the paper's Table 1 layout).

Statistics (one rule, used by the markdown and by anyone recomputing from the CSV):

* **SR** = runs with a route / runs; **CR** = routes that collide on exact geometry / routes
  (both in %). Runs whose planner raised count as runs without a route.
* length, kappa_max, smoothness: over the runs with a route; times, iterations and nodes: over
  all runs (a failed run costs its time too).
* ``mean ± std`` with the sample standard deviation (``ddof = 1``; 0 for a single value);
  an infinite value (a cusp: kappa_max) makes the mean ``inf``.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flypath import formats
from flypath._files import atomic_open
from flypath.benchmark.paper import PAPER_NOTE, PAPER_SCENARIO, PaperRow, paper_row
from flypath.benchmark.runner import CSV_COLUMNS, RunRecord
from flypath.errors import FlypathError

__all__ = [
    "Summary",
    "summarize",
    "mean_std",
    "format_mean_std",
    "write_runs_csv",
    "read_runs_csv",
    "summary_table",
    "DIGITS",
    "ROUTE_METRICS",
    "RUN_METRICS",
]

ROUTE_METRICS = ("length", "length_ratio", "kappa_max", "smoothness")
"""Averaged over the runs with a route."""
RUN_METRICS = ("total_ms", "tree_ms", "bezier_ms", "iterations", "nodes")
"""Averaged over all runs."""
DIGITS = {"length": 1, "length_ratio": 3, "kappa_max": 2, "smoothness": 2, "total_ms": 1,
          "tree_ms": 1, "bezier_ms": 1, "iterations": 0, "nodes": 0}
"""Decimals shown in ``summary.md`` (the paper's)."""

_INT_COLUMNS = {"run", "seed", "segments", "iterations", "nodes", "max_iter"}
_BOOL_COLUMNS = {"collided", "stop_at_first"}
_STR_COLUMNS = {"planner", "scenario", "status", "command", "error"}


def mean_std(values: Iterable[float]) -> tuple[float, float] | None:
    """``(mean, sample std)`` of the non-NaN values; ``None`` when there are none."""
    a = np.array([v for v in values if not (isinstance(v, float) and math.isnan(v))],
                 dtype=float)
    if a.size == 0:
        return None
    if not np.isfinite(a).all():
        return float(a.mean()), math.nan
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


def format_mean_std(stat: tuple[float, float] | None, digits: int) -> str:
    if stat is None:
        return "–"
    m, s = stat
    if not math.isfinite(m):
        return "inf" if m > 0 else "–"
    return f"{m:.{digits}f} ± {s:.{digits}f}"


@dataclass(frozen=True)
class Summary:
    """One (scenario, planner) cell group of the table."""

    scenario: str
    planner: str
    runs: int
    solved: int
    collided: int
    errors: int
    stats: Mapping[str, tuple[float, float] | None] = field(default_factory=dict)
    kappa_limit: float = math.nan

    @property
    def sr(self) -> float:
        return 100.0 * self.solved / self.runs if self.runs else math.nan

    @property
    def cr(self) -> float:
        return 100.0 * self.collided / self.solved if self.solved else math.nan


def summarize(records: Sequence[RunRecord], by: Sequence[str] = ("scenario", "planner")
              ) -> list[Summary]:
    """Group records (in first-seen order) and compute the statistics of the module docstring.

    ``by`` may add ``kappa_limit`` or other record fields (the sweeps do)."""
    groups: dict[tuple[Any, ...], list[RunRecord]] = {}
    for r in records:
        groups.setdefault(tuple(getattr(r, k) for k in by), []).append(r)
    out = []
    for recs in groups.values():
        routes = [r for r in recs if r.solved]
        stats: dict[str, tuple[float, float] | None] = {}
        for k in ROUTE_METRICS:
            stats[k] = mean_std(getattr(r, k) for r in routes)
        for k in RUN_METRICS:
            stats[k] = mean_std(float(getattr(r, k)) for r in recs)
        out.append(Summary(
            scenario=recs[0].scenario, planner=recs[0].planner, runs=len(recs),
            solved=len(routes), collided=sum(1 for r in routes if r.collided),
            errors=sum(1 for r in recs if r.status == "error"), stats=stats,
            kappa_limit=recs[0].kappa_limit,
        ))
    return out


# ------------------------------------------------------------------ CSV


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


def write_runs_csv(records: Iterable[RunRecord], path: str | os.PathLike[str]) -> None:
    """``runs.csv``: :data:`~flypath.benchmark.runner.CSV_COLUMNS`, one row per run; floats at
    full precision, empty cells for missing values."""
    with atomic_open(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in records:
            w.writerow([_cell(getattr(r, c)) for c in CSV_COLUMNS])


def _parse(column: str, text: str) -> Any:
    if column in _STR_COLUMNS:
        return text
    if text == "":
        return None if column in _BOOL_COLUMNS else math.nan
    if column in _BOOL_COLUMNS:
        return text == "True"
    if column in _INT_COLUMNS:
        return int(text)
    return float(text)


def read_runs_csv(path: str | os.PathLike[str]) -> list[RunRecord]:
    """Read ``runs.csv`` back into records (without routes); each row is checked against the
    ``bench-run`` schema first (:mod:`flypath.formats`), a bad one named by its line."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for line, row in enumerate(rows, start=2):
        broken = formats.violation("bench-run", row)
        if broken is not None:
            raise FlypathError(f"{path}, line {line}: {formats.describe(broken)}")
    return [RunRecord(**{c: _parse(c, row[c]) for c in CSV_COLUMNS}) for row in rows]


# ------------------------------------------------------------------ markdown

_HEADER = ("| planner | SR (%) | CR (%) | length (m) | length / lower bound | κmax (1/m) | "
           "total (ms) | tree (ms) | Bézier/curv (ms) | smoothness (rad) | iterations | nodes |")
_RULE = "|---|---|---|---|---|---|---|---|---|---|---|---|"


def _pct(k: int, n: int) -> str:
    return f"{100.0 * k / n:.0f} ({k}/{n})" if n else "–"


def _row(s: Summary) -> str:
    cells = [f"`{s.planner}`", _pct(s.solved, s.runs), _pct(s.collided, s.solved)]
    cells += [format_mean_std(s.stats.get(k), DIGITS[k]) for k in
              ("length", "length_ratio", "kappa_max", "total_ms", "tree_ms", "bezier_ms",
               "smoothness", "iterations", "nodes")]
    if s.errors:
        cells[0] += f" ({s.errors} raised)"
    return "| " + " | ".join(cells) + " |"


def _paper_line(p: PaperRow) -> str:
    def f(stat: tuple[float, float], d: int) -> str:
        return f"*{stat[0]:.{d}f} ± {stat[1]:.{d}f}*"

    label = p.label.replace("*", "\\*")  # RRT* inside italics
    cells = [f"↳ *paper: {label}*", f"*{p.sr:.0f}*", f"*{p.cr:.0f}*", f(p.length, 1), "",
             f(p.kappa_max, 2), f(p.total_ms, 1), f(p.tree_ms, 1), f(p.bezier_ms, 1),
             f(p.smoothness, 2), "", ""]
    return "| " + " | ".join(cells) + " |"


def summary_table(summaries: Sequence[Summary], *, with_paper: bool | None = None) -> list[str]:
    """Markdown lines of one scenario's table (the paper's Table 1 columns, then iterations and
    nodes); with the paper's row under each planner that has one when ``with_paper`` (default:
    when the scenario is the paper's medium scene)."""
    if with_paper is None:
        with_paper = bool(summaries) and summaries[0].scenario == PAPER_SCENARIO
    lines = [_HEADER, _RULE]
    for s in summaries:
        lines.append(_row(s))
        p = paper_row(s.planner) if with_paper else None
        if p is not None:
            lines.append(_paper_line(p))
    return lines


def summary_markdown(
    records: Sequence[RunRecord],
    *,
    title: str = "flypath bench",
    preamble: Sequence[str] = (),
    figures: Mapping[str, Sequence[tuple[str, str]]] | None = None,
    closing: Sequence[str] = (),
) -> str:
    """The whole ``summary.md``: a section per scenario with its table and its figures
    (``figures[scenario]`` = ``[(caption, file)]``)."""
    summaries = summarize(records)
    lines = [f"# {title}", "", *preamble]
    scenes: list[str] = []
    for s in summaries:
        if s.scenario not in scenes:
            scenes.append(s.scenario)
    for scene in scenes:
        rows = [s for s in summaries if s.scenario == scene]
        lines += [f"## {scene}", "", *summary_table(rows), ""]
        if scene == PAPER_SCENARIO and any(paper_row(s.planner) for s in rows):
            lines += [PAPER_NOTE, ""]
        for caption, fname in (figures or {}).get(scene, ()):
            lines += [f"![{caption}]({fname})", ""]
    lines += list(closing)
    return "\n".join(lines).rstrip() + "\n"
