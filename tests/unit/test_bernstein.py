"""Bézier curves of any degree (flypath.geometry.bernstein) against the cubics of
flypath.geometry.bezier and against pointwise arithmetic: evaluation, hodograph, splits,
degree elevation, products and their bounds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from flypath.geometry import bernstein, bezier

coords = st.floats(-100.0, 100.0, allow_nan=False)
T = np.linspace(0.0, 1.0, 33)


def curves(degree: int, dim: int, count: int = 3) -> st.SearchStrategy[np.ndarray]:
    return arrays(np.float64, (count, degree + 1, dim), elements=coords)


@settings(max_examples=40)
@given(c=curves(3, 2))
def test_a_cubic_is_the_cubic_of_bezier(c: np.ndarray) -> None:
    assert np.allclose(bernstein.evaluate(c, T), bezier.evaluate(c, T), atol=1e-9)
    assert np.allclose(bernstein.evaluate(bernstein.hodograph(c), T),
                       bezier.derivative(c, T, 1), atol=1e-9)
    for a, b in zip(bernstein.split(c, 0.3), bezier.split(c, 0.3), strict=True):
        assert np.allclose(a, b, atol=1e-12)


@settings(max_examples=40)
@given(c=curves(5, 3), a=st.floats(0.0, 0.9), w=st.floats(0.01, 1.0), up=st.integers(5, 8))
def test_pieces_and_raised_curves_trace_the_same_points(c: np.ndarray, a: float, w: float,
                                                        up: int) -> None:
    b = min(1.0, a + w)
    piece = bernstein.split_at(c, np.full(3, a), np.full(3, b))
    assert np.allclose(bernstein.evaluate(piece, T), bernstein.evaluate(c, a + (b - a) * T),
                       atol=1e-8)
    raised = bernstein.elevate(c, up)
    assert raised.shape == (3, up + 1, 3)
    assert np.allclose(bernstein.evaluate(raised, T), bernstein.evaluate(c, T), atol=1e-8)


@settings(max_examples=40)
@given(a=curves(4, 3), b=curves(3, 3))
def test_products_are_pointwise_and_bounded_by_their_coefficients(a: np.ndarray,
                                                                  b: np.ndarray) -> None:
    pa, pb = bernstein.evaluate(a, T), bernstein.evaluate(b, T)
    cross = bernstein.cross(a, b)
    assert cross.shape == (3, 8, 3)
    assert np.allclose(bernstein.evaluate(cross, T), np.cross(pa, pb), atol=1e-6)
    dot = bernstein.dot(a, b)
    assert np.allclose(bernstein.evaluate(dot[..., None], T)[..., 0], (pa * pb).sum(-1),
                       atol=1e-6)
    prod = bernstein.product(a[..., 0], b[..., 0])
    values = pa[..., 0] * pb[..., 0]
    assert np.allclose(bernstein.evaluate(prod[..., None], T)[..., 0], values, atol=1e-6)
    lo, hi = bernstein.bounds(prod)
    assert (values >= lo[:, None] - 1e-6).all() and (values <= hi[:, None] + 1e-6).all()


def test_a_curve_cannot_be_lowered_and_needs_control_points() -> None:
    with pytest.raises(ValueError, match="cannot lower"):
        bernstein.elevate(np.zeros((1, 6, 3)), 3)
    with pytest.raises(ValueError, match="control points"):
        bernstein.evaluate(np.zeros(3), T)
