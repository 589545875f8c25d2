"""Property tests (hypothesis) for the rate of change of curvature: ``bezier.sharpness`` against
finite differences, and the spiral corners' curvature-rate bound against brute force."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flypath.geometry import bezier
from flypath.geometry import corners as corners_mod
from flypath.geometry.corners import (
    TurnJerk,
    spiral_corner,
    spiral_corners,
    spiral_max_curvature,
    spiral_max_sharpness,
    spiral_min_leg,
)

GAMMAS = st.floats(min_value=1e-3, max_value=2.9, allow_nan=False)
LEGS = st.floats(min_value=0.05, max_value=60.0, allow_nan=False)
JERKS = st.floats(min_value=0.5, max_value=20.0, allow_nan=False)
ACCELS = st.floats(min_value=0.5, max_value=10.0, allow_nan=False)
SPEEDS = st.floats(min_value=1.0, max_value=30.0, allow_nan=False)
KAPPAS = st.floats(min_value=0.01, max_value=2.0, allow_nan=False)
BRUTE = np.linspace(0.0, 1.0, 200_001)


def _corner(gamma: float, d: float, offset: float = 0.0) -> np.ndarray:
    return spiral_corner((offset - 100.0, 0.0), (offset, 0.0),
                         (offset + 100.0 * math.cos(gamma), 100.0 * math.sin(gamma)), d)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-3.1, 3.1), st.floats(0.0, 2.9), LEGS,
                          st.floats(1.0, 200.0)), min_size=1, max_size=12))
def test_corners_made_at_once_are_those_made_one_by_one(spec):
    """Many corners (any heading, straight-on ones among them) in one call: each the corner
    made alone from a plain rotation of the pair (the tangents and the apex by hand)."""
    prev, corner, nxt, legs = [], [], [], []
    for k, (heading, gamma, d, far) in enumerate(spec):
        w = np.array([10.0 * k, -3.0 * k])
        t_in = np.array([math.cos(heading), math.sin(heading)])
        t_out = np.array([math.cos(heading + gamma), math.sin(heading + gamma)])
        prev.append(w - far * t_in)
        corner.append(w)
        nxt.append(w + far * t_out)
        legs.append(d)
    got = spiral_corners(np.array(prev), np.array(corner), np.array(nxt), np.array(legs))
    assert got.shape == (len(spec), 2, 4, 2)
    for k in range(len(spec)):
        one = spiral_corner(prev[k], corner[k], nxt[k], legs[k])
        np.testing.assert_array_equal(got[k], one)
        # the ends on the legs, the halves joined at the apex, symmetric about it
        t_in = (corner[k] - prev[k]) / np.hypot(*(corner[k] - prev[k]))
        t_out = (nxt[k] - corner[k]) / np.hypot(*(nxt[k] - corner[k]))
        np.testing.assert_allclose(one[0, 0], corner[k] - legs[k] * t_in, atol=1e-9)
        np.testing.assert_allclose(one[1, 3], corner[k] + legs[k] * t_out, atol=1e-9)
        np.testing.assert_array_equal(one[0, 3], one[1, 0])


def test_sharp_corners_bound_holds_against_brute_force_and_angles_are_measured_at_once():
    """Near a reversal the peak of the curvature rate is narrow (at 3.1 rad, within 0.2 % of
    the apex): the bound (from the table up to 3 rad, measured beyond) still holds against
    200 001 samples; and angles beyond the table measured in one batch
    (prime_unit_sharpness) are what each one alone gives."""
    gammas = np.linspace(2.9, 3.1, 41)
    for g in gammas:
        brute = float(bezier.sharpness(_corner(float(g), 1.0), BRUTE).max())
        assert spiral_max_sharpness(float(g), 1.0) >= brute
    fresh = np.array([3.0 + 1e-7, 3.02 + 1e-7, 3.05 + 1e-7, 3.1 + 1e-7])
    corners_mod.forget_unit_sharpness()
    corners_mod.prime_unit_sharpness(np.r_[0.0, 1.3, fresh])
    assert sorted(corners_mod._SHARPNESS_CACHE) == fresh.tolist()  # none from the table
    batch = [spiral_max_sharpness(float(g), 1.0) for g in fresh]
    alone = [float(corners_mod._unit_sharpness_many(np.array([g]))[0]) for g in fresh]
    assert batch == alone and spiral_max_sharpness(0.0, 1.0) == 0.0  # straight on: none


def test_the_shipped_table_is_what_is_measured_now():
    """Rows of the table shipped with the package (src/flypath/data) measured again: the same
    (so benchmarks/unit_sharpness_table.py made it from today's measurement), and its length
    covers the grid up to TABLE_TOP."""
    shipped = corners_mod._table()
    n = round(corners_mod.TABLE_TOP / corners_mod.TABLE_STEP)
    assert shipped.shape == (n + 1,)
    rows = np.r_[0, 1, 2, np.random.default_rng(7).integers(3, n, 200), n]
    np.testing.assert_allclose(shipped[rows], corners_mod.unit_sharpness_table(rows),
                               rtol=1e-8)  # another CPU may round a sample differently


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(min_value=corners_mod.COLLINEAR_RAD, max_value=1e-3),
                 st.floats(min_value=1e-3, max_value=corners_mod.TABLE_TOP)))
def test_a_table_reading_bounds_the_measured_rate_closely(gamma):
    """Between its grid angles the table's reading is never below what measuring the angle
    itself gives, and at most 0.6 % above it."""
    read = corners_mod._unit_sharpness(gamma)
    measured = float(corners_mod._unit_sharpness_many(np.array([gamma]))[0])
    assert measured <= read <= measured * 1.006


@settings(max_examples=200, deadline=None)
@given(GAMMAS, LEGS)
def test_spiral_sharpness_bound_holds_against_brute_force(gamma, d):
    brute = float(bezier.sharpness(_corner(gamma, d), BRUTE).max())
    bound = spiral_max_sharpness(gamma, d)
    assert brute <= bound * (1 + 1e-9)
    assert bound <= brute * 1.02  # and it is tight (the 1 % margin, plus sampling)


@settings(max_examples=200, deadline=None)
@given(GAMMAS, KAPPAS, JERKS, ACCELS, SPEEDS, st.sampled_from(["full", "turn", "slowest"]),
       st.floats(min_value=0.0, max_value=0.9))
def test_min_legs_keep_the_rate_each_speed_allows(gamma, kappa_max, j, a, v, speed, v_min_share):
    turn = TurnJerk(j, a, v, v_min_share * v)
    d = spiral_min_leg(gamma, kappa_max, turn, speed=speed)
    assume(math.isfinite(d))
    peak = spiral_max_curvature(gamma, d)
    assert peak <= kappa_max * (1 + 1e-9)
    sharp = spiral_max_sharpness(gamma, d)
    limit = {"full": turn.sigma_at(peak), "turn": turn.sigma_at(kappa_max),
             "slowest": turn.sigma_floor()}[speed]
    assert sharp <= limit * (1 + 1e-9)
    # the full-speed legs are the longest, the slowest the shortest
    assert spiral_min_leg(gamma, kappa_max, turn, speed="slowest") <= d * (1 + 1e-12) \
        or speed != "slowest"
    assert d <= spiral_min_leg(gamma, kappa_max, turn, speed="full") * (1 + 1e-12)


@settings(max_examples=100, deadline=None)
@given(GAMMAS, LEGS)
def test_sharpness_is_the_arc_derivative_of_curvature(gamma, d):
    seg = _corner(gamma, d)[0]
    t = np.linspace(0.05, 0.95, 19)
    h = 1e-6
    k_plus = bezier.curvature(seg, t + h, signed=True)
    k_minus = bezier.curvature(seg, t - h, signed=True)
    speed = np.hypot(*bezier.derivative(seg, t, 1).T)
    fd = (k_plus - k_minus) / (2 * h) / speed
    sharp = bezier.sharpness(seg, t, signed=True)
    scale = 1.0 + np.abs(sharp).max()
    assert np.abs(fd - sharp).max() <= 1e-4 * scale


@settings(max_examples=100, deadline=None)
@given(GAMMAS, LEGS)
def test_max_sharpness_finds_the_peak(gamma, d):
    segs = _corner(gamma, d)
    brute = bezier.sharpness(segs, BRUTE[::4]).max(axis=1)
    found = bezier.max_sharpness(segs)
    np.testing.assert_array_less(brute, found * (1 + 1e-6) + 1e-12)
    assert np.all(found <= brute * 1.001 + 1e-12)


@given(st.lists(st.tuples(st.floats(-50, 50, allow_nan=False),
                          st.floats(-50, 50, allow_nan=False)), min_size=3, max_size=20))
def test_property_deflections_are_each_vertex_deflection(points):
    """The polyline's turns at once are :func:`corners.deflection` vertex by vertex."""
    pts = np.array(points, dtype=float)
    got = corners_mod.deflections(pts)
    want = [corners_mod.deflection(pts[k - 1], pts[k], pts[k + 1])
            for k in range(1, pts.shape[0] - 1)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert ((got >= 0.0) & (got <= math.pi)).all()
