"""``flypath plan``: plan a route, write the path file and a figure, print one line."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from flypath._files import atomic_savefig, failed_name
from flypath.cli.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    add_altitude,
    add_budget,
    add_mesh,
    add_outputs,
    add_planner,
    add_problem,
    add_scene,
    add_speed_limits,
    at_altitude,
    clearance_text,
    finite,
    keep_mesh,
    limits_for,
    load_scene,
    planner_options,
    printable,
    vehicle_clearance,
    vehicle_from,
)
from flypath.errors import OptionError
from flypath.path import PlanReport, plan_report, write_path
from flypath.planners import (
    DEFAULT_PLANNER,
    Budget,
    PlanResult,
    Problem,
    default_budget,
    make_planner,
)
from flypath.vehicle import Vehicle


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "plan", help="plan a route on a scenario and write the route file and a figure",
        description="Plan a route. Without SCENARIO, plans the bundled 'medium' scene. Without "
                    f"--planner, uses {DEFAULT_PLANNER} (the best working planner registered).")
    add_scene(p)
    add_planner(p, None, flags=True)
    add_outputs(p, "route.json", "route.png")
    add_problem(p)
    add_budget(p)
    p.add_argument("--trajectory", default=None, metavar="CSV",
                   help="also write the time-stamped trajectory (speed profile) as CSV")
    add_speed_limits(p)
    add_mesh(p)
    add_altitude(p)
    p.add_argument("--cruise-speed", type=finite("cruise-speed", 0.0), default=None,
                   help="speed of the paper's lateral-acceleration check (m/s, default: the "
                        "vehicle's v-max)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    scenario = load_scene(args.scenario, args.footprints, args.safety_margin)
    name = args.planner or DEFAULT_PLANNER
    planner = make_planner(name, **planner_options(args, name))
    vehicle = vehicle_from(args, scenario.kappa_max)
    scenario, args.safety_margin = vehicle_clearance(scenario, vehicle, args.safety_margin)
    whole = len(scenario.obstacles)
    scenario = at_altitude(scenario, args.altitude)
    scene = printable(scenario.name) + ("" if args.altitude is None else (
        f" at {args.altitude:g} m (flying over {whole - len(scenario.obstacles)} of {whole} "
        f"obstacles)"))
    problem = Problem.from_scenario(
        scenario, kappa_max=args.kappa_max if vehicle is None else vehicle.kappa_max,
        safety_margin=args.safety_margin, start_heading=args.start_heading,
        goal_heading=args.goal_heading, turn_jerk=None if vehicle is None else vehicle.turn_jerk)
    budget = default_budget(planner, max_iter=args.max_iter, time_limit_s=args.time_limit,
                            time_budget_s=args.time_budget)
    if args.mesh is None:
        result = planner.solve(problem, budget=budget, rng=args.seed)
    else:
        result = _on_kept_mesh(args, planner, problem, vehicle, budget)
    margin = scenario.safety_margin if args.safety_margin is None else args.safety_margin
    report = plan_report(result, problem, scenario=scenario.name, seed=args.seed, budget=budget,
                         safety_margin=margin, cruise_speed=args.cruise_speed or (
                             5.0 if vehicle is None else vehicle.v_max),
                         limits=limits_for(args, vehicle), vehicle=vehicle,
                         altitude=args.altitude)
    verified = result.success and report.verification is not None \
        and not report.verification.collides
    # a failure never takes the place of a good route: it is written under a name that says so
    out, plot = (args.out, args.plot) if verified else \
        (failed_name(args.out), args.plot and failed_name(args.plot))
    write_path(out, report.record)
    wrote = [out]
    if verified and report.trajectory is not None and args.trajectory:
        report.trajectory.write_csv(args.trajectory)
        wrote.append(args.trajectory)
    if not args.no_plot and plot:
        from flypath.plotting import plan_figure

        atomic_savefig(plan_figure(scenario, result, world=problem.world,
                                   kappa_max=problem.kappa_max,
                                   verification=report.verification), plot, dpi=120)
        wrote.append(plot)
    print(_line(report, scene, name, args.seed, wrote) + _floor_hint(scenario, result))
    return EXIT_OK if verified else EXIT_NO_PATH


def _floor_hint(scenario: Any, result: PlanResult) -> str:
    """Where a start or goal is refused by a zone or a bridge it lies under: how to plan
    beneath it."""
    if result.success or scenario.cruise_altitude is not None or result.status.value not in (
            "invalid_start", "invalid_goal") or not (
            scenario.bases or any(z.floor > 0 for z in scenario.zones)):
        return ""
    return ("; without --altitude every no-fly zone and every bridge reaches down to the "
            "ground: plan below a zone's floor or a bridge with --altitude, or with 'flypath "
            "plan3d'")


def _on_kept_mesh(args: argparse.Namespace, planner: Any, problem: Problem,
                  vehicle: Vehicle | None, budget: Budget) -> PlanResult:
    """``--mesh FILE``: ``flyable``'s route through the city's navigation mesh kept in FILE
    (read, or built with landmarks and written: ``City.keep_mesh``); the same route, up to
    ties between polylines of one length, as without it."""
    if planner.name != "flyable":
        raise OptionError("mesh", args.mesh, f"only the flyable planner searches a kept mesh, "
                                             f"not {planner.name}")
    if problem.start_heading is not None or problem.goal_heading is not None:
        raise OptionError("mesh", args.mesh, "a route with a start or goal heading is planned "
                                             "without a kept mesh (leave out --mesh, or the "
                                             "headings)")
    from flypath.city import City  # only here: a plain plan need not import it

    city = City(problem.world, vehicle, kappa_max=problem.kappa_max, options=planner.options)
    keep_mesh(city, args.mesh)
    return city.route(problem.start, problem.goal, budget=budget, rng=args.seed)


def _line(report: PlanReport, scene: str, name: str, seed: int, wrote: list[str]) -> str:
    result = report.result
    head = f"{scene}, {name} (seed {seed})"
    if not result.success:
        return (f"no route: {head}: {result.status.value}: {result.message}; "
                f"wrote {', '.join(wrote)}")
    m, v, t = report.metrics, report.verification, result.timing
    assert m is not None and v is not None and report.trajectory is not None
    check = ("collision-free" if not v.collides
             else f"COLLIDES (segment {v.first_hit_segment} at {v.first_hit_point}): not a "
                  f"flyable route")
    fl = report.record["flyability"]
    veh, traj = fl["vehicle"], report.trajectory
    sharp = (f"|dkappa/ds| {m.sharpness_max:.3g} 1/m^2" if math.isfinite(m.sharpness_max)
             else "curvature jumps at joints")
    if fl["sigma_full_speed"] is not None:
        sharp += f" (full speed through the tightest turn needs <= {fl['sigma_full_speed']:.3g})"
    lat = "polyline corners: stops at each" if report.a_lat_mps2 is None else sharp
    who = "point model (no jerk limit)" if veh is None else veh["name"]
    fly = (f"{who}: flight time {traj.duration_s:.1f} s (v <= {traj.limits.v_max:g} m/s, "
           f"peak a_lat {np.abs(traj.a_lat).max():.2f} m/s^2)")
    verdict = "route REJECTED" if v.collides else "route found"
    return (f"{verdict}: {head}: {result.segments.shape[0]} segments, {m.length_m:.1f} m, "
            f"kappa_max {m.kappa_max:.3f} 1/m, {t.total_ms:.1f} ms (tree {t.tree_ms:.1f}, "
            f"bezier {t.bezier_ms:.1f}), {result.iterations} iterations; exact check: {check}, "
            f"{clearance_text(v)}; {lat}; {fly}; wrote {', '.join(wrote)}")
