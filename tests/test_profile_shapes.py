"""Altitude profiles with slopes at their knots (flypath.route3d.Profile) and the taut profile
(build_profile(shape="taut")): derivatives, exact per-piece maxima, monotone pieces, the file
form, and on random roofs: clear of every roof, within the slopes, the vertical curvature and
its rate, and no longer than the climb to the cruise altitude (the ramps)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flypath.route3d import (
    SPLIT,
    VERTICAL_MIN_M,
    Profile,
    Roofs,
    Route3D,
    Route3DError,
    build_profile,
    holds_floor,
    length_3d,
    ramp_length,
    roof_floor,
)
from flypath.world.obstacles import Rect

KAPPA, SIGMA, UP, DOWN = 0.5, 0.1265, 0.75, 0.3145
ZPP, ZPPP = math.sqrt(1 - SPLIT**2) * KAPPA, math.sqrt(1 - SPLIT**2) * SIGMA


@st.composite
def profiles(draw: st.DrawFn) -> Profile:
    """Monotone pieces: each knot's slope of the sign of both rises beside it (0 at a top,
    a valley or a level), small enough not to turn back."""
    n = draw(st.integers(2, 6))
    runs = draw(st.lists(st.floats(1.0, 200.0), min_size=n - 1, max_size=n - 1))
    z = np.array(draw(st.lists(st.floats(0.0, 100.0), min_size=n, max_size=n)))
    s = np.r_[0.0, np.cumsum(runs)]
    chord = np.diff(z) / np.diff(s)
    left, right = np.r_[chord[0], chord], np.r_[chord, chord[-1]]
    same = np.sign(left) == np.sign(right)
    share = np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)))
    dz = np.where(same, share * np.where(np.abs(left) < np.abs(right), left, right), 0.0)
    return Profile(s, z, dz)


@settings(max_examples=60, deadline=None)
@given(prof=profiles())
def test_a_sloped_profile_is_c2_and_its_maxima_are_those_of_dense_samples(prof: Profile
                                                                          ) -> None:
    knots = prof.s
    np.testing.assert_allclose(prof.at(knots), prof.z, atol=1e-9)
    np.testing.assert_allclose(prof.at(knots, 1), prof.slopes, atol=1e-9)
    np.testing.assert_allclose(prof.at(knots, 2), 0.0, atol=1e-9)
    lo, hi = prof.piece_slopes()
    bend = prof.piece_curvature()
    for i in range(len(knots) - 1):
        s = np.linspace(knots[i], knots[i + 1], 4001)
        d1, d2 = prof.at(s, 1), prof.at(s, 2)
        assert lo[i] <= d1.min() + 1e-9 and d1.max() <= hi[i] + 1e-9
        assert d1.min() == pytest.approx(lo[i], rel=1e-5, abs=1e-6)
        assert d1.max() == pytest.approx(hi[i], rel=1e-5, abs=1e-6)
        assert np.abs(d2).max() <= bend[i] + 1e-12
        assert np.abs(d2).max() == pytest.approx(bend[i], rel=1e-4, abs=1e-9)
        z = prof.at(s)  # monotone: its extremes at the knots
        assert z.min() >= min(prof.z[i], prof.z[i + 1]) - 1e-9
        assert z.max() <= max(prof.z[i], prof.z[i + 1]) + 1e-9
    inner = np.linspace(0.0, prof.length, 997)[1:-1]
    h = 1e-5
    # the third derivative jumps at a knot
    inner = inner[np.abs(inner[:, None] - knots[None, :]).min(axis=1) > 2 * h]
    for order in (1, 2, 3):
        fd = (prof.at(inner + h, order - 1) - prof.at(inner - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(prof.at(inner, order), fd, atol=1e-4)


def test_a_piece_with_both_slopes_its_chords_is_straight_and_file_form_round_trips() -> None:
    prof = Profile(np.array([0.0, 50.0]), np.array([5.0, 25.0]), np.array([0.4, 0.4]))
    s = np.linspace(0.0, 50.0, 11)
    np.testing.assert_allclose(prof.at(s), 5.0 + 0.4 * s, atol=1e-12)
    back = Profile.from_dict(prof.to_dict())
    np.testing.assert_array_equal(back.slopes, prof.slopes)
    assert "dz" not in Profile(np.array([0.0, 9.0]), np.array([1.0, 2.0])).to_dict()


@pytest.mark.parametrize("dz, said", [
    ([-0.5, 0.0], "monotone"),      # starts down on a rise
    ([0.0, 0.1], "monotone"),       # a level piece with a slope
    ([3.0, 3.0], "monotone"),       # overshoots its rise and comes back
    ([0.1], "one slope and one second"), ([0.1, math.inf], "finite")])
def test_a_bad_sloped_profile_is_refused(dz: list[float], said: str) -> None:
    z = [0.0, 0.0] if dz == [0.0, 0.1] else [0.0, 10.0]
    with pytest.raises(Route3DError, match=said):
        Profile(np.array([0.0, 10.0]), np.array(z), np.array(dz))
    with pytest.raises(Route3DError, match="optional"):
        Profile.from_dict({"s": [0, 1], "z": [0, 1], "slope": [0, 0]})


def _street(length: float) -> np.ndarray:
    xs = np.linspace(0.0, length, 5)
    return np.stack([np.column_stack([np.linspace(a, b, 4), np.zeros(4)])
                     for a, b in zip(xs[:-1], xs[1:], strict=True)])


@st.composite
def streets(draw: st.DrawFn) -> tuple[np.ndarray, Roofs, float]:
    """A straight route along y = 0 and buildings beside it or under it, each with a
    height below the cruise."""
    length = draw(st.floats(150.0, 900.0))
    cruise = draw(st.sampled_from([45.0, 60.0, 90.0]))
    n = draw(st.integers(0, 8))
    boxes, heights = [], []
    for _ in range(n):
        x0 = draw(st.floats(0.0, length - 5.0))
        w = draw(st.floats(3.0, 60.0))
        y0 = draw(st.floats(-20.0, 5.0))
        boxes.append(Rect((x0, y0), (min(x0 + w, length), y0 + draw(st.floats(3.0, 30.0)))))
        heights.append(draw(st.floats(2.0, cruise - 3.0)))
    roofs = Roofs.of(tuple(boxes), tuple(heights), 2.0, below=cruise)
    return _street(length), roofs, cruise


def _profile(segs: np.ndarray, roofs: Roofs, cruise: float, shape: str) -> Profile | None:
    return build_profile(segs, roofs, margin=2.0, cruise=cruise, start_z=0.0, goal_z=0.0,
                         kappa_max=KAPPA, slope_up=UP, slope_down=DOWN, shape=shape,
                         top_min=30.0, sigma_max=SIGMA)


@settings(max_examples=40, deadline=None)
@given(street=streets())
def test_the_taut_profile_clears_every_roof_within_every_limit_and_is_shortest(
        street: tuple[np.ndarray, Roofs, float]) -> None:
    segs, roofs, cruise = street
    taut, ramps = _profile(segs, roofs, cruise, "taut"), _profile(segs, roofs, cruise, "ramps")
    assert taut is not None and ramps is not None
    s = np.linspace(0.0, taut.length, 40001)
    xy = np.column_stack([s, np.zeros_like(s)])  # the route is the x axis, s = x
    z = taut.at(s)
    assert (z >= roof_floor(roofs, xy, 2.0) - 1e-9).all()  # above every roof within the margin
    lo, hi = taut.piece_slopes()
    tol = 1 + 1e-9  # to rounding: the chords and corners are made at the limits
    assert hi.max() <= UP * tol and -lo.min() <= DOWN * tol
    assert taut.piece_curvature().max() <= ZPP * tol
    third = np.abs(taut.at(s, 3))
    assert third.max() <= ZPPP * (1 + 1e-6)
    assert ramps.piece_rate().max() <= ZPPP * (1 + 1e-9)  # and the ramps (where taut falls back)
    assert z.max() <= cruise and z.max() >= min(30.0, cruise) - 1e-9  # reaches the band's floor
    assert holds_floor(taut, min(30.0, cruise), UP, DOWN, ZPP, ZPPP)  # and holds it
    assert taut.z[0] >= VERTICAL_MIN_M and taut.z[-1] >= VERTICAL_MIN_M
    lengths = [length_3d(Route3D(segs, p, 0.0, 0.0, cruise), 800) for p in (taut, ramps)]
    assert lengths[0] <= lengths[1] + 1e-6


def test_a_short_climb_from_a_roof_beside_the_pad_keeps_the_curvature_rate() -> None:
    """A 42 m roof at the take-off, 1 m under the cruise with its margin: the take-off is
    vertical to above it, then the climb to the cruise is short; the taut profile cannot
    round its corner there (the ramps then). A climb of under a metre within the slope and the
    curvature would still jerk (the smoothstep's third derivative, 60 rise / run^3): its run
    is the longer one the curvature rate allows."""
    roofs = Roofs.of((Rect((0.0, 0.0), (3.0, 3.0)),), (42.0,), 2.0, below=45.0)
    prof = _profile(_street(150.0), roofs, 45.0, "taut")
    assert prof is not None and prof.z[0] > 44.0 and prof.z.max() == 45.0
    rise, run = 45.0 - prof.z[0], prof.s[1]
    assert run == pytest.approx(ramp_length(rise, UP, ZPP, ZPPP), rel=1e-9)
    assert run > ramp_length(rise, UP, ZPP, math.inf) * 1.5
    assert prof.piece_rate().max() == pytest.approx(ZPPP, rel=1e-9)


def test_the_taut_profile_flies_low_between_the_pad_and_a_tall_roof() -> None:
    """A 50 m roof half-way: the ramps climb to the 90 m cruise, the taut profile climbs no
    higher than the roof and the margin (and the slack): up to the band's 30 m floor as the
    steepest ramp would, then straight and as gently as it can towards the roof's edge."""
    segs = _street(800.0)
    roofs = Roofs.of((Rect((380.0, -10.0), (420.0, 10.0)),), (50.0,), 2.0, below=90.0)
    taut, ramps = _profile(segs, roofs, 90.0, "taut"), _profile(segs, roofs, 90.0, "ramps")
    assert taut is not None and ramps is not None
    assert ramps.z.max() == 90.0 and 52.01 <= taut.z.max() <= 52.2
    reach = ramp_length(30.0 - VERTICAL_MIN_M, UP, ZPP, ZPPP)  # the floor, held from there
    assert taut.at(reach) >= 30.0 and holds_floor(taut, 30.0, UP, DOWN, ZPP, ZPPP)
    assert taut.slopes[0] <= UP * (1 + 1e-9)
    # from the floor straight towards the roof's edge (margin and samples' spacing off)
    s = np.linspace(reach + 20.0, 350.0, 50)
    assert np.ptp(taut.at(s, 1)) < 1e-9  # one chord
    assert taut.at(s[0], 1) == pytest.approx((taut.z.max() - taut.at(s[0])) / (377.75 - s[0]),
                                             rel=0.05)
    lengths = [length_3d(Route3D(segs, p, 0.0, 0.0, 90.0), 800) for p in (taut, ramps)]
    assert lengths[0] < lengths[1] - 20.0


def test_the_taut_profile_holds_the_band_floor_over_low_roofs() -> None:
    """No roof near the route: the taut profile no longer reaches the 30 m floor once in the
    middle (the string pulled taut from pad to pad) but climbs to it within the steepest
    ramp's run, holds it, and comes down within the steepest ramp's run of the goal; a
    route too short for both reaches it once."""
    roofs = Roofs.of((), (), 2.0)
    for length in (600.0, 1200.0):
        prof = _profile(_street(length), roofs, 60.0, "taut")
        assert prof is not None and holds_floor(prof, 30.0, UP, DOWN, ZPP, ZPPP)
        up = ramp_length(30.0 - VERTICAL_MIN_M, UP, ZPP, ZPPP)
        down = ramp_length(30.0 - VERTICAL_MIN_M, DOWN, ZPP, ZPPP)
        s = np.linspace(up, length - down, 2001)
        assert (prof.at(s) >= 30.0 - 1e-6).all() and prof.z.max() <= 30.0 + 1e-6
    # cruising at the floor: still the taut profile (a straight climb), not the ramps
    level = _profile(_street(900.0), roofs, 30.0, "taut")
    assert level is not None and level.slopes[0] > 0.0 and level.z.max() == 30.0
    assert holds_floor(level, 30.0, UP, DOWN, ZPP, ZPPP)
    short = _profile(_street(150.0), roofs, 60.0, "taut")
    assert short is not None and 30.0 - 1e-9 <= short.z.max() <= 31.0
    assert holds_floor(short, 30.0, UP, DOWN, ZPP, ZPPP)


def test_holds_floor_allows_the_climb_out_and_the_approach_only() -> None:
    """A profile below the floor is refused unless that is on its way up from the take-off
    or down to the landing, each within the steepest ramp's run (to the route's top); a
    flight's approach may begin sooner, where its descent began."""
    ramp_up = ramp_length(40.0, UP, ZPP, ZPPP)  # 5 m -> 45 m
    ramp_dn = ramp_length(40.0, DOWN, ZPP, ZPPP)
    ramps = Profile(np.array([0.0, ramp_up, 800.0 - ramp_dn, 800.0]),
                    np.array([5.0, 45.0, 45.0, 5.0]))
    assert holds_floor(ramps, 30.0, UP, DOWN, ZPP, ZPPP)
    dip = Profile(np.array([0.0, ramp_up, 400.0, 450.0, 800.0 - ramp_dn, 800.0]),
                  np.array([5.0, 45.0, 45.0, 25.0, 45.0, 5.0]), np.zeros(6))
    assert not holds_floor(dip, 30.0, UP, DOWN, ZPP, ZPPP)  # below it mid-route
    late = Profile(np.array([0.0, 2.0 * ramp_up, 800.0 - ramp_dn, 800.0]),
                   np.array([5.0, 45.0, 45.0, 5.0]))
    assert not holds_floor(late, 30.0, UP, DOWN, ZPP, ZPPP)  # climbs too gently to it
    early = Profile(np.array([0.0, ramp_up, 800.0 - 2.0 * ramp_dn, 800.0]),
                    np.array([5.0, 45.0, 45.0, 5.0]))
    assert not holds_floor(early, 30.0, UP, DOWN, ZPP, ZPPP)  # leaves it too soon
    assert holds_floor(early, 30.0, UP, DOWN, ZPP, ZPPP, approach=800.0 - 2.0 * ramp_dn)
    low = Profile.level(800.0, 29.0)
    assert not holds_floor(low, 30.0, UP, DOWN, ZPP, ZPPP)
    assert holds_floor(low, 0.0, UP, DOWN, ZPP, ZPPP)
    assert holds_floor(Profile.level(800.0, 30.0), 30.0, UP, DOWN, ZPP, ZPPP)


def test_plan3d_taut_is_no_longer_than_ramps_and_both_pass_both_3d_checks() -> None:
    from flypath.errors import OptionError
    from flypath.plan3d import plan_3d
    from flypath.world.generate import generate_city
    from flypath.world.scenario import load_scenario

    d = generate_city(400, seed=0, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30.0, "max": 90.0}
    city = load_scenario(d)
    taut, ramps = (plan_3d(city, altitudes=[60.0], profile=p, objective="length")
                   for p in ("taut", "ramps"))
    assert taut.success and ramps.success  # exact 3-D check and certified check
    assert taut.route is not None and ramps.route is not None
    assert taut.length_m < ramps.length_m and taut.trip_s <= ramps.trip_s
    assert taut.route.top_m <= ramps.route.top_m == 60.0
    with pytest.raises(OptionError, match="profile"):
        plan_3d(city, altitudes=[60.0], profile="steps")


def test_a_roof_beside_the_pad_is_flown_around_when_climbing_over_it_costs_more() -> None:
    """A 40 m building 4 m ahead of the start, across the street: climbing over it needs a
    40 m vertical take-off, so plan3d also plans the layer flying around it (and what else
    no climb from a 5 m take-off clears) and keeps the faster trip."""
    from flypath.errors import ScenarioError
    from flypath.plan3d import plan_3d
    from flypath.world.scenario import load_scenario

    d = {"name": "pad", "bounds": {"min": [0, 0], "max": [400, 100]}, "start": [10, 50],
         "goal": [380, 50], "safety_margin": 2.0, "altitude": {"min": 30, "max": 90},
         "obstacles": [{"type": "rect", "min": [16, 35], "max": [30, 65], "height": 40.0},
                       {"type": "rect", "min": [150, 0], "max": [170, 40], "height": 20.0}]}
    scene = load_scenario(d)
    plan = plan_3d(scene, altitudes=[60.0])
    assert plan.success and plan.route is not None
    plain, around = plan.candidates
    assert plain.around == 0 and plain.found and plain.takeoff_m > 35.0
    assert around.around == 1 and around.found and around.takeoff_m == VERTICAL_MIN_M
    # the climb over it is slower by its trip's lower bound alone: its trip is not computed
    assert plan.trip_s == around.trip_s < plain.trip_bound_s and math.isnan(plain.trip_s)
    layer = scene.at_altitude(60.0, (0,))
    assert len(layer.obstacles) == 1 and len(scene.at_altitude(60.0).obstacles) == 0
    with pytest.raises(ScenarioError, match="around"):
        scene.at_altitude(60.0, (2,))


def test_plan3d_flies_around_only_the_roofs_that_make_a_leg_taller() -> None:
    """A 40 m roof across the street 6 m ahead (A, a little nearer its south side), a second
    one (C) where the way south of A passes, and a third (B) behind the pad: each within reach
    of no climb from a 5 m take-off. The layer is planned around A (its route then passes C:
    a 14 m take-off), then around A and C (5 m), never around B, which no route meets (the
    cone of every roof no climb could clear holds all three)."""
    import numpy as np

    from flypath.geometry import bezier
    from flypath.plan3d import _around, plan_3d
    from flypath.vehicle import get_vehicle
    from flypath.world.scenario import load_scenario

    d = {"name": "pads", "bounds": {"min": [0, 0], "max": [400, 100]}, "start": [10, 50],
         "goal": [380, 50], "safety_margin": 2.0, "altitude": {"min": 30, "max": 90},
         "obstacles": [{"type": "rect", "min": [16, 38], "max": [30, 65], "height": 40.0},
                       {"type": "rect", "min": [40, 25], "max": [60, 35.5], "height": 40.0},
                       {"type": "rect", "min": [0, 0], "max": [12, 20], "height": 40.0}]}
    scene = load_scenario(d)
    plan = plan_3d(scene, altitudes=[60.0])
    assert plan.success and plan.route is not None
    assert [c.around for c in plan.candidates] == [0, 1, 2]
    plain, round1, round2 = plan.candidates
    assert plain.takeoff_m > 35.0 and 5.0 < round1.takeoff_m < 35.0
    assert round2.takeoff_m == round2.landing_m == VERTICAL_MIN_M
    assert plan.trip_s == round2.trip_s
    # around A and C in plan view: every point of the route at least the margin from both
    pts = np.concatenate([bezier.evaluate(s, np.linspace(0.0, 1.0, 65))
                          for s in plan.route.segments])
    for lo, hi in (((16, 38), (30, 65)), ((40, 25), (60, 35.5))):
        gap = np.maximum(np.maximum(np.asarray(lo) - pts, pts - np.asarray(hi)), 0.0)
        assert np.hypot(gap[:, 0], gap[:, 1]).min() >= 2.0 - 1e-6
    assert _around(scene, 60.0, get_vehicle()) == (0, 1, 2)


def test_the_taut_profile_comes_down_from_a_raised_pad_within_its_slope() -> None:
    """A start 25 m up (a rooftop pad) and a goal on the ground 200 m away, slopes 0.1: the
    take-off's top bounds the descent after it (from 30 m at 0.1 a metre: 10 m at the goal),
    where the ramps would climb to the cruise and land 53 m."""
    segs = _street(200.0)
    roofs = Roofs.of((), (), 2.0)
    prof = build_profile(segs, roofs, margin=2.0, cruise=60.0, start_z=25.0, goal_z=0.0,
                         kappa_max=0.2, slope_up=0.1, slope_down=0.1, shape="taut",
                         sigma_max=SIGMA)
    assert prof is not None
    assert prof.z[0] == pytest.approx(25.0 + VERTICAL_MIN_M)
    assert prof.z[-1] == pytest.approx(25.0 + VERTICAL_MIN_M - 0.1 * 200.0, abs=1e-3)
    lo, hi = prof.piece_slopes()
    assert -lo.min() <= 0.1 and hi.max() <= 1e-9  # straight down the slope, never up


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 60.0), min_size=2, max_size=6), st.floats(0.05, 0.95))
def test_a_profile_cut_mid_piece_is_the_same_curve_and_stays_c2(zs, where):
    """Cut anywhere, the profile up to there (a knot with the altitude, slope and second
    derivative it has there) is the same curve; a piece from that knot on to a level
    altitude joins it with equal z, z' and z'' (C2), reads back from its dict, and a
    non-monotone one is refused."""
    zs = sorted(zs, reverse=True)  # a descent: monotone pieces
    prof = Profile(np.arange(len(zs)) * 40.0, np.array(zs))
    at = float(prof.s[-1]) * where
    assume(np.abs(prof.s - at).min() > 1.0)
    head = prof.cut(at)
    u = np.linspace(0.0, at, 301)
    for order in (0, 1, 2, 3):
        np.testing.assert_allclose(head.at(u, order), prof.at(u, order), atol=1e-8)
    z, dz = head.z[-1], head.dz[-1]
    assume(dz < -1e-3)
    run = max(20.0, 4.0 * abs(dz) / 0.2)
    assume(z + 0.5 * dz * run >= 0.0)
    try:
        tail = Profile(np.r_[head.s, at + run], np.r_[head.z, z + 0.5 * dz * run],
                       np.r_[head.dz, 0.0], np.r_[head.ddz, 0.0])
    except Route3DError as exc:
        assert "monotone" in str(exc)
        return
    for order in (0, 1, 2):
        left, right = tail.at(np.array([at - 1e-7, at + 1e-7]), order)
        assert abs(left - right) <= 1e-4 * max(1.0, abs(left))
    dense = np.linspace(0.0, float(tail.s[-1]), 4001)
    rate = np.abs(tail.at(dense, 3)).max()  # piece_rate: the largest third derivative
    assert rate <= tail.piece_rate().max() * (1 + 1e-9) + 1e-12
    assert tail.piece_rate().max() <= rate * 1.01 + 1e-9
    back = Profile.from_dict(tail.to_dict())
    np.testing.assert_allclose(back.at(u, 0), tail.at(u, 0))
    assert ("ddz" in tail.to_dict()) == bool(np.any(tail.ddz != 0))
    with pytest.raises(Route3DError, match="monotone"):
        Profile(np.array([0.0, 10.0]), np.array([20.0, 10.0]), np.array([0.0, 0.0]),
                np.array([0.0, -2.0]))  # comes back up before it ends
