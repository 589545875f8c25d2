"""``flypath plan3d``: a 3-D route (take-off, climb, cruise, descent, landing) over the
buildings lower than the cruise altitude it chooses; writes the route file and a figure."""

from __future__ import annotations

import argparse
import math
from typing import Any

from flypath._files import atomic_savefig, failed_name
from flypath.cli.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    add_outputs,
    add_planner,
    add_scene,
    finite,
    load_scene,
    planner_options,
    printable,
)
from flypath.errors import OptionError
from flypath.planners import DEFAULT_PLANNER


def _altitudes(text: str) -> list[float]:
    try:
        zs = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected altitudes in m, comma-separated, got "
                                         f"{text!r}") from None
    if not zs or not all(math.isfinite(z) and z > 0 for z in zs):
        raise argparse.ArgumentTypeError(f"expected altitudes > 0 m, got {text!r}")
    return zs


def add_parser(sub: Any) -> None:
    from flypath.plan3d import ALTITUDE_STEP_M, OBJECTIVES
    from flypath.route3d import PROFILE_SHAPES

    p = sub.add_parser(
        "plan3d", help="plan a 3-D route: the best cruise altitude, climb and descent over the "
                       "lower buildings",
        description="Plan a 3-D route on a scenario with building heights: the horizontal "
                    "route in the layer at each cruise altitude of the band (every "
                    f"{ALTITUDE_STEP_M:g} m), lifted by the shortest profile that clears the "
                    "roofs on the way (--profile), the best by --objective, verified in 3-D.")
    add_scene(p)
    add_outputs(p, "route.json", "route.png")
    p.add_argument("--vehicle", default=None,
                   help="preset name or JSON file (default: the default preset)")
    p.add_argument("--safety-margin", type=finite("safety-margin", 0.0, strict=False),
                   default=None, help="clearance from walls and roofs (m; default: the "
                                      "scenario's, or the vehicle's clearance where larger)")
    p.add_argument("--altitudes", type=_altitudes, default=None, metavar="Z1,Z2,...",
                   help="the cruise altitudes to try (m; default: the band's, every "
                        f"{ALTITUDE_STEP_M:g} m)")
    p.add_argument("--objective", choices=OBJECTIVES, default="time",
                   help="keep the fastest whole trip (default) or the shortest 3-D route")
    p.add_argument("--profile", choices=PROFILE_SHAPES, default="taut",
                   help="the altitude profile: taut, the shortest over the roofs (default: "
                        "as gentle as they allow, no higher than they need), or ramps, a "
                        "climb to the cruise altitude and a descent from it")
    add_planner(p, DEFAULT_PLANNER)
    p.set_defaults(run=run)


def _proof(c: Any) -> str:
    if c is None:
        return "none"
    if c.ok:
        return "proven clear and within the curvature and slope limits"
    return f"NOT PROVEN ({_why(c, 'segment')})"


def _why(c: Any, unit: str) -> str:
    """What a certificate (the route's or its curve's) did not prove."""
    why = [*(["a collision"] if c.collides else []),
           *([f"{c.layer_failing} {unit}(s) in the layer"] if c.layer_failing else []),
           *([f"{c.roof_undecided} piece(s) undecided near a roof"] if c.roof_undecided
             else []), *([] if c.within_limits else ["outside the limits"])]
    return ", ".join(why) or "a gap between pieces"


def _curve_proof(plan: Any) -> str:
    from flypath.bezier3d import DEGREE

    c = plan.curve_certificate
    if c is None:
        v, r = plan.verification, plan.certificate
        checked = v is not None and v.ok and r is not None and r.ok
        return "its 3-D Bezier curve: " + ("COULD NOT BE FITTED to the profile" if checked
                                           else "not written (the route failed its checks)")
    head = f"its 3-D Bezier curve ({c.pieces} pieces of degree {DEGREE}): "
    if c.ok:
        return head + (f"proven clear, kappa <= {c.kappa_bound:.3g}, jerk across its plane <= "
                       f"{c.jerk_across_bound:.3g} m/s^3 (kappa*tau <= "
                       f"{c.kappa_tau_bound:.3g}), climb <= {c.climb_slope_bound:.3f}, descent "
                       f"<= {c.descent_slope_bound:.3f}")
    return head + f"NOT PROVEN ({_why(c, 'piece')})"


def band_text(v: Any) -> str:
    """Why the 3-D check's verdict ``v`` is out of the band."""
    return "OUT OF THE BAND" + ("" if v.floor_held else " (below its floor between the "
                                "climb-out and the approach)")


def _line(plan: Any, scene: str, wrote: list[str]) -> str:
    tried = ", ".join(f"{z:g}" for z in sorted({c.altitude_m for c in plan.candidates}))
    if plan.route is None:
        why = "; ".join(f"{c.altitude_m:g} m{' around the pads' if c.around else ''}: "
                        f"{c.message}" for c in plan.candidates)
        return f"no route: {scene}: no cruise altitude of {tried} m has one ({why}); " \
               f"wrote {', '.join(wrote)}"
    r, v = plan.route, plan.verification
    lim = v.limits
    check = "clear of every wall and roof" if not v.collides else (
        f"COLLIDES at {tuple(round(x, 2) for x in v.first_hit_point or ())}"
        if v.first_hit_point else "COLLIDES in the layer")
    within = "within" if v.within_limits else "OUTSIDE"
    check += "" if v.in_band else "; " + band_text(v)
    proof = _proof(plan.certificate)
    return (f"{'route found' if plan.success else 'route REJECTED'}: {scene}: cruise "
            f"{r.cruise_m:g} m (of {tried}; by {plan.objective}), take-off {r.takeoff_m:.1f} m, "
            f"landing {r.landing_m:.1f} m, {plan.length_m:.1f} m in 3-D, trip "
            f"{plan.trip_s:.1f} s; 3-D check: {check}; {within} limits: kappa "
            f"{v.kappa_max:.3f} <= {lim['kappa_max']:.3g} 1/m, jerk across its plane "
            f"{v.jerk_across_max:.3g} <= {lim['j_max']:.3g} m/s^3 (kappa*tau "
            f"{v.kappa_tau_max:.3g} 1/m^2), climb slope {v.climb_slope_max:.3f} <= "
            f"{lim['climb_slope']:.3f}, descent {v.descent_slope_max:.3f} <= "
            f"{lim['descent_slope']:.3f}; certified: {proof}; {_curve_proof(plan)}; "
            f"{plan.time_s:.1f} s; "
            f"wrote {', '.join(wrote)}")


def run(args: argparse.Namespace) -> int:
    from flypath.path import write_path
    from flypath.plan3d import plan_3d, route_record
    from flypath.vehicle import load_vehicle

    scenario = load_scene(args.scenario, args.footprints, args.safety_margin)
    if not scenario.heights and not any(z.floor > 0 or z.ceiling is not None
                                        for z in scenario.zones):
        raise OptionError("scenario", args.scenario, "has no building heights (nor a zone with "
                                                     "a floor or a ceiling): every building "
                                                     "is a wall, so plan it with 'flypath "
                                                     "plan' (or import or generate heights)")
    vehicle = load_vehicle(args.vehicle)
    options = planner_options(args, args.planner)
    plan = plan_3d(scenario, vehicle=vehicle, altitudes=args.altitudes,
                   objective=args.objective, seed=args.seed, profile=args.profile,
                   planner=args.planner, **options)
    record = route_record(plan, scenario=scenario.name, seed=args.seed)
    out, fig = (args.out, args.plot) if plan.success else \
        (failed_name(args.out), args.plot and failed_name(args.plot))
    write_path(out, record)
    wrote = [out]
    if not args.no_plot and fig and plan.route is not None:
        from flypath.plotting.route3d import route3d_figure

        atomic_savefig(route3d_figure(plan), fig, dpi=110)
        wrote.append(fig)
    print(_line(plan, printable(scenario.name), wrote))
    return EXIT_OK if plan.success else EXIT_NO_PATH
