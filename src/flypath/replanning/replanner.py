"""Re-planning from the aircraft's state on a map that changes in flight.

The join
    A new route must start where the old one is left with the same position, heading *and
    curvature*. The routes of ``flyable`` and ``g2-bezier-rrt`` have zero curvature on their
    straight pieces and at their corner ends, and both planners start a route with zero curvature
    along a given heading. So the re-planner leaves the old route at the first **zero-curvature
    point** at least ``look-ahead`` metres ahead of the aircraft (``speed x replan_latency_s +
    1 m``: the aircraft flies on while the planner runs and must not pass it; the latency
    allowance is a stated parameter, never a measured time, so the join does not depend on the
    clock): anywhere on a straight piece, or at a
    segment end whose curvature is 0. When there is none before the obstacle, it joins at the
    look-ahead point itself and the new route starts on the old one's curve
    (``start_curvature``; ``g2-bezier-rrt`` does this with a first edge whose curvature is the
    given one at its start and 0 at its end; ``flyable`` hands such a start to it). The old
    route is kept up to there (split exactly, de Casteljau) and the new route starts there with
    ``start_heading`` = the old tangent. Position,
    heading and curvature are then continuous to rounding. A planner that cannot honour a start
    heading (the straight-edge baselines) still re-plans, from the same point without one, and the
    join is reported as kinked.

At rest
    A multirotor that has stopped short of a blocked route can turn on the spot:
    :meth:`Replanner.replan_at_rest` keeps the old route up to where it stands and plans from
    there with no start heading, so the new route may leave in any direction (the flight loop,
    :mod:`flypath.replanning.flight`, flies the turn at rest and marks the join ``at_rest``).

The budget
    By default each re-plan may run ``replan_iterations`` iterations of the planner's main loop
    (:data:`DEFAULT_REPLAN_ITERATIONS`), so a flight is the same for a seed on any machine and
    under any load. A wall-clock budget (``time_budget_s``) is there when asked for; the
    re-plans then depend on the machine's speed and :attr:`Replanner.repeatable` is False.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.checking import OK, SegmentChecker, points_collide
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.geometry.corners import TurnJerk
from flypath.planners import (
    PLANNERS,
    Budget,
    Planner,
    PlanResult,
    Problem,
    capabilities_of,
    make_planner,
)
from flypath.replanning.chain import RouteChain
from flypath.world.obstacles import Obstacle, World

__all__ = ["DEFAULT_REPLAN_ITERATIONS", "DEFAULT_REPLAN_LATENCY_S", "Replan", "Replanner"]

Float = NDArray[np.float64]

DEFAULT_REPLAN_ITERATIONS = 1000
"""Iterations per re-plan. Measured on ``popup`` (50 seeds, x86_64): every ``g2-bezier-rrt``
re-plan that succeeds needs at most 858 iterations (median 77); 1000 iterations of one that
finds nothing take about 72 ms on an idle core (135-150 ms with the cores shared), about what
the former 0.1 s wall-clock budget allowed; ``flyable`` re-plans in one round (its
``g2-bezier-rrt`` fallback gets the rest)."""
DEFAULT_REPLAN_LATENCY_S = 0.1
"""The time the aircraft is assumed to fly on while a re-plan runs (s)."""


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
    at_rest: bool = False
    """Planned from rest with no start heading (:meth:`Replanner.replan_at_rest`): the join
    may turn on the spot."""


class Replanner:
    """Plans new routes on a map that changes in flight.

    Parameters
    ----------
    world : World
        The known map at take-off, with its safety margin.
    goal : array_like
        Goal point.
    planner : str or Planner
        A registered planner name (options in ``planner_options``) or a planner object.
    kappa_max : float
        Curvature limit (1/m).
    safety_margin : float or None
        The safety margin (m) of the whole map, obstacles added in flight included (``None``:
        the world's).
    replan_iterations : int or None
        Iteration budget of one re-plan (default :data:`DEFAULT_REPLAN_ITERATIONS` without a
        ``time_budget_s``; with one, an extra limit). Repeatable: the same seed, the same plan.
    time_budget_s : float or None
        Wall-clock budget of one re-plan (s), only when asked for: the plans then depend on the
        machine's speed and load (:attr:`repeatable` is False).
    replan_latency_s : float or None
        Latency allowance (s): the aircraft flies on for this long while a re-plan runs, so the
        new route starts at least ``speed x replan_latency_s + 1 m`` ahead of it. Default: the
        ``time_budget_s`` when one is given, else :data:`DEFAULT_REPLAN_LATENCY_S` (0.1 s).
    """

    def __init__(self, world: World, goal: Any, planner: str | Planner = "flyable", *,
                 kappa_max: float = 0.5, safety_margin: float | None = None,
                 turn_jerk: TurnJerk | None = None,
                 replan_iterations: int | None = None, time_budget_s: float | None = None,
                 replan_latency_s: float | None = None,
                 planner_options: dict[str, Any] | None = None,
                 goal_heading: float | None = None) -> None:
        if time_budget_s is not None and not (math.isfinite(time_budget_s) and time_budget_s > 0):
            raise OptionError("time_budget_s", time_budget_s, "must be a finite number > 0 (s)")
        if replan_iterations is None and time_budget_s is None:
            replan_iterations = DEFAULT_REPLAN_ITERATIONS
        if replan_iterations is not None and (isinstance(replan_iterations, bool) or not
                                              isinstance(replan_iterations, int | np.integer)
                                              or replan_iterations < 1):
            raise OptionError("replan_iterations", replan_iterations, "must be an integer >= 1")
        if replan_latency_s is None:
            replan_latency_s = DEFAULT_REPLAN_LATENCY_S if time_budget_s is None \
                else time_budget_s
        if not (math.isfinite(replan_latency_s) and replan_latency_s >= 0):
            raise OptionError("replan_latency_s", replan_latency_s,
                              "must be a finite number >= 0 (s)")
        if safety_margin is not None:
            if not (math.isfinite(safety_margin) and safety_margin >= 0):
                raise OptionError("safety_margin", safety_margin, "must be a finite number >= 0")
            world = world.with_margin(float(safety_margin))
        self._static = world
        self._extra: list[Obstacle] = []
        self.goal = np.asarray(goal, dtype=float)
        self.kappa_max = float(kappa_max)
        self.turn_jerk = turn_jerk
        self.margin = world.margin
        self.replan_iterations = None if replan_iterations is None else int(replan_iterations)
        self.time_budget_s = None if time_budget_s is None else float(time_budget_s)
        self.replan_latency_s = float(replan_latency_s)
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
        """A newly known obstacle (its true shape; the map's safety margin applies)."""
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
    def budget(self) -> Budget:
        """The budget of one re-plan (first route found ends it)."""
        return Budget(max_iter=self.replan_iterations, time_limit_s=self.time_budget_s)

    @property
    def repeatable(self) -> bool:
        """True when re-plans depend on the seed only (no wall-clock budget)."""
        return self.time_budget_s is None

    def budget_record(self) -> dict[str, float | int]:
        """The budget as the flight file states it: ``{"iterations": N}`` and/or
        ``{"time_s": S}``."""
        out: dict[str, float | int] = {}
        if self.replan_iterations is not None:
            out["iterations"] = self.replan_iterations
        if self.time_budget_s is not None:
            out["time_s"] = self.time_budget_s
        return out

    def look_ahead(self, speed: float) -> float:
        """How far ahead of the aircraft (m) a re-plan may start at ``speed`` (m/s): the
        distance flown during the latency allowance, plus 1 m."""
        return max(0.0, speed) * self.replan_latency_s + 1.0

    @property
    def world(self) -> World:
        return self._world

    @property
    def known_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(self._extra)

    def _rebuild(self) -> None:
        self._world = World.from_obstacles(self._static.lo, self._static.hi,
                                           (*self._static.obstacles, *self._extra),
                                           margin=self._static.margin)
        self._checker = self._make_checker()

    @property
    def checker(self) -> SegmentChecker:
        """The certified segment check on the known map (curvature not checked)."""
        return self._checker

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
        """Arc length of the first point ahead of ``s_from`` that collides in the known map,
        or a little before it: the last free sample before the first colliding one (dense
        samples of the first segment that is not certified free), so that stopping short of it
        stops short of the obstacle; None if free."""
        start = self.first_blocked(chain, s_from)
        if start is None:
            return None
        k, t = chain.locate(start)
        ts = np.linspace(t, 1.0, samples + 1)
        pts = bezier.evaluate(chain.segments[k], ts)
        hit = np.nonzero(points_collide(self._world, pts))[0]
        if hit.size == 0:  # within the certified tolerance only: treat the segment end as hit
            return float(chain.offsets[k + 1])
        local = np.interp(ts[max(int(hit[0]) - 1, 0)], chain._t, chain._cum[k])
        return float(chain.offsets[k] + local)

    def free_between(self, chain: RouteChain, s_from: float, k_end: int, t_end: float) -> bool:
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
        under the re-plan budget (:attr:`budget`). Returns the result and whether the heading
        had to be dropped (the planner's capabilities exclude a start heading). A non-zero
        curvature a planner that takes headings cannot honour raises :class:`OptionError`."""
        budget = self.budget
        problem = Problem(self._world, position, self.goal, kappa_max=self.kappa_max,
                          start_heading=heading, goal_heading=self.goal_heading,
                          start_curvature=curvature, turn_jerk=self.turn_jerk)
        if not capabilities_of(self.planner).start_heading:  # re-plan without it: a kink
            problem = Problem(self._world, position, self.goal, kappa_max=self.kappa_max,
                              goal_heading=self.goal_heading, turn_jerk=self.turn_jerk)
            return self.planner.solve(problem, budget=budget, rng=rng), True
        return self.planner.solve(problem, budget=budget, rng=rng), False

    def replan(self, chain: RouteChain, s_now: float, speed: float,
               rng: int | np.random.Generator | None = None) -> Replan:
        """Keep ``chain`` up to the first zero-curvature point far enough ahead of ``s_now``
        and plan a new route from there (see the module docstring)."""
        ahead = min(s_now + self.look_ahead(speed), chain.length)
        found = chain.zero_curvature_point(ahead)
        curvature = 0.0
        if found is None or not self.free_between(chain, s_now, found[0], found[1]):
            # no zero-curvature point on the free part: join at the look-ahead point itself,
            # starting the new route on the old one's curve (planners that can: g2-bezier-rrt)
            k, t = chain.locate(ahead)
            if not self.free_between(chain, s_now, k, t):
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
        caps = capabilities_of(self.planner)
        if curvature != 0.0 and caps.start_heading and not caps.start_curvature:
            return Replan(False, chain.segments[:0], s_now, position, heading, None, 0.0,
                          reason=f"no zero-curvature point ahead and "
                                 f"{getattr(self.planner, 'name', 'the planner')} starts "
                                 f"routes with zero curvature; use g2-bezier-rrt")
        t0 = time.perf_counter()
        result, kinked = self.plan_from(position, heading, rng=rng, curvature=curvature)
        latency = (time.perf_counter() - t0) * 1e3
        return Replan(result.success, kept, s_join, position, heading, result, latency,
                      curvature, kinked=kinked, reason="" if result.success else result.message)

    def replan_at_rest(self, chain: RouteChain, s_now: float,
                       rng: int | np.random.Generator | None = None) -> Replan:
        """The aircraft is at rest at ``s_now`` (a multirotor hovering short of a blocked
        route): keep ``chain`` up to there and plan from that point with no start heading,
        since at rest it can turn on the spot to whatever heading the new route leaves along,
        back down the street it came by included. ``heading`` is the one it is at rest with
        (the old route's); the join's heading jump is the turn."""
        k, t = chain.locate(s_now)
        kept, _ = chain.split(k, t)
        position = kept[-1, 3].copy() if kept.shape[0] else chain.point(s_now)
        tan = chain.tangent(k, t)
        heading = math.atan2(float(tan[1]), float(tan[0]))
        problem = Problem(self._world, position, self.goal, kappa_max=self.kappa_max,
                          goal_heading=self.goal_heading, turn_jerk=self.turn_jerk)
        t0 = time.perf_counter()
        result = self.planner.solve(problem, budget=self.budget, rng=rng)
        latency = (time.perf_counter() - t0) * 1e3
        return Replan(result.success, kept, s_now, position, heading, result, latency,
                      reason="" if result.success else result.message, at_rest=True)
