r"""Exact shortest polylines at city scale: Polyanya over a triangulation of the free space.

:func:`~flypath.spatial.visibility.shortest_polyline` (bitangent A*) scans every polygon vertex
from every vertex it expands, so its time grows with the square of the city: 275 s on an 8 km
city of 45 000 buildings. Here the same shortest polyline is found with **Polyanya** (Cui,
Harabor & Grastien, IJCAI 2017), an exact any-angle search over a navigation mesh, whose cost
per query depends on the triangles near the route, not on the buildings far from it:

* **the mesh** (:class:`NavMesh`, built once per set of polygons by :meth:`NavMesh.build`): a
  constrained Delaunay triangulation of the map rectangle (or of a convex region in it, such
  as the corridor about a trip of :mod:`flypath.spatial.corridor`) with every polygon edge as a
  constraint, by Shewchuk's *Triangle* (the ``triangle`` package; segments that cross are split
  at their crossing), keeping the triangles whose centroid is inside the map and inside no
  polygon (each triangle lies wholly inside or outside each polygon, since no constraint crosses
  it). Overlapping polygons need no union first. A vertex is a *corner* where it touches an
  edge with no triangle across it (an obstacle's or the map's boundary): only there can a
  shortest path bend. Memory is ``O(vertices)``; nothing pairwise is stored.
* **the search** (:func:`_search`): A* over *search nodes* ``(interval, root)``: an interval of
  a mesh edge every point of which is seen from the root (the start or a corner vertex) along a
  taut path, with ``g`` the length to the root and ``h`` the length from the root through the
  interval to the goal (the goal mirrored across the edge's line when on the root's side), a
  lower bound. A node is expanded by projecting its interval through the triangle beyond:
  *observable* successors keep the root; where the interval ends at a corner vertex the region
  behind it gets *non-observable* successors rooted at that corner. A root reached again with a
  larger ``g`` is pruned (root-level pruning); a node with one successor is expanded on at once.
  The first time a node whose triangle holds the goal is taken off the open list, its ``f`` is
  the shortest length (``h`` is then exact).

* **landmarks** (:meth:`NavMesh.with_landmarks`, optional): exact distances from a few mesh
  vertices to every vertex, one sweep of the whole mesh each, give every node a second lower
  bound that knows the streets (ALT, Goldberg & Harrelson 2005: the triangle inequality through
  a landmark beyond the goal). Worth it for many queries on one mesh; the lengths do not change.
* **saved** (:meth:`NavMesh.save`, :meth:`NavMesh.load`): a ``.npz`` stamped with
  :func:`mesh_key` of what it was built from.

The lengths are those of the visibility-graph search (the same polylines up to ties): tested on
random scenes against the dense visibility graph and Dijkstra. Degenerate inputs the mesh
cannot represent (a start or goal inside a polygon or outside the map) give "not found", as the
visibility search does.

Why Polyanya and not a sparse visibility graph: a visibility graph of a city, even restricted to
bitangent edges between convex corners, has ``O(n^2)`` edges in the worst case and takes
``O(n^2 log n)`` to build (45 000 buildings are ~180 000 corners); Polyanya needs only the
triangulation (``O(n log n)``, ~1 s at 8 km) and answers a query by sweeping intervals outwards
from the start, touching only the triangles the search reaches.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath._files import atomic_open
from flypath._jit import kernel
from flypath.spatial import grid as _grid
from flypath.spatial import visibility as _vis
from flypath.spatial.index import GridIndex

__all__ = ["NavMesh", "MESH_FORMAT", "MESH_POLYGONS", "MESH_VERTICES", "meshed", "mesh_key",
           "shortest_polyline"]

Float = NDArray[np.float64]
_EPS = 1e-9
"""Tolerance: points closer than this (m) are the same, sines below it are collinear."""


# --- the search ------------------------------------------------------------------------------

@kernel
def _orient(ax, ay, bx, by, cx, cy):  # type: ignore[no-untyped-def]
    """Sign of the turn a -> b -> c: 1 counter-clockwise, -1 clockwise, 0 collinear (sine of
    the angle at a within 1e-9, or a point within 1e-9 m of a)."""
    ux = bx - ax
    uy = by - ay
    vx = cx - ax
    vy = cy - ay
    c = ux * vy - uy * vx
    tol = _EPS * math.hypot(ux, uy) * math.hypot(vx, vy) + 1e-18
    if c > tol:
        return 1
    if c < -tol:
        return -1
    return 0


@kernel
def _same(ax, ay, bx, by):  # type: ignore[no-untyped-def]
    return abs(ax - bx) <= _EPS and abs(ay - by) <= _EPS


@kernel
def _cross_at(px, py, qx, qy, rx, ry, sx, sy):  # type: ignore[no-untyped-def]
    """Where the line through r and s meets the line through p and q (a point of pq): p if
    they are parallel."""
    dx = qx - px
    dy = qy - py
    ex = sx - rx
    ey = sy - ry
    den = dx * ey - dy * ex
    if den == 0.0:
        return px, py
    t = ((rx - px) * ey - (ry - py) * ex) / den
    t = min(max(t, 0.0), 1.0)
    return px + t * dx, py + t * dy


@kernel
def _h(rx, ry, lx, ly, qx, qy, gx, gy):  # type: ignore[no-untyped-def]
    """Length from root r through the interval [l, q] (left, right) to the goal: straight when
    the line from r to the goal (mirrored across the interval's line when on r's side) crosses
    the interval, else via its nearer end."""
    if _same(rx, ry, lx, ly) or _same(rx, ry, qx, qy):
        return math.hypot(gx - rx, gy - ry)
    ex = qx - lx
    ey = qy - ly
    sr = ex * (ry - ly) - ey * (rx - lx)
    sg = ex * (gy - ly) - ey * (gx - lx)
    if (sr > 0.0) == (sg > 0.0):
        e2 = ex * ex + ey * ey
        if e2 > 0.0:
            t = ((gx - lx) * ex + (gy - ly) * ey) / e2
            fx = lx + t * ex
            fy = ly + t * ey
            gx = 2.0 * fx - gx
            gy = 2.0 * fy - gy
    dx = gx - rx
    dy = gy - ry
    den = dx * ey - dy * ex
    if abs(den) < 1e-12 * (abs(dx) + abs(dy) + 1.0) * (abs(ex) + abs(ey) + 1.0):
        dl = math.hypot(lx - rx, ly - ry)
        dq = math.hypot(qx - rx, qy - ry)
        if dl < dq:
            return dl + math.hypot(gx - lx, gy - ly)
        return dq + math.hypot(gx - qx, gy - qy)
    # the crossing's parameter along l -> q
    t = ((rx - lx) * dy - (ry - ly) * dx) / (ex * dy - ey * dx)
    if t < 0.0:
        return math.hypot(lx - rx, ly - ry) + math.hypot(gx - lx, gy - ly)
    if t > 1.0:
        return math.hypot(qx - rx, qy - ry) + math.hypot(gx - qx, gy - qy)
    return math.hypot(gx - rx, gy - ry)


@kernel
def _in_tri(x, y, verts, tri, t):  # type: ignore[no-untyped-def]
    """Point (x, y) in triangle t (closed, within 1e-9 m)."""
    for k in range(3):
        a = tri[t, k]
        b = tri[t, (k + 1) % 3]
        ax, ay = verts[a, 0], verts[a, 1]
        bx, by = verts[b, 0], verts[b, 1]
        c = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
        if c < -_EPS * math.hypot(bx - ax, by - ay):
            return False
    return True


@kernel
def _locate_in(x, y, verts, tri, alive, geo, gidx, base, out, n):  # type: ignore[no-untyped-def]
    """The live triangles of one grid (its ids plus ``base``) that contain (x, y), into
    ``out`` after its first ``n``; returns how many ``out`` holds then."""
    nx, ny, s_off, i_off = _grid.layout(gidx)
    ci = _grid.cell_lo((x - geo[0]) * geo[2], nx)
    cj = _grid.cell_lo((y - geo[1]) * geo[2], ny)
    c = cj * nx + ci
    for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
        t = base + gidx[i_off + k]
        if n < out.shape[0] and alive[t] and _in_tri(x, y, verts, tri, t):
            out[n] = t
            n += 1
    return n


@kernel
def _locate(x, y, verts, tri, alive, geo, gidx, geo2, gidx2, t0, out):  # type: ignore[no-untyped-def]
    """The triangles that contain (x, y), into ``out``; returns how many. ``geo``, ``gidx``:
    the grid of the triangles the mesh was built with; ``geo2``, ``gidx2``: of those a cut
    added (ids from ``t0`` on); ``alive``: False for those a cut took out."""
    n = _locate_in(x, y, verts, tri, alive, geo, gidx, 0, out, 0)
    return _locate_in(x, y, verts, tri, alive, geo2, gidx2, t0, out, n)


@kernel
def _vertex_at(x, y, verts, tri, alive, geo, gidx, geo2, gidx2, t0, fan):  # type: ignore[no-untyped-def]
    """The vertex at exactly (x, y) (a corner of a triangle that contains it), or -1."""
    out = np.empty(fan, dtype=np.int64)
    n = _locate(x, y, verts, tri, alive, geo, gidx, geo2, gidx2, t0, out)
    for i in range(n):
        for k in range(3):
            v = tri[out[i], k]
            if verts[v, 0] == x and verts[v, 1] == y:
                return v
    return -1


@kernel
def _grow(a, n):  # type: ignore[no-untyped-def]
    """``a`` ``(m, k)`` in an array of twice the rows (its first ``n`` copied)."""
    b = np.empty((2 * a.shape[0] + 16, a.shape[1]), dtype=a.dtype)
    for i in range(n):
        for j in range(a.shape[1]):
            b[i, j] = a[i, j]
    return b


@kernel
def _push(hk, hv, cnt, key, val):  # type: ignore[no-untyped-def]
    """Put ``val`` with priority ``key`` on the open list (a binary heap of ``cnt[1]``
    entries); returns the heap's arrays, grown when full."""
    n = cnt[1]
    if n >= hk.shape[0]:
        k2 = np.empty(2 * n + 16, dtype=np.float64)
        v2 = np.empty(2 * n + 16, dtype=np.int64)
        for i in range(n):
            k2[i] = hk[i]
            v2[i] = hv[i]
        hk, hv = k2, v2
    i = n
    hk[i] = key
    hv[i] = val
    while i > 0:
        p = (i - 1) // 2
        if hk[p] <= hk[i]:
            break
        hk[p], hk[i] = hk[i], hk[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    cnt[1] = n + 1
    return hk, hv


@kernel
def _pop(hk, hv, cnt):  # type: ignore[no-untyped-def]
    """Take the entry of smallest priority off the open list."""
    top = hv[0]
    n = cnt[1] - 1
    cnt[1] = n
    hk[0] = hk[n]
    hv[0] = hv[n]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        b = a + 1
        c = b if b < n and hk[b] < hk[a] else a
        if hk[i] <= hk[c]:
            break
        hk[c], hk[i] = hk[i], hk[c]
        hv[c], hv[i] = hv[i], hv[c]
        i = c
    return top


# node rows: F = [left x, left y, right x, right y, g, f], N = [root, left vertex, right vertex,
# next triangle, parent]; root -1 is the start. cnt = [nodes, open-list entries].
_OBS = 0
_LEFT = 1
_RIGHT = 2


@kernel
def _node(F, N, cnt, lx, ly, qx, qy, g, f, root, lv, rv, nxt, parent):  # type: ignore[no-untyped-def]
    """Append a node; returns the node arrays (grown when full)."""
    n = cnt[0]
    if n >= F.shape[0]:
        F = _grow(F, n)
        N = _grow(N, n)
    F[n, 0], F[n, 1], F[n, 2], F[n, 3], F[n, 4], F[n, 5] = lx, ly, qx, qy, g, f
    N[n, 0], N[n, 1], N[n, 2], N[n, 3], N[n, 4] = root, lv, rv, nxt, parent
    cnt[0] = n + 1
    return F, N


@kernel
def _f(g, rx, ry, lx, ly, qx, qy, lv, rv, gx, gy, verts, lm, ghi):  # type: ignore[no-untyped-def]
    """``g`` plus a lower bound of the rest from root ``r`` through the interval ``[l, q]`` on
    the edge of vertices ``lv``, ``rv`` to the goal: the straight line (:func:`_h`), or by each
    landmark ``L`` beyond the goal: for ``p`` on the interval and ``u`` an end of the edge,
    ``|r p| + d(p, goal) >= dist(r, interval) + d(L, u) - max |u p| - d(L, goal)`` (the triangle
    inequality twice). ``lm`` ``(K, V)``: exact distances from each landmark to every vertex;
    ``ghi`` ``(K,)``: upper bounds of its distance to the goal; vertices from ``V`` on (added
    by a cut since the landmarks were swept) have no distances and bound nothing. ``gx`` NaN:
    no goal (a landmark's sweep), 0."""
    if math.isnan(gx):
        return g
    h = _h(rx, ry, lx, ly, qx, qy, gx, gy)
    w = lm.shape[1]  # a cut's new vertices (from w on) have no distances
    if lm.shape[0] and (lv < w or rv < w):
        near = math.sqrt(_grid.seg_dist2(rx, ry, lx, ly, qx, qy))
        su = max(math.hypot(verts[lv, 0] - lx, verts[lv, 1] - ly),
                 math.hypot(verts[lv, 0] - qx, verts[lv, 1] - qy))
        sw = max(math.hypot(verts[rv, 0] - lx, verts[rv, 1] - ly),
                 math.hypot(verts[rv, 0] - qx, verts[rv, 1] - qy))
        for k in range(lm.shape[0]):  # a vertex the landmark never reached: no bound
            a = lm[k, lv] - su if lv < w and lm[k, lv] < math.inf else -math.inf
            b = lm[k, rv] - sw if rv < w and lm[k, rv] < math.inf else -math.inf
            h = max(h, near + max(a, b) - ghi[k])
    return g + h


@kernel
def _put(S, n, kind, ax, ay, bx, by, e):  # type: ignore[no-untyped-def]
    S[n, 0], S[n, 1], S[n, 2], S[n, 3], S[n, 4], S[n, 5] = kind, ax, ay, bx, by, e
    return n + 1


@kernel
def _successors(F, N, u, rx, ry, verts, tri, corner, S):  # type: ignore[no-untyped-def]
    """The successors of node ``u`` (root at ``(rx, ry)``) in the triangle it enters, into
    ``S`` rows ``[type, left x, left y, right x, right y, edge]`` (edge: index k of the
    triangle's edge from its vertex k to k + 1); returns how many."""
    p = N[u, 3]
    lx, ly, qx, qy = F[u, 0], F[u, 1], F[u, 2], F[u, 3]
    lv = N[u, 1]
    rv = N[u, 2]
    # the triangle from the right vertex: t1 (right), t2 (opposite), t3 (left), anticlockwise
    e12 = 0
    for k in range(3):
        if tri[p, k] == rv:
            e12 = k
    e23 = (e12 + 1) % 3
    x1, y1 = verts[rv, 0], verts[rv, 1]
    x2, y2 = verts[tri[p, e23], 0], verts[tri[p, e23], 1]
    x3, y3 = verts[lv, 0], verts[lv, 1]
    if _same(rx, ry, lx, ly) or _same(rx, ry, qx, qy) or _orient(rx, ry, qx, qy, lx, ly) == 0:
        # the root is on the interval's line: turn at its nearer end (a corner), from where
        # every other edge of the triangle is seen whole
        left = _same(rx, ry, lx, ly) or (not _same(rx, ry, qx, qy) and math.hypot(
            lx - rx, ly - ry) < math.hypot(qx - rx, qy - ry))
        if not corner[lv if left else rv]:
            return 0
        kind = _LEFT if left else _RIGHT
        n = _put(S, 0, kind, x2, y2, x1, y1, e12)
        return _put(S, n, kind, x3, y3, x2, y2, e23)
    at_left = _same(lx, ly, x3, y3)
    at_right = _same(qx, qy, x1, y1)
    turn_left = at_left and corner[lv]
    turn_right = at_right and corner[rv]
    n = 0
    ol = _orient(rx, ry, lx, ly, x2, y2)
    if ol >= 0:
        # the left ray leaves through edge 1-2 (or through t2); so does the right one
        if ol > 0:
            ax, ay = _cross_at(x1, y1, x2, y2, rx, ry, lx, ly)
        else:
            ax, ay = x2, y2
        bx, by = (x1, y1) if at_right else _cross_at(x1, y1, x2, y2, rx, ry, qx, qy)
        n = _put(S, n, _OBS, ax, ay, bx, by, e12)
        if turn_left:
            if ol > 0:
                n = _put(S, n, _LEFT, x2, y2, ax, ay, e12)
            n = _put(S, n, _LEFT, x3, y3, x2, y2, e23)
        return n
    # the left ray leaves through edge 2-3
    ax, ay = (x3, y3) if at_left else _cross_at(x2, y2, x3, y3, rx, ry, lx, ly)
    orr = _orient(rx, ry, qx, qy, x2, y2)
    if orr <= 0:
        # and so does the right ray (or through t2)
        bx, by = _cross_at(x2, y2, x3, y3, rx, ry, qx, qy) if orr < 0 else (x2, y2)
        if turn_right:
            n = _put(S, n, _RIGHT, x2, y2, x1, y1, e12)
            if orr < 0:
                n = _put(S, n, _RIGHT, bx, by, x2, y2, e23)
        return _put(S, n, _OBS, ax, ay, bx, by, e23)
    bx, by = (x1, y1) if at_right else _cross_at(x1, y1, x2, y2, rx, ry, qx, qy)
    n = _put(S, n, _OBS, x2, y2, bx, by, e12)
    return _put(S, n, _OBS, ax, ay, x2, y2, e23)


@kernel
def _observable_only(S, n):  # type: ignore[no-untyped-def]
    """Keep only the observable rows of ``S[:n]``; returns how many."""
    m = 0
    for i in range(n):
        if S[i, 0] == _OBS:
            for j in range(6):
                S[m, j] = S[i, j]
            m += 1
    return m


@kernel
def _sees(rx, ry, lx, ly, qx, qy, vx, vy):  # type: ignore[no-untyped-def]
    """``v`` is inside the closed cone from ``r`` through the interval ``[l, q]``."""
    return _orient(rx, ry, lx, ly, vx, vy) <= 0 and _orient(rx, ry, qx, qy, vx, vy) >= 0


@kernel
def _through_pinch(F, N, hk, hv, cnt, u, v, g, verts, tri, pinch_at, pinch_tri, goal, lm,
                   ghi):  # type: ignore[no-untyped-def]
    """Nodes rooted at pinch ``v`` (reached at length ``g`` from node ``u``) into every
    triangle around it, each entered along its edge from the pinch (so that, seen from there,
    it is a turn at the pinch)."""
    vx, vy = verts[v, 0], verts[v, 1]
    for q in range(pinch_at[v], pinch_at[v + 1]):
        t = pinch_tri[q]
        k = 0
        for j in range(3):
            if tri[t, j] == v:
                k = j
        w = tri[t, (k + 1) % 3]
        f = _f(g, vx, vy, vx, vy, verts[w, 0], verts[w, 1], v, w, goal[0], goal[1], verts, lm,
               ghi)
        F, N = _node(F, N, cnt, vx, vy, verts[w, 0], verts[w, 1], g, f, v, v, w, t, u)
        hk, hv = _push(hk, hv, cnt, f, cnt[0] - 1)
    return F, N, hk, hv


@kernel
def _path(F, N, final, start, goal, verts):  # type: ignore[no-untyped-def]
    """The polyline of goal node ``final``: the roots along its parents, a turn at an end of
    its interval if the goal is outside the cone the root sees through it, the goal. Returns
    (length, points, vertex ids: -1 for start, goal and a turn off a vertex)."""
    sx, sy, gx, gy = start[0], start[1], goal[0], goal[1]
    root = N[final, 0]
    rx, ry = (sx, sy) if root < 0 else (verts[root, 0], verts[root, 1])
    tx = np.nan
    ty = np.nan
    tv = -1
    if _orient(rx, ry, F[final, 0], F[final, 1], gx, gy) > 0:
        tx, ty, tv = F[final, 0], F[final, 1], N[final, 1]
    elif _orient(rx, ry, F[final, 2], F[final, 3], gx, gy) < 0:
        tx, ty, tv = F[final, 2], F[final, 3], N[final, 2]
    if tv >= 0 and not _same(tx, ty, verts[tv, 0], verts[tv, 1]):
        tv = -1
    count = 2 if math.isnan(tx) else 3
    u = N[final, 4]
    last = root
    while u >= 0:
        if N[u, 0] != last:
            count += 1
            last = N[u, 0]
        u = N[u, 4]
    pts = np.empty((count, 2), dtype=np.float64)
    ids = np.empty(count, dtype=np.int64)
    k = count - 1
    pts[k, 0], pts[k, 1], ids[k] = gx, gy, -1
    k -= 1
    if not math.isnan(tx):
        pts[k, 0], pts[k, 1], ids[k] = tx, ty, tv
        k -= 1
    u = final
    last = -2
    while u >= 0:
        r = N[u, 0]
        if r != last:
            pts[k, 0], pts[k, 1] = (sx, sy) if r < 0 else (verts[r, 0], verts[r, 1])
            ids[k] = r
            k -= 1
            last = r
        u = N[u, 4]
    length = 0.0
    for i in range(count - 1):
        length += math.hypot(pts[i + 1, 0] - pts[i, 0], pts[i + 1, 1] - pts[i, 1])
    return length, pts, ids


@kernel
def _start_nodes(F, N, hk, hv, cnt, found, ns, start, goal, verts, tri, adj, lm, ghi):  # type: ignore[no-untyped-def]
    """The first nodes: every edge of a triangle holding the start (``found[:ns]``), seen
    whole from it. Returns the node and open-list arrays."""
    sx, sy, gx, gy = start[0], start[1], goal[0], goal[1]
    for i in range(ns):
        t = found[i]
        for k in range(3):
            a = tri[t, k]
            b = tri[t, (k + 1) % 3]
            if adj[t, k] < 0 or _orient(verts[a, 0], verts[a, 1], verts[b, 0], verts[b, 1],
                                        sx, sy) == 0:
                continue  # a wall, or the start is on this edge
            f = _f(0.0, sx, sy, verts[b, 0], verts[b, 1], verts[a, 0], verts[a, 1], b, a, gx, gy,
                   verts, lm, ghi)
            F, N = _node(F, N, cnt, verts[b, 0], verts[b, 1], verts[a, 0], verts[a, 1], 0.0, f,
                         -1, b, a, adj[t, k], -1)
            hk, hv = _push(hk, hv, cnt, f, cnt[0] - 1)
    return F, N, hk, hv


@kernel
def _expand(F, N, hk, hv, cnt, u, start, goal, goal_tri, verts, tri, adj, corner, pinch_at,
            pinch_tri, root_g, pinch_g, up, turns, lm, ghi, S, stats):  # type: ignore[no-untyped-def]
    """Expand node ``u``, and at once a lone successor in turn: its successors go on the open
    list, a pinch it sees is passed through, and in a sweep (goal NaN) every vertex it sees
    gets its length in ``up``. Returns the node and open-list arrays."""
    sx, sy, gx, gy = start[0], start[1], goal[0], goal[1]
    sweep = math.isnan(gx)
    while True:
        root = N[u, 0]
        rx, ry = (sx, sy) if root < 0 else (verts[root, 0], verts[root, 1])
        p = N[u, 3]
        first = cnt[0]
        for j in range(3):
            v = tri[p, j]
            if not (sweep or pinch_at[v + 1] > pinch_at[v]) or v == root or not _sees(
                    rx, ry, F[u, 0], F[u, 1], F[u, 2], F[u, 3], verts[v, 0], verts[v, 1]):
                continue
            g = F[u, 4] + math.hypot(verts[v, 0] - rx, verts[v, 1] - ry)
            if sweep:
                up[v] = min(up[v], g)
            if not turns or pinch_at[v + 1] == pinch_at[v] or g + _EPS >= pinch_g[v] \
                    or root_g[v] + _EPS < g:
                continue
            pinch_g[v] = g
            root_g[v] = min(root_g[v], g)
            F, N, hk, hv = _through_pinch(F, N, hk, hv, cnt, u, v, g, verts, tri, pinch_at,
                                          pinch_tri, goal, lm, ghi)
        pushed = cnt[0] - first
        n_s = _successors(F, N, u, rx, ry, verts, tri, corner, S)
        if not turns:
            n_s = _observable_only(S, n_s)
        for s in range(n_s):
            e = int(S[s, 5])
            nxt = adj[p, e]
            if nxt < 0:
                continue
            kind = int(S[s, 0])
            new_root = root if kind == _OBS else N[u, 1] if kind == _LEFT else N[u, 2]
            g = F[u, 4]
            if kind == _LEFT:
                g += math.hypot(F[u, 0] - rx, F[u, 1] - ry)
            elif kind == _RIGHT:
                g += math.hypot(F[u, 2] - rx, F[u, 3] - ry)
            if new_root >= 0:
                if root_g[new_root] + _EPS < g:
                    continue
                root_g[new_root] = min(root_g[new_root], g)
            nrx, nry = (sx, sy) if new_root < 0 else (verts[new_root, 0], verts[new_root, 1])
            f = _f(g, nrx, nry, S[s, 1], S[s, 2], S[s, 3], S[s, 4], tri[p, (e + 1) % 3],
                   tri[p, e], gx, gy, verts, lm, ghi)
            F, N = _node(F, N, cnt, S[s, 1], S[s, 2], S[s, 3], S[s, 4], g, f, new_root,
                         tri[p, (e + 1) % 3], tri[p, e], nxt, u)
        made = cnt[0] - first - pushed
        stats[1] += made + pushed
        if made == 1 and N[first + pushed, 3] != goal_tri:
            u = first + pushed  # one successor: expand it at once
            continue
        for j in range(first + pushed, cnt[0]):
            hk, hv = _push(hk, hv, cnt, F[j, 5], j)
        break
    return F, N, hk, hv


SWEEP_COMPACT_NODES = 1_000_000
"""A landmark's sweep keeps at most about this many nodes (or 4 x those on the open list):
beyond, the nodes already expanded are dropped (a sweep needs no path back). Without it the
8 km benchmark process peaked at 6.4 GB."""


@kernel
def _compact(F, N, hv, cnt):  # type: ignore[no-untyped-def]
    """Keep only the nodes on the open list (their order on it unchanged); returns the
    arrays."""
    n = cnt[1]
    F2 = np.empty((2 * n + 16, F.shape[1]), dtype=F.dtype)
    N2 = np.empty((2 * n + 16, N.shape[1]), dtype=N.dtype)
    for i in range(n):
        j = hv[i]
        for k in range(F.shape[1]):
            F2[i, k] = F[j, k]
        for k in range(N.shape[1]):
            N2[i, k] = N[j, k]
        N2[i, 4] = -1  # parents are gone
        hv[i] = i
    cnt[0] = n
    return F2, N2


@kernel
def _search(start, goal, verts, tri, adj, alive, corner, pinch_at, pinch_tri, geo, gidx, geo2,
            gidx2, t0, fan, lm, ghi, up, turns, keep, cap):  # type: ignore[no-untyped-def]
    """Polyanya from ``start`` to ``goal`` (see the module docstring). Returns (length, path
    points ``(k, 2)``, path vertex ids ``(k,)`` with -1 for start, goal and a turn off a vertex,
    stats ``[expanded, generated]``); length inf when the goal cannot be reached. ``alive``,
    ``geo``, ``gidx``, ``geo2``, ``gidx2``, ``t0``: where the triangles are (:func:`_locate`).
    ``fan``: the most triangles around a vertex. ``pinch_at`` ``(V + 1,)`` / ``pinch_tri``: per
    vertex where free space meets itself at one point, every triangle around it (CSR).
    ``lm``, ``ghi``: landmark bounds (:func:`_f`; ``(0, V)`` and ``(0,)`` for none). A goal of
    NaN sweeps the whole mesh (a landmark's distances) and writes into ``up`` ``(V,)`` every
    vertex's shortest length from the start (the least over the roots that see it); with
    ``turns`` False, only what the start sees (no turn at a corner); a sweep keeps about
    ``keep`` nodes at most (:data:`SWEEP_COMPACT_NODES`). ``cap``: no path (inf) once the
    least ``f`` left is larger (``inf`` for none)."""
    stats = np.zeros(2, dtype=np.int64)
    sx, sy, gx, gy = start[0], start[1], goal[0], goal[1]
    sweep = math.isnan(gx)
    nv = verts.shape[0]
    root_g = np.empty(nv, dtype=np.float64)
    pinch_g = np.empty(nv, dtype=np.float64)
    for i in range(nv):
        root_g[i] = math.inf
        pinch_g[i] = math.inf
    found = np.empty(fan, dtype=np.int64)  # a point on a vertex is in all its triangles
    end = np.empty(fan, dtype=np.int64)
    ns = _locate(sx, sy, verts, tri, alive, geo, gidx, geo2, gidx2, t0, found)
    ne = 0 if sweep else _locate(gx, gy, verts, tri, alive, geo, gidx, geo2, gidx2, t0, end)
    if ns == 0 or (ne == 0 and not sweep):
        return math.inf, np.empty((0, 2)), np.empty(0, dtype=np.int64), stats
    goal_tri = end[0] if ne else -1
    if sweep:  # the vertices of the start's own triangles are in sight
        for i in range(ns):
            for k in range(3):
                v = tri[found[i], k]
                up[v] = min(up[v], math.hypot(verts[v, 0] - sx, verts[v, 1] - sy))
    for i in range(ns):
        for j in range(ne):
            if found[i] == end[j] or _same(sx, sy, gx, gy):  # one triangle: a straight line
                if math.hypot(gx - sx, gy - sy) > cap:
                    return math.inf, np.empty((0, 2)), np.empty(0, dtype=np.int64), stats
                pts = np.empty((2, 2), dtype=np.float64)
                pts[0, 0], pts[0, 1], pts[1, 0], pts[1, 1] = sx, sy, gx, gy
                ids = np.empty(2, dtype=np.int64)
                ids[0] = -1
                ids[1] = -1
                return math.hypot(gx - sx, gy - sy), pts, ids, stats
    F = np.empty((1024, 6), dtype=np.float64)
    N = np.empty((1024, 5), dtype=np.int64)
    hk = np.empty(1024, dtype=np.float64)
    hv = np.empty(1024, dtype=np.int64)
    cnt = np.zeros(2, dtype=np.int64)
    S = np.empty((8, 6), dtype=np.float64)
    F, N, hk, hv = _start_nodes(F, N, hk, hv, cnt, found, ns, start, goal, verts, tri, adj, lm,
                                ghi)
    final = -1
    while cnt[1] > 0:
        if sweep and cnt[0] > keep and cnt[0] > 4 * cnt[1]:
            F, N = _compact(F, N, hv, cnt)
        u = _pop(hk, hv, cnt)
        stats[0] += 1
        if F[u, 5] > cap:
            break  # every way left is longer than the cap
        if N[u, 3] == goal_tri:
            final = u
            break
        if N[u, 0] >= 0 and root_g[N[u, 0]] + _EPS < F[u, 4]:
            continue  # its root was reached shorter since
        F, N, hk, hv = _expand(F, N, hk, hv, cnt, u, start, goal, goal_tri, verts, tri, adj,
                               corner, pinch_at, pinch_tri, root_g, pinch_g, up, turns, lm,
                               ghi, S, stats)
    if final < 0:
        return math.inf, np.empty((0, 2)), np.empty(0, dtype=np.int64), stats
    length, pts, ids = _path(F, N, final, start, goal, verts)
    return length, pts, ids, stats


@kernel
def _free_triangles(cent, polys, ring, geo, gidx):  # type: ignore[no-untyped-def]
    """Per triangle centroid: strictly inside the map (the convex anticlockwise ``ring``
    ``(k, 2)``) and inside no polygon (any polygon, holes too)."""
    n_poly = polys[4].shape[0]
    keep = np.empty(cent.shape[0], dtype=np.bool_)
    nx, ny, s_off, i_off = _grid.layout(gidx)
    m = ring.shape[0]
    for i in range(cent.shape[0]):
        x, y = cent[i, 0], cent[i, 1]
        keep[i] = True
        for k in range(m):
            ax, ay = ring[k, 0], ring[k, 1]
            bx, by = ring[(k + 1) % m, 0], ring[(k + 1) % m, 1]
            if (bx - ax) * (y - ay) - (by - ay) * (x - ax) <= 0.0:
                keep[i] = False
                break
        if not keep[i] or nx == 0:
            continue
        ci = _grid.cell_lo((x - geo[0]) * geo[2], nx)
        cj = _grid.cell_lo((y - geo[1]) * geo[2], ny)
        c = cj * nx + ci
        for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
            p = gidx[i_off + k]
            if p < n_poly and _vis._inside(x, y, polys, p):
                keep[i] = False
                break
    return keep


@kernel
def _faces(adj, wall):  # type: ignore[no-untyped-def]
    """Label the triangles joined across edges that are not walls (``wall`` ``(T, 3)``):
    (label per triangle, the first triangle of each label)."""
    n = adj.shape[0]
    face = np.empty(n, dtype=np.int64)
    for i in range(n):
        face[i] = -1
    stack = np.empty(n, dtype=np.int64)
    first = np.empty(n, dtype=np.int64)
    nf = 0
    for t0 in range(n):
        if face[t0] >= 0:
            continue
        face[t0] = nf
        first[nf] = t0
        top = 1
        stack[0] = t0
        while top > 0:
            top -= 1
            t = stack[top]
            for k in range(3):
                u = adj[t, k]
                if u >= 0 and not wall[t, k] and face[u] < 0:
                    face[u] = nf
                    stack[top] = u
                    top += 1
        nf += 1
    return face, first[:nf].copy()


def _corners(verts: Float, tri: NDArray[np.int64], adj: NDArray[np.int64]
             ) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64]]:
    """The vertices a shortest path can bend at: on an edge with no triangle across it, with
    more than a half turn of free space around them (an obstacle's convex corner; not a concave
    one, where polygons cross, or on the map's edge), or a *pinch*, where free space touches
    itself (4 or more such edges: two footprints touching at a corner). Returns the flags and,
    per pinch, the triangles around it (CSR: ``pinch_at`` ``(V + 1,)``, ``pinch_tri``)."""
    nv = verts.shape[0]
    bt, bk = np.nonzero(adj < 0)
    ends = np.concatenate([tri[bt, bk], tri[bt, (bk + 1) % 3]])
    walls = np.bincount(ends, minlength=nv)
    p = verts[tri]
    angle = np.zeros(nv)
    for k in range(3):
        u = p[:, (k + 1) % 3] - p[:, k]
        v = p[:, (k + 2) % 3] - p[:, k]
        a = np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]),
                       u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1])
        angle += np.bincount(tri[:, k], weights=a, minlength=nv)
    pinch = walls >= 4
    corner = ((walls > 0) & (angle > math.pi + 1e-9)) | pinch
    t_of = np.repeat(np.arange(tri.shape[0], dtype=np.int64), 3)
    v_of = tri.reshape(-1)
    sel = pinch[v_of]
    order = np.argsort(v_of[sel], kind="stable")
    pinch_tri = np.ascontiguousarray(t_of[sel][order])
    pinch_at = np.zeros(nv + 1, dtype=np.int64)
    np.cumsum(np.bincount(v_of[sel], minlength=nv), out=pinch_at[1:])
    return corner, pinch_at, pinch_tri


@kernel
def _box_pairs(boxes, owner, geo, gidx):  # type: ignore[no-untyped-def]
    """The pairs ``(a, b)``, ``a < b``, of the ``boxes`` ``(n, 4)`` that meet (closed boxes:
    touching counts) and whose ``owner`` differs (all pairs where ``owner`` is empty), found
    through the grid ``(geo, gidx)`` of those boxes: ``(k, 2)``, by ``a`` then ``b``."""
    n = boxes.shape[0]
    found = np.empty(n, dtype=np.int64)
    out = np.empty((max(4 * n, 16), 2), dtype=np.int64)
    k = 0
    anyone = owner.shape[0] == 0
    for a in range(n):
        x0, y0, x1, y1 = boxes[a, 0], boxes[a, 1], boxes[a, 2], boxes[a, 3]
        m = _grid.gather(geo, gidx, x0, y0, x1, y1, found)
        for q in range(m):
            b = found[q]
            if b <= a or not (anyone or owner[a] != owner[b]):
                continue
            if boxes[b, 0] <= x1 and x0 <= boxes[b, 2] and boxes[b, 1] <= y1 \
                    and y0 <= boxes[b, 3]:
                if k == out.shape[0]:
                    out = _grow(out, k)
                out[k, 0] = a
                out[k, 1] = b
                k += 1
    res = out[:k].copy()
    return res[np.argsort(res[:, 0] * n + res[:, 1], kind="mergesort")]


def _meeting_pairs(pts: Float, segs: NDArray[np.int64], owner: NDArray[np.int64] | None = None
                   ) -> NDArray[np.int64]:
    """:func:`_box_pairs` of the segments ``segs`` of ``pts`` (their boxes, on a grid of
    them), with different ``owner`` where given: ``(k, 2)``."""
    if not segs.shape[0]:
        return np.zeros((0, 2), dtype=np.int64)
    p, q = pts[segs[:, 0]], pts[segs[:, 1]]
    boxes = np.ascontiguousarray(np.column_stack([np.minimum(p, q), np.maximum(p, q)]))
    lo, hi = boxes[:, :2].min(axis=0), boxes[:, 2:].max(axis=0)
    index = GridIndex.from_boxes(boxes, boxes.shape[0], lo, hi)
    own = np.zeros(0, dtype=np.int64) if owner is None else np.ascontiguousarray(owner)
    return _box_pairs(boxes, own, index.geo, index.gidx)  # type: ignore[no-any-return]


def _crossing(pts: Float, segs: NDArray[np.int64], seg_poly: NDArray[np.int64]
              ) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Per segment: may it cross or overlap another? Those whose box meets the box of another
    polygon's segment or of the map's edges, and the map's edges; the others cross nothing (a
    polygon's own edges are a simple ring, and segments that meet share their end vertex).
    Asked of the segments, not of the polygons' boxes: the footprints of a street block touch
    their neighbours along a few edges, and only those need noding (at 2 km, 6 000 of 15 700
    segments where the polygons' boxes marked 13 300). Also returns what :func:`_noded` takes
    as ``pairs``: those pairs of segments (of different polygons) whose boxes meet."""
    pairs = _meeting_pairs(pts, segs, seg_poly)
    out = seg_poly < 0
    out[pairs.reshape(-1)] = True
    return out, pairs


def _components(a: NDArray[np.int64], b: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """Connected components of the graph of ``n`` nodes and edges ``(a[k], b[k])``: each
    node's component, numbered ``0..`` in order of their least node (label propagation with
    pointer jumping)."""
    label = np.arange(n, dtype=np.int64)
    while True:
        low = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, a, low)
        np.minimum.at(new, b, low)
        new = new[new]
        if np.array_equal(new, label):
            break
        label = new
    return np.unique(label, return_inverse=True)[1].reshape(-1).astype(np.int64)


@kernel
def _wall_edges(tri, segs, nv):  # type: ignore[no-untyped-def]
    """Per edge of each triangle (edge ``k`` from vertex ``k`` to ``k + 1``): is it one of the
    ``segments`` ``(s, 2)`` (of ``nv`` vertices)? ``(m, 3)`` booleans, through the segments
    listed per lower vertex (an 8 km city's triangle edges: 25 ms, 0.22 s by a binary search
    of the sorted keys)."""
    at = np.zeros(nv + 1, dtype=np.int64)
    for s in range(segs.shape[0]):
        at[min(segs[s, 0], segs[s, 1]) + 1] += 1
    for v in range(nv):
        at[v + 1] += at[v]
    upper = np.empty(segs.shape[0], dtype=np.int64)
    fill = at[:nv].copy()
    for s in range(segs.shape[0]):
        v = min(segs[s, 0], segs[s, 1])
        upper[fill[v]] = max(segs[s, 0], segs[s, 1])
        fill[v] += 1
    out = np.zeros(tri.shape, dtype=np.bool_)
    for t in range(tri.shape[0]):
        for k in range(3):
            a = min(tri[t, k], tri[t, (k + 1) % 3])
            b = max(tri[t, k], tri[t, (k + 1) % 3])
            for j in range(at[a], at[a + 1]):
                if upper[j] == b:
                    out[t, k] = True
                    break
    return out


def _sorted_unique(a: NDArray[Any]) -> NDArray[Any]:
    """``np.unique(a)`` of a 1-D array by one sort (numpy 2's hashing ``unique`` took 0.6 s
    for 0.7 million complex values against 0.13 s so)."""
    s = np.sort(a)
    return s[np.concatenate([[True], s[1:] != s[:-1]])] if s.shape[0] else s


def _noded(pts: Float, segs: NDArray[np.int64], owner: NDArray[np.int64],
           crossing: NDArray[np.bool_], pairs: NDArray[np.int64] | None = None
           ) -> tuple[Float, NDArray[np.int64], NDArray[np.int64]]:
    """The segments cut where they cross or overlap (GEOS's noding, ``shapely.node``, over the
    segments ``crossing`` marks; the others are kept as they are), so that the triangulation is
    given a plane graph (Triangle's own handling of crossing segments fails on near-degenerate
    overlaps). New points (crossings) are owned by no polygon. ``pairs``: the pairs of
    segments (numbered among all) that may cross, where the caller has them
    (:func:`_crossing`); else every pair of ``crossing`` segments whose boxes meet."""
    import shapely  # noqa: PLC0415 - a dependency; only the mesh needs it here

    old_c = np.ascontiguousarray(pts).view(np.complex128).reshape(-1)  # sorted already
    if crossing.any():
        some = segs[crossing]
        if pairs is None:
            pr = _meeting_pairs(pts, some)
        else:  # numbered among the crossing segments (both of a pair are)
            pr = (np.cumsum(crossing) - 1)[pairs]
        # noded group by group (segments joined by touching boxes): GEOS's noding of one
        # city-wide collection grew faster than the segments (4 km: 0.60 s, 0.32 s so)
        group = _components(pr[:, 0], pr[:, 1], some.shape[0])
        order = np.argsort(group, kind="stable")
        lines = np.arange(0, 2 * some.shape[0] + 1, 2, dtype=np.int64)
        members = np.searchsorted(group[order], np.arange(int(group.max()) + 2))
        noded = shapely.node(shapely.from_ragged_array(
            shapely.GeometryType.MULTILINESTRING,
            np.ascontiguousarray(pts[some[order]].reshape(-1, 2)), (lines, members)))
        coords = shapely.get_coordinates(noded)
        if coords.shape[0] == 2 * int(shapely.get_num_geometries(noded).sum()):
            part = np.repeat(np.arange(coords.shape[0] // 2), 2)  # every piece one segment
        else:
            coords, part = shapely.get_coordinates(shapely.get_parts(noded), return_index=True)
    else:
        coords, part = np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    cc = np.ascontiguousarray(coords).view(np.complex128).reshape(-1)
    uniq_c = _sorted_unique(np.concatenate([old_c, cc]))
    inv = np.searchsorted(uniq_c, cc)
    same = part[1:] == part[:-1]
    kept = np.searchsorted(uniq_c, old_c)[segs[~crossing]]
    new_segs = np.vstack([np.column_stack([inv[:-1][same], inv[1:][same]]), kept])
    new_segs = np.sort(new_segs, axis=1)
    new_segs = new_segs[new_segs[:, 0] != new_segs[:, 1]]
    n = np.int64(uniq_c.shape[0] + 1)
    key = _sorted_unique(new_segs[:, 0] * n + new_segs[:, 1])
    at = np.clip(np.searchsorted(old_c, uniq_c), 0, old_c.shape[0] - 1)
    known = old_c[at] == uniq_c
    new_owner = np.where(known, owner[at], -1).astype(np.int64)
    return (np.ascontiguousarray(uniq_c.view(np.float64).reshape(-1, 2)),
            np.column_stack([key // n, key % n]), new_owner)


# --- the mesh --------------------------------------------------------------------------------

_SAVED = ("verts", "tri", "adj", "corner", "owner", "pinch_at", "pinch_tri", "lo", "hi",
          "landmarks", "lm", "alive", "extra_boxes")
"""The :class:`NavMesh` fields a mesh file holds as they are (with the grids' arrays)."""


WALL_PIECE_M = 50.0
"""The map's (or a corridor's) edges go to the noding in pieces this long at most (m)."""


def _pieces_of_ring(ring: Float, piece: float) -> Float:
    """The closed polygon ``ring`` ``(k, 2)`` with each edge cut evenly into pieces no longer
    than ``piece``: its vertices, the ring's own among them."""
    nxt = np.roll(ring, -1, axis=0)
    n = np.maximum(np.ceil(np.hypot(*(nxt - ring).T) / piece), 1).astype(np.int64)
    edge = np.repeat(np.arange(ring.shape[0]), n)
    t = (np.arange(edge.shape[0]) - np.repeat(np.cumsum(n) - n, n)) / n[edge]
    out = ring[edge] + t[:, None] * (nxt[edge] - ring[edge])
    # an edge along an axis keeps that coordinate exactly
    same = (ring[edge] == nxt[edge])
    return np.where(same, ring[edge], out)


def _graph(pg: _vis.Polygons, corners: Float
           ) -> tuple[Float, NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """The polygons' edges and the map's ring ``corners`` as one graph: its vertices (one per
    position, sorted), segments (each once, as vertex pairs), each vertex's polygon (the
    lowest of those at its position; -1 for the map's) and each segment's. The map's edges are
    cut in pieces of :data:`WALL_PIECE_M` at most: the noding goes group by group of segments
    whose boxes meet, and a long edge would join every footprint along it in one group."""
    corners = _pieces_of_ring(corners, WALL_PIECE_M)
    nc = corners.shape[0]
    nv0 = pg.verts.shape[0]
    rs = pg.ring_start
    sizes = np.diff(rs)
    ring = np.repeat(np.arange(sizes.shape[0]), sizes)
    k = np.arange(nv0)
    nxt = np.where(k == rs[1:][ring] - 1, rs[:-1][ring], k + 1)
    owner0 = np.repeat(np.arange(len(pg)), np.diff(pg.poly_ring))[ring] if nv0 else \
        np.zeros(0, dtype=np.int64)
    pts = np.vstack([pg.verts, corners])
    ring_k = np.arange(nc)
    segs = np.vstack([np.column_stack([k, nxt]),
                      nv0 + np.column_stack([ring_k, (ring_k + 1) % nc])]).astype(np.int64)
    own = np.concatenate([owner0, np.full(nc, -1)]).astype(np.int64)
    # one vertex per position (touching footprints share corners); the lowest polygon owns it
    pts = np.ascontiguousarray(pts)
    uniq_c, inv = np.unique(pts.view(np.complex128).reshape(-1), return_inverse=True)
    uniq = np.ascontiguousarray(uniq_c.view(np.float64).reshape(-1, 2))
    inv = inv.reshape(-1)
    owner_u = np.full(uniq.shape[0], -1, dtype=np.int64)
    order = np.argsort(np.where(own < 0, np.iinfo(np.int64).max, own), kind="stable")[::-1]
    owner_u[inv[order]] = own[order]
    segs = np.sort(inv[segs], axis=1)
    real = segs[:, 0] != segs[:, 1]
    # segment k runs from vertex k: its polygon is the vertex's (-1: the map's edges)
    segs, seg_poly = segs[real], own[real]
    nu = np.int64(uniq.shape[0] + 1)
    key, once = np.unique(segs[:, 0] * nu + segs[:, 1], return_index=True)
    segs = np.column_stack([key // nu, key % nu])
    seg_poly = seg_poly[once]
    return uniq, segs, owner_u, seg_poly


def _no_boxes() -> Float:
    return np.zeros((0, 4))


@dataclass(frozen=True, eq=False)
class NavMesh:
    """A triangulation of the free space: vertices ``(V, 2)``, triangles ``(T, 3)``
    anticlockwise, ``adj`` ``(T, 3)`` the triangle across edge ``k`` (from vertex ``k`` to
    ``k + 1``; -1 where an obstacle or the map's edge is), ``corner`` ``(V,)`` (where a path
    may bend: an obstacle's convex corner or a pinch, :func:`_corners`), ``owner`` ``(V,)``
    (the polygon a vertex is a vertex of, -1 for the map's corners and for points where
    polygon edges cross), and a grid of the triangles for locating the start and goal.

    A cut (:func:`flypath.spatial.meshcut.cut`) keeps the triangle ids: the triangles it takes
    out stay in place, marked dead in ``alive`` (nothing live is joined to them), and those it
    adds are appended, from ``extra_from`` on, with a grid of their own (``extra``, over
    ``extra_boxes``), so that a cut costs what its hole costs, not what the city does."""

    verts: Float
    tri: NDArray[np.int64]
    adj: NDArray[np.int64]
    corner: NDArray[np.bool_]
    owner: NDArray[np.int64]
    pinch_at: NDArray[np.int64]
    pinch_tri: NDArray[np.int64]
    index: GridIndex
    lo: Float
    hi: Float
    fan: int = 32
    """The most triangles around one vertex (a start or goal on a vertex is in all of them)."""
    landmarks: Float = field(default_factory=lambda: np.zeros((0, 2)))
    """Landmark points ``(K, 2)`` (:meth:`with_landmarks`), none by default."""
    lm: Float = field(default_factory=lambda: np.zeros((0, 0)))
    """``(K, W)``: each landmark's shortest distance to every vertex (inf where unreached);
    ``W < V`` after a cut (the vertices it added have no distances)."""
    alive: NDArray[np.bool_] | None = None
    """``(T,)``: False for a triangle a cut took out (None when built: all alive)."""
    extra_boxes: Float = field(default_factory=_no_boxes)
    """The boxes of the triangles cuts added (ids ``extra_from`` on), none when built."""
    extra_from: int = -1
    """The first triangle id ``extra`` holds (-1 when built: ``T``)."""
    extra: GridIndex | None = None
    """The grid of the triangles cuts added (made from ``extra_boxes`` when not given)."""

    def __post_init__(self) -> None:
        t = self.tri.shape[0]
        if self.alive is None:
            object.__setattr__(self, "alive", np.ones(t, dtype=bool))
        if self.extra_from < 0:
            object.__setattr__(self, "extra_from", t - self.extra_boxes.shape[0])
        if self.extra is None:
            object.__setattr__(self, "extra", _extra_grid(self.extra_boxes, self.index, self.lo,
                                                          self.hi))

    def _args(self) -> tuple[object, ...]:
        """The mesh as :func:`_search` takes it (after the start and goal)."""
        assert self.extra is not None
        return (self.verts, self.tri, self.adj, self.alive, self.corner, self.pinch_at,
                self.pinch_tri, self.index.geo, self.index.gidx, self.extra.geo,
                self.extra.gidx, self.extra_from, self.fan)

    @property
    def n_triangles(self) -> int:
        """The live triangles."""
        assert self.alive is not None
        return int(np.count_nonzero(self.alive))

    @property
    def nbytes(self) -> int:
        """Memory held by the mesh's arrays (bytes)."""
        assert self.alive is not None and self.extra is not None
        return int(self.verts.nbytes + self.tri.nbytes + self.adj.nbytes + self.corner.nbytes
                   + self.owner.nbytes + self.index.gidx.nbytes + self.lm.nbytes
                   + self.alive.nbytes + self.extra.gidx.nbytes + self.extra_boxes.nbytes)

    @classmethod
    def build(cls, polys: _vis.Polygons | list[Float], lo: ArrayLike, hi: ArrayLike,
              region: ArrayLike | None = None) -> NavMesh:
        """The mesh of the map ``[lo, hi]`` around ``polys`` (see the module docstring).
        ``region``: the free space only inside this convex polygon ``(k, 2)`` (anticlockwise,
        within the map; its edges walls, as the map's are): a corridor's mesh."""
        import triangle  # noqa: PLC0415 - a dependency; its import costs ~50 ms

        pg = _vis.as_polygons(polys)
        lo_a = np.array(lo, dtype=float)
        hi_a = np.array(hi, dtype=float)
        corners = np.array([[lo_a[0], lo_a[1]], [hi_a[0], lo_a[1]], [hi_a[0], hi_a[1]],
                            [lo_a[0], hi_a[1]]]) if region is None else \
            np.ascontiguousarray(np.asarray(region, dtype=float).reshape(-1, 2))
        nc = corners.shape[0]
        if nc < 3:
            raise ValueError(f"a mesh's region needs 3 or more vertices, got {nc}")
        e = np.roll(corners, -1, axis=0) - corners
        if not (e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1) > 0).all():
            raise ValueError("a mesh's region must be a convex polygon, anticlockwise")
        uniq, segs, owner_u, seg_poly = _graph(pg, corners)
        crossing, pairs = _crossing(uniq, segs, seg_poly)
        uniq, segs, owner_u = _noded(uniq, segs, owner_u, crossing, pairs)
        out = triangle.triangulate({"vertices": uniq, "segments": segs}, "pQn")
        verts = np.ascontiguousarray(out["vertices"], dtype=float)
        tri = np.ascontiguousarray(out["triangles"], dtype=np.int64)
        # Triangle's neighbour i is opposite vertex i; edge k (vertex k to k + 1) is opposite
        # vertex k + 2
        adj = np.ascontiguousarray(np.asarray(out["neighbors"], dtype=np.int64)[:, [2, 0, 1]])
        owner = np.concatenate([owner_u, np.full(verts.shape[0] - uniq.shape[0], -1)]
                               ).astype(np.int64)
        # anticlockwise triangles (Triangle gives them so; made sure)
        a, b, c = verts[tri[:, 0]], verts[tri[:, 1]], verts[tri[:, 2]]
        cw = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) \
            < (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        if cw.any():
            tri[cw] = tri[cw][:, [0, 2, 1]]
            adj[cw] = adj[cw][:, [2, 1, 0]]
        # faces: triangles joined across edges that are no polygon's edge, each wholly inside
        # or outside every polygon; one centroid per face decides
        wall = _wall_edges(tri, np.ascontiguousarray(out["segments"], dtype=np.int64),
                           verts.shape[0])
        face, first = _faces(adj, wall)
        fc = verts[tri[first]].mean(axis=1)
        grid = GridIndex.from_boxes(pg.boxes, len(pg), lo_a, hi_a) if len(pg) else \
            GridIndex.from_boxes(np.zeros((0, 4)), 0, lo_a, hi_a)
        free = _free_triangles(np.ascontiguousarray(fc), pg.args(), corners, grid.geo,
                               grid.gidx)
        keep = free[face]
        new_id = np.full(tri.shape[0] + 1, -1, dtype=np.int64)
        new_id[:-1][keep] = np.arange(int(keep.sum()))
        tri = np.ascontiguousarray(tri[keep])
        adj = np.ascontiguousarray(new_id[adj[keep]])
        corner, pinch_at, pinch_tri = _corners(verts, tri, adj)
        boxes = _triangle_boxes(verts[tri])
        index = GridIndex.from_boxes(boxes, boxes.shape[0], lo_a, hi_a)
        fan = int(np.bincount(tri.reshape(-1), minlength=1).max(initial=0)) + 1
        return cls(verts, tri, adj, corner, owner, pinch_at, pinch_tri, index, lo_a, hi_a, fan)

    def with_landmarks(self, count: int = 8, *, keep_nodes: int = SWEEP_COMPACT_NODES
                       ) -> NavMesh:
        """This mesh with ``count`` landmarks (ALT: Goldberg & Harrelson 2005) for a sharper
        heuristic: the mesh vertices nearest the map's corners and edge midpoints (corners first),
        each swept once over the whole mesh for its exact distance to every vertex (the
        smallest, over the roots that see it, of the root's length plus the straight line: the
        sweep is complete, so the last root of a shortest path is among them). For a root
        ``r`` and a landmark ``L`` beyond the goal, ``d(L, r) - d(L, goal) <= d(r, goal)`` (the
        triangle inequality), a lower bound that knows the streets where the straight line does
        not. The sweeps cost about what ``count`` searches across the whole map do: worth it for
        many queries on one mesh (a city's matrix of lower bounds, or the queries after a
        build). The same lengths as without (tested). ``keep_nodes``: a sweep's node memory
        (:data:`SWEEP_COMPACT_NODES`)."""
        if count < 0:
            raise ValueError(f"count must be >= 0, got {count!r}")
        lo, hi = self.lo, self.hi
        mid = (lo + hi) / 2.0
        targets = np.array([[lo[0], lo[1]], [hi[0], hi[1]], [hi[0], lo[1]], [lo[0], hi[1]],
                            [mid[0], lo[1]], [mid[0], hi[1]], [lo[0], mid[1]], [hi[0], mid[1]]])
        targets = np.vstack([targets] * (count // 8 + 1))[:count]
        used = np.unique(self.tri[np.asarray(self.alive)].reshape(-1))
        pts = np.zeros((count, 2))
        lm = np.full((count, self.verts.shape[0]), np.inf)
        none_f = np.zeros((0, self.verts.shape[0]))
        for k in range(count):
            # a vertex: where the goal sees it, its distance to the goal is the straight line
            pts[k] = self.verts[used[int(np.argmin(np.hypot(*(self.verts[used] - targets[k]).T)))]]
            _search(pts[k], np.array([np.nan, np.nan]), *self._args(), none_f, np.zeros(0),
                    lm[k], True, keep_nodes, math.inf)
        return replace(self, landmarks=pts, lm=lm)

    def with_landmark(self, point: ArrayLike, *, keep_nodes: int = SWEEP_COMPACT_NODES
                      ) -> NavMesh:
        """This mesh with one more landmark at ``point`` (a free point: a query's goal, whose
        own distances make the sharpest bound for the searches towards it), swept as
        :meth:`with_landmarks` sweeps its own."""
        p = np.array(point, dtype=float).reshape(2)
        nv = self.verts.shape[0]
        row = np.full((1, nv), np.inf)
        none_f = np.zeros((0, nv))
        _search(p, np.array([np.nan, np.nan]), *self._args(), none_f, np.zeros(0), row[0], True,
                keep_nodes, math.inf)
        old = np.full((self.landmarks.shape[0], nv), np.inf)
        if old.shape[0]:  # the older landmarks never reached the vertices a cut added since
            old[:, : self.lm.shape[1]] = self.lm
        return replace(self, landmarks=np.vstack([self.landmarks, p[None]]),
                       lm=np.vstack([old, row]))

    def landmark_bounds(self, goal: ArrayLike) -> tuple[Float, Float]:
        """What :meth:`polyline` takes as ``bounds`` for ``goal``: the landmarks' distances
        and, per landmark, an upper bound of its distance to the goal. They hold for every cut
        of this mesh too (:func:`~flypath.spatial.meshcut.cut`: its landmarks' distances are
        this mesh's, and what the goal sees here bounds from above there)."""
        return self._landmark_bounds(np.array(goal, dtype=float))

    def _landmark_bounds(self, goal: Float) -> tuple[Float, Float]:
        """The landmark rows and, per landmark, an upper bound of its distance to ``goal``: the
        least, over the vertices the goal sees, of the landmark's distance to the vertex plus
        the straight line (the shortest path's last straight leg starts at one of them; a
        landmark is a vertex itself), for :func:`_search`."""
        nv = self.verts.shape[0]
        if not self.landmarks.shape[0]:
            return np.zeros((0, nv)), np.zeros(0)
        assert self.extra is not None
        v = _vertex_at(goal[0], goal[1], self.verts, self.tri, self.alive, self.index.geo,
                       self.index.gidx, self.extra.geo, self.extra.gidx, self.extra_from,
                       self.fan)
        if 0 <= v < self.lm.shape[1] and np.isfinite(self.lm[:, v]).all():
            # a goal on a vertex the landmarks reached (a stretch's anchor): its own distances,
            # which the least over what it sees would come to (the triangle inequality)
            return self.lm, np.ascontiguousarray(self.lm[:, v])
        seen = np.full(nv, np.inf)
        _search(goal, np.array([np.nan, np.nan]), *self._args(), np.zeros((0, nv)), np.zeros(0),
                seen, False, SWEEP_COMPACT_NODES, math.inf)
        # the vertices a cut added since the landmarks were swept have no distances
        w = np.flatnonzero(np.isfinite(seen[: self.lm.shape[1]]))
        if not w.shape[0]:
            return np.zeros((0, nv)), np.zeros(0)
        ghi = (self.lm[:, w] + seen[w][None, :]).min(axis=1)
        keep = np.isfinite(ghi)
        if keep.all():  # the rows as they are (the search skips the vertices they never reached)
            return self.lm, ghi
        return np.ascontiguousarray(self.lm[keep]), np.ascontiguousarray(ghi[keep])

    def save(self, path: str | os.PathLike[str], key: str) -> None:
        """Write the mesh (and its landmarks) to ``path`` (a NumPy ``.npz``, no pickles),
        stamped with ``key`` (:func:`mesh_key` of what it was built from); atomically."""
        arrays = {f: getattr(self, f) for f in _SAVED}
        with atomic_open(path, "wb") as fh:
            np.savez(fh, format=np.array(MESH_FORMAT), key=np.array(key),
                     geo=self.index.geo, gidx=self.index.gidx, fan=np.array(self.fan),
                     extra_from=np.array(self.extra_from), **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str], key: str) -> NavMesh | None:
        """The mesh :meth:`save` wrote to ``path`` for ``key``; None when there is no such
        file, or it holds another format or a mesh of something else (another scene, margin or
        polygon count: build it again)."""
        if not os.path.isfile(path):
            return None
        try:
            with np.load(path, allow_pickle=False) as z:
                if str(z["format"]) != MESH_FORMAT or str(z["key"]) != key:
                    return None
                d = {k: z[k] for k in z.files}
        except (OSError, ValueError, KeyError):
            return None
        index = GridIndex(np.ascontiguousarray(d["geo"]), np.ascontiguousarray(d["gidx"]))
        arrays: dict[str, Any] = {k: np.ascontiguousarray(d[k]) for k in _SAVED}
        return cls(index=index, fan=int(d["fan"]), extra_from=int(d["extra_from"]), **arrays)

    def polyline(self, start: ArrayLike, goal: ArrayLike,
                 bounds: tuple[Float, Float] | None = None, cap: float = math.inf
                 ) -> _vis.Polyline:
        """The shortest polyline from ``start`` to ``goal`` (:class:`~flypath.spatial.visibility.
        Polyline`: ``owner`` the polygon each bend is a vertex of; ``expanded`` the search
        nodes taken off the open list, ``visibility_tests`` those generated). ``bounds``: the
        :meth:`landmark_bounds` of this goal from this mesh or one it was cut from (found
        here when not given). ``cap`` (m): none found (length inf) where the shortest is
        longer; the search then stops once every way left is longer (found, it is the
        shortest: the heuristic is a lower bound), instead of sweeping the whole mesh to
        prove that there is no way at all."""
        s = np.array(start, dtype=float)
        g = np.array(goal, dtype=float)
        # vertices new in a cut have no column in the bounds, and bound nothing
        lm, ghi = self._landmark_bounds(g) if bounds is None else bounds
        length, pts, ids, stats = _search(s, g, *self._args(), lm, ghi, np.empty(0), True, 0,
                                          float(cap))
        if not math.isfinite(length):
            return _vis.Polyline(math.inf, np.zeros((0, 2)), np.zeros(0, dtype=np.int64),
                                 self.verts.shape[0], int(stats[0]), int(stats[1]))
        owner = np.where(ids >= 0, self.owner[np.maximum(ids, 0)], -1)
        # the ends are the caller's points, exactly
        pts[0] = s
        pts[-1] = g
        return _vis.Polyline(float(length), pts, owner.astype(np.int64), self.verts.shape[0],
                             int(stats[0]), int(stats[1]))


MESH_FORMAT = "flypath-navmesh/2"
"""The ``format`` stamp of a mesh file (:meth:`NavMesh.save`)."""


EXTRA_CELLS_PER_TRIANGLE = 16
"""The grid of the triangles cuts added (:attr:`NavMesh.extra`) has up to this many cells per
triangle (a few thousand triangles along a route: cells about as small as the mesh's own)."""


def _triangle_boxes(corners: Float) -> Float:
    """The boxes ``(k, 4)`` (``xmin, ymin, xmax, ymax``) of triangles given by their corners
    ``(k, 3, 2)``."""
    return np.column_stack([corners.min(axis=1), corners.max(axis=1)])


def _extra_grid(boxes: Float, index: GridIndex, lo: Float, hi: Float) -> GridIndex:
    """The grid of the triangles cuts added (their ``boxes``), in cells no smaller than those
    of the mesh's own grid ``index``."""
    return GridIndex.from_boxes(boxes, boxes.shape[0], lo, hi, cell=index.cell,
                                cells_per_box=EXTRA_CELLS_PER_TRIANGLE)


def mesh_key(polys: _vis.Polygons | list[Float], lo: ArrayLike, hi: ArrayLike,
             landmarks: int = 0) -> str:
    """A digest of what a mesh is built from (the polygons' arrays, the map, the landmark
    count): a saved mesh is reused only for the same."""
    pg = _vis.as_polygons(polys)
    h = hashlib.sha256(MESH_FORMAT.encode())
    for a in (pg.verts, pg.ring_start, pg.poly_ring, np.asarray(lo, float),
              np.asarray(hi, float), np.array([landmarks])):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


MESH_POLYGONS = 300
"""From this many polygons on, :func:`shortest_polyline` searches a navigation mesh instead of
the bitangent visibility graph: the same lengths, and a cost per query that does not grow with
the square of the city (on a 2 km generated city of 2 200 polygons: 0.7 s to build the mesh and
0.2 s to search it, against 10.6 s for the bitangent A*; below a few hundred polygons the A* is
as fast and needs no mesh)."""

MESH_VERTICES = 1000
"""From this many polygon vertices on, :func:`shortest_polyline` searches a navigation mesh
too, however few the polygons: the bitangent search's cost grows with the vertices, and a
raster street map's blocks are few polygons with long staircase outlines (Boston's Moving AI
map at 2 m cells: 83 search polygons of 23 500 vertices, 2.5 s for the bitangent A* against
0.5 s to build a mesh and 0.04 s to search it; on generated cities the two cost the same at
about 800-1 000 vertices)."""


def meshed(polys: _vis.Polygons) -> bool:
    """Whether :func:`shortest_polyline` searches a mesh for ``polys``
    (:data:`MESH_POLYGONS` polygons or :data:`MESH_VERTICES` vertices); the planners that keep
    a mesh across repair rounds or queries decide as it does."""
    return len(polys) >= MESH_POLYGONS or int(polys.verts.shape[0]) >= MESH_VERTICES


def shortest_polyline(start: ArrayLike, goal: ArrayLike,
                      polys: _vis.Polygons | list[Float] | tuple[Float, NDArray[np.int64], Float],
                      lo: ArrayLike, hi: ArrayLike) -> _vis.Polyline:
    """The shortest polyline from ``start`` to ``goal`` around ``polys`` in the map
    ``[lo, hi]``: :func:`~flypath.spatial.visibility.shortest_polyline` (bitangent A*) below
    :data:`MESH_POLYGONS` polygons and :data:`MESH_VERTICES` vertices, a mesh built for the
    query and Polyanya from there on (:func:`meshed`). What the lower bound calls."""
    pg = _vis.as_polygons(polys)
    if meshed(pg):
        return NavMesh.build(pg, lo, hi).polyline(start, goal)
    return _vis.shortest_polyline(start, goal, pg, lo, hi)

