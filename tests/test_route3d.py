"""3-D routes (flypath.route3d, flypath.plan3d): the altitude profile and its bounds, the 3-D
curvature and torsion against finite differences, the check against roofs, the planner on
generated and real (OSM) scenes with heights, and everything downstream (the route file,
missions and setpoints at the profile's altitudes, the command line)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.cli import main
from flypath.errors import FlypathError
from flypath.geometry import bezier
from flypath.path import read_path
from flypath.plan3d import TRIP_TIE, lower_bound_3d, plan_3d, route_of, route_record
from flypath.route3d import (
    Q_CURV,
    Q_RATE,
    Q_SLOPE,
    SPLIT,
    VERTICAL_MIN_M,
    Profile,
    Roofs,
    Route3D,
    Route3DError,
    build_profile,
    ramp_length,
    ramp_rise,
    route_limits,
    sample_route,
    verify_route3d,
)
from flypath.vehicle import Vehicle, get_vehicle
from flypath.world.generate import generate_city
from flypath.world.scenario import Scenario, load_scenario

HELSINKI = Path(__file__).parents[1] / "benchmarks" / "data" / "osm" / "helsinki-buildings.geojson"


def _banded(scene: Scenario, lo: float = 30.0, hi: float = 90.0, **ends: float) -> Scenario:
    d = scene.to_dict()
    d["altitude"] = {"min": lo, "max": hi, **ends}
    return load_scenario(d)


@pytest.fixture(scope="module")
def city() -> Scenario:
    return _banded(generate_city(400, seed=0, heights=(5.0, 100.0)))


@pytest.fixture(scope="module")
def city_plan(city: Scenario):  # type: ignore[no-untyped-def]
    return plan_3d(city, altitudes=[30.0, 60.0])


# -- the profile -------------------------------------------------------------------------------

def test_profile_is_c2_and_its_derivatives_are_those_of_its_values() -> None:
    prof = Profile(np.array([0.0, 40.0, 100.0, 180.0]), np.array([5.0, 30.0, 30.0, 12.0]))
    for knot in prof.s[1:-1]:
        for order in (0, 1, 2):
            left, right = prof.at(knot - 1e-9, order), prof.at(knot + 1e-9, order)
            assert left == pytest.approx(right, abs=1e-6)
    s = np.linspace(0.5, 179.5, 500)
    h = 1e-4
    for order in (1, 2, 3):
        fd = (prof.at(s + h, order - 1) - prof.at(s - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(prof.at(s, order), fd, atol=1e-5)
    assert prof.at(0.0) == 5.0 and prof.at(180.0) == 12.0 and prof.at(70.0) == 30.0


@pytest.mark.parametrize("s, z, said", [
    ([0.0], [1.0], ">= 2 knots"), ([0.0, 1.0], [1.0], "one altitude, one slope"),
    ([1.0, 2.0], [1.0, 1.0], "start at 0"), ([0.0, 2.0, 2.0], [1.0, 1.0, 1.0], "increase"),
    ([0.0, 1.0], [1.0, -1.0], ">= 0"), ([0.0, math.nan], [1.0, 1.0], "finite")])
def test_a_bad_profile_is_refused(s: list[float], z: list[float], said: str) -> None:
    with pytest.raises(Route3DError, match=said):
        Profile(np.array(s), np.array(z))


@settings(max_examples=200)
@given(rise=st.floats(0.5, 120.0), slope=st.floats(0.05, 2.0), zpp=st.floats(0.005, 0.5),
       zppp=st.one_of(st.just(math.inf), st.floats(1e-4, 0.5)))
def test_a_ramp_of_the_shortest_run_keeps_its_slope_and_vertical_curvature_and_its_rate(
        rise: float, slope: float, zpp: float, zppp: float) -> None:
    run = ramp_length(rise, slope, zpp, zppp)
    assert ramp_rise(run, slope, zpp, zppp) == pytest.approx(rise, rel=1e-9)
    prof = Profile(np.array([0.0, run]), np.array([0.0, rise]))
    s = np.linspace(0.0, run, 4001)
    used = (np.abs(prof.at(s, 1)).max() / slope, np.abs(prof.at(s, 2)).max() / zpp,
            np.abs(prof.at(s, 3)).max() / zppp)
    assert max(used) <= 1 + 1e-6
    assert max(used) == pytest.approx(1.0, rel=1e-4)  # and a bound is reached: the shortest
    unit = Profile(np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    for order, q in ((1, Q_SLOPE), (2, Q_CURV), (3, Q_RATE)):
        assert q == pytest.approx(np.abs(unit.at(s / run, order)).max(), rel=1e-5)


# -- curvature and torsion ---------------------------------------------------------------------

def _turning_route() -> Route3D:
    """A quarter turn of radius 50 m (one cubic) after 60 m straight, climbing from 5 to 35 m
    across the turn."""
    k = 4.0 / 3.0 * math.tan(math.pi / 8)
    r = 50.0
    straight = bezier.straight(np.array([[0.0, 0.0]]), np.array([[60.0, 0.0]]))[0]
    arc = np.array([[60.0, 0.0], [60.0 + k * r, 0.0], [60.0 + r, r - k * r], [60.0 + r, r]])
    segs = np.stack([straight, arc])
    length = float(bezier.arc_length(segs).sum())
    prof = Profile(np.array([0.0, 30.0, length]), np.array([5.0, 5.0, 35.0]))
    return Route3D(segs, prof, 0.0, 0.0, 35.0)


def test_curvature_and_torsion_match_finite_differences_of_the_3d_curve() -> None:
    route = _turning_route()
    smp = sample_route(route, 4000)
    p = smp.points
    # derivatives in the 3-D arc length, by central differences on the dense samples
    d = np.gradient(p, smp.s3, axis=0)
    dd = np.gradient(d, smp.s3, axis=0)
    ddd = np.gradient(dd, smp.s3, axis=0)
    inner = np.ones(len(p), bool)  # away from the ends and the joint (a curvature jump)
    inner[:200] = inner[-200:] = inner[3800:4200] = False
    c = np.cross(d, dd)
    k_fd = np.linalg.norm(c, axis=1) / np.linalg.norm(d, axis=1) ** 3
    np.testing.assert_allclose(smp.kappa[inner], k_fd[inner], atol=2e-4)
    turning = (smp.kappa > 0.005) & inner
    with np.errstate(divide="ignore", invalid="ignore"):  # where the curve is straight
        tau_fd = (c * ddd).sum(axis=1) / (np.linalg.norm(c, axis=1) ** 2)
    np.testing.assert_allclose(smp.tau[turning], tau_fd[turning], atol=2e-3)
    assert np.abs(smp.tau[turning]).max() > 1e-3  # the climb in the turn twists the curve


@settings(max_examples=100)
@given(rise=st.floats(1.0, 60.0), start=st.one_of(st.just(0.0), st.floats(0.01, 0.8)),
       bend=st.floats(-0.4, 0.4))
def test_the_3d_curvature_is_within_the_horizontal_and_vertical_split(
        rise: float, start: float, bend: float) -> None:
    """K^2 <= kappa_h^2 + z''^2 (the bound the planner's split rests on), on a curved
    segment with a climb across it."""
    seg = np.array([[[0.0, 0.0], [40.0, 0.0], [80.0, 40.0 * bend], [120.0, 80.0 * bend]]])
    length = float(bezier.arc_length(seg).sum())
    s0 = start * length
    prof = Profile(np.array([0.0, s0, length]) if s0 > 0 else np.array([0.0, length]),
                   np.array([5.0, 5.0, 5.0 + rise]) if s0 > 0 else np.array([5.0, 5.0 + rise]))
    smp = sample_route(Route3D(seg, prof, 0.0, 0.0, 5.0 + rise), 2000)
    t = np.linspace(0.0, 1.0, 2001)
    kh = bezier.curvature(seg, t)[0]
    zpp = prof.at(smp.s, 2)
    assert (smp.kappa <= np.sqrt(kh**2 + zpp**2) * (1 + 1e-9) + 1e-12).all()
    assert (np.abs(smp.kappa_tau) < np.inf).all()


# -- roofs and the profile --------------------------------------------------------------------

def _street(roof_at: float, roof_h: float, *, margin: float = 2.0, length: float = 380.0
            ) -> tuple[Scenario, np.ndarray]:
    """A straight street of ``length`` along y = 50 over one low building across it at
    x = roof_at, a tall wall beside it; band 20-60 m."""
    end = 10.0 + length
    d = {"name": "street", "bounds": {"min": [0, 0], "max": [end + 10, 100]}, "start": [10, 50],
         "goal": [end, 50], "safety_margin": margin, "altitude": {"min": 20, "max": 60},
         "obstacles": [{"type": "rect", "min": [roof_at, 30], "max": [roof_at + 20, 70],
                        "height": roof_h},
                       {"type": "rect", "min": [150, 80], "max": [200, 100]}]}
    scene = load_scenario(d)
    segs = bezier.straight(np.array([[10.0, 50.0]]), np.array([[end, 50.0]]))
    return scene, segs


def _profile(scene: Scenario, segs: np.ndarray, cruise: float, v: Vehicle,
             shape: str = "ramps") -> Profile | None:
    roofs = Roofs.of(scene.obstacles, scene.heights, scene.safety_margin, below=cruise)
    return build_profile(segs, roofs, margin=scene.safety_margin, cruise=cruise,
                         start_z=scene.start_altitude, goal_z=scene.goal_altitude,
                         kappa_max=v.kappa_max, slope_up=v.slope_max(True),
                         slope_down=v.slope_max(False), hover=v.can_hover, shape=shape,
                         sigma_max=v.sigma_max)


def test_the_take_off_is_as_low_as_the_roofs_along_the_climb_allow() -> None:
    v = get_vehicle()
    open_scene, segs = _street(300.0, 15.0)  # the roof is far from the take-off
    prof = _profile(open_scene, segs, 40.0, v)
    assert prof is not None and prof.z[0] == pytest.approx(VERTICAL_MIN_M)
    near_scene, _ = _street(20.0, 15.0)  # a 15 m roof 8 m ahead of the start
    near = _profile(near_scene, segs, 40.0, v)
    assert near is not None and near.z[0] > VERTICAL_MIN_M + 1.0
    for scene, p in ((open_scene, prof), (near_scene, near)):
        route = Route3D(segs, p, 0.0, 0.0, 40.0)
        ver = verify_route3d(scene, route, route_limits(v))
        assert ver.ok and ver.roof_hits == 0
        assert ver.climb_slope_max <= v.slope_max(True) * (1 + 1e-6)
        assert ver.descent_slope_max <= v.slope_max(False) * (1 + 1e-6)
    # lower by 10 cm at the take-off: the climb meets the roof's margin
    low = Profile(near.s, near.z - np.r_[0.5, np.zeros(near.z.size - 1)])
    bad = verify_route3d(near_scene, Route3D(segs, low, 0.0, 0.0, 40.0), route_limits(v))
    assert bad.collides and bad.roof_hits > 0 and bad.min_roof_clearance_m < 0
    assert bad.first_hit_point is not None and 20.0 - 2.0 <= bad.first_hit_point[0] <= 42.0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dist=st.sampled_from([1e-9, 0.5, 2.25, 10.0]),
       walk=st.booleans())
def test_roofs_near_finds_every_pair_a_brute_force_does(seed: int, dist: float,
                                                        walk: bool) -> None:
    """Roofs.near (runs of points to the tree, then exact distances) against every point's
    distance to every footprint (rectangles, circles, polygons): the same pairs, by point;
    on points along a walk (a route's samples) and scattered over the map."""
    from flypath.world.obstacles import Circle, Polygon, Rect

    rng = np.random.default_rng(seed)
    obs = []
    for _ in range(int(rng.integers(1, 30))):
        x, y = rng.uniform(0, 300, 2)
        kind = rng.integers(3)
        obs.append(Rect((x, y), (x + rng.uniform(1, 30), y + rng.uniform(1, 30))) if kind == 0
                   else Circle((x, y), float(rng.uniform(0.5, 20))) if kind == 1
                   else Polygon(tuple(map(tuple, [[x, y], [x + 20, y + 3], [x + 5, y + 15]]))))
    roofs = Roofs.of(tuple(obs), tuple(rng.uniform(5, 50, len(obs))), 2.0)
    n = int(rng.integers(1, 300))
    xy = np.cumsum(rng.normal(0, 1.5, (n, 2)), axis=0) + 150 if walk \
        else rng.uniform(-20, 320, (n, 2))
    ip, io = roofs.near(xy, dist)
    d = np.array([[float(shapely.distance(shapely.Point(p), g)) for g in roofs.geoms]
                  for p in xy]) - roofs.radius
    want = np.argwhere(d < dist)
    assert sorted(zip(ip.tolist(), io.tolist(), strict=True)) == [tuple(w) for w in want.tolist()]
    assert (np.diff(ip) >= 0).all()  # by point


def test_route_floor_samples_are_at_most_the_spacing_apart_and_measure_the_route() -> None:
    """route_floor samples each segment at its own step: consecutive samples at most the
    spacing apart, the distance at each segment's end its arc length so far, ends exact."""
    from flypath.route3d import route_floor

    segs = bezier.straight(np.array([[0.0, 0.0], [300.0, 0.0], [300.0, 2.0]]),
                           np.array([[300.0, 0.0], [300.0, 2.0], [310.0, 40.0]]))
    segs[2, 1] = [303.0, 10.0]  # a curved one
    roofs = Roofs.of((), (), 2.0)
    s, floor = route_floor(segs, roofs, 2.0, spacing=0.5)
    total = np.cumsum(bezier.arc_length(segs))
    assert s[-1] == pytest.approx(total[-1], rel=1e-12) and s[0] == 0.0
    assert (np.diff(s) > 0).all() and np.diff(s).max() <= 0.5 * (1 + 1e-9)
    for end in total[:-1]:
        assert np.abs(s - end).min() < 1e-9  # a sample at every joint
    assert len(s) < 2 * total[-1] / 0.5 + 40 and not floor.any()  # not one step for all


@settings(max_examples=200)
@given(roofs=st.lists(st.tuples(st.floats(15.0, 560.0), st.floats(-25.0, 25.0),
                                st.floats(3.0, 40.0), st.floats(1.0, 55.0)),
                      min_size=1, max_size=8),
       cruise=st.floats(30.0, 60.0), start_z=st.floats(0.0, 10.0),
       vehicle=st.sampled_from(["delivery-quad", "heavy-lift"]))
def test_every_built_profile_clears_random_roofs_within_the_limits(
        roofs: list[tuple[float, float, float, float]], cruise: float, start_z: float,
        vehicle: str) -> None:
    """Random low buildings (x, offset across the street, width, height) along a 600 m street:
    the profile (when there is one) passes the 3-D verification and every limit."""
    v = get_vehicle(vehicle)
    obstacles = [{"type": "rect", "min": [x, 50 + dy - w / 2], "max": [x + w, 50 + dy + w / 2],
                  "height": h} for x, dy, w, h in roofs
                 if not (x - 2.5 < 10 < x + w + 2.5 or x - 2.5 < 610 < x + w + 2.5)
                 and h + 2.0 < cruise]  # lower than the layer: the straight street is its route
    scene = load_scenario({
        "name": "street", "bounds": {"min": [0, 0], "max": [620, 100]}, "start": [10, 50],
        "goal": [610, 50], "safety_margin": 2.0, "obstacles": obstacles,
        "altitude": {"min": 20, "max": 90, "start": start_z}})
    segs = bezier.straight(np.array([[10.0, 50.0]]), np.array([[610.0, 50.0]]))
    prof = _profile(scene, segs, cruise, v)
    assert prof is not None  # a hovering vehicle always has one (vertical legs) on 600 m
    ver = verify_route3d(scene, Route3D(segs, prof, start_z, 0.0, cruise), route_limits(v))
    assert ver.ok, (ver.roof_hits, ver.first_hit_point, ver.kappa_max, ver.climb_slope_max)


def test_a_level_route_under_a_roof_collides_and_one_over_it_does_not() -> None:
    v = get_vehicle()
    scene, segs = _street(200.0, 25.0)
    under = Route3D(segs, Profile.level(380.0, 26.0), 0.0, 0.0, 26.0)  # 1 m under 25 + 2
    over = Route3D(segs, Profile.level(380.0, 27.5), 0.0, 0.0, 27.5)
    assert verify_route3d(scene, under, route_limits(v)).collides
    assert not verify_route3d(scene, over, route_limits(v)).collides


def _banded_street() -> tuple[dict[str, float], Scenario, np.ndarray, float, float]:
    """The default vehicle's limits, the 200 m street with a 10 m roof banded 30-90 m, and the
    climbs' vertical curvature and its rate."""
    lim = route_limits(get_vehicle())
    scene, segs = _street(200.0, 10.0)
    return (lim, _banded(scene), segs, math.sqrt(1.0 - SPLIT**2) * lim["kappa_max"],
            math.sqrt(1.0 - SPLIT**2) * lim["kappa_tau_max"])


def test_a_route_below_the_band_floor_mid_route_is_out_of_the_band() -> None:
    """A route over low roofs that dips under the band's 30 m floor between its climb-out and
    its approach fails the band (the exact check's verdict); the same route at the floor
    passes; the plan's own route holds it."""
    lim, scene, segs, zpp, zppp = _banded_street()
    up, down = (ramp_length(25.0, lim[k], zpp, zppp) for k in ("climb_slope", "descent_slope"))
    ver = {}
    for key, mid in (("ok", 30.0), ("dip", 25.0)):  # the steepest ramps up and down
        prof = Profile(np.array([0.0, up, 150.0, 180.0, 210.0, 380.0 - down, 380.0]),
                       np.array([5.0, 30.0, 30.0, mid, 30.0, 30.0, 5.0]), np.zeros(7))
        ver[key] = verify_route3d(scene, Route3D(segs, prof, 0.0, 0.0, 30.0), lim)
    assert ver["ok"].floor_held and ver["ok"].in_band and ver["ok"].ok
    assert not ver["dip"].floor_held and not ver["dip"].in_band and not ver["dip"].ok
    assert not ver["dip"].collides and ver["dip"].within_limits


def test_the_3d_check_holds_the_vertical_curvature_rate() -> None:
    """A 1 m step up over 8 m mid-route, within the slope and the vertical curvature: its
    third derivative (60 rise / run^3 for the smoothstep, 0.117 1/m^2) is 4.6x the vertical
    share of the curvature-rate limit, and the 3-D check says so, exactly; over the run
    :func:`ramp_length` gives it, it passes."""
    lim, scene, segs, zpp, zppp = _banded_street()
    up = ramp_length(25.0, lim["climb_slope"], zpp, zppp)
    down = ramp_length(26.0, lim["descent_slope"], zpp, zppp)
    ver = {}
    for key, run in (("fast", 8.0), ("slow", ramp_length(1.0, lim["climb_slope"], zpp, zppp))):
        assert 1.0 <= ramp_rise(run, lim["climb_slope"], zpp, math.inf)  # slope, z'' allow it
        prof = Profile(np.array([0.0, up, 150.0, 150.0 + run, 380.0 - down, 380.0]),
                       np.array([5.0, 30.0, 30.0, 31.0, 31.0, 5.0]))
        ver[key] = verify_route3d(scene, Route3D(segs, prof, 0.0, 0.0, 31.0), lim)
        assert ver[key].vertical_rate_max == pytest.approx(60.0 / run**3, rel=1e-9)
    assert not ver["fast"].within_limits and not ver["fast"].ok
    assert ver["fast"].climb_slope_max <= lim["climb_slope"]
    assert ver["slow"].within_limits and ver["slow"].ok
    assert ver["slow"].vertical_rate_max == pytest.approx(zppp, rel=1e-9)


def test_a_vehicle_that_cannot_hover_climbs_out_from_the_ground_or_has_no_profile() -> None:
    fw = get_vehicle("fixed-wing")
    scene, segs = _street(600.0, 10.0, length=1000.0)
    prof = _profile(scene, segs, 30.0, fw)  # climbs 30 m over 333 m, descends over 503 m
    assert prof is not None and prof.z[0] == 0.0 and prof.z[-1] == 0.0
    ver = verify_route3d(scene, Route3D(segs, prof, 0.0, 0.0, 30.0), route_limits(fw))
    assert ver.ok and ver.climb_slope_max == pytest.approx(fw.slope_max(True), rel=1e-3)
    short, short_segs = _street(300.0, 10.0)  # 380 m: too short to climb and descend 30 m
    assert _profile(short, short_segs, 30.0, fw) is None
    blocked, bsegs = _street(20.0, 15.0, length=1000.0)  # a 17 m roof 8 m ahead: no climb
    assert _profile(blocked, bsegs, 30.0, fw) is None


def test_the_cruise_must_be_above_the_ends() -> None:
    scene, segs = _street(300.0, 10.0)
    roofs = Roofs.of(scene.obstacles, scene.heights, 2.0)
    with pytest.raises(Route3DError, match="no higher than the cruise"):
        build_profile(segs, roofs, margin=2.0, cruise=20.0, start_z=30.0, goal_z=0.0,
                      kappa_max=0.5, slope_up=0.5, slope_down=0.3, sigma_max=0.1)


# -- the planner ------------------------------------------------------------------------------

def test_plan_3d_finds_a_verified_route_within_every_limit(city, city_plan) -> None:  # type: ignore[no-untyped-def]
    p = city_plan
    assert p.success and p.route is not None and p.verification is not None
    v = p.verification
    assert v.ok and v.within_limits and not v.collides and v.floor_held
    lim = route_limits(get_vehicle())
    assert v.kappa_max <= lim["kappa_max"] and 0.0 < v.jerk_across_max <= lim["j_max"]
    assert v.climb_slope_max <= lim["climb_slope"] * (1 + 1e-6)
    # the horizontal route was planned with the split's share of the curvature limit
    assert bezier.curvature(p.route.segments, np.linspace(0, 1, 200)).max() \
        <= SPLIT * lim["kappa_max"] * (1 + 1e-6)
    # the fastest: of the trips computed, the shortest route within TRIP_TIE of the least, and
    # no other candidate's bound below that (their trips were not needed); the bound is below
    # every trip computed
    found = [c for c in p.candidates if c.found]
    timed = [c for c in found if not math.isnan(c.trip_s)]
    least = min(c.trip_s for c in timed)
    best = min((c for c in timed if c.trip_s <= least * (1 + TRIP_TIE)),
               key=lambda c: (c.length_m, c.trip_s))
    assert p.route.cruise_m == best.altitude_m and p.trip_s == best.trip_s
    assert all(c.trip_bound_s >= least * (1 + TRIP_TIE) for c in found if math.isnan(c.trip_s))
    assert all(c.trip_bound_s <= c.trip_s for c in timed) and len(timed) < len(found)
    assert p.length_m >= lower_bound_3d(city, step=15.0) - 1e-6


def test_the_shortest_objective_is_no_longer_than_the_fastest(city, city_plan) -> None:  # type: ignore[no-untyped-def]
    short = plan_3d(city, altitudes=[30.0, 60.0], objective="length")
    assert short.length_m <= city_plan.length_m + 1e-9
    assert short.length_m == min(c.length_m for c in short.candidates if c.found)
    with pytest.raises(FlypathError, match="objective"):
        plan_3d(city, objective="fast")


def test_a_goal_walled_in_has_no_route_and_the_lower_layers_are_not_tried() -> None:
    scene, _ = _street(200.0, 10.0)
    d = scene.to_dict()
    d["obstacles"] += [{"type": "rect", "min": a, "max": b} for a, b in (  # walls, no height
        ([370, 30], [410, 34]), ([370, 66], [410, 70]), ([370, 30], [374, 70]),
        ([406, 30], [410, 70]))]
    p = plan_3d(load_scenario(d), altitudes=[25.0, 40.0, 60.0])
    assert p.route is None and not p.success
    assert [c.altitude_m for c in p.candidates] == [60.0] and not p.candidates[0].found
    assert math.isinf(lower_bound_3d(load_scenario(d), step=20.0))


def test_the_lower_bound_takes_the_best_of_every_highest_altitude() -> None:
    scene, _ = _street(200.0, 25.0)
    lb = lower_bound_3d(scene, step=10.0)
    # flying over at 30+ (climbing 2 x 30) or around under it: the straight street is free
    # horizontally at every layer, so the bound climbs only to the band's floor (20 m)
    assert lb == pytest.approx(math.hypot(380.0, 40.0), rel=1e-6)
    high = _banded(scene, 40.0, 60.0, goal=10.0)
    assert lower_bound_3d(high, step=10.0) == pytest.approx(math.hypot(380.0, 70.0), rel=1e-6)


def test_plan_3d_on_a_real_osm_scene_with_heights() -> None:
    from flypath.world.importers import import_geojson

    d = import_geojson(HELSINKI, origin=(60.164, 24.935), start=[526.0, 1570.0],
                       goal=[332.0, 716.0])
    scene = _banded(load_scenario(d))
    assert sum(h is not None for h in scene.heights) >= 100
    p = plan_3d(scene, altitudes=[30.0, 75.0])
    assert p.success and p.verification is not None and p.verification.ok
    assert p.length_m >= lower_bound_3d(scene, step=45.0)


# -- downstream -------------------------------------------------------------------------------

def test_the_route_file_holds_the_route_and_reads_back(city_plan, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from flypath.path import write_path

    rec = route_record(city_plan, scenario="city", seed=0)
    path = tmp_path / "r.json"
    write_path(path, rec)
    pf = read_path(path)
    back = route_of(pf.record, pf.segments)
    assert back is not None and pf.record["params"]["altitude_m"] == city_plan.route.cruise_m
    np.testing.assert_array_equal(back.profile.z, city_plan.route.profile.z)
    assert pf.record["route3d"]["verification"]["ok"] is True
    broken = json.loads(path.read_text())
    broken["route3d"]["profile"]["s"][-1] += 50.0
    with pytest.raises(Route3DError, match="spans"):
        route_of(broken, pf.segments)


def test_mission_waypoints_follow_the_profile_within_the_tolerance(city_plan) -> None:  # type: ignore[no-untyped-def]
    from flypath.export import build_mission, profile_waypoints
    from flypath.world.geo import LocalFrame

    route = city_plan.route
    tol = 0.05
    pts, alts = profile_waypoints(route.segments, route, tol)
    smp = sample_route(route, 400)
    # along the polyline, its altitude at each dense sample's distance (chord lengths)
    chord = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]
    z_line = np.interp(smp.s * chord[-1] / smp.s[-1], chord, alts)
    assert np.abs(z_line - (smp.points[:, 2] - route.start_z)).max() <= tol
    m = build_mission(route.segments, LocalFrame(60.0, 25.0), alt=math.nan, tolerance=tol,
                      route3d=route)
    takeoff = m.items[1]
    assert takeoff.alt == pytest.approx(route.profile.z[0] - route.start_z)
    wps = [it for it in m.items[2:-1] if it.command == 16]
    np.testing.assert_allclose([w.alt for w in wps], alts[1:])
    assert m.items[-1].command == 21  # lands from the profile's end (a goal on the ground)


def test_offboard_setpoints_climb_with_the_profile(city_plan) -> None:  # type: ignore[no-untyped-def]
    from flypath.export import offboard_setpoints
    from flypath.trajectory import SpeedLimits

    route, v = city_plan.route, get_vehicle()
    sp = offboard_setpoints(route.segments, 20.0, limits=SpeedLimits.for_vehicle(v),
                            route3d=route)
    z = sp.position[:, 2]
    assert z[0] == pytest.approx(route.profile.z[0]) and z[-1] == pytest.approx(
        route.profile.z[-1])
    # the vertical speed is the altitude's rate, within the vehicle's climb and descent
    dz = np.gradient(z, sp.t)
    np.testing.assert_allclose(sp.velocity[:, 2], dz, atol=0.15)
    assert sp.velocity[:, 2].max() <= v.climb_mps * (1 + 1e-3)
    assert -sp.velocity[:, 2].min() <= v.descent_mps * (1 + 1e-3)
    # and the 3-D speed within v_max
    assert np.linalg.norm(sp.velocity, axis=1).max() <= v.v_max * (1 + 1e-3)


def test_plan3d_command_and_export(city: Scenario, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    scene = tmp_path / city.name  # the route names it; export re-verifies on it from there
    scene.write_text(json.dumps(city.to_dict()))
    out = tmp_path / "r.json"
    assert main(["plan3d", str(scene), "--altitudes", "30,60", "--out", str(out),
                 "--no-plot"]) == 0
    line = capsys.readouterr().out
    assert "route found" in line and "clear of every wall and roof" in line
    assert "pieces of degree 7): proven clear" in line
    curve = read_path(out).record["route3d"]["curve"]
    assert curve["certificate"]["ok"] is True and curve["degree"] == 7
    assert len(curve["control_points"]) == curve["certificate"]["pieces"]
    csv_out = tmp_path / "r.csv"
    assert main(["export", str(out), "--format", "csv", "--origin", "60,25",
                 "--out", str(csv_out)]) == 0
    rows = list(csv.DictReader(csv_out.open()))
    alts = [float(r["alt"]) for r in rows]
    block = read_path(out).record["route3d"]
    # the taut profile climbs no higher than the roofs need: its top, within the cruise
    assert max(alts) == pytest.approx(max(block["profile"]["z"]), abs=1e-3)
    assert max(alts) <= block["cruise_m"] + 1e-9
    assert min(alts) < max(alts)
    assert main(["export", str(out), "--alt", "50", "--origin", "60,25"]) == 2
    assert "its own altitudes" in capsys.readouterr().err
    # a profile lowered into the roofs is refused at export (re-verified in 3-D)
    rec = json.loads(out.read_text())
    rec["route3d"]["profile"]["z"] = [0.5 for _ in rec["route3d"]["profile"]["z"]]
    rec["route3d"]["profile"].pop("dz", None)  # level at 0.5 m
    low = tmp_path / "low.json"
    low.write_text(json.dumps(rec))
    assert main(["export", str(low), "--format", "csv", "--origin", "60,25",
                 "--out", str(tmp_path / "low.csv")]) == 2
    assert "3-D verification" in capsys.readouterr().err


def test_plan3d_with_g2_bezier_rrt_layers_is_curvature_continuous_and_proven(
        city: Scenario, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """The 3-D g2-bezier-rrt: its layer's route (curvature-continuous joints) lifted by the C2
    profile, so the 3-D curvature is continuous; verified and certified in 3-D."""
    scene = tmp_path / city.name
    scene.write_text(json.dumps(city.to_dict()))
    out = tmp_path / "g2.json"
    assert main(["plan3d", str(scene), "--planner", "g2-bezier-rrt", "--altitudes", "60",
                 "--out", str(out), "--no-plot"]) == 0
    line = capsys.readouterr().out
    assert "route found" in line and "certified: proven clear" in line
    pf = read_path(out)
    assert pf.record["planner"] == "g2-bezier-rrt"
    assert pf.record["route3d"]["certificate"]["ok"] is True
    # and its 3-D Bézier curve: proven, curvature-continuous where its pieces meet
    curve = pf.record["route3d"]["curve"]["certificate"]
    assert curve["ok"] is True and curve["join_curvature_gap"] <= 1e-5
    route = route_of(pf.record, pf.segments)
    assert route is not None
    # the horizontal curvature (signed) matches across every joint, and the profile is C2
    k = bezier.curvature(pf.segments, np.array([0.0, 1.0]), signed=True)
    np.testing.assert_allclose(k[1:, 0], k[:-1, 1], atol=1e-6)
    smp = sample_route(route, 200)
    # no jump: between samples the 3-D curvature changes within the vehicle's curvature rate
    rate = np.abs(np.diff(smp.kappa)) / np.diff(smp.s3)
    assert rate.max() <= route_limits(get_vehicle())["kappa_tau_max"]


def test_plan3d_refuses_a_scene_without_heights(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["plan3d", "medium", "--no-plot", "--out", "/dev/null"]) == 2
    assert "no building heights" in capsys.readouterr().err


# -- no-fly zones with a floor or a ceiling ----------------------------------------------------

def _zoned(zone: dict, **extra) -> Scenario:  # type: ignore[type-arg]
    """A 380 m street (y = 50) across a map 100 m wide, with one no-fly ``zone``."""
    return load_scenario({
        "name": "zoned", "bounds": {"min": [0, 0], "max": [400, 100]}, "start": [10, 50],
        "goal": [390, 50], "safety_margin": 2.0, "altitude": {"min": 20, "max": 90},
        "obstacles": [], "zones": [zone], **extra})


def test_a_zone_floor_and_ceiling_round_trip_and_are_checked() -> None:
    across = {"type": "rect", "min": [150, 0], "max": [200, 100]}
    scene = _zoned({**across, "name": "crane", "ceiling": 20})
    z = scene.zones[0]
    assert (z.floor, z.ceiling) == (0.0, 20.0)
    assert load_scenario(scene.to_dict()).zones[0].ceiling == 20.0
    assert [z.blocks(a, 2.0) for a in (0.0, 22.0, 22.5)] == [True, True, False]
    high = _zoned({**across, "floor": 50}).zones[0]
    assert [high.blocks(a, 2.0) for a in (47.9, 48.0, 1e4)] == [False, True, True]
    for bad, said in (({"floor": -1}, "floor"), ({"ceiling": 0}, "ceiling"),
                      ({"floor": 30, "ceiling": 30}, "above the floor"),
                      ({"height": 10}, "floor and a ceiling")):
        with pytest.raises(FlypathError, match=said):
            _zoned({**across, **bad})
    # a start under a zone's floor is allowed; one inside its altitudes is not
    over_start = {"type": "rect", "min": [0, 0], "max": [60, 100]}
    assert _zoned({**over_start, "floor": 40}).start == (10.0, 50.0)
    with pytest.raises(FlypathError, match=r"start: lies inside zones\[0\]"):
        _zoned({**over_start, "ceiling": 40})


def test_the_layer_flies_over_a_zone_under_its_ceiling_and_under_one_over_its_floor() -> None:
    across = {"type": "rect", "min": [150, 0], "max": [200, 100]}
    low = _zoned({**across, "ceiling": 20})
    assert len(low.at_altitude(21.0).zones) == 1 and len(low.at_altitude(30.0).zones) == 0
    high = _zoned({**across, "floor": 50})
    assert len(high.at_altitude(30.0).zones) == 0 and len(high.at_altitude(60.0).zones) == 1


def test_plan_3d_flies_over_a_zone_with_a_ceiling_and_proves_it() -> None:
    """A zone across the whole street up to 20 m: no way around it, over it at 30 m."""
    across = {"type": "rect", "min": [150, 0], "max": [200, 100]}
    scene = _zoned({**across, "ceiling": 20})
    p = plan_3d(scene, altitudes=[30.0])
    assert p.success and p.certificate is not None and p.certificate.ok
    smp = sample_route(p.route, 400)
    over = (smp.points[:, 0] > 148.0) & (smp.points[:, 0] < 202.0)
    assert smp.points[over, 2].min() >= 22.0  # above its ceiling plus the margin
    assert not plan_3d(_zoned(across), altitudes=[30.0]).success  # to every altitude: none
    # lowered into it, the checks find it
    low = Route3D(p.route.segments, Profile.level(p.route.profile.length, 21.0), 0.0, 0.0,
                  21.0)
    assert verify_route3d(scene, low, route_limits(get_vehicle())).collides


def test_plan_3d_cruises_under_a_zones_floor_and_the_bound_may_too() -> None:
    """Controlled airspace from 40 m up over the whole map: only a cruise below it."""
    everywhere = {"type": "rect", "min": [0, 0], "max": [400, 100], "floor": 40}
    wall = {"type": "rect", "min": [150, 0], "max": [200, 70], "height": 80.0}
    scene = _zoned(everywhere, obstacles=[wall])
    p = plan_3d(scene, altitudes=[30.0, 60.0])  # 60 m is in the zone: no route there
    assert p.success and p.route is not None and p.route.cruise_m == 30.0
    assert [c.found for c in p.candidates] == [True, False]
    assert sample_route(p.route, 200).points[:, 2].max() <= 38.0
    free = load_scenario({**scene.to_dict(), "zones": []})
    bound = lower_bound_3d(scene, step=15.0)
    assert bound == pytest.approx(lower_bound_3d(free, step=15.0))  # flown under: not in it
    assert p.length_m >= bound


def test_a_bridge_is_flown_under_below_its_base_and_over_above_its_top() -> None:
    """A bridge across the whole map, from 40 to 50 m: under it at 30 m, over it at 60 m, no
    way at 45 m."""
    bridge = {"type": "rect", "min": [150, 0], "max": [200, 100], "height": 50.0, "base": 40.0}
    scene = _zoned({"type": "circle", "center": [300, 90], "radius": 3}, obstacles=[bridge])
    assert scene.bases == (40.0,) and load_scenario(scene.to_dict()).bases == (40.0,)
    assert [len(scene.at_altitude(z).obstacles) for z in (37.9, 38.0, 52.0, 52.1)] == \
        [0, 1, 1, 0]
    p = plan_3d(scene, altitudes=[30.0, 45.0])  # 45 m first: none there, but lower there is
    assert [c.found for c in p.candidates] == [True, False]
    assert p.success and p.route.cruise_m == 30.0 and p.certificate.ok
    smp = sample_route(p.route, 400)
    under = (smp.points[:, 0] > 148.0) & (smp.points[:, 0] < 202.0)
    assert under.any() and smp.points[under, 2].max() <= 38.0
    assert plan_3d(scene, altitudes=[60.0]).success  # over it
    assert lower_bound_3d(scene, step=15.0) == pytest.approx(
        lower_bound_3d(load_scenario({**scene.to_dict(), "obstacles": []}), step=15.0))
    # a start under the bridge is allowed (it is 38 m up with its margin)
    assert _zoned({"type": "circle", "center": [300, 90], "radius": 3},
                  obstacles=[{**bridge, "min": [0, 0], "max": [60, 100]}]).start == (10.0, 50.0)


def test_plan_under_a_zones_floor_needs_an_altitude_and_says_so(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    scene = _zoned({"type": "rect", "min": [0, 0], "max": [60, 100], "floor": 40})
    path = tmp_path / "zf.json"
    path.write_text(json.dumps(scene.to_dict()))
    out = str(tmp_path / "r.json")
    assert main(["plan", str(path), "--no-plot", "--out", out]) == 1
    assert "plan below a zone's floor or a bridge with --altitude" in capsys.readouterr().out
    assert main(["plan", str(path), "--altitude", "30", "--no-plot", "--out", out]) == 0


# -- scenario and vehicle fields ---------------------------------------------------------------

def test_start_and_goal_altitudes_round_trip_and_are_checked() -> None:
    scene, _ = _street(200.0, 10.0)
    d = scene.to_dict()
    d["altitude"] = {"min": 20, "max": 60, "start": 12.0, "goal": 8.0}
    s = load_scenario(d)
    assert (s.start_altitude, s.goal_altitude) == (12.0, 8.0)
    assert load_scenario(s.to_dict()).goal_altitude == 8.0
    assert s.at_altitude(30.0).start_altitude == 12.0
    for bad in ({"start": -1}, {"goal": 61}, {"floor": 3}):
        d["altitude"] = {"min": 20, "max": 60, **bad}
        with pytest.raises(FlypathError):
            load_scenario(d)


def test_vehicle_slopes_hold_the_vertical_speeds_at_full_speed() -> None:
    for v in (get_vehicle(), get_vehicle("heavy-lift"), get_vehicle("fixed-wing")):
        for up, vz in ((True, v.climb_mps), (False, v.descent_mps)):
            g = v.slope_max(up)
            assert v.v_max * g / math.hypot(1.0, g) <= vz * (1 + 1e-12)
            assert g <= math.tan(math.radians(v.climb_angle_max_deg)) + 1e-12
    with pytest.raises(FlypathError, match="climb_angle_max_deg"):
        Vehicle(**{**get_vehicle().to_dict(), "climb_angle_max_deg": 95.0})
    with pytest.raises(FlypathError, match="descent_mps"):
        Vehicle(**{**get_vehicle().to_dict(), "descent_mps": 0.0})


@pytest.mark.parametrize("shape", ["ramps", "taut"])
def test_a_climbing_route_is_flown_in_rotorpy_within_the_flight_check(shape: str) -> None:
    """RotorPy flies the 3-D curve (its altitude from the profile, derivatives by the chain
    rule): on the track, at the reference's altitude, over the roof it climbs across; the
    ramps to the cruise, the taut profile just over the roof."""
    import rotorpy  # noqa: F401  (in the test extra: missing is a failure, not a skip)

    from flypath.sim.rotorpy_check import roof_clearance, simulate_route
    from flypath.trajectory import SpeedLimits

    v = get_vehicle()
    scene, segs = _street(25.0, 5.0, length=80.0)  # a 5 m roof 15 m ahead, 2 m margin
    prof = _profile(scene, segs, 12.0, v, shape)
    assert prof is not None and prof.z[0] == VERTICAL_MIN_M  # climbs over it along the way
    route = Route3D(segs, prof, 0.0, 0.0, 12.0)
    roofs = Roofs.of(scene.obstacles, scene.heights, 0.0, below=12.0)
    res = simulate_route(segs, scene.at_altitude(20.0).world(0.0),
                         limits=SpeedLimits.for_vehicle(v), vehicle=v, route3d=route,
                         roofs=roofs, rate_hz=50.0, settle_s=1.0)
    assert res.passed, res.failures
    ref_z = res.reference[:, 2]
    assert ref_z.min() == pytest.approx(min(prof.z), abs=1e-6)
    assert ref_z.max() == pytest.approx(prof.z.max(), abs=1e-6)
    # the ramps climb to the cruise, the taut profile to the roof's top and the margin
    assert prof.z.max() == 12.0 if shape == "ramps" else 7.0 < prof.z.max() < 7.2
    assert res.altitude_error_max_m < 0.1 and res.cross_track_max_m < 0.1
    assert 0.0 < res.roof_clearance_m < math.inf
    assert res.roof_clearance_m == roof_clearance(roofs, res.position)
