"""Local repair (``flypath.planners.stretch``): the stretches a round re-searches, the splice, and
``flyable``'s rounds with it (every round's polyline free of its search polygons, the route
certified and exactly verified, against the whole-route search)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flypath.checking import verify_path
from flypath.city import City
from flypath.geometry import bezier
from flypath.planners import flyable as fl
from flypath.planners import stretch
from flypath.planners.base import Problem
from flypath.spatial.visibility import shortest_polyline
from flypath.world.generate import generate_city
from flypath.world.obstacles import Rect, World


def test_stretches_take_extra_legs_each_side():
    # 10 legs (vertices 0..10); blocked legs 4 and 5 -> vertices 2..8 with 2 extra legs
    for merge in (True, False):
        assert stretch.stretches(np.array([4, 5]), 10, extra=2, merge=merge) == [(2, 8)]
        # far apart runs stay apart
        assert stretch.stretches(np.array([1, 8]), 10, extra=1, merge=merge) == \
            [(0, 3), (7, 10)]
        # runs with no vertex between them that touches no blocked leg are one
        assert stretch.stretches(np.array([2, 4]), 10, extra=1, merge=merge) == [(1, 6)]
        assert stretch.stretches(np.zeros(0, dtype=np.int64), 10, merge=merge) == []
    # runs whose stretches would meet are one; without merging they share an anchor
    assert stretch.stretches(np.array([2, 5]), 10, extra=1) == [(1, 7)]
    assert stretch.stretches(np.array([2, 5]), 10, extra=1, merge=False) == [(1, 4), (4, 7)]
    assert stretch.stretches(np.array([2, 5]), 10, extra=3, merge=False) == [(0, 4), (4, 9)]


@given(st.sets(st.integers(0, 29), min_size=1), st.integers(1, 4), st.booleans())
def test_property_stretch_anchors_touch_no_blocked_leg(blocked, extra, merge):
    legs = 30
    b = np.array(sorted(blocked))
    out = stretch.stretches(b, legs, extra, merge)
    covered = set()
    for k, (a, z) in enumerate(out):
        assert 0 <= a < z <= legs
        for v in (a, z):  # an anchor: the start, the goal, or between unblocked legs
            assert v in (0, legs) or (v - 1 not in blocked and v not in blocked)
        if k:
            assert out[k - 1][1] <= a  # in route order, an anchor shared at most
        covered |= set(range(a, z))
    assert blocked <= covered  # every blocked leg is in a stretch


def test_splice_replaces_the_stretches_and_keeps_the_anchors_owners():
    pts = np.array([[float(k), 0.0] for k in range(8)])
    owner = np.array([-1, 10, 11, 12, 13, 14, 15, -1])
    sub1 = np.array([[1.0, 0.0], [1.5, 1.0], [3.0, 0.0]])
    sub2 = np.array([[5.0, 0.0], [6.0, 2.0], [6.5, 2.0], [7.0, 0.0]])
    p, o = stretch.splice(pts, owner, [(1, 3, sub1, np.array([-1, 40, -1])),
                                       (5, 7, sub2, np.array([-1, 41, 42, -1]))])
    assert p.tolist() == [[0, 0], [1, 0], [1.5, 1], [3, 0], [4, 0], [5, 0], [6, 2], [6.5, 2],
                          [7, 0]]
    assert o.tolist() == [-1, 10, 40, 12, 13, 14, 41, 42, -1]
    # a shared anchor (vertex 3) is there once
    sub3 = np.array([[3.0, 0.0], [4.0, 1.0], [5.0, 0.0]])
    p, o = stretch.splice(pts, owner, [(1, 3, sub1, np.array([-1, 40, -1])),
                                       (3, 5, sub3, np.array([-1, 43, -1]))])
    assert p.tolist() == [[0, 0], [1, 0], [1.5, 1], [3, 0], [4, 1], [5, 0], [6, 0], [7, 0]]
    assert o.tolist() == [-1, 10, 40, 12, 43, 14, 15, -1]


def test_a_splice_that_goes_out_and_back_along_the_same_way_loses_the_loop():
    """Two stretches sharing an anchor may each reach it from the same side: the spliced
    polyline goes out to the anchor and back (a 180-degree corner no spiral can fly). The
    loop is cut out: the route goes on from where it first passed that point."""
    pts = np.array([[0.0, 0.0], [4.0, 0.0], [6.0, 1.0], [10.0, 0.0]])
    owner = np.array([-1, 10, 11, -1])
    out = np.array([[0.0, 0.0], [5.0, 2.0], [6.0, 1.0]])  # to the shared anchor, vertex 2
    back = np.array([[6.0, 1.0], [5.0, 2.0], [10.0, 0.0]])  # and back the same way
    p, o = stretch.splice(pts, owner, [(0, 2, out, np.array([-1, 40, -1])),
                                       (2, 3, back, np.array([-1, 40, -1]))])
    assert p.tolist() == [[0, 0], [5, 2], [10, 0]]
    assert o.tolist() == [-1, 40, -1]


@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=2, max_size=30))
def test_property_without_loops_keeps_a_path_of_the_same_legs(cells):
    """Whatever the polyline, the loops cut out leave a polyline from the same start to the
    same goal, no vertex twice, every leg one of the polyline's own legs or a join at a vertex
    passed twice (so free wherever the polyline was), and no longer."""
    pts = np.array(cells, dtype=float)
    owner = np.arange(pts.shape[0])
    p, o = stretch.without_loops(pts, owner)
    assert p[0].tolist() == pts[0].tolist() and p[-1].tolist() == pts[-1].tolist()
    assert len({tuple(v) for v in p.tolist()}) == p.shape[0]
    legs = {(tuple(a), tuple(b)) for a, b in zip(pts[:-1].tolist(), pts[1:].tolist(),
                                                 strict=True)}
    assert all((tuple(a), tuple(b)) in legs
               for a, b in zip(p[:-1].tolist(), p[1:].tolist(), strict=True))
    length = lambda q: float(np.hypot(*np.diff(q, axis=0).T).sum())  # noqa: E731
    assert length(p) <= length(pts) + 1e-9
    assert all(pts[k].tolist() == v for k, v in zip(o.tolist(), p.tolist(), strict=True))


def test_blocked_legs_are_those_meeting_a_grown_polygon():
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]])
    grown = np.array([shapely.box(4.0, -1.0, 6.0, 1.0), shapely.box(20.0, 12.0, 22.0, 14.0),
                      shapely.box(9.0, 9.0, 11.0, 11.0)])
    assert stretch.blocked_legs(pts, grown).tolist() == [0, 1, 2]
    assert stretch.blocked_legs(pts, grown[1:2]).tolist() == []
    touching = np.array([shapely.box(20.0, 10.0, 21.0, 11.0)])  # touching counts
    assert stretch.blocked_legs(pts, touching).tolist() == [2]


def test_kept_in_looks_only_at_the_box_sides_inside_the_map():
    lo, hi = np.array([10.0, 0.0]), np.array([50.0, 40.0])
    map_lo, map_hi = np.array([0.0, 0.0]), np.array([100.0, 40.0])
    near_map_edge = np.array([[20.0, 1.0], [30.0, 39.0]])  # sides on the map's edge: free
    assert not stretch.kept_in(near_map_edge, lo, hi, map_lo, map_hi, pad=10.0)
    near_inner_side = np.array([[12.0, 20.0]])  # 2 m from the box's west side, inside the map
    assert stretch.kept_in(near_inner_side, lo, hi, map_lo, map_hi, pad=10.0)


def _free_of(points: np.ndarray, polys: list[shapely.Geometry]) -> bool:
    """No leg of the polyline enters a polygon's interior (sliding along an edge is free)."""
    legs = shapely.linestrings(np.stack([points[:-1], points[1:]], axis=1))
    inner = shapely.union_all([p.buffer(-1e-6) for p in polys])
    return not bool(shapely.intersects(legs, inner).any())


def _rounds(city: City, a, b, monkeypatch) -> tuple[object, list[tuple[np.ndarray, list]]]:
    """flyable's route and, per round, its polyline and the search polygons it is of."""
    seen: list[tuple[np.ndarray, list]] = []
    orig = fl._Search.polyline

    def recorded(self, infl, sides):
        line = orig(self, infl, sides)
        if line.found:
            seen.append((line.points.copy(),
                         list(fl._polygons(self.search_shapes, infl, sides).geoms())))
        return line

    monkeypatch.setattr(fl._Search, "polyline", recorded)
    return city.route(a, b), seen


@pytest.mark.parametrize("seed", [0, 2, 5])
def test_local_repair_rounds_are_free_and_the_route_verified(seed, monkeypatch):
    sc = generate_city(size=1000, seed=seed)
    # the default vehicle: full-speed corners need repair rounds, from 0.3 m several (from a
    # city's default 1 m, fewer)
    opts = fl.FlyableOptions(inflation=fl.SCENE_INFLATION_M)
    city = City(sc, options=opts)
    res, seen = _rounds(city, sc.start, sc.goal, monkeypatch)
    assert res.success and res.iterations >= 3 and len(seen) == res.iterations
    for points, polys in seen:
        assert np.array_equal(points[0], sc.start) and np.array_equal(points[-1], sc.goal)
        assert _free_of(points, polys)
    assert verify_path(sc.world(), res.segments).ok
    # against the whole-route search of every round: about as short (the local rounds keep
    # the legs no grown obstacle blocks; a whole search may find another way)
    glob = City(sc, options=fl.FlyableOptions(inflation=fl.SCENE_INFLATION_M, repair="global")
                ).route(sc.start, sc.goal)
    assert glob.success
    mine = float(bezier.arc_length(res.segments).sum())
    theirs = float(bezier.arc_length(glob.segments).sum())
    assert mine <= 1.02 * theirs


def test_on_a_city_mesh_the_stretches_are_searched_on_the_rounds_cut_mesh(monkeypatch):
    # a 1 km city is searched on a mesh: each round's stretches on that mesh, cut once per
    # round, between their anchors (no box); the rounds stay free and the route verified
    calls: list[bool] = []
    orig = fl._Search.mesh_stretch

    def counted(self, s, g, infl, sides, cap):
        line = orig(self, s, g, infl, sides, cap)
        calls.append(line is not None and line.found)
        return line

    monkeypatch.setattr(fl._Search, "mesh_stretch", counted)
    sc = generate_city(size=1000, seed=0)
    res, seen = _rounds(City(sc), sc.start, sc.goal, monkeypatch)
    assert res.success and calls and all(calls)
    for points, polys in seen:
        assert _free_of(points, polys)
    assert verify_path(sc.world(), res.segments).ok


def _in_boxes(monkeypatch) -> None:
    """Stretches searched in their boxes, as on a map searched without a mesh."""
    monkeypatch.setattr(fl._Search, "mesh_stretch", lambda self, *a: None)


@pytest.mark.parametrize("setting", ["BOX_SHAPES", "SPLIT_SHAPES"])
def test_long_stretches_on_a_mesh_of_their_box_or_run_by_run(setting, monkeypatch):
    # searched in boxes, every stretch counts as long: re-searched between its anchors on a
    # mesh of its box (BOX_SHAPES), or a stretch of several runs re-searched run by run
    # (SPLIT_SHAPES)
    _in_boxes(monkeypatch)
    monkeypatch.setattr(stretch, setting, 0)
    sc = generate_city(size=1000, seed=0)
    city = City(sc)
    res, seen = _rounds(city, sc.start, sc.goal, monkeypatch)
    assert res.success and res.iterations >= 3
    for points, polys in seen:
        assert _free_of(points, polys)
    assert verify_path(sc.world(), res.segments).ok


def test_a_stretch_kept_in_by_its_boxes_is_searched_whole(monkeypatch):
    # boxes too tight for any detour: every local round gives up and the round searches the
    # whole route, as repair="global" does, so the routes are the same
    _in_boxes(monkeypatch)
    monkeypatch.setattr(stretch, "PADS_M", (0.0,))
    monkeypatch.setattr(stretch, "kept_in", lambda *a: True)
    monkeypatch.setattr(stretch, "BOX_SHAPES", 10 ** 9)
    sc = generate_city(size=1000, seed=2)
    mine = City(sc, options=fl.FlyableOptions(inflation=fl.SCENE_INFLATION_M)
                ).route(sc.start, sc.goal)
    glob = City(sc, options=fl.FlyableOptions(inflation=fl.SCENE_INFLATION_M, repair="global")
                ).route(sc.start, sc.goal)
    assert mine.success and mine.iterations == glob.iterations
    assert np.array_equal(mine.segments, glob.segments)


@st.composite
def _boxes(draw):
    n = draw(st.integers(3, 10))
    out = []
    for _ in range(n):
        x = draw(st.integers(2, 16)) * 5.0
        y = draw(st.integers(2, 16)) * 5.0
        w = draw(st.integers(1, 3)) * 3.0
        h = draw(st.integers(1, 3)) * 3.0
        out.append(Rect((x, y), (x + w, y + h)))
    return out


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_boxes(), st.integers(0, 10 ** 6))
def test_property_a_local_round_is_free_and_no_shorter_than_the_shortest(obstacles, seed):
    # one local round on small worlds: grow a few obstacles on the route, re-search; the
    # spliced polyline is free of the grown search polygons and no shorter than the
    # shortest polyline around them (it is one of the polylines around them)
    world = World.from_obstacles((0.0, 0.0), (100.0, 100.0), obstacles)
    start, goal = np.array([2.0, 2.0]), np.array([98.0, 98.0])
    problem = Problem(world, start, goal, kappa_max=0.2)
    kernel, kargs = fl.SegmentChecker(world, kappa_max=0.2, mode="certified").kernel()
    s = fl._Search(problem, fl.FlyableOptions(), fl.BudgetClock(fl.Budget()), None, kernel,
                   kargs)
    infl = np.full(len(obstacles), 0.3)
    first = s.polyline(infl, 16)
    if not first.found:
        return
    rng = np.random.default_rng(seed)
    on_route = [int(o) for o in first.owner if o >= 0]
    if not on_route:
        return
    grow = rng.choice(on_route, size=min(3, len(on_route)), replace=False)
    infl2 = infl.copy()
    infl2[grow] += rng.uniform(0.5, 4.0, size=grow.shape[0])
    line = s.polyline(infl2, 16)
    polys = fl._polygons(s.search_shapes, infl2, 16)
    ref = shortest_polyline(start, goal, polys, world.lo, world.hi)
    assert line.found or not ref.found
    if line.found:
        assert _free_of(line.points, list(polys.geoms()))
        assert line.length >= ref.length - 1e-6
        assert np.array_equal(line.points[0], start) and np.array_equal(line.points[-1], goal)


def test_where_local_repair_finds_no_route_the_whole_route_rounds_run(monkeypatch):
    # the local rounds made to find nothing: the rounds run again from the default inflation,
    # each searching the whole route, and give a route of repair="global"'s length (the same
    # up to ties: they start from the meshes the local rounds left)
    sc = generate_city(size=1000, seed=2)
    glob = City(sc, options=fl.FlyableOptions(inflation=fl.SCENE_INFLATION_M, repair="global")
                ).route(sc.start, sc.goal)
    orig = fl._Search.rounds_from_default
    passes: list[bool] = []

    def local_finds_nothing(self):
        passes.append(self.whole)
        segs, infl = orig(self)
        return (segs, infl) if self.whole else (None, infl)

    monkeypatch.setattr(fl._Search, "rounds_from_default", local_finds_nothing)
    res = City(sc, options=fl.FlyableOptions(inflation=fl.SCENE_INFLATION_M)
               ).route(sc.start, sc.goal)
    assert passes == [False, True] and res.success
    assert verify_path(sc.world(), res.segments).ok
    mine = float(bezier.arc_length(res.segments).sum())
    assert mine == pytest.approx(float(bezier.arc_length(glob.segments).sum()), rel=1e-3)
    assert res.iterations > glob.iterations  # the local rounds counted too


def test_a_round_with_corners_short_of_room_also_grows_what_the_rest_collides_with(
        monkeypatch):
    """A round whose polyline has corners with no room for their spirals grows, besides their
    obstacles, those the rest of the route's corners collide with (the pieces between them
    smoothed and checked): on a 1 km city that needs such rounds, fewer rounds than when such
    a round grows only the corners with no room, and a verified route."""
    sc = generate_city(size=1000, seed=9)
    named: list[int] = []
    orig = fl._Search.collisions_apart

    def spied(self, pts, owners, at, fit):
        out = orig(self, pts, owners, at, fit)
        named.append(len(out))
        return out

    monkeypatch.setattr(fl._Search, "collisions_apart", spied)
    res = City(sc).route(sc.start, sc.goal)
    assert res.success and verify_path(sc.world(), res.segments).ok
    assert named and max(named) > 0
    monkeypatch.setattr(fl._Search, "collisions_apart", lambda self, *a: [])
    alone = City(sc).route(sc.start, sc.goal)
    assert alone.success and res.iterations < alone.iterations


def test_the_anytime_loop_shortens_a_locally_repaired_city_route(monkeypatch):
    """After local repair, a whole search at a smaller inflation does not find the polyline
    the local rounds kept (it collides elsewhere): the anytime trials keep the polyline and
    re-search only the stretches about the corners of the obstacle they shrink. On a 1 km city,
    with 40 rounds past the first route (an iteration budget: the same every run), the route
    gets shorter, each trial's polyline no longer than the last, and the route stays certified
    and exactly verified."""
    from flypath.checking import OK, SegmentChecker
    from flypath.planners.base import Budget

    sc = generate_city(size=1000, seed=0)
    city = City(sc)
    first = city.route(sc.start, sc.goal)
    rounds = int(first.stats["rounds"])
    lengths = []
    shrunk = fl._Search.shrunk_polyline

    def spy(self, infl, sides, i):
        line = shrunk(self, infl, sides, i)
        if line is not None:
            lengths.append((self.last[0].length, line.length))
        return line

    monkeypatch.setattr(fl._Search, "shrunk_polyline", spy)
    res = city.route(sc.start, sc.goal, budget=Budget(max_iter=rounds + 40, stop_at_first=False))
    l1 = float(bezier.arc_length(first.segments).sum())
    l2 = float(bezier.arc_length(res.segments).sum())
    assert res.success and res.stats["first_length_m"] == pytest.approx(l1)
    assert l2 < 0.99 * l1, (l1, l2)
    assert lengths and all(new <= old + 1e-9 for old, new in lengths)
    assert res.iterations <= rounds + 41
    check = SegmentChecker(city.world, kappa_max=city.kappa_max, mode="certified")
    assert all(check.check(s) == OK for s in res.segments)
    assert verify_path(sc.world(), res.segments).ok
