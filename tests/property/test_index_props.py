"""The grid index against brute force: every indexed check gives exactly the brute-force answer.

Worlds are random (60 x 60 m, 30-90 rectangles and circles on a 1 cm grid, some reaching past
the map border, sizes from slivers to blocks), so the grids have many cells and obstacles
spanning several; points and control points are drawn on the same 1 cm grid, and a share of
them is snapped onto obstacle edges, corners and cell borders, where rounding would show.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.checking import SegmentChecker, clearance, points_in_obstacles
from flypath.checking.lines import LineChecker, segment_codes
from flypath.world import Circle, Rect, World
from flypath.world.obstacles import build_index, obstacle_boxes


@functools.cache
def world(seed: int) -> World:
    gen = np.random.default_rng(seed)
    obstacles: list[Rect | Circle] = []
    for _ in range(int(gen.integers(30, 90))):
        if gen.uniform() < 0.6:
            lo = np.round(gen.uniform(-5, 62, 2), 2)
            size = np.round(gen.choice([0.05, 1.0, 4.0, 12.0]) * gen.uniform(0.2, 1.0, 2), 2)
            obstacles.append(Rect(tuple(lo), tuple(lo + np.maximum(size, 0.01))))
        else:
            c = np.round(gen.uniform(-3, 63, 2), 2)
            obstacles.append(Circle(tuple(c), float(np.round(gen.uniform(0.05, 6.0), 2))))
    return World.from_obstacles([0, 0], [60, 60], obstacles)


seeds = st.integers(0, 24)
cm = st.integers(-500, 6500).map(lambda v: v / 100)


@st.composite
def point(draw, w: World):
    """A point on the 1 cm grid, or on an obstacle's edge or corner, or on a cell border."""
    kind = draw(st.sampled_from(["free", "free", "edge", "cell"]))
    if kind == "free" or not w.obstacles:
        return np.array([draw(cm), draw(cm)])
    if kind == "cell":
        g = w.index
        i, j = draw(st.integers(0, g.shape[0])), draw(st.integers(0, g.shape[1]))
        return np.array([g.geo[0] + i * g.cell, g.geo[1] + j * g.cell])
    o = w.obstacles[draw(st.integers(0, len(w.obstacles) - 1))]
    if isinstance(o, Rect):
        x = draw(st.sampled_from([o.min[0], o.max[0], 0.5 * (o.min[0] + o.max[0])]))
        y = draw(st.sampled_from([o.min[1], o.max[1]]))
        return np.array([x, y])
    a = draw(st.sampled_from([0.0, math.pi / 2, math.pi, 1.0]))
    return np.array([o.center[0] + o.radius * math.cos(a), o.center[1] + o.radius * math.sin(a)])


@settings(max_examples=400, deadline=None)
@given(seed=seeds, data=st.data())
def test_box_query_returns_every_obstacle_meeting_the_box_once(seed, data):
    w = world(seed)
    a, b = data.draw(point(w)), data.draw(point(w))
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    got = w.index.query_box(lo[0], lo[1], hi[0], hi[1])
    assert len(set(got.tolist())) == len(got), "an obstacle reported twice"
    boxes = obstacle_boxes(w)
    meets = np.flatnonzero((boxes[:, 0] <= hi[0]) & (boxes[:, 2] >= lo[0])
                           & (boxes[:, 1] <= hi[1]) & (boxes[:, 3] >= lo[1]))
    assert set(meets.tolist()) <= set(got.tolist())


@settings(max_examples=300, deadline=None)
@given(seed=seeds, data=st.data())
def test_query_boxes_returns_what_each_box_query_does_together(seed, data):
    w = world(seed)
    boxes = []
    for _ in range(data.draw(st.integers(1, 5))):
        a, b = data.draw(point(w)), data.draw(point(w))
        boxes.append(np.r_[np.minimum(a, b), np.maximum(a, b)])
    got = w.index.query_boxes(np.array(boxes))
    each = np.unique(np.concatenate([w.index.query_box(*b) for b in boxes]))
    np.testing.assert_array_equal(got, each)


@settings(max_examples=300, deadline=None)
@given(seed=seeds, data=st.data())
def test_query_points_returns_every_box_holding_a_point_once(seed, data):
    w = world(seed)
    pts = np.array([data.draw(point(w)) for _ in range(data.draw(st.integers(1, 6)))])
    got = w.index.query_points(pts)
    assert len(set(got.tolist())) == len(got), "an obstacle reported twice"
    assert np.all(np.diff(got) > 0)
    boxes = obstacle_boxes(w)
    holds = ((boxes[None, :, 0] <= pts[:, None, 0]) & (boxes[None, :, 2] >= pts[:, None, 0])
             & (boxes[None, :, 1] <= pts[:, None, 1]) & (boxes[None, :, 3] >= pts[:, None, 1]))
    assert set(np.flatnonzero(holds.any(axis=0)).tolist()) <= set(got.tolist())


@settings(max_examples=300, deadline=None)
@given(seed=seeds, data=st.data())
def test_point_queries_equal_brute_force(seed, data):
    w = world(seed)
    pts = np.array([data.draw(point(w)) for _ in range(40)])
    np.testing.assert_array_equal(points_in_obstacles(w, pts, indexed=True),
                                  points_in_obstacles(w, pts, indexed=False))
    np.testing.assert_allclose(clearance(w, pts, indexed=True), clearance(w, pts, indexed=False),
                               rtol=0, atol=1e-12)


@st.composite
def segment(draw, w: World):
    p0 = draw(point(w))
    kind = draw(st.sampled_from(["short", "short", "long"]))
    scale = 400 if kind == "short" else 3000
    legs = np.array([[draw(st.integers(-scale, scale)) / 100 for _ in range(2)]
                     for _ in range(3)])
    return np.vstack([p0, p0 + np.cumsum(legs, axis=0)])


@functools.cache
def checkers(seed: int, mode: str, kappa: float):
    w = world(seed)
    return (SegmentChecker(w, kappa_max=kappa, mode=mode, indexed=True),
            SegmentChecker(w, kappa_max=kappa, mode=mode, indexed=False),
            SegmentChecker(w, kappa_max=kappa, mode=mode, backend="numpy"))


@settings(max_examples=1500, deadline=None)
@given(seed=seeds, data=st.data(), kappa=st.sampled_from([0.5, math.inf]))
def test_sampled_segment_checks_equal_brute_force(seed, data, kappa):
    seg = data.draw(segment(world(seed)))
    idx, brute, ref = checkers(seed, "sampled", kappa)
    code = idx.check(seg)
    assert code == brute.check(seg)
    # the numpy reference evaluates the samples with another summation order, which can turn
    # an exactly zero speed (a cusp: curvature code 3) into rounding noise; the map and
    # collision answers are the same
    assert (code if code in (1, 2) else 0) == (lambda c: c if c in (1, 2) else 0)(ref.check(seg))


@settings(max_examples=1500, deadline=None)
@given(seed=seeds, data=st.data(), kappa=st.sampled_from([0.5, math.inf]))
def test_certified_segment_checks_equal_brute_force(seed, data, kappa):
    seg = data.draw(segment(world(seed)))
    idx, brute, _ = checkers(seed, "certified", kappa)
    assert idx.check(seg) == brute.check(seg)


@settings(max_examples=1500, deadline=None)
@given(seed=seeds, data=st.data())
def test_straight_edge_checks_equal_brute_force(seed, data):
    w = world(seed)
    a, b = data.draw(point(w)), data.draw(point(w))
    lc = LineChecker(w)
    brute = LineChecker(w, indexed=False)
    ref = int(segment_codes(w, a[None], b[None])[0])
    assert lc.code(*a, *b) == brute.code(*a, *b) == ref


def test_index_has_many_cells_and_shared_obstacles():
    """The worlds above exercise the index: several cells per axis, obstacles in many cells."""
    for seed in range(25):
        g = world(seed).index
        assert g.enabled and min(g.shape) >= 5
        assert g.gidx[4] > g.n_obstacles  # some obstacles registered in several cells


def test_build_index_below_the_threshold_is_brute_force():
    w = world(0)
    none = build_index(w, min_obstacles=10_000)
    assert not none.enabled
    assert none.query_box(0, 0, 1, 1).tolist() == list(range(len(w.obstacles)))
    assert not w.with_indexing(False).index.enabled
