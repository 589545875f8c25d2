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

import importlib
import importlib.util
import logging
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from flypath._api import plan
    from flypath.checking import SegmentChecker, verify_path
    from flypath.errors import FlypathError, OptionError, ScenarioError
    from flypath.metrics import PathMetrics, path_metrics
    from flypath.planners import (
        DEFAULT_PLANNER,
        PLANNERS,
        Budget,
        Capabilities,
        Planner,
        PlanResult,
        PlanStatus,
        Problem,
        check_planner,
        make_planner,
    )
    from flypath.vehicle import VEHICLES, Vehicle, get_vehicle, load_vehicle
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
    "DEFAULT_PLANNER",
    "PLANNERS",
    "Budget",
    "Capabilities",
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
    "VEHICLES",
    "Vehicle",
    "World",
    "bundled_scenario",
    "bundled_scenario_names",
    "check_planner",
    "get_vehicle",
    "load_scenario",
    "load_vehicle",
    "make_planner",
    "path_metrics",
    "plan",
    "verify_path",
]

_HOME = {
    "plan": "_api", "SegmentChecker": "checking", "verify_path": "checking",
    "FlypathError": "errors", "OptionError": "errors", "ScenarioError": "errors",
    "PathMetrics": "metrics", "path_metrics": "metrics",
    **dict.fromkeys(["DEFAULT_PLANNER", "PLANNERS", "Budget", "Capabilities", "Planner",
                     "PlanResult", "PlanStatus", "Problem", "check_planner", "make_planner"],
                    "planners"),
    **dict.fromkeys(["VEHICLES", "Vehicle", "get_vehicle", "load_vehicle"], "vehicle"),
    **dict.fromkeys(["Scenario", "World", "bundled_scenario", "bundled_scenario_names",
                     "load_scenario"], "world"),
}
"""The module each public name lives in. They are imported on first use (PEP 562), so that
``import flypath`` stays cheap and the command line can choose how the kernels run before any
of them is imported (:mod:`flypath._warm`)."""


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is not None:
        value = getattr(importlib.import_module(f"flypath.{home}"), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"flypath.{name}") is not None:
        value = importlib.import_module(f"flypath.{name}")  # flypath.world, as before
    else:
        raise AttributeError(f"module 'flypath' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
