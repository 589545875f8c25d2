"""flypath: flyable routes for delivery drones.

The small public API::

    >>> import flypath
    >>> scene = flypath.bundled_scenario("medium")
    >>> result = flypath.plan(scene, "bezier-rrt", continuity="c1", seed=1,
    ...                       budget=flypath.Budget(max_iter=200))
    >>> result.status in flypath.PlanStatus
    True
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from flypath.checking import SegmentChecker, verify_path
from flypath.errors import FlypathError, OptionError, ScenarioError
from flypath.metrics import PathMetrics, path_metrics
from flypath.planners import (
    PLANNERS,
    Budget,
    Planner,
    PlanResult,
    PlanStatus,
    Problem,
    make_planner,
)
from flypath.world import (
    Scenario,
    World,
    bundled_scenario,
    bundled_scenario_names,
    load_scenario,
)

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"

__all__ = [
    "PLANNERS",
    "Budget",
    "FlypathError",
    "OptionError",
    "PathMetrics",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "Problem",
    "Scenario",
    "ScenarioError",
    "SegmentChecker",
    "World",
    "bundled_scenario",
    "bundled_scenario_names",
    "load_scenario",
    "make_planner",
    "path_metrics",
    "plan",
    "verify_path",
]


def plan(
    scenario: Scenario | str,
    planner: str = "bezier-rrt",
    *,
    seed: int | np.random.Generator | np.random.SeedSequence | None = None,
    budget: Budget | None = None,
    kappa_max: float | None = None,
    safety_margin: float | None = None,
    start_heading: float | None = None,
    **options: Any,
) -> PlanResult:
    """Plan a route on ``scenario`` (a :class:`Scenario`, a file path, or a bundled scene name)
    with the registered planner ``planner`` and its ``options``."""
    scene = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    problem = Problem.from_scenario(
        scene, kappa_max=kappa_max, safety_margin=safety_margin, start_heading=start_heading
    )
    return make_planner(planner, **options).solve(problem, budget=budget, rng=seed)
