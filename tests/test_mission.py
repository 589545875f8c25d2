"""Missions: the verification gate (:func:`flypath.mission.require_safe_route`), complete
missions in .plan and WPL and their round trips, the offboard trajectory."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flypath.cli import main
from flypath.errors import FlypathError
from flypath.mission import UnsafeRouteError, require_safe_route
from flypath.path import read_path

ORIGIN = "47.3769,8.5417"


@pytest.fixture(scope="module")
def routes(tmp_path_factory):
    """A good default route on medium and one reported colliding (rrt-global-bezier)."""
    d = tmp_path_factory.mktemp("routes")
    assert main(["plan", "medium", "--out", str(d / "good.json"), "--no-plot"]) == 0
    assert main(["plan", "medium", "--planner", "rrt-global-bezier", "--seed", "673228719",
                 "--out", str(d / "bad.json"), "--no-plot"]) == 1
    return d / "good.json", d / "bad.failed.json"


def _through_obstacle(path):
    """A hand-built route straight through an obstacle of medium, recorded as colliding-free
    (a forged or stale record: the re-verification must catch it)."""
    from flypath.path import from_polyline
    from flypath.world import bundled_scenario

    obs = bundled_scenario("medium").obstacles[0]  # Rect(min=(20, 24), max=(34, 38))
    c = (np.asarray(obs.min, dtype=float) + np.asarray(obs.max, dtype=float)) / 2
    segs = from_polyline([c - [3.0, 0.0], c, c + [3.0, 0.0]])
    rec = json.loads(json.dumps({"scenario": "medium", "planner": "hand", "success": True,
                                 "status": "solved", "segments": segs.tolist(),
                                 "metrics": None, "timing_ms": {}, "params": {},
                                 "verification": {"collides": False}}))
    path.write_text(json.dumps(rec))
    return path


def test_gate_passes_a_safe_route(routes):
    good, _ = routes
    assert require_safe_route(read_path(good), route_path=str(good),
                              allow_unverified=False) is None


def test_gate_refuses_a_colliding_route_naming_the_first_hit(routes):
    _, bad = routes
    pf = read_path(bad)
    with pytest.raises(UnsafeRouteError, match=r"first hit in segment \d+ at \(") as exc:
        require_safe_route(pf, route_path=str(bad), allow_unverified=False)
    assert isinstance(exc.value, FlypathError) and "\n" not in str(exc.value)
    warning = require_safe_route(pf, route_path=str(bad), allow_unverified=True)
    assert warning is not None and warning.startswith("warning:") and "\n" not in warning


def test_gate_reverifies_rather_than_trusting_the_record(tmp_path):
    path = _through_obstacle(tmp_path / "forged.json")
    with pytest.raises(UnsafeRouteError, match="first hit"):
        require_safe_route(read_path(path), route_path=str(path), allow_unverified=False)


def test_gate_falls_back_to_the_recorded_verification(routes, tmp_path):
    _, bad = routes
    rec = json.loads(bad.read_text())
    rec["scenario"] = "no-such-scene.json"
    path = tmp_path / "moved.json"
    path.write_text(json.dumps(rec))
    with pytest.raises(UnsafeRouteError, match="recorded verification says it collides"):
        require_safe_route(read_path(path), route_path=str(path), allow_unverified=False)
    rec["verification"]["collides"] = False
    path.write_text(json.dumps(rec))
    assert require_safe_route(read_path(path), route_path=str(path),
                              allow_unverified=False) is None
    del rec["verification"]
    path.write_text(json.dumps(rec))
    with pytest.raises(UnsafeRouteError, match="cannot be verified"):
        require_safe_route(read_path(path), route_path=str(path), allow_unverified=False)


def test_export_refuses_unless_overridden(routes, tmp_path, capsys):
    _, bad = routes
    out = tmp_path / "bad.plan"
    assert main(["export", str(bad), "--origin", ORIGIN, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert not out.exists() and len(err.strip().splitlines()) == 1 and "first hit" in err
    assert main(["export", str(bad), "--origin", ORIGIN, "--out", str(out),
                 "--allow-unverified"]) == 0
    err = capsys.readouterr().err
    assert out.exists() and "warning:" in err and "--allow-unverified" in err


# -- complete missions --------------------------------------------------------------------------

FRAME_ORIGIN = (47.3769, 8.5417)


@pytest.fixture(scope="module")
def segs(routes):
    return read_path(routes[0]).segments


@pytest.mark.parametrize("end,command", [("land", 21), ("hold", 17), ("rtl", 20)])
def test_mission_is_complete(segs, end, command):
    from flypath.export import LocalFrame, build_mission

    m = build_mission(segs, LocalFrame(*FRAME_ORIGIN), alt=25.0, tolerance=0.05, end=end)
    home, takeoff, *route, last = m.items
    assert (home.command, home.frame, home.alt) == (16, 0, 0.0)
    assert (takeoff.command, takeoff.frame, takeoff.alt) == (22, 3, 25.0)
    assert (takeoff.lat, takeoff.lon) == (home.lat, home.lon)
    assert last.command == command
    assert route[0].command == 178  # a speed before the first leg
    wps = [it for it in route if it.command == 16]
    assert len(wps) == len(m.waypoints) - 1 and all(it.alt == 25.0 for it in wps)
    assert all(it.params[0] == 0 and it.params[1] > 0 and it.params[2] == 0 for it in wps)


def test_corners_stay_within_the_tolerance(segs):
    """Polyline within tolerance/2 of the curve; each corner's triangle bound within
    tolerance/2 of the polyline; so the flown corner within the tolerance of the curve."""
    from flypath.export import acceptance_radii, waypoints
    from flypath.geometry import bezier

    tol = 0.05
    pts = waypoints(segs, tol / 2)
    r, bound = acceptance_radii(pts, tol / 2)
    assert bound.max() <= tol / 2 * (1 + 1e-9) and (r > 0).all()
    legs = np.hypot(*np.diff(pts, axis=0).T)
    assert (r[1:-1] <= 0.5 * np.minimum(legs[:-1], legs[1:]) + 1e-12).all()
    # the chord between the points r before and r after each vertex (the triangle's far side)
    u_in = (pts[1:-1] - pts[:-2]) / legs[:-1, None]
    u_out = (pts[2:] - pts[1:-1]) / legs[1:, None]
    mid = pts[1:-1] + 0.5 * r[1:-1, None] * (u_out - u_in)
    dense = bezier.evaluate(segs, np.linspace(0, 1, 2000)).reshape(-1, 2)
    d = np.hypot(*(mid[:, None, :] - dense[None]).transpose(2, 0, 1)).min(axis=1)
    assert d.max() <= tol * (1 + 1e-6)


def test_commanded_speeds_never_exceed_the_profile(segs):
    from flypath.export import SPEED_STEP, LocalFrame, build_mission
    from flypath.trajectory import SpeedLimits, lateral_acceleration_at

    limits = SpeedLimits(v_max=8.0, a_lat_max=3.0)
    m = build_mission(segs, LocalFrame(*FRAME_ORIGIN), alt=30.0, tolerance=0.05, limits=limits)
    assert (m.speeds <= 8.0).all() and (m.speeds >= SPEED_STEP).all()
    assert np.allclose(m.speeds / SPEED_STEP, np.round(m.speeds / SPEED_STEP))
    changes = [it for it in m.items if it.command == 178]
    assert len(changes) == 1 + int((np.diff(m.speeds) != 0).sum())
    # flown at its slowest commanded speed, the route needs no more than a_lat_max anywhere
    assert lateral_acceleration_at(segs, float(m.speeds.min())) <= 3.0 + 1e-6


def test_plan_has_the_keys_qgc_requires(routes, tmp_path):
    from flypath.mission import PLAN_ITEM_KEYS, PLAN_KEYS, PLAN_MISSION_KEYS, read_plan

    out = tmp_path / "m.plan"
    assert main(["export", str(routes[0]), "--origin", ",".join(map(str, FRAME_ORIGIN)),
                 "--out", str(out), "--autopilot", "ardupilot"]) == 0
    plan = json.loads(out.read_text())
    assert set(PLAN_KEYS) <= set(plan) and set(PLAN_MISSION_KEYS) <= set(plan["mission"])
    assert plan["fileType"] == "Plan" and plan["mission"]["firmwareType"] == 3
    for it in plan["mission"]["items"]:
        assert set(PLAN_ITEM_KEYS) <= set(it) and len(it["params"]) == 7
        assert ("AltitudeMode" in it) == (it["frame"] != 2)
    assert [it["doJumpId"] for it in plan["mission"]["items"]] == \
        list(range(1, len(plan["mission"]["items"]) + 1))
    del plan["mission"]["plannedHomePosition"]
    out.write_text(json.dumps(plan))
    with pytest.raises(FlypathError, match="no mission.plannedHomePosition"):
        read_plan(out)


# -- offboard -----------------------------------------------------------------------------------


def test_offboard_setpoints_follow_the_route(segs):
    from flypath.export import offboard_setpoints
    from flypath.geometry import bezier

    sp = offboard_setpoints(segs, 50.0, alt=20.0)
    assert np.allclose(np.diff(sp.t[:-1]), 0.02) and sp.t[-1] - sp.t[-2] <= 0.02 + 1e-12
    assert np.allclose(sp.position[0], [0, 0, 20]) and (sp.position[:, 2] == 20).all()
    dense = bezier.evaluate(segs, np.linspace(0, 1, 20_000)).reshape(-1, 2) - segs[0, 0]
    d = np.hypot(*(sp.position[::10, None, :2] - dense[None]).transpose(2, 0, 1)).min(axis=1)
    assert d.max() < 0.01
    # velocity is the time derivative of position, heading its direction
    fd = np.gradient(sp.position[:, :2], sp.t, axis=0)
    # (linear in time between the profile's samples, 5 cm apart: within 0.2 m/s)
    assert np.abs(fd[5:-5] - sp.velocity[5:-5, :2]).max() < 0.2
    moving = np.hypot(*sp.velocity[:, :2].T) > 0.5
    ang = np.arctan2(sp.velocity[moving, 1], sp.velocity[moving, 0])
    assert np.abs(np.angle(np.exp(1j * (ang - sp.yaw[moving])))).max() < 0.02


def test_px4_and_ros2_frames(segs, tmp_path):
    from flypath.export import offboard_setpoints, write_offboard, yaw_enu_to_ned

    assert np.allclose(yaw_enu_to_ned(np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])),
                       [np.pi / 2, 0.0, -np.pi / 2, np.pi])
    sp = offboard_setpoints(segs, 20.0, alt=30.0)
    write_offboard(sp, tmp_path / "o.csv", "px4-offboard")
    rows = np.loadtxt(tmp_path / "o.csv", delimiter=",", skiprows=1)
    assert np.allclose(rows[:, 1], sp.position[:, 1], atol=1e-6)  # north = y
    assert np.allclose(rows[:, 2], sp.position[:, 0], atol=1e-6)  # east = x
    assert np.allclose(rows[:, 3], -30.0) and np.allclose(rows[:, 0], sp.t * 1e6, atol=0.5)
    write_offboard(sp, tmp_path / "o.json", "ros2")
    doc = json.loads((tmp_path / "o.json").read_text())
    p = doc["points"][-1]
    q = p["transforms"][0]["rotation"]
    assert np.isclose(2 * np.arctan2(q["z"], q["w"]) % (2 * np.pi), sp.yaw[-1] % (2 * np.pi))
    t = p["time_from_start"]
    assert np.isclose(t["sec"] + t["nanosec"] * 1e-9, sp.t[-1])
    assert len(doc["points"]) == sp.t.size


def test_offboard_cli(routes, tmp_path, capsys):
    out = tmp_path / "o.csv"
    assert main(["export", str(routes[0]), "--format", "offboard-csv", "--rate", "10",
                 "--out", str(out)]) == 0  # no origin needed: local metres
    head = out.read_text().splitlines()[0].split(",")
    assert head[:4] == ["t", "x", "y", "z"]
    assert main(["export", str(routes[0]), "--format", "ros2", "--rate", "5000",
                 "--out", str(out)]) == 2


# -- provenance ---------------------------------------------------------------------------------


@pytest.mark.parametrize("stats,produced", [({}, "flyable"),
                                            ({"fallback": "g2-bezier-rrt"}, "g2-bezier-rrt")])
def test_route_file_records_who_produced_it(tmp_path, stats, produced):
    from flypath import formats
    from flypath.path import path_record, write_path
    from flypath.planners.base import PlanResult, PlanStatus, Timing

    result = PlanResult(PlanStatus.SOLVED, "flyable", np.zeros((0, 4, 2)), Timing(1.0, 0.5, 0.5),
                        stats=stats)
    rec = path_record(result, scenario="medium", seed=0, params={}, metrics=None)
    prov = rec["provenance"]
    assert prov["requested"] == "flyable" and prov["produced_by"] == produced
    assert prov["handed_over"] is bool(stats) and prov["status"] == "solved"
    assert prov["guarantees"]["checks"] == "exact" and prov["guarantees"]["joints"] == "g2"
    write_path(tmp_path / "r.json", rec)
    assert formats.violation("route", json.loads((tmp_path / "r.json").read_text())) is None
    del rec["provenance"]  # files written before it still load
    assert formats.violation("route", rec) is None
    rec["provenance"] = {"requested": "x"}
    assert formats.violation("route", rec) is not None
