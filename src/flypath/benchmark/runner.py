"""One benchmark run, and many of them: serially, over local processes, or on a Dask cluster.

A run is ``(planner spec, scenario, seed, budget)``; it plans on the scenario's problem, measures
the route with :func:`flypath.metrics.path_metrics` and verifies it with
:func:`flypath.checking.verify_path` on the planning world (exact geometry, not the planner's own
samples), and returns a :class:`RunRecord`.

Seeds
-----
:func:`run_seeds` derives one integer per run number ``i`` from the base seed,
``SeedSequence(base_seed).spawn(runs)[i].generate_state(1)[0]`` (a ``uint32``). Every planner
and scenario gets the same seed for run ``i`` (paired comparison), ``--runs 5`` is the start of
``--runs 50``, and the recorded integer alone reproduces the row:
``flypath plan SCENE --planner NAME [option flags] --seed S --max-iter M`` (the row's
``command`` column) plans with ``default_rng(S)``, exactly as the run did.

Budget
------
``max_iter`` iterations (default 5000). Planners that keep improving their route (RRT*,
RRT*FN) run their whole budget (``Budget(stop_at_first=False)``), the others stop at their first
route, as in the paper. Which is which comes from the planner's registry entry (its
capabilities' ``anytime``), exactly as in ``flypath plan``.

Execution
---------
:func:`execute` is a module-level function of a picklable :class:`RunTask`, so the same runs
go to :class:`concurrent.futures.ProcessPoolExecutor` workers (``jobs > 1``) or to Dask workers
(``scheduler``), and the records equal the serial ones but for the timings. Each worker loads the
scenario from the task (a bundled name, or the scenario's data) once and caches it, and warms up
each planner once (a short solve outside any measurement) so the first run is not timed with
one-off costs.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from typing import Any

import numpy as np

from flypath._dask import dask_client
from flypath.benchmark.specs import PlannerSpec, format_value, parse_spec
from flypath.checking import verify_path
from flypath.errors import FlypathError, OptionError
from flypath.metrics import path_metrics
from flypath.planners import DEFAULT_MAX_ITER, Budget, PlanResult, Problem, capabilities_of
from flypath.planners.options import OPTION_FLAGS, flag
from flypath.world import Scenario, bundled_scenario, bundled_scenario_names, load_scenario
from flypath.world.scenario import scenario_from_dict
from flypath.world.shortest import lower_bound

__all__ = [
    "DEFAULT_MAX_ITER",
    "RunTask",
    "RunRecord",
    "CSV_COLUMNS",
    "ScenarioRef",
    "scenario_ref",
    "run_seeds",
    "stop_at_first_for",
    "make_tasks",
    "execute",
    "run_tasks",
    "tls_security",
    "replan",
    "same_outcome",
    "reproduce_command",
]

log = logging.getLogger(__name__)



@dataclass(frozen=True)
class ScenarioRef:
    """How a worker gets the scenario: a bundled scene's ``name``, or the scenario's ``data``
    (scenario file JSON) so that workers on other machines need no file. ``source`` is what the user
    gave (name or path), for the reproduction command."""

    name: str
    source: str
    data: Mapping[str, Any] | None = None
    footprints: str | None = None
    """``true`` or ``paper``: the footprints the run takes, where the user chose them (else the
    scenario's own)."""

    def load(self) -> Scenario:
        if self.data is None:
            scenario = bundled_scenario(self.name)
        else:
            scenario = scenario_from_dict(dict(self.data), source=self.source)
        return scenario if self.footprints is None else scenario.with_footprints(self.footprints)


def scenario_ref(source: str | Scenario, footprints: str | None = None) -> ScenarioRef:
    """A :class:`ScenarioRef` for a bundled name, a file path or a :class:`Scenario`, with
    polygon footprints taken as ``footprints`` (``true``/``paper``; default: the scenario's)."""
    if isinstance(source, Scenario):
        if source.source == f"bundled:{source.name}":
            return ScenarioRef(source.name, source.name, footprints=footprints)
        return ScenarioRef(source.name, source.source or source.name, source.to_dict(),
                           footprints)
    scenario = load_scenario(source)
    if scenario.source == f"bundled:{scenario.name}" and str(source) in bundled_scenario_names():
        return ScenarioRef(scenario.name, str(source), footprints=footprints)
    return ScenarioRef(scenario.name, str(source), scenario.to_dict(), footprints)


@dataclass(frozen=True)
class RunTask:
    """Everything one run needs; picklable (goes to worker processes and Dask workers)."""

    index: int
    """Position in the task list (results are returned in this order)."""
    planner: str
    """Canonical planner spec (:class:`PlannerSpec` string)."""
    scenario: ScenarioRef
    run: int
    """Run number ``0..runs-1`` (same seed for the same run number everywhere)."""
    seed: int
    max_iter: int = DEFAULT_MAX_ITER
    stop_at_first: bool = True
    kappa_max: float | None = None
    """Curvature limit override (1/m); ``None``: the scenario's, else 0.5."""


@dataclass(frozen=True, eq=False)
class RunRecord:
    """One row of ``runs.csv``. Route metrics are NaN (empty in the CSV) without a route.

    Definitions: :mod:`flypath.metrics` (length, kappa_max with the polyline corner estimate,
    smoothness, c1/c2/kappa jumps, heading jump) and :func:`flypath.checking.verify_path`
    (collided, min_clearance)."""

    planner: str
    scenario: str
    run: int
    seed: int
    status: str
    """``solved``, ``no_path``, ``invalid_start``, ``invalid_goal``, or ``error`` (the planner
    raised; see ``error``)."""
    collided: bool | None
    """The route hits an obstacle or leaves the map on exact geometry; ``None`` without a route."""
    length: float
    length_ratio: float
    """``length / lower_bound``: 1 is the physical limit (no route can be shorter)."""
    kappa_max: float
    smoothness: float
    c1_jump: float
    c2_jump: float
    kappa_jump: float
    heading_jump: float
    min_clearance: float
    segments: int
    total_ms: float
    tree_ms: float
    bezier_ms: float
    iterations: int
    nodes: int
    max_iter: int
    stop_at_first: bool
    kappa_limit: float
    command: str
    lower_bound: float = math.nan
    """Shortest collision-free route ignoring curvature (``flypath shortest``), m."""
    error: str = ""
    route: np.ndarray | None = field(default=None, repr=False)
    """The route ``(m, 4, 2)`` (not written to the CSV)."""

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    def row(self) -> dict[str, Any]:
        """The CSV row: :data:`CSV_COLUMNS` -> value."""
        return {c: getattr(self, c) for c in CSV_COLUMNS}


CSV_COLUMNS = tuple(f.name for f in dataclasses.fields(RunRecord) if f.name != "route")
TIMING_COLUMNS = ("total_ms", "tree_ms", "bezier_ms")


def run_seeds(base_seed: int, runs: int) -> list[int]:
    """One integer seed per run number: ``SeedSequence(base_seed).spawn(runs)[i]``'s first
    32-bit word (see the module docstring)."""
    if isinstance(base_seed, bool) or not isinstance(base_seed, int | np.integer) or base_seed < 0:
        raise OptionError("seed", base_seed, "must be an integer >= 0")
    children = np.random.SeedSequence(int(base_seed)).spawn(runs)
    return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]


def stop_at_first_for(spec: PlannerSpec | str) -> bool:
    """``Budget.stop_at_first`` for a planner: False for planners that improve their route over
    the whole budget (see the module docstring)."""
    return not capabilities_of(parse_spec(spec).make()).anytime


def make_tasks(
    planners: Sequence[PlannerSpec | str],
    scenarios: Sequence[str | Scenario | ScenarioRef],
    *,
    runs: int,
    seed: int = 0,
    max_iter: int | None = None,
    kappa_max: float | None = None,
    start_index: int = 0,
) -> list[RunTask]:
    """Tasks for planners x scenarios x runs, scenario-major then planner then run."""
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise OptionError("runs", runs, "must be an integer >= 1")
    if max_iter is not None:
        Budget(max_iter=max_iter)  # validates
    specs = [parse_spec(p) for p in planners]
    refs = [s if isinstance(s, ScenarioRef) else scenario_ref(s) for s in scenarios]
    seeds = run_seeds(seed, runs)
    stops = {str(s): stop_at_first_for(s) for s in specs}
    tasks: list[RunTask] = []
    for ref in refs:
        for spec in specs:
            for i, s in enumerate(seeds):
                tasks.append(RunTask(
                    index=start_index + len(tasks), planner=str(spec), scenario=ref, run=i,
                    seed=s, max_iter=max_iter or DEFAULT_MAX_ITER, stop_at_first=stops[str(spec)],
                    kappa_max=kappa_max,
                ))
    return tasks


# ------------------------------------------------------------------ one run (in any process)

_SCENES: dict[tuple[str, str], Scenario] = {}
_PROBLEMS: dict[tuple[str, str, float | None], Problem] = {}
_WARM: set[tuple[str, str]] = set()


def _problem(task: RunTask) -> tuple[Scenario, Problem]:
    ref = task.scenario
    key = (ref.name, ref.source)
    if key not in _SCENES:
        _SCENES[key] = ref.load()
    scenario = _SCENES[key]
    pkey = (*key, task.kappa_max)
    if pkey not in _PROBLEMS:
        _PROBLEMS[pkey] = Problem.from_scenario(scenario, kappa_max=task.kappa_max)
    return scenario, _PROBLEMS[pkey]


def _nan() -> float:
    return math.nan


_BOUNDS: dict[int, float] = {}


def _lower_bound(problem: Problem) -> float:
    """The scene's lower bound (cached per problem object; ``flypath shortest``)."""
    key = id(problem)
    if key not in _BOUNDS:
        w = problem.world
        _BOUNDS[key] = lower_bound(w.obstacles, problem.start, problem.goal, w.lo, w.hi,
                                    margin=w.margin)[0]
    return _BOUNDS[key]


def replan(task: RunTask) -> tuple[Scenario, Problem, PlanResult]:
    """Plan the task's run again, in this process (the figures use it for the tree)."""
    scenario, problem = _problem(task)
    planner = parse_spec(task.planner).make()
    budget = Budget(max_iter=task.max_iter, stop_at_first=task.stop_at_first)
    return scenario, problem, planner.solve(problem, budget=budget, rng=task.seed)


def execute(task: RunTask) -> RunRecord:
    """Run one task and measure it (see the module docstring). A planner that raises gives a
    record with status ``error`` and the exception in ``error``; bad input still raises."""
    scenario, problem = _problem(task)
    spec = parse_spec(task.planner)
    planner = spec.make()
    budget = Budget(max_iter=task.max_iter, stop_at_first=task.stop_at_first)
    warm = (task.planner, task.scenario.name)
    common: dict[str, Any] = {
        "planner": task.planner, "scenario": scenario.name, "run": task.run, "seed": task.seed,
        "max_iter": task.max_iter, "stop_at_first": task.stop_at_first,
        "kappa_limit": problem.kappa_max, "command": reproduce_command(task),
        "lower_bound": _lower_bound(problem),
    }
    try:
        if warm not in _WARM:
            planner.solve(problem, budget=Budget(max_iter=min(50, task.max_iter)), rng=0)
            _WARM.add(warm)
        result = planner.solve(problem, budget=budget, rng=task.seed)
    except FlypathError:
        raise
    except Exception as exc:  # a planner bug: keep the other runs, report it in the row
        log.exception("run %s on %s seed %s raised", task.planner, scenario.name, task.seed)
        return RunRecord(
            **common, status="error", collided=None, length=_nan(), length_ratio=_nan(),
            kappa_max=_nan(),
            smoothness=_nan(), c1_jump=_nan(), c2_jump=_nan(), kappa_jump=_nan(),
            heading_jump=_nan(), min_clearance=_nan(), segments=0, total_ms=_nan(),
            tree_ms=_nan(), bezier_ms=_nan(), iterations=0, nodes=0,
            error=f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500],
        )
    return record_from_result(task, scenario, problem, result, common)


def record_from_result(
    task: RunTask, scenario: Scenario, problem: Problem, result: PlanResult,
    common: Mapping[str, Any] | None = None,
) -> RunRecord:
    common = dict(common) if common is not None else {  # type: ignore[assignment]
        "planner": task.planner, "scenario": scenario.name, "run": task.run, "seed": task.seed,
        "max_iter": task.max_iter, "stop_at_first": task.stop_at_first,
        "kappa_limit": problem.kappa_max, "command": reproduce_command(task),
        "lower_bound": _lower_bound(problem),
    }
    t = result.timing
    route = np.asarray(result.segments, dtype=float)
    if result.success and route.shape[0]:
        m = path_metrics(route)
        v = verify_path(problem.world, route)
        metrics: dict[str, Any] = {
            "collided": bool(v.collides), "length": m.length_m,
            "length_ratio": m.length_m / common["lower_bound"], "kappa_max": m.kappa_max,
            "smoothness": m.smoothness_rad, "c1_jump": m.c1_jump, "c2_jump": m.c2_jump,
            "kappa_jump": m.kappa_jump, "heading_jump": m.heading_jump_rad,
            "min_clearance": v.min_clearance_m,
        }
    else:
        metrics = {"collided": None, **dict.fromkeys(
            ("length", "length_ratio", "kappa_max", "smoothness", "c1_jump", "c2_jump",
             "kappa_jump",
             "heading_jump", "min_clearance"), math.nan)}
    return RunRecord(
        **common, status=result.status.value, **metrics, segments=int(route.shape[0]),
        total_ms=t.total_ms, tree_ms=t.tree_ms, bezier_ms=t.bezier_ms,
        iterations=int(result.iterations), nodes=int(result.nodes),
        route=route if route.shape[0] else None,
    )


def reproduce_command(task: RunTask) -> str:
    """The ``flypath plan`` command line that plans this run alone.

    Planner options become ``--option-name value`` flags of ``flypath plan``; the budget's
    ``stop_at_first`` is the planner's own (see the module docstring), so it needs no flag.
    """
    spec = parse_spec(task.planner)
    scene = task.scenario.source
    parts = ["flypath", "plan", _quote(scene), "--planner", spec.name]
    if task.scenario.footprints is not None:
        parts += ["--footprints", task.scenario.footprints]
    for key, value in spec.options.items():
        if key in OPTION_FLAGS:
            parts += [flag(key), _quote(format_value(value))]
        else:
            parts += ["-o", _quote(f"{key}={format_value(value)}")]
    if task.kappa_max is not None:
        parts += ["--kappa-max", format_value(float(task.kappa_max))]
    if capabilities_of(spec.make()).curvature_rate:
        parts += ["--vehicle", "point"]  # the benchmark plans the paper's point model
    parts += ["--seed", str(task.seed), "--max-iter", str(task.max_iter)]
    return " ".join(parts)


def _quote(text: str) -> str:
    import shlex

    return shlex.quote(text)


# ------------------------------------------------------------------ many runs

Progress = Callable[[int], None]


def _progress_bar(total: int, enabled: bool, desc: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, desc=desc, unit="run", dynamic_ncols=True,
                leave=True)


def run_tasks(
    tasks: Sequence[RunTask],
    *,
    jobs: int = 1,
    scheduler: str | Any | None = None,
    progress: bool = False,
    desc: str = "bench",
    security: Any = None,
) -> list[RunRecord]:
    """Run ``tasks`` and return their records in task order.

    Parameters
    ----------
    jobs : int
        Worker processes (1: in this process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``tcp://host:8786``) or a connected client: the runs go to
        its workers instead (``jobs`` is then ignored). Needs the ``distributed`` extra. The
        scheduler and its workers must be trusted: results come back pickled, and unpickling
        runs code.
    security : distributed.Security, optional
        TLS for the connection to ``scheduler`` (an address ``tls://host:port``): the CA and
        this client's certificate and key (:func:`tls_security`). Without it, dask's own
        configuration applies (``distributed.comm.tls.*``).
        Show a tqdm progress bar (on stderr).
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise OptionError("jobs", jobs, "must be an integer >= 1")
    order = {t.index: i for i, t in enumerate(tasks)}
    if len(order) != len(tasks):
        raise ValueError("task indices must be unique")
    out: list[RunRecord | None] = [None] * len(tasks)
    with _progress_bar(len(tasks), progress, desc) as bar:
        if scheduler is not None:
            for task, rec in _run_dask(tasks, scheduler, security):
                out[order[task.index]] = rec
                bar.update(1)
        elif jobs == 1 or len(tasks) <= 1:
            for i, task in enumerate(tasks):
                out[i] = execute(task)
                bar.update(1)
        else:
            ctx = get_context("spawn")  # no fork of a process with threads (tqdm, numba)
            with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx) as pool:
                futures = {pool.submit(execute, t): t for t in _interleave(tasks)}
                for fut in as_completed(futures):
                    out[order[futures[fut].index]] = fut.result()
                    bar.update(1)
    assert all(r is not None for r in out)
    return [r for r in out if r is not None]


def _interleave(tasks: Sequence[RunTask]) -> Iterable[RunTask]:
    """Submission order for a pool: planners alternate, so slow planners do not bunch at the
    end (results are put back in task order)."""
    groups: dict[tuple[str, str], list[RunTask]] = {}
    for t in tasks:
        groups.setdefault((t.planner, t.scenario.name), []).append(t)
    lists = list(groups.values())
    longest = max((len(g) for g in lists), default=0)
    for i in range(longest):
        for g in lists:
            if i < len(g):
                yield g[i]


def tls_security(ca_file: str, cert_file: str, key_file: str) -> Any:
    """A ``distributed.Security`` for a TLS connection to a scheduler: the CA that signed the
    cluster's certificates, and this client's certificate and key; encryption required."""
    try:
        from distributed.security import Security
    except ImportError:
        raise OptionError("tls", ca_file, "TLS to a Dask cluster needs the 'distributed' "
                                          "extra: pip install 'flypath[distributed]'") from None
    for name, f in (("tls-ca", ca_file), ("tls-cert", cert_file), ("tls-key", key_file)):
        if not os.path.isfile(f):
            raise OptionError(name, f, "no such file")
    return Security(tls_ca_file=ca_file, tls_client_cert=cert_file, tls_client_key=key_file,
                    require_encryption=True)


def _run_dask(
    tasks: Sequence[RunTask], scheduler: str | Any, security: Any = None
) -> Iterable[tuple[RunTask, RunRecord]]:
    with dask_client(scheduler, security) as (distributed, client):
        ordered = list(_interleave(tasks))
        futures = client.map(execute, ordered, pure=False)
        by_key = {f.key: t for f, t in zip(futures, ordered, strict=True)}
        for fut in distributed.as_completed(futures):
            yield by_key[fut.key], fut.result()


def same_outcome(a: RunRecord, b: RunRecord) -> bool:
    """True when two records agree on everything but the timings (same route, same metrics)."""
    for c in CSV_COLUMNS:
        if c in TIMING_COLUMNS:
            continue
        x, y = getattr(a, c), getattr(b, c)
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            return False
    if (a.route is None) != (b.route is None):
        return False
    return a.route is None or (b.route is not None and bool(np.array_equal(a.route, b.route)))

