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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath._files import atomic_open
from flypath.errors import FlypathError, OptionError
from flypath.geometry import bezier
from flypath.limits import check_limit
from flypath.mission import (
    MAV_CMD,
    MAV_FRAME,
    MissionItem,
    read_plan,
    read_wpl,
    write_plan,
    write_wpl,
)
from flypath.trajectory import Ceiling, SpeedLimits, speed_profile
from flypath.world.geo import LocalFrame

__all__ = ["ExportError", "waypoints", "LocalFrame", "write_mission", "read_plan", "read_wpl",
           "FORMATS", "MISSION_FORMATS", "OFFBOARD_FORMATS", "AUTOPILOTS", "ENDS", "Mission",
           "build_mission", "acceptance_radii", "leg_speeds", "Setpoints", "offboard_setpoints",
           "write_offboard", "SPEED_STEP"]

Float = NDArray[np.float64]
MISSION_FORMATS = ("plan", "wpl")
OFFBOARD_FORMATS = ("offboard-csv", "px4-offboard", "ros2")
FORMATS = (*MISSION_FORMATS, "geojson", "csv", *OFFBOARD_FORMATS)
AUTOPILOTS = ("px4", "ardupilot")
ENDS = ("land", "hold", "rtl")
SPEED_STEP = 0.5
"""Commanded speeds are multiples of this (m/s), rounded down (see :func:`leg_speeds`)."""
MAX_RATE_HZ = 1000.0
"""Fastest setpoint rate (PX4 offboard wants at least 2 Hz; 1 kHz is beyond any controller)."""
ARDUPILOT_MIN_WPNAV_RADIUS = 0.05
"""ArduPilot's smallest ``WPNAV_RADIUS`` (5 cm)."""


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
    return _subdivide(segments, tolerance, max_depth)[0]


def _subdivide(segments: ArrayLike, tolerance: float, max_depth: int = 24
               ) -> tuple[Float, Float]:
    """:func:`waypoints` and, per vertex, where on the chain it lies: segment index plus the
    parameter (``i + t``)."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise OptionError("tolerance", tolerance, "must be a finite number > 0 (m)")
    check_limit("tolerance", tolerance)
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or segs.shape[1:] != (4, 2) or segs.shape[0] == 0:
        raise ExportError(f"a route needs segments (m >= 1, 4, 2), got {segs.shape}")
    tol2 = tolerance * tolerance
    out, where = [segs[0, 0]], [0.0]
    for i, seg in enumerate(segs):
        stack = [(seg, 0, 0.0, 1.0)]
        while stack:
            piece, depth, t0, t1 = stack.pop()
            if _chord_dev2(piece) <= tol2 or depth >= max_depth:
                out.append(piece[3])
                where.append(i + t1)
                continue
            left, right = bezier.split(piece, 0.5)
            mid = 0.5 * (t0 + t1)
            stack.append((right, depth + 1, mid, t1))
            stack.append((left, depth + 1, t0, mid))
    return np.asarray(out), np.asarray(where)


def _distance_at(segments: Float, where: Float, per: int = 256) -> Float:
    """Horizontal distance along the chain (m) at the places ``i + t`` (trapezoid on ``per``
    samples a segment, as :mod:`flypath.route3d` measures its profile's distances)."""
    t = np.linspace(0.0, 1.0, per + 1)
    d1 = bezier.derivative(segments, t, 1)
    speed = np.hypot(d1[..., 0], d1[..., 1])
    steps = 0.5 * (speed[:, 1:] + speed[:, :-1]) / per
    table = np.concatenate([[0.0], np.cumsum(steps)])
    return np.interp(np.asarray(where) * per, np.arange(table.size), table)


def profile_waypoints(segments: ArrayLike, route3d: Any, tolerance: float
                      ) -> tuple[Float, Float]:
    """A 3-D route's waypoints ``(n, 2)`` and their altitudes above the start ``(n,)``: the
    horizontal ones of :func:`waypoints` (half of ``tolerance``), and more along the climbs
    and descents, so that the straight line between two waypoints stays within half of
    ``tolerance`` of the profile too (a chord of ``z(s)`` over ``h`` strays at most
    ``max|z''| h^2 / 8``)."""
    segs = np.asarray(segments, dtype=float)
    pts, where = _subdivide(segs, tolerance / 2)
    s = _distance_at(segs, where)
    prof = route3d.profile
    bend = prof.piece_curvature()  # max |z''| per piece
    step = np.full(bend.shape, np.inf)
    step[bend > 0] = np.sqrt(8.0 * (tolerance / 2) / bend[bend > 0])
    leg_step = np.full(s.size - 1, np.inf)
    for j in np.flatnonzero(np.isfinite(step)):  # the legs that meet a climb or descent
        meets = (s[:-1] < prof.s[j + 1]) & (s[1:] > prof.s[j])
        leg_step[meets] = np.minimum(leg_step[meets], step[j])
    parts = np.maximum(1, np.ceil(np.diff(s) / leg_step).astype(int))
    frac = np.concatenate([np.arange(k) / k for k in parts])
    leg = np.repeat(np.arange(parts.size), parts)
    xy = np.vstack([pts[leg] + frac[:, None] * (pts[leg + 1] - pts[leg]), pts[-1:]])
    sd = np.concatenate([s[leg] + frac * (s[leg + 1] - s[leg]), s[-1:]])
    return xy, prof.at(sd) - route3d.start_z


# -- complete missions ----------------------------------------------------------------------------


def acceptance_radii(points: ArrayLike, corner_tolerance: float) -> tuple[Float, Float]:
    """Per waypoint, the acceptance radius ``r`` that keeps the autopilot's own corner within
    ``corner_tolerance`` of the polyline, and that bound ``r sin(theta) / 2``.

    A vehicle that turns once within ``r`` of a vertex and does not overshoot flies inside the
    triangle of the vertex and the two points ``r`` along the legs; its farthest point from
    the legs is the chord's midpoint, ``r sin(theta) / 2`` away (``theta``: the heading change).
    So ``r = 2 corner_tolerance / sin(theta)``, at most half the shorter leg (the circles of
    neighbouring waypoints do not overlap); the ends get ``corner_tolerance``, capped alike.
    """
    p = np.asarray(points, dtype=float)
    legs = np.diff(p, axis=0)
    length = np.hypot(legs[:, 0], legs[:, 1])
    half = 0.5 * np.minimum(np.r_[length[:1], length], np.r_[length, length[-1:]])
    r = np.minimum(corner_tolerance, half)
    if p.shape[0] > 2:
        u = legs / np.maximum(length, 1e-300)[:, None]
        sin = np.abs(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0])
        with np.errstate(divide="ignore"):
            r[1:-1] = np.minimum(np.where(sin > 0, 2 * corner_tolerance / sin, np.inf), half[1:-1])
        bound = np.r_[0.0, r[1:-1] * sin / 2, 0.0]
    else:
        bound = np.zeros(p.shape[0])
    return r, bound


def leg_speeds(segments: ArrayLike, points: ArrayLike, limits: SpeedLimits,
               ceiling: Ceiling | None = None) -> Float:
    """The speed to command on each leg ``(n - 1,)``: the slowest speed of the speed profile
    (:func:`flypath.trajectory.speed_profile`, flown from and to cruise: the climb after the
    take-off and the braking for the landing are the autopilot's) over the leg, rounded down
    to a multiple of :data:`SPEED_STEP` (at least one step). A leg's place along the route is
    its cumulative chord length scaled to the route's length. ``ceiling``: a 3-D route's
    (:func:`flypath.route3d.flight_ceiling`; the speeds are then horizontal)."""
    p = np.asarray(points, dtype=float)
    cruise = SpeedLimits(v_max=limits.v_max, a_lat_max=limits.a_lat_max,
                         a_long_max=limits.a_long_max, v_start=limits.v_max, v_end=limits.v_max)
    prof = speed_profile(segments, cruise, ceiling=ceiling)
    chord = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    s_wp = chord * (prof.s[-1] / chord[-1]) if chord[-1] > 0 else chord
    idx = np.clip(np.searchsorted(prof.s, s_wp), 0, prof.s.size - 1)
    lo = np.minimum.reduceat(prof.speed, idx[:-1]) if idx.size > 1 else prof.speed[:0]
    v = np.minimum(lo, prof.speed[idx[1:]]) if idx.size > 1 else lo
    # a leg with no sample of its own (reduceat gives the sample at its start) is covered too
    return np.maximum(SPEED_STEP, np.floor(v / SPEED_STEP + 1e-9) * SPEED_STEP)


@dataclass(frozen=True, eq=False)
class Mission:
    """A complete mission and how it was chosen."""

    items: list[MissionItem]
    """Item 0 home, then take-off, speed changes and waypoints, and the end."""
    waypoints: Float
    """The route's waypoints ``(n, 2)``, local metres, start and goal included."""
    radii: Float
    """Acceptance radius per waypoint (m)."""
    corner_bound: Float
    """Per waypoint, how far the autopilot's corner may stray from the polyline (m)."""
    speeds: Float
    """Commanded speed per leg (m/s)."""
    polyline_tolerance: float
    autopilot: str
    wpnav_radius_m: float | None
    """ArduPilot: the ``WPNAV_RADIUS`` (m, the one corner-cutting bound Copter has) that keeps
    every corner within the tolerance: the smallest acceptance radius, at least 5 cm."""
    altitudes: Float | None = None
    """Per waypoint, its altitude above home (m)."""


def build_mission(segments: ArrayLike, origin: LocalFrame, *, alt: float, tolerance: float,
                  autopilot: str = "px4", end: str = "land", limits: SpeedLimits | None = None,
                  home_alt: float = 0.0, route3d: Any = None) -> Mission:
    """The route as a complete mission: home, take-off to ``alt`` above home, the waypoints
    (half of ``tolerance`` for the polyline, half for the autopilot's corners:
    :func:`acceptance_radii`), a ``DO_CHANGE_SPEED`` wherever the commanded leg speed changes
    (:func:`leg_speeds`), and at the goal ``end``: ``land``, ``hold`` (loiter) or ``rtl``.

    With ``route3d`` (a :class:`flypath.route3d.Route3D` over ``segments``) the altitudes are
    its own, above the start (``alt`` is not used): the take-off to its first altitude, every
    waypoint at the profile's altitude (:func:`profile_waypoints`), and, where the goal's
    altitude is not where the profile ends, a waypoint above the goal at that altitude before
    ``end`` (a drop altitude; ``land`` at a goal on the ground lands from the profile's
    end)."""
    if autopilot not in AUTOPILOTS:
        raise OptionError("autopilot", autopilot, f"must be one of {', '.join(AUTOPILOTS)}")
    if end not in ENDS:
        raise OptionError("end", end, f"must be one of {', '.join(ENDS)}")
    if route3d is None and not (math.isfinite(alt) and alt > 0):
        raise OptionError("alt", alt, "must be a finite number > 0 (m above home)")
    limits = limits or SpeedLimits()
    ceiling = None
    if route3d is None:
        pts = waypoints(segments, tolerance / 2)
        alts = np.full(pts.shape[0], float(alt))
        takeoff = float(alt)
    else:
        from flypath.route3d import VERTICAL_MIN_M, flight_ceiling

        pts, alts = profile_waypoints(segments, route3d, tolerance)
        takeoff = float(alts[0]) if alts[0] > 0 else min(VERTICAL_MIN_M, float(alts.max()))
        ceiling = flight_ceiling(route3d, limits)
        goal_alt = route3d.goal_z - route3d.start_z
        if abs(goal_alt - alts[-1]) > 1e-9 and not (end == "land" and route3d.goal_z == 0):
            pts, alts = np.vstack([pts, pts[-1:]]), np.r_[alts, goal_alt]
    radii, bound = acceptance_radii(pts, tolerance / 2)
    speeds = leg_speeds(segments, pts, limits, ceiling)
    ll = origin.to_lonlat(pts)
    lat, lon = ll[:, 1].astype(float), ll[:, 0].astype(float)
    yaw = math.nan if autopilot == "px4" else 0.0  # PX4: NaN keeps its yaw mode
    rel, none = MAV_FRAME["global_relative_alt"], MAV_FRAME["mission"]
    items = [MissionItem(MAV_CMD["waypoint"], MAV_FRAME["global"], (0.0, 0.0, 0.0, 0.0),
                         lat[0], lon[0], home_alt),
             MissionItem(MAV_CMD["takeoff"], rel, (0.0, 0.0, 0.0, yaw), lat[0], lon[0], takeoff)]
    commanded = math.nan
    for k in range(1, pts.shape[0]):
        if speeds[k - 1] != commanded:
            commanded = float(speeds[k - 1])
            items.append(MissionItem(MAV_CMD["change_speed"], none,
                                     (1.0, commanded, -1.0, 0.0), 0.0, 0.0, 0.0))
        items.append(MissionItem(MAV_CMD["waypoint"], rel, (0.0, float(radii[k]), 0.0, yaw),
                                 lat[k], lon[k], float(alts[k])))
    items.append(_end_item(end, lat[-1], lon[-1], float(alts[-1]), yaw))
    wpnav = max(ARDUPILOT_MIN_WPNAV_RADIUS, float(radii.min())) if autopilot == "ardupilot" \
        else None
    return Mission(items, pts, radii, bound, speeds, tolerance / 2, autopilot, wpnav, alts)


def _end_item(end: str, lat: float, lon: float, alt: float, yaw: float) -> MissionItem:
    rel = MAV_FRAME["global_relative_alt"]
    if end == "land":
        return MissionItem(MAV_CMD["land"], rel, (0.0, 0.0, 0.0, yaw), lat, lon, 0.0)
    if end == "hold":
        return MissionItem(MAV_CMD["loiter_unlim"], rel, (0.0, 0.0, 0.0, yaw), lat, lon, alt)
    return MissionItem(MAV_CMD["rtl"], MAV_FRAME["mission"], (0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0)


def write_mission(segments: ArrayLike, path: str | os.PathLike[str], fmt: str, *,
                  origin: LocalFrame, alt: float = 30.0, tolerance: float = 0.05,
                  autopilot: str = "px4", end: str = "land",
                  limits: SpeedLimits | None = None, route3d: Any = None) -> Mission:
    """Write the route as ``fmt`` (``plan``, ``wpl``, ``geojson`` or ``csv``; the offboard
    formats: :func:`write_offboard`); returns the mission (:func:`build_mission`; with
    ``route3d``, at its altitudes)."""
    if fmt not in FORMATS or fmt in OFFBOARD_FORMATS:
        raise OptionError("format", fmt, f"must be one of {', '.join(FORMATS[:4])}")
    limits = limits or SpeedLimits()
    m = build_mission(segments, origin, alt=alt, tolerance=tolerance, autopilot=autopilot,
                      end=end, limits=limits, route3d=route3d)
    alts = m.altitudes if m.altitudes is not None else np.full(len(m.waypoints), alt)
    if fmt == "plan":
        write_plan(m.items, path, autopilot=autopilot, cruise_speed=limits.v_max,
                   hover_speed=limits.v_max)
    elif fmt == "wpl":
        write_wpl(m.items, path)
    elif fmt == "geojson":
        _write_geojson(m.waypoints, path, origin, alts, tolerance)
    else:
        _write_csv(m.waypoints, path, origin, alts)
    return m


def _write_geojson(pts: Float, path: str | os.PathLike[str], origin: LocalFrame, alts: Float,
                   tolerance: float) -> None:
    ll = origin.to_lonlat(pts)
    level = bool(np.all(alts == alts[0]))
    doc = {"type": "FeatureCollection", "features": [{
        "type": "Feature",
        "geometry": {"type": "LineString",
                     "coordinates": [[float(lon), float(lat), float(z)]
                                     for (lon, lat), z in zip(ll, alts, strict=True)]},
        "properties": {"generator": "flypath", "tolerance_m": tolerance,
                       "origin": [origin.lat, origin.lon],
                       "altitude_m": float(alts[0]) if level else None},
    }]}
    with atomic_open(path) as fh:
        json.dump(doc, fh, indent=1)


def _write_csv(pts: Float, path: str | os.PathLike[str], origin: LocalFrame, alts: Float
               ) -> None:
    ll = origin.to_lonlat(pts)
    with atomic_open(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["seq", "x", "y", "lat", "lon", "alt"])
        for i, ((x, y), (lon, lat), z) in enumerate(zip(pts, ll, alts, strict=True)):
            w.writerow([i, f"{x:.4f}", f"{y:.4f}", f"{lat:.8f}", f"{lon:.8f}", f"{z:g}"])


# -- offboard trajectory ------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Setpoints:
    """Time-stamped setpoints at a fixed rate, ENU (x east, y north, z up) relative to the
    route's start (the take-off point: where the vehicle's local frame has its origin)."""

    t: Float
    """Seconds from the start of the route ``(n,)``."""
    position: Float
    """``(n, 3)`` m."""
    velocity: Float
    """``(n, 3)`` m/s."""
    acceleration: Float
    """``(n, 3)`` m/s²."""
    yaw: Float
    """Heading ``(n,)``, rad counter-clockwise from east (ENU), unwrapped."""
    yaw_rate: Float
    """``(n,)`` rad/s, counter-clockwise positive (curvature x speed)."""


def offboard_setpoints(segments: ArrayLike, rate: float, *, alt: float = 30.0,
                       limits: SpeedLimits | None = None, route3d: Any = None) -> Setpoints:
    """The speed profile (:func:`flypath.trajectory.speed_profile`, from and to a hover)
    resampled at ``rate`` Hz (the distance within each of its steps from its constant
    acceleration, the positions the route's there, the rest interpolated in time; the last
    setpoint at the end), at ``alt`` m above the start; with ``route3d``, at its profile's
    altitudes above the start (the climbs' speed ceiling in the profile; the vertical take-off
    and landing, before the first setpoint and after the last, are not in them)."""
    if not (math.isfinite(rate) and 0 < rate <= MAX_RATE_HZ):
        raise OptionError("rate", rate, f"must be a number in (0, {MAX_RATE_HZ:g}] (Hz)")
    segs = np.asarray(segments, dtype=float)
    limits = limits or SpeedLimits()
    ceiling = None
    if route3d is not None:
        from flypath.route3d import flight_ceiling

        ceiling = flight_ceiling(route3d, limits)
    prof = speed_profile(segs, limits, ceiling=ceiling)
    n = int(math.floor(prof.duration_s * rate + 1e-9)) + 1
    t = np.arange(n) / rate
    if t[-1] < prof.duration_s:
        t = np.r_[t, prof.duration_s]

    def at(values: Float) -> Float:
        return np.interp(t, prof.t, values)

    # the distance flown by t: the speed is linear in time between the profile's samples (its
    # distances are their trapezoids), so the distance is quadratic there; the positions are
    # then the route's at that distance, where the profile's samples lie close together
    k = np.clip(np.searchsorted(prof.t, t, side="right") - 1, 0, len(prof.t) - 2)
    span, tau = prof.t[k + 1] - prof.t[k], t - prof.t[k]
    dv = prof.speed[k + 1] - prof.speed[k]
    a_step = np.divide(dv, span, out=np.zeros_like(dv), where=span > 0)
    s = np.minimum(prof.s[k] + prof.speed[k] * tau + 0.5 * a_step * tau**2, prof.s[-1])

    def along(values: Float) -> Float:
        return np.interp(s, prof.s, values)

    zeros = np.zeros_like(t)
    z, vz, az = zeros + alt, zeros, zeros
    if route3d is not None:  # z(s): vz = v z', az = a_long z' + v^2 z''
        # the profile's distances (its samples' arc lengths) end where the speed profile's do
        sz = s * (route3d.profile.length / prof.s[-1])
        slope, bend = route3d.profile.at(sz, 1), route3d.profile.at(sz, 2)
        v = at(prof.speed)
        z = route3d.profile.at(sz) - route3d.start_z
        vz, az = v * slope, at(prof.a_long) * slope + v * v * bend
    start = segs[0, 0]
    position = np.column_stack([along(prof.position[:, 0]) - start[0],
                                along(prof.position[:, 1]) - start[1], z])
    velocity = np.column_stack([at(prof.velocity[:, 0]), at(prof.velocity[:, 1]), vz])
    accel = np.column_stack([at(prof.acceleration[:, 0]), at(prof.acceleration[:, 1]), az])
    yaw = at(np.unwrap(prof.heading))
    return Setpoints(t, position, velocity, accel, yaw, at(prof.curvature * prof.speed))


def enu_to_ned(v: Float) -> Float:
    """``(n, 3)`` ENU -> NED: north = y, east = x, down = -z."""
    return np.column_stack([v[:, 1], v[:, 0], -v[:, 2]])


def yaw_enu_to_ned(yaw: Float) -> Float:
    """ENU yaw (counter-clockwise from east) -> NED yaw (clockwise from north), in (-pi, pi]."""
    y = math.pi / 2 - np.asarray(yaw, dtype=float)
    return np.pi - np.mod(np.pi - y, 2 * np.pi)


OFFBOARD_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "yaw", "yaw_rate")
PX4_COLUMNS = ("timestamp_us", "position_n", "position_e", "position_d", "velocity_n",
               "velocity_e", "velocity_d", "acceleration_n", "acceleration_e",
               "acceleration_d", "yaw", "yawspeed")
"""Columns of ``offboard-csv`` (ENU) and ``px4-offboard`` (PX4 ``TrajectorySetpoint``, NED;
``timestamp_us`` from the start of the route)."""


def write_offboard(sp: Setpoints, path: str | os.PathLike[str], fmt: str) -> None:
    """Write setpoints as ``offboard-csv``, ``px4-offboard`` or ``ros2`` (see the module
    doc and docs/export-import.md)."""
    if fmt == "ros2":
        _write_ros2(sp, path)
        return
    if fmt == "offboard-csv":
        head, rows = OFFBOARD_COLUMNS, np.column_stack(
            [sp.t, sp.position, sp.velocity, sp.acceleration, sp.yaw, sp.yaw_rate])
    elif fmt == "px4-offboard":
        head, rows = PX4_COLUMNS, np.column_stack(
            [np.round(sp.t * 1e6), enu_to_ned(sp.position), enu_to_ned(sp.velocity),
             enu_to_ned(sp.acceleration), yaw_enu_to_ned(sp.yaw), -sp.yaw_rate])
    else:
        raise OptionError("format", fmt, f"must be one of {', '.join(OFFBOARD_FORMATS)}")
    with atomic_open(path, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        w.writerows([[f"{v:.9g}" for v in row] for row in rows + 0.0])  # no "-0"


def _xyz(v: Float) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _write_ros2(sp: Setpoints, path: str | os.PathLike[str]) -> None:
    """A ``trajectory_msgs/MultiDOFJointTrajectory`` as JSON (ENU, REP 103): one joint, the
    vehicle's ``base_link``, in frame ``flypath_start`` (ENU about the take-off point)."""
    half = sp.yaw / 2
    points = [{
        "transforms": [{"translation": _xyz(p),
                        "rotation": {"x": 0.0, "y": 0.0, "z": float(math.sin(h)),
                                     "w": float(math.cos(h))}}],
        "velocities": [{"linear": _xyz(v), "angular": {"x": 0.0, "y": 0.0, "z": float(w)}}],
        "accelerations": [{"linear": _xyz(a), "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}],
        "time_from_start": {"sec": int(t // 1), "nanosec": int(round((t % 1) * 1e9)) % 10**9},
    } for t, p, v, a, h, w in zip(sp.t, sp.position, sp.velocity, sp.acceleration, half,
                                  sp.yaw_rate, strict=True)]
    doc = {"header": {"frame_id": "flypath_start", "stamp": {"sec": 0, "nanosec": 0}},
           "joint_names": ["base_link"], "points": points}
    with atomic_open(path) as fh:
        json.dump(doc, fh, allow_nan=False)
