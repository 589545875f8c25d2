"""Parameter sweeps (the paper's §3.3) and the collision-check error of the N-sample test.

A sweep ``KEY=V1,V2,...`` runs every selected planner at each value: ``KEY`` is a planner
option (``samples`` = N, ``step`` = d_max, ...; typed by the planner's options dataclass) or
``kappa_max`` (the problem's curvature limit, 1/m). Each value gets the same seeds.

For ``samples``, :func:`check_error` measures what the N-point test misses on random cubic
segments near the obstacles of each scene: a segment is *accepted* by the N-sample test when its
points at ``t_k = k/N`` are all in the map and outside every obstacle. Against two references,

* (a) the same test with ``N = 200`` (the paper's dense ground truth), and
* (b) the exact verification :func:`flypath.checking.verify_path` (2000 samples per segment),

a **false accept** is a segment the N-sample test accepts that the reference finds colliding (the
dangerous error), a **false reject** one it rejects that the reference finds free. Both are given
in % of all segments (the paper's "total error" is their sum).

Random segments, seeded by ``(seed, scene)``: an obstacle drawn uniformly; ``P0`` uniform in its
bounding box grown by :data:`REACH_M`, within the map; ``P3 = P0 + L (cos a, sin a)`` with
``L ~ U(2, 20)`` m (up to the paper's ``d_max``) and ``a ~ U(0, 2 pi)``, redrawn until inside the
map; ``P1``, ``P2`` uniform in the bounding box of ``P0``, ``P3`` (the paper's rule, so the curve
stays inside the map and only obstacles matter).
"""

from __future__ import annotations

import math
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flypath.benchmark.runner import RunRecord, RunTask, ScenarioRef, make_tasks
from flypath.benchmark.specs import PlannerSpec, option_types, parse_value
from flypath.checking import SegmentChecker, points_collide, verify_path
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.planners import Problem
from flypath.world import Scenario

__all__ = [
    "PROBLEM_KEYS",
    "SweepPoint",
    "parse_sweep",
    "sweep_tasks",
    "CheckErrorRow",
    "random_segments",
    "check_error",
    "REACH_M",
    "DENSE_N",
]

PROBLEM_KEYS = ("kappa_max",)
"""Sweep keys that are problem parameters, not planner options."""
REACH_M = 5.0
DENSE_N = 200


def parse_sweep(text: str) -> tuple[str, list[str]]:
    """``"KEY=V1,V2,..."`` -> ``(key, [raw values])`` (typed later, per planner)."""
    key, eq, rest = text.partition("=")
    key = key.strip().replace("-", "_")
    values = [v.strip() for v in rest.split(",") if v.strip()]
    if not eq or not key or not values:
        raise OptionError("sweep", text, "expected KEY=V1,V2,... (e.g. samples=10,20,30)")
    if len(set(values)) != len(values):
        raise OptionError("sweep", text, "values repeat")
    return key, values


@dataclass(frozen=True)
class SweepPoint:
    """Where a sweep task belongs: the planner spec before the swept option was set, and the
    swept value."""

    base: str
    value: float | int | str


def _typed(key: str, raw: Sequence[str], spec: PlannerSpec | None) -> list[float | int | str]:
    if spec is None:  # a problem key
        vals = []
        for r in raw:
            v = parse_value(key, r, float)
            if not v > 0:
                raise OptionError(key, r, "must be > 0 (1/m)")
            vals.append(v)
        return vals
    tp = option_types(spec.name)[key]
    return [parse_value(key, r, tp) for r in raw]


def sweep_tasks(
    specs: Sequence[PlannerSpec],
    scenarios: Sequence[ScenarioRef],
    key: str,
    raw_values: Sequence[str],
    *,
    runs: int,
    seed: int = 0,
    max_iter: int | None = None,
) -> tuple[list[RunTask], list[SweepPoint]]:
    """Tasks for every (value, planner, scenario, run), and the sweep point of each task."""
    tasks: list[RunTask] = []
    points: list[SweepPoint] = []
    for spec in specs:
        if key in PROBLEM_KEYS:
            values = _typed(key, raw_values, None)
        else:
            if not spec.accepts(key):
                raise OptionError(key, str(spec), f"planner {spec.name!r} has no option "
                                  f"{key!r} (have: {', '.join(option_types(spec.name))}; or "
                                  f"sweep {', '.join(PROBLEM_KEYS)})")
            values = _typed(key, raw_values, spec)
        for v in values:
            if key in PROBLEM_KEYS:
                new = make_tasks([spec], scenarios, runs=runs, seed=seed, max_iter=max_iter,
                                 kappa_max=float(v), start_index=len(tasks))
            else:
                swept = spec.with_options(**{key: v})
                new = make_tasks([swept], scenarios, runs=runs, seed=seed, max_iter=max_iter,
                                 start_index=len(tasks))
            tasks += new
            points += [SweepPoint(str(spec), v)] * len(new)
    return tasks, points


def sweep_groups(records: Sequence[RunRecord], points: Sequence[SweepPoint]
                 ) -> dict[tuple[str, str, float | int | str], list[RunRecord]]:
    """``(scenario, base planner, value)`` -> records, in first-seen order."""
    out: dict[tuple[str, str, float | int | str], list[RunRecord]] = {}
    for r, p in zip(records, points, strict=True):
        out.setdefault((r.scenario, p.base, p.value), []).append(r)
    return out


# ------------------------------------------------------------------ collision-check error


def random_segments(problem: Problem, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` random cubic segments ``(count, 4, 2)`` near the obstacles of ``problem.world``
    (see the module docstring)."""
    w = problem.world
    lo = np.asarray(w.lo, dtype=float)
    hi = np.asarray(w.hi, dtype=float)
    boxes_lo = [np.asarray(w.rect_min).reshape(-1, 2),
                (np.asarray(w.circle_center) - np.asarray(w.circle_radius)[:, None]).reshape(-1, 2)]
    boxes_hi = [np.asarray(w.rect_max).reshape(-1, 2),
                (np.asarray(w.circle_center) + np.asarray(w.circle_radius)[:, None]).reshape(-1, 2)]
    blo = np.vstack(boxes_lo)
    bhi = np.vstack(boxes_hi)
    if blo.shape[0] == 0:  # no obstacles: anywhere in the map
        blo, bhi = lo[None], hi[None]
    blo = np.maximum(blo - REACH_M, lo)
    bhi = np.minimum(bhi + REACH_M, hi)
    out = np.empty((0, 4, 2))
    while out.shape[0] < count:
        k = 2 * (count - out.shape[0]) + 16
        j = rng.integers(0, blo.shape[0], k)
        p0 = blo[j] + rng.random((k, 2)) * (bhi[j] - blo[j])
        length = rng.uniform(2.0, 20.0, k)
        ang = rng.uniform(0.0, 2.0 * math.pi, k)
        p3 = p0 + length[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
        inner = rng.random((k, 2, 2))
        keep = ((p3 >= lo) & (p3 <= hi)).all(axis=1)
        bl = np.minimum(p0, p3)
        bh = np.maximum(p0, p3)
        p12 = bl[:, None] + inner * (bh - bl)[:, None]
        segs = np.concatenate([p0[:, None], p12, p3[:, None]], axis=1)[keep]
        out = np.concatenate([out, segs])[:count]
    return out


def _sampled_collides(problem: Problem, segs: np.ndarray, n: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n + 1)
    out = np.zeros(segs.shape[0], dtype=bool)
    for s in range(0, segs.shape[0], 500):
        pts = bezier.evaluate(segs[s:s + 500], t)
        out[s:s + 500] = points_collide(problem.world, pts).any(axis=1)
    return out


@dataclass(frozen=True)
class CheckErrorRow:
    """The N-sample test on one scene's random segments against both references (counts)."""

    scenario: str
    n: int
    segments: int
    colliding_dense: int
    colliding_exact: int
    false_accepts_dense: int
    false_rejects_dense: int
    false_accepts_exact: int
    false_rejects_exact: int
    us_per_check: float
    """Median µs per :class:`~flypath.checking.SegmentChecker` check (collision + curvature,
    the planners' compiled path) over these segments."""

    def pct(self, count: int) -> float:
        return 100.0 * count / self.segments


def check_error(
    scenario: Scenario,
    ns: Sequence[int],
    *,
    segments: int = 2000,
    seed: int = 0,
    problem: Problem | None = None,
) -> list[CheckErrorRow]:
    """False accepts and rejects of the N-sample test for each ``N`` in ``ns`` (module
    docstring), on ``segments`` random segments of ``scenario``."""
    if isinstance(segments, bool) or not isinstance(segments, int) or segments < 1:
        raise OptionError("check_segments", segments, "must be an integer >= 1")
    problem = problem or Problem.from_scenario(scenario)
    ss = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(scenario.name.encode()),))
    segs = random_segments(problem, segments, np.random.default_rng(ss))
    dense = _sampled_collides(problem, segs, DENSE_N)
    # verify_path samples t = k/2000, a superset of k/200: where the dense test finds a
    # collision, so does the exact one; only the others need verify_path
    exact = dense.copy()
    for i in np.nonzero(~dense)[0]:
        exact[i] = verify_path(problem.world, segs[i][None]).collides
    rows = []
    for n in ns:
        test = _sampled_collides(problem, segs, int(n))
        checker = SegmentChecker(problem.world, samples=int(n), kappa_max=problem.kappa_max)
        fn, args = checker.kernel()
        timed = np.ascontiguousarray(segs[: min(segments, 1000)])
        fn(timed[0], *args)  # compile / load outside the measurement
        times = []
        for _ in range(3):
            t0 = time.perf_counter_ns()
            for c in timed:
                fn(c, *args)
            times.append((time.perf_counter_ns() - t0) / timed.shape[0] / 1e3)
        rows.append(CheckErrorRow(
            scenario=scenario.name, n=int(n), segments=segments,
            colliding_dense=int(dense.sum()), colliding_exact=int(exact.sum()),
            false_accepts_dense=int((~test & dense).sum()),
            false_rejects_dense=int((test & ~dense).sum()),
            false_accepts_exact=int((~test & exact).sum()),
            false_rejects_exact=int((test & ~exact).sum()),
            us_per_check=float(np.median(times)),
        ))
    return rows
