"""With a safety margin m > 0, every route of every planner that promises exact checks keeps at
least m from the true obstacles (measured by exact verification, to 1e-9 m), on the bundled
scenes and on a generated turned city with true polygon footprints."""

from __future__ import annotations

import functools

import pytest

from flypath.checking import verify_path
from flypath.planners import PLANNERS, Problem, default_budget, make_planner
from flypath.planners.base import capabilities_of
from flypath.world import Polygon, Scenario, bundled_scenario
from flypath.world.generate import generate_city

EXACT = sorted(n for n in PLANNERS if capabilities_of(make_planner(n)).checks == "exact")
SCENES = ("low", "medium", "high", "irregular", "turned-city")


@functools.cache
def scene(name: str) -> Scenario:
    if name == "turned-city":
        return generate_city(240, 50, 12, seed=2, angle=30, safety_margin=2.0)
    s = bundled_scenario(name).with_footprints("true")
    return s


@functools.cache
def route(planner: str, name: str):  # type: ignore[no-untyped-def]
    s = scene(name)
    margin = s.safety_margin or 1.0
    problem = Problem.from_scenario(s, safety_margin=margin)
    p = make_planner(planner)
    return problem, p.solve(problem, budget=default_budget(p, max_iter=1500), rng=0)


def test_the_scenes_hold_true_polygons():
    assert any(isinstance(o, Polygon) for o in scene("irregular").obstacles)
    assert any(isinstance(o, Polygon) for o in scene("turned-city").obstacles)
    assert {"flyable", "g2-bezier-rrt", "rrt"} <= set(EXACT)


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("planner", EXACT)
def test_exact_routes_keep_the_margin_from_the_true_obstacles(planner, name):
    problem, res = route(planner, name)
    if not res.success:
        return  # no route in this budget; that every scene has routes is tested below
    v = verify_path(problem.world, res.segments)
    assert not v.collides
    assert v.margin_m == problem.world.margin > 0
    assert v.min_clearance_m >= v.margin_m - 1e-9, (planner, name, v.min_clearance_m)


@pytest.mark.parametrize("name", SCENES)
def test_every_scene_has_routes_to_check(name):
    solved = [p for p in EXACT if route(p, name)[1].success]
    assert "flyable" in solved and len(solved) >= len(EXACT) // 2, solved
