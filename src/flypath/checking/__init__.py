"""Collision and curvature checks shared by every planner, and exact verification."""

from flypath.checking.checks import (
    COLLISION,
    CURVATURE,
    MIN_VERIFY_SAMPLES,
    OK,
    OUT_OF_MAP,
    REASONS,
    SegmentChecker,
    Verification,
    clearance,
    points_collide,
    points_in_obstacles,
    points_outside_map,
    sample_parameters,
    verify_path,
)

__all__ = [
    "COLLISION",
    "CURVATURE",
    "MIN_VERIFY_SAMPLES",
    "OK",
    "OUT_OF_MAP",
    "REASONS",
    "SegmentChecker",
    "Verification",
    "clearance",
    "points_collide",
    "points_in_obstacles",
    "points_outside_map",
    "sample_parameters",
    "verify_path",
]
