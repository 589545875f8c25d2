"""``flypath fly``: a simulated flight with pop-up obstacles and re-planning."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from flypath._files import atomic_open, atomic_path, atomic_savefig, failed_name
from flypath.cli.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    add_altitude,
    add_outputs,
    add_planner,
    add_problem,
    add_scene,
    at_altitude,
    clearance_text,
    finite,
    json_default,
    load_scene,
    planner_options,
    positive_int,
    printable,
    vehicle_clearance,
    vehicle_from,
)
from flypath.planners import DEFAULT_PLANNER
from flypath.replanning import FlightResult, flight_record, simulate_flight
from flypath.replanning.replanner import DEFAULT_REPLAN_ITERATIONS, DEFAULT_REPLAN_LATENCY_S


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "fly", help="fly a route in simulation, detect pop-up obstacles and re-plan",
        description="Simulated flight at cruise speed; the scenario's events are unknown at "
                    "take-off and detected by range or at their detected_at point; the route is "
                    "re-planned from a point ahead with the same position, heading and "
                    "curvature (docs/replanning.md).")
    add_scene(p, "popup")
    add_planner(p, DEFAULT_PLANNER)
    add_outputs(p, "flight.json", "flight.png")
    p.add_argument("--gif", default=None, help="also write an animation (GIF)")
    p.add_argument("--speed", type=finite("speed", 0.0), default=None,
                   help="cruise speed (m/s, default: the vehicle's v-max)")
    p.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                   help="the aircraft (a preset or a JSON file; default delivery-quad; 'point' "
                        "for the paper's model): its curvature limit, jerk (corner spirals) "
                        "and braking")
    p.add_argument("--sensor-range", type=finite("sensor-range", 0.0), default=15.0,
                   help="detection range (m, default 15)")
    p.add_argument("--replan-iterations", type=positive_int, default=None,
                   help="iteration budget of one re-plan (default "
                        f"{DEFAULT_REPLAN_ITERATIONS}; the flight is the same for a seed)")
    p.add_argument("--replan-time-budget", "--replan-budget", dest="replan_time_budget",
                   type=finite("replan-time-budget", 0.0), default=None, metavar="S",
                   help="wall-clock budget of one re-plan (s) instead of iterations (with "
                        "--replan-iterations: both); the flight then depends on the machine "
                        "and is NOT repeatable")
    p.add_argument("--replan-latency", type=finite("replan-latency", 0.0, strict=False),
                   default=None, metavar="S",
                   help="latency allowance (s): a re-plan starts speed x this + 1 m ahead of "
                        f"the aircraft (default {DEFAULT_REPLAN_LATENCY_S:g}, or the "
                        "--replan-time-budget)")
    p.add_argument("--timings", action="store_true",
                   help="also write the measured latency of each plan (latency_ms) in the "
                        "flight file (which then differs from run to run)")
    add_problem(p, headings=False)
    add_altitude(p)
    p.add_argument("--3d", dest="three_d", action="store_true",
                   help="fly the 3-D route (flypath plan3d: the cruise altitude chosen, the "
                        "climb, the descent planned when it begins from what the sensor has "
                        "seen; --profile taut: the taut profile re-planned at each change "
                        "ahead), checked in 3-D against every pop-up (docs/altitude.md)")
    p.add_argument("--profile", choices=("taut", "ramps"), default=None,
                   help="with --3d, the altitude profile flown: ramps (default: a climb to "
                        "the cruise altitude, the descent planned where it begins) or taut "
                        "(the shortest over the roofs, re-planned at each change ahead)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    scenario = load_scene(args.scenario, args.footprints, args.safety_margin)
    options = planner_options(args, args.planner)
    if args.three_d:
        return _run_3d(args, scenario, options)
    if args.profile is not None:
        from flypath.errors import OptionError

        raise OptionError("profile", args.profile, "is the altitude profile of a 3-D flight "
                                                   "(with --3d)")
    vehicle = vehicle_from(args, scenario.kappa_max)
    scenario, args.safety_margin = vehicle_clearance(scenario, vehicle, args.safety_margin)
    scenario = at_altitude(scenario, args.altitude)
    args.speed = args.speed or (5.0 if vehicle is None else vehicle.v_max)
    if vehicle is not None:
        args.kappa_max = vehicle.kappa_max
    res = simulate_flight(scenario, args.planner, seed=args.seed, speed=args.speed,
                          sensor_range=args.sensor_range,
                          replan_iterations=args.replan_iterations,
                          replan_time_budget_s=args.replan_time_budget,
                          replan_latency_s=args.replan_latency,
                          safety_margin=args.safety_margin, kappa_max=args.kappa_max,
                          turn_jerk=None if vehicle is None else vehicle.turn_jerk,
                          decel=2.0 if vehicle is None else vehicle.a_long_max,
                          planner_options=options,
                          hover=vehicle is None or vehicle.can_hover)
    params = {"speed": args.speed, "sensor_range": args.sensor_range,
              "vehicle": "point" if vehicle is None else vehicle.name,
              "replan_latency_s": res.replan_latency_s, **options,
              **({} if args.altitude is None else {"altitude_m": float(args.altitude)})}
    record, check = flight_record(scenario, res, planner=args.planner, seed=args.seed,
                                  params=params, safety_margin=args.safety_margin,
                                  timings=args.timings)
    ok = res.reached and check is not None and not check.collides
    out, plot, gif = (args.out, args.plot, args.gif) if ok else \
        (failed_name(args.out), args.plot and failed_name(args.plot),
         args.gif and failed_name(args.gif))
    with atomic_open(out) as fh:
        json.dump(record, fh, indent=1, allow_nan=False, default=json_default)
    wrote = [out]
    if not args.no_plot and plot:
        from flypath.plotting.flight import flight_figure

        atomic_savefig(flight_figure(scenario, res, kappa_max=args.kappa_max
                                     or scenario.kappa_max or 0.5), plot, dpi=110)
        wrote.append(plot)
    if gif:
        from flypath.plotting.flight import flight_animation

        with atomic_path(gif) as tmp:
            flight_animation(scenario, res, tmp, speed=args.speed)
        wrote.append(gif)
    lat = [p["latency_ms"] for p in res.plans[1:]]
    worst = max((max(j["position"], j["heading"], j["curvature"]) for j in res.joins
                 if not j.get("at_rest")), default=0.0)
    turns = [math.degrees(j["heading"]) for j in res.joins if j.get("at_rest")]
    checked = "no route" if check is None else (
        ("collision-free (pop-ups included)" if not check.collides else "COLLIDES")
        + f", {clearance_text(check)}")
    print(f"flight {res.status.value}: {printable(scenario.name)}, {args.planner} "
          f"(seed {args.seed}): "
          f"{len(res.events)} detections, {len(res.joins)} re-plans"
          + (f" (latency max {max(lat):.1f} ms)" if lat else "")
          + f", largest join jump {worst:.1e}"
          + (f" ({len(turns)} turned on the spot at rest, up to {max(turns):.0f} deg)"
             if turns else "")
          + f"; flown route {checked}; {res.message}; "
          f"{budget_text(res)}; wrote {', '.join(wrote)}")
    return EXIT_OK if ok else EXIT_NO_PATH


def budget_text(res: FlightResult) -> str:
    """The re-plan budget, and whether the flight is repeatable, in words."""
    b = res.replan_budget
    parts = ([f"{b['iterations']} iterations"] if "iterations" in b else []) + \
        ([f"{b['time_s']:g} s wall clock"] if "time_s" in b else [])
    said = "repeatable for the seed" if res.repeatable else \
        "NOT repeatable: the wall-clock budget depends on the machine"
    return f"re-plan budget {' and '.join(parts)} ({said})"


def _run_3d(args: argparse.Namespace, scenario: Any, options: dict[str, Any]) -> int:
    """``flypath fly --3d``: :func:`flypath.replanning.flight3d.fly_3d`, its flight file (the
    horizontal flight in the cruise layer, and a ``route3d`` entry: the flown profile, its
    checks against every pop-up, where each pop-up was seen)."""
    from flypath.cli.plan3d import band_text
    from flypath.errors import OptionError
    from flypath.path import finite_or_none
    from flypath.plan3d import verification3d_dict
    from flypath.replanning.flight3d import fly_3d
    from flypath.vehicle import load_vehicle

    if args.altitude is not None:
        raise OptionError("altitude", args.altitude, "--3d chooses the cruise altitude")
    if args.vehicle == "point" or args.kappa_max is not None or args.speed is not None:
        raise OptionError("3d", True, "a 3-D flight takes its curvature limit and speed from "
                                      "the vehicle (leave out --kappa-max and --speed)")
    v = load_vehicle(args.vehicle)
    got = fly_3d(scenario, vehicle=v, seed=args.seed, sensor_range=args.sensor_range,
                 planner=args.planner, planner_options=options,
                 profile=args.profile or "ramps",
                 replan_iterations=args.replan_iterations,
                 replan_time_budget_s=args.replan_time_budget,
                 replan_latency_s=args.replan_latency)
    res, route = got.flight, got.route
    if res is None or got.layer is None:
        print(f"no 3-D route: {printable(scenario.name)}: no cruise altitude has one")
        return EXIT_NO_PATH
    params = {"speed": v.v_max, "sensor_range": args.sensor_range, "vehicle": v.name,
              "replan_latency_s": res.replan_latency_s, **options,
              "altitude_m": got.layer.cruise_altitude}
    record, check = flight_record(got.layer, res, planner=args.planner, seed=args.seed,
                                  params=params, timings=args.timings)
    block: dict[str, Any] = {"detected_s": [finite_or_none(x) for x in got.detected_s]}
    curve = got.curve_certificate
    if route is not None and got.verification is not None and got.certificate is not None:
        block.update(route.to_dict(), verification=verification3d_dict(got.verification),
                     certificate=got.certificate.to_dict())
        if got.curve is not None and curve is not None:
            block["curve"] = {**got.curve.to_dict(), "certificate": curve.to_dict()}
    record["route3d"] = block
    ok = got.ok and check is not None and not check.collides
    out = args.out if ok else failed_name(args.out)
    with atomic_open(out) as fh:
        json.dump(record, fh, indent=1, allow_nan=False, default=json_default)
    wrote = [out]
    if not args.no_plot and args.plot and route is not None:
        from flypath.plotting.route3d import route3d_figure

        plot = args.plot if ok else failed_name(args.plot)
        atomic_savefig(route3d_figure(got.flown(), title=f"{scenario.name}: flown in 3-D, "
                                      f"{len(res.joins)} re-plans, pop-ups drawn as "
                                      f"obstacles"), plot, dpi=110)
        wrote.append(plot)
    v3 = got.verification
    three = "no 3-D route" if v3 is None or got.certificate is None else (
        ("clear of every wall, roof and pop-up" if not v3.collides else "COLLIDES")
        + ("" if v3.in_band else "; " + band_text(v3))
        + ("; certified" if got.certificate.ok else "; NOT certified")
        + ("; its 3-D Bezier curve certified" if curve is not None and curve.ok
           else "; its 3-D Bezier curve NOT certified"))
    print(f"flight {res.status.value}: {printable(scenario.name)} in 3-D at "
          f"{got.layer.cruise_altitude:g} m, {args.planner} (seed {args.seed}): "
          f"{len(res.events)} detections in the layer, {len(res.joins)} re-plans; 3-D check: "
          f"{three}; {res.message}; wrote {', '.join(wrote)}")
    return EXIT_OK if ok else EXIT_NO_PATH
