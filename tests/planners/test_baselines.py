"""The paper's six baselines: what each promises, and what each is meant to show."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flypath.checking import SegmentChecker, points_collide, points_in_obstacles, verify_path
from flypath.checking.lines import segments_collide
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Budget, Problem, make_planner
from flypath.planners.rrt_global_bezier import (
    bezier_n_derivative,
    decasteljau,
    hermite_cubics,
    hermite_error_bound,
)
from flypath.planners.rrt_star import default_gamma
from flypath.planners.theta_rrt import (
    grid_search,
    guided_sampler,
    line_of_sight,
    occupancy_grid,
)
from flypath.world import Circle, Rect, World, bundled_scenario

BASELINES = ["rrt", "rrt-global-bezier", "rrt-piecewise-bezier", "rrt-star", "theta-rrt",
             "rrt-star-fn"]
STRAIGHT = ["rrt", "rrt-star", "theta-rrt", "rrt-star-fn"]


@pytest.fixture(scope="module")
def medium_problem(medium):
    return Problem.from_scenario(medium)


def route_length(segs):
    return float(bezier.arc_length(segs).sum())


def assert_straight_tree(tree, world):
    """Every tree edge is the straight cubic parent -> node and is exactly free."""
    idx = np.flatnonzero(tree.parents >= 0)
    assert tree.parents[0] == -1 and (tree.parents[1:] >= 0).all()
    np.testing.assert_allclose(
        tree.edges[idx], bezier.straight(tree.nodes[tree.parents[idx]], tree.nodes[idx]))
    assert not segments_collide(world, tree.nodes[tree.parents[idx]], tree.nodes[idx]).any()
    # parents lead to the root without cycles
    for i in range(len(tree)):
        j, d = i, 0
        while tree.parents[j] >= 0:
            j = tree.parents[j]
            d += 1
            assert d <= len(tree)


# -- common ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", BASELINES)
@pytest.mark.parametrize("key", ["start_heading", "goal_heading"])
def test_headings_are_refused(name, key, medium):
    problem = Problem.from_scenario(medium, **{key: 0.3})
    with pytest.raises(OptionError) as err:
        make_planner(name).solve(problem, rng=0)
    assert err.value.option == key


@pytest.mark.parametrize(
    "name, option, value",
    [("rrt", "step", 0.0), ("rrt", "goal_bias", -0.1), ("rrt-star", "gamma", -1.0),
     ("rrt-star-fn", "max_nodes", 2), ("rrt-star-fn", "max_nodes", 10.5),
     ("theta-rrt", "cell", 0), ("theta-rrt", "guide_prob", 2), ("theta-rrt", "corridor_width", -1),
     ("rrt-global-bezier", "pieces_per_span", 0), ("rrt-global-bezier", "tolerance", 0.0),
     ("rrt-piecewise-bezier", "check", "exact"), ("rrt-piecewise-bezier", "samples", 0),
     ("rrt-piecewise-bezier", "max_retries", 0)],
)
def test_bad_options_are_named(name, option, value):
    with pytest.raises(OptionError) as err:
        make_planner(name, **{option: value})
    assert err.value.option == option


@pytest.mark.parametrize("name", BASELINES)
def test_result_contents(name, medium_problem):
    res = make_planner(name).solve(medium_problem, rng=3)
    assert res.success and res.planner == name
    assert res.timing.total_ms >= res.timing.tree_ms + res.timing.bezier_ms - 1e-6
    if name in STRAIGHT:
        assert res.timing.bezier_ms == 0.0
    else:
        assert res.timing.bezier_ms > 0.0
    assert sum(res.rejections.values()) + res.stats["expansions"] == res.iterations
    assert res.message.startswith("route of") or name == "rrt-global-bezier"
    assert res.options and res.nodes == len(res.tree)


# -- rrt ---------------------------------------------------------------------------------------


def test_rrt_edges_are_short_straight_and_free(medium_problem):
    for seed in range(5):
        res = make_planner("rrt").solve(medium_problem, rng=seed)
        segs = res.segments
        np.testing.assert_allclose(segs, bezier.straight(segs[:, 0], segs[:, 3]))
        chord = np.hypot(*(segs[:, 3] - segs[:, 0]).T)
        assert (chord <= 20.0 + 1e-9).all()
        assert not segments_collide(medium_problem.world, segs[:, 0], segs[:, 3]).any()
        assert_straight_tree(res.tree, medium_problem.world)


def test_rrt_keep_searching_returns_a_shorter_route(medium_problem):
    planner = make_planner("rrt", goal_bias=0.05)
    first = planner.solve(medium_problem, budget=Budget(3000), rng=1)
    best = planner.solve(medium_problem, budget=Budget(3000, stop_at_first=False), rng=1)
    assert best.iterations == 3000
    assert route_length(best.segments) <= route_length(first.segments) + 1e-9


def test_rrt_length_on_medium_is_the_papers(medium_problem):
    """The paper's traditional RRT: 155.0 +- 22.1 m (50 runs); ours over 30 seeds."""
    lengths = [route_length(make_planner("rrt").solve(medium_problem, rng=s).segments)
               for s in range(30)]
    assert 135 < np.mean(lengths) < 170


# -- rrt-star ----------------------------------------------------------------------------------


def test_default_gamma_is_the_optimality_bound(medium_problem):
    # 2 (1 + 1/2)^(1/2) (10^4 / pi)^(1/2)
    assert default_gamma(medium_problem) == pytest.approx(138.197, abs=1e-3)


@pytest.mark.parametrize("name", ["rrt-star", "rrt-star-fn"])
def test_star_cost_never_increases_with_more_iterations(name, medium_problem):
    planner = make_planner(name)
    for seed in (0, 1):
        lengths = []
        for it in (100, 200, 400, 800, 1600):
            res = planner.solve(medium_problem, budget=Budget(it, stop_at_first=False), rng=seed)
            assert res.success
            lengths.append(route_length(res.segments))
        assert all(b <= a + 1e-9 for a, b in zip(lengths, lengths[1:], strict=False)), lengths
        # towards the optimum (~116.5 m, OMPL's RRT* on medium); never below the straight line
        assert 113.137 < lengths[-1] < 120.0


def test_star_route_beats_rrt_at_first_solution(medium_problem):
    """Choose-parent and rewiring shorten even the first route (same random stream)."""
    rrt = [route_length(make_planner("rrt").solve(medium_problem, rng=s).segments)
           for s in range(20)]
    star = [route_length(make_planner("rrt-star").solve(medium_problem, rng=s).segments)
            for s in range(20)]
    assert np.mean(star) < np.mean(rrt) - 3.0


def test_star_tree_is_consistent(medium_problem):
    res = make_planner("rrt-star").solve(medium_problem, budget=Budget(1500, stop_at_first=False),
                                         rng=5)
    assert_straight_tree(res.tree, medium_problem.world)
    assert res.stats["rewires"] > 0
    assert verify_path(medium_problem.world, res.segments).ok
    # the route is the tree's path to the goal
    goal = np.flatnonzero((res.tree.nodes == medium_problem.goal).all(axis=1))
    assert goal.shape == (1,)


# -- rrt-star-fn -------------------------------------------------------------------------------


@pytest.mark.parametrize("limit", [30, 100])
def test_star_fn_holds_its_node_budget(limit, medium_problem):
    planner = make_planner("rrt-star-fn", max_nodes=limit)
    for seed in range(3):
        res = planner.solve(medium_problem, budget=Budget(1500, stop_at_first=False), rng=seed)
        assert len(res.tree) <= limit
        assert res.stats["removed"] > 0 and res.stats["over_limit"] == 0
        assert res.success
        assert verify_path(medium_problem.world, res.segments).ok
        assert_straight_tree(res.tree, medium_problem.world)
        # the route is in the tree
        for p in res.segments[:, 3]:
            assert (res.tree.nodes == p).all(axis=1).any()


def test_star_fn_equals_star_until_full(medium_problem):
    a = make_planner("rrt-star").solve(medium_problem, budget=Budget(200, stop_at_first=False),
                                       rng=7)
    b = make_planner("rrt-star-fn", max_nodes=1000).solve(
        medium_problem, budget=Budget(200, stop_at_first=False), rng=7)
    np.testing.assert_array_equal(a.segments, b.segments)
    np.testing.assert_array_equal(a.tree.nodes, b.tree.nodes)


# -- theta-rrt ---------------------------------------------------------------------------------


def test_occupancy_grid_is_conservative(scene):
    world = Problem.from_scenario(scene).world
    grid = occupancy_grid(world, 1.0)
    # every point of an obstacle lies in occupied cells only (all cells whose closed square
    # holds it: points on cell borders belong to two or four cells)
    rng = np.random.default_rng(0)
    pts = rng.uniform(world.lo, world.hi, (100_000, 2))
    pts = np.vstack([pts, np.round(pts[:20_000] * 2) / 2])  # half-metre lattice: cell borders
    hit = pts[points_in_obstacles(world, pts)]
    assert hit.shape[0] > 100
    u = (hit - grid.lo) / grid.cell
    for fx in (np.floor, lambda v: np.ceil(v) - 1):
        for fy in (np.floor, lambda v: np.ceil(v) - 1):
            i = np.clip(fx(u[:, 0]).astype(int), 0, grid.shape[0] - 1)
            j = np.clip(fy(u[:, 1]).astype(int), 0, grid.shape[1] - 1)
            assert grid.occupied[i, j].all()


@pytest.mark.parametrize("scene_name", ["low", "medium", "high", "irregular"])
def test_theta_star_path_is_free_and_no_longer_than_astar(scene_name):
    problem = Problem.from_scenario(bundled_scenario(scene_name))
    grid = occupancy_grid(problem.world, 1.0)
    theta = grid_search(grid, problem.start, problem.goal, any_angle=True)
    astar = grid_search(grid, problem.start, problem.goal, any_angle=False)
    assert theta is not None and astar is not None
    np.testing.assert_allclose(theta[0], problem.start)
    np.testing.assert_allclose(theta[-1], problem.goal)
    for a, b in zip(theta[:-1], theta[1:], strict=True):
        assert line_of_sight(grid, a, b)
    assert not segments_collide(problem.world, theta[:-1], theta[1:]).any()

    def length(p):
        return float(np.hypot(*np.diff(p, axis=0).T).sum())

    assert length(theta) <= length(astar) + 1e-9
    assert length(theta) >= math.dist(problem.start, problem.goal)
    # any-angle: far fewer vertices than the 8-connected path
    assert len(theta) < len(astar) / 4


def test_line_of_sight_blocks_corner_cutting():
    world = World.from_obstacles([0, 0], [10, 10], [Rect((2.2, 5.2), (2.8, 5.8)),
                                                    Rect((3.2, 4.2), (3.8, 4.8))])
    grid = occupancy_grid(world, 1.0)
    assert grid.occupied[2, 5] and grid.occupied[3, 4] and not grid.occupied[2, 4]
    # the diagonal through the shared corner (3, 5) of two occupied cells is blocked
    assert not line_of_sight(grid, np.array([2.5, 4.5]), np.array([3.5, 5.5]))
    assert line_of_sight(grid, np.array([0.5, 0.5]), np.array([9.5, 2.5]))


def test_theta_star_is_fast_on_a_100m_grid(medium_problem):
    res = make_planner("theta-rrt").solve(medium_problem, rng=0)
    assert res.stats["guide"] == "theta*"
    assert res.stats["theta_star_ms"] < 50.0
    assert res.timing.tree_ms >= res.stats["theta_star_ms"]


def test_guided_samples_lie_in_the_corridor(medium_problem):
    grid = occupancy_grid(medium_problem.world, 1.0)
    path = grid_search(grid, medium_problem.start, medium_problem.goal)
    pts = guided_sampler(medium_problem, path, 1.0, 6.0, np.random.default_rng(0))(5000)
    # distance from every sample to the polyline
    a, b = path[:-1], path[1:]
    d = b - a
    t = np.clip(((pts[:, None] - a) * d).sum(-1) / (d * d).sum(-1), 0, 1)
    dist = np.hypot(*(pts[:, None] - (a + t[..., None] * d)).transpose(2, 0, 1)).min(axis=1)
    assert dist.max() <= 3.0 + 1e-9
    assert dist.mean() > 0.5  # spread across the corridor, not on the line


def test_theta_rrt_routes_are_shorter_than_rrt(medium_problem):
    rrt = [route_length(make_planner("rrt").solve(medium_problem, rng=s).segments)
           for s in range(20)]
    theta = [route_length(make_planner("theta-rrt").solve(medium_problem, rng=s).segments)
             for s in range(20)]
    assert np.mean(theta) < np.mean(rrt) - 10.0


def test_theta_rrt_without_a_guide_samples_uniformly():
    # the start is free but its grid cell touches the obstacle: no Theta* path
    world = World.from_obstacles([0, 0], [100, 100], [Rect((10.6, 0), (12, 40))])
    problem = Problem(world, start=[10.2, 10.2], goal=[90, 90])
    res = make_planner("theta-rrt").solve(problem, rng=0)
    assert res.stats["guide"].startswith("none")
    assert res.success and verify_path(world, res.segments).ok


# -- rrt-global-bezier -------------------------------------------------------------------------


def test_decasteljau_matches_bernstein_and_cubics():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 101)
    for n in (0, 1, 2, 5, 9):
        w = rng.uniform(0, 100, (n + 1, 2))
        bern = sum(math.comb(n, i) * (t**i * (1 - t) ** (n - i))[:, None] * w[i]
                   for i in range(n + 1))
        np.testing.assert_allclose(decasteljau(w, t), bern + 0 * t[:, None], atol=1e-9)
    c = rng.uniform(0, 10, (4, 2))
    np.testing.assert_allclose(decasteljau(c, t), bezier.evaluate(c, t), atol=1e-12)
    np.testing.assert_allclose(bezier_n_derivative(c, t), bezier.derivative(c, t), atol=1e-11)


def test_degree_n_derivative_against_finite_differences():
    w = np.random.default_rng(1).uniform(0, 100, (12, 2))
    t = np.linspace(0.01, 0.99, 50)
    h = 1e-6
    fd = (decasteljau(w, t + h) - decasteljau(w, t - h)) / (2 * h)
    np.testing.assert_allclose(bezier_n_derivative(w, t), fd, rtol=1e-6, atol=1e-4)


def _max_error(w, segs):
    t = np.linspace(0, 1, 20_001)
    k = segs.shape[0]
    piece = np.minimum((t * k).astype(int), k - 1)
    local = t * k - piece
    b = np.stack([(1 - local) ** 3, 3 * local * (1 - local) ** 2, 3 * local**2 * (1 - local),
                  local**3], axis=1)
    approx = np.einsum("kj,kjd->kd", b, segs[piece])
    return float(np.hypot(*(decasteljau(w, t) - approx).T).max())


def test_cubic_conversion_error_is_below_its_bound(medium_problem):
    planner = make_planner("rrt-global-bezier")
    for seed in range(10):
        res = planner.solve(medium_problem, rng=seed)
        w = np.array(res.stats["waypoints"])
        bound = res.stats["error_bound_m"]
        assert res.stats["degree"] == len(w) - 1 >= 4
        assert bound <= 1e-3  # the default tolerance
        err = _max_error(w, res.segments)
        assert err <= bound * (1 + 1e-6) + 1e-12
        # and the docstring's measured figures
        assert bound < 1e-4
    # random high-degree curves: the bound holds for every piece count
    rng = np.random.default_rng(3)
    for n in (4, 7, 15):
        w = np.cumsum(rng.uniform(-20, 20, (n + 1, 2)), axis=0)
        for pieces in (n, 4 * n, 16 * n):
            assert _max_error(w, hermite_cubics(w, pieces)) <= hermite_error_bound(w, pieces) \
                * (1 + 1e-6) + 1e-12
    # degree <= 3: exact
    w = rng.uniform(0, 10, (4, 2))
    assert hermite_error_bound(w, 3) == 0.0 and _max_error(w, hermite_cubics(w, 3)) < 1e-12


def test_global_bezier_smooths_the_rrt_route(medium_problem):
    for seed in range(5):
        rrt = make_planner("rrt").solve(medium_problem, rng=seed)
        glob = make_planner("rrt-global-bezier").solve(medium_problem, rng=seed)
        waypoints = np.vstack([rrt.segments[:, 0], rrt.segments[-1:, 3]])
        np.testing.assert_array_equal(np.array(glob.stats["waypoints"]), waypoints)
        segs = glob.segments
        np.testing.assert_array_equal(segs[0, 0], medium_problem.start)
        np.testing.assert_array_equal(segs[-1, 3], medium_problem.goal)
        m = path_metrics(segs)
        assert m.c1_jump < 1e-9 * 100 and m.heading_jump_rad < 1e-6
        assert m.length_m < route_length(rrt.segments)  # corners cut
        # the convex hull of the waypoints: never leaves the map
        assert not verify_path(medium_problem.world, segs, samples=1000).out_of_map


def test_global_bezier_collides_on_exact_geometry(medium_problem):
    """The point of the baseline (the paper: 18 % of its runs collide)."""
    planner = make_planner("rrt-global-bezier")
    collided = [verify_path(medium_problem.world, planner.solve(medium_problem, rng=s).segments,
                            samples=1000).collides for s in range(12)]
    assert 0.2 <= np.mean(collided) < 1.0


# -- rrt-piecewise-bezier ----------------------------------------------------------------------


def test_piecewise_cubics_replace_the_rrt_edges(medium_problem):
    for seed in range(5):
        rrt = make_planner("rrt").solve(medium_problem, rng=seed)
        pw = make_planner("rrt-piecewise-bezier").solve(medium_problem, rng=seed)
        np.testing.assert_array_equal(pw.segments[:, [0, 3]], rrt.segments[:, [0, 3]])
        lo = np.minimum(pw.segments[:, 0], pw.segments[:, 3])[:, None]
        hi = np.maximum(pw.segments[:, 0], pw.segments[:, 3])[:, None]
        inner = pw.segments[:, 1:3]
        assert ((inner >= lo - 1e-12) & (inner <= hi + 1e-12)).all()
        chk = SegmentChecker(medium_problem.world, samples=30, kappa_max=math.inf)
        assert (chk.check_batch(pw.segments) == 0).all()
        assert pw.stats["draws"] >= len(pw.segments)


def test_piecewise_has_no_continuity_at_joints(medium_problem):
    c1, kappa = [], []
    for seed in range(10):
        m = path_metrics(make_planner("rrt-piecewise-bezier").solve(medium_problem, rng=seed)
                         .segments)
        c1.append(m.c1_jump)
        kappa.append(m.kappa_max)
    assert min(c1) > 1.0  # derivative jumps of metres per unit t at every route
    assert np.median(kappa) > 0.5  # curvature unconstrained: above the flyable limit


def test_piecewise_sampled_check_can_miss_but_certified_cannot(medium_problem):
    try:
        certified = make_planner("rrt-piecewise-bezier", check="certified")
        res = [certified.solve(medium_problem, rng=s) for s in range(20)]
    except NotImplementedError:  # pragma: no cover - certified mode not available
        pytest.skip("SegmentChecker(mode='certified') is not available")
    for r in res:
        assert r.success and verify_path(medium_problem.world, r.segments).ok
    sampled = make_planner("rrt-piecewise-bezier")
    hits = [verify_path(medium_problem.world, sampled.solve(medium_problem, rng=s).segments)
            .collides for s in range(20)]
    assert np.mean(hits) < 0.5  # the N = 30 samples miss now and then, rarely


def test_piecewise_falls_back_to_straight_edges():
    """With one draw per edge some edges on high keep the straight cubic (measured: 12
    fallbacks over seeds 0..9); each fallback is exactly one rejected draw."""
    problem = Problem.from_scenario(bundled_scenario("high"))
    total = 0
    for seed in range(5):
        res = make_planner("rrt-piecewise-bezier", max_retries=1).solve(problem, rng=seed)
        assert res.success
        fall = res.stats["straight_fallbacks"]
        assert fall == sum(res.stats["bezier_rejections"].values())
        segs = res.segments
        straight = np.isclose(segs, bezier.straight(segs[:, 0], segs[:, 3])).all(axis=(1, 2))
        assert straight.sum() >= fall
        total += fall
    assert total > 0


# -- every straight-edge route is exactly free, on random worlds -------------------------------

_coord = st.floats(15, 85, allow_nan=False)
_size = st.floats(2, 12, allow_nan=False)


@pytest.mark.parametrize("name", STRAIGHT)
@settings(max_examples=15, deadline=None)
@given(rects=st.lists(st.tuples(_coord, _coord, _size, _size), max_size=6),
       circles=st.lists(st.tuples(_coord, _coord, st.floats(1, 6)), max_size=6),
       seed=st.integers(0, 2**31 - 1))
def test_straight_routes_are_exactly_free_on_random_worlds(name, rects, circles, seed):
    obstacles = [Rect((x, y), (x + w, y + h)) for x, y, w, h in rects]
    obstacles += [Circle((x, y), r) for x, y, r in circles]
    world = World.from_obstacles([0, 0], [100, 100], obstacles)
    problem = Problem(world, [5.0, 5.0], [95.0, 95.0])
    # a rectangle may reach the goal (x + w up to 97): that problem is refused with no tree
    assume(not bool(points_collide(world, problem.goal)))
    res = make_planner(name).solve(problem, budget=Budget(800), rng=seed)
    assert_straight_tree(res.tree, world)
    if not res.success:
        assert res.segments.shape == (0, 4, 2)
        return
    segs = res.segments
    np.testing.assert_array_equal(segs[0, 0], problem.start)
    np.testing.assert_array_equal(segs[-1, 3], problem.goal)
    np.testing.assert_array_equal(segs[1:, 0], segs[:-1, 3])
    assert not segments_collide(world, segs[:, 0], segs[:, 3]).any()
    assert verify_path(world, segs, samples=1000).ok


def test_occupancy_grid_covers_polygons_and_the_margin():
    """Every cell whose square comes within the margin of a footprint is occupied, no other
    (against shapely distances, cell by cell)."""
    import shapely

    from flypath.world import Polygon, World

    ell = Polygon.of([(10, 10), (30, 10), (30, 16), (16, 16), (16, 30), (10, 30)])
    turned = Polygon.of([(40, 20), (55, 28), (50, 38), (35, 30)])
    world = World.from_obstacles([0, 0], [60, 45], [ell, turned], margin=1.3)
    grid = occupancy_grid(world, 1.0)
    union = shapely.union_all([ell.geometry(), turned.geometry()])
    i, j = np.meshgrid(np.arange(grid.shape[0]), np.arange(grid.shape[1]), indexing="ij")
    squares = shapely.box(i, j, i + 1.0, j + 1.0)
    want = shapely.distance(squares, union) <= 1.3
    np.testing.assert_array_equal(grid.occupied, want)
