"""``flypath bench``: planners x scenarios x seeds -> ``runs.csv``, ``summary.md``, figures;
or, with a sweep, ``runs.csv``, ``sweep.csv``, ``sweep.md`` and the sweep plots."""

from __future__ import annotations

import csv
import math
import os
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flypath._files import atomic_open, atomic_savefig, atomic_write_text
from flypath.benchmark.figures import DPI, bench_figures, slug
from flypath.benchmark.report import (
    DIGITS,
    format_mean_std,
    summarize,
    summary_markdown,
    write_runs_csv,
)
from flypath.benchmark.runner import (
    DEFAULT_MAX_ITER,
    RunRecord,
    RunTask,
    ScenarioRef,
    make_tasks,
    run_seeds,
    run_tasks,
    scenario_ref,
    stop_at_first_for,
)
from flypath.benchmark.specs import PlannerSpec, all_planner_specs, parse_planner_list
from flypath.benchmark.sweep import (
    DENSE_N,
    PROBLEM_KEYS,
    CheckErrorRow,
    check_error,
    parse_sweep,
    sweep_groups,
    sweep_tasks,
)
from flypath.errors import OptionError
from flypath.world.scenario import FOOTPRINTS

__all__ = ["BenchResult", "bench", "sweep", "resolve_planners", "SWEEP_DEFAULT_PLANNERS",
           "machine_line"]

SWEEP_DEFAULT_PLANNERS = ("bezier-rrt:continuity=c2", "bezier-rrt:continuity=c1")
"""Planners of a sweep without ``--planners``: the paper's method (its §3.3 sweeps its own)."""


@dataclass
class BenchResult:
    records: list[RunRecord]
    tasks: list[RunTask]
    out: Path
    files: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    check_errors: list[CheckErrorRow] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    """Planners left out of a sweep (``all``: those without the swept option)."""

    @property
    def errors(self) -> int:
        return sum(1 for r in self.records if r.status == "error")


def resolve_planners(planners: str | Sequence[str | PlannerSpec] | None) -> list[PlannerSpec]:
    if planners is None:
        return all_planner_specs()
    if isinstance(planners, str):
        return parse_planner_list(planners)
    texts = [str(p) for p in planners]
    return parse_planner_list(texts)


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    return (f"{platform.system()} {cpu}, {os.cpu_count()} cores, Python "
            f"{sys.version.split()[0]}")


def _refs(scenarios: Sequence[str | Any], footprints: str | None = None) -> list[ScenarioRef]:
    if not scenarios:
        raise OptionError("scenario", scenarios, "give at least one scenario")
    if footprints is not None and footprints not in FOOTPRINTS:
        raise OptionError("footprints", footprints, f"must be one of {', '.join(FOOTPRINTS)}")
    refs = [s if isinstance(s, ScenarioRef) else scenario_ref(s, footprints) for s in scenarios]
    names = [r.name for r in refs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise OptionError("scenario", dup[0], "two scenarios have this name")
    return refs


def _where(jobs: int, scheduler: Any) -> str:
    if scheduler is not None:
        return f"Dask scheduler {scheduler if isinstance(scheduler, str) else 'client'}"
    return f"{jobs} local process{'es' if jobs > 1 else ''}"


def _preamble(*, command: str | None, runs: int, seed: int, max_iter: int | None,
              kappa_max: float | None, jobs: int, scheduler: Any, wall_s: float,
              specs: Sequence[PlannerSpec]) -> list[str]:
    seeds = run_seeds(seed, min(runs, 3))
    full = [str(s) for s in specs if not stop_at_first_for(s)]
    lines = []
    if command:
        lines += [f"`{command}`", ""]
    lines += [
        f"- **Runs**: {runs} per planner and scene; run *i* has the same seed for every "
        f"planner and scene, from `SeedSequence({seed})` (seeds "
        f"{', '.join(map(str, seeds))}{', …' if runs > 3 else ''}).",
        f"- **Budget**: {max_iter or DEFAULT_MAX_ITER} iterations; planners stop at their first "
        "route, except the optimising ones (RRT*, RRT*FN), which run the whole budget"
        + (f" ({', '.join(f'`{s}`' for s in full)})" if full else "") + ".",
        f"- **κmax limit**: {'the scene’s, else 0.5' if kappa_max is None else kappa_max} 1/m.",
        f"- **Machine**: {machine_line()}; {_where(jobs, scheduler)}; wall time {wall_s:.1f} s."
        + (" Runs went side by side: where cores are shared they slow each other, so take "
           "the time columns from a `--jobs 1` run." if scheduler is not None or jobs > 1
           else ""),
        "",
        "**Columns** (definitions in `flypath/metrics.py` and `docs/bench.md`): SR = runs that "
        "returned a route; CR = returned routes that hit an obstacle or leave the map on exact "
        "geometry (`verify_path`, 2000 samples per segment), in % of routes; length, κmax "
        "(dense samples, and polyline corners by the metrics' corner estimate) and smoothness "
        "(∫|κ| ds plus corner turning) over the routes; times, iterations and tree nodes over "
        "all runs. mean ± sample std (n − 1).",
        "",
        "**Any row re-runs alone**: `runs.csv` has the `command` of each run "
        "(`flypath plan SCENE --planner P [options] --seed S --max-iter M`).",
        "",
    ]
    return lines


def bench(
    scenarios: Sequence[str | Any],
    planners: str | Sequence[str | PlannerSpec] | None = "all",
    *,
    runs: int = 50,
    seed: int = 0,
    jobs: int = 1,
    out: str | os.PathLike[str] = "bench",
    max_iter: int | None = None,
    kappa_max: float | None = None,
    scheduler: str | Any | None = None,
    security: Any = None,
    progress: bool = False,
    figures: bool = True,
    command: str | None = None,
    footprints: str | None = None,
) -> BenchResult:
    """Run every planner on every scenario ``runs`` times and write ``runs.csv``,
    ``summary.md`` and the figures (:mod:`flypath.benchmark.figures`) into ``out``.
    ``footprints`` (``true``/``paper``): how polygon footprints are taken (default: as each
    scenario says; the bundled paper scenes say ``paper``)."""
    specs = resolve_planners(planners)
    refs = _refs(scenarios, footprints)
    tasks = make_tasks(specs, refs, runs=runs, seed=seed, max_iter=max_iter,
                       kappa_max=kappa_max)
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    records = run_tasks(tasks, jobs=jobs, scheduler=scheduler, progress=progress,
                        security=security)
    wall = time.perf_counter() - t0
    result = BenchResult(records, tasks, outdir, wall_s=wall)
    write_runs_csv(records, outdir / "runs.csv")
    result.files.append("runs.csv")
    figs: dict[str, list[tuple[str, str]]] = {}
    if figures:
        figs = bench_figures(records, tasks, outdir)
        result.files += [f for group in figs.values() for _, f in group]
    closing: list[str] = []
    if "" in figs:
        closing += ["## All scenes", ""] + [f"![{c}]({f})" for c, f in figs[""]] + [""]
    if result.errors:
        closing += [f"**{result.errors} runs raised an exception** (status `error`, message in "
                    "the `error` column of `runs.csv`).", ""]
    md = summary_markdown(
        records, preamble=_preamble(command=command, runs=runs, seed=seed, max_iter=max_iter,
                                    kappa_max=kappa_max, jobs=jobs, scheduler=scheduler,
                                    wall_s=wall, specs=specs),
        figures=figs, closing=closing,
    )
    atomic_write_text(outdir / "summary.md", md)
    result.files.insert(1, "summary.md")
    return result


# ------------------------------------------------------------------ sweeps

SWEEP_COLUMNS = ("key", "value", "scenario", "planner", "runs", "solved", "sr", "collided", "cr",
                 "length_mean", "length_std", "kappa_max_mean", "kappa_max_std",
                 "smoothness_mean", "smoothness_std", "total_ms_mean", "total_ms_std",
                 "tree_ms_mean", "bezier_ms_mean", "iterations_mean")


def _sweep_specs(planners: str | Sequence[str | PlannerSpec] | None, key: str
                 ) -> tuple[list[PlannerSpec], list[str]]:
    if planners is None:
        specs = resolve_planners(list(SWEEP_DEFAULT_PLANNERS))
        return specs, []
    is_all = planners == "all" or (not isinstance(planners, str) and list(map(str, planners))
                                   == ["all"])
    specs = resolve_planners(planners)
    if key in PROBLEM_KEYS or not is_all:
        return specs, []
    keep = [s for s in specs if s.accepts(key)]
    if not keep:
        raise OptionError(key, "all", "no registered planner has this option")
    return keep, [str(s) for s in specs if not s.accepts(key)]


def sweep(
    scenarios: Sequence[str | Any],
    sweep_spec: str,
    planners: str | Sequence[str | PlannerSpec] | None = None,
    *,
    runs: int = 50,
    seed: int = 0,
    jobs: int = 1,
    out: str | os.PathLike[str] = "bench",
    max_iter: int | None = None,
    scheduler: str | Any | None = None,
    security: Any = None,
    progress: bool = False,
    figures: bool = True,
    check_segments: int = 2000,
    command: str | None = None,
) -> BenchResult:
    """Sweep ``KEY=V1,V2,...`` (:mod:`flypath.benchmark.sweep`): every planner at every value
    on every scenario, ``runs`` seeds each; writes ``runs.csv``, ``sweep.csv``, ``sweep.md``,
    ``sweep_KEY.png``, and for ``samples`` also ``check_error.csv`` and ``check_error.png``."""
    key, raw = parse_sweep(sweep_spec)
    specs, skipped = _sweep_specs(planners, key)
    refs = _refs(scenarios)
    tasks, points = sweep_tasks(specs, refs, key, raw, runs=runs, seed=seed, max_iter=max_iter)
    if key == "samples":
        ns = [int(p.value) for p in dict.fromkeys(points)]
        ns = list(dict.fromkeys(ns))
        if any(n < 1 for n in ns):
            raise OptionError("samples", ns, "must be >= 1")
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    records = run_tasks(tasks, jobs=jobs, scheduler=scheduler, progress=progress,
                        security=security,
                        desc=f"sweep {key}")
    result = BenchResult(records, tasks, outdir, skipped=skipped)
    write_runs_csv(records, outdir / "runs.csv")
    result.files.append("runs.csv")

    rows = _sweep_rows(sweep_groups(records, points), key)
    _write_rows(outdir / "sweep.csv", SWEEP_COLUMNS, rows)
    result.files.append("sweep.csv")
    scenes = [r.name for r in refs]
    if key == "samples":
        result.check_errors = _check_errors(refs, ns, check_segments, seed,
                                            outdir / "check_error.csv")
        result.files.append("check_error.csv")
    result.wall_s = time.perf_counter() - t0
    plot_files: list[tuple[str, str]] = []
    if figures:
        plot_files = _sweep_figures(key, rows, scenes, result.check_errors,
                                    [p.value for p in points] if key == "samples" else [],
                                    runs, check_segments, outdir)
        result.files += [f for _, f in plot_files]

    md = _sweep_markdown(key, rows, result, scenes, runs=runs, seed=seed, max_iter=max_iter,
                         jobs=jobs, scheduler=scheduler, command=command, specs=specs,
                         check_segments=check_segments, plots=plot_files)
    atomic_write_text(outdir / "sweep.md", md)
    result.files.insert(1, "sweep.md")
    return result



def _sweep_rows(groups: dict[Any, list[RunRecord]], key: str) -> list[dict[str, Any]]:
    """One row of ``sweep.csv`` per (scene, planner, value): rates and mean ± std."""
    rows: list[dict[str, Any]] = []
    for (scene_name, base, value), recs in groups.items():
        s = summarize(recs, by=("scenario",))[0]
        st = s.stats
        rows.append({
            "key": key, "value": value, "scenario": scene_name, "planner": base, "runs": s.runs,
            "solved": s.solved, "sr": s.sr, "collided": s.collided, "cr": s.cr,
            **{f"{m}_{w}": _stat(st, m, i)
               for m in ("length", "kappa_max", "smoothness", "total_ms") for i, w in
               enumerate(("mean", "std"))},
            "tree_ms_mean": _stat(st, "tree_ms", 0),
            "bezier_ms_mean": _stat(st, "bezier_ms", 0),
            "iterations_mean": _stat(st, "iterations", 0),
        })
    return rows


def _write_rows(path: Path, columns: Sequence[str], rows: list[dict[str, Any]]) -> None:
    with atomic_open(path, newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns))
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v)
                        for k, v in row.items()})


def _check_errors(refs: Sequence[ScenarioRef], ns: list[int], segments: int, seed: int,
                  path: Path) -> list[CheckErrorRow]:
    """The N-sample check error on every scene (against N = DENSE_N and exact), written to
    ``path``."""
    ref_ns = ns if DENSE_N in ns else [*ns, DENSE_N]
    out: list[CheckErrorRow] = []
    for ref in refs:
        out += check_error(ref.load(), ref_ns, segments=segments, seed=seed)
    with atomic_open(path, newline="") as fh:
        cols = list(CheckErrorRow.__dataclass_fields__)
        w = csv.writer(fh)
        w.writerow(cols)
        for ce in out:
            w.writerow([getattr(ce, c) for c in cols])
    return out


def _sweep_series(rows: list[dict[str, Any]], scenes: list[str]
                  ) -> tuple[list[Any], list[dict[str, Any]]]:
    """The sweep figure's series (one per scene and planner) and their line styles."""
    from flypath import plotting

    series, styles = [], []
    bases = list(dict.fromkeys(r["planner"] for r in rows))
    palette = plotting.route_colors(len(bases))
    looks = [("-", "o"), ("--", "s"), (":", "^"), ("-.", "D"), ((0, (5, 1)), "v")]
    for si, scene in enumerate(scenes):
        for bi, base in enumerate(bases):
            pts = [r for r in rows if r["scenario"] == scene and r["planner"] == base]
            if not pts:
                continue
            label = base if len(scenes) == 1 else f"{base} @ {scene}"
            line, marker = looks[si % len(looks)]
            styles.append({"color": palette[bi], "linestyle": line, "marker": marker})
            series.append((label, [float(p["value"]) for p in pts], {
                "SR (%)": ([p["sr"] for p in pts], [0.0] * len(pts)),
                "length (m)": ([p["length_mean"] for p in pts], [p["length_std"] for p in pts]),
                "κmax (1/m)": ([p["kappa_max_mean"] for p in pts],
                               [p["kappa_max_std"] for p in pts]),
                "total (ms)": ([p["total_ms_mean"] for p in pts],
                               [p["total_ms_std"] for p in pts]),
            }))
    return series, styles


def _sweep_figures(key: str, rows: list[dict[str, Any]], scenes: list[str],
                   check_errors: list[CheckErrorRow], values: list[Any], runs: int,
                   check_segments: int, outdir: Path) -> list[tuple[str, str]]:
    """``sweep_KEY.png`` and, with check errors, ``check_error.png``: (caption, file)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from flypath import plotting

    series, styles = _sweep_series(rows, scenes)
    fig = plotting.sweep_figure(key, series, styles=styles, title=(
        f"sweep of {key}: {runs} runs per point (mean ± std; SR over runs, length and κmax "
        "over routes, time over runs)"))
    fname = f"sweep_{slug(key)}.png"
    atomic_savefig(fig, outdir / fname, dpi=DPI)
    plot_files = [(f"sweep of {key}", fname)]
    if check_errors:
        ns = {int(v) for v in values}
        panels = []
        for scene in scenes:
            ces = [c for c in check_errors if c.scenario == scene and c.n in ns]
            panels.append((scene, [c.n for c in ces], {
                f"false accepts vs N={DENSE_N}": [c.pct(c.false_accepts_dense) for c in ces],
                f"false rejects vs N={DENSE_N}": [c.pct(c.false_rejects_dense) for c in ces],
                "false accepts vs exact": [c.pct(c.false_accepts_exact) for c in ces],
                "false rejects vs exact": [c.pct(c.false_rejects_exact) for c in ces],
            }))
        fig = plotting.check_error_figure(panels, title=(
            f"N-sample collision test on {check_segments} random segments per scene "
            "(dotted: 1 %)"))
        atomic_savefig(fig, outdir / "check_error.png", dpi=DPI)
        plot_files.append(("collision-check error", "check_error.png"))
    return plot_files

def _stat(st: Any, metric: str, i: int) -> float:
    v = st.get(metric)
    return math.nan if v is None else float(v[i])


def _fmt(m: float, s: float, d: int) -> str:
    if isinstance(m, float) and math.isnan(m):
        return "–"
    return format_mean_std((m, s), d)


def _sweep_markdown(key: str, rows: list[dict[str, Any]], result: BenchResult,
                    scenes: list[str], *, runs: int, seed: int, max_iter: int | None,
                    jobs: int, scheduler: Any, command: str | None,
                    specs: Sequence[PlannerSpec], check_segments: int,
                    plots: list[tuple[str, str]]) -> str:
    lines = [f"# flypath bench: sweep of `{key}`", ""]
    if command:
        lines += [f"`{command}`", ""]
    lines += [
        f"{runs} runs per planner, scene and value (the same seeds at every value, from "
        f"`SeedSequence({seed})`), {max_iter or DEFAULT_MAX_ITER} iterations; "
        f"{machine_line()}; {_where(jobs, scheduler)}; {result.wall_s:.1f} s. "
        "SR over runs, CR over routes; length, κmax, smoothness over routes; times over runs "
        "(mean ± sample std). Per-run rows with their reproduction commands: `runs.csv`; this "
        "table as data: `sweep.csv`.",
        "",
    ]
    if result.skipped:
        lines += ["Left out (no option `" + key + "`): "
                  + ", ".join(f"`{s}`" for s in result.skipped) + ".", ""]
    for scene in scenes:
        lines += [f"## {scene}", "",
                  f"| planner | {key} | SR (%) | CR (%) | length (m) | κmax (1/m) | "
                  "smoothness (rad) | total (ms) | tree (ms) | Bézier/curv (ms) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if r["scenario"] != scene:
                continue
            sr = f"{r['sr']:.0f} ({r['solved']}/{r['runs']})"
            cr = f"{r['cr']:.0f} ({r['collided']}/{r['solved']})" if r["solved"] else "–"
            lines.append(
                f"| `{r['planner']}` | {r['value']} | {sr} | {cr} "
                f"| {_fmt(r['length_mean'], r['length_std'], DIGITS['length'])} "
                f"| {_fmt(r['kappa_max_mean'], r['kappa_max_std'], DIGITS['kappa_max'])} "
                f"| {_fmt(r['smoothness_mean'], r['smoothness_std'], DIGITS['smoothness'])} "
                f"| {_fmt(r['total_ms_mean'], r['total_ms_std'], DIGITS['total_ms'])} "
                f"| {_num(r['tree_ms_mean'])} | {_num(r['bezier_ms_mean'])} |")
        lines.append("")
    if result.check_errors:
        lines += [
            "## Collision-check error of the N-sample test", "",
            f"{check_segments} random cubic segments near the obstacles of each scene (seeded; "
            "`flypath/benchmark/sweep.py` says how they are drawn). A segment is accepted "
            "when its N + 1 points t = k/N are free. *False accept*: accepted, but the "
            f"reference finds a collision; *false reject*: rejected, but the reference finds it "
            f"free; in % of all segments. References: the N = {DENSE_N} test (the paper's "
            "ground truth) and the exact verification (`verify_path`, 2000 samples). "
            "µs per check: the planners' compiled `SegmentChecker` (collision and curvature).",
            "",
            f"| scene | N | colliding (N={DENSE_N} / exact) | false accepts vs N={DENSE_N} | "
            f"false rejects vs N={DENSE_N} | false accepts vs exact | false rejects vs exact | "
            "total error vs exact | missed collisions vs exact (% of colliding) | µs per check |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for c in result.check_errors:
            n_label = f"{c.n} (reference)" if c.n == DENSE_N else str(c.n)
            lines.append(
                f"| {c.scenario} | {n_label} | {c.colliding_dense} / {c.colliding_exact} "
                f"| {c.pct(c.false_accepts_dense):.2f} % ({c.false_accepts_dense}) "
                f"| {c.pct(c.false_rejects_dense):.2f} % ({c.false_rejects_dense}) "
                f"| {c.pct(c.false_accepts_exact):.2f} % ({c.false_accepts_exact}) "
                f"| {c.pct(c.false_rejects_exact):.2f} % ({c.false_rejects_exact}) "
                f"| {c.pct(c.false_accepts_exact + c.false_rejects_exact):.2f} % "
                f"| {_share(c.false_accepts_exact, c.colliding_exact)} "
                f"| {c.us_per_check:.2f} |")
        lines.append("")
    for caption, f in plots:
        lines += [f"![{caption}]({f})", ""]
    return "\n".join(lines).rstrip() + "\n"


def _share(k: int, n: int) -> str:
    return f"{100.0 * k / n:.2f} %" if n else "–"


def _num(x: float) -> str:
    return "–" if isinstance(x, float) and math.isnan(x) else f"{x:.1f}"

