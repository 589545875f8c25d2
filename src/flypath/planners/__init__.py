"""Planners behind one interface, registered by name in :data:`PLANNERS`.

Importing this package registers every built-in planner.
"""

from flypath.planners import bezier_rrt as _bezier_rrt  # noqa: F401  (registers)
from flypath.planners.base import (
    DEFAULT_KAPPA_MAX,
    PLANNERS,
    Budget,
    Planner,
    PlannerInfo,
    PlanResult,
    PlanStatus,
    Problem,
    Timing,
    Tree,
    make_options,
    make_planner,
    normalize_rng,
    register_planner,
)

__all__ = [
    "DEFAULT_KAPPA_MAX",
    "PLANNERS",
    "Budget",
    "Planner",
    "PlannerInfo",
    "PlanResult",
    "PlanStatus",
    "Problem",
    "Timing",
    "Tree",
    "make_options",
    "make_planner",
    "normalize_rng",
    "register_planner",
]
