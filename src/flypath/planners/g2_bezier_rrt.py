r"""``g2-bezier-rrt``: the paper's idea made to work — a Bézier RRT with curvature-continuous
joints and certified checks.

Why the paper's tree stalls
    Its C2 rule fixes *both* inner control points of a child from its parent; the control legs
    then follow a linear recurrence with spectral radius ``2 + sqrt(3)`` and blow up within
    three generations (``docs/bezier-rrt.md``). G2 continuity (position, heading, curvature) is
    what flight needs, and it leaves the tangent lengths free.

Design
    *Nodes carry a state* ``(position, heading)`` *and zero curvature.* An edge from a node at
    ``P0`` with heading ``u`` to a new point ``P3`` is the single cubic ``(P0, V, V, P3)`` with
    ``V = P0 + alpha u`` (``alpha`` drawn in ``[alpha_min, alpha_max]`` times the chord): it
    leaves along ``u``, arrives along ``P3 - V`` (the child's heading), and has zero curvature at
    both ends because its inner control points coincide. So every joint in the tree is G2
    *exactly* (the curvature is 0 on both sides, the heading is shared): no recurrence, no
    growth, one free scalar per edge and the end point. The root has no heading unless the
    problem gives ``start_heading``; its children are straight. The goal is connected by the same
    construction (with ``goal_heading``, ``V`` is where the node's heading ray meets the goal's
    arrival ray). Every candidate edge passes the **certified** check (``check="certified"``, the
    default): no point of it touches an obstacle or leaves the map, and its curvature is
    ``<= kappa_max`` everywhere (:mod:`flypath.checking.certified`). ``check="sampled"`` uses the
    paper's N-point test instead, for comparison.

    *Shortcutting* (``shortcut=True``, default). The route is a polyline of the edges' corner
    points ``V`` whose corners are smoothed. Greedily, for each vertex ``i`` and the farthest
    ``j`` first, the vertices between are dropped and the two new corners are smoothed with the
    cubic spiral pair of Yang & Sukkarieh (:func:`flypath.geometry.corners.spiral_corner`: zero
    curvature at its ends, peak ``kappa_max`` at the apex, legs
    ``d = c4 sin(beta) / (kappa_max cos^2 beta)``); the changed pieces (straight legs and
    spirals) must pass the same certified check and the route must get shorter, else the move is
    refused. The route stays G2 and certified at every step, so stopping anywhere is safe.

Guarantees (``check="certified"``): every returned route is collision-free on exact geometry,
has ``kappa <= kappa_max`` everywhere, and its curvature jump at every joint is 0 up to rounding
(the curvature is 0 at both sides of every joint except the spiral apexes, where the two halves
mirror each other). Start and goal headings, when given, are met exactly.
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
from flypath.geometry.corners import (
    COLLINEAR_RAD,
    deflection,
    single_corner,
    spiral_corner,
    spiral_min_leg,
)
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
    register_planner,
    route_edges,
)

__all__ = ["G2BezierRRTOptions", "G2BezierRRT"]

_DRAWS = 4  # uniforms per iteration: x_rand (2), goal bias (1), alpha (1)
_CHUNK = 2048
_GOAL_ALPHAS = (0.5, 0.35, 0.65, 0.2, 0.8)  # corner positions tried for the goal edge
_SPIRAL_MARGIN = 1.002  # legs a little longer than the minimum, for rounding
LEG_FLOOR_M = 0.5  # see flypath.planners.flyable.LEG_FLOOR_M
MIN_PIECE_M = 0.05


@dataclass(frozen=True)
class G2BezierRRTOptions:
    """Options of ``g2-bezier-rrt``.

    Attributes
    ----------
    step : float
        ``d_max`` (m): the largest distance from a node to a new point (paper: 20 m).
    goal_bias : float
        Probability of sampling the goal.
    alpha_min, alpha_max : float
        The corner ``V`` of a new edge is placed at ``alpha * |P3 - P0|`` ahead of the node,
        ``alpha`` uniform in ``[alpha_min, alpha_max]`` (both in ``(0, 1]``).
    check : {"certified", "sampled"}
        Segment check: proofs over the whole segment, or the paper's N points.
    samples : int
        N for ``check="sampled"``.
    tolerance : float
        Certified collision tolerance (m): a free edge is rejected only within this distance of
        an obstacle.
    shortcut : bool
        Shorten the route by dropping vertices and smoothing the new corners with spirals.
    retries : int
        When a candidate edge fails its check, try again this many times with the end point
        halfway closer (same corner fraction).
    parents : int
        Candidate parents per sample: the nearest nodes that have the sample ahead of their
        heading are tried in order until one gives a valid edge (a node's heading limits where it
        can go, so the single nearest node often cannot).
    backend : {"auto", "numba", "numpy"}
        Check implementation.
    """

    step: float = 20.0
    goal_bias: float = 0.1
    alpha_min: float = 0.25
    alpha_max: float = 0.75
    check: Literal["certified", "sampled"] = "certified"
    samples: int = 30
    tolerance: float = 1e-3
    shortcut: bool = True
    retries: int = 2
    parents: int = 4
    backend: Literal["auto", "numba", "numpy"] = "auto"

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_probability("goal_bias", self.goal_bias)
        for name in ("alpha_min", "alpha_max"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0.0 < v <= 1.0):
                raise OptionError(name, v, "must lie in (0, 1]")
        if self.alpha_min > self.alpha_max:
            raise OptionError("alpha_min", self.alpha_min, "must not exceed alpha_max")
        check_choice("check", self.check, ("certified", "sampled"))
        check_count("samples", self.samples, 1)
        check_positive("tolerance", self.tolerance, "m")
        check_count("retries", self.retries, 0)
        check_count("parents", self.parents, 1)
        if not isinstance(self.shortcut, bool):
            raise OptionError("shortcut", self.shortcut, "must be true or false")
        check_choice("backend", self.backend, ("auto", "numba", "numpy"))


# ----------------------------------------------------------------------------- route model


@dataclass
class _Corner:
    """Smoothing of one interior vertex: a tree edge's single cubic (exact end points) or a
    spiral pair with legs ``d``."""

    kind: str  # "single" | "spiral" | "none"
    start: np.ndarray  # first point of the corner's curve (on the incoming leg)
    end: np.ndarray  # last point (on the outgoing leg)
    segs: np.ndarray  # (k, 4, 2)


def _leg_used(vertex: np.ndarray, point: np.ndarray) -> float:
    return float(np.hypot(*(point - vertex)))


class _Route:
    """A G2 route: polyline vertices and a corner per interior vertex; straight pieces between."""

    def __init__(self, vertices: list[np.ndarray], corners: list[_Corner]) -> None:
        self.v = vertices
        self.c = corners  # len(v) - 2

    def piece(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        if float(np.hypot(*(b - a))) <= 1e-9:
            return np.zeros((0, 4, 2))
        return bezier.straight(a, b)[None]

    def leg_ends(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Start and end of the straight piece on leg ``i`` (from vertex i to i + 1)."""
        a = self.v[0] if i == 0 else self.c[i - 1].end
        b = self.v[-1] if i == len(self.v) - 2 else self.c[i].start
        return a, b

    def segments(self) -> np.ndarray:
        out = []
        for i in range(len(self.v) - 1):
            a, b = self.leg_ends(i)
            out.append(self.piece(a, b))
            if i < len(self.c):
                out.append(self.c[i].segs)
        return np.concatenate(out)


def _spiral(prev: np.ndarray, w: np.ndarray, nxt: np.ndarray, kappa_max: float,
            room_in: float, room_out: float) -> _Corner | None:
    """A spiral corner at ``w`` that fits in the given room on both legs, or None."""
    gamma = deflection(prev, w, nxt)
    if gamma < COLLINEAR_RAD:
        return _Corner("none", w.copy(), w.copy(), np.zeros((0, 4, 2)))
    d = spiral_min_leg(gamma, kappa_max) * _SPIRAL_MARGIN
    if not (d <= room_in and d <= room_out):
        return None
    # longer legs where there is room: tiny corners show rounding as curvature at their ends
    d = max(d, min(LEG_FLOOR_M, room_in - MIN_PIECE_M, room_out - MIN_PIECE_M))
    segs = spiral_corner(prev, w, nxt, d)
    return _Corner("spiral", segs[0, 0].copy(), segs[-1, 3].copy(), segs)


def _shortcut(route: _Route, check, kappa_max: float, keep_first: bool,  # type: ignore[no-untyped-def]
              keep_last: bool, keep_first_corner: bool = False) -> tuple[_Route, int]:
    """Greedy vertex removal with spiral re-smoothing; every accepted move is certified.
    ``keep_first`` keeps the first leg's direction, ``keep_first_corner`` the whole first
    corner (a start on a curve)."""
    moves = 0
    i = 2 if keep_first_corner else (1 if keep_first else 0)
    while i < len(route.v) - 2:
        n = len(route.v)
        last = n - 2 if keep_last else n - 1
        done = False
        for j in range(last, i + 1, -1):
            if _try_move(route, i, j, check, kappa_max):
                moves += 1
                done = True
                break
        if not done:
            i += 1
    return route, moves


def _region_length(segs: list[np.ndarray]) -> float:
    s = [x for x in segs if x.shape[0]]
    return float(bezier.arc_length(np.concatenate(s)).sum()) if s else 0.0


def _try_move(route: _Route, i: int, j: int, check, kappa_max: float) -> bool:  # type: ignore[no-untyped-def]
    v, c = route.v, route.c
    n = len(v)
    wi, wj = v[i], v[j]
    new_len = float(np.hypot(*(wj - wi)))
    if new_len <= 1e-9:
        return False
    # new corners at i and j (interior vertices only), sharing the new leg's length
    half_i = new_len if j == n - 1 else 0.5 * new_len
    half_j = new_len if i == 0 else 0.5 * new_len
    ci = cj = None
    if i > 0:
        prev_end = v[0] if i == 1 else c[i - 2].end
        room_in = _leg_used(wi, prev_end)
        ci = _spiral(v[i - 1], wi, wj, kappa_max, room_in, half_i)
        if ci is None:
            return False
    if j < n - 1:
        next_start = v[-1] if j == n - 2 else c[j].start
        room_out = _leg_used(wj, next_start)
        cj = _spiral(wi, wj, v[j + 1], kappa_max, half_j, room_out)
        if cj is None:
            return False
    # the new region's pieces
    new: list[np.ndarray] = []
    if i > 0:
        assert ci is not None
        a = v[0] if i == 1 else c[i - 2].end
        new += [route.piece(a, ci.start), ci.segs]
        mid_a = ci.end
    else:
        mid_a = v[0]
    if j < n - 1:
        assert cj is not None
        new.append(route.piece(mid_a, cj.start))
        b = v[-1] if j == n - 2 else c[j].start
        new += [cj.segs, route.piece(cj.end, b)]
    else:
        new.append(route.piece(mid_a, v[-1]))
    # the checks before the lengths: both must pass, and on a long route most shortcuts are
    # blocked, which a certified check finds in microseconds (the lengths take far longer)
    for s in new:
        for seg in s:
            if check(np.ascontiguousarray(seg)) != OK:
                return False
    # old region: from the start of leg i-1's straight piece to the end of leg j's piece
    lo_leg = max(i - 1, 0)
    hi_leg = min(j, n - 2)
    old = []
    for leg in range(lo_leg, hi_leg + 1):
        a, b = route.leg_ends(leg)
        old.append(route.piece(a, b))
        if leg < hi_leg and leg < len(c):
            old.append(c[leg].segs)
    if _region_length(new) >= _region_length(old) - 1e-9:
        return False
    # commit
    new_corners = c[: max(i - 1, 0)] + ([ci] if ci is not None else []) + \
        ([cj] if cj is not None else []) + c[j:]
    route.v = v[: i + 1] + v[j:]
    route.c = new_corners  # type: ignore[assignment]
    assert len(route.c) == len(route.v) - 2
    return True


# ----------------------------------------------------------------------------- planner


@register_planner(
    "g2-bezier-rrt",
    "Bezier RRT with G2 joints (zero-curvature nodes), certified checks, spiral shortcutting",
    G2BezierRRTOptions,
)
class G2BezierRRT:
    """The paper's idea, working. See the module docstring."""

    name = "g2-bezier-rrt"

    def __init__(self, options: G2BezierRRTOptions | None = None) -> None:
        self.options = options or G2BezierRRTOptions()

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
        record = asdict(opts)
        world = problem.world
        checker = SegmentChecker(world, opts.samples, problem.kappa_max, opts.backend,
                                 mode=opts.check, tolerance=opts.tolerance)
        kernel, kargs = checker.kernel()
        t_start = time.perf_counter_ns()
        perf = time.perf_counter_ns

        bad = endpoint_status(problem)
        if bad is not None:
            return empty_result(self.name, *bad, t_start, record)

        max_iter = budget.max_iter
        deadline = None if budget.time_limit_s is None else \
            t_start + int(budget.time_limit_s * 1e9)
        cap = (max_iter + 2) if max_iter is not None else 1024
        xs = np.empty(cap)
        ys = np.empty(cap)
        ux = np.zeros(cap)
        uy = np.zeros(cap)
        parents = np.full(cap, -1, dtype=np.int64)
        edges = np.full((cap, 4, 2), np.nan)
        sx, sy = float(problem.start[0]), float(problem.start[1])
        gx, gy = float(problem.goal[0]), float(problem.goal[1])
        xs[0], ys[0] = sx, sy
        root_heading = problem.start_heading is not None
        k0 = float(problem.start_curvature)
        if root_heading:
            ux[0] = math.cos(problem.start_heading)  # type: ignore[arg-type]
            uy[0] = math.sin(problem.start_heading)  # type: ignore[arg-type]
        goal_heading = problem.goal_heading
        gux = math.cos(goal_heading) if goal_heading is not None else 0.0
        guy = math.sin(goal_heading) if goal_heading is not None else 0.0
        n = 1
        lox, loy = float(world.lo[0]), float(world.lo[1])
        wx, wy = float(world.hi[0] - world.lo[0]), float(world.hi[1] - world.lo[1])
        step = float(opts.step)
        k_par = int(opts.parents)
        a_lo = float(opts.alpha_min)
        a_span = float(opts.alpha_max - opts.alpha_min)
        rej = {"duplicate": 0, "behind": 0, "out_of_map": 0, "collision": 0, "curvature": 0}
        goal_rej = {"out_of_map": 0, "collision": 0, "curvature": 0, "no_corner": 0}
        goal_attempts = expansions = 0
        tree_ns = bez_ns = 0
        ctrl = np.empty((4, 2))
        best: tuple[float, int] | None = None
        draws = np.empty((0, _DRAWS))
        it = 0

        def edge_into(j: int, x3: float, y3: float, alpha: float, out: np.ndarray) -> bool:
            """Cubic (P0, V, V, P3) from node j; False when P3 is not ahead of the corner."""
            x0 = xs[j]
            y0 = ys[j]
            out[0, 0] = x0
            out[0, 1] = y0
            out[3, 0] = x3
            out[3, 1] = y3
            if j == 0 and not root_heading:
                out[1, 0] = x0 + (x3 - x0) / 3.0
                out[1, 1] = y0 + (y3 - y0) / 3.0
                out[2, 0] = x0 + 2.0 * (x3 - x0) / 3.0
                out[2, 1] = y0 + 2.0 * (y3 - y0) / 3.0
                return True
            chord = math.hypot(x3 - x0, y3 - y0)
            vx = x0 + alpha * chord * ux[j]
            vy = y0 + alpha * chord * uy[j]
            if math.hypot(x3 - vx, y3 - vy) <= 1e-9:
                return False
            out[1, 0] = out[2, 0] = vx
            out[1, 1] = out[2, 1] = vy
            if j == 0 and k0 != 0.0:
                # the root starts on a curve: P2 = P1 + lam (P3 - P1) with the normal offset
                # 1.5 k0 |P1 - P0|^2 that gives curvature k0 at t = 0; P1, P2, P3 collinear
                # gives 0 at t = 1 (lam = 0 is the single corner of a zero-curvature start)
                a = alpha * chord
                off = (x3 - vx) * (-uy[0]) + (y3 - vy) * ux[0]
                if off == 0.0:
                    return False
                lam = 1.5 * k0 * a * a / off
                if not 0.0 < lam < 1.0:
                    return False
                out[2, 0] = vx + lam * (x3 - vx)
                out[2, 1] = vy + lam * (y3 - vy)
            return True

        def add(j: int, seg: np.ndarray) -> int:
            nonlocal n, xs, ys, ux, uy, parents, edges
            if n >= xs.shape[0]:
                xs, ys, ux, uy, parents, edges = grow_arrays(xs, ys, ux, uy, parents, edges)
            xs[n] = seg[3, 0]
            ys[n] = seg[3, 1]
            dx = seg[3, 0] - seg[2, 0]
            dy = seg[3, 1] - seg[2, 1]
            norm = math.hypot(dx, dy)
            ux[n] = dx / norm
            uy[n] = dy / norm
            parents[n] = j
            edges[n] = seg
            n += 1
            return n - 1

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
            if u[2] < opts.goal_bias:
                rx, ry = gx, gy
            else:
                rx = lox + u[0] * wx
                ry = loy + u[1] * wy
            dxs = xs[:n] - rx
            dys = ys[:n] - ry
            d2 = dxs * dxs + dys * dys
            # candidate parents: the `parents` nearest nodes that have the sample ahead of
            # their heading (the root without a heading sees everything ahead)
            behind = dxs * ux[:n] + dys * uy[:n] >= 0.0
            if not root_heading:
                behind[0] = False
            d2 = np.where(behind, np.inf, d2)
            if n > k_par:
                cand = np.argpartition(d2, k_par)[:k_par]
                cand = cand[np.argsort(d2[cand])]
            else:
                cand = np.argsort(d2)
            t1 = perf()
            tree_ns += t1 - t0
            alpha = a_lo + a_span * float(u[3])
            code = -1
            j = -1
            for jj in cand:
                dj2 = float(d2[jj])
                if dj2 == math.inf:
                    break
                if dj2 == 0.0:
                    rej["duplicate"] += 1
                    break
                j = int(jj)
                x0 = float(xs[j])
                y0 = float(ys[j])
                dist = math.sqrt(dj2)
                f = step / dist if dist > step else 1.0
                nx = x0 + (rx - x0) * f
                ny = y0 + (ry - y0) * f
                shrink = 1.0
                for _ in range(opts.retries + 1):
                    if edge_into(j, x0 + (nx - x0) * shrink, y0 + (ny - y0) * shrink, alpha,
                                 ctrl):
                        code = kernel(ctrl, *kargs)
                        if code == OK:
                            break
                    # back off: a shorter edge towards the same point
                    shrink *= 0.5
                if code == OK:
                    break
                rej[REASONS.get(code, "behind")] += 1
            t2 = perf()
            bez_ns += t2 - t1
            if code != OK:
                if j < 0:
                    rej["behind"] += 1
                continue
            nx, ny = float(ctrl[3, 0]), float(ctrl[3, 1])
            new = add(j, ctrl.copy())
            expansions += 1
            t3 = perf()
            tree_ns += t3 - t2
            # goal connection
            gd = math.hypot(gx - nx, gy - ny)
            if gd >= step:
                continue
            goal_attempts += 1
            reached = self._connect_goal(new, xs, ys, ux, uy, gx, gy, goal_heading, gux, guy,
                                         kernel, kargs, goal_rej)
            bez_ns += perf() - t3
            if reached is None:
                continue
            gnode = add(new, reached)
            length = _route_length(parents, edges, gnode)
            if best is None or length < best[0]:
                best = (length, gnode)
            if budget.stop_at_first:
                break

        stats: dict[str, object] = {
            "expansions": expansions,
            "goal_attempts": goal_attempts,
            "goal_rejections": goal_rej,
            "goal_connections": n - 1 - expansions,
        }
        segments = np.zeros((0, 4, 2))
        status = PlanStatus.NO_PATH
        if best is not None:
            t4 = perf()
            tree_route = route_edges(parents, edges, best[1])
            segments = tree_route
            stats["tree_route_length_m"] = best[0]
            if opts.shortcut:
                route = _route_from_edges(tree_route, root_heading)
                route, moves = _shortcut(
                    route, lambda s: kernel(s, *kargs), problem.kappa_max,
                    keep_first=root_heading, keep_last=goal_heading is not None,
                    keep_first_corner=k0 != 0.0,
                )
                segments = route.segments()
                stats["shortcut_moves"] = moves
            bez_ns += perf() - t4
            status = PlanStatus.SOLVED
            length = float(bezier.arc_length(segments).sum())
            message = (f"route of {len(segments)} segments, {length:.1f} m "
                       f"(tree route {best[0]:.1f} m), after {it} iterations")
        else:
            message = no_route_message(budget, it, rej, n, goal_attempts)
        total = (perf() - t_start) * 1e-6
        return PlanResult(
            status=status, planner=self.name, segments=segments,
            timing=Timing(total, tree_ns * 1e-6, bez_ns * 1e-6), iterations=it,
            tree=Tree(np.column_stack([xs[:n], ys[:n]]), parents[:n].copy(), edges[:n].copy()),
            rejections=rej, stats=stats, options=record, message=message,
        )

    @staticmethod
    def _connect_goal(j, xs, ys, ux, uy, gx, gy, goal_heading, gux, guy,  # type: ignore[no-untyped-def]
                      kernel, kargs, goal_rej) -> np.ndarray | None:
        x0, y0 = float(xs[j]), float(ys[j])
        hx, hy = float(ux[j]), float(uy[j])
        cands = []
        if goal_heading is None:
            chord = math.hypot(gx - x0, gy - y0)
            if (gx - x0) * hx + (gy - y0) * hy <= 0.0:
                goal_rej["no_corner"] += 1
                return None
            for a in _GOAL_ALPHAS:
                vx, vy = x0 + a * chord * hx, y0 + a * chord * hy
                if math.hypot(gx - vx, gy - vy) > 1e-9:
                    cands.append((vx, vy))
        else:
            # V = P0 + s h = G - t g with s, t > 0, i.e. s h + t g = G - P0
            det = hx * guy - hy * gux
            rx, ry = gx - x0, gy - y0
            if abs(det) < 1e-12:
                cross = rx * hy - ry * hx
                if abs(cross) < 1e-9 and rx * hx + ry * hy > 0 and hx * gux + hy * guy > 0:
                    cands.append((x0 + 0.5 * rx, y0 + 0.5 * ry))  # straight on
            else:
                s = (rx * guy - ry * gux) / det
                t = (hx * ry - hy * rx) / det
                if s > 1e-9 and t > 1e-9:
                    cands.append((x0 + s * hx, y0 + s * hy))
        if not cands:
            goal_rej["no_corner"] += 1
            return None
        code = OK
        for vx, vy in cands:
            seg = single_corner((vx, vy), (x0, y0), (gx, gy))
            code = kernel(np.ascontiguousarray(seg), *kargs)
            if code == OK:
                return seg
        goal_rej[REASONS[code]] += 1
        return None


def _route_from_edges(edges: np.ndarray, root_has_heading: bool) -> _Route:
    """Polyline of the edges' corner points, with each edge as a 'single' corner."""
    start = edges[0, 0].copy()
    verts = [start]
    corners: list[_Corner] = []
    for k, e in enumerate(edges):
        straight_edge = k == 0 and not root_has_heading
        if straight_edge:
            continue  # the root's straight edge becomes the first leg's straight piece
        verts.append(e[1].copy())
        corners.append(_Corner("single", e[0].copy(), e[3].copy(), e[None].copy()))
    verts.append(edges[-1, 3].copy())
    return _Route(verts, corners)


def _route_length(parents: np.ndarray, edges: np.ndarray, node: int) -> float:
    return float(bezier.arc_length(route_edges(parents, edges, node)).sum())
