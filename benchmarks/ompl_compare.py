"""OMPL's planners beside flypath's: same scenes, same seeds, one run, one independent check.

    pip install -e ".[ompl]"
    python benchmarks/ompl_compare.py --runs 20 --time-limit 0.5

writes ``docs/results/ompl/runs.csv``, ``summary.md`` and ``ompl-medium.png``.

What runs
    OMPL 2.x (its Python bindings, ``pip install ompl``): ``RRT``, ``RRTConnect``, ``RRTstar``
    and ``InformedRRTstar`` in the plane (``RealVectorStateSpace(2)``: polylines) and
    ``RRTstar`` on ``DubinsStateSpace(1 / kappa_max)`` (Dubins RRT*: straight lines and arcs
    of radius 1 / kappa_max; it leaves the start heading for the goal and may arrive with any
    of 16 headings, as flypath's planners, which are free at both ends here). OMPL's defaults
    everywhere (range, goal bias, rewiring), the path-length objective, ``--time-limit``
    seconds per run (of this process's CPU time by default, ``--clock cpu``, so that other jobs
    on a shared machine do not cut OMPL's search short); RRT and RRTConnect return their first
    route, the RRT* planners use the whole time (``runs.csv`` has when their first route came,
    ``first_cpu_ms``, and its length, ``first_length_m``). flypath: ``flyable``, ``g2-bezier-rrt``,
    ``bezier-rrt`` (C1 variant), ``rrt`` (first route) and ``rrt-star`` (whole budget), with
    the 5 000-iteration budget of ``flypath bench``. Seeds: ``run_seeds(0, runs)`` of
    ``flypath.benchmark.runner``, those of ``flypath bench --seed 0``; OMPL gets the same
    number through ``ompl.util.RNG.setSeed`` before each run (OMPL's RRT* runs to a clock, so
    its routes still vary a little with the machine's speed).

How OMPL checks collisions here
    With flypath's compiled exact line test (:class:`flypath.checking.lines.LineChecker`, the
    scene's bounds and safety margin): a state is valid when the zero-length segment at it is
    free; a straight motion (plane) when the segment is. A Dubins motion is cut into pieces of at
    most ``DUBINS_STEP_M`` of arc (``DubinsStateSpace.interpolate``) and every chord is tested
    against the obstacles grown by the chord's largest distance from its arc,
    ``step^2 kappa_max / 8`` (and the bounds shrunk by it): free chords then prove the arc free.
    Both are Python callbacks (OMPL's own C++ checkers do not know these obstacles), so OMPL's
    times include that call overhead.

The independent check (every route, both libraries)
    flypath routes: :func:`flypath.checking.verify_path` (2 000 points per cubic, exact
    obstacles). OMPL routes: the path's states (plane), or the Dubins path interpolated every
    ``VERIFY_STEP_M`` metres by OMPL, then :func:`verify_polyline`: every point and every
    straight leg between consecutive points against the exact obstacles (flypath's point test
    and its vectorised numpy segment test, not the compiled line kernel OMPL planned with; a
    Dubins arc lies within ``VERIFY_STEP_M^2 kappa_max / 8`` = 0.16 mm of its legs).
    Curvature: a polyline has a corner (infinite curvature) wherever it turns; a Dubins path's
    curvature, from the interpolated headings, is 0 or +-kappa_max and jumps at every join of a
    line and an arc.
    Lower bound: ``flypath shortest`` (:func:`flypath.world.shortest.lower_bound`).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from tqdm import tqdm

from flypath.benchmark.runner import run_seeds, stop_at_first_for
from flypath.benchmark.specs import parse_spec
from flypath.checking import OK, clearance, points_collide, verify_path
from flypath.checking.lines import LineChecker, segment_codes
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Budget, Problem
from flypath.world import Scenario, World, bundled_scenario
from flypath.world.shortest import lower_bound

SCENES = ["low", "medium", "high", "irregular"]
OMPL_PLANNERS = ["RRT", "RRTConnect", "RRTstar", "InformedRRTstar", "DubinsRRTstar"]
FLYPATH_PLANNERS = ["flyable", "g2-bezier-rrt", "bezier-rrt:continuity=c1", "rrt", "rrt-star"]
MAX_ITER = 5000
DUBINS_STEP_M = 0.5
"""Arc length (m) of one chord of a Dubins motion in OMPL's motion check."""
VERIFY_STEP_M = 0.05
"""Spacing (m) of the points a Dubins route is verified at."""
G2_TOL = 1e-6
"""A route is G2 when no joint turns and no curvature jumps by more than this (rad, 1/m)."""

Float = NDArray[np.float64]


# ------------------------------------------------------------- flypath-side checks (no OMPL)

@dataclass(frozen=True)
class PolylineCheck:
    """The independent exact check of a polyline (its points and its straight legs)."""

    collides: bool
    min_clearance_m: float
    length_m: float
    max_turn_rad: float
    """Largest heading change at a vertex (a polyline's corner: infinite curvature)."""


def verify_polyline(world: World, pts: ArrayLike) -> PolylineCheck:
    """Check the polyline ``pts`` ``(n, 2)`` on exact geometry: every point
    (:func:`~flypath.checking.points_collide`) and every leg ``pts[i] -> pts[i + 1]``
    (:func:`~flypath.checking.lines.segment_codes`, exact for straight segments), with the
    world's bounds and safety margin."""
    p = np.asarray(pts, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"expected a polyline of shape (n >= 2, 2), got {p.shape}")
    legs = np.diff(p, axis=0)
    keep = np.concatenate([[True], np.hypot(legs[:, 0], legs[:, 1]) > 0.0])
    p = p[keep]  # repeated points carry no heading
    bad = bool(points_collide(world, p).any())
    if p.shape[0] >= 2:
        bad |= bool((segment_codes(world, p[:-1], p[1:]) != OK).any())
    d = np.diff(p, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading)))) if heading.size > 1 else np.zeros(1)
    return PolylineCheck(
        collides=bad,
        min_clearance_m=float(clearance(world, p).min()),
        length_m=float(np.hypot(d[:, 0], d[:, 1]).sum()),
        max_turn_rad=float(turn.max(initial=0.0)),
    )


def heading_curvature(pts: ArrayLike, yaw: ArrayLike) -> tuple[float, float]:
    """``(largest |curvature|, largest curvature jump)`` (1/m) of a curve given by points and
    headings closely spaced along it: the curvature of each step is its heading change over its
    chord; a jump is the change over one or two steps (a step that straddles a join of a line
    and an arc takes an in-between value)."""
    p = np.asarray(pts, dtype=float)
    h = np.asarray(yaw, dtype=float)
    ds = np.hypot(*np.diff(p, axis=0).T)
    dh = np.angle(np.exp(1j * np.diff(h)))
    step = ds > 1e-9
    k = dh[step] / ds[step]
    if k.size == 0:
        return 0.0, 0.0
    jump = 0.0
    for lag in (1, 2):
        if k.size > lag:
            jump = max(jump, float(np.abs(k[lag:] - k[:-lag]).max()))
    return float(np.abs(k).max()), jump


# ------------------------------------------------------------------------------------ scenes

@dataclass
class Scene:
    name: str
    scenario: Scenario
    problem: Problem
    bound_m: float
    lines: LineChecker
    """Exact line checks on the planning world (bounds and margin)."""
    dubins_lines: LineChecker
    """The same on the world grown by the chord-to-arc distance of a Dubins step."""
    dubins_sag_m: float


def load_scene(name: str) -> Scene:
    scenario = bundled_scenario(name)
    problem = Problem.from_scenario(scenario)
    w = problem.world
    bound = lower_bound(w.obstacles, problem.start, problem.goal, w.lo, w.hi,
                        margin=w.margin)[0]
    sag = DUBINS_STEP_M**2 * problem.kappa_max / 8.0
    return Scene(name, scenario, problem, float(bound), LineChecker(w),
                 LineChecker(w.inflated(sag)), sag)


# ------------------------------------------------------------------------------------- OMPL

def _import_ompl() -> tuple[Any, Any, Any]:
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - the extra is optional
        raise SystemExit("this comparison needs OMPL's Python bindings: "
                         "pip install -e \".[ompl]\" (or pip install ompl)") from exc
    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    return ob, og, ou


def _ompl_setup(ob: Any, scene: Scene, dubins: bool) -> tuple[Any, Any]:
    """SpaceInformation and ProblemDefinition for one run (fresh every run)."""
    w, prob = scene.problem.world, scene.problem
    bounds = ob.RealVectorBounds(2)
    for i in range(2):
        bounds.setLow(i, float(w.lo[i]))
        bounds.setHigh(i, float(w.hi[i]))
    if dubins:
        space = ob.DubinsStateSpace(1.0 / prob.kappa_max)
    else:
        space = ob.RealVectorStateSpace(2)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    fn, args = scene.lines.kernel()
    if dubins:
        si.setStateValidityChecker(
            lambda s: fn(s.getX(), s.getY(), s.getX(), s.getY(), *args) == OK)
        si.setMotionValidator(_dubins_validator(ob, si, space, scene))
    else:
        si.setStateValidityChecker(lambda s: fn(s[0], s[1], s[0], s[1], *args) == OK)
        si.setMotionValidator(_line_validator(ob, si, fn, args))
    si.setup()
    pdef = ob.ProblemDefinition(si)
    start = si.allocState()
    if dubins:
        # the start heading points at the goal; the goal takes any of 16 headings (flypath's
        # planners are free at both ends on these scenes)
        bearing = math.atan2(*(prob.goal - prob.start)[::-1])
        start.setXY(float(prob.start[0]), float(prob.start[1]))
        start.setYaw(bearing)
        goal = ob.GoalStates(si)
        for yaw in np.linspace(-math.pi, math.pi, 16, endpoint=False):
            g = si.allocState()
            g.setXY(float(prob.goal[0]), float(prob.goal[1]))
            g.setYaw(float(yaw))
            goal.addState(g)
        pdef.addStartState(start)
        pdef.setGoal(goal)
    else:
        start[0], start[1] = float(prob.start[0]), float(prob.start[1])
        g = si.allocState()
        g[0], g[1] = float(prob.goal[0]), float(prob.goal[1])
        pdef.setStartAndGoalStates(start, g)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    return si, pdef


def _line_validator(ob: Any, si: Any, fn: Any, args: tuple[Any, ...]) -> Any:
    class ExactLines(ob.MotionValidator):
        def checkMotion(self, a: Any, b: Any) -> bool:
            return bool(fn(a[0], a[1], b[0], b[1], *args) == OK)

    return ExactLines(si)


def _dubins_validator(ob: Any, si: Any, space: Any, scene: Scene) -> Any:
    fn, args = scene.dubins_lines.kernel()
    lo = scene.problem.world.lo + scene.dubins_sag_m
    hi = scene.problem.world.hi - scene.dubins_sag_m
    lox, loy, hix, hiy = float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    class DubinsChords(ob.MotionValidator):
        def __init__(self, si: Any) -> None:
            super().__init__(si)
            self.tmp = space.allocState()

        def checkMotion(self, a: Any, b: Any) -> bool:
            n = max(1, math.ceil(space.distance(a, b) / DUBINS_STEP_M))
            x0, y0 = a.getX(), a.getY()
            tmp = self.tmp
            for i in range(1, n + 1):
                space.interpolate(a, b, i / n, tmp)
                x1, y1 = tmp.getX(), tmp.getY()
                if not (lox <= x1 <= hix and loy <= y1 <= hiy):
                    return False
                if fn(x0, y0, x1, y1, *args) != OK:
                    return False
                x0, y0 = x1, y1
            return True

    return DubinsChords(si)


def _states_xy(path: Any, dubins: bool) -> tuple[Float, Float]:
    states = path.getStates()
    if dubins:
        xy = np.array([(s.getX(), s.getY()) for s in states], dtype=float)
        yaw = np.array([s.getYaw() for s in states], dtype=float)
    else:
        xy = np.array([(s[0], s[1]) for s in states], dtype=float)
        yaw = np.zeros(len(states))
    return xy, yaw


def run_ompl(ompl: tuple[Any, Any, Any], scene: Scene, name: str, seed: int,
             time_limit: float, clock: str = "cpu", reach_m: float | None = None
             ) -> tuple[dict[str, Any], Float | None]:
    """One OMPL run: its row (times, the route's checks) and its route's points (None without
    one). The row's ``first_cpu_ms`` / ``first_ms`` and ``first_length_m``: when the first exact
    solution was there (the termination condition looks after every iteration) and its
    length. With ``reach_m``, ``reach_cpu_ms`` / ``reach_ms``: when its best route was first
    no longer than that (absent if never)."""
    ob, og, ou = ompl
    dubins = name == "DubinsRRTstar"
    # OMPL warns that a seed set after its first generator "will not lead to deterministic
    # sampling"; re-seeding before every run does repeat a run (same seed, same route for
    # RRT and RRTConnect), so the warning is silenced for this call only
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(seed) or 1)  # OMPL refuses seed 0
    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    si, pdef = _ompl_setup(ob, scene, dubins)
    cls = {"RRT": og.RRT, "RRTConnect": og.RRTConnect, "RRTstar": og.RRTstar,
           "InformedRRTstar": og.InformedRRTstar, "DubinsRRTstar": og.RRTstar}[name]
    planner = cls(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    marks: dict[str, float] = {}
    # RRT* keeps its best route to itself until the run ends (then adds it to the problem
    # definition): its best cost (the length, with this objective) says when it has one
    best = (lambda: planner.bestCost().value()) if hasattr(planner, "bestCost") else \
        (lambda: pdef.getSolutionPath().length() if pdef.hasExactSolution() else math.inf)

    def done() -> bool:
        # the limit counts this process's CPU time (``clock="cpu"``: not other jobs' load)
        cpu_s = time.process_time() - c0
        if (not marks or (reach_m is not None and "reach_ms" not in marks)) \
                and math.isfinite(length := best()):
            ms = 1e3 * (time.perf_counter() - t0)
            if not marks:
                marks.update(first_cpu_ms=1e3 * cpu_s, first_ms=ms, first_length_m=length)
            if reach_m is not None and length <= reach_m:
                marks.update(reach_cpu_ms=1e3 * cpu_s, reach_ms=ms)
        return (cpu_s if clock == "cpu" else time.perf_counter() - t0) >= time_limit

    c0, t0 = time.process_time(), time.perf_counter()
    planner.solve(ob.PlannerTerminationCondition(done))
    cpu, ms = 1e3 * (time.process_time() - c0), 1e3 * (time.perf_counter() - t0)
    row: dict[str, Any] = {"library": "ompl", "planner": name, "total_ms": ms, "cpu_ms": cpu,
                           "solved": bool(pdef.hasExactSolution()), **marks}
    if isinstance(planner, og.RRTstar):
        row["iterations"] = planner.numIterations()
    if not row["solved"]:
        return row, None
    path = og.PathGeometric(pdef.getSolutionPath())
    reported = path.length()
    if dubins:
        path.interpolate(max(2, math.ceil(reported / VERIFY_STEP_M) + 1))
    xy, yaw = _states_xy(path, dubins)
    v = verify_polyline(scene.problem.world, xy)
    row.update(collided=v.collides, min_clearance_m=v.min_clearance_m, length_m=v.length_m,
               ompl_length_m=reported)
    if dubins:
        # G1 by construction (consecutive motions share a state, heading included); the
        # headings OMPL interpolated are checked against the chords: an arc's chord points
        # along the mean of its end headings
        kmax, jump = heading_curvature(xy, yaw)
        d = np.diff(xy, axis=0)
        mean = yaw[:-1] + 0.5 * np.angle(np.exp(1j * np.diff(yaw)))
        err = np.abs(np.angle(np.exp(1j * (np.arctan2(d[:, 1], d[:, 0]) - mean))))
        row.update(kappa_max=kmax, kappa_jump=jump, heading_jump_rad=0.0,
                   tangent_err_rad=float(err.max()))
    else:
        corner = v.max_turn_rad > G2_TOL
        row.update(kappa_max=math.inf if corner else 0.0,
                   kappa_jump=math.inf if corner else 0.0, heading_jump_rad=v.max_turn_rad)
    return row, xy


# ---------------------------------------------------------------------------------- flypath

def run_flypath(scene: Scene, spec: str, seed: int) -> tuple[dict[str, Any], Float | None]:
    planner = parse_spec(spec).make()
    budget = Budget(MAX_ITER, stop_at_first=stop_at_first_for(spec))
    c0, t0 = time.process_time(), time.perf_counter()
    res = planner.solve(scene.problem, budget=budget, rng=seed)
    cpu, ms = 1e3 * (time.process_time() - c0), 1e3 * (time.perf_counter() - t0)
    row: dict[str, Any] = {"library": "flypath", "planner": spec, "total_ms": ms, "cpu_ms": cpu,
                           "solved": bool(res.success), "iterations": res.iterations}
    if not res.success:
        return row, None
    v = verify_path(scene.problem.world, res.segments, samples=2000)
    m = path_metrics(res.segments)
    corner = m.heading_jump_rad > G2_TOL
    row.update(collided=v.collides, min_clearance_m=v.min_clearance_m, length_m=m.length_m,
               kappa_max=math.inf if corner else v.kappa_max, kappa_jump=m.kappa_jump,
               heading_jump_rad=m.heading_jump_rad)
    t = np.linspace(0.0, 1.0, 40)
    return row, bezier.evaluate(res.segments, t).reshape(-1, 2)


# ------------------------------------------------------------------------------------ report

def _stat(values: list[float], fmt: str = ".1f") -> str:
    if not values:
        return "–"
    a = np.asarray(values, dtype=float)
    sd = a.std(ddof=1) if a.size > 1 else 0.0  # sample standard deviation, as flypath bench
    return f"{a.mean():{fmt}} ± {sd:{fmt}}"


def _g2(ok: list[dict[str, Any]]) -> str:
    if not ok:
        return "–"
    turn = max(r["heading_jump_rad"] for r in ok)
    jump = max(r["kappa_jump"] for r in ok)
    if turn > G2_TOL:
        return f"no: corners (turn up to {math.degrees(turn):.0f}°)"
    if jump > G2_TOL:
        return f"no: curvature jumps up to {jump:.2f} 1/m"
    return f"yes (jump ≤ {jump:.1e})"


def summarise(rows: list[dict[str, Any]], scenes: list[Scene], planners: list[tuple[str, str]]
              ) -> list[str]:
    lines = ["| scene | library | planner | success | failing exact check | length (m) "
             "| length / lower bound | median ms: CPU / wall | iterations (median) | κmax (1/m) "
             "| G2 |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for sc in scenes:
        for lib, p in planners:
            sel = [r for r in rows if r["scene"] == sc.name and r["planner"] == p]
            ok = [r for r in sel if r["solved"]]
            bad = sum(bool(r["collided"]) for r in ok)
            kmax = max((r["kappa_max"] for r in ok), default=math.nan)
            kmax_s = "∞ (corners)" if math.isinf(kmax) else f"{kmax:.3f}"
            its = [r["iterations"] for r in sel if r.get("iterations") is not None]
            its_s = f"{np.median(its):.0f}" if its else "–"
            lines.append(
                f"| {sc.name} ({sc.bound_m:.2f} m) | {lib} | `{p}` "
                f"| {100 * len(ok) / len(sel):.0f} % ({len(ok)}/{len(sel)}) "
                f"| {100 * bad / max(1, len(ok)):.0f} % ({bad}/{len(ok)}) "
                f"| {_stat([r['length_m'] for r in ok])} "
                f"| {_stat([r['length_m'] / sc.bound_m for r in ok], '.3f')} "
                f"| {np.median([r['cpu_ms'] for r in sel]):.1f} / "
                f"{np.median([r['total_ms'] for r in sel]):.1f} | {its_s} | {kmax_s} "
                f"| {_g2(ok)} |")
    return lines


def figure(out: Path, rows: list[dict[str, Any]], scenes: list[Scene],
           planners: list[tuple[str, str]], routes: dict[str, Float]) -> str | None:
    os.environ.setdefault("MPLBACKEND", "Agg")
    from matplotlib.figure import Figure

    from flypath.plotting.axes import route_colors
    from flypath.plotting.world import plot_world

    shown = next((s for s in scenes if s.name == "medium"), scenes[0])
    fig = Figure(figsize=(15, 6), layout="constrained")
    ax0, ax1 = fig.subplots(1, 2)
    colors = dict(zip([p for _, p in planners], route_colors(len(planners)), strict=True))
    plot_world(shown.scenario, ax0)
    for lib, p in planners:
        if p in routes:
            ax0.plot(routes[p][:, 0], routes[p][:, 1], color=colors[p], lw=1.6,
                     ls="--" if lib == "ompl" else "-", label=f"{lib}: {p}")
    ax0.set_aspect("equal")
    ax0.set_title(f"{shown.name}, first seed: every planner's route (OMPL dashed)")
    ax0.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    markers = dict(zip([s.name for s in scenes], "osD^v", strict=False))
    for lib, p in planners:
        for sc in scenes:
            ok = [r for r in rows if r["scene"] == sc.name and r["planner"] == p and r["solved"]]
            if not ok:
                continue
            ms = np.median([r["cpu_ms"] for r in ok])
            ratio = np.mean([r["length_m"] / sc.bound_m for r in ok])
            ax1.plot(ms, ratio, markers[sc.name], color=colors[p], ms=7,
                     mfc="none" if lib == "ompl" else colors[p],
                     label=f"{lib}: {p}" if sc is scenes[0] else None)
    ax1.set_xscale("log")
    ax1.set_xlabel("median CPU time per run (ms, log)")
    ax1.set_ylabel("mean length / lower bound")
    ax1.set_title("length against time (OMPL hollow; marker: " + ", ".join(
        f"{m} {s}" for s, m in markers.items()) + ")", fontsize=9)
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=7)
    name = f"ompl-{shown.name}.png"
    fig.savefig(out / name, dpi=110)
    return name


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="seeds per planner and scene")
    ap.add_argument("--scenes", nargs="+", default=SCENES, choices=SCENES)
    ap.add_argument("--time-limit", type=float, default=0.5,
                    help="seconds per OMPL run (default 0.5)")
    ap.add_argument("--clock", choices=["cpu", "wall"], default="cpu",
                    help="what OMPL's time limit counts: this process's CPU time (default: "
                         "the same on a busy machine) or wall time")
    ap.add_argument("--seed", type=int, default=0, help="base seed, as flypath bench --seed")
    ap.add_argument("--out", default="docs/results/ompl")
    args = ap.parse_args(argv)
    ompl = _import_ompl()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenes = [load_scene(s) for s in args.scenes]
    seeds = run_seeds(args.seed, args.runs)
    planners = [("ompl", p) for p in OMPL_PLANNERS] + [("flypath", p) for p in FLYPATH_PLANNERS]
    for spec in FLYPATH_PLANNERS:  # compile the kernels before anything is timed
        run_flypath(scenes[0], spec, 0)
    for p in OMPL_PLANNERS:
        run_ompl(ompl, scenes[0], p, 1, 0.05)
    load0 = os.getloadavg()[0]
    jobs = [(sc, lib, p, i, s) for sc in scenes for lib, p in planners
            for i, s in enumerate(seeds)]
    rows: list[dict[str, Any]] = []
    routes: dict[str, Float] = {}
    t0 = time.perf_counter()
    for sc, lib, p, i, s in tqdm(jobs, desc="ompl vs flypath", unit="run"):
        if lib == "ompl":
            row, pts = run_ompl(ompl, sc, p, s, args.time_limit, args.clock)
        else:
            row, pts = run_flypath(sc, p, s)
        row.update(scene=sc.name, run=i, seed=s, lower_bound_m=sc.bound_m)
        if row["solved"]:
            row["ratio"] = row["length_m"] / sc.bound_m
        rows.append(row)
        if sc.name == "medium" and i == 0 and pts is not None:
            routes[p] = pts
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    keys = ["scene", "library", "planner", "run", "seed", "solved", "collided", "length_m",
            "ompl_length_m", "lower_bound_m", "ratio", "cpu_ms", "total_ms", "first_cpu_ms",
            "first_ms", "first_length_m", "iterations", "kappa_max", "kappa_jump",
            "heading_jump_rad", "tangent_err_rad", "min_clearance_m"]
    with open(out / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    fig = figure(out, rows, scenes, planners, routes)
    cmd = (f"python benchmarks/ompl_compare.py --runs {args.runs} --scenes "
           f"{' '.join(args.scenes)} --time-limit {args.time_limit:g} --clock {args.clock} "
           f"--seed {args.seed}")
    lines = [
        "# OMPL beside flypath, measured",
        "",
        f"`{cmd}` (OMPL {version('ompl')} from `pip install ompl`, "
        f"the `ompl` extra): {args.runs} seeds per planner and scene (`run_seeds({args.seed}, "
        f"{args.runs})`, the seeds of `flypath bench --seed {args.seed}`), OMPL "
        f"{args.time_limit:g} s of {args.clock} time per run, flypath {MAX_ITER} iterations; "
        "kappa_max 0.5 1/m (Dubins turning radius 2 m). "
        f"{platform.machine()} with {os.cpu_count()} cores shared with other jobs (load "
        f"average {load0:.1f} at the start, {load1:.1f} at the end: wall times are "
        f"comparable within this run, not with quieter runs), Python "
        f"{sys.version.split()[0]}; wall {wall:.0f} s. Rows: `runs.csv`. How the collision "
        "checks are given to OMPL and how every route is verified: the docstring of "
        "`benchmarks/ompl_compare.py`.",
        "",
        "*success*: an exact solution within the time limit (OMPL) or the budget (flypath). "
        "*failing exact check*: routes that touch an obstacle or leave the map on the "
        "independent check (flypath: 2 000 points per cubic; OMPL: every vertex and straight "
        f"leg, Dubins paths interpolated every {VERIFY_STEP_M} m). *median ms*: CPU time "
        "of this process (`time.process_time`: what other jobs on the machine do not "
        "inflate) and wall time of the planner call, all runs; OMPL's includes its Python "
        "collision callbacks. "
        "*length*: mean ± sample standard deviation over the routes found. *length / lower "
        "bound*: to `flypath shortest`. *iterations*: OMPL RRT*'s own count; flypath's "
        "planners' iterations. *κmax*: largest curvature on the "
        "route; a polyline's corners have infinite curvature. *G2*: curvature continuous "
        f"(no heading or curvature jump above {G2_TOL:g}); Dubins routes jump between 0 and "
        "±kappa_max at every join of a line and an arc.",
        "",
        *summarise(rows, scenes, planners),
        "",
    ]
    if fig:
        lines += [f"![{fig}]({fig})", ""]
    (out / "summary.md").write_text("\n".join(lines))
    print("\n".join(lines))
    sys.stdout.flush()
    sys.stderr.flush()
    # the bindings' nanobind reports leaked types at interpreter exit: skip that noise
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main())
