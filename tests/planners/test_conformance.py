"""One suite over the whole registry (after OMPL's planner tests): success rate on the
reference scenes with fixed seeds, every route checked (exactly where the planner guarantees it),
same seed -> same route, impossible problems stop within their budget, bad starts are statuses.

A planner joins the registry and gets a row in ``CONFORMANCE``; a registered planner without a
row fails ``test_every_planner_has_a_conformance_row``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from flypath.checking import SegmentChecker, verify_path
from flypath.metrics import path_metrics
from flypath.planners import PLANNERS, Budget, PlanStatus, Problem, make_planner
from flypath.world import Rect, World, bundled_scenario


@dataclass(frozen=True)
class Row:
    options: dict[str, Any]
    max_iter: int
    scenes: dict[str, float]
    """scene -> minimum success rate over SEEDS."""
    exact: bool
    """Routes must pass exact verification (False: the planner only promises its own samples)."""
    joint_c1: bool = False
    joint_g2: bool = False
    """Heading and curvature continuous at every joint (jumps <= 1e-9) and kappa <= kappa_max
    on the dense samples of exact verification."""
    extra: dict[str, Any] = field(default_factory=dict)
    deterministic: bool = False
    """The route does not depend on the seed (and the planner builds no tree)."""
    complete: bool = False
    """Decides infeasible problems exactly (may stop before its budget)."""
    own_check: str = "kappa"
    """What each segment promises at the planner's own N samples: ``kappa``: free and within
    the problem's kappa_max; ``free``: free (curvature unconstrained, the options' ``check``
    mode); ``none``: nothing (smoothing that is not re-checked by design)."""


SEEDS = range(10)

CONFORMANCE: dict[str, Row] = {
    # The paper's method as printed (C2) finds no routes; its C1 variant is the one that runs.
    # Measured over 50 seeds (docs/results/bezier-rrt.md): low 0.84, medium 0.68, high 0.26;
    # seeds 0..9 give 10, 8 and 2 routes.
    "bezier-rrt": Row(
        options={"continuity": "c1"},
        max_iter=5000,
        scenes={"low": 0.7, "medium": 0.5, "high": 0.1},
        exact=False,
        joint_c1=True,
    ),
    # The six baselines (SPEC §3). Measured with 1000 iterations over seeds 0..49: each solves
    # all 50 runs on low, medium, high and irregular (with 400 iterations: high 0.94, theta-rrt
    # 1.0; with 150: high 0.58, theta-rrt 0.82), so 0.9 on high leaves room for a changed stream.
    "rrt": Row(options={}, max_iter=1000, scenes={"low": 1.0, "medium": 1.0, "high": 0.9},
               exact=True),
    "rrt-star": Row(options={}, max_iter=1000, scenes={"low": 1.0, "medium": 1.0, "high": 0.9},
                    exact=True),
    "rrt-star-fn": Row(options={}, max_iter=1000,
                       scenes={"low": 1.0, "medium": 1.0, "high": 0.9}, exact=True),
    "theta-rrt": Row(options={}, max_iter=1000, scenes={"low": 1.0, "medium": 1.0, "high": 0.9},
                     exact=True),
    # the smoothed curve is not re-checked (it collides: the point of the baseline); it is C1
    "rrt-global-bezier": Row(options={}, max_iter=1000,
                             scenes={"low": 1.0, "medium": 1.0, "high": 0.9}, exact=False,
                             joint_c1=True, own_check="none"),
    # visibility graph + spiral corners: deterministic, complete on rectangles
    "flyable": Row(options={}, max_iter=5000, scenes={"low": 1.0, "medium": 1.0, "high": 1.0},
                   exact=True, joint_g2=True, deterministic=True, complete=True),
    # G2 joints, certified checks; measured 50/50 on low, medium, high, irregular (5000 its)
    "g2-bezier-rrt": Row(options={}, max_iter=5000,
                         scenes={"low": 1.0, "medium": 1.0, "high": 0.9}, exact=True,
                         joint_g2=True),
    # random cubics checked at N samples, curvature unconstrained
    "rrt-piecewise-bezier": Row(options={}, max_iter=1000,
                                scenes={"low": 1.0, "medium": 1.0, "high": 0.9}, exact=False,
                                own_check="free"),
}


def test_every_planner_has_a_conformance_row():
    assert set(PLANNERS) == set(CONFORMANCE)


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
@pytest.mark.parametrize("scene_name", ["low", "medium", "high"])
def test_success_rate_and_routes(name, scene_name):
    row = CONFORMANCE[name]
    scenario = bundled_scenario(scene_name)
    problem = Problem.from_scenario(scenario)
    planner = make_planner(name, **row.options)
    checker = SegmentChecker(
        problem.world, samples=row.options.get("samples", 30),
        kappa_max=problem.kappa_max if row.own_check == "kappa" else math.inf,
        mode=row.options.get("check", "sampled"),
    )
    solved = 0
    for seed in SEEDS:
        res = planner.solve(problem, budget=Budget(max_iter=row.max_iter), rng=seed)
        assert res.status in (PlanStatus.SOLVED, PlanStatus.NO_PATH)
        assert res.iterations <= row.max_iter
        if not res.success:
            assert res.segments.shape == (0, 4, 2)
            continue
        solved += 1
        segs = res.segments
        np.testing.assert_allclose(segs[0, 0], problem.start)
        np.testing.assert_allclose(segs[-1, 3], problem.goal)
        np.testing.assert_allclose(segs[1:, 0], segs[:-1, 3])
        # every segment passes the planner's own check (re-run independently here)
        if row.own_check != "none":
            assert all(checker.segment_is_free(s) for s in segs)
        # dense verification only where it is asserted (it costs ~1 s for a 100-piece route)
        verification = verify_path(problem.world, segs) if row.exact or row.joint_g2 else None
        if row.exact:
            assert verification is not None
            assert verification.ok, f"seed {seed}: collides at {verification.first_hit_point}"
        m = path_metrics(segs)
        if row.joint_c1:
            assert m.c1_jump < 1e-9 * max(1.0, float(np.abs(segs).max()))
        if row.joint_g2:
            assert m.kappa_jump <= 1e-9 and m.heading_jump_rad <= 1e-9
            assert verification is not None
            assert verification.kappa_max <= problem.kappa_max
    assert solved / len(SEEDS) >= row.scenes[scene_name]


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
def test_same_seed_same_route(name, medium):
    row = CONFORMANCE[name]
    problem = Problem.from_scenario(medium)
    a = make_planner(name, **row.options).solve(problem, budget=Budget(row.max_iter), rng=4)
    b = make_planner(name, **row.options).solve(problem, budget=Budget(row.max_iter), rng=4)
    c = make_planner(name, **row.options).solve(problem, budget=Budget(row.max_iter), rng=5)
    assert a.status == b.status
    np.testing.assert_array_equal(a.segments, b.segments)
    if row.deterministic:
        np.testing.assert_array_equal(a.segments, c.segments)
        return
    np.testing.assert_array_equal(a.tree.nodes, b.tree.nodes)
    assert not np.array_equal(a.tree.nodes, c.tree.nodes)


def _walled_goal() -> Problem:
    """The goal sits in a closed box of walls: no route exists."""
    walls = [Rect((60, 60), (80, 62)), Rect((60, 78), (80, 80)),
             Rect((60, 60), (62, 80)), Rect((78, 60), (80, 80))]
    world = World.from_obstacles([0, 0], [100, 100], walls)
    return Problem(world, start=[10, 10], goal=[70, 70])


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
def test_impossible_problem_stops_within_budget(name):
    row = CONFORMANCE[name]
    res = make_planner(name, **row.options).solve(_walled_goal(), budget=Budget(1500), rng=0)
    assert res.status is PlanStatus.NO_PATH
    if row.complete:
        assert 0 < res.iterations <= 1500
    else:
        assert res.iterations == 1500
    assert res.segments.shape == (0, 4, 2)
    assert res.message


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
def test_time_budget_ends_the_search(name):
    row = CONFORMANCE[name]
    res = make_planner(name, **row.options).solve(
        _walled_goal(), budget=Budget(max_iter=None, time_limit_s=0.05), rng=0
    )
    assert res.status is PlanStatus.NO_PATH
    assert res.iterations > 0
    assert res.timing.total_ms < 2000  # generous: the point is that it stops


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
def test_invalid_start_and_goal_are_statuses(name):
    row = CONFORMANCE[name]
    world = World.from_obstacles([0, 0], [100, 100], [Rect((40, 40), (60, 60))])
    planner = make_planner(name, **row.options)
    res = planner.solve(Problem(world, start=[50, 50], goal=[90, 90]), rng=0)
    assert res.status is PlanStatus.INVALID_START and not res.success
    res = planner.solve(Problem(world, start=[10, 10], goal=[50, 40]), rng=0)
    assert res.status is PlanStatus.INVALID_GOAL
    res = planner.solve(Problem(world, start=[10, 10], goal=[150, 40]), rng=0)
    assert res.status is PlanStatus.INVALID_GOAL


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
def test_unknown_option_is_named(name):
    with pytest.raises(ValueError, match="no_such_option"):
        make_planner(name, no_such_option=1)


# -- city scale: the grid index changes nothing but the speed ---------------------------------


@pytest.fixture(scope="module")
def city_problem():
    from flypath.world.generate import generate_city

    return Problem.from_scenario(generate_city(400, 60, 12, seed=1))


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_city_routes_verified_and_identical_without_the_index(name, city_problem):
    """On a generated 400 m city (90 buildings), the same seed gives exactly the same route
    with the grid index as with brute-force checks, and exact planners' routes are free."""
    row = CONFORMANCE[name]
    planner = make_planner(name, **row.options)
    brute = Problem(city_problem.world.with_indexing(False), city_problem.start,
                    city_problem.goal, kappa_max=city_problem.kappa_max)
    assert brute.world.index.enabled is False and city_problem.world.index.enabled
    budget = Budget(max_iter=max(row.max_iter, 5000))  # a city takes more tries than 100 m
    for seed in range(2):
        res = planner.solve(city_problem, budget=budget, rng=seed)
        ref = planner.solve(brute, budget=budget, rng=seed)
        assert res.status == ref.status
        assert res.iterations == ref.iterations
        np.testing.assert_array_equal(res.segments, ref.segments)
        if res.success and (row.exact or row.joint_g2):
            assert verify_path(city_problem.world, res.segments).ok
        if name == "flyable" or (row.exact and name != "bezier-rrt"):
            assert res.success, f"{name} found no route on the city (seed {seed})"
