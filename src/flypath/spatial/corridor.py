"""A corridor about a trip: the part of a city its first search needs to see.

A one-shot route across a city needs neither the whole city's mesh nor a search of it: its
first polyline is searched on the mesh of a *corridor*, the rectangle about the segment from
start to goal, ``half`` metres to either side and beyond each end (clipped to the map), built
around the obstacles that meet it (:meth:`flypath.spatial.navmesh.NavMesh.build`'s
``region``). The corridor's own edges are walls: a polyline that comes within
:data:`WALL_PAD_M` of one may have been pushed there by it, and is searched again in a
corridor twice as wide (``flyable``: :data:`CORRIDOR_HALF_M`, :data:`CORRIDOR_SHARE`).

Pure functions over numpy arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.geometry.polygons import segment_segment_dist2

__all__ = ["CORRIDOR_HALF_M", "CORRIDOR_SHARE", "WALL_PAD_M", "corridor", "map_share",
           "boxes_meet", "wall_clearance"]

Float = NDArray[np.float64]

CORRIDOR_HALF_M = 200.0
"""The first corridor's half-width (m): on generated 1-4 km cities the shortest polyline
strays 15-250 m from the straight line, and a street grid offers many ways about as short."""
CORRIDOR_SHARE = 0.4
"""A corridor covering more of the map than this share is not worth it: the whole map's mesh
is searched instead."""
WALL_PAD_M = 1.0
"""A polyline within this distance (m) of a corridor's wall is searched again, wider."""


def corridor(start: ArrayLike, goal: ArrayLike, half: float, lo: ArrayLike, hi: ArrayLike
             ) -> Float | None:
    """The corridor ``(k, 2)`` (convex, anticlockwise) about the segment from ``start`` to
    ``goal``: the rectangle ``half`` to either side and beyond each end, clipped to the map
    ``[lo, hi]``. None where start and goal are the same point."""
    s, g = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    d = float(np.hypot(*(g - s)))
    if not d > 0.0:
        return None
    u = (g - s) / d
    n = np.array([-u[1], u[0]])
    ring = np.array([s - half * u - half * n, g + half * u - half * n,
                     g + half * u + half * n, s - half * u + half * n])
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    for axis in (0, 1):  # Sutherland-Hodgman against the map's four sides
        for bound, keep in ((lo_a[axis], 1.0), (hi_a[axis], -1.0)):
            ring = _clip(ring, axis, bound, keep)
            if ring.shape[0] < 3:
                return None
    return ring


def map_share(ring: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> float:
    """The share of the map ``[lo, hi]`` the anticlockwise polygon ``ring`` covers (its area,
    by the shoelace formula, over the map's)."""
    r = np.asarray(ring, dtype=float).reshape(-1, 2)
    x, y = r[:, 0], r[:, 1]
    area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return area / float(np.prod(np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)))


def _clip(ring: Float, axis: int, bound: float, keep: float) -> Float:
    """``ring`` clipped to the half-plane ``keep * (x[axis] - bound) >= 0``."""
    side = keep * (ring[:, axis] - bound)
    nxt = np.roll(ring, -1, axis=0)
    side_n = np.roll(side, -1)
    out: list[Float] = []
    for p, q, a, b in zip(ring, nxt, side, side_n, strict=True):
        if a >= 0.0:
            out.append(p)
        if (a >= 0.0) != (b >= 0.0):
            t = a / (a - b)
            x = p + t * (q - p)
            x[axis] = bound  # on the map's edge exactly
            out.append(x)
    if not out:
        return np.zeros((0, 2))
    pts = np.array(out)
    same = np.all(pts == np.roll(pts, -1, axis=0), axis=1)
    return pts[~same] if (~same).sum() >= 3 else np.zeros((0, 2))


def boxes_meet(boxes: ArrayLike, ring: ArrayLike) -> NDArray[np.bool_]:
    """Per box ``(n, 4)`` (``xmin, ymin, xmax, ymax``): does it meet the convex anticlockwise
    polygon ``ring`` (closed sets)? The separating-axis test on the box's axes and the ring's
    edge normals."""
    b = np.asarray(boxes, dtype=float).reshape(-1, 4)
    r = np.asarray(ring, dtype=float).reshape(-1, 2)
    meet = (b[:, 0] <= r[:, 0].max()) & (b[:, 2] >= r[:, 0].min()) \
        & (b[:, 1] <= r[:, 1].max()) & (b[:, 3] >= r[:, 1].min())
    edges = np.roll(r, -1, axis=0) - r
    for p, e in zip(r, edges, strict=True):
        out_n = np.array([e[1], -e[0]])  # the outward normal of an anticlockwise ring
        # the box's corner furthest into the ring along -out_n
        cx = np.where(out_n[0] > 0, b[:, 0], b[:, 2])
        cy = np.where(out_n[1] > 0, b[:, 1], b[:, 3])
        meet &= (cx - p[0]) * out_n[0] + (cy - p[1]) * out_n[1] <= 0.0
    return meet


def wall_clearance(points: ArrayLike, ring: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> float:
    """The least distance from the polyline ``points`` ``(k, 2)`` to the corridor's walls:
    the edges of ``ring`` that are not on the map's edges (``inf`` for none)."""
    r = np.asarray(ring, dtype=float).reshape(-1, 2)
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    q = np.roll(r, -1, axis=0)
    on_map = np.zeros(r.shape[0], dtype=bool)
    for axis in (0, 1):
        for bound in (lo_a[axis], hi_a[axis]):
            on_map |= (r[:, axis] == bound) & (q[:, axis] == bound)
    a, b = r[~on_map], q[~on_map]
    if not a.shape[0] or not p.shape[0]:
        return float("inf")
    # the legs lie inside the convex corridor: none crosses a wall
    legs_a, legs_b = (p[:-1], p[1:]) if p.shape[0] > 1 else (p, p)
    return float(np.sqrt(segment_segment_dist2(legs_a, legs_b, a, b).min()))
