r"""``bezier-rrt``: the paper's Algorithm 1, as printed (SPEC §2).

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
import time
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from flypath.checking import OK, REASONS, SegmentChecker
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.planners.base import (
    Budget,
    PlanResult,
    PlanStatus,
    Problem,
    Timing,
    Tree,
    check_choice,
    check_count,
    check_positive,
    check_probability,
    empty_result,
    endpoint_status,
    grow_arrays,
    no_route_message,
    normalize_rng,
    refuse_start_curvature,
    register_planner,
    route_edges,
)

__all__ = ["BezierRRTOptions", "BezierRRT"]

_DRAWS = 9  # uniforms per iteration: x_rand (2), goal bias (1), inner points (4), goal edge (2)
_CHUNK = 2048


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
        check_count("samples", self.samples, 1)
        check_positive("step", self.step, "m")
        check_choice("continuity", self.continuity, ("c1", "c2"))
        check_choice("c2_formula", self.c2_formula, ("corrected", "paper"))
        check_probability("goal_bias", self.goal_bias)
        check_choice("check", self.check, ("sampled", "certified"))
        check_choice("backend", self.backend, ("auto", "numba", "numpy"))


@register_planner(
    "bezier-rrt",
    "the paper's Algorithm 1: RRT with cubic Bezier edges, C1/C2 joints, N-point checks",
    BezierRRTOptions,
)
class BezierRRT:
    """The paper's planner. See the module docstring."""

    name = "bezier-rrt"

    def __init__(self, options: BezierRRTOptions | None = None) -> None:
        self.options = options or BezierRRTOptions()

    def solve(
        self,
        problem: Problem,
        *,
        budget: Budget | None = None,
        rng: int | np.random.Generator | np.random.SeedSequence | None = None,
    ) -> PlanResult:
        opts = self.options
        budget = budget or Budget()
        gen = normalize_rng(rng)
        option_record = asdict(opts)
        world = problem.world
        # set-up that does not depend on the query (precomputed sample bases, compiled kernel)
        # is kept out of the planning time
        refuse_start_curvature(problem, self.name)
        if problem.goal_heading is not None and opts.continuity == "c2":
            raise OptionError("goal_heading", problem.goal_heading,
                              "bezier-rrt with continuity c2 fixes both inner control points of "
                              "the goal edge, so it cannot arrive along a given heading; use "
                              "continuity c1 or g2-bezier-rrt")
        checker = SegmentChecker(world, opts.samples, problem.kappa_max, opts.backend,
                                 mode=opts.check)
        t_start = time.perf_counter_ns()

        bad = endpoint_status(problem)
        if bad is not None:
            return empty_result(self.name, *bad, t_start, option_record)

        kernel, (basis, bounds, rects, circles, geo, gidx, kmax2) = checker.kernel()

        max_iter = budget.max_iter
        deadline = (
            None if budget.time_limit_s is None
            else t_start + int(budget.time_limit_s * 1e9)
        )
        cap = (max_iter + 2) if max_iter is not None else 1024
        xs = np.empty(cap)
        ys = np.empty(cap)
        parents = np.full(cap, -1, dtype=np.int64)
        edges = np.full((cap, 4, 2), np.nan)
        # parent-edge inner points as Python floats, for the continuation rules: (p1x,p1y,p2x,p2y)
        inner: list[tuple[float, float, float, float] | None] = [None]
        sx, sy = float(problem.start[0]), float(problem.start[1])
        gx, gy = float(problem.goal[0]), float(problem.goal[1])
        xs[0], ys[0] = sx, sy
        n = 1

        lox, loy = float(world.lo[0]), float(world.lo[1])
        wx, wy = float(world.hi[0] - world.lo[0]), float(world.hi[1] - world.lo[1])
        step = float(opts.step)
        c2 = opts.continuity == "c2"
        paper_formula = opts.c2_formula == "paper"
        c2k = 5.0 if paper_formula else 4.0
        goal_bias = float(opts.goal_bias)
        heading = problem.start_heading
        hx = math.cos(heading) if heading is not None else 0.0
        hy = math.sin(heading) if heading is not None else 0.0
        goal_heading = problem.goal_heading
        ghx = math.cos(goal_heading) if goal_heading is not None else 0.0
        ghy = math.sin(goal_heading) if goal_heading is not None else 0.0

        rej = {"duplicate": 0, "out_of_map": 0, "collision": 0, "curvature": 0}
        goal_rej = {"out_of_map": 0, "collision": 0, "curvature": 0}
        goal_attempts = 0
        expansions = 0
        tree_ns = 0
        bez_ns = 0
        ctrl = np.empty((4, 2))
        gctrl = np.empty((4, 2))
        best: tuple[float, np.ndarray] | None = None
        draws = np.empty((0, _DRAWS))
        it = 0
        perf = time.perf_counter_ns

        def continuation(
            j: int, x0: float, y0: float, x3: float, y3: float, u0: float, u1: float,
            u2: float, u3: float, out: np.ndarray,
        ) -> None:
            """Control points of the edge from node j (at x0, y0) to (x3, y3), into ``out``."""
            par = inner[j]
            out[0, 0] = x0
            out[0, 1] = y0
            out[3, 0] = x3
            out[3, 1] = y3
            bx0, bx1 = (x0, x3) if x0 <= x3 else (x3, x0)
            by0, by1 = (y0, y3) if y0 <= y3 else (y3, y0)
            if par is None:  # child of the root: free inner points
                if heading is not None:
                    lam = u0 * math.hypot(x3 - x0, y3 - y0)
                    out[1, 0] = x0 + lam * hx
                    out[1, 1] = y0 + lam * hy
                else:
                    out[1, 0] = bx0 + u0 * (bx1 - bx0)
                    out[1, 1] = by0 + u1 * (by1 - by0)
                out[2, 0] = bx0 + u2 * (bx1 - bx0)
                out[2, 1] = by0 + u3 * (by1 - by0)
                return
            p1x, p1y, p2x, p2y = par
            out[1, 0] = 2.0 * x0 - p2x
            out[1, 1] = 2.0 * y0 - p2y
            if c2:
                out[2, 0] = p1x - c2k * p2x + c2k * x0
                out[2, 1] = p1y - c2k * p2y + c2k * y0
            else:
                out[2, 0] = bx0 + u2 * (bx1 - bx0)
                out[2, 1] = by0 + u3 * (by1 - by0)

        status = PlanStatus.NO_PATH
        while True:
            if max_iter is not None and it >= max_iter:
                break
            t0 = perf()
            if deadline is not None and t0 >= deadline:
                break
            row = it % _CHUNK
            if row == 0:
                draws = gen.random((_CHUNK, _DRAWS))
            u = draws[row]
            it += 1
            if goal_bias > 0.0 and u[2] < goal_bias:
                rx, ry = gx, gy
            else:
                rx = lox + u[0] * wx
                ry = loy + u[1] * wy
            dx = xs[:n] - rx
            dy = ys[:n] - ry
            d2 = dx * dx + dy * dy
            j = int(d2.argmin())
            dmin2 = float(d2[j])
            if dmin2 == 0.0:
                rej["duplicate"] += 1
                tree_ns += perf() - t0
                continue
            x0 = float(xs[j])
            y0 = float(ys[j])
            dist = math.sqrt(dmin2)
            if dist > step:
                f = step / dist
                nx = x0 + (rx - x0) * f
                ny = y0 + (ry - y0) * f
            else:
                nx, ny = rx, ry
            t1 = perf()
            continuation(j, x0, y0, nx, ny, float(u[3]), float(u[4]), float(u[5]), float(u[6]),
                         ctrl)
            code = kernel(ctrl, basis, bounds, rects, circles, geo, gidx, kmax2)
            t2 = perf()
            tree_ns += t1 - t0
            bez_ns += t2 - t1
            if code != OK:
                rej[REASONS[code]] += 1
                continue
            # accept x_new
            if n >= xs.shape[0]:
                xs, ys, parents, edges = grow_arrays(xs, ys, parents, edges)
            xs[n] = nx
            ys[n] = ny
            parents[n] = j
            edges[n] = ctrl
            inner.append((float(ctrl[1, 0]), float(ctrl[1, 1]), float(ctrl[2, 0]),
                          float(ctrl[2, 1])))
            new = n
            n += 1
            expansions += 1
            t3 = perf()
            tree_ns += t3 - t2
            # goal connection (Alg. 1 lines 12-17)
            gd = math.hypot(gx - nx, gy - ny)
            if gd >= step:
                continue
            goal_attempts += 1
            if gd == 0.0:
                reached = new
            else:
                continuation(new, nx, ny, gx, gy, float(u[7]), float(u[8]), float(u[7]),
                             float(u[8]), gctrl)
                if goal_heading is not None:  # c1: arrive along the goal heading
                    lam = float(u[8]) * gd
                    gctrl[2, 0] = gx - lam * ghx
                    gctrl[2, 1] = gy - lam * ghy
                gcode = kernel(gctrl, basis, bounds, rects, circles, geo, gidx, kmax2)
                if gcode != OK:
                    goal_rej[REASONS[gcode]] += 1
                    bez_ns += perf() - t3
                    continue
                if n >= xs.shape[0]:
                    xs, ys, parents, edges = grow_arrays(xs, ys, parents, edges)
                xs[n] = gx
                ys[n] = gy
                parents[n] = new
                edges[n] = gctrl
                inner.append((float(gctrl[1, 0]), float(gctrl[1, 1]), float(gctrl[2, 0]),
                              float(gctrl[2, 1])))
                reached = n
                n += 1
            bez_ns += perf() - t3
            route = route_edges(parents, edges, reached)
            length = float(bezier.arc_length(route).sum())
            if best is None or length < best[0]:
                best = (length, route)
            status = PlanStatus.SOLVED
            if budget.stop_at_first:
                break

        total = (perf() - t_start) * 1e-6
        tree = Tree(np.column_stack([xs[:n], ys[:n]]), parents[:n].copy(), edges[:n].copy())
        stats = {
            "goal_attempts": goal_attempts,
            "goal_rejections": goal_rej,
            "expansions": expansions,
            "goal_connections": n - 1 - expansions,
        }
        if best is None:
            message = no_route_message(budget, it, rej, n, goal_attempts)
            segments = np.zeros((0, 4, 2))
        else:
            message = f"route of {len(best[1])} segments, {best[0]:.1f} m, after {it} iterations"
            segments = best[1]
        return PlanResult(
            status=status,
            planner=self.name,
            segments=segments,
            timing=Timing(total, tree_ns * 1e-6, bez_ns * 1e-6),
            iterations=it,
            tree=tree,
            rejections=rej,
            stats=stats,
            options=option_record,
            message=message,
        )
