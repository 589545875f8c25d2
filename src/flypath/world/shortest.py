"""The shortest route ignoring curvature among a world's obstacles: a lower bound for every route
(``flypath shortest``, the ``length / lower bound`` column of the benchmark).

The search is the visibility-graph A* of :mod:`flypath.spatial.visibility`; this module turns
obstacles into the polygons it takes. For a lower bound every polygon lies *inside* the region
a route must avoid (the obstacle's offset by the safety margin): rectangles and polygons are
exact without a margin; a circle, and every rounded corner of an offset, is replaced by
vertices on its arc (chords inside the disc). Obstacles whose offsets touch or overlap are
merged into one outline first: two touching rectangles leave no seam a route could slip
through (a grid map's touching cells would otherwise give a "shortest route" straight through
a block).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from flypath.geometry.polygons import circle_polygon, rect_polygon
from flypath.spatial.navmesh import shortest_polyline
from flypath.spatial.visibility import Polygons
from flypath.world.obstacles import Circle, Obstacle, Polygon, Rect

__all__ = ["obstacle_polygons", "avoided_polygons", "lower_bound"]

Float = NDArray[np.float64]


def obstacle_polygons(
    obstacles: tuple[Obstacle, ...] | list[Obstacle],
    *,
    inflation: ArrayLike = 0.0,
    sides: int = 16,
    inscribed: bool = False,
) -> list[Float]:
    """Each obstacle as a convex polygon, grown by ``inflation`` (m, scalar or per obstacle):
    rectangles grow on every side, circles by their radius; a convex :class:`Polygon` footprint
    is taken as it is (``inflation`` 0 only). Other footprints are not convex: see
    :func:`avoided_polygons`."""
    infl = np.broadcast_to(np.asarray(inflation, float), (len(obstacles),))
    out = []
    for o, d in zip(obstacles, infl, strict=True):
        if isinstance(o, Rect):
            out.append(rect_polygon(np.subtract(o.min, d), np.add(o.max, d)))
        elif isinstance(o, Circle):
            out.append(circle_polygon(o.center, o.radius + d, sides, inscribed=inscribed))
        elif isinstance(o, Polygon) and o.convex and d == 0:
            out.append(np.array(o.exterior, dtype=float))
        else:
            raise TypeError(f"not a convex polygon with inflation {d}: {o!r}")
    return out


def _rings(geom: shapely.Polygon) -> list[Float]:
    """Exterior counter-clockwise, holes clockwise, without the closing point."""
    g = shapely.geometry.polygon.orient(geom, 1.0)
    return [np.asarray(g.exterior.coords, dtype=float)[:-1]] + [
        np.asarray(h.coords, dtype=float)[:-1] for h in g.interiors]


def _is_convex(rings: list[Float]) -> bool:
    if len(rings) != 1:
        return False
    v = rings[0]
    e0 = v - np.roll(v, 1, axis=0)
    e1 = np.roll(v, -1, axis=0) - v
    return bool(np.all(e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0] >= 0.0))


CORNER_SIDES = 16
"""Sides per full turn of the arcs that round an offset's corners (4 per right angle): the
route they give is shorter than the true one by at most ``margin (1 - cos(pi / 16))`` (2 %
of the margin) per corner, and each obstacle gets a few vertices, not dozens."""


def _inscribed_offset(o: Obstacle, margin: float, sides: int) -> shapely.Polygon:
    """A polygon inside ``o``'s offset by ``margin``: a circle's ``sides``-gon, and
    :data:`CORNER_SIDES` per full turn on the rounded corners of the others."""
    quad = max(1, math.ceil(min(sides, CORNER_SIDES) / 4))
    if isinstance(o, Circle):
        return shapely.Polygon(circle_polygon(o.center, o.radius + margin, sides,
                                              inscribed=True))
    base = shapely.box(*o.min, *o.max) if isinstance(o, Rect) else o.geometry()
    return base.buffer(margin, quad_segs=quad) if margin > 0 else base


def avoided_polygons(obstacles: tuple[Obstacle, ...] | list[Obstacle], *, margin: float = 0.0,
                     sides: int = 64) -> Polygons:
    """Polygons inside the region a route must avoid (each obstacle's offset by ``margin``),
    touching ones merged into one outline (see the module docstring). An obstacle that touches
    no other keeps its own polygon and vertex order."""
    geoms = [_inscribed_offset(o, margin, sides) for o in obstacles]
    parent = list(range(len(geoms)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if geoms:
        a, b = shapely.STRtree(geoms).query(geoms, predicate="intersects")
        for i, j in zip(a.tolist(), b.tolist(), strict=True):
            if i != j:
                parent[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for i in range(len(geoms)):
        groups.setdefault(root(i), []).append(i)
    polys: list[list[Float]] = []
    convex: list[bool] = []
    for members in sorted(groups.values()):
        if len(members) == 1 and margin == 0 and not isinstance(obstacles[members[0]], Polygon):
            o = obstacles[members[0]]
            if isinstance(o, Rect):
                ring = rect_polygon(o.min, o.max)
            else:
                assert isinstance(o, Circle)
                ring = circle_polygon(o.center, o.radius, sides, inscribed=True)
            parts = [[ring]]
        else:
            union = shapely.union_all([geoms[i] for i in members]) if len(members) > 1 \
                else geoms[members[0]]
            parts = [_rings(g) for g in shapely.get_parts(union) if not g.is_empty]
        for rings in parts:
            polys.append(rings)
            convex.append(_is_convex(rings))
    return Polygons.of(polys, convex)


def lower_bound(obstacles: tuple[Obstacle, ...] | list[Obstacle], start: ArrayLike,
                goal: ArrayLike, lo: ArrayLike, hi: ArrayLike, *, margin: float = 0.0,
                sides: int = 64) -> tuple[float, Float]:
    """Length (m) and polyline of the shortest route ignoring curvature that keeps ``margin``
    (m) from every obstacle: a true lower bound.

    Every polygon the search avoids lies inside the true offset (:func:`avoided_polygons`), so
    every route around the real obstacles is also a route here and the shortest route here
    (found exactly by the visibility graph) is no longer than it.
    """
    polys = avoided_polygons(obstacles, margin=margin, sides=sides)
    line = shortest_polyline(start, goal, polys, lo, hi)
    return line.length, line.points
