"""Loops of the uniform-grid obstacle index (see :mod:`flypath.spatial.index`).

Plain Python over floats and small arrays, compiled by :func:`flypath._jit.kernel` (the same
Python without numba).

The obstacles come as one tuple ``obs = (rects, circles, pv, ps, margin)`` (built by
:func:`flypath.world.obstacles.obstacle_rows`): rectangles ``(R, 4)`` rows ``xmin, ymin, xmax,
ymax``; circles ``(C, 3)`` rows ``cx, cy, (r + margin)**2``; convex polygon pieces as CSR
vertices ``pv`` ``(W, 2)`` (counter-clockwise) with starts ``ps`` ``(Q + 1,)``; and the safety
``margin`` (m) by which rectangles and pieces count as grown (their exact offset, corners
rounded; circles carry theirs in the radius). Obstacle ids in the index are rectangles
``0 .. R-1``, circles ``R .. R+C-1``, pieces ``R+C .. R+C+Q-1``.

The index is two arrays:

* ``geo`` ``(4,)`` float: ``x0, y0, inv_cell, cell`` (grid origin, 1 / cell size, cell size);
* ``gidx`` int64: a header ``nx, ny, n_obstacles, n_rects, n_items``, then ``start``
  ``(nx * ny + 1,)`` (CSR offsets per cell, row-major ``cell = iy * nx + ix``), ``items``
  (obstacle ids, as above) and ``first`` ``(2 n,)``, the
  lowest cell ``(ix, iy)`` of each obstacle (used to report an obstacle once per box query).

``nx == 0`` means *no index*: every query returns every obstacle (brute force).

The point queries take a last argument ``pieces`` (:func:`pieces_flag`): ``None`` where the rows
have no polygon pieces, and numba then prunes the piece tests (a branch on an argument typed
``None``), so a world of rectangles and circles does not compile them.

A cell index is ``clamp(floor((x - x0) * inv_cell), 0, n - 1)``: monotone in ``x`` and
1-Lipschitz, which is all the exactness arguments need. NaN coordinates map to the whole grid.
"""

# mypy: ignore-errors
from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import ArrayLike

from flypath._jit import HAVE_NUMBA, kernel

__all__ = ["HAVE_NUMBA", "HEADER", "layout", "cell_lo", "cell_hi", "gather", "subset",
           "box_range", "boxes_items", "points_items", "pack",
           "point_hits", "points_hit", "clearance_points", "in_piece", "piece_dist2",
           "seg_dist2", "pieces_flag", "warm"]

HEADER = 5


@kernel
def layout(gidx):  # type: ignore[no-untyped-def]
    """``(nx, ny, s_off, i_off)``: the grid's cells and where ``start`` and ``items`` begin in
    ``gidx`` (the one place that knows the layout; ``first`` follows the items)."""
    nx = gidx[0]
    ny = gidx[1]
    return nx, ny, HEADER, HEADER + nx * ny + 1


@kernel
def cell_lo(v, n):  # type: ignore[no-untyped-def]
    """Cell of a lower coordinate ``v`` (already ``(x - x0) * inv``); NaN gives 0."""
    if v > 0.0:
        if v >= n:
            return n - 1
        return int(v)
    return 0


@kernel
def cell_hi(v, n):  # type: ignore[no-untyped-def]
    """Cell of an upper coordinate; NaN gives ``n - 1``."""
    if v < n:
        if v <= 0.0:
            return 0
        return int(v)
    return n - 1


@kernel
def box_range(geo, nx, ny, x0, y0, x1, y1):  # type: ignore[no-untyped-def]
    """The cells ``(i0, i1, j0, j1)`` the box ``[x0, x1] x [y0, y1]`` meets."""
    return (cell_lo((x0 - geo[0]) * geo[2], nx), cell_hi((x1 - geo[0]) * geo[2], nx),
            cell_lo((y0 - geo[1]) * geo[2], ny), cell_hi((y1 - geo[1]) * geo[2], ny))


@kernel
def gather(geo, gidx, x0, y0, x1, y1, out):  # type: ignore[no-untyped-def]
    """Write into ``out`` the ids of the obstacles registered in a cell that meets the box
    ``[x0, x1] x [y0, y1]``, each once; return how many."""
    nx, ny, s_off, i_off = layout(gidx)
    if nx == 0:
        n = gidx[2]
        for k in range(n):
            out[k] = k
        return n
    i0, i1, j0, j1 = box_range(geo, nx, ny, x0, y0, x1, y1)
    f_off = i_off + gidx[4]
    n = 0
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = j * nx + i
            for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
                o = gidx[i_off + k]
                # an obstacle spanning several cells is reported from one of them only
                if max(gidx[f_off + 2 * o], i0) == i and max(gidx[f_off + 2 * o + 1], j0) == j:
                    out[n] = o
                    n += 1
    return n


@kernel
def pack(ix0, ix1, iy0, iy1, nx, ny, n_rects):  # type: ignore[no-untyped-def]
    """``gidx`` (the layout above) of the boxes registered in the cell ranges ``[ix0, ix1] x
    [iy0, iy1]`` (one per box) of an ``nx`` by ``ny`` grid: each cell's ids in box order."""
    n = ix0.shape[0]
    cells = nx * ny
    count = np.zeros(cells + 1, dtype=np.int64)
    for b in range(n):
        for j in range(iy0[b], iy1[b] + 1):
            for i in range(ix0[b], ix1[b] + 1):
                count[j * nx + i + 1] += 1
    for c in range(cells):
        count[c + 1] += count[c]
    total = count[cells]
    gidx = np.empty(HEADER + cells + 1 + total + 2 * n, dtype=np.int64)
    gidx[0], gidx[1], gidx[2], gidx[3], gidx[4] = nx, ny, n, n_rects, total
    s_off, i_off = HEADER, HEADER + cells + 1
    for c in range(cells + 1):
        gidx[s_off + c] = count[c]
    for b in range(n):  # boxes in order: each cell's ids come out sorted
        for j in range(iy0[b], iy1[b] + 1):
            for i in range(ix0[b], ix1[b] + 1):
                c = j * nx + i
                gidx[i_off + count[c]] = b
                count[c] += 1
    f_off = i_off + total
    for b in range(n):
        gidx[f_off + 2 * b] = ix0[b]
        gidx[f_off + 2 * b + 1] = iy0[b]
    return gidx


@kernel
def _cells_items(gidx, cells, k):  # type: ignore[no-untyped-def]
    """The ids registered in the first ``k`` of ``cells``, each once, sorted."""
    nx, ny, s_off, i_off = layout(gidx)
    seen = np.zeros(gidx[2], dtype=np.bool_)
    out = np.empty(gidx[2], dtype=np.int64)
    n = 0
    for q in range(k):
        c = cells[q]
        for t in range(gidx[s_off + c], gidx[s_off + c + 1]):
            o = gidx[i_off + t]
            if not seen[o]:
                seen[o] = True
                out[n] = o
                n += 1
    return np.sort(out[:n])


@kernel
def boxes_items(geo, gidx, boxes):  # type: ignore[no-untyped-def]
    """The ids registered in a cell one of the ``boxes`` ``(k, 4)`` meets, each once, sorted
    (an enabled grid)."""
    nx, ny = gidx[0], gidx[1]
    total = 0
    for b in range(boxes.shape[0]):
        i0, i1, j0, j1 = box_range(geo, nx, ny, boxes[b, 0], boxes[b, 1], boxes[b, 2],
                                   boxes[b, 3])
        total += (i1 - i0 + 1) * (j1 - j0 + 1)
    cells = np.empty(total, dtype=np.int64)
    k = 0
    mark = np.zeros(nx * ny, dtype=np.bool_) if total > 64 else np.zeros(0, dtype=np.bool_)
    for b in range(boxes.shape[0]):
        i0, i1, j0, j1 = box_range(geo, nx, ny, boxes[b, 0], boxes[b, 1], boxes[b, 2],
                                   boxes[b, 3])
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                c = j * nx + i
                if mark.shape[0]:
                    if mark[c]:
                        continue
                    mark[c] = True
                cells[k] = c
                k += 1
    return _cells_items(gidx, cells, k)


@kernel
def points_items(geo, gidx, pts):  # type: ignore[no-untyped-def]
    """The ids registered in the cells of the points ``(k, 2)``, each once, sorted (an enabled
    grid)."""
    nx, ny = gidx[0], gidx[1]
    cells = np.empty(pts.shape[0], dtype=np.int64)
    for q in range(pts.shape[0]):
        cells[q] = cell_lo((pts[q, 1] - geo[1]) * geo[2], ny) * nx \
            + cell_lo((pts[q, 0] - geo[0]) * geo[2], nx)
    return _cells_items(gidx, cells, pts.shape[0])


@kernel
def subset(geo, gidx, obs, x0, y0, x1, y1):  # type: ignore[no-untyped-def]
    """The obstacle rows (a tuple like ``obs``) that may meet the box: a superset of every
    obstacle that touches it."""
    if gidx[0] == 0:
        return obs
    rects, circles, pv, ps, margin = obs
    ids = np.empty(gidx[2], dtype=np.int64)
    n = gather(geo, gidx, x0, y0, x1, y1, ids)
    nrect = rects.shape[0]
    nround = nrect + circles.shape[0]
    nr = 0
    nc = 0
    nv = 0
    for k in range(n):
        o = ids[k]
        if o < nrect:
            nr += 1
        elif o < nround:
            nc += 1
        else:
            nv += ps[o - nround + 1] - ps[o - nround]
    sub_r = np.empty((nr, 4))
    sub_c = np.empty((nc, 3))
    sub_pv = np.empty((nv, 2))
    sub_ps = np.empty(n - nr - nc + 1, dtype=np.int64)
    sub_ps[0] = 0
    a = 0
    b = 0
    q = 0
    for k in range(n):
        o = ids[k]
        if o < nrect:
            for d in range(4):
                sub_r[a, d] = rects[o, d]
            a += 1
        elif o < nround:
            for d in range(3):
                sub_c[b, d] = circles[o - nrect, d]
            b += 1
        else:
            w = sub_ps[q]
            for v in range(ps[o - nround], ps[o - nround + 1]):
                sub_pv[w, 0] = pv[v, 0]
                sub_pv[w, 1] = pv[v, 1]
                w += 1
            q += 1
            sub_ps[q] = w
    return sub_r, sub_c, sub_pv, sub_ps, margin


@kernel
def seg_dist2(px, py, ax, ay, bx, by):  # type: ignore[no-untyped-def]
    """Squared distance from the point ``p`` to the segment ``ab``."""
    dx = bx - ax
    dy = by - ay
    ll = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / ll if ll > 0.0 else 0.0
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    qx = ax + t * dx - px
    qy = ay + t * dy - py
    return qx * qx + qy * qy


@kernel
def in_piece(x, y, pv, a, b):  # type: ignore[no-untyped-def]
    """True when the point is in the closed convex piece ``pv[a:b]`` (counter-clockwise)."""
    for k in range(a, b):
        n = k + 1 if k + 1 < b else a
        if (pv[n, 0] - pv[k, 0]) * (y - pv[k, 1]) - (pv[n, 1] - pv[k, 1]) * (x - pv[k, 0]) < 0.0:
            return False
    return True


@kernel
def piece_dist2(x, y, pv, a, b):  # type: ignore[no-untyped-def]
    """Squared distance from the point to the boundary of the piece ``pv[a:b]``."""
    best = np.inf
    for k in range(a, b):
        n = k + 1 if k + 1 < b else a
        d = seg_dist2(x, y, pv[k, 0], pv[k, 1], pv[n, 0], pv[n, 1])
        if d < best:
            best = d
    return best


def pieces_flag(ps: ArrayLike) -> bool | None:
    """The ``pieces`` argument of the point queries (and of the certified check) for obstacle
    rows whose piece starts are ``ps``: ``True`` when there are polygon pieces, else ``None``.
    numba prunes a branch on an argument typed ``None``, so the piece tests are compiled only
    for worlds that have pieces."""
    return True if len(ps) > 1 else None


@kernel
def point_hits(x, y, obs, geo, gidx, pieces):  # type: ignore[no-untyped-def]
    """True when the point is inside or on an obstacle or within the margin of one
    (rectangles and pieces grown by their exact offset, corners rounded, inclusive; circles
    ``d**2 <= (r + margin)**2``), looking only at the obstacles of its own cell (every
    obstacle with the *no index* value); ``pieces``: :func:`pieces_flag` of ``obs``. The one
    point test: the certified check and :func:`points_hit` call it (one function, its
    per-obstacle test inline: each compiled callee is a compile of its own)."""
    rects, circles, pv, ps, margin = obs
    nrect = rects.shape[0]
    nround = nrect + circles.shape[0]
    nx = gidx[0]
    if nx == 0:  # every obstacle of the rows
        lo = 0
        hi = nround + ps.shape[0] - 1
        i_off = 0
    else:
        nx, ny, s_off, i_off = layout(gidx)
        c = cell_lo((y - geo[1]) * geo[2], ny) * nx + cell_lo((x - geo[0]) * geo[2], nx)
        lo = gidx[s_off + c]
        hi = gidx[s_off + c + 1]
    for k in range(lo, hi):
        o = k if nx == 0 else gidx[i_off + k]
        if o < nrect:
            if rects[o, 0] <= x <= rects[o, 2] and rects[o, 1] <= y <= rects[o, 3]:
                return True
            if margin > 0.0:
                gx = max(max(rects[o, 0] - x, x - rects[o, 2]), 0.0)
                gy = max(max(rects[o, 1] - y, y - rects[o, 3]), 0.0)
                if gx * gx + gy * gy <= margin * margin:
                    return True
        elif o < nround:
            dx = x - circles[o - nrect, 0]
            dy = y - circles[o - nrect, 1]
            if dx * dx + dy * dy <= circles[o - nrect, 2]:
                return True
        elif pieces is not None:
            a = ps[o - nround]
            b = ps[o - nround + 1]
            if in_piece(x, y, pv, a, b):
                return True
            if margin > 0.0 and piece_dist2(x, y, pv, a, b) <= margin * margin:
                return True
    return False


@kernel
def points_hit(pts, obs, geo, gidx, out, pieces):  # type: ignore[no-untyped-def]
    """``out[k]`` = :func:`point_hits` for point ``k`` of ``pts`` ``(m, 2)``."""
    for p in range(pts.shape[0]):
        out[p] = point_hits(pts[p, 0], pts[p, 1], obs, geo, gidx, pieces)


@kernel
def _signed_one(x, y, o, rects, radii, pv, ps, pieces):  # type: ignore[no-untyped-def]
    """Signed distance to the true obstacle ``o`` (no margin; ``radii`` rows ``cx, cy, r``);
    inside a polygon, minus the depth into its convex piece; ``pieces`` as in
    :func:`pieces_flag` (``None``: there are none, and ``o`` is a rectangle or a circle)."""
    nrect = rects.shape[0]
    if o < nrect:  # the rectangle's signed distance
        gx = max(rects[o, 0] - x, x - rects[o, 2])
        gy = max(rects[o, 1] - y, y - rects[o, 3])
        return math.hypot(max(gx, 0.0), max(gy, 0.0)) + min(max(gx, gy), 0.0)
    q = o - nrect
    if q < radii.shape[0]:
        return math.hypot(x - radii[q, 0], y - radii[q, 1]) - radii[q, 2]
    if pieces is None:
        return np.inf
    q -= radii.shape[0]
    d = math.sqrt(piece_dist2(x, y, pv, ps[q], ps[q + 1]))
    return -d if in_piece(x, y, pv, ps[q], ps[q + 1]) else d


@kernel
def clearance_points(pts, rects, radii, pv, ps, geo, gidx, out,  # type: ignore[no-untyped-def]
                     pieces):
    """``out[k]`` = signed distance from point ``k`` to the nearest true obstacle (no margin;
    ``radii`` rows ``cx, cy, r``). Rings of cells around the point's cell are searched
    outwards and the search stops once the best distance is at most ``r * cell``: an obstacle
    in no cell of the rings ``0..r`` is at least that far (cell indices are 1-Lipschitz)."""
    nx, ny, s_off, i_off = layout(gidx)
    for p in range(pts.shape[0]):
        x = pts[p, 0]
        y = pts[p, 1]
        best = np.inf
        if nx == 0:
            for o in range(rects.shape[0] + radii.shape[0] + ps.shape[0] - 1):
                best = min(best, _signed_one(x, y, o, rects, radii, pv, ps, pieces))
            out[p] = best
            continue
        ci = cell_lo((x - geo[0]) * geo[2], nx)
        cj = cell_lo((y - geo[1]) * geo[2], ny)
        ring = 0
        while True:
            for j in range(max(cj - ring, 0), min(cj + ring, ny - 1) + 1):
                edge_row = j == cj - ring or j == cj + ring
                for i in range(max(ci - ring, 0), min(ci + ring, nx - 1) + 1):
                    if not edge_row and i != ci - ring and i != ci + ring:
                        continue  # inside the ring: already searched
                    c = j * nx + i
                    for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
                        d = _signed_one(x, y, gidx[i_off + k], rects, radii, pv, ps, pieces)
                        if d < best:
                            best = d
            if best <= ring * geo[3]:
                break
            if ci - ring <= 0 and cj - ring <= 0 and ci + ring >= nx - 1 and cj + ring >= ny - 1:
                break  # the whole grid searched
            ring += 1
        out[p] = best


def no_obstacles() -> tuple:  # type: ignore[type-arg]
    """Empty obstacle rows (for warming the kernels)."""
    return (np.zeros((0, 4)), np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(1, dtype=np.int64),
            0.0)


@functools.cache
def warm(pieces: bool | None = True) -> None:
    """Load (or compile) the point queries once per process, outside any planning time, in
    the variant that ``pieces`` (:func:`pieces_flag` of the world's rows) calls."""
    none = np.array([0, 0, 0, 0, 0, 0], dtype=np.int64)
    pts = np.zeros((1, 2))
    obs = no_obstacles()
    points_hit(pts, obs, np.zeros(4), none, np.zeros(1, dtype=np.bool_), pieces)
    clearance_points(pts, obs[0], obs[1], obs[2], obs[3], np.zeros(4), none, np.zeros(1),
                     pieces)
