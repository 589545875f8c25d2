"""Shared machinery of the straight-edge planners (``rrt`` and the five baselines built on it).

* :class:`StraightTree`: nodes as flat numpy arrays (``xs``, ``ys``, ``parents``, ``cost``,
  ``elen``: length of the edge into the node) that grow by doubling; nearest-neighbour and
  radius queries are one vectorised pass over the arrays. Freed slots (``rrt-star-fn``) get
  coordinates ``inf`` so the queries skip them without a mask, and are reused.
* :func:`steer`: the point at most ``step`` from ``(x0, y0)`` towards ``(x1, y1)``.
* Sampling is independent of the tree for every planner here, so samples are drawn in blocks
  of :data:`CHUNK` (vectorised; the block size never depends on the budget, so a longer
  budget with the same seed continues the same run).
* :func:`grow_rrt`: the RRT loop (Lavalle 1998) over exact straight-edge checks
  (:class:`flypath.checking.lines.LineChecker`), used by ``rrt``, ``theta-rrt``,
  ``rrt-global-bezier`` and ``rrt-piecewise-bezier``.
* :func:`endpoint_status`, :func:`refuse_headings`, :func:`no_route_message`: the common checks
  and messages.

Hot loops keep Python floats and call the compiled line kernel directly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.checking import OK, REASONS
from flypath.checking.lines import LineChecker
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.planners.base import (  # noqa: F401  (re-exported for the planner modules)
    Budget,
    PlanResult,
    PlanStatus,
    Problem,
    Timing,
    Tree,
    check_count,
    check_positive,
    check_probability,
    empty_result,
    endpoint_status,
    no_route_message,
    normalize_rng,
)

__all__ = [
    "CHUNK",
    "StraightTree",
    "steer",
    "Sampler",
    "uniform_sampler",
    "RRTRun",
    "grow_rrt",
    "endpoint_status",
    "refuse_headings",
    "StraightSetup",
    "straight_setup",
    "no_route_message",
    "empty_result",
    "check_positive",
    "check_probability",
    "check_count",
]

CHUNK = 2048
"""Samples drawn per block."""

FloatArray = NDArray[np.float64]
Sampler = Callable[[np.random.Generator, int], FloatArray]
"""``sampler(gen, k) -> (k, 2)`` sample points."""


class StraightTree:
    """A tree of straight edges in growable arrays. Node 0 is the root.

    ``xs``, ``ys`` ``(cap,)`` coordinates (``inf`` in free slots), ``parents`` ``(cap,)`` (-1
    for the root and free slots), ``cost`` ``(cap,)`` path length from the root, ``elen``
    ``(cap,)`` length of the edge into the node, ``nchild`` ``(cap,)`` number of children.
    ``size`` is the number of slots in use
    (including freed ones), ``alive`` the number of nodes.
    """

    def __init__(self, x: float, y: float, capacity: int = 1024, children: bool = False) -> None:
        cap = max(int(capacity), 2)
        self.xs = np.full(cap, np.inf)
        self.ys = np.full(cap, np.inf)
        self.parents = np.full(cap, -1, dtype=np.int64)
        self.cost = np.zeros(cap)
        self.elen = np.zeros(cap)
        self.xs[0] = x
        self.ys[0] = y
        self.size = 1
        self.alive = 1
        self.free: list[int] = []
        self.children: list[list[int]] | None = [[]] if children else None
        self.nchild = np.zeros(cap, dtype=np.int64)

    def _grow(self) -> None:
        cap = self.xs.shape[0]
        extra = cap
        self.xs = np.concatenate([self.xs, np.full(extra, np.inf)])
        self.ys = np.concatenate([self.ys, np.full(extra, np.inf)])
        self.parents = np.concatenate([self.parents, np.full(extra, -1, dtype=np.int64)])
        self.cost = np.concatenate([self.cost, np.zeros(extra)])
        self.elen = np.concatenate([self.elen, np.zeros(extra)])
        self.nchild = np.concatenate([self.nchild, np.zeros(extra, dtype=np.int64)])

    def add(self, x: float, y: float, parent: int, elen: float) -> int:
        """Add a node below ``parent`` (edge length ``elen``); returns its slot."""
        if self.free:
            i = self.free.pop()
        else:
            if self.size >= self.xs.shape[0]:
                self._grow()
            i = self.size
            self.size += 1
            if self.children is not None:
                self.children.append([])
        self.xs[i] = x
        self.ys[i] = y
        self.parents[i] = parent
        self.elen[i] = elen
        self.cost[i] = self.cost[parent] + elen
        self.nchild[parent] += 1
        if self.children is not None:
            self.children[parent].append(i)
        self.alive += 1
        return i

    def remove_leaf(self, i: int) -> None:
        """Free the slot of the childless node ``i`` (needs ``children``)."""
        assert self.children is not None and not self.children[i] and i != 0
        p = int(self.parents[i])
        self.children[p].remove(i)
        self.nchild[p] -= 1
        self.xs[i] = np.inf
        self.ys[i] = np.inf
        self.parents[i] = -1
        self.free.append(i)
        self.alive -= 1

    def reparent(self, i: int, parent: int, elen: float) -> None:
        """Move node ``i`` below ``parent`` and update the cost of ``i`` and every descendant
        (recomputed as ``cost[parent] + elen``, so costs stay exact sums along each path)."""
        assert self.children is not None
        old = int(self.parents[i])
        self.children[old].remove(i)
        self.children[parent].append(i)
        self.nchild[old] -= 1
        self.nchild[parent] += 1
        self.parents[i] = parent
        self.elen[i] = elen
        cost, el, par, ch = self.cost, self.elen, self.parents, self.children
        cost[i] = cost[parent] + elen
        stack = list(ch[i])
        while stack:
            c = stack.pop()
            cost[c] = cost[par[c]] + el[c]
            stack.extend(ch[c])

    def dist2(self, x: float, y: float) -> FloatArray:
        """Squared distances ``(size,)`` from ``(x, y)`` to every slot (``inf`` for free ones)."""
        dx = self.xs[: self.size] - x
        dy = self.ys[: self.size] - y
        return dx * dx + dy * dy

    def path(self, node: int) -> list[int]:
        """Slots from the root to ``node``."""
        chain = [node]
        par = self.parents
        while par[node] >= 0:
            node = int(par[node])
            chain.append(node)
        return chain[::-1]

    def points(self, nodes: list[int]) -> FloatArray:
        idx = np.asarray(nodes, dtype=np.int64)
        return np.column_stack([self.xs[idx], self.ys[idx]])

    def segments(self, nodes: list[int]) -> FloatArray:
        """The route through ``nodes`` as straight cubics ``(len - 1, 4, 2)``."""
        pts = self.points(nodes)
        return bezier.straight(pts[:-1], pts[1:])

    def to_tree(self) -> Tree:
        """The live nodes as a :class:`Tree` (free slots dropped, parents renumbered), edges as
        straight cubics (NaN for the root)."""
        n = self.size
        live = np.flatnonzero(np.isfinite(self.xs[:n]))
        remap = np.full(n, -1, dtype=np.int64)
        remap[live] = np.arange(live.shape[0])
        nodes = np.column_stack([self.xs[live], self.ys[live]])
        par = self.parents[live]
        parents = np.where(par >= 0, remap[np.maximum(par, 0)], -1)
        edges = np.full((live.shape[0], 4, 2), np.nan)
        has = parents >= 0
        edges[has] = bezier.straight(nodes[parents[has]], nodes[has])
        return Tree(nodes, parents, edges)


def steer(x0: float, y0: float, x1: float, y1: float, dist: float, step: float
          ) -> tuple[float, float]:
    """The point at most ``step`` from ``(x0, y0)`` towards ``(x1, y1)`` (``dist`` apart)."""
    if dist > step:
        f = step / dist
        return x0 + (x1 - x0) * f, y0 + (y1 - y0) * f
    return x1, y1


def uniform_sampler(problem: Problem, goal_bias: float) -> Sampler:
    """Uniform samples in the map; the goal itself with probability ``goal_bias``."""
    lo = problem.world.lo
    size = problem.world.hi - problem.world.lo
    goal = problem.goal

    def draw(gen: np.random.Generator, k: int) -> FloatArray:
        u = gen.random((k, 3))
        pts = lo + u[:, :2] * size
        if goal_bias > 0.0:
            pts[u[:, 2] < goal_bias] = goal
        return pts

    return draw


@dataclass
class RRTRun:
    """What :func:`grow_rrt` leaves: the tree, the best route (slots) and the counts."""

    tree: StraightTree
    route: list[int] | None
    length: float
    iterations: int
    tree_ns: int
    rejections: dict[str, int]
    stats: dict[str, object] = field(default_factory=dict)


def grow_rrt(
    problem: Problem,
    budget: Budget,
    gen: np.random.Generator,
    lines: LineChecker,
    *,
    step: float,
    sampler: Sampler,
    t_start: int,
) -> RRTRun:
    """RRT with straight edges and exact edge checks.

    Per iteration: sample ``x_rand`` (``sampler``); skip it if it is already a node; nearest node
    ``x_near``; ``x_new`` = :func:`steer` by ``step``; accept the edge if it stays in the map and
    touches no obstacle; if ``|x_new - goal| < step`` and that straight edge is free too, the
    goal joins the tree. With ``budget.stop_at_first`` the first route is returned, otherwise
    the search goes on to the end of the budget and the shortest route found is kept (each
    connection adds another goal node).
    """
    gx, gy = float(problem.goal[0]), float(problem.goal[1])
    tree = StraightTree(float(problem.start[0]), float(problem.start[1]),
                        capacity=min((budget.max_iter or 1024) + 2, 1 << 16))
    code_fn, args = lines.kernel()
    bounds, rects, circles, geo, gidx = args
    max_iter = budget.max_iter
    deadline = None if budget.time_limit_s is None else t_start + int(budget.time_limit_s * 1e9)
    perf = time.perf_counter_ns
    rej = {"duplicate": 0, "out_of_map": 0, "collision": 0}
    goal_rej = {"out_of_map": 0, "collision": 0}
    goal_attempts = expansions = 0
    best: list[int] | None = None
    best_len = math.inf
    pts = np.empty((0, 2))
    it = 0
    t0 = perf()
    while True:
        if max_iter is not None and it >= max_iter:
            break
        if deadline is not None and perf() >= deadline:
            break
        row = it % CHUNK
        if row == 0:
            pts = sampler(gen, CHUNK)
        rx = float(pts[row, 0])
        ry = float(pts[row, 1])
        it += 1
        d2 = tree.dist2(rx, ry)
        j = int(d2.argmin())
        dmin2 = float(d2[j])
        if dmin2 == 0.0:
            rej["duplicate"] += 1
            continue
        x0 = float(tree.xs[j])
        y0 = float(tree.ys[j])
        dist = math.sqrt(dmin2)
        nx, ny = steer(x0, y0, rx, ry, dist, step)
        code = code_fn(x0, y0, nx, ny, bounds, rects, circles, geo, gidx)
        if code != OK:
            rej[REASONS[code]] += 1
            continue
        new = tree.add(nx, ny, j, math.hypot(nx - x0, ny - y0))
        expansions += 1
        gd = math.hypot(gx - nx, gy - ny)
        if gd >= step:
            continue
        goal_attempts += 1
        if gd == 0.0:
            reached = new
        else:
            gcode = code_fn(nx, ny, gx, gy, bounds, rects, circles, geo, gidx)
            if gcode != OK:
                goal_rej[REASONS[gcode]] += 1
                continue
            reached = tree.add(gx, gy, new, gd)
        length = float(tree.cost[reached])
        if length < best_len:
            best_len = length
            best = tree.path(reached)
        if budget.stop_at_first:
            break
    tree_ns = perf() - t0
    return RRTRun(
        tree=tree, route=best, length=best_len, iterations=it, tree_ns=tree_ns,
        rejections=rej,
        stats={"goal_attempts": goal_attempts, "goal_rejections": goal_rej,
               "expansions": expansions, "goal_connections": tree.alive - 1 - expansions},
    )


def refuse_headings(problem: Problem, planner: str) -> None:
    """Straight-edge planners cannot leave or arrive with a prescribed heading (or curvature):
    refuse one."""
    for key in ("start_heading", "goal_heading"):
        value = getattr(problem, key)
        if value is not None:
            raise OptionError(key, value, f"{planner} cannot honour a heading (its edges are "
                                          f"straight lines or unconstrained curves); leave it "
                                          f"unset or use g2-bezier-rrt")


@dataclass(frozen=True, eq=False)
class StraightSetup:
    """What a straight-edge planner prepares before its clock starts (:func:`straight_setup`)."""

    budget: Budget
    gen: np.random.Generator
    record: dict[str, Any]
    """The planner's options as a dict (for the result)."""
    lines: LineChecker
    t_start: int
    """``perf_counter_ns`` when the clock started."""
    early: PlanResult | None
    """The result to return at once when the start or the goal is invalid, else ``None``."""


def straight_setup(name: str, options: Any, problem: Problem, budget: Budget | None,
                   rng: int | np.random.Generator | np.random.SeedSequence | None
                   ) -> StraightSetup:
    """The common start of a straight-edge planner's ``solve``: refuse headings, default the
    budget, normalise the randomness, build the line checker (kernels loaded outside the
    timing), start the clock, check start and goal. Set-up of the planner's own that must stay
    outside the timing goes before the call."""
    refuse_headings(problem, name)
    budget = budget or Budget()
    gen = normalize_rng(rng)
    record: dict[str, Any] = asdict(options)
    lines = LineChecker(problem.world)
    t_start = time.perf_counter_ns()
    bad = endpoint_status(problem)
    early = None if bad is None else empty_result(name, bad[0], bad[1], t_start, record)
    return StraightSetup(budget, gen, record, lines, t_start, early)
