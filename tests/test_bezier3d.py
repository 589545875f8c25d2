"""A 3-D route as 3-D Bézier pieces of degree 7 (flypath.bezier3d): the curve is the route's
(its horizontal parts exactly, its altitude within the fit's tolerance of the profile), its
certified bounds are never below the curve's own values on dense samples, a proven curve has
no sample in a roof and a colliding one is never proven, each limit is caught when broken,
the joins are curvature-continuous where the horizontal route is, and plan_3d keeps and writes
the certified curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flypath.bezier3d import (
    DEGREE,
    FIT_SLOPE_TOL,
    FIT_TOL_M,
    certify_curve3d,
    sample_curve3d,
    to_curve3d,
)
from flypath.geometry import bernstein, bezier, corners
from flypath.plan3d import plan_3d, route_record
from flypath.route3d import Profile, Roofs, Route3D, flown_profile, route_limits, verify_route3d
from flypath.vehicle import get_vehicle
from flypath.world.generate import generate_city
from flypath.world.scenario import Scenario, load_scenario

LIMITS = route_limits(get_vehicle())
NO_LIMITS = {k: math.inf for k in LIMITS}
GEOMETRIC = {k: x for k, x in LIMITS.items() if k != "j_max"}
"""The limits without the vehicle's jerk: ``K tau`` held to ``kappa_tau_max`` itself."""


def _chain() -> np.ndarray:
    """An S-shaped chain of two cubics from (10, 50) to (410, 50), C1 at the joint (its
    curvature flips sign there)."""
    return np.array([[[10.0, 50.0], [80.0, 10.0], [140.0, 10.0], [210.0, 50.0]],
                     [[210.0, 50.0], [280.0, 90.0], [340.0, 90.0], [410.0, 50.0]]])


def _route(pieces: list[tuple[float, float, float]], z0: float = 20.0) -> Route3D:
    """The chain lifted by a profile of ``(run share, altitude, slope)`` knots."""
    segs = _chain()
    length = float(bezier.arc_length(segs).sum())
    runs = np.array([r for r, _, _ in pieces])
    s = np.concatenate([[0.0], np.cumsum(runs * length / runs.sum())])
    s[-1] = length
    z = np.array([z0] + [zz for _, zz, _ in pieces])
    rise = np.diff(z)
    # a slope of the rise's sign at a knot between two pieces that rise alike (monotone)
    dz = np.zeros_like(z)
    for k in range(1, len(z) - 1):
        if rise[k - 1] * rise[k] > 0:
            dz[k] = math.copysign(min(abs(pieces[k - 1][2]), abs(rise[k - 1]) / np.diff(s)[k - 1],
                                      abs(rise[k]) / np.diff(s)[k]), rise[k])
    return Route3D(segs, Profile(s, z, dz), z0, float(z[-1]), float(z.max()))


knots = st.lists(st.tuples(st.floats(0.05, 1.0), st.floats(0.0, 40.0), st.floats(0.0, 1.0)),
                 min_size=1, max_size=4)


def _along(route: Route3D, seg: int, t: float) -> float:
    """The horizontal distance to parameter ``t`` of segment ``seg`` (bezier's own split and
    arc length: not the module's quadrature)."""
    segs = np.asarray(route.segments)
    before = float(bezier.arc_length(segs[:seg]).sum())
    if t <= 0.0:
        return before
    return before + float(bezier.arc_length(bezier.split(segs[seg], t)[0], pieces=32))


@settings(max_examples=25, deadline=None)
@given(pieces=knots)
def test_the_curve_is_the_route_horizontally_and_the_profile_in_altitude(
        pieces: list[tuple[float, float, float]]) -> None:
    route = _route(pieces)
    curve = to_curve3d(route)
    assert curve.ctrl.shape[1:] == (DEGREE + 1, 3)
    assert curve.fit_error_m <= FIT_TOL_M and curve.fit_slope_error <= FIT_SLOPE_TOL
    u = np.linspace(0.0, 1.0, 9)
    pts = bernstein.evaluate(curve.ctrl, u)
    segs = np.asarray(route.segments)
    for j in range(0, len(curve.ctrl), max(1, len(curve.ctrl) // 6)):
        t = curve.t0[j] + (curve.t1[j] - curve.t0[j]) * u
        xy = bezier.evaluate(segs[curve.segment[j]], t)
        assert np.allclose(pts[j, :, :2], xy, atol=1e-9)
        z = route.profile.at(np.array([_along(route, int(curve.segment[j]), float(x))
                                       for x in t]))
        assert np.abs(pts[j, :, 2] - z).max() <= FIT_TOL_M + 1e-9
    # one chain from the start, on the ground profile's first altitude, to the goal
    assert np.allclose(curve.ctrl[0, 0], [10.0, 50.0, route.profile.z[0]])
    assert np.allclose(curve.ctrl[-1, -1], [410.0, 50.0, route.profile.z[-1]])
    assert np.abs(curve.ctrl[1:, 0] - curve.ctrl[:-1, -1]).max() <= 1e-9


def _roofs_scene(roofs: list[tuple[float, float, float, float]], top: float) -> Scenario:
    return load_scenario({
        "name": "roofs", "bounds": {"min": [0, 0], "max": [420, 100]}, "start": [10, 50],
        "goal": [410, 50], "safety_margin": 2.0, "altitude": {"min": 0, "max": 120},
        "obstacles": [{"type": "rect", "min": [x, y], "max": [x + w, y + w], "height": h}
                      for x, y, w, h in roofs if h + 2.0 < top]})


@settings(max_examples=40, deadline=None)
@given(roofs=st.lists(st.tuples(st.floats(30.0, 370.0), st.floats(0.0, 100.0),
                                st.floats(2.0, 30.0), st.floats(1.0, 35.0)),
                      min_size=1, max_size=6),
       pieces=knots)
def test_bounds_hold_on_dense_samples_and_a_proven_curve_meets_no_roof(
        roofs: list[tuple[float, float, float, float]],
        pieces: list[tuple[float, float, float]]) -> None:
    route = _route(pieces)
    scene = _roofs_scene(roofs, route.top_m)
    curve = to_curve3d(route)
    cert = certify_curve3d(scene, curve, route, NO_LIMITS)
    pts, values = sample_curve3d(curve, 300)
    bounds = [cert.kappa_bound, cert.kappa_tau_bound, cert.climb_slope_bound,
              cert.descent_slope_bound]
    for k, b in enumerate(bounds):  # never below the curve's own values
        assert values[:, k].max() <= b * (1 + 1e-9) + 1e-12
    r = Roofs.of(scene.obstacles, scene.heights, 2.0, below=float(curve.ctrl[..., 2].max()))
    ip, io = r.near(pts[:, :2], 2.0)
    sampled_hit = bool((pts[ip, 2] < r.ceilings[io]).any())
    if cert.clear:
        assert not sampled_hit
    if sampled_hit:
        assert not cert.clear
    if cert.collides and cert.first_hit_point is not None:
        p = np.array([cert.first_hit_point])
        jp, jo = r.near(p[:, :2], 2.0)
        assert (r.ceilings[jo] > p[jp, 2]).any()


def _street(roof_h: float, z: float) -> tuple[Scenario, Route3D]:
    """A straight street along y = 50 at altitude ``z`` over a building across it."""
    scene = load_scenario({
        "name": "street", "bounds": {"min": [0, 0], "max": [400, 100]}, "start": [10, 50],
        "goal": [390, 50], "safety_margin": 2.0, "altitude": {"min": 20, "max": 60},
        "obstacles": [{"type": "rect", "min": [200, 30], "max": [220, 70], "height": roof_h}]})
    segs = bezier.straight(np.array([[10.0, 50.0]]), np.array([[390.0, 50.0]]))
    return scene, Route3D(segs, Profile.level(380.0, z), 0.0, 0.0, z)


def test_a_curve_under_a_roof_is_refused_and_one_over_it_is_proven() -> None:
    scene, route = _street(25.0, 26.9)  # under the roof's 25 m plus the 2 m margin
    under = certify_curve3d(scene, to_curve3d(route), route, NO_LIMITS)
    assert not under.clear and not under.ok and under.layer_reasons == ("collision",)
    scene, route = _street(25.0, 27.5)
    over = certify_curve3d(scene, to_curve3d(route), route, NO_LIMITS)
    assert over.clear and over.ok
    # a dip into the roof: down to 20 m over it and up again
    dip = Route3D(route.segments, Profile(np.array([0.0, 150.0, 200.0, 230.0, 380.0]),
                                          np.array([27.5, 27.5, 20.0, 27.5, 27.5])),
                  0.0, 0.0, 27.5)
    cert = certify_curve3d(scene, to_curve3d(dip), dip, NO_LIMITS)
    assert cert.collides and not cert.clear and cert.first_hit_point is not None
    x, y, z = cert.first_hit_point
    assert 198.0 <= x <= 222.0 and z < 27.0


@pytest.fixture(scope="module")
def planned() -> object:
    d = generate_city(400, seed=1, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30, "max": 90}
    return plan_3d(load_scenario(d), altitudes=[30.0, 75.0])


def test_plan_3d_keeps_a_certified_curve_and_writes_it(planned: object) -> None:
    p = planned
    assert p.success and p.curve is not None and p.curve_certificate is not None
    cert = p.curve_certificate
    assert cert.ok and cert.limits_undecided == 0 and not cert.limit_broken
    # flyable's corners are curvature-continuous: so are the curve's joins
    assert cert.join_tangent_gap <= 1e-8 and cert.join_curvature_gap <= 1e-8
    _, values = sample_curve3d(p.curve, 200, p.route, flown_profile(p.route, LIMITS))
    lim = np.array([LIMITS[k] for k in ("kappa_max", "climb_slope", "descent_slope",
                                        "j_max")])
    assert (values[:, [0, 2, 3, 4]].max(axis=0) <= lim * (1 + 1e-6)).all()
    block = route_record(p, scenario="city", seed=0)["route3d"]["curve"]
    assert block["degree"] == DEGREE and block["certificate"]["ok"] is True
    ctrl = np.array(block["control_points"])
    assert ctrl.shape == p.curve.ctrl.shape
    start = p.scene.start
    assert np.allclose(ctrl[0, 0], [start[0], start[1], p.route.profile.z[0]])


@pytest.mark.parametrize("key", ["kappa_max", "kappa_tau_max", "climb_slope",
                                 "descent_slope", "j_max"])
def test_each_limit_broken_is_caught(planned: object, key: str) -> None:
    """Each limit at half the curve's own largest value: a point found breaking it. The jerk
    across the plane is flown with the route's own profile (the one for its vehicle's jerk
    limit, not one slowed for the halved limit); ``K tau`` alone without a jerk limit."""
    p = planned
    flown = flown_profile(p.route, LIMITS)
    _, values = sample_curve3d(p.curve, 200, p.route, flown)
    k = ["kappa_max", "kappa_tau_max", "climb_slope", "descent_slope", "j_max"].index(key)
    tight = {**(GEOMETRIC if key == "kappa_tau_max" else LIMITS),
             key: 0.5 * float(values[:, k].max())}
    cert = certify_curve3d(p.scene, p.curve, p.route, tight, flown=flown)
    assert not cert.within_limits and not cert.ok and cert.limit_broken
    assert cert.clear  # the obstacles' proof does not depend on the limits


def test_the_speed_profile_slows_where_k_tau_is_sharp_and_the_jerk_is_proven(
        planned: object) -> None:
    """K tau is held through the jerk it makes at the speed flown: at a quarter of the
    vehicle's jerk limit the profile flies slower where the curve's plane turns, and the
    curve is proven within the lower limit with that profile."""
    p = planned
    soft = {**LIMITS, "j_max": 0.25 * LIMITS["j_max"]}
    fast, slow = flown_profile(p.route, LIMITS), flown_profile(p.route, soft)
    assert slow.duration_s > fast.duration_s and (slow.speed <= fast.speed + 1e-9).all()
    cert = certify_curve3d(p.scene, p.curve, p.route, soft)
    assert cert.ok and 0.0 < cert.jerk_across_bound <= soft["j_max"] * (1 + 1e-6)
    assert verify_route3d(p.scene, p.route, soft).ok


def test_a_curvature_jump_at_a_join_is_measured() -> None:
    route = _route([(1.0, 20.0, 0.0)])  # level: the curve's curvature is the chain's
    cert = certify_curve3d(_roofs_scene([], 30.0), to_curve3d(route), route, NO_LIMITS)
    segs = np.asarray(route.segments)
    k_end = bezier.curvature(segs[0], [1.0], signed=True)[0]
    k_start = bezier.curvature(segs[1], [0.0], signed=True)[0]
    assert cert.join_curvature_gap == pytest.approx(abs(k_end - k_start), rel=1e-6)
    assert cert.join_tangent_gap <= 1e-9 and cert.join_position_gap_m <= 1e-9


def test_bad_tolerances_are_refused() -> None:
    route = _route([(1.0, 20.0, 0.0)])
    with pytest.raises(ValueError, match="tolerances"):
        to_curve3d(route, tolerance=0.0)
    with pytest.raises(ValueError, match="tolerance"):
        certify_curve3d(_roofs_scene([], 30.0), to_curve3d(route), route, LIMITS,
                        tolerance=math.nan)


def test_a_climb_into_a_spiral_holds_k_tau_where_the_curve_turns(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A straight climb (slope 0.5) into a spiral corner whose curvature grows from 0 at 0.58
    1/m^2: the osculating plane is not defined where the spiral begins, and the fitted
    curve's K tau there is rounding of its plane; held where the curvature is at least
    KTAU_FLAT, the proof goes through, and without that rule it cannot."""
    import flypath.bezier3d as b3

    c = corners.spiral_corner([0.0, 50.0], [30.0, 50.0],
                              [30.0 + 20.0 * math.cos(1.0), 50.0 + 20.0 * math.sin(1.0)], 3.0)
    end = c[-1, 3]
    out = end + 10.0 * (end - c[-1, 2]) / np.linalg.norm(end - c[-1, 2])
    segs = np.concatenate([bezier.straight(np.array([[0.0, 50.0]]), c[:1, 0]), c,
                           bezier.straight(end[None], out[None])])
    length = float(bezier.arc_length(segs).sum())
    route = Route3D(segs, Profile(np.array([0.0, length]), np.array([5.0, 5.0 + 0.5 * length]),
                                  np.array([0.5, 0.5])), 5.0, 5.0 + 0.5 * length, 40.0)
    assert bezier.sharpness(c, np.linspace(0.0, 1.0, 1001)).max() > LIMITS["kappa_tau_max"]
    scene = _roofs_scene([], 100.0)
    curve = to_curve3d(route)
    cert = certify_curve3d(scene, curve, route, GEOMETRIC)
    assert cert.ok and cert.kappa_tau_bound <= LIMITS["kappa_tau_max"] * (1 + 1e-6)
    _, values = sample_curve3d(curve, 400)  # where it turns, within the bound
    turning = values[:, 0] >= b3.KTAU_FLAT
    assert values[turning, 1].max() <= cert.kappa_tau_bound * (1 + 1e-9)
    monkeypatch.setattr(b3, "KTAU_FLAT", 0.0)
    assert not certify_curve3d(scene, curve, route, GEOMETRIC).ok


def test_a_curve_that_stops_has_no_finite_bound_and_its_file_entry_says_none() -> None:
    """A piece whose speed vanishes (a cusp: its first two control points equal) cannot be
    bounded: not proven, and the route file's entry holds None where a bound is not finite,
    never inf (strict JSON)."""
    import json

    seg = np.array([[[10.0, 50.0], [10.0, 50.0], [200.0, 80.0], [390.0, 50.0]]])
    length = float(bezier.arc_length(seg, pieces=64)[0])
    route = Route3D(seg, Profile.level(length, 30.0), 30.0, 30.0, 30.0)
    scene, _ = _street(10.0, 30.0)
    curve = to_curve3d(route)
    cert = certify_curve3d(scene, curve, route, LIMITS)
    assert not cert.ok and not cert.within_limits
    d = cert.to_dict()
    bound = d["kappa_bound"]
    assert d["ok"] is False and (bound is None or bound > LIMITS["kappa_max"])
    json.dumps(d, allow_nan=False)  # no inf nor NaN in the file (None where not finite)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_a_limit_just_above_the_curves_own_maximum_is_never_reported_broken(k: int) -> None:
    """A 60 m climbing piece at city coordinates with one limit a hair above its maximum
    (found on 200 001 points): the proof may halve it many times and end undecided, but a
    breach is looked for on the piece itself, not on sub-pieces whose digits are gone (it
    was reported broken, K tau 0.36 against 1.3e-4, when it was)."""
    from flypath.bezier3d import _exact, _limits_proof

    piece = np.array([[0, 0, 30], [12, 1, 31], [24, 4, 32.5], [36, 9, 34], [47, 16, 35],
                      [58, 25, 35.5]], float) + [800.0, 900.0, 0.0]
    most = _exact(piece[None], np.linspace(0.0, 1.0, 200_001))[0].max(axis=0)
    limit = np.full(5, np.inf)
    limit[k] = most[k] * (1 + 1e-7)
    bounds, undecided, broken = _limits_proof(piece[None], limit, None)
    assert not broken
    assert bounds[k] >= most[k] * (1 - 1e-9)  # still a bound
    if undecided == 0:
        assert bounds[k] <= limit[k] * (1 + 1e-6)


@settings(max_examples=30, deadline=None)
@given(pieces=knots, scale=st.floats(0.3, 3.0))
def test_within_finite_limits_proven_means_within_them_on_dense_samples(
        pieces: list[tuple[float, float, float]], scale: float) -> None:
    """Limits near the curve's own maxima (scaled), so the proof subdivides and uses the
    polynomial slope test: a curve proven within them is within them on dense samples (K tau
    where the curvature is above KTAU_FLAT), and one whose samples break them is not
    proven."""
    import flypath.bezier3d as b3

    route = _route(pieces)
    curve = to_curve3d(route)
    _, values = sample_curve3d(curve, 400)
    turning = values[:, 0] > b3.KTAU_FLAT
    most = np.array([values[:, 0].max(), values[turning, 1].max(initial=0.0),
                     values[:, 2].max(), values[:, 3].max()])
    keys = ("kappa_max", "kappa_tau_max", "climb_slope", "descent_slope")
    limits = {k: float(m * scale) if m > 0 else math.inf for k, m in zip(keys, most,
                                                                        strict=True)}
    cert = certify_curve3d(_roofs_scene([], 100.0), curve, route, limits)
    lim = np.array([limits[k] for k in keys]) * (1 + 1e-6)
    within = bool((most <= lim).all())
    if cert.within_limits:
        assert within
    if not within:
        assert not cert.within_limits


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), size=st.sampled_from([300.0, 400.0]))
def test_every_plan_3d_curve_is_clear_and_within_the_limits_on_exact_geometry(
        seed: int, size: float) -> None:
    """Verify, don't trust: on random tall cities, a plan_3d route's proven curve is checked
    on dense samples of the curve itself: its horizontal parts against what reaches its top
    (the exact 2-D verification), its points against the lower roofs at their own altitude,
    its curvature and slopes, and the jerk across its plane (where it turns, flown with the
    route's speed profile), against the vehicle's limits."""
    import flypath.bezier3d as b3
    from flypath.checking import verify_path
    from flypath.route3d import top_layer

    d = generate_city(size, seed=seed, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30, "max": 90}
    p = plan_3d(load_scenario(d), altitudes=[30.0, 60.0])
    assume(p.success)  # a city drawn without a route at these altitudes proves nothing
    curve, scene = p.curve, p.scene
    top = float(curve.ctrl[..., 2].max())
    assert not verify_path(top_layer(scene, top).world(),
                           curve.horizontal(p.route.segments), 1000).collides
    pts, values = sample_curve3d(curve, 400, p.route, flown_profile(p.route, LIMITS))
    margin = float(scene.safety_margin)
    roofs = Roofs.of_scene(scene, margin, below=top)
    ip, io = roofs.near(pts[:, :2], margin)
    assert not (pts[ip, 2] < roofs.ceilings[io]).any()
    lim = np.array([LIMITS[k] for k in ("kappa_max", "climb_slope", "descent_slope",
                                        "j_max")]) * (1 + 1e-6)
    turning = values[:, 0] > b3.KTAU_FLAT
    assert (values[:, [0, 2, 3]].max(axis=0) <= lim[:3]).all()
    assert values[turning, 4].max(initial=0.0) <= lim[3]
