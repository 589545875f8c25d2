"""Convex polygons standing in for rectangles and circles: vertices ``(M, 2)``, counter-clockwise.

    >>> rect_polygon([0, 0], [2, 1]).tolist()
    [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["rect_polygon", "circle_polygon", "convex_pieces", "convex_decomposition",
           "convex_decompositions", "point_segment_dist2", "segment_segment_dist2"]

Float = NDArray[np.float64]


def point_segment_dist2(p: Float, a: Float, b: Float) -> Float:
    """``(k, e)``: squared distance from points ``(k, 2)`` to segments ``a[e] -> b[e]``."""
    d = b - a
    ll = (d * d).sum(axis=-1)
    rel = p[:, None, :] - a[None]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(ll > 0.0, (rel * d[None]).sum(axis=-1) / ll, 0.0)
    t = np.clip(t, 0.0, 1.0)
    c = a[None] + t[..., None] * d[None] - p[:, None, :]
    return np.asarray((c * c).sum(axis=-1))


def segment_segment_dist2(p0: Float, p1: Float, a: Float, b: Float) -> Float:
    """``(m, e)``: squared distance between segments ``p0[m] -> p1[m]`` and ``a[e] -> b[e]``
    that do not cross (the smallest end-point-to-segment distance)."""
    out = np.minimum(point_segment_dist2(p0, a, b), point_segment_dist2(p1, a, b))
    out = np.minimum(out, point_segment_dist2(a, p0, p1).T)
    return np.minimum(out, point_segment_dist2(b, p0, p1).T)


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


def convex_decomposition(exterior: ArrayLike, holes: Sequence[ArrayLike] = ()
                         ) -> tuple[list[Float], Float]:
    """Convex pieces ``(k, 2)`` (counter-clockwise) whose union is exactly the polygon with
    ``exterior`` ring and ``holes``, and the *seams* between them ``(S, 2, 2)``: the diagonals
    two pieces share, which lie inside the polygon.

    A constrained Delaunay triangulation (shapely), then Hertel and Mehlhorn's rule: remove a
    diagonal when both its ends stay convex in the union of its two pieces (any order gives at
    most 4x the fewest pieces). Pieces are kept as cyclic linked lists of corners, so each
    removal is O(1) and the whole decomposition O(n) after the triangulation. Every vertex of
    a piece is a vertex of the polygon, so the union covers the polygon exactly, boundary
    included; a piece may keep a vertex where its boundary runs straight on.

    >>> pieces, seams = convex_decomposition([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]])
    >>> [p.shape for p in pieces], seams.shape
    ([(4, 2), (4, 2)], (1, 2, 2))
    """
    return convex_decompositions([(exterior, holes)])[0]


def convex_decompositions(polygons: Sequence[tuple[ArrayLike, Sequence[ArrayLike]]]
                          ) -> list[tuple[list[Float], Float]]:
    """:func:`convex_decomposition` of each ``(exterior, holes)`` in ``polygons``, with one
    triangulation call and one vertex numbering for all of them (a city's footprints: 0.65 ms
    a polygon one by one, most of it in the calls around the merging). A convex polygon
    without holes is its own piece (its ring, counter-clockwise), with no triangulation."""
    if not len(polygons):
        return []
    rings = [np.asarray(e, float).reshape(-1, 2) for e, _ in polygons]
    turn = _turns(rings)
    rest = [k for k, (_, holes) in enumerate(polygons) if len(holes) or turn[k] == 0]
    made = iter(_decomposed([polygons[k] for k in rest]) if rest else [])
    return [next(made) if len(holes) or turn[k] == 0 else
            ([ring if turn[k] > 0 else ring[::-1].copy()], np.zeros((0, 2, 2)))
            for k, (ring, (_, holes)) in enumerate(zip(rings, polygons, strict=True))]


def _turns(rings: list[Float]) -> NDArray[np.int64]:
    """Per ring ``(n, 2)`` (not closed): 1 where every corner turns left or runs straight on
    (convex, counter-clockwise), -1 where every one turns right or runs straight on (convex,
    clockwise), 0 otherwise (not convex, or fewer than 3 points)."""
    sizes = np.array([r.shape[0] for r in rings], dtype=np.int64)
    out = np.zeros(len(rings), dtype=np.int64)
    full = np.flatnonzero(sizes >= 3)
    if not full.shape[0]:
        return out
    sizes = sizes[full]
    pts = np.concatenate([rings[k] for k in full])
    first = np.cumsum(sizes) - sizes
    start, size = np.repeat(first, sizes), np.repeat(sizes, sizes)
    i = np.arange(pts.shape[0])
    a = pts - pts[start + (i - start - 1) % size]
    b = pts[start + (i - start + 1) % size] - pts
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    lo, hi = np.minimum.reduceat(cross, first), np.maximum.reduceat(cross, first)
    out[full] = np.where((lo >= 0.0) & (hi > 0.0), 1, np.where((hi <= 0.0) & (lo < 0.0), -1, 0))
    return out


def _decomposed(polygons: Sequence[tuple[ArrayLike, Sequence[ArrayLike]]]
                ) -> list[tuple[list[Float], Float]]:
    """:func:`convex_decompositions` by one constrained Delaunay triangulation of them all
    and Hertel and Mehlhorn's merging of each polygon's triangles."""
    import shapely

    geoms = [shapely.Polygon(np.asarray(e, float), [np.asarray(h, float) for h in hs])
             for e, hs in polygons]
    tris, of = shapely.get_parts(shapely.constrained_delaunay_triangles(geoms),
                                 return_index=True)
    # a triangle has no holes: its coordinates are its closed exterior ring, 4 points
    xy = shapely.get_coordinates(tris).reshape(-1, 4, 2)[:, :3]
    e0 = xy[:, 1] - xy[:, 0]
    e1 = xy[:, 2] - xy[:, 0]
    area2 = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    flat = area2 != 0.0
    xy, of = xy[flat], of[flat]
    xy = np.where((area2[flat] < 0)[:, None, None], xy[:, ::-1], xy)  # counter-clockwise
    flat_xy = np.ascontiguousarray(xy.reshape(-1, 2))
    uniq, vid = np.unique(flat_xy.view(np.complex128).reshape(-1), return_inverse=True)
    verts: Float = np.ascontiguousarray(uniq).view(np.float64).reshape(-1, 2)
    first = np.searchsorted(of, np.arange(len(polygons) + 1)).tolist()
    vids = vid.reshape(-1).tolist()
    px, py = verts[:, 0].tolist(), verts[:, 1].tolist()
    return [_merged(verts, px, py, vids[3 * first[k]: 3 * first[k + 1]])
            for k in range(len(polygons))]


def _merged(verts: Float, px: list[float], py: list[float], v: list[int]
            ) -> tuple[list[Float], Float]:
    """Hertel and Mehlhorn's merging (:func:`convex_decomposition`) of the counter-clockwise
    triangles whose corners are the vertex ids ``v`` (three a triangle) into ``verts`` (and
    its coordinates ``px``, ``py`` as lists)."""
    t = len(v) // 3
    if not t:
        return [], np.zeros((0, 2, 2))
    corner = np.arange(3 * t)
    nxt = (corner - corner % 3 + (corner % 3 + 1) % 3).tolist()
    prv = (corner - corner % 3 + (corner % 3 + 2) % 3).tolist()
    edge = {(v[c], v[nxt[c]]): c for c in range(3 * t)}
    alive = [True] * (3 * t)
    seams: list[tuple[int, int]] = []

    def convex_at(before: int, at: int, after: int) -> bool:
        return ((px[at] - px[before]) * (py[after] - py[at])
                - (py[at] - py[before]) * (px[after] - px[at])) >= 0.0

    for c in range(3 * t):  # corner c: edge a -> b of one piece; d: b -> a of the other
        d = edge.get((v[nxt[c]], v[c]))
        if d is None or d < c:
            continue  # a boundary edge, or a diagonal seen from its other side already
        nd, cb = nxt[d], nxt[c]  # the other piece's corner at a, this piece's at b
        if convex_at(v[prv[c]], v[c], v[nxt[nd]]) and convex_at(v[prv[d]], v[d], v[nxt[cb]]):
            nxt[prv[c]], prv[nd] = nd, prv[c]
            nxt[prv[d]], prv[cb] = cb, prv[d]
            alive[c] = alive[d] = False
        else:
            seams.append((v[c], v[d]))
    pieces = []
    seen = [False] * (3 * t)
    for c in range(3 * t):
        if not alive[c] or seen[c]:
            continue
        ring = []
        k = c
        while not seen[k]:
            seen[k] = True
            ring.append(v[k])
            k = nxt[k]
        pieces.append(verts[ring])
    seam_xy = verts[np.array(seams, dtype=np.int64).reshape(-1, 2)] if seams \
        else np.zeros((0, 2, 2))
    return pieces, seam_xy


def convex_pieces(exterior: ArrayLike, holes: Sequence[ArrayLike] = ()
                  ) -> list[Float]:
    """The convex pieces of :func:`convex_decomposition` (their union is exactly the polygon).

    >>> [p.shape for p in convex_pieces([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]])]
    [(4, 2), (4, 2)]
    """
    return convex_decomposition(exterior, holes)[0]
