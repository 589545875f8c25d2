"""``rrt``: the traditional RRT with straight edges (the paper's "Traditional RRT" row, SPEC §3).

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

import time
from dataclasses import dataclass

import numpy as np

from flypath.planners._rrt_core import (
    check_positive,
    check_probability,
    grow_rrt,
    no_route_message,
    straight_setup,
    uniform_sampler,
)
from flypath.planners.base import (
    Budget,
    PlanResult,
    PlanStatus,
    Problem,
    Timing,
    register_planner,
)

__all__ = ["RRTOptions", "RRT"]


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


@register_planner("rrt", "traditional RRT: straight edges of at most d_max, exact edge checks",
                  RRTOptions)
class RRT:
    """Straight-edge RRT. See the module docstring."""

    name = "rrt"

    def __init__(self, options: RRTOptions | None = None) -> None:
        self.options = options or RRTOptions()

    def solve(
        self,
        problem: Problem,
        *,
        budget: Budget | None = None,
        rng: int | np.random.Generator | np.random.SeedSequence | None = None,
    ) -> PlanResult:
        opts = self.options
        s = straight_setup(self.name, opts, problem, budget, rng)
        if s.early is not None:
            return s.early
        budget, gen, record, lines, t_start = s.budget, s.gen, s.record, s.lines, s.t_start
        run = grow_rrt(problem, budget, gen, lines, step=float(opts.step),
                       sampler=uniform_sampler(problem, float(opts.goal_bias)), t_start=t_start)
        total = (time.perf_counter_ns() - t_start) * 1e-6
        tree = run.tree
        if run.route is None:
            segments = np.zeros((0, 4, 2))
            status = PlanStatus.NO_PATH
            message = no_route_message(budget, run.iterations, run.rejections, tree.alive,
                                       int(run.stats["goal_attempts"]))  # type: ignore[call-overload]
        else:
            segments = tree.segments(run.route)
            status = PlanStatus.SOLVED
            message = (f"route of {len(segments)} segments, {run.length:.1f} m, after "
                       f"{run.iterations} iterations")
        return PlanResult(
            status=status,
            planner=self.name,
            segments=segments,
            timing=Timing(total, run.tree_ns * 1e-6, 0.0),
            iterations=run.iterations,
            tree=tree.to_tree(),
            rejections=run.rejections,
            stats=run.stats,
            options=record,
            message=message,
        )
