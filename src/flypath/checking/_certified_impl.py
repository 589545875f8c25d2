"""Loops of the certified checks (see :mod:`flypath.checking.certified` for what they prove).

Plain Python over floats and small arrays, compiled by :func:`flypath._jit.kernel` with numba's
default error model, as every other kernel (numba compiles its own helpers, ``min``, ``max``,
``np.empty``, once per error model): every division is by a constant or guarded (its divisor
``> 0`` or NaN), so none raises. ``fn.py_func`` is the plain Python function (the ``numpy``
backend). Keep it free of anything numba cannot compile.
"""

# mypy: ignore-errors
from __future__ import annotations

import math

import numpy as np

from flypath._jit import kernel
from flypath.spatial.grid import gather as _gather
from flypath.spatial.grid import piece_dist2 as _piece_dist2
from flypath.spatial.grid import point_hits as _point_hits
from flypath.spatial.grid import seg_dist2 as _seg_dist2

OK, OUT_OF_MAP, COLLISION, CURVATURE = 0, 1, 2, 3
KAPPA_RTOL = 1e-3
MAX_DEPTH = 30
STACK = 512
# int64, not literals: numba compiles a kernel once per argument type, and the constants 0 and 4
# are each a type of their own (``Literal[int](0)``); the piece calls pass int64 bounds
_0 = np.int64(0)
_4 = np.int64(4)
# min and max of two arguments only, nested where more are compared (numba folds them left to
# right the same way, as Python does): one specialisation of each per argument type, not one
# per arity

_jit = kernel  # the default error model (see the module docstring)


@_jit
def _in_triangle(px, py, ax, ay, bx, by, cx, cy):  # type: ignore[no-untyped-def]
    """Closed point-in-triangle test. Degenerate and sliver triangles (area below 1e-12 of the
    squared longest edge) contain nothing here: every caller also measures the distance to the
    triangle's edges, which is then at most the sliver's width, so nothing is missed."""
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    scale = max(max((bx - ax) ** 2 + (by - ay) ** 2, (cx - ax) ** 2 + (cy - ay) ** 2),
                (cx - bx) ** 2 + (cy - by) ** 2)
    if abs(area) <= 1e-12 * scale:
        return False
    d1 = (px - bx) * (ay - by) - (ax - bx) * (py - by)
    d2 = (px - cx) * (by - cy) - (bx - cx) * (py - cy)
    d3 = (px - ax) * (cy - ay) - (cx - ax) * (py - ay)
    neg = d1 < 0.0 or d2 < 0.0 or d3 < 0.0
    pos = d1 > 0.0 or d2 > 0.0 or d3 > 0.0
    return not (neg and pos)


@_jit
def _hull_dist2(px, py, q):  # type: ignore[no-untyped-def]
    """Squared distance from p to the convex hull of the 4 points q (4, 2); 0 inside."""
    # inside one of the four triangles?
    for a in range(4):
        b = (a + 1) % 4
        c = (a + 2) % 4
        if _in_triangle(px, py, q[a, 0], q[a, 1], q[b, 0], q[b, 1], q[c, 0], q[c, 1]):
            return 0.0
    best = np.inf
    for a in range(4):
        for b in range(a + 1, 4):
            d = _seg_dist2(px, py, q[a, 0], q[a, 1], q[b, 0], q[b, 1])
            if d < best:
                best = d
    return best


@_jit
def _span(pts, a, b, nx, ny):  # type: ignore[no-untyped-def]
    """Least and greatest of ``nx x + ny y`` over the rows ``a .. b - 1`` of ``pts``: the
    projection of a hull or a piece on one axis (a separating-axis test)."""
    lo = np.inf
    hi = -np.inf
    for k in range(a, b):
        w = nx * pts[k, 0] + ny * pts[k, 1]
        lo = min(lo, w)
        hi = max(hi, w)
    return lo, hi


@_jit
def _hull_near_rect(q, x0, y0, x1, y1, margin):  # type: ignore[no-untyped-def]
    """True when the hull of q (4, 2) meets the closed rectangle (touching counts) or comes
    within ``margin`` of it. Meeting: unless a separating axis (the boxes', or a normal of one
    of the six segments between control points) proves them disjoint; tested on the rectangle,
    then, apart from it and ``margin > 0``, on the rectangle grown by ``margin`` (one loop, not
    a function of its own called twice: each compiled function is a compile of its own)."""
    qx0 = min(min(min(q[0, 0], q[1, 0]), q[2, 0]), q[3, 0])
    qx1 = max(max(max(q[0, 0], q[1, 0]), q[2, 0]), q[3, 0])
    qy0 = min(min(min(q[0, 1], q[1, 1]), q[2, 1]), q[3, 1])
    qy1 = max(max(max(q[0, 1], q[1, 1]), q[2, 1]), q[3, 1])
    for g in range(2):
        bx0 = x0 if g == 0 else x0 - margin
        by0 = y0 if g == 0 else y0 - margin
        bx1 = x1 if g == 0 else x1 + margin
        by1 = y1 if g == 0 else y1 + margin
        meets = not (qx1 < bx0 or qx0 > bx1 or qy1 < by0 or qy0 > by1)
        for a in range(4):
            if not meets:
                break
            for b in range(a + 1, 4):
                nx = q[a, 1] - q[b, 1]
                ny = q[b, 0] - q[a, 0]
                if nx == 0.0 and ny == 0.0:
                    continue
                pmin = np.inf  # the hull's span on the axis
                pmax = -np.inf
                for k in range(4):
                    w = nx * q[k, 0] + ny * q[k, 1]
                    pmin = min(pmin, w)
                    pmax = max(pmax, w)
                c0 = nx * bx0 + ny * by0
                c1 = nx * bx1 + ny * by0
                c2 = nx * bx1 + ny * by1
                c3 = nx * bx0 + ny * by1
                if (pmax < min(min(min(c0, c1), c2), c3)
                        or pmin > max(max(max(c0, c1), c2), c3)):
                    meets = False
                    break
        if g == 0:
            if meets:
                return True
            if margin <= 0.0:
                return False
        elif not meets:
            return False  # apart even from the grown box
    # the squared distance between the hull and the rectangle it does not meet: the smallest
    # distance from a control point to the rectangle or from a corner to one of the six
    # segments between control points (the hull's edges are among them)
    best = np.inf
    for k in range(4):
        gx = max(max(x0 - q[k, 0], q[k, 0] - x1), 0.0)
        gy = max(max(y0 - q[k, 1], q[k, 1] - y1), 0.0)
        best = min(best, gx * gx + gy * gy)
    for cx, cy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        for a in range(4):
            for b in range(a + 1, 4):
                best = min(best, _seg_dist2(cx, cy, q[a, 0], q[a, 1], q[b, 0], q[b, 1]))
    return best <= margin * margin


@_jit
def _hull_meets_piece(q, pv, a, b):  # type: ignore[no-untyped-def]
    """True unless a separating axis (an edge normal of the piece ``pv[a:b]`` or of a segment
    between control points) proves the hull of q and the closed convex piece disjoint."""
    px0 = np.inf
    px1 = -np.inf
    py0 = np.inf
    py1 = -np.inf
    for v in range(a, b):
        px0 = min(px0, pv[v, 0])
        px1 = max(px1, pv[v, 0])
        py0 = min(py0, pv[v, 1])
        py1 = max(py1, pv[v, 1])
    if (max(max(max(q[0, 0], q[1, 0]), q[2, 0]), q[3, 0]) < px0
            or min(min(min(q[0, 0], q[1, 0]), q[2, 0]), q[3, 0]) > px1
            or max(max(max(q[0, 1], q[1, 1]), q[2, 1]), q[3, 1]) < py0
            or min(min(min(q[0, 1], q[1, 1]), q[2, 1]), q[3, 1]) > py1):
        return False  # boxes apart
    for k in range(a, b):
        n = k + 1 if k + 1 < b else a
        nx = pv[n, 1] - pv[k, 1]
        ny = pv[k, 0] - pv[n, 0]
        c = nx * pv[k, 0] + ny * pv[k, 1]  # the piece lies where nx x + ny y <= c
        if _span(q, _0, _4, nx, ny)[0] > c:
            return False
    for i in range(4):
        for j in range(i + 1, 4):
            nx = q[i, 1] - q[j, 1]
            ny = q[j, 0] - q[i, 0]
            if nx == 0.0 and ny == 0.0:
                continue
            hmin, hmax = _span(q, _0, _4, nx, ny)
            pmin, pmax = _span(pv, a, b, nx, ny)
            if hmax < pmin or hmin > pmax:
                return False
    return True


@_jit
def _hull_near_piece(q, pv, a, b, margin):  # type: ignore[no-untyped-def]
    """True when the hull of q meets the convex piece or comes within ``margin`` of it."""
    if _hull_meets_piece(q, pv, a, b):
        return True
    if margin <= 0.0:
        return False
    m2 = margin * margin
    for i in range(4):
        if _piece_dist2(q[i, 0], q[i, 1], pv, a, b) <= m2:
            return True
    for v in range(a, b):
        for i in range(4):
            for j in range(i + 1, 4):
                if _seg_dist2(pv[v, 0], pv[v, 1], q[i, 0], q[i, 1], q[j, 0], q[j, 1]) <= m2:
                    return True
    return False


@_jit
def _split_into(q, lo, hi):  # type: ignore[no-untyped-def]
    """De Casteljau split at 1/2 of q (4, 2) into lo and hi (4, 2)."""
    for d in range(2):
        p0 = q[0, d]
        p1 = q[1, d]
        p2 = q[2, d]
        p3 = q[3, d]
        a = 0.5 * (p0 + p1)
        b = 0.5 * (p1 + p2)
        c = 0.5 * (p2 + p3)
        e = 0.5 * (a + b)
        f = 0.5 * (b + c)
        m = 0.5 * (e + f)
        lo[0, d] = p0
        lo[1, d] = a
        lo[2, d] = e
        lo[3, d] = m
        hi[0, d] = m
        hi[1, d] = f
        hi[2, d] = c
        hi[3, d] = p3


@_jit
def _kappa_bound(q):  # type: ignore[no-untyped-def]
    """Upper bound of the curvature over the whole cubic q (4, 2); inf if |B'| may vanish."""
    h0x = 3.0 * (q[1, 0] - q[0, 0])
    h0y = 3.0 * (q[1, 1] - q[0, 1])
    h1x = 3.0 * (q[2, 0] - q[1, 0])
    h1y = 3.0 * (q[2, 1] - q[1, 1])
    h2x = 3.0 * (q[3, 0] - q[2, 0])
    h2y = 3.0 * (q[3, 1] - q[2, 1])
    g0x = 2.0 * (h1x - h0x)
    g0y = 2.0 * (h1y - h0y)
    g1x = 2.0 * (h2x - h1x)
    g1y = 2.0 * (h2y - h1y)
    # Bernstein coefficients of B' x B'' (degree 3)
    c0 = h0x * g0y - h0y * g0x
    c1 = (2.0 * (h1x * g0y - h1y * g0x) + (h0x * g1y - h0y * g1x)) / 3.0
    c2 = ((h2x * g0y - h2y * g0x) + 2.0 * (h1x * g1y - h1y * g1x)) / 3.0
    c3 = h2x * g1y - h2y * g1x
    cross = max(max(max(abs(c0), abs(c1)), abs(c2)), abs(c3))
    # |B'| >= distance from the origin to the triangle H0 H1 H2
    if _in_triangle(0.0, 0.0, h0x, h0y, h1x, h1y, h2x, h2y):
        return np.inf
    d2 = min(min(_seg_dist2(0.0, 0.0, h0x, h0y, h1x, h1y),
                 _seg_dist2(0.0, 0.0, h1x, h1y, h2x, h2y)),
             _seg_dist2(0.0, 0.0, h0x, h0y, h2x, h2y))
    hscale2 = max(max(h0x * h0x + h0y * h0y, h1x * h1x + h1y * h1y), h2x * h2x + h2y * h2y)
    den = d2 * math.sqrt(d2)
    if den <= 0.0 or d2 <= 1e-20 * hscale2:
        # the speed may vanish (to rounding): a cusp, even a straight reversal, is never flyable
        return np.inf
    if cross == 0.0:
        return 0.0
    return cross / den


@_jit
def _curvature_certified(ctrl, kappa_max):  # type: ignore[no-untyped-def]
    """OK when the curvature of the cubic ``ctrl`` is at most ``kappa_max`` everywhere, proved
    by subdivision: a piece passes when an upper bound of its curvature does (the exact
    curvature at three points inline: a compile fewer)."""
    if not kappa_max < np.inf:  # no curvature limit asked for
        return OK
    near = kappa_max * (1.0 - KAPPA_RTOL)
    stack = np.empty((STACK, 4, 2))  # the collision stack's shape: one allocation compiled
    depth = np.empty(STACK, dtype=np.int64)
    for k in range(4):
        stack[0, k, 0] = ctrl[k, 0]
        stack[0, k, 1] = ctrl[k, 1]
    depth[0] = 0
    top = 1
    while top > 0:
        top -= 1
        q = stack[top].copy()
        dq = depth[top]
        if _kappa_bound(q) <= kappa_max * (1.0 - 1e-12):  # margin for rounding in the bound
            continue
        worst = 0.0  # the exact curvature at t = 0, 1/2, 1 (inf at zero speed), the largest
        for i in range(3):
            t = 0.5 * i
            u = 1.0 - t
            d1x = 3.0 * (u * u * (q[1, 0] - q[0, 0]) + 2.0 * u * t * (q[2, 0] - q[1, 0])
                         + t * t * (q[3, 0] - q[2, 0]))
            d1y = 3.0 * (u * u * (q[1, 1] - q[0, 1]) + 2.0 * u * t * (q[2, 1] - q[1, 1])
                         + t * t * (q[3, 1] - q[2, 1]))
            d2x = 6.0 * (u * (q[2, 0] - 2.0 * q[1, 0] + q[0, 0])
                         + t * (q[3, 0] - 2.0 * q[2, 0] + q[1, 0]))
            d2y = 6.0 * (u * (q[2, 1] - 2.0 * q[1, 1] + q[0, 1])
                         + t * (q[3, 1] - 2.0 * q[2, 1] + q[1, 1]))
            sp2 = d1x * d1x + d1y * d1y
            den = sp2 * math.sqrt(sp2)
            kap = np.inf if den <= 0.0 else abs(d1x * d2y - d1y * d2x) / den
            worst = kap if i == 0 else max(worst, kap)
        if worst > kappa_max:
            return CURVATURE  # a real violation
        if worst >= near or dq >= MAX_DEPTH:
            return CURVATURE  # undecidable within the stated tolerance
        _split_into(q, stack[top + 1], stack[top])  # the low half on top
        depth[top] = dq + 1
        depth[top + 1] = dq + 1
        top += 2
    return OK


@_jit
def certified_check(ctrl, bounds, obs, geo, gidx, kappa_max, tol2,  # type: ignore[no-untyped-def]
                    pieces):
    """The collision proof, then :func:`_curvature_certified`, in one kernel (a level of calls
    fewer: each is optimised and code-generated again with all its callees). Only the obstacles
    that may meet the control points' box (the curve and every piece of its subdivision lie in
    it), by their ids: the same answer as over all obstacles; points by the grid's one point
    test. ``pieces`` ``None`` when ``obs`` has no polygon pieces: numba prunes the branch."""
    x0 = min(min(min(ctrl[0, 0], ctrl[1, 0]), ctrl[2, 0]), ctrl[3, 0])
    x1 = max(max(max(ctrl[0, 0], ctrl[1, 0]), ctrl[2, 0]), ctrl[3, 0])
    y0 = min(min(min(ctrl[0, 1], ctrl[1, 1]), ctrl[2, 1]), ctrl[3, 1])
    y1 = max(max(max(ctrl[0, 1], ctrl[1, 1]), ctrl[2, 1]), ctrl[3, 1])
    ids = np.empty(gidx[2], dtype=np.int64)
    n = _gather(geo, gidx, x0, y0, x1, y1, ids)
    rects, circles, pv, ps, margin = obs
    nrect = rects.shape[0]
    nround = nrect + circles.shape[0]
    for e in range(0, 6, 3):  # the end points
        if (ctrl[e, 0] < bounds[0] or ctrl[e, 0] > bounds[2] or ctrl[e, 1] < bounds[1]
                or ctrl[e, 1] > bounds[3]):
            return OUT_OF_MAP
        if _point_hits(ctrl[e, 0], ctrl[e, 1], obs, geo, gidx, pieces):
            return COLLISION
    stack = np.empty((STACK, 4, 2))
    for k in range(4):  # element by element: no broadcasting (its error text costs compiles)
        stack[0, k, 0] = ctrl[k, 0]
        stack[0, k, 1] = ctrl[k, 1]
    top = 1
    while top > 0:
        top -= 1
        q = stack[top].copy()
        # map: all control points inside the (convex) map
        inside = True
        for k in range(4):
            if (q[k, 0] < bounds[0] or q[k, 0] > bounds[2] or q[k, 1] < bounds[1]
                    or q[k, 1] > bounds[3]):
                inside = False
                break
        touching = -1  # 0 map, 1 obstacle
        if not inside:
            touching = 0
        else:
            for k in range(n):
                o = ids[k]
                if o < nrect:
                    hit = _hull_near_rect(q, rects[o, 0], rects[o, 1], rects[o, 2], rects[o, 3],
                                          margin)
                elif o < nround:
                    c = o - nrect
                    hit = _hull_dist2(circles[c, 0], circles[c, 1], q) <= circles[c, 2]
                else:
                    hit = False
                    if pieces is not None:
                        p = o - nround
                        hit = _hull_near_piece(q, pv, ps[p], ps[p + 1], margin)
                if hit:
                    touching = 1
                    break
        if touching < 0:
            continue
        d2 = 0.0  # the squared diameter of the control points
        for a in range(4):
            for b in range(a + 1, 4):
                dx = q[a, 0] - q[b, 0]
                dy = q[a, 1] - q[b, 1]
                if dx * dx + dy * dy > d2:
                    d2 = dx * dx + dy * dy
        if d2 <= tol2 or top + 2 > STACK:
            return OUT_OF_MAP if touching == 0 else COLLISION
        _split_into(q, stack[top + 1], stack[top])  # the low half on top
        px = stack[top + 1, 3, 0]  # the split point
        py = stack[top + 1, 3, 1]
        if px < bounds[0] or px > bounds[2] or py < bounds[1] or py > bounds[3]:
            return OUT_OF_MAP
        if _point_hits(px, py, obs, geo, gidx, pieces):
            return COLLISION
        top += 2
    return _curvature_certified(ctrl, kappa_max)
