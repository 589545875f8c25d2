"""Tours: 50 stops, 3 drones, a range that forces several sorties each (issue 19, item 1).

    python benchmarks/tours.py --out docs/results/tours.md

On the 1 km generated city (``flypath generate city --size 1000 --seed 0``), the depot at the
street point nearest the centre (on a 2 m grid, at least 6 m from every building) and 50 stops
in the streets (uniform in the map less 10 m, at least 4 m from every building), flown by the
``delivery-quad`` preset with a 30 s hover at each stop:

1. **Costs.** The 51 x 51 matrix of certified flyable routes and their jerk-limited flight
   times (:meth:`flypath.city.City.matrix`, 2 550 routes), kept in ``tours-matrix.json``
   beside the report and reused when its points are these.
2. **Solvers, same costs.** The nearest-neighbour-and-split baseline; PyVRP (the library's
   :func:`flypath.tour.plan_tours`, from the baseline's sorties) at several time limits; and
   OR-Tools' routing solver (guided local search, the same sortie model: one vehicle per
   sortie, the range as a dimension) at the same limits, for the choice of solver. Range form
   (``--range-m``) and battery form (``--battery``).
3. **Legs.** Every leg of the PyVRP and baseline tours re-planned and verified on exact
   geometry (:func:`flypath.tour.plan_legs`); the figure.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from flypath.city import City, Matrix
from flypath.tour import (
    Costs,
    SortieLimit,
    TourPlan,
    battery_limit,
    check_costs,
    nearest_neighbour,
    plan_legs,
    plan_tours,
    range_limit,
    schedule,
    summary_markdown,
    summary_rows,
)
from flypath.vehicle import get_vehicle
from flypath.world.generate import generate_city


class _Memo:
    """The city's ``route`` and ``flight_time`` remembered per leg: the four tours share most
    of their legs, and a leg is the same route whichever tour asks (the matrix query's
    generator)."""

    def __init__(self, city: City) -> None:
        self.city, self.world = city, city.world
        self.routes: dict[tuple[float, ...], Any] = {}
        self.times: dict[bytes, float] = {}

    def route(self, a: Any, b: Any, *, rng: Any) -> Any:
        key = (*np.asarray(a, dtype=float).tolist(), *np.asarray(b, dtype=float).tolist())
        if key not in self.routes:
            self.routes[key] = self.city.route(a, b, rng=rng)
        return self.routes[key]

    def flight_time(self, segs: Any) -> float:
        k = np.asarray(segs, dtype=float).tobytes()
        if k not in self.times:
            self.times[k] = self.city.flight_time(segs)
        return self.times[k]


STOP_CLEARANCE_M = 4.0
DEPOT_CLEARANCE_M = 6.0


def street_points(city: City, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniform in the map less 10 m, at least :data:`STOP_CLEARANCE_M` from every
    obstacle (drawn 200 at a time)."""
    world = city.world
    pts = np.zeros((0, 2))
    while pts.shape[0] < n:
        cand = rng.uniform(np.asarray(world.lo) + 10.0, np.asarray(world.hi) - 10.0,
                           size=(200, 2))
        d = city.shapes.distances(cand).min(axis=1)
        pts = np.vstack([pts, cand[d >= STOP_CLEARANCE_M]])
    return pts[:n]


def depot_point(city: City) -> np.ndarray:
    """The point of a 2 m grid nearest the map's centre at least :data:`DEPOT_CLEARANCE_M`
    from every obstacle."""
    mid = (np.asarray(city.world.lo) + np.asarray(city.world.hi)) / 2
    ax = np.arange(-100.0, 100.0 + 1e-9, 2.0)
    g = np.stack(np.meshgrid(mid[0] + ax, mid[1] + ax), -1).reshape(-1, 2)
    ok = g[city.shapes.distances(g).min(axis=1) >= DEPOT_CLEARANCE_M]
    return ok[int(np.argmin(np.hypot(*(ok - mid).T)))]


def read_matrix(path: Path) -> Matrix:
    """A matrix JSON file (:data:`flypath.city.MATRIX_FORMAT`) back as a Matrix."""
    doc = json.loads(path.read_text())

    def grid(key: str) -> np.ndarray:
        return np.array([[math.nan if v is None else v for v in row] for row in doc[key]],
                        dtype=float)

    return Matrix(np.array(doc["points"], dtype=float), tuple(doc["ids"]), grid("length_m"),
                  grid("time_s"), np.array(doc["status"]).astype(str),
                  np.array(doc["iterations"], dtype=np.int64), float(doc.get("wall_s", 0.0)),
                  str(doc.get("where", "local")))


def solve_ortools(costs: Costs, limit: SortieLimit, *, service_s: float, time_limit_s: float,
                  vehicles: int) -> tuple[list[list[int]], float]:
    """OR-Tools' routing solver on the same sortie model: ``vehicles`` vehicles (sorties) from
    and to the depot, arc cost the flight time (ms), a dimension of the budget (mm or mJ; a
    stop's hover added on the arcs leaving it) with the budget as each vehicle's capacity;
    PATH_CHEAPEST_ARC then guided local search for ``time_limit_s``."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    use = check_costs(costs, limit, service_s)
    n = costs.n_stops + 1
    big = 1 << 40
    cost = np.where(np.isfinite(costs.time_s), np.rint(costs.time_s * 1000), big).astype(int)
    hover = limit.stop_use(service_s)
    dim = use + np.where(np.arange(n) > 0, hover, 0.0)[:, None]
    dim = np.where(np.isfinite(dim), np.ceil(dim * 1000), big).astype(int)
    np.fill_diagonal(cost, 0)
    np.fill_diagonal(dim, 0)
    cost_l, dim_l = cost.tolist(), dim.tolist()
    manager = pywrapcp.RoutingIndexManager(n, vehicles, 0)
    routing = pywrapcp.RoutingModel(manager)

    def arc(i: int, j: int) -> int:
        return int(cost_l[manager.IndexToNode(i)][manager.IndexToNode(j)])

    def spend(i: int, j: int) -> int:
        return int(dim_l[manager.IndexToNode(i)][manager.IndexToNode(j)])

    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitCallback(arc))
    routing.AddDimension(routing.RegisterTransitCallback(spend), 0,
                         int(math.floor(limit.budget * 1000)), True, "budget")
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = \
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(time_limit_s * 1000))
    t0 = time.perf_counter()
    sol = routing.SolveWithParameters(params)
    wall = time.perf_counter() - t0
    if sol is None:
        return [], wall
    routes = []
    for v in range(vehicles):
        idx = routing.Start(v)
        r = []
        idx = sol.Value(routing.NextVar(idx))
        while not routing.IsEnd(idx):
            r.append(manager.IndexToNode(idx))
            idx = sol.Value(routing.NextVar(idx))
        if r:
            routes.append(r)
    return routes, wall


def replace_unreachable(city: City, m: Matrix, cand: np.ndarray, seed: int
                        ) -> tuple[Matrix, list[tuple[str, list[float], str, str]]]:
    """Stops with no route from or to the depot (``flypath tour`` would refuse them: exit 1)
    replaced by the next candidates of the draw that are not stops yet, their rows and columns
    planned as :meth:`City.matrix` plans them (the same pair seeds), until every stop has
    both. Returns the matrix and what was replaced (id, point, statuses out and back)."""
    from flypath.city import pair_seed

    replaced = []
    n = len(m)
    while True:
        bad = [k for k in range(1, n) if not (math.isfinite(m.length_m[0, k])
                                             and math.isfinite(m.length_m[k, 0]))]
        if not bad:
            return m, replaced
        pts, ln, tm = m.points.copy(), m.length_m.copy(), m.time_s.copy()
        st, it = m.status.astype(object), m.iterations.copy()
        pl = m.plan_s.copy() if m.plan_s is not None else np.zeros((n, n))
        used = {tuple(p) for p in pts.tolist()}
        spare = [p for p in cand.tolist() if tuple(p) not in used]
        for k in bad:
            replaced.append((m.ids[k], pts[k].tolist(), str(m.status[0, k]), str(m.status[k, 0])))
            pts[k] = spare.pop(0)
        cells = sorted({(i, k) for k in bad for i in range(n) if i != k}
                       | {(k, i) for k in bad for i in range(n) if i != k})
        t0 = time.perf_counter()
        for i, j in tqdm(cells, desc="replaced stops' routes", unit="route"):
            ln[i, j], tm[i, j], st[i, j], it[i, j], pl[i, j] = city.query(
                pts[i], pts[j], pair_seed(seed, i, j))
        m = Matrix(pts, m.ids, ln, tm, st.astype(str), it, m.wall_s + time.perf_counter() - t0,
                   m.where, pl)


def total_of(routes: list[list[int]], costs: Costs) -> float:
    return float(sum(costs.time_s[np.array([0, *r]), np.array([*r, 0])].sum() for r in routes))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stops", type=int, default=50)
    ap.add_argument("--drones", type=int, default=3)
    ap.add_argument("--range-m", type=float, default=None,
                    help="default: the shortest 100 m multiple above 1.1x the longest round trip")
    ap.add_argument("--battery", type=float, default=None,
                    help="Wh (default: 1.1x the most energy-hungry round trip, 20 %% reserve, "
                         "rounded up)")
    ap.add_argument("--service-s", type=float, default=30.0)
    ap.add_argument("--swap-s", type=float, default=120.0)
    ap.add_argument("--limits", default="1,5,30", help="solver time limits (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/results/tours.md")
    ap.add_argument("--figure", default="docs/results/figures/tours.png")
    ap.add_argument("--matrix", default=None,
                    help="the cost matrix cache (default: tours-matrix.json beside --out)")
    ap.add_argument("--no-ortools", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    cache = Path(args.matrix) if args.matrix else out.with_name("tours-matrix.json")
    limits_s = [float(x) for x in args.limits.split(",")]

    scenario = generate_city(1000.0, seed=0)
    vehicle = get_vehicle("delivery-quad")
    city = City(scenario, vehicle)
    cand = street_points(city, args.stops + 20, np.random.default_rng(args.seed))
    stops = cand[:args.stops]  # the first draws; the rest replace stops the depot cannot reach
    depot = depot_point(city)
    points = np.vstack([depot, stops])
    ids = ["depot", *(f"s{k + 1:02d}" for k in range(args.stops))]

    # 1. costs
    m = read_matrix(cache) if cache.exists() else None
    known = {tuple(p) for p in cand.tolist()}
    if m is not None and (m.points.shape != points.shape or not np.array_equal(m.points[0], depot)
                          or any(tuple(p) not in known for p in m.points[1:].tolist())):
        m = None
    if m is None:
        bar = tqdm(total=len(points) * (len(points) - 1), desc="route matrix", unit="route")
        m = city.matrix(points, ids, seed=args.seed, progress=bar.update)
        bar.close()
        m.write(cache, scenario=scenario.name, vehicle=vehicle.name, seed=args.seed,
                planner="flyable", wall_s=m.wall_s, where=m.where)
        matrix_note = f"computed in this run: {m.wall_s:.0f} s"
    else:
        matrix_note = f"read from {cache.name} ({m.where}: {m.wall_s:.0f} s wall)"
    m, replaced = replace_unreachable(city, m, cand, args.seed)
    if replaced:
        m = Matrix(m.points, tuple(ids), m.length_m, m.time_s, m.status, m.iterations,
                   m.wall_s, m.where, m.plan_s)
        m.write(cache, scenario=scenario.name, vehicle=vehicle.name, seed=args.seed,
                planner="flyable", wall_s=m.wall_s, where=m.where)
    points = m.points
    stops = points[1:]
    with open(out.with_name("tours-stops.csv"), "w") as fh:  # for flypath tour --stops
        fh.write("id,x,y\n" + "".join(f"{i},{x!r},{y!r}\n" for i, (x, y)
                                      in zip(ids[1:], stops.tolist(), strict=True)))

    costs = Costs.from_matrix(m)
    round_trip = costs.length_m[0, 1:] + costs.length_m[1:, 0]
    missing = int(((m.status != "solved") & (m.status != "same_point")).sum())
    line = np.hypot(*(costs.points[:, None] - costs.points[None]).transpose(2, 0, 1))
    off = ~np.eye(len(points), dtype=bool)
    ok = off & np.isfinite(costs.length_m)
    ratio = costs.length_m[ok] / line[ok]
    detour, detour_max = float(ratio.mean()), float(ratio.max())
    range_m = args.range_m or 100.0 * math.ceil(1.1 * float(round_trip.max()) / 100.0)
    rlimit = range_limit(range_m)
    unit = battery_limit(vehicle, 1.0, 0.2)  # the power model's figures
    need = float((costs.time_s[0, 1:] + costs.time_s[1:, 0]).max()) * unit.flight_w \
        + args.service_s * unit.hover_w  # J: the most energy-hungry round trip
    battery = args.battery or float(math.ceil(1.1 * need / 3600.0 / 0.8))
    blimit = battery_limit(vehicle, battery, 0.2)

    # 2. solvers on the same costs
    runs: list[dict[str, Any]] = []
    plans: dict[str, tuple[TourPlan, TourPlan]] = {}
    for form, limit in (("range", rlimit), ("battery", blimit)):
        t0 = time.perf_counter()
        base = nearest_neighbour(costs, limit, service_s=args.service_s)
        wall = time.perf_counter() - t0
        spans = schedule(base, costs, limit, drones=args.drones, service_s=args.service_s,
                         swap_s=args.swap_s)
        runs.append({"form": form, "solver": "nearest-neighbour", "limit_s": "",
                     "total_s": total_of(base, costs), "sorties": len(base), "wall_s": wall,
                     "makespan_s": max(s.end_s for s in spans)})
        for t in tqdm(limits_s, desc=f"PyVRP ({form})"):
            plan, bplan = plan_tours(costs, limit, drones=args.drones, service_s=args.service_s,
                                     swap_s=args.swap_s, seed=args.seed, time_limit_s=t)
            runs.append({"form": form, "solver": "PyVRP", "limit_s": t,
                         "total_s": plan.total_flight_s, "sorties": len(plan.sorties),
                         "wall_s": plan.solve_s, "makespan_s": plan.makespan_s,
                         "iterations": plan.stats.get("iterations")})
            plans[form] = (plan, bplan)
        if not args.no_ortools:
            try:
                import ortools  # noqa: F401
            except ImportError:
                args.no_ortools = True
        if not args.no_ortools:
            for t in tqdm(limits_s, desc=f"OR-Tools ({form})"):
                routes, wall = solve_ortools(costs, limit, service_s=args.service_s,
                                             time_limit_s=t, vehicles=2 * len(base) + 2)
                ok = sorted(k for r in routes for k in r) == list(range(1, costs.n_stops + 1))
                runs.append({"form": form, "solver": "OR-Tools GLS", "limit_s": t,
                             "total_s": total_of(routes, costs) if ok else math.nan,
                             "sorties": len(routes), "wall_s": wall})

    # 3. legs, verified; makespans
    plan, base = plans["range"]
    memo = _Memo(city)
    legs: dict[str, dict[tuple[int, int], Any]] = {}
    n_legs = 0
    worst = math.inf
    for name, p in (("pyvrp", plan), ("baseline", base)):
        legs[name] = {}
        for s in tqdm(p.sorties, desc=f"legs ({name})"):
            ls = plan_legs(memo, costs, s, seed=args.seed)
            legs[name][(s.drone, s.index)] = ls
            n_legs += len(ls)
            worst = min(worst, min(leg.verification.min_clearance_m for leg in ls))
            for leg in ls:
                assert leg.length_m == costs.length_m[leg.frm, leg.to]
                assert leg.time_s == costs.time_s[leg.frm, leg.to]
    bp, bb = plans["battery"]
    for p in (bp, bb):
        for s in tqdm(p.sorties, desc="legs (battery)"):
            ls = plan_legs(memo, costs, s, seed=args.seed)
            n_legs += len(ls)
            worst = min(worst, min(leg.verification.min_clearance_m for leg in ls))
    per_drone = [len(plan.of_drone(d)) for d in range(args.drones)]

    from flypath.plotting.tour import tour_figure

    fig = tour_figure(scenario, plan, legs["pyvrp"], costs, world=city.world, baseline=base,
                      baseline_legs=legs["baseline"])
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure, dpi=110)

    # report
    def row(r: dict[str, Any]) -> str:
        lim = f"{r['limit_s']:g} s" if r["limit_s"] != "" else "-"
        base_total = next(x["total_s"] for x in runs if x["form"] == r["form"]
                          and x["solver"] == "nearest-neighbour")
        gain = 100 * (1 - r["total_s"] / base_total) if math.isfinite(r["total_s"]) else math.nan
        ms = f"{r['makespan_s']:.0f}" if "makespan_s" in r else ""
        return (f"| {r['form']} | {r['solver']} | {lim} | {r['total_s']:.1f} | {gain:.1f} % | "
                f"{r['sorties']} | {ms} | {r['wall_s']:.2f} |")

    lines = [
        f"# Tours: {args.stops} stops, {args.drones} drones, several sorties each (issue 19, "
        f"item 1)", "",
        f"Written by `python benchmarks/tours.py --out {out}` (docs/tours.md); "
        f"{platform.machine()}, {os.cpu_count()} cores, shared with other benchmarks while it "
        f"ran (the solver times are wall times under that load).", "",
        f"- Scene: `flypath generate city --size 1000 --seed 0` ({len(scenario.obstacles)} "
        f"buildings, safety margin {city.world.margin:g} m); vehicle `delivery-quad` "
        f"(5 m/s, jerk 4 m/s³: every leg from rest to rest).",
        f"- Depot {depot.tolist()}; {args.stops} stops drawn with seed {args.seed} (at least "
        f"{STOP_CLEARANCE_M:g} m from every building; in tours-stops.csv); "
        f"{args.service_s:g} s hover per stop; "
        f"{args.swap_s:g} s battery swap; {args.drones} drones.",
        f"- Costs: the {len(points)} x {len(points)} matrix of certified flyable routes and "
        f"flight times, "
        f"{m.solved} routes, {matrix_note}. Longest round trip from the depot "
        f"{round_trip.max():.0f} m; the routes are {detour:.3f}x the straight line on "
        f"average (at most {detour_max:.2f}x). {missing} of the "
        f"{len(points) * (len(points) - 1)} pairs have no route (`flyable` gave up after "
        f"its iteration budget: infinite cost, never used)." + (
            " Stops with no route from or to the depot, which `flypath tour` refuses (exit 1), "
            "were replaced by the next points of the draw: " + "; ".join(
                f"{i} at ({p[0]:.1f}, {p[1]:.1f}), {a} out, {b} back" for i, p, a, b
                in replaced) + "." if replaced else ""),
        f"- Range form: `--range-m {range_m:g}` (1.1x the longest round trip, rounded up). "
        f"Battery form: `--battery {battery:g}` (1.1x the most energy-hungry round trip, "
        f"rounded up): {blimit.describe()} "
        f"(docs/tours.md: estimated power).", "",
        "Total flight time of all sorties (the objective; hovers and swaps not in it), on the "
        "same costs:", "",
        "| form | solver | time limit | total flight (s) | below baseline | sorties | "
        "makespan (s) | solver wall (s) |",
        "|---|---|---|---|---|---|---|---|",
        *[row(r) for r in runs], "",
        f"PyVRP {plan.stats.get('pyvrp')}, {plan.stats.get('iterations')} iterations in the "
        f"{limits_s[-1]:g} s run. The makespan is when the last drone is back (sorties longest "
        f"first to the first free drone, a swap between two of a drone's sorties); the "
        f"objective does not include it. OR-Tools' sorties are scored on the same costs "
        f"(their makespan is not computed).", "",
        f"Every leg verified on exact geometry (`verify_path`, 2000 samples per segment): "
        f"{n_legs} legs of the four tours above (range and battery, PyVRP's {limits_s[-1]:g} s "
        f"run and the baseline), all re-planned as the matrix's queries (the same lengths, "
        f"bit for bit), none colliding; smallest clearance {worst:.2f} m to the buildings "
        f"(margin {city.world.margin:g} m).", "",
        f"Sorties per drone (range form, PyVRP): {per_drone}.", "",
        "## PyVRP's sorties (range form)", "",
        summary_markdown(summary_rows(plan, costs)),
        "## The baseline's sorties (range form)", "",
        summary_markdown(summary_rows(base, costs)),
        f"![tours](figures/{Path(args.figure).name})", "",
    ]
    out.write_text("\n".join(lines))
    print(f"wrote {out}, {args.figure}: range {range_m:g} m, PyVRP {plan.total_flight_s:.1f} s "
          f"vs baseline {base.total_flight_s:.1f} s, sorties per drone {per_drone}, "
          f"{n_legs} legs verified")
    return 0


if __name__ == "__main__":
    sys.exit(main())
