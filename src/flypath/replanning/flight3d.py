r"""A 3-D flight with pop-up obstacles and re-planning (``flypath fly --3d``).

:func:`fly_3d` plans the 3-D route (:func:`flypath.plan3d.plan_3d`: the cruise altitude, the
climb, the descent), then flies it. With the taut profile (``profile="taut"``) the horizontal
route is flown as below, and the profile planned at take-off is flown until a change ahead (a
re-plan of the route, or a pop-up seen that the profile would meet), then re-planned from
there over the route known then (:func:`_taut_flight`). With the ramps (the default: the
horizontal re-plans are made in the layer at the cruise altitude, where the ramps fly, while
a taut flight may be too low to climb over the roofs a re-planned route meets at once):

* **the horizontal route** in the layer at the cruise altitude, with the flight loop of
  ``flypath fly`` (:func:`~flypath.replanning.simulate_flight`): the pop-ups that reach the
  cruise altitude (with the margin) are detected by the sensor and re-planned around in the
  layer; the lower ones are flown over;
* **the climb** is the one planned at take-off (from what was known then: the scenario's
  obstacles), as a function of the distance flown, whatever the re-plans change ahead;
* **the descent** is planned when it begins, over the route as flown, from what is known by
  then: the scenario's obstacles and every pop-up the sensor has seen by that point along the
  route (within ``sensor_range`` of the flown route, or within 1 m of its ``detected_at``;
  the pop-ups lower than the cruise altitude included: they stand under the descent);
* **a pop-up seen after the descent began** that the descent would meet re-plans it from
  where it was seen: flown as planned up to there, levelled off as soon as the vertical
  curvature allows (a knot that keeps the slope and second derivative the descent had there,
  so the profile stays C2), then a descent planned from that level over what is known by
  then, to the lowest landing altitude that clears it (:func:`_late`). Where the level-off
  comes lower than the pop-up needs (seen too late: the flight does not climb back), the
  descent stays as it was.

The flown 3-D route is then checked against everything that was there, every pop-up included:
:func:`~flypath.route3d.verify_route3d` and :func:`~flypath.certified3d.certify_route3d`. A
pop-up that meets the climb, or the descent where it could not be re-planned, is a failed
check, not hidden.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import shapely

from flypath.bezier3d import Curve3D, CurveCertificate3D
from flypath.certified3d import Certificate3D, certify_route3d
from flypath.errors import FlypathError
from flypath.geometry import bezier
from flypath.plan3d import Plan3D, curve_of, plan_3d, trip_time
from flypath.replanning.flight import DETECT_AT_RADIUS_M, FlightResult, simulate_flight
from flypath.route3d import (
    MIN_RUN_M,
    ROOF_SLACK_M,
    SPLIT,
    VERTICAL_SHARE,
    Profile,
    Roofs,
    Route3D,
    Route3DError,
    Verification3D,
    _lowest_start,
    _taut,
    build_profile,
    floor_stretch,
    flown_profile,
    footprint_geometry,
    length_3d,
    ramp_length,
    ramp_rise,
    route_floor,
    route_limits,
    verify_route3d,
    vertical_leg_m,
)
from flypath.vehicle import Vehicle, load_vehicle
from flypath.world.obstacles import Circle
from flypath.world.scenario import DEFAULT_ALTITUDE_BAND, Scenario, load_scenario

__all__ = ["Flight3D", "fly_3d", "detection_distances", "with_popups"]

SAMPLE_M = 0.5
"""Spacing (m) of the flown route's samples where detections are looked for."""


@dataclass(frozen=True, eq=False)
class Flight3D:
    """What :func:`fly_3d` returns: the plan at take-off, the flight of its horizontal route in
    the cruise layer, the flown 3-D route (``None`` when the flight did not reach the goal, or
    no profile could be had for it: a taut flight's re-planned route it could not follow),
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
    curve: Curve3D | None = None
    """The flown route as 3-D Bézier pieces (:func:`~flypath.plan3d.curve_of`)."""
    curve_certificate: CurveCertificate3D | None = None
    """Their certified check against every obstacle and pop-up."""

    @property
    def ok(self) -> bool:
        """The flown route passes its exact 3-D check and both certified ones."""
        return self.route is not None and self.verification is not None \
            and self.verification.ok and self.certificate is not None and self.certificate.ok \
            and self.curve_certificate is not None and self.curve_certificate.ok

    def flown(self) -> Plan3D:
        """The flown 3-D route as a :class:`~flypath.plan3d.Plan3D` (its scene with the
        pop-ups as obstacles; its trip time, the turns on the spot at rest included, and 3-D
        length), for the figure and the files."""
        if self.route is None or self.plan.scene is None or self.plan.vehicle is None:
            raise ValueError("the flight has no flown 3-D route")
        turns = self.flight.turns_s if self.flight is not None else 0.0
        return replace(self.plan, route=self.route, verification=self.verification,
                       certificate=self.certificate, scene=with_popups(self.plan.scene),
                       curve=self.curve, curve_certificate=self.curve_certificate,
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
             head: Profile | None) -> Profile | None:
    """The flown route's profile of the ramps: ``head`` (the climb planned at take-off, to
    the cruise altitude ``z``; ``None``: at ``z`` from the start), level at ``z``, then the
    descent planned where it begins from what was seen by then (iterated until the pop-ups
    seen before it begins are the ones it was planned with). Where there is no room for both,
    the descent's own profile (checked after)."""
    known = seen <= -1.0  # none of the pop-ups yet
    prof = None
    for _ in range(8):
        now = with_popups(scene, known)
        prof = build_profile(segs, Roofs.of_scene(now, now.safety_margin, below=z),
                             margin=now.safety_margin, cruise=z, start_z=now.start_altitude,
                             goal_z=now.goal_altitude, kappa_max=v.kappa_max,
                             slope_up=v.slope_max(True), slope_down=v.slope_max(False),
                             hover=v.can_hover, sigma_max=v.sigma_max)
        if prof is None:
            return None
        begins = _descent_begins(prof, z)
        again = seen <= begins
        if (again == known).all():
            break
        known = known | again  # what was seen is not forgotten
    assert prof is not None
    length = float(prof.s[-1])  # the profile's own measure of the route
    run_dn = length - float(prof.s[-2]) if prof.z[-1] < z else 0.0
    s0, z0, dz0, ddz0 = (np.zeros(1), np.array([z]), np.zeros(1), np.zeros(1)) \
        if head is None else (head.s, head.z, head.dz, head.ddz)
    assert dz0 is not None and ddz0 is not None
    if float(s0[-1]) + run_dn > length - MIN_RUN_M:
        return prof  # no room for both as planned: the descent's own profile, checked after
    knots, zs = [], []
    if run_dn > 0:
        knots.append(length - run_dn)
        zs.append(z)
    knots.append(length)
    zs.append(float(prof.z[-1]))
    n = len(knots)
    return Profile(np.r_[s0, knots], np.r_[z0, zs], np.r_[dz0, np.zeros(n)],
                   np.r_[ddz0, np.zeros(n)])


LEVEL_OFF_TRIES = 24
"""Runs tried for the level-off of a re-planned descent (:func:`_level_off`), each a quarter
longer than the last, from the shortest the vertical curvature could allow."""
LEVEL_OFF_SHARES = (0.5, 0.35, 0.65, 0.2, 0.8)
"""The altitudes tried for a level-off over a run: the run times the slope there times each of
these below the cut (0.5: as if the slope fell evenly; less where the descent is already
flattening out, more where it is still steepening)."""
STEP_M = 10.0 * MIN_RUN_M
"""The least stretch (m) between two knots a re-plan puts in."""


def _level_off(head: Profile, zpp: float, zppp: float, z_max: float = math.inf
               ) -> tuple[float, float] | None:
    """Where (m along the route) and at what altitude a descent cut at the end of ``head`` can
    be level again: over the shortest run (tried from the shortest the vertical curvature
    could allow, :data:`LEVEL_OFF_TRIES`), the first altitude (:data:`LEVEL_OFF_SHARES`) for
    which the quintic from the end's altitude, slope and second derivative to a level one is
    monotone, its second derivative within ``zpp`` and its third within ``zppp`` (the share of
    the curvature rate the profile may take, as the taut profile's corners do), no higher
    than ``z_max``; None where none of those is."""
    assert head.dz is not None and head.ddz is not None
    s0, z0, m0, c0 = float(head.s[-1]), float(head.z[-1]), float(head.dz[-1]), \
        float(head.ddz[-1])
    run = max(STEP_M, 0.5 * abs(m0) / zpp, 0.5 * math.sqrt(abs(c0)) / zpp)
    for _ in range(LEVEL_OFF_TRIES):
        for share in LEVEL_OFF_SHARES:
            z1 = z0 + share * m0 * run
            if not 0.0 <= z1 <= z_max:
                continue
            try:
                piece = Profile(np.array([0.0, run]), np.array([z0, z1]), np.array([m0, 0.0]),
                                np.array([c0, 0.0]))
            except Route3DError:
                continue
            if float(piece.piece_curvature()[0]) <= zpp \
                    and float(piece.piece_rate()[0]) <= zppp:
                return s0 + run, z1
        run *= 1.25
    return None


def _cut(prof: Profile, at: float) -> tuple[Profile, float] | None:
    """``prof`` cut at ``at`` (a little later where that is just past a knot) and where it was
    cut; None where there is no room (a knot within a centimetre, or the end)."""
    if at >= float(prof.s[-1]) - STEP_M:
        return None
    try:
        k = int(np.searchsorted(prof.s, at, side="right"))
        if at - float(prof.s[k - 1]) < STEP_M:  # just past a knot: a little later
            at = float(prof.s[k - 1]) + STEP_M
        return prof.cut(at), at
    except Route3DError:
        return None  # no room for a cut there (a knot within a centimetre)


def _vertical(v: Vehicle) -> tuple[float, float]:
    """The climbs' vertical curvature and its rate for ``v`` (:data:`VERTICAL_SHARE` of its
    curvature limit and of its curvature-rate limit)."""
    return VERTICAL_SHARE * v.kappa_max, VERTICAL_SHARE * v.sigma_max


def _levelled(prof: Profile, at: float, length: float, v: Vehicle, cap: float
              ) -> tuple[Profile, float, float, float] | None:
    """``prof`` cut at ``at`` (:func:`_cut`) and levelled off after it no higher than ``cap``
    (:func:`_level_off`): the flown head, where it was cut, where and at what altitude it is
    level; None where it cannot be cut or is level only within a step of the route's
    ``length``."""
    cut = _cut(prof, at)
    if cut is None:
        return None
    head, at = cut
    level = _level_off(head, *_vertical(v), cap)
    if level is None or level[0] >= length - STEP_M:
        return None
    return head, at, *level


def _descent_after(prof: Profile, s: np.ndarray, floor: np.ndarray, at: float, v: Vehicle,
                   goal_z: float, length: float | None = None, cap: float | None = None,
                   hold: float = 0.0) -> Profile | None:
    """``prof`` re-planned from ``at`` (m along the route, where the re-plan takes effect
    after a pop-up under its descent was seen) over ``floor``
    (:func:`~flypath.route3d.route_floor` at ``s``; the route ``length`` m long, by default
    the profile's): flown as planned up to there, levelled off as soon as the vertical limits
    allow, level over what is now known, then a descent to the lowest landing altitude that
    clears it (for a vehicle that hovers, the rest of the way down a vertical landing where
    the route is too short for the descent). With a ``cap`` (the cruise altitude), levelled
    off no higher than it and then climbed, as steeply as the vehicle may, to what lies
    ahead where that is higher (the highest floor ahead, and ``hold``: the band's floor), at
    most the cap. None where the level-off comes too low (without a cap: it would have to
    climb back) or no descent clears the floor."""
    zpp, zppp = _vertical(v)
    length = float(prof.s[-1]) if length is None else length
    levelled = _levelled(prof, min(at, length), length, v, math.inf if cap is None else cap)
    if levelled is None:
        return None
    head, at, s_l, z_l = levelled
    knots, zs = [s_l], [z_l]
    if cap is not None:
        need = min(cap, max(hold, float(floor[s >= s_l].max(initial=0.0))))
        if need > z_l + 1e-9:  # climb to it
            s_l += ramp_length(need - z_l, v.slope_max(True), zpp, zppp)
            z_l = need
            knots.append(s_l)
            zs.append(z_l)
    ahead = s >= s_l
    if not ahead.any():
        return None
    lift = vertical_leg_m(v.can_hover)
    back = length - s[ahead][::-1]
    z_dn, run_dn = _lowest_start(back, floor[ahead][::-1], min(z_l, goal_z + lift), z_l,
                                 v.slope_max(False), zpp, zppp, v.can_hover)
    if math.isnan(z_dn):
        return None
    if run_dn > length - s_l:  # too short for the descent: land the rest vertically
        if not v.can_hover:
            return None
        run_dn = length - s_l
        z_dn = max(z_dn, z_l - ramp_rise(run_dn, v.slope_max(False), zpp, zppp))
    assert head.dz is not None and head.ddz is not None
    if length - run_dn > s_l + STEP_M:
        knots.append(length - run_dn)
        zs.append(z_l)
    knots.append(length)
    zs.append(z_dn)
    n = len(knots)
    try:
        out = Profile(np.r_[head.s, knots], np.r_[head.z, zs], np.r_[head.dz, np.zeros(n)],
                      np.r_[head.ddz, np.zeros(n)])
    except Route3DError:
        return None
    mine = s >= at
    return out if (out.at(s[mine]) >= floor[mine] - 1e-9).all() else None


def _late(scene: Scenario, segs: np.ndarray, z: float, v: Vehicle, seen: np.ndarray,
          prof: Profile, lead: float) -> Profile:
    """The flown profile with its descent re-planned where a pop-up under it was seen after
    it began (:func:`_descent_after`, from ``lead`` m past where it was seen: the look-ahead
    of the flight's re-plans; in the order they were seen, each from what was known by then);
    where that cannot be done, the profile as it was there (its 3-D check then fails:
    reported, not hidden)."""
    begins = _descent_begins(prof, z)
    for i in np.argsort(seen):
        seen_at = float(seen[i])
        if not begins < seen_at < float(prof.s[-1]):
            continue
        now = with_popups(scene, seen <= seen_at)
        s, floor = route_floor(segs, Roofs.of_scene(now, now.safety_margin, below=z),
                               now.safety_margin)
        at = seen_at + lead
        ahead = s >= at
        if (prof.at(s[ahead]) >= floor[ahead]).all():
            continue  # still clear of it (what lies behind was flown: not re-planned)
        new = _descent_after(prof, s, floor, at, v, scene.goal_altitude)
        if new is not None:
            prof = new
    return prof


def _descent_begins(prof: Profile, z: float) -> float:
    """Where (m) the descent from the cruise altitude ``z`` begins: the last knot but one where
    the profile ends below ``z``, else its end."""
    return float(prof.s[-2]) if prof.z[-1] < z else float(prof.s[-1])


BLEND_RUNS_M = (5.0, 10.0, 20.0, 40.0, 80.0, 160.0)
"""The runs tried for the piece that joins a level-off to a taut profile re-planned after it
(:func:`_taut_rest`), shortest first."""


def _taut_rest(prof: Profile, s: np.ndarray, floor: np.ndarray, at: float, v: Vehicle,
               goal_z: float, cap: float, hold: float) -> Profile | None:
    """``prof`` re-planned from ``at`` over ``floor`` (at ``s``, to the route's end) as a taut
    profile: flown as planned up to there, levelled off (:func:`_level_off`, no higher than
    ``cap``), then the taut profile over the rest from that altitude (holding the band's floor
    ``hold``), joined to the level-off by a quintic over the shortest of
    :data:`BLEND_RUNS_M` that is monotone, within the vertical curvature, its rate and the
    slopes, and clear of the floor; None where there is none."""
    zpp, zppp = _vertical(v)
    up, down = v.slope_max(True), v.slope_max(False)
    levelled = _levelled(prof, at, float(s[-1]), v, cap)
    if levelled is None:
        return None
    head, at, s_l, z_l = levelled
    ahead = s > s_l
    ss, fl = np.r_[0.0, s[ahead] - s_l], np.r_[floor[ahead][0], floor[ahead]]
    lift = vertical_leg_m(v.can_hover)
    tail = _taut(ss, fl, z_l, min(cap, goal_z + lift), up, down, zpp, zppp, v.can_hover,
                 min(hold, cap), cap)
    if tail is None:
        return None
    assert head.dz is not None and head.ddz is not None and tail.dz is not None \
        and tail.ddz is not None
    for w in BLEND_RUNS_M:
        if w >= tail.length - STEP_M:
            return None
        zt, mt, ct = (float(tail.at(w, order)) for order in (0, 1, 2))
        try:
            piece = Profile(np.array([0.0, w]), np.array([z_l, zt]), np.array([0.0, mt]),
                            np.array([0.0, ct]))
        except Route3DError:
            continue  # not monotone
        lo, hi = piece.piece_slopes()
        near = ss <= w
        if piece.piece_curvature()[0] > zpp or piece.piece_rate()[0] > zppp \
                or hi[0] > up or -lo[0] > down or (piece.at(ss[near]) < fl[near]).any():
            continue
        k = tail.s > w
        try:
            return Profile(np.r_[head.s, s_l, s_l + w, s_l + tail.s[k]],
                           np.r_[head.z, z_l, zt, tail.z[k]],
                           np.r_[head.dz, 0.0, mt, tail.dz[k]],
                           np.r_[head.ddz, 0.0, ct, tail.ddz[k]])
        except Route3DError:
            return None
    return None


def _known_routes(res: FlightResult, segs: np.ndarray) -> list[tuple[float, np.ndarray]] | None:
    """Per re-plan of the flight ``res`` that changed its route, where along the flown route
    ``segs`` it took effect (its join) and the whole route known from then on: the flown
    route up to the join and the re-plan's new segments. None where a re-plan replaced the
    route from its start (no join)."""
    replans = [p for p in res.plans[1:] if p["segments"]]
    if len(replans) != len(res.joins):
        return None
    ends = np.cumsum(bezier.arc_length(segs))
    out = []
    for join, p in zip(res.joins, replans, strict=True):
        k = int(np.argmin(np.abs(ends - float(join["s"])))) + 1  # the kept segments
        out.append((float(join["s"]), np.concatenate([segs[:k], np.asarray(p["segments"])])))
    return out


def _approach(prof: Profile, v: Vehicle) -> float:
    """Where (m) the approach of ``prof`` may begin by the band's floor rule
    (:func:`~flypath.route3d.floor_stretch` from its top): a re-plan from there on may stay
    below the floor; one before it holds it."""
    z = prof.z
    return floor_stretch(float(z[0]), float(z[-1]), float(z.max()), prof.length,
                         v.slope_max(True), v.slope_max(False), *_vertical(v))[1]


def _taut_flight(plan: Plan3D, res: FlightResult, segs: np.ndarray, seen: np.ndarray,
                 v: Vehicle, lead: float) -> tuple[Profile | None, float]:
    """The flown profile of a taut flight, and where its approach began (for the band's
    floor; ``inf``: its own). The taut profile planned at take-off is flown until something
    changes ahead: a re-plan of the horizontal route (from its join) or a pop-up seen that the
    profile would meet (from ``lead`` m past where it was seen). From there it is re-planned
    over the route known then, with what is known then (:func:`_descent_after` with the
    cruise as its cap: levelled off, up to what lies ahead where that is higher, level, down
    to the landing), and so on at each change. A pop-up it cannot be re-planned for leaves
    the profile as it was (its 3-D check fails: reported, not hidden); a re-plan of the route
    it cannot follow, None."""
    assert plan.route is not None and plan.scene is not None
    scene, z, prof = plan.scene, plan.route.cruise_m, plan.route.profile
    band = (scene.altitude_band or DEFAULT_ALTITUDE_BAND)[0]
    routes = _known_routes(res, segs)
    if routes is None or not np.array_equal(np.asarray(res.plans[0]["segments"]),
                                            plan.route.segments):
        return None, math.inf  # not expected: the flight's first route is the plan's
    known = plan.route.segments
    changes = sorted([(s_j, 0, j) for j, (s_j, _) in enumerate(routes)]
                     + [(float(d), 1, i) for i, d in enumerate(seen) if math.isfinite(d)])
    begins = math.inf
    for d, popup, i in changes:
        if not popup:
            known = routes[i][1]
        now = with_popups(scene, seen <= d)  # (what the layer flies around is no roof of it)
        roofs = Roofs.of_scene(now, now.safety_margin, below=z, without=plan.around)
        s, floor = route_floor(known, roofs, now.safety_margin)
        # half the roofs' slack: the new route's samples beside the join are not the old
        # route's, and the profile flown to it kept the slack over those (mm apart)
        floor = np.where(floor > 0.0, floor - 0.5 * ROOF_SLACK_M, 0.0)
        at = d + lead if popup else d
        ahead = s >= at
        if popup and (prof.at(np.minimum(s[ahead], prof.length)) >= floor[ahead]).all():
            continue  # still clear of it
        down = at >= _approach(prof, v)  # on its way down to the landing already
        hold = 0.0 if down else band
        new = _taut_rest(prof, s, floor, at, v, scene.goal_altitude, z, hold) or \
            _descent_after(prof, s, floor, at, v, scene.goal_altitude, float(s[-1]), cap=z,
                           hold=hold)
        if new is None:
            if popup:  # seen too late to clear it: flown as it was (the 3-D check fails)
                continue
            return None, math.inf  # a new route with no profile
        prof = new
        begins = min(begins, at) if down else begins
    return prof, begins


def fly_3d(scene: Scenario, *, vehicle: Vehicle | str | None = None, seed: int = 0,
           sensor_range: float = 15.0, altitudes: list[float] | None = None,
           objective: str = "time", planner: str = "flyable",
           planner_options: dict[str, Any] | None = None, profile: str = "ramps",
           **flight: Any) -> Flight3D:
    """Plan the 3-D route on ``scene`` and fly it with its pop-ups (module docstring);
    ``profile``: the shape flown (:func:`~flypath.route3d.build_profile`); ``flight``: the
    other options of :func:`~flypath.replanning.simulate_flight` (``replan_iterations``,
    ``replan_time_budget_s``, ``replan_latency_s``)."""
    v = load_vehicle(vehicle)
    opts = dict(planner_options or {})
    plan = plan_3d(scene, vehicle=v, altitudes=altitudes, objective=objective, seed=seed,
                   planner=planner, profile=profile, **opts)
    empty = tuple(math.inf for _ in scene.events)
    if not plan.success or plan.route is None or plan.scene is None:
        return Flight3D(plan, None, None, None, None, empty, None)
    z = plan.route.cruise_m
    layer = plan.scene.at_altitude(z, plan.around)
    res = simulate_flight(layer, planner, seed=seed, speed=v.v_max, sensor_range=sensor_range,
                          safety_margin=layer.safety_margin, kappa_max=SPLIT * v.kappa_max,
                          turn_jerk=v.turn_jerk, decel=v.a_long_max, hover=v.can_hover,
                          planner_options=opts, events=None, **flight)
    if not res.reached:
        return Flight3D(plan, res, None, None, None, empty, layer)
    segs = np.asarray(res.segments, dtype=float)
    seen = detection_distances(plan.scene, segs, sensor_range)
    lead = v.v_max * res.replan_latency_s + 1.0
    if profile == "taut":  # re-planned at each change (re-plans of late pop-ups included)
        prof, begins = _taut_flight(plan, res, segs, seen, v, lead)
    else:  # the climb planned at take-off for whatever route is flown, the descent where
        p0 = plan.route.profile  # it begins
        head = Profile(p0.s[:2], p0.z[:2]) if p0.z[0] < z else None
        prof = _descent(plan.scene, segs, z, v, seen, head)
        begins = math.inf if prof is None else _descent_begins(prof, z)
    if prof is None:
        return Flight3D(plan, res, None, None, None, tuple(seen), layer)
    if profile != "taut":
        prof = _late(plan.scene, segs, z, v, seen, prof, lead)
    route = Route3D(segs, prof, plan.scene.start_altitude, plan.scene.goal_altitude, z)
    met = with_popups(plan.scene)
    limits = route_limits(v)
    try:
        flown = flown_profile(route, limits)
    except FlypathError:
        flown = None  # no speed profile for it: its checks say so
    curve, proof = curve_of(met, route, limits, flown)
    return Flight3D(plan, res, route,
                    verify_route3d(met, route, limits, approach=begins, flown=flown),
                    certify_route3d(met, route, limits), tuple(seen), layer, curve, proof)
