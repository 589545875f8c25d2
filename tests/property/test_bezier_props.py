"""Property tests (hypothesis) for :mod:`flypath.geometry.bezier`."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from flypath.geometry import bezier as bz

COORD = st.floats(min_value=-100.0, max_value=100.0, allow_nan=False, allow_infinity=False)
SEGMENTS = arrays(np.float64, (4, 2), elements=COORD)
POINTS = arrays(np.float64, (2,), elements=COORD)
ANGLES = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)
SCALES = st.floats(min_value=0.1, max_value=10.0, allow_nan=False)
SPLITS = st.floats(min_value=0.05, max_value=0.95, allow_nan=False)

T = np.linspace(0.0, 1.0, 31)  # the paper's N + 1 = 31 sample parameters
MIN_SPEED = 1e-3


def _speeds(p: np.ndarray, t: np.ndarray = T) -> np.ndarray:
    d1 = bz.derivative(p, t, 1)
    return np.hypot(d1[..., 0], d1[..., 1])


def _assume_regular(p: np.ndarray, t: np.ndarray = T) -> None:
    assume(float(np.min(_speeds(p, t))) > MIN_SPEED)


def _kappa_tolerance(p: np.ndarray, t: np.ndarray = T) -> np.ndarray:
    """Absolute tolerance for curvature at ``t``, from its conditioning.

    ``kappa = (B' x B'') / |B'|^3``: a rounding error ``e`` (relative to the size of the control
    points) in ``B'`` and ``B''`` moves ``kappa`` by about ``e (|B''| / |B'|^2 + |kappa|)``.
    """
    size = 1.0 + float(np.max(np.abs(p)))
    speed = _speeds(p, t)
    d2 = bz.derivative(p, t, 2)
    acc = np.hypot(d2[..., 0], d2[..., 1])
    e = 1e-11 * size
    k = np.abs(bz.curvature(p, t))
    return e * (acc + size) / speed**2 + e * (1.0 + size / speed) * k + 1e-9 * k


def _rotation(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


@given(p=SEGMENTS, theta=ANGLES, shift=POINTS)
def test_curvature_invariant_under_rigid_motion(
    p: np.ndarray, theta: float, shift: np.ndarray
) -> None:
    _assume_regular(p)
    moved = p @ _rotation(theta).T + shift
    _assume_regular(moved)
    k0 = bz.curvature(p, T, signed=True)
    k1 = bz.curvature(moved, T, signed=True)
    tol = np.maximum(_kappa_tolerance(p), _kappa_tolerance(moved))
    assert np.all(np.abs(k1 - k0) <= tol), np.max(np.abs(k1 - k0) / tol)


@given(p=SEGMENTS, shift=POINTS)
def test_curvature_sign_flips_under_reflection(p: np.ndarray, shift: np.ndarray) -> None:
    _assume_regular(p)
    mirrored = p * np.array([-1.0, 1.0]) + shift
    k0 = bz.curvature(p, T, signed=True)
    k1 = bz.curvature(mirrored, T, signed=True)
    tol = np.maximum(_kappa_tolerance(p), _kappa_tolerance(mirrored))
    assert np.all(np.abs(k1 + k0) <= tol)


@given(p=SEGMENTS, s=SCALES)
def test_curvature_scales_as_one_over_s(p: np.ndarray, s: float) -> None:
    _assume_regular(p)
    scaled = s * p
    _assume_regular(scaled)
    k0 = bz.curvature(p, T)
    k1 = bz.curvature(scaled, T)
    tol = _kappa_tolerance(p) / s + _kappa_tolerance(scaled)
    assert np.all(np.abs(k1 - k0 / s) <= tol)


@given(p=SEGMENTS, s=SCALES, theta=ANGLES, shift=POINTS)
def test_arc_length_under_similarity(
    p: np.ndarray, s: float, theta: float, shift: np.ndarray
) -> None:
    _assume_regular(p)
    moved = s * (p @ _rotation(theta).T) + shift
    l0 = float(bz.arc_length(p))
    l1 = float(bz.arc_length(moved))
    assert math.isclose(l1, s * l0, rel_tol=1e-9, abs_tol=1e-9 * s * (1 + np.max(np.abs(p))))


@given(p=SEGMENTS, ts=SPLITS)
def test_split_then_evaluate_equals_original(p: np.ndarray, ts: float) -> None:
    left, right = bz.split(p, ts)
    u = np.linspace(0.0, 1.0, 21)
    atol = 1e-12 * (1.0 + float(np.max(np.abs(p))))
    np.testing.assert_allclose(bz.evaluate(left, u), bz.evaluate(p, ts * u), rtol=0, atol=atol)
    np.testing.assert_allclose(
        bz.evaluate(right, u), bz.evaluate(p, ts + (1.0 - ts) * u), rtol=0, atol=atol
    )
    np.testing.assert_array_equal(left[3], right[0])
    np.testing.assert_array_equal(left[0], p[0])
    np.testing.assert_array_equal(right[3], p[3])


@given(p=SEGMENTS, ts=SPLITS)
def test_split_preserves_curvature(p: np.ndarray, ts: float) -> None:
    # curvature is geometric: the halves have the original curvature at the mapped parameters
    u = np.linspace(0.0, 1.0, 11)
    _assume_regular(p, ts * u)
    _assume_regular(p, ts + (1.0 - ts) * u)
    left, right = bz.split(p, ts)
    for half, mapped in ((left, ts * u), (right, ts + (1.0 - ts) * u)):
        _assume_regular(half, u)
        k_half = bz.curvature(half, u, signed=True)
        k_orig = bz.curvature(p, mapped, signed=True)
        tol = _kappa_tolerance(p, mapped) + _kappa_tolerance(half, u)
        assert np.all(np.abs(k_half - k_orig) <= 10 * tol)


@given(p=SEGMENTS, ts=SPLITS)
def test_arc_length_additive_under_split(p: np.ndarray, ts: float) -> None:
    # Fixed-order Gauss-Legendre quadrature is only accurate where |B'| is smooth on the scale
    # of the rule. On sharp turns (min speed a few per cent of max speed) the default 8 pieces
    # leave relative errors up to ~1e-4, so the documented 1e-12 holds for "ordinary" segments
    # only: require min speed >= 0.2 max speed (checked densely) for the tight tolerance, and
    # check every regular segment with many more pieces.
    dense = np.linspace(0.0, 1.0, 401)
    speed = _speeds(p, dense)
    assume(float(speed.min()) > MIN_SPEED)
    left, right = bz.split(p, ts)
    if float(speed.min()) >= 0.2 * float(speed.max()):
        whole = float(bz.arc_length(p))
        parts = float(bz.arc_length(left)) + float(bz.arc_length(right))
        assert math.isclose(parts, whole, rel_tol=1e-11, abs_tol=1e-11)
    whole = float(bz.arc_length(p, pieces=512))
    parts = float(bz.arc_length(left, pieces=512)) + float(bz.arc_length(right, pieces=512))
    assert math.isclose(parts, whole, rel_tol=1e-7, abs_tol=1e-9)


@given(p=SEGMENTS)
def test_arc_length_at_least_chord(p: np.ndarray) -> None:
    chord = float(np.hypot(*(p[3] - p[0])))
    polygon = float(np.sum(np.hypot(*np.diff(p, axis=0).T)))
    length = float(bz.arc_length(p))
    slack = 1e-9 * (1.0 + polygon)
    assert chord - slack <= length <= polygon + slack


@given(parent=SEGMENTS, q3=POINTS)
def test_c2_continuation_property(parent: np.ndarray, q3: np.ndarray) -> None:
    q = np.stack([parent[3], bz.c1_continuation(parent), bz.c2_continuation(parent), q3])
    scale = 1.0 + float(np.max(np.abs(parent)))
    np.testing.assert_array_equal(q[0], bz.evaluate(parent, [1.0])[0])
    np.testing.assert_allclose(
        bz.derivative(q, [0.0], 1), bz.derivative(parent, [1.0], 1), rtol=0, atol=1e-12 * scale
    )
    np.testing.assert_allclose(
        bz.derivative(q, [0.0], 2), bz.derivative(parent, [1.0], 2), rtol=0, atol=1e-11 * scale
    )


@given(parent=SEGMENTS, q3=POINTS)
def test_paper_c2_formula_leaves_jump(parent: np.ndarray, q3: np.ndarray) -> None:
    q = np.stack(
        [parent[3], bz.c1_continuation(parent), bz.c2_continuation(parent, formula="paper"), q3]
    )
    scale = 1.0 + float(np.max(np.abs(parent)))
    jump = bz.derivative(q, [0.0], 2)[0] - bz.derivative(parent, [1.0], 2)[0]
    np.testing.assert_allclose(jump, 6.0 * (parent[3] - parent[2]), rtol=0, atol=1e-11 * scale)


@settings(max_examples=50)
@given(
    chain=arrays(np.float64, (2, 2), elements=COORD),
    parent=SEGMENTS,
    n=st.integers(min_value=2, max_value=5),
)
def test_c2_chain_stays_c2(chain: np.ndarray, parent: np.ndarray, n: int) -> None:
    # build n segments by repeated C2 continuation; every joint is C1 and C2
    segs = [parent]
    for i in range(n):
        prev = segs[-1]
        q3 = chain[i % 2] + i
        segs.append(np.stack([prev[3], bz.c1_continuation(prev), bz.c2_continuation(prev), q3]))
    for a, b in zip(segs[:-1], segs[1:], strict=True):
        scale = 1.0 + float(np.max(np.abs(a))) + float(np.max(np.abs(b)))
        np.testing.assert_array_equal(a[3], b[0])
        np.testing.assert_allclose(
            bz.derivative(b, [0.0], 1), bz.derivative(a, [1.0], 1), rtol=0, atol=1e-12 * scale
        )
        np.testing.assert_allclose(
            bz.derivative(b, [0.0], 2), bz.derivative(a, [1.0], 2), rtol=0, atol=1e-11 * scale
        )
