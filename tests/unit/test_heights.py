"""Building heights and a cruise altitude: the scenario's ``height`` and ``altitude`` fields,
its layer at an altitude, ``--altitude`` on plan / shortest / export, and heights from OSM tags
and the city generator."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flypath
from flypath import formats
from flypath.checking import verify_path
from flypath.city import City
from flypath.cli import main
from flypath.errors import OptionError, ScenarioError
from flypath.geometry import bezier
from flypath.planners import Problem
from flypath.world import load_scenario
from flypath.world.generate import generate_city
from flypath.world.importers import LEVEL_M, import_geojson, osm_base, osm_height
from flypath.world.obstacles import Rect

SCENE = {
    "name": "layer-scene", "bounds": {"min": [0, 0], "max": [200, 200]},
    "start": [10, 100], "goal": [190, 100], "safety_margin": 2.0,
    "geo": {"origin": [51.5, -0.12]},
    "obstacles": [{"type": "rect", "min": [60, 30], "max": [140, 170], "height": 15},
                  {"type": "circle", "center": [100, 100], "radius": 8},
                  {"type": "polygon", "points": [[20, 150], [40, 150], [30, 170]], "height": 38}],
    "events": [{"type": "obstacle_appears",
                "obstacle": {"type": "circle", "center": [150, 104], "radius": 3, "height": 5}}],
}


def test_heights_and_the_band_are_read_and_written_back():
    s = load_scenario({**SCENE, "altitude": {"min": 20, "max": 90}})
    assert s.heights == (15.0, None, 38.0) and s.altitude_band == (20.0, 90.0)
    assert s.events[0].height == 5.0
    again = load_scenario(s.to_dict())
    assert again.heights == s.heights and again.altitude_band == s.altitude_band
    assert again.events[0].height == 5.0
    assert load_scenario({**SCENE, "obstacles": SCENE["obstacles"][1:2]}).heights == ()


@pytest.mark.parametrize("change, field, schema", [
    ({"obstacles": [{"type": "circle", "center": [100, 100], "radius": 8, "height": 0}]},
     "height", True),
    ({"obstacles": [{"type": "circle", "center": [100, 100], "radius": 8, "height": "tall"}]},
     "height", True),
    ({"zones": [{"type": "circle", "center": [100, 40], "radius": 5, "height": 10}]}, "height",
     True),
    ({"obstacles": [{"type": "rect", "min": [60, 30], "max": [80, 40], "base": 5}]}, "base",
     False),  # a base without a height: the checks'
    ({"obstacles": [{"type": "rect", "min": [60, 30], "max": [80, 40], "height": 10,
                     "base": 10}]}, "base", False),  # not below the height: the checks'
    ({"obstacles": [{"type": "rect", "min": [60, 30], "max": [80, 40], "height": 10,
                     "base": -1}]}, "base", True),
    ({"zones": [{"type": "circle", "center": [100, 40], "radius": 5, "base": 10}]}, "base",
     True),
    ({"events": [{"type": "obstacle_appears", "obstacle": {
        "type": "circle", "center": [150, 104], "radius": 3, "height": 5, "base": 1}}]},
     "base", False),  # a pop-up stands on the ground: the checks'
    ({"altitude": {"min": 50, "max": 50}}, "altitude.max", False),  # min < max: the checks'
    ({"altitude": {"min": -1, "max": 50}}, "altitude", True),
    ({"altitude": {"min": 10, "max": 50, "floor": 3}}, "altitude", True),
])
def test_bad_heights_and_bands_are_one_line_errors(change, field, schema):
    with pytest.raises(ScenarioError, match=field):
        load_scenario({**SCENE, **change})
    assert (formats.violation("scenario", {**SCENE, **change}) is not None) == schema


def test_the_layer_flies_over_what_is_lower_than_its_altitude_less_the_margin():
    s = load_scenario(SCENE)
    layer = s.at_altitude(40.0)  # 15 + 2 < 40 and 38 + 2 >= 40: the polygon still reaches it
    assert len(layer.obstacles) == 2 and layer.heights == (None, 38.0)
    assert layer.below == (s.obstacles[0],) and layer.cruise_altitude == 40.0
    assert layer.events == ()  # the 5 m pop-up is below the layer too
    assert len(s.at_altitude(17.0).obstacles) == 3  # 15 + 2 reaches 17: not flown over
    assert len(s.at_altitude(17.5).obstacles) == 2
    assert len(s.at_altitude(120.0).obstacles) == 1  # the circle has no height: any altitude
    for bad in (0.0, -5.0, 121.0, float("nan")):
        with pytest.raises(ScenarioError, match="altitude band"):
            s.at_altitude(bad)
    with pytest.raises(ScenarioError, match="already the layer"):
        layer.at_altitude(60.0)
    with pytest.raises(ScenarioError, match="before taking the layer"):
        layer.with_safety_margin(5.0)
    # nor does any other road to a wider margin, or other footprints: the roofs it flies over
    # were chosen with its own margin
    with pytest.raises(ScenarioError, match="before taking the layer"):
        layer.world(5.0)
    with pytest.raises(ScenarioError, match="before taking the layer"):
        Problem.from_scenario(layer, safety_margin=5.0)
    with pytest.raises(ScenarioError, match="before taking the layer"):
        flypath.plan(layer, vehicle="fixed-wing")  # its 2.5 m clearance
    with pytest.raises(ScenarioError, match="clearance_m"):
        City(layer, "fixed-wing")
    with pytest.raises(ScenarioError, match="before the layer"):
        layer.with_footprints("paper")
    assert layer.world(2.0).margin == 2.0 and City(layer).world.margin == 2.0
    banded = load_scenario({**SCENE, "altitude": {"min": 30, "max": 60}})
    with pytest.raises(ScenarioError, match=r"\[30, 60\]"):
        banded.at_altitude(25.0)


def _crosses(segments, rect: Rect) -> bool:
    pts = bezier.evaluate(np.asarray(segments, dtype=float), np.linspace(0, 1, 101)).reshape(-1, 2)
    inside = (pts >= np.asarray(rect.min)).all(axis=1) & (pts <= np.asarray(rect.max)).all(axis=1)
    return bool(inside.any())


def test_plan_shortest_and_export_at_an_altitude(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    # named as its scenario, so that a route file's scenario field finds it
    (tmp_path / "layer-scene").write_text(json.dumps(SCENE))
    assert main(["plan", "layer-scene", "--no-plot", "--out", "flat.json"]) == 0
    assert main(["plan", "layer-scene", "--altitude", "40", "--out", "over.json",
                 "--plot", "over.png"]) == 0
    out = capsys.readouterr().out
    assert "at 40 m (flying over 1 of 3 obstacles)" in out and (tmp_path / "over.png").is_file()
    flat, over = (json.loads((tmp_path / f).read_text()) for f in ("flat.json", "over.json"))
    assert over["params"]["altitude_m"] == 40.0 and "altitude_m" not in flat["params"]
    assert over["metrics"]["length_m"] < 0.75 * flat["metrics"]["length_m"]
    scene = load_scenario(SCENE)
    low = scene.obstacles[0]
    assert isinstance(low, Rect)
    assert _crosses(over["segments"], low) and not _crosses(flat["segments"], low)
    # exact verification: clear in its layer, through the low building in the whole scene
    assert not verify_path(scene.at_altitude(40.0).world(), over["segments"]).collides
    assert verify_path(scene.world(), over["segments"]).collides
    assert main(["shortest", "layer-scene", "--altitude", "40"]) == 0
    assert "layer-scene at 40 m:" in capsys.readouterr().out
    # the mission flies at the route's altitude, and never below it
    assert main(["export", "over.json", "--format", "plan"]) == 0
    assert "altitude 40 m" in capsys.readouterr().out
    assert main(["export", "over.json", "--format", "plan", "--alt", "20"]) == 2
    assert "below the 40 m" in capsys.readouterr().err
    # without the altitude the route is re-verified on the whole scene, and refused
    del over["params"]["altitude_m"]
    (tmp_path / "nolayer.json").write_text(json.dumps(over))
    assert main(["export", "nolayer.json", "--format", "plan"]) == 2
    assert "collides" in capsys.readouterr().err
    assert main(["plan", "layer-scene", "--altitude", "130", "--no-plot"]) == 2
    assert "altitude band" in capsys.readouterr().err
    # the map page draws the layer: what the route flies over, dashed, not in its way
    assert main(["view", "over.json", "--html", "over.html"]) == 0
    page = (tmp_path / "over.html").read_text()
    assert '<g class="flown-over"><rect x="60" y="30"' in page and "planned at 40 m" in page
    assert main(["view", "over.json", "flat.json", "--html", "both.html"]) == 2
    assert "different altitudes" in capsys.readouterr().err


def test_osm_heights():
    assert osm_height({"height": 12}) == (12.0, False)
    assert osm_height({"height": "12.5 m"}) == (12.5, False)
    assert osm_height({"height": "40 ft"}) == (pytest.approx(12.192), False)
    assert osm_height({"height": "40'"})[0] == pytest.approx(12.192)
    assert osm_height({"building:levels": "4"}) == (4 * LEVEL_M, False)
    assert osm_height({"height": "9", "building:levels": "10"}) == (9.0, False)
    assert osm_height({"building:levels": 4, "roof:levels": 1}) == (5 * LEVEL_M, False)
    for bad in ({"height": "tall"}, {"height": -3}, {"height": True}, {"height": [1]},
                {"building:levels": "many"}, {"height": "0.0001"},
                {"building:levels": 2, "roof:levels": "pitched"}):
        assert osm_height(bad) == (None, True)
    assert osm_height({"building": "yes"}) == (None, False) and osm_height(None) == (None, False)


def test_osm_bases():
    assert osm_base({"min_height": "12 m"}, 20.0) == 12.0
    assert osm_base({"building:min_level": 3}, 20.0) == 3 * LEVEL_M
    assert osm_base({"min_height": 4, "building:min_level": 3}, 20.0) == 4.0
    # unreadable, not below the top, or without a top: on the ground (the safe side)
    for props, h in (({"min_height": "high"}, 20.0), ({"min_height": 25}, 20.0),
                     ({"min_height": 5}, None), ({"building": "bridge"}, 20.0)):
        assert osm_base(props, h) == 0.0


def test_the_geojson_importer_writes_heights(tmp_path):
    def footprint(x: float, props: dict) -> dict:
        ring = [[x, 51.5], [x + 0.001, 51.5], [x + 0.001, 51.5006], [x, 51.5006], [x, 51.5]]
        return {"type": "Feature", "properties": {"building": "yes", **props},
                "geometry": {"type": "Polygon", "coordinates": [ring]}}

    path = tmp_path / "b.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        footprint(-0.120, {"height": "12 m"}), footprint(-0.118, {"building:levels": 5}),
        footprint(-0.116, {"height": "tall"}), footprint(-0.114, {}),
        footprint(-0.112, {"height": 30, "min_height": 20})]}))  # a bridge
    data = import_geojson(path, origin=(51.5, -0.12), start=(-20, 30), goal=(500, 30))
    assert [o.get("height") for o in data["obstacles"]] == [12.0, 15.0, None, None, 30.0]
    assert [o.get("base") for o in data["obstacles"]] == [None] * 4 + [20.0]
    assert "3 with heights (1 unreadable, taken as walls)" in data["description"]
    assert load_scenario(data).heights == (12.0, 15.0, None, None, 30.0)
    assert load_scenario(data).bases == (0.0,) * 4 + (20.0,)


def test_the_city_generator_draws_heights_on_the_same_streets():
    plain = generate_city(600.0, seed=1)
    tall = generate_city(600.0, seed=1, heights=(5.0, 100.0))
    assert tall.obstacles == plain.obstacles and tall.start == plain.start
    h = np.array(tall.heights)
    assert h.shape == (len(plain.obstacles),) and 5.0 <= h.min() and h.max() <= 100.0
    assert h.std() > 10.0  # drawn, not one value
    assert generate_city(600.0, seed=1, heights=(5.0, 100.0)).heights == tall.heights
    for bad in ((0.0, 10.0), (0.001, 0.004), (20.0, 10.0), (5.0, float("inf"))):
        with pytest.raises(OptionError, match="heights"):
            generate_city(600.0, seed=1, heights=bad)
    with pytest.raises(SystemExit) as stop:
        main(["generate", "scene", "--heights", "5,10"])
    assert stop.value.code == 2


def test_fly_at_an_altitude_meets_only_the_pop_ups_that_reach_it(tmp_path, monkeypatch):
    # the pop-up stands on the route of the 40 m layer; 5 m tall, it is flown over there
    monkeypatch.chdir(tmp_path)
    walls = json.loads(json.dumps(SCENE))
    del walls["events"][0]["obstacle"]["height"]
    for name, scene, seen in (("low", SCENE, 0), ("wall", walls, 1)):
        (tmp_path / f"{name}.json").write_text(json.dumps(scene))
        assert main(["fly", f"{name}.json", "--altitude", "40", "--no-plot", "--out",
                     f"{name}.flight.json"]) == 0
        rec = json.loads((tmp_path / f"{name}.flight.json").read_text())
        assert rec["params"]["altitude_m"] == 40.0 and rec["status"] == "reached_goal"
        assert len(rec["events"]) == seen


def test_the_map_page_of_a_flight_takes_its_layer_with_the_margin_it_was_flown_with(
        tmp_path, monkeypatch, capsys):
    # at 41 m with a 6 m margin the 38 m polygon still reaches the layer (44 m); with the
    # scene's 2 m it would not (40 m): the page must use the flight's margin
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.json").write_text(json.dumps(SCENE))
    assert main(["fly", "s.json", "--altitude", "41", "--safety-margin", "6", "--no-plot",
                 "--out", "f.json"]) == 0
    assert main(["view", "s.json", "f.json", "--html", "f.html"]) == 0
    assert "planned at 41 m: 1 obstacles flown over" in (tmp_path / "f.html").read_text()
