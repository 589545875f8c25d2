r"""A 3-D flight with pop-up obstacles and re-planning (``flypath fly --3d``).

:func:`fly_3d` plans the 3-D route (:func:`flypath.plan3d.plan_3d`: the cruise altitude, the
climb, the descent), then flies it:

* **the horizontal route** in the layer at the cruise altitude, with the flight loop of
  ``flypath fly`` (:func:`~flypath.replanning.simulate_flight`): the pop-ups that reach the
  cruise altitude (with the margin) are detected by the sensor and re-planned around in the
  layer; the lower ones are flown over;
* **the climb** is the one planned at take-off (from what was known then: the scenario's
  obstacles), as a function of the distance flown, whatever the re-plans change ahead;
* **the descent** is planned when it begins, over the route as flown, from what is known by
  then: the scenario's obstacles and every pop-up the sensor has seen by that point along the
  route (within ``sensor_range`` of the flown route, or within 1 m of its ``detected_at``;
  the pop-ups lower than the cruise altitude included: they stand under the descent).

The flown 3-D route is then checked against everything that was there, every pop-up included:
:func:`~flypath.route3d.verify_route3d` and :func:`~flypath.certified3d.certify_route3d`. A
pop-up that meets the climb (seen too late) is a failed check, not hidden.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import shapely

from flypath.certified3d import Certificate3D, certify_route3d
from flypath.geometry import bezier
from flypath.plan3d import Plan3D, plan_3d, trip_time
from flypath.replanning.flight import DETECT_AT_RADIUS_M, FlightResult, simulate_flight
from flypath.route3d import (
    MIN_RUN_M,
    SPLIT,
    Profile,
    Roofs,
    Route3D,
    Verification3D,
    build_profile,
    footprint_geometry,
    length_3d,
    route_limits,
    verify_route3d,
)
from flypath.vehicle import Vehicle, load_vehicle
from flypath.world.obstacles import Circle
from flypath.world.scenario import Scenario, load_scenario

__all__ = ["Flight3D", "fly_3d", "detection_distances", "with_popups"]

SAMPLE_M = 0.5
"""Spacing (m) of the flown route's samples where detections are looked for."""


@dataclass(frozen=True, eq=False)
class Flight3D:
    """What :func:`fly_3d` returns: the plan at take-off, the flight of its horizontal route in
    the cruise layer, the flown 3-D route (``None`` when the flight did not reach the goal),
    its checks against every obstacle and pop-up, and where along the flown route each pop-up
    became known (``inf``: never)."""

    plan: Plan3D
    flight: FlightResult | None
    route: Route3D | None
    verification: Verification3D | None
    certificate: Certificate3D | None
    detected_s: tuple[float, ...]
    layer: Scenario | None
    """The cruise layer the horizontal route was flown in."""

    @property
    def ok(self) -> bool:
        return self.route is not None and self.verification is not None \
            and self.verification.ok and self.certificate is not None and self.certificate.ok

    def flown(self) -> Plan3D:
        """The flown 3-D route as a :class:`~flypath.plan3d.Plan3D` (its scene with the
        pop-ups as obstacles; its trip time, the turns on the spot at rest included, and 3-D
        length), for the figure and the files."""
        if self.route is None or self.plan.scene is None or self.plan.vehicle is None:
            raise ValueError("the flight has no flown 3-D route")
        turns = self.flight.turns_s if self.flight is not None else 0.0
        return replace(self.plan, route=self.route, verification=self.verification,
                       certificate=self.certificate, scene=with_popups(self.plan.scene),
                       trip_s=trip_time(self.route, self.plan.vehicle) + turns,
                       length_m=length_3d(self.route))


def with_popups(scene: Scenario, known: Any = None) -> Scenario:
    """``scene`` with its pop-ups as obstacles (what a flown route met), no events; with
    ``known`` (a flag per pop-up), only those flagged."""
    d = scene.to_dict()
    events = d.pop("events", [])
    flags = [True] * len(events) if known is None else list(known)
    d["obstacles"] = [*d["obstacles"],
                      *(e["obstacle"] for e, k in zip(events, flags, strict=True) if k)]
    return load_scenario(d)


def detection_distances(scene: Scenario, segments: Any, sensor_range: float) -> np.ndarray:
    """Per pop-up of ``scene``, the distance along the route ``segments`` where it becomes
    known: its footprint within ``sensor_range`` of the route, or the route within 1 m of its
    ``detected_at``; ``inf`` where it never does."""
    segs = np.asarray(segments, dtype=float)
    length = bezier.arc_length(segs)
    n = max(2, int(math.ceil(float(length.max(initial=0.0)) / SAMPLE_M)) + 1)
    t = np.linspace(0.0, 1.0, n)
    pts = bezier.evaluate(segs, t).reshape(-1, 2)
    s = (np.concatenate([[0.0], np.cumsum(length)[:-1]])[:, None] + length[:, None] * t).ravel()
    out = np.full(len(scene.events), np.inf)
    points = shapely.points(pts)
    for i, ev in enumerate(scene.events):
        r = ev.obstacle.radius if isinstance(ev.obstacle, Circle) else 0.0
        near = shapely.distance(points, footprint_geometry(ev.obstacle)) - r <= sensor_range
        if ev.detected_at is not None:
            near |= np.hypot(*(pts - np.asarray(ev.detected_at)).T) <= DETECT_AT_RADIUS_M
        if near.any():
            out[i] = s[int(np.argmax(near))]
    return out


def _descent(scene: Scenario, segs: np.ndarray, z: float, v: Vehicle, seen: np.ndarray,
             z0: float, run_up: float) -> Profile | None:
    """The flown route's profile: the climb planned at take-off (``z0`` over ``run_up``), the
    descent planned where it begins from what was seen by then (iterated until the pop-ups
    seen before it begins are the ones it was planned with)."""
    known = seen <= -1.0  # none of the pop-ups yet
    prof = None
    for _ in range(8):
        now = with_popups(scene, known)
        prof = build_profile(segs, Roofs.of_scene(now, now.safety_margin, below=z),
                             margin=now.safety_margin, cruise=z, start_z=now.start_altitude,
                             goal_z=now.goal_altitude, kappa_max=v.kappa_max,
                             slope_up=v.slope_max(True), slope_down=v.slope_max(False),
                             hover=v.can_hover)
        if prof is None:
            return None
        begins = float(prof.s[-2]) if prof.z[-1] < z else float(prof.s[-1])
        again = seen <= begins
        if (again == known).all():
            break
        known = known | again  # what was seen is not forgotten
    assert prof is not None
    length = float(prof.s[-1])  # the profile's own measure of the route
    run_dn = length - float(prof.s[-2]) if prof.z[-1] < z else 0.0
    if run_up + run_dn > length - MIN_RUN_M:
        return prof  # no room for both as planned: the descent's own profile, checked after
    knots, zs = [0.0], [z0]
    if run_up > 0:
        knots.append(run_up)
        zs.append(z)
    if run_dn > 0:
        knots.append(length - run_dn)
        zs.append(z)
    knots.append(length)
    zs.append(float(prof.z[-1]))
    return Profile(np.array(knots), np.array(zs))


def fly_3d(scene: Scenario, *, vehicle: Vehicle | str | None = None, seed: int = 0,
           sensor_range: float = 15.0, altitudes: list[float] | None = None,
           objective: str = "time", planner: str = "flyable",
           planner_options: dict[str, Any] | None = None, **flight: Any) -> Flight3D:
    """Plan the 3-D route on ``scene`` and fly it with its pop-ups (module docstring);
    ``flight``: the other options of :func:`~flypath.replanning.simulate_flight`
    (``replan_iterations``, ``replan_time_budget_s``, ``replan_latency_s``)."""
    v = load_vehicle(vehicle)
    opts = dict(planner_options or {})
    # the climb is planned at take-off for whatever route is flown, and the descent where it
    # begins: a climb to the cruise altitude and a descent from it (the ramps)
    plan = plan_3d(scene, vehicle=v, altitudes=altitudes, objective=objective, seed=seed,
                   planner=planner, profile="ramps", **opts)
    empty = tuple(math.inf for _ in scene.events)
    if not plan.success or plan.route is None or plan.scene is None:
        return Flight3D(plan, None, None, None, None, empty, None)
    z = plan.route.cruise_m
    layer = plan.scene.at_altitude(z)
    res = simulate_flight(layer, planner, seed=seed, speed=v.v_max, sensor_range=sensor_range,
                          safety_margin=layer.safety_margin, kappa_max=SPLIT * v.kappa_max,
                          turn_jerk=v.turn_jerk, decel=v.a_long_max, hover=v.can_hover,
                          planner_options=opts, events=None, **flight)
    if not res.reached:
        return Flight3D(plan, res, None, None, None, empty, layer)
    segs = np.asarray(res.segments, dtype=float)
    seen = detection_distances(plan.scene, segs, sensor_range)
    p0 = plan.route.profile
    run_up = float(p0.s[1]) if p0.z[0] < z else 0.0
    prof = _descent(plan.scene, segs, z, v, seen, float(p0.z[0]), run_up)
    if prof is None:
        return Flight3D(plan, res, None, None, None, tuple(seen), layer)
    route = Route3D(segs, prof, plan.scene.start_altitude, plan.scene.goal_altitude, z)
    met = with_popups(plan.scene)
    limits = route_limits(v)
    return Flight3D(plan, res, route, verify_route3d(met, route, limits),
                    certify_route3d(met, route, limits), tuple(seen), layer)
