"""``rrt-piecewise-bezier``: each edge of an RRT route replaced by its own random cubic.

The paper's "piecewise optimisation" (its §2.4 and Fig. 6; Table 1, "Piecewise RRT + Bezier"):

1. run ``rrt`` (the same code and random stream: the route is ``rrt``'s for the same seed);
2. for every route edge ``A -> B``: ``P0 = A``, ``P3 = B``, and the inner control points ``P1``,
   ``P2`` drawn uniformly in the bounding box of ``A`` and ``B``; the cubic is accepted when it
   passes the segment check — ``check="sampled"``: the paper's ``N + 1`` samples
   ``t_k = k / N`` in the map and outside every obstacle; ``check="certified"``: the proof over
   the whole segment of :mod:`flypath.checking.certified` — with **no curvature limit**
   (``kappa_max = inf``: the baseline does not constrain curvature; that its curvature spikes
   is the paper's point). A rejected cubic is redrawn, up to ``max_retries`` draws per edge;
   when all fail the edge stays the straight cubic (inner points at 1/3 and 2/3: also a member
   of the family, and exactly free because the RRT checked it), counted in
   ``stats["straight_fallbacks"]``.

There is **no continuity at the joints**: consecutive cubics share their end point only, so
heading and curvature jump there. Measured on medium (50 seeds): 154.4 +- 14.3 m (a cubic is
never shorter than its chord), kappa_max 8.5 1/m on average; with ``check="sampled"`` 8 % of
the routes touch an obstacle between the N = 30 samples, with ``check="certified"`` none.

Defaults: ``samples = 30`` (the paper's ``N``), ``check = "sampled"`` (the paper's),
``max_retries = 100``. Timing: the RRT counts in ``tree_ms``, drawing and checking the cubics
in ``bezier_ms``; ``rejections`` holds the RRT's edge rejections and
``stats["bezier_rejections"]`` those of the cubics. Straight edges cannot honour
``start_heading`` / ``goal_heading`` (OptionError).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from flypath.checking import OK, REASONS, SegmentChecker
from flypath.planners.base import (
    Budget,
    Capabilities,
    PlanResult,
    Problem,
    check_choice,
    check_count,
    check_positive,
    check_probability,
    register_planner,
)
from flypath.planners.rrt import grow_rrt, start_straight, straight_result
from flypath.planners.search import uniform_block
from flypath.planners.trees import StraightTree

__all__ = ["RRTPiecewiseBezierOptions", "RRTPiecewiseBezier"]

_BLOCK = 16  # inner-point draws per block (4 uniforms each)


@dataclass(frozen=True)
class RRTPiecewiseBezierOptions:
    """Options of ``rrt-piecewise-bezier``.

    Attributes
    ----------
    step : float
        ``d_max`` (m) of the RRT stage (20 m).
    goal_bias : float
        Goal-sampling probability of the RRT stage (0, as ``rrt``).
    samples : int
        ``N`` of the sampled check, ``t_k = k/N`` (paper: 30).
    check : {"sampled", "certified"}
        How a cubic is checked (see the module docstring).
    max_retries : int
        Draws of inner control points per edge before keeping the straight cubic (100).
    backend : {"auto", "numba", "numpy"}
        Segment-check implementation.
    """

    step: float = 20.0
    goal_bias: float = 0.0
    samples: int = 30
    check: Literal["sampled", "certified"] = "sampled"
    max_retries: int = 100
    backend: Literal["auto", "numba", "numpy"] = "auto"

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_probability("goal_bias", self.goal_bias)
        check_count("samples", self.samples, 1, limit="samples")
        check_choice("check", self.check, ("sampled", "certified"))
        check_count("max_retries", self.max_retries, 1)
        check_choice("backend", self.backend, ("auto", "numba", "numpy"))


def _capabilities(o: RRTPiecewiseBezierOptions) -> Capabilities:
    return Capabilities(checks="exact" if o.check == "certified" else "sampled",
                        bounds_curvature=False, joints="none")


def _random_cubics(tree: StraightTree, route: list[int], kernel: Any, args: tuple[Any, ...],
                   gen: np.random.Generator, max_retries: int, rejections: dict[str, int]
                   ) -> tuple[np.ndarray, int, int]:
    """Each edge of the route as a random cubic that passes the check (inner control points
    uniform in the edge's bounding box, up to ``max_retries`` draws), else the straight cubic.
    Returns the segments, the edges left straight and the draws made."""
    pts = tree.points(route)
    segments = np.empty((pts.shape[0] - 1, 4, 2))
    fallbacks = draws = 0
    ctrl = np.empty((4, 2))
    for e in range(pts.shape[0] - 1):
        a, b = pts[e], pts[e + 1]
        lo = np.minimum(a, b)
        span = np.maximum(a, b) - lo
        ctrl[0] = a
        ctrl[3] = b
        u = np.empty((0, 4))
        for k in range(max_retries):
            if k % _BLOCK == 0:
                u = gen.random((_BLOCK, 4))
            ctrl[1] = lo + u[k % _BLOCK, :2] * span
            ctrl[2] = lo + u[k % _BLOCK, 2:] * span
            draws += 1
            code = kernel(ctrl, *args)
            if code == OK:
                segments[e] = ctrl
                break
            rejections[REASONS[code]] += 1
        else:
            fallbacks += 1
            segments[e] = tree.segments([route[e], route[e + 1]])[0]
    return segments, fallbacks, draws


@register_planner("rrt-piecewise-bezier", "RRT route, each edge replaced by a random cubic that "
                  "passes the segment check; no continuity at joints", RRTPiecewiseBezierOptions,
                  _capabilities)
class RRTPiecewiseBezier:
    """Piecewise Bézier replacement of an RRT route. See the module docstring."""

    name = "rrt-piecewise-bezier"

    def __init__(self, options: RRTPiecewiseBezierOptions | None = None) -> None:
        self.options = options or RRTPiecewiseBezierOptions()

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        opts = self.options
        kernel, args = SegmentChecker(problem.world, samples=opts.samples, kappa_max=math.inf,
                                      backend=opts.backend, mode=opts.check).kernel()
        search, lines = start_straight(self, problem, budget, rng)
        if search.early is not None:
            return search.early
        tree = grow_rrt(search, lines, float(opts.step),
                        uniform_block(problem, float(opts.goal_bias), 3, search.gen))
        t_bez = time.perf_counter_ns()
        rejected = {"out_of_map": 0, "collision": 0, "curvature": 0}
        stats: dict[str, object] = {"bezier_rejections": rejected}
        segments, message = None, ""
        if search.best is not None:
            route = tree.path(search.best)
            segments, fallbacks, draws = _random_cubics(tree, route, kernel, args, search.gen,
                                                        opts.max_retries, rejected)
            stats = {"rrt_length_m": search.best_length, "straight_fallbacks": fallbacks,
                     "draws": draws, "bezier_rejections": rejected}
            message = (f"route of {len(segments)} random cubics over an RRT route of "
                       f"{search.best_length:.1f} m ({fallbacks} left straight), after "
                       f"{search.clock.iterations} iterations")
        return straight_result(search, tree, segments, message, stats,
                               extra_ns=(0, time.perf_counter_ns() - t_bez))
