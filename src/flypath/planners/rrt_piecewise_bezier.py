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
from typing import Literal

import numpy as np

from flypath.checking import OK, REASONS, SegmentChecker
from flypath.errors import OptionError
from flypath.planners._rrt_core import (
    check_count,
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
        check_count("samples", self.samples, 1)
        if self.check not in ("sampled", "certified"):
            raise OptionError("check", self.check, "must be 'sampled' or 'certified'")
        check_count("max_retries", self.max_retries, 1)
        if self.backend not in ("auto", "numba", "numpy"):
            raise OptionError("backend", self.backend, "must be 'auto', 'numba' or 'numpy'")


@register_planner("rrt-piecewise-bezier", "RRT route, each edge replaced by a random cubic that "
                  "passes the segment check; no continuity at joints", RRTPiecewiseBezierOptions)
class RRTPiecewiseBezier:
    """Piecewise Bézier replacement of an RRT route. See the module docstring."""

    name = "rrt-piecewise-bezier"

    def __init__(self, options: RRTPiecewiseBezierOptions | None = None) -> None:
        self.options = options or RRTPiecewiseBezierOptions()

    def solve(
        self,
        problem: Problem,
        *,
        budget: Budget | None = None,
        rng: int | np.random.Generator | np.random.SeedSequence | None = None,
    ) -> PlanResult:
        opts = self.options
        checker = SegmentChecker(problem.world, samples=opts.samples, kappa_max=math.inf,
                                 backend=opts.backend, mode=opts.check)
        kernel, args = checker.kernel()  # loaded before the clock starts
        s = straight_setup(self.name, opts, problem, budget, rng)
        if s.early is not None:
            return s.early
        budget, gen, record, lines, t_start = s.budget, s.gen, s.record, s.lines, s.t_start
        run = grow_rrt(problem, budget, gen, lines, step=float(opts.step),
                       sampler=uniform_sampler(problem, float(opts.goal_bias)), t_start=t_start)
        tree = run.tree
        stats = dict(run.stats)
        t_bez = time.perf_counter_ns()
        bez_rej = {"out_of_map": 0, "collision": 0, "curvature": 0}
        if run.route is None:
            segments = np.zeros((0, 4, 2))
            status = PlanStatus.NO_PATH
            message = no_route_message(budget, run.iterations, run.rejections, tree.alive,
                                       int(run.stats["goal_attempts"]))  # type: ignore[call-overload]
        else:
            pts = tree.points(run.route)
            segments = np.empty((pts.shape[0] - 1, 4, 2))
            fallbacks = 0
            draws = 0
            ctrl = np.empty((4, 2))
            for e in range(pts.shape[0] - 1):
                a, b = pts[e], pts[e + 1]
                lo = np.minimum(a, b)
                span = np.maximum(a, b) - lo
                ctrl[0] = a
                ctrl[3] = b
                accepted = False
                u = np.empty((0, 4))
                for k in range(opts.max_retries):
                    if k % _BLOCK == 0:
                        u = gen.random((_BLOCK, 4))
                    ctrl[1] = lo + u[k % _BLOCK, :2] * span
                    ctrl[2] = lo + u[k % _BLOCK, 2:] * span
                    draws += 1
                    code = kernel(ctrl, *args)
                    if code == OK:
                        accepted = True
                        break
                    bez_rej[REASONS[code]] += 1
                if accepted:
                    segments[e] = ctrl
                else:
                    fallbacks += 1
                    segments[e] = tree.segments([run.route[e], run.route[e + 1]])[0]
            status = PlanStatus.SOLVED
            stats.update(rrt_length_m=run.length, straight_fallbacks=fallbacks, draws=draws)
            message = (f"route of {len(segments)} random cubics over an RRT route of "
                       f"{run.length:.1f} m ({fallbacks} left straight), after "
                       f"{run.iterations} iterations")
        stats["bezier_rejections"] = bez_rej
        t_end = time.perf_counter_ns()
        return PlanResult(
            status=status,
            planner=self.name,
            segments=segments,
            timing=Timing((t_end - t_start) * 1e-6, run.tree_ns * 1e-6, (t_end - t_bez) * 1e-6),
            iterations=run.iterations,
            tree=tree.to_tree(),
            rejections=run.rejections,
            stats=stats,
            options=record,
            message=message,
        )
