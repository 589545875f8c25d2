"""The one-call entry point :func:`plan` (``flypath.plan``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from flypath.planners import (
    DEFAULT_MAX_ITER,
    DEFAULT_PLANNER,
    Budget,
    PlanResult,
    Problem,
    default_budget,
    make_planner,
)
from flypath.vehicle import Vehicle, load_vehicle
from flypath.world import Scenario, load_scenario

__all__ = ["plan"]


def plan(
    scenario: Scenario | str,
    planner: str = DEFAULT_PLANNER,
    *,
    seed: int | np.random.Generator | np.random.SeedSequence | None = 0,
    budget: Budget | None = None,
    max_iter: int | None = DEFAULT_MAX_ITER,
    time_limit_s: float | None = None,
    time_budget_s: float | None = None,
    kappa_max: float | None = None,
    safety_margin: float | None = None,
    start_heading: float | None = None,
    goal_heading: float | None = None,
    vehicle: Vehicle | str | None = None,
    **options: Any,
) -> PlanResult:
    """Plan a route on ``scenario`` (a :class:`Scenario`, a file path, or a bundled scene name)
    with the registered planner ``planner`` and its ``options``, exactly as ``flypath plan``
    does: the same default planner (:data:`DEFAULT_PLANNER`), seed (0) and budget (``max_iter``
    iterations, the whole of it for ``anytime`` planners; ``time_budget_s``: improve until that
    time is spent; see :func:`flypath.planners.default_budget`). ``budget`` overrides all of
    that. ``vehicle`` (a :class:`~flypath.vehicle.Vehicle`, a preset name or file, ``"point"``
    for the paper's model; default the default preset) sizes the corners of the planners that
    bound the curvature rate, and gives the curvature limit: ``kappa_max`` if given, else the
    vehicle's when one is given, else the scenario's, else the default vehicle's (as
    ``flypath plan --vehicle``); and the safety margin: ``safety_margin`` (else the
    scenario's), or the vehicle's ``clearance_m`` where that is larger."""
    scene = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    turn = None
    if vehicle != "point":
        v = load_vehicle(vehicle)
        if kappa_max is None:
            kappa_max = v.kappa_max if vehicle is not None or scene.kappa_max is None \
                else scene.kappa_max
        turn = v.with_kappa_max(kappa_max).turn_jerk
        margin = scene.safety_margin if safety_margin is None else safety_margin
        if v.margin_for(margin) > margin:  # the vehicle keeps more room than the scene asks
            safety_margin = v.clearance_m
    problem = Problem.from_scenario(
        scene, kappa_max=kappa_max, safety_margin=safety_margin, start_heading=start_heading,
        goal_heading=goal_heading, turn_jerk=turn,
    )
    p = make_planner(planner, **options)
    if budget is None:
        budget = default_budget(p, max_iter=max_iter, time_limit_s=time_limit_s,
                                time_budget_s=time_budget_s)
    return p.solve(problem, budget=budget, rng=seed)
