r"""``rrt-star``: RRT* (Karaman & Frazzoli, IJRR 2011), straight edges, exact edge checks.

Per iteration, after RRT's sample / nearest / steer and an exact check of ``x_nearest -> x_new``:

1. **near set**: the nodes within

   .. math::  r_n = \min\left(\gamma \left(\frac{\log n}{n}\right)^{1/2},\ d_{max}\right)

   of ``x_new`` (``n`` nodes in the tree, ``d = 2``), plus ``x_nearest``;
2. **choose parent**: the near node minimising ``cost(x) + |x - x_new|`` whose straight edge to
   ``x_new`` is free (every near edge is checked once, exactly, and the answer reused below:
   segments are symmetric);
3. **rewire**: every near node ``x`` with ``cost(x_new) + |x_new - x| < cost(x)`` and a free
   edge gets ``x_new`` as parent; the costs of all its descendants are updated (recomputed down
   the subtree as ``cost(parent) + edge``, so costs stay exact sums along each path);
4. **goal**: the goal is one node of the tree. When ``|x_new - goal| < d_max`` and the edge is
   free, the goal joins the tree below ``x_new`` or, if already there, is re-parented to
   ``x_new`` when that is shorter; it also takes part in rewiring like any node.

Costs never increase, so for one seed the route with a larger iteration budget is never longer
than with a smaller one (the random stream does not depend on the budget).

``gamma`` default: the paper's bound for asymptotic optimality, ``d = 2``,

.. math::  \gamma^* = 2 (1 + 1/d)^{1/d} \left(\frac{\mu(X_{free})}{\zeta_d}\right)^{1/d}
           = 2 \sqrt{3/2}\ \sqrt{\mu(X_{free}) / \pi},

with ``zeta_2 = pi`` the unit disc's area and ``mu(X_free)`` bounded above by the map's area (so
the default is at least the bound; 138.2 m on a 100 m x 100 m map, where ``r_n`` falls below
``d_max = 20 m`` once ``n`` exceeds about 300 nodes).

**Budget**: honoured as documented in :class:`~flypath.planners.Budget`. With
``stop_at_first=True`` (the default Budget) RRT* returns at the moment the goal first joins the
tree — its route is then an RRT route improved only by the choose-parent and rewiring done so
far. An optimising planner is meant to run with ``stop_at_first=False``: it then uses the whole
iteration or time budget and returns the best route at the end; benchmarks of ``rrt-star`` and
``rrt-star-fn`` should pass ``stop_at_first=False``. Measured on medium (50 seeds): first route
142.6 +- 13.7 m in 1.1 ms (median; the paper's row: 138.7 +- 19.0 m, 6.7 ms); whole budget of
1000 iterations 117.2 +- 0.5 m in 21 ms, of 5000 iterations 116.6 +- 0.1 m in 145 ms (OMPL's
RRT* converges to about 116.5 m there).

Straight edges cannot honour ``start_heading`` / ``goal_heading`` (OptionError). All time is
tree time (``bezier_ms = 0``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from flypath.checking import OK, REASONS
from flypath.checking.lines import LineChecker
from flypath.planners._rrt_core import (
    CHUNK,
    StraightTree,
    check_positive,
    check_probability,
    no_route_message,
    steer,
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

__all__ = ["RRTStarOptions", "RRTStar", "default_gamma", "grow_rrt_star", "StarRun", "solve_star"]


def default_gamma(problem: Problem) -> float:
    """``2 (1 + 1/2)^(1/2) (mu / pi)^(1/2)`` with ``mu`` the map's area (>= the free area)."""
    area = float(np.prod(problem.world.hi - problem.world.lo))
    return 2.0 * math.sqrt(1.5) * math.sqrt(area / math.pi)


@dataclass(frozen=True)
class RRTStarOptions:
    """Options of ``rrt-star``.

    Attributes
    ----------
    step : float
        ``d_max`` (m): the longest steering step and the largest rewiring radius (20 m).
    goal_bias : float
        Probability of sampling the goal (default 0, as ``rrt``).
    gamma : float or None
        Rewiring-radius constant (m); ``None``: the optimality bound of the map, see the module
        docstring.
    """

    step: float = 20.0
    goal_bias: float = 0.0
    gamma: float | None = None

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_probability("goal_bias", self.goal_bias)
        if self.gamma is not None:
            check_positive("gamma", self.gamma, "m")


@dataclass
class StarRun:
    tree: StraightTree
    goal: int
    """Slot of the goal node, -1 when it never joined."""
    iterations: int
    tree_ns: int
    rejections: dict[str, int]
    stats: dict[str, object] = field(default_factory=dict)


def grow_rrt_star(
    problem: Problem,
    budget: Budget,
    gen: np.random.Generator,
    lines: LineChecker,
    *,
    step: float,
    goal_bias: float,
    gamma: float,
    t_start: int,
    node_limit: int | None = None,
) -> StarRun:
    """The RRT* loop (module docstring); with ``node_limit`` the RRT*FN removal (see
    :mod:`flypath.planners.rrt_star_fn`): once the tree holds more than ``node_limit`` nodes,
    a random childless node that is neither the root, ``x_new`` nor on the current best route
    is removed after each insertion, and its slot reused."""
    gx, gy = float(problem.goal[0]), float(problem.goal[1])
    max_iter = budget.max_iter
    if node_limit is not None:
        cap = node_limit + 2
    else:
        cap = min((max_iter or 1024) + 2, 1 << 16)
    tree = StraightTree(float(problem.start[0]), float(problem.start[1]), capacity=cap,
                        children=True)
    code_fn, (bounds, rects, circles, geo, gidx) = lines.kernel()
    sampler = uniform_sampler(problem, goal_bias)
    deadline = None if budget.time_limit_s is None else t_start + int(budget.time_limit_s * 1e9)
    perf = time.perf_counter_ns
    rej = {"duplicate": 0, "out_of_map": 0, "collision": 0}
    goal_rej = {"out_of_map": 0, "collision": 0}
    goal_attempts = expansions = rewires = goal_rewires = removed = over_limit = 0
    goal = -1
    pts = np.empty((0, 2))
    picks = np.empty(0)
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
            if node_limit is not None:
                picks = gen.random(CHUNK)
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
        nx, ny = steer(x0, y0, rx, ry, math.sqrt(dmin2), step)
        code = code_fn(x0, y0, nx, ny, bounds, rects, circles, geo, gidx)
        if code != OK:
            rej[REASONS[code]] += 1
            continue
        # near set (always holding x_nearest) and one exact check per near edge
        n = tree.alive
        radius = min(gamma * math.sqrt(math.log(n) / n), step) if n > 1 else step
        r2 = radius * radius
        dn2 = tree.dist2(nx, ny)
        if float(dn2.min()) == 0.0:  # x_new coincides with a node
            rej["duplicate"] += 1
            continue
        near = np.flatnonzero(dn2 <= r2)
        if dn2[j] > r2:
            near = np.append(near, j)
        codes = lines.codes_from(nx, ny, tree.xs, tree.ys, near)
        dist = np.sqrt(dn2[near])
        through = tree.cost[near] + dist
        through[codes != OK] = np.inf
        k = int(through.argmin())
        parent = int(near[k])
        new = tree.add(nx, ny, parent, math.hypot(nx - float(tree.xs[parent]),
                                                  ny - float(tree.ys[parent])))
        c_new = float(tree.cost[new])
        expansions += 1
        # rewire
        better = np.flatnonzero((codes == OK) & (c_new + dist < tree.cost[near]))
        for kk in better.tolist():
            i = int(near[kk])
            if i == parent:
                continue
            el = math.hypot(float(tree.xs[i]) - nx, float(tree.ys[i]) - ny)
            if c_new + el < float(tree.cost[i]):
                tree.reparent(i, new, el)
                rewires += 1
        # goal
        gd = math.hypot(gx - nx, gy - ny)
        if gd == 0.0:
            goal = new  # x_new is the goal (it was not a node yet: duplicates are skipped)
        elif gd < step:
            goal_attempts += 1
            if goal < 0:
                gcode = code_fn(nx, ny, gx, gy, bounds, rects, circles, geo, gidx)
                if gcode == OK:
                    goal = tree.add(gx, gy, new, gd)
                else:
                    goal_rej[REASONS[gcode]] += 1
            elif c_new + gd < float(tree.cost[goal]):
                gcode = code_fn(nx, ny, gx, gy, bounds, rects, circles, geo, gidx)
                if gcode == OK:
                    tree.reparent(goal, new, gd)
                    goal_rewires += 1
                else:
                    goal_rej[REASONS[gcode]] += 1
        # RRT*FN: hold the node budget
        if node_limit is not None:
            while tree.alive > node_limit:
                victim = _removable(tree, goal, new, float(picks[row]))
                if victim < 0:
                    over_limit += 1
                    break
                tree.remove_leaf(victim)
                removed += 1
        if goal >= 0 and budget.stop_at_first:
            break
    tree_ns = perf() - t0
    stats: dict[str, object] = {
        "expansions": expansions,
        "goal_attempts": goal_attempts,
        "goal_rejections": goal_rej,
        "rewires": rewires,
        "goal_rewires": goal_rewires,
        "gamma": gamma,
        "final_radius": (min(gamma * math.sqrt(math.log(tree.alive) / tree.alive), step)
                         if tree.alive > 1 else step),
    }
    if node_limit is not None:
        stats["removed"] = removed
        stats["over_limit"] = over_limit
    return StarRun(tree=tree, goal=goal, iterations=it, tree_ns=tree_ns, rejections=rej,
                   stats=stats)


def _removable(tree: StraightTree, goal: int, new: int, u: float) -> int:
    """A random childless node that is not the root, ``new`` or on the route to ``goal``
    (``u`` uniform in [0, 1) picks it); ``new`` itself when nothing else qualifies and it is
    childless and off the route; -1 when no node can go."""
    n = tree.size
    mask = (tree.nchild[:n] == 0) & np.isfinite(tree.xs[:n])
    mask[0] = False
    on_route: set[int] = set()
    if goal >= 0:
        on_route = set(tree.path(goal))
        mask[list(on_route)] = False
    mask[new] = False
    cands = np.flatnonzero(mask)
    if cands.shape[0]:
        return int(cands[min(int(u * cands.shape[0]), cands.shape[0] - 1)])
    if tree.nchild[new] == 0 and new not in on_route:
        return new
    return -1


@register_planner("rrt-star", "RRT* (Karaman & Frazzoli 2011): choose-parent and rewiring "
                  "within min(gamma (log n / n)^(1/2), d_max)", RRTStarOptions)
class RRTStar:
    """RRT*. See the module docstring."""

    name = "rrt-star"
    anytime = True
    """Improves its route over the whole budget: ``flypath plan`` and ``flypath bench`` give it
    ``Budget(stop_at_first=False)``."""

    def __init__(self, options: RRTStarOptions | None = None) -> None:
        self.options = options or RRTStarOptions()

    def solve(
        self,
        problem: Problem,
        *,
        budget: Budget | None = None,
        rng: int | np.random.Generator | np.random.SeedSequence | None = None,
    ) -> PlanResult:
        return solve_star(self.name, self.options, None, problem, budget, rng)


class StarOptions(Protocol):
    """What :func:`solve_star` reads from an options object."""

    @property
    def step(self) -> float: ...
    @property
    def goal_bias(self) -> float: ...
    @property
    def gamma(self) -> float | None: ...


def solve_star(
    name: str,
    opts: StarOptions,
    node_limit: int | None,
    problem: Problem,
    budget: Budget | None,
    rng: int | np.random.Generator | np.random.SeedSequence | None,
) -> PlanResult:
    """Shared ``solve`` of ``rrt-star`` and ``rrt-star-fn``."""
    gamma = float(opts.gamma) if opts.gamma is not None else default_gamma(problem)
    s = straight_setup(name, opts, problem, budget, rng)
    if s.early is not None:
        return s.early
    budget, gen, record, lines, t_start = s.budget, s.gen, s.record, s.lines, s.t_start
    run = grow_rrt_star(problem, budget, gen, lines, step=float(opts.step),
                        goal_bias=float(opts.goal_bias), gamma=gamma, t_start=t_start,
                        node_limit=node_limit)
    total = (time.perf_counter_ns() - t_start) * 1e-6
    tree = run.tree
    if run.goal < 0:
        segments = np.zeros((0, 4, 2))
        status = PlanStatus.NO_PATH
        message = no_route_message(budget, run.iterations, run.rejections, tree.alive,
                                   int(run.stats["goal_attempts"]))  # type: ignore[call-overload]
    else:
        route = tree.path(run.goal)
        segments = tree.segments(route)
        status = PlanStatus.SOLVED
        message = (f"route of {len(segments)} segments, {float(tree.cost[run.goal]):.1f} m, "
                   f"after {run.iterations} iterations ({tree.alive} nodes)")
    return PlanResult(
        status=status,
        planner=name,
        segments=segments,
        timing=Timing(total, run.tree_ns * 1e-6, 0.0),
        iterations=run.iterations,
        tree=tree.to_tree(),
        rejections=run.rejections,
        stats=run.stats,
        options=record,
        message=message,
    )

