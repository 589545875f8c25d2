"""``flypath tour``: stops shared among drones of limited range, ordered to minimise the total
flight time on the costs of certified flyable routes (:mod:`flypath.tour`; docs/tours.md)."""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any

from flypath.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_NO_PATH,
    EXIT_OK,
    add_mesh,
    add_scene,
    finite,
    keep_mesh,
    load_scene,
    pair,
    plot_target,
    positive_int,
    printable,
    seed,
    vehicle_from,
)

DEFAULT_OUT = "tour"


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "tour", help="share stops among drones of limited range: sorties of least flight time",
        description="Plan the certified flyable route between the depot and every stop and "
                    "between every two stops, choose the sorties (depot, stops, depot; each "
                    "within the range or battery) that visit every stop once with the least "
                    "total flight time (PyVRP), hand them to the drones, verify every leg on "
                    "exact geometry and write a route file per drone, a mission per sortie, a "
                    "summary and a figure. A nearest-neighbour baseline is solved on the same "
                    "costs and reported beside it. See docs/tours.md.")
    add_scene(p)
    p.add_argument("--depot", required=True, metavar="X,Y", help="the depot (m)")
    p.add_argument("--stops", required=True, metavar="CSV",
                   help="the stops: header x,y or id,x,y, one stop per row (m)")
    p.add_argument("--drones", type=positive_int, required=True, help="number of drones")
    lim = p.add_mutually_exclusive_group(required=True)
    lim.add_argument("--range-m", type=finite("range-m", 0.0), default=None,
                     help="route length one sortie may fly (m)")
    lim.add_argument("--battery", type=finite("battery", 0.0), default=None, metavar="WH",
                     help="battery energy per sortie (Wh), through the vehicle's power model "
                          "(hover and cruise power, docs/tours.md)")
    p.add_argument("--reserve", type=finite("reserve", 0.0, strict=False), default=0.2,
                   help="share of the battery kept in reserve (default 0.2)")
    p.add_argument("--service-s", type=finite("service-s", 0.0, strict=False), default=30.0,
                   help="hover at each stop to drop the parcel (s, default 30)")
    p.add_argument("--swap-s", type=finite("swap-s", 0.0, strict=False), default=120.0,
                   help="battery swap at the depot between a drone's sorties (s, default 120)")
    p.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                   help="the aircraft: a preset, a JSON file, or 'point' (--range-m only); "
                        "default: the default preset")
    p.add_argument("--kappa-max", type=finite("kappa-max", 0.0), default=None,
                   help="curvature limit 1/m (default: the vehicle's)")
    p.add_argument("--objective", choices=("time", "length"), default="time",
                   help="minimise the total flight time (default) or route length")
    p.add_argument("--seed", type=seed, default=0,
                   help="seed of the routes' generators and of the solver (default 0)")
    p.add_argument("--time-limit", type=finite("time-limit", 0.0), default=10.0,
                   help="solver time (s, default 10)")
    p.add_argument("--iterations", type=positive_int, default=None,
                   help="stop the solver after this many iterations too (repeatable results "
                        "for a seed, whatever the machine's speed)")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                   help=f"folder for the route files, missions, summary and figure "
                        f"(default {DEFAULT_OUT})")
    p.add_argument("--origin", default=None, metavar="LAT,LON",
                   help="WGS84 origin of the local metres for the missions (default: the "
                        "scenario's geo.origin; without either no missions are written)")
    p.add_argument("--format", choices=("plan", "wpl", "none"), default="plan",
                   help="mission files: QGroundControl .plan (default), .wpl, or none")
    p.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    p.add_argument("--alt", type=finite("alt", 0.0), default=30.0,
                   help="flight altitude above the depot (m, default 30)")
    p.add_argument("--tolerance", type=finite("tolerance", 0.0), default=0.5,
                   help="how far the missions' waypoints may stray from the routes (m, "
                        "default 0.5)")
    p.add_argument("--plot", type=plot_target, default="tour.png",
                   help="figure in the output folder (default tour.png; 'none' for none)")
    add_mesh(p)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="plan the route matrix on a Dask cluster (docs/matrix.md)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from flypath.city import City
    from flypath.tour import (
        Costs,
        TourError,
        battery_limit,
        check_points,
        plan_legs,
        plan_tours,
        range_limit,
        summary_markdown,
        summary_rows,
        tour_stops,
        write_summary,
    )

    scenario = load_scene(args.scenario, args.footprints)
    depot = np.array(pair(args.depot, "depot"))
    ids, stops = tour_stops(args.stops)
    vehicle = vehicle_from(args, scenario.kappa_max)
    if vehicle is not None and not vehicle.can_hover:
        from flypath.errors import OptionError

        raise OptionError("vehicle", vehicle.name, "a stop is a hover-and-drop: the vehicle "
                                                   "must hover")
    limit = range_limit(args.range_m) if args.range_m is not None else \
        battery_limit(vehicle, args.battery, args.reserve)
    origin = _origin(args, scenario)
    kappa = args.kappa_max if vehicle is None else vehicle.kappa_max
    city = City(scenario, vehicle, kappa_max=kappa)
    keep_mesh(city, args.mesh)
    names = ("depot", *ids)
    points = np.vstack([depot, stops])
    try:
        check_points(city.world, names, points)
        m = city.matrix(points, names, seed=args.seed, scheduler=args.scheduler)
        costs = Costs.from_matrix(m)
        plan, base = plan_tours(costs, limit, drones=args.drones, service_s=args.service_s,
                                objective=args.objective, swap_s=args.swap_s, seed=args.seed,
                                time_limit_s=args.time_limit, max_iterations=args.iterations)
        legs = {(s.drone, s.index): plan_legs(city, costs, s, seed=args.seed)
                for s in plan.sorties}
    except TourError as exc:
        print(f"flypath tour: {printable(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT if exc.bad_input else EXIT_NO_PATH
    os.makedirs(args.out, exist_ok=True)
    written, missions = _write_files(args, scenario, plan, legs, costs, city, vehicle, origin)
    rows = summary_rows(plan, costs)
    gain = 100.0 * (1.0 - plan.total() / base.total()) if base.total() > 0 else 0.0
    unit = "s of flight" if args.objective == "time" else "m"
    head = (f"# Tour: {scenario.name}, {costs.n_stops} stops, {args.drones} drones, "
            f"{limit.describe()}\n\n"
            f"- PyVRP: {len(plan.sorties)} sorties, total {plan.total():.1f} {unit}, "
            f"makespan {plan.makespan_s:.0f} s, solved in {plan.solve_s:.1f} s\n"
            f"- nearest-neighbour baseline: {len(base.sorties)} sorties, total "
            f"{base.total():.1f} {unit}, makespan {base.makespan_s:.0f} s\n")
    write_summary(os.path.join(args.out, "summary.md"), rows, head)
    write_summary(os.path.join(args.out, "summary.csv"), rows)
    if args.plot is not None:
        _write_figure(args, scenario, plan, legs, costs, city)
    who = "point" if vehicle is None else vehicle.name
    print(f"tour: {printable(scenario.name)}, {costs.n_stops} stops, {args.drones} drones "
          f"({printable(who)}), {len(plan.sorties)} sorties, total {plan.total():.1f} {unit} "
          f"({gain:.1f} % below the nearest-neighbour baseline, {base.total():.1f}), makespan "
          f"{plan.makespan_s:.0f} s, every leg verified; wrote {len(written)} route files, "
          f"{missions} missions"
          + ("" if origin is not None or args.format == "none" else
             " (no --origin and no geo in the scene)")
          + f" to {printable(args.out)}")
    print(summary_markdown(rows), end="")
    return EXIT_OK


def _write_files(args: argparse.Namespace, scenario: Any, plan: Any, legs: Any, costs: Any,
                 city: Any, vehicle: Any, origin: Any) -> tuple[list[str], int]:
    """A route file per drone and, with an origin, a mission per sortie: (route files, the
    number of missions)."""
    from flypath.path import write_path
    from flypath.tour import drone_name, drone_record, sortie_mission, sortie_name

    scene_ref = _scene_ref(args.scenario, scenario.name, args.out)
    written = []
    for d in sorted({s.drone for s in plan.sorties}):
        rec = drone_record(plan, d, legs, costs, scenario=scene_ref, vehicle=vehicle,
                           seed=args.seed, kappa_max=city.kappa_max,
                           margin_m=float(city.world.margin))
        path = os.path.join(args.out, f"{drone_name(d)}.json")
        write_path(path, rec)
        written.append(path)
    missions = 0
    if origin is not None and args.format != "none":
        from flypath.mission import write_plan, write_wpl

        for s in plan.sorties:
            _, items = sortie_mission(legs[(s.drone, s.index)], costs, origin, alt=args.alt,
                                      tolerance=args.tolerance, autopilot=args.autopilot,
                                      service_s=args.service_s, limits=city.limits)
            out = os.path.join(args.out, f"{sortie_name(s.drone, s.index)}.{args.format}")
            if args.format == "plan":
                write_plan(items, out, autopilot=args.autopilot, cruise_speed=city.limits.v_max,
                           hover_speed=city.limits.v_max)
            else:
                write_wpl(items, out)
            missions += 1
    return written, missions


def _write_figure(args: argparse.Namespace, scenario: Any, plan: Any, legs: Any, costs: Any,
                  city: Any) -> None:
    """The tour's figure in the output folder."""
    from flypath._files import atomic_open
    from flypath.plotting.tour import tour_figure

    fig = tour_figure(scenario, plan, legs, costs, world=city.world)
    target = os.path.join(args.out, os.path.basename(args.plot))
    fmt = os.path.splitext(target)[1].lstrip(".").lower()
    with atomic_open(target, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=130)


def _origin(args: argparse.Namespace, scenario: Any) -> Any:
    from flypath.world.geo import LocalFrame

    if args.origin:
        return LocalFrame.parse(args.origin)
    geo = scenario.geo or {}
    origin = geo.get("origin") if isinstance(geo, dict) else None
    if isinstance(origin, list | tuple) and len(origin) == 2 and all(
            isinstance(v, int | float) and math.isfinite(v) for v in origin):
        return LocalFrame(float(origin[0]), float(origin[1]))
    return None


def _scene_ref(arg: str | None, name: str, out: str) -> str:
    """What the route files name as their scenario: a bundled scene's name, else the scene
    file's path relative to the output folder (docs/formats.md)."""
    if arg is None or not os.path.exists(arg):
        return name if arg is None else arg
    return os.path.relpath(os.path.abspath(arg), os.path.abspath(out))
