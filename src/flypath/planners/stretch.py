"""Local repair for ``flyable``: re-search only the stretches of a polyline that grown obstacles
block.

A repair round of ``flyable`` grows some obstacles (or adds bumps) and needs the shortest
polyline around the grown search polygons. The free space only shrinks, so every leg of the
last polyline that meets no grown polygon is still free. :func:`blocked_legs` finds the legs
that do meet one; :func:`stretches` groups them into runs with :data:`EXTRA_LEGS` unblocked legs
on each side; each run is re-searched between two *anchors*, the far vertices of those legs (or
the start or goal), and spliced in (:func:`splice`). The legs outside the stretches are kept as
they were. Where ``flyable`` searches a mesh of the whole map (a city), a round's stretches are
searched on that mesh with the round's grown polygons cut out (once per round); elsewhere each
over the search polygons near it only (:func:`near_shapes`, a box about the stretch).

The spliced polyline is free of every search polygon, and it is the shortest one that keeps
the unchanged legs; a global search (``FlyableOptions(repair="global")``) may find a shorter
one through other streets. Where the old polyline meets no grown polygon at all it *is* the
shortest (the shortest path of a larger free space that lies in a smaller one is the shortest
there too), and nothing is searched.
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["blocked_legs", "stretches", "stretch_box", "near_shapes", "kept_in", "splice"]

Float = NDArray[np.float64]
Int = NDArray[np.int64]

EXTRA_LEGS = 2
"""Legs re-searched on each side of a blocked run besides the run itself: the anchors are the
vertices this many legs away from it (so that as many unchanged vertices each side may
move)."""
DETOUR_M = 2 * 120.0
"""How much longer (m) than the stretch it replaces a stretch re-searched on a mesh of the
whole map may be: beyond, the round searches the whole route again, as where a stretch's box
holds no way (:data:`PADS_M`: a stretch searched in its last box, 120 m each way, comes at
most about that much longer). Without the cap, an anchor that the grown polygons shut in made
the search sweep the whole city to find no way (8 km, 45 000 buildings: 1.7 million nodes,
17 s) before the whole route was searched."""

PADS_M = (30.0, 120.0)
"""The margins (m) about a stretch within which it is re-searched, tried in turn: a re-searched
stretch that comes within half of the margin of the box's edge (inside the map) may have been
kept in by it, and is searched again in the next, larger box; after the last, the whole route
is searched again."""

BOX_SHAPES = 150
"""A stretch whose box holds this many search shapes or more is re-searched on a navigation
mesh of its box (built for it) instead of by the bitangent search, whose cost grows with the
square of the shapes it is given."""
SPLIT_SHAPES = 400
"""A stretch of several runs whose box (at the first margin) meets more obstacles' boxes than
this is re-searched run by run instead (:func:`stretches` without ``merge``)."""
MAX_SHAPES = 5000
"""A stretch whose box holds more search shapes than this is not re-searched locally: the
round searches the whole route."""


def blocked_legs(pts: Float, grown: NDArray[np.object_]) -> Int:
    """The legs (index ``k``: from ``pts[k]`` to ``pts[k + 1]``) that meet a grown polygon
    (shapely geometries; touching counts), sorted."""
    if pts.shape[0] < 2 or not grown.shape[0]:
        return np.zeros(0, dtype=np.int64)
    legs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
    hit = shapely.STRtree(grown).query(legs, predicate="intersects")
    return np.unique(hit[0]).astype(np.int64)


def stretches(blocked: Int, legs: int, extra: int = EXTRA_LEGS, merge: bool = True
              ) -> list[tuple[int, int]]:
    """Runs of blocked legs with up to ``extra`` legs each side, as the vertices ``(a, b)``
    the stretch is re-searched between (the start is vertex 0, the goal vertex ``legs``). An
    anchor is an end of unblocked legs only (or the start or goal), so it is outside every
    grown polygon. Runs whose stretches would overlap are one stretch (``merge``), or, without
    ``merge``, are one only where no such vertex lies between them, and neighbouring
    stretches share an anchor instead of overlapping (each stays short)."""
    if merge:
        out: list[tuple[int, int]] = []
        for k in blocked.tolist():
            a, b = max(k - extra, 0), min(k + 1 + extra, legs)
            if out and a <= out[-1][1]:
                out[-1] = (out[-1][0], b)
            else:
                out.append((a, b))
        return out
    runs: list[list[int]] = []
    for k in blocked.tolist():
        # vertices prev_end + 2 .. k - 1 would be anchors between the runs: none, one run
        if runs and k - runs[-1][1] < 3:
            runs[-1][1] = k
        else:
            runs.append([k, k])
    out = []
    for r, (first, last) in enumerate(runs):
        a = max(first - extra, 0)
        if out:
            a = max(a, out[-1][1])
        b = min(last + 1 + extra, legs)
        if r + 1 < len(runs):
            b = min(b, runs[r + 1][0] - 1)
        out.append((a, b))
    return out


def stretch_box(pts: Float, a: int, b: int, pad: float, lo: Float, hi: Float
                ) -> tuple[Float, Float]:
    """The box about the vertices ``a`` to ``b`` of ``pts``, ``pad`` m each way, within the
    map ``[lo, hi]``."""
    inner = pts[a: b + 1]
    return np.maximum(inner.min(axis=0) - pad, lo), np.minimum(inner.max(axis=0) + pad, hi)


def near_shapes(boxes: Float, reach: Float, lo: Float, hi: Float) -> Int:
    """The shapes whose box ``(n, 4)`` grown by ``reach`` ``(n,)`` (m) meets ``[lo, hi]``."""
    r = reach[:, None]
    meets = (boxes[:, :2] - r <= hi).all(axis=1) & (boxes[:, 2:] + r >= lo).all(axis=1)
    return np.flatnonzero(meets).astype(np.int64)


def kept_in(points: Float, lo: Float, hi: Float, map_lo: Float, map_hi: Float,
            pad: float) -> bool:
    """Whether a re-searched stretch's vertices come within ``pad / 2`` of a side of its box
    ``[lo, hi]`` that is inside the map (the box may have kept the stretch from a shorter
    way)."""
    near = 0.5 * pad
    inner_lo = lo > map_lo + 1e-9
    inner_hi = hi < map_hi - 1e-9
    close_lo = (points - lo < near) & inner_lo
    close_hi = (hi - points < near) & inner_hi
    return bool(close_lo.any() or close_hi.any())


def splice(pts: Float, owner: Int, pieces: list[tuple[int, int, Float, Int]]
           ) -> tuple[Float, Int]:
    """The polyline ``pts``/``owner`` with the vertices ``a`` to ``b`` of each stretch
    replaced by its re-searched points (from ``pts[a]`` to ``pts[b]``; the anchors keep their
    owners); ``pieces`` in route order, not overlapping (an anchor may be shared)."""
    out_p: list[Float] = []
    out_o: list[Int] = []
    at = 0  # next old vertex to copy
    for a, b, sub, sub_owner in pieces:
        own = np.r_[owner[a], sub_owner[1:-1], owner[b]]
        if a < at:  # an anchor shared with the stretch before: there once
            sub, own = sub[1:], own[1:]
        out_p += [pts[at:a], sub]
        out_o += [owner[at:a], own]
        at = b + 1
    out_p.append(pts[at:])
    out_o.append(owner[at:])
    return without_loops(np.vstack(out_p), np.concatenate(out_o).astype(np.int64))


def without_loops(pts: Float, owner: Int) -> tuple[Float, Int]:
    """The polyline ``pts``/``owner`` with every loop cut out: where a vertex comes again, the
    vertices after its first visit up to the second go (the route goes on from the same
    point, its legs unchanged, no longer). Neighbouring stretches share an anchor, and two
    re-searched pieces may each reach it from the same side: out and back along the same way,
    a corner turning by 180 degrees that no spiral can fly."""
    keep: list[int] = []
    seen: dict[bytes, int] = {}  # vertex -> its place in keep
    for i in range(pts.shape[0]):
        key = pts[i].tobytes()
        at = seen.get(key)
        if at is None:
            seen[key] = len(keep)
            keep.append(i)
            continue
        for j in keep[at + 1:]:
            del seen[pts[j].tobytes()]
        del keep[at + 1:]
    if len(keep) == pts.shape[0]:
        return pts, owner
    return pts[keep], owner[keep]
