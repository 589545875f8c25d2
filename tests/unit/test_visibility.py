"""Visibility graphs among convex polygons, and the lower bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flypath.geometry.visibility import (
    circle_polygon,
    lower_bound,
    obstacle_polygons,
    rect_polygon,
    shortest_path,
    visibility_graph,
)
from flypath.world import Circle, Rect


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
