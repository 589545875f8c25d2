"""City scale: planning time against the number of obstacles, with and without the grid index.

    python benchmarks/city_scale.py --runs 20 --out docs/results/city-scale

Scenes: the bundled ``medium`` (14 obstacles) and generated cities (``flypath generate city``)
of 500 m (blocks 40 m, streets 10 m: ~300 buildings), 1 000 m (60/12: ~600) and 2 000 m
(55/12: ~3 100). Seed ``s`` is both the city's seed and the planner's, so each run re-runs
alone with ``flypath generate city --size ... --seed s`` and ``flypath plan city.json --planner
P --seed s``.

* **Iteration cost** of ``rrt`` and ``bezier-rrt`` (as printed, C2, and its C1 variant): 5 000
  iterations with ``stop_at_first=False`` (the whole budget on every scene), planning time /
  iterations; the same runs again with the index switched off (``World.with_indexing(False)``:
  every check loops over every obstacle), which must give the same trees.
* **Time to the first route** of ``flyable`` and ``g2-bezier-rrt`` (budget 200 000 iterations,
  60 s), every route checked by exact verification (dense samples, exact geometry), length
  over the lower bound of ``flypath shortest`` (circles as inscribed 16-gons on the cities).
* **Memory**: every (planner, scene) configuration runs in a fresh process; its peak resident
  set (``ru_maxrss``) is reported, and the growth over the process after imports, scene
  generation and a warm-up plan.

Writes ``runs.csv``, ``summary.md`` and ``time-vs-obstacles.png`` under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
import multiprocessing as mp
import os
import platform
import resource
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

SCENES: dict[str, dict[str, float] | None] = {
    "medium": None,
    "city-500": {"size": 500, "block": 40, "street": 10},
    "city-1000": {"size": 1000, "block": 60, "street": 12},
    "city-2000": {"size": 2000, "block": 55, "street": 12},
}
ITERATION = [("rrt", {}), ("bezier-rrt", {"continuity": "c2"}),
             ("bezier-rrt", {"continuity": "c1"})]
FIRST = [("flyable", {}), ("g2-bezier-rrt", {})]
ITERATIONS = 5000


def _problem(scene: str, seed: int):  # type: ignore[no-untyped-def]
    from flypath.planners import Problem
    from flypath.world import bundled_scenario
    from flypath.world.generate import generate_city

    spec = SCENES[scene]
    scenario = bundled_scenario(scene) if spec is None else generate_city(**spec, seed=seed)
    return Problem.from_scenario(scenario)


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_config(task: tuple[str, str, dict[str, Any], str, int]) -> list[dict[str, Any]]:
    """One (kind, planner, options, scene) configuration over ``runs`` seeds, in this process."""
    kind, name, options, scene, runs = task
    from flypath.checking import verify_path
    from flypath.geometry import bezier
    from flypath.planners import Budget, Problem, make_planner
    from flypath.world.shortest import lower_bound

    planner = make_planner(name, **options)
    problems = [_problem(scene, s) for s in range(runs)]
    # warm-up on the first problem (compiled kernels loaded), then the baseline memory
    planner.solve(problems[0], budget=Budget(max_iter=50), rng=0)
    base = _rss_mb()
    rows = []
    for seed, prob in enumerate(problems):
        n_obs = len(prob.world.obstacles)
        label = name + (f" ({options['continuity'].upper()})" if "continuity" in options else "")
        row: dict[str, Any] = {"kind": kind, "planner": label, "scene": scene, "seed": seed,
                               "obstacles": n_obs}
        if kind == "iteration":
            budget = Budget(max_iter=ITERATIONS, stop_at_first=False)
            res = planner.solve(prob, budget=budget, rng=seed)
            brute = Problem(prob.world.with_indexing(False), prob.start, prob.goal,
                            kappa_max=prob.kappa_max)
            ref = planner.solve(brute, budget=budget, rng=seed)
            row.update(us_per_iteration=res.timing.total_ms * 1e3 / res.iterations,
                       brute_us_per_iteration=ref.timing.total_ms * 1e3 / ref.iterations,
                       iterations=res.iterations,
                       tree_nodes=len(res.tree) if res.tree is not None else 0,
                       same_as_brute=bool(res.status == ref.status
                                          and np.array_equal(res.segments, ref.segments)))
        else:
            budget = Budget(max_iter=200_000, time_limit_s=60.0, stop_at_first=True)
            t0 = time.perf_counter()
            res = planner.solve(prob, budget=budget, rng=seed)
            wall = (time.perf_counter() - t0) * 1e3
            row.update(success=res.success, first_route_ms=res.timing.total_ms, wall_ms=wall,
                       iterations=res.iterations)
            if res.success:
                v = verify_path(prob.world, res.segments)
                w = prob.world
                sides = 64 if scene == "medium" else 16
                lb = lower_bound(w.obstacles, prob.start, prob.goal, w.lo, w.hi, sides=sides,
                                 margin=w.margin)[0]
                length = float(bezier.arc_length(res.segments).sum())
                row.update(verified=v.ok, min_clearance_m=v.min_clearance_m,
                           kappa_max=v.kappa_max, length_m=length, ratio=length / lb,
                           fallback=str(res.stats.get("fallback", "")))
        rows.append(row)
    peak = _rss_mb()
    for row in rows:
        row.update(peak_rss_mb=peak, rss_growth_mb=peak - base)
    return rows


def _med(rows: list[dict[str, Any]], key: str) -> float:
    vals = [r[key] for r in rows if key in r and r[key] == r[key]]
    return float(np.median(vals)) if vals else math.nan


def summarise(rows: list[dict[str, Any]], runs: int, wall_s: float) -> str:
    scenes = list(SCENES)
    out = [
        "# City scale: time against the number of obstacles",
        "",
        f"`python benchmarks/city_scale.py --runs {runs}` on {platform.machine()} "
        f"({os.cpu_count()} cores), Python {sys.version.split()[0]}; {wall_s:.0f} s in all. "
        "Cities from `flypath generate city` (seed = run), medium is the bundled scene. "
        "Medians over the runs; memory is the peak resident set of the process that ran the "
        "configuration (growth over its state after imports, scenes and a warm-up plan in "
        "brackets).",
        "",
        "## Iteration cost (5 000 iterations, whole budget)",
        "",
        "| planner | scene | obstacles | µs / iteration | brute force µs / iteration | "
        "x medium | same trees as brute force | peak RSS MB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label in dict.fromkeys(r["planner"] for r in rows if r["kind"] == "iteration"):
        base = _med([r for r in rows if r["planner"] == label and r["scene"] == "medium"],
                    "us_per_iteration")
        for scene in scenes:
            rs = [r for r in rows if r["planner"] == label and r["scene"] == scene
                  and r["kind"] == "iteration"]
            if not rs:
                continue
            it = _med(rs, "us_per_iteration")
            out.append(
                f"| {label} | {scene} | {_med(rs, 'obstacles'):.0f} | {it:.2f} | "
                f"{_med(rs, 'brute_us_per_iteration'):.2f} | {it / base:.2f} | "
                f"{sum(r['same_as_brute'] for r in rs)}/{len(rs)} | "
                f"{rs[0]['peak_rss_mb']:.0f} (+{rs[0]['rss_growth_mb']:.0f}) |")
    out += [
        "",
        "## Time to the first route",
        "",
        "| planner | scene | obstacles | SR | median ms | p90 ms | max ms | median ms per km "
        "of route | verified | length / lower bound | peak RSS MB |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label in dict.fromkeys(r["planner"] for r in rows if r["kind"] == "first"):
        for scene in scenes:
            rs = [r for r in rows if r["planner"] == label and r["scene"] == scene
                  and r["kind"] == "first"]
            if not rs:
                continue
            ok = [r for r in rs if r["success"]]
            t = np.array([r["first_route_ms"] for r in ok]) if ok else np.array([math.nan])
            out.append(
                f"| {label} | {scene} | {_med(rs, 'obstacles'):.0f} | "
                f"{100 * len(ok) / len(rs):.0f} % | {np.median(t):.1f} | "
                f"{np.percentile(t, 90):.1f} | {t.max():.1f} | "
                f"{_med([{'v': r['first_route_ms'] / r['length_m'] * 1e3} for r in ok], 'v'):.0f}"
                f" | {sum(r.get('verified', False) for r in ok)}/{len(ok)} | "
                f"{_med(ok, 'ratio'):.4f} | "
                f"{rs[0]['peak_rss_mb']:.0f} (+{rs[0]['rss_growth_mb']:.0f}) |")
    out += ["", "Figure: `time-vs-obstacles.png`.", ""]
    return "\n".join(out)


def _errorbar(ax, rows: list[dict[str, Any]], planner: str, key: str, **style: Any) -> None:  # type: ignore[no-untyped-def]
    """Median and quartiles of ``key`` per scene against the obstacle count, one line."""
    xs, med, lo, hi = [], [], [], []
    for scene in SCENES:
        rs = [r for r in rows if r["planner"] == planner and r["scene"] == scene
              and r.get("success", True)]
        if not rs:
            continue
        v = np.array([r[key] for r in rs])
        xs.append(np.median([r["obstacles"] for r in rs]))
        med.append(np.median(v))
        lo.append(np.percentile(v, 25))
        hi.append(np.percentile(v, 75))
    med_a = np.array(med)
    ax.errorbar(xs, med_a, yerr=[med_a - lo, np.array(hi) - med_a], capsize=3, **style)


def figure(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    colours = iter(plt.rcParams["axes.prop_cycle"].by_key()["color"])
    for label in dict.fromkeys(r["planner"] for r in rows if r["kind"] == "iteration"):
        c = next(colours)
        for key, style, tag in (("us_per_iteration", "-o", "grid index"),
                                ("brute_us_per_iteration", ":x", "brute force")):
            _errorbar(ax1, rows, label, key, fmt=style, color=c, label=f"{label}, {tag}")
    ax1.set(xscale="log", yscale="log", xlabel="obstacles", ylabel="µs per iteration",
            title="Iteration cost (5 000 iterations)")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    for label in dict.fromkeys(r["planner"] for r in rows if r["kind"] == "first"):
        _errorbar(ax2, rows, label, "first_route_ms", fmt="-o", label=label)
    ax2.axhline(500, color="grey", ls="--", lw=1)
    ax2.text(15, 560, "500 ms", color="grey", fontsize=8)
    ax2.set(xscale="log", yscale="log", xlabel="obstacles", ylabel="ms to the first route",
            title="Time to the first route (median, quartiles)")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--out", default="docs/results/city-scale")
    ap.add_argument("--scenes", default=",".join(SCENES),
                    help="comma-separated subset of " + ", ".join(SCENES))
    args = ap.parse_args(argv)
    scenes = args.scenes.split(",")
    unknown = set(scenes) - set(SCENES)
    if unknown:
        ap.error(f"unknown scenes: {', '.join(sorted(unknown))}")
    tasks = [("iteration", n, o, s, args.runs) for n, o in ITERATION for s in scenes]
    tasks += [("first", n, o, s, args.runs) for n, o in FIRST for s in scenes]
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    # one fresh process per configuration (its own peak memory), one at a time (timings)
    with mp.get_context("spawn").Pool(1, maxtasksperchild=1) as pool:
        for part in tqdm(pool.imap(run_config, tasks), total=len(tasks), desc="configurations"):
            rows.extend(part)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / "runs.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    text = summarise(rows, args.runs, wall)
    (out / "summary.md").write_text(text, encoding="utf-8")
    figure(rows, out / "time-vs-obstacles.png")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
