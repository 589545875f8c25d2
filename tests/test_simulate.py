"""Flight check in RotorPy (flypath.sim): the reference's derivatives, short simulated flights
and ``flypath simulate`` end to end. The flights need the ``sim`` extra (part of ``test``)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from flypath import formats
from flypath.cli import main
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.path import from_polyline
from flypath.sim import ArcLengthCurve, cross_track, flight_reference
from flypath.sim.reference import TimeLaw
from flypath.trajectory import SpeedLimits, speed_profile
from flypath.world import load_scenario

# a smooth route: two cubics joined with C1 continuity (gentle S, curvature <= 0.1 1/m)
ARC = np.array([[[0, 0], [5, 0], [10, 2], [15, 5]], [[15, 5], [20, 8], [25, 10], [30, 10]]],
               dtype=float)
CORNER = from_polyline([[0, 0], [12, 0], [12, 12]])  # one 90-degree polyline corner
SHORT = from_polyline([[0, 0], [5, 0]])  # 5 s of flight (ARC: 11 s) where the verdict is tested
LIMITS = SpeedLimits(v_max=5.0, a_lat_max=5.0, a_long_max=2.0)


def _fd_errors(ref, times, d=1e-4):
    """Largest |central difference of derivative k - derivative k+1| / scale, k = 0..3."""
    x, xp, xm = ref.derivatives(times), ref.derivatives(times + d), ref.derivatives(times - d)
    out = []
    for k in range(4):
        fd = (xp[k] - xm[k]) / (2 * d)
        out.append(float(np.abs(fd - x[k + 1]).max() / (1.0 + np.abs(x[k + 1]).max())))
    return out


def _away_from_joints(ref, times, margin_m=0.02):
    s = ref.law(times)[0]
    gap = np.abs(s[:, None] - ref.curve.joints_s[None, :]).min(axis=1)
    return times[gap > margin_m]


# ------------------------------------------------------------------ reference (numpy only)


def test_arc_length_inversion_matches_bezier_arc_length():
    curve = ArcLengthCurve(ARC)
    assert curve.length == pytest.approx(float(bezier.arc_length(ARC, pieces=64).sum()),
                                         rel=1e-10)
    j, u = curve.locate(np.array([0.0, 7.3, curve.segment_lengths[0], curve.length]))
    assert j.tolist() == [0, 0, 1, 1] and u[0] == 0.0 and u[-1] == pytest.approx(1.0)
    # the arc length from 0 to u equals the requested s
    s_back = curve._integral(curve._coef, j[1], 0.0, u[1])
    assert float(s_back) == pytest.approx(7.3, abs=1e-10)
    np.testing.assert_allclose(curve.point(curve.length), ARC[-1, 3], atol=1e-9)


@pytest.mark.parametrize("profile", ["limits", "constant"])
@pytest.mark.parametrize("route", ["arc", "corner"])
def test_derivatives_match_finite_differences(route, profile):
    segs = ARC if route == "arc" else CORNER
    ref = flight_reference(segs, LIMITS, altitude=12.0, profile=profile)
    times = _away_from_joints(ref, np.linspace(0.05, ref.duration - 0.05, 157))
    assert times.size > 100
    errs = _fd_errors(ref, times)
    assert max(errs) < 1e-5, errs
    x, x1, *_ = ref.derivatives(times)
    np.testing.assert_allclose(x[:, 2], 12.0)
    np.testing.assert_allclose(x1[:, 2], 0.0)
    # the velocity runs along the route at the time law's speed
    np.testing.assert_allclose(np.linalg.norm(x1, axis=1), ref.law(times)[1], atol=1e-9)


def test_reference_starts_rests_and_ends_in_a_hover():
    ref = flight_reference(CORNER, LIMITS)
    for t, p in ((0.0, [0, 0]), (ref.law.legs[1].start, [12, 0]), (ref.duration, [12, 12])):
        x, *ds = ref.derivatives(np.array([t]))
        np.testing.assert_allclose(x[0, :2], p, atol=1e-9)
        for d in ds:  # velocity, acceleration, jerk, snap all zero at a stop
            np.testing.assert_allclose(d[0], 0.0, atol=1e-9)
    flat = ref.update(ref.duration + 5.0)
    assert set(flat) >= {"x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot"}
    np.testing.assert_allclose(flat["x"], [12, 12, 30], atol=1e-9)
    assert flat["yaw"] == 0.0


def test_time_law_keeps_the_speed_and_acceleration_limits():
    ref = flight_reference(ARC, LIMITS)
    t = np.linspace(0.0, ref.duration, 800)
    _, v, a, _, _ = ref.law(t)
    assert v.max() <= 5.0 * 1.001 and v.min() >= 0.0
    assert np.abs(a).max() <= 2.0 * 1.001
    # the constant profile goes through the corner at v_max
    const = flight_reference(CORNER, LIMITS, profile="constant")
    t_corner = 0.5 + 2.5 + (12.0 - 6.25) / 5.0  # kernel half-width, ramp 0 -> 5, cruise
    s, v = const.law(np.array([t_corner]))[:2]
    assert s[0] == pytest.approx(12.0, abs=1e-6) and v[0] == pytest.approx(5.0, rel=1e-6)
    with pytest.raises(ValueError, match="hover"):
        TimeLaw([0.0, 1.0], [0.0, 1.0], [1.0, 1.0])


def test_cross_track_distance():
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    pts = np.array([[5.0, 0.3], [11.0, 5.0], [-1.0, 0.0], [12.0, -1.0]])
    np.testing.assert_allclose(cross_track(line, pts), [0.3, 1.0, 1.0, np.hypot(2, 1)])


# ------------------------------------------------------------------ flights (RotorPy)


@pytest.fixture(scope="module")
def rotorpy():
    """RotorPy is in the test extra: a missing install is a failure, not a skip."""
    import rotorpy

    return rotorpy


@pytest.mark.slow
def test_straight_line_flight_tracks_within_a_centimetre(rotorpy):
    from flypath.sim import simulate_route

    res = simulate_route(from_polyline([[0, 0], [10, 0]]), None, limits=LIMITS, settle_s=1.0)
    assert res.completed and res.params["vehicle"] == "px4_sihsim_quadx"
    # a RotorPy parameter set by name is flown with SE3Control as it is (no position integral)
    assert res.params["position_integral"] == 0.0
    assert res.cross_track_max_m < 0.01
    assert res.goal_error_m < 0.02 and res.altitude_error_max_m < 0.02
    assert 5.0 < res.tilt_max_deg < 25.0  # it tilts to accelerate at 2 m/s^2 (11.5 deg + lag)
    assert res.saturation_share == 0.0 and res.cmd_max_ratio < 1.0
    # one leg: the profile's time plus the smoothing kernel's width (2 x 0.5 s)
    profile = speed_profile(from_polyline([[0, 0], [10, 0]]), LIMITS)
    assert res.flight_time_s == pytest.approx(profile.duration_s + 1.0, rel=1e-9)
    json.dumps(res.to_dict(), allow_nan=False)


@pytest.mark.slow
def test_smooth_route_tracks_within_five_centimetres(rotorpy):
    from flypath.sim import simulate_route
    from flypath.world import World
    from flypath.world.obstacles import Circle

    world = World.from_obstacles((-5, -5), (35, 20), (Circle((20.0, 2.0), 2.0),))
    res = simulate_route(ARC, world, limits=LIMITS, settle_s=1.0)
    assert res.completed and not res.collides
    assert res.cross_track_max_m < 0.05 and res.cross_track_mean_m < 0.02
    assert res.tilt_max_deg < 25.0 and res.saturation_share == 0.0
    # the flown clearance is within the tracking error of the route's own
    assert abs(res.min_clearance_m - res.route_clearance_m) <= res.cross_track_max_m + 1e-9
    assert res.corners == []


@pytest.mark.slow
def test_polyline_corner_stop_is_tracked_constant_speed_overshoots(rotorpy):
    from flypath.sim import simulate_route

    stop = simulate_route(CORNER, None, limits=LIMITS, settle_s=0.5)
    assert stop.completed and stop.cross_track_max_m < 0.05
    fast = simulate_route(CORNER, None, limits=LIMITS, settle_s=0.5, profile="constant",
                          tilt_max_deg=35.0)
    (corner,) = fast.corners
    assert corner["turn_deg"] == pytest.approx(90.0) and corner["s_m"] == pytest.approx(12.0)
    assert corner["overshoot_m"] > 1.0  # metres, not centimetres
    assert fast.tilt_max_deg < 40.0  # the force clip holds the tilt near 35 degrees
    assert fast.flight_time_s < stop.flight_time_s


def test_bad_options(rotorpy):
    from flypath.sim import simulate_route, vehicle_params

    with pytest.raises(OptionError, match="vehicle"):
        vehicle_params("no_such_quad")
    with pytest.raises(OptionError, match="tilt_max_deg"):
        simulate_route(ARC, tilt_max_deg=95.0)
    with pytest.raises(OptionError, match="profile"):
        flight_reference(ARC, profile="fastest")  # type: ignore[arg-type]


# ------------------------------------------------------------------ flypath simulate


SCENE = {
    "name": "two-blocks", "units": "m", "bounds": {"min": [-5, -5], "max": [35, 20]},
    "start": [0, 0], "goal": [30, 10],
    "obstacles": [{"type": "rect", "min": [8, 4], "max": [12, 8]},
                  {"type": "circle", "center": [22, 2], "radius": 2}],
}


def _route_file(path, segments, scenario="two-blocks"):
    record = {"scenario": scenario, "planner": "hand-made", "seed": None, "success": True,
              "segments": np.asarray(segments).tolist(), "metrics": {}, "timing_ms": {},
              "params": {}}
    path.write_text(json.dumps(record))
    return path


@pytest.mark.slow
def test_simulate_cli_end_to_end(rotorpy, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    load_scenario(tmp_path / "scene.json")  # valid
    _route_file(tmp_path / "route.json", ARC)
    assert main(["simulate", "route.json", "--scenario", "scene.json", "--altitude", "20"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith("flight check passed: two-blocks, hand-made")
    assert "reached the goal" in out and "wrote sim.json, sim.png" in out
    rec = json.loads((tmp_path / "sim.json").read_text())
    assert rec["format"] == "flypath-simulation/1"
    assert formats.violation("simulation", rec) is None
    r = rec["result"]
    assert r["completed"] and not r["collides"] and r["cross_track_max_m"] < 0.05
    # the status is flypath's verdict, RotorPy's own beside it (it says TIMEOUT for a normal end)
    assert r["status"] == "reached_goal" and r["reached_goal"]
    assert r["simulator_status"] == "TIMEOUT" and r["goal_error_m"] <= r["goal_tolerance_m"]
    assert r["min_clearance_m"] > 0 and r["tilt_max_deg"] > 0
    assert rec["params"]["altitude_m"] == 20.0 and rec["params"]["v_max"] == 5.0
    track = np.array(rec["track"])
    assert rec["track_columns"] == ["t", "x", "y", "z", "cross_track"]
    np.testing.assert_allclose(track[-1, 1:3], [30, 10], atol=0.05)
    png = (tmp_path / "sim.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_simulate_ending_off_the_goal_is_not_a_success(rotorpy, tmp_path, monkeypatch, capsys):
    """A flight that ran to its end but stopped farther from the goal than the tolerance exits
    1, says so, and leaves a good sim.json of an earlier run as it was (a short straight route:
    any flight ends farther than 1e-9 m from its goal)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    _route_file(tmp_path / "route.json", SHORT)
    (tmp_path / "sim.json").write_text("earlier good result")
    assert main(["simulate", "route.json", "--scenario", "scene.json", "--no-plot",
                 "--goal-tolerance", "1e-9"]) == 1
    out = capsys.readouterr().out
    assert "FROM THE GOAL" in out and "wrote sim.failed.json" in out
    assert (tmp_path / "sim.json").read_text() == "earlier good result"
    r = json.loads((tmp_path / "sim.failed.json").read_text())["result"]
    assert r["status"] == "off_goal" and r["completed"] and not r["reached_goal"]
    assert r["failures"] == ["off_goal"]
    assert main(["simulate", "route.json", "--scenario", "scene.json", "--rate", "0.001"]) == 2
    assert "rate_hz" in capsys.readouterr().err


def test_simulate_cli_bad_input(rotorpy, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _route_file(tmp_path / "route.json", ARC)  # scenario 'two-blocks' is not bundled
    assert main(["simulate", "route.json", "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scenario" in err
    record = json.loads((tmp_path / "route.json").read_text())
    record["segments"] = []
    (tmp_path / "empty.json").write_text(json.dumps(record))
    assert main(["simulate", "empty.json", "--scenario", "medium"]) == 2
    assert "holds no route" in capsys.readouterr().err


def test_simulate_cli_without_rotorpy(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _route_file(tmp_path / "route.json", ARC, scenario="medium")
    for name in [m for m in sys.modules if m == "rotorpy" or m.startswith("rotorpy.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rotorpy", None)  # import rotorpy -> ImportError
    assert main(["simulate", "route.json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'flypath[sim]'" in err
    assert not (tmp_path / "sim.json").exists()


@pytest.mark.slow
def test_simulate_fails_a_flight_off_the_track(rotorpy, tmp_path, monkeypatch, capsys):
    """The flight check is an acceptance test: a cross-track error beyond the tolerance fails
    it (exit 1, one line naming the failure, the status and failures in the file). A short
    straight route: in a 3 m/s crosswind no flight keeps within 1e-6 m of its track."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    _route_file(tmp_path / "route.json", SHORT)
    assert main(["simulate", "route.json", "--scenario", "scene.json", "--no-plot",
                 "--cross-track-tolerance", "1e-6", "--wind", "3,90", "--gust", "0.5"]) == 1
    out = capsys.readouterr().out
    assert out.startswith("flight check FAILED (off_track)") and "wind 3 m/s" in out
    rec = json.loads((tmp_path / "sim.failed.json").read_text())
    assert formats.violation("simulation", rec) is None
    r = rec["result"]
    assert r["status"] == "off_track" and r["failures"] == ["off_track"] and r["reached_goal"]
    assert rec["params"]["wind"] == {"speed": 3.0, "direction_deg": 90.0, "gust": 0.5, "seed": 0}


@pytest.mark.slow
def test_a_vehicle_is_flown_with_an_integral_term_that_holds_the_track_in_wind(rotorpy):
    """A steady crosswind pushes the SE3 controller off a straight leg by drag / (m kp); the
    integral term a vehicle is flown with (as an autopilot's position loop has) takes most of
    that error away."""
    from flypath.sim import VEHICLE_POSITION_INTEGRAL, Wind, simulate_route
    from flypath.vehicle import get_vehicle

    quad = get_vehicle("delivery-quad")
    line = from_polyline([[0, 0], [40, 0]])
    kw = {"limits": SpeedLimits.for_vehicle(quad), "vehicle": quad, "settle_s": 1.0,
          "wind": Wind(5.0, 90.0)}
    plain = simulate_route(line, None, position_integral=0.0, **kw)
    held = simulate_route(line, None, **kw)
    assert held.params["position_integral"] == VEHICLE_POSITION_INTEGRAL > 0
    assert plain.params["position_integral"] == 0.0
    assert "position integral" in held.params["controller"]
    assert plain.reached_goal and held.reached_goal
    assert plain.cross_track_max_m > 0.02  # the wind's push is visible without it
    # the first gust of wind meets both alike; after it, the integral holds the track
    assert held.cross_track_max_m < plain.cross_track_max_m
    assert held.cross_track_mean_m < 0.5 * plain.cross_track_mean_m
    # a RotorPy parameter set by name: no integral (test_straight_line_flight_tracks_within_a_
    # centimetre's flight checks it)
    with pytest.raises(OptionError, match="position_integral"):
        simulate_route(line, None, position_integral=50.0)


def test_wind_is_the_same_for_a_seed_and_has_its_mean():
    from flypath.sim import Wind

    w = Wind(5.0, 90.0, gust=1.0, seed=3)
    t = np.linspace(0.0, 600.0, 6001)
    v = np.array([w.update(x) for x in t])
    assert np.array_equal(v, np.array([Wind(5.0, 90.0, 1.0, seed=3).update(x) for x in t]))
    assert v[:, 0].mean() == pytest.approx(0.0, abs=0.05)
    assert v[:, 1].mean() == pytest.approx(5.0, abs=0.05)
    assert v[:, 1].std() == pytest.approx(1.0, rel=0.05) and np.all(v[:, 2] == 0)
    with pytest.raises(OptionError):
        Wind(-1.0)


def test_heavy_lift_parameters(rotorpy):
    from flypath.sim import vehicle_params
    from flypath.vehicle import get_vehicle

    p = vehicle_params(get_vehicle("heavy-lift"))
    thrust = p["num_rotors"] * p["k_eta"] * p["rotor_speed_max"] ** 2
    assert p["mass"] == 10.0 and thrust / (p["mass"] * 9.81) == pytest.approx(1.8)
    with pytest.raises(OptionError, match="no RotorPy model"):
        vehicle_params(get_vehicle("fixed-wing"))
