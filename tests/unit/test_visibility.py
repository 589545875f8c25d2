"""Visibility graphs among convex polygons, and the lower bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flypath.geometry.polygons import circle_polygon, rect_polygon
from flypath.spatial.visibility import shortest_path, visibility_graph
from flypath.world import Circle, Rect
from flypath.world.shortest import avoided_polygons, lower_bound, obstacle_polygons


def test_empty_map_is_the_straight_line():
    length, pts = lower_bound([], [0, 0], [3, 4], [0, 0], [10, 10])
    assert length == pytest.approx(5.0) and len(pts) == 2


def test_around_a_square_exactly():
    # a square between start and goal: the shortest path touches two corners
    length, pts = lower_bound([Rect((4, 4), (6, 6))], [0, 5], [10, 5], [0, 0], [10, 10])
    expected = 2 * math.hypot(4, 1) + 2.0
    assert length == pytest.approx(expected, rel=1e-12)
    assert {tuple(p) for p in pts[1:-1]} <= {(4, 6), (6, 6), (4, 4), (6, 4)}


def test_sliding_along_a_face_is_allowed():
    g = visibility_graph([0, 0], [10, 0], [rect_polygon([2, 0], [8, 3])], [0, 0], [10, 10])
    length, _ = shortest_path(g)
    assert length == pytest.approx(10.0)  # along the bottom face, touching it


def test_circle_lower_bound_is_below_the_true_detour():
    r = 2.0
    length, _ = lower_bound([Circle((5, 5), r)], [0, 5], [10, 5], [0, 0], [10, 10], sides=64)
    # exact: two tangents and an arc around the circle
    t = math.sqrt(5**2 - r**2)
    exact = 2 * t + r * (math.pi - 2 * math.acos(r / 5))
    assert length <= exact
    assert length > 0.995 * exact


def test_polygons():
    p = circle_polygon([0, 0], 1.0, 8, inscribed=False)
    assert np.allclose(np.hypot(*p.T), 1 / math.cos(math.pi / 8))
    q = circle_polygon([0, 0], 1.0, 8, inscribed=True)
    assert np.allclose(np.hypot(*q.T), 1.0)
    polys = obstacle_polygons([Rect((0, 0), (1, 2))], inflation=0.5)
    np.testing.assert_allclose(polys[0], [[-0.5, -0.5], [1.5, -0.5], [1.5, 2.5], [-0.5, 2.5]])
    with pytest.raises(ValueError):
        circle_polygon([0, 0], 1, 2, inscribed=True)


def test_walled_in_goal_has_no_path():
    walls = [Rect((6, 6), (8, 6.2)), Rect((6, 7.8), (8, 8)), Rect((6, 6), (6.2, 8)),
             Rect((7.8, 6), (8, 8))]
    length, pts = lower_bound(walls, [1, 1], [7, 7], [0, 0], [10, 10])
    assert length == math.inf and len(pts) == 0


@pytest.mark.parametrize("scene, expected", [("low", 115.69), ("medium", 116.25),
                                             ("high", 114.59), ("irregular", 119.84)])
def test_reference_lower_bounds(scene, expected):
    from flypath.world import bundled_scenario

    s = bundled_scenario(scene)
    w = s.world()
    length, pts = lower_bound(w.obstacles, s.start, s.goal, w.lo, w.hi)
    assert length == pytest.approx(expected, abs=0.01)
    straight = math.dist(s.start, s.goal)
    assert length >= straight


# -- the A* search against the dense reference ------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from flypath.spatial.visibility import shortest_polyline  # noqa: E402


@st.composite
def polygon_scenes(draw):
    """Rectangles (some overlapping, some touching the border) and regular polygons on a 1 cm
    grid in a 30 m map; start and goal anywhere outside them."""
    gen = np.random.default_rng(draw(st.integers(0, 10_000)))
    polys = []
    for _ in range(draw(st.integers(0, 25))):
        if gen.uniform() < 0.7:
            lo = np.round(gen.uniform(-2, 28, 2), 2)
            polys.append(rect_polygon(lo, lo + np.round(gen.uniform(0.5, 8, 2), 2)))
        else:
            c = np.round(gen.uniform(0, 30, 2), 2)
            polys.append(circle_polygon(c, gen.uniform(0.5, 4), int(gen.integers(3, 12)),
                                        inscribed=bool(gen.integers(2))))
    start = np.round(gen.uniform(0, 30, 2), 2)
    goal = np.round(gen.uniform(0, 30, 2), 2)
    return polys, start, goal


def _astar_equals_dense(polys, start, goal, tol):  # type: ignore[no-untyped-def]
    """Assert the A* search finds the dense graph's shortest length (to ``tol``), or no route
    where it has none; its polyline, or None where there is no route."""
    want, _ = shortest_path(visibility_graph(start, goal, polys, [0, 0], [30, 30]))
    got = shortest_polyline(start, goal, polys, [0, 0], [30, 30])
    if not np.isfinite(want):
        assert not got.found
        return None
    assert got.length == pytest.approx(want, rel=tol, abs=tol)
    return got


@settings(max_examples=300, deadline=None)
@given(scene=polygon_scenes())
def test_astar_length_equals_dense_dijkstra(scene):
    polys, start, goal = scene
    got = _astar_equals_dense(polys, start, goal, 1e-12)
    if got is None:
        return
    # the polyline is what it claims: from start to goal, of the length reported
    assert np.array_equal(got.points[0], start) and np.array_equal(got.points[-1], goal)
    assert float(np.hypot(*np.diff(got.points, axis=0).T).sum()) == pytest.approx(got.length)


def test_astar_on_a_city_is_bounded_and_exact():
    """On a generated city the bounded search finds the route the unbounded one finds."""
    from flypath.world.generate import generate_city

    s = generate_city(400, seed=3)
    w = s.world()
    polys = avoided_polygons(w.obstacles, sides=16, margin=0.3)
    got = shortest_polyline(s.start, s.goal, polys, w.lo, w.hi)
    dense = visibility_graph(s.start, s.goal, polys, w.lo, w.hi)
    want, _ = shortest_path(dense)
    assert got.length == pytest.approx(want, rel=1e-12)
    assert got.expanded < got.nodes  # A* did not need every vertex


# -- polygons that are not convex, with holes ---------------------------------------------------

import shapely  # noqa: E402

from flypath.spatial.visibility import Polygons, search_shapes  # noqa: E402


@st.composite
def footprint_scenes(draw):
    """Star-shaped non-convex polygons, L shapes and courtyards (holes) on a 1 cm grid, some
    overlapping, in a 30 m map; start and goal anywhere outside them."""
    gen = np.random.default_rng(draw(st.integers(0, 10_000)))
    geoms = []
    for _ in range(draw(st.integers(1, 8))):
        c = np.round(gen.uniform(2, 28, 2), 2)
        kind = gen.integers(3)
        if kind == 0:
            k = int(gen.integers(5, 10))
            a = np.sort(gen.uniform(0, 2 * np.pi, k))
            r = gen.uniform(0.8, 5, k)
            g = shapely.Polygon(np.round(c + np.column_stack([r * np.cos(a), r * np.sin(a)]), 2))
        elif kind == 1:
            s = float(np.round(gen.uniform(3, 8), 2))
            g = shapely.box(*c, *(c + s)).difference(shapely.box(*(c + 1), *(c + s + 1)))
        else:
            s = float(np.round(gen.uniform(4, 9), 2))
            g = shapely.box(*c, *(c + s)).difference(shapely.box(*(c + 1), *(c + s - 1)))
        if g.is_valid and isinstance(g, shapely.Polygon) and g.area > 0:
            geoms.append(shapely.geometry.polygon.orient(g, 1.0))
    rings = [[np.asarray(g.exterior.coords)[:-1]] + [np.asarray(h.coords)[:-1]
                                                     for h in g.interiors] for g in geoms]
    convex = [len(r) == 1 and g.convex_hull.area - g.area < 1e-12 for r, g in
              zip(rings, geoms, strict=True)]
    start = np.round(gen.uniform(0, 30, 2), 2)
    goal = np.round(gen.uniform(0, 30, 2), 2)
    return Polygons.of(rings, convex), geoms, start, goal


@settings(max_examples=200, deadline=None)
@given(scene=footprint_scenes())
def test_astar_among_non_convex_polygons_equals_the_ring_reference(scene):
    """The search over convex pieces and seams gives the dense ring-based reference's length,
    and its polyline enters no polygon (shapely: it misses them shrunk by 1e-7 m)."""
    polys, geoms, start, goal = scene
    got = _astar_equals_dense(polys, start, goal, 1e-9)
    if got is None:
        return
    inner = shapely.union_all([g.buffer(-1e-7) for g in geoms])
    assert not shapely.intersects(inner, shapely.LineString(got.points))


def test_search_shapes_are_convex_pieces_and_seams():
    ell = shapely.Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)])
    polys = Polygons.of([[np.asarray(ell.exterior.coords)[:-1]]], [False])
    pieces, seams = search_shapes(polys)
    assert pieces.convex.all() and len(pieces) == 2 and seams.shape == (1, 4)
    (seam,) = seams
    assert sorted([tuple(seam[:2]), tuple(seam[2:])]) == [(0.0, 0.0), (1.0, 1.0)]
    # the straight line from (-1, -1) to (2, 2) runs along that seam, through the L's inside,
    # touching no piece's interior: the seam blocks it, and the route goes round
    line = shortest_polyline([-1, -1], [2, 2], polys, [-2, -2], [6, 6])
    assert line.length > 3 * math.sqrt(2) + 1e-6
    assert not shapely.intersects(ell.buffer(-1e-7), shapely.LineString(line.points))


def test_convex_decompositions_at_once_are_each_polygons_own():
    """Decomposed together (one triangulation call, one vertex numbering across polygons that
    share vertices: touching L shapes, a courtyard, a turned star) the pieces and seams are
    each polygon's own, and the pieces cover it exactly."""
    from flypath.geometry.polygons import convex_decomposition, convex_decompositions

    ell = [(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)]
    twin = [(4, 0), (8, 0), (8, 4), (7, 4), (7, 1), (4, 1)]  # shares the edge x = 4, y 0-1
    court = ([(10, 0), (16, 0), (16, 6), (10, 6)], [[(12, 2), (12, 4), (14, 4), (14, 2)]])
    a = np.linspace(0, 2 * math.pi, 11)[:-1] + 0.3
    r = np.where(np.arange(10) % 2 == 0, 3.0, 1.2)
    star = np.column_stack([20 + r * np.cos(a), 3 + r * np.sin(a)])
    items = [(ell, []), (twin, []), court, (star, [])]
    together = convex_decompositions(items)
    assert len(together) == len(items)
    for (ext, holes), (pieces, seams) in zip(items, together, strict=True):
        alone, alone_seams = convex_decomposition(ext, holes)
        assert len(pieces) == len(alone) and len(pieces) > 1
        for p, q in zip(pieces, alone, strict=True):
            assert np.array_equal(p, q)
        assert np.array_equal(seams, alone_seams)
        union = shapely.union_all([shapely.Polygon(p) for p in pieces])
        assert union.symmetric_difference(shapely.Polygon(ext, holes)).area < 1e-9
    assert convex_decompositions([]) == []


def test_lower_bound_has_no_seams_between_touching_obstacles():
    """Two rectangles touching along y = 2: the old search slid along the shared edge (length
    10); merged, the route goes round (2 sqrt 8 + 6)."""
    walls = [Rect((2, 0), (8, 2)), Rect((2, 2), (8, 4))]
    length, _ = lower_bound(walls, [0, 2], [10, 2], [0, 0], [10, 6])
    assert length == pytest.approx(2 * math.sqrt(8) + 6)
    # with a margin the offsets are inscribed arcs: below the exact offset's length
    m_length, _ = lower_bound(walls, [0, 2], [10, 2], [0, -1], [10, 8], margin=0.5)
    assert length < m_length < 2 * math.hypot(2, 2.5) + 6 + 2 * 0.5 * math.pi / 4 + 1e-9
