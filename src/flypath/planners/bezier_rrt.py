r"""``bezier-rrt``: the paper's Algorithm 1, as printed.

A tree rooted at the start whose every edge is a cubic Bézier segment ``P0..P3`` from parent to
child. One iteration:

1. sample :math:`x_{rand}` uniformly in the map (or the goal, with probability ``goal_bias``);
   skip it if it is already a tree node (Alg. 1 line 4);
2. :math:`x_{near}` = nearest node, :math:`x_{new}` = the point at most ``step`` (:math:`d_{max}`)
   from it towards :math:`x_{rand}`;
3. build the edge: ``Q0 = P3`` of the parent edge, and

   * ``continuity="c2"``: ``Q1 = 2 P3 - P2`` (C1) and ``Q2 = P1 - 4 P2 + 4 P3`` (C2; the paper
     prints ``P1 - 5 P2 + 5 P3``, selectable with ``c2_formula="paper"``), so the only free
     point is ``Q3 = x_new``;
   * ``continuity="c1"``: ``Q1`` as above, ``Q2`` uniform in the bounding box of ``Q0, Q3``;
   * children of the root have no parent edge: ``Q1, Q2`` uniform in the bounding box of
     ``P0, P3`` (the paper's §3.2); with ``start_heading``, ``Q1 = P0 + u |P3 - P0| h``;
4. accept it only if its ``N + 1`` samples ``t_k = k/N`` are in the map, outside every obstacle
   and have :math:`\kappa(t_k) \le \kappa_{max}` (:class:`flypath.checking.SegmentChecker`);
5. if :math:`|x_{new} - goal| < d_{max}`, build the edge ``x_new -> goal`` by the same rule; if it
   passes the same check the goal joins the tree and the route is read back to the root.

Why the printed method fails (measured, see ``docs/results/bezier-rrt.md``): with C2 both inner
control points of a child are fixed by its parent, and the map ``(P1, P2, P3) -> (Q1, Q2, Q3)``
is a linear recurrence whose inner-point offsets grow by ``2 + sqrt(3)`` per generation (4.8
with the printed formula). Curves overshoot the map or exceed the curvature limit after two or
three generations, and the tree freezes. The C1 variant keeps one free point and does find routes,
but its ``N = 30`` samples miss corner cuts and curvature spikes between samples.

Randomness: one ``numpy.random.Generator``; a fixed block of uniforms is drawn per iteration
whichever branch runs, so the same seed gives the same tree and route.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from flypath.checking import OK, REASONS, SegmentChecker
from flypath.geometry import bezier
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
from flypath.planners.search import start_search, uniform_block
from flypath.planners.trees import CurveTree, steer

__all__ = ["BezierRRTOptions", "BezierRRT"]

_DRAWS = 9  # uniforms per iteration: x_rand (2), goal bias (1), inner points (4), goal edge (2)
Follow = tuple[float, float, float | None, float | None]
"""What a node's children inherit from its edge: ``Q1`` (C1) and, with C2, ``Q2``."""


@dataclass(frozen=True)
class BezierRRTOptions:
    """Options of ``bezier-rrt``; defaults are the paper's.

    Attributes
    ----------
    samples : int
        ``N``: sample points per segment are ``t_k = k/N``, ``k = 0..N`` (paper: 30).
    step : float
        ``d_max`` (m): the largest distance from ``x_near`` to ``x_new`` (paper: 20 m).
    continuity : {"c2", "c1"}
        ``c2``: both inner control points follow from the parent edge (the paper);
        ``c1``: only ``Q1`` does, ``Q2`` is drawn at random.
    c2_formula : {"corrected", "paper"}
        ``corrected``: ``Q2 = P1 - 4P2 + 4P3`` (true C2); ``paper``: the printed
        ``P1 - 5P2 + 5P3``.
    goal_bias : float
        Probability of sampling the goal instead of a uniform point (paper: 0).
    check : {"sampled", "certified"}
        ``sampled``: the paper's test at the N + 1 points; ``certified``: a proof over the
        whole segment (:mod:`flypath.checking.certified`), for comparison.
    backend : {"auto", "numba", "numpy"}
        Segment-check implementation (same answers; numba is faster).
    """

    samples: int = 30
    step: float = 20.0
    continuity: Literal["c2", "c1"] = "c2"
    c2_formula: Literal["corrected", "paper"] = "corrected"
    goal_bias: float = 0.0
    check: Literal["sampled", "certified"] = "sampled"
    backend: Literal["auto", "numba", "numpy"] = "auto"

    def __post_init__(self) -> None:
        check_count("samples", self.samples, 1, limit="samples")
        check_positive("step", self.step, "m")
        check_choice("continuity", self.continuity, ("c1", "c2"))
        check_choice("c2_formula", self.c2_formula, ("corrected", "paper"))
        check_probability("goal_bias", self.goal_bias)
        check_choice("check", self.check, ("sampled", "certified"))
        check_choice("backend", self.backend, ("auto", "numba", "numpy"))


def _capabilities(o: BezierRRTOptions) -> Capabilities:
    # C2 fixes both inner points of the goal edge: no goal heading then
    return Capabilities(start_heading=True, goal_heading=o.continuity == "c1",
                        checks="exact" if o.check == "certified" else "sampled", joints="c1")


def _unit(angle: float | None) -> tuple[float, float] | None:
    return None if angle is None else (math.cos(angle), math.sin(angle))


def _follow(seg: np.ndarray, c2_formula: str | None) -> Follow:
    """The inner control points the children of the node at ``seg``'s end inherit (the
    continuation rules of :mod:`flypath.geometry.bezier`); ``c2_formula`` ``None``: C1 only."""
    q1 = bezier.c1_continuation(seg)
    if c2_formula is None:
        return float(q1[0]), float(q1[1]), None, None
    q2 = bezier.c2_continuation(seg, c2_formula)  # type: ignore[arg-type]
    return float(q1[0]), float(q1[1]), float(q2[0]), float(q2[1])


def _edge(out: np.ndarray, follow: Follow | None, x0: float, y0: float, x3: float, y3: float,
          u: tuple[float, float, float, float], heading: tuple[float, float] | None) -> None:
    """Control points of the edge from a node at ``(x0, y0)`` to ``(x3, y3)``, into ``out``:
    ``Q1`` (and ``Q2`` with C2) from the parent edge (``follow``); the free ones uniform in the
    bounding box of ``P0, P3`` (``u``); at the root (``follow`` None) ``Q1`` along the start
    ``heading`` at ``u[0] |P3 - P0|``, or uniform in the box like ``Q2``."""
    out[0, 0], out[0, 1], out[3, 0], out[3, 1] = x0, y0, x3, y3
    bx0, bx1 = (x0, x3) if x0 <= x3 else (x3, x0)
    by0, by1 = (y0, y3) if y0 <= y3 else (y3, y0)
    if follow is None:
        if heading is not None:
            lam = u[0] * math.hypot(x3 - x0, y3 - y0)
            out[1, 0] = x0 + lam * heading[0]
            out[1, 1] = y0 + lam * heading[1]
        else:
            out[1, 0] = bx0 + u[0] * (bx1 - bx0)
            out[1, 1] = by0 + u[1] * (by1 - by0)
        q2x = q2y = None
    else:
        out[1, 0], out[1, 1], q2x, q2y = follow
    if q2x is None:
        out[2, 0] = bx0 + u[2] * (bx1 - bx0)
        out[2, 1] = by0 + u[3] * (by1 - by0)
    else:
        out[2, 0], out[2, 1] = q2x, q2y


@register_planner(
    "bezier-rrt",
    "the paper's Algorithm 1: RRT with cubic Bezier edges, C1/C2 joints, N-point checks",
    BezierRRTOptions, _capabilities,
)
class BezierRRT:
    """The paper's planner. See the module docstring."""

    name = "bezier-rrt"

    def __init__(self, options: BezierRRTOptions | None = None) -> None:
        self.options = options or BezierRRTOptions()

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        opts = self.options
        check, args = SegmentChecker(problem.world, opts.samples, problem.kappa_max,
                                     opts.backend, mode=opts.check).kernel()
        search = start_search(self, problem, budget, rng, reasons={
            "goal_heading": "continuity c2 fixes both inner points of the goal edge; c1 can"})
        if search.early is not None:
            return search.early
        tree = CurveTree(problem.start, search.capacity)
        follow: list[Follow | None] = [None]
        c2 = opts.c2_formula if opts.continuity == "c2" else None
        heading, arrive = _unit(problem.start_heading), _unit(problem.goal_heading)
        gx, gy, step = float(problem.goal[0]), float(problem.goal[1]), float(opts.step)
        ctrl = np.empty((4, 2))

        def propose(u):  # type: ignore[no-untyped-def]  # x_near, x_new (Alg. 1 lines 3-6)
            j, d2 = tree.nearest(u[0], u[1])
            if d2 == 0.0:
                return search.reject("duplicate")
            x0, y0 = float(tree.xs[j]), float(tree.ys[j])
            return (j, x0, y0, *steer(x0, y0, u[0], u[1], math.sqrt(d2), step))

        def build(c, u):  # type: ignore[no-untyped-def]  # the edge, its N + 1 samples checked
            _edge(ctrl, follow[c[0]], c[1], c[2], c[3], c[4], u[3:7], heading)
            code = check(ctrl, *args)
            return ctrl if code == OK else search.reject(REASONS[code])

        def add(j, seg):  # type: ignore[no-untyped-def]
            follow.append(_follow(seg, c2))
            return tree.add(j, seg)

        def connect(new, u):  # type: ignore[no-untyped-def]  # Alg. 1 lines 12-17
            nx, ny = float(tree.xs[new]), float(tree.ys[new])
            gd = math.hypot(gx - nx, gy - ny)
            if gd >= step:
                return False
            search.goal_attempts += 1
            if gd > 0.0:
                _edge(ctrl, follow[new], nx, ny, gx, gy, (u[7], u[8], u[7], u[8]), heading)
                if arrive is not None:  # c1: arrive along the goal heading
                    ctrl[2] = (gx - u[8] * gd * arrive[0], gy - u[8] * gd * arrive[1])
                code = check(ctrl, *args)
                if code != OK:
                    search.goal_rejections[REASONS[code]] += 1
                    return False
                new = add(new, ctrl)
            search.offer(tree.route_length(new), new)
            return True

        search.grow(uniform_block(problem, opts.goal_bias, _DRAWS, search.gen), propose, build,
                    lambda c, seg: add(c[0], seg), connect)
        stats = search.stats(goal_connections=tree.n - 1 - search.expansions)
        if search.best is None:
            return search.result(None, tree=tree.to_tree(), nodes=tree.n, stats=stats)
        route = tree.route(search.best)
        return search.result(route, tree=tree.to_tree(), nodes=tree.n, stats=stats,
                             message=f"route of {len(route)} segments, {search.best_length:.1f} "
                                     f"m, after {search.clock.iterations} iterations")
