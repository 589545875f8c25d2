r"""Cubic Bézier segments: evaluation, derivatives, curvature, arc length, split, continuation.

Conventions
-----------
A segment is a ``(4, 2)`` array of control points ``P0..P3`` (rows are points, columns x, y).
A batch of segments is ``(m, 4, 2)``; parameters are ``(k,)`` in ``[0, 1]``. Every function
accepts any leading batch shape ``(..., 4, 2)`` and returns ``(..., k, 2)`` for points or
``(..., k)`` for scalars, so a single segment and a batch use the same code.

The cubic (paper Eq. 9) is

.. math::  B(t) = (1-t)^3 P_0 + 3t(1-t)^2 P_1 + 3t^2(1-t) P_2 + t^3 P_3,

with derivatives

.. math::  B'(t) = 3[(1-t)^2 (P_1-P_0) + 2t(1-t)(P_2-P_1) + t^2 (P_3-P_2)],
.. math::  B''(t) = 6[(1-t)(P_2 - 2P_1 + P_0) + t(P_3 - 2P_2 + P_1)],

and curvature (paper Eq. 13)

.. math::  \kappa(t) = \frac{x'y'' - y'x''}{(x'^2 + y'^2)^{3/2}}.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "bernstein_matrix",
    "evaluate",
    "derivative",
    "curvature",
    "sharpness",
    "max_sharpness",
    "arc_length",
    "split",
    "straight",
    "c1_continuation",
    "c2_continuation",
    "hodograph",
    "c2_recurrence_matrix",
]

FloatArray = NDArray[np.float64]

# Power-basis -> control-point matrices: B^(r)(t) = T_r(t) @ M_r @ P.
_M0 = np.array([[1, 0, 0, 0], [-3, 3, 0, 0], [3, -6, 3, 0], [-1, 3, -3, 1]], dtype=float)


def bernstein_matrix(t: ArrayLike, order: int = 0) -> FloatArray:
    """Matrix ``(k, 4)`` mapping control points to the ``order``-th derivative at ``t``.

    ``bernstein_matrix(t, r) @ P`` equals ``derivative(P, t, r)`` for one segment ``P``; planners
    precompute it once for their sample parameters so a check is a single matrix product.

    Parameters
    ----------
    t : array_like, shape (k,)
        Curve parameters.
    order : {0, 1, 2, 3}
        Derivative order (0 = position).

    Examples
    --------
    >>> bernstein_matrix([0.0, 1.0])
    array([[1., 0., 0., 0.],
           [0., 0., 0., 1.]])
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if order not in (0, 1, 2, 3):
        raise ValueError(f"derivative order must be 0, 1, 2 or 3, got {order!r}")
    powers = np.zeros((t.size, 4))
    # d^r/dt^r t^j = j!/(j-r)! t^(j-r)
    for j in range(order, 4):
        coef = float(np.prod(np.arange(j - order + 1, j + 1))) if order else 1.0
        powers[:, j] = coef * t ** (j - order)
    return powers @ _M0


def _as_ctrl(ctrl: ArrayLike) -> FloatArray:
    p = np.asarray(ctrl, dtype=float)
    if p.shape[-2:] != (4, 2):
        raise ValueError(f"control points must have shape (..., 4, 2), got {p.shape}")
    return p


def derivative(ctrl: ArrayLike, t: ArrayLike, order: int = 1) -> FloatArray:
    """The ``order``-th derivative ``B^(order)(t)``, shape ``(..., k, 2)``.

    ``order=0`` is the position (same as :func:`evaluate`).
    """
    p = _as_ctrl(ctrl)
    m = bernstein_matrix(t, order)
    return np.einsum("kj,...jd->...kd", m, p)


def evaluate(ctrl: ArrayLike, t: ArrayLike) -> FloatArray:
    """Points ``B(t)`` (paper Eq. 9), shape ``(..., k, 2)``.

    Examples
    --------
    >>> P = [[0, 0], [1, 0], [2, 0], [3, 0]]
    >>> evaluate(P, [0.5])
    array([[1.5, 0. ]])
    """
    return derivative(ctrl, t, 0)


def curvature(ctrl: ArrayLike, t: ArrayLike, signed: bool = False) -> FloatArray:
    r"""Curvature :math:`\kappa(t) = (x'y'' - y'x'') / (x'^2+y'^2)^{3/2}` (paper Eq. 13).

    Shape ``(..., k)``. Unsigned (absolute value) by default. Where the speed ``|B'(t)|`` is
    zero the curvature is undefined and returned as ``inf`` (a cusp is never flyable).
    """
    d1 = derivative(ctrl, t, 1)
    d2 = derivative(ctrl, t, 2)
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    speed2 = d1[..., 0] ** 2 + d1[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        k = cross / speed2**1.5
    k = np.where(speed2 > 0.0, k, np.inf)
    return k if signed else np.abs(k)


def sharpness(ctrl: ArrayLike, t: ArrayLike, signed: bool = False) -> FloatArray:
    r"""Rate of change of curvature along the arc, :math:`d\kappa/ds` (1/m²), shape ``(..., k)``.

    With :math:`c = B' \times B''` and :math:`q = |B'|^2`,
    :math:`d\kappa/dt = (B' \times B''') / q^{3/2} - 3 c (B' \cdot B'') / q^{5/2}` and
    :math:`d\kappa/ds = (d\kappa/dt) / \sqrt q`. Unsigned by default; ``inf`` where the speed
    is zero.

    >>> r = 2.0; c = 4.0 / 3.0 * (2 ** 0.5 - 1)  # a quarter circle: near-constant curvature
    >>> bool(abs(sharpness([[r, 0], [r, c * r], [c * r, r], [0, r]], [0.5])[0]) < 0.02)
    True
    """
    return sharpness_on(ctrl, tuple(bernstein_matrix(t, r) for r in (1, 2, 3)), signed)


def sharpness_on(ctrl: ArrayLike, mats: tuple[FloatArray, ...], signed: bool = False
                 ) -> FloatArray:
    """:func:`sharpness` at the parameters of ``mats``: their ``bernstein_matrix(t, r)`` for
    ``r`` = 1, 2, 3, made once for parameters sampled again and again."""
    p = _as_ctrl(ctrl)
    d1, d2, d3 = (m @ p for m in mats)
    c12 = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    c13 = d1[..., 0] * d3[..., 1] - d1[..., 1] * d3[..., 0]
    dot = d1[..., 0] * d2[..., 0] + d1[..., 1] * d2[..., 1]
    q = d1[..., 0] ** 2 + d1[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        k_s = (c13 / q**1.5 - 3.0 * c12 * dot / q**2.5) / np.sqrt(q)
    k_s = np.where(q > 0.0, k_s, np.inf)
    return k_s if signed else np.abs(k_s)


def max_sharpness(ctrl: ArrayLike, samples: int = 257) -> FloatArray:
    """The largest :func:`sharpness` of each segment ``(...,)``: on ``samples`` parameters,
    refined on as many around the largest (a cubic's curvature rate is smooth wherever its
    speed is not near zero; ``inf`` at a cusp)."""
    p = _as_ctrl(ctrl)
    t = np.linspace(0.0, 1.0, samples)
    k = sharpness(p, t)
    i = np.argmax(k, axis=-1)
    lo = t[np.maximum(i - 1, 0)]
    hi = t[np.minimum(i + 1, samples - 1)]
    u = (lo[..., None] + (hi - lo)[..., None] * np.linspace(0.0, 1.0, samples))[..., None]
    a, b, c = p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 1, :], p[..., 3, :] - p[..., 2, :]
    a, b, c = a[..., None, :], b[..., None, :], c[..., None, :]
    d1 = 3.0 * ((1 - u) ** 2 * a + 2.0 * u * (1 - u) * b + u**2 * c)
    d2 = 6.0 * ((1 - u) * (b - a) + u * (c - b))
    d3 = 6.0 * (c - 2.0 * b + a) + 0.0 * u
    c12 = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    c13 = d1[..., 0] * d3[..., 1] - d1[..., 1] * d3[..., 0]
    dot = (d1 * d2).sum(axis=-1)
    q = (d1**2).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k_f = np.abs((c13 / q**1.5 - 3.0 * c12 * dot / q**2.5) / np.sqrt(q))
    k_f = np.where(q > 0.0, k_f, np.inf)
    return np.maximum(k.max(axis=-1), k_f.max(axis=-1))


# 16-point Gauss-Legendre rule on [0, 1]; exact for polynomials of degree <= 31.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_T = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


def arc_length(ctrl: ArrayLike, pieces: int = 8) -> FloatArray:
    r"""Arc length :math:`\int_0^1 |B'(t)|\,dt`, shape ``(...)``.

    Composite 16-point Gauss-Legendre quadrature over ``pieces`` equal parameter intervals;
    exact for straight cubics at 1/3, 2/3. The relative error stays below 1e-12 while the
    slowest speed on the segment is at least a fifth of the fastest; near a cusp the speed
    ``|B'|`` is not smooth and convergence slows (errors up to 2e-4 seen with the default 8
    pieces on random segments), so pass more ``pieces`` for such segments.
    """
    p = _as_ctrl(ctrl)
    edges = np.linspace(0.0, 1.0, pieces + 1)
    h = 1.0 / pieces
    t = (edges[:-1, None] + h * _GL_T[None, :]).ravel()
    w = np.tile(_GL_W * h, pieces)
    d1 = derivative(p, t, 1)
    speed = np.hypot(d1[..., 0], d1[..., 1])
    return speed @ w


def split(ctrl: ArrayLike, t: float = 0.5) -> tuple[FloatArray, FloatArray]:
    """De Casteljau split at ``t``: two segments that together trace the original.

    Returns ``(left, right)``, each shaped like ``ctrl``; ``left`` covers ``[0, t]`` and
    ``right`` covers ``[t, 1]`` of the original parameter.
    """
    p = _as_ctrl(ctrl)
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"split parameter must lie in [0, 1], got {t!r}")
    p0, p1, p2, p3 = p[..., 0, :], p[..., 1, :], p[..., 2, :], p[..., 3, :]
    a = p0 + t * (p1 - p0)
    b = p1 + t * (p2 - p1)
    c = p2 + t * (p3 - p2)
    d = a + t * (b - a)
    e = b + t * (c - b)
    f = d + t * (e - d)
    left = np.stack([p0, a, d, f], axis=-2)
    right = np.stack([f, e, c, p3], axis=-2)
    return left, right


def straight(p0: ArrayLike, p3: ArrayLike) -> FloatArray:
    """The straight cubic from ``p0`` to ``p3`` (inner control points at 1/3 and 2/3).

    Accepts batches: ``p0``, ``p3`` shaped ``(..., 2)`` give ``(..., 4, 2)``.
    """
    a = np.asarray(p0, dtype=float)
    b = np.asarray(p3, dtype=float)
    return np.stack([a, a + (b - a) / 3.0, a + 2.0 * (b - a) / 3.0, b], axis=-2)


def c1_continuation(prev: ArrayLike) -> FloatArray:
    """``Q1 = 2 P3 - P2``: the child's first inner control point for C1 continuity.

    With ``Q0 = P3`` this gives ``B2'(0) = 3(Q1 - Q0) = 3(P3 - P2) = B1'(1)``.
    ``prev`` is the parent segment ``(..., 4, 2)``; returns ``(..., 2)``.
    """
    p = _as_ctrl(prev)
    return 2.0 * p[..., 3, :] - p[..., 2, :]


def c2_continuation(
    prev: ArrayLike, formula: Literal["corrected", "paper"] = "corrected"
) -> FloatArray:
    """The child's second inner control point ``Q2`` for C2 continuity.

    ``B1''(1) = 6(P3 - 2P2 + P1)`` and ``B2''(0) = 6(Q2 - 2Q1 + Q0)``; with ``Q0 = P3`` and
    ``Q1 = 2P3 - P2`` equality gives ``Q2 = P1 - 4 P2 + 4 P3`` (``formula="corrected"``).
    The paper prints ``Q2 = P1 - 5 P2 + 5 P3`` (``formula="paper"``, kept to reproduce it),
    which leaves a second-derivative jump of ``6 (P3 - P2)``.
    """
    p = _as_ctrl(prev)
    p1, p2, p3 = p[..., 1, :], p[..., 2, :], p[..., 3, :]
    if formula == "corrected":
        return p1 - 4.0 * p2 + 4.0 * p3
    if formula == "paper":
        return p1 - 5.0 * p2 + 5.0 * p3
    raise ValueError(f"c2 formula must be 'corrected' or 'paper', got {formula!r}")


def hodograph(ctrl: ArrayLike) -> FloatArray:
    """Control points ``(..., 3, 2)`` of the quadratic ``B'(t)``: ``3 (P_{i+1} - P_i)``."""
    p = _as_ctrl(ctrl)
    return 3.0 * np.diff(p, axis=-2)


def c2_recurrence_matrix(formula: Literal["corrected", "paper"] = "corrected") -> FloatArray:
    """The linear map of control legs along a C2 chain, ``(2, 2)``.

    With legs ``a = P3 - P2`` and ``b = P2 - P1`` of a parent and chord ``D = Q3 - Q0`` of the
    child, the C1/C2 rules give the child's legs

    * corrected: ``b' = 2a - b``, ``a' = D - 3a + b``;
    * paper:     ``b' = 3a - b``, ``a' = D - 4a + b``,

    i.e. ``[a', b'] = M [a, b] + [D, 0]`` with ``M`` returned here. Its spectral radius,
    ``2 + sqrt(3) ~ 3.73`` (corrected) or ``(5 + sqrt(21)) / 2 ~ 4.79`` (paper), is the factor by
    which the legs grow per generation whatever the free end points do: the paper's C2 tree
    is an unstable recurrence.
    """
    if formula == "corrected":
        return np.array([[-3.0, 1.0], [2.0, -1.0]])
    if formula == "paper":
        return np.array([[-4.0, 1.0], [3.0, -1.0]])
    raise ValueError(f"c2 formula must be 'corrected' or 'paper', got {formula!r}")
