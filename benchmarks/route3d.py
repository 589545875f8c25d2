"""3-D routes (take-off, climb, cruise, descent, landing) on generated cities and a real OSM
scene: success, the 3-D verification, the limits, the length against the 3-D lower bound, the
time to the route, and the gain over the best 2-D route at a fixed cruise altitude.

    python benchmarks/route3d.py --out docs/results/route3d

Scenes (both with the altitude band 30-90 m, ``"altitude": {"min": 30, "max": 90}``, start and
goal on the ground):

* **cities**: ``generate_city(1000, seed=s, heights=(5, 100))`` for s = 0-19 (``--seeds``),
  buildings 5-100 m tall, the city's own start and goal;
* **helsinki**: ``benchmarks/data/osm/helsinki-buildings.geojson`` (446 OSM buildings of
  central Helsinki, 150 with a height after ``import_geojson(..., origin=(60.164, 24.935))``,
  the others walls to any altitude), 20 start/goal problems (``--problems``) drawn by
  ``numpy.random.default_rng(0)``: points uniform in the map's bounds at least 20 m from its
  edges, each at least margin + 3 m (5 m) from every footprint, start and goal at least 600 m
  apart (first the start, then goals for it; the points are in ``runs.csv``), and connected
  in the layer at the band's ceiling (a finite 2-D lower bound at 90 m): a point in a
  courtyard closed by buildings without a height (walls to any altitude) has no route at any
  altitude; such draws are left out and named in ``summary.md``.

Per problem, default vehicle (``delivery-quad``) and planner (``flyable``, seed 0):

* **3-D (time)**: ``plan_3d(scene)`` (objective ``"time"``, cruise altitudes 30, 45, 60, 75,
  90 m): found, verified (``verify_route3d``: no collision in the layer nor with a roof, and
  curvature, climb and descent slopes and the jerk across the osculating plane (``v^3 K tau``
  flown with the route's speed profile) within the vehicle's limits; the measured
  values and the limits are in ``runs.csv``), certified (``certify_route3d``: proven clear of
  walls, zones and roofs, and the curvature and slopes bounded in closed form; the pieces
  left undecided, the curvature bound and the subdivision levels it used are in ``runs.csv``),
  its curve as 3-D Bézier pieces (degree 7) certified (``certify_curve3d``: the pieces' hulls
  against the prisms, curvature, slopes and that jerk bounded over each piece; the bounds, the
  fit to the profile, the largest curvature jump at a join and the time to fit and certify
  the curve alone are in ``runs.csv``),
  the chosen cruise altitude, the 3-D length, the
  whole trip time (``trip_time``) and the time to the route: ``Plan3D.time_s`` (every
  altitude planned, the profile built, the route verified) and the wall clock around the call;
  ``first_route_s`` is the planning time up to the first altitude that gave a route.
  Where the length goes: ``horizontal_vs_hbound`` is the route's horizontal length over the
  2-D lower bound in its own layer, ``legs_m`` the vertical take-off plus landing.
* **3-D (length)**: ``plan_3d(scene, objective="length")``, its length (``--no-length``: not
  run).

``--planner NAME`` plans the layers of both 3-D plans with that planner (``plan_3d(scene,
planner=NAME)``; ``g2-bezier-rrt``: the 3-D ``g2-bezier-rrt``); the 2-D comparisons keep the
default planner.
* **bound**: ``lower_bound_3d(scene)`` (levels every 5 m), timed; ``*_vs_bound`` is the 3-D
  length over it (the issue's target: <= 1.05).
* **best 2-D**: what flypath flew before, a level route in the layer at z for each of the same
  altitudes, ``flypath.plan(scene.at_altitude(z), vehicle=v, kappa_max=v.kappa_max)`` (the
  full curvature limit, as a 2-D plan has it), with a vertical climb from the start's altitude
  to z at ``climb_mps`` (3 m/s) and a vertical descent to the goal's at ``descent_mps``
  (1.5 m/s): length = horizontal arc length + both vertical legs, trip = the speed profile's
  duration (``speed_profile(segments, SpeedLimits.for_vehicle(v))``) + the legs' times. The
  best over z by trip time and, separately, by length; ``*_vs_2d`` is the 3-D (time) route's
  trip and length over them.
* **walls**: the 2-D route around every building (the scene without heights) at 30 m, its
  trip time the same way (``trip_vs_walls``).

Writes ``runs.csv`` (one row per problem), ``summary.md``, ``route3d.png`` (box plots) and
``example-city.png`` / ``example-helsinki.png`` (``route3d_figure`` of the first city's and the
first Helsinki problem's route).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

BAND = {"min": 30, "max": 90}
HELSINKI = Path(__file__).parent / "data" / "osm" / "helsinki-buildings.geojson"
ORIGIN = (60.164, 24.935)
EDGE_M, CLEAR_EXTRA_M, APART_M = 20.0, 3.0, 600.0
TARGET = 1.05
WALLS_AT_M = 30.0
KINDS = ("city", "helsinki")
KEYS = ["kind", "problem", "start_x", "start_y", "goal_x", "goal_y", "obstacles", "heights",
        "found", "verified", "certified", "cert_undecided", "cert_kappa_bound",
        "cert_levels", "curve_certified", "curve_pieces", "curve_fit_m",
        "curve_kappa_bound", "curve_kappa_tau_bound", "curve_jerk_bound", "curve_climb_bound",
        "curve_descent_bound",
        "curve_joins_kappa_gap", "curve_s", "collides", "within_limits", "roof_hits",
        "min_roof_clearance_m",
        "kappa_max", "kappa_limit", "kappa_tau_max", "kappa_tau_limit", "jerk_across_max",
        "jerk_limit", "tau_turning_max",
        "climb_slope_max", "climb_limit", "descent_slope_max", "descent_limit", "altitude_m",
        "takeoff_m", "landing_m", "legs_m", "horizontal_m", "hbound_m", "horizontal_vs_hbound",
        "length_m", "trip_s", "time_s", "wall_s", "first_route_s",
        "bound_m", "bound_s", "length_vs_bound", "len_found", "len_verified", "len_altitude_m",
        "len_length_m", "len_time_s", "len_length_vs_bound", "cands_3d", "cands_2d",
        "best2d_trip_alt", "best2d_trip_s", "best2d_len_alt", "best2d_length_m",
        "trip_vs_2d", "length_vs_2d", "walls_found", "walls_length_m", "walls_trip_s",
        "trip_vs_walls"]


# -- scenes -----------------------------------------------------------------------------------

def _with_band(d: dict[str, Any]) -> Any:
    from flypath.world.scenario import load_scenario

    d = dict(d)
    d["altitude"] = dict(BAND)
    return load_scenario(d)


def city(seed: int) -> Any:
    from flypath.world.generate import generate_city

    return _with_band(generate_city(1000.0, seed=seed, heights=(5.0, 100.0)).to_dict())


def _helsinki_dict() -> dict[str, Any]:
    """The imported scene; its start and goal are set per problem. Imported twice: the bounds
    enclose the start and goal, so the second import puts them on a footprint's first corner
    (the bounds are then the buildings' own plus the importer's pad)."""
    from flypath.world.importers import import_geojson

    first = import_geojson(HELSINKI, origin=ORIGIN, start=(0.0, 0.0), goal=(0.0, 0.0))
    p = first["obstacles"][0]["points"][0]
    return import_geojson(HELSINKI, origin=ORIGIN, start=p, goal=p)


def helsinki_problems(n: int, seed: int = 0
                      ) -> tuple[dict[str, Any], list[tuple[Any, Any]], list[tuple[Any, Any]]]:
    """The scene data, ``n`` start/goal pairs (module docstring) and the pairs left out as not
    connected at the band's ceiling."""
    import shapely

    from flypath.route3d import footprint_geometry
    from flypath.world.obstacles import Circle
    from flypath.world.shortest import lower_bound

    d = _helsinki_dict()
    corner = [float(c) + 1.0 for c in d["bounds"]["min"]]  # >= 9 m from every footprint
    scene = _with_band({**d, "start": corner, "goal": [corner[0] + 1.0, corner[1]]})
    geoms = [footprint_geometry(o) for o in scene.obstacles]
    radius = np.array([o.radius if isinstance(o, Circle) else 0.0 for o in scene.obstacles])
    tree = shapely.STRtree(geoms)
    need = float(scene.safety_margin) + CLEAR_EXTRA_M
    lo = np.asarray(d["bounds"]["min"], float) + EDGE_M
    hi = np.asarray(d["bounds"]["max"], float) - EDGE_M
    rng = np.random.default_rng(seed)
    top = scene.at_altitude(float(BAND["max"])).world()

    def clear() -> np.ndarray:
        while True:
            p = rng.uniform(lo, hi)
            pt = shapely.Point(p)
            near = tree.query(pt, predicate="dwithin", distance=need + radius.max(initial=0.0))
            if all(shapely.distance(pt, geoms[i]) - radius[i] >= need for i in near):
                return p

    out: list[tuple[Any, Any]] = []
    dropped: list[tuple[Any, Any]] = []
    while len(out) < n:
        s = clear()
        for _ in range(50):
            g = clear()
            if np.hypot(*(g - s)) >= APART_M:
                pair = (s.round(2).tolist(), g.round(2).tolist())
                h, _ = lower_bound(top.obstacles, tuple(pair[0]), tuple(pair[1]), top.lo,
                                   top.hi, margin=top.margin)
                (out if np.isfinite(h) else dropped).append(pair)
                break
    return d, out, dropped


# -- measurements -----------------------------------------------------------------------------

def _best_2d(scene: Any, zs: list[float], v: Any) -> tuple[dict[str, Any], str]:
    """The level route in the layer at each z (module docstring): the best by trip and by
    length, and a ``z:trip:length`` list."""
    import flypath
    from flypath.geometry import bezier
    from flypath.trajectory import SpeedLimits, speed_profile

    limits = SpeedLimits.for_vehicle(v)
    found = []
    for z in zs:
        res = flypath.plan(scene.at_altitude(z), vehicle=v, kappa_max=v.kappa_max)
        if not res.success:
            continue
        up, down = z - scene.start_altitude, z - scene.goal_altitude
        flight = speed_profile(res.segments, limits).duration_s
        length = float(bezier.arc_length(res.segments).sum()) + up + down
        found.append((z, flight + up / v.climb_mps + down / v.descent_mps, length))
    text = ";".join(f"{z:g}:{t:.1f}:{ln:.1f}" for z, t, ln in found)
    if not found:
        return {}, text
    bt, bl = min(found, key=lambda c: c[1]), min(found, key=lambda c: c[2])
    return {"best2d_trip_alt": bt[0], "best2d_trip_s": bt[1], "best2d_len_alt": bl[0],
            "best2d_length_m": bl[2]}, text


def _walls(scene_dict: dict[str, Any], v: Any) -> dict[str, Any]:
    """The route around every building (no heights) at :data:`WALLS_AT_M`."""
    import flypath
    from flypath.geometry import bezier
    from flypath.trajectory import SpeedLimits, speed_profile
    from flypath.world.scenario import load_scenario

    d = dict(scene_dict)
    d.pop("altitude", None)
    # every building a wall, from the ground up (a bridge too)
    d["obstacles"] = [{k: x for k, x in o.items() if k not in ("height", "base")}
                      for o in d["obstacles"]]
    res = flypath.plan(load_scenario(d), vehicle=v)
    if not res.success:
        return {"walls_found": False}
    flight = speed_profile(res.segments, SpeedLimits.for_vehicle(v)).duration_s
    return {"walls_found": True,
            "walls_length_m": float(bezier.arc_length(res.segments).sum()) + 2 * WALLS_AT_M,
            "walls_trip_s": flight + WALLS_AT_M / v.climb_mps + WALLS_AT_M / v.descent_mps}


def _horizontal(scene: Any, plan: Any) -> dict[str, Any]:
    """The chosen route's horizontal length and the 2-D lower bound in its layer."""
    from flypath.geometry import bezier
    from flypath.world.shortest import lower_bound

    world = scene.at_altitude(plan.route.cruise_m).world()
    h, _ = lower_bound(world.obstacles, scene.start, scene.goal, world.lo, world.hi,
                       margin=world.margin)
    horizontal = float(bezier.arc_length(plan.route.segments).sum())
    return {"horizontal_m": horizontal, "hbound_m": h, "horizontal_vs_hbound": horizontal / h}


def _verdict(plan: Any) -> dict[str, Any]:
    ver, route = plan.verification, plan.route
    if route is None or ver is None:
        return {"found": False, "verified": False}
    lim = ver.limits
    first, acc = None, 0.0
    for c in plan.candidates:
        acc += c.plan_s
        if c.found:
            first = acc
            break
    from flypath.plan3d import curve_of

    cert, curve = plan.certificate, plan.curve_certificate
    t = time.perf_counter()
    if curve is not None:  # timed again: plan_3d's time holds it, but not on its own
        curve_of(plan.scene, route, lim)
    return {"found": True, "verified": ver.ok, "collides": ver.collides,
            "curve_certified": curve is not None and curve.ok,
            "curve_pieces": None if curve is None else curve.pieces,
            "curve_fit_m": None if plan.curve is None else plan.curve.fit_error_m,
            "curve_kappa_bound": None if curve is None else curve.kappa_bound,
            "curve_kappa_tau_bound": None if curve is None else curve.kappa_tau_bound,
            "curve_jerk_bound": None if curve is None else curve.jerk_across_bound,
            "curve_climb_bound": None if curve is None else curve.climb_slope_bound,
            "curve_descent_bound": None if curve is None else curve.descent_slope_bound,
            "curve_joins_kappa_gap": None if curve is None else curve.join_curvature_gap,
            "curve_s": time.perf_counter() - t,
            "certified": cert is not None and cert.ok,
            "cert_undecided": None if cert is None else cert.roof_undecided,
            "cert_kappa_bound": None if cert is None else cert.kappa_bound,
            "cert_levels": None if cert is None else cert.levels,
            "within_limits": ver.within_limits, "roof_hits": ver.roof_hits,
            "min_roof_clearance_m": ver.min_roof_clearance_m, "kappa_max": ver.kappa_max,
            "kappa_limit": lim["kappa_max"], "kappa_tau_max": ver.kappa_tau_max,
            "kappa_tau_limit": lim["kappa_tau_max"], "jerk_across_max": ver.jerk_across_max,
            "jerk_limit": lim["j_max"], "tau_turning_max": ver.tau_turning_max,
            "climb_slope_max": ver.climb_slope_max, "climb_limit": lim["climb_slope"],
            "descent_slope_max": ver.descent_slope_max, "descent_limit": lim["descent_slope"],
            "altitude_m": route.cruise_m, "takeoff_m": route.takeoff_m,
            "landing_m": route.landing_m, "length_m": plan.length_m, "trip_s": plan.trip_s,
            "time_s": plan.time_s, "first_route_s": first,
            # a trip not computed (slower than the chosen by its bound): ">" the bound
            "cands_3d": ";".join(f"{c.altitude_m:g}:"
                                 + (f">{c.trip_bound_s:.1f}" if math.isnan(c.trip_s)
                                    else f"{c.trip_s:.1f}") + f":{c.length_m:.1f}"
                                 for c in plan.candidates if c.found)}


def measure(scene: Any, walls: bool = True, planner: str | None = None,
            by_length: bool = True) -> tuple[dict[str, Any], Any]:
    """One problem's row (module docstring) and its 3-D (time) plan; ``planner`` plans the
    layers of both 3-D plans (default ``flyable``); without ``by_length`` the 3-D (length)
    plan is skipped."""
    from flypath.plan3d import candidates, lower_bound_3d, plan_3d
    from flypath.vehicle import load_vehicle

    v = load_vehicle(None)
    t0 = time.perf_counter()
    opts = {} if planner is None else {"planner": planner}
    plan = plan_3d(scene, **opts)
    row: dict[str, Any] = {**_verdict(plan), "wall_s": time.perf_counter() - t0,
                           "obstacles": len(scene.obstacles),
                           "heights": sum(h is not None for h in scene.heights),
                           "start_x": scene.start[0], "start_y": scene.start[1],
                           "goal_x": scene.goal[0], "goal_y": scene.goal[1]}
    t0 = time.perf_counter()
    row["bound_m"] = lower_bound_3d(scene)
    row["bound_s"] = time.perf_counter() - t0
    if by_length:
        by_len = plan_3d(scene, objective="length", **opts)
        row.update(len_found=by_len.route is not None, len_time_s=by_len.time_s,
                   len_verified=by_len.success, len_length_m=by_len.length_m,
                   len_altitude_m=by_len.route.cruise_m if by_len.route is not None else None)
    settled = plan.scene if plan.scene is not None else scene
    if plan.route is not None:
        row.update(_horizontal(settled, plan))
    best, row["cands_2d"] = _best_2d(settled, candidates(settled), v)
    row.update(best)
    if walls:
        row.update(_walls(scene.to_dict(), v))
    if plan.route is not None:
        row["legs_m"] = abs(plan.route.takeoff_m) + abs(plan.route.landing_m)
    _ratios(row)
    return row, plan


def _ratios(row: dict[str, Any]) -> None:
    for key, num, den in (("length_vs_bound", "length_m", "bound_m"),
                          ("len_length_vs_bound", "len_length_m", "bound_m"),
                          ("trip_vs_2d", "trip_s", "best2d_trip_s"),
                          ("length_vs_2d", "length_m", "best2d_length_m"),
                          ("trip_vs_walls", "trip_s", "walls_trip_s")):
        a, b = row.get(num), row.get(den)
        if a is not None and b and np.isfinite(a) and np.isfinite(b):
            row[key] = a / b


# -- the run ----------------------------------------------------------------------------------

def _cases(args: argparse.Namespace) -> tuple[list[tuple[str, int, Any]], list[str]]:
    """(kind, problem, a function giving its scene) per problem, and notes on the problems."""
    cases: list[tuple[str, int, Any]] = []
    notes: list[str] = []
    if not args.skip_cities:
        cases += [("city", s, (lambda s=s: city(s))) for s in args.seeds]
    if not args.skip_helsinki and args.problems > 0:
        d, probs, dropped = helsinki_problems(args.problems)
        for i, (s, g) in enumerate(probs):
            cases.append(("helsinki", i, (lambda s=s, g=g: _with_band({**d, "start": s,
                                                                       "goal": g}))))
        notes += [f"Helsinki: the draw {s} -> {g} left out, no route at the band's ceiling "
                  f"(a point in a courtyard closed by buildings without a height)"
                  for s, g in dropped]
    return cases, notes


def _example(plan: Any, path: Path, title: str) -> None:
    from flypath.plotting.route3d import route3d_figure

    if plan.route is None:
        return
    fig = route3d_figure(plan, title=title)
    fig.savefig(path, dpi=110)


def run(args: argparse.Namespace, out: Path) -> tuple[list[dict[str, Any]], list[str]]:
    rows = []
    examples = {"city": False, "helsinki": False}
    cases, notes = _cases(args)
    for kind, prob, make in tqdm(cases, desc="problems", unit="problem"):
        row, plan = measure(make(), walls=not args.no_walls, planner=args.planner,
                            by_length=not args.no_length)
        rows.append({"kind": kind, "problem": prob, **row})
        if not examples[kind]:
            examples[kind] = True
            name = f"seed {prob}" if kind == "city" else f"problem {prob}"
            where = "1 km city" if kind == "city" else "Helsinki (OSM)"
            cruise = f": cruise {plan.route.cruise_m:g} m" if plan.route is not None else ""
            _example(plan, out / f"example-{kind}.png", f"{where}, {name}{cruise}")
    return rows, notes


def _write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=KEYS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r.get(k), float) else r.get(k, ""))
                        for k in KEYS})


# -- the summary ------------------------------------------------------------------------------

def _vals(sel: list[dict[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in sel
            if r.get(key) is not None and np.isfinite(float(r[key]))]


def _med(sel: list[dict[str, Any]], key: str, fmt: str = ".3f") -> str:
    v = _vals(sel, key)
    return format(statistics.median(v), fmt) if v else "–"


def _max(sel: list[dict[str, Any]], key: str, fmt: str = ".3f") -> str:
    v = _vals(sel, key)
    return format(max(v), fmt) if v else "–"


def _margin_used(sel: list[dict[str, Any]], key: str, lim: str) -> str:
    """The largest measured value over its limit."""
    v = [float(r[key]) / float(r[lim]) for r in sel if r.get(key) is not None and r.get(lim)]
    return f"{max(v):.3f}" if v else "–"


def _counts(sel: list[dict[str, Any]], key: str) -> str:
    vals = [r[key] for r in sel if r.get(key) is not None]
    return ", ".join(f"{z:g} m: {vals.count(z)}" for z in sorted(set(vals))) or "–"


def _table(kind: str, sel: list[dict[str, Any]]) -> list[str]:
    n = len(sel)
    found = sum(bool(r.get("found")) for r in sel)
    ver = sum(bool(r.get("verified")) for r in sel)
    cert = sum(bool(r.get("certified")) for r in sel)
    curve = sum(bool(r.get("curve_certified")) for r in sel)
    lim = sum(bool(r.get("within_limits")) for r in sel)
    coll = sum(bool(r.get("collides")) for r in sel)
    under = sum(r.get("length_vs_bound", np.inf) <= TARGET for r in sel)
    under_l = sum(r.get("len_length_vs_bound", np.inf) <= TARGET for r in sel)
    title = {"city": "Generated cities (1 km, buildings 5-100 m)",
             "helsinki": "Helsinki (OSM, 446 buildings, 150 with heights)"}[kind]
    rows = [
        ("problems", f"{n}"),
        ("found (SR)", f"{found}/{n} ({100.0 * found / n:.0f} %)"),
        ("verified in 3-D (no collision, limits held)", f"{ver}/{n}"),
        ("certified in 3-D (proven clear, curvature and slopes bounded)", f"{cert}/{n}"),
        ("its 3-D Bézier curve certified (clear; curvature, jerk across its plane, slopes "
         "bounded)", f"{curve}/{n}"),
        ("the curve's bounds / limit, largest: curvature, jerk across its plane, climb, "
         "descent",
         f"{_margin_used(sel, 'curve_kappa_bound', 'kappa_limit')}, "
         f"{_margin_used(sel, 'curve_jerk_bound', 'jerk_limit')}, "
         f"{_margin_used(sel, 'curve_climb_bound', 'climb_limit')}, "
         f"{_margin_used(sel, 'curve_descent_bound', 'descent_limit')}"),
        ("the curve: pieces, fit to the profile (m), largest curvature jump at a join "
         "(1/m), time to fit and certify (s): medians",
         f"{_med(sel, 'curve_pieces', '.0f')}, {_med(sel, 'curve_fit_m', '.1e')}, "
         f"{_max(sel, 'curve_joins_kappa_gap', '.1e')} (max), {_med(sel, 'curve_s', '.3f')}"),
        ("colliding / limits held", f"{coll} / {lim}"),
        ("max kappa / limit, max jerk across the plane / j_max (max kappa*tau / sigma_max)",
         f"{_margin_used(sel, 'kappa_max', 'kappa_limit')}, "
         f"{_margin_used(sel, 'jerk_across_max', 'jerk_limit')} "
         f"({_margin_used(sel, 'kappa_tau_max', 'kappa_tau_limit')})"),
        ("max climb / limit, max descent / limit",
         f"{_margin_used(sel, 'climb_slope_max', 'climb_limit')}, "
         f"{_margin_used(sel, 'descent_slope_max', 'descent_limit')}"),
        ("max torsion where turning (1/m)", _max(sel, "tau_turning_max")),
        ("min roof clearance over margin (m)", _min_clear(sel)),
        ("length / bound, objective time: median, max, <= 1.05",
         f"{_med(sel, 'length_vs_bound')}, {_max(sel, 'length_vs_bound')}, {under}/{n}"),
        ("length / bound, objective length: median, max, <= 1.05",
         f"{_med(sel, 'len_length_vs_bound')}, {_max(sel, 'len_length_vs_bound')}, "
         f"{under_l}/{n}" if _vals(sel, "len_length_vs_bound") else "not run"),
        ("horizontal / 2-D bound in the chosen layer: median, max",
         f"{_med(sel, 'horizontal_vs_hbound')}, {_max(sel, 'horizontal_vs_hbound')}"),
        ("vertical take-off + landing (m): median, max",
         f"{_med(sel, 'legs_m', '.1f')}, {_max(sel, 'legs_m', '.1f')}"),
        ("time to route, plan_3d time_s: median, max (s)",
         f"{_med(sel, 'time_s', '.2f')}, {_max(sel, 'time_s', '.2f')}"),
        ("time to the first layer's route: median (s)", _med(sel, "first_route_s", ".2f")),
        ("lower bound computation: median (s)", _med(sel, "bound_s", ".2f")),
        ("3-D length (m), trip (s): median", f"{_med(sel, 'length_m', '.0f')}, "
                                             f"{_med(sel, 'trip_s', '.0f')}"),
        ("3-D / best 2-D, length: median, max", f"{_med(sel, 'length_vs_2d')}, "
                                               f"{_max(sel, 'length_vs_2d')}"),
        ("3-D / best 2-D, trip: median, max", f"{_med(sel, 'trip_vs_2d')}, "
                                             f"{_max(sel, 'trip_vs_2d')}"),
        ("3-D / walls at 30 m, trip: median", _med(sel, "trip_vs_walls")),
        ("chosen cruise altitude (objective time)", _counts(sel, "altitude_m")),
        ("chosen cruise altitude (objective length)", _counts(sel, "len_altitude_m")),
        ("best 2-D altitude by trip", _counts(sel, "best2d_trip_alt")),
        ("best 2-D altitude by length", _counts(sel, "best2d_len_alt")),
    ]
    return [f"## {title}", "", "| | |", "|---|---:|", *[f"| {a} | {b} |" for a, b in rows], ""]


def _min_clear(sel: list[dict[str, Any]]) -> str:
    v = _vals(sel, "min_roof_clearance_m")
    return f"{min(v):.2f}" if v else "– (no roof that close)"


def _odd(rows: list[dict[str, Any]]) -> list[str]:
    out = []
    for r in rows:
        tag = f"{r['kind']} {r['problem']}"
        if not r.get("found"):
            out.append(f"- {tag}: no 3-D route")
        elif not r.get("verified"):
            out.append(f"- {tag}: 3-D verification failed (collides {r.get('collides')}, "
                       f"within limits {r.get('within_limits')}, roof hits {r.get('roof_hits')})")
        elif not r.get("certified"):
            out.append(f"- {tag}: not certified ({r.get('cert_undecided')} pieces undecided "
                       f"near a roof, curvature bound {r.get('cert_kappa_bound')})")
        elif not r.get("curve_certified"):
            out.append(f"- {tag}: the 3-D Bézier curve not certified (bounds: curvature "
                       f"{r.get('curve_kappa_bound')}, jerk across its plane "
                       f"{r.get('curve_jerk_bound')}, "
                       f"climb {r.get('curve_climb_bound')}, descent "
                       f"{r.get('curve_descent_bound')})")
        for key, obj in (("length_vs_bound", "time"), ("len_length_vs_bound", "length")):
            x = r.get(key)
            if x is not None and x > TARGET:
                out.append(f"- {tag}: length / bound {x:.3f} (objective {obj})")
    return out


def summary(rows: list[dict[str, Any]], argv: list[str], wall_s: float,
            notes: list[str], planner: str | None = None) -> str:
    cmd = " ".join(["python", "benchmarks/route3d.py", *argv])
    lines = ["# 3-D routes: verification, limits, length against the bound, gain over 2-D", "",
             f"`{cmd}` ({platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}, one process; {wall_s:.0f} s in all). Band 30-90 m, "
             f"default vehicle, planner {planner or 'flyable (the default)'}; see the "
             f"script's docstring for what each row is.",
             ""]
    for kind in KINDS:
        sel = [r for r in rows if r["kind"] == kind]
        if sel:
            lines += _table(kind, sel)
    odd = _odd(rows)
    if notes:
        lines += ["## Problems left out", "", *[f"- {n}" for n in notes], ""]
    lines += ["## Failures and routes above 1.05 x the bound", "", *(odd or ["None."]), "",
              "![route3d](route3d.png)", ""]
    return "\n".join(lines)


def figure(rows: list[dict[str, Any]], path: Path, planner: str | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [k for k in KINDS if any(r["kind"] == k for r in rows)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    panels = ((axes[0], (("length_vs_bound", "time"), ("len_length_vs_bound", "length")),
               "3-D length / 3-D lower bound", TARGET),
              (axes[1], (("length_vs_2d", "length"), ("trip_vs_2d", "trip")),
               "3-D route / best 2-D route at a fixed altitude", 1.0))
    for ax, keys, title, line in panels:
        data, labels = [], []
        for kind in kinds:
            for key, label in keys:
                data.append([float(r[key]) for r in rows
                             if r["kind"] == kind and r.get(key) is not None])
                labels.append(f"{kind}\n{label}")
        ax.boxplot(data, tick_labels=labels)
        ax.axhline(line, color="0.5", linestyle="--", linewidth=0.8)
        ax.set_title(title)
    fig.suptitle(f"3-D routes, band 30-90 m, {planner or 'default'} planner, default vehicle "
                 "(delivery-quad)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(20)))
    ap.add_argument("--problems", type=int, default=20, help="Helsinki start/goal problems")
    ap.add_argument("--out", default="docs/results/route3d")
    ap.add_argument("--skip-helsinki", action="store_true")
    ap.add_argument("--skip-cities", action="store_true")
    ap.add_argument("--no-walls", action="store_true", help="skip the walls route")
    ap.add_argument("--no-length", action="store_true", help="skip the 3-D (length) plan")
    ap.add_argument("--planner", default=None,
                    help="the layers' planner of the 3-D plans (default flyable)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows, notes = run(args, out)
    _write_csv(rows, out / "runs.csv")
    text = summary(rows, argv, time.perf_counter() - t0, notes, args.planner)
    (out / "summary.md").write_text(text, encoding="utf-8")
    if rows:
        figure(rows, out / "route3d.png", args.planner)
    print(text)
    return 0 if all(r.get("verified") and r.get("certified") and r.get("curve_certified")
                    for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
