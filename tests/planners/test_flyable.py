"""flyable: near-shortest certified G2 routes."""

from __future__ import annotations

import math

import pytest

from flypath.checking import SegmentChecker, verify_path
from flypath.errors import OptionError
from flypath.metrics import path_metrics
from flypath.planners import Budget, PlanStatus, Problem, make_planner
from flypath.world import Circle, Polygon, Rect, World, bundled_scenario
from flypath.world.shortest import lower_bound


@pytest.mark.parametrize("scene", ["low", "medium", "high", "irregular", "popup"])
def test_reference_scenes(scene):
    problem = Problem.from_scenario(bundled_scenario(scene))
    res = make_planner("flyable").solve(problem, rng=0)
    assert res.success and "fallback" not in res.stats
    segs = res.segments
    v = verify_path(problem.world, segs, samples=3000)
    assert not v.collides and v.kappa_max <= problem.kappa_max
    m = path_metrics(segs)
    assert m.kappa_jump <= 1e-9 and m.heading_jump_rad <= 1e-9
    cert = SegmentChecker(problem.world, kappa_max=problem.kappa_max, mode="certified")
    assert (cert.check_batch(segs) == 0).all()
    lb, _ = lower_bound(problem.world.obstacles, problem.start, problem.goal, problem.world.lo,
                        problem.world.hi)
    assert lb <= m.length_m <= 1.02 * lb


def test_safety_margin_is_respected(medium):
    problem = Problem.from_scenario(medium, safety_margin=1.0)
    res = make_planner("flyable").solve(problem, rng=0)
    assert res.success
    # exact check against the unmargined map: at least the margin away everywhere
    v = verify_path(medium.world(), res.segments)
    assert v.min_clearance_m >= 1.0 - 1e-9


def test_tight_corners_get_repaired():
    """A slalom whose polyline corners hug the obstacles: the first smoothing cuts into them and
    local inflation must repair it (or the fallback must run); never an unsafe route."""
    obstacles = [Rect((20, 0), (24, 60)), Rect((40, 40), (44, 100)), Circle((60, 45), 6),
                 Rect((75, 0), (79, 55))]
    world = World.from_obstacles([0, 0], [100, 100], obstacles)
    problem = Problem(world, [5, 5], [95, 95])
    res = make_planner("flyable", inflation=0.0).solve(problem, rng=0)
    assert res.success
    assert verify_path(world, res.segments).ok
    m = path_metrics(res.segments)
    assert m.kappa_jump <= 1e-9 and verify_path(world, res.segments).kappa_max <= 0.5


def test_anytime_improves_or_keeps(medium):
    problem = Problem.from_scenario(medium)
    first = make_planner("flyable").solve(problem, rng=0)
    better = make_planner("flyable").solve(
        problem, budget=Budget(max_iter=None, time_limit_s=0.3, stop_at_first=False), rng=0)
    assert better.success and verify_path(problem.world, better.segments).ok
    l1 = path_metrics(first.segments).length_m
    l2 = path_metrics(better.segments).length_m
    assert l2 <= l1 + 1e-9
    assert better.stats["first_length_m"] == pytest.approx(l1)


def test_headings_delegate_to_g2(medium):
    problem = Problem.from_scenario(medium, start_heading=0.0, goal_heading=math.pi / 2)
    res = make_planner("flyable").solve(problem, rng=0)
    assert res.success and "delegated" in res.stats
    d = res.segments[-1, 3] - res.segments[-1, 2]
    assert math.atan2(d[1], d[0]) == pytest.approx(math.pi / 2, abs=1e-9)


def test_start_hugging_an_obstacle():
    world = World.from_obstacles([0, 0], [50, 50], [Circle((10, 10), 3.0), Rect((20, 0), (25, 30))])
    problem = Problem(world, [10, 13.05], [45, 45])
    res = make_planner("flyable").solve(problem, rng=0)
    assert res.status is PlanStatus.SOLVED
    assert verify_path(world, res.segments).ok


@pytest.mark.parametrize("option, value", [("inflation", -1.0), ("sides", 4), ("max_repairs", -1),
                                           ("tolerance", 0.0), ("backend", "x"),
                                           ("repair", "some"), ("tighten", "yes"),
                                           ("corridor", -1.0), ("corners", "round")])
def test_bad_options(option, value):
    with pytest.raises(OptionError) as err:
        make_planner("flyable", **{option: value})
    assert err.value.option == option


# -- true footprints --------------------------------------------------------------------------


def _footprint_world(margin: float) -> World:
    obstacles = [
        Polygon.of([(20, 10), (45, 18), (38, 40), (14, 30)]),  # a turned block
        Polygon.of([(55, 5), (80, 5), (80, 15), (62, 15), (62, 45), (55, 45)]),  # an L
        Polygon.of([(30, 55), (70, 55), (70, 85), (30, 85)],
                   [[(36, 61), (36, 79), (64, 79), (64, 61)]]),  # a courtyard
        Circle((85, 60), 5),
        Rect((10, 60), (20, 90)),
    ]
    return World.from_obstacles([0, 0], [100, 100], obstacles, margin=margin)


def test_search_polygons_contain_the_true_offsets():
    """flyable's search polygons (straight walls, one bevel per corner) contain each footprint's
    exact offset by margin + inflation, holes shrunk accordingly."""
    import numpy as np
    import shapely

    from flypath.planners.flyable import _polygons, _Shapes

    world = _footprint_world(1.5)
    shapes = _Shapes.of(world)
    infl = np.array([0.3, 0.0, 0.8, 0.3, 0.1])
    polys = _polygons(shapes, infl, 16)
    for i, o in enumerate(world.obstacles):
        r0, r1 = polys.poly_ring[i], polys.poly_ring[i + 1]
        rings = [polys.verts[polys.ring_start[r]: polys.ring_start[r + 1]] for r in range(r0, r1)]
        search = shapely.Polygon(rings[0], rings[1:])
        true = (shapely.box(*o.min, *o.max) if isinstance(o, Rect) else
                shapely.Point(o.center).buffer(o.radius, quad_segs=64) if isinstance(o, Circle)
                else o.geometry())
        assert search.buffer(1e-9).contains(true.buffer(1.5 + infl[i], quad_segs=64)), i
        assert polys.convex[i] == (not isinstance(o, Polygon) or o.convex)


def test_routes_around_true_footprints_keep_the_margin():
    world = _footprint_world(1.5)
    for start, goal in (((5, 5), (95, 95)), ((50, 50), (95, 5)), ((5, 50), (90, 90))):
        problem = Problem(world, start, goal)
        res = make_planner("flyable").solve(problem, rng=0)
        assert res.success and "fallback" not in res.stats, (start, goal)
        v = verify_path(world, res.segments)
        assert v.ok and v.min_clearance_m >= 1.5 - 1e-9
        lb, _ = lower_bound(world.obstacles, start, goal, world.lo, world.hi, margin=1.5)
        assert lb <= float(path_metrics(res.segments).length_m) <= 1.05 * lb
    # a start in the closed courtyard: no route (the fallback searches its budget, finds none)
    res = make_planner("flyable").solve(Problem(world, (50, 70), (95, 5)),
                                        budget=Budget(max_iter=300), rng=0)
    assert res.status is PlanStatus.NO_PATH


def test_large_footprints_get_room_at_the_corner_not_everywhere():
    """A footprint over LARGE_FOOTPRINT_M across (a merged grid block) is given room by a
    bump: a disc about its point nearest the failing corner, one per place, searched as the
    margin plus its own inflation; the footprint's own inflation is left alone."""
    import numpy as np
    import shapely

    from flypath.planners.flyable import LARGE_FOOTPRINT_M, _polygons, _Search
    from flypath.planners.search import BudgetClock

    block = Polygon.of([(20, 20), (180, 20), (180, 40), (40, 40), (40, 80), (20, 80)])
    small = Rect((100, 60), (110, 70))
    world = World.from_obstacles([0, 0], [200, 100], [block, small], margin=1.0)
    problem = Problem(world, (5, 5), (195, 95))
    s = _Search(problem, make_planner("flyable").options, BudgetClock(Budget()), None, None, ())
    assert s.large.tolist() == [True, False] and LARGE_FOOTPRINT_M < 170
    infl = np.array([0.3, 0.3])
    k, infl2 = s._bump(0, np.array([42.0, 82.0]), infl)
    assert k == 2 and infl2.shape == (3,) and infl2[2] == 0.3 and s.caps.shape == (3,)
    np.testing.assert_allclose(s.bumps[0], (40, 80), atol=1e-9)  # the footprint's corner
    again, infl3 = s._bump(0, np.array([41.5, 82.5]), infl2)  # the same corner: same bump
    assert again == 2 and infl3.shape == (3,)
    infl3[2] = 2.0
    polys = _polygons(s.search_shapes, infl3, 16)
    r0 = polys.poly_ring[2]
    disc = shapely.Polygon(polys.verts[polys.ring_start[r0]: polys.ring_start[r0 + 1]])
    assert disc.buffer(1e-9).contains(shapely.Point(40, 80).buffer(3.0, quad_segs=64))
    res = make_planner("flyable").solve(problem, rng=0)
    v = verify_path(world, res.segments)
    assert res.success and v.ok and v.min_clearance_m >= 1.0 - 1e-9


def test_no_sliver_segment_after_a_lead_in():
    """A start heading turned 115 degrees from the goal on irregular (kappa_max 1): the corner
    after the 1 m lead-in took all but 0.2 mm of it, and that sliver's curvature, rounding noise
    at these coordinates, read as a 2.4e-7 1/m jump at its joints. The corner now takes the
    sliver: every segment is a real piece and the route stays G2 within 1e-9."""
    import numpy as np

    sc = bundled_scenario("irregular")
    base = math.atan2(sc.goal[1] - sc.start[1], sc.goal[0] - sc.start[0])
    problem = Problem.from_scenario(sc, kappa_max=1.0, start_heading=base + 2.0071286397934784)
    res = make_planner("flyable").solve(problem, budget=Budget(max_iter=5000), rng=0)
    assert res.success and "lead-in" in res.message
    segs = res.segments
    lengths = np.hypot(*(segs[:, 3] - segs[:, 0]).T)
    assert lengths.min() > 1e-2
    m = path_metrics(segs)
    assert m.kappa_jump < 1e-9 and m.heading_jump_rad < 1e-9
    assert np.allclose(segs[0, 0], sc.start)


def test_a_repair_grows_an_obstacle_by_the_depth_the_route_came_into_it():
    """Doubled plus a quarter metre, or by the depth into the margin plus a quarter metre
    where that is more (one round instead of several for a deep cut)."""
    import numpy as np

    from flypath.planners.flyable import GROWTH_STEP_M, _Search
    from flypath.planners.search import BudgetClock

    world = World.from_obstacles([0, 0], [100, 100], [Rect((40, 40), (60, 60)),
                                                      Circle((80, 20), 5.0)], margin=2.0)
    s = _Search(Problem(world, (5, 5), (95, 95)), make_planner("flyable").options,
                BudgetClock(Budget()), None, None, ())
    infl = np.array([0.3, 0.3])
    # 0.5 m from the square (1.5 m into its margin), 1.9 m from the circle (0.1 m in)
    want = s._wanted([0, 1], [np.array([50.0, 60.5]), np.array([86.9, 20.0])], infl)
    np.testing.assert_allclose(want, [0.3 + 1.5 + GROWTH_STEP_M, 2 * 0.3 + GROWTH_STEP_M])


def test_every_corner_with_no_room_is_named_in_one_pass():
    """Two S-bends far apart along the route, neither mergeable: both pairs of obstacles come
    back at once (one repair round gives them all room)."""
    import numpy as np

    from flypath.planners.flyable import _merge_corners

    pts = [np.array(p, dtype=float) for p in
           [(0, 0), (50, 0), (52, 2), (100, 2), (102, 0), (150, 0)]]
    out = _merge_corners(pts, [-1, 3, 4, 7, 8, -1], 0.05)  # ~10 m legs; 2.8 m between
    assert isinstance(out, list)
    assert sorted(o for o, _ in out) == [3, 4, 7, 8]


def test_a_merged_corner_with_no_room_names_what_it_was_made_of():
    """Two corners of obstacles 5 and 6 merge into one that has no room beside the goal: both
    obstacles are named (a merged corner has no obstacle of its own: before, none was, and the
    rounds grew the route's first obstacle instead, far from the trouble)."""
    import numpy as np

    from flypath.planners.flyable import _merge_corners

    pts = [np.array(p, dtype=float) for p in [(0, 0), (100, 0), (101, 0.4), (102, 3)]]
    out = _merge_corners(pts, [-1, 5, 6, -1], 0.05)
    assert isinstance(out, list)
    assert sorted(o for o, _ in out) == [5, 6]


def test_vertices_in_line_do_not_stop_a_merge():
    """A raster map's staircase outline, offset, puts vertices exactly on the polyline's legs
    (the shortest polyline touches them). They are dropped before the corners are sized: a
    corner beside one merges with the next as it does without it, where before the straight
    vertex left no intersection of the outer legs and the corner had no room."""
    import numpy as np

    from flypath.planners.flyable import _drop_straight, _merge_corners
    from flypath.vehicle import load_vehicle

    turn = load_vehicle(None).turn_jerk
    plain = [np.array(p, dtype=float) for p in [(0, 0), (40, 0), (44, -4), (80, -60)]]
    # the same route, with vertices on the legs either side of the sharp corner
    stairs = [plain[0], np.array([38.0, 0.0]), plain[1], np.array([41.0, -1.0]),
              np.array([42.0, -2.0]), plain[2], plain[3]]
    kept, own = _drop_straight(stairs, [-1, 1, 2, 3, 4, 5, -1])
    assert [p.tolist() for p in kept] == [p.tolist() for p in plain] and own == [-1, 2, 5, -1]
    ref = _merge_corners(list(plain), [-1, 2, 5, -1], 0.5, turn, "turn")
    got = _merge_corners(stairs, [-1, 1, 2, 3, 4, 5, -1], 0.5, turn, "turn")
    assert not isinstance(ref, list) and not isinstance(got, list)
    assert [p.tolist() for p in got[0]] == [p.tolist() for p in ref[0]]
    assert got[2:] == ref[2:]


def test_the_corners_beside_the_ends_fit_at_the_slowest_speed():
    """A corner 3 m before the goal fits only at the speed the vehicle can fly it slowest (it
    stops at the goal): with ``slow_ends`` it is sized so, and its legs are the shortest for
    that speed; without, it has no room. The start's side likewise."""
    import numpy as np

    from flypath.geometry.corners import deflection, spiral_min_leg
    from flypath.planners.flyable import LEG_MARGIN, _merge_corners
    from flypath.vehicle import load_vehicle

    turn = load_vehicle(None).turn_jerk
    pts = [np.array(p, dtype=float) for p in [(0, 0), (60, 0), (62.5, -1.6)]]
    assert isinstance(_merge_corners(list(pts), [-1, 4, -1], 0.5, turn, "turn"), list)
    got = _merge_corners(list(pts), [-1, 4, -1], 0.5, turn, "turn", slow_ends=(False, True))
    assert not isinstance(got, list)
    g = deflection(*pts)
    assert got[3][0] == spiral_min_leg(g, 0.5, turn, speed="slowest") * LEG_MARGIN
    assert got[3][0] < spiral_min_leg(g, 0.5, turn, speed="turn") * LEG_MARGIN
    back = [*reversed(pts), np.array([0.0, -60.0])]  # the short leg first, then a far corner
    assert not isinstance(_merge_corners(list(back), [-1, 4, 5, -1], 0.5, turn, "turn",
                                         slow_ends=(True, False)), list)
    assert isinstance(_merge_corners(list(back), [-1, 4, 5, -1], 0.5, turn, "turn",
                                     slow_ends=(False, True)), list)


def _merge_reference(pts, owners, kappa_max, turn, fit):
    """``_merge_corners`` as it was written first: every leg recomputed after each merge (a
    merged corner with no room names the obstacles of all the corners it was made of)."""
    import numpy as np

    from flypath.geometry.corners import COLLINEAR_RAD, LEG_MARGIN, deflection, spiral_min_leg
    from flypath.planners.flyable import _merged, _widen

    no_room, failed, first = [], False, 0
    origin = [[(o, p)] if o >= 0 else [] for o, p in zip(owners, pts, strict=True)]
    while True:
        n = len(pts)
        gs = [deflection(pts[k - 1], pts[k], pts[k + 1]) for k in range(1, n - 1)]
        legs = [0.0 if g < COLLINEAR_RAD else
                spiral_min_leg(g, kappa_max, turn, speed=fit) * LEG_MARGIN for g in gs]
        want = [0.0 if g < COLLINEAR_RAD else spiral_min_leg(g, kappa_max, turn) * LEG_MARGIN
                for g in gs]
        bad = next((k for k in range(first, n - 1)
                    if (legs[k - 1] if k >= 1 else 0.0) + (legs[k] if k < n - 2 else 0.0)
                    > float(np.hypot(*(pts[k + 1] - pts[k])))), -1)
        if bad < 0:
            return no_room if failed else (pts, owners, _widen(pts, legs, want),
                                           _widen(pts, legs, legs))
        x = _merged(pts, bad)
        if x is None:
            failed = True
            no_room += origin[bad] + origin[bad + 1]
            first = bad + 1
            continue
        pts, owners = pts[:bad] + [x] + pts[bad + 2:], owners[:bad] + [-2] + owners[bad + 2:]
        origin = origin[:bad] + [origin[bad] + origin[bad + 1]] + origin[bad + 2:]


def test_merging_corners_updates_only_the_legs_a_merge_changes():
    """The legs are computed once and, after a merge, again only for the merged corner and its
    neighbours: the same result as recomputing them all, on polylines like city routes."""
    import numpy as np

    from flypath.planners.flyable import _merge_corners
    from flypath.vehicle import load_vehicle

    rng = np.random.default_rng(3)
    turn = load_vehicle("delivery-quad").turn_jerk
    merged = 0
    for _ in range(60):
        n = int(rng.integers(3, 25))
        heading = np.cumsum(rng.normal(0.0, 0.6, n - 1))
        steps = rng.uniform(0.5, 60.0, n - 1)[:, None] * np.column_stack(
            [np.cos(heading), np.sin(heading)])
        pts = list(np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)]))
        owners = [-1, *(int(o) for o in rng.integers(0, 50, n - 2)), -1]
        args = (float(rng.choice([0.05, 0.2, 0.5])), turn if rng.random() < 0.5 else None,
                str(rng.choice(["slowest", "turn"])))
        got = _merge_corners(list(pts), list(owners), *args)
        ref = _merge_reference(list(pts), list(owners), *args)
        assert type(got) is type(ref)
        if isinstance(ref, list):
            assert [o for o, _ in got] == [o for o, _ in ref]
        else:
            merged += len(ref[0]) < n
            assert len(got[0]) == len(ref[0]) and all(
                np.array_equal(a, b) for a, b in zip(got[0], ref[0], strict=True))
            assert got[1:] == ref[1:]
    assert merged >= 3


def test_only_corners_sharper_than_the_table_are_measured_and_at_once(monkeypatch):
    """Sizing a route's corners measures the curvature rate of those sharper than the shipped
    table reaches (TABLE_TOP), all of them before the legs are sized (one batch), and no
    other angle: the table gives those."""
    import numpy as np

    from flypath.geometry import corners as corners_mod
    from flypath.geometry.corners import TABLE_TOP, TurnJerk, deflection
    from flypath.planners.flyable import _merge_corners

    pts = [np.array(p, dtype=float) for p in
           ([0, 0], [100, 0], [100, 100], [0, 103], [200, 110], [200, 300])]
    turn = TurnJerk(4.0, 5.0, 5.0)
    angles = [deflection(pts[k - 1], pts[k], pts[k + 1]) for k in range(1, len(pts) - 1)]
    sharp = [g for g in angles if g > TABLE_TOP]
    assert sharp and len(sharp) < len(angles)
    corners_mod.forget_unit_sharpness()
    batches = []
    real = corners_mod._unit_sharpness_many

    def spy(g):
        batches.append(np.asarray(g).tolist())
        return real(g)

    monkeypatch.setattr(corners_mod, "_unit_sharpness_many", spy)
    _merge_corners(list(pts), [-1, 1, 2, 3, 4, -1], 0.5, turn, "turn")
    assert batches and sorted(batches[0]) == sorted(sharp)
    assert sorted(corners_mod._SHARPNESS_CACHE) == sorted(sharp)


def test_caps_are_exact_near_the_ends_and_never_let_an_end_in():
    """Each obstacle's cap on its extra inflation: a polygon footprint's is measured exactly
    wherever it is under EXACT_CAP_M, and one far away keeps its box's, which is no more than
    the exact cap (so its search polygon still keeps the start and goal out)."""
    import numpy as np
    import shapely

    from flypath.planners import flyable as fl
    from flypath.world.generate import generate_city

    sc = generate_city(size=800, seed=4)
    shapes = fl._Shapes.of(sc.world())
    ends = [np.asarray(sc.start, float), np.asarray(sc.goal, float)]
    caps = fl._caps(shapes, ends, 16)
    poly = shapes.poly
    d = np.array([[shapely.distance(shapely.Point(*e), shapes.geoms[k]) for k in
                   range(poly.shape[0])] for e in ends])
    exact = np.maximum((0.9 * d / fl.OFFSET_REACH - shapes.margin).min(axis=0), -shapes.margin)
    near = exact < fl.EXACT_CAP_M
    assert near.sum() >= 1 and (~near).sum() >= 10
    assert np.array_equal(caps[poly][near], exact[near])
    assert (caps[poly][~near] <= exact[~near] + 1e-9).all()  # (the same, to rounding, where
    # a box corner is the nearest point)
    assert (caps[poly][~near] >= fl.EXACT_CAP_M).all()


def test_the_default_inflation_is_the_scenes_below_mesh_size_and_the_citys_from_there():
    """0.3 m on the paper's scenes, 1 m on a city (and what was given, where given); the
    result's stats say which the rounds started from."""
    from flypath.planners import flyable as fl
    from flypath.spatial.navmesh import MESH_POLYGONS

    opts = fl.FlyableOptions()
    assert opts.inflation is None
    assert opts.inflation_for(MESH_POLYGONS - 1) == fl.SCENE_INFLATION_M == 0.3
    assert opts.inflation_for(MESH_POLYGONS) == fl.CITY_INFLATION_M == 1.0
    assert fl.FlyableOptions(inflation=0.5).inflation_for(10 * MESH_POLYGONS) == 0.5
    with pytest.raises(OptionError, match="inflation"):
        fl.FlyableOptions(inflation=-1.0)
    res = make_planner("flyable").solve(Problem.from_scenario(bundled_scenario("medium")), rng=0)
    assert res.success and res.options["inflation"] is None
    assert res.stats["base_inflation_m"] == 0.3


def test_a_city_whose_default_gives_no_route_is_repaired_again_from_the_scenes():
    """A 1 km city whose rounds from the city's 1 m find no certified route (made so here:
    their route is thrown away; on this city they once found none, before the rounds took
    back a growth that closes the way): the rounds start over from 0.3 m (before any
    fallback) and find one, which the result says."""
    from flypath.city import City
    from flypath.planners import flyable as fl
    from flypath.world.generate import generate_city

    sc = generate_city(size=1000, seed=3)
    seen: list[tuple[float, bool]] = []
    orig = fl._Search.rounds_from_default

    def spy(self):
        out = orig(self)
        seen.append((self.base, out[0] is not None))
        return (None, out[1]) if self.base == 1.0 else out

    import unittest.mock as um

    with um.patch.object(fl._Search, "rounds_from_default", spy):
        res = City(sc, options=fl.FlyableOptions(repair="global")).route(sc.start, sc.goal)
    assert seen == [(1.0, True), (0.3, True)]
    assert res.success and "fallback" not in res.stats and res.stats["base_inflation_m"] == 0.3
    assert not verify_path(sc.world(), res.segments).collides


@pytest.mark.parametrize("name, start, goal, slowest", [
    ("Boston_0_256", (1.0, 493.0), (483.0, 3.0), False),
    ("London_0_256", (205.0, 7.0), (219.0, 477.0), False),
    ("London_0_256", (141.0, 23.0), (223.0, 505.0), True)])
def test_real_street_maps_with_the_default_vehicle(name, start, goal, slowest):
    """Two of the longest official problems of the Moving AI street maps (imported at 2 m
    cells: a few blocks with long staircase outlines, the goal in a notch of one), planned as
    ``flypath plan`` plans them (the default vehicle: its curvature rate and clearance):
    ``flyable``'s own certified route, no fallback, exactly verified, near the lower bound.
    Before, staircase vertices in line stopped corners merging, a merged corner with no room
    named no obstacle (the rounds grew the route's first one), a corner beside the goal had
    to fit at speed, and a growth that closed a street ended the rounds: all fell back to
    ``g2-bezier-rrt``, which found nothing in 20-40 s. The third passes the map's top edge
    over a block's corner in a street 0.2 m wider than its margins: the fallback finds
    nothing there still, and then the rounds with every corner sized for the slowest speed
    from the first do."""
    from pathlib import Path

    from flypath.cli.common import vehicle_clearance
    from flypath.geometry import bezier
    from flypath.vehicle import load_vehicle
    from flypath.world import scenario_from_dict
    from flypath.world.importers import import_movingai

    maps = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "realmaps"
    sc = scenario_from_dict(import_movingai(maps / f"{name}.map", start=start, goal=goal,
                                            cell=2.0))
    vehicle = load_vehicle(None)
    sc, margin = vehicle_clearance(sc, vehicle, None)
    problem = Problem.from_scenario(sc, kappa_max=vehicle.kappa_max, safety_margin=margin,
                                    turn_jerk=vehicle.turn_jerk)
    res = make_planner("flyable").solve(problem, budget=Budget(max_iter=5000,
                                                               stop_at_first=True), rng=0)
    assert res.success and "fallback" not in res.stats, res.message
    assert res.stats.get("slowest", False) is slowest and res.iterations <= 5000
    assert verify_path(problem.world, res.segments).ok
    w = problem.world
    bound = lower_bound(w.obstacles, sc.start, sc.goal, w.lo, w.hi, margin=w.margin)[0]
    assert bezier.arc_length(res.segments).sum() <= 1.02 * bound


def test_nearest_points_of_rectangles_circles_and_polygons():
    """``_Shapes.nearest``: the point of each obstacle nearest a point outside it lies on its
    boundary, at the obstacle's distance from the point (shapely's, for all three kinds)."""
    import numpy as np
    import shapely

    from flypath.planners import flyable as fl

    obstacles = [Rect((10, 10), (20, 30)), Circle((50, 50), 7),
                 Polygon([(70, 10), (90, 10), (90, 30), (80, 20), (70, 30)])]
    world = World.from_obstacles([0, 0], [100, 100], obstacles)
    shapes = fl._Shapes.of(world)
    geoms = [shapely.box(10, 10, 20, 30), shapely.Point(50, 50).buffer(7, 4096),
             shapely.Polygon([(70, 10), (90, 10), (90, 30), (80, 20), (70, 30)])]
    rng = np.random.default_rng(0)
    for i, g in enumerate(geoms):
        pts = rng.uniform(0, 100, (200, 2))
        pts = pts[shapely.distance(g, shapely.points(pts)) > 0.5]
        foot = shapes.nearest(pts, np.full(len(pts), i))
        d = shapes.pair_distances(pts[:, None, :], np.full(len(pts), i))[:, 0]
        assert np.allclose(np.hypot(*(pts - foot).T), d, atol=1e-9)
        assert np.allclose(shapely.distance(g, shapely.points(pts)), d, atol=1e-3)
        assert shapely.distance(g.boundary, shapely.points(foot)).max() < 1e-3


def test_tightening_pulls_a_city_route_in_and_keeps_it_certified():
    """A city route's polyline wraps its obstacles at their inflation, which the sharpest of
    their corners needed: tightening moves the other vertices in towards the obstacles by what
    their curves keep clear, and keeps the route certified, exactly verified and no slower.
    On a 1 km city (seed 5) it is 0.4 % shorter than the route as the rounds found it."""
    import numpy as np

    from flypath.city import City
    from flypath.geometry import bezier
    from flypath.planners.flyable import FlyableOptions
    from flypath.world.generate import generate_city

    sc = generate_city(size=1000, seed=5)
    city = City(sc)
    tight = city.route(sc.start, sc.goal)
    plain = City(sc, options=FlyableOptions(tighten=False)).route(sc.start, sc.goal)
    assert tight.success and plain.success
    short, long_ = (float(bezier.arc_length(r.segments).sum()) for r in (tight, plain))
    assert short < 0.997 * long_, (short, long_)
    assert tight.stats["first_length_m"] == pytest.approx(short)
    check = SegmentChecker(city.world, kappa_max=city.kappa_max, mode="certified")
    assert (check.check_batch(tight.segments) == 0).all()
    assert verify_path(sc.world(), tight.segments).ok
    assert city.flight_time(tight.segments) <= city.flight_time(plain.segments) + 1e-6
    assert np.abs(bezier.curvature(tight.segments, np.linspace(0, 1, 33))).max() \
        <= city.kappa_max + 1e-9


def test_tightening_steps_back_where_a_corner_would_turn_sharper():
    """Vertices pulled in along a rounded corner come closer together, its corners' legs
    find less room, and a sharper corner is flown slower (a real street map's route: 2.3 s
    slower for 2 m shorter before the guard): such vertices step back, and the route flies
    no slower than the one the rounds found."""
    from pathlib import Path

    from flypath.cli.common import vehicle_clearance
    from flypath.trajectory import SpeedLimits, speed_profile
    from flypath.vehicle import load_vehicle
    from flypath.world import scenario_from_dict
    from flypath.world.importers import import_movingai

    maps = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "realmaps"
    sc = scenario_from_dict(import_movingai(maps / "London_0_256.map", start=(205.0, 7.0),
                                            goal=(219.0, 477.0), cell=2.0))
    vehicle = load_vehicle(None)
    sc, margin = vehicle_clearance(sc, vehicle, None)
    problem = Problem.from_scenario(sc, kappa_max=vehicle.kappa_max, safety_margin=margin,
                                    turn_jerk=vehicle.turn_jerk)
    budget = Budget(max_iter=5000, stop_at_first=True)
    tight = make_planner("flyable").solve(problem, budget=budget, rng=0)
    plain = make_planner("flyable", tighten=False).solve(problem, budget=budget, rng=0)
    limits = SpeedLimits.for_vehicle(vehicle)
    assert tight.success and plain.success and verify_path(problem.world, tight.segments).ok
    assert speed_profile(tight.segments, limits).duration_s <= \
        speed_profile(plain.segments, limits).duration_s + 1e-6


# -- the corridor -----------------------------------------------------------------------------


def _certified_and_verified(world, res, kappa_max):
    check = SegmentChecker(world, kappa_max=kappa_max, mode="certified")
    assert (check.check_batch(res.segments) == 0).all()
    assert verify_path(world, res.segments).ok


def test_a_city_trip_is_first_searched_in_a_corridor_about_it():
    """On a 2 km city the first search takes the 200 m corridor; the route is certified,
    exactly verified, and about as long as the one searched on the whole map's mesh (which a
    city keeping that mesh searches)."""
    from flypath.city import City
    from flypath.planners.flyable import FlyableOptions
    from flypath.world.generate import generate_city

    sc = generate_city(size=2000, seed=1)
    city = City(sc)
    res = city.route(sc.start, sc.goal)
    whole = City(sc, options=FlyableOptions(corridor=0.0)).route(sc.start, sc.goal)
    assert res.success and whole.success
    assert res.stats["corridor_m"] == 200.0 and whole.stats["corridor_m"] == 0.0
    _certified_and_verified(city.world, res, city.kappa_max)
    assert verify_path(sc.world(), res.segments).ok
    length, whole_length = (path_metrics(r.segments).length_m for r in (res, whole))
    assert length <= 1.01 * whole_length
    # a city that keeps the whole map's mesh searches it, not a corridor
    city.keep_mesh(landmarks=0)
    kept = city.route(sc.start, sc.goal)
    assert kept.success and kept.stats["corridor_m"] == 0.0


def _walled_field(gap_at: float):
    """A 3 km by 3 km map with 320 small boxes in a far corner (a meshed map) and a wall
    across the trip, from 300 m below the line to ``gap_at`` above it."""
    boxes = [Rect((2600 + 20 * i, 100 + 20 * j), (2605 + 20 * i, 105 + 20 * j))
             for i in range(16) for j in range(20)]
    wall = Rect((1400, 1200), (1420, 1500 + gap_at))
    return World.from_obstacles([0, 0], [3000, 3000], [*boxes, wall], margin=2.0)


@pytest.mark.parametrize("gap_at, half", [(300.0, 400.0), (196.5, 400.0), (150.0, 200.0)])
def test_a_corridor_whose_way_is_walled_is_searched_again_twice_as_wide(gap_at, half):
    """A wall ending 300 m from the line closes the 200 m corridor; one whose grown end
    (margin 2 m, inflation 1 m) comes 0.5 m from the corridor's wall leaves a polyline that
    close to it; both are searched again in the 400 m corridor. One ending 150 m from the
    line leaves the 200 m corridor's polyline clear of its walls. The route goes round the
    wall's end, as on the whole map."""
    world = _walled_field(gap_at)
    problem = Problem(world, [100, 1500], [2900, 1500])
    res = make_planner("flyable").solve(problem, rng=0)
    whole = make_planner("flyable", corridor=0.0).solve(problem, rng=0)
    assert res.status is PlanStatus.SOLVED and whole.status is PlanStatus.SOLVED
    assert res.stats["corridor_m"] == half
    assert verify_path(world, res.segments).ok
    assert path_metrics(res.segments).length_m == pytest.approx(
        path_metrics(whole.segments).length_m, rel=1e-6)


def test_a_corridor_that_gives_no_route_hands_over_to_the_whole_map(monkeypatch):
    """Where the rounds find no route in the corridor (its walls closing what the whole map
    leaves open), the search starts over on the whole map's mesh."""
    from flypath.planners import flyable

    world = _walled_field(-250.0)  # no wall across the 200 m corridor: it is taken
    problem = Problem(world, [100, 1500], [2900, 1500])
    rounds = flyable._Search.rounds_from_default
    seen = []

    def closed_in_a_corridor(self):
        segs, infl = rounds(self)
        seen.append(self.ring is not None)
        return (None, infl) if self.ring is not None else (segs, infl)

    monkeypatch.setattr(flyable._Search, "rounds_from_default", closed_in_a_corridor)
    res = make_planner("flyable").solve(problem, rng=0)
    assert res.status is PlanStatus.SOLVED and res.stats["corridor_m"] == 0.0
    assert seen[0] is True and seen[-1] is False
    assert verify_path(world, res.segments).ok


def test_a_route_is_one_chain_where_two_corners_meet_with_no_straight_between():
    """Tightening moved two corners together here, their ends 7e-15 m apart and no straight
    piece between (a hypothesis example): every segment still starts exactly where the one
    before it ends, and the last ends at the goal."""
    from flypath.vehicle import load_vehicle

    rects = [(15.0, 15.0, 2.0, 2.0), (15.0, 29.0, 14.0, 2.0), (44.0, 31.0, 2.0, 14.0),
             (60.5625, 73.875, 14.0, 2.0)]
    obstacles = [Rect((x, y), (x + w, y + h)) for x, y, w, h in rects]
    world = World.from_obstacles([0, 0], [100, 100], [*obstacles, Circle((50.0, 54.9375), 3.875)])
    turn = load_vehicle(None).with_kappa_max(0.5).turn_jerk
    problem = Problem(world, [5.0, 5.0], [95.0, 95.0], kappa_max=0.5, turn_jerk=turn)
    res = make_planner("flyable").solve(problem, budget=Budget(max_iter=300, stop_at_first=True),
                                        rng=0)
    assert res.status is PlanStatus.SOLVED
    segs = res.segments
    assert (segs[1:, 0] == segs[:-1, 3]).all()
    assert (segs[0, 0] == problem.start).all() and (segs[-1, 3] == problem.goal).all()
    assert verify_path(world, segs).ok


def test_short_corners_thread_the_passages_a_fast_corner_has_no_room_in():
    """``corners="short"`` on a generated city: no obstacle is grown for a faster corner, no
    default inflation, and the route goes between buildings the fast corners go
    around: shorter than the default's, within 1.01 of the shortest polyline (a lower bound),
    exactly verified, and slower to fly (its corners are sharper)."""
    from flypath.city import City
    from flypath.planners import flyable as fl
    from flypath.spatial.navmesh import MESH_POLYGONS, NavMesh
    from flypath.trajectory import SpeedLimits, speed_profile
    from flypath.vehicle import load_vehicle
    from flypath.world.generate import generate_city
    from flypath.world.shortest import avoided_polygons

    short = fl.FlyableOptions(corners="short")
    assert short.inflation_for(MESH_POLYGONS) == fl.SHORT_INFLATION_M == 0.0
    assert short.shares() == (0, fl.SHORT_CORNERS)
    sc = generate_city(size=1000, seed=0)
    fast_res = City(sc).route(sc.start, sc.goal)
    short_res = City(sc, options=short).route(sc.start, sc.goal)
    assert fast_res.success and short_res.success
    assert short_res.stats["base_inflation_m"] == 0.0
    world = sc.world()
    assert verify_path(world, short_res.segments).ok
    polys = avoided_polygons(world.obstacles, margin=sc.safety_margin, sides=16)
    bound = NavMesh.build(polys, world.lo, world.hi).polyline(sc.start, sc.goal).length
    fast, tight = (path_metrics(r.segments).length_m for r in (fast_res, short_res))
    assert bound <= tight <= 1.01 * bound < fast
    limits = SpeedLimits.for_vehicle(load_vehicle(None))
    assert speed_profile(short_res.segments, limits).duration_s \
        > speed_profile(fast_res.segments, limits).duration_s
