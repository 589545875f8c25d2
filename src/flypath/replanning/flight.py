r"""Flight along a route, pop-up obstacles, and re-planning with a G2 join.

The join
    A new route must start where the old one is left with the same position, heading *and
    curvature*. The routes of ``flyable`` and ``g2-bezier-rrt`` have zero curvature on their
    straight pieces and at their corner ends, and both planners start a route with zero curvature
    along a given heading. So the re-planner leaves the old route at the first **zero-curvature
    point** at least ``look-ahead`` metres ahead of the aircraft (``speed x time budget + 1 m``:
    the aircraft must not pass it while the planner runs): anywhere on a straight piece, or at a
    segment end whose curvature is 0. When there is none before the obstacle, it joins at the
    look-ahead point itself and the new route starts on the old one's curve
    (``start_curvature``; ``g2-bezier-rrt`` does this with a first edge whose curvature is the
    given one at its start and 0 at its end; ``flyable`` hands such a start to it). The old
    route is kept up to there (split exactly, de Casteljau) and the new route starts there with
    ``start_heading`` = the old tangent. Position,
    heading and curvature are then continuous to rounding. A planner that cannot honour a start
    heading (the straight-edge baselines) still re-plans, from the same point without one, and the
    join is reported as kinked.

Detection
    An event's obstacle becomes known when any part of it comes within ``sensor_range`` of the
    aircraft, or when the aircraft comes within 1 m of the event's ``detected_at`` point. It is
    inflated by the safety margin and added to the known map; if it blocks the rest of the route
    (certified collision check of every remaining segment) the route is re-planned.

Safe manoeuvre (when no route is found within the time budget)
    The aircraft keeps to the still-free part of its route and brakes (``decel`` m/s², default 2)
    to stop 1 m before the first blocked segment, re-planning once per simulated second; a
    multirotor then hovers there. If it has stopped and no route is found for ``hold_s`` (10 s),
    the flight ends with status ``held``: hovering at a safe point, not a crash. If the blocked
    segment is closer than the braking distance the flight ends ``unavoidable``.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.checking import OK, SegmentChecker
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.planners import PLANNERS, Budget, Planner, PlanResult, Problem, make_planner
from flypath.world.obstacles import Circle, Obstacle, Rect, World
from flypath.world.scenario import Scenario

__all__ = ["RouteChain", "Replanner", "Replan", "FlightStatus", "FlightResult",
           "simulate_flight"]

Float = NDArray[np.float64]
_TABLE = 65
_ZERO_KAPPA = 1e-9
DETECT_AT_RADIUS_M = 1.0
STOP_MARGIN_M = 1.0


# ----------------------------------------------------------------------------- route chain


class RouteChain:
    """A chain of cubic segments ``(m, 4, 2)`` addressed by arc length ``s`` (m).

    Arc length inside a segment comes from a 65-point table of the trapezoid-integrated speed,
    enough for simulation; splitting is exact (de Casteljau at the parameter found)."""

    def __init__(self, segments: Float) -> None:
        self.segments = np.asarray(segments, dtype=float)
        if self.segments.ndim != 3 or self.segments.shape[1:] != (4, 2) or \
                self.segments.shape[0] == 0:
            raise ValueError(f"a route needs segments (m >= 1, 4, 2), got {self.segments.shape}")
        t = np.linspace(0.0, 1.0, _TABLE)
        d1 = bezier.derivative(self.segments, t, 1)
        speed = np.hypot(d1[..., 0], d1[..., 1])
        cum = np.concatenate([np.zeros((self.segments.shape[0], 1)),
                              np.cumsum(0.5 * (speed[:, 1:] + speed[:, :-1]) * np.diff(t),
                                        axis=1)], axis=1)
        self._t = t
        self._cum = cum
        self.seg_len = cum[:, -1]
        self.offsets = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.offsets[-1])

    def locate(self, s: float) -> tuple[int, float]:
        """Segment index and parameter at arc length ``s`` (clipped to the chain)."""
        s = min(max(s, 0.0), self.length)
        k = int(np.searchsorted(self.offsets, s, side="right") - 1)
        k = min(max(k, 0), self.segments.shape[0] - 1)
        local = s - self.offsets[k]
        return k, float(np.interp(local, self._cum[k], self._t))

    def point(self, s: float) -> Float:
        k, t = self.locate(s)
        return bezier.evaluate(self.segments[k], [t])[0]

    def tangent(self, k: int, t: float) -> Float:
        d = bezier.derivative(self.segments[k], [t], 1)[0]
        if np.hypot(*d) == 0.0:  # a vanishing leg: the direction of the next non-zero one
            seg = self.segments[k]
            d = seg[3] - seg[0] if t >= 0.5 else seg[1] - seg[0]
        return d / np.hypot(*d)

    def split(self, k: int, t: float) -> tuple[Float, Float]:
        """The chain up to ``(k, t)`` and from there on, as two segment arrays."""
        segs = self.segments
        if t <= 0.0:
            return segs[:k].copy(), segs[k:].copy()
        if t >= 1.0:
            return segs[: k + 1].copy(), segs[k + 1 :].copy()
        left, right = bezier.split(segs[k], t)
        return (np.concatenate([segs[:k], left[None]]),
                np.concatenate([right[None], segs[k + 1 :]]))

    def zero_curvature_point(self, s_from: float) -> tuple[int, float, float] | None:
        """The first point at or after ``s_from`` where the curvature is zero: ``(k, t, s)``."""
        k0, t0 = self.locate(s_from)
        for k in range(k0, self.segments.shape[0]):
            seg = self.segments[k]
            chord = seg[3] - seg[0]
            scale = float(np.hypot(*chord)) ** 2
            a, b = seg[1] - seg[0], seg[2] - seg[0]
            c1 = abs(float(a[0] * chord[1] - a[1] * chord[0]))
            c2 = abs(float(b[0] * chord[1] - b[1] * chord[0]))
            if scale > 0 and max(c1, c2) <= 1e-12 * scale:  # straight piece: anywhere on it
                t = t0 if k == k0 else 0.0
                return k, t, max(s_from, float(self.offsets[k]))
            if float(bezier.curvature(seg, [1.0])[0]) <= _ZERO_KAPPA:
                return k, 1.0, float(self.offsets[k + 1])
        return None


# ----------------------------------------------------------------------------- re-planner


@dataclass(frozen=True)
class Replan:
    """What :meth:`Replanner.replan` did."""

    success: bool
    kept: Float
    """The old route up to the join ``(k, 4, 2)``."""
    join_s: float
    """Arc length of the join along the old route (m)."""
    position: Float
    heading: float
    result: PlanResult | None
    latency_ms: float
    curvature: float = 0.0
    kinked: bool = False
    """The planner could not honour the start heading: the join has a heading jump."""
    reason: str = ""


class Replanner:
    """Plans new routes on a map that changes in flight.

    Parameters
    ----------
    world : World
        The known map at take-off, already inflated by the safety margin.
    goal : array_like
        Goal point.
    planner : str or Planner
        A registered planner name (options in ``planner_options``) or a planner object.
    kappa_max : float
        Curvature limit (1/m).
    safety_margin : float
        Margin (m) added to every obstacle given to :meth:`add_obstacle`.
    time_budget_s : float
        Wall-clock budget of one re-plan (s).
    """

    def __init__(self, world: World, goal: Any, planner: str | Planner = "flyable", *,
                 kappa_max: float = 0.5, safety_margin: float = 0.0,
                 time_budget_s: float = 0.1, planner_options: dict[str, Any] | None = None,
                 goal_heading: float | None = None) -> None:
        if not (math.isfinite(time_budget_s) and time_budget_s > 0):
            raise OptionError("time_budget_s", time_budget_s, "must be a finite number > 0 (s)")
        if not (math.isfinite(safety_margin) and safety_margin >= 0):
            raise OptionError("safety_margin", safety_margin, "must be a finite number >= 0")
        self._static = world
        self._extra: list[Obstacle] = []
        self.goal = np.asarray(goal, dtype=float)
        self.kappa_max = float(kappa_max)
        self.margin = float(safety_margin)
        self.time_budget_s = float(time_budget_s)
        self.goal_heading = goal_heading
        if isinstance(planner, str):
            PLANNERS[planner]  # names an unknown planner
            self.planner: Planner = make_planner(planner, **(planner_options or {}))
        else:
            self.planner = planner
        self._world = world
        self._checker = self._make_checker()

    # map updates ------------------------------------------------------------------------
    def add_obstacle(self, obstacle: Obstacle) -> None:
        """A newly known obstacle (raw; the safety margin is added here)."""
        self._extra.append(obstacle)
        self._rebuild()

    def remove_obstacle(self, obstacle: Obstacle) -> None:
        """Forget an obstacle added with :meth:`add_obstacle` (e.g. it has moved away)."""
        try:
            self._extra.remove(obstacle)
        except ValueError:
            raise OptionError("obstacle", obstacle, "was never added") from None
        self._rebuild()

    @property
    def world(self) -> World:
        return self._world

    @property
    def known_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(self._extra)

    def _rebuild(self) -> None:
        extra = [o.inflated(self.margin) if self.margin else o for o in self._extra]
        self._world = World.from_obstacles(self._static.lo, self._static.hi,
                                           (*self._static.obstacles, *extra))
        self._checker = self._make_checker()

    def _make_checker(self) -> SegmentChecker:
        return SegmentChecker(self._world, kappa_max=math.inf, mode="certified")

    # checks -----------------------------------------------------------------------------
    def first_blocked(self, chain: RouteChain, s_from: float) -> float | None:
        """Arc length where the first segment at or after ``s_from`` that is not certified free
        begins (the part of the current segment still ahead is checked alone); None if free."""
        k0, t0 = chain.locate(s_from)
        for k in range(k0, chain.segments.shape[0]):
            seg = chain.segments[k]
            if k == k0 and 0.0 < t0 < 1.0:
                seg = bezier.split(seg, t0)[1]
            if self._checker.check(seg) != OK:
                return max(s_from, float(chain.offsets[k]))
        return None

    def first_hit(self, chain: RouteChain, s_from: float, samples: int = 400) -> float | None:
        """Arc length of the first point ahead of ``s_from`` that collides in the known map
        (dense samples of the first segment that is not certified free); None if free."""
        from flypath.checking import points_collide

        start = self.first_blocked(chain, s_from)
        if start is None:
            return None
        k, t = chain.locate(start)
        ts = np.linspace(t, 1.0, samples + 1)
        pts = bezier.evaluate(chain.segments[k], ts)
        hit = np.nonzero(points_collide(self._world, pts))[0]
        if hit.size == 0:  # within the certified tolerance only: treat the segment end as hit
            return float(chain.offsets[k + 1])
        local = np.interp(ts[hit[0]], chain._t, chain._cum[k])
        return float(chain.offsets[k] + local)

    def _free_between(self, chain: RouteChain, s_from: float, k_end: int, t_end: float) -> bool:
        """The route from ``s_from`` to ``(k_end, t_end)`` is certified free."""
        k0, t0 = chain.locate(s_from)
        for k in range(k0, k_end + 1):
            seg = chain.segments[k]
            lo = t0 if k == k0 else 0.0
            hi = t_end if k == k_end else 1.0
            if hi <= lo:
                continue
            if hi < 1.0:
                seg = bezier.split(seg, hi)[0]
                lo = lo / hi
            if lo > 0.0:
                seg = bezier.split(seg, lo)[1]
            if self._checker.check(seg) != OK:
                return False
        return True

    # planning ---------------------------------------------------------------------------
    def plan_from(self, position: Any, heading: float | None,
                  rng: int | np.random.Generator | None = None, curvature: float = 0.0
                  ) -> tuple[PlanResult, bool]:
        """A route from ``position`` leaving along ``heading`` (rad) with ``curvature`` (1/m),
        under the time budget. Returns the result and whether the heading had to be dropped
        (a non-zero curvature the planner cannot honour raises :class:`OptionError`)."""
        budget = Budget(max_iter=None, time_limit_s=self.time_budget_s)
        problem = Problem(self._world, position, self.goal, kappa_max=self.kappa_max,
                          start_heading=heading, goal_heading=self.goal_heading,
                          start_curvature=curvature)
        try:
            return self.planner.solve(problem, budget=budget, rng=rng), False
        except OptionError as exc:
            if exc.option != "start_heading":
                raise
        problem = Problem(self._world, position, self.goal, kappa_max=self.kappa_max,
                          goal_heading=self.goal_heading)
        return self.planner.solve(problem, budget=budget, rng=rng), True

    def replan(self, chain: RouteChain, s_now: float, speed: float,
               rng: int | np.random.Generator | None = None) -> Replan:
        """Keep ``chain`` up to the first zero-curvature point far enough ahead of ``s_now``
        and plan a new route from there (see the module docstring)."""
        ahead = min(s_now + max(0.0, speed) * self.time_budget_s + 1.0, chain.length)
        found = chain.zero_curvature_point(ahead)
        curvature = 0.0
        if found is None or not self._free_between(chain, s_now, found[0], found[1]):
            # no zero-curvature point on the free part: join at the look-ahead point itself,
            # starting the new route on the old one's curve (planners that can: g2-bezier-rrt)
            k, t = chain.locate(ahead)
            if not self._free_between(chain, s_now, k, t):
                return Replan(False, chain.segments[:0], s_now, chain.point(s_now), math.nan,
                              None, 0.0, reason="the route is blocked inside the look-ahead")
            found = (k, t, ahead)
            curvature = float(bezier.curvature(chain.segments[k], [t], signed=True)[0])
        k, t, s_join = found
        kept, _ = chain.split(k, t)
        if kept.shape[0]:
            position = kept[-1, 3].copy()
            tan = chain.tangent(k, t)
        else:
            position = chain.segments[0, 0].copy()
            tan = chain.tangent(0, 0.0)
        heading = math.atan2(float(tan[1]), float(tan[0]))
        t0 = time.perf_counter()
        try:
            result, kinked = self.plan_from(position, heading, rng=rng, curvature=curvature)
        except OptionError as exc:
            if exc.option != "start_curvature":
                raise
            return Replan(False, chain.segments[:0], s_now, position, heading, None,
                          (time.perf_counter() - t0) * 1e3,
                          reason=f"no zero-curvature point ahead and {exc}")
        latency = (time.perf_counter() - t0) * 1e3
        return Replan(result.success, kept, s_join, position, heading, result, latency,
                      curvature, kinked=kinked, reason="" if result.success else result.message)


# ----------------------------------------------------------------------------- flight


class FlightStatus(enum.Enum):
    REACHED = "reached_goal"
    HELD = "held"
    """Stopped and hovering at a safe point: no route to the goal was found."""
    UNAVOIDABLE = "unavoidable"
    """An obstacle was detected closer than the braking distance on the route."""
    NO_INITIAL_ROUTE = "no_initial_route"
    TIMEOUT = "timeout"


@dataclass
class FlightResult:
    status: FlightStatus
    segments: Float
    """The flown route (start to goal, or to where the aircraft stopped)."""
    plans: list[dict[str, Any]] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    joins: list[dict[str, Any]] = field(default_factory=list)
    flight_time_s: float = 0.0
    popups: tuple[Obstacle, ...] = ()
    message: str = ""

    @property
    def reached(self) -> bool:
        return self.status is FlightStatus.REACHED


def _distance_to(obstacle: Obstacle, p: Float) -> float:
    if isinstance(obstacle, Rect):
        gap = np.maximum(np.maximum(np.subtract(obstacle.min, p), np.subtract(p, obstacle.max)),
                         0.0)
        return float(np.hypot(*gap))
    assert isinstance(obstacle, Circle)
    return float(np.hypot(*(p - np.asarray(obstacle.center)))) - obstacle.radius


def join_jumps(before: Float, after: Float) -> dict[str, float]:
    """Position, heading and signed-curvature jumps between the last segment of ``before`` and
    the first of ``after``."""
    a, b = before[-1], after[0]
    ta = a[3] - a[2] if np.hypot(*(a[3] - a[2])) else a[3] - a[0]
    tb = b[1] - b[0] if np.hypot(*(b[1] - b[0])) else b[3] - b[0]
    cross = ta[0] * tb[1] - ta[1] * tb[0]
    ka = float(bezier.curvature(a, [1.0], signed=True)[0])
    kb = float(bezier.curvature(b, [0.0], signed=True)[0])
    return {"position": float(np.hypot(*(a[3] - b[0]))),
            "heading": abs(math.atan2(cross, float(ta @ tb))),
            "curvature": abs(ka - kb)}


def simulate_flight(
    scenario: Scenario,
    planner: str = "flyable",
    *,
    seed: int = 0,
    speed: float = 5.0,
    sensor_range: float = 15.0,
    dt: float = 0.1,
    replan_budget_s: float = 0.1,
    safety_margin: float | None = None,
    kappa_max: float | None = None,
    planner_options: dict[str, Any] | None = None,
    decel: float = 2.0,
    hold_s: float = 10.0,
    max_iter: int = 5000,
    events: Any = None,
) -> FlightResult:
    """Fly ``scenario`` with ``planner``, detecting its ``events`` (or the given ones) and
    re-planning (see the module docstring). Deterministic for a seed."""
    for name, value in (("speed", speed), ("sensor_range", sensor_range), ("dt", dt),
                        ("replan_budget_s", replan_budget_s), ("decel", decel)):
        if not (math.isfinite(value) and value > 0):
            raise OptionError(name, value, "must be a finite number > 0")
    margin = scenario.safety_margin if safety_margin is None else safety_margin
    world = scenario.world(margin)
    kmax = kappa_max if kappa_max is not None else (scenario.kappa_max or 0.5)
    replanner = Replanner(world, scenario.goal, planner, kappa_max=kmax, safety_margin=margin,
                          time_budget_s=replan_budget_s, planner_options=planner_options)
    rng = np.random.default_rng(seed)
    pending = list(scenario.events if events is None else events)
    popups = tuple(e.obstacle for e in pending)

    t0 = time.perf_counter()
    first = replanner.planner.solve(
        Problem(world, np.asarray(scenario.start, float), np.asarray(scenario.goal, float),
                kappa_max=kmax,
                start_heading=scenario.start_heading),
        budget=Budget(max_iter=max_iter), rng=rng)
    plans: list[dict[str, Any]] = [{
        "t": 0.0, "latency_ms": (time.perf_counter() - t0) * 1e3,
        "start": {"position": list(map(float, scenario.start)),
                  "heading": scenario.start_heading, "curvature": 0.0},
        "status": first.status.value, "segments": first.segments.tolist(), "kinked": False,
    }]
    if not first.success:
        return FlightResult(FlightStatus.NO_INITIAL_ROUTE, np.zeros((0, 4, 2)), plans,
                            popups=popups, message=first.message)
    chain = RouteChain(first.segments)
    events_out: list[dict[str, Any]] = []
    joins: list[dict[str, Any]] = []
    s = 0.0
    t = 0.0
    v = speed
    stop_at: float | None = None  # holding: stop here
    next_retry = math.inf
    stopped_since: float | None = None
    nominal = chain.length / speed
    t_end = 20.0 * nominal + 60.0

    def try_replan(reason: str) -> bool:
        nonlocal chain, stop_at, next_retry, stopped_since
        rp = replanner.replan(chain, s, v, rng=rng)
        record: dict[str, Any] = {
            "t": t, "latency_ms": rp.latency_ms, "reason": reason,
            "start": {"position": rp.position.tolist(), "heading": rp.heading,
                      "curvature": rp.curvature},
            "status": rp.result.status.value if rp.result else "no_join_point",
            "segments": rp.result.segments.tolist() if rp.result else [], "kinked": rp.kinked,
        }
        plans.append(record)
        if not rp.success or rp.result is None:
            return False
        new = rp.result.segments
        if rp.kept.shape[0]:
            joins.append({"t": t, "s": rp.join_s, **join_jumps(rp.kept, new),
                          "kinked": rp.kinked})
            chain = RouteChain(np.concatenate([rp.kept, new]))
        else:
            chain = RouteChain(new)
        stop_at = None
        next_retry = math.inf
        stopped_since = None
        return True

    while True:
        if s >= chain.length - 1e-9 and stop_at is None:
            status = FlightStatus.REACHED
            break
        if t > t_end:
            status = FlightStatus.TIMEOUT
            break
        # move
        if stop_at is not None:
            v = min(speed, math.sqrt(max(0.0, 2.0 * decel * (stop_at - s))))
        else:
            v = speed
        s = min(s + v * dt, chain.length if stop_at is None else stop_at)
        t += dt
        pos = chain.point(s)
        # sense
        detected_now = []
        for ev in list(pending):
            by = None
            if _distance_to(ev.obstacle, pos) <= sensor_range:
                by = "range"
            elif ev.detected_at is not None and \
                    math.dist(pos, ev.detected_at) <= DETECT_AT_RADIUS_M:
                by = "detected_at"
            if by is not None:
                pending.remove(ev)
                replanner.add_obstacle(ev.obstacle)
                detected_now.append((ev, by))
        for ev, by in detected_now:
            blocked = replanner.first_blocked(chain, s)
            entry: dict[str, Any] = {"t": t, "position": pos.tolist(),
                                     "obstacle": ev.obstacle.to_dict(), "detected_by": by,
                                     "blocks_route": blocked is not None, "replanned": False,
                                     "latency_ms": None}
            events_out.append(entry)
            if blocked is None:
                continue
            ok = try_replan("obstacle detected")
            entry["replanned"] = ok
            entry["latency_ms"] = plans[-1]["latency_ms"]
            if not ok:
                hit = replanner.first_hit(chain, s)
                stop = (chain.length if hit is None else hit) - STOP_MARGIN_M
                if stop_at is not None and stop >= stop_at:
                    continue  # already holding short of this one
                if stop < s + v * v / (2.0 * decel):
                    return FlightResult(FlightStatus.UNAVOIDABLE,
                                        chain.split(*chain.locate(s))[0], plans, events_out,
                                        joins, t, popups, "obstacle inside the braking distance")
                stop_at = stop
                next_retry = t + 1.0
        # holding: retry now and then; give up after hold_s stopped
        if stop_at is not None:
            if t >= next_retry:
                if not try_replan("retry while holding"):
                    next_retry = t + 1.0
            if stop_at is not None and s >= stop_at - 1e-6:
                stopped_since = t if stopped_since is None else stopped_since
                if t - stopped_since >= hold_s:
                    status = FlightStatus.HELD
                    break
    if status is FlightStatus.REACHED:
        flown = chain.segments
    else:
        flown = chain.split(*chain.locate(s))[0]
    msg = {FlightStatus.REACHED: "reached the goal",
           FlightStatus.HELD: f"no route to the goal: holding (hovering) at s = {s:.1f} m",
           FlightStatus.TIMEOUT: "simulated time limit reached"}.get(status, "")
    return FlightResult(status, flown, plans, events_out, joins, t, popups, msg)
