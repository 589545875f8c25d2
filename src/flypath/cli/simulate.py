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
    limits_for,
    printable,
    route_scenario,
    vehicle_from,
)
from flypath.errors import OptionError, ScenarioError
from flypath.formats import format_tag
from flypath.mission import planned_scene
from flypath.path import planned_altitude, read_path
from flypath.plan3d import route_of
from flypath.route3d import Roofs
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
    p.add_argument("--altitude", type=finite("altitude"), default=None,
                    help="flight altitude (m; default: the altitude the route was planned at "
                         "(`plan --altitude`), else 30); a route planned in a layer is checked "
                         "against that layer's obstacles")
    p.add_argument("--tilt-max", type=finite("tilt-max", 0.0), default=None,
                    help="clip the controller's desired force to this tilt (deg), as PX4's "
                         "position controller does (default: SE3 as it is)")
    p.add_argument("--integral", type=finite("integral", 0.0, strict=False), default=None,
                   metavar="KI",
                   help="integral gain on the horizontal position error (1/s^3), as an "
                        "autopilot's position loop has (PX4's MPC_XY_VEL_I_ACC); 0: SE3 as "
                        "it is (default: 6 for a vehicle, 0 for --vehicle point)")
    p.add_argument("--rate", type=finite("rate", 0.0), default=100.0,
                    help="simulator and controller rate (Hz, 20 to 2000, default 100)")
    p.add_argument("--goal-tolerance", type=finite("goal-tolerance", 0.0), default=None,
                    metavar="M", help="the flight has arrived when it ends within M metres of "
                                      "the goal (default 1; a fixed-wing 5)")
    p.add_argument("--cross-track-tolerance", type=finite("cross-track-tolerance", 0.0),
                   default=None, metavar="M",
                   help="the flight fails beyond this cross-track error (m, default 0.10; a "
                        "fixed-wing: its clearance_m, 2.5 for the preset, else 1.0)")
    p.add_argument("--wind", type=_wind, default=None, metavar="SPEED[,DIR]",
                   help="steady wind (m/s) blowing towards DIR (degrees from east, default 0)")
    p.add_argument("--gust", type=finite("gust", 0.0, strict=False), default=0.0,
                   help="gusts on top of the wind: standard deviation (m/s, default 0)")
    add_outputs(p, "sim.json", "sim.png")
    p.set_defaults(run=run)


def _wind(text: str) -> tuple[float, float]:
    """``SPEED`` or ``SPEED,DIR``: m/s >= 0, degrees counter-clockwise from east."""
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected SPEED[,DIR], got {text!r}") from None
    if len(values) not in (1, 2) or not all(math.isfinite(v) for v in values) or values[0] < 0:
        raise argparse.ArgumentTypeError(f"expected SPEED >= 0 [,DIR degrees], got {text!r}")
    return values[0], values[1] if len(values) == 2 else 0.0


def run(args: argparse.Namespace) -> int:
    from flypath.plotting.sim import sim_figure
    from flypath.sim import Wind, require_rotorpy, simulate_route
    from flypath.sim.rotorpy_check import (
        DEFAULT_CROSS_TRACK_TOLERANCE_M,
        DEFAULT_GOAL_TOLERANCE_M,
    )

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
    planned_at = planned_altitude(pf.record)
    loaded = scenario
    if planned_at is not None:  # it flies over the lower obstacles at that altitude
        scenario = planned_scene(scenario, pf.record)
    if planned_at is not None and args.altitude is not None and args.altitude != planned_at:
        raise OptionError("altitude", args.altitude, f"the route was planned in the layer at "
                                                     f"{planned_at:g} m, over the obstacles "
                                                     f"below it: fly it there")
    args.altitude = args.altitude if args.altitude is not None else planned_at or 30.0
    vehicle = vehicle_from(args, (pf.record.get("params") or {}).get("kappa_max"))
    limits = limits_for(args, vehicle)
    route3d = route_of(pf.record, pf.segments)
    roofs = None
    if route3d is not None:  # walls to its top, and the roofs it flies over, true tops
        base = planned_scene(loaded, pf.record, layer=False)
        scenario = base.at_altitude(route3d.top_m)
        roofs = Roofs.of_scene(base, 0.0, below=route3d.top_m)
    world = scenario.world(0.0)  # the flown track against the true obstacles, no margin
    wind = None
    if args.wind is not None or args.gust > 0:
        speed, direction = args.wind or (0.0, 0.0)
        wind = Wind(speed, direction, args.gust, seed=0)
    if vehicle is not None and not vehicle.can_hover:
        if route3d is not None:
            raise OptionError("vehicle", vehicle.name, "the fixed-wing model flies level "
                                                       "routes only; a 3-D route is flown "
                                                       "by the multirotor check")
        res = _fly_fixed_wing(args, pf.segments, world, vehicle, limits, wind)
    else:
        res = simulate_route(pf.segments, world, limits=limits, altitude=args.altitude,
                             profile=args.profile, rate_hz=args.rate,
                             vehicle="px4_sihsim_quadx" if vehicle is None else vehicle,
                             tilt_max_deg=args.tilt_max,
                             goal_tolerance_m=DEFAULT_GOAL_TOLERANCE_M
                             if args.goal_tolerance is None else args.goal_tolerance,
                             cross_track_tolerance_m=DEFAULT_CROSS_TRACK_TOLERANCE_M
                             if args.cross_track_tolerance is None
                             else args.cross_track_tolerance,
                             wind=wind, position_integral=args.integral, route3d=route3d,
                             roofs=roofs)
    record = {"format": format_tag("simulation"), "route": args.route, "scenario": scenario.name,
              "planner": pf.record.get("planner"), "seed": pf.record.get("seed"),
              **res.to_dict()}
    ok = res.passed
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
    print(_line(res, args, scenario.name, pf.record.get("planner"),
                "px4_sihsim_quadx (point model)" if vehicle is None else vehicle.name,
                limits.v_max, margin, wrote))
    return EXIT_OK if ok else EXIT_NO_PATH


def _fly_fixed_wing(args: argparse.Namespace, segments: Any, world: Any, vehicle: Any,
                    limits: Any, wind: Any) -> Any:
    """A vehicle that cannot hover flies in the coordinated-turn model
    (:mod:`flypath.sim.fixed_wing`); RotorPy's controller options do not apply to it."""
    from flypath.sim.fixed_wing import FIXED_WING_GOAL_TOLERANCE_M, simulate_fixed_wing

    for flag, value in (("--tilt-max", args.tilt_max), ("--integral", args.integral),
                        ("--profile", None if args.profile == "limits" else args.profile)):
        if value is not None:
            raise OptionError(flag.lstrip("-"), value, f"is an option of the multirotor check "
                                                       f"(RotorPy); {vehicle.name} flies in "
                                                       f"the coordinated-turn model")
    return simulate_fixed_wing(segments, world, vehicle=vehicle, limits=limits,
                               altitude=args.altitude, rate_hz=args.rate, wind=wind,
                               goal_tolerance_m=FIXED_WING_GOAL_TOLERANCE_M
                               if args.goal_tolerance is None else args.goal_tolerance,
                               cross_track_tolerance_m=args.cross_track_tolerance)


def _line(res: Any, args: argparse.Namespace, scene: str, planner: Any, vehicle: str,
          v_max: float, margin: float, wrote: list[str]) -> str:
    clr = (f"min clearance {res.min_clearance_m:.2f} m to the obstacles (route "
           f"{res.route_clearance_m:.2f} m; margin {margin:g} m)"
           if math.isfinite(res.min_clearance_m) else "no obstacles")
    if math.isfinite(res.roof_clearance_m):
        clr += f", {res.roof_clearance_m:.2f} m above the roofs it flies over"
    where = f"at {args.altitude:g} m" if res.params.get("climb") is None else (
        f"along its altitude profile ({res.params['climb']}, altitude error max "
        f"{res.altitude_error_max_m:.3f} m)")
    outcome = ("reached the goal" if res.reached_goal else
               f"ENDED {res.goal_error_m:.2f} m FROM THE GOAL (tolerance "
               f"{res.goal_tolerance_m:g} m)" if res.completed else
               f"LOST CONTROL ({res.simulator_status} at {res.time[-1]:.1f} s)")
    if res.collides:
        outcome += ", flown track ENTERS AN OBSTACLE"
    verdict = "flight check passed" if res.passed else \
        f"flight check FAILED ({', '.join(res.failures)})"
    ki = res.params.get("position_integral") or 0.0
    control = "SE3 control" + ("" if args.tilt_max is None
                               else f" (force clipped to {args.tilt_max:g} deg tilt)") \
        + (f" + position integral {ki:g} 1/s^3" if ki else "")
    wind = "" if res.params.get("wind") is None else (
        f", wind {res.params['wind']['speed']:g} m/s gusts {res.params['wind']['gust']:g} m/s")
    seen = [c for c in res.corners if math.isfinite(c["overshoot_m"])]
    worst = max(seen, key=lambda c: c["overshoot_m"]) if seen else None
    corners = "" if worst is None else (
        f"; {len(res.corners)} polyline corners, largest overshoot {worst['overshoot_m']:.2f} m "
        f"at a {abs(worst['turn_deg']):.0f} deg turn")
    tilt = "" if res.tilt_limit_deg is None else f" (limit {res.tilt_limit_deg:g})"
    fixed_wing = res.fixed_wing
    sim = (f"{vehicle} in the coordinated-turn model with path following" if fixed_wing else
           f"RotorPy {vehicle} with {control}")
    limit = "bank commands beyond the limit" if fixed_wing else "rotors at a limit"
    return (f"{verdict}: {printable(scene)}, {printable(planner)} route, {sim}"
            f"{wind}, {args.profile} profile v_max {v_max:g} m/s {where}: {outcome}; "
            f"cross-track max {res.cross_track_max_m:.3f} m "
            f"(tolerance {res.cross_track_tolerance_m:g}), mean {res.cross_track_mean_m:.3f} m; "
            f"{clr}; max {'bank' if fixed_wing else 'tilt'} {res.tilt_max_deg:.1f} deg{tilt}; "
            f"{limit} "
            f"{100 * res.saturation_share:.1f} % of the time (largest command "
            f"{res.cmd_max_ratio:.2f} x max){corners}; flight time {res.flight_time_s:.1f} s; "
            f"wrote {', '.join(wrote)}")
