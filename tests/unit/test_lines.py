"""Exact straight-segment checks (flypath.checking.lines): chosen cases, dense sampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.checking import COLLISION, OK, OUT_OF_MAP, clearance, points_collide
from flypath.checking.lines import LineChecker, segment_codes, segments_collide
from flypath.world import Circle, Rect, World

WORLD = World.from_obstacles([0, 0], [10, 10], [Rect((4, 4), (6, 6)), Circle((2, 8), 1.0)])


def both(world, a, b):
    """Codes from the numpy reference and the compiled kernel; they must agree."""
    ref = int(segment_codes(world, [a], [b])[0])
    lc = LineChecker(world)
    assert lc.code(*a, *b) == ref
    assert lc.code(*b, *a) == ref  # symmetric
    return ref


@pytest.mark.parametrize(
    "a, b, expected",
    [
        ((1, 1), (9, 1), OK),
        ((1, 1), (9, 9), COLLISION),  # through the square
        ((1, 4), (9, 4), COLLISION),  # along the bottom edge: boundary contact
        ((4, 1), (4, 9), COLLISION),  # along the left edge
        ((3, 1), (7, 5), COLLISION),  # y = x - 2 touches the corner (6, 4) only
        ((2, 6), (4, 4), COLLISION),  # ends exactly on the corner (4, 4)
        ((1, 3.999), (9, 3.999), OK),  # just below the bottom edge
        ((6.0001, 1), (6.0001, 9), OK),  # just right of the right edge
        ((0, 7), (4, 7), COLLISION),  # tangent to the circle at (2, 7)
        ((0, 6.999), (4, 6.999), OK),  # just below the tangent
        ((2, 5), (2, 7), COLLISION),  # ends on the circle
        ((2, 5), (2, 6.999), OK),
        ((5, 5), (5, 5), COLLISION),  # a point inside the square
        ((1, 1), (1, 1), OK),  # a free point
        ((0, 0), (10, 0), OK),  # along the map border: inside the map
        ((0, 0), (0, 10), OK),
        ((1, 1), (10.5, 1), OUT_OF_MAP),
        ((-0.1, 1), (3, 1), OUT_OF_MAP),
    ],
)
def test_chosen_cases(a, b, expected):
    assert both(WORLD, a, b) == expected


def test_corner_touch_is_exact():
    # y = x - 2 passes through the square's corner (6, 4) only
    assert both(WORLD, (3, 1), (9, 7)) == COLLISION
    assert both(WORLD, (3.001, 1), (9.001, 7)) == OK


def test_degenerate_segments_are_points():
    rng = np.random.default_rng(0)
    p = rng.uniform(-1, 11, (500, 2))
    codes = segment_codes(WORLD, p, p)
    assert ((codes != OK) == points_collide(WORLD, p)).all()


def test_codes_from_equals_single_codes():
    rng = np.random.default_rng(1)
    xs = rng.uniform(0, 10, 300)
    ys = rng.uniform(0, 10, 300)
    idx = rng.permutation(300)[:120].astype(np.int64)
    lc = LineChecker(WORLD)
    got = lc.codes_from(3.0, 2.0, xs, ys, idx)
    ref = segment_codes(WORLD, np.tile([3.0, 2.0], (120, 1)), np.column_stack([xs, ys])[idx])
    np.testing.assert_array_equal(got, ref)


def test_empty_world():
    w = World.from_obstacles([0, 0], [5, 5])
    assert both(w, (0, 0), (5, 5)) == OK
    assert segments_collide(w, [[0, 0], [1, 1]], [[6, 1], [2, 2]]).tolist() == [True, False]


def _dense_agrees(world, a, b, samples=2000):
    """Exact code against ``samples + 1`` points along each segment."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    codes = segment_codes(world, a, b)
    t = np.linspace(0.0, 1.0, samples + 1)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    clear = clearance(world, pts)  # (m, k): signed distance to the nearest obstacle
    inside = (clear < -1e-9).any(axis=1)
    out = ((pts < world.lo - 1e-9) | (pts > world.hi + 1e-9)).any(axis=(1, 2))
    length = np.hypot(*(b - a).T)
    # a hit found by sampling is found exactly
    assert (codes[inside | out] != OK).all()
    # exactly free: no sample penetrates
    free = codes == OK
    assert (clear[free] > -1e-9).all()
    # exactly colliding (inside the map): the segment comes within half a sample spacing
    hit = codes == COLLISION
    assert (clear[hit].min(axis=1) <= length[hit] / samples / 2 + 1e-9).all()
    # out of map exactly when an end point is
    ends_out = ((a < world.lo) | (a > world.hi) | (b < world.lo) | (b > world.hi)).any(axis=1)
    np.testing.assert_array_equal(codes == OUT_OF_MAP, ends_out)
    # compiled kernel agrees segment by segment
    lc = LineChecker(world)
    kern = np.array([lc.code(*p, *q) for p, q in zip(a, b, strict=True)])
    np.testing.assert_array_equal(kern, codes)
    return codes


def test_many_random_segments_near_obstacles_against_dense_sampling():
    rng = np.random.default_rng(2)
    world = World.from_obstacles([0, 0], [100, 100], [
        Rect((20, 24), (34, 38)), Rect((44, 8), (58, 20)), Rect((40, 42), (54, 56)),
        Circle((62, 50), 4.5), Circle((30, 12), 4.0), Circle((50, 72), 5.0)])
    centers = np.array([[27, 31], [51, 14], [47, 49], [62, 50], [30, 12], [50, 72]], float)
    k = rng.integers(0, len(centers), 3000)
    a = centers[k] + rng.normal(0, 9, (3000, 2))
    b = a + rng.normal(0, 8, (3000, 2))
    codes = _dense_agrees(world, a, b)
    # the sample has both outcomes in numbers
    assert (codes == OK).sum() > 300 and (codes == COLLISION).sum() > 300


coord = st.floats(0, 20, allow_nan=False, width=32)


@settings(max_examples=200, deadline=None)
@given(
    rect=st.tuples(st.floats(2, 12), st.floats(2, 12), st.floats(0.5, 6), st.floats(0.5, 6)),
    circle=st.tuples(st.floats(3, 17), st.floats(3, 17), st.floats(0.5, 3)),
    segs=st.lists(st.tuples(coord, coord, coord, coord), min_size=1, max_size=20),
)
def test_random_worlds_against_dense_sampling(rect, circle, segs):
    x, y, w, h = rect
    world = World.from_obstacles([0, 0], [20, 20], [Rect((x, y), (x + w, y + h)),
                                                    Circle(circle[:2], circle[2])])
    s = np.array(segs, dtype=float)
    _dense_agrees(world, s[:, :2], s[:, 2:])


@settings(max_examples=100, deadline=None)
@given(x0=st.integers(0, 10), x1=st.integers(0, 10), y=st.integers(0, 10))
def test_integer_segments_touching_edges(x0, x1, y):
    """Horizontal segments on the integer lattice: contact with the square [4, 6]^2 (including
    its edges and corners) collides, exactly as the point test of every lattice point says."""
    lattice = np.array([[x, y] for x in range(min(x0, x1), max(x0, x1) + 1)], dtype=float)
    world = World.from_obstacles([0, 0], [10, 10], [Rect((4, 4), (6, 6))])
    expected = COLLISION if points_collide(world, lattice).any() else OK
    assert both(world, (x0, y), (x1, y)) == expected
