"""``flypath export``: a route as a mission file or an offboard trajectory (upload:
:mod:`flypath.cli.mavlink`)."""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any

from flypath.cli.common import (
    EXIT_OK,
    add_speed_limits,
    finite,
    limits_for,
    printable,
    route_scenario,
    vehicle_from,
)
from flypath.errors import FlypathError, OptionError

SUFFIX = {"plan": "plan", "wpl": "waypoints", "geojson": "geojson", "csv": "csv",
          "offboard-csv": "offboard.csv", "px4-offboard": "px4.csv", "ros2": "ros2.json"}
"""The default output's suffix per format (``route.json`` -> ``route.<suffix>``)."""


DEFAULT_ALT_M = 30.0
"""A mission's cruise altitude above home (m) when neither ``--alt`` nor the route says."""


def add_mission_options(p: argparse.ArgumentParser) -> None:
    """What a mission is built with (``export``, ``upload``, ``download --compare``): the
    origin, the altitude, the tolerance, the autopilot, the end, and the vehicle whose speed
    profile gives the speed items."""
    from flypath.export import AUTOPILOTS, ENDS

    p.add_argument("--origin", default=None, metavar="LAT,LON",
                   help="WGS84 origin of the local metres (default: the scenario's geo.origin)")
    p.add_argument("--alt", type=finite("alt", 0.0), default=None,
                   help="cruise altitude above home (m; default: the altitude the route was "
                        "planned at, `plan --altitude`, else 30)")
    p.add_argument("--tolerance", type=finite("tolerance", 0.0), default=0.05,
                   help="largest distance of the flown polyline (waypoints and the "
                        "autopilot's corners) from the curve (m, default 0.05)")
    p.add_argument("--autopilot", choices=AUTOPILOTS, default="px4",
                   help="whose mission conventions (default px4)")
    p.add_argument("--end", choices=ENDS, default="land",
                   help="at the goal: land, hold (loiter) or rtl (default land)")
    add_speed_limits(p)


def mission_limits(args: argparse.Namespace, record: Any) -> Any:
    """The speed profile's limits for a route's mission: the vehicle's (jerk included), with
    the route's own curvature limit unless ``--vehicle`` says otherwise."""
    return limits_for(args, vehicle_from(args, (record.get("params") or {}).get("kappa_max")))


def add_parser(sub: Any) -> None:
    ex = sub.add_parser("export", help="write a route as a mission (QGC .plan, WPL, GeoJSON, "
                                       "CSV) or an offboard trajectory (CSV, PX4, ROS 2)")
    ex.add_argument("route", help="route file written by 'flypath plan --out'")
    ex.add_argument("--format", choices=tuple(SUFFIX), default="plan")
    add_mission_options(ex)
    ex.add_argument("--rate", type=finite("rate", 0.0), default=50.0, metavar="HZ",
                    help="setpoint rate of the offboard formats (Hz, default 50)")
    ex.add_argument("--out", default=None, help="output file (default: route.<format>)")
    ex.add_argument("--allow-unverified", action="store_true",
                    help="write a route whose exact verification fails (a warning on stderr)")
    ex.set_defaults(run=run)


def mission_altitude(args: argparse.Namespace, record: Any) -> float:
    """``--alt``, else the altitude the route was planned at (``plan --altitude``), else 30 m;
    below the planned altitude it is refused (the route flies over what is lower than that)."""
    from flypath.path import planned_altitude

    planned = planned_altitude(record)
    if isinstance(record, dict) and isinstance(record.get("route3d"), dict) \
            and "profile" in record["route3d"]:
        if args.alt is not None:
            raise OptionError("alt", args.alt, "a 3-D route (flypath plan3d) flies its own "
                                               "altitudes: leave --alt out")
        return math.nan  # not used: the profile gives the altitudes
    if args.alt is None:
        return DEFAULT_ALT_M if planned is None else planned
    if planned is not None and args.alt < planned:
        raise OptionError("alt", args.alt, f"below the {planned:g} m the route was planned at "
                                           f"(it flies over the obstacles lower than that)")
    return float(args.alt)


def origin_for(args: argparse.Namespace, record: Any) -> Any:
    from flypath.world.geo import LocalFrame

    if args.origin:
        return LocalFrame.parse(args.origin)
    scene = record.get("scenario")
    try:
        geo = route_scenario(str(scene), args.route).geo if scene else None
    except FlypathError as exc:
        raise OptionError("origin", None, f"give --origin LAT,LON ({exc})") from None
    if not geo:
        raise OptionError("origin", None, "give --origin LAT,LON (the scenario has no geo)")
    return LocalFrame(*geo["origin"])


def run(args: argparse.Namespace) -> int:
    from flypath.export import OFFBOARD_FORMATS, offboard_setpoints, write_mission, write_offboard
    from flypath.mission import require_safe_route
    from flypath.path import read_path
    from flypath.plan3d import route_of

    pf = read_path(args.route)
    if pf.segments.shape[0] == 0:
        raise OptionError("route", args.route, "holds no route (success is false)")
    warning = require_safe_route(pf, route_path=args.route,
                                 allow_unverified=args.allow_unverified)
    limits = mission_limits(args, pf.record)
    args.alt = mission_altitude(args, pf.record)
    route3d = route_of(pf.record, pf.segments)
    height = f"altitude {args.alt:g} m" if route3d is None else (
        f"altitudes of the 3-D route, {route3d.profile.z.min() - route3d.start_z:.1f}-"
        f"{route3d.top_m - route3d.start_z:.1f} m")
    out = args.out or f"{os.path.splitext(args.route)[0]}.{SUFFIX[args.format]}"
    if args.format in OFFBOARD_FORMATS:
        sp = offboard_setpoints(pf.segments, args.rate, alt=args.alt, limits=limits,
                                route3d=route3d)
        write_offboard(sp, out, args.format)
        line = (f"wrote {out}: {sp.t.size} setpoints at {args.rate:g} Hz over "
                f"{sp.t[-1]:.1f} s, {height}, relative to the start")
    else:
        frame = origin_for(args, pf.record)
        m = write_mission(pf.segments, out, args.format, origin=frame, alt=args.alt,
                          tolerance=args.tolerance, autopilot=args.autopilot, end=args.end,
                          limits=limits, route3d=route3d)
        line = (f"wrote {out}: {len(m.items)} items, {len(m.waypoints)} waypoints within "
                f"{args.tolerance:g} m of the route (corners included), origin "
                f"({frame.lat}, {frame.lon}), {height}, end {args.end}")
        if m.wpnav_radius_m is not None:
            line += f"; set WPNAV_RADIUS to {m.wpnav_radius_m * 100:.0f} cm or less"
    if warning:
        print(printable(warning), file=sys.stderr)
    print(line)
    return EXIT_OK
