"""``flypath simulate``: fly a route in RotorPy and measure it (the ``sim`` extra)."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from flypath._files import atomic_open, atomic_savefig, failed_name
from flypath.cli.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    add_outputs,
    add_speed_limits,
    finite,
    printable,
    route_scenario,
    vehicle_from,
)
from flypath.errors import OptionError, ScenarioError
from flypath.formats import format_tag
from flypath.path import read_path
from flypath.trajectory import SpeedLimits
from flypath.world import load_scenario


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "simulate",
        help="fly a route in RotorPy (rigid-body quadrotor, SE3 controller) and measure it",
        description="Flight check: the route and its speed profile fly at a fixed altitude in "
                    "RotorPy (needs the 'sim' extra) with its SE3 controller and the PX4 SIH "
                    "quadrotor parameters; reports cross-track error, clearance, tilt and rotor "
                    "saturation. A rigid-body simulation, not PX4 SITL (docs/simulate.md).",
    )
    p.add_argument("route", help="route file written by 'flypath plan --out'")
    p.add_argument("--scenario", default=None,
                    help="scenario JSON file or bundled scene (default: the route's 'scenario')")
    add_speed_limits(p)
    p.add_argument("--profile", choices=("limits", "constant"), default="limits",
                    help="limits: the speed profile (stops at polyline corners); constant: "
                         "v-max through corners and turns (default limits)")
    p.add_argument("--altitude", type=finite("altitude"), default=30.0,
                    help="flight altitude (m, default 30)")
    p.add_argument("--tilt-max", type=finite("tilt-max", 0.0), default=None,
                    help="clip the controller's desired force to this tilt (deg), as PX4's "
                         "position controller does (default: SE3 as it is)")
    p.add_argument("--rate", type=finite("rate", 0.0), default=100.0,
                    help="simulator and controller rate (Hz, 20 to 2000, default 100)")
    p.add_argument("--goal-tolerance", type=finite("goal-tolerance", 0.0), default=1.0,
                    metavar="M", help="the flight has arrived when it ends within M metres of "
                                      "the goal (default 1)")
    add_outputs(p, "sim.json", "sim.png")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from flypath.plotting.sim import sim_figure
    from flypath.sim import require_rotorpy, simulate_route

    require_rotorpy()  # one line naming `pip install 'flypath[sim]'`, exit 2
    pf = read_path(args.route)
    if pf.segments.shape[0] == 0:
        raise OptionError("route", args.route, "holds no route (success is false)")
    name = args.scenario or str(pf.record["scenario"])
    try:
        scenario = load_scenario(name) if args.scenario else route_scenario(name, args.route)
    except ScenarioError as exc:
        if args.scenario is not None:
            raise
        raise OptionError("scenario", name, f"{exc.message} (pass --scenario FILE)") from None
    vehicle = vehicle_from(args, (pf.record.get("params") or {}).get("kappa_max"))
    limits = SpeedLimits.for_vehicle(vehicle)
    world = scenario.world(0.0)  # the flown track against the true obstacles, no margin
    res = simulate_route(pf.segments, world, limits=limits, altitude=args.altitude,
                         profile=args.profile, vehicle=vehicle, rate_hz=args.rate,
                         tilt_max_deg=args.tilt_max, goal_tolerance_m=args.goal_tolerance)
    record = {"format": format_tag("simulation"), "route": args.route, "scenario": scenario.name,
              "planner": pf.record.get("planner"), "seed": pf.record.get("seed"),
              **res.to_dict()}
    ok = res.reached_goal and not res.collides
    out, plot = (args.out, args.plot) if ok else \
        (failed_name(args.out), args.plot and failed_name(args.plot))
    with atomic_open(out) as fh:
        json.dump(record, fh, indent=1, allow_nan=False)
    wrote = [out]
    if not args.no_plot and plot:
        atomic_savefig(sim_figure(scenario, pf.segments, res), plot, dpi=110)
        wrote.append(plot)
    margin = (pf.record.get("params") or {}).get("safety_margin")
    margin = scenario.safety_margin if margin is None else margin
    clr = (f"min clearance {res.min_clearance_m:.2f} m to the obstacles (route "
           f"{res.route_clearance_m:.2f} m; margin {margin:g} m)"
           if math.isfinite(res.min_clearance_m) else "no obstacles")
    outcome = ("reached the goal" if res.reached_goal else
               f"ENDED {res.goal_error_m:.2f} m FROM THE GOAL (tolerance "
               f"{res.goal_tolerance_m:g} m)" if res.completed else
               f"LOST CONTROL ({res.simulator_status} at {res.time[-1]:.1f} s)")
    if res.collides:
        outcome += ", flown track ENTERS AN OBSTACLE"
    control = "SE3 control" + ("" if args.tilt_max is None
                               else f" (force clipped to {args.tilt_max:g} deg tilt)")
    seen = [c for c in res.corners if math.isfinite(c["overshoot_m"])]
    worst = max(seen, key=lambda c: c["overshoot_m"]) if seen else None
    corners = "" if worst is None else (
        f"; {len(res.corners)} polyline corners, largest overshoot {worst['overshoot_m']:.2f} m "
        f"at a {abs(worst['turn_deg']):.0f} deg turn")
    print(f"simulated: {printable(scenario.name)}, {printable(pf.record.get('planner'))} route, "
          "RotorPy "
          f"{vehicle.name} with {control}, {args.profile} profile v_max {limits.v_max:g} m/s at "
          f"{args.altitude:g} m: {outcome}; cross-track max {res.cross_track_max_m:.3f} m, "
          f"mean {res.cross_track_mean_m:.3f} m; {clr}; max tilt {res.tilt_max_deg:.1f} deg; "
          f"rotors at a limit {100 * res.saturation_share:.1f} % of the time (largest command "
          f"{res.cmd_max_ratio:.2f} x max){corners}; flight time {res.flight_time_s:.1f} s; "
          f"wrote {', '.join(wrote)}")
    return EXIT_OK if ok else EXIT_NO_PATH
