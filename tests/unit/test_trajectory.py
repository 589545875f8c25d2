"""Speed profile and trajectory along a route."""

from __future__ import annotations

import csv
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.geometry.corners import spiral_corner, spiral_min_leg
from flypath.path import from_polyline
from flypath.trajectory import CSV_COLUMNS, SpeedLimits, lateral_acceleration_at, speed_profile
from flypath.vehicle import get_vehicle


def test_straight_route_matches_the_analytic_profile():
    tr = speed_profile(bezier.straight([0, 0], [100, 0])[None],
                       SpeedLimits(v_max=10, a_lat_max=5, a_long_max=2))
    # accelerate over 25 m, cruise 50 m, brake over 25 m: 5 + 5 + 5 s
    assert tr.duration_s == pytest.approx(15.0, rel=1e-3)
    assert tr.speed.max() == pytest.approx(10.0)
    assert tr.speed[0] == 0 and tr.speed[-1] == 0
    assert np.abs(tr.a_long).max() <= 2.0 + 1e-6


def test_turns_cap_the_speed_by_lateral_acceleration():
    segs = np.concatenate([bezier.straight([0, 0], [20, 0])[None],
                           spiral_corner([0, 0], [30, 0], [30, 30], 10.0),
                           bezier.straight([30, 10], [30, 40])[None]])
    segs[1:3, 0] = segs[0:2, 3]  # exact joints
    limits = SpeedLimits(v_max=15, a_lat_max=3, a_long_max=2)
    tr = speed_profile(segs, limits, ds=0.02)
    assert np.abs(tr.a_lat).max() <= 3.0 * (1 + 1e-3)
    kmax = np.abs(tr.curvature).max()
    apex = int(np.argmax(np.abs(tr.curvature)))
    assert tr.speed[apex] == pytest.approx(math.sqrt(3.0 / kmax), rel=1e-2)
    assert (np.diff(tr.t) > 0).all() and (np.diff(tr.s) > 0).all()
    # velocity is tangent and of the profile's magnitude
    np.testing.assert_allclose(np.hypot(*tr.velocity.T), tr.speed, atol=1e-9)


def test_polyline_corners_need_a_stop():
    segs = from_polyline([[0, 0], [30, 0], [30, 30]])
    tr = speed_profile(segs)
    corner = int(np.argmin(np.abs(tr.s - 30.0)))
    assert tr.speed[corner] == 0.0
    assert lateral_acceleration_at(segs, 5.0) == math.inf


def test_lateral_acceleration_check():
    seg = spiral_corner([-10, 0], [0, 0], [0, 10], 4.0)
    k = bezier.curvature(seg, np.linspace(0, 1, 2001)).max()
    assert lateral_acceleration_at(seg, 5.0) == pytest.approx(25 * k, rel=1e-6)


def test_csv(tmp_path):
    tr = speed_profile(bezier.straight([0, 0], [10, 0])[None])
    f = tmp_path / "t.csv"
    tr.write_csv(f)
    rows = list(csv.reader(f.open()))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == len(tr.t) + 1
    assert float(rows[-1][0]) == pytest.approx(tr.duration_s, rel=1e-8)


@pytest.mark.parametrize("kw", [{"v_max": 0}, {"a_lat_max": -1}, {"a_long_max": math.nan},
                                {"v_start": 20}, {"v_end": -1}])
def test_bad_limits(kw):
    with pytest.raises(OptionError):
        SpeedLimits(**kw)


# ------------------------------------------------------------------ jerk-limited profile

JERKY = SpeedLimits(v_max=5.0, a_lat_max=5.0, a_long_max=3.0, j_max=4.0)


def _interval_jerk(tr):
    """An independent measure: the acceleration on each interval (from v^2, exact for the
    profile's constant-acceleration intervals) and its change over the time between interval
    midpoints, with rest (zero acceleration) before the start and after the goal."""
    x = tr.speed**2
    a = np.diff(x) / (2 * np.diff(tr.s))
    dt = np.diff(tr.t)
    a = np.concatenate([[0.0], a, [0.0]])
    dt = np.concatenate([[dt[0]], dt, [dt[-1]]])
    return np.diff(a) / (0.5 * (dt[:-1] + dt[1:]))


def test_jerk_limited_straight_is_an_s_curve():
    segs = bezier.straight([0, 0], [116, 0])[None]
    free = speed_profile(segs, SpeedLimits(v_max=5.0, a_lat_max=5.0, a_long_max=3.0))
    tr = speed_profile(segs, JERKY)
    # the time-optimal S-curve (0 -> 5 m/s at 3 m/s^2 and 4 m/s^3) takes v/a + a/j = 2.417 s
    # and 6.04 m each way: 25.62 s in all, the lower bound of any jerk-limited profile
    s_curve = 2 * (5 / 3 + 3 / 4) + (116 - 2 * 5 * (5 / 3 + 3 / 4) / 2) / 5
    assert free.duration_s < s_curve <= tr.duration_s <= 1.10 * free.duration_s
    assert np.abs(_interval_jerk(tr)).max() <= 4.0 * (1 + 1e-6)
    assert np.abs(tr.j_long).max() <= 4.0 * (1 + 1e-6)
    assert np.abs(tr.a_long).max() <= 3.0 * (1 + 1e-6) and tr.speed.max() <= 5.0 + 1e-9
    assert tr.speed[0] == 0.0 and tr.speed[-1] == 0.0
    # without a jerk limit the same route starts with an acceleration step
    assert np.abs(_interval_jerk(free)).max() > 40.0


def test_jerk_limited_turns_keep_lateral_jerk():
    segs = np.concatenate([bezier.straight([0, 0], [20, 0])[None],
                           spiral_corner([0, 0], [30, 0], [30, 30], 10.0),
                           bezier.straight([30, 10], [30, 40])[None]])
    segs[1:3, 0] = segs[0:2, 3]
    tr = speed_profile(segs, JERKY)
    assert np.abs(tr.a_lat).max() <= 5.0 * (1 + 1e-6)
    # lateral jerk d(v^2 kappa)/dt on each interval
    q = tr.speed**2 * tr.curvature
    j_lat = np.diff(q) / np.diff(tr.t)
    assert np.abs(j_lat).max() <= 4.0 * (1 + 1e-6)
    assert np.abs(_interval_jerk(tr)).max() <= 4.0 * (1 + 1e-6)


def _sharpest_corner(vehicle):  # type: ignore[no-untyped-def]
    """A 60 deg corner between 60 m straights, its spirals as sharp as ``vehicle`` may fly
    them at its slowest."""
    gamma = math.radians(60.0)
    d = spiral_min_leg(gamma, vehicle.kappa_max, vehicle.turn_jerk, speed="slowest")
    c = np.array([60.0 + d, 0.0])
    p2 = c + (60.0 + d) * np.array([math.cos(gamma), math.sin(gamma)])
    corner = spiral_corner([0, 0], c, p2, d)
    return np.concatenate([bezier.straight([0, 0], corner[0, 0])[None], corner,
                           bezier.straight(corner[-1, 3], p2)[None]])


@pytest.mark.parametrize("vehicle", ["delivery-quad", "fixed-wing"])
def test_warm_started_rounds_reach_what_rounds_from_scratch_do(monkeypatch, vehicle):
    """The jerk-limited rounds start HiGHS from the last round's basis: the same profile as
    each round built and solved from scratch (a turn, then a spiral pair at the fixed-wing's
    sharpest, where some rounds are infeasible and start afresh)."""
    import flypath.trajectory as trajectory

    v = get_vehicle(vehicle)
    segs = _sharpest_corner(v)
    limits = SpeedLimits.for_vehicle(v)
    solve = trajectory._JerkLP.solve
    reused = []

    def watched(self, *args):  # type: ignore[no-untyped-def]
        before = self.solver
        out = solve(self, *args)
        reused.append(before is not None and self.solver is before)
        return out

    monkeypatch.setattr(trajectory._JerkLP, "solve", watched)
    warm = speed_profile(segs, limits)
    # the rounds start from the last one's basis: every one after the first for the quad;
    # some for the fixed-wing, whose infeasible rounds start afresh
    assert all(reused[1:]) if vehicle == "delivery-quad" else any(reused)
    calls = []

    def from_scratch(self, *args):  # type: ignore[no-untyped-def]
        calls.append(1)
        self.solver = self.rows = None
        return solve(self, *args)

    monkeypatch.setattr(trajectory._JerkLP, "solve", from_scratch)
    cold = speed_profile(segs, limits)
    assert len(calls) >= 8  # every round
    np.testing.assert_allclose(warm.speed, cold.speed, rtol=1e-7, atol=1e-9)
    assert warm.duration_s == pytest.approx(cold.duration_s, rel=1e-9)


def test_fixed_wing_profile_never_slows_below_its_minimum():
    limits = SpeedLimits(v_max=18.0, a_lat_max=5.66, a_long_max=1.5, v_start=12.0, v_end=12.0,
                         j_max=10.0, v_min=12.0)
    tr = speed_profile(bezier.straight([0, 0], [400, 0])[None], limits)
    assert tr.speed.min() >= 12.0 - 1e-9 and tr.speed.max() == pytest.approx(18.0)
    with pytest.raises(OptionError, match="v_min"):
        speed_profile(from_polyline([[0, 0], [100, 0], [100, 100]]), limits)  # a corner
    with pytest.raises(OptionError, match="v_start"):
        SpeedLimits(v_max=18.0, v_min=12.0)  # a fixed-wing does not start from a hover


def test_fixed_wing_profile_climbs_between_spirals_it_must_fly_at_v_min():
    # a 60 deg corner whose spirals are as sharp as the fixed-wing may fly (at v_min only),
    # between 60 m straights: grown everywhere, the jerk rows leave no room at the spirals, and
    # the profile once stalled at 1.129 x the velocity-and-acceleration optimum; growing only
    # where the last round's speeds still meet the rows lets the straights climb
    vehicle = get_vehicle("fixed-wing")
    segs = _sharpest_corner(vehicle)
    limits = SpeedLimits.for_vehicle(vehicle)
    tr = speed_profile(segs, limits)
    free = speed_profile(segs, dataclasses.replace(limits, j_max=None))
    assert tr.duration_s <= 1.10 * free.duration_s
    assert tr.speed.min() >= 12.0 - 1e-9 and tr.speed.max() <= 18.0 + 1e-9
    q = tr.speed**2 * tr.curvature
    assert np.abs(np.diff(q) / np.diff(tr.t)).max() <= 10.0 * (1 + 1e-6)
    assert np.abs(_interval_jerk(tr)).max() <= 10.0 * (1 + 1e-6)
    assert np.abs(tr.a_long).max() <= 1.5 * (1 + 1e-6)


def _passes_by_loop(s, v_lim, limits):  # type: ignore[no-untyped-def]
    """The forward and backward passes as the recurrences they are, sample by sample."""
    v = v_lim.copy()
    v[0] = min(v[0], limits.v_start)
    v[-1] = min(v[-1], limits.v_end)
    for i in range(len(s) - 1):
        v[i + 1] = min(v[i + 1], math.sqrt(v[i] ** 2 + 2 * limits.a_long_max * (s[i + 1] - s[i])))
    for i in range(len(s) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * limits.a_long_max * (s[i + 1] - s[i])))
    return v


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 3000), st.floats(0.0, 3.0), st.floats(0.0, 3.0), st.floats(0.2, 6.0),
       st.integers(0, 2**32 - 1))
def test_the_vectorised_passes_are_the_recurrences(n, v_start, v_end, a_long, seed):
    from flypath.trajectory import _accel_profile

    rng = np.random.default_rng(seed)
    s = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 0.3, n - 1))])
    v_lim = rng.uniform(0.0, 12.0, n)
    v_lim[rng.random(n) < 0.02] = 0.0  # corners: a standstill
    limits = SpeedLimits(v_max=12.0, a_long_max=a_long, v_start=v_start, v_end=v_end)
    mine = _accel_profile(s, v_lim, limits)
    ref = _passes_by_loop(s, v_lim, limits)
    assert np.all(mine <= v_lim) and mine[0] <= v_start and mine[-1] <= v_end
    assert np.allclose(mine, ref, rtol=1e-8, atol=1e-6)
    assert np.all(mine[v_lim == 0.0] == 0.0)


def _smooth_chain(pts: np.ndarray) -> np.ndarray:
    """A C1 chain of cubics through ``pts`` (Catmull-Rom tangents)."""
    tan = np.gradient(pts, axis=0)
    return np.stack([np.stack([a, a + ta / 3.0, b - tb / 3.0, b])
                     for a, b, ta, tb in zip(pts[:-1], pts[1:], tan[:-1], tan[1:], strict=True)])


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.tuples(st.floats(10.0, 120.0), st.floats(-1.5, 1.5)), min_size=2,
                      max_size=6),
       vehicle=st.sampled_from(["delivery-quad", "heavy-lift"]), slow=st.booleans())
def test_the_duration_bound_is_below_the_jerk_limited_profiles_duration(steps, vehicle, slow):
    """Random smooth routes (runs and turns; C1 only, so a vehicle that hovers: the
    fixed-wing's jerk rows need G2 joins at v_min), with and without a speed ceiling along
    them: the bound never exceeds the jerk-limited profile's duration (the rounds stay under
    the passes' speeds) and equals the passes' own duration without a jerk limit."""
    from flypath.trajectory import duration_bound

    heading = np.cumsum([0.0] + [turn for _, turn in steps])
    run = np.array([0.0] + [r for r, _ in steps])
    pts = np.cumsum(np.column_stack([run * np.cos(heading), run * np.sin(heading)]), axis=0)
    segs = _smooth_chain(pts)
    limits = SpeedLimits.for_vehicle(get_vehicle(vehicle))

    def ceiling(s, kappa):  # type: ignore[no-untyped-def]
        return limits.v_max * (0.6 + 0.4 * np.cos(s / 15.0) ** 2)

    kw = {"ceiling": ceiling} if slow else {}
    tr = speed_profile(segs, limits, **kw)
    bound = duration_bound(segs, limits, **kw)
    assert bound <= tr.duration_s * (1 + 1e-9)
    assert bound >= 0.5 * tr.duration_s
    free = dataclasses.replace(limits, j_max=None)
    assert duration_bound(segs, free, **kw) == pytest.approx(
        speed_profile(segs, free, **kw).duration_s, rel=1e-12)


def test_the_duration_bound_holds_for_the_fixed_wing_at_its_sharpest():
    """The spiral pair the fixed-wing flies at v_min (its rounds start afresh where the grown
    ceilings are infeasible): still at most the duration (8 % under it)."""
    from flypath.trajectory import duration_bound

    v = get_vehicle("fixed-wing")
    segs, limits = _sharpest_corner(v), SpeedLimits.for_vehicle(v)
    duration = speed_profile(segs, limits).duration_s
    assert 0.9 * duration <= duration_bound(segs, limits) <= duration
