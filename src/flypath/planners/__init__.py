"""Planners behind one interface, registered by name in :data:`PLANNERS`.

Importing this package registers every built-in planner.
"""

from flypath.planners import bezier_rrt as _bezier_rrt  # noqa: F401  (registers)
from flypath.planners import flyable as _flyable  # noqa: F401
from flypath.planners import g2_bezier_rrt as _g2_bezier_rrt  # noqa: F401
from flypath.planners import rrt as _rrt  # noqa: F401
from flypath.planners import rrt_global_bezier as _rrt_global_bezier  # noqa: F401
from flypath.planners import rrt_piecewise_bezier as _rrt_piecewise_bezier  # noqa: F401
from flypath.planners import rrt_star as _rrt_star  # noqa: F401
from flypath.planners import rrt_star_fn as _rrt_star_fn  # noqa: F401
from flypath.planners import theta_rrt as _theta_rrt  # noqa: F401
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
