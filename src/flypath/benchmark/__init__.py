"""The benchmark: planners x scenarios x seeds, kept apart from planning (after OMPL's
benchmark tool).

    >>> from flypath.benchmark import parse_spec, run_seeds
    >>> str(parse_spec("bezier-rrt:continuity=c1"))
    'bezier-rrt:continuity=c1'
    >>> len(run_seeds(0, 3))
    3

* :mod:`~flypath.benchmark.specs`: planner specs ``NAME[:key=value,...]`` and ``all``.
* :mod:`~flypath.benchmark.runner`: one run -> :class:`RunRecord`; many runs serially, over
  processes (``jobs``) or a Dask cluster (``scheduler``); seeds and budgets.
* :mod:`~flypath.benchmark.report`: ``runs.csv`` and ``summary.md`` (the paper's Table 1).
* :mod:`~flypath.benchmark.figures`: routes, curvature and box plots (via
  :mod:`flypath.plotting`).
* :mod:`~flypath.benchmark.sweep`: parameter sweeps and the N-sample check error.
* :mod:`~flypath.benchmark.bench`: :func:`bench` and :func:`sweep`, what ``flypath bench``
  calls.
"""

from flypath.benchmark.bench import BenchResult, bench, sweep
from flypath.benchmark.paper import PAPER_TABLE1, paper_row
from flypath.benchmark.report import (
    read_runs_csv,
    summarize,
    write_runs_csv,
)
from flypath.benchmark.runner import (
    CSV_COLUMNS,
    DEFAULT_MAX_ITER,
    RunRecord,
    RunTask,
    execute,
    make_tasks,
    run_seeds,
    run_tasks,
    same_outcome,
    stop_at_first_for,
    tls_security,
)
from flypath.benchmark.specs import (
    PlannerSpec,
    all_planner_specs,
    parse_planner_list,
    parse_spec,
)
from flypath.benchmark.sweep import check_error, parse_sweep

__all__ = [
    "BenchResult",
    "CSV_COLUMNS",
    "DEFAULT_MAX_ITER",
    "PAPER_TABLE1",
    "PlannerSpec",
    "RunRecord",
    "RunTask",
    "all_planner_specs",
    "bench",
    "check_error",
    "execute",
    "make_tasks",
    "paper_row",
    "parse_planner_list",
    "parse_spec",
    "parse_sweep",
    "read_runs_csv",
    "run_seeds",
    "run_tasks",
    "tls_security",
    "same_outcome",
    "stop_at_first_for",
    "summarize",
    "sweep",
    "write_runs_csv",
]
