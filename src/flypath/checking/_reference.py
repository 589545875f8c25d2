"""Vectorised numpy versions of the obstacle tests, over every obstacle (no index): the
references the compiled kernels are tested against, and the ``numpy`` backends.

Obstacles come as the kernels' tuple ``obs = (rects, circles, pv, ps, margin)``
(:func:`flypath.world.obstacles.obstacle_rows`). The same tests as
:mod:`flypath.spatial.grid`: a point collides when it is in a closed rectangle, disc or convex
piece, or within ``margin`` of a rectangle or a piece (circles carry the margin in their
radius).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.geometry.polygons import point_segment_dist2, segment_segment_dist2

__all__ = ["points_hit", "segment_piece_hits", "signed_distance"]

Float = NDArray[np.float64]


def _rect_hits(p: Float, rects: Float, margin: float) -> NDArray[np.bool_]:
    """``(k,)``: point in a rectangle or its offset."""
    if not rects.shape[0]:
        return np.zeros(p.shape[0], dtype=bool)
    q = p[:, None, :]
    lo, hi = rects[None, :, :2], rects[None, :, 2:]
    inside = ((q >= lo) & (q <= hi)).all(axis=-1)
    if margin > 0.0:
        gap = np.maximum(np.maximum(lo - q, q - hi), 0.0)
        inside |= (gap[..., 0] * gap[..., 0] + gap[..., 1] * gap[..., 1]) <= margin * margin
    return np.asarray(inside.any(axis=-1))


def _piece_edges(pv: Float, ps: NDArray[np.int64], q: int) -> tuple[Float, Float]:
    a = pv[ps[q]: ps[q + 1]]
    return a, np.roll(a, -1, axis=0)


def _in_piece(p: Float, a: Float, b: Float) -> NDArray[np.bool_]:
    cross = ((b[None, :, 0] - a[None, :, 0]) * (p[:, None, 1] - a[None, :, 1])
             - (b[None, :, 1] - a[None, :, 1]) * (p[:, None, 0] - a[None, :, 0]))
    return np.asarray((cross >= 0.0).all(axis=-1))


def points_hit(p: Float, obs: tuple[Any, ...]) -> NDArray[np.bool_]:
    """``(k,)``: each point ``(k, 2)`` in (or within the margin of) an obstacle."""
    rects, circles, pv, ps, margin = obs
    hit = _rect_hits(p, rects, margin)
    if circles.shape[0]:
        d = p[:, None, :] - circles[None, :, :2]
        hit |= ((d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) <= circles[None, :, 2]).any(-1)
    for q in range(ps.shape[0] - 1):
        a, b = _piece_edges(pv, ps, q)
        inside = _in_piece(p, a, b)
        if margin > 0.0:
            inside |= point_segment_dist2(p, a, b).min(axis=-1) <= margin * margin
        hit |= inside
    return hit


def signed_distance(p: Float, rects: Float, radii: Float, pv: Float, ps: NDArray[np.int64]
                    ) -> Float:
    """``(k,)``: signed distance from each point to the nearest true obstacle (``radii`` rows
    ``cx, cy, r``); inside a polygon, minus the depth into its convex piece."""
    best = np.full(p.shape[0], np.inf)
    q = p[:, None, :]
    if rects.shape[0]:
        gap = np.maximum(rects[None, :, :2] - q, q - rects[None, :, 2:])
        outside = np.hypot(*np.moveaxis(np.maximum(gap, 0.0), -1, 0))
        inside = np.minimum(gap.max(axis=-1), 0.0)
        best = np.minimum(best, (outside + inside).min(axis=-1))
    if radii.shape[0]:
        d = q - radii[None, :, :2]
        best = np.minimum(best, (np.hypot(d[..., 0], d[..., 1]) - radii[None, :, 2]).min(-1))
    for k in range(ps.shape[0] - 1):
        a, b = _piece_edges(pv, ps, k)
        d = np.sqrt(point_segment_dist2(p, a, b).min(axis=-1))
        best = np.minimum(best, np.where(_in_piece(p, a, b), -d, d))
    return best


def segment_piece_hits(p: Float, q: Float, pv: Float, ps: NDArray[np.int64], margin: float
                       ) -> NDArray[np.bool_]:
    """``(m,)``: the straight segment ``p[i] -> q[i]`` meets a closed convex piece or comes
    within ``margin`` of one (Cyrus-Beck clipping against the pieces' edges, then the
    segment-to-edge distances)."""
    hit = np.zeros(p.shape[0], dtype=bool)
    d = q - p
    for k in range(ps.shape[0] - 1):
        a, b = _piece_edges(pv, ps, k)
        e = b - a  # edges, interior on the left
        num = e[None, :, 0] * (p[:, None, 1] - a[None, :, 1]) \
            - e[None, :, 1] * (p[:, None, 0] - a[None, :, 0])  # >= 0 inside at t = 0
        den = e[None, :, 0] * d[:, None, 1] - e[None, :, 1] * d[:, None, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -num / den
        lo = np.where(den > 0.0, t, -np.inf)  # entering: inside for t >= t_k
        hi = np.where(den < 0.0, t, np.inf)  # leaving: inside for t <= t_k
        out = (den == 0.0) & (num < 0.0)  # parallel and outside the edge's half-plane
        t0 = np.maximum(lo.max(axis=1), 0.0)
        t1 = np.minimum(hi.min(axis=1), 1.0)
        crosses = (t0 <= t1) & ~out.any(axis=1)
        if margin > 0.0:
            crosses |= segment_segment_dist2(p, q, a, b).min(axis=1) <= margin * margin
        hit |= crosses
    return hit
