r"""Bézier curves of any degree in any dimension, and polynomials in Bernstein form.

A curve of degree ``n`` is ``(..., n + 1, d)`` control points :math:`P_i`,
:math:`B(t) = \sum_i \binom{n}{i} t^i (1 - t)^{n - i} P_i`; a polynomial is the same with
``d = 1`` dropped (``(..., n + 1)`` coefficients). Everything is vectorised over the leading
axes. The cubics of :mod:`flypath.geometry.bezier` are the case ``n = 3, d = 2``; these are for
the 3-D curves (:mod:`flypath.bezier3d`), whose certified bounds rest on two facts:

* a polynomial lies within the least and the largest of its Bernstein coefficients on
  ``[0, 1]`` (they converge to its values as the interval is halved, :func:`split`), and a
  curve within the convex hull of its control points;
* the product of two polynomials of degrees ``m`` and ``n`` has the Bernstein coefficients
  :math:`c_k = \sum_{i + j = k} \binom{m}{i}\binom{n}{j} / \binom{m + n}{k}\, a_i b_j`
  (:func:`product`), and so have their cross and dot products for vectors.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["evaluate", "evaluate_each", "hodograph", "split", "split_at", "elevate", "product",
           "cross", "dot", "bounds"]

FloatArray = NDArray[np.float64]


def _ctrl(ctrl: ArrayLike) -> FloatArray:
    p = np.asarray(ctrl, dtype=float)
    if p.ndim < 2 or p.shape[-2] < 1:
        raise ValueError(f"control points must have shape (..., n + 1, d), got {p.shape}")
    return p


@functools.cache
def _binomials(n: int) -> FloatArray:
    return np.array([comb(n, i) for i in range(n + 1)], dtype=float)


def evaluate(ctrl: ArrayLike, t: ArrayLike) -> FloatArray:
    """Points ``(..., k, d)`` of the curves ``ctrl`` ``(..., n + 1, d)`` at the ``k``
    parameters ``t``."""
    p = _ctrl(ctrl)
    n = p.shape[-2] - 1
    t = np.atleast_1d(np.asarray(t, dtype=float))
    i = np.arange(n + 1)
    basis = _binomials(n) * t[:, None] ** i * (1.0 - t[:, None]) ** (n - i)
    return np.einsum("ki,...id->...kd", basis, p)


def evaluate_each(ctrl: ArrayLike, t: ArrayLike) -> FloatArray:
    """Points ``(k, m, d)`` of each curve ``ctrl[i]`` ``(k, n + 1, d)`` at its own ``m``
    parameters ``t[i]`` ``(k, m)``."""
    p = _ctrl(ctrl)
    n = p.shape[-2] - 1
    t = np.asarray(t, dtype=float)[..., None]
    i = np.arange(n + 1)
    basis = _binomials(n) * t**i * (1.0 - t) ** (n - i)
    return np.einsum("kmi,kid->kmd", basis, p)


def hodograph(ctrl: ArrayLike) -> FloatArray:
    """Control points ``(..., n, d)`` of the derivative ``B'``: ``n (P_{i+1} - P_i)``."""
    p = _ctrl(ctrl)
    return (p.shape[-2] - 1) * np.diff(p, axis=-2)


def split(ctrl: ArrayLike, t: float = 0.5) -> tuple[FloatArray, FloatArray]:
    """De Casteljau at ``t``: the curves over ``[0, t]`` and ``[t, 1]`` of ``ctrl``."""
    p = _ctrl(ctrl)
    n = p.shape[-2] - 1
    left, right = [p[..., 0, :]], [p[..., n, :]]
    row = p
    for _ in range(n):
        row = row[..., :-1, :] + t * (row[..., 1:, :] - row[..., :-1, :])
        left.append(row[..., 0, :])
        right.append(row[..., -1, :])
    return np.stack(left, axis=-2), np.stack(right[::-1], axis=-2)


def split_at(ctrl: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The pieces of the curves ``ctrl`` ``(k, n + 1, d)`` over their parameters ``[a, b]``
    (one interval per curve, ``0 <= a < b <= 1``)."""
    p = _ctrl(ctrl)
    a = np.asarray(a, dtype=float)[:, None, None]
    b = np.asarray(b, dtype=float)[:, None, None]
    n = p.shape[-2] - 1
    # the curve from a on (the right part of a split at a), then its part up to (b - a)/(1 - a)
    rows, right = p, [p[:, n]]
    for _ in range(n):
        rows = rows[:, :-1] + a * (rows[:, 1:] - rows[:, :-1])
        right.append(rows[:, -1])
    tail = np.stack(right[::-1], axis=-2)
    u = (b - a) / (1.0 - a)
    rows, left = tail, [tail[:, 0]]
    for _ in range(n):
        rows = rows[:, :-1] + u * (rows[:, 1:] - rows[:, :-1])
        left.append(rows[:, 0])
    return np.stack(left, axis=-2)


def elevate(ctrl: ArrayLike, degree: int) -> FloatArray:
    """The same curves with ``degree + 1`` control points (``degree`` at least theirs)."""
    p = _ctrl(ctrl)
    n = p.shape[-2] - 1
    if degree < n:
        raise ValueError(f"cannot lower a curve of degree {n} to {degree}")
    for m in range(n, degree):
        i = (np.arange(1, m + 1) / (m + 1))[:, None]
        inner = i * p[..., :-1, :] + (1.0 - i) * p[..., 1:, :]
        p = np.concatenate([p[..., :1, :], inner, p[..., -1:, :]], axis=-2)
    return p


@functools.cache
def _weights(m: int, n: int) -> FloatArray:
    """``w[i, j, k]``: the share of ``a_i b_j`` in the product's coefficient ``k = i + j``."""
    w = np.zeros((m + 1, n + 1, m + n + 1))
    for i in range(m + 1):
        for j in range(n + 1):
            w[i, j, i + j] = comb(m, i) * comb(n, j) / comb(m + n, i + j)
    return w


def _pairwise(a: FloatArray, b: FloatArray, op: Callable[[FloatArray, FloatArray], FloatArray]
              ) -> FloatArray:
    w = _weights(a.shape[-2] - 1, b.shape[-2] - 1)
    pairs = op(a[..., :, None, :], b[..., None, :, :])
    return np.einsum("...ijd,ijk->...kd", pairs, w)


def product(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Bernstein coefficients ``(..., m + n + 1)`` of the product of the polynomials ``a``
    ``(..., m + 1)`` and ``b`` ``(..., n + 1)``."""
    a, b = np.asarray(a, dtype=float)[..., None], np.asarray(b, dtype=float)[..., None]
    return _pairwise(a, b, np.multiply)[..., 0]


def cross(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Control points ``(..., m + n + 1, 3)`` of ``A(t) x B(t)`` for the 3-D curves ``a``
    (degree ``m``) and ``b`` (degree ``n``)."""
    return _pairwise(_ctrl(a), _ctrl(b), lambda x, y: np.cross(x, y))


def dot(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Bernstein coefficients ``(..., m + n + 1)`` of ``A(t) . B(t)``."""
    return _pairwise(_ctrl(a), _ctrl(b), lambda x, y: (x * y).sum(-1, keepdims=True))[..., 0]


def bounds(coef: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The least and the largest Bernstein coefficient of each polynomial ``(..., n + 1)``:
    bounds of its values on ``[0, 1]``."""
    c = np.asarray(coef, dtype=float)
    return c.min(axis=-1), c.max(axis=-1)
