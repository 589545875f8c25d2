r"""Exact collision tests of straight segments, for the straight-edge planners.

A straight edge ``a -> b`` is ``p(t) = a + t (b - a)``, ``t`` in ``[0, 1]``. The tests are exact
(up to floating-point rounding), not sampled:

* **map**: the map is a convex rectangle, so the segment stays inside it exactly when both end
  points do; a point on the map border is inside (as :func:`~flypath.checking.points_outside_map`).
* **rectangle** (slab / Liang–Barsky): per axis the parameters where the segment is inside the
  closed slab ``[min, max]`` form an interval ``[(min - a)/d, (max - a)/d]`` (ordered); the segment
  touches the closed rectangle iff the intersection of the two intervals with ``[0, 1]`` is not
  empty. An axis with ``d = 0`` keeps ``[0, 1]`` when ``min <= a <= max`` and empties it otherwise.
* **circle**: the closest point of the segment to the centre ``c`` is ``p(t*)`` with
  :math:`t^* = \mathrm{clip}((c - a)\cdot d / |d|^2, 0, 1)`; the segment touches the closed disc iff
  :math:`|p(t^*) - c|^2 \le r^2` (``r`` plus the margin).
* **convex polygon piece** (a polygon footprint is a union of them): Cyrus-Beck clipping, the
  parameters where the segment is on the inner side of every edge form an interval.
* **safety margin** ``m``: a segment that misses a rectangle or a piece collides when it comes
  within ``m`` of it: the smallest distance between the segment and an edge (end point to
  segment, both ways: exact for segments that do not cross).

Boundary contact is a collision (rectangles and pieces inclusive, circles ``d <= r``), as in the
point tests of :mod:`flypath.checking.checks`. Reason codes are the shared ones: ``OK`` (0),
``OUT_OF_MAP`` (1), ``COLLISION`` (2).

Two implementations with the same floating-point tests: :func:`segment_codes` (numpy, vectorised
over segments and obstacles; the reference) and :class:`LineChecker` (one segment, or one end
point against many, compiled with numba: the planners' hot path).

Examples
--------
>>> from flypath.world import Rect, World
>>> w = World.from_obstacles([0, 0], [10, 10], [Rect((4, 4), (6, 6))])
>>> segment_codes(w, [[1, 1], [1, 1], [1, 5]], [[9, 1], [9, 9], [4, 5]]).tolist()
[0, 2, 2]
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath._jit import kernel
from flypath.checking import _reference
from flypath.checking._kernels import COLLISION, OK, OUT_OF_MAP
from flypath.geometry.polygons import segment_segment_dist2
from flypath.spatial import grid as _grid
from flypath.spatial.index import GridIndex
from flypath.world.obstacles import World, obstacle_rows

__all__ = ["segment_codes", "segments_collide", "LineChecker"]


def segment_codes(world: World, a: ArrayLike, b: ArrayLike) -> NDArray[np.int8]:
    """Reason codes ``(m,)`` of the straight segments ``a[i] -> b[i]`` (``a``, ``b``: ``(m, 2)``):
    ``OK``, ``OUT_OF_MAP`` (an end point outside the map) or ``COLLISION`` (touches an obstacle).
    Exact; see the module docstring."""
    p = np.atleast_2d(np.asarray(a, dtype=float))
    q = np.atleast_2d(np.asarray(b, dtype=float))
    if p.shape != q.shape or p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"expected end points of shape (m, 2) and (m, 2), got {p.shape}, "
                         f"{q.shape}")
    codes = np.zeros(p.shape[0], dtype=np.int8)
    d = q - p
    hit = np.zeros(p.shape[0], dtype=bool)
    if world.rect_min.shape[0]:
        pa = p[:, None, :]  # (m, 1, 2)
        da = d[:, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_lo = (world.rect_min - pa) / da  # (m, R, 2)
            t_hi = (world.rect_max - pa) / da
        zero = da == 0.0
        inside = (pa >= world.rect_min) & (pa <= world.rect_max)
        enter = np.where(zero, np.where(inside, 0.0, np.inf), np.minimum(t_lo, t_hi))
        leave = np.where(zero, np.where(inside, 1.0, -np.inf), np.maximum(t_lo, t_hi))
        t0 = np.maximum(enter.max(axis=-1), 0.0)
        t1 = np.minimum(leave.min(axis=-1), 1.0)
        # the bounding-box pre-test of the compiled kernel, so both give the same answers
        qa = q[:, None, :]
        near = ((np.maximum(pa, qa) >= world.rect_min)
                & (np.minimum(pa, qa) <= world.rect_max)).all(axis=-1)
        hit |= ((t0 <= t1) & near).any(axis=-1)
    if world.circle_radius.shape[0]:
        l2 = (d * d).sum(axis=-1)[:, None]  # (m, 1)
        rel = world.circle_center - p[:, None, :]  # (m, C, 2)
        dot = (rel * d[:, None, :]).sum(axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(l2 > 0.0, dot / l2, 0.0)
        t = np.clip(t, 0.0, 1.0)
        cx = p[:, None, 0] + t * d[:, None, 0] - world.circle_center[:, 0]
        cy = p[:, None, 1] + t * d[:, None, 1] - world.circle_center[:, 1]
        r = world.circle_radius + world.margin if world.margin else world.circle_radius
        hit |= (cx * cx + cy * cy <= r**2).any(axis=-1)
    if world.margin > 0.0 and world.rect_min.shape[0]:  # the rectangles' rounded offsets
        for x0, y0, x1, y1 in np.hstack([world.rect_min, world.rect_max]):
            corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
            edges = (corners, np.roll(corners, -1, axis=0))
            hit |= segment_segment_dist2(p, q, *edges).min(axis=1) \
                <= world.margin * world.margin
    if world.n_pieces:
        hit |= _reference.segment_piece_hits(p, q, world.piece_verts, world.piece_start,
                                             world.margin)
    out = (
        ((p < world.lo) | (p > world.hi)).any(axis=-1)
        | ((q < world.lo) | (q > world.hi)).any(axis=-1)
    )
    codes[hit] = COLLISION
    codes[out] = OUT_OF_MAP
    return codes


def segments_collide(world: World, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
    """True where the straight segment ``a[i] -> b[i]`` leaves the map or touches an obstacle."""
    return segment_codes(world, a, b) != OK


# -- compiled kernels --------------------------------------------------------------------------


@kernel
def _rect_hit(ax, ay, dx, dy, lox, hix, loy, hiy, x0, y0, x1, y1):  # type: ignore[no-untyped-def]
    """True when the segment ``a + t d`` (box ``lox..hix, loy..hiy``) touches the closed
    rectangle ``[x0, x1] x [y0, y1]`` (bounding-box pre-test, then the slab test)."""
    if hix < x0 or lox > x1 or hiy < y0 or loy > y1:
        return False  # bounding boxes apart: no contact (a cheap pre-test, exact)
    t0, t1 = _slab(ax, dx, x0, x1, 0.0, 1.0)
    if t0 > t1:
        return False
    t0, t1 = _slab(ay, dy, y0, y1, t0, t1)
    return t0 <= t1


@kernel
def _slab(a, d, lo, hi, t0, t1):  # type: ignore[no-untyped-def]
    """Clip the parameter interval ``[t0, t1]`` of ``a + t d`` to the closed slab
    ``[lo, hi]`` along one axis (empty: ``t0 > t1``)."""
    if d == 0.0:
        if a < lo or a > hi:
            return 1.0, 0.0
        return t0, t1
    ta = (lo - a) / d
    tb = (hi - a) / d
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta), min(t1, tb)


@kernel
def _circle_hit(ax, ay, dx, dy, l2, cx, cy, r2):  # type: ignore[no-untyped-def]
    """True when the segment ``a + t d`` (``l2 = |d|^2``) touches the closed disc."""
    rx = cx - ax
    ry = cy - ay
    t = (rx * dx + ry * dy) / l2 if l2 > 0.0 else 0.0
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    px = ax + t * dx - cx
    py = ay + t * dy - cy
    return px * px + py * py <= r2


@kernel
def _outside(ax, ay, bx, by, bounds):  # type: ignore[no-untyped-def]
    return (ax < bounds[0] or ax > bounds[2] or ay < bounds[1] or ay > bounds[3]
            or bx < bounds[0] or bx > bounds[2] or by < bounds[1] or by > bounds[3])


@kernel
def _seg_seg_dist2(ax, ay, bx, by, cx, cy, ex, ey):  # type: ignore[no-untyped-def]
    """Squared distance between segments ``ab`` and ``ce`` that do not cross."""
    return min(_grid.seg_dist2(ax, ay, cx, cy, ex, ey), _grid.seg_dist2(bx, by, cx, cy, ex, ey),
               _grid.seg_dist2(cx, cy, ax, ay, bx, by), _grid.seg_dist2(ex, ey, ax, ay, bx, by))


@kernel
def _rect_near(ax, ay, bx, by, dx, dy, lox, hix, loy, hiy, x0, y0, x1, y1, margin):  # type: ignore[no-untyped-def]
    """The segment touches the closed rectangle or comes within ``margin`` of it."""
    if _rect_hit(ax, ay, dx, dy, lox, hix, loy, hiy, x0, y0, x1, y1):
        return True
    if margin <= 0.0:
        return False
    if hix < x0 - margin or lox > x1 + margin or hiy < y0 - margin or loy > y1 + margin:
        return False
    m2 = margin * margin
    return (_seg_seg_dist2(ax, ay, bx, by, x0, y0, x1, y0) <= m2
            or _seg_seg_dist2(ax, ay, bx, by, x1, y0, x1, y1) <= m2
            or _seg_seg_dist2(ax, ay, bx, by, x1, y1, x0, y1) <= m2
            or _seg_seg_dist2(ax, ay, bx, by, x0, y1, x0, y0) <= m2)


@kernel
def _piece_near(ax, ay, bx, by, dx, dy, pv, a, b, margin):  # type: ignore[no-untyped-def]
    """The segment meets the closed convex piece ``pv[a:b]`` (Cyrus-Beck clipping against its
    edges) or comes within ``margin`` of it."""
    t0 = 0.0
    t1 = 1.0
    for k in range(a, b):
        n = k + 1 if k + 1 < b else a
        ex = pv[n, 0] - pv[k, 0]
        ey = pv[n, 1] - pv[k, 1]
        num = ex * (ay - pv[k, 1]) - ey * (ax - pv[k, 0])  # >= 0: a inside this edge
        den = ex * dy - ey * dx
        if den == 0.0:
            if num < 0.0:
                t0 = 1.0
                t1 = 0.0
                break
        elif den > 0.0:
            t0 = max(t0, -num / den)
        else:
            t1 = min(t1, -num / den)
        if t0 > t1:
            break
    if t0 <= t1:
        return True
    if margin <= 0.0:
        return False
    m2 = margin * margin
    for k in range(a, b):
        n = k + 1 if k + 1 < b else a
        if _seg_seg_dist2(ax, ay, bx, by, pv[k, 0], pv[k, 1], pv[n, 0], pv[n, 1]) <= m2:
            return True
    return False


@kernel
def _hits_id(ax, ay, bx, by, dx, dy, l2, lox, hix, loy, hiy, o, obs):  # type: ignore[no-untyped-def]
    """The segment meets obstacle ``o`` (an id as in the index) or its offset."""
    rects, circles, pv, ps, margin = obs
    nrect = rects.shape[0]
    if o < nrect:
        if margin <= 0.0:
            return _rect_hit(ax, ay, dx, dy, lox, hix, loy, hiy, rects[o, 0], rects[o, 1],
                             rects[o, 2], rects[o, 3])
        return _rect_near(ax, ay, bx, by, dx, dy, lox, hix, loy, hiy, rects[o, 0], rects[o, 1],
                          rects[o, 2], rects[o, 3], margin)
    q = o - nrect
    if q < circles.shape[0]:
        return _circle_hit(ax, ay, dx, dy, l2, circles[q, 0], circles[q, 1], circles[q, 2])
    q -= circles.shape[0]
    return _piece_near(ax, ay, bx, by, dx, dy, pv, ps[q], ps[q + 1], margin)


@kernel
def _code_brute(ax, ay, bx, by, bounds, obs):  # type: ignore[no-untyped-def]
    """Reason code of one segment, every obstacle tested; same tests as
    :func:`segment_codes`."""
    if _outside(ax, ay, bx, by, bounds):
        return OUT_OF_MAP
    rects, circles, pv, ps, margin = obs
    dx = bx - ax
    dy = by - ay
    l2 = dx * dx + dy * dy
    lox, hix, loy, hiy = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
    for o in range(rects.shape[0] + circles.shape[0] + ps.shape[0] - 1):
        if _hits_id(ax, ay, bx, by, dx, dy, l2, lox, hix, loy, hiy, o, obs):
            return COLLISION
    return OK


@kernel
def _code_indexed(ax, ay, bx, by, bounds, obs, geo, gidx):  # type: ignore[no-untyped-def]
    """:func:`_code_brute` over the obstacles registered in the grid cells that the segment's
    box meets (every obstacle it touches is among them: the same answer). No allocation; an
    obstacle in several of those cells is tested more than once, which changes nothing."""
    if gidx[0] == 0:
        return _code_brute(ax, ay, bx, by, bounds, obs)
    if _outside(ax, ay, bx, by, bounds):
        return OUT_OF_MAP
    nx, ny, s_off, i_off = _grid.layout(gidx)
    dx = bx - ax
    dy = by - ay
    l2 = dx * dx + dy * dy
    lox, hix, loy, hiy = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
    i0, i1, j0, j1 = _grid.box_range(geo, nx, ny, lox, loy, hix, hiy)
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = j * nx + i
            for k in range(gidx[s_off + c], gidx[s_off + c + 1]):
                if _hits_id(ax, ay, bx, by, dx, dy, l2, lox, hix, loy, hiy, gidx[i_off + k],
                            obs):
                    return COLLISION
    return OK


@kernel
def _codes_from(ax, ay, xs, ys, idx, bounds, obs, geo, gidx, out):  # type: ignore[no-untyped-def]
    """``out[k]`` = code of the segment from ``(ax, ay)`` to node ``idx[k]``."""
    for k in range(idx.shape[0]):
        j = idx[k]
        out[k] = _code_indexed(ax, ay, xs[j], ys[j], bounds, obs, geo, gidx)


@functools.cache
def _warm() -> None:
    """Load (or compile, on the first run ever) the kernels once per process, so that planning
    times do not include it."""
    b = np.array([0.0, 0.0, 1.0, 1.0])
    obs = _grid.no_obstacles()
    geo = np.zeros(4)
    gidx = np.array([0, 0, 0, 0, 0, 0], dtype=np.int64)
    _code_indexed(0.0, 0.0, 1.0, 1.0, b, obs, geo, gidx)
    _codes_from(0.0, 0.0, np.zeros(1), np.zeros(1), np.zeros(1, dtype=np.int64), b, obs,
                geo, gidx, np.zeros(1, dtype=np.int8))


@dataclass(frozen=True, eq=False)
class LineChecker:
    """Exact straight-segment checks over a fixed world, for planners' hot loops.

    Same answers as :func:`segment_codes`, one segment at a time, compiled with numba; only the
    obstacles of the world's grid index (:attr:`World.index`) near the segment are tested.

    Examples
    --------
    >>> from flypath.world import Circle, World
    >>> lc = LineChecker(World.from_obstacles([0, 0], [10, 10], [Circle((5, 5), 1)]))
    >>> lc.code(0, 4, 10, 4), lc.code(0, 3.9, 10, 3.9), lc.code(0, 0, 11, 0)
    (2, 0, 1)
    """

    world: World
    indexed: bool = True
    """``False``: test every obstacle (brute force, same answers), for comparison."""
    _bounds: NDArray[np.float64] = field(init=False, repr=False)
    _obs: tuple = field(init=False, repr=False)  # type: ignore[type-arg]
    _grid: GridIndex = field(init=False, repr=False)

    def __post_init__(self) -> None:
        w = self.world
        object.__setattr__(self, "_bounds",
                           np.array([w.lo[0], w.lo[1], w.hi[0], w.hi[1]], dtype=float))
        object.__setattr__(self, "_obs", obstacle_rows(w))
        object.__setattr__(self, "_grid", w.index if self.indexed else w.no_index())
        _warm()
        if _grid.HAVE_NUMBA:
            _grid.warm(_grid.pieces_flag(w.piece_start))  # the start/goal point queries

    def code(self, ax: float, ay: float, bx: float, by: float) -> int:
        """Reason code of the segment ``(ax, ay) -> (bx, by)``."""
        return int(_code_indexed(float(ax), float(ay), float(bx), float(by), self._bounds,
                                 self._obs, self._grid.geo, self._grid.gidx))

    def segment_is_free(self, a: ArrayLike, b: ArrayLike) -> bool:
        """True when the straight segment ``a -> b`` stays in the map and touches no obstacle."""
        pa = np.asarray(a, dtype=float)
        pb = np.asarray(b, dtype=float)
        return self.code(pa[0], pa[1], pb[0], pb[1]) == OK

    def codes_from(
        self, ax: float, ay: float, xs: NDArray[np.float64], ys: NDArray[np.float64],
        idx: NDArray[np.int64],
    ) -> NDArray[np.int8]:
        """Codes ``(k,)`` of the segments from ``(ax, ay)`` to the points ``(xs[j], ys[j])`` for
        ``j`` in ``idx`` (segments are symmetric: the same codes hold in the other direction)."""
        out = np.empty(idx.shape[0], dtype=np.int8)
        _codes_from(float(ax), float(ay), xs, ys, idx, self._bounds, self._obs,
                    self._grid.geo, self._grid.gidx, out)
        return out

    def kernel(self) -> tuple[Any, tuple[Any, ...]]:
        """``(fn, args)``: ``fn(ax, ay, bx, by, *args)`` is :meth:`code` without conversions
        (arguments must be Python or numpy floats)."""
        return _code_indexed, (self._bounds, self._obs, self._grid.geo, self._grid.gidx)
