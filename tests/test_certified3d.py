"""The certified 3-D check (flypath.certified3d): the profile's exact least altitude over a
span and its closed-form bounds, proofs on a street over a roof, a real collision found, a
route grazing a roof's margin left undecided, and a property: a route proven clear has no
sample that meets a roof, and one whose samples meet a roof is never proven clear."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.certified3d import certify_route3d, profile_bounds, profile_min
from flypath.geometry import bezier
from flypath.plan3d import plan_3d, route_record
from flypath.route3d import (
    ROOF_SLACK_M,
    SPLIT,
    Profile,
    Roofs,
    Route3D,
    build_profile,
    route_limits,
    sample_route,
    verify_route3d,
)
from flypath.vehicle import get_vehicle
from flypath.world.generate import generate_city
from flypath.world.scenario import Scenario, load_scenario

LIMITS = route_limits(get_vehicle())
NO_LIMITS = {k: math.inf for k in LIMITS}

profiles = st.lists(st.tuples(st.floats(0.5, 60.0), st.floats(0.0, 80.0)), min_size=1,
                    max_size=5)


def _profile_of(pieces: list[tuple[float, float]], z0: float = 10.0) -> Profile:
    s = np.concatenate([[0.0], np.cumsum([run for run, _ in pieces])])
    return Profile(s, np.array([z0] + [z for _, z in pieces]))


@settings(max_examples=60)
@given(pieces=profiles, a=st.floats(0.0, 1.0), b=st.floats(0.0, 1.0))
def test_the_least_altitude_over_a_span_is_that_of_dense_samples(
        pieces: list[tuple[float, float]], a: float, b: float) -> None:
    prof = _profile_of(pieces)
    lo, hi = sorted((a * prof.length, b * prof.length))
    dense = prof.at(np.linspace(lo, hi, 20001)).min()
    got = profile_min(prof, np.array([lo]), np.array([hi]))[0]
    assert got <= dense + 1e-9  # a bound: never above the curve
    assert got >= dense - 1e-6 * (1.0 + prof.z.max())  # and exact


@settings(max_examples=40)
@given(pieces=profiles)
def test_the_closed_form_bounds_are_the_profiles_maxima(pieces: list[tuple[float, float]]
                                                        ) -> None:
    prof = _profile_of(pieces)
    s = np.linspace(0.0, prof.length, 200001)
    zpp, up, down = profile_bounds(prof)
    slope = prof.at(s, 1)
    assert np.abs(prof.at(s, 2)).max() == pytest.approx(zpp, rel=1e-3, abs=1e-9)
    assert max(0.0, slope.max()) == pytest.approx(up, rel=1e-4, abs=1e-9)
    assert max(0.0, -slope.min()) == pytest.approx(down, rel=1e-4, abs=1e-9)


def _street(roof_at: float, roof_h: float) -> tuple[Scenario, np.ndarray]:
    """A straight 380 m street along y = 50 over one building across it at x = roof_at."""
    scene = load_scenario({
        "name": "street", "bounds": {"min": [0, 0], "max": [400, 100]}, "start": [10, 50],
        "goal": [390, 50], "safety_margin": 2.0, "altitude": {"min": 20, "max": 60},
        "obstacles": [{"type": "rect", "min": [roof_at, 30], "max": [roof_at + 20, 70],
                       "height": roof_h}]})
    return scene, bezier.straight(np.array([[10.0, 50.0]]), np.array([[390.0, 50.0]]))


def _built(scene: Scenario, segs: np.ndarray, cruise: float) -> Profile:
    v = get_vehicle()
    roofs = Roofs.of(scene.obstacles, scene.heights, scene.safety_margin, below=cruise)
    prof = build_profile(segs, roofs, margin=scene.safety_margin, cruise=cruise,
                         start_z=0.0, goal_z=0.0, kappa_max=v.kappa_max,
                         slope_up=v.slope_max(True), slope_down=v.slope_max(False),
                         sigma_max=v.sigma_max)
    assert prof is not None
    return prof


def test_a_built_climb_over_a_near_roof_is_proven_and_a_lower_one_collides() -> None:
    scene, segs = _street(20.0, 15.0)  # a 15 m roof 8 m ahead of the take-off
    prof = _built(scene, segs, 40.0)
    cert = certify_route3d(scene, Route3D(segs, prof, 0.0, 0.0, 40.0), LIMITS)
    assert cert.ok and cert.clear and not cert.collides and cert.roof_undecided == 0
    assert cert.levels > 0  # the proof had to split the climb near the roof
    assert cert.kappa_bound <= LIMITS["kappa_max"] * (1 + 1e-9)
    assert cert.climb_slope_bound <= LIMITS["climb_slope"] * (1 + 1e-9)
    # where the street enters the roof's margin (x = 18, 8 m along), the climb keeps the slack
    # above its top plus the margin
    z_in = float(prof.at(8.0))
    assert z_in >= 17.0 + ROOF_SLACK_M
    q = float((prof.at(8.0) - prof.z[0]) / (prof.z[1] - prof.z[0]))

    def through(z: float) -> Route3D:  # the same climb, from the take-off that passes z there
        z0 = (z - prof.z[1] * q) / (1.0 - q)
        return Route3D(segs, Profile(prof.s, np.r_[z0, prof.z[1:]]), 0.0, 0.0, 40.0)

    bad = certify_route3d(scene, through(17.0 - 0.05), LIMITS)
    assert bad.collides and not bad.ok and bad.first_hit_point is not None
    x, y, z = bad.first_hit_point
    assert 18.0 <= x <= 42.0 and z < 17.0  # within the margin of the roof, below it
    assert certify_route3d(scene, through(17.0 + 0.002), LIMITS).clear  # 2 mm over: proven


def test_a_level_route_under_a_roof_fails_and_one_over_it_is_proven() -> None:
    scene, segs = _street(200.0, 25.0)
    under = certify_route3d(scene, Route3D(segs, Profile.level(380.0, 26.9), 0.0, 0.0, 26.9),
                            NO_LIMITS)
    # the roof reaches 26.9 m with its margin: the layer there holds it, and its check fails
    assert not under.clear and under.layer_reasons == ("collision",)
    over = certify_route3d(scene, Route3D(segs, Profile.level(380.0, 27.5), 0.0, 0.0, 27.5),
                           NO_LIMITS)
    assert over.clear and over.levels == 0  # every piece's least altitude is above the roof


def test_the_take_off_beside_a_roof_collides_exactly() -> None:
    """The vertical take-off at (10, 50) from the ground to 35 m, beside a 30 m building."""
    _, segs = _street(200.0, 25.0)
    route = Route3D(segs, Profile.level(380.0, 35.0), 0.0, 0.0, 35.0)

    def beside(gap: float) -> Scenario:  # the building's near side gap m from the pad
        return load_scenario({
            "name": "pad", "bounds": {"min": [0, 0], "max": [400, 100]}, "start": [5, 5],
            "goal": [395, 5], "safety_margin": 2.0,
            "obstacles": [{"type": "rect", "min": [0, 50 + gap], "max": [20, 70],
                           "height": 30.0}]})

    assert certify_route3d(beside(3.0), route, NO_LIMITS).clear  # 1 m outside the margin
    cert = certify_route3d(beside(1.5), route, NO_LIMITS)  # in the margin, from the ground up
    assert cert.collides and cert.first_hit_point == (10.0, 50.0, 0.0)
    assert verify_route3d(beside(1.5), route, NO_LIMITS).collides  # the samples agree


def _graze(height: float = 10.0, margin: float = 2.0) -> tuple[Scenario, Route3D]:
    """The parabola y = 3 + (x - 1/3)^2 / 100 (x in [-10, 10]) as a cubic, climbing from 2 m to
    20 m (11 m or so near x = 0): its least distance to the point (1/3, 0) is 3, at a
    parameter no halving reaches (t = 31/60), where a post of radius 1 and ``height``
    stands."""
    c = 1.0 / 3.0
    y0, y2 = 3 + (10 + c) ** 2 / 100, 3 + (10 - c) ** 2 / 100
    y1 = 2 * (3 + c * c / 100) - (y0 + y2) / 2  # the quadratic through y(1/2) = 3 + c^2/100
    p0, p1, p2 = np.array([-10.0, y0]), np.array([0.0, y1]), np.array([10.0, y2])
    seg = np.array([[p0, p0 / 3 + 2 * p1 / 3, 2 * p1 / 3 + p2 / 3, p2]])
    scene = load_scenario({
        "name": "post", "bounds": {"min": [-20, -10], "max": [20, 20]},
        "start": p0.tolist(), "goal": p2.tolist(), "safety_margin": margin,
        "obstacles": [{"type": "circle", "center": [c, 0], "radius": 1.0, "height": height}]})
    length = float(bezier.arc_length(seg)[0])
    return scene, Route3D(seg, Profile(np.array([0.0, length]), np.array([2.0, 20.0])), 2.0,
                          20.0, 20.0)


def test_a_route_grazing_a_roofs_margin_is_undecided_not_cleared_nor_a_collision() -> None:
    scene, route = _graze()  # at 11 m where it passes the post's margin, under its 12 m
    below = certify_route3d(scene, route, NO_LIMITS, tolerance=1e-3)
    assert not below.clear and not below.collides and below.roof_undecided > 0
    assert below.layer_failing == 0
    assert certify_route3d(*_graze(height=8.0), NO_LIMITS).clear  # over the post's 10 m
    assert certify_route3d(*_graze(margin=1.99), NO_LIMITS).clear  # 1 cm farther from it


def _curve() -> np.ndarray:
    """An S-shaped chain of two cubics from (10, 50) to (410, 50), C1 at the joint."""
    return np.array([[[10.0, 50.0], [80.0, 10.0], [140.0, 10.0], [210.0, 50.0]],
                     [[210.0, 50.0], [280.0, 90.0], [340.0, 90.0], [410.0, 50.0]]])


@settings(max_examples=60, deadline=None)
@given(roofs=st.lists(st.tuples(st.floats(30.0, 370.0), st.floats(0.0, 100.0),
                                st.floats(2.0, 30.0), st.floats(1.0, 35.0)),
                      min_size=1, max_size=6),
       pieces=st.lists(st.tuples(st.floats(5.0, 200.0), st.floats(0.0, 40.0)), min_size=1,
                       max_size=4))
def test_a_proven_route_has_no_sample_in_a_roof_and_a_colliding_one_is_never_proven(
        roofs: list[tuple[float, float, float, float]],
        pieces: list[tuple[float, float]]) -> None:
    segs = _curve()
    length = float(bezier.arc_length(segs).sum())
    runs = np.array([r for r, _ in pieces])
    s = np.concatenate([[0.0], np.cumsum(runs * length / runs.sum())])
    s[-1] = length
    prof = Profile(s, np.array([20.0] + [z for _, z in pieces]))
    top = float(prof.z.max())
    scene = load_scenario({
        "name": "roofs", "bounds": {"min": [0, 0], "max": [420, 100]}, "start": [10, 50],
        "goal": [410, 50], "safety_margin": 2.0, "altitude": {"min": 0, "max": 120},
        "obstacles": [{"type": "rect", "min": [x, y], "max": [x + w, y + w], "height": h}
                      for x, y, w, h in roofs if h + 2.0 < top]})  # lower than the top
    route = Route3D(segs, prof, 20.0, float(prof.z[-1]), top)
    cert = certify_route3d(scene, route, NO_LIMITS)
    ver = verify_route3d(scene, route, NO_LIMITS, samples=4000)
    if cert.clear:
        assert ver.roof_hits == 0 and not ver.collides
    if ver.roof_hits:
        assert not cert.clear
    if cert.collides:  # the point named is really in a roof's margin and below its top
        pt = np.array([cert.first_hit_point])
        r = Roofs.of(scene.obstacles, scene.heights, 2.0, below=top)
        ip, io = r.near(pt[:, :2], 2.0)
        assert (r.ceilings[io] > pt[ip, 2]).any()


def test_plan_3d_routes_are_proven_and_the_file_says_so() -> None:
    d = generate_city(400, seed=1, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30, "max": 90}
    p = plan_3d(load_scenario(d), altitudes=[30.0, 75.0])
    assert p.success and p.certificate is not None and p.certificate.ok
    assert p.certificate.kappa_h_certified >= SPLIT * LIMITS["kappa_max"]
    # the 3-D curvature on dense samples stays within the certified bound
    assert sample_route(p.route, 400).kappa.max() <= p.certificate.kappa_bound * (1 + 1e-9)
    block = route_record(p, scenario="city", seed=0)["route3d"]
    assert block["certificate"]["ok"] is True and block["certificate"]["roof_undecided"] == 0
