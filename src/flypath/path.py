"""Routes as chains of cubic segments, and the path file (``flypath plan --out``).

A route is a ``(m, 4, 2)`` array of cubic Bézier segments whose consecutive segments share end
points (``segments[i, 3] == segments[i + 1, 0]``). Straight edges are the cubic with inner
control points at 1/3 and 2/3 (:func:`flypath.geometry.bezier.straight`).

:func:`plan_report` is what ``flypath plan`` makes of a planning result: metrics, the exact
verification, the paper's lateral-acceleration check, the speed profile and the path file's
record.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath import formats
from flypath._files import atomic_open, parse_json, read_regular
from flypath.checking import Verification, verify_path
from flypath.errors import FlypathError, ScenarioError
from flypath.geometry import bezier
from flypath.metrics import PathMetrics, path_metrics
from flypath.planners.base import Budget, PlanResult, Problem
from flypath.trajectory import SpeedLimits, Trajectory, lateral_acceleration_at, speed_profile
from flypath.vehicle import Vehicle

__all__ = [
    "as_chain",
    "finite_or_none",
    "planned_altitude",
    "from_polyline",
    "path_record",
    "write_path",
    "read_path",
    "PathFile",
    "provenance",
    "PathFileError",
    "PlanReport",
    "plan_report",
]

_JOIN_TOL = 1e-9


class PathFileError(FlypathError, ValueError):
    """A path file or segment chain is malformed."""


def as_chain(segments: ArrayLike) -> NDArray[np.float64]:
    """Validate a chain of cubic segments ``(m, 4, 2)``: finite, joined end to start."""
    s = np.asarray(segments, dtype=float)
    if s.ndim != 3 or s.shape[1:] != (4, 2):
        raise PathFileError(f"segments: expected shape (m, 4, 2), got {s.shape}")
    if not np.isfinite(s).all():
        raise PathFileError("segments: contain NaN or infinite coordinates")
    if s.shape[0] > 1:
        gap = np.hypot(*(s[1:, 0] - s[:-1, 3]).T)
        scale = max(1.0, float(np.abs(s).max()))
        bad = np.nonzero(gap > _JOIN_TOL * scale)[0]
        if bad.size:
            i = int(bad[0])
            raise PathFileError(
                f"segments[{i + 1}]: starts at {s[i + 1, 0].tolist()} but segments[{i}] ends "
                f"at {s[i, 3].tolist()}"
            )
    return s


def from_polyline(points: ArrayLike) -> NDArray[np.float64]:
    """Straight cubics along a polyline ``(n, 2)`` -> ``(n - 1, 4, 2)``."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"a polyline needs shape (n >= 2, 2), got {p.shape}")
    return bezier.straight(p[:-1], p[1:])


def planned_altitude(record: Any) -> float | None:
    """The cruise altitude a route or flight file was planned at (``params.altitude_m``: the
    layer of ``plan --altitude``), or ``None``."""
    params = record.get("params") if isinstance(record, dict) else None
    alt = params.get("altitude_m") if isinstance(params, dict) else None
    if isinstance(alt, int | float) and not isinstance(alt, bool) and math.isfinite(alt):
        return float(alt)
    return None


def finite_or_none(x: float) -> float | None:
    """A number for a JSON file: ``None`` for NaN or infinity (no route; nothing to be clear
    of), which strict JSON cannot hold."""
    return float(x) if math.isfinite(x) else None


def path_record(
    result: PlanResult,
    *,
    scenario: str,
    seed: int | None,
    params: Mapping[str, Any],
    metrics: PathMetrics | None,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The path file (``docs/formats.md``) for a planning result, as JSON-ready data.

    ``metrics`` is ``None`` when there is no route (then they are written as ``null``).
    """
    keys = ("length_m", "kappa_max", "smoothness_rad", "c1_jump", "c2_jump")
    if metrics is None:
        m: dict[str, Any] = dict.fromkeys(keys)
    else:
        md = metrics.to_dict()
        m = {k: finite_or_none(md[k]) for k in md}
    record: dict[str, Any] = {
        "format": formats.format_tag("route"),
        "scenario": scenario,
        "planner": result.planner,
        "seed": seed,
        "success": result.success,
        "status": result.status.value,
        "segments": result.segments.tolist(),
        "metrics": m,
        "timing_ms": result.timing.to_dict(),
        "params": dict(params),
        "iterations": result.iterations,
        "nodes": result.nodes,
        "rejections": dict(result.rejections),
        "provenance": provenance(result),
    }
    if extra:
        record.update(extra)
    return record


GUARANTEES = ("checks", "bounds_curvature", "joints", "complete", "deterministic")
"""The capabilities (:class:`flypath.planners.base.Capabilities`) a route file records as the
producing planner's guarantees."""


def provenance(result: PlanResult) -> dict[str, Any]:
    """Which planner produced the route (a planner that handed over to another, as
    ``flyable`` to its certified tree fallback, says so in ``stats["fallback"]``), its status
    and the producing planner's guarantees (``None`` for a planner not registered)."""
    from flypath.planners import PLANNERS

    fallback = result.stats.get("fallback")
    produced_by = str(fallback) if fallback else result.planner
    info = PLANNERS.get(produced_by)
    caps = None
    if info is not None:  # with the route's options where they make the planner's options
        try:
            options = None if fallback else info.options_type(**dict(result.options))
        except (TypeError, ValueError, FlypathError):
            options = None
        caps = info.capabilities(options)
    return {"requested": result.planner, "produced_by": produced_by,
            "handed_over": bool(fallback), "status": result.status.value,
            "guarantees": None if caps is None else {k: getattr(caps, k) for k in GUARANTEES}}


def write_path(path: str | os.PathLike[str], record: Mapping[str, Any]) -> None:
    """Write a path record as JSON (strict: no NaN)."""
    with atomic_open(path) as fh:
        json.dump(record, fh, indent=1, allow_nan=False)
        fh.write("\n")


@dataclass(frozen=True, eq=False)
class PathFile:
    record: Mapping[str, Any]
    segments: NDArray[np.float64]


def read_path(path: str | os.PathLike[str]) -> PathFile:
    """Read a path file and validate its segment chain."""
    try:  # a regular file of bounded size only (not a FIFO, a device or a directory)
        record = parse_json(read_regular(path).decode("utf-8"))
    except ScenarioError as exc:
        raise PathFileError(f"{path}: {exc.message}") from None
    except ValueError as exc:  # UnicodeDecodeError included
        raise PathFileError(f"{path}: not valid JSON: {exc}") from None
    if not isinstance(record, dict):
        raise PathFileError(f"{path}: expected a JSON object")
    problem = formats.format_problem("route", record)
    if problem is not None:
        raise PathFileError(f"{path}: format: {problem}")
    broken = formats.violation("route", record)
    if broken is not None:
        raise PathFileError(f"{path}: {formats.describe(broken)}")
    raw = record["segments"]
    segs = np.zeros((0, 4, 2)) if raw == [] else as_chain(raw)
    return PathFile(record, segs)


@dataclass(frozen=True, eq=False)
class PlanReport:
    """A plan as ``flypath plan`` reports it: the result, the route's metrics and its exact
    verification, the speed profile and the path file's record (all ``None`` but the result
    and the record without a route)."""

    result: PlanResult
    metrics: PathMetrics | None
    verification: Verification | None
    trajectory: Trajectory | None
    a_lat_mps2: float | None
    """The paper's check: the largest lateral acceleration at the cruise speed (m/s²); None
    for a polyline (its corners need an unbounded one)."""
    record: dict[str, Any]


def plan_report(result: PlanResult, problem: Problem, *, scenario: str, seed: int | None,
                budget: Budget, safety_margin: float, limits: SpeedLimits | None = None,
                cruise_speed: float = 5.0, vehicle: Vehicle | None = None,
                altitude: float | None = None) -> PlanReport:
    """Measure and verify ``result`` (planned on ``problem`` with ``budget``) and build the
    path file's record: the planning parameters, metrics, exact verification and flyability
    (the lateral acceleration at ``cruise_speed`` and the flight time of the speed profile
    within ``limits``); with ``vehicle``, its fields and the curvature-rate limit it was planned
    with; with ``altitude``, the cruise altitude whose layer it was planned in
    (``params.altitude_m``)."""
    limits = limits or SpeedLimits()
    params: dict[str, Any] = {
        "kappa_max": problem.kappa_max, **result.options, "max_iter": budget.max_iter,
        "time_limit_s": budget.time_limit_s, "safety_margin": safety_margin,
        "start_heading": problem.start_heading, "goal_heading": problem.goal_heading,
    }
    if altitude is not None:
        params["altitude_m"] = float(altitude)
    if not result.success:
        record = path_record(result, scenario=scenario, seed=seed, params=params, metrics=None)
        return PlanReport(result, None, None, None, None, record)
    metrics = path_metrics(result.segments)
    verification = verify_path(problem.world, result.segments)
    trajectory = speed_profile(result.segments, limits)
    a_lat = lateral_acceleration_at(result.segments, cruise_speed)
    a_lat_value = a_lat if math.isfinite(a_lat) else None
    extra = {
        "verification": {"collides": verification.collides,
                         # None: nothing to be clear of (no obstacles, no zones)
                         "min_clearance_m": finite_or_none(verification.min_clearance_m),
                         "safety_margin_m": verification.margin_m,
                         "min_zone_clearance_m": finite_or_none(verification.min_zone_clearance_m),
                         "samples_per_segment": verification.samples_per_segment},
        "flyability": {"cruise_speed_mps": cruise_speed, "a_lat_max_at_cruise_mps2": a_lat_value,
                       "polyline_corners": a_lat_value is None,
                       "flight_time_s": trajectory.duration_s,
                       "limits": {"v_max": limits.v_max, "a_lat_max": limits.a_lat_max,
                                  "a_long_max": limits.a_long_max},
                       "sigma_full_speed": problem.sigma_max,
                       "vehicle": None if vehicle is None else vehicle.to_dict()},
    }
    record = path_record(result, scenario=scenario, seed=seed, params=params, metrics=metrics,
                         extra=extra)
    return PlanReport(result, metrics, verification, trajectory, a_lat_value, record)
