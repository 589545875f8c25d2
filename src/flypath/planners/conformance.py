"""The conformance check a planner must pass to join the registry (in the manner of
scikit-learn's ``check_estimator``): the interface, the statuses, the budget, reproducibility,
and every promise its :class:`~flypath.planners.Capabilities` make, each checked on small scenes
on exact geometry.

    >>> from flypath.planners import check_planner
    >>> report = check_planner("rrt")
    >>> report.ok, len(report.passed) == len(CHECKS)
    (True, True)

:func:`check_planner` returns a :class:`ConformanceReport`; ``raise_on_failure=True`` (the
default for tests) raises :class:`ConformanceError` listing every failed check instead. A new
planner is written against :class:`~flypath.planners.Planner`, registered with
:func:`~flypath.planners.register_planner` and its capabilities, and checked with::

    check_planner("my-planner", raise_on_failure=True)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flypath.checking import SegmentChecker, verify_path
from flypath.errors import FlypathError, OptionError
from flypath.geometry import bezier
from flypath.metrics import g2_excess, path_metrics
from flypath.planners.base import (
    PLANNERS,
    Budget,
    Capabilities,
    PlanResult,
    PlanStatus,
    Problem,
    make_planner,
)
from flypath.world.obstacles import Circle, Rect, World

__all__ = ["check_planner", "ConformanceReport", "ConformanceError", "CHECKS"]

JOINT_TOL = 1e-9
"""Largest heading (rad) and curvature (1/m) jump a ``g2`` planner may leave at a joint, or the
joint's double-precision resolution where that is coarser (:func:`flypath.metrics.g2_excess`)."""


class ConformanceError(FlypathError, AssertionError):
    """A planner failed its conformance check; the message lists every failed check."""


@dataclass
class ConformanceReport:
    planner: str
    options: dict[str, Any]
    passed: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)
    """``(check, what went wrong)``."""

    @property
    def ok(self) -> bool:
        return not self.failed

    def __str__(self) -> str:
        head = f"{self.planner} {self.options or ''}: {len(self.passed)} checks passed"
        if self.ok:
            return head
        return head + f", {len(self.failed)} failed:\n" + "\n".join(
            f"  {name}: {why}" for name, why in self.failed)


# -- scenes -----------------------------------------------------------------------------------


def open_problem(**kw: Any) -> Problem:
    """A 60 m map with two boxes and a disc between start and goal: every planner solves it."""
    world = World.from_obstacles([0, 0], [60, 60], [Rect((18, 10), (26, 34)),
                                                    Rect((34, 26), (42, 50)),
                                                    Circle((30, 8), 3.0)])
    return Problem(world, start=np.array([6.0, 6.0]), goal=np.array([54.0, 54.0]), **kw)


def walled_problem() -> Problem:
    """The goal inside a closed box of walls: no route exists."""
    walls: list[Rect | Circle] = [Rect((60, 60), (80, 62)), Rect((60, 78), (80, 80)),
                                  Rect((60, 60), (62, 80)), Rect((78, 60), (80, 80))]
    return Problem(World.from_obstacles([0, 0], [100, 100], walls),
                   start=np.array([10.0, 10.0]), goal=np.array([70.0, 70.0]))


# -- the checks -------------------------------------------------------------------------------

Check = Callable[["_Context"], None]


@dataclass
class _Context:
    name: str
    options: dict[str, Any]
    caps: Capabilities
    budget: int
    seeds: tuple[int, ...]

    def planner(self) -> Any:
        return make_planner(self.name, **self.options)

    def solve(self, problem: Problem, budget: Budget | None = None, seed: int = 0
              ) -> PlanResult:
        return self.planner().solve(problem, budget=budget or Budget(self.budget), rng=seed)


def _expect(cond: bool, message: str) -> None:
    if not cond:
        raise AssertionError(message)


def check_registration(ctx: _Context) -> None:
    """Registered under its name, with a summary, a frozen options dataclass whose every
    field has a default, and unknown options named."""
    info = PLANNERS[ctx.name]
    planner = ctx.planner()
    _expect(getattr(planner, "name", None) == ctx.name, f"planner.name is {planner.name!r}")
    _expect(bool(info.summary.strip()), "empty summary")
    _expect(dataclasses.is_dataclass(info.options_type), "options are not a dataclass")
    params = info.options_type.__dataclass_params__  # type: ignore[attr-defined]
    _expect(params.frozen, "options dataclass is not frozen")
    _expect(all(f.default is not dataclasses.MISSING
                or f.default_factory is not dataclasses.MISSING
                for f in dataclasses.fields(info.options_type)), "an option has no default")
    _expect(isinstance(getattr(planner, "capabilities", None), Capabilities),
            "planner.capabilities is not a Capabilities")
    try:
        make_planner(ctx.name, no_such_option=1)
    except OptionError as exc:
        _expect("no_such_option" in str(exc), f"unknown option not named: {exc}")
    else:
        raise AssertionError("an unknown option was accepted")


def check_result(ctx: _Context) -> None:
    """A :class:`PlanResult` naming the planner, with its options, timings that add up, and
    (for one of the seeds at least) a route that starts at the start, ends at the goal and is
    joined."""
    problem = open_problem()
    for seed in ctx.seeds:
        res = ctx.solve(problem, seed=seed)
        if res.success:
            break
    _expect(isinstance(res, PlanResult), f"solve returned {type(res).__name__}")
    _expect(res.planner == ctx.name, f"result names planner {res.planner!r}")
    _expect(res.options == dataclasses.asdict(ctx.planner().options),
            "result options are not the planner's options")
    t = res.timing
    _expect(min(t.total_ms, t.tree_ms, t.bezier_ms) >= 0.0, f"negative timing {t}")
    _expect(t.tree_ms + t.bezier_ms <= t.total_ms * 1.05 + 0.05, f"timing parts exceed total {t}")
    _expect(res.success, f"no route on the open problem for seeds {ctx.seeds}: {res.message}")
    segs = res.segments
    _expect(segs.ndim == 3 and segs.shape[1:] == (4, 2), f"segments of shape {segs.shape}")
    _expect(np.allclose(segs[0, 0], problem.start) and np.allclose(segs[-1, 3], problem.goal),
            "route does not run from start to goal")
    _expect(np.allclose(segs[1:, 0], segs[:-1, 3]), "route segments are not joined")
    _expect(bool(res.message), "no message")


def check_statuses(ctx: _Context) -> None:
    """A start or goal in an obstacle or outside the map is a status, not an exception."""
    world = World.from_obstacles([0, 0], [100, 100], [Rect((40, 40), (60, 60))])
    for start, goal, status in (([50, 50], [90, 90], PlanStatus.INVALID_START),
                                ([10, 10], [50, 40], PlanStatus.INVALID_GOAL),
                                ([10, 10], [150, 40], PlanStatus.INVALID_GOAL)):
        res = ctx.solve(Problem(world, np.array(start, float), np.array(goal, float)))
        _expect(res.status is status, f"{start} -> {goal}: {res.status}, expected {status}")
        _expect(res.segments.shape == (0, 4, 2) and not res.success, "a route with a bad end")


def check_budget(ctx: _Context) -> None:
    """On an impossible problem it stops with no route within its iteration budget (all of
    it unless it is ``complete``) and within a time budget."""
    res = ctx.solve(walled_problem(), Budget(300))
    _expect(res.status is PlanStatus.NO_PATH, f"status {res.status} on an impossible problem")
    _expect(res.segments.shape == (0, 4, 2) and bool(res.message), "no-route result malformed")
    if ctx.caps.complete:
        _expect(0 < res.iterations <= 300, f"{res.iterations} iterations of 300")
    else:
        _expect(res.iterations == 300, f"{res.iterations} iterations of 300")
    timed = ctx.solve(walled_problem(), Budget(max_iter=None, time_limit_s=0.05))
    _expect(timed.status is PlanStatus.NO_PATH and timed.iterations > 0,
            f"time budget: {timed.status}, {timed.iterations} iterations")
    _expect(timed.timing.total_ms < 2000, f"a 0.05 s budget took {timed.timing.total_ms} ms")


def check_anytime(ctx: _Context) -> None:
    """An ``anytime`` planner uses its whole budget with ``stop_at_first=False`` and its route
    is then no longer than its first."""
    if not ctx.caps.anytime:
        return
    first = ctx.solve(open_problem(), Budget(400))
    whole = ctx.solve(open_problem(), Budget(400, stop_at_first=False))
    _expect(whole.iterations == 400, f"used {whole.iterations} of 400 iterations")
    _expect(first.success and whole.success, "no route on the open problem")
    _expect(float(bezier.arc_length(whole.segments).sum())
            <= float(bezier.arc_length(first.segments).sum()) + 1e-9,
            "the whole budget gave a longer route than the first")


def check_reproducible(ctx: _Context) -> None:
    """The same seed gives the same route (and tree); a ``deterministic`` planner gives the
    same route for every seed."""
    problem = open_problem()
    a, b = ctx.solve(problem, seed=4), ctx.solve(problem, seed=4)
    _expect(a.status == b.status and np.array_equal(a.segments, b.segments),
            "the same seed gave another route")
    if a.tree is not None:
        _expect(b.tree is not None and np.array_equal(a.tree.nodes, b.tree.nodes),
                "the same seed gave another tree")
    if ctx.caps.deterministic:
        c = ctx.solve(problem, seed=5)
        _expect(np.array_equal(a.segments, c.segments), "deterministic, but seeds differ")


def check_routes(ctx: _Context) -> None:
    """Every route keeps the promises of the capabilities: its own check passes at the
    samples (``sampled``) or on exact geometry (``exact``), curvature within ``kappa_max``
    where bounded, and the joints' continuity (``c1``, ``g2``)."""
    problem = open_problem()
    caps = ctx.caps
    checker = SegmentChecker(problem.world, samples=int(ctx.options.get("samples", 30)),
                             kappa_max=problem.kappa_max if caps.bounds_curvature else math.inf)
    for seed in ctx.seeds:
        res = ctx.solve(problem, seed=seed)
        if not res.success:
            continue
        segs = res.segments
        if caps.checks == "sampled":
            _expect(all(checker.segment_is_free(s) for s in segs),
                    f"seed {seed}: a segment fails the planner's own sampled check")
        if caps.checks == "exact" or caps.joints == "g2":
            v = verify_path(problem.world, segs)
            if caps.checks == "exact":
                _expect(v.ok, f"seed {seed}: route collides at {v.first_hit_point}")
            if caps.checks == "exact" and caps.bounds_curvature and caps.joints != "none":
                _expect(v.kappa_max <= problem.kappa_max * (1 + 1e-9),
                        f"seed {seed}: curvature {v.kappa_max} > {problem.kappa_max}")
        m = path_metrics(segs)
        if caps.joints == "c1":
            _expect(m.c1_jump < 1e-9 * max(1.0, float(np.abs(segs).max())),
                    f"seed {seed}: C1 jump {m.c1_jump}")
        if caps.joints == "g2":
            _expect(g2_excess(segs, JOINT_TOL) == 0.0,
                    f"seed {seed}: joint jumps kappa {m.kappa_jump}, heading "
                    f"{m.heading_jump_rad}")


def _solve_or_refusal(ctx: _Context, problem: Problem, key: str) -> PlanResult | None:
    """The result when the capability ``key`` is declared, None after checking the refusal
    otherwise."""
    allowed = getattr(ctx.caps, key)
    try:
        res = ctx.solve(problem, Budget(max(ctx.budget, 3000)), seed=1)
    except OptionError as exc:
        _expect(not allowed, f"{key} declared, but refused: {exc}")
        _expect(exc.option == key, f"{key} refused as {exc.option!r}")
        return None
    _expect(allowed, f"{key} not declared, but accepted (ignored?)")
    return res


def _angle(v: np.ndarray) -> float:
    return math.atan2(float(v[1]), float(v[0]))


def check_headings(ctx: _Context) -> None:
    """A declared start or goal heading is met; an undeclared one is refused with
    :class:`OptionError` naming it, never ignored. The same for a start curvature."""
    h0, h1, k0 = 0.6, 1.2, 0.2
    res = _solve_or_refusal(ctx, open_problem(start_heading=h0), "start_heading")
    if res is not None and res.success:
        seg = res.segments[0]
        lead = seg[1] - seg[0] if np.hypot(*(seg[1] - seg[0])) > 0 else seg[3] - seg[0]
        _expect(abs(_angle(lead) - h0) < 1e-9, f"leaves at {_angle(lead)}, not {h0}")
    res = _solve_or_refusal(ctx, open_problem(goal_heading=h1), "goal_heading")
    if res is not None and res.success:
        seg = res.segments[-1]
        tail = seg[3] - seg[2] if np.hypot(*(seg[3] - seg[2])) > 0 else seg[3] - seg[0]
        _expect(abs(_angle(tail) - h1) < 1e-9, f"arrives at {_angle(tail)}, not {h1}")
    if not ctx.caps.start_heading:
        return
    res = _solve_or_refusal(ctx, open_problem(start_heading=h0, start_curvature=k0),
                            "start_curvature")
    if res is not None and res.success:
        k = float(bezier.curvature(res.segments[0], [0.0], signed=True)[0])
        _expect(abs(k - k0) < 1e-9, f"starts with curvature {k}, not {k0}")


CHECKS: tuple[Check, ...] = (check_registration, check_result, check_statuses, check_budget,
                             check_anytime, check_reproducible, check_routes, check_headings)
"""Every check, in the order :func:`check_planner` runs them."""


def check_planner(name: str, *, options: dict[str, Any] | None = None, budget: int = 2000,
                  seeds: tuple[int, ...] = (0, 1, 2), raise_on_failure: bool = False
                  ) -> ConformanceReport:
    """Run :data:`CHECKS` on the registered planner ``name`` with ``options``.

    ``budget``: iterations per solve; ``seeds``: the runs whose routes are checked. Returns
    the report; with ``raise_on_failure`` a failed check raises :class:`ConformanceError`
    naming all of them.
    """
    opts = dict(options or {})
    PLANNERS[name]  # an unknown name is an OptionError naming the registered ones
    caps = make_planner(name, **opts).capabilities  # type: ignore[attr-defined]
    ctx = _Context(name, opts, caps, budget, tuple(seeds))
    report = ConformanceReport(name, opts)
    for check in CHECKS:
        try:
            check(ctx)
        except AssertionError as exc:
            report.failed.append((check.__name__, str(exc)))
        except Exception as exc:  # noqa: BLE001  a crash is a failed check too
            report.failed.append((check.__name__, f"{type(exc).__name__}: {exc}"))
        else:
            report.passed.append(check.__name__)
    if raise_on_failure and not report.ok:
        raise ConformanceError(str(report))
    return report
