r"""Flight along a route with pop-up obstacles and re-planning (``flypath fly``).

The aircraft follows its route at cruise speed; obstacles unknown at take-off (the scenario's
``events``) are detected by its sensor and the route is re-planned from a point ahead with the
same position, heading and curvature (:class:`~flypath.replanning.Replanner`).

Detection
    An event's obstacle becomes known when any part of it comes within ``sensor_range`` of the
    aircraft, or when the aircraft comes within 1 m of the event's ``detected_at`` point. It is
    inflated by the safety margin and added to the known map; if it blocks the rest of the route
    (certified collision check of every remaining segment) the route is re-planned.

Budget and repeatability
    Each re-plan has an iteration budget (``replan_iterations``, default
    :data:`~flypath.replanning.replanner.DEFAULT_REPLAN_ITERATIONS`) and starts at least
    ``speed x replan_latency_s + 1 m`` ahead of the aircraft: the flight is the same for a seed,
    every time. A wall-clock budget (``replan_time_budget_s``) only when asked for; the flight
    then depends on the machine and :attr:`FlightResult.repeatable` is False.

Safe manoeuvre (when no route is found within the re-plan budget)
    The aircraft keeps to the still-free part of its route and brakes (``decel`` m/s², default 2)
    to stop 1 m before the first blocked segment, re-planning once per simulated second; a
    multirotor then hovers there. Once at rest it **turns on the spot**: its re-plans start
    from where it stopped with no start heading (:meth:`Replanner.replan_at_rest`), so the new
    route may leave in any direction, back the way it came included (a street closed ahead
    with no room to turn in it). The turn is flown at rest at ``yaw_rate_deg_s`` (45°/s,
    PX4's default automatic-mode yaw rate) and counted in the flight time; the join is marked
    ``at_rest``, its heading jump the turn. If no route is found for ``hold_s`` (10 s) after it
    stopped, the flight ends with status ``held``: hovering at a safe point, not a crash. If
    the blocked segment is closer than the braking distance the flight ends ``unavoidable``.

    An aircraft that cannot hover (``hover=False``: a fixed-wing) never slows down: it leaves
    its route at a zero-curvature point ahead and flies a **loiter loop** clear of every known
    obstacle (:mod:`flypath.replanning.loiter`: a polygon with spiral corners within
    ``kappa_max`` and the vehicle's curvature rate, G2 throughout), around and around,
    re-planning once per simulated second from a point ahead on the loop (so from every
    heading). After ``hold_s``, and at least one lap, of loitering with no route the flight
    ends ``held`` (loitering at a safe place); with no
    clear loop between the look-ahead and the blocked part it ends ``unavoidable``.

Time step
    The aircraft moves ``dt`` seconds at a time (0.1 s), but never farther in one step than a
    quarter of its sensor range nor farther than the 1 m ``detected_at`` radius
    (:data:`SENSOR_STEP_FRACTION`): at any speed and sensor range, an obstacle is sensed before
    the aircraft can pass it between two looks (``FlightResult.dt_s`` is the step used).

The flight record (:func:`flight_record`) verifies the flown route on exact geometry against
every obstacle, the pop-ups included. It holds no measured time unless asked (``timings``), so
the flight file of a repeatable flight is the same byte for byte.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath import formats
from flypath.checking import Verification, verify_path
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.geometry.corners import TurnJerk
from flypath.metrics import path_metrics
from flypath.path import finite_or_none
from flypath.planners import Budget, Problem
from flypath.replanning.chain import RouteChain
from flypath.replanning.loiter import Loiter, find_loiter
from flypath.replanning.replanner import Replanner
from flypath.world.obstacles import Circle, Obstacle, Rect, World
from flypath.world.scenario import Event, Scenario

__all__ = ["FlightStatus", "FlightResult", "simulate_flight", "join_jumps", "flight_world",
           "flight_record", "DETECT_AT_RADIUS_M", "STOP_MARGIN_M", "YAW_RATE_DEG_S"]

Float = NDArray[np.float64]
DETECT_AT_RADIUS_M = 1.0
STOP_MARGIN_M = 1.0
YAW_RATE_DEG_S = 45.0
"""The rate (°/s) at which a multirotor at rest turns to a new route's heading (PX4's
``MPC_YAWRAUTO_MAX`` default)."""


class FlightStatus(enum.Enum):
    REACHED = "reached_goal"
    HELD = "held"
    """Stopped and hovering at a safe point (or, for an aircraft that cannot hover, loitering
    on a loop clear of every obstacle): no route to the goal was found."""
    UNAVOIDABLE = "unavoidable"
    """An obstacle was detected closer than the braking distance on the route (or, for an
    aircraft that cannot hover, with no clear loiter loop before it)."""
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
    replan_budget: dict[str, float | int] = field(default_factory=dict)
    """The budget of each re-plan: ``{"iterations": N}`` and/or ``{"time_s": S}``."""
    repeatable: bool = True
    """No wall-clock budget: the same seed gives the same flight."""
    replan_latency_s: float = 0.1
    """The latency allowance of each re-plan (s): the look-ahead is ``speed x`` it ``+ 1 m``."""
    dt_s: float = 0.1
    """The flight loop's time step (s), :func:`sensing_step`."""
    loiters: list[dict[str, Any]] = field(default_factory=list)
    """Each loiter loop entered (aircraft that cannot hover): when, where, its size."""
    turns_s: float = 0.0
    """The time spent turning on the spot at rest (s), in ``flight_time_s``."""

    @property
    def reached(self) -> bool:
        return self.status is FlightStatus.REACHED


def _distance_to(obstacle: Obstacle, p: Float) -> float:
    if isinstance(obstacle, Rect):
        gap = np.maximum(np.maximum(np.subtract(obstacle.min, p), np.subtract(p, obstacle.max)),
                         0.0)
        return float(np.hypot(*gap))
    if isinstance(obstacle, Circle):
        return float(np.hypot(*(p - np.asarray(obstacle.center)))) - obstacle.radius
    return float(shapely.distance(shapely.Point(float(p[0]), float(p[1])), obstacle.geometry()))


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


class _Flight:
    """One simulated flight (see :func:`simulate_flight`): the aircraft's state on its route,
    the events still unknown, the records."""

    def __init__(self, scenario: Scenario, replanner: Replanner, rng: np.random.Generator,
                 pending: list[Event], *, speed: float, sensor_range: float, dt: float,
                 decel: float, hold_s: float, hover: bool = True,
                 yaw_rate_deg_s: float = YAW_RATE_DEG_S) -> None:
        self.scenario, self.replanner, self.rng = scenario, replanner, rng
        self.pending = pending
        self.speed, self.sensor_range, self.dt = speed, sensor_range, dt
        self.decel, self.hold_s, self.hover = decel, hold_s, hover
        self.yaw_rate = math.radians(yaw_rate_deg_s)
        self.turning_until = -math.inf  # turning on the spot (at rest) until this time
        self.loiters: list[dict[str, Any]] = []
        self.loiter_since: float | None = None  # loitering (cannot hover) since this time
        self.loiter_s = 0.0  # how long to loiter before holding: hold_s, at least one lap
        self.plans: list[dict[str, Any]] = []
        self.events: list[dict[str, Any]] = []
        self.joins: list[dict[str, Any]] = []
        self.chain: RouteChain | None = None
        self.s = self.t = 0.0
        self.v = speed
        self.stop_at: float | None = None  # holding: stop here
        self.next_retry = math.inf
        self.stopped_since: float | None = None

    def first_plan(self, problem: Problem, max_iter: int) -> bool:
        t0 = time.perf_counter()
        first = self.replanner.planner.solve(problem, budget=Budget(max_iter=max_iter),
                                             rng=self.rng)
        self.plans.append({
            "t": 0.0, "latency_ms": (time.perf_counter() - t0) * 1e3,
            "start": {"position": list(map(float, self.scenario.start)),
                      "heading": self.scenario.start_heading, "curvature": 0.0},
            "status": first.status.value, "iterations": int(first.iterations),
            "segments": first.segments.tolist(), "kinked": False,
        })
        self.message = first.message
        if first.success:
            self.chain = RouteChain(first.segments)
        return first.success

    def at_rest(self) -> bool:
        """A multirotor stopped short of a blocked route (it may turn on the spot)."""
        return self.hover and self.stop_at is not None and self.s >= self.stop_at - 1e-6

    def try_replan(self, reason: str, at_rest: bool = False) -> bool:
        assert self.chain is not None
        rp = self.replanner.replan_at_rest(self.chain, self.s, rng=self.rng) if at_rest \
            else self.replanner.replan(self.chain, self.s, self.v, rng=self.rng)
        self.plans.append({
            "t": self.t, "latency_ms": rp.latency_ms, "reason": reason,
            "start": {"position": rp.position.tolist(),
                      "heading": None if at_rest else finite_or_none(rp.heading),
                      "curvature": rp.curvature},
            "status": rp.result.status.value if rp.result else "no_join_point",
            "iterations": int(rp.result.iterations) if rp.result else 0,
            "segments": rp.result.segments.tolist() if rp.result else [], "kinked": rp.kinked,
            **({"at_rest": True} if at_rest else {}),
        })
        if not rp.success or rp.result is None:
            return False
        new = rp.result.segments
        if rp.kept.shape[0]:
            jumps = join_jumps(rp.kept, new)
            self.joins.append({"t": self.t, "s": rp.join_s, **jumps, "kinked": rp.kinked,
                               **({"at_rest": True} if at_rest else {})})
            if at_rest:  # the turn on the spot, at rest
                self.turning_until = self.t + jumps["heading"] / self.yaw_rate
            self.chain = RouteChain(np.concatenate([rp.kept, new]))
        else:
            self.chain = RouteChain(new)
        self.stop_at = None
        self.next_retry = math.inf
        self.stopped_since = None
        self.loiter_since = None
        return True

    def move(self) -> np.ndarray:
        """One time step along the route (braking towards ``stop_at`` when holding)."""
        assert self.chain is not None
        if self.t < self.turning_until:  # turning on the spot
            self.v = 0.0
        elif self.stop_at is not None:
            self.v = min(self.speed, math.sqrt(max(0.0, 2.0 * self.decel * (self.stop_at
                                                                             - self.s))))
        else:
            self.v = self.speed
        end = self.chain.length if self.stop_at is None else self.stop_at
        self.s = min(self.s + self.v * self.dt, end)
        self.t += self.dt
        return self.chain.point(self.s)

    def sense(self, pos: np.ndarray) -> list[tuple[Event, str]]:
        """The events detected at ``pos``, now added to the known map."""
        found = []
        for ev in list(self.pending):
            by = None
            if _distance_to(ev.obstacle, pos) <= self.sensor_range:
                by = "range"
            elif ev.detected_at is not None and \
                    math.dist(pos, ev.detected_at) <= DETECT_AT_RADIUS_M:
                by = "detected_at"
            if by is not None:
                self.pending.remove(ev)
                self.replanner.add_obstacle(ev.obstacle)
                found.append((ev, by))
        return found

    def react(self, pos: np.ndarray, ev: Event, by: str) -> FlightStatus | None:
        """A detected obstacle: re-plan if it blocks the route, else hold short of it;
        ``UNAVOIDABLE`` when it is inside the braking distance."""
        assert self.chain is not None
        blocked = self.replanner.first_blocked(self.chain, self.s)
        entry: dict[str, Any] = {"t": self.t, "position": pos.tolist(),
                                 "obstacle": ev.obstacle.to_dict(), "detected_by": by,
                                 "blocks_route": blocked is not None, "replanned": False,
                                 "latency_ms": None}
        self.events.append(entry)
        if blocked is None:
            return None
        ok = self.try_replan("obstacle detected")
        entry["replanned"] = ok
        entry["latency_ms"] = self.plans[-1]["latency_ms"]
        if ok:
            return None
        if not self.hover:
            return self.loiter()
        hit = self.replanner.first_hit(self.chain, self.s)
        stop = (self.chain.length if hit is None else hit) - STOP_MARGIN_M
        if self.stop_at is not None and stop >= self.stop_at:
            return None  # already holding short of this one
        if stop < self.s + self.v * self.v / (2.0 * self.decel):
            return FlightStatus.UNAVOIDABLE
        self.stop_at = stop
        self.next_retry = self.t + 1.0
        return None

    def loiter(self) -> FlightStatus | None:
        """No route (an aircraft that cannot hover): onto a loiter loop ahead, clear of every
        known obstacle, flown until a re-plan succeeds or ``hold_s`` has passed;
        ``UNAVOIDABLE`` when there is no such loop before the route is blocked."""
        assert self.chain is not None
        rp = self.replanner
        start = self.s + rp.look_ahead(self.v)
        hit = rp.first_hit(self.chain, self.s)
        end = self.chain.length if hit is None else hit
        found = None if start > end else find_loiter(self.chain, start, end, rp.checker,
                                                     rp.kappa_max, rp.turn_jerk)
        # the earliest clear loop: if the route cannot reach it, no later one can be reached
        if found is None or not rp.free_between(self.chain, self.s, found.k, found.t):
            return FlightStatus.UNAVOIDABLE
        self._enter(found)
        return None

    def _enter(self, loop: Loiter) -> None:
        assert self.chain is not None
        kept, _ = self.chain.split(loop.k, loop.t)
        self.loiter_s = max(self.hold_s, loop.length_m / self.speed)
        laps = int(math.ceil((self.loiter_s + 2.0) * self.speed / loop.length_m)) + 1
        self.chain = RouteChain(np.concatenate([kept, *[loop.segments] * laps]))
        self.loiter_since = self.t + (loop.s - self.s) / self.speed
        self.next_retry = self.t + 1.0
        self.loiters.append({"t": self.t, "s": loop.s, "entry": kept[-1, 3].tolist()
                             if kept.shape[0] else self.chain.segments[0, 0].tolist(),
                             "sides": loop.sides, "turn": loop.turn,
                             "length_m": loop.length_m, "radius_m": loop.radius_m})

    def hold(self) -> bool:
        """While holding: retry now and then; True once stopped (or loitering) for
        ``hold_s``."""
        if self.t >= self.next_retry:
            rest = self.at_rest()
            reason = "turn at rest" if rest else \
                "retry while holding" if self.hover else "retry while loitering"
            if not self.try_replan(reason, at_rest=rest):
                self.next_retry = self.t + 1.0
        if self.loiter_since is not None:
            return self.t - self.loiter_since >= self.loiter_s
        if self.at_rest():
            self.stopped_since = self.t if self.stopped_since is None else self.stopped_since
            return self.t - self.stopped_since >= self.hold_s
        return False

    def fly(self) -> FlightStatus:
        """The loop: move, sense, react, hold, until the goal, a hold, or the time limit."""
        assert self.chain is not None
        t_end = 20.0 * self.chain.length / self.speed + 60.0
        while True:
            if self.s >= self.chain.length - 1e-9 and self.stop_at is None:
                # a chain of loops runs out only after hold_s: never the goal
                return FlightStatus.HELD if self.loiter_since is not None else \
                    FlightStatus.REACHED
            if self.t > t_end:
                return FlightStatus.TIMEOUT
            pos = self.move()
            for ev, by in self.sense(pos):
                status = self.react(pos, ev, by)
                if status is not None:
                    return status
            if (self.stop_at is not None or self.loiter_since is not None) and self.hold():
                return FlightStatus.HELD

    def flown(self, status: FlightStatus) -> np.ndarray:
        assert self.chain is not None
        if status is FlightStatus.REACHED:
            return self.chain.segments
        return self.chain.split(*self.chain.locate(self.s))[0]


def simulate_flight(
    scenario: Scenario,
    planner: str = "flyable",
    *,
    seed: int = 0,
    speed: float = 5.0,
    sensor_range: float = 15.0,
    dt: float = 0.1,
    replan_iterations: int | None = None,
    replan_time_budget_s: float | None = None,
    replan_latency_s: float | None = None,
    safety_margin: float | None = None,
    kappa_max: float | None = None,
    turn_jerk: TurnJerk | None = None,
    planner_options: dict[str, Any] | None = None,
    decel: float = 2.0,
    hold_s: float = 10.0,
    max_iter: int = 5000,
    events: Any = None,
    hover: bool = True,
    yaw_rate_deg_s: float = YAW_RATE_DEG_S,
) -> FlightResult:
    """Fly ``scenario`` with ``planner``, detecting its ``events`` (or the given ones) and
    re-planning (see the module docstring). The same for a seed unless a wall-clock budget
    ``replan_time_budget_s`` is given (see :class:`Replanner` for the re-plan options;
    ``turn_jerk``: the vehicle's, for planners that bound the rate of change of curvature;
    ``hover=False``: an aircraft that cannot hover, whose safe manoeuvre is a loiter loop;
    ``yaw_rate_deg_s``: how fast a multirotor at rest turns to a new route, °/s)."""
    for name, value in (("speed", speed), ("sensor_range", sensor_range), ("dt", dt),
                        ("decel", decel), ("yaw_rate_deg_s", yaw_rate_deg_s)):
        if not (math.isfinite(value) and value > 0):
            raise OptionError(name, value, "must be a finite number > 0")
    margin = scenario.safety_margin if safety_margin is None else safety_margin
    world = scenario.world(margin)
    kmax = kappa_max if kappa_max is not None else (scenario.kappa_max or 0.5)
    replanner = Replanner(world, scenario.goal, planner, kappa_max=kmax, safety_margin=margin,
                          turn_jerk=turn_jerk,
                          replan_iterations=replan_iterations,
                          time_budget_s=replan_time_budget_s, replan_latency_s=replan_latency_s,
                          planner_options=planner_options)
    pending = list(scenario.events if events is None else events)
    popups = tuple(e.obstacle for e in pending)
    step = sensing_step(dt, speed, sensor_range)
    flight = _Flight(scenario, replanner, np.random.default_rng(seed), pending, speed=speed,
                     sensor_range=sensor_range, dt=step, decel=decel, hold_s=hold_s,
                     hover=hover, yaw_rate_deg_s=yaw_rate_deg_s)
    problem = Problem(world, np.asarray(scenario.start, float), np.asarray(scenario.goal, float),
                      kappa_max=kmax, start_heading=scenario.start_heading, turn_jerk=turn_jerk)
    if not flight.first_plan(problem, max_iter):
        return _stated(FlightResult(FlightStatus.NO_INITIAL_ROUTE, np.zeros((0, 4, 2)),
                                    flight.plans, popups=popups, message=flight.message),
                       replanner, step)
    status = flight.fly()
    held = f"holding (hovering) at s = {flight.s:.1f} m" if hover else (
        f"loitering on a {flight.loiters[-1]['length_m']:.0f} m loop"
        if flight.loiters else "loitering")
    msg = {FlightStatus.REACHED: "reached the goal",
           FlightStatus.HELD: f"no route to the goal: {held}",
           FlightStatus.TIMEOUT: "simulated time limit reached",
           FlightStatus.UNAVOIDABLE: "obstacle inside the braking distance" if hover else
           "no loiter loop clear of the obstacles before the route is blocked"}[status]
    result = FlightResult(status, flight.flown(status), flight.plans, flight.events,
                          flight.joins, flight.t, popups, msg)
    result.loiters = flight.loiters
    result.turns_s = sum(j["heading"] for j in flight.joins if j.get("at_rest")) \
        / flight.yaw_rate
    return _stated(result, replanner, step)


SENSOR_STEP_FRACTION = 0.25
"""The longest step of the flight loop, as a share of the sensor range."""


def sensing_step(dt: float, speed: float, sensor_range: float) -> float:
    """The flight loop's time step: ``dt``, shortened so that one step covers at most
    :data:`SENSOR_STEP_FRACTION` of the sensor range and at most the ``detected_at`` radius."""
    reach = min(SENSOR_STEP_FRACTION * sensor_range, DETECT_AT_RADIUS_M)
    return min(dt, reach / speed)


def _stated(result: FlightResult, replanner: Replanner, step: float) -> FlightResult:
    """``result`` with the re-plan budget, the repeatability, the latency allowance and the
    time step."""
    result.dt_s = step
    result.replan_budget = replanner.budget_record()
    result.repeatable = replanner.repeatable
    result.replan_latency_s = replanner.replan_latency_s
    return result


def flight_world(scenario: Scenario, result: FlightResult, safety_margin: float | None = None
                 ) -> World:
    """Every obstacle the flight met, inflated by the safety margin: the scenario's and the
    pop-ups (the world a flown route is verified in)."""
    world = scenario.world(safety_margin)
    return World.from_obstacles(world.lo, world.hi, (*world.obstacles, *result.popups),
                                margin=world.margin)


def _untimed(entries: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in e.items() if k != "latency_ms"} for e in entries]


def flight_record(scenario: Scenario, result: FlightResult, *, planner: str, seed: int,
                  params: dict[str, Any], safety_margin: float | None = None,
                  timings: bool = False) -> tuple[dict[str, Any], Verification | None]:
    """The flight file ``flypath fly`` writes, and the exact verification of the flown route
    against every obstacle, pop-ups included (None without a route). Measured times
    (``latency_ms`` of each plan and event) only with ``timings``: without them the file of a
    repeatable flight is the same byte for byte for a seed."""
    check = None
    if result.segments.shape[0]:
        check = verify_path(flight_world(scenario, result, safety_margin), result.segments)
    metrics = path_metrics(result.segments) if result.segments.shape[0] else None
    record = {
        "format": formats.format_tag("flight"),
        "scenario": scenario.name, "planner": planner, "seed": seed,
        "status": result.status.value, "message": result.message,
        "repeatable": result.repeatable, "replan_budget": result.replan_budget,
        "segments": result.segments.tolist(),
        "plans": result.plans if timings else _untimed(result.plans),
        "events": result.events if timings else _untimed(result.events),
        "joins": result.joins, "flight_time_s": result.flight_time_s,
        # a turn on the spot is a corner: sharpness infinite there, written as null
        "metrics": None if metrics is None else {k: finite_or_none(x) for k, x
                                                 in metrics.to_dict().items()},
        "verification": None if check is None else {
            "collides": check.collides, "min_clearance_m": finite_or_none(check.min_clearance_m),
            "safety_margin_m": check.margin_m,
            "min_zone_clearance_m": finite_or_none(check.min_zone_clearance_m),
            "kappa_max": check.kappa_max, "includes_popups": True},
        "params": {**params, "dt_s": result.dt_s},
    }
    if result.loiters:
        record["loiters"] = result.loiters
    return record, check
