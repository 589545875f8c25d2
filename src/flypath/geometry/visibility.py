r"""Shortest polylines among convex polygon obstacles: visibility graphs and Dijkstra.

The shortest path between two points among polygonal obstacles is a polyline whose interior
vertices are obstacle vertices (Lozano-Pérez & Wesley 1979), so the shortest path in the
*visibility graph* of start, goal and all obstacle vertices is the exact shortest path. Here:

* obstacles are convex polygons ``(M, 2)`` in counter-clockwise order (rectangles: 4 corners;
  circles: regular polygons, *inscribed* for a lower bound, *circumscribed* for a safe route);
* an edge is visible when it does not enter the **interior** of any polygon (separating-axis test
  over the polygon's edge normals and the segment's normal; touching and sliding along a boundary
  are allowed, as shortest paths do), and stays inside the map;
* vertices inside another polygon or outside the map are dropped.

The loops run compiled with numba (a project dependency), as plain Python without it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.world.obstacles import Circle, Obstacle, Rect

__all__ = [
    "rect_polygon",
    "circle_polygon",
    "obstacle_polygons",
    "VisibilityGraph",
    "visibility_graph",
    "shortest_path",
    "lower_bound",
    "warm",
]

Float = NDArray[np.float64]
_EPS = 1e-9


def rect_polygon(lo: ArrayLike, hi: ArrayLike) -> Float:
    """Corners of a rectangle, counter-clockwise ``(4, 2)``."""
    x0, y0 = np.asarray(lo, float)
    x1, y1 = np.asarray(hi, float)
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def circle_polygon(center: ArrayLike, radius: float, sides: int, *, inscribed: bool) -> Float:
    """A regular ``sides``-gon, counter-clockwise: vertices on the circle (``inscribed``, a
    subset of the disc) or edges tangent to it (circumscribed, a superset)."""
    if sides < 3:
        raise ValueError(f"a polygon needs >= 3 sides, got {sides}")
    c = np.asarray(center, float)
    r = radius if inscribed else radius / math.cos(math.pi / sides)
    a = 2.0 * math.pi * np.arange(sides) / sides
    return c + r * np.column_stack([np.cos(a), np.sin(a)])


def obstacle_polygons(
    obstacles: tuple[Obstacle, ...] | list[Obstacle],
    *,
    inflation: ArrayLike = 0.0,
    sides: int = 16,
    inscribed: bool = False,
) -> list[Float]:
    """Each obstacle as a convex polygon, grown by ``inflation`` (m, scalar or per obstacle):
    rectangles grow on every side, circles by their radius."""
    infl = np.broadcast_to(np.asarray(inflation, float), (len(obstacles),))
    out = []
    for o, d in zip(obstacles, infl, strict=True):
        if isinstance(o, Rect):
            out.append(rect_polygon(np.subtract(o.min, d), np.add(o.max, d)))
        elif isinstance(o, Circle):
            out.append(circle_polygon(o.center, o.radius + d, sides, inscribed=inscribed))
        else:  # pragma: no cover
            raise TypeError(f"unknown obstacle {o!r}")
    return out


def _pack(polys: list[Float]) -> tuple[Float, NDArray[np.int64], Float]:
    m = max((p.shape[0] for p in polys), default=3)
    packed = np.zeros((len(polys), m, 2))
    counts = np.zeros(len(polys), dtype=np.int64)
    boxes = np.zeros((len(polys), 4))
    for i, p in enumerate(polys):
        packed[i, : p.shape[0]] = p
        counts[i] = p.shape[0]
        boxes[i] = [p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()]
    return packed, counts, boxes


def _enters(ax, ay, bx, by, poly, cnt):  # type: ignore[no-untyped-def]
    """True when segment ab enters the interior of the convex CCW polygon poly[:cnt]."""
    # polygon edge normals (outward for CCW: (dy, -dx))
    for k in range(cnt):
        px, py = poly[k, 0], poly[k, 1]
        qx, qy = poly[(k + 1) % cnt, 0], poly[(k + 1) % cnt, 1]
        nx, ny = qy - py, -(qx - px)
        scale = math.hypot(nx, ny)
        if scale == 0.0:
            continue
        sa = (nx * (ax - px) + ny * (ay - py)) / scale
        sb = (nx * (bx - px) + ny * (by - py)) / scale
        if sa >= -_EPS and sb >= -_EPS:
            return False
    # the segment's own normal
    nx, ny = by - ay, -(bx - ax)
    scale = math.hypot(nx, ny)
    if scale == 0.0:
        return True  # a point strictly inside every edge's inner side
    pos = False
    neg = False
    for k in range(cnt):
        s = (nx * (poly[k, 0] - ax) + ny * (poly[k, 1] - ay)) / scale
        if s > _EPS:
            pos = True
        elif s < -_EPS:
            neg = True
    return pos and neg


def _inside(x, y, poly, cnt):  # type: ignore[no-untyped-def]
    """Strictly inside a convex CCW polygon."""
    for k in range(cnt):
        px, py = poly[k, 0], poly[k, 1]
        qx, qy = poly[(k + 1) % cnt, 0], poly[(k + 1) % cnt, 1]
        if (qx - px) * (y - py) - (qy - py) * (x - px) <= _EPS * math.hypot(qx - px, qy - py):
            return False
    return True


def _visibility(nodes, polys, counts, boxes):  # type: ignore[no-untyped-def]
    n = nodes.shape[0]
    vis = np.zeros((n, n), dtype=np.bool_)
    for i in range(n):
        ax, ay = nodes[i, 0], nodes[i, 1]
        for j in range(i + 1, n):
            bx, by = nodes[j, 0], nodes[j, 1]
            x0 = min(ax, bx)
            x1 = max(ax, bx)
            y0 = min(ay, by)
            y1 = max(ay, by)
            ok = True
            for p in range(polys.shape[0]):
                if x1 <= boxes[p, 0] or x0 >= boxes[p, 2] or y1 <= boxes[p, 1] \
                        or y0 >= boxes[p, 3]:
                    continue
                if _enters(ax, ay, bx, by, polys[p], counts[p]):
                    ok = False
                    break
            vis[i, j] = ok
            vis[j, i] = ok
    return vis


def _free_nodes(nodes, polys, counts, lo, hi):  # type: ignore[no-untyped-def]
    keep = np.ones(nodes.shape[0], dtype=np.bool_)
    for i in range(nodes.shape[0]):
        x, y = nodes[i, 0], nodes[i, 1]
        if x < lo[0] or x > hi[0] or y < lo[1] or y > hi[1]:
            keep[i] = False
            continue
        for p in range(polys.shape[0]):
            if _inside(x, y, polys[p], counts[p]):
                keep[i] = False
                break
    return keep


try:
    import numba

    _jit = numba.njit(cache=True, nogil=True)
    _enters = _jit(_enters)
    _inside = _jit(_inside)
    _visibility = _jit(_visibility)
    _free_nodes = _jit(_free_nodes)
except ImportError:  # pragma: no cover
    pass


@dataclass(frozen=True, eq=False)
class VisibilityGraph:
    """Nodes ``(n, 2)`` (0 = start, 1 = goal), which polygon each came from (-1 for start and
    goal), and edge lengths ``(n, n)`` (``inf`` where not visible)."""

    nodes: Float
    owner: NDArray[np.int64]
    weights: Float


def visibility_graph(start: ArrayLike, goal: ArrayLike, polys: list[Float], lo: ArrayLike,
                     hi: ArrayLike) -> VisibilityGraph:
    """The visibility graph of start, goal and the vertices of ``polys`` inside the map."""
    packed, counts, boxes = _pack(polys)
    verts = [np.asarray(start, float)[None], np.asarray(goal, float)[None]] + list(polys)
    owner = np.concatenate([[-1, -1]] + [np.full(p.shape[0], i) for i, p in enumerate(polys)])
    nodes = np.ascontiguousarray(np.vstack(verts))
    # fresh writable copies: numba compiles a read-only array (World's bounds are) as another type
    lo_a = np.array(lo, dtype=float)
    hi_a = np.array(hi, dtype=float)
    keep = _free_nodes(nodes, packed, counts, lo_a, hi_a)
    keep[:2] = True
    nodes = np.ascontiguousarray(nodes[keep])
    owner = owner[keep].astype(np.int64)
    vis = _visibility(nodes, packed, counts, boxes)
    d = np.hypot(nodes[:, None, 0] - nodes[None, :, 0], nodes[:, None, 1] - nodes[None, :, 1])
    w = np.where(vis, d, np.inf)
    np.fill_diagonal(w, np.inf)
    return VisibilityGraph(nodes, owner, w)


def shortest_path(graph: VisibilityGraph, source: int = 0, target: int = 1
                  ) -> tuple[float, list[int]]:
    """Dijkstra on the dense graph: (length, node indices) or ``(inf, [])``."""
    w = graph.weights
    n = w.shape[0]
    dist = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    dist[source] = 0.0
    for _ in range(n):
        cand = np.where(done, np.inf, dist)
        u = int(np.argmin(cand))
        if not np.isfinite(cand[u]):
            break
        if u == target:
            break
        done[u] = True
        alt = dist[u] + w[u]
        better = alt < dist
        dist = np.where(better, alt, dist)
        prev = np.where(better, u, prev)
    if not np.isfinite(dist[target]):
        return math.inf, []
    path = [target]
    while path[-1] != source:
        path.append(int(prev[path[-1]]))
    return float(dist[target]), path[::-1]


def lower_bound(obstacles: tuple[Obstacle, ...] | list[Obstacle], start: ArrayLike,
                goal: ArrayLike, lo: ArrayLike, hi: ArrayLike, *, sides: int = 64
                ) -> tuple[float, Float]:
    """Length (m) and polyline of the shortest route ignoring curvature: a true lower bound.

    Rectangles are exact; each circle is replaced by its *inscribed* ``sides``-gon, which lies
    inside the disc, so every route around the real obstacles is also a route here and the
    shortest route here (found exactly by the visibility graph) is no longer than it.
    """
    polys = obstacle_polygons(obstacles, sides=sides, inscribed=True)
    graph = visibility_graph(start, goal, polys, lo, hi)
    length, idx = shortest_path(graph)
    return length, graph.nodes[idx] if idx else np.zeros((0, 2))


@functools.cache
def warm() -> None:
    """Load (or compile) the numba loops once per process, outside any planning time."""
    visibility_graph([0.0, 0.0], [3.0, 0.0], [rect_polygon([1.0, -1.0], [2.0, 1.0])],
                     [-5.0, -5.0], [5.0, 5.0])
