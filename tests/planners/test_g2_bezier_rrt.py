"""g2-bezier-rrt: the paper's promise kept — G2 joints, certified collision and curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flypath.checking import SegmentChecker, verify_path
from flypath.errors import OptionError
from flypath.metrics import path_metrics
from flypath.planners import Budget, PlanStatus, Problem, make_planner
from flypath.world import bundled_scenario


@pytest.mark.parametrize("scene", ["low", "medium", "high", "irregular"])
def test_routes_are_certified_g2_and_within_kappa(scene):
    problem = Problem.from_scenario(bundled_scenario(scene))
    planner = make_planner("g2-bezier-rrt")
    cert = SegmentChecker(problem.world, kappa_max=problem.kappa_max, mode="certified")
    for seed in range(4):
        res = planner.solve(problem, budget=Budget(5000), rng=seed)
        assert res.success, res.message
        segs = res.segments
        v = verify_path(problem.world, segs, samples=3000)
        assert not v.collides and v.kappa_max <= problem.kappa_max
        m = path_metrics(segs)
        assert m.kappa_jump <= 1e-9 and m.heading_jump_rad <= 1e-9
        assert (cert.check_batch(segs) == 0).all()
        assert m.length_m <= res.stats["tree_route_length_m"] + 1e-9


def test_tree_edges_are_g2_with_their_parents(medium):
    res = make_planner("g2-bezier-rrt").solve(Problem.from_scenario(medium), rng=1)
    tree = res.tree
    for i in range(1, len(tree)):
        e = tree.edges[i]
        p = tree.parents[i]
        if p == 0:
            continue  # children of a headingless root are straight
        np.testing.assert_array_equal(e[1], e[2])  # zero curvature at both ends
        parent = tree.edges[p]
        a = parent[3] - parent[2]
        b = e[1] - e[0]
        cross = a[0] * b[1] - a[1] * b[0]
        assert abs(cross) <= 1e-9 * np.hypot(*a) * np.hypot(*b) and a @ b > 0


@pytest.mark.parametrize("start, goal", [(0.5, None), (None, 2.0), (-1.0, 1.5)])
def test_start_and_goal_headings_are_met(medium, start, goal):
    problem = Problem.from_scenario(medium, start_heading=start, goal_heading=goal)
    res = make_planner("g2-bezier-rrt").solve(problem, budget=Budget(5000), rng=3)
    assert res.success, res.message
    segs = res.segments
    if start is not None:
        d = next(s[k] - s[0] for s in segs[:1] for k in (1, 2, 3) if np.hypot(*(s[k] - s[0])))
        assert math.atan2(d[1], d[0]) == pytest.approx(start, abs=1e-9)
    if goal is not None:
        last = segs[-1]
        d = next(last[3] - last[k] for k in (2, 1, 0) if np.hypot(*(last[3] - last[k])))
        assert math.atan2(d[1], d[0]) == pytest.approx(goal, abs=1e-9)
    assert verify_path(problem.world, segs).ok


def test_shortcut_shortens_and_keeps_the_guarantees(medium):
    problem = Problem.from_scenario(medium)
    raw = make_planner("g2-bezier-rrt", shortcut=False).solve(problem, rng=5)
    cut = make_planner("g2-bezier-rrt").solve(problem, rng=5)
    assert raw.success and cut.success
    np.testing.assert_array_equal(raw.tree.nodes, cut.tree.nodes)  # same search
    lr = path_metrics(raw.segments).length_m
    lc = path_metrics(cut.segments).length_m
    assert lc < lr and cut.stats["shortcut_moves"] > 0
    assert raw.stats["tree_route_length_m"] == pytest.approx(lr)


def test_sampled_check_variant_runs(medium):
    res = make_planner("g2-bezier-rrt", check="sampled").solve(Problem.from_scenario(medium),
                                                                rng=0)
    assert res.success and res.options["check"] == "sampled"


def test_impossible_turn_at_the_goal_is_a_status():
    """A goal heading pointing back at the whole map cannot be met within budget: no route."""
    problem = Problem.from_scenario(bundled_scenario("low"), goal_heading=math.pi * 1.25)
    res = make_planner("g2-bezier-rrt").solve(problem, budget=Budget(300), rng=0)
    assert res.status in (PlanStatus.SOLVED, PlanStatus.NO_PATH)
    if res.success:
        assert verify_path(problem.world, res.segments).ok


@pytest.mark.parametrize("option, value", [("step", 0), ("goal_bias", -0.1), ("alpha_min", 0),
                                           ("alpha_max", 1.5), ("check", "exact"),
                                           ("tolerance", -1.0), ("retries", -1), ("parents", 0),
                                           ("shortcut", "yes")])
def test_bad_options(option, value):
    with pytest.raises(OptionError) as err:
        make_planner("g2-bezier-rrt", **{option: value})
    assert err.value.option == option


def test_bezier_rrt_refuses_a_goal_heading_it_cannot_meet(medium):
    problem = Problem.from_scenario(medium, goal_heading=0.3)
    with pytest.raises(OptionError, match="goal_heading"):
        make_planner("bezier-rrt").solve(problem, rng=0)
    res = make_planner("bezier-rrt", continuity="c1").solve(problem, budget=Budget(5000), rng=0)
    if res.success:
        last = res.segments[-1]
        d = last[3] - last[2]
        assert math.atan2(d[1], d[0]) == pytest.approx(0.3, abs=1e-9)


@pytest.mark.parametrize("k0", [0.3, -0.45])
def test_start_on_a_curve(medium, k0):
    """Re-planning from a point inside a turn: the first edge starts with the given curvature
    (and heading) and ends with zero curvature; the rest stays G2 and certified."""
    from flypath.geometry import bezier

    base = Problem.from_scenario(medium)
    problem = Problem(base.world, base.start, base.goal, start_heading=0.5, start_curvature=k0)
    for planner in ("g2-bezier-rrt", "flyable"):
        res = make_planner(planner).solve(problem, budget=Budget(5000), rng=1)
        assert res.success, res.message
        segs = res.segments
        assert float(bezier.curvature(segs[0], [0.0], signed=True)[0]) == pytest.approx(k0,
                                                                                        abs=1e-9)
        d = segs[0, 1] - segs[0, 0]
        assert math.atan2(d[1], d[0]) == pytest.approx(0.5, abs=1e-12)
        m = path_metrics(segs)
        assert m.kappa_jump <= 1e-9
        v = verify_path(problem.world, segs)
        assert v.ok and v.kappa_max <= problem.kappa_max


def test_start_curvature_needs_a_heading_and_is_refused_where_unsupported(medium):
    base = Problem.from_scenario(medium)
    with pytest.raises(OptionError, match="start heading"):
        Problem(base.world, base.start, base.goal, start_curvature=0.2)
    curved = Problem(base.world, base.start, base.goal, start_heading=0.1, start_curvature=0.2)
    with pytest.raises(OptionError) as err:
        make_planner("bezier-rrt", continuity="c1").solve(curved, rng=0)
    assert err.value.option == "start_curvature"


def test_guide_follows_the_visibility_polyline_only_when_far():
    """``guide="auto"``: the paper's 100 m scenes stay uniform (same routes as before); a
    district 10+ steps across samples a corridor around the shortest polyline."""
    from flypath.world.generate import generate_city

    medium = Problem.from_scenario(bundled_scenario("medium"))
    res = make_planner("g2-bezier-rrt").solve(medium, rng=0)
    assert res.success and "guide" not in res.stats
    city = Problem.from_scenario(generate_city(400, 60, 12, seed=1, angle=30))
    res = make_planner("g2-bezier-rrt").solve(city, rng=0)
    assert res.stats["guide"] == "flyable route" and res.stats["guide_length_m"] > 300
    assert res.success and verify_path(city.world, res.segments).ok
    bare = make_planner("g2-bezier-rrt", guide="visibility").solve(city, rng=0)
    assert bare.stats["guide"] == "visibility polyline"
    off = make_planner("g2-bezier-rrt", guide="none").solve(city, budget=Budget(max_iter=50),
                                                            rng=0)
    assert "guide" not in off.stats
    with pytest.raises(OptionError):
        make_planner("g2-bezier-rrt", guide="theta")


def test_guide_along_flyables_route_on_a_narrow_street_map():
    """``guide="flyable"`` on a small street map (60 m blocks, 8 m streets, 30 degrees): the
    guide is flyable's certified route (its search alone: no fallback to this planner), the
    samples only bias the tree, whose edges are its own single cubics ``(P0, V, V, P3)``
    (G2: zero curvature at every node), certified, and the route is verified."""
    from flypath.planners.flyable import certified_route
    from flypath.planners.search import Corridor
    from flypath.world.generate import generate_city

    city = Problem.from_scenario(generate_city(300, 60, 8, seed=3, angle=30))
    guide = certified_route(city)
    assert guide is not None and verify_path(city.world, guide).ok
    corridor = Corridor.of(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]))
    assert corridor.at(15.0, 1.0) == (9.0, 5.0, 0.0, 1.0)
    assert corridor.locate(12.0, 4.0) == (14.0, 2.0)
    planner = make_planner("g2-bezier-rrt", guide="flyable")
    cert = SegmentChecker(city.world, kappa_max=city.kappa_max, mode="certified")
    for seed in range(3):
        res = planner.solve(city, budget=Budget(5000), rng=seed)
        assert res.success, res.message
        assert res.stats["guide"] == "flyable route" and "fallback" not in res.stats
        edges = res.tree.edges[1:]
        inner = edges[np.any(edges[:, 0] != city.start, axis=1)]
        assert np.array_equal(inner[:, 1], inner[:, 2])  # every non-root edge (P0, V, V, P3)
        assert (cert.check_batch(res.segments) == 0).all()
        v = verify_path(city.world, res.segments, samples=3000)
        assert v.ok and v.kappa_max <= city.kappa_max
        assert path_metrics(res.segments).kappa_jump <= 1e-9


def test_no_straight_sliver_between_corners():
    """A route that left a 4 mm straight piece between two spiral corners, whose curvature is
    rounding noise at these coordinates (2e-9 1/m, read as a joint jump; found by
    benchmarks/safety_volume.py): the corner takes the sliver, the route stays G2 within 1e-9."""
    from flypath.world.generate import generate_scene

    scene = generate_scene("medium", seed=51)
    problem = Problem(scene.world(2.0), np.array([41.49309591383036, 49.611797536031375]),
                      np.array([6.016766556088019, 35.7626171085453]), kappa_max=0.5,
                      start_heading=-0.9151727888067995)
    res = make_planner("g2-bezier-rrt").solve(problem, budget=Budget(max_iter=5000),
                                              rng=1166810284)
    assert res.success
    m = path_metrics(res.segments)
    assert m.kappa_jump < 1e-9 and m.heading_jump_rad < 1e-9
    lengths = np.hypot(*(res.segments[:, 3] - res.segments[:, 0]).T)
    assert lengths.min() > 1e-2
