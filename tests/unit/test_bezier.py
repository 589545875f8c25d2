"""Unit tests for :mod:`flypath.geometry.bezier` on chosen inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flypath.geometry import bezier as bz

# A parabola y = x^2 on x in [-1, 1], written as the degree elevation of the quadratic
# (-1, 1), (0, -1), (1, 1): B(t) = (2t - 1, (2t - 1)^2), so B' = (2, 4(2t-1)), B'' = (0, 8).
PARABOLA = np.array([[-1.0, 1.0], [-1.0 / 3.0, -1.0 / 3.0], [1.0 / 3.0, -1.0 / 3.0], [1.0, 1.0]])

# The standard cubic approximation of a unit quarter circle.
K_CIRCLE = 4.0 / 3.0 * (math.sqrt(2.0) - 1.0)
QUARTER = np.array([[1.0, 0.0], [1.0, K_CIRCLE], [K_CIRCLE, 1.0], [0.0, 1.0]])


def _random_segments(seed: int, n: int, scale: float = 50.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-scale, scale, size=(n, 4, 2))


def _bernstein_eval(p: np.ndarray, t: float) -> np.ndarray:
    """Paper Eq. 9 written out term by term (independent of the library's matrices)."""
    s = 1.0 - t
    return s**3 * p[0] + 3 * t * s**2 * p[1] + 3 * t**2 * s * p[2] + t**3 * p[3]


# --------------------------------------------------------------------------- evaluation


def test_evaluate_endpoints_and_midpoint() -> None:
    p = np.array([[0.0, 0.0], [1.0, 3.0], [4.0, 3.0], [5.0, -1.0]])
    pts = bz.evaluate(p, [0.0, 1.0, 0.5])
    assert pts.shape == (3, 2)
    np.testing.assert_array_equal(pts[0], p[0])
    np.testing.assert_array_equal(pts[1], p[3])
    # B(1/2) = (P0 + 3 P1 + 3 P2 + P3) / 8
    np.testing.assert_allclose(
        pts[2], (p[0] + 3 * p[1] + 3 * p[2] + p[3]) / 8.0, rtol=0, atol=1e-14
    )
    np.testing.assert_allclose(pts[2], [2.5, 2.125], rtol=0, atol=1e-14)


def test_evaluate_matches_bernstein_formula() -> None:
    for p in _random_segments(1, 5):
        t = np.linspace(0.0, 1.0, 11)
        got = bz.evaluate(p, t)
        want = np.array([_bernstein_eval(p, ti) for ti in t])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-11)


def test_evaluate_parabola_points() -> None:
    t = np.linspace(0.0, 1.0, 9)
    pts = bz.evaluate(PARABOLA, t)
    np.testing.assert_allclose(pts[:, 0], 2 * t - 1, atol=1e-14)
    np.testing.assert_allclose(pts[:, 1], pts[:, 0] ** 2, atol=1e-14)


def test_evaluate_docstring_example() -> None:
    np.testing.assert_array_equal(
        bz.evaluate([[0, 0], [1, 0], [2, 0], [3, 0]], [0.5]), [[1.5, 0.0]]
    )


def test_endpoint_derivatives() -> None:
    p = np.array([[0.0, 0.0], [1.0, 3.0], [4.0, 3.0], [5.0, -1.0]])
    d1 = bz.derivative(p, [0.0, 1.0], 1)
    d2 = bz.derivative(p, [0.0, 1.0], 2)
    d3 = bz.derivative(p, [0.0, 0.3, 1.0], 3)
    np.testing.assert_allclose(d1[0], 3 * (p[1] - p[0]), atol=1e-13)
    np.testing.assert_allclose(d1[1], 3 * (p[3] - p[2]), atol=1e-13)
    np.testing.assert_allclose(d2[0], 6 * (p[2] - 2 * p[1] + p[0]), atol=1e-13)
    np.testing.assert_allclose(d2[1], 6 * (p[3] - 2 * p[2] + p[1]), atol=1e-13)
    want3 = 6 * (p[3] - 3 * p[2] + 3 * p[1] - p[0])
    for row in d3:
        np.testing.assert_allclose(row, want3, atol=1e-12)


def test_derivative_order_zero_is_evaluate() -> None:
    p = _random_segments(2, 1)[0]
    t = np.linspace(0, 1, 7)
    np.testing.assert_array_equal(bz.derivative(p, t, 0), bz.evaluate(p, t))


# --------------------------------------------------------------------------- curvature


def test_straight_cubic_has_zero_curvature() -> None:
    p = bz.straight([1.0, 2.0], [7.0, -3.0])
    t = np.linspace(0.0, 1.0, 31)
    k = bz.curvature(p, t)
    assert k.shape == (31,)
    np.testing.assert_allclose(k, 0.0, atol=1e-12)
    # also a straight cubic whose inner points are collinear but not at 1/3, 2/3
    q = np.array([[0.0, 0.0], [1.0, 1.0], [9.0, 9.0], [10.0, 10.0]])
    np.testing.assert_allclose(bz.curvature(q, t), 0.0, atol=1e-12)


def test_straight_control_points() -> None:
    p = bz.straight([0.0, 0.0], [3.0, 6.0])
    np.testing.assert_allclose(p, [[0, 0], [1, 2], [2, 4], [3, 6]], atol=1e-15)
    batch = bz.straight(np.zeros((5, 2)), np.ones((5, 2)))
    assert batch.shape == (5, 4, 2)


def test_parabola_curvature_hand_computed() -> None:
    # y = x^2: kappa(x) = 2 / (1 + 4 x^2)^(3/2), with x = 2t - 1.
    t = np.linspace(0.0, 1.0, 21)
    x = 2 * t - 1
    want = 2.0 / (1.0 + 4.0 * x**2) ** 1.5
    np.testing.assert_allclose(bz.curvature(PARABOLA, t), want, rtol=1e-12)
    # the vertex (t = 1/2): x' = 2, y' = 0, x'' = 0, y'' = 8 -> kappa = 16 / 8 = 2
    assert bz.curvature(PARABOLA, [0.5])[0] == pytest.approx(2.0, rel=1e-13)
    assert bz.curvature(PARABOLA, [0.0])[0] == pytest.approx(2.0 / 5.0**1.5, rel=1e-13)
    # it opens upwards while x increases: a left turn, positive signed curvature
    assert np.all(bz.curvature(PARABOLA, t, signed=True) > 0)


def test_quarter_circle_curvature() -> None:
    # at t = 0: B' = (0, 3k), B'' = 6(k - 1, 1 - 2k) -> kappa = 2(1 - k) / (3 k^2)
    k0 = bz.curvature(QUARTER, [0.0, 1.0])
    want = 2.0 * (1.0 - K_CIRCLE) / (3.0 * K_CIRCLE**2)
    np.testing.assert_allclose(k0, [want, want], rtol=1e-12)
    # a good circle approximation: curvature close to 1 / radius everywhere
    k = bz.curvature(QUARTER, np.linspace(0, 1, 101))
    np.testing.assert_allclose(k, 1.0, rtol=0.03)
    # counter-clockwise: positive signed curvature
    assert np.all(bz.curvature(QUARTER, np.linspace(0, 1, 11), signed=True) > 0)


def test_curvature_scales_with_radius() -> None:
    k = bz.curvature(QUARTER * 10.0, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(k, bz.curvature(QUARTER, [0.0, 0.5, 1.0]) / 10.0, rtol=1e-12)


def test_curvature_inf_where_speed_is_zero() -> None:
    p = np.full((4, 2), 3.5)
    k = bz.curvature(p, np.linspace(0, 1, 5))
    assert np.all(np.isinf(k)) and np.all(k > 0)
    ks = bz.curvature(p, np.linspace(0, 1, 5), signed=True)
    assert np.all(np.isinf(ks))
    # a cusp: B'(1/2) = 3[(P1-P0)/4 + (P2-P1)/2 + (P3-P2)/4] = 0 for these points
    cusp = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_array_equal(bz.derivative(cusp, [0.5], 1), [[0.0, 0.0]])
    kc = bz.curvature(cusp, [0.25, 0.5, 0.75])
    assert np.isinf(kc[1])
    assert np.all(np.isfinite(kc[[0, 2]]))


def test_signed_curvature_flips_for_mirrored_curve() -> None:
    t = np.linspace(0, 1, 17)
    for p in [PARABOLA, QUARTER, *_random_segments(3, 4)]:
        mirrored = p * np.array([1.0, -1.0])
        ks = bz.curvature(p, t, signed=True)
        km = bz.curvature(mirrored, t, signed=True)
        np.testing.assert_allclose(km, -ks, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(bz.curvature(p, t), np.abs(ks), rtol=0, atol=0)
    # reversing the direction of travel also flips the sign
    np.testing.assert_allclose(
        bz.curvature(PARABOLA[::-1], 1.0 - t, signed=True),
        -bz.curvature(PARABOLA, t, signed=True),
        rtol=1e-12,
    )


def test_unsigned_curvature_is_nonnegative() -> None:
    k = bz.curvature(_random_segments(4, 10), np.linspace(0, 1, 31))
    assert np.all(k >= 0)


# --------------------------------------------------------------------------- arc length


def test_arc_length_straight_equals_chord() -> None:
    p = bz.straight([1.0, 2.0], [7.0, -6.0])
    assert float(bz.arc_length(p)) == pytest.approx(10.0, rel=1e-14)
    # collinear, monotone but unevenly parametrised: |B'| is a quadratic, integrated exactly
    q = np.array([[0.0, 0.0], [0.3, 0.4], [4.5, 6.0], [6.0, 8.0]])
    assert float(bz.arc_length(q)) == pytest.approx(10.0, rel=1e-13)


def _polyline_length(p: np.ndarray, n: int) -> float:
    pts = bz.evaluate(p, np.linspace(0.0, 1.0, n + 1))
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


@pytest.mark.parametrize(
    "ctrl",
    [
        PARABOLA,
        QUARTER * 20.0,
        np.array([[0.0, 0.0], [10.0, 25.0], [30.0, -15.0], [40.0, 10.0]]),  # an S curve
    ],
)
def test_arc_length_curved_against_dense_polyline(ctrl: np.ndarray) -> None:
    length = float(bz.arc_length(ctrl))
    dense = _polyline_length(ctrl, 200_000)
    assert dense <= length * (1 + 1e-12)  # a chord polyline never exceeds the arc
    assert length == pytest.approx(dense, rel=1e-6)


def test_arc_length_sharp_turn_and_pieces() -> None:
    # a sharp turn (min speed ~5 % of max speed): the default rule is still good to 1e-6, and
    # more pieces converge on the dense polyline
    sharp = np.array([[5.0, 0.0], [25.0, 8.0], [0.0, 0.0], [-12.0, 0.0]])
    dense = _polyline_length(sharp, 400_000)
    assert float(bz.arc_length(sharp)) == pytest.approx(dense, rel=1e-6)
    assert float(bz.arc_length(sharp, pieces=64)) == pytest.approx(dense, rel=1e-10)
    assert float(bz.arc_length(sharp, pieces=64)) == pytest.approx(
        float(bz.arc_length(sharp, pieces=256)), rel=1e-13
    )


def test_arc_length_parabola_closed_form() -> None:
    # length of y = x^2 on [-1, 1] = sqrt(5) + asinh(2) / 2
    want = math.sqrt(5.0) + math.asinh(2.0) / 2.0
    assert float(bz.arc_length(PARABOLA)) == pytest.approx(want, rel=1e-12)


# --------------------------------------------------------------------------- finite differences


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_first_derivative_matches_central_difference(seed: int) -> None:
    h = 1e-5
    t = np.linspace(0.05, 0.95, 19)
    for p in _random_segments(seed, 3):
        fd = (bz.evaluate(p, t + h) - bz.evaluate(p, t - h)) / (2 * h)
        d1 = bz.derivative(p, t, 1)
        # truncation h^2/6 |B'''| <~ 1e-10 * 1e3, rounding eps |B| / h <~ 1e-9
        np.testing.assert_allclose(d1, fd, rtol=1e-7, atol=1e-6)


@pytest.mark.parametrize("seed", [21, 22, 23])
def test_second_derivative_matches_central_difference(seed: int) -> None:
    h = 1e-3
    t = np.linspace(0.05, 0.95, 19)
    for p in _random_segments(seed, 3):
        fd = (bz.evaluate(p, t + h) - 2 * bz.evaluate(p, t) + bz.evaluate(p, t - h)) / h**2
        d2 = bz.derivative(p, t, 2)
        # exact for a cubic up to rounding: eps |B| / h^2 ~ 1e-8
        np.testing.assert_allclose(d2, fd, rtol=1e-6, atol=1e-5)
        # and B''' from differences of B''
        fd3 = (bz.derivative(p, t + h, 2) - bz.derivative(p, t - h, 2)) / (2 * h)
        np.testing.assert_allclose(bz.derivative(p, t, 3), fd3, rtol=1e-6, atol=1e-5)


# --------------------------------------------------------------------------- bernstein matrix


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_bernstein_matrix_times_points_is_derivative(order: int) -> None:
    t = np.linspace(0.0, 1.0, 13)
    m = bz.bernstein_matrix(t, order)
    assert m.shape == (13, 4)
    for p in _random_segments(30 + order, 4):
        np.testing.assert_allclose(m @ p, bz.derivative(p, t, order), rtol=1e-12, atol=1e-10)


def test_bernstein_matrix_values() -> None:
    np.testing.assert_array_equal(bz.bernstein_matrix([0.0, 1.0]), [[1, 0, 0, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(
        bz.bernstein_matrix([0.5]), [[1 / 8, 3 / 8, 3 / 8, 1 / 8]], atol=1e-15
    )
    # rows of the position matrix sum to 1; rows of derivative matrices sum to 0
    t = np.linspace(0, 1, 7)
    np.testing.assert_allclose(bz.bernstein_matrix(t, 0).sum(axis=1), 1.0, atol=1e-14)
    for r in (1, 2, 3):
        np.testing.assert_allclose(bz.bernstein_matrix(t, r).sum(axis=1), 0.0, atol=1e-13)
    np.testing.assert_allclose(bz.bernstein_matrix([0.0], 1), [[-3, 3, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(bz.bernstein_matrix([1.0], 2), [[0, 6, -12, 6]], atol=1e-14)
    np.testing.assert_allclose(bz.bernstein_matrix([0.2], 3), [[-6, 18, -18, 6]], atol=1e-13)


@pytest.mark.parametrize("order", [-1, 4, 1.5])
def test_bernstein_matrix_bad_order(order: float) -> None:
    with pytest.raises(ValueError):
        bz.bernstein_matrix([0.5], order)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- split


@pytest.mark.parametrize("ts", [0.5, 0.2, 0.83])
def test_split_halves_trace_the_original(ts: float) -> None:
    u = np.linspace(0.0, 1.0, 21)
    for p in [PARABOLA, QUARTER, *_random_segments(40, 3)]:
        left, right = bz.split(p, ts)
        assert left.shape == right.shape == (4, 2)
        np.testing.assert_allclose(bz.evaluate(left, u), bz.evaluate(p, ts * u), atol=1e-11)
        np.testing.assert_allclose(
            bz.evaluate(right, u), bz.evaluate(p, ts + (1.0 - ts) * u), atol=1e-11
        )
        # the split point is shared, and it is B(ts)
        np.testing.assert_array_equal(left[3], right[0])
        np.testing.assert_allclose(left[3], bz.evaluate(p, [ts])[0], atol=1e-12)
        np.testing.assert_array_equal(left[0], p[0])
        np.testing.assert_array_equal(right[3], p[3])


def test_split_at_ends() -> None:
    p = _random_segments(41, 1)[0]
    left, right = bz.split(p, 0.0)
    np.testing.assert_allclose(right, p)
    np.testing.assert_allclose(left, np.repeat(p[:1], 4, axis=0))
    left, right = bz.split(p, 1.0)
    np.testing.assert_allclose(left, p)
    np.testing.assert_allclose(right, np.repeat(p[3:], 4, axis=0))


def test_split_batch() -> None:
    batch = _random_segments(42, 6)
    left, right = bz.split(batch, 0.3)
    assert left.shape == right.shape == (6, 4, 2)
    for i in range(6):
        li, ri = bz.split(batch[i], 0.3)
        np.testing.assert_array_equal(left[i], li)
        np.testing.assert_array_equal(right[i], ri)


@pytest.mark.parametrize("t", [-0.1, 1.5, float("nan")])
def test_split_bad_parameter(t: float) -> None:
    with pytest.raises(ValueError):
        bz.split(PARABOLA, t)


# --------------------------------------------------------------------------- batch shapes


def test_batch_shapes() -> None:
    batch = _random_segments(50, 5)
    t = np.linspace(0.0, 1.0, 7)
    assert bz.evaluate(batch, t).shape == (5, 7, 2)
    assert bz.derivative(batch, t, 1).shape == (5, 7, 2)
    assert bz.derivative(batch, t, 2).shape == (5, 7, 2)
    assert bz.curvature(batch, t).shape == (5, 7)
    assert bz.curvature(batch, t, signed=True).shape == (5, 7)
    assert bz.arc_length(batch).shape == (5,)
    assert bz.hodograph(batch).shape == (5, 3, 2)
    assert bz.c1_continuation(batch).shape == (5, 2)
    assert bz.c2_continuation(batch).shape == (5, 2)

    single = batch[0]
    assert bz.evaluate(single, t).shape == (7, 2)
    assert bz.curvature(single, t).shape == (7,)
    assert np.shape(bz.arc_length(single)) == ()
    assert bz.c1_continuation(single).shape == (2,)

    # deeper leading batch shapes work the same
    deep = batch[:4].reshape(2, 2, 4, 2)
    assert bz.evaluate(deep, t).shape == (2, 2, 7, 2)
    assert bz.curvature(deep, t).shape == (2, 2, 7)


def test_batch_equals_per_segment() -> None:
    batch = _random_segments(51, 5)
    t = np.linspace(0.0, 1.0, 9)
    pts = bz.evaluate(batch, t)
    ks = bz.curvature(batch, t)
    ls = bz.arc_length(batch)
    for i, p in enumerate(batch):
        np.testing.assert_allclose(pts[i], bz.evaluate(p, t), rtol=1e-15, atol=1e-13)
        np.testing.assert_allclose(ks[i], bz.curvature(p, t), rtol=1e-13)
        assert float(ls[i]) == pytest.approx(float(bz.arc_length(p)), rel=1e-14)


def test_hodograph() -> None:
    p = _random_segments(52, 1)[0]
    h = bz.hodograph(p)
    np.testing.assert_allclose(h, 3 * np.diff(p, axis=0))
    # the hodograph is the quadratic whose values are B'
    t = np.linspace(0, 1, 5)
    s = 1 - t
    quad = s[:, None] ** 2 * h[0] + 2 * (t * s)[:, None] * h[1] + t[:, None] ** 2 * h[2]
    np.testing.assert_allclose(quad, bz.derivative(p, t, 1), atol=1e-11)


# --------------------------------------------------------------------------- continuation


def _child(parent: np.ndarray, q2: np.ndarray, q3: np.ndarray) -> np.ndarray:
    return np.stack([parent[3], bz.c1_continuation(parent), q2, q3])


def test_c1_continuation() -> None:
    rng = np.random.default_rng(60)
    for p in _random_segments(61, 6):
        q1 = bz.c1_continuation(p)
        np.testing.assert_allclose(q1, 2 * p[3] - p[2], atol=1e-13)
        q = _child(p, rng.uniform(-50, 50, 2), rng.uniform(-50, 50, 2))
        np.testing.assert_array_equal(bz.evaluate(q, [0.0])[0], bz.evaluate(p, [1.0])[0])
        np.testing.assert_allclose(
            bz.derivative(q, [0.0], 1), bz.derivative(p, [1.0], 1), rtol=1e-12, atol=1e-12
        )


def test_c2_continuation_corrected() -> None:
    rng = np.random.default_rng(62)
    for p in _random_segments(63, 6):
        q2 = bz.c2_continuation(p)
        np.testing.assert_allclose(q2, p[1] - 4 * p[2] + 4 * p[3], atol=1e-12)
        np.testing.assert_array_equal(q2, bz.c2_continuation(p, formula="corrected"))
        for _ in range(3):  # any Q3
            q = _child(p, q2, rng.uniform(-100, 100, 2))
            np.testing.assert_allclose(
                bz.derivative(q, [0.0], 1), bz.derivative(p, [1.0], 1), rtol=1e-12, atol=1e-12
            )
            np.testing.assert_allclose(
                bz.derivative(q, [0.0], 2), bz.derivative(p, [1.0], 2), rtol=1e-12, atol=1e-10
            )


def test_c2_continuation_paper_formula_is_wrong() -> None:
    rng = np.random.default_rng(64)
    for p in _random_segments(65, 6):
        q2 = bz.c2_continuation(p, formula="paper")
        np.testing.assert_allclose(q2, p[1] - 5 * p[2] + 5 * p[3], atol=1e-12)
        q = _child(p, q2, rng.uniform(-100, 100, 2))
        jump = bz.derivative(q, [0.0], 2)[0] - bz.derivative(p, [1.0], 2)[0]
        np.testing.assert_allclose(jump, 6 * (p[3] - p[2]), rtol=1e-12, atol=1e-10)
        assert np.linalg.norm(jump) > 1.0  # P3 != P2 here, so it really is discontinuous
    # the jump vanishes only when P3 == P2
    p = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [4.0, 4.0]])
    q = _child(p, bz.c2_continuation(p, formula="paper"), np.array([9.0, 9.0]))
    jump = bz.derivative(q, [0.0], 2)[0] - bz.derivative(p, [1.0], 2)[0]
    np.testing.assert_allclose(jump, [6.0, 18.0], atol=1e-12)


def test_c2_continuation_batch() -> None:
    batch = _random_segments(66, 4)
    q2 = bz.c2_continuation(batch)
    for i in range(4):
        np.testing.assert_array_equal(q2[i], bz.c2_continuation(batch[i]))


@pytest.mark.parametrize("name", ["Corrected", "exact", "", "paper "])
def test_c2_continuation_bad_formula(name: str) -> None:
    with pytest.raises(ValueError, match="formula"):
        bz.c2_continuation(PARABOLA, formula=name)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- bad shapes


@pytest.mark.parametrize(
    "shape", [(3, 2), (4, 3), (4,), (2, 4), (5, 4, 3), (8,), (4, 2, 1), (0, 2)]
)
def test_bad_shapes_raise(shape: tuple[int, ...]) -> None:
    bad = np.zeros(shape)
    t = [0.0, 0.5]
    for fn in (
        lambda: bz.evaluate(bad, t),
        lambda: bz.derivative(bad, t, 1),
        lambda: bz.curvature(bad, t),
        lambda: bz.arc_length(bad),
        lambda: bz.split(bad, 0.5),
        lambda: bz.c1_continuation(bad),
        lambda: bz.c2_continuation(bad),
        lambda: bz.hodograph(bad),
    ):
        with pytest.raises(ValueError, match="shape"):
            fn()
