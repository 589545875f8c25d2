r"""Mission export: routes as QGroundControl plans, WPL waypoint files, GeoJSON and CSV (the
MAVLink upload is :mod:`flypath.mavlink`).

Waypoints
    Autopilots fly polylines between waypoints, so the curve is sampled adaptively: a cubic
    piece is kept as one chord when all four of its control points lie within ``tolerance`` of
    that chord (the curve lies in their convex hull, so it is then within ``tolerance`` of the
    chord everywhere); otherwise it is split at ``t = 1/2`` (de Casteljau) and each half examined.

Coordinates
    Local metres (x east, y north) map to WGS84 latitude/longitude about ``origin``
    (:class:`flypath.world.geo.LocalFrame`).

Formats
    ``plan`` (QGroundControl JSON, version 2 mission of ``MAV_CMD_NAV_WAYPOINT`` items with
    ``frame`` ``MAV_FRAME_GLOBAL_RELATIVE_ALT``), ``wpl`` (``QGC WPL 110``, tab separated, 8
    decimals, written by our own writer; row 0 is the home position), ``geojson`` (a
    ``LineString`` in lon/lat/alt, RFC 7946) and ``csv`` (``seq, x, y, lat, lon, alt``).
"""

from __future__ import annotations

import csv
import json
import math
import os

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath._files import atomic_open
from flypath.errors import FlypathError, OptionError
from flypath.geometry import bezier
from flypath.limits import check_limit
from flypath.world.geo import LocalFrame

__all__ = ["ExportError", "waypoints", "LocalFrame", "write_mission", "read_plan", "read_wpl",
           "FORMATS"]

Float = NDArray[np.float64]
FORMATS = ("plan", "wpl", "geojson", "csv")
MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6


class ExportError(FlypathError, ValueError):
    """A mission cannot be written or uploaded."""


def _chord_dev2(seg: Float) -> float:
    a, b = seg[0], seg[3]
    d = b - a
    L2 = float(d @ d)
    worst = 0.0
    for p in seg[1:3]:
        if L2 == 0.0:
            dev = float((p - a) @ (p - a))
        else:
            t = min(1.0, max(0.0, float((p - a) @ d) / L2))
            q = a + t * d - p
            dev = float(q @ q)
        worst = max(worst, dev)
    return worst


def waypoints(segments: ArrayLike, tolerance: float = 0.05, max_depth: int = 24) -> Float:
    """Polyline vertices ``(n, 2)`` within ``tolerance`` (m) of the route (see the module doc)."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise OptionError("tolerance", tolerance, "must be a finite number > 0 (m)")
    check_limit("tolerance", tolerance)
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or segs.shape[1:] != (4, 2) or segs.shape[0] == 0:
        raise ExportError(f"a route needs segments (m >= 1, 4, 2), got {segs.shape}")
    tol2 = tolerance * tolerance
    out = [segs[0, 0]]
    for seg in segs:
        stack = [(seg, 0)]
        while stack:
            piece, depth = stack.pop()
            if _chord_dev2(piece) <= tol2 or depth >= max_depth:
                out.append(piece[3])
                continue
            left, right = bezier.split(piece, 0.5)
            stack.append((right, depth + 1))
            stack.append((left, depth + 1))
    return np.asarray(out)


def _mission_rows(points: Float, frame: LocalFrame, alt: float) -> list[tuple[float, float]]:
    ll = frame.to_lonlat(points)
    return [(float(lat), float(lon)) for lon, lat in ll]


def write_mission(segments: ArrayLike, path: str | os.PathLike[str], fmt: str, *,
                  origin: LocalFrame, alt: float = 30.0, tolerance: float = 0.05,
                  cruise_speed: float = 5.0) -> Float:
    """Write the route as ``fmt`` (one of :data:`FORMATS`); returns the waypoints ``(n, 2)``."""
    if fmt not in FORMATS:
        raise OptionError("format", fmt, f"must be one of {', '.join(FORMATS)}")
    if not (math.isfinite(alt) and alt > 0):
        raise OptionError("alt", alt, "must be a finite number > 0 (m above home)")
    pts = waypoints(segments, tolerance)
    rows = _mission_rows(pts, origin, alt)
    if fmt == "plan":
        items = [{
            "AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1,
            "autoContinue": True, "command": MAV_CMD_NAV_WAYPOINT, "doJumpId": i + 1,
            "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT, "params": [0, 0, 0, None, lat, lon, alt],
            "type": "SimpleItem",
        } for i, (lat, lon) in enumerate(rows)]
        plan = {
            "fileType": "Plan", "groundStation": "flypath", "version": 1,
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "rallyPoints": {"points": [], "version": 2},
            "mission": {"cruiseSpeed": cruise_speed, "firmwareType": 12, "hoverSpeed": 5,
                        "items": items, "plannedHomePosition": [rows[0][0], rows[0][1], 0],
                        "vehicleType": 2, "version": 2},
        }
        with atomic_open(path) as fh:
            json.dump(plan, fh, indent=1)
    elif fmt == "wpl":
        lines = ["QGC WPL 110"]
        home_lat, home_lon = rows[0]
        lines.append(_wpl_line(0, 1, MAV_FRAME_GLOBAL, home_lat, home_lon, 0.0))
        for i, (lat, lon) in enumerate(rows, start=1):
            lines.append(_wpl_line(i, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, lat, lon, alt))
        with atomic_open(path) as fh:
            fh.write("\n".join(lines) + "\n")
    elif fmt == "geojson":
        doc = {"type": "FeatureCollection", "features": [{
            "type": "Feature",
            "geometry": {"type": "LineString",
                         "coordinates": [[lon, lat, alt] for lat, lon in rows]},
            "properties": {"generator": "flypath", "tolerance_m": tolerance,
                           "origin": [origin.lat, origin.lon], "altitude_m": alt},
        }]}
        with atomic_open(path) as fh:
            json.dump(doc, fh, indent=1)
    else:
        with atomic_open(path, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["seq", "x", "y", "lat", "lon", "alt"])
            for i, ((x, y), (lat, lon)) in enumerate(zip(pts, rows, strict=True)):
                w.writerow([i, f"{x:.4f}", f"{y:.4f}", f"{lat:.8f}", f"{lon:.8f}", f"{alt:g}"])
    return pts


def _wpl_line(seq: int, current: int, frame: int, lat: float, lon: float, alt: float) -> str:
    vals = [str(seq), str(current), str(frame), str(MAV_CMD_NAV_WAYPOINT),
            "0.00000000", "0.00000000", "0.00000000", "0.00000000",
            f"{lat:.8f}", f"{lon:.8f}", f"{alt:.8f}", "1"]
    return "\t".join(vals)


def read_plan(path: str | os.PathLike[str]) -> list[tuple[float, float, float]]:
    """(lat, lon, alt) of the waypoint items of a QGroundControl ``.plan``."""
    with open(path, encoding="utf-8") as fh:
        plan = json.load(fh)
    try:
        items = plan["mission"]["items"]
        return [(float(it["params"][4]), float(it["params"][5]), float(it["params"][6]))
                for it in items if it.get("command") == MAV_CMD_NAV_WAYPOINT]
    except (KeyError, TypeError, IndexError) as exc:
        raise ExportError(f"{path}: not a QGroundControl plan ({exc})") from None


def read_wpl(path: str | os.PathLike[str]) -> list[tuple[float, float, float]]:
    """(lat, lon, alt) of the waypoints of a ``QGC WPL 110`` file (home row excluded), read with
    pymavlink's ``mavwp.MAVWPLoader``."""
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [(float(w.x), float(w.y), float(w.z)) for w in loader.wpoints[1:]]
