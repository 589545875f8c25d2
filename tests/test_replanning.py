"""Re-planning in flight: pop-ups on and off the route, a sealed goal, the G2 join, the API."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flypath.checking import verify_path
from flypath.cli import main
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.replanning import FlightStatus, Replanner, RouteChain, simulate_flight
from flypath.world import Circle, Event, Rect, World, bundled_scenario, scenario_from_dict


def _scene(events):
    data = {"name": "t", "bounds": {"min": [0, 0], "max": [100, 100]}, "start": [10, 10],
            "goal": [90, 90], "obstacles": [{"type": "rect", "min": [40, 10], "max": [50, 30]}],
            "events": events}
    return scenario_from_dict(data)


def _all_obstacles(scene, result):
    w = scene.world()
    return World.from_obstacles(w.lo, w.hi, (*w.obstacles, *result.popups))


@pytest.mark.parametrize("planner", ["flyable", "g2-bezier-rrt"])
def test_popup_on_the_route_forces_a_replan_and_is_avoided(planner):
    ev = {"type": "obstacle_appears", "obstacle": {"type": "circle", "center": [50, 50],
                                                   "radius": 4}}
    scene = _scene([ev])
    res = simulate_flight(scene, planner, seed=0)
    assert res.status is FlightStatus.REACHED
    assert len(res.events) == 1 and res.events[0]["blocks_route"] and res.events[0]["replanned"]
    assert len(res.joins) == 1
    v = verify_path(_all_obstacles(scene, res), res.segments)
    assert not v.collides and v.kappa_max <= 0.5
    j = res.joins[0]
    assert j["position"] <= 1e-9 and j["heading"] <= 1e-9 and j["curvature"] <= 1e-9
    np.testing.assert_allclose(res.segments[0, 0], [10, 10])
    np.testing.assert_allclose(res.segments[-1, 3], [90, 90])
    np.testing.assert_allclose(res.segments[1:, 0], res.segments[:-1, 3])
    assert path_metrics(res.segments).kappa_jump <= 1e-9


def test_popup_off_the_route_causes_no_replan():
    ev = {"type": "obstacle_appears", "obstacle": {"type": "rect", "min": [80, 5],
                                                   "max": [90, 12]}, "detected_at": [60, 60]}
    scene = _scene([ev])
    res = simulate_flight(scene, "flyable", seed=0)
    assert res.status is FlightStatus.REACHED
    assert res.events and not res.events[0]["blocks_route"] and not res.joins
    assert len(res.plans) == 1


def test_undetected_obstacle_is_not_avoided_but_checked():
    # sensor range 0.5 m and no detected_at: a pop-up just off the straight line is never seen
    ev = Event(Circle((70, 75), 2.0))
    scene = _scene([])
    res = simulate_flight(scene, "flyable", seed=0, sensor_range=0.5, events=[ev])
    assert res.status is FlightStatus.REACHED and not res.events
    assert res.popups == (ev.obstacle,)


def test_sealed_goal_ends_in_the_stated_safe_manoeuvre():
    walls = [{"type": "rect", "min": [84, 84], "max": [96, 85]},
             {"type": "rect", "min": [84, 95], "max": [96, 96]},
             {"type": "rect", "min": [84, 84], "max": [85, 96]},
             {"type": "rect", "min": [95, 84], "max": [96, 96]}]
    events = [{"type": "obstacle_appears", "obstacle": w, "detected_at": [50, 50]}
              for w in walls]
    scene = _scene(events)
    res = simulate_flight(scene, "flyable", seed=0, hold_s=3.0)
    assert res.status is FlightStatus.HELD and not res.reached
    assert "holding" in res.message
    # it stopped on the still-free part, before any obstacle
    v = verify_path(_all_obstacles(scene, res), res.segments)
    assert not v.collides
    assert len(res.plans) > 2  # it kept trying while holding


def _closed_street():
    """A 4 m street between two blocks, closed 50 m in by a pop-up: no U-turn fits in it."""
    data = {"name": "closed", "bounds": {"min": [0, 0], "max": [100, 100]}, "start": [10, 50],
            "goal": [90, 50],
            "obstacles": [{"type": "rect", "min": [20, 0], "max": [80, 48]},
                          {"type": "rect", "min": [20, 52], "max": [80, 90]}],
            "events": [{"type": "obstacle_appears",
                        "obstacle": {"type": "rect", "min": [60, 48], "max": [61, 52]}}]}
    return scenario_from_dict(data)


def test_a_multirotor_stopped_short_of_a_closed_street_turns_on_the_spot():
    from flypath.replanning.flight import STOP_MARGIN_M

    scene = _closed_street()
    res = simulate_flight(scene, "flyable", seed=0)
    assert res.status is FlightStatus.REACHED
    # the re-plans with its heading found nothing; the one from rest did
    assert [p["status"] for p in res.plans[1:-1]] and \
        all(p["status"] != "solved" and "at_rest" not in p for p in res.plans[1:-1])
    last = res.plans[-1]
    assert last["at_rest"] and last["reason"] == "turn at rest" and last["status"] == "solved"
    assert last["start"]["heading"] is None
    (join,) = res.joins
    assert join["at_rest"] and join["position"] <= 1e-9
    assert join["heading"] > math.radians(150)  # back the way it came
    # it stopped about 1 m short of the pop-up (its face at x = 60; the first colliding point
    # is found on samples 0.1 m apart), where the kept route ends
    at = np.asarray(last["start"]["position"])
    assert abs(at[1] - 50.0) <= 1e-9 and 0.0 <= 60.0 - STOP_MARGIN_M - at[0] <= 0.2
    k = int(np.argmin(np.hypot(*(res.segments[:, 3] - at).T)))
    np.testing.assert_allclose(res.segments[k, 3], at, atol=1e-9)
    assert res.segments[: k + 1, :, 0].max() <= at[0] + 1e-9
    np.testing.assert_allclose(res.segments[-1, 3], [90, 50])  # the goal
    assert not verify_path(_all_obstacles(scene, res), res.segments).collides
    # the turn takes its time at the yaw rate
    quick = simulate_flight(scene, "flyable", seed=0, yaw_rate_deg_s=1e9)
    assert res.turns_s == pytest.approx(join["heading"] / math.radians(45.0))
    assert res.flight_time_s - quick.flight_time_s == pytest.approx(res.turns_s, abs=0.11)
    with pytest.raises(OptionError):
        simulate_flight(scene, "flyable", yaw_rate_deg_s=0.0)


def test_the_flight_file_of_a_turn_at_rest_conforms(tmp_path, monkeypatch, capsys):
    import jsonschema

    from flypath import formats

    monkeypatch.chdir(tmp_path)
    (tmp_path / "closed.json").write_text(json.dumps(_closed_street().to_dict()))
    assert main(["fly", "closed.json", "--vehicle", "point", "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "1 turned on the spot at rest" in out and "largest join jump 0.0e+00" in out
    rec = json.loads((tmp_path / "flight.json").read_text())
    jsonschema.Draft7Validator(formats.schema("flight")).validate(rec)
    assert formats.violation("flight", rec) is None
    assert rec["joins"][0]["at_rest"] and rec["metrics"]["sharpness_max"] is None


def test_an_aircraft_that_cannot_hover_never_turns_at_rest():
    res = simulate_flight(_closed_street(), "flyable", seed=0, hover=False)
    assert not res.reached
    assert not any(p.get("at_rest") for p in res.plans)
    assert not any(j.get("at_rest") for j in res.joins)


def test_popup_scene_both_events():
    scene = bundled_scenario("popup")
    res = simulate_flight(scene, "flyable", seed=0)
    assert res.reached and len(res.events) == 2
    assert not verify_path(_all_obstacles(scene, res), res.segments).collides


def test_replanner_api_map_updates():
    scene = bundled_scenario("medium")
    rp = Replanner(scene.world(), scene.goal, "flyable", time_budget_s=0.5)
    first, _ = rp.plan_from(np.array(scene.start, float), None)
    chain = RouteChain(first.segments)
    popup = Rect((48, 33), (52, 37))
    assert rp.first_blocked(chain, 0.0) is None
    rp.add_obstacle(popup)
    assert rp.first_blocked(chain, 0.0) is not None
    out = rp.replan(chain, s_now=5.0, speed=5.0)
    assert out.success and out.kept.shape[0] >= 1
    new = out.result.segments
    assert verify_path(rp.world, new).ok
    d = new[0, 1] - new[0, 0]
    assert math.atan2(d[1], d[0]) == pytest.approx(out.heading, abs=1e-12)
    rp.remove_obstacle(popup)
    assert rp.first_blocked(chain, 0.0) is None
    with pytest.raises(OptionError):
        rp.remove_obstacle(popup)


def test_zero_curvature_points():
    straight = bezier.straight([0, 0], [10, 0])
    curve = np.array([[10.0, 0.0], [12.0, 0.0], [12.0, 0.0], [14.0, 2.0]])  # single corner
    chain = RouteChain(np.stack([straight, curve]))
    k, t, s = chain.zero_curvature_point(3.0)
    assert k == 0 and s == pytest.approx(3.0) and 0 < t < 1
    k, t, s = chain.zero_curvature_point(11.0)
    assert k == 1 and t == 1.0 and s == pytest.approx(chain.length)


def test_fly_cli(tmp_path, monkeypatch, capsys):
    """``flypath fly`` writes the flight, its figure and, with ``--gif``, its animation. The
    animation is drawn by ``flight_animation`` as the command calls it, with one frame every
    4 s of the flight instead of every 0.5 s (7 frames, not 48: a frame costs 0.3-0.5 s)."""
    from flypath.plotting import flight

    monkeypatch.chdir(tmp_path)
    animated = []
    draw = flight.flight_animation

    def fewer_frames(*args, **kwargs):
        animated.append(kwargs)
        draw(*args, **kwargs, every_s=4.0)

    monkeypatch.setattr(flight, "flight_animation", fewer_frames)
    assert main(["fly", "popup", "--seed", "0", "--gif", "f.gif"]) == 0
    assert animated == [{"speed": 5.0}]  # the command's call, at the flight's speed
    rec = json.loads((tmp_path / "flight.json").read_text())
    assert rec["status"] == "reached_goal" and rec["segments"] and rec["plans"]
    assert rec["events"] and all("latency_ms" not in e for e in rec["events"])
    assert rec["repeatable"] is True and rec["replan_budget"] == {"iterations": 1000}
    assert rec["verification"]["collides"] is False
    for f in ("flight.png", "f.gif"):
        assert (tmp_path / f).stat().st_size > 10_000
    assert "flight reached_goal" in capsys.readouterr().out


def test_fly_cli_bad_input(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["fly", "popup", "--speed", "-1"])
    assert exc.value.code == 2
    for bad in (["--replan-iterations", "0"], ["--replan-time-budget", "0"],
                ["--replan-latency", "-0.1"]):
        with pytest.raises(SystemExit) as exc:
            main(["fly", "popup", *bad])
        assert exc.value.code == 2
    assert main(["fly", "popup", "--planner", "nope"]) == 2
    assert "planner" in capsys.readouterr().err


def test_popup_polygon_with_a_margin_is_avoided_by_the_margin():
    """A pop-up footprint (a polygon, turned) on the route, with a 1 m margin: re-planned
    around, and the flown route keeps 1 m from it and from the known obstacle."""
    ev = {"type": "obstacle_appears",
          "obstacle": {"type": "polygon", "points": [[44, 52], [56, 46], [60, 54], [48, 60]]}}
    scene = scenario_from_dict({**_scene([ev]).to_dict(), "safety_margin": 1.0})
    res = simulate_flight(scene, "flyable", seed=0)
    assert res.status is FlightStatus.REACHED and res.events and res.events[0]["replanned"]
    w = scene.world()
    v = verify_path(World.from_obstacles(w.lo, w.hi, (*w.obstacles, *res.popups), margin=1.0),
                    res.segments)
    assert not v.collides and v.min_clearance_m >= 1.0 - 1e-9
    assert res.joins[0]["heading"] <= 1e-9 and res.joins[0]["curvature"] <= 1e-9


def _fly(tmp_path, name, *extra):
    out = tmp_path / name
    code = main(["fly", "popup", "--no-plot", "--out", str(out), *extra])
    return code, out.read_bytes()


@pytest.mark.parametrize("seed", ["4", "9"])
def test_fly_is_repeatable_for_a_seed(tmp_path, capsys, seed):
    """The default re-plan budget counts iterations: the same seed gives the same flight file,
    byte for byte (seed 9 re-plans in vain twice while holding, which used to hit the clock)."""
    args = ("--planner", "g2-bezier-rrt", "--seed", seed)
    first, second = _fly(tmp_path, "a.json", *args), _fly(tmp_path, "b.json", *args)
    assert first[0] == second[0] == 0
    assert first[1] == second[1]
    rec = json.loads(first[1])
    assert rec["repeatable"] is True and "iterations" in rec["replan_budget"]
    assert "latency_ms" not in json.dumps(rec)
    assert "repeatable" in capsys.readouterr().out


def test_fly_wall_clock_budget_is_said(tmp_path, capsys):
    """A wall-clock budget is said in the output and the file, whatever the flight gives: how
    far the re-plan gets in its time depends on the machine's load (under load it may find no
    route and hold; then the flight file is written under the name that says failure)."""
    out = tmp_path / "t.json"
    code = main(["fly", "popup", "--no-plot", "--out", str(out), "--planner", "g2-bezier-rrt",
                 "--seed", "4", "--replan-time-budget", "0.5"])
    failed = tmp_path / "t.failed.json"
    assert (code, out.exists(), failed.exists()) in {(0, True, False), (1, False, True)}
    rec = json.loads((out if code == 0 else failed).read_text())
    assert rec["repeatable"] is False
    assert rec["replan_budget"] == {"time_s": 0.5}
    assert "NOT repeatable" in capsys.readouterr().out


def test_timings_only_when_asked(tmp_path, capsys):
    code, data = _fly(tmp_path, "t.json", "--seed", "0", "--timings")
    rec = json.loads(data)
    assert code == 0 and all("latency_ms" in p for p in rec["plans"])
    assert all("latency_ms" in e for e in rec["events"])


def test_replanner_budget_and_look_ahead_are_stated():
    w = bundled_scenario("popup").world()
    rp = Replanner(w, (90, 90), "g2-bezier-rrt")
    assert rp.repeatable and rp.budget.max_iter == 1000 and rp.budget.time_limit_s is None
    assert rp.look_ahead(5.0) == pytest.approx(5.0 * 0.1 + 1.0)
    rp = Replanner(w, (90, 90), "g2-bezier-rrt", time_budget_s=0.4)
    assert not rp.repeatable and rp.budget_record() == {"time_s": 0.4}
    assert rp.look_ahead(5.0) == pytest.approx(3.0)  # the latency allowance: the time budget
    rp = Replanner(w, (90, 90), "flyable", replan_iterations=50, replan_latency_s=0.0)
    assert rp.budget_record() == {"iterations": 50} and rp.look_ahead(5.0) == 1.0
    for bad in ({"replan_iterations": 0}, {"replan_iterations": 2.5},
                {"replan_latency_s": -1.0}, {"time_budget_s": 0.0}):
        with pytest.raises(OptionError):
            Replanner(w, (90, 90), "flyable", **bad)


# -- the flight loop cannot step past its sensor; exit 0 only for a verified flight -----------


def test_sensing_step_never_outruns_the_sensor():
    from flypath.replanning.flight import DETECT_AT_RADIUS_M, SENSOR_STEP_FRACTION, sensing_step

    assert sensing_step(0.1, 5.0, 15.0) == 0.1  # the usual flight: unchanged
    for speed in (1.0, 20.0, 400.0, 3000.0):
        for rng in (0.1, 2.0, 15.0, 100.0):
            step = sensing_step(0.1, speed, rng)
            assert 0 < step <= 0.1
            assert speed * step <= min(SENSOR_STEP_FRACTION * rng, DETECT_AT_RADIUS_M) + 1e-12


@pytest.mark.parametrize("speed, sensor", [(400.0, 15.0), (60.0, 0.1), (5.0, 0.1)])
def test_no_flight_exits_0_through_an_obstacle(tmp_path, monkeypatch, capsys, speed, sensor):
    """Fast flights and short sensors: the flight may end short of the goal (unavoidable, held)
    but never reports success with its flown route through an obstacle, pop-ups included."""
    monkeypatch.chdir(tmp_path)
    for seed in range(3):
        code = main(["fly", "popup", "--planner", "g2-bezier-rrt", "--seed", str(seed),
                     "--speed", str(speed), "--sensor-range", str(sensor), "--no-plot"])
        out = capsys.readouterr().out
        name = "flight.json" if code == 0 else "flight.failed.json"
        rec = json.loads((tmp_path / name).read_text())
        collides = rec["verification"] is not None and rec["verification"]["collides"]
        assert code in (0, 1)
        assert not (code == 0 and collides), out
        assert (code == 0) == (rec["status"] == "reached_goal" and not collides)
        assert rec["params"]["dt_s"] * speed <= 0.25 * sensor + 1e-12
        (tmp_path / name).unlink()


def test_a_map_without_obstacles_plans_and_flies(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "empty.json").write_text(json.dumps({
        "name": "empty", "bounds": {"min": [0, 0], "max": [100, 100]}, "start": [10, 10],
        "goal": [90, 90], "obstacles": []}))
    assert main(["plan", "empty.json", "--no-plot"]) == 0
    assert json.loads((tmp_path / "route.json").read_text())["verification"][
        "min_clearance_m"] is None  # nothing to be clear of, written as null (not Infinity)
    assert main(["fly", "empty.json", "--no-plot"]) == 0
    rec = json.loads((tmp_path / "flight.json").read_text())
    assert rec["status"] == "reached_goal" and rec["verification"]["min_clearance_m"] is None
