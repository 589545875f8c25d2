"""Planning for a vehicle (``Problem.turn_jerk``): the planners that bound the rate of change
of curvature keep it, every route is verified, and the default planner's route is flown within
10 % of the velocity/acceleration-only flight time of the same path."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from flypath.checking import verify_path
from flypath.geometry import bezier
from flypath.metrics import g2_excess
from flypath.planners import Budget, Problem, make_planner
from flypath.planners.flyable import FULL_SPEED_ROUNDS
from flypath.trajectory import SpeedLimits, speed_profile
from flypath.vehicle import get_vehicle
from flypath.world import World, bundled_scenario
from flypath.world.generate import generate_city
from flypath.world.obstacles import Circle

SCENES = ("low", "medium", "high", "irregular")
QUAD = get_vehicle("delivery-quad")


@functools.cache
def planned(planner: str, scene: str):  # type: ignore[no-untyped-def]
    problem = Problem.from_scenario(bundled_scenario(scene), kappa_max=QUAD.kappa_max,
                                    turn_jerk=QUAD.turn_jerk)
    return problem, make_planner(planner).solve(problem, budget=Budget(max_iter=5000), rng=0)


def _sharpness(segs: np.ndarray) -> float:
    dense = bezier.sharpness(segs, np.linspace(0.0, 1.0, 4001)).max()
    return float(max(dense, bezier.max_sharpness(segs).max()))


@pytest.mark.parametrize("planner", ["flyable", "g2-bezier-rrt"])
@pytest.mark.parametrize("scene", SCENES)
def test_routes_keep_the_vehicles_curvature_rate(planner, scene):
    problem, res = planned(planner, scene)
    assert res.success
    v = verify_path(problem.world, res.segments)
    assert not v.collides and v.kappa_max <= problem.kappa_max * (1 + 1e-9)
    assert g2_excess(res.segments) == 0.0
    # g2-bezier-rrt keeps every edge within it; flyable does where the corners have room,
    # which they have on these scenes
    assert problem.sigma_max is not None
    assert _sharpness(res.segments) <= problem.sigma_max * (1 + 1e-6)


def test_a_city_route_that_needs_shortened_corners_keeps_the_curvature_rate():
    # a 1 km city whose route needs more repair rounds than keep full-speed corners: the
    # shortened corners are still sized for the tightest turn's speed (before, the rounds ran
    # out and corners were fitted for the slowest speed: |dkappa/ds| 11 against 0.126); from
    # 0.3 m of inflation (a city's default 1 m finds it in 3 rounds)
    problem = Problem.from_scenario(generate_city(1000.0, seed=10), kappa_max=QUAD.kappa_max,
                                    turn_jerk=QUAD.turn_jerk)
    res = make_planner("flyable", inflation=0.3).solve(problem, budget=Budget(max_iter=5000),
                                                       rng=0)
    assert res.success and res.iterations > FULL_SPEED_ROUNDS
    assert not verify_path(problem.world, res.segments).collides
    assert problem.sigma_max is not None
    assert _sharpness(res.segments) <= problem.sigma_max * (1 + 1e-6)


@pytest.mark.parametrize("scene", SCENES)
def test_default_route_flies_near_its_velocity_and_acceleration_time(scene):
    _, res = planned("flyable", scene)
    jerky = speed_profile(res.segments, SpeedLimits.for_vehicle(QUAD))
    free = speed_profile(res.segments, SpeedLimits(v_max=QUAD.v_max, a_lat_max=QUAD.a_lat_max,
                                                   a_long_max=QUAD.a_long_max))
    assert free.duration_s <= jerky.duration_s <= 1.10 * free.duration_s


def test_a_vehicle_that_cannot_hover_never_gets_a_corner_too_sharp_for_its_slowest():
    fw = get_vehicle("fixed-wing")
    world = World.from_obstacles((0, 0), (800, 800), [Circle((400, 400), 60)])
    problem = Problem(world, np.array([100.0, 100.0]), np.array([700.0, 700.0]),
                      kappa_max=fw.kappa_max, turn_jerk=fw.turn_jerk)
    res = make_planner("flyable").solve(problem, budget=Budget(max_iter=2000), rng=0)
    assert res.success and not verify_path(world, res.segments).collides
    assert _sharpness(res.segments) <= fw.turn_jerk.sigma_floor() * (1 + 1e-6)
    speed_profile(res.segments, SpeedLimits.for_vehicle(fw))  # flyable above v_min
