"""3-D planning: choose the cruise altitude, plan the horizontal route in its layer, lift it
by the altitude profile (:mod:`flypath.route3d`) and verify it in 3-D.

:func:`plan_3d` tries each candidate cruise altitude within the scenario's band (every
:data:`ALTITUDE_STEP_M` from the band's floor, and its ceiling), plans the layer there with the
default planner and :data:`~flypath.route3d.SPLIT` of the curvature limit, builds the profile
(:func:`~flypath.route3d.build_profile`: by default the taut one, the shortest that clears the
roofs on the way; or the ramps, a climb to the cruise altitude and a descent from it) and
keeps the route that is best by ``objective``: the whole trip's time (``"time"``, the
default: vertical legs at the vehicle's climb and descent speeds, the speed profile along the
route with its 3-D speed held to ``v_max``) or its 3-D length (``"length"``).

:func:`lower_bound_3d` is a bound no 3-D route can beat: any route's horizontal path avoids
what reaches above its highest altitude Z, so it is no shorter than the shortest path in the
layer at Z; it climbs from the start's altitude to Z and comes down to the goal's; and a curve
of horizontal length H and vertical travel V is at least sqrt(H^2 + V^2) long (Minkowski's
inequality). The bound is the least of that over Z in the band.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely

from flypath.bezier3d import Curve3D, CurveCertificate3D, certify_curve3d, to_curve3d
from flypath.certified3d import Certificate3D, certify_route3d
from flypath.errors import OptionError
from flypath.planners.base import PlanResult
from flypath.route3d import (
    PROFILE_SHAPES,
    ROOF_SLACK_M,
    SPLIT,
    Roofs,
    Route3D,
    Route3DError,
    Verification3D,
    build_profile,
    flown_profile,
    length_3d,
    route_limits,
    spaced_points,
    speed_ceiling,
    verify_route3d,
    vertical_leg_m,
)
from flypath.trajectory import Trajectory
from flypath.vehicle import Vehicle, load_vehicle
from flypath.world.scenario import DEFAULT_ALTITUDE_BAND, Scenario

__all__ = ["ALTITUDE_STEP_M", "AROUND_ROUNDS", "TRIP_TIE", "Candidate", "Plan3D", "plan_3d",
           "trip_time", "trip_bound", "candidates", "lower_bound_3d", "OBJECTIVES", "route_record",
           "route_of", "flight_profile", "verification3d_dict", "curve_of"]

ALTITUDE_STEP_M = 15.0
"""Spacing of the candidate cruise altitudes (m)."""
AROUND_ROUNDS = 5
"""At most this many plans of a layer flying around more of the roofs beside the pads
(:func:`plan_3d`), then once around every roof no climb could clear."""
OBJECTIVES = ("time", "length")


@dataclass(frozen=True)
class Candidate:
    """One cruise altitude tried: whether its layer had a route and a profile, and what it
    measured."""

    altitude_m: float
    flown_over: int
    found: bool
    plan_s: float
    length_m: float = math.nan
    horizontal_m: float = math.nan
    trip_s: float = math.nan
    """The whole trip's time (:func:`trip_time`); ``nan`` where it was not needed (a slower
    candidate than the chosen one by ``trip_bound_s``, or any but the chosen one by length)."""
    takeoff_m: float = math.nan
    landing_m: float = math.nan
    message: str = ""
    around: int = 0
    """Buildings lower than the altitude flown around beside the pads (:func:`plan_3d`)."""
    trip_bound_s: float = math.nan
    """A lower bound of ``trip_s`` (:func:`trip_bound`)."""
    flown_around: tuple[int, ...] = ()
    """Those buildings (their indices in the scenario's obstacles)."""


@dataclass(frozen=True, eq=False)
class Plan3D:
    """What :func:`plan_3d` returns: the chosen ``route`` (``None``: no altitude had one), its
    verification, trip time and 3-D length, every candidate, and the time it all took."""

    route: Route3D | None
    verification: Verification3D | None
    candidates: tuple[Candidate, ...]
    objective: str
    trip_s: float = math.nan
    length_m: float = math.nan
    time_s: float = 0.0
    vehicle: Vehicle | None = field(default=None, repr=False)
    result: PlanResult | None = field(default=None, repr=False)
    """The chosen layer's planning result (its horizontal route)."""
    scene: Scenario | None = field(default=None, repr=False)
    """The scenario as planned (its margin settled for the vehicle)."""
    certificate: Certificate3D | None = None
    """The route's certified 3-D check (:func:`~flypath.certified3d.certify_route3d`)."""
    around: tuple[int, ...] = ()
    """The buildings lower than the cruise altitude the chosen route flies around (the layer
    is ``scene.at_altitude(route.cruise_m, around)``)."""
    curve: Curve3D | None = None
    """The route's curve as 3-D Bézier pieces (:func:`~flypath.bezier3d.to_curve3d`)."""
    curve_certificate: CurveCertificate3D | None = None
    """Its certified check (:func:`~flypath.bezier3d.certify_curve3d`): obstacles, curvature,
    ``K tau`` and the slopes, proven over the polynomial curve itself."""

    @property
    def success(self) -> bool:
        """A route that passes the exact 3-D check and both certified ones (the lifted route's
        and its 3-D Bézier curve's)."""
        return self.route is not None and self.verification is not None \
            and self.verification.ok and self.certificate is not None and self.certificate.ok \
            and self.curve_certificate is not None and self.curve_certificate.ok


def curve_of(scene: Scenario, route: Route3D, limits: dict[str, float], flown: Any = None
             ) -> tuple[Curve3D | None, CurveCertificate3D | None]:
    """``route``'s 3-D Bézier curve and its certified check on ``scene`` (its margin
    settled; ``flown``: its speed profile, :func:`~flypath.route3d.flown_profile`), or
    ``None`` for both where the curve cannot be fitted to the profile."""
    try:
        curve = to_curve3d(route)
    except Route3DError:
        return None, None
    return curve, certify_curve3d(scene, curve, route, limits, flown=flown)


def candidates(scene: Scenario, step: float = ALTITUDE_STEP_M) -> list[float]:
    """The cruise altitudes :func:`plan_3d` tries: from the band's floor (or ``step`` when it
    is 0) every ``step`` m, and the ceiling; none below the start's or the goal's altitude."""
    lo, hi = scene.altitude_band or DEFAULT_ALTITUDE_BAND
    first = max(lo, scene.start_altitude, scene.goal_altitude)
    if first <= 0:
        first = step
    zs = list(np.arange(first, hi, step)) + [hi]
    return sorted({round(float(z), 6) for z in zs if first <= z <= hi})


def trip_time(route: Route3D, vehicle: Vehicle) -> float:
    """The whole trip's time (s): the vertical take-off at ``climb_mps`` and landing at
    ``descent_mps``, and the speed profile of the route within the vehicle's limits, its
    climbs included (:func:`~flypath.route3d.flight_ceiling`: the 3-D speed within ``v_max``,
    the curve's acceleration within ``a_lat_max``, the jerk across its plane within
    ``j_max``)."""
    return flight_profile(route, vehicle).duration_s + _vertical_s(route, vehicle)


def trip_bound(route: Route3D, vehicle: Vehicle) -> float:
    """A lower bound (s) of :func:`trip_time`, a tenth of its cost: the speed profile's time
    without its jerk limit (:func:`~flypath.trajectory.duration_bound`), and so without the
    ceiling of the jerk across the curve's plane (the climbs' alone: a higher ceiling, so
    still a bound)."""
    from flypath.trajectory import SpeedLimits, duration_bound

    limits = SpeedLimits.for_vehicle(vehicle)
    ceiling = speed_ceiling(route.profile, limits.v_max, limits.a_lat_max)
    return duration_bound(route.segments, limits, ceiling=ceiling) + _vertical_s(route, vehicle)


def flight_profile(route: Route3D, vehicle: Vehicle) -> Trajectory:
    """The speed profile along ``route`` (horizontal speeds and distances; the altitude is
    ``route.profile.at(s)``) within the vehicle's limits and its climbs' and the jerk's
    ceiling: :func:`~flypath.route3d.flown_profile`, the one the 3-D checks fly."""
    return flown_profile(route, route_limits(vehicle))


def _vertical_s(route: Route3D, vehicle: Vehicle) -> float:
    up, down = route.takeoff_m, route.landing_m
    return (abs(up) / (vehicle.climb_mps if up >= 0 else vehicle.descent_mps)
            + abs(down) / (vehicle.descent_mps if down >= 0 else vehicle.climb_mps))


def _settled(scene: Scenario, vehicle: Vehicle) -> Scenario:
    margin = vehicle.margin_for(scene.safety_margin)
    return scene if margin == scene.safety_margin else scene.with_safety_margin(margin)


def _tall(route: Route3D, vehicle: Vehicle) -> bool:
    """Whether a vertical leg of ``route`` is taller than the shortest (by 0.5 m)."""
    lift = vertical_leg_m(vehicle.can_hover)
    return bool(route.profile.z[0] > min(route.cruise_m, route.start_z + lift) + 0.5
                or route.profile.z[-1] > min(route.cruise_m, route.goal_z + lift) + 0.5)


def _low(scene: Scenario, z: float, without: tuple[int, ...] = ()
         ) -> tuple[list[int], Roofs | None]:
    """The obstacles (but ``without``) lower than the layer at ``z`` less the margin, standing
    on the ground (within the margin), and their roofs (``None`` where there are none)."""
    m = scene.safety_margin
    low = [i for i in range(len(scene.obstacles)) if (h := scene.height_of(i)) is not None
           and h + m < z and scene.base_of(i) <= m and i not in without]
    if not low:
        return low, None
    return low, Roofs.of(tuple(scene.obstacles[i] for i in low),
                         tuple(scene.height_of(i) for i in low), m)


def _around(scene: Scenario, z: float, vehicle: Vehicle) -> tuple[int, ...]:
    """The obstacles lower than the layer at ``z`` that no climb from the start's shortest
    take-off within the vehicle's slope could clear, nor any descent to the goal's: those
    whose top plus the margin (and :data:`~flypath.route3d.ROOF_SLACK_M`) lies above the
    take-off's top plus the slope times their distance from the pad (the route's distance to
    them is no less), less the margin and half a metre."""
    m = scene.safety_margin
    low, roofs = _low(scene, z)
    if roofs is None:
        return ()
    lift = vertical_leg_m(vehicle.can_hover)
    ceiling = roofs.ceilings + ROOF_SLACK_M

    def reach(p: Any, z0: float, slope: float) -> Any:
        d = shapely.distance(roofs.geoms, shapely.Point(p)) - roofs.radius - m - 0.5
        return z0 + lift + slope * np.maximum(d, 0.0)

    far = (ceiling > reach(scene.start, scene.start_altitude, vehicle.slope_max(True))) | \
        (ceiling > reach(scene.goal, scene.goal_altitude, vehicle.slope_max(False)))
    return tuple(low[k] for k in np.flatnonzero(far))


def _in_the_way(scene: Scenario, route: Route3D, vehicle: Vehicle, around: tuple[int, ...]
                ) -> tuple[int, ...]:
    """The obstacles lower than ``route``'s layer (but those ``around``) it passes within the
    margin of higher than a climb from the start's shortest take-off within the vehicle's
    slope could reach at that distance along the route, or a descent to the goal's (less half
    a metre, as :func:`_around`): those that made its take-off or landing taller."""
    low, roofs = _low(scene, route.cruise_m, around)
    if roofs is None:
        return ()
    p, s = spaced_points(route.segments, 0.5)
    ip, io = roofs.near(p, scene.safety_margin + 0.25)
    lift = vertical_leg_m(vehicle.can_hover)
    ceiling = roofs.ceilings[io] + ROOF_SLACK_M
    up = scene.start_altitude + lift + vehicle.slope_max(True) * np.maximum(s[ip] - 0.5, 0.0)
    down = scene.goal_altitude + lift + vehicle.slope_max(False) \
        * np.maximum(s[-1] - s[ip] - 0.5, 0.0)
    return tuple(sorted({low[k] for k in io[(ceiling > up) | (ceiling > down)]}))


def _flown_around(scene: Scenario, z: float, vehicle: Vehicle, seed: int,
                  options: dict[str, Any], shape: str, route: Route3D | None
                  ) -> list[tuple[Candidate, Route3D | None, PlanResult]]:
    """The layer at ``z`` planned again flying around the roofs beside the pads that made
    ``route``'s take-off or landing taller (:func:`_in_the_way`), and again around those the
    new route meets, until its legs are the shortest (at most :data:`AROUND_ROUNDS` plans;
    each a candidate); where that does not settle, a round has no route or profile, or there
    is no ``route`` (a vehicle that cannot hover found no climb), once around every roof no
    climb could clear (:func:`_around`)."""
    out: list[tuple[Candidate, Route3D | None, PlanResult]] = []
    around: tuple[int, ...] = ()
    for _ in range(AROUND_ROUNDS):
        if route is None:
            break
        more = _in_the_way(scene, route, vehicle, around)
        if not more:
            return out  # taller for another reason (a roof over a pad): no more to fly around
        around = tuple(sorted({*around, *more}))
        out.append(_try(scene, z, vehicle, seed, options, shape, around))
        route = out[-1][1]
        if route is None:
            break  # no route or no profile around these: the cone may still have one
        if not _tall(route, vehicle):
            return out
    cone = _around(scene, z, vehicle)
    if cone and cone != around:
        out.append(_try(scene, z, vehicle, seed, options, shape, cone))
    return out


def _try(scene: Scenario, z: float, vehicle: Vehicle, seed: int, options: dict[str, Any],
         shape: str = "taut", around: tuple[int, ...] = ()
         ) -> tuple[Candidate, Route3D | None, PlanResult]:
    from flypath._api import plan

    layer = scene.at_altitude(z, around)
    flown = len(scene.obstacles) - len(layer.obstacles)
    t0 = time.perf_counter()
    res = plan(layer, vehicle=vehicle, kappa_max=SPLIT * vehicle.kappa_max, seed=seed,
               **options)
    if not res.success:
        return Candidate(z, flown, False, time.perf_counter() - t0,
                         message=res.message or "no route in the layer",
                         around=len(around), flown_around=around), None, res
    roofs = Roofs.of_scene(scene, scene.safety_margin, below=z, without=around)
    prof = build_profile(res.segments, roofs, margin=scene.safety_margin, cruise=z,
                         start_z=scene.start_altitude, goal_z=scene.goal_altitude,
                         kappa_max=vehicle.kappa_max, slope_up=vehicle.slope_max(True),
                         slope_down=vehicle.slope_max(False), hover=vehicle.can_hover,
                         shape=shape, top_min=(scene.altitude_band or DEFAULT_ALTITUDE_BAND)[0],
                         sigma_max=vehicle.sigma_max)
    took = time.perf_counter() - t0
    if prof is None:
        return Candidate(z, flown, False, took, message="no climb or descent clears the roofs "
                                                         "(the vehicle cannot hover)",
                         around=len(around), flown_around=around), None, res
    route = Route3D(res.segments, prof, scene.start_altitude, scene.goal_altitude, z)
    from flypath.geometry import bezier

    return Candidate(z, flown, True, took, length_m=length_3d(route),
                     horizontal_m=float(bezier.arc_length(res.segments).sum()),
                     trip_bound_s=trip_bound(route, vehicle), takeoff_m=route.takeoff_m,
                     landing_m=route.landing_m, around=len(around),
                     flown_around=around), route, res


def plan_3d(scene: Scenario, *, vehicle: Vehicle | str | None = None,
            altitudes: list[float] | None = None, objective: str = "time", seed: int = 0,
            profile: str = "taut", **options: Any) -> Plan3D:
    """The best 3-D route on ``scene`` over the cruise ``altitudes`` (default
    :func:`candidates`) by ``objective`` (module docstring) that passes the exact 3-D check
    (:func:`~flypath.route3d.verify_route3d`: walls, roofs, every limit, the band) and the
    certified one (:func:`~flypath.certified3d.certify_route3d`); where none passes, the best
    with its failed checks. ``profile``: the shape of the altitude profile
    (:func:`~flypath.route3d.build_profile`: ``"taut"``, the shortest over the roofs, or
    ``"ramps"``, a climb to the cruise altitude and a descent from it). ``options`` go to the
    layer's planner (:func:`flypath.plan`): ``planner="g2-bezier-rrt"`` plans every layer
    with it, and its options with it."""
    if objective not in OBJECTIVES:
        raise OptionError("objective", objective, f"expected one of {', '.join(OBJECTIVES)}")
    if profile not in PROFILE_SHAPES:
        raise OptionError("profile", profile, f"expected one of {', '.join(PROFILE_SHAPES)}")
    v = load_vehicle(vehicle)
    t0 = time.perf_counter()
    scene = _settled(scene, v)
    zs = candidates(scene) if altitudes is None else [float(z) for z in altitudes]
    if not zs:
        raise OptionError("altitudes", altitudes, "no cruise altitude to try")
    tried, routes = [], []
    # a lower layer holds all a higher one does, unless a bridge or a zone may be flown under
    nested = not scene.bases and not any(z.floor > 0 for z in scene.zones)
    for z in sorted(zs, reverse=True):  # highest first: fewest obstacles
        cand, route, res = _try(scene, z, v, seed, options, profile)
        tried.append(cand)
        if route is not None:
            routes.append((cand, route, res))
        elif not tried[1:] and res is not None and not res.success and nested:
            break  # none at the highest altitude (a goal walled in): none lower either
        if profile == "taut" and res.success and (route is None or _tall(route, v)):
            # a roof beside a pad made the take-off or landing taller (or, for a vehicle that
            # cannot hover, left no climb): the same layer flown around what it cannot clear
            for alt, alt_route, alt_res in _flown_around(scene, z, v, seed, options, profile,
                                                         route):
                tried.append(alt)
                if alt_route is not None:
                    routes.append((alt, alt_route, alt_res))
    tried.sort(key=lambda c: c.altitude_m)
    if not routes:
        return Plan3D(None, None, tuple(tried), objective, time_s=time.perf_counter() - t0,
                      vehicle=v, result=res, scene=scene)
    pick, ver, cert, curve, trips = _choose(scene, routes, objective, v)
    tried = [replace(c, trip_s=trips[id(c)]) if id(c) in trips else c for c in tried]
    best, route, res = routes[pick]
    return Plan3D(route, ver, tuple(tried), objective, trip_s=trips[id(best)],
                  length_m=best.length_m, time_s=time.perf_counter() - t0, vehicle=v,
                  result=res, scene=scene, certificate=cert, around=best.flown_around,
                  curve=curve[0], curve_certificate=curve[1])


TRIP_TIE = 0.005
"""By time, trips within this share of the fastest count as equally fast, and the shortest
route of them is taken: a few tenths of a second on a four-minute trip buy no route that is
metres longer (and the speed profile's trip is a model of the flight, not a measurement)."""


def _choose(scene: Scenario, routes: list[tuple[Candidate, Route3D, PlanResult]],
            objective: str, vehicle: Vehicle
            ) -> tuple[int, Verification3D, Certificate3D,
                       tuple[Curve3D | None, CurveCertificate3D | None], dict[int, float]]:
    """The best of ``routes`` by ``objective`` that passes the 3-D checks (else the best of
    those that pass the route's two, else the best), its checks (the exact one, the certified
    one, its curve and the curve's), and the trip
    times computed (by the candidate's ``id``). By time, a branch and
    bound: the trip times of the candidates in the order of their bounds, up to the first
    bound above the fastest trip known (by :data:`TRIP_TIE`); the shortest of those within
    :data:`TRIP_TIE` of the fastest is checked, and if it fails, the next. By length, those of
    the candidates checked (the checks fly each with its speed profile)."""
    limits = route_limits(vehicle)
    trips: dict[int, float] = {}
    profiles: dict[int, Trajectory] = {}

    def trip(i: int) -> float:
        c = routes[i][0]
        if id(c) not in trips:
            profiles[id(c)] = flight_profile(routes[i][1], vehicle)
            trips[id(c)] = profiles[id(c)].duration_s + _vertical_s(routes[i][1], vehicle)
        return trips[id(c)]

    key = "trip_bound_s" if objective == "time" else "length_m"
    left = sorted(range(len(routes)), key=lambda i: getattr(routes[i][0], key))
    chosen: tuple[int, Verification3D, Certificate3D,
                  tuple[Curve3D | None, CurveCertificate3D | None]] | None = None
    best_rank = -1
    while left:
        pick = left[0]
        if objective == "time":
            fastest = min((trips[id(routes[i][0])] for i in left if id(routes[i][0]) in trips),
                          default=math.inf)
            for i in left:  # by bound
                if routes[i][0].trip_bound_s > fastest * (1 + TRIP_TIE):
                    break
                fastest = min(fastest, trip(i))
            pick = min((i for i in left if trips.get(id(routes[i][0]), math.inf)
                        <= fastest * (1 + TRIP_TIE)),
                       key=lambda i: (routes[i][0].length_m, trips[id(routes[i][0])],
                                      left.index(i)))
        left.remove(pick)
        trip(pick)
        flown = profiles[id(routes[pick][0])]
        check, proof = verify_route3d(scene, routes[pick][1], limits, flown=flown), \
            certify_route3d(scene, routes[pick][1], limits)
        checked = check.ok and proof.ok
        curve = curve_of(scene, routes[pick][1], limits, flown) if checked else (None, None)
        rank = 2 if curve[1] is not None and curve[1].ok else int(checked)
        if chosen is None or rank > best_rank:  # else the first that passed the most
            chosen, best_rank = (pick, check, proof, curve), rank
        if rank == 2:
            break
    assert chosen is not None
    return (*chosen, trips)


def lower_bound_3d(scene: Scenario, vehicle: Vehicle | str | None = None,
                   step: float = 5.0) -> float:
    """A length (m) no 3-D route on ``scene`` is shorter than (module docstring), over the
    levels ``L_0 < ... < L_k`` from the band's floor to its ceiling every ``step`` m: a route
    whose highest altitude lies in ``(L_j, L_j+1]`` has a horizontal path no shorter than the
    shortest path ``H_j+1`` in the layer at ``L_j+1`` (without the bridges and zones it may
    fly under, :meth:`~flypath.world.Scenario.grounded`) and climbs and descends at least
    ``V_j = (L_j - z_start) + (L_j - z_goal)``, so it is at least
    ``min_j sqrt(H_j+1^2 + V_j^2)`` long."""
    from flypath.world.shortest import lower_bound

    v = load_vehicle(vehicle)
    scene = _settled(scene, v)
    lo, hi = scene.altitude_band or DEFAULT_ALTITUDE_BAND
    levels = sorted({*np.arange(lo, hi, step).tolist(), hi})
    grounded = scene.grounded()
    best = math.inf
    for below, level in zip(levels[:-1], levels[1:], strict=True):
        # what a route may pass under lower down (a bridge, a zone's floor) bars no route that
        # reaches `level`: only what stands from the ground up does
        world = grounded.at_altitude(level).world()
        h, _ = lower_bound(world.obstacles, scene.start, scene.goal, world.lo, world.hi,
                           margin=world.margin)
        climb = max(0.0, below - scene.start_altitude) + max(0.0, below - scene.goal_altitude)
        best = min(best, math.hypot(h, climb))
    return best


def verification3d_dict(ver: Verification3D) -> dict[str, Any]:
    from flypath.path import finite_or_none

    return {"ok": ver.ok, "collides": ver.collides, "within_limits": ver.within_limits,
            "in_band": ver.in_band, "floor_held": ver.floor_held,
            "roof_hits": ver.roof_hits,
            "min_roof_clearance_m": finite_or_none(ver.min_roof_clearance_m),
            "kappa_max": ver.kappa_max, "kappa_tau_max": ver.kappa_tau_max,
            "jerk_across_max": finite_or_none(ver.jerk_across_max),
            "tau_turning_max": ver.tau_turning_max, "climb_slope_max": ver.climb_slope_max,
            "descent_slope_max": ver.descent_slope_max,
            "vertical_rate_max": ver.vertical_rate_max, "limits": dict(ver.limits),
            "samples_per_segment": ver.samples_per_segment}


def route_record(plan: Plan3D, *, scenario: str, seed: int) -> dict[str, Any]:
    """The route file of a 3-D plan: the horizontal route as a route planned at its cruise
    altitude (``params.altitude_m``; what ``simulate``, ``export`` and ``view`` read), and the
    ``route3d`` entry: the altitude profile, the vertical legs' ends, the trip, the 3-D
    verification and every candidate altitude (``docs/formats.md``)."""
    from flypath.metrics import path_metrics
    from flypath.path import finite_or_none, path_record

    res, v, scene = plan.result, plan.vehicle, plan.scene
    if res is None or v is None or scene is None:
        raise ValueError("a 3-D plan without a planning result has no route file")
    params: dict[str, Any] = {"kappa_max": SPLIT * v.kappa_max, **res.options,
                              "safety_margin": scene.safety_margin}
    cands = [{k: finite_or_none(x) if isinstance(x, float) else x
              for k, x in c.__dict__.items()} for c in plan.candidates]
    block: dict[str, Any] = {"objective": plan.objective, "vehicle": v.to_dict(),
                             "candidates": cands, "time_s": plan.time_s}
    extra: dict[str, Any] = {"route3d": block}
    metrics = None
    if plan.route is not None and plan.verification is not None:
        params["altitude_m"] = plan.route.cruise_m
        metrics = path_metrics(res.segments)
        ver2 = plan.verification.layer
        extra["verification"] = {
            "collides": ver2.collides, "min_clearance_m": finite_or_none(ver2.min_clearance_m),
            "safety_margin_m": ver2.margin_m,
            "min_zone_clearance_m": finite_or_none(ver2.min_zone_clearance_m),
            "samples_per_segment": ver2.samples_per_segment}
        block.update(plan.route.to_dict(), length_m=plan.length_m, trip_s=plan.trip_s,
                     verification=verification3d_dict(plan.verification))
        if plan.certificate is not None:
            block["certificate"] = plan.certificate.to_dict()
        if plan.curve is not None and plan.curve_certificate is not None:
            block["curve"] = {**plan.curve.to_dict(),
                              "certificate": plan.curve_certificate.to_dict()}
    return path_record(res, scenario=scenario, seed=seed, params=params, metrics=metrics,
                       extra=extra)


def route_of(record: Any, segments: Any) -> Route3D | None:
    """The 3-D route a route file holds (its ``route3d`` entry), or ``None`` (a 2-D route)."""
    from flypath.route3d import Profile, Route3DError

    block = record.get("route3d") if isinstance(record, dict) else None
    if not isinstance(block, dict) or "profile" not in block:
        return None
    prof = Profile.from_dict(block["profile"])
    from flypath.geometry import bezier

    length = float(bezier.arc_length(segments).sum())
    if abs(prof.length - length) > 1e-3 * max(1.0, length):
        raise Route3DError(f"route3d.profile spans {prof.length:.3f} m, the route "
                           f"{length:.3f} m")
    try:
        return Route3D(segments, prof, float(block["start_z"]), float(block["goal_z"]),
                       float(block["cruise_m"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise Route3DError(f"route3d: needs start_z, goal_z and cruise_m ({exc})") from None
