"""``flypath upload`` and ``flypath download``: a route's mission sent to a vehicle over the
MAVLink mission protocol, and the vehicle's mission read back and compared with the route
(:mod:`flypath.mavlink`).

Exit status: 0 sent and acknowledged (and read back identical, unless ``--no-readback``) / read
back (and, with ``--compare``, matching the route); 1 the transfer failed (no answer in time,
refused by the vehicle, cancelled, Ctrl-C) or what was read back differs; 2 bad input (the
route, an unsafe route without ``--allow-unverified``, the address, a number).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from flypath.cli.common import EXIT_NO_PATH, EXIT_OK, finite, printable
from flypath.cli.export import add_mission_options
from flypath.errors import OptionError

WIRE_SLACK_M = 0.02
"""What the wire may add to a waypoint's distance from the route: 1e-7 degrees is up to 1.1 cm."""


def _count(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= v <= 100:
        raise argparse.ArgumentTypeError(f"must be 0-100 (got {v})")
    return v


def _system_id(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= v <= 255:
        raise argparse.ArgumentTypeError(f"a MAVLink id is 0-255 (got {v})")
    return v


def _add_link(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mavlink", required=True, metavar="ADDRESS",
                   help="pymavlink connection string: udpout:HOST:PORT, udpin:HOST:PORT, "
                        "tcp:HOST:PORT or a serial device (/dev/ttyUSB0, COM3)")
    p.add_argument("--timeout", type=finite("timeout", 0.0), default=60.0, metavar="S",
                   help="the whole transfer's time limit (s, default 60)")
    p.add_argument("--retries", type=_count, default=10,  # flypath.mavlink.RETRIES
                   help="re-sends of one message with nothing heard from the vehicle since its "
                        "last answer before giving up (default 10; --timeout bounds the whole)")
    p.add_argument("--resend", type=finite("resend", 0.0), default=1.5, metavar="S",
                   help="wait before re-sending MISSION_COUNT / MISSION_REQUEST_LIST "
                        "(s, default 1.5)")
    p.add_argument("--item-resend", type=finite("item-resend", 0.0), default=0.25, metavar="S",
                   help="wait before re-sending an item or its request (s, default 0.25)")
    p.add_argument("--target-system", type=_system_id, default=1, help="vehicle system id")
    p.add_argument("--target-component", type=_system_id, default=1,
                   help="vehicle component id (0: any)")


def add_parser(sub: Any) -> None:
    up = sub.add_parser("upload", help="send a route as a mission over MAVLink (retries, "
                                       "read back and compared)")
    up.add_argument("route", help="route file written by 'flypath plan --out'")
    _add_link(up)
    add_mission_options(up)
    up.add_argument("--no-readback", action="store_true",
                    help="do not read the mission back after the upload to compare it")
    up.add_argument("--allow-unverified", action="store_true",
                    help="send a route whose exact verification fails (a warning on stderr)")
    up.set_defaults(run=run_upload)
    down = sub.add_parser("download", help="read the vehicle's mission over MAVLink; compare "
                                           "it with a route")
    _add_link(down)
    down.add_argument("--out", default=None, metavar="FILE",
                      help="write the mission read back as QGC WPL 110 (.waypoints)")
    down.add_argument("--compare", default=None, metavar="ROUTE",
                      help="route file to compare the mission with (its distance from the "
                           "route, its item count against the route's mission)")
    add_mission_options(down)
    down.set_defaults(run=run_download)


def _link_options(args: argparse.Namespace) -> dict[str, Any]:
    return dict(timeout_s=args.timeout, retries=args.retries, resend_s=args.resend,
                item_resend_s=args.item_resend, target_system=args.target_system,
                target_component=args.target_component)


def _route(route: str) -> Any:
    from flypath.path import read_path

    pf = read_path(route)
    if pf.segments.shape[0] == 0:
        raise OptionError("route", route, "holds no route (success is false)")
    return pf


def _planned(args: argparse.Namespace, pf: Any, route: str) -> tuple[Any, list[Any]]:
    """(frame, the items sent to the autopilot) for the route ``pf`` and the options."""
    from flypath.cli.export import mission_altitude, mission_limits, origin_for
    from flypath.export import build_mission
    from flypath.mavlink import upload_items
    from flypath.plan3d import route_of

    frame = origin_for(argparse.Namespace(origin=args.origin, route=route), pf.record)
    m = build_mission(pf.segments, frame, alt=mission_altitude(args, pf.record),
                      tolerance=args.tolerance,
                      autopilot=args.autopilot, end=args.end,
                      limits=mission_limits(args, pf.record),
                      route3d=route_of(pf.record, pf.segments))
    return frame, upload_items(m.items, args.autopilot)


def run_upload(args: argparse.Namespace) -> int:
    from flypath.mavlink import MavlinkError, download_mission, same_mission, upload_mission
    from flypath.mission import require_safe_route

    pf = _route(args.route)
    warning = require_safe_route(pf, route_path=args.route,
                                 allow_unverified=args.allow_unverified)
    _, items = _planned(args, pf, args.route)
    if warning:
        print(printable(warning.replace("written anyway", "sent anyway")), file=sys.stderr)
    try:
        rep = upload_mission(items, args.mavlink, **_link_options(args))
        line = (f"uploaded {rep.items} mission items to {args.mavlink} in {rep.seconds:.2f} s "
                f"(acknowledged; {rep.count_sends} MISSION_COUNT, {rep.item_sends} items sent "
                f"for {rep.requests} requests)")
        if not args.no_readback:
            back = download_mission(args.mavlink, **_link_options(args))
            if not same_mission(_comparable(back, args.autopilot),
                                _comparable(items, args.autopilot)):
                print(f"flypath: error: {line}, but the mission read back differs "
                      f"({len(back)} items)", file=sys.stderr)
                return EXIT_NO_PATH
            line += "; read back identical"
    except MavlinkError as exc:
        print(f"flypath: error: {printable(exc)}", file=sys.stderr)
        return EXIT_NO_PATH
    except KeyboardInterrupt:
        print("flypath: upload cancelled (Ctrl-C): a cancel was sent; the vehicle keeps the "
              "mission it had", file=sys.stderr)
        return EXIT_NO_PATH
    print(line)
    return EXIT_OK


def _comparable(items: list[Any], autopilot: str) -> list[Any]:
    """ArduPilot answers item 0 with its own home position: compare the rest."""
    return items[1:] if autopilot == "ardupilot" else items


def run_download(args: argparse.Namespace) -> int:
    from flypath.mavlink import MavlinkError, compare_mission, download_mission
    from flypath.mission import write_wpl

    pf = _route(args.compare) if args.compare else None  # bad input first
    planned = _planned(args, pf, args.compare) if pf is not None else None
    try:
        items = download_mission(args.mavlink, **_link_options(args))
    except MavlinkError as exc:
        print(f"flypath: error: {printable(exc)}", file=sys.stderr)
        return EXIT_NO_PATH
    except KeyboardInterrupt:
        print("flypath: download cancelled (Ctrl-C)", file=sys.stderr)
        return EXIT_NO_PATH
    line = f"downloaded {len(items)} mission items from {args.mavlink}"
    if args.out:
        write_wpl(items, args.out)
        line += f"; wrote {args.out}"
    print(line)
    if planned is None or pf is None:
        return EXIT_OK
    frame, want = planned
    c = compare_mission(_comparable(items, args.autopilot), _comparable(want, args.autopilot),
                        pf.segments, frame)
    ok = c.items == c.planned and not c.max_distance_m > args.tolerance + WIRE_SLACK_M
    print(f"{'matches' if ok else 'differs from'} {args.compare}: {len(items)} items against "
          f"{len(want)} planned ({'identical' if c.identical else 'not identical'} on the "
          f"wire), {c.positioned} positions at most {c.max_distance_m:.3f} m from the route "
          f"(tolerance {args.tolerance:g} m + {WIRE_SLACK_M:g} m for the wire)")
    return EXIT_OK if ok else EXIT_NO_PATH

