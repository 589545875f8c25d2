"""The jerk across the osculating plane, ``v^3 K tau``: held at the speed a 3-D route is flown
with (the speed profile slows for it), measured along that profile by the 3-D check and bounded
over the 3-D Bézier curve's pieces by its certificate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.bezier3d import certify_curve3d, sample_curve3d, to_curve3d
from flypath.geometry import bezier, corners
from flypath.route3d import (
    ACROSS_SHARE,
    Profile,
    Route3D,
    curvature_rate,
    curvature_torsion,
    flown_profile,
    jerk_across,
    route_limits,
    sample_route,
    speed_ceiling,
    speed_limits,
    verify_route3d,
)
from flypath.trajectory import speed_profile
from flypath.vehicle import get_vehicle
from flypath.world.scenario import load_scenario

LIMITS = route_limits(get_vehicle())


def _derivatives(c: np.ndarray, t: np.ndarray) -> list[np.ndarray]:
    """r', r'', r''' of the cubic polynomial curve with coefficients ``c`` (4, 3) at ``t``."""
    tt = t[:, None]
    return [c[1] + 2 * c[2] * tt + 3 * c[3] * tt**2, 2 * c[2] + 6 * c[3] * tt,
            np.broadcast_to(6 * c[3], (len(t), 3))]


coef = st.floats(-3.0, 3.0)


@settings(max_examples=60, deadline=None)
@given(c=st.lists(coef, min_size=12, max_size=12))
def test_curvature_rate_is_that_of_the_curvature_vector_and_bounds_k_tau(c: list[float]) -> None:
    """``sqrt(kappa'^2 + (K tau)^2)``, with ``kappa'`` by central differences: the rate of the
    curvature vector across the tangent, never below ``|K tau|``."""
    cf = np.array(c).reshape(4, 3)
    cf[1] += [1.0, 0.0, 0.0]  # a curve that moves
    t = np.linspace(0.2, 0.8, 7)
    h = 1e-5
    r1, r2, r3 = _derivatives(cf, t)
    speed = np.linalg.norm(r1, axis=1)
    kappa, ktau, _ = curvature_torsion(r1, r2, r3)
    if speed.min() < 0.2 or kappa.max() > 50.0:
        return  # near a cusp the differences are not accurate
    k_plus = curvature_torsion(*_derivatives(cf, t + h))[0]
    k_minus = curvature_torsion(*_derivatives(cf, t - h))[0]
    dk = (k_plus - k_minus) / (2 * h) / speed
    rate = curvature_rate(r1, r2, r3)
    assert (rate >= np.abs(ktau) * (1 - 1e-9)).all()
    assert rate == pytest.approx(np.hypot(dk, ktau), rel=1e-4, abs=1e-6)


def _s_bend() -> Route3D:
    """Two spiral corners turning opposite ways with the shortest legs the curvature limit
    allows (an S-bend whose curvature passes 0 between them, as re-planning fits corners for
    the slowest speed), flown while descending 5 m: there ``K tau`` is as sharp as the spirals
    (about 4 1/m^2, 30 times the vehicle's ``sigma_max``)."""
    gamma = 0.8
    d = corners.spiral_min_leg(gamma, LIMITS["kappa_max"]) * 1.01
    a, v1 = np.array([0.0, 0.0]), np.array([40.0, 0.0])
    v2 = v1 + 2.0 * d * np.array([math.cos(gamma), math.sin(gamma)])
    b = v2 + [40.0, 0.0]
    c1, c2 = corners.spiral_corner(a, v1, v2, d), corners.spiral_corner(v1, v2, b, d)
    segs = np.concatenate([bezier.straight(a[None], c1[:1, 0]), c1, c2,
                           bezier.straight(c2[-1:, 3], b[None])])
    length = float(bezier.arc_length(segs).sum())
    profile = Profile(np.array([0.0, 20.0, 80.0, length]), np.array([40.0, 40.0, 35.0, 35.0]))
    return Route3D(segs, profile, 40.0, 35.0, 40.0)


@pytest.fixture(scope="module")
def bend() -> tuple[object, Route3D]:
    scene = load_scenario({"name": "open", "bounds": {"min": [-10, -10], "max": [100, 60]},
                           "start": [0, 0], "goal": [81.5, 1.5], "safety_margin": 2.0,
                           "altitude": {"min": 0, "max": 120}, "obstacles": []})
    return scene, _s_bend()


def test_the_speed_profile_slows_for_the_jerk_across_the_plane(
        bend: tuple[object, Route3D]) -> None:
    """Flown without the ceiling (the climbs' alone), the S-bend's jerk across the plane is
    four times ``j_max``; with it, within its share of ``j_max`` on the check's samples."""
    scene, route = bend
    smp = sample_route(route, 2000)
    assert np.abs(smp.kappa_tau).max() > 10 * LIMITS["kappa_tau_max"]
    sl = speed_limits(LIMITS)
    fast = speed_profile(route.segments, sl,
                         ceiling=speed_ceiling(route.profile, sl.v_max, sl.a_lat_max))
    slow = flown_profile(route, LIMITS)
    assert jerk_across(smp, fast).max() > 3 * LIMITS["j_max"]
    assert jerk_across(smp, slow).max() <= ACROSS_SHARE * LIMITS["j_max"] * (1 + 1e-3)
    assert slow.duration_s > fast.duration_s
    ok = verify_route3d(scene, route, LIMITS)
    assert ok.ok and ok.within_limits and ok.jerk_across_max == pytest.approx(
        jerk_across(smp, slow).max())
    bad = verify_route3d(scene, route, LIMITS, flown=fast)
    assert not bad.within_limits and bad.jerk_across_max > LIMITS["j_max"]
    # without the vehicle's jerk, K tau itself is held to kappa_tau_max (at the tightest
    # turn's speed): this bend breaks it
    geometric = {k: x for k, x in LIMITS.items() if k != "j_max"}
    assert not verify_route3d(scene, route, geometric).within_limits


def test_the_curve_is_proven_within_the_jerk_flown_slowly_and_caught_flown_fast(
        bend: tuple[object, Route3D]) -> None:
    """The 3-D Bézier curve's certificate bounds ``v^3 K tau`` with the most speed of the
    profile over each piece: proven with the profile that slows, a point found breaking it
    with the one that does not; dense samples of the curve agree."""
    scene, route = bend
    curve = to_curve3d(route)
    slow = flown_profile(route, LIMITS)
    cert = certify_curve3d(scene, curve, route, LIMITS, flown=slow)
    assert cert.ok and cert.limits_undecided == 0
    assert cert.jerk_across_bound <= LIMITS["j_max"] * (1 + 1e-6)
    _, values = sample_curve3d(curve, 400, route, slow)
    assert values[:, 4].max() <= cert.jerk_across_bound * (1 + 1e-9)
    sl = speed_limits(LIMITS)
    fast = speed_profile(route.segments, sl,
                         ceiling=speed_ceiling(route.profile, sl.v_max, sl.a_lat_max))
    broken = certify_curve3d(scene, curve, route, LIMITS, flown=fast)
    assert not broken.ok and broken.limit_broken and cert.clear


def test_a_run_of_segments_is_sampled_as_in_the_whole_route(
        bend: tuple[object, Route3D]) -> None:
    """``sample_route(..., segments=run)``: the run's samples of the whole route, at their own
    distances along it (the speed ceiling samples only where the profile is not level)."""
    _, route = bend
    whole, part = sample_route(route, 50), sample_route(route, 50, slice(2, 4))
    # the whole chain's samples of segments 2 and 3: from segment 2's first (shared with
    # segment 1's last) to segment 3's last
    lo = 2 * 50
    sel = slice(lo, lo + 101)
    # the whole route's distances add up its samples' chords (trapezoids): within 1e-4 m of
    # the run's, which starts from the exact length before it
    assert part.s == pytest.approx(whole.s[sel], abs=1e-4)
    assert part.kappa_tau == pytest.approx(whole.kappa_tau[sel], rel=1e-4, abs=1e-9)
    assert part.across_rate == pytest.approx(whole.across_rate[sel], rel=1e-4, abs=1e-9)
