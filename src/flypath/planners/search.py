"""The search loop every tree planner runs, and the budget clock that ends it.

:class:`BudgetClock` is the termination condition of a search (after OMPL's planner termination
conditions): an iteration count and a deadline from a :class:`~flypath.planners.Budget`, and the
first solution when the budget says ``stop_at_first``. Every planner asks it, tree planners
through :meth:`Search.grow` and the others (``flyable``'s search rounds) directly.

:class:`Search` is one call of a planner's ``solve``: the set-up every planner shares
(:func:`start_search`: capabilities honoured, default budget, the random generator, the clock
started, start and goal checked), the RRT loop (:meth:`Search.grow`), the rejection counts,
the split of time into tree building and curve building + checks, the best route so far and the
:class:`~flypath.planners.PlanResult`. A tree planner supplies the steps of one iteration::

    for u in clock.rows(draw):          # a row of random numbers per iteration
        candidate = propose(u)           # x_rand, nearest node(s), x_new        (tree time)
        edge = build(candidate, u)       # the edge into x_new, checked          (curve time)
        new = insert(candidate, edge)    # x_new joins the tree                  (tree time)
        connect(new, u)                  # the goal from x_new                   (curve time)

``propose``, ``build`` and ``insert`` return ``None`` (or ``-1``) to end the iteration there,
after counting why in :attr:`Search.rejections`. Straight-edge planners report all of it as tree
time (``curves=False``).
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.planners.base import (
    Budget,
    PlanResult,
    PlanStatus,
    Problem,
    Timing,
    Tree,
    empty_result,
    endpoint_status,
    no_route_message,
    normalize_rng,
    refuse_unsupported,
)

__all__ = ["CHUNK", "BudgetClock", "Corridor", "Search", "guided_block", "start_search",
           "uniform_block"]

CHUNK = 2048
"""Rows of random numbers drawn per block (vectorised). The block size never depends on the
budget, so a longer budget with the same seed continues the same run."""

SUB = 64
"""Rows turned into Python floats at a time (a divisor of :data:`CHUNK`)."""
Draw = Callable[[int], NDArray[np.float64]]
"""``draw(k) -> (k, w)`` rows of random numbers for ``k`` iterations."""


class BudgetClock:
    """When a search stops: after ``budget.max_iter`` iterations or at ``t_start +
    budget.time_limit_s`` (whichever comes first), and at the first route with
    ``budget.stop_at_first`` (the caller asks :attr:`stop_at_first`).

    ``iterations`` counts the iterations begun; ``t_start`` is a ``perf_counter_ns`` stamp.
    """

    __slots__ = ("max_iter", "deadline", "stop_at_first", "t_start", "iterations")

    def __init__(self, budget: Budget, t_start: int | None = None) -> None:
        self.t_start = time.perf_counter_ns() if t_start is None else t_start
        self.max_iter = budget.max_iter
        self.deadline = None if budget.time_limit_s is None else \
            self.t_start + int(budget.time_limit_s * 1e9)
        self.stop_at_first = budget.stop_at_first
        self.iterations = 0

    def expired(self) -> bool:
        """True once the iterations or the time are spent."""
        return ((self.max_iter is not None and self.iterations >= self.max_iter)
                or (self.deadline is not None and time.perf_counter_ns() >= self.deadline))

    def tick(self) -> None:
        """One more iteration begun."""
        self.iterations += 1

    def seconds_left(self) -> float | None:
        """Time left (s, at least 1 ms), or ``None`` without a time limit."""
        if self.deadline is None:
            return None
        return max(1e-3, (self.deadline - time.perf_counter_ns()) * 1e-9)

    def elapsed_ms(self) -> float:
        return (time.perf_counter_ns() - self.t_start) * 1e-6

    def rows(self, draw: Draw) -> Iterator[list[float]]:
        """One row of random numbers per iteration, as Python floats, until the budget is
        spent. ``draw`` makes :data:`CHUNK` rows at a time; they become floats :data:`SUB` rows
        at a time, so a short search does not pay for a whole block."""
        perf = time.perf_counter_ns
        max_iter, deadline = self.max_iter, self.deadline
        block = np.empty((0, 0))
        rows: list[list[float]] = []
        it = self.iterations
        while (max_iter is None or it < max_iter) and (deadline is None or perf() < deadline):
            row = it % CHUNK
            if row == 0:
                block = draw(CHUNK)
            if row % SUB == 0:
                rows = block[row : row + SUB].tolist()
            it += 1
            self.iterations = it
            yield rows[row % SUB]


def uniform_block(problem: Problem, goal_bias: float, width: int,
                  gen: np.random.Generator) -> Draw:
    """Rows of ``width >= 3`` uniforms in ``[0, 1)`` whose first two become a sample point:
    uniform in the map, or the goal itself where the third is below ``goal_bias``."""
    lo = problem.world.lo
    size = problem.world.hi - problem.world.lo
    goal = problem.goal

    def draw(k: int) -> NDArray[np.float64]:
        u = gen.random((k, width))
        pts = lo + u[:, :2] * size
        if goal_bias > 0.0:
            pts[u[:, 2] < goal_bias] = goal
        u[:, :2] = pts
        return u

    return draw


@dataclass(frozen=True, eq=False)
class Corridor:
    """A polyline ``(k, 2)`` to sample along (a guide path): its legs of positive length, their
    unit vectors and normals, and the cumulative arc length."""

    cum: NDArray[np.float64]
    starts: NDArray[np.float64]
    unit: NDArray[np.float64]
    normal: NDArray[np.float64]

    @classmethod
    def of(cls, path: NDArray[np.float64]) -> Corridor | None:
        """The corridor of ``path``; ``None`` for no path or one of zero length."""
        if path is None or path.shape[0] < 2:
            return None
        legs = np.diff(path, axis=0)
        leg_len = np.hypot(legs[:, 0], legs[:, 1])
        keep = leg_len > 0
        legs, leg_len, starts = legs[keep], leg_len[keep], path[:-1][keep]
        cum = np.concatenate([[0.0], np.cumsum(leg_len)])
        if float(cum[-1]) == 0.0:
            return None
        unit = legs / np.where(leg_len > 0, leg_len, 1.0)[:, None]
        return cls(cum, starts, unit, np.column_stack([-unit[:, 1], unit[:, 0]]))

    @property
    def length(self) -> float:
        return float(self.cum[-1])

    def at(self, s: float, offset: float) -> tuple[float, float, float, float]:
        """The point at arc length ``s`` (clipped to the polyline) moved ``offset`` m to the
        left, and the unit vector of its leg: ``(x, y, ux, uy)``."""
        s = min(max(s, 0.0), self.length)
        leg = min(max(bisect.bisect_right(self.cum_list, s) - 1, 0), len(self.cum_list) - 2)
        x0, y0, ux, uy = self.rows[leg]
        d = s - self.cum_list[leg]
        return x0 + ux * d - uy * offset, y0 + uy * d + ux * offset, ux, uy

    def locate(self, x: float, y: float) -> tuple[float, float]:
        """The arc length of the polyline's point nearest ``(x, y)``, and the distance to it."""
        d = np.array([x, y]) - self.starts
        leg_len = np.diff(self.cum)
        t = np.clip(d[:, 0] * self.unit[:, 0] + d[:, 1] * self.unit[:, 1], 0.0, leg_len)
        gap = np.hypot(d[:, 0] - t * self.unit[:, 0], d[:, 1] - t * self.unit[:, 1])
        k = int(np.argmin(gap))
        return float(self.cum[k] + t[k]), float(gap[k])

    @cached_property
    def cum_list(self) -> list[float]:
        return [float(c) for c in self.cum]

    @cached_property
    def rows(self) -> list[tuple[float, float, float, float]]:
        """Per leg ``(x0, y0, ux, uy)`` as Python floats (for :meth:`at`)."""
        return [tuple(r) for r in np.column_stack([self.starts, self.unit]).tolist()]

    def points(self, along: NDArray[np.float64], side: NDArray[np.float64], width: float
               ) -> NDArray[np.float64]:
        """Points at arc lengths ``along * length`` (``along`` in ``[0, 1)``), moved sideways
        by ``(side - 0.5) * width`` (``side`` in ``[0, 1)``)."""
        s = along * self.length
        leg = np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0,
                      self.starts.shape[0] - 1)
        return self.starts[leg] + self.unit[leg] * (s - self.cum[leg])[:, None] \
            + self.normal[leg] * ((side - 0.5) * width)[:, None]


def guided_block(problem: Problem, goal_bias: float, width: int, gen: np.random.Generator,
                 corridor: Corridor, prob: float, corridor_width: float) -> Draw:
    """:func:`uniform_block` whose sample point lies, with probability ``prob``, in the
    ``corridor_width`` m wide corridor along ``corridor`` (uniform in arc length and sideways,
    clipped to the map); three more uniforms per row decide it (the rows are ``width + 3``
    wide; the first ``width`` columns mean what they mean in :func:`uniform_block`)."""
    lo = problem.world.lo
    hi = problem.world.hi
    size = hi - lo
    goal = problem.goal

    def draw(k: int) -> NDArray[np.float64]:
        u = gen.random((k, width + 3))
        pts = lo + u[:, :2] * size
        guided = u[:, width] < prob
        pts[guided] = np.clip(corridor.points(u[guided, width + 1], u[guided, width + 2],
                                              corridor_width), lo, hi)
        if goal_bias > 0.0:
            pts[u[:, 2] < goal_bias] = goal
        u[:, :2] = pts
        return u

    return draw


@dataclass(eq=False)
class Search:
    """One ``solve`` call in progress (see the module docstring). Made by
    :func:`start_search`."""

    name: str
    problem: Problem
    budget: Budget
    gen: np.random.Generator
    record: dict[str, Any]
    """The planner's options as a dict (the result's ``options``)."""
    clock: BudgetClock
    early: PlanResult | None
    """The result to return at once (invalid start or goal), else ``None``."""
    curves: bool = True
    """False: curve-building time counts as tree time (straight-edge planners)."""
    rejections: dict[str, int] = field(default_factory=dict)
    goal_rejections: dict[str, int] = field(default_factory=dict)
    goal_attempts: int = 0
    expansions: int = 0
    ns: list[int] = field(default_factory=lambda: [0, 0])
    """Nanoseconds in tree building and in curve building + checks."""
    best_length: float = math.inf
    best: Any = None
    """What the planner keeps of its best route (a node, a route), with :attr:`best_length`."""

    @property
    def capacity(self) -> int:
        """A tree size that holds the whole iteration budget (or a start for a time budget)."""
        m = self.budget.max_iter
        return min(m + 2, 1 << 16) if m is not None else 1024

    def reject(self, reason: str) -> None:
        self.rejections[reason] += 1

    def offer(self, length: float, best: Any) -> None:
        """A route of ``length`` m (``best`` identifies it); kept when shorter than the best."""
        if length < self.best_length:
            self.best_length = length
            self.best = best

    def grow(self, draw: Draw, propose: Callable[[list[float]], Any],
             build: Callable[[Any, list[float]], Any], insert: Callable[[Any, Any], int],
             connect: Callable[[int, list[float]], bool]) -> None:
        """The RRT loop (LaValle 1998) with the planner's steps, timed by phase, until the
        budget is spent or, with ``stop_at_first``, ``connect`` reports a route."""
        perf = time.perf_counter_ns
        ns = self.ns
        stop = self.clock.stop_at_first
        if not self.curves:  # all of it is tree time: no timing by phase
            t0 = perf()
            for u in self.clock.rows(draw):
                cand = propose(u)
                if cand is None or build(cand, u) is None:
                    continue
                new = insert(cand, None)
                if new < 0:
                    continue
                self.expansions += 1
                if connect(new, u) and stop:
                    break
            ns[0] += perf() - t0
            return
        for u in self.clock.rows(draw):
            t0 = perf()
            cand = propose(u)
            t1 = perf()
            ns[0] += t1 - t0
            if cand is None:
                continue
            edge = build(cand, u)
            t2 = perf()
            ns[1] += t2 - t1
            if edge is None:
                continue
            new = insert(cand, edge)
            t3 = perf()
            ns[0] += t3 - t2
            if new < 0:
                continue
            self.expansions += 1
            found = connect(new, u)
            ns[1] += perf() - t3
            if found and stop:
                break

    def stats(self, **extra: Any) -> dict[str, Any]:
        """The counts every tree planner reports, with ``extra``."""
        return {"goal_attempts": self.goal_attempts, "goal_rejections": self.goal_rejections,
                "expansions": self.expansions, **extra}

    def result(self, segments: NDArray[np.float64] | None, *, tree: Tree | None, nodes: int,
               message: str = "", stats: Mapping[str, Any] | None = None,
               extra_ns: tuple[int, int] = (0, 0)) -> PlanResult:
        """The :class:`PlanResult`: solved with ``segments``, or no route (``None``) with the
        standard message naming the budget and the rejections. ``extra_ns`` adds time spent
        outside :meth:`grow` (tree, curve)."""
        total = self.clock.elapsed_ms()
        found = segments is not None and segments.shape[0] > 0
        if not found:
            message = no_route_message(self.budget, self.clock.iterations, self.rejections,
                                       nodes, self.goal_attempts)
        tree_ns = self.ns[0] + extra_ns[0]
        curve_ns = self.ns[1] + extra_ns[1]
        return PlanResult(
            status=PlanStatus.SOLVED if found else PlanStatus.NO_PATH, planner=self.name,
            segments=segments if found else np.zeros((0, 4, 2)),  # type: ignore[arg-type]
            timing=Timing(total, tree_ns * 1e-6, curve_ns * 1e-6),
            iterations=self.clock.iterations, tree=tree,
            rejections=self.rejections, stats=dict(stats or self.stats()),
            options=self.record, message=message)


def start_search(planner: Any, problem: Problem, budget: Budget | None,
                 rng: int | np.random.Generator | np.random.SeedSequence | None, *,
                 rejections: tuple[str, ...] = ("duplicate", "out_of_map", "collision",
                                                "curvature"),
                 goal_rejections: tuple[str, ...] = ("out_of_map", "collision", "curvature"),
                 curves: bool = True, reasons: Mapping[str, str] | None = None) -> Search:
    """The start every tree planner shares: refuse a heading or start curvature its
    capabilities exclude (``reasons`` say why, for the message), default budget, random
    generator, options record, the clock started (set-up that must stay outside the planning
    time goes before the call), start and goal checked (:attr:`Search.early`)."""
    refuse_unsupported(problem, planner, reasons)
    budget = budget or Budget()
    gen = normalize_rng(rng)
    record: dict[str, Any] = asdict(planner.options)
    clock = BudgetClock(budget)
    name = planner.name
    bad = endpoint_status(problem)
    early = None if bad is None else empty_result(name, bad[0], bad[1], clock.t_start, record)
    return Search(name, problem, budget, gen, record, clock, early, curves,
                  dict.fromkeys(rejections, 0), dict.fromkeys(goal_rejections, 0))
