"""``flypath export``: a route as a mission file (upload: :mod:`flypath.cli.mavlink`)."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from flypath.cli.common import EXIT_OK, finite, printable, route_scenario
from flypath.errors import FlypathError, OptionError


def add_parser(sub: Any) -> None:
    ex = sub.add_parser("export", help="write a route as a mission: QGC .plan, WPL, GeoJSON, CSV")
    ex.add_argument("route", help="route file written by 'flypath plan --out'")
    ex.add_argument("--format", choices=("plan", "wpl", "geojson", "csv"), default="plan")
    ex.add_argument("--origin", default=None, metavar="LAT,LON",
                    help="WGS84 origin of the local metres (default: the scenario's geo.origin)")
    ex.add_argument("--alt", type=finite("alt", 0.0), default=30.0,
                    help="altitude above home (m, default 30)")
    ex.add_argument("--tolerance", type=finite("tolerance", 0.0), default=0.05,
                    help="largest distance of the waypoint polyline from the curve (m)")
    ex.add_argument("--out", default=None, help="output file (default: route.<format>)")
    ex.add_argument("--allow-unverified", action="store_true",
                    help="write a route whose exact verification fails (a warning on stderr)")
    ex.set_defaults(run=run)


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
    from flypath.export import write_mission
    from flypath.mission import require_safe_route
    from flypath.path import read_path

    pf = read_path(args.route)
    if pf.segments.shape[0] == 0:
        raise OptionError("route", args.route, "holds no route (success is false)")
    warning = require_safe_route(pf, route_path=args.route,
                                 allow_unverified=args.allow_unverified)
    if warning:
        print(printable(warning), file=sys.stderr)
    frame = origin_for(args, pf.record)
    out = args.out or f"{os.path.splitext(args.route)[0]}.{args.format}"
    pts = write_mission(pf.segments, out, args.format, origin=frame, alt=args.alt,
                        tolerance=args.tolerance)
    print(f"wrote {out}: {len(pts)} waypoints within {args.tolerance:g} m of the route, "
          f"origin ({frame.lat}, {frame.lon}), altitude {args.alt:g} m")
    return EXIT_OK
