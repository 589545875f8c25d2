"""The paper's Algorithm 1: what it does, and the failure of its C2 chain, shown."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Budget, PlanStatus, Problem, make_planner
from flypath.world import World


def test_c2_tree_stalls_on_an_empty_map():
    """All inner control points of a C2 child follow from its parent; the chain's legs grow by
    2 + sqrt(3) a generation, so curves leave the map or break the curvature limit and the tree
    stops growing at a few dozen nodes, even with no obstacles."""
    world = World.from_obstacles([0, 0], [100, 100])
    res = make_planner("bezier-rrt").solve(
        Problem(world, [10, 10], [90, 90]), budget=Budget(5000), rng=0
    )
    assert res.status is PlanStatus.NO_PATH
    assert res.nodes < 60
    assert res.rejections["out_of_map"] + res.rejections["curvature"] > 4500
    # every edge below a root child is exactly C2 with its parent edge
    tree = res.tree
    for i in range(1, len(tree)):
        p = tree.parents[i]
        if p <= 0:
            continue
        a, b = tree.edges[p], tree.edges[i]
        np.testing.assert_allclose(3 * (a[3] - a[2]), 3 * (b[1] - b[0]), atol=1e-9)
        np.testing.assert_allclose(6 * (a[3] - 2 * a[2] + a[1]), 6 * (b[2] - 2 * b[1] + b[0]),
                                   atol=1e-8 * max(1.0, np.abs(b).max()))


def test_printed_c2_formula_breaks_c2_in_the_tree():
    world = World.from_obstacles([0, 0], [100, 100])
    res = make_planner("bezier-rrt", c2_formula="paper").solve(
        Problem(world, [50, 50], [90, 90]), budget=Budget(3000), rng=1
    )
    tree = res.tree
    jumps = [
        np.hypot(*(6 * (tree.edges[p][3] - tree.edges[p][2])))
        for i, p in enumerate(tree.parents)
        if i > 0 and p > 0
    ]
    assert jumps, "the tree has grandchildren"
    for i, p in enumerate(tree.parents):
        if i > 0 and p > 0:
            a, b = tree.edges[p], tree.edges[i]
            jump = 6 * (b[2] - 2 * b[1] + b[0]) - 6 * (a[3] - 2 * a[2] + a[1])
            # the printed rule leaves B2''(0) - B1''(1) = 6 (P3 - P2)
            np.testing.assert_allclose(jump, 6 * (a[3] - a[2]), atol=1e-8)


def test_recurrence_growth_factor():
    for formula, expected in (("corrected", 2 + math.sqrt(3)), ("paper", (5 + math.sqrt(21)) / 2)):
        m = bezier.c2_recurrence_matrix(formula)
        assert max(abs(np.linalg.eigvals(m))) == pytest.approx(expected, rel=1e-12)
        # iterate an actual C2 chain with straight-ahead free end points: the legs grow by it
        seg = np.array([[0.0, 0.0], [1.0, 0.3], [2.0, -0.2], [3.0, 0.0]])
        legs = []
        for _ in range(12):
            q1 = bezier.c1_continuation(seg)
            q2 = bezier.c2_continuation(seg, formula)
            q3 = seg[3] + np.array([3.0, 0.0])
            seg = np.array([seg[3], q1, q2, q3])
            legs.append(np.hypot(*(seg[2] - seg[1])))
        assert legs[-1] / legs[-2] == pytest.approx(expected, rel=1e-3)


def test_c1_route_on_medium_and_its_contents(medium):
    problem = Problem.from_scenario(medium)
    res = make_planner("bezier-rrt", continuity="c1").solve(problem, budget=Budget(5000), rng=0)
    assert res.success
    total = sum(res.rejections[k] for k in ("duplicate", "out_of_map", "collision", "curvature"))
    assert total + res.stats["expansions"] == res.iterations
    assert res.timing.total_ms >= res.timing.tree_ms + res.timing.bezier_ms - 1e-6
    m = path_metrics(res.segments)
    assert m.c1_jump < 1e-9
    assert m.c2_jump > 1e-3  # c1 only: curvature jumps at joints
    assert res.nodes == len(res.tree) and res.tree.parents[0] == -1


def test_start_heading_fixes_the_first_tangent(medium):
    heading = 0.7
    problem = Problem.from_scenario(medium, start_heading=heading)
    res = make_planner("bezier-rrt", continuity="c1").solve(problem, budget=Budget(5000), rng=2)
    assert res.success
    for i in np.nonzero(res.tree.parents == 0)[0]:
        d = res.tree.edges[i][1] - res.tree.edges[i][0]
        assert math.atan2(d[1], d[0]) == pytest.approx(heading, abs=1e-9)


def test_backends_give_the_same_route(medium):
    problem = Problem.from_scenario(medium)
    a = make_planner("bezier-rrt", continuity="c1", backend="numpy").solve(problem, rng=6)
    b = make_planner("bezier-rrt", continuity="c1", backend="numba").solve(problem, rng=6)
    np.testing.assert_array_equal(a.segments, b.segments)
    assert dict(a.rejections) == dict(b.rejections)


def test_goal_bias_reaches_the_goal_sooner(medium):
    problem = Problem.from_scenario(medium)
    plain = [make_planner("bezier-rrt", continuity="c1").solve(problem, rng=s).iterations
             for s in range(8)]
    biased = [make_planner("bezier-rrt", continuity="c1", goal_bias=0.2).solve(problem, rng=s)
              .iterations for s in range(8)]
    assert np.median(biased) < np.median(plain)


def test_keep_searching_returns_the_shortest_found(medium):
    problem = Problem.from_scenario(medium)
    planner = make_planner("bezier-rrt", continuity="c1", goal_bias=0.1)
    first = planner.solve(problem, budget=Budget(3000), rng=3)
    best = planner.solve(problem, budget=Budget(3000, stop_at_first=False), rng=3)
    assert best.success and best.iterations == 3000
    assert path_metrics(best.segments).length_m <= path_metrics(first.segments).length_m + 1e-9


@pytest.mark.parametrize(
    "option, value",
    [("samples", 0), ("samples", 2.5), ("step", -1.0), ("step", float("nan")),
     ("continuity", "c3"), ("c2_formula", "wrong"), ("goal_bias", 1.5), ("backend", "gpu")],
)
def test_bad_options_are_named(option, value):
    with pytest.raises(OptionError) as err:
        make_planner("bezier-rrt", **{option: value})
    assert err.value.option == option


def test_bad_budget():
    with pytest.raises(OptionError):
        Budget(max_iter=0)
    with pytest.raises(OptionError):
        Budget(max_iter=None, time_limit_s=None)
