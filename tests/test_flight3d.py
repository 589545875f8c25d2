"""The 3-D flight (flypath.replanning.flight3d, ``flypath fly --3d``): a pop-up that reaches
the cruise altitude is re-planned around in the layer; a low one seen before the descent
begins moves the descent; one seen after it has begun re-plans it from there (levelled off,
flown over, down again beyond), and where that cannot clear it, it is a failed 3-D check, not
hidden;
where along the route each pop-up was seen; the command and its flight file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely

from flypath.cli import main
from flypath.geometry import bezier
from flypath.replanning.flight3d import detection_distances, fly_3d, with_popups
from flypath.route3d import Roofs, route_limits, sample_route, verify_route3d
from flypath.world.generate import generate_city
from flypath.world.scenario import load_scenario

CRANE = {"type": "obstacle_appears", "obstacle": {"type": "circle", "center": [220.3, 136.4],
                                                  "radius": 3, "height": 150}}
"""A crane on the route of the city below, far taller than the cruise: re-planned around."""


def _city(events: list[dict[str, Any]]) -> dict[str, Any]:
    d = generate_city(400, seed=0, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30, "max": 90}
    d["events"] = events
    return d


@pytest.fixture(scope="module")
def crane_flight():  # type: ignore[no-untyped-def]
    return fly_3d(load_scenario(_city([CRANE])), altitudes=[30.0], profile="ramps")


def _beside(route: Any, a: float, b: float, over: float) -> dict[str, Any]:
    """A low pop-up along the flown route from ``a`` to ``b`` m, 1-4 m to its side (within the
    2 m margin), ``over`` m taller than the route's altitude at ``b``."""
    smp = sample_route(route, 200)
    keep = (smp.s >= a) & (smp.s <= b)
    strip = shapely.LineString(smp.points[keep, :2]).offset_curve(2.5).buffer(
        1.5, cap_style="flat").simplify(0.2)
    ring = np.asarray(strip.exterior.coords)[:-1].round(3).tolist()
    return {"type": "obstacle_appears", "obstacle": {
        "type": "polygon", "points": ring, "height": round(float(route.profile.at(b)) + over, 2)}}


def _meets(route: Any, popup: dict[str, Any]) -> bool:
    """Whether ``route`` comes within the margin of ``popup`` lower than its top plus it."""
    met = with_popups(load_scenario(_city([CRANE, popup])))
    roofs = Roofs.of_scene(met, met.safety_margin, below=30.0)
    pts = sample_route(route, 200).points
    ip, io = roofs.near(pts[:, :2], met.safety_margin)
    return bool((pts[ip, 2] < roofs.ceilings[io]).any())


def test_a_pop_up_above_the_cruise_is_flown_around_in_the_layer(crane_flight) -> None:  # type: ignore[no-untyped-def]
    f = crane_flight
    assert f.ok and f.flight.reached and len(f.flight.joins) >= 1
    assert f.route.cruise_m == 30.0 and f.layer.cruise_altitude == 30.0
    # the flown horizontal route keeps the margin from the crane, and the climb is the planned
    seg = f.route.segments
    crane = shapely.Point(220.3, 136.4)
    pts = bezier.evaluate(seg, np.linspace(0, 1, 200)).reshape(-1, 2)
    assert shapely.distance(shapely.points(pts), crane).min() - 3.0 >= 2.0 - 1e-6
    p0 = f.plan.route.profile
    np.testing.assert_allclose(f.route.profile.s[:2], p0.s[:2])
    np.testing.assert_allclose(f.route.profile.z[:2], p0.z[:2])
    assert f.certificate.ok and not f.verification.collides
    # seen where the flown route first comes within the sensor's range of it
    assert 150.0 < f.detected_s[0] < 260.0


def test_a_low_pop_up_seen_before_the_descent_moves_it(crane_flight) -> None:  # type: ignore[no-untyped-def]
    r = crane_flight.route
    begins = float(r.profile.s[-2])
    fence = _beside(r, begins - 30.0, begins + 40.0, 1.0)  # seen ~45 m before the descent
    f = fly_3d(load_scenario(_city([CRANE, fence])), altitudes=[30.0], profile="ramps")
    assert f.detected_s[1] < begins
    assert f.ok, (f.verification.first_hit_point, f.certificate.to_dict())
    assert float(f.route.profile.s[-2]) > begins + 20.0  # begins later, over the fence
    np.testing.assert_allclose(f.route.segments, r.segments)  # flown over, not around
    assert _meets(r, fence)  # without the fence the same descent would have met it


def test_a_low_pop_up_seen_after_the_descent_began_re_plans_the_descent(crane_flight) -> None:  # type: ignore[no-untyped-def]
    """Seen once the descent has begun: the descent is flown as planned up to where the
    re-plan takes effect (the flight's look-ahead, speed x latency + 1 m, past where it was
    seen), levelled off from there (C2: the knot carries the slope and second derivative it
    had) before the pop-up, within the vertical shares of the curvature and its rate, and
    planned again from the level altitude over what is known now; the flown route passes both
    3-D checks."""
    from flypath.route3d import SPLIT
    from flypath.vehicle import load_vehicle

    v, share = load_vehicle(None), (1.0 - SPLIT**2) ** 0.5  # the vertical share of the limits
    r = crane_flight.route
    begins = float(r.profile.s[-2])
    late = _beside(r, begins + 40.0, begins + 70.0, 1.0)
    f = fly_3d(load_scenario(_city([CRANE, late])), altitudes=[30.0], profile="ramps")
    seen = f.detected_s[1]
    assert begins < seen < begins + 40.0
    assert f.ok, (f.verification.first_hit_point, f.certificate.to_dict())
    p = f.route.profile
    at = seen + v.v_max * f.flight.replan_latency_s + 1.0
    cut = int(np.flatnonzero(np.isclose(p.s, at))[0])  # the re-plan's knot
    assert p.dz[cut] < 0 and p.ddz[cut] != 0  # mid-descent
    u = np.linspace(0.0, at, 200)
    np.testing.assert_allclose(p.at(u), r.profile.at(u), atol=1e-9)  # flown as planned
    for order in (0, 1, 2):
        left, right = p.at(np.array([at - 1e-6, at + 1e-6]), order)
        assert abs(left - right) <= 1e-3 * max(1.0, abs(left))
    assert p.dz[cut + 1] == 0 and p.ddz[cut + 1] == 0  # levelled off, then down again
    assert p.piece_curvature()[cut] <= share * v.kappa_max * (1 + 1e-9)
    assert p.piece_rate()[cut] <= share * v.sigma_max * (1 + 1e-9)
    assert float(p.s[cut + 1]) < begins + 40.0 and p.z[-1] < p.z[cut + 1]
    assert _meets(r, late)  # without the re-plan the descent would have met it


def test_a_low_pop_up_seen_too_low_in_the_descent_fails_the_3d_check(crane_flight) -> None:  # type: ignore[no-untyped-def]
    """Seen where the aircraft is already lower than its top plus the margin: levelling off
    cannot clear it (the flight does not climb back), so the flown route fails the 3-D check
    and the failure is reported, not hidden; the descent is the one planned without it."""
    r = crane_flight.route
    begins = float(r.profile.s[-2])
    a, b = begins + 70.0, begins + 90.0
    over = float(r.profile.at(a - 15.0) - r.profile.at(b)) + 1.0
    late = _beside(r, a, b, over)
    f = fly_3d(load_scenario(_city([CRANE, late])), altitudes=[30.0], profile="ramps")
    assert begins < f.detected_s[1] < a
    assert not f.ok and f.verification.collides and not f.certificate.clear
    np.testing.assert_allclose(f.route.profile.s[-2], begins)  # planned without it


def test_detection_distances_follow_the_route_and_the_sensor_range() -> None:
    d = {"name": "line", "bounds": {"min": [0, 0], "max": [300, 100]}, "start": [10, 50],
         "goal": [290, 50], "obstacles": [], "events": [
             {"type": "obstacle_appears", "obstacle": {"type": "circle", "center": [150, 70],
                                                      "radius": 5}},  # 15 m off the route
             {"type": "obstacle_appears", "obstacle": {"type": "rect", "min": [200, 80],
                                                      "max": [210, 90]},
              "detected_at": [100, 50]},
             {"type": "obstacle_appears", "obstacle": {"type": "circle", "center": [150, 95],
                                                      "radius": 2}}]}  # never within 15 m
    scene = load_scenario(d)
    seg = bezier.straight(np.array([[10.0, 50.0]]), np.array([[290.0, 50.0]]))
    got = detection_distances(scene, seg, 15.0)
    assert got[0] == pytest.approx(140.0, abs=0.5)  # x = 150 - 0 (15 m off, 15 m range)
    assert got[1] == pytest.approx(89.0, abs=0.5)  # within 1 m of detected_at
    assert got[2] == np.inf


def test_fly_3d_command_writes_the_flown_profile(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    scene = tmp_path / "city.json"
    scene.write_text(json.dumps(_city([CRANE])))
    out = tmp_path / "f.json"
    assert main(["fly", str(scene), "--3d", "--out", str(out), "--no-plot"]) == 0
    line = capsys.readouterr().out
    assert "in 3-D at" in line and "certified" in line and "clear of every wall" in line
    rec = json.loads(out.read_text())
    block = rec["route3d"]
    assert block["certificate"]["ok"] and block["verification"]["ok"]
    # the flown route (around the crane) as 3-D Bézier curves, proven
    assert "its 3-D Bezier curve certified" in line and block["curve"]["certificate"]["ok"]
    first = block["curve"]["control_points"][0][0]
    assert first[:2] == pytest.approx(rec["segments"][0][0])
    assert len(block["detected_s"]) == 1 and block["detected_s"][0] > 0
    assert block["profile"]["s"][-1] == pytest.approx(
        float(bezier.arc_length(np.asarray(rec["segments"])).sum()), rel=1e-3)
    assert main(["fly", str(scene), "--3d", "--altitude", "30", "--out", str(out)]) == 2
    assert "chooses the cruise altitude" in capsys.readouterr().err


def test_a_street_closed_ahead_is_left_by_a_turn_on_the_spot_in_3d() -> None:
    """A street between two blocks taller than the band, closed by a crane: no way round it in
    the street, so the multirotor stops, turns on the spot and flies round the block; the flown
    3-D route passes both checks, and its trip counts the turn."""
    from flypath.plan3d import trip_time

    d = {"name": "closed3d", "bounds": {"min": [0, 0], "max": [200, 200]}, "start": [20, 100],
         "goal": [180, 100], "altitude": {"min": 30, "max": 90},
         "obstacles": [{"type": "rect", "min": [40, 0], "max": [160, 96], "height": 120},
                       {"type": "rect", "min": [40, 104], "max": [160, 180], "height": 120}],
         "events": [{"type": "obstacle_appears", "obstacle": {
             "type": "rect", "min": [110, 96], "max": [112, 104], "height": 150}}]}
    f = fly_3d(load_scenario(d), altitudes=[30.0], profile="ramps")
    assert f.flight is not None and f.flight.reached and f.ok
    (join,) = [j for j in f.flight.joins if j.get("at_rest")]
    assert join["heading"] > np.radians(150) and f.flight.turns_s > 3.0
    assert f.route is not None and f.plan.vehicle is not None
    assert f.flown().trip_s == pytest.approx(trip_time(f.route, f.plan.vehicle)
                                             + f.flight.turns_s)


def test_fly_3d_command_exits_1_when_the_flight_does_not_arrive(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    # the street and the way round the block both closed by cranes: no route, the flight
    # holds, and the command says so with exit 1 and a .failed file
    crane = {"type": "rect", "min": [110, 96], "max": [112, 104], "height": 150}
    detour = {"type": "rect", "min": [100, 180], "max": [102, 200], "height": 150}
    d = {"name": "sealed3d", "bounds": {"min": [0, 0], "max": [200, 200]}, "start": [20, 100],
         "goal": [180, 100], "altitude": {"min": 30, "max": 90},
         "obstacles": [{"type": "rect", "min": [40, 0], "max": [160, 96], "height": 120},
                       {"type": "rect", "min": [40, 104], "max": [160, 180], "height": 120}],
         "events": [{"type": "obstacle_appears", "obstacle": o} for o in (crane, detour)]}
    scene = tmp_path / "sealed.json"
    scene.write_text(json.dumps(d))
    out = tmp_path / "f.json"
    assert main(["fly", str(scene), "--3d", "--out", str(out), "--no-plot"]) == 1
    assert "flight held" in capsys.readouterr().out
    assert not out.exists()
    rec = json.loads((tmp_path / "f.failed.json").read_text())
    assert rec["status"] == "held" and "profile" not in rec["route3d"]


def test_a_descent_re_plan_just_past_a_knot_is_refused_not_raised() -> None:
    """A re-plan that would take effect within a centimetre of two knots (pop-ups seen
    right after one another) has no room for its cut: None (the profile stays as it was),
    not an error; a little further on it is re-planned."""
    from flypath.replanning.flight3d import _descent_after
    from flypath.route3d import Profile
    from flypath.vehicle import load_vehicle

    prof = Profile(np.array([0.0, 100.0, 100.01, 200.0]), np.array([30.0, 30.0, 30.0, 10.0]))
    s = np.linspace(0.0, 200.0, 2001)
    floor = np.zeros_like(s)
    v = load_vehicle(None)
    assert _descent_after(prof, s, floor, 100.005, v, 0.0) is None
    later = _descent_after(prof, s, floor, 150.0, v, 0.0)
    assert later is not None and float(later.at(150.0)) == pytest.approx(float(prof.at(150.0)))


def test_a_3d_flight_re_planned_late_draws_its_flown_altitude_on_the_map_page(
        crane_flight, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """``flypath view`` of a ``fly --3d`` flight: the flown route gets the altitude strip of
    its flown profile (the re-planned descent with its ``ddz`` knot read back from the file),
    the roofs beneath counting the pop-ups it met."""
    import re

    from flypath.plotting.html import load_view, view_html

    r = crane_flight.route
    begins = float(r.profile.s[-2])
    late = _beside(r, begins + 40.0, begins + 70.0, 1.0)
    d = _city([CRANE, late])
    scene = tmp_path / d["name"]
    scene.write_text(json.dumps(d))
    out = tmp_path / "f.json"
    assert main(["fly", str(scene), "--3d", "--out", str(out), "--no-plot"]) == 0
    rec = json.loads(out.read_text())
    assert "ddz" in rec["route3d"]["profile"]  # the re-plan's knot
    view = load_view([str(scene), str(out)])
    page = view_html(view)
    data = json.loads(re.search(r'id="flypath-data">(.*?)</script>', page, re.S).group(1))
    flown = [x for x in data["routes"] if x["kind"] == "flight"]
    assert len(flown) == 1 and flown[0]["strip"] and flown[0]["alt"] is not None
    assert 'class="route strip-route"' in page
    strip = next(x.strip for x in view.routes if x.kind == "flight")
    assert strip is not None
    np.testing.assert_allclose(strip.z, _profile_of(rec).at(strip.s), atol=1e-6)
    top = late["obstacle"]["height"] + d.get("safety_margin", 2.0)  # the pop-up's ceiling
    assert np.isclose(strip.roofs, top, atol=1e-6).any()  # beneath the flown route


def _profile_of(rec: dict[str, Any]) -> Any:
    from flypath.route3d import Profile

    return Profile.from_dict(rec["route3d"]["profile"])


def test_a_taut_flight_flies_its_plan_until_the_re_plan_then_a_taut_rest() -> None:
    """``fly --3d --profile taut``: the taut profile planned at take-off (60 m layer, flown around
    the roofs beside the pads), exactly, up to the join of the re-plan around the crane; from
    there levelled off, joined to a taut profile over the new route; verified and certified
    against the crane, and about as short and fast as the ramps' flight of the same scene
    (which climbs to its 30 m cruise and stays there, over roofs the 60 m layer goes around:
    their routes in plan differ, and either may be the shorter by a metre or two)."""
    scene = load_scenario(_city([CRANE]))
    f = fly_3d(scene, profile="taut")
    ramps = fly_3d(scene, profile="ramps")
    assert f.ok and ramps.ok and f.flight is not None and f.route is not None
    assert f.plan.around and f.layer is not None and f.route.cruise_m == 60.0
    join = f.flight.joins[0]["s"]
    s = np.linspace(0.0, join - 1e-3, 400)
    np.testing.assert_allclose(f.route.profile.at(s), f.plan.route.profile.at(s), atol=1e-9)
    assert f.route.profile.z.max() <= f.route.cruise_m
    flown, other = f.flown(), ramps.flown()
    assert flown.trip_s < 1.02 * other.trip_s and flown.length_m < 1.02 * other.length_m
    # C2 through the re-plan: the slope and the second derivative are continuous
    for order in (1, 2):
        np.testing.assert_allclose(f.route.profile.at(f.route.profile.s[1:-1] - 1e-6, order),
                                   f.route.profile.at(f.route.profile.s[1:-1] + 1e-6, order),
                                   atol=1e-4)


def test_a_low_pop_up_under_the_taut_profile_is_climbed_over() -> None:
    """A pop-up lower than the cruise but 3 m taller than the taut profile where it stands,
    seen 40 m ahead: the profile is re-planned from there (levelled off, up over it), clear of
    it in the exact and the certified 3-D checks; without the re-plan the flight would meet
    it."""
    plain = fly_3d(load_scenario(_city([])), profile="taut")
    assert plain.route is not None
    popup = _beside(plain.route, 150.0, 200.0, 3.0)
    f = fly_3d(load_scenario(_city([popup])), sensor_range=40.0, profile="taut")
    assert f.ok and f.route is not None and f.flight is not None and not f.flight.joins
    assert 100.0 < f.detected_s[0] < 150.0
    assert f.route.profile.at(200.0) > plain.route.profile.at(200.0) + 3.0
    met = with_popups(load_scenario(_city([popup])))
    roofs = Roofs.of_scene(met, met.safety_margin, below=f.route.cruise_m)
    pts = sample_route(plain.route, 200).points
    ip, io = roofs.near(pts[:, :2], met.safety_margin)
    assert (pts[ip, 2] < roofs.ceilings[io]).any()  # the planned profile would have met it


def test_a_low_pop_up_seen_too_late_for_the_taut_profile_fails_the_3d_check() -> None:
    """The same pop-up 4 m taller than the taut profile, seen 3 m from it: no climb within the
    vertical limits clears it from there, so the profile stays as it was and the flight fails
    its 3-D check (reported, not hidden)."""
    plain = fly_3d(load_scenario(_city([])), profile="taut")
    assert plain.route is not None
    popup = _beside(plain.route, 150.0, 200.0, 4.0)
    f = fly_3d(load_scenario(_city([popup])), sensor_range=3.0, profile="taut")
    assert f.route is not None and f.verification is not None and f.certificate is not None
    # it reaches above the route's top there: a wall of the route's layer, met within the margin
    assert not f.ok and f.verification.collides and f.verification.layer.collides
    assert not f.certificate.clear
    np.testing.assert_allclose(f.route.profile.at(np.linspace(0.0, 140.0, 50)),
                               plain.route.profile.at(np.linspace(0.0, 140.0, 50)), atol=1e-9)


def test_the_profile_option_belongs_to_a_3d_flight(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    scene = tmp_path / "city.json"
    scene.write_text(json.dumps(_city([])))
    assert main(["fly", str(scene), "--profile", "taut", "--no-plot"]) == 2
    assert "with --3d" in capsys.readouterr().err


def test_a_taut_flight_re_planned_over_a_roof_keeps_flying_over_it() -> None:
    """City 4 of the flight benchmark (1 km), a crane beside its taut route half-way: the
    route re-planned around it joins the old one while the taut flight is 1 cm above a roof
    it keeps passing over; the new route's samples there ask 3 mm more than the old one's,
    within the roofs' slack (once, no re-plan could be had and the flight had no 3-D route)."""
    from flypath.plan3d import plan_3d
    from flypath.route3d import sample_route

    d = generate_city(1000, seed=4, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30, "max": 90}
    smp = sample_route(plan_3d(load_scenario(d)).route, 200)
    i = int(np.argmin(abs(smp.s - 0.5 * smp.s[-1])))
    tangent = smp.points[i + 1, :2] - smp.points[i - 1, :2]
    centre = smp.points[i, :2] + 4.0 * np.array([-tangent[1], tangent[0]]) / np.hypot(*tangent)
    d["events"] = [{"type": "obstacle_appears", "obstacle": {
        "type": "circle", "center": centre.round(3).tolist(), "radius": 3.0, "height": 150.0}}]
    f = fly_3d(load_scenario(d), profile="taut")
    assert f.flight is not None and len(f.flight.joins) == 1
    assert f.route is not None and f.ok


def test_a_taut_re_plan_on_the_glide_from_a_roof_holds_the_band_floor() -> None:
    """A 50 m roof early on a 1.5 km street (band 30-90 m): the taut profile glides down from
    above it to the band's floor over a kilometre. A low pop-up on that glide re-plans it:
    the glide is not yet the approach (the floor rule's, from the route's top), so the rest
    still holds the floor, and the 3-D check holds it to that (once the re-plan took the glide
    for the approach, left the floor 475 m before the landing and was not told)."""
    def street(events: list[dict[str, Any]]) -> Any:
        return load_scenario({
            "name": "glide", "bounds": {"min": [0, 0], "max": [1530, 100]}, "start": [10, 50],
            "goal": [1510, 50], "safety_margin": 2.0, "altitude": {"min": 30, "max": 90},
            "obstacles": [{"type": "rect", "min": [200, 30], "max": [230, 70], "height": 50}],
            "events": events})

    plain = fly_3d(street([]), altitudes=[60.0], profile="taut")
    assert plain.ok and plain.route is not None
    h = round(float(plain.route.profile.at(690.0)) + 2.0, 2)
    popup = {"type": "obstacle_appears",
             "obstacle": {"type": "rect", "min": [700, 30], "max": [710, 70], "height": h}}
    f = fly_3d(street([popup]), altitudes=[60.0], profile="taut", sensor_range=60.0)
    assert f.route is not None and f.verification is not None and f.plan.vehicle is not None
    assert f.ok and f.verification.floor_held
    assert f.route.profile.at(700.0) > plain.route.profile.at(700.0) + 2.0  # re-planned
    lim = route_limits(f.plan.vehicle)
    assert verify_route3d(with_popups(f.plan.scene), f.route, lim).floor_held  # its own rule
