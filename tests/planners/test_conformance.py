"""One suite over the whole registry (after OMPL's planner tests): the public conformance
check (:func:`flypath.planners.check_planner`: interface, statuses, budgets, reproducibility and
every promise of the planner's capabilities) and success rates on the reference scenes with
fixed seeds, every route checked as its capabilities say.

A planner joins the registry and gets a row in ``CONFORMANCE``; a registered planner without a
row fails ``test_every_planner_has_a_conformance_row``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from flypath.checking import SegmentChecker, verify_path
from flypath.metrics import path_metrics
from flypath.planners import (
    PLANNERS,
    Budget,
    Capabilities,
    ConformanceError,
    PlannerInfo,
    PlanStatus,
    Problem,
    check_planner,
    make_planner,
)
from flypath.world import bundled_scenario


@dataclass(frozen=True)
class Row:
    options: dict[str, Any]
    max_iter: int
    scenes: dict[str, float]
    """scene -> minimum success rate over SEEDS."""


SEEDS = range(10)

CONFORMANCE: dict[str, Row] = {
    # The paper's method as printed (C2) finds no routes; its C1 variant is the one that runs.
    # Measured over 50 seeds (docs/results/bezier-rrt.md): low 0.84, medium 0.68, high 0.26;
    # seeds 0..9 give 10, 8 and 2 routes.
    "bezier-rrt": Row(options={"continuity": "c1"}, max_iter=5000,
                      scenes={"low": 0.7, "medium": 0.5, "high": 0.1}),
    # The six baselines. Measured with 1000 iterations over seeds 0..49: each solves
    # all 50 runs on low, medium, high and irregular (with 400 iterations: high 0.94, theta-rrt
    # 1.0; with 150: high 0.58, theta-rrt 0.82), so 0.9 on high leaves room for a changed stream.
    "rrt": Row(options={}, max_iter=1000, scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
    "rrt-star": Row(options={}, max_iter=1000, scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
    "rrt-star-fn": Row(options={}, max_iter=1000,
                       scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
    "theta-rrt": Row(options={}, max_iter=1000, scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
    "rrt-global-bezier": Row(options={}, max_iter=1000,
                             scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
    "flyable": Row(options={}, max_iter=5000, scenes={"low": 1.0, "medium": 1.0, "high": 1.0}),
    # measured 50/50 on low, medium, high, irregular (5000 its)
    "g2-bezier-rrt": Row(options={}, max_iter=5000,
                         scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
    "rrt-piecewise-bezier": Row(options={}, max_iter=1000,
                                scenes={"low": 1.0, "medium": 1.0, "high": 0.9}),
}


def test_every_planner_has_a_conformance_row():
    assert set(PLANNERS) == set(CONFORMANCE)


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
def test_conformance_check(name):
    """The public conformance check: interface, statuses, budgets, reproducibility and every
    promise of the planner's capabilities."""
    check_planner(name, options=CONFORMANCE[name].options, raise_on_failure=True)


@pytest.mark.parametrize("options", [{"check": "certified", "continuity": "c1"},
                                     {"continuity": "c1", "goal_bias": 0.1}])
def test_conformance_of_bezier_rrt_variants(options):
    check_planner("bezier-rrt", options=options, raise_on_failure=True)


@pytest.mark.parametrize("name, options", [("g2-bezier-rrt", {"check": "sampled"}),
                                           ("rrt-piecewise-bezier", {"check": "certified"})])
def test_conformance_of_variants(name, options):
    check_planner(name, options=options, raise_on_failure=True)


@pytest.mark.parametrize("name", sorted(CONFORMANCE))
@pytest.mark.parametrize("scene_name", ["low", "medium", "high"])
def test_success_rate_and_routes(name, scene_name):
    """Success rates on the reference scenes, every route keeping its capabilities' promises
    there too (the conformance check's route test, on the paper's maps)."""
    row = CONFORMANCE[name]
    problem = Problem.from_scenario(bundled_scenario(scene_name))
    planner = make_planner(name, **row.options)
    caps = planner.capabilities
    checker = SegmentChecker(problem.world, samples=row.options.get("samples", 30),
                             kappa_max=problem.kappa_max if caps.bounds_curvature else math.inf)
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
        if caps.checks == "sampled":
            assert all(checker.segment_is_free(s) for s in segs)
        # dense verification only where it is asserted (it costs ~1 s for a 100-piece route)
        if caps.checks == "exact" or caps.joints == "g2":
            verification = verify_path(problem.world, segs)
            if caps.checks == "exact":
                assert verification.ok, f"seed {seed}: collides at {verification.first_hit_point}"
            if caps.joints == "g2":
                assert verification.kappa_max <= problem.kappa_max
        m = path_metrics(segs)
        if caps.joints == "c1":
            assert m.c1_jump < 1e-9 * max(1.0, float(np.abs(segs).max()))
        if caps.joints == "g2":
            assert m.kappa_jump <= 1e-9 and m.heading_jump_rad <= 1e-9
    assert solved / len(SEEDS) >= row.scenes[scene_name]


# -- the conformance check can fail -----------------------------------------------------------


@dataclass(frozen=True)
class _Opts:
    pass


class _Liar:
    """An RRT that claims what it does not do: ``mode`` says which lie."""

    name = "liar"

    def __init__(self, mode: str) -> None:
        self.mode = mode
        self.options = _Opts()

    @property
    def capabilities(self) -> Capabilities:
        if self.mode == "heading":
            return Capabilities(checks="exact", start_heading=True)
        return Capabilities(checks="exact")

    def solve(self, problem, *, budget=None, rng=None):
        if self.mode == "heading":  # drops the heading it claims to honour
            problem = Problem(problem.world, problem.start, problem.goal,
                              kappa_max=problem.kappa_max)
        res = make_planner("rrt").solve(problem, budget=budget, rng=rng)
        if self.mode == "collide" and res.success:  # a straight line through the obstacles
            from flypath.geometry import bezier

            res = dataclasses.replace(res, segments=bezier.straight(problem.start,
                                                                    problem.goal)[None])
        return dataclasses.replace(res, planner="liar", options={})


@pytest.mark.parametrize("mode, failed", [("collide", "check_routes"),
                                          ("heading", "check_headings")])
def test_the_check_catches_a_planner_that_breaks_its_promises(monkeypatch, mode, failed):
    monkeypatch.setitem(PLANNERS._items, "liar",
                        PlannerInfo("liar", "lies", _Opts, lambda **kw: _Liar(mode)))
    report = check_planner("liar")
    assert not report.ok and failed in [name for name, _ in report.failed]
    with pytest.raises(ConformanceError, match=failed):
        check_planner("liar", raise_on_failure=True)


# -- one source of capabilities ---------------------------------------------------------------


def test_plan_gives_anytime_planners_their_whole_budget(medium):
    import flypath

    res = flypath.plan(medium, "rrt-star", seed=0, budget=None)
    assert res.success and res.iterations == 5000  # the CLI's budget: anytime, whole budget
    assert flypath.plan(medium, seed=0).planner == flypath.DEFAULT_PLANNER == "flyable"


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
        caps = planner.capabilities
        if res.success and caps.checks == "exact":
            assert verify_path(city_problem.world, res.segments).ok
        if caps.checks == "exact":
            assert res.success, f"{name} found no route on the city (seed {seed})"
