"""An aircraft that cannot hover: its safe manoeuvre is a loiter loop (flypath.replanning.loiter),
G2 and within its limits, clear of every obstacle; flights that loiter and then re-plan, or loiter
and hold; ``flypath fly --vehicle fixed-wing``."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath import formats
from flypath.checking import verify_path
from flypath.cli import main
from flypath.geometry import bezier
from flypath.geometry.corners import TurnJerk
from flypath.metrics import g2_excess
from flypath.replanning import FlightStatus, simulate_flight
from flypath.replanning.flight import flight_world
from flypath.replanning.loiter import LOOP_SIDES, loiter_loop, shortest_loop_sides
from flypath.vehicle import get_vehicle
from flypath.world import scenario_from_dict

FW = get_vehicle("fixed-wing")


def _sharpness(segs: np.ndarray) -> float:
    dense = bezier.sharpness(segs, np.linspace(0.0, 1.0, 2001)).max()
    return float(max(dense, bezier.max_sharpness(segs).max()))


@settings(max_examples=40, deadline=None)
@given(heading=st.floats(-math.pi, math.pi), kappa=st.floats(0.01, 1.0),
       left=st.booleans(), jerk=st.one_of(st.none(), st.floats(0.5, 20.0)),
       v_min=st.sampled_from([0.0, 8.0]), x=st.floats(-1e3, 1e3), y=st.floats(-1e3, 1e3))
def test_a_loop_is_closed_g2_and_within_the_limits(heading, kappa, left, jerk, v_min, x, y):
    turn = None if jerk is None else TurnJerk(jerk, a_lat_max=5.0, v_max=12.0 + v_min,
                                              v_min=v_min)
    entry, u = np.array([x, y]), np.array([math.cos(heading), math.sin(heading)])
    segs, n = loiter_loop(entry, u, kappa, turn, left=left)
    assert n in LOOP_SIDES and segs.shape == (2 * n, 4, 2)
    assert np.array_equal(segs[0, 0], entry) and np.array_equal(segs[-1, 3], entry)
    # leaves along the heading with zero curvature, and comes back the same way
    start = bezier.derivative(segs[0], [0.0], 1)[0]
    assert abs(math.atan2(start[1], start[0]) - heading) % (2 * math.pi) < 1e-9 or \
        abs(abs(math.atan2(start[1], start[0]) - heading) - 2 * math.pi) < 1e-9
    assert g2_excess(np.concatenate([segs, segs])) == 0.0  # lap after lap, G2 throughout
    k = bezier.curvature(segs, np.linspace(0.0, 1.0, 257), signed=True)
    assert np.abs(k).max() <= kappa * (1 + 1e-9)
    assert (k.sum() > 0) == left  # it turns the way asked
    if turn is not None:  # each corner within the rate at the speed it is flown, >= v_min
        assert _sharpness(segs) <= turn.sigma_at(float(np.abs(k).max())) * (1 + 1e-6)
        assert _sharpness(segs) <= turn.sigma_floor() * (1 + 1e-6)


def test_the_shortest_polygon_is_chosen():
    lengths = {n: float(bezier.arc_length(loiter_loop(np.zeros(2), np.array([1.0, 0.0]),
                                                      FW.kappa_max, FW.turn_jerk,
                                                      sides=n)[0]).sum()) for n in LOOP_SIDES}
    best = shortest_loop_sides(FW.kappa_max, FW.turn_jerk)
    assert lengths[best] == min(lengths.values())
    # with the curvature limit alone, many sides: near the circle of radius 1 / kappa_max
    n = shortest_loop_sides(FW.kappa_max)
    length = bezier.arc_length(loiter_loop(np.zeros(2), np.array([1.0, 0.0]),
                                           FW.kappa_max, sides=n)[0]).sum()
    assert n == max(LOOP_SIDES) and 1.0 < length * FW.kappa_max / (2 * math.pi) < 1.2


def _fw_scene(popup: dict, detected_at: list[float]) -> dict:
    return {"name": "fw", "bounds": {"min": [0, 0], "max": [1000, 1000]},
            "start": [100, 500], "goal": [900, 500], "safety_margin": 2,
            "obstacles": [{"type": "rect", "min": [450, 300], "max": [550, 420]}],
            "events": [{"type": "obstacle_appears", "obstacle": popup,
                        "detected_at": detected_at}]}


WALL = {"type": "rect", "min": [520, 400], "max": [540, 600]}
"""A pop-up wall across the route, seen 60 m before it (:data:`SEEN_AT`): no route turns away in
time, a loop does, and from the loop a route is found."""
SEEN_AT = [460, 500]
SEALED = {"type": "circle", "center": [900, 500], "radius": 40}
"""A pop-up over the goal: no route at all."""


def _fly(data: dict, **kw):  # type: ignore[no-untyped-def]
    scene = scenario_from_dict(data)
    res = simulate_flight(scene, "flyable", speed=FW.v_max, kappa_max=FW.kappa_max,
                          turn_jerk=FW.turn_jerk, decel=FW.a_long_max, **kw)
    return scene, res


def _flown_is_flyable(scene, res) -> None:  # type: ignore[no-untyped-def]
    check = verify_path(flight_world(scene, res), res.segments)
    assert not check.collides and check.kappa_max <= FW.kappa_max * (1 + 1e-9)
    assert g2_excess(res.segments) == 0.0
    assert _sharpness(res.segments) <= FW.turn_jerk.sigma_floor() * (1 + 1e-6)


def test_a_fixed_wing_loiters_then_replans_from_the_loop():
    scene, res = _fly(_fw_scene(WALL, SEEN_AT), hover=False)
    assert res.status is FlightStatus.REACHED
    reasons = [p.get("reason") for p in res.plans]
    assert reasons[:2] == [None, "obstacle detected"] and len(reasons) >= 3
    assert set(reasons[2:]) == {"retry while loitering"}  # once a second from the loop
    assert [p["status"] for p in res.plans] == \
        ["solved"] + ["no_path"] * (len(reasons) - 2) + ["solved"]
    (loop,) = res.loiters
    assert loop["sides"] == shortest_loop_sides(FW.kappa_max, FW.turn_jerk)
    (join,) = res.joins
    assert join["s"] > loop["s"]  # re-planned from the loop
    assert max(join["position"], join["heading"], join["curvature"]) < 1e-9
    _flown_is_flyable(scene, res)
    # a multirotor with the same limits would have stopped short instead: no loop
    _, hovering = _fly(_fw_scene(WALL, SEEN_AT))
    assert hovering.loiters == []


def test_a_fixed_wing_with_no_route_loiters_at_least_a_lap_and_holds():
    scene, res = _fly(_fw_scene(SEALED, [400, 500]), hover=False)
    assert res.status is FlightStatus.HELD and "loitering" in res.message
    (loop,) = res.loiters
    flown = float(bezier.arc_length(res.segments).sum())
    assert flown >= loop["s"] + loop["length_m"] - 1e-6  # one lap at least, never slowing
    assert all(p["status"] != "solved" for p in res.plans[1:])
    _flown_is_flyable(scene, res)


def test_no_clear_loop_is_unavoidable():
    # the wall seen 10 m before it: no loop fits before it
    _, res = _fly(_fw_scene(WALL, [510, 500]), hover=False)
    assert res.status is FlightStatus.UNAVOIDABLE and "loiter" in res.message
    assert res.loiters == []


def test_fly_cli_flies_a_fixed_wing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fw.json").write_text(json.dumps(_fw_scene(SEALED, [400, 500])))
    assert main(["fly", "fw.json", "--vehicle", "fixed-wing", "--no-plot"]) == 1
    out = capsys.readouterr().out
    assert out.startswith("flight held:") and "loitering on a" in out
    rec = json.loads((tmp_path / "flight.failed.json").read_text())
    assert rec["status"] == "held" and rec["params"]["vehicle"] == "fixed-wing"
    assert len(rec["loiters"]) == 1 and rec["verification"]["collides"] is False
    assert formats.violation("flight", rec) is None
