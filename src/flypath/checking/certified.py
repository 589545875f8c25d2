r"""Certified segment checks: proofs over the whole cubic, not tests at N points.

**Collision** (convex-hull property with adaptive subdivision). A cubic lies inside the convex
hull of its four control points. A piece of the curve is *cleared* of an obstacle when that hull
is disjoint from it:

* rectangle: the separating-axis test over the rectangle's two axes and the normals of the six
  segments between control points (a superset of the hull's edges, so the test is exact for the
  hull); with a safety margin ``m``, a hull apart from the rectangle must also be farther than
  ``m`` from it (the smallest distance between a control point and the rectangle, or between a
  corner and a control-point segment: exact for disjoint convex sets);
* convex polygon piece (polygon footprints are unions of them): the same, with the piece's edge
  normals as the other axes and its vertices and edges in the distance;
* circle: the distance from the centre to the hull, i.e. 0 when the centre lies in one of the
  four control-point triangles, else the smallest distance to the six control-point segments,
  must exceed the radius (plus the margin);
* map: the piece is inside the (convex) map when its four control points are.

A piece that is not cleared is split in two (de Casteljau) and both halves are examined. The
end points of every piece lie on the curve, so one inside an obstacle (or outside the map) is a
real collision. Subdivision stops, and the segment is **rejected**, when a piece still touching an
obstacle has a control polygon smaller than ``tolerance`` (its diameter): the curve then passes
within ``tolerance`` of that obstacle. Hence: *an accepted segment never touches an obstacle or
leaves the map; a free segment is rejected only if it passes within ``tolerance`` of an obstacle
or of the map border* (or, never seen in practice, if more than ``_STACK`` pieces are pending).

**Curvature** (interval bound with subdivision). On a piece, with hodograph control points
``H_i = 3 (P_{i+1} - P_i)`` and ``G_j = 2 (H_{j+1} - H_j)`` for ``B''``, the cross product
``B' x B''`` is a degree-3 polynomial with Bernstein coefficients

.. math:: c_k = \sum_{i + j = k} \frac{\binom{2}{i}\binom{1}{j}}{\binom{3}{k}} H_i \times G_j,

so :math:`|B' \times B''| \le \max_k |c_k|`, and
:math:`|B'| \ge d(0, \mathrm{conv}(H_0, H_1, H_2))`. Their ratio :math:`\max|c_k| / d^3` bounds
:math:`\kappa` on the piece from above (curvature does not depend on the parametrisation, so each
piece uses its own control points). A piece whose bound is
``<= kappa_max`` is proven; otherwise the exact curvature at its midpoint and ends is computed: if
one exceeds ``kappa_max`` the segment is rejected (a real violation); if one is within a relative
``1e-3`` of it, or the piece is at depth 30, it is rejected as undecidable (near the limit or a
cusp). So *an accepted segment has* :math:`\kappa \le \kappa_{max}` *everywhere; a compliant
segment is rejected only if its curvature comes within 0.1 % of the limit* (or it has a
near-cusp).

Both loops are plain Python over floats (:mod:`flypath.checking._certified_impl`), compiled by
:func:`flypath._jit.kernel` when numba is installed and run as Python otherwise (the same code
either way, much slower without numba). With ``kappa_max = inf`` only the collision part runs
(for straight-edge planners).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from flypath._jit import HAVE_NUMBA
from flypath.checking import _certified_impl as _impl
from flypath.checking import _kernels
from flypath.spatial import grid as _grid

__all__ = ["certified_check", "curvature_bound", "get_kernel", "pieces_flag", "KAPPA_RTOL",
           "MAX_DEPTH", "HAVE_NUMBA"]

KAPPA_RTOL = _impl.KAPPA_RTOL
MAX_DEPTH = _impl.MAX_DEPTH
assert (_impl.OK, _impl.OUT_OF_MAP, _impl.COLLISION, _impl.CURVATURE) == (
    _kernels.OK, _kernels.OUT_OF_MAP, _kernels.COLLISION, _kernels.CURVATURE)

certified_check: Any = _impl.certified_check
"""``certified_check(ctrl, bounds, obs, geo, gidx, kappa_max, tol2, pieces) -> int``: reason code
(0 ok, 1 out of map, 2 collision, 3 curvature); ``obs`` the obstacle rows and ``geo``, ``gidx`` the
grid index (:mod:`flypath.spatial.grid`); ``tol2`` is the squared tolerance (m²); ``pieces``
:func:`pieces_flag` of ``obs`` (``None`` where there are no polygon pieces: their tests are then
not compiled)."""


pieces_flag = _grid.pieces_flag
"""The ``pieces`` argument of :func:`certified_check`: ``pieces_flag(obs[3])`` for the obstacle
rows ``obs`` (:func:`flypath.spatial.grid.pieces_flag`)."""


@functools.cache
def _warm(pieces: bool | None) -> None:
    obs = (np.array([[1.0, 2.0, 2.0, 3.0]]), np.array([[0.0, 3.0, 0.25]]),
           np.array([[3.0, 3.0], [4.0, 3.0], [3.5, 4.0]]), np.array([0, 3], dtype=np.int64),
           0.1)
    certified_check(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, 1.0]]),
                    np.array([-1.0, -1.0, 5.0, 5.0]), obs, np.zeros(4),
                    np.array([0, 0, 3, 1, 0, 0], dtype=np.int64), 0.5, 1e-6, pieces)


def get_kernel(backend: str = "auto", pieces: bool | None = True) -> Any:
    """The certified check for ``backend``: ``auto``/``numba`` compiled, ``numpy`` the outer
    loops run as plain Python (``py_func``; the name matches the sampled check's backends).
    ``pieces`` as the kernel will be called (:func:`pieces_flag`): the variant loaded."""
    if backend == "numpy":
        return certified_check.py_func
    if backend in ("auto", "numba"):
        if HAVE_NUMBA:
            _warm(pieces)
            return certified_check
        if backend == "numba":
            raise ImportError("backend 'numba' asked for but numba is not installed")
        return certified_check
    raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")


def curvature_bound(ctrl: np.ndarray) -> float:
    """Upper bound of the curvature over one cubic ``(4, 2)`` from a single interval bound
    (no subdivision; ``inf`` where the speed may vanish)."""
    return float(_impl._kappa_bound(np.ascontiguousarray(ctrl, dtype=float)))
