"""Polygon footprints and the safety margin against shapely, the independent reference.

Worlds are random (60 x 60 m, 1 cm grid): polygon footprints of every kind the product meets
(turned rectangles, L shapes, courtyards with holes, star-shaped non-convex polygons, a
footprint that is an axis-aligned rectangle, rectangles and polygons that touch), with
rectangles and circles beside them, and a safety margin of 0, 0.5 or 1.25 m. Every check must
agree with shapely's exact distance to the true shapes: a point or straight edge collides
exactly when it comes within the margin; a certified curve is never accepted when any point of
it does (0 false accepts, tangent and touching cases included); indexed, brute-force and numpy
answers are the same.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.checking import OK, SegmentChecker, clearance, points_in_obstacles, verify_path
from flypath.checking.lines import LineChecker, segment_codes
from flypath.geometry import bezier
from flypath.world import Circle, Polygon, Rect, World

MARGINS = (0.0, 0.5, 1.25)
TOL = 1e-9


def _turned(gen: np.random.Generator, c: np.ndarray, w: float, h: float) -> Polygon:
    a = gen.uniform(0, math.pi)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    box = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
    return Polygon.of(np.round(box @ rot.T + c, 2))


def _star(gen: np.random.Generator, c: np.ndarray, r: float) -> Polygon:
    k = int(gen.integers(5, 11))
    ang = np.sort(gen.uniform(0, 2 * math.pi, k))
    rad = r * gen.uniform(0.3, 1.0, k)
    return Polygon.of(np.round(c + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)]), 2))


@functools.cache
def world(seed: int) -> World:
    gen = np.random.default_rng(seed)
    obs: list[Rect | Circle | Polygon] = []
    for _ in range(int(gen.integers(6, 14))):
        c = np.round(gen.uniform(4, 56, 2), 1)
        kind = gen.integers(0, 7)
        s = float(gen.uniform(2, 9))
        if kind == 0:
            obs.append(_turned(gen, c, s, float(gen.uniform(1, 6))))
        elif kind == 1:  # an L
            x0, y0 = c
            obs.append(Polygon.of([(x0, y0), (x0 + s, y0), (x0 + s, y0 + 2), (x0 + 2, y0 + 2),
                                   (x0 + 2, y0 + s), (x0, y0 + s)]))
        elif kind == 2:  # a courtyard
            x0, y0 = c
            obs.append(Polygon.of([(x0, y0), (x0 + s + 4, y0), (x0 + s + 4, y0 + s + 4),
                                   (x0, y0 + s + 4)],
                                  [[(x0 + 2, y0 + 2), (x0 + 2, y0 + s + 2),
                                    (x0 + s + 2, y0 + s + 2), (x0 + s + 2, y0 + 2)]]))
        elif kind == 3:
            p = _star(gen, c, s)
            if p.geometry().is_valid:
                obs.append(p)
        elif kind == 4:  # a rectangle and a polygon footprint that touch along an edge
            x0, y0 = c
            obs.append(Rect((x0, y0), (x0 + 3, y0 + 4)))
            obs.append(Polygon.of([(x0 + 3, y0), (x0 + 6, y0 + 1), (x0 + 3, y0 + 4)]))
        elif kind == 5:
            obs.append(Polygon.of([tuple(c), (c[0] + s, c[1]), (c[0] + s, c[1] + 2),
                                   (c[0], c[1] + 2)]))  # an axis-aligned polygon
        else:
            obs.append(Circle(tuple(c), round(s / 3, 2)))
    return World.from_obstacles([0, 0], [60, 60], obs, margin=MARGINS[seed % 3])


@functools.cache
def reference(seed: int) -> tuple[shapely.Geometry, list[Circle]]:
    """The true shapes: the polygons and rectangles as one shapely geometry, the circles."""
    w = world(seed)
    shapes = [shapely.box(*o.min, *o.max) if isinstance(o, Rect) else o.geometry()
              for o in w.obstacles if not isinstance(o, Circle)]
    return shapely.union_all(shapes), [o for o in w.obstacles if isinstance(o, Circle)]


def true_distance(seed: int, geoms) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Exact distance from each geometry (points or lines) to the true obstacles (0 inside a
    polygon or rectangle, negative inside a disc)."""
    union, circles = reference(seed)
    d = shapely.distance(geoms, union) if not union.is_empty else np.full(len(geoms), np.inf)
    for c in circles:
        d = np.minimum(d, shapely.distance(geoms, shapely.Point(c.center)) - c.radius)
    return np.asarray(d, dtype=float)


seeds = st.integers(0, 29)
cm = st.integers(0, 6000).map(lambda v: v / 100)


@st.composite
def point(draw, seed: int):  # type: ignore[no-untyped-def]
    """A point on the 1 cm grid, or a footprint's vertex moved out by about the margin (where
    rounding would show: corners, tangents)."""
    w = world(seed)
    if draw(st.booleans()):
        return np.array([draw(cm), draw(cm)])
    polys = [o for o in w.obstacles if isinstance(o, Polygon)]
    if not polys:
        return np.array([draw(cm), draw(cm)])
    p = polys[draw(st.integers(0, len(polys) - 1))]
    v = np.array(p.exterior[draw(st.integers(0, len(p.exterior) - 1))])
    a = draw(st.integers(0, 7)) * math.pi / 4
    r = w.margin + draw(st.sampled_from([0.0, 0.01, -0.01, 0.3]))
    return np.clip(v + r * np.array([math.cos(a), math.sin(a)]), 0, 60)


@settings(max_examples=150, deadline=None)
@given(seed=seeds, data=st.data())
def test_points_collide_exactly_within_the_margin(seed, data):
    w = world(seed)
    pts = np.array([data.draw(point(seed)) for _ in range(30)])
    d = true_distance(seed, shapely.points(pts))
    clear = np.abs(d - w.margin) > TOL
    hit = points_in_obstacles(w, pts)
    np.testing.assert_array_equal(hit[clear], (d <= w.margin)[clear])
    np.testing.assert_array_equal(hit, points_in_obstacles(w, pts, indexed=False))
    out = d > 0
    np.testing.assert_allclose(clearance(w, pts)[out], d[out], rtol=0, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(seed=seeds, data=st.data())
def test_straight_edges_collide_exactly_within_the_margin(seed, data):
    w = world(seed)
    a, b = data.draw(point(seed)), data.draw(point(seed))
    d = float(true_distance(seed, [shapely.LineString([a, b])])[0])
    code = int(segment_codes(w, a[None], b[None])[0])
    assert code == LineChecker(w).code(*a, *b) == LineChecker(w, indexed=False).code(*a, *b)
    if abs(d - w.margin) > TOL:
        assert (code == 2) == (d <= w.margin), (d, w.margin, code)


@st.composite
def along_edge(draw, seed: int):  # type: ignore[no-untyped-def]
    """A curve beside a footprint's edge, about the margin out (a hair inside or outside it,
    or 0.3 m either way), so a check that misjudges the distance to an edge shows."""
    w = world(seed)
    polys = [o for o in w.obstacles if isinstance(o, Polygon)]
    ring = np.asarray(polys[draw(st.integers(0, len(polys) - 1))].exterior, dtype=float)
    i = draw(st.integers(0, len(ring) - 1))
    a, b = ring[i], ring[(i + 1) % len(ring)]
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([t[1], -t[0]])
    if shapely.Polygon(ring).contains(shapely.Point((a + b) / 2 + 1e-3 * n)):
        n = -n  # outward
    off = w.margin + draw(st.sampled_from([-0.3, -0.01, 0.01, 0.3]))
    ext = draw(st.sampled_from([0.0, 1.0, 3.0]))
    bow = draw(st.integers(-30, 30)) / 100
    p0, p3 = a + off * n - ext * t, b + off * n + ext * t
    q = np.array([p0, p0 + (p3 - p0) / 3 + bow * n, p0 + 2 * (p3 - p0) / 3 + bow * n, p3])
    return np.clip(q, 0.5, 59.5)


@st.composite
def curve(draw, seed: int):  # type: ignore[no-untyped-def]
    if any(isinstance(o, Polygon) for o in world(seed).obstacles) and draw(st.booleans()):
        return draw(along_edge(seed))
    p0 = draw(point(seed))
    scale = draw(st.sampled_from([300, 1500]))
    legs = np.array([[draw(st.integers(-scale, scale)) / 100 for _ in range(2)]
                     for _ in range(3)])
    # inside the map (its border is not what is tested here)
    return np.clip(np.vstack([p0, p0 + np.cumsum(legs, axis=0)]), 0.5, 59.5)


@functools.cache
def certified(seed: int, backend: str = "auto", indexed: bool = True) -> SegmentChecker:
    return SegmentChecker(world(seed), kappa_max=math.inf, mode="certified", backend=backend,
                          indexed=indexed)


DENSE_T = np.linspace(0, 1, 3001)


@settings(max_examples=400, deadline=None)
@given(seed=seeds, data=st.data())
def test_certified_curves_are_never_falsely_accepted(seed, data):
    seg = data.draw(curve(seed))
    code = certified(seed).check(seg)
    assert code == certified(seed, indexed=False).check(seg) == \
        certified(seed, "numpy").check(seg)
    if code != OK:
        return
    w = world(seed)
    pts = bezier.evaluate(seg, DENSE_T)
    d = true_distance(seed, shapely.points(pts))
    assert d.min() > w.margin, f"certified, but {d.min()} m from an obstacle (margin {w.margin})"
    assert not verify_path(w, seg[None]).collides


@settings(max_examples=250, deadline=None)
@given(seed=seeds, data=st.data())
def test_sampled_check_sees_its_samples_as_shapely_does(seed, data):
    """The paper's N-point check: a collision exactly when one of its N + 1 samples comes
    within the margin."""
    w = world(seed)
    seg = data.draw(curve(seed))
    chk = SegmentChecker(w, kappa_max=math.inf, mode="sampled", samples=30)
    code = chk.check(seg)
    pts = bezier.evaluate(seg, np.linspace(0, 1, 31))
    d = true_distance(seed, shapely.points(pts))
    if np.all(np.abs(d - w.margin) > TOL):
        assert (code == 2) == bool((d <= w.margin).any())
    brute = SegmentChecker(w, kappa_max=math.inf, mode="sampled", samples=30, indexed=False)
    assert code == brute.check(seg)


def test_worlds_hold_every_kind_of_footprint():
    """The worlds above are what they claim: non-convex polygons, holes, touching shapes,
    every margin."""
    ws = [world(s) for s in range(30)]
    polys = [o for w in ws for o in w.obstacles if isinstance(o, Polygon)]
    assert any(p.holes for p in polys) and any(not p.convex for p in polys)
    assert any(len(p.pieces) > 2 for p in polys)
    assert {w.margin for w in ws} == set(MARGINS)
    assert sum(isinstance(o, Circle) for w in ws for o in w.obstacles) > 5
