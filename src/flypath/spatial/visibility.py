r"""Shortest polylines among polygon obstacles: visibility graphs, A* and Dijkstra.

The shortest path between two points among polygonal obstacles is a polyline whose interior
vertices are obstacle vertices (Lozano-Pérez & Wesley 1979), so the shortest path in the
*visibility graph* of start, goal and all obstacle vertices is the exact shortest path. Here:

* obstacles are polygons (:class:`Polygons`): convex ones ``(M, 2)`` in counter-clockwise
  order (rectangles: 4 corners; circles: regular polygons, *inscribed* for a lower bound,
  *circumscribed* for a safe route; :mod:`flypath.geometry.polygons`), and any simple polygon
  with holes (a building footprint with its courtyard), exterior counter-clockwise and holes
  clockwise;
* an edge is visible when it does not enter the **interior** of any polygon (touching and
  sliding along a boundary are allowed, as shortest paths do), and stays inside the map. For a
  convex polygon: a separating-axis test over its edge normals and the segment's normal; for
  any other: the segment is cut where it meets the boundary and a piece whose midpoint is
  strictly inside enters;
* vertices inside another polygon or outside the map are dropped, and so are the reflex
  corners of non-convex polygons (a shortest path never bends there).

Two searches over that graph give the same shortest length:

* :func:`shortest_polyline` (used by the planners and
  :func:`flypath.world.shortest.lower_bound`): A* with the straight-line distance to the
  goal (consistent, so the first time the goal is expanded its length is the shortest), edges
  found lazily from the expanded vertex only, and only
  *bitangent* ones: an edge ends at a polygon vertex only where the line through it does not
  cut into that polygon (both neighbouring vertices on one side, within 1e-9 in sine). Shortest
  paths only use such edges (they wrap around the convex corners of the obstacles), so the
  pruning changes no length. Around each expanded vertex the nearest polygons cast angular
  *shadows* (:func:`_shadows`): an edge ending beyond one is blocked and needs no test. The
  search is first bounded to 1.1 and then 1.3 times the straight distance (a path found
  shorter than the bound is the shortest), then unbounded. Visibility is tested against the
  polygons of a uniform grid (:class:`flypath.spatial.index.GridIndex`) cell run by cell run
  along the edge, each polygon once, stopping at the first one entered. Memory is
  ``O(vertices)``: the city scale needs it (3 100 buildings with circles as 16-gons are ~17 000
  vertices; a dense graph would be 2.3 GB).
* :func:`visibility_graph` + :func:`shortest_path`: the whole graph as a dense matrix and
  Dijkstra, kept as the brute-force reference the tests compare against.

The loops are compiled by :func:`flypath._jit.kernel` (plain Python without numba). This module
knows polygons, not obstacles: :mod:`flypath.world.shortest` turns a world's obstacles into
polygons.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from flypath._jit import kernel
from flypath.geometry.polygons import convex_decompositions, rect_polygon
from flypath.spatial import grid as _grid
from flypath.spatial.index import GridIndex

__all__ = [
    "VisibilityGraph",
    "visibility_graph",
    "shortest_path",
    "Polyline",
    "shortest_polyline",
    "Polygons",
    "as_polygons",
    "pack",
    "warm",
]

Float = NDArray[np.float64]
_EPS = 1e-9
BOUND_FACTORS = (1.1, 1.3, math.inf)
"""Searches bounded to ``factor x`` the straight distance, tried in turn (the last is
unbounded): most routes are found by the first, which considers far fewer edges (on
generated cities 1.1 / 1.3 took 30-50 % less time than 1.15 / 1.6 or 1.05 / 1.1 / 1.2 / 1.6)."""


@dataclass(frozen=True, eq=False)
class Polygons:
    """Polygons as the searches take them: every ring's vertices ``verts`` ``(V, 2)`` (CSR by
    ``ring_start`` ``(R + 1,)``; exteriors counter-clockwise, holes clockwise, so the polygon is
    on the left of every edge), each polygon's rings ``poly_ring`` ``(P + 1,)``, whether it is
    convex (one ring, no reflex vertex: the fast tests) and its box ``(P, 4)``."""

    verts: Float
    ring_start: NDArray[np.int64]
    poly_ring: NDArray[np.int64]
    convex: NDArray[np.bool_]
    boxes: Float

    def __len__(self) -> int:
        return int(self.boxes.shape[0])

    def args(self) -> tuple:  # type: ignore[type-arg]
        """The tuple the compiled loops take."""
        return (self.verts, self.ring_start, self.poly_ring, self.convex, self.boxes)

    def geoms(self) -> NDArray[np.object_]:
        """Each polygon as a shapely polygon (its exterior and holes)."""
        n = len(self)
        if not n:
            return np.empty(0, dtype=object)
        rs, pr = self.ring_start, self.poly_ring
        rings = shapely.linearrings(self.verts, indices=np.repeat(
            np.arange(rs.shape[0] - 1), np.diff(rs)))
        out: NDArray[np.object_] = shapely.polygons(
            rings, indices=np.repeat(np.arange(n), np.diff(pr)))
        return out

    @classmethod
    def of(cls, polys: list[Float] | list[list[Float]], convex: list[bool] | None = None
           ) -> Polygons:
        """From convex counter-clockwise polygons ``(M, 2)``, or from polygons given as lists
        of rings (exterior first, counter-clockwise; holes clockwise) with ``convex`` flags."""
        rings: list[Float] = []
        per: list[int] = []
        flags: list[bool] = []
        for i, poly in enumerate(polys):
            rs: list[Float] = [poly] if isinstance(poly, np.ndarray) else list(poly)  # type: ignore[call-overload]
            rings += [np.asarray(r, dtype=float).reshape(-1, 2) for r in rs]
            per.append(len(rs))
            flags.append(True if convex is None else bool(convex[i]))
        verts = np.ascontiguousarray(np.vstack(rings)) if rings else np.zeros((0, 2))
        ring_start = np.concatenate([[0], np.cumsum([r.shape[0] for r in rings])]
                                    ).astype(np.int64)
        poly_ring = np.concatenate([[0], np.cumsum(per)]).astype(np.int64)
        boxes = np.zeros((len(polys), 4))
        for i in range(len(polys)):
            v = verts[ring_start[poly_ring[i]]: ring_start[poly_ring[i + 1]]]
            boxes[i] = [v[:, 0].min(), v[:, 1].min(), v[:, 0].max(), v[:, 1].max()]
        return cls(verts, ring_start, poly_ring, np.array(flags, dtype=np.bool_), boxes)

    @classmethod
    def packed(cls, verts: Float, counts: NDArray[np.int64], boxes: Float) -> Polygons:
        """From convex polygons packed as zero-padded rows ``(P, M, 2)`` with ``counts``
        ``(P,)`` and boxes (what ``flyable`` builds vectorised)."""
        valid = np.arange(verts.shape[1])[None, :] < counts[:, None]
        ring_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        p = counts.shape[0]
        return cls(np.ascontiguousarray(verts[valid], dtype=float), ring_start,
                   np.arange(p + 1, dtype=np.int64), np.ones(p, dtype=np.bool_),
                   np.ascontiguousarray(boxes, dtype=float))


def pack(polys: list[Float]) -> Polygons:
    """Convex counter-clockwise polygons ``(M, 2)`` as :class:`Polygons`."""
    return Polygons.of(polys)


@kernel
def _enters_convex(ax, ay, bx, by, rv, a, b):  # type: ignore[no-untyped-def]
    """True when segment ab enters the interior of the convex CCW polygon rv[a:b]."""
    cnt = b - a
    # polygon edge normals (outward for CCW: (dy, -dx))
    for k in range(cnt):
        px, py = rv[a + k, 0], rv[a + k, 1]
        qx, qy = rv[a + (k + 1) % cnt, 0], rv[a + (k + 1) % cnt, 1]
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
        s = (nx * (rv[a + k, 0] - ax) + ny * (rv[a + k, 1] - ay)) / scale
        if s > _EPS:
            pos = True
        elif s < -_EPS:
            neg = True
    return pos and neg


@kernel
def _inside_convex(x, y, rv, a, b):  # type: ignore[no-untyped-def]
    """Strictly inside a convex CCW polygon rv[a:b]."""
    cnt = b - a
    for k in range(cnt):
        px, py = rv[a + k, 0], rv[a + k, 1]
        qx, qy = rv[a + (k + 1) % cnt, 0], rv[a + (k + 1) % cnt, 1]
        if (qx - px) * (y - py) - (qy - py) * (x - px) <= _EPS * math.hypot(qx - px, qy - py):
            return False
    return True


@kernel
def _inside_rings(x, y, rv, rs, r0, r1):  # type: ignore[no-untyped-def]
    """Strictly inside the polygon of rings ``r0 .. r1 - 1`` (a point within 1e-9 m of its
    boundary is not): crossing-number parity over all its rings."""
    inside = False
    for r in range(r0, r1):
        a = rs[r]
        b = rs[r + 1]
        for k in range(a, b):
            n = k + 1 if k + 1 < b else a
            px, py = rv[k, 0], rv[k, 1]
            qx, qy = rv[n, 0], rv[n, 1]
            if _grid.seg_dist2(x, y, px, py, qx, qy) <= _EPS * _EPS:
                return False  # on the boundary
            if (py > y) != (qy > y) and x < px + (y - py) * (qx - px) / (qy - py):
                inside = not inside
    return inside


@kernel
def _enters_rings(ax, ay, bx, by, rv, rs, r0, r1, buf):  # type: ignore[no-untyped-def]
    """True when segment ab enters the interior of the polygon of rings ``r0 .. r1 - 1``
    (convex or not, with holes): the segment is cut where it meets the boundary (crossings,
    touching vertices, collinear overlaps), and a piece whose midpoint is strictly inside
    enters. Touching and sliding along the boundary do not. ``buf`` holds the cut
    parameters (at least two per edge plus two)."""
    dx = bx - ax
    dy = by - ay
    ll = dx * dx + dy * dy
    if ll == 0.0:
        return _inside_rings(ax, ay, rv, rs, r0, r1)
    length = math.sqrt(ll)
    n = 0
    buf[n] = 0.0
    buf[n + 1] = 1.0
    n = 2
    for r in range(r0, r1):
        a = rs[r]
        b = rs[r + 1]
        for k in range(a, b):
            m = k + 1 if k + 1 < b else a
            px, py = rv[k, 0], rv[k, 1]
            ex = rv[m, 0] - px
            ey = rv[m, 1] - py
            den = dx * ey - dy * ex
            wx = px - ax
            wy = py - ay
            if abs(den) > 1e-12 * length * math.hypot(ex, ey):
                t = (wx * ey - wy * ex) / den
                u = (wx * dy - wy * dx) / den
                if 0.0 < t < 1.0 and -1e-12 <= u <= 1.0 + 1e-12:
                    buf[n] = t
                    n += 1
            elif abs(wx * dy - wy * dx) <= _EPS * length:  # collinear: cut at the edge's ends
                for tq in ((wx * dx + wy * dy) / ll, ((wx + ex) * dx + (wy + ey) * dy) / ll):
                    if 0.0 < tq < 1.0:
                        buf[n] = tq
                        n += 1
    cuts = np.sort(buf[:n])
    for i in range(n - 1):
        t0 = cuts[i]
        t1 = cuts[i + 1]
        if (t1 - t0) * length <= 1e-9:
            continue
        tm = 0.5 * (t0 + t1)
        if _inside_rings(ax + tm * dx, ay + tm * dy, rv, rs, r0, r1):
            return True
    return False


@kernel
def _enters(ax, ay, bx, by, polys, p, buf):  # type: ignore[no-untyped-def]
    """True when segment ab enters the interior of polygon ``p`` of ``polys``."""
    rv, rs, pr, convex, boxes = polys
    if convex[p]:
        return _enters_convex(ax, ay, bx, by, rv, rs[pr[p]], rs[pr[p] + 1])
    return _enters_rings(ax, ay, bx, by, rv, rs, pr[p], pr[p + 1], buf)


@kernel
def _inside(x, y, polys, p):  # type: ignore[no-untyped-def]
    """Strictly inside polygon ``p`` of ``polys``."""
    rv, rs, pr, convex, boxes = polys
    if convex[p]:
        return _inside_convex(x, y, rv, rs[pr[p]], rs[pr[p] + 1])
    return _inside_rings(x, y, rv, rs, pr[p], pr[p + 1])


def _scratch(polys: Polygons) -> Float:
    """A buffer for :func:`_enters_rings`: two cuts per edge of the largest polygon, plus 2."""
    if not len(polys):
        return np.zeros(2)
    per = np.diff(polys.ring_start)[np.repeat(np.arange(len(polys)),
                                              np.diff(polys.poly_ring))]
    sizes = np.bincount(np.repeat(np.arange(len(polys)), np.diff(polys.poly_ring)),
                        weights=per, minlength=len(polys))
    return np.zeros(2 * int(sizes.max(initial=0)) + 2)


@kernel
def _visibility(nodes, polys, buf):  # type: ignore[no-untyped-def]
    n = nodes.shape[0]
    boxes = polys[4]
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
            for p in range(boxes.shape[0]):
                if x1 <= boxes[p, 0] or x0 >= boxes[p, 2] or y1 <= boxes[p, 1] \
                        or y0 >= boxes[p, 3]:
                    continue
                if _enters(ax, ay, bx, by, polys, p, buf):
                    ok = False
                    break
            vis[i, j] = ok
            vis[j, i] = ok
    return vis


@kernel
def _free_nodes(nodes, polys, lo, hi):  # type: ignore[no-untyped-def]
    keep = np.ones(nodes.shape[0], dtype=np.bool_)
    for i in range(nodes.shape[0]):
        x, y = nodes[i, 0], nodes[i, 1]
        if x < lo[0] or x > hi[0] or y < lo[1] or y > hi[1]:
            keep[i] = False
            continue
        for p in range(polys[4].shape[0]):
            if _inside(x, y, polys, p):
                keep[i] = False
                break
    return keep


@kernel
def _free_nodes_indexed(nodes, polys, lo, hi, geo, gidx):  # type: ignore[no-untyped-def]
    """:func:`_free_nodes` looking only at the polygons registered in each node's cell; the
    polygons are convex, one ring each (:func:`search_shapes`), so only the convex test is
    compiled for the planners (their own kernels are fewer and compile sooner)."""
    rv, rs, pr, convex, boxes = polys
    n_poly = boxes.shape[0]
    keep = np.empty(nodes.shape[0], dtype=np.bool_)  # np.empty only (see _astar)
    nx, ny, s_off, i_off = _grid.layout(gidx)
    for i in range(nodes.shape[0]):
        keep[i] = True
        x, y = nodes[i, 0], nodes[i, 1]
        if x < lo[0] or x > hi[0] or y < lo[1] or y > hi[1]:
            keep[i] = False
            continue
        ci = _grid.cell_lo((x - geo[0]) * geo[2], nx)
        cj = _grid.cell_lo((y - geo[1]) * geo[2], ny)
        c = cj * nx + ci
        for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
            p = gidx[i_off + k]
            if p < n_poly and _inside_convex(x, y, rv, rs[pr[p]], rs[pr[p] + 1]):
                keep[i] = False
                break
    return keep


@kernel
def _visible(ax, ay, bx, by, polys, seams, geo, gidx, stamp, qid):  # type: ignore[no-untyped-def]
    """True when segment ab enters the interior of no polygon (all convex, one ring each:
    :func:`search_shapes`; so only the convex test is compiled) and runs along no seam (ids
    beyond the polygons' are seams). The polygons are looked up in the grid along the
    segment, one cell-sized piece after another (each tested once per query,
    ``stamp[p] == qid`` marks it), so a blocked segment stops near its first obstacle."""
    rv, rs, pr, convex, boxes = polys
    n_poly = boxes.shape[0]
    nx, ny, s_off, i_off = _grid.layout(gidx)
    x0 = min(ax, bx)
    x1 = max(ax, bx)
    y0 = min(ay, by)
    y1 = max(ay, by)
    ux = bx - ax
    uy = by - ay
    length = math.hypot(ux, uy)
    pieces = max(1, int(math.ceil(length / geo[3])))
    pad = 1e-6 + 1e-9 * max(max(max(abs(x0), abs(x1)), abs(y0)), abs(y1))
    for piece in range(pieces):
        t0 = piece / pieces
        t1 = (piece + 1) / pieces
        px0 = ax + t0 * (bx - ax)
        py0 = ay + t0 * (by - ay)
        px1 = ax + t1 * (bx - ax)
        py1 = ay + t1 * (by - ay)
        i0, i1, j0, j1 = _grid.box_range(geo, nx, ny, min(px0, px1) - pad, min(py0, py1) - pad,
                                         max(px0, px1) + pad, max(py0, py1) + pad)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                c = j * nx + i
                for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
                    p = gidx[i_off + k]
                    if stamp[p] == qid:
                        continue
                    stamp[p] = qid
                    if p >= n_poly:
                        # ab runs along the seam (cx, cy, dx, dy) for more than 1e-9 m: both
                        # seam ends within 1e-9 m of ab's line, and the two overlap
                        cx, cy = seams[p - n_poly, 0], seams[p - n_poly, 1]
                        dx, dy = seams[p - n_poly, 2], seams[p - n_poly, 3]
                        if length != 0.0 and not (
                                abs(ux * (cy - ay) - uy * (cx - ax)) > 1e-9 * length
                                or abs(ux * (dy - ay) - uy * (dx - ax)) > 1e-9 * length):
                            tc = (ux * (cx - ax) + uy * (cy - ay)) / length
                            td = (ux * (dx - ax) + uy * (dy - ay)) / length
                            if min(max(tc, td), length) - max(min(tc, td), 0.0) > 1e-9:
                                return False
                        continue
                    if x1 <= boxes[p, 0] or x0 >= boxes[p, 2] or y1 <= boxes[p, 1] \
                            or y0 >= boxes[p, 3]:
                        continue
                    if _enters_convex(ax, ay, bx, by, rv, rs[pr[p]], rs[pr[p] + 1]):
                        return False
    return True


@kernel
def _cuts_into(dx, dy, d, nbr):  # type: ignore[no-untyped-def]
    """True when the line along ``(dx, dy)`` (length ``d``) through a vertex cuts into the
    vertex's polygon: its two neighbours, given as unit vectors from it ``nbr`` ``(4,)``, lie
    strictly on opposite sides (sines beyond 1e-9)."""
    sa = dx * nbr[1] - dy * nbr[0]
    sb = dx * nbr[3] - dy * nbr[2]
    e = 1e-9 * d
    return (sa > e and sb < -e) or (sa < -e and sb > e)


SHADOW_BINS = 720
"""Angular bins of the per-vertex shadow map in :func:`_astar`."""
SHADOW_RING = 1
"""The shadow map uses the polygons of the cells within this many cells of the vertex."""


@kernel
def _shadows(ux, uy, polys, geo, gidx, shadow, mark, eid):  # type: ignore[no-untyped-def]
    """Fill ``shadow`` ``(B,)``: per angular bin around ``u``, the smallest distance beyond
    which every direction in the bin is blocked by one of the convex polygons registered in the
    cells within :data:`SHADOW_RING` of ``u``'s (``inf`` if none covers the whole bin). A convex
    polygon seen from outside subtends less than pi; a ray strictly inside its angular extent
    enters its interior, and a segment longer than its farthest vertex crosses it. Margins of
    1e-6 rad and 1e-6 m keep every shadow clear of tangent rays (which :func:`_enters`
    allows). Polygons that are not convex cast no shadow (a ray may pass into a notch)."""
    rv, rs, pr, convex, boxes = polys
    nb = shadow.shape[0]
    for k in range(nb):
        shadow[k] = np.inf
    nx, ny, s_off, i_off = _grid.layout(gidx)
    ci = _grid.cell_lo((ux - geo[0]) * geo[2], nx)
    cj = _grid.cell_lo((uy - geo[1]) * geo[2], ny)
    width = 2.0 * math.pi / nb
    for j in range(max(cj - SHADOW_RING, 0), min(cj + SHADOW_RING, ny - 1) + 1):
        for i in range(max(ci - SHADOW_RING, 0), min(ci + SHADOW_RING, nx - 1) + 1):
            c = j * nx + i
            for q in range(gidx[s_off + c], gidx[s_off + c + 1]):
                p = gidx[i_off + q]
                if p >= boxes.shape[0] or mark[p] == eid:
                    continue
                mark[p] = eid
                if not convex[p]:
                    continue
                v0 = rs[pr[p]]
                cnt = rs[pr[p] + 1] - v0
                cx = 0.0
                cy = 0.0
                for k in range(cnt):
                    cx += rv[v0 + k, 0]
                    cy += rv[v0 + k, 1]
                cx = cx / cnt - ux
                cy = cy / cnt - uy
                if cx == 0.0 and cy == 0.0:
                    continue
                base = math.atan2(cy, cx)
                lo = np.inf
                hi = -np.inf
                far = 0.0
                ok = True
                for k in range(cnt):
                    vx = rv[v0 + k, 0] - ux
                    vy = rv[v0 + k, 1] - uy
                    r = math.hypot(vx, vy)
                    if r < 1e-9:
                        ok = False  # u is this polygon's vertex
                        break
                    a = math.atan2(vy, vx) - base
                    if a > math.pi:
                        a -= 2.0 * math.pi
                    elif a < -math.pi:
                        a += 2.0 * math.pi
                    lo = min(lo, a)
                    hi = max(hi, a)
                    far = max(far, r)
                if not ok or hi - lo >= math.pi - 1e-6:
                    continue  # u on (or in) the polygon
                x0 = (base + lo + 1e-6 + math.pi) / width
                x1 = (base + hi - 1e-6 + math.pi) / width
                b0 = int(math.ceil(x0))
                b1 = int(math.floor(x1))
                for b in range(b0, b1):  # bins [b, b + 1) inside (x0, x1)
                    k = b % nb
                    if far + 1e-6 < shadow[k]:
                        shadow[k] = far + 1e-6


@kernel
def _astar(nodes, nbr, polys, seams, geo, gidx, bound):  # type: ignore[no-untyped-def]
    """A* from node 0 to node 1 over the bitangent visibility graph, edges found lazily.
    ``nbr`` ``(n, 4)``: unit vectors from each vertex node to its two polygon neighbours (NaN
    for start and goal).
    Edges into ``v`` with ``g + d + h(v) >= bound`` are not considered: a path found is the
    shortest if it is shorter than ``bound``. Returns (g, parent, stats): path lengths,
    predecessors (``g[1] = inf`` when nothing shorter than ``bound`` joins start and goal) and
    ``[expanded vertices, visibility tests]``."""
    n = nodes.shape[0]
    # every array by np.empty(int64, dtype class) and filled by a loop: one specialisation of
    # numba's np.empty per dtype for all kernels, no np.full / np.zeros / np.ones compiled
    g = np.empty(n, dtype=np.float64)
    h = np.empty(n, dtype=np.float64)
    parent = np.empty(n, dtype=np.int64)
    closed = np.empty(n, dtype=np.bool_)
    for i in range(n):
        g[i] = np.inf
        h[i] = math.hypot(nodes[i, 0] - nodes[1, 0], nodes[i, 1] - nodes[1, 1])
        parent[i] = -1
        closed[i] = False
    # the next vertex by a linear scan: no slower than the edge scan every expansion makes
    # anyway, and measured faster here than a binary heap (0.67 s against 0.9 s at 2 km)
    stamp = np.empty(polys[4].shape[0] + seams.shape[0], dtype=np.int64)
    for i in range(stamp.shape[0]):
        stamp[i] = -1
    mark = np.empty(polys[4].shape[0], dtype=np.int64)
    for i in range(mark.shape[0]):
        mark[i] = -1
    shadow = np.empty(SHADOW_BINS, dtype=np.float64)
    width = 2.0 * math.pi / SHADOW_BINS
    qid = 0
    expanded = 0
    g[0] = 0.0
    while True:
        u = -1
        best = np.inf
        for i in range(n):
            if not closed[i] and g[i] + h[i] < best:
                best = g[i] + h[i]
                u = i
        if u < 0 or u == 1:
            break
        closed[u] = True
        expanded += 1
        ux = nodes[u, 0]
        uy = nodes[u, 1]
        u_vertex = not math.isnan(nbr[u, 0])
        _shadows(ux, uy, polys, geo, gidx, shadow, mark, expanded)
        # refreshed per expansion, not when the goal is relaxed inside this loop: a few more
        # tests in that one expansion, and a loop LLVM optimises far better (0.55 against 0.78 s)
        limit = min(g[1], bound)
        gu = g[u]
        for v in range(n):
            if closed[v]:
                continue
            dx = nodes[v, 0] - ux
            dy = nodes[v, 1] - uy
            # max(|dx|, |dy|) <= d: most far vertices fail the bounds before any square root
            m = max(abs(dx), abs(dy))
            if gu + m >= g[v] or gu + m + h[v] >= limit:
                continue
            d = math.hypot(dx, dy)
            nd = gu + d
            if nd >= g[v] or nd + h[v] >= limit or d == 0.0:
                continue
            if u_vertex and _cuts_into(dx, dy, d, nbr[u]):
                continue
            if not math.isnan(nbr[v, 0]) and _cuts_into(dx, dy, d, nbr[v]):
                continue
            b = int((math.atan2(dy, dx) + math.pi) / width)
            if d > shadow[min(b, SHADOW_BINS - 1)]:
                continue  # behind a polygon next to u
            qid += 1
            if _visible(ux, uy, nodes[v, 0], nodes[v, 1], polys, seams, geo, gidx, stamp, qid):
                g[v] = nd
                parent[v] = u
    stats = np.empty(2, dtype=np.int64)
    stats[0] = expanded
    stats[1] = qid
    return g, parent, stats




@dataclass(frozen=True, eq=False)
class VisibilityGraph:
    """Nodes ``(n, 2)`` (0 = start, 1 = goal), which polygon each came from (-1 for start and
    goal), and edge lengths ``(n, n)`` (``inf`` where not visible)."""

    nodes: Float
    owner: NDArray[np.int64]
    weights: Float


def as_polygons(polys: list[Float] | Polygons | tuple[Float, NDArray[np.int64], Float]
                ) -> Polygons:
    """``polys`` as :class:`Polygons`: a list of convex CCW polygons, :class:`Polygons`
    already, or convex polygons packed as ``(vertices (P, M, 2), counts (P,), boxes (P, 4))``
    (zero-padded rows; what ``flyable`` builds vectorised)."""
    if isinstance(polys, Polygons):
        return polys
    if isinstance(polys, tuple):
        return Polygons.packed(*polys)
    return Polygons.of(list(polys))


def _ring_neighbours(polys: Polygons) -> tuple[Float, Float, NDArray[np.int64]]:
    """Each vertex's previous and next vertex along its ring, and its polygon."""
    rs = polys.ring_start
    sizes = np.diff(rs)
    ring = np.repeat(np.arange(sizes.shape[0]), sizes)
    k = np.arange(polys.verts.shape[0])
    first = rs[:-1][ring]
    last = rs[1:][ring] - 1
    prv = np.where(k == first, last, k - 1)
    nxt = np.where(k == last, first, k + 1)
    owner = np.repeat(np.arange(len(polys)), np.diff(polys.poly_ring))[ring]
    return polys.verts[prv], polys.verts[nxt], owner.astype(np.int64)


def _corner_nodes(polys: Polygons) -> tuple[Float, Float, NDArray[np.int64]]:
    """The vertices a shortest path can bend at, with unit vectors to their two ring
    neighbours ``(V', 4)`` and their polygon: every vertex of a convex polygon (in order), and
    the convex corners of the others (the polygon's interior is on the left of every edge, so
    a corner is convex where the turn prev -> v -> next is to the left). A path never bends at
    a reflex corner: it could cut it shorter."""
    prev, nxt, owner = _ring_neighbours(polys)
    verts = polys.verts
    e0 = verts - prev
    e1 = nxt - verts
    turn = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    keep = polys.convex[owner] | (turn > 0.0)
    rel = np.hstack([prev - verts, nxt - verts])[keep]
    a = np.hypot(rel[:, 0], rel[:, 1])[:, None]
    b = np.hypot(rel[:, 2], rel[:, 3])[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        nbr = np.hstack([rel[:, :2] / a, rel[:, 2:] / b])
    nbr = np.where(np.isfinite(nbr), nbr, 0.0)
    return verts[keep], nbr, owner[keep]


def search_shapes(polys: Polygons) -> tuple[Polygons, Float]:
    """What :func:`shortest_polyline` searches among: every polygon as convex pieces (a
    non-convex one, or one with holes, cut by
    :func:`~flypath.geometry.polygons.convex_decomposition`), and the seams between the pieces
    of one polygon ``(S, 4)``. A segment enters a polygon's interior exactly when it enters a
    piece's or runs along a seam (a seam lies inside its polygon; a segment in the polygon that
    misses every piece's interior lies on piece boundaries, so along a seam), so the search
    keeps the fast convex tests, the angular shadows, and per-piece grid cells instead of a
    whole city block's."""
    if polys.convex.all():
        return polys, np.zeros((0, 4))
    each = [[polys.verts[polys.ring_start[r]: polys.ring_start[r + 1]]
             for r in range(int(polys.poly_ring[i]), int(polys.poly_ring[i + 1]))]
            for i in range(len(polys))]
    cut = iter(convex_decompositions([(ring[0], ring[1:]) for ring, convex
                                      in zip(each, polys.convex, strict=True) if not convex]))
    rings: list[Float] = []
    seams: list[Float] = []
    for ring, convex in zip(each, polys.convex, strict=True):
        if convex:
            rings.append(ring[0])
            continue
        pieces, seam = next(cut)
        rings += pieces
        seams.append(seam.reshape(-1, 4))
    return Polygons.of(rings), np.ascontiguousarray(np.vstack(seams), dtype=float)


def visibility_graph(start: ArrayLike, goal: ArrayLike,
                     polys: list[Float] | Polygons | tuple[Float, NDArray[np.int64], Float],
                     lo: ArrayLike, hi: ArrayLike) -> VisibilityGraph:
    """The visibility graph of start, goal and every vertex of ``polys`` inside the map (all
    of them, reflex corners included: the brute-force reference)."""
    pg = as_polygons(polys)
    _, _, owner_v = _ring_neighbours(pg)
    ends = np.array([np.asarray(start, float), np.asarray(goal, float)])
    nodes = np.ascontiguousarray(np.vstack([ends, pg.verts]))
    owner = np.concatenate([[-1, -1], owner_v]).astype(np.int64)
    # fresh writable copies: numba compiles a read-only array (World's bounds are) as another type
    lo_a = np.array(lo, dtype=float)
    hi_a = np.array(hi, dtype=float)
    buf = _scratch(pg)
    keep = _free_nodes(nodes, pg.args(), lo_a, hi_a)
    keep[:2] = True
    nodes = np.ascontiguousarray(nodes[keep])
    owner = owner[keep]
    vis = _visibility(nodes, pg.args(), buf)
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


@dataclass(frozen=True, eq=False)
class Polyline:
    """A shortest polyline: ``length`` (m, ``inf`` when start and goal are not connected),
    ``points`` ``(k, 2)`` from start to goal, and ``owner`` ``(k,)``: the polygon each
    interior point is a vertex of (-1 for start and goal)."""

    length: float
    points: Float
    owner: NDArray[np.int64]
    nodes: int = 0
    """Nodes of the graph (start, goal and the free vertices)."""
    expanded: int = 0
    """Nodes A* expanded."""
    visibility_tests: int = 0
    """Edges tested for visibility (those not pruned as non-bitangent or not shorter)."""

    @property
    def found(self) -> bool:
        return math.isfinite(self.length)


def shortest_polyline(start: ArrayLike, goal: ArrayLike,
                      polys: list[Float] | Polygons | tuple[Float, NDArray[np.int64], Float],
                      lo: ArrayLike, hi: ArrayLike) -> Polyline:
    """The shortest polyline from ``start`` to ``goal`` that enters no polygon's interior and
    stays in the map ``[lo, hi]`` (lazy bitangent A*, see the module docstring). ``polys``: see
    :func:`as_polygons`. Same length as :func:`shortest_path` on :func:`visibility_graph`, in
    ``O(vertices)`` memory."""
    pg = as_polygons(polys)
    lo_a = np.array(lo, dtype=float)
    hi_a = np.array(hi, dtype=float)
    p = len(pg)
    verts, nbr_v, owner_v = _corner_nodes(pg)
    ends = np.array([np.asarray(start, float), np.asarray(goal, float)])
    nodes = np.ascontiguousarray(np.vstack([ends, verts]))
    nbr = np.ascontiguousarray(np.vstack([np.full((2, 4), np.nan), nbr_v]))
    owner = np.concatenate([[-1, -1], owner_v]).astype(np.int64)
    pieces, seams = search_shapes(pg)
    args = pieces.args()
    if p:
        seam_boxes = np.column_stack([np.minimum(seams[:, 0], seams[:, 2]),
                                      np.minimum(seams[:, 1], seams[:, 3]),
                                      np.maximum(seams[:, 0], seams[:, 2]),
                                      np.maximum(seams[:, 1], seams[:, 3])])
        grid = GridIndex.from_boxes(np.vstack([pieces.boxes, seam_boxes]), len(pieces),
                                    lo_a, hi_a)
        keep = _free_nodes_indexed(nodes, args, lo_a, hi_a, grid.geo, grid.gidx)
    else:  # nothing in the way: one straight line (the map is convex)
        grid = GridIndex.from_boxes(np.zeros((0, 4)), 0, lo_a, hi_a)
        keep = np.ones(2, dtype=bool)
    keep[:2] = True
    nodes = np.ascontiguousarray(nodes[keep])
    nbr = np.ascontiguousarray(nbr[keep])
    owner = owner[keep]
    direct = float(np.hypot(*(nodes[1] - nodes[0])))
    expanded = tests = 0
    via = np.hypot(*(nodes - nodes[0]).T) + np.hypot(*(nodes - nodes[1]).T)
    for factor in BOUND_FACTORS:
        # bounded searches first: a path shorter than the bound is the shortest, and only
        # the vertices inside the ellipse "via them shorter than the bound" can be on it
        bound = factor * direct + 1e-9
        sel = np.flatnonzero(via < bound) if math.isfinite(bound) else np.arange(len(nodes))
        sel[:2] = [0, 1]
        g, parent, stats = _astar(np.ascontiguousarray(nodes[sel]),
                                  np.ascontiguousarray(nbr[sel]), args, seams,
                                  grid.geo, grid.gidx, bound)
        expanded += int(stats[0])
        tests += int(stats[1])
        if math.isfinite(g[1]):
            break
    if not math.isfinite(g[1]):
        return Polyline(math.inf, np.zeros((0, 2)), np.zeros(0, dtype=np.int64),
                        nodes.shape[0], expanded, tests)
    idx = [1]
    while idx[-1] != 0:
        idx.append(int(parent[idx[-1]]))
    idx = [int(sel[i]) for i in reversed(idx)]
    return Polyline(float(g[1]), nodes[idx].copy(), owner[idx].copy(), nodes.shape[0],
                    expanded, tests)


@functools.cache
def warm() -> None:
    """Load (or compile) the loops of :func:`shortest_polyline` once per process, outside any
    planning time (not those of :func:`visibility_graph`, the reference: no planner needs
    them)."""
    shortest_polyline([0.0, 0.0], [3.0, 0.0], [rect_polygon([1.0, -1.0], [2.0, 1.0])],
                      [-5.0, -5.0], [5.0, 5.0])
