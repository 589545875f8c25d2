"""The fixed-wing flight check (flypath.sim.fixed_wing): a coordinated-turn model flown with path
following; what it passes, what it fails, and ``flypath simulate --vehicle fixed-wing``."""

from __future__ import annotations

import dataclasses
import functools
import json
import math

import numpy as np
import pytest

import flypath
from flypath import formats
from flypath.checking.checks import clearance
from flypath.city import City
from flypath.cli import main
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.path import from_polyline
from flypath.planners import Budget, Problem, make_planner
from flypath.replanning.loiter import loiter_loop
from flypath.sim import Wind
from flypath.sim.fixed_wing import FIXED_WING_CROSS_TRACK_TOLERANCE_M, simulate_fixed_wing
from flypath.vehicle import get_vehicle
from flypath.world import Scenario, World
from flypath.world.obstacles import Circle

FW = get_vehicle("fixed-wing")
WORLD = World.from_obstacles((0, 0), (800, 800), [Circle((400, 400), 60)])


@functools.cache
def _turning_route() -> np.ndarray:
    """Round a circle: two turns near the vehicle's tightest (flyable, certified)."""
    problem = Problem(WORLD, np.array([100.0, 100.0]), np.array([700.0, 700.0]),
                      kappa_max=FW.kappa_max, turn_jerk=FW.turn_jerk)
    res = make_planner("flyable").solve(problem, budget=Budget(max_iter=2000), rng=0)
    assert res.success
    return res.segments


def test_a_straight_leg_is_tracked_and_a_steady_crosswind_is_crabbed():
    line = from_polyline([[0, 0], [400, 0]])
    still = simulate_fixed_wing(line, vehicle=FW)
    assert still.passed and still.cross_track_max_m < 1e-9 and still.saturation_share == 0.0
    assert still.velocity[:, :2].min(axis=0)[0] >= FW.v_min - 1e-9  # never below v_min
    crossed = simulate_fixed_wing(line, vehicle=FW, wind=Wind(5.0, 90.0))
    # it arrives crabbed; as it speeds up from 12 to 18 m/s the crab it needs changes
    assert crossed.passed and crossed.cross_track_max_m < FIXED_WING_CROSS_TRACK_TOLERANCE_M
    assert crossed.params["model"].startswith("flypath coordinated-turn")


def test_the_route_round_a_circle_passes_in_still_air():
    res = simulate_fixed_wing(_turning_route(), WORLD, vehicle=FW)
    assert res.passed, res.failures
    assert 5.0 < res.tilt_max_deg <= FW.tilt_max_deg  # it banks into the turns
    assert res.cross_track_max_m <= FIXED_WING_CROSS_TRACK_TOLERANCE_M
    assert res.min_clearance_m > 0.0 and res.goal_error_m < 5.0


def test_turns_at_the_planned_bank_leave_bank_to_correct_with():
    # the time-optimal profile flies every turn it can at a_lat_max; the preset plans that at a
    # 25 deg bank and may bank 30, so a loop of spiral corners at kappa_max (and at half of it,
    # flown faster) is flown in still air with bank to spare. At a_lat_max = g tan 30 deg (the
    # bank limit itself: the preset before) the same loops saturate the bank
    for kappa in (FW.kappa_max, 0.5 * FW.kappa_max):
        loop, _ = loiter_loop(np.array([100.0, 100.0]), np.array([1.0, 0.0]), kappa,
                              FW.turn_jerk)
        res = simulate_fixed_wing(loop, vehicle=FW)
        assert res.passed, res.failures
        assert res.tilt_max_deg < FW.tilt_max_deg
        assert res.cross_track_max_m <= FIXED_WING_CROSS_TRACK_TOLERANCE_M
    at_limit = dataclasses.replace(FW, a_lat_max=9.80665 * math.tan(math.radians(30.0)))
    loop, _ = loiter_loop(np.array([100.0, 100.0]), np.array([1.0, 0.0]), FW.kappa_max,
                          at_limit.turn_jerk)
    res = simulate_fixed_wing(loop, vehicle=at_limit)
    assert "bank_saturation" in res.failures and res.cmd_max_ratio > 1.0


def test_the_vehicle_clearance_is_kept_by_the_api_and_the_city():
    # a circle on the diagonal: the shortest route hugs it at exactly the margin it keeps
    scene = Scenario(name="fw-clear", lo=(0.0, 0.0), hi=(800.0, 800.0), start=(100.0, 100.0),
                     goal=(700.0, 700.0), obstacles=(Circle((400.0, 400.0), 60.0),))

    def nearest(vehicle):  # type: ignore[no-untyped-def]
        res = flypath.plan(scene, vehicle=vehicle)
        assert res.success
        pts = bezier.evaluate(res.segments, np.linspace(0.0, 1.0, 401)).reshape(-1, 2)
        return float(clearance(scene.world(0.0), pts).min())

    assert FW.clearance_m <= nearest(FW) < FW.clearance_m + 0.5
    assert nearest(dataclasses.replace(FW, clearance_m=0.0)) < 0.5  # the scene's margin, 0
    assert City(scene, FW).world.margin == pytest.approx(FW.clearance_m)
    assert City(scene, "delivery-quad").world.margin == 0.0
    assert City(scene.with_safety_margin(4.0), FW).world.margin == 4.0


def test_bad_uses():
    with pytest.raises(OptionError, match="vehicle"):
        simulate_fixed_wing(from_polyline([[0, 0], [50, 0]]), vehicle=get_vehicle("heavy-lift"))
    with pytest.raises(OptionError, match="wind"):
        simulate_fixed_wing(from_polyline([[0, 0], [50, 0]]), vehicle=FW, wind=Wind(20.0, 90.0))
    with pytest.raises(OptionError, match="rate_hz"):
        simulate_fixed_wing(from_polyline([[0, 0], [50, 0]]), vehicle=FW, rate_hz=1.0)


def test_simulate_cli_flies_a_fixed_wing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scene = {"name": "fw-sim", "bounds": {"min": [0, 0], "max": [800, 800]},
             "start": [100, 100], "goal": [700, 700],
             "obstacles": [{"type": "circle", "center": [400, 400], "radius": 60}]}
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    assert main(["plan", "scene.json", "--vehicle", "fixed-wing", "--no-plot"]) == 0
    capsys.readouterr()
    assert main(["simulate", "route.json", "--scenario", "scene.json", "--vehicle",
                 "fixed-wing", "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("flight check passed") and "coordinated-turn model" in out
    rec = json.loads((tmp_path / "sim.json").read_text())
    assert formats.violation("simulation", rec) is None
    # the route kept the vehicle's clearance (the scene has no margin), and the flight is
    # checked against it: within it the aircraft touches nothing the route cleared
    route = json.loads((tmp_path / "route.json").read_text())
    assert route["params"]["safety_margin"] == FW.clearance_m == 2.5
    assert route["verification"]["min_clearance_m"] >= FW.clearance_m
    assert rec["result"]["cross_track_tolerance_m"] == FW.clearance_m
    assert main(["simulate", "route.json", "--scenario", "scene.json", "--vehicle",
                 "fixed-wing", "--no-plot", "--tilt-max", "20"]) == 2
