r"""``rrt-global-bezier``: an RRT route smoothed by ONE Bézier curve over the whole route.

The paper's "global optimisation" (its §2.4 and Fig. 5; Table 1, "Global RRT + Bezier"):

1. run ``rrt`` (the same code, :func:`flypath.planners._rrt_core.grow_rrt`, same options and
   the same random stream, so its tree and route are those of ``rrt`` with the same seed);
2. take the route's ``n + 1`` waypoints ``W_0 = start, ..., W_n = goal`` as the control points
   of one Bézier curve of degree ``n``,

   .. math::  B(t) = \sum_{i=0}^{n} \binom{n}{i} t^i (1-t)^{n-i} W_i,

   evaluated by de Casteljau's algorithm (repeated convex combinations: stable for any degree),
   its derivative as the degree ``n - 1`` curve of the ``n (W_{i+1} - W_i)``;
3. write it as a chain of cubics (the path format) by **cubic Hermite interpolation** on ``K`` equal
   parameter pieces ``[t_k, t_{k+1}]``, ``h = 1/K``:
   ``P0 = B(t_k)``, ``P1 = B(t_k) + h B'(t_k) / 3``, ``P2 = B(t_{k+1}) - h B'(t_{k+1}) / 3``,
   ``P3 = B(t_{k+1})``. The chain is C1 at its joints (parametric, as the curve) and meets the
   curve at every joint.

**Approximation error.** Per coordinate the Hermite error on a piece is at most
:math:`h^4 \max|B^{(4)}| / 384`; the fourth derivative of a degree-``n`` Bézier curve has the
control points :math:`n(n-1)(n-2)(n-3)\,\Delta^4 W_i`, so by the convex-hull property

.. math::  \max_t |B(t) - H(t)| \le \frac{h^4}{384}\, n(n-1)(n-2)(n-3)
           \sqrt{\max_i |\Delta^4 x_i|^2 + \max_i |\Delta^4 y_i|^2},

(0 for ``n <= 3``, where the conversion is exact up to rounding). ``K`` starts at
``pieces_per_span * n`` and is raised until this bound is at most ``tolerance``; the bound is
reported in ``stats["error_bound_m"]``. Measured on medium (50 seeds, default options, degree
7..11, 8 pieces per span): the bound is at most 3.5e-5 m and the true error (dense comparison at
20 001 parameters) at most 2.7e-5 m, the bound within 5 % of it in the worst case: far below the
1 mm default tolerance, which therefore never adds pieces there.

The curve lies in the convex hull of the waypoints, hence inside the (convex) map, but it cuts
corners: **it is not re-checked against the obstacles** — that it can hit them is the point of
this baseline (the paper reports 18 % collisions). The curvature is not constrained either.
Measured on medium (50 seeds, default options): 84 % of the curves hit an obstacle on exact
geometry; length 123.7 +- 6.0 m against 151.5 +- 14.0 m for the RRT routes they smooth. A
single curve of degree 7..11 is pulled far inside its control polygon, much more than the
paper's 147.5 m suggests its smoothing was.

Timing: the RRT counts in ``tree_ms``; the curve and its conversion in ``bezier_ms``.
Straight edges cannot honour ``start_heading`` / ``goal_heading`` (OptionError).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.planners.base import (
    Budget,
    Capabilities,
    PlanResult,
    Problem,
    check_count,
    check_positive,
    check_probability,
    register_planner,
)
from flypath.planners.rrt import grow_rrt, start_straight, straight_result
from flypath.planners.search import uniform_block

__all__ = [
    "RRTGlobalBezierOptions",
    "RRTGlobalBezier",
    "decasteljau",
    "bezier_n_derivative",
    "hermite_cubics",
    "hermite_error_bound",
]

FloatArray = NDArray[np.float64]


def decasteljau(ctrl: ArrayLike, t: ArrayLike) -> FloatArray:
    """Points ``(k, 2)`` of the Bézier curve with control points ``ctrl`` ``(n + 1, 2)`` (any
    degree ``n >= 0``) at ``t`` ``(k,)``, by de Casteljau's algorithm (``O(n^2 k)``)."""
    p = np.asarray(ctrl, dtype=float)
    tt = np.atleast_1d(np.asarray(t, dtype=float))[:, None, None]
    b = np.broadcast_to(p, (tt.shape[0], *p.shape)).copy()
    for r in range(p.shape[0] - 1, 0, -1):
        b = b[:, :r] + tt * (b[:, 1 : r + 1] - b[:, :r])
    return b[:, 0]


def bezier_n_derivative(ctrl: ArrayLike, t: ArrayLike) -> FloatArray:
    """``B'(t)`` ``(k, 2)``: the degree ``n - 1`` curve of the control points
    ``n (W_{i+1} - W_i)``; zero for a single point."""
    p = np.asarray(ctrl, dtype=float)
    n = p.shape[0] - 1
    if n == 0:
        return np.zeros((np.atleast_1d(t).shape[0], 2))
    return decasteljau(n * np.diff(p, axis=0), t)


def hermite_error_bound(ctrl: ArrayLike, pieces: int) -> float:
    """Bound (m) on ``max_t |B(t) - H(t)|`` for the cubic Hermite chain on ``pieces`` equal
    parameter pieces (module docstring); 0 for degree <= 3."""
    p = np.asarray(ctrl, dtype=float)
    n = p.shape[0] - 1
    if n <= 3:
        return 0.0
    d4 = np.diff(p, n=4, axis=0)
    m4 = n * (n - 1) * (n - 2) * (n - 3) * math.hypot(*np.abs(d4).max(axis=0))
    return float(m4 / (384.0 * pieces**4))


def hermite_cubics(ctrl: ArrayLike, pieces: int) -> FloatArray:
    """The degree-``n`` curve as ``pieces`` cubic Hermite segments ``(pieces, 4, 2)``."""
    p = np.asarray(ctrl, dtype=float)
    t = np.linspace(0.0, 1.0, pieces + 1)
    pts = decasteljau(p, t)
    pts[0], pts[-1] = p[0], p[-1]  # exact end points
    vel = bezier_n_derivative(p, t) * (1.0 / pieces / 3.0)
    out = np.empty((pieces, 4, 2))
    out[:, 0] = pts[:-1]
    out[:, 1] = pts[:-1] + vel[:-1]
    out[:, 2] = pts[1:] - vel[1:]
    out[:, 3] = pts[1:]
    return out


@dataclass(frozen=True)
class RRTGlobalBezierOptions:
    """Options of ``rrt-global-bezier``.

    Attributes
    ----------
    step : float
        ``d_max`` (m) of the RRT stage (20 m).
    goal_bias : float
        Goal-sampling probability of the RRT stage (0, as ``rrt``).
    pieces_per_span : int
        Cubic pieces per route edge at least (8).
    tolerance : float
        Largest allowed bound (m) on the cubic approximation error (1e-3 m); more pieces are
        used when needed.
    """

    step: float = 20.0
    goal_bias: float = 0.0
    pieces_per_span: int = 8
    tolerance: float = 1e-3

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_probability("goal_bias", self.goal_bias)
        check_count("pieces_per_span", self.pieces_per_span, 1)
        check_positive("tolerance", self.tolerance, "m")


@register_planner("rrt-global-bezier", "RRT route smoothed by one Bezier curve whose control "
                  "points are the waypoints (not re-checked: may collide)",
                  RRTGlobalBezierOptions, Capabilities(checks="none", bounds_curvature=False,
                                                       joints="c1"))
class RRTGlobalBezier:
    """Global Bézier smoothing of an RRT route. See the module docstring."""

    name = "rrt-global-bezier"

    def __init__(self, options: RRTGlobalBezierOptions | None = None) -> None:
        self.options = options or RRTGlobalBezierOptions()

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        opts = self.options
        search, lines = start_straight(self, problem, budget, rng)
        if search.early is not None:
            return search.early
        tree = grow_rrt(search, lines, float(opts.step),
                        uniform_block(problem, float(opts.goal_bias), 3, search.gen))
        t_bez = time.perf_counter_ns()
        if search.best is None:
            return straight_result(search, tree, extra_ns=(0, time.perf_counter_ns() - t_bez))
        waypoints = tree.points(tree.path(search.best))
        spans = waypoints.shape[0] - 1
        pieces = opts.pieces_per_span * spans
        bound = hermite_error_bound(waypoints, pieces)
        while bound > opts.tolerance:
            pieces *= 2
            bound = hermite_error_bound(waypoints, pieces)
        segments = hermite_cubics(waypoints, pieces)
        message = (f"degree-{spans} Bezier over an RRT route of {search.best_length:.1f} m, as "
                   f"{pieces} cubics (error <= {bound:.1e} m), not re-checked, after "
                   f"{search.clock.iterations} iterations")
        stats = {"degree": spans, "pieces": pieces, "error_bound_m": bound,
                 "rrt_length_m": search.best_length, "waypoints": waypoints.tolist()}
        return straight_result(search, tree, segments, message, stats,
                               extra_ns=(0, time.perf_counter_ns() - t_bez))
