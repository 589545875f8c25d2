"""``rrt``: the traditional RRT with straight edges (the paper's "Traditional RRT" row).

Per iteration: sample ``x_rand`` uniformly in the map (the goal itself with probability
``goal_bias``); skip it if it is already a node; ``x_new`` is at most ``step`` (``d_max``) from
the nearest node towards it; the straight edge is accepted when it stays in the map and touches
no obstacle, tested **exactly** (:mod:`flypath.checking.lines`, boundary contact collides), not
at samples. When ``|x_new - goal| < step`` and the straight edge ``x_new -> goal`` is free, the
goal joins the tree and the route is read back to the root.

Defaults: ``step = 20 m`` (the paper's ``d_max``) and ``goal_bias = 0`` — the paper's
Algorithm 1 samples uniformly and connects to the goal only from within ``d_max``, and so does
the traditional RRT it is compared with. Measured on medium (300 seeds): ``goal_bias = 0``
gives 153.1 +- 21.1 m after a median of 70 iterations (0.5 ms); ``0.05`` (a common choice)
151.4 +- 19.6 m after 62 — about the same. The paper's row: 155.0 +- 22.1 m.

The route is written as straight cubics (inner control points at 1/3 and 2/3). ``Budget``:
``stop_at_first`` returns the first route; otherwise the search runs to the end of the budget
and the shortest route found is returned. A straight-edge planner cannot honour
``start_heading`` or ``goal_heading``: :class:`~flypath.errors.OptionError` is raised when one
is given. All time is tree time (``bezier_ms = 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flypath.checking import OK, REASONS
from flypath.checking.lines import LineChecker
from flypath.planners.base import (
    Budget,
    Capabilities,
    PlanResult,
    Problem,
    check_positive,
    check_probability,
    register_planner,
)
from flypath.planners.search import Draw, Search, start_search, uniform_block
from flypath.planners.trees import StraightTree, steer

__all__ = ["RRTOptions", "RRT", "STRAIGHT", "grow_rrt", "start_straight", "straight_result"]

STRAIGHT = Capabilities(checks="exact", joints="none")
"""What the straight-edge planners promise: exact edge checks, corners at the joints, no
prescribed heading."""


@dataclass(frozen=True)
class RRTOptions:
    """Options of ``rrt``.

    Attributes
    ----------
    step : float
        ``d_max`` (m): the longest edge (paper: 20 m).
    goal_bias : float
        Probability of sampling the goal instead of a uniform point (default 0, as the paper).
    """

    step: float = 20.0
    goal_bias: float = 0.0

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_probability("goal_bias", self.goal_bias)


def start_straight(planner: Any, problem: Problem, budget: Budget | None,
                   rng: int | np.random.Generator | np.random.SeedSequence | None
                   ) -> tuple[Search, LineChecker]:
    """:func:`~flypath.planners.search.start_search` for a straight-edge planner (its line
    checker loaded before the clock starts; all time is tree time)."""
    lines = LineChecker(problem.world)
    search = start_search(planner, problem, budget, rng,
                          rejections=("duplicate", "out_of_map", "collision"),
                          goal_rejections=("out_of_map", "collision"), curves=False,
                          reasons={"start_heading": "its edges are straight lines",
                                   "goal_heading": "its edges are straight lines"})
    return search, lines


def grow_rrt(search: Search, lines: LineChecker, step: float, draw: Draw) -> StraightTree:
    """RRT with straight edges and exact edge checks (Lavalle 1998), used by ``rrt``,
    ``theta-rrt``, ``rrt-global-bezier`` and ``rrt-piecewise-bezier``.

    Per iteration: ``x_rand`` (the row's first two numbers, from ``draw``); skip it if it is
    already a node; nearest node ``x_near``; ``x_new`` = :func:`steer` by ``step``; accept the
    edge if it stays in the map and touches no obstacle; if ``|x_new - goal| < step`` and that
    straight edge is free too, the goal joins the tree. The shortest route found is
    ``search.best`` (its goal node); with ``stop_at_first`` the search ends at the first.
    """
    gx, gy = float(search.problem.goal[0]), float(search.problem.goal[1])
    tree = StraightTree(float(search.problem.start[0]), float(search.problem.start[1]),
                        capacity=search.capacity)
    code_fn, args = lines.kernel()

    def propose(u):  # type: ignore[no-untyped-def]
        d2 = tree.dist2(u[0], u[1])
        j = int(d2.argmin())
        dmin2 = float(d2[j])
        if dmin2 == 0.0:
            return search.reject("duplicate")
        x0, y0 = float(tree.xs[j]), float(tree.ys[j])
        return (j, x0, y0, *steer(x0, y0, u[0], u[1], math.sqrt(dmin2), step))

    def build(c, u):  # type: ignore[no-untyped-def]
        code = code_fn(c[1], c[2], c[3], c[4], *args)
        return True if code == OK else search.reject(REASONS[code])

    def connect(new, u):  # type: ignore[no-untyped-def]
        nx, ny = float(tree.xs[new]), float(tree.ys[new])
        gd = math.hypot(gx - nx, gy - ny)
        if gd >= step:
            return False
        search.goal_attempts += 1
        if gd > 0.0:
            gcode = code_fn(nx, ny, gx, gy, *args)
            if gcode != OK:
                search.goal_rejections[REASONS[gcode]] += 1
                return False
            new = tree.add(gx, gy, new, gd)
        search.offer(float(tree.cost[new]), new)
        return True

    search.grow(draw, propose, build,
                lambda c, _: tree.add(c[3], c[4], c[0], math.hypot(c[3] - c[1], c[4] - c[2])),
                connect)
    return tree


def straight_result(search: Search, tree: StraightTree, segments: np.ndarray | None = None,
                    message: str = "", stats: dict[str, object] | None = None,
                    extra_ns: tuple[int, int] = (0, 0)) -> PlanResult:
    """The result of a straight-edge planner: ``segments`` (default: the best route's straight
    edges) or no route; the tree; the standard counts plus ``stats``; ``extra_ns`` as in
    :meth:`~flypath.planners.search.Search.result`."""
    if segments is None and search.best is not None:
        segments = tree.segments(tree.path(search.best))
        message = message or (f"route of {len(segments)} segments, {search.best_length:.1f} "
                              f"m, after {search.clock.iterations} iterations")
    counts = search.stats(goal_connections=tree.alive - 1 - search.expansions, **(stats or {}))
    return search.result(segments, tree=tree.to_tree(), nodes=tree.alive, message=message,
                         stats=counts, extra_ns=extra_ns)


@register_planner("rrt", "traditional RRT: straight edges of at most d_max, exact edge checks",
                  RRTOptions, STRAIGHT)
class RRT:
    """Straight-edge RRT. See the module docstring."""

    name = "rrt"

    def __init__(self, options: RRTOptions | None = None) -> None:
        self.options = options or RRTOptions()

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        opts = self.options
        search, lines = start_straight(self, problem, budget, rng)
        if search.early is not None:
            return search.early
        draw = uniform_block(problem, float(opts.goal_bias), 3, search.gen)
        return straight_result(search, grow_rrt(search, lines, float(opts.step), draw))
