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

    *Guided samples* (``guide``). Far from start to goal (a city, a street map), samples
    follow ``flyable``'s certified route: in a corridor about it, near the tree's progress
    along it, and some on it carrying its direction, where an edge arrives along that
    direction (its corner where the parent's heading meets it). The guide only picks sample
    states; edges, checks and joints are the tree's own.

Guarantees (``check="certified"``): every returned route is collision-free on exact geometry,
has ``kappa <= kappa_max`` everywhere, and its curvature jump at every joint is 0 up to rounding
(the curvature is 0 at both sides of every joint except the spiral apexes, where the two halves
mirror each other). Start and goal headings, when given, are met exactly.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from flypath.checking import CURVATURE, OK, REASONS, SegmentChecker
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.geometry.corners import (
    COLLINEAR_RAD,
    LEG_FLOOR_M,
    LEG_MARGIN,
    MIN_PIECE_M,
    TurnJerk,
    curved_start_fraction,
    deflection,
    single_corner,
    spiral_corner,
    spiral_min_leg,
)
from flypath.planners.base import (
    PLANNERS,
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
from flypath.planners.search import (
    BudgetClock,
    Corridor,
    Draw,
    Search,
    start_search,
    uniform_block,
)
from flypath.planners.trees import CurveTree
from flypath.world.shortest import lower_bound

__all__ = ["G2BezierRRTOptions", "G2BezierRRT"]

_DRAWS = 4  # uniforms per iteration: x_rand (2), goal bias (1), alpha (1)
GUIDE_AUTO_STEPS = 10
"""``guide="auto"`` guides the samples when start and goal are more than this many steps
apart."""
_GOAL_ALPHAS = (0.5, 0.35, 0.65, 0.2, 0.8)  # corner positions tried for the goal edge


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
    guide : {"auto", "flyable", "visibility", "none"}
        Draw samples along a guide path with probability ``guide_prob``, uniformly in the map
        otherwise (as Theta-RRT guides its samples with a Theta* path; :class:`_Guide`).
        ``flyable``: the route of ``flyable``'s visibility search and repair rounds
        (:func:`flypath.planners.flyable.certified_route`, never its fallback to this
        planner), certified, so its corners have room for a curvature-limited turn; the
        shortest route ignoring curvature when there is none. ``visibility``: that shortest
        route (the visibility-graph polyline of ``flypath shortest``, with the safety margin),
        which squeezes through gaps no bounded-curvature path can turn in. ``auto``:
        ``flyable``, only when start and goal are more than :data:`GUIDE_AUTO_STEPS` steps
        apart (a city, a real street map), where uniform samples rarely find the one street
        that leads on; the paper's 100 m scenes stay uniform.
    guide_prob : float
        Probability that a sample is drawn along the guide.
    corridor_width : float
        Full width (m) of the corridor about the guide.
    guide_heading : float
        Share of the guided samples that lie on the guide and carry its direction: the new
        edge's corner is where the parent's heading meets that direction, so the child
        continues along the guide (narrow streets, where a turn fits only where the guide
        takes it).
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
    guide: Literal["auto", "flyable", "visibility", "none"] = "auto"
    guide_prob: float = 0.9
    corridor_width: float = 4.0
    guide_heading: float = 0.8

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_choice("guide", self.guide, ("auto", "flyable", "visibility", "none"))
        check_probability("guide_prob", self.guide_prob)
        check_probability("guide_heading", self.guide_heading)
        check_positive("corridor_width", self.corridor_width, "m", allow_zero=True)
        check_probability("goal_bias", self.goal_bias)
        for name in ("alpha_min", "alpha_max"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0.0 < v <= 1.0):
                raise OptionError(name, v, "must lie in (0, 1]")
        if self.alpha_min > self.alpha_max:
            raise OptionError("alpha_min", self.alpha_min, "must not exceed alpha_max")
        check_choice("check", self.check, ("certified", "sampled"))
        check_count("samples", self.samples, 1, limit="samples")
        check_positive("tolerance", self.tolerance, "m")
        check_count("retries", self.retries, 0)
        check_count("parents", self.parents, 1)
        if not isinstance(self.shortcut, bool):
            raise OptionError("shortcut", self.shortcut, "must be true or false")
        check_choice("backend", self.backend, ("auto", "numba", "numpy"))



def _capabilities(o: G2BezierRRTOptions) -> Capabilities:
    return Capabilities(start_heading=True, goal_heading=True, start_curvature=True,
                        checks="exact" if o.check == "certified" else "sampled", joints="g2",
                        curvature_rate=True)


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


def _spiral(prev: np.ndarray, w: np.ndarray, nxt: np.ndarray, turn: tuple[float, TurnJerk | None],
            room_in: float, room_out: float) -> _Corner | None:
    """A spiral corner at ``w`` that fits in the given room on both legs, or None."""
    gamma = deflection(prev, w, nxt)
    if gamma < COLLINEAR_RAD:
        return _Corner("none", w.copy(), w.copy(), np.zeros((0, 4, 2)))
    d = spiral_min_leg(gamma, *turn, speed="turn") * LEG_MARGIN
    if not (d <= room_in and d <= room_out):
        return None
    # longer legs where there is room: for full speed through the corner (turn), and since
    # tiny corners show rounding as curvature at their ends
    want = max(LEG_FLOOR_M, spiral_min_leg(gamma, *turn) * LEG_MARGIN)
    d = max(d, min(want, room_in - MIN_PIECE_M, room_out - MIN_PIECE_M))
    # and no straight sliver (shorter than MIN_PIECE_M) beside the corner: its curvature at
    # these coordinates is rounding noise, read as a curvature jump at its joints (2e-9 1/m
    # for 4 mm): the corner takes it where the other leg has the room
    for gap in sorted((room_in - d, room_out - d)):
        if 0.0 < gap < MIN_PIECE_M and d + gap <= min(room_in, room_out):
            d += gap
            break
    segs = spiral_corner(prev, w, nxt, d)
    return _Corner("spiral", segs[0, 0].copy(), segs[-1, 3].copy(), segs)


def _shortcut(route: _Route, check, turn: tuple[float, TurnJerk | None], keep_first: bool,  # type: ignore[no-untyped-def]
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
            if _try_move(route, i, j, check, turn):
                moves += 1
                done = True
                break
        if not done:
            i += 1
    return route, moves


def _region_length(segs: list[np.ndarray]) -> float:
    s = [x for x in segs if x.shape[0]]
    return float(bezier.arc_length(np.concatenate(s)).sum()) if s else 0.0


def _try_move(route: _Route, i: int, j: int, check, turn: tuple[float, TurnJerk | None]) -> bool:  # type: ignore[no-untyped-def]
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
        ci = _spiral(v[i - 1], wi, wj, turn, room_in, half_i)
        if ci is None:
            return False
    if j < n - 1:
        next_start = v[-1] if j == n - 2 else c[j].start
        room_out = _leg_used(wj, next_start)
        cj = _spiral(wi, wj, v[j + 1], turn, half_j, room_out)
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


# ----------------------------------------------------------------------------- tree edges


def _edge_into(tree: CurveTree, j: int, x3: float, y3: float, alpha: float, out: np.ndarray,
               root_heading: bool, k0: float, arrive: tuple[float, float] | None = None
               ) -> bool:
    """The cubic ``(P0, V, V, P3)`` from node ``j`` to ``(x3, y3)`` into ``out``, with
    ``V = P0 + alpha |P3 - P0| u`` along the node's heading ``u`` (straight from a root without
    a heading; from a root on a curve ``k0``, ``P2`` moves towards ``P3`` so that the curvature
    at ``t = 0`` is ``k0``). With ``arrive`` (a sampled heading at ``P3``), ``V`` is where the
    node's heading ray meets the ray arriving along it, when they meet ahead of both. False
    when there is no such edge (``P3`` at the corner, or no curved start)."""
    x0 = tree.xs[j]
    y0 = tree.ys[j]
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
    ux, uy = tree.ux[j], tree.uy[j]  # type: ignore[index]
    chord = math.hypot(x3 - x0, y3 - y0)
    s = alpha * chord
    if arrive is not None:
        # V = P0 + s u = P3 - t a with s, t > 0
        det = ux * arrive[1] - uy * arrive[0]
        if abs(det) > 1e-12:
            s_a = ((x3 - x0) * arrive[1] - (y3 - y0) * arrive[0]) / det
            t_a = (ux * (y3 - y0) - uy * (x3 - x0)) / det
            if s_a > 1e-9 and t_a > 1e-9:
                s = s_a
    vx = x0 + s * ux
    vy = y0 + s * uy
    if math.hypot(x3 - vx, y3 - vy) <= 1e-9:
        return False
    out[1, 0] = out[2, 0] = vx
    out[1, 1] = out[2, 1] = vy
    if j == 0 and k0 != 0.0:
        lam = curved_start_fraction(s, (x3 - vx) * (-uy) + (y3 - vy) * ux, k0)
        if not 0.0 < lam < 1.0:
            return False
        out[2, 0] = vx + lam * (x3 - vx)
        out[2, 1] = vy + lam * (y3 - vy)
    return True


def _parents(tree: CurveTree, rx: float, ry: float, k: int, root_heading: bool
             ) -> tuple[np.ndarray, np.ndarray]:
    """Candidate parents of a sample: the ``k`` nearest nodes that have it ahead of their
    heading (the root without a heading sees everything ahead), nearest first, and the squared
    distances (``inf`` for the others)."""
    n = tree.n
    dxs = tree.xs[:n] - rx
    dys = tree.ys[:n] - ry
    d2 = dxs * dxs + dys * dys
    behind = dxs * tree.ux[:n] + dys * tree.uy[:n] >= 0.0  # type: ignore[index]
    if not root_heading:
        behind[0] = False
    d2 = np.where(behind, np.inf, d2)
    if n > k:
        cand = np.argpartition(d2, k)[:k]
        return cand[np.argsort(d2[cand])], d2
    return np.argsort(d2), d2


def _first_edge(tree: CurveTree, cand: np.ndarray, d2: np.ndarray, rx: float, ry: float,
                alpha: float, opts: G2BezierRRTOptions, root_heading: bool, k0: float, check,  # type: ignore[no-untyped-def]
                rej: dict[str, int], out: np.ndarray,
                arrive: tuple[float, float] | None = None) -> int:
    """The first candidate parent with an edge towards the sample that passes ``check`` (each
    tried at ``step`` and up to ``retries`` times halfway closer), or -1; rejections counted."""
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
        x0 = float(tree.xs[j])
        y0 = float(tree.ys[j])
        dist = math.sqrt(dj2)
        f = opts.step / dist if dist > opts.step else 1.0
        nx = x0 + (rx - x0) * f
        ny = y0 + (ry - y0) * f
        shrink = 1.0
        for _ in range(opts.retries + 1):
            if _edge_into(tree, j, x0 + (nx - x0) * shrink, y0 + (ny - y0) * shrink, alpha,
                          out, root_heading, k0, arrive):
                code = check(out)
                if code == OK:
                    break
            shrink *= 0.5  # back off: a shorter edge towards the same point
        if code == OK:
            return j
        rej[REASONS.get(code, "behind")] += 1
    if j < 0:
        rej["behind"] += 1
    return -1


def _goal_edge(tree: CurveTree, j: int, gx: float, gy: float,  # type: ignore[no-untyped-def]
               arrive: tuple[float, float] | None, check, goal_rej: dict[str, int]
               ) -> np.ndarray | None:
    """The single-corner edge from node ``j`` to the goal (arriving along ``arrive`` when
    given) that passes ``check``, or None (the reason counted in ``goal_rej``)."""
    x0, y0 = float(tree.xs[j]), float(tree.ys[j])
    hx, hy = float(tree.ux[j]), float(tree.uy[j])  # type: ignore[index]
    cands = []
    if arrive is None:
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
        gux, guy = arrive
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
        code = check(np.ascontiguousarray(seg))
        if code == OK:
            return seg
    goal_rej[REASONS[code]] += 1
    return None


_SHARP_T = np.linspace(0.0, 1.0, 65)


def _edge_check(kernel, kargs, sigma_max: float | None):  # type: ignore[no-untyped-def]
    """The edge check: the compiled kernel (map, collision, curvature) and, with a
    curvature-rate bound, the edge's largest ``|dkappa/ds|`` (65 samples; refined by
    :func:`bezier.max_sharpness` where they come within 20 % of the bound), an excess counted
    as a curvature rejection."""
    if sigma_max is None:
        return lambda seg: kernel(seg, *kargs)

    def check(seg):  # type: ignore[no-untyped-def]
        code = kernel(seg, *kargs)
        if code != OK:
            return code
        coarse = float(bezier.sharpness(seg, _SHARP_T).max())
        if coarse > sigma_max or (coarse > 0.8 * sigma_max
                                  and float(bezier.max_sharpness(seg)) > sigma_max):
            return CURVATURE
        return OK

    return check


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


_GUIDE_T = np.linspace(0.0, 1.0, 5)[:-1]  # points per segment of a flyable guide route


def _guide_path(problem: Problem, guide: str, clock: BudgetClock
                ) -> tuple[np.ndarray | None, dict[str, object]]:
    """The polyline the samples follow: ``flyable``'s certified route (points along its
    segments; ``guide`` "auto" or "flyable", within the time left), else the shortest route
    ignoring curvature (the lower bound's visibility polyline, with the safety margin); None
    when neither joins start and goal."""
    if guide in ("auto", "flyable") and "flyable" in set(PLANNERS):
        # through the registry: flyable imports this module (its fallback)
        flyable: Any = PLANNERS["flyable"].factory()
        segs = flyable.certified_route(problem, Budget(max_iter=64,
                                                       time_limit_s=clock.seconds_left()))
        if segs is not None:
            pts = bezier.evaluate(segs, _GUIDE_T).reshape(-1, 2)
            return np.vstack([pts, segs[-1, 3]]), {
                "guide": "flyable route",
                "guide_length_m": float(bezier.arc_length(segs).sum())}
    w = problem.world
    length, path = lower_bound(w.obstacles, problem.start, problem.goal, w.lo, w.hi,
                               margin=w.margin, sides=16)
    if not math.isfinite(length):
        return None, {}
    return path, {"guide": "visibility polyline", "guide_length_m": length}


FOCUS_SHARE = 0.5
"""Share of the corridor samples drawn near the tree's progress along the guide."""
FOCUS_WINDOW = (-1.0, 2.0)
"""Where those lie, in steps along the guide from the tree's progress."""
FOCUS_STALL = 300
"""Samples near the progress without a node further on, after which the window moves back a
step (so that a branch behind a dead end gets its samples)."""
_GUIDED_DRAWS = _DRAWS + 4  # and: guided, focused, along, sideways


class _Guide:
    """Samples along a guide path (a :class:`Corridor`), the tree's progress along it, and
    the headings some samples carry.

    A row of :attr:`draw` holds the uniforms of :func:`uniform_block` (its point uniform in
    the map, or the goal) and four more. :meth:`place` makes the row's point a corridor sample
    with probability ``guide_prob``: uniform in arc length along the whole guide, or (a share
    :data:`FOCUS_SHARE`) in :data:`FOCUS_WINDOW` about the progress, the furthest arc length
    of a node within the corridor (:meth:`reached`). A share ``guide_heading`` of them lies on
    the guide itself and carries its direction there (the new edge arrives along it,
    :func:`_edge_into`: a state sample); the others are uniform sideways in the
    ``corridor_width`` m corridor. Samples are all the guide decides: the tree's edges, their
    checks and its joints are those of any other sample."""

    def __init__(self, problem: Problem, corridor: Corridor, opts: G2BezierRRTOptions,
                 gen: np.random.Generator) -> None:
        self.corridor = corridor
        self.opts = opts
        self.draw = uniform_block(problem, opts.goal_bias, _GUIDED_DRAWS, gen)
        self.lo = problem.world.lo.tolist()
        self.hi = problem.world.hi.tolist()
        self.progress = 0.0
        self.stall = 0

    def place(self, u: list[float]) -> tuple[float, float] | None:
        """Make row ``u`` a corridor sample (in place) where its uniforms say so; the heading
        it carries, or None."""
        o = self.opts
        w = _DRAWS
        if u[w] >= o.guide_prob or u[2] < o.goal_bias:
            return None
        c = self.corridor
        if u[w + 1] < FOCUS_SHARE:
            self.stall += 1
            if self.stall > FOCUS_STALL:  # no progress: the window moves back a step
                self.progress = max(self.progress - o.step, 0.0)
                self.stall = 0
            lo, hi = (self.progress + f * o.step for f in FOCUS_WINDOW)
            s = lo + (hi - lo) * u[w + 2]
        else:
            s = c.length * u[w + 2]
        heading = u[w] < o.guide_prob * o.guide_heading  # on the guide itself, along it
        x, y, ux, uy = c.at(s, 0.0 if heading else (u[w + 3] - 0.5) * o.corridor_width)
        u[0] = min(max(x, self.lo[0]), self.hi[0])
        u[1] = min(max(y, self.lo[1]), self.hi[1])
        return (ux, uy) if heading else None

    def reached(self, tree: CurveTree, new: int) -> int:
        """Node ``new`` joined the tree: the progress moves on when it lies in the corridor.
        Returns ``new``."""
        s, gap = self.corridor.locate(float(tree.xs[new]), float(tree.ys[new]))
        if gap <= 0.5 * self.opts.corridor_width and s > self.progress:
            self.progress = s
            self.stall = 0
        return new


# ----------------------------------------------------------------------------- planner


@register_planner(
    "g2-bezier-rrt",
    "Bezier RRT with G2 joints (zero-curvature nodes), certified checks, spiral shortcutting",
    G2BezierRRTOptions, _capabilities,
)
class G2BezierRRT:
    """The paper's idea, working. See the module docstring."""

    name = "g2-bezier-rrt"

    def __init__(self, options: G2BezierRRTOptions | None = None) -> None:
        self.options = options or G2BezierRRTOptions()

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        opts = self.options
        kernel, kargs = SegmentChecker(problem.world, opts.samples, problem.kappa_max,
                                       opts.backend, mode=opts.check,
                                       tolerance=opts.tolerance).kernel()
        search = start_search(self, problem, budget, rng, rejections=(
            "duplicate", "behind", "out_of_map", "collision", "curvature"),
            goal_rejections=("out_of_map", "collision", "curvature", "no_corner"))
        if search.early is not None:
            return search.early
        root_heading, k0 = problem.start_heading is not None, float(problem.start_curvature)
        tree = CurveTree(problem.start, search.capacity, headings=True,
                         root_heading=problem.start_heading)
        arrive = None if problem.goal_heading is None else \
            (math.cos(problem.goal_heading), math.sin(problem.goal_heading))
        gx, gy, step = float(problem.goal[0]), float(problem.goal[1]), float(opts.step)
        ctrl = np.empty((4, 2))
        check = _edge_check(kernel, kargs, problem.sigma_max)

        def build(c, u):  # type: ignore[no-untyped-def]  # the first parent with a valid edge
            alpha = opts.alpha_min + (opts.alpha_max - opts.alpha_min) * u[3]
            j = _first_edge(tree, *c[:2], u[0], u[1], alpha, opts, root_heading, k0, check,
                            search.rejections, ctrl, c[2])
            return None if j < 0 else (j, ctrl.copy())

        def connect(new, u):  # type: ignore[no-untyped-def]
            if math.hypot(gx - tree.xs[new], gy - tree.ys[new]) >= step:
                return False
            search.goal_attempts += 1
            seg = _goal_edge(tree, new, gx, gy, arrive, check, search.goal_rejections)
            if seg is None:
                return False
            goal = tree.add(new, seg)
            search.offer(tree.route_length(goal), goal)
            return True

        draw, guide, info = self._sampler(problem, search)

        def propose(u):  # type: ignore[no-untyped-def]  # candidate parents, sampled heading
            heading = None if guide is None else guide.place(u)
            return (*_parents(tree, u[0], u[1], opts.parents, root_heading), heading)

        search.grow(draw, propose, build, lambda c, e: tree.add(*e) if guide is None
                    else guide.reached(tree, tree.add(*e)), connect)
        stats = {**search.stats(goal_connections=tree.n - 1 - search.expansions), **info}
        if search.best is None:
            return search.result(None, tree=tree.to_tree(), nodes=tree.n, stats=stats)
        stats["tree_route_length_m"] = search.best_length
        segments, ns = self._finish(tree.route(search.best), check, problem, stats)
        return search.result(segments, tree=tree.to_tree(), nodes=tree.n, stats=stats,
                             extra_ns=(0, ns), message=(
                                 f"route of {len(segments)} segments, "
                                 f"{float(bezier.arc_length(segments).sum()):.1f} m (tree route "
                                 f"{search.best_length:.1f} m), after {search.clock.iterations} "
                                 f"iterations"))

    def _sampler(self, problem: Problem, search: Search
                 ) -> tuple[Draw, _Guide | None, dict[str, object]]:
        """Uniform samples, or samples guided along a path (``guide``, :class:`_Guide`; its
        search is tree time), and what the stats say about it."""
        opts = self.options
        far = math.dist(problem.start, problem.goal) > GUIDE_AUTO_STEPS * opts.step
        if opts.guide == "none" or (opts.guide == "auto" and not far) or opts.guide_prob == 0:
            return uniform_block(problem, opts.goal_bias, _DRAWS, search.gen), None, {}
        t0 = time.perf_counter_ns()
        path, info = _guide_path(problem, opts.guide, search.clock)
        corridor = Corridor.of(path) if path is not None else None
        search.ns[0] += time.perf_counter_ns() - t0
        if corridor is None:
            return uniform_block(problem, opts.goal_bias, _DRAWS, search.gen), None, {
                "guide": "none: no polyline joins start and goal; samples uniform"}
        guide = _Guide(problem, corridor, opts, search.gen)
        return guide.draw, guide, {**info, "guide_ms": (time.perf_counter_ns() - t0) * 1e-6}

    def _finish(self, route: np.ndarray, check, problem: Problem,  # type: ignore[no-untyped-def]
                stats: dict[str, object]) -> tuple[np.ndarray, int]:
        """The tree route, shortcut (``shortcut=True``); returns it and the time spent (ns)."""
        t0 = time.perf_counter_ns()
        if self.options.shortcut:
            r, moves = _shortcut(_route_from_edges(route, problem.start_heading is not None),
                                 check, (problem.kappa_max, problem.turn_jerk),
                                 keep_first=problem.start_heading is not None,
                                 keep_last=problem.goal_heading is not None,
                                 keep_first_corner=problem.start_curvature != 0.0)
            route = r.segments()
            stats["shortcut_moves"] = moves
        return route, time.perf_counter_ns() - t0
