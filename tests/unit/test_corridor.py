"""The corridor about a trip (flypath.spatial.corridor) against shapely's exact geometry, and
the corridor's mesh (NavMesh.build's ``region``) against the whole map's with the outside of
the corridor made an obstacle."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flypath.geometry.polygons import rect_polygon
from flypath.spatial import visibility as vis
from flypath.spatial.corridor import boxes_meet, corridor, map_share, wall_clearance
from flypath.spatial.navmesh import NavMesh
from flypath.world.shortest import _is_convex, _rings

LO, HI = np.array([0.0, 0.0]), np.array([1000.0, 600.0])
_X = st.floats(0.0, 1000.0)
_Y = st.floats(0.0, 600.0)


def _rectangle(s, g, half):
    s, g = np.asarray(s, dtype=float), np.asarray(g, dtype=float)
    u = (g - s) / np.hypot(*(g - s))
    n = np.array([-u[1], u[0]])
    return shapely.Polygon([s - half * u - half * n, g + half * u - half * n,
                            g + half * u + half * n, s - half * u + half * n])


@settings(max_examples=80, deadline=None)
@given(st.tuples(_X, _Y), st.tuples(_X, _Y), st.floats(1.0, 800.0))
def test_the_corridor_is_the_rectangle_about_the_trip_clipped_to_the_map(s, g, half):
    assume(math.hypot(g[0] - s[0], g[1] - s[1]) > 1e-3)
    ring = corridor(s, g, half, LO, HI)
    want = _rectangle(s, g, half).intersection(shapely.box(*LO, *HI))
    assert ring is not None
    poly = shapely.Polygon(ring)
    assert poly.is_valid and shapely.is_ccw(poly.exterior)
    assert poly.area == pytest.approx(want.area, rel=1e-9, abs=1e-6)
    assert map_share(ring, LO, HI) == pytest.approx(want.area / 600_000.0, rel=1e-9, abs=1e-12)
    assert poly.symmetric_difference(want).area < 1e-6 * max(want.area, 1.0)
    assert (ring >= LO).all() and (ring <= HI).all()
    for p in (s, g):
        assert poly.buffer(1e-9).contains(shapely.Point(p))


def test_no_corridor_for_a_trip_of_no_length():
    assert corridor([5.0, 5.0], [5.0, 5.0], 100.0, LO, HI) is None


@settings(max_examples=60, deadline=None)
@given(st.tuples(_X, _Y), st.tuples(_X, _Y), st.floats(5.0, 300.0),
       st.lists(st.tuples(_X, _Y, st.floats(0.5, 200.0), st.floats(0.5, 200.0)), min_size=1,
                max_size=30))
def test_boxes_meet_the_corridor_as_shapely_says(s, g, half, raw):
    assume(math.hypot(g[0] - s[0], g[1] - s[1]) > 1.0)
    ring = corridor(s, g, half, LO, HI)
    assert ring is not None
    boxes = np.array([[x, y, x + w, y + h] for x, y, w, h in raw])
    want = shapely.intersects(shapely.Polygon(ring), shapely.box(*boxes.T))
    got = boxes_meet(boxes, ring)
    # a box within rounding of the corridor's edge may go either way
    near = shapely.distance(shapely.Polygon(ring).exterior, shapely.box(*boxes.T)) < 1e-6
    assert np.array_equal(got[~near], want[~near])


def test_wall_clearance_leaves_out_the_maps_own_edges():
    ring = corridor([100.0, 300.0], [900.0, 300.0], 100.0, LO, HI)
    # the walls are y = 200 and y = 400; its ends, clipped at x = 0 and 1000, the map's edges
    line = np.array([[100.0, 300.0], [500.0, 390.0], [900.0, 300.0]])
    assert wall_clearance(line, ring, LO, HI) == pytest.approx(10.0)
    # a trip from edge to edge: the corridor's ends are the map's edges, not walls
    ring = corridor([0.0, 300.0], [1000.0, 300.0], 100.0, LO, HI)
    line = np.array([[0.0, 300.0], [1000.0, 300.0]])
    assert wall_clearance(line, ring, LO, HI) == pytest.approx(100.0)


def test_wall_clearance_of_a_leg_passing_a_corridor_corner():
    """A leg's nearest approach to a wall can be at the wall's end, mid-leg."""
    ring = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 50.0], [0.0, 50.0]]) + [200.0, 200.0]
    line = np.array([[250.0, 225.0], [310.0, 255.0], [250.0, 240.0]])
    got = wall_clearance(line, ring, LO, HI)
    walls = shapely.LineString(np.vstack([ring, ring[:1]]))
    assert got == pytest.approx(shapely.distance(walls, shapely.LineString(line)))


def _outside(ring):
    """The map outside ``ring`` as polygons (for the whole map's mesh)."""
    rest = shapely.box(*LO, *HI).difference(shapely.Polygon(ring))
    parts = list(shapely.get_parts(rest))
    rings = [_rings(p) for p in parts]
    return rings


def test_a_corridors_mesh_finds_the_lengths_of_the_map_with_the_outside_blocked():
    rng = np.random.default_rng(11)
    for _ in range(25):
        s, g = rng.uniform([50, 50], [950, 550]), rng.uniform([50, 50], [950, 550])
        ring = corridor(s, g, float(rng.uniform(20, 150)), LO, HI)
        assert ring is not None
        boxes = [rect_polygon(c, c + rng.uniform(5, 60, 2)) for c in rng.uniform(0, 950, (25, 2))]
        boxes = [b for b in boxes if not any(
            shapely.Polygon(b).buffer(1e-6).contains(shapely.Point(p)) for p in (s, g))]
        region = NavMesh.build(boxes, LO, HI, region=ring)
        got = region.polyline(s, g)
        rings = [[b] for b in boxes] + _outside(ring)
        whole = vis.Polygons.of(rings, [_is_convex(r) for r in rings])
        want = NavMesh.build(whole, LO, HI).polyline(s, g)
        assert got.found == want.found
        if want.found:
            assert got.length == pytest.approx(want.length, abs=1e-6)
            inside = shapely.Polygon(ring).buffer(1e-6)
            assert inside.contains(shapely.LineString(got.points))


def test_points_outside_a_corridors_mesh_are_not_found():
    ring = corridor([100.0, 300.0], [900.0, 300.0], 50.0, LO, HI)
    mesh = NavMesh.build([rect_polygon([400.0, 280.0], [420.0, 320.0])], LO, HI, region=ring)
    assert mesh.polyline([100.0, 300.0], [900.0, 300.0]).found
    assert not mesh.polyline([100.0, 300.0], [500.0, 500.0]).found


def test_a_region_of_fewer_than_three_vertices_or_not_convex_anticlockwise_is_refused():
    with pytest.raises(ValueError, match="3 or more"):
        NavMesh.build([], LO, HI, region=[[0.0, 0.0], [1.0, 1.0]])
    square = np.array([[10.0, 10.0], [90.0, 10.0], [90.0, 90.0], [10.0, 90.0]])
    for bad in (square[::-1], square[[0, 2, 1, 3]]):
        with pytest.raises(ValueError, match="convex polygon, anticlockwise"):
            NavMesh.build([], LO, HI, region=bad)
    line = NavMesh.build([], LO, HI, region=square).polyline([20.0, 20.0], [80.0, 80.0])
    assert line.found and line.length == pytest.approx(math.hypot(60.0, 60.0))
