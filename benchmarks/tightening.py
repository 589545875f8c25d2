"""flyable's tightening: the first route with and without it, side by side, one run.

    python benchmarks/tightening.py --out docs/results/tightening

After the repair rounds certify a route, ``flyable`` pulls its polyline's vertices in towards
the obstacles they wrap where the corners' curves keep more room than they need
(``FlyableOptions(tighten=True)``, the default; docs/house-planners.md). This runs the default
planner as ``flypath plan`` does (the default vehicle, its curvature rate and clearance), with
``tighten=False`` and ``tighten=True``, on the scenes of ``benchmarks/default_inflation.py``:
the five bundled scenes, ``--seeds`` random high-density scenes, the ``--maps`` longest
official problems of each of the two real street maps, and ``--seeds`` generated cities of
each size in ``--sizes`` (each query on the city's kept mesh, the build not timed; the
process's corner angles forgotten before every query).

For each: the first route found, verified on the exact geometry, its wall time, its length and
its flight time (the jerk-limited speed profile of the default vehicle, as ``flypath plan``
reports it). Writes ``runs.csv`` and ``summary.md`` (per group: found and verified, median
time, total length and flight time with tightening over those without on the problems both
found, and the problem-by-problem extremes).
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path
from typing import Any

import default_inflation as di  # benchmarks/ on the path (run as a script)
import numpy as np
import real_maps as rm
from _runs import write_runs
from tqdm import tqdm

from flypath.city import City
from flypath.geometry.corners import forget_unit_sharpness
from flypath.planners import Budget, make_planner
from flypath.planners.base import DEFAULT_MAX_ITER
from flypath.planners.flyable import FlyableOptions
from flypath.trajectory import SpeedLimits, speed_profile
from flypath.vehicle import load_vehicle
from flypath.world import Scenario
from flypath.world.generate import generate_city

LIMITS = SpeedLimits.for_vehicle(load_vehicle(None))


def _one(sc: Scenario, is_city: bool, tighten: bool) -> dict[str, Any]:
    if is_city:
        city = City(sc, options=FlyableOptions(tighten=tighten))
        city.keep_mesh()
        forget_unit_sharpness()
        t = time.perf_counter()
        res = city.route(sc.start, sc.goal)
        world = sc.world()
    else:
        problem = rm.planned_problem(sc)  # as flypath plan solves it
        planner = make_planner("flyable", tighten=tighten)
        forget_unit_sharpness()
        t = time.perf_counter()
        res = planner.solve(problem, budget=Budget(max_iter=DEFAULT_MAX_ITER,
                                                   stop_at_first=True), rng=0)
        world = problem.world
    row = di._row(res, time.perf_counter() - t, world)
    if res.success:
        row["flight_s"] = float(speed_profile(res.segments, LIMITS).duration_s)
    return row


def _ratios(on: list[dict[str, Any]], off: dict[str, dict[str, Any]], key: str
            ) -> tuple[float, float, float]:
    """Total over the problems both found (on / off), and the least and largest ratio."""
    both = [r for r in on if r.get(key) and off[r["scene"]].get(key)]
    if not both:
        return (float("nan"),) * 3
    each = [r[key] / off[r["scene"]][key] for r in both]
    return (sum(r[key] for r in both) / sum(off[r["scene"]][key] for r in both),
            min(each), max(each))


def _summary(rows: list[dict[str, Any]], cmd: str) -> list[str]:
    lines = [f"# flyable's tightening ({platform.node()}, {time.strftime('%Y-%m-%d')})", "",
             f"`{cmd}`", "",
             "Per group, without and with tightening: found / verified, median wall time "
             "(cities: the query on the kept mesh); with over without on the problems both "
             "found: total length and flight time (the default vehicle's jerk-limited profile), "
             "and the least and largest problem-by-problem ratio.", "",
             "| group | problems | found / verified (off; on) | time (off; on) | length on / off "
             "(least, largest) | flight time on / off (least, largest) |",
             "|---|---:|---|---|---|---|"]
    for g in dict.fromkeys(r["group"] for r in rows):
        off = [r for r in rows if r["group"] == g and not r["tighten"]]
        on = [r for r in rows if r["group"] == g and r["tighten"]]
        ref = {r["scene"]: r for r in off}

        def fv(rs: list[dict[str, Any]]) -> str:
            return f"{sum(r['found'] for r in rs)} / {sum(bool(r.get('verified')) for r in rs)}"

        length = _ratios(on, ref, "length_m")
        flight = _ratios(on, ref, "flight_s")
        lines.append(f"| {g} | {len(on)} | {fv(off)}; {fv(on)} | "
                     f"{np.median([r['s'] for r in off]):.3g}; "
                     f"{np.median([r['s'] for r in on]):.3g} s | {length[0]:.4f} "
                     f"({length[1]:.4f}, {length[2]:.4f}) | {flight[0]:.4f} "
                     f"({flight[1]:.4f}, {flight[2]:.4f}) |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--sizes", type=int, nargs="*", default=[1000, 2000])
    ap.add_argument("--maps", type=int, default=10, help="longest problems per real map")
    ap.add_argument("--out", type=Path, default=Path("docs/results/tightening"))
    args = ap.parse_args()
    scenes = di._scenes(args)
    # compiled kernels loaded before anything is timed
    warm = generate_city(size=800, seed=99)
    for tighten in (False, True):
        _one(warm, True, tighten)
        _one(scenes[0][2], False, tighten)
    rows = []
    for group, name, sc, is_city in tqdm(scenes, desc="scenes", unit="scene"):
        for tighten in (False, True):
            rows.append({"group": group, "scene": name, "tighten": tighten,
                         **_one(sc, is_city, tighten)})
    write_runs(args.out, rows)
    cmd = "python benchmarks/tightening.py " + " ".join(
        f"--{k.replace('_', '-')} {' '.join(map(str, v)) if isinstance(v, list) else v}"
        for k, v in vars(args).items())
    lines = _summary(rows, cmd)
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
