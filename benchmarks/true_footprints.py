"""True footprints against the paper's reduction, on turned street grids; what polygons cost.

    python benchmarks/true_footprints.py --seeds 20 --out docs/results/true-footprints

1. **Turned districts**: ``flypath generate city`` (1 km, blocks 60 m, streets 12 m, the
   default 2 m safety margin) turned by 15, 30 and 45 degrees, ``--seeds`` cities each, and one
   district written as GeoJSON (lon/lat) and imported back (``flypath import``). On each, the
   default planner with the scene's true footprints and with the paper's reduction (every
   polygon replaced by its bounding rectangle or enclosing circle); every route is verified on
   the true footprints with the margin, and its length is divided by the true-footprint lower
   bound (``flypath shortest``). A reduction that swallows the start or the goal is a failure
   (the scene cannot be planned at all).
2. **What polygons cost**: ``bezier-rrt`` and ``rrt`` per iteration on a 100 m scene of 44
   turned 4-12-gon footprints against the same scene with 44 axis-aligned rectangles (same
   places and sizes), seeds alternating, in one process.
3. **flyable on a 1 km turned city**: planning time (the 30-degree cities of part 1) and the
   peak memory of a process that plans five of them.

Writes ``summary.md``, ``runs.csv``, ``cost.csv``, ``district.geojson`` and the figures.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from flypath.checking import verify_path
from flypath.errors import ScenarioError
from flypath.geometry import bezier
from flypath.planners import DEFAULT_PLANNER, Budget, Problem, default_budget, make_planner
from flypath.world import Polygon, Scenario, scenario_from_dict
from flypath.world.generate import generate_city
from flypath.world.geo import LocalFrame
from flypath.world.importers import import_geojson
from flypath.world.shortest import lower_bound

ANGLES = (15.0, 30.0, 45.0)
ORIGIN = (42.3601, -71.0589)  # the GeoJSON district's origin (lat, lon)


def district_geojson(out: Path) -> tuple[Path, Scenario]:
    """A 30-degree district (streets 10 m) written as GeoJSON building footprints (lon/lat)."""
    city = generate_city(300, 40, 10, seed=7, angle=30)
    frame = LocalFrame(*ORIGIN)
    feats = []
    for o in city.obstacles:
        if isinstance(o, Polygon):
            rings = [o.exterior, *o.holes]
        else:  # a round tower: its 32-gon
            a = np.linspace(0, 2 * math.pi, 33)[:-1]
            rings = [np.column_stack([o.center[0] + o.radius * np.cos(a),
                                      o.center[1] + o.radius * np.sin(a)])]
        coords = []
        for r in rings:
            ll = frame.to_lonlat(np.asarray(r, dtype=float)).tolist()
            coords.append(ll + ll[:1])
        feats.append({"type": "Feature", "properties": {"building": "yes"},
                      "geometry": {"type": "Polygon", "coordinates": coords}})
    path = out / "district.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    data = import_geojson(path, origin=ORIGIN, start=city.start, goal=city.goal,
                          name="geojson-district-30deg")
    return path, scenario_from_dict(data, source=str(path))


def scenes(seeds: int, out: Path) -> list[tuple[str, float, Scenario]]:
    made = [(f"city-{a:g}deg-s{s}", a, generate_city(1000, seed=s, angle=a))
            for a in ANGLES for s in range(seeds)]
    _, geo = district_geojson(out)
    return made + [("geojson-district-30deg", 30.0, geo)]


def plan_one(scene: Scenario, footprints: str, true_problem: Problem, bound: float
             ) -> dict[str, Any]:
    row: dict[str, Any] = {"footprints": footprints}
    try:
        s = scene.with_footprints(footprints)
    except ScenarioError as exc:  # the reduction swallowed the start or the goal
        return {**row, "status": "invalid", "message": str(exc)}
    prob = Problem.from_scenario(s)
    planner = make_planner(DEFAULT_PLANNER)
    t0 = time.perf_counter()
    res = planner.solve(prob, budget=default_budget(planner), rng=0)
    ms = 1e3 * (time.perf_counter() - t0)
    row.update(status=res.status.value, ms=ms, fallback=bool(res.stats.get("fallback")))
    if res.success:
        v = verify_path(true_problem.world, res.segments)
        length = float(bezier.arc_length(res.segments).sum())
        row.update(verified=v.ok, min_clearance_m=v.min_clearance_m, length_m=length,
                   ratio=length / bound)
    return row


def part_districts(seeds: int, out: Path) -> list[dict[str, Any]]:
    rows = []
    # warm the compiled loops outside the timings
    Problem.from_scenario(generate_city(300, seed=0, angle=30))
    make_planner(DEFAULT_PLANNER).solve(Problem.from_scenario(generate_city(300, seed=0,
                                                                            angle=30)), rng=0)
    for name, angle, scene in tqdm(scenes(seeds, out), desc="districts", unit="scene"):
        true_problem = Problem.from_scenario(scene)
        w = true_problem.world
        t0 = time.perf_counter()
        bound = lower_bound(w.obstacles, scene.start, scene.goal, w.lo, w.hi,
                            margin=w.margin)[0]
        bound_ms = 1e3 * (time.perf_counter() - t0)
        base = {"scene": name, "angle": angle, "obstacles": len(scene.obstacles),
                "polygons": sum(isinstance(o, Polygon) for o in scene.obstacles),
                "margin_m": w.margin, "lower_bound_m": bound, "bound_ms": bound_ms}
        for fp in ("true", "paper"):
            rows.append({**base, **plan_one(scene, fp, true_problem, bound)})
    return rows


def _footprint_scenes(seed: int) -> tuple[Scenario, Scenario]:
    """44 footprints on the paper's 100 m map: turned 4-12-gons, and axis-aligned rectangles
    of the same places and sizes."""
    gen = np.random.default_rng(seed)
    rects: list[dict[str, Any]] = []
    polys: list[dict[str, Any]] = []
    while len(rects) < 44:
        c = gen.uniform(5, 95, 2)
        w, h = gen.uniform(3, 8, 2)
        if min(math.dist(c, p) for p in ((10, 10), (90, 90))) < max(w, h) + 4:
            continue
        k = int(gen.integers(4, 13))
        a = gen.uniform(0, 2 * math.pi) + 2 * math.pi * np.arange(k) / k
        pts = np.column_stack([c[0] + w / 2 * np.cos(a), c[1] + h / 2 * np.sin(a)])
        rects.append({"type": "rect", "min": (c - [w / 2, h / 2]).round(3).tolist(),
                      "max": (c + [w / 2, h / 2]).round(3).tolist()})
        polys.append({"type": "polygon", "points": pts.round(3).tolist()})
    base = {"units": "m", "bounds": {"min": [0, 0], "max": [100, 100]}, "start": [10, 10],
            "goal": [90, 90]}
    return (scenario_from_dict({**base, "name": "rects-44", "obstacles": rects}),
            scenario_from_dict({**base, "name": "polygons-44", "obstacles": polys}))


def part_cost(seeds: int) -> list[dict[str, Any]]:
    rows = []
    rect_scene, poly_scene = _footprint_scenes(2026)
    problems = {"rectangles": Problem.from_scenario(rect_scene),
                "polygons": Problem.from_scenario(poly_scene)}
    for planner in ("bezier-rrt", "rrt"):
        p = make_planner(planner)
        for prob in problems.values():  # warm-up
            p.solve(prob, budget=Budget(max_iter=200), rng=0)
        for seed in tqdm(range(seeds), desc=f"cost {planner}", unit="seed"):
            for kind, prob in problems.items():
                res = p.solve(prob, budget=Budget(max_iter=2000, stop_at_first=False), rng=seed)
                rows.append({"planner": planner, "scene": kind, "seed": seed,
                             "iterations": res.iterations, "total_ms": res.timing.total_ms,
                             "us_per_iteration": 1e3 * res.timing.total_ms
                             / max(res.iterations, 1)})
    return rows


MEMORY_PROBE = """
import resource, time
from flypath.planners import Problem, make_planner, default_budget
from flypath.world.generate import generate_city
p = make_planner("flyable")
for s in range(5):
    prob = Problem.from_scenario(generate_city(1000, seed=s, angle=30))
    assert p.solve(prob, budget=default_budget(p), rng=0).success
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def peak_memory_mb() -> float:
    out = subprocess.run([sys.executable, "-c", MEMORY_PROBE], check=True, capture_output=True,
                         text=True)
    return float(out.stdout.strip().splitlines()[-1])


def figures(rows: list[dict[str, Any]], scene: Scenario, out: Path) -> list[str]:
    os.environ.setdefault("MPLBACKEND", "Agg")
    from matplotlib.figure import Figure

    from flypath.plotting.routes import plot_routes

    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax, bx = fig.subplots(1, 2)
    groups = [("true", "true footprints", "tab:green"), ("paper", "paper's reduction",
                                                         "tab:red")]
    for k, (fp, label, color) in enumerate(groups):
        for i, a in enumerate(ANGLES):
            r = [x for x in rows if x["footprints"] == fp and x["angle"] == a
                 and x["scene"].startswith("city") and "ratio" in x]
            xs = i + (k - 0.5) * 0.3 + np.linspace(-0.08, 0.08, max(len(r), 1))[:len(r)]
            ax.scatter(xs, [x["ratio"] for x in r], s=12, color=color,
                       label=label if i == 0 else None)
            sel = [x for x in rows if x["footprints"] == fp and x["angle"] == a
                   and x["scene"].startswith("city")]
            sr = 100 * sum(x["status"] == "solved" and x.get("verified") for x in sel) / len(sel)
            bx.bar(i + (k - 0.5) * 0.35, sr, width=0.35, color=color,
                   label=label if i == 0 else None)
    for a in (ax, bx):
        a.set_xticks(range(len(ANGLES)), [f"{g:g} deg" for g in ANGLES])
    ax.axhline(1.02, color="0.4", linestyle="--", linewidth=0.8)
    ax.set_ylabel("route length / true-footprint lower bound")
    ax.set_title("length (each dot a city)")
    bx.set_ylabel("SR (%): verified routes on the true footprints")
    bx.set_ylim(0, 105)
    bx.set_title("success rate")
    ax.legend(fontsize=8)
    fig.suptitle("flyable on turned 1 km districts: true footprints against the paper's "
                 "reduction")
    fig.savefig(out / "footprints.png", dpi=110)
    made = ["footprints.png"]
    fig = Figure(figsize=(13, 6.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax_, fp in zip(axes, ("true", "paper"), strict=True):
        try:
            shown = scene.with_footprints(fp)
        except ScenarioError:
            ax_.set_title(f"{fp} footprints: the start or goal is swallowed")
            continue
        res = make_planner(DEFAULT_PLANNER).solve(Problem.from_scenario(shown), rng=0)
        length = float(bezier.arc_length(res.segments).sum()) if res.success else math.nan
        plot_routes(shown, [(f"flyable, {fp} footprints", res.segments)], ax_,
                    colors=["tab:blue"])
        ax_.set_title(f"{fp} footprints: " + (f"{length:.0f} m" if res.success
                                              else f"no route ({res.status.value})"))
    fig.suptitle(f"{scene.name}: planned on the true footprints (left) and on the paper's "
                 "bounding rectangles and circles (right, true outlines dashed)")
    fig.savefig(out / "route-geojson.png", dpi=110)
    made.append("route-geojson.png")
    return made


def _stat(v: list[float], fmt: str) -> str:
    if not v:
        return "–"
    a = np.asarray(v)
    return f"{np.median(a):{fmt}} (max {a.max():{fmt}})"


def summary(rows: list[dict[str, Any]], cost: list[dict[str, Any]], mem: float, wall: float,
            seeds: int, made: list[str]) -> str:
    lines = [
        "# True footprints against the paper's reduction",
        "",
        f"`python benchmarks/true_footprints.py --seeds {seeds}` on {platform.machine()} "
        f"({os.cpu_count()} cores), Python {sys.version.split()[0]}; {wall:.0f} s. Rows: "
        "`runs.csv` (districts), `cost.csv` (per-iteration cost). Default planner "
        f"`{DEFAULT_PLANNER}`, seed 0, default budget; lengths divided by the true-footprint "
        "lower bound (visibility graph on the footprints offset by the margin, "
        "`flypath shortest`); every route verified on the true footprints with the margin "
        "(dense resampling).",
        "",
        "## Turned districts",
        "",
        "| scenes | footprints | SR (verified) | invalid (start/goal swallowed) | length / "
        "bound: median (max) | min clearance (m) | median ms |",
        "|---|---|---|---|---|---|---|",
    ]
    groups = [(f"{a:g} deg, {seeds} cities", lambda r, a=a: r["scene"].startswith("city")
               and r["angle"] == a) for a in ANGLES]
    groups.append(("GeoJSON district (imported)", lambda r: r["scene"].startswith("geojson")))
    for label, pick in groups:
        for fp in ("true", "paper"):
            sel = [r for r in rows if pick(r) and r["footprints"] == fp]
            ok = [r for r in sel if r["status"] == "solved" and r.get("verified")]
            lines.append(
                f"| {label} | {fp} | {len(ok)}/{len(sel)} "
                f"| {sum(r['status'] == 'invalid' for r in sel)} "
                f"| {_stat([r['ratio'] for r in ok], '.4f')} "
                f"| {min((r['min_clearance_m'] for r in ok), default=math.nan):.3f} "
                f"| {np.median([r['ms'] for r in sel if 'ms' in r] or [math.nan]):.0f} |")
    true30 = [r["ms"] for r in rows if r["footprints"] == "true" and r["angle"] == 30
              and r["scene"].startswith("city")]
    worst = max((r["ratio"] for r in rows if r["footprints"] == "true" and "ratio" in r),
                default=math.nan)
    lines += [
        "",
        f"Worst true-footprint ratio over all {sum(r['footprints'] == 'true' for r in rows)} "
        f"scenes: **{worst:.4f}**. flyable on the 1 km 30-degree cities: median "
        f"**{np.median(true30):.0f} ms** (max {max(true30):.0f} ms); a process planning five "
        f"of them peaks at **{mem:.0f} MB** resident.",
        "",
        "## What polygons cost",
        "",
        "The same 44 places and sizes on the paper's 100 m map: turned 4-12-gons against "
        "axis-aligned rectangles; 2000 iterations per run, seeds alternating between the "
        "scenes in one process.",
        "",
        "| planner | rectangles: us / iteration (median) | polygons: us / iteration | ratio |",
        "|---|---|---|---|",
    ]
    for planner in ("bezier-rrt", "rrt"):
        r = np.median([c["us_per_iteration"] for c in cost if c["planner"] == planner
                       and c["scene"] == "rectangles"])
        p = np.median([c["us_per_iteration"] for c in cost if c["planner"] == planner
                       and c["scene"] == "polygons"])
        lines.append(f"| {planner} | {r:.1f} | {p:.1f} | {p / r:.2f} |")
    lines += ["", "## Figures", ""] + [f"![{m}]({m})" for m in made] + [""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="cities per angle (default 20)")
    ap.add_argument("--cost-seeds", type=int, default=20)
    ap.add_argument("--out", default="docs/results/true-footprints")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = part_districts(args.seeds, out)
    cost = part_cost(args.cost_seeds)
    mem = peak_memory_mb()
    wall = time.perf_counter() - t0
    for name, data in (("runs.csv", rows), ("cost.csv", cost)):
        keys = list(dict.fromkeys(k for r in data for k in r))
        with open(out / name, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(data)
    _, example = district_geojson(out)
    made = figures(rows, example, out)
    text = summary(rows, cost, mem, wall, args.seeds, made)
    (out / "summary.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
