"""flyable's default inflation: repair rounds, time and length side by side, one run.

    python benchmarks/default_inflation.py --out docs/results/default-inflation

``flyable`` searches around every obstacle offset by the safety margin plus an extra
*inflation*, then grows the obstacles whose corners collide, round by round (docs/city-scale.md).
This runs the default planner as ``flypath plan`` does (the default vehicle, its curvature rate
and clearance) with each default inflation of ``--inflations`` on:

* **bundled**: the five bundled scenes (low, medium, high, irregular, popup);
* **random**: ``flypath generate --density high`` scenes (100 m, 44 obstacles), ``--seeds``;
* **real maps**: the two Moving AI street maps of ``benchmarks/data/realmaps`` (Boston,
  London, imported at 2 m cells) and their ``--maps`` (10) longest official problems each;
* **cities**: ``flypath generate city --size S`` for each size of ``--sizes``, ``--seeds``,
  each query on the city's kept mesh (:meth:`flypath.city.City.keep_mesh`, built for that
  inflation; the build is not timed), the process's corner angles forgotten first (as a
  process's first query).

For each, the first route (``flyable`` is anytime: ``flypath plan`` goes on shortening it):
found, verified on the exact geometry (``verify_path``), the repair rounds, the wall time and
the length. Writes ``runs.csv`` and ``summary.md`` (per group and inflation: found
and verified, median time and rounds, and the length against the first inflation's over the
problems both found).
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import real_maps as rm  # benchmarks/ on the path (run as a script)
from _runs import write_runs
from tqdm import tqdm

from flypath.checking import verify_path
from flypath.city import City
from flypath.geometry import bezier
from flypath.geometry.corners import forget_unit_sharpness
from flypath.planners import Budget, make_planner
from flypath.planners.base import DEFAULT_MAX_ITER
from flypath.planners.flyable import FlyableOptions
from flypath.world import Scenario, bundled_scenario, bundled_scenario_names
from flypath.world.generate import generate_city, generate_scene


def _row(res: Any, dt: float, world: Any) -> dict[str, Any]:
    row: dict[str, Any] = {"s": dt, "found": bool(res.success),
                           "rounds": res.stats.get("rounds", res.iterations)}
    if res.success:
        row["verified"] = bool(verify_path(world, res.segments).ok)
        row["length_m"] = float(bezier.arc_length(res.segments).sum())
    return row


def _small(name: str, sc: Scenario, x: float) -> dict[str, Any]:
    problem = rm.planned_problem(sc)  # as flypath plan solves it
    planner = make_planner("flyable", inflation=x)
    forget_unit_sharpness()
    t = time.perf_counter()
    res = planner.solve(problem, budget=Budget(max_iter=DEFAULT_MAX_ITER, stop_at_first=True),
                        rng=0)
    return {"scene": name, **_row(res, time.perf_counter() - t, problem.world)}


def _city(name: str, sc: Scenario, x: float) -> dict[str, Any]:
    city = City(sc, options=FlyableOptions(inflation=x))
    city.keep_mesh()
    forget_unit_sharpness()
    t = time.perf_counter()
    res = city.route(sc.start, sc.goal)
    return {"scene": name, **_row(res, time.perf_counter() - t, sc.world())}


def _scenes(args: argparse.Namespace) -> list[tuple[str, str, Scenario, bool]]:
    """(group, name, scenario, is a city)."""
    out = [("bundled", n, bundled_scenario(n), False) for n in bundled_scenario_names()]
    out += [("random", f"high-{s}", generate_scene("high", seed=s), False) for s in args.seeds]
    for m in rm.MAPS:
        out += [("real maps", f"{m}-{k}", sc, False)
                for k, (_, sc) in enumerate(rm.map_scenes(m, args.maps))]
    for size in args.sizes:
        out += [(f"cities {size / 1000:g} km", f"city-{size}-{s}", generate_city(size=size, seed=s),
                 True) for s in args.seeds]
    return out


def _summary(rows: list[dict[str, Any]], xs: list[float], cmd: str) -> list[str]:
    lines = [f"# flyable's default inflation ({platform.node()}, {time.strftime('%Y-%m-%d')})",
             "", f"`{cmd}`", "",
             "Per group and inflation (m beyond the safety margin): found / verified of the "
             "problems, median wall time (cities: the query on the kept mesh) and repair "
             f"rounds, total length over the {xs[0]:g} m inflation's on the problems both found, "
             "and the largest problem-by-problem length ratio.", "",
             "| group | problems | inflation | found / verified | time (median) | rounds | "
             f"length / {xs[0]:g} m's | worst |", "|---|---:|---:|---|---:|---:|---:|---:|"]
    groups = list(dict.fromkeys(r["group"] for r in rows))
    for g in groups:
        ref = {r["scene"]: r for r in rows if r["group"] == g and r["inflation"] == xs[0]}
        for x in xs:
            rs = [r for r in rows if r["group"] == g and r["inflation"] == x]
            both = [r for r in rs if r.get("length_m") and ref[r["scene"]].get("length_m")]
            tot = sum(r["length_m"] for r in both) / sum(ref[r["scene"]]["length_m"]
                                                          for r in both) if both else float("nan")
            worst = max((r["length_m"] / ref[r["scene"]]["length_m"] for r in both),
                        default=float("nan"))
            found = sum(r["found"] for r in rs)
            ver = sum(bool(r.get("verified")) for r in rs)
            lines.append(f"| {g} | {len(rs)} | {x:g} | {found} / {ver} | "
                         f"{np.median([r['s'] for r in rs]):.3g} s | "
                         f"{np.median([r['rounds'] for r in rs]):.0f} | {tot:.4f} | {worst:.4f} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--inflations", type=float, nargs="+", default=[0.3, 0.6, 1.0, 1.5])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--sizes", type=int, nargs="*", default=[1000, 2000])
    ap.add_argument("--maps", type=int, default=10, help="longest problems per real map")
    ap.add_argument("--out", type=Path, default=Path("docs/results/default-inflation"))
    args = ap.parse_args()
    scenes = _scenes(args)
    # compiled kernels loaded before anything is timed
    warm = generate_city(size=800, seed=99)
    City(warm).route(warm.start, warm.goal)
    _small("warm", bundled_scenario("high"), args.inflations[0])
    rows = []
    for group, name, sc, is_city in tqdm(scenes, desc="scenes", unit="scene"):
        for x in args.inflations:
            row = (_city if is_city else _small)(name, sc, x)
            rows.append({"group": group, "inflation": x, **row})
    write_runs(args.out, rows)
    cmd = "python benchmarks/default_inflation.py " + " ".join(
        f"--{k.replace('_', '-')} {' '.join(map(str, v)) if isinstance(v, list) else v}"
        for k, v in vars(args).items())
    (args.out / "summary.md").write_text("\n".join(_summary(rows, args.inflations, cmd)) + "\n")
    print("\n".join(_summary(rows, args.inflations, cmd)))


if __name__ == "__main__":
    main()
