"""Inner loops of the sampled segment check, compiled with numba when it is installed.

Both backends implement the same function with the same floating-point tests, so they give the
same answers; the numpy one is the reference and the fallback.

``check_segment(ctrl, basis, bounds, obs, geo, gidx, kappa_max2) -> int``

- ``ctrl`` ``(4, 2)`` control points;
- ``basis`` ``(3k, 4)``: rows ``0..k-1`` position, ``k..2k-1`` first and ``2k..3k-1`` second
  derivative Bernstein rows at the ``k`` sample parameters;
- ``bounds`` ``(4,)``: ``xmin, ymin, xmax, ymax``;
- ``obs``: the obstacle rows (rectangles, circles, convex pieces and the margin; layout in
  :mod:`flypath.spatial.grid`): a sample collides in an obstacle or within the margin of one;
- ``geo``, ``gidx``: the grid index (:mod:`flypath.spatial.grid`); the compiled kernel
  tests each sample point only against the obstacles registered in its own cell, the numpy
  reference ignores it and tests all of them;
- ``kappa_max2``: ``kappa_max**2``; curvature passes when ``cross**2 <= kappa_max2 * speed2**3``
  and the speed is not zero.

Returns a reason code: 0 free and within curvature, 1 a sample leaves the map, 2 a sample is in
an obstacle, 3 curvature above the limit (or a cusp) at a sample. Codes are checked in that
order: a segment that leaves the map is reported as 1 even if it also collides.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

from flypath._jit import HAVE_NUMBA, kernel
from flypath.checking import _reference
from flypath.spatial import grid as _grid

OK, OUT_OF_MAP, COLLISION, CURVATURE = 0, 1, 2, 3
REASONS = {OUT_OF_MAP: "out_of_map", COLLISION: "collision", CURVATURE: "curvature"}


def check_segment_numpy(
    ctrl: NDArray[np.float64],
    basis: NDArray[np.float64],
    bounds: NDArray[np.float64],
    obs: tuple,  # type: ignore[type-arg]
    geo: NDArray[np.float64],
    gidx: NDArray[np.int64],
    kappa_max2: float,
) -> int:
    k = basis.shape[0] // 3
    v = basis @ ctrl  # (3k, 2)
    p = v[:k]
    x = p[:, 0]
    y = p[:, 1]
    if (
        (x < bounds[0]).any()
        or (x > bounds[2]).any()
        or (y < bounds[1]).any()
        or (y > bounds[3]).any()
    ):
        return OUT_OF_MAP
    if _reference.points_hit(p, obs).any():
        return COLLISION
    d1 = v[k : 2 * k]
    d2 = v[2 * k :]
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    s2 = d1[:, 0] * d1[:, 0] + d1[:, 1] * d1[:, 1]
    if (s2 <= 0.0).any() or (cross * cross > kappa_max2 * (s2 * s2 * s2)).any():
        return CURVATURE
    return OK


@kernel
def check_segment_numba(ctrl, basis, bounds, obs, geo, gidx, kappa_max2):  # type: ignore[no-untyped-def]
    """The compiled check: each sample point is tested against the obstacles of its own grid
    cell (an obstacle containing it is registered there), or against all of them with the
    *no index* value."""
    k = basis.shape[0] // 3
    xs = np.empty(k)
    ys = np.empty(k)
    for i in range(k):
        x = (basis[i, 0] * ctrl[0, 0] + basis[i, 1] * ctrl[1, 0]
             + basis[i, 2] * ctrl[2, 0] + basis[i, 3] * ctrl[3, 0])
        y = (basis[i, 0] * ctrl[0, 1] + basis[i, 1] * ctrl[1, 1]
             + basis[i, 2] * ctrl[2, 1] + basis[i, 3] * ctrl[3, 1])
        if x < bounds[0] or x > bounds[2] or y < bounds[1] or y > bounds[3]:
            return OUT_OF_MAP
        xs[i] = x
        ys[i] = y
    for i in range(k):
        if _grid.point_hits(xs[i], ys[i], obs, geo, gidx, True):  # every kind compiled
            return COLLISION
    for i in range(k):
        a = k + i
        b = 2 * k + i
        d1x = (basis[a, 0] * ctrl[0, 0] + basis[a, 1] * ctrl[1, 0]
               + basis[a, 2] * ctrl[2, 0] + basis[a, 3] * ctrl[3, 0])
        d1y = (basis[a, 0] * ctrl[0, 1] + basis[a, 1] * ctrl[1, 1]
               + basis[a, 2] * ctrl[2, 1] + basis[a, 3] * ctrl[3, 1])
        d2x = (basis[b, 0] * ctrl[0, 0] + basis[b, 1] * ctrl[1, 0]
               + basis[b, 2] * ctrl[2, 0] + basis[b, 3] * ctrl[3, 0])
        d2y = (basis[b, 0] * ctrl[0, 1] + basis[b, 1] * ctrl[1, 1]
               + basis[b, 2] * ctrl[2, 1] + basis[b, 3] * ctrl[3, 1])
        cross = d1x * d2y - d1y * d2x
        s2 = d1x * d1x + d1y * d1y
        if s2 <= 0.0 or cross * cross > kappa_max2 * (s2 * s2 * s2):
            return CURVATURE
    return OK


@functools.cache
def _warm_numba() -> None:
    """Load (or compile, on the first run ever) the numba kernel once per process, so that
    planning times do not include it."""
    check_segment_numba(np.zeros((4, 2)), np.zeros((3, 4)), np.zeros(4), _grid.no_obstacles(),
                        np.zeros(4), np.zeros(6, dtype=np.int64), 1.0)


def get_kernel(backend: str = "auto"):  # type: ignore[no-untyped-def]
    """The check function for ``backend`` in ``{"auto", "numba", "numpy"}``."""
    if backend == "numpy":
        return check_segment_numpy
    if backend in ("auto", "numba"):
        if HAVE_NUMBA:
            _warm_numba()
            return check_segment_numba
        if backend == "numba":
            raise ImportError("backend 'numba' asked for but numba is not installed "
                              "(pip install numba)")
        return check_segment_numpy
    raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")
