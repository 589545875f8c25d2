"""Unit tests for :mod:`flypath.world.scenario` and :mod:`flypath.world.obstacles`.

The formats are in docs/formats.md."""

from __future__ import annotations

import copy
import itertools
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely

import flypath
import flypath.world
from flypath.checking import clearance, points_in_obstacles
from flypath.errors import ScenarioError
from flypath.world import (
    Circle,
    Polygon,
    Rect,
    Scenario,
    bounding_circle,
    bundled_scenario,
    bundled_scenario_names,
    load_scenario,
    reduce_polygon,
    scenario_from_dict,
)
from flypath.world.obstacles import circle_rows, obstacle_boxes

REFERENCE_SCENES = ("low", "medium", "high", "popup", "irregular")

PACKAGED_DIR = Path(flypath.__file__).resolve().parent / "data" / "scenarios"
_SHARED_DIR = Path(__file__).resolve().parents[3] / "shared" / "scenarios"
SHARED_DIR = _SHARED_DIR if _SHARED_DIR.is_dir() else PACKAGED_DIR

VALID: dict[str, Any] = {
    "name": "test",
    "units": "m",
    "bounds": {"min": [0, 0], "max": [100, 100]},
    "start": [10, 10],
    "goal": [90, 90],
    "obstacles": [
        {"type": "rect", "min": [20, 20], "max": [30, 30]},
        {"type": "circle", "center": [60, 60], "radius": 5},
        {"type": "polygon", "points": [[40, 10], [60, 10], [50, 25]]},
    ],
    "events": [
        {
            "type": "obstacle_appears",
            "obstacle": {"type": "circle", "center": [70, 30], "radius": 3},
            "detected_at": [65, 25],
        }
    ],
}


@pytest.fixture
def valid() -> dict[str, Any]:
    """A fresh deep copy of a small valid scenario, to mutate into a bad one."""
    return copy.deepcopy(VALID)


def _raises(data: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    err = info.value
    assert isinstance(err, ValueError)  # ScenarioError is also a ValueError
    assert err.field in str(err)
    return err


def _same(a: Any, b: Any) -> bool:
    """Equality that treats NaN as equal to NaN and is strict about bool vs number."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def _check(err: ScenarioError, field: str, value: Any) -> None:
    assert err.field == field, (err.field, str(err))
    assert _same(err.value, value), (err.value, value, str(err))


# =========================================================================== bundled scenes


def test_bundled_names_include_reference_scenes() -> None:
    names = flypath.world.bundled_scenario_names()
    assert set(REFERENCE_SCENES) <= set(names)
    assert names == sorted(names)
    assert flypath.bundled_scenario_names() == bundled_scenario_names() == names


@pytest.mark.parametrize("name", REFERENCE_SCENES)
def test_bundled_scene_loads(name: str) -> None:
    s = bundled_scenario(name)
    assert isinstance(s, Scenario)
    assert s.name == name
    assert len(s.obstacles) > 0
    assert all(isinstance(o, Rect | Circle) for o in s.obstacles)  # the paper's scenes
    assert len(s.reduced_from) == len(s.obstacles)
    for p in (s.start, s.goal):
        assert all(s.lo[a] <= p[a] <= s.hi[a] for a in (0, 1))


@pytest.mark.parametrize("name", REFERENCE_SCENES)
def test_packaged_file_loads_and_equals_bundled(name: str) -> None:
    path = PACKAGED_DIR / f"{name}.json"
    assert path.is_file()
    s = load_scenario(path)
    b = bundled_scenario(name)
    assert s.source == str(path)
    assert s.obstacles == b.obstacles
    assert s.events == b.events
    assert (s.start, s.goal, s.lo, s.hi) == (b.start, b.goal, b.lo, b.hi)
    # a str path works as well as a Path
    assert load_scenario(str(path)).obstacles == b.obstacles


@pytest.mark.parametrize("name", REFERENCE_SCENES)
def test_shared_reference_copy_loads(name: str) -> None:
    path = SHARED_DIR / f"{name}.json"
    assert path.is_file(), path
    s = load_scenario(path)
    assert s.name == name
    raw = json.loads(path.read_text(encoding="utf-8"))
    assert len(s.obstacles) == len(raw["obstacles"])
    assert len(s.events) == len(raw.get("events", []))
    assert s.start == tuple(float(v) for v in raw["start"])
    assert s.goal == tuple(float(v) for v in raw["goal"])


def test_bare_bundled_name_loads_scene() -> None:
    assert load_scenario("medium").obstacles == bundled_scenario("medium").obstacles


def test_default_bundled_scene_is_medium() -> None:
    assert bundled_scenario().name == flypath.world.DEFAULT_SCENARIO == "medium"


def test_unknown_bundled_name() -> None:
    with pytest.raises(ScenarioError) as info:
        bundled_scenario("no-such-scene")
    _check(info.value, "<scenario>", "no-such-scene")


def test_popup_events_loaded() -> None:
    s = bundled_scenario("popup")
    assert len(s.events) == 2
    ev = s.events[0]
    assert ev.obstacle == Circle((29.0, 21.0), 3.5)
    assert ev.detected_at == (22.0, 16.0)
    assert s.events[1].obstacle == Rect((52.0, 58.0), (60.0, 66.0))


def test_load_from_mapping(valid: dict[str, Any]) -> None:
    s = load_scenario(valid)
    assert s.start == (10.0, 10.0)
    assert s.goal == (90.0, 90.0)
    assert s.obstacles[0] == Rect((20.0, 20.0), (30.0, 30.0))
    assert s.obstacles[1] == Circle((60.0, 60.0), 5.0)
    assert s.footprints == "true"  # polygons stay polygons
    assert s.obstacles[2] == Polygon(((40.0, 10.0), (60.0, 10.0), (50.0, 25.0)))
    assert s.reduced_from == (None, None, None)
    paper = s.with_footprints("paper")
    assert paper.reduced_from[:2] == (None, None)
    assert paper.reduced_from[2] == s.obstacles[2]
    assert isinstance(paper.obstacles[2], Rect | Circle)


def test_optional_keys_accepted(valid: dict[str, Any]) -> None:
    valid.update(
        description="a small test map",
        kappa_max=0.4,
        safety_margin=1.5,
        start_heading=0.25,
        geo={"origin": [52.5, 13.4]},
    )
    s = scenario_from_dict(valid)
    assert s.description == "a small test map"
    assert s.kappa_max == 0.4
    assert s.safety_margin == 1.5
    assert s.start_heading == 0.25
    assert s.geo == {"origin": [52.5, 13.4]}
    # integers are numbers too
    valid["kappa_max"] = 1
    assert scenario_from_dict(valid).kappa_max == 1.0


# =========================================================================== bad inputs


@pytest.mark.parametrize("key", ["name", "bounds", "start", "goal", "obstacles"])
def test_missing_required_top_level_key(valid: dict[str, Any], key: str) -> None:
    del valid[key]
    _check(_raises(valid), key, None)


def test_missing_goal(valid: dict[str, Any]) -> None:
    del valid["goal"]
    err = _raises(valid)
    _check(err, "goal", None)
    assert "missing" in str(err)


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["bounds"].pop("max"), "bounds.max"),
        (lambda d: d["obstacles"][0].pop("max"), "obstacles[0].max"),
        (lambda d: d["obstacles"][1].pop("radius"), "obstacles[1].radius"),
        (lambda d: d["obstacles"][1].pop("type"), "obstacles[1].type"),
        (lambda d: d["obstacles"][2].pop("points"), "obstacles[2].points"),
        (lambda d: d["events"][0].pop("obstacle"), "events[0].obstacle"),
    ],
)
def test_missing_nested_key(
    valid: dict[str, Any], mutate: Callable[[dict[str, Any]], Any], field: str
) -> None:
    mutate(valid)
    _check(_raises(valid), field, None)


def test_unknown_top_level_key(valid: dict[str, Any]) -> None:
    valid["colour"] = "blue"
    err = _raises(valid)
    _check(err, "colour", "blue")
    assert "colour" in str(err)


def test_unknown_key_inside_obstacle(valid: dict[str, Any]) -> None:
    valid["obstacles"][1]["colour"] = "red"  # ("height" is a key of every obstacle)
    err = _raises(valid)
    _check(err, "obstacles[1].colour", "red")
    assert "colour" in str(err)


def test_unknown_key_inside_rect_is_not_a_circle_key(valid: dict[str, Any]) -> None:
    valid["obstacles"][0]["radius"] = 3
    _check(_raises(valid), "obstacles[0].radius", 3)


@pytest.mark.parametrize(
    ("mutate", "field", "value"),
    [
        (lambda d: d["bounds"].__setitem__("centre", [1, 2]), "bounds.centre", [1, 2]),
        (lambda d: d["events"][0].__setitem__("when", 3), "events[0].when", 3),
        (
            lambda d: d["events"][0]["obstacle"].__setitem__("z", 1.0),
            "events[0].obstacle.z",
            1.0,
        ),
        (lambda d: d.__setitem__("geo", {"origin": [0, 0], "zoom": 3}), "geo.zoom", 3),
    ],
)
def test_unknown_nested_keys(
    valid: dict[str, Any], mutate: Callable[[dict[str, Any]], Any], field: str, value: Any
) -> None:
    mutate(valid)
    _check(_raises(valid), field, value)


@pytest.mark.parametrize(
    ("mutate", "field", "value"),
    [
        (lambda d: d.__setitem__("start", ["10", 10]), "start[0]", "10"),
        (lambda d: d.__setitem__("goal", [90, "90"]), "goal[1]", "90"),
        (lambda d: d["obstacles"][0].__setitem__("min", [20, "20"]), "obstacles[0].min[1]", "20"),
        (lambda d: d["obstacles"][1].__setitem__("radius", "5"), "obstacles[1].radius", "5"),
        (lambda d: d["bounds"].__setitem__("max", [None, 100]), "bounds.max[0]", None),
        (lambda d: d.__setitem__("kappa_max", "0.5"), "kappa_max", "0.5"),
        (lambda d: d.__setitem__("start_heading", [0.1]), "start_heading", [0.1]),
        (lambda d: d.__setitem__("name", 7), "name", 7),
        (lambda d: d.__setitem__("description", ["x"]), "description", ["x"]),
    ],
)
def test_string_or_wrong_type_for_number(
    valid: dict[str, Any], mutate: Callable[[dict[str, Any]], Any], field: str, value: Any
) -> None:
    mutate(valid)
    err = _raises(valid)
    _check(err, field, value)


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d.__setitem__("start", [True, 10]), "start[0]"),
        (lambda d: d["obstacles"][1].__setitem__("radius", True), "obstacles[1].radius"),
        (lambda d: d["obstacles"][0].__setitem__("max", [30, False]), "obstacles[0].max[1]"),
        (lambda d: d.__setitem__("safety_margin", True), "safety_margin"),
        (lambda d: d.__setitem__("kappa_max", True), "kappa_max"),
    ],
)
def test_bool_is_not_a_number(
    valid: dict[str, Any], mutate: Callable[[dict[str, Any]], Any], field: str
) -> None:
    mutate(valid)
    err = _raises(valid)
    assert err.field == field
    assert isinstance(err.value, bool)


@pytest.mark.parametrize("bad", [{"0": {"type": "rect"}}, "rect", None, 3, ({"type": "rect"},)])
def test_obstacles_not_a_list(valid: dict[str, Any], bad: Any) -> None:
    valid["obstacles"] = bad
    _check(_raises(valid), "obstacles", bad)


def test_events_not_a_list(valid: dict[str, Any]) -> None:
    valid["events"] = {"type": "obstacle_appears"}
    _check(_raises(valid), "events", {"type": "obstacle_appears"})


@pytest.mark.parametrize("bad", [5, "rect", [1, 2], None])
def test_obstacle_not_an_object(valid: dict[str, Any], bad: Any) -> None:
    valid["obstacles"][1] = bad
    _check(_raises(valid), "obstacles[1]", bad)


@pytest.mark.parametrize("bad", [[], "ab", [[0, 0], [100, 100]], None])
def test_bounds_not_an_object(valid: dict[str, Any], bad: Any) -> None:
    valid["bounds"] = bad
    _check(_raises(valid), "bounds", bad)


def test_bounds_empty_object(valid: dict[str, Any]) -> None:
    valid["bounds"] = {}
    _check(_raises(valid), "bounds.min", None)


def test_scenario_not_an_object() -> None:
    _check(_raises([1, 2, 3]), "<scenario>", [1, 2, 3])


@pytest.mark.parametrize("bad", [[1, 2, 3], [1], 5, "10,10", {"x": 1, "y": 2}])
def test_point_wrong_shape(valid: dict[str, Any], bad: Any) -> None:
    valid["start"] = bad
    _check(_raises(valid), "start", bad)


NON_FINITE = [float("nan"), float("inf"), float("-inf")]


@pytest.mark.parametrize("x", NON_FINITE)
@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d, x: d["start"].__setitem__(1, x), "start[1]"),
        (lambda d, x: d["goal"].__setitem__(0, x), "goal[0]"),
        (lambda d, x: d["bounds"]["max"].__setitem__(0, x), "bounds.max[0]"),
        (lambda d, x: d["obstacles"][0]["min"].__setitem__(0, x), "obstacles[0].min[0]"),
        (lambda d, x: d["obstacles"][1].__setitem__("radius", x), "obstacles[1].radius"),
        (lambda d, x: d["obstacles"][1]["center"].__setitem__(1, x), "obstacles[1].center[1]"),
        (
            lambda d, x: d["obstacles"][2]["points"][1].__setitem__(0, x),
            "obstacles[2].points[1][0]",
        ),
        (lambda d, x: d.__setitem__("kappa_max", x), "kappa_max"),
        (lambda d, x: d.__setitem__("safety_margin", x), "safety_margin"),
        (lambda d, x: d.__setitem__("start_heading", x), "start_heading"),
        (
            lambda d, x: d["events"][0].__setitem__("detected_at", [x, 1]),
            "events[0].detected_at[0]",
        ),
    ],
)
def test_non_finite_number_in_dict(
    valid: dict[str, Any], mutate: Callable[[dict[str, Any], float], Any], field: str, x: float
) -> None:
    mutate(valid, x)
    err = _raises(valid)
    _check(err, field, x)
    assert "finite" in str(err)


@pytest.mark.parametrize(
    ("token", "value"),
    [("NaN", float("nan")), ("Infinity", float("inf")), ("-Infinity", float("-inf"))],
)
def test_non_finite_number_in_json_file(tmp_path: Path, token: str, value: float) -> None:
    # The module contract: every problem names the field path and the offending value.
    # Python's json module accepts these non-standard tokens; whether they are rejected at
    # parse time or at validation time, the error must say which field holds them.
    text = json.dumps(VALID).replace('"radius": 5', f'"radius": {token}')
    assert token in text
    path = tmp_path / "nan.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    _check(info.value, "obstacles[1].radius", value)


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_number_in_json_file_is_rejected(tmp_path: Path, token: str) -> None:
    # weaker than the test above: at least it must not load
    text = json.dumps(VALID).replace('"start": [10, 10]', f'"start": [10, {token}]')
    assert token in text
    path = tmp_path / "inf.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert token.lstrip("-") in str(info.value) or "finite" in str(info.value)


@pytest.mark.parametrize("radius", [0, 0.0, -1, -0.001, -1e9])
def test_radius_not_positive(valid: dict[str, Any], radius: float) -> None:
    valid["obstacles"][1]["radius"] = radius
    _check(_raises(valid), "obstacles[1].radius", radius)


def test_radius_not_positive_in_event(valid: dict[str, Any]) -> None:
    valid["events"][0]["obstacle"]["radius"] = 0
    _check(_raises(valid), "events[0].obstacle.radius", 0)


@pytest.mark.parametrize(
    ("lo", "hi", "field", "value"),
    [
        ([20, 20], [20, 30], "obstacles[0].max[0]", 20.0),  # min x == max x
        ([20, 20], [15, 30], "obstacles[0].max[0]", 15.0),  # min x > max x
        ([20, 20], [30, 20], "obstacles[0].max[1]", 20.0),  # min y == max y
        ([20, 20], [30, 10], "obstacles[0].max[1]", 10.0),  # min y > max y
    ],
)
def test_rect_min_not_below_max(
    valid: dict[str, Any], lo: list[float], hi: list[float], field: str, value: float
) -> None:
    valid["obstacles"][0] = {"type": "rect", "min": lo, "max": hi}
    _check(_raises(valid), field, value)


@pytest.mark.parametrize(
    ("lo", "hi", "field", "value"),
    [([0, 0], [0, 100], "bounds.max[0]", 0.0), ([0, 0], [100, -5], "bounds.max[1]", -5.0)],
)
def test_bounds_min_not_below_max(
    valid: dict[str, Any], lo: list[float], hi: list[float], field: str, value: float
) -> None:
    valid["bounds"] = {"min": lo, "max": hi}
    _check(_raises(valid), field, value)


@pytest.mark.parametrize("points", [[], [[40, 10]], [[40, 10], [60, 10]]])
def test_polygon_too_few_points(valid: dict[str, Any], points: list[list[float]]) -> None:
    valid["obstacles"][2]["points"] = points
    err = _raises(valid)
    _check(err, "obstacles[2].points", points)
    assert "3" in str(err)


def test_polygon_self_intersecting_bow_tie(valid: dict[str, Any]) -> None:
    bow_tie = [[40, 40], [50, 50], [50, 40], [40, 50]]
    assert not shapely.Polygon(bow_tie).is_valid
    valid["obstacles"][2]["points"] = bow_tie
    _check(_raises(valid), "obstacles[2].points", bow_tie)


def test_polygon_zero_area(valid: dict[str, Any]) -> None:
    flat = [[40, 40], [50, 40], [60, 40]]
    valid["obstacles"][2]["points"] = flat
    _check(_raises(valid), "obstacles[2].points", flat)


def test_polygon_points_not_a_list(valid: dict[str, Any]) -> None:
    valid["obstacles"][2]["points"] = "triangle"
    _check(_raises(valid), "obstacles[2].points", "triangle")


def test_polygon_bad_vertex(valid: dict[str, Any]) -> None:
    valid["obstacles"][2]["points"][1] = [60, 10, 3]
    _check(_raises(valid), "obstacles[2].points[1]", [60, 10, 3])


@pytest.mark.parametrize(
    ("key", "point"),
    [
        ("start", [-1, 10]),
        ("start", [10, 100.5]),
        ("goal", [101, 90]),
        ("goal", [90, -0.01]),
    ],
)
def test_start_or_goal_outside_bounds(valid: dict[str, Any], key: str, point: list[float]) -> None:
    valid[key] = point
    err = _raises(valid)
    _check(err, key, [float(v) for v in point])
    assert "bounds" in str(err)


@pytest.mark.parametrize("key", ["start", "goal"])
def test_start_or_goal_on_bounds_is_allowed(valid: dict[str, Any], key: str) -> None:
    valid[key] = [0, 100]
    s = scenario_from_dict(valid)
    assert getattr(s, key) == (0.0, 100.0)


@pytest.mark.parametrize("key", ["start", "goal"])
@pytest.mark.parametrize(
    ("point", "index"),
    [
        ([25, 25], 0),  # inside the rect
        ([30, 22], 0),  # on the rect's boundary: counts as inside
        ([61, 62], 1),  # inside the circle
        ([65, 60], 1),  # on the circle: d == r counts as inside
        ([50, 11], 2),  # inside the polygon (and its reduction)
    ],
)
def test_start_or_goal_inside_obstacle(
    valid: dict[str, Any], key: str, point: list[float], index: int
) -> None:
    valid[key] = point
    err = _raises(valid)
    _check(err, key, [float(v) for v in point])
    assert f"obstacles[{index}]" in str(err)


@pytest.mark.parametrize("key", ["start", "goal"])
@pytest.mark.parametrize(
    ("point", "index"),
    [
        ([31.5, 25], 0),  # 1.5 m right of the rect
        ([25, 18.5], 0),  # 1.5 m below the rect
        ([60, 66.5], 1),  # 1.5 m outside the circle
    ],
)
def test_start_or_goal_inside_obstacle_only_once_inflated(
    valid: dict[str, Any], key: str, point: list[float], index: int
) -> None:
    valid[key] = point
    scenario_from_dict(valid)  # clear without a margin
    valid["safety_margin"] = 1.0
    scenario_from_dict(valid)  # still clear with a small one
    valid["safety_margin"] = 2.0
    err = _raises(valid)
    _check(err, key, [float(v) for v in point])
    assert f"obstacles[{index}]" in str(err)
    assert "safety_margin" in str(err)


def test_start_outside_polygon_but_inside_its_reduction(valid: dict[str, Any]) -> None:
    # the reduction is conservative: a point just outside the triangle but inside the
    # reduced shape is rejected under the paper's footprints, accepted under the true ones
    assert scenario_from_dict({**valid, "start": [41.0, 24.0]}).start == (41.0, 24.0)
    valid["footprints"] = "paper"
    reduced = reduce_polygon(VALID["obstacles"][2]["points"])
    point = [41.0, 24.0]
    assert not shapely.Polygon(VALID["obstacles"][2]["points"]).covers(shapely.Point(point))
    if isinstance(reduced, Rect):
        assert reduced.min[0] <= point[0] <= reduced.max[0]
        assert reduced.min[1] <= point[1] <= reduced.max[1]
    else:
        assert math.dist(point, reduced.center) <= reduced.radius
    valid["start"] = point
    _check(_raises(valid), "start", point)


def test_file_not_json(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{"name": "x", "bounds": ', encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    _check(info.value, "<file>", str(path))
    assert "JSON" in str(info.value)


def test_file_not_text(tmp_path: Path) -> None:
    path = tmp_path / "binary.json"
    path.write_bytes(b"\xff\xfe\x00\x81\x00")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    _check(info.value, "<file>", str(path))


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere" / "scene.json"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    _check(info.value, "<file>", str(path))
    assert "no such file" in str(info.value)


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    _check(info.value, "<file>", str(tmp_path))


def test_valid_file_loads(tmp_path: Path) -> None:
    path = tmp_path / "ok.json"
    path.write_text(json.dumps(VALID), encoding="utf-8")
    s = load_scenario(path)
    assert s.source == str(path)
    assert s.obstacles == scenario_from_dict(VALID).obstacles


@pytest.mark.parametrize("kind", ["triangle", "Rect", "", 3, None])
def test_unknown_obstacle_type(valid: dict[str, Any], kind: Any) -> None:
    valid["obstacles"][0]["type"] = kind
    _check(_raises(valid), "obstacles[0].type", kind)


def test_unknown_obstacle_type_in_event(valid: dict[str, Any]) -> None:
    valid["events"][0]["obstacle"]["type"] = "cone"
    _check(_raises(valid), "events[0].obstacle.type", "cone")


@pytest.mark.parametrize("kind", ["obstacle_vanishes", "appears", 1, None])
def test_event_bad_type(valid: dict[str, Any], kind: Any) -> None:
    valid["events"][0]["type"] = kind
    _check(_raises(valid), "events[0].type", kind)


def test_event_not_an_object(valid: dict[str, Any]) -> None:
    valid["events"] = [["obstacle_appears"]]
    _check(_raises(valid), "events[0]", ["obstacle_appears"])


def test_event_detected_at_outside_bounds(valid: dict[str, Any]) -> None:
    valid["events"][0]["detected_at"] = [150, 20]
    _check(_raises(valid), "events[0].detected_at", [150.0, 20.0])


@pytest.mark.parametrize("margin", [-0.5, -1, -1e-9])
def test_negative_safety_margin(valid: dict[str, Any], margin: float) -> None:
    valid["safety_margin"] = margin
    _check(_raises(valid), "safety_margin", margin)


@pytest.mark.parametrize("kappa", [0, 0.0, -0.5, -1])
def test_kappa_max_not_positive(valid: dict[str, Any], kappa: float) -> None:
    valid["kappa_max"] = kappa
    _check(_raises(valid), "kappa_max", kappa)


@pytest.mark.parametrize("units", ["ft", "km", ""])
def test_units_must_be_metres(valid: dict[str, Any], units: str) -> None:
    valid["units"] = units
    _check(_raises(valid), "units", units)


def test_empty_name(valid: dict[str, Any]) -> None:
    valid["name"] = ""
    _check(_raises(valid), "name", "")


@pytest.mark.parametrize(
    ("origin", "field", "value"),
    [([91, 0], "geo.origin[0]", 91.0), ([0, -181], "geo.origin[1]", -181.0)],
)
def test_geo_origin_out_of_range(
    valid: dict[str, Any], origin: list[float], field: str, value: float
) -> None:
    valid["geo"] = {"origin": origin}
    _check(_raises(valid), field, value)


def test_error_message_format(valid: dict[str, Any]) -> None:
    valid["obstacles"][1]["radius"] = -1
    err = _raises(valid)
    assert str(err).startswith("obstacles[1].radius: ")
    assert "(got -1)" in str(err)
    assert isinstance(err, flypath.FlypathError)


def test_input_dict_not_mutated(valid: dict[str, Any]) -> None:
    before = copy.deepcopy(valid)
    scenario_from_dict(valid)
    assert valid == before


# =========================================================================== polygon reduction


def _brute_force_mec(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimum enclosing circle by trying every pair (diameter) and triple (circumcircle)."""
    pts = np.asarray(points, dtype=float)
    best_c, best_r = None, math.inf
    candidates = []
    for a, b in itertools.combinations(pts, 2):
        candidates.append(((a + b) / 2, np.hypot(*(a - b)) / 2))
    for a, b, c in itertools.combinations(pts, 3):
        d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
        if abs(d) < 1e-12:
            continue
        ux = ((a @ a) * (b[1] - c[1]) + (b @ b) * (c[1] - a[1]) + (c @ c) * (a[1] - b[1])) / d
        uy = ((a @ a) * (c[0] - b[0]) + (b @ b) * (a[0] - c[0]) + (c @ c) * (b[0] - a[0])) / d
        center = np.array([ux, uy])
        candidates.append((center, np.hypot(*(a - center))))
    for center, r in candidates:
        if r < best_r and np.all(np.hypot(*(pts - center).T) <= r * (1 + 1e-9)):
            best_c, best_r = center, r
    assert best_c is not None
    return best_c, best_r


def _contains_vertices(obs: Rect | Circle, pts: np.ndarray) -> bool:
    if isinstance(obs, Rect):
        return bool(
            np.all(pts[:, 0] >= obs.min[0])
            and np.all(pts[:, 0] <= obs.max[0])
            and np.all(pts[:, 1] >= obs.min[1])
            and np.all(pts[:, 1] <= obs.max[1])
        )
    return bool(np.all(np.hypot(*(pts - np.array(obs.center)).T) <= obs.radius))


def _check_reduction(pts: np.ndarray, reduced: Rect | Circle) -> None:
    poly = shapely.Polygon(pts)
    rect_area = shapely.envelope(poly).area
    mec_radius = shapely.minimum_bounding_radius(poly)
    circle_area = math.pi * mec_radius**2
    # the brute-force MEC agrees with shapely's
    c_bf, r_bf = _brute_force_mec(pts)
    assert r_bf == pytest.approx(mec_radius, rel=1e-9)
    if circle_area < rect_area:
        assert isinstance(reduced, Circle)
        assert reduced.radius == pytest.approx(mec_radius, rel=1e-9)
        assert reduced.radius >= mec_radius * (1 - 1e-15)
        np.testing.assert_allclose(reduced.center, c_bf, atol=1e-7 * (1 + mec_radius))
        assert reduced.area < rect_area
    else:
        assert isinstance(reduced, Rect)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        assert reduced.min == (lo[0], lo[1])
        assert reduced.max == (hi[0], hi[1])
        assert reduced.area == pytest.approx(rect_area, rel=1e-12)
        assert reduced.area <= circle_area
    assert _contains_vertices(reduced, pts)


def test_irregular_scene_polygons_reduced_to_smaller_shape() -> None:
    path = PACKAGED_DIR / "irregular.json"
    raw = json.loads(path.read_text(encoding="utf-8"))
    s = load_scenario(path)
    polygons = [(i, o) for i, o in enumerate(raw["obstacles"]) if o["type"] == "polygon"]
    assert len(polygons) >= 3
    kinds = set()
    for i, o in polygons:
        pts = np.array(o["points"], dtype=float)
        _check_reduction(pts, s.obstacles[i])
        kinds.add(type(s.obstacles[i]))
        assert s.reduced_from[i] == Polygon.of(np.asarray(o["points"], dtype=float))
    # the scene exercises both outcomes
    assert kinds == {Rect, Circle}
    # non-polygon obstacles are kept as they are
    for i, o in enumerate(raw["obstacles"]):
        if o["type"] == "rect":
            assert s.obstacles[i] == Rect(tuple(map(float, o["min"])), tuple(map(float, o["max"])))
            assert s.reduced_from[i] is None
        elif o["type"] == "circle":
            assert s.obstacles[i] == Circle(tuple(map(float, o["center"])), float(o["radius"]))
            assert s.reduced_from[i] is None


def test_reduced_shape_contains_polygon() -> None:
    s = bundled_scenario("irregular")
    for obs, fp in zip(s.obstacles, s.reduced_from, strict=True):
        if fp is None:
            continue
        poly = fp.geometry()
        if isinstance(obs, Rect):
            shape = shapely.box(*obs.min, *obs.max)
            assert shape.covers(poly)
        else:
            # convex: containing the vertices means containing the polygon
            assert _contains_vertices(obs, np.array(fp.exterior))


def test_thin_long_polygon_becomes_rect() -> None:
    pts = np.array([[0.0, 0.0], [50.0, 1.0], [50.0, 3.0], [0.0, 2.0]])
    reduced = reduce_polygon(pts)
    assert reduced == Rect((0.0, 0.0), (50.0, 3.0))
    _check_reduction(pts, reduced)


@pytest.mark.parametrize(
    ("center", "radius", "phase"), [((0.0, 0.0), 1.0, 0.0), ((37.0, -12.5), 8.0, 0.3)]
)
def test_regular_hexagon_becomes_circle(
    center: tuple[float, float], radius: float, phase: float
) -> None:
    ang = phase + np.arange(6) * np.pi / 3
    pts = np.array(center) + radius * np.c_[np.cos(ang), np.sin(ang)]
    reduced = reduce_polygon(pts)
    assert isinstance(reduced, Circle)
    assert reduced.radius == pytest.approx(radius, rel=1e-9)
    np.testing.assert_allclose(reduced.center, center, atol=1e-7 * radius)
    _check_reduction(pts, reduced)


def test_reduce_polygon_docstring_example() -> None:
    assert reduce_polygon([[0, 0], [4, 0], [4, 1], [0, 1]]) == Rect((0.0, 0.0), (4.0, 1.0))


@pytest.mark.parametrize("seed", range(6))
def test_random_polygons_reduced_to_smaller_shape(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 9))
    # star-shaped around a random centre: always a simple polygon
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    rad = rng.uniform(1, 20, n) * rng.uniform(0.2, 1.0)
    stretch = np.array([1.0, rng.uniform(0.1, 1.0)])
    pts = rng.uniform(-50, 50, 2) + (rad[:, None] * np.c_[np.cos(ang), np.sin(ang)]) * stretch
    reduced = reduce_polygon(pts)
    _check_reduction(pts, reduced)


def test_bounding_circle_contains_points_exactly() -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        pts = rng.uniform(-100, 100, (int(rng.integers(2, 12)), 2))
        c = bounding_circle(pts)
        d = np.hypot(*(pts - np.array(c.center)).T)
        assert np.all(d <= c.radius)
        _, r_bf = _brute_force_mec(pts)
        assert c.radius == pytest.approx(r_bf, rel=1e-9)


# =========================================================================== safety margin


def _margin_scene(margin: float) -> Scenario:
    d = copy.deepcopy(VALID)
    d["safety_margin"] = margin
    return scenario_from_dict(d)


def test_world_holds_true_obstacles_and_the_margin() -> None:
    """The world keeps the true shapes and applies the margin as their exact offset: a point
    off a rectangle's corner diagonally collides within the margin (rounded corner), not
    beyond it as a grown box would say."""
    m = 1.5
    s = _margin_scene(m)
    assert s.safety_margin == m
    w = s.world()
    np.testing.assert_array_equal(w.lo, [0.0, 0.0])
    np.testing.assert_array_equal(w.hi, [100.0, 100.0])
    assert w.obstacles == s.obstacles and w.margin == m
    boxes = obstacle_boxes(w)
    np.testing.assert_allclose(boxes[0], [20 - m, 20 - m, 30 + m, 30 + m])
    np.testing.assert_allclose(circle_rows(w)[:, 2], (np.array([5.0]) + m) ** 2)
    diag = np.array([30.0, 30.0]) + (m / math.sqrt(2)) * np.array([[0.999, 0.999],
                                                                     [1.001, 1.001]])
    np.testing.assert_array_equal(points_in_obstacles(w, diag), [True, False])
    np.testing.assert_allclose(clearance(w, diag), [0.999 * m, 1.001 * m], rtol=1e-12)
    # scenario obstacles are the true ones
    assert s.obstacles == scenario_from_dict(VALID).obstacles


def test_world_margin_override() -> None:
    s = _margin_scene(1.5)
    w0 = s.world(safety_margin=0.0)
    assert w0.obstacles == s.obstacles and w0.margin == 0.0
    w3 = s.world(safety_margin=3.0)
    assert w3.margin == 3.0 and w3.obstacles == s.obstacles
    assert w3.inflated(0.5).margin == 3.5 and w3.with_margin(1.0).margin == 1.0
    plain = scenario_from_dict(VALID)
    assert plain.safety_margin == 0.0 and plain.world().margin == 0.0


def test_world_arrays_read_only() -> None:
    w = _margin_scene(1.0).world()
    with pytest.raises(ValueError):
        w.rect_min[0, 0] = 0.0
    with pytest.raises(ValueError):
        w.circle_radius[0] = 0.0


def test_world_negative_margin_rejected() -> None:
    s = scenario_from_dict(VALID)
    with pytest.raises(ValueError):
        s.world(safety_margin=-1.0)
    with pytest.raises(ValueError):
        s.world(safety_margin=float("nan"))


def test_rect_and_circle_inflated() -> None:
    assert Rect((0.0, 1.0), (2.0, 3.0)).inflated(0.5) == Rect((-0.5, 0.5), (2.5, 3.5))
    assert Circle((1.0, 1.0), 2.0).inflated(0.5) == Circle((1.0, 1.0), 2.5)
    assert Rect((0.0, 0.0), (2.0, 3.0)).area == 6.0
    assert Circle((0.0, 0.0), 2.0).area == pytest.approx(4 * math.pi)


# =========================================================================== round trip


def _assert_same_scenario(a: Scenario, b: Scenario) -> None:
    assert a.obstacles == b.obstacles
    assert a.footprints == b.footprints
    assert a.reduced_from == b.reduced_from
    assert a.zones == b.zones and a.boundary == b.boundary
    assert a.start == b.start
    assert a.goal == b.goal
    assert (a.lo, a.hi) == (b.lo, b.hi)
    assert a.events == b.events
    assert a.name == b.name
    assert a.description == b.description
    assert a.kappa_max == b.kappa_max
    assert a.safety_margin == b.safety_margin
    assert a.start_heading == b.start_heading
    assert a.geo == b.geo


@pytest.mark.parametrize("name", REFERENCE_SCENES)
def test_to_dict_round_trips_bundled(name: str) -> None:
    s = bundled_scenario(name)
    d = s.to_dict()
    _assert_same_scenario(scenario_from_dict(d), s)
    # and through JSON text
    _assert_same_scenario(scenario_from_dict(json.loads(json.dumps(d))), s)


def test_to_dict_round_trips_with_optional_keys(tmp_path: Path) -> None:
    d = copy.deepcopy(VALID)
    d.update(
        description="round trip",
        kappa_max=0.3,
        safety_margin=0.5,
        start_heading=-1.25,
        geo={"origin": [48.1, 11.6]},
    )
    d["events"].append(
        {
            "type": "obstacle_appears",
            "obstacle": {"type": "polygon", "points": [[80, 10], [85, 10], [82, 14]]},
        }
    )
    s = scenario_from_dict(d)
    out = s.to_dict()
    assert out["obstacles"][2]["type"] == "polygon"  # polygons written back as polygons
    assert out["events"][1]["obstacle"]["type"] == "polygon"
    assert "detected_at" not in out["events"][1]
    _assert_same_scenario(scenario_from_dict(out), s)
    path = tmp_path / "rt.json"
    path.write_text(json.dumps(out), encoding="utf-8")
    _assert_same_scenario(load_scenario(path), s)


def test_to_dict_is_valid_spec_json() -> None:
    d = bundled_scenario("medium").to_dict()
    assert set(d) >= {"name", "units", "bounds", "start", "goal", "obstacles"}
    assert d["units"] == "m"
    assert d["bounds"] == {"min": [0.0, 0.0], "max": [100.0, 100.0]}
    json.dumps(d, allow_nan=False)


# =========================================================================== true footprints, zones


def test_polygons_with_holes_load_as_they_are(valid: dict[str, Any]) -> None:
    valid["obstacles"].append({"type": "polygon",
                               "points": [[60, 20], [80, 20], [80, 40], [60, 40]],
                               "holes": [[[65, 25], [75, 25], [75, 35], [65, 35]]]})
    s = scenario_from_dict(valid)
    court = s.obstacles[3]
    assert isinstance(court, Polygon) and len(court.holes) == 1
    assert court.area == pytest.approx(400 - 100)
    assert s.to_dict()["obstacles"][3]["holes"]  # written back with its courtyard
    assert scenario_from_dict(s.to_dict()).obstacles == s.obstacles
    paper = scenario_from_dict({**valid, "footprints": "paper"})
    assert paper.obstacles[3] == Rect((60.0, 20.0), (80.0, 40.0))  # the courtyard closed


def test_zones_and_boundary(valid: dict[str, Any]) -> None:
    valid["zones"] = [{"type": "polygon", "points": [[70, 70], [85, 70], [85, 85]],
                       "name": "school"},
                      {"type": "circle", "center": [20, 70], "radius": 8},
                      {"type": "rect", "min": [40, 40], "max": [45, 45]}]
    valid["boundary"] = {"points": [[0, 0], [100, 0], [100, 100], [50, 95], [0, 100]]}
    s = scenario_from_dict(valid)
    assert [z.name for z in s.zones] == ["school", "", ""]
    assert isinstance(s.zones[2].shape, Polygon)  # a no-fly rectangle is a polygon
    w = s.world(1.0)
    assert w.kinds.count("zone") == 3 and w.kinds.count("outside") >= 1
    assert w.margin == 1.0
    back = scenario_from_dict(s.to_dict())
    assert back.zones == s.zones and back.boundary == s.boundary


@pytest.mark.parametrize("zone, field, reason", [
    ({"type": "polygon", "points": [[0, 0], [10, 10], [10, 0], [0, 10]]}, "zones[0].points",
     "invalid polygon"),
    ({"type": "polygon", "points": [[0, 0], [10, 10], [0, 0], [10, 10]]}, "zones[0].points",
     "3 distinct"),
    ({"type": "polygon", "points": [[0, 0], [5, 5], [10, 10]]}, "zones[0].points", "area"),
    ({"type": "polygon", "points": [[5, 5], [15, 5], [15, 15], [5, 15]]}, "start", "zones[0]"),
    ({"type": "circle", "center": [90, 90], "radius": 3}, "goal", "zones[0]"),
    ({"type": "circle", "center": [50, 50], "radius": 0}, "zones[0].radius", "> 0"),
])
def test_bad_zones_are_named(valid: dict[str, Any], zone: dict[str, Any], field: str,
                             reason: str) -> None:
    valid["zones"] = [zone]
    err = _raises(valid)
    assert err.field == field and reason in str(err), str(err)


def test_bad_boundary_and_footprints_are_named(valid: dict[str, Any]) -> None:
    bad = copy.deepcopy(valid)
    bad["boundary"] = {"points": [[0, 0], [120, 0], [100, 100]]}
    assert "inside the bounds" in str(_raises(bad))
    bad["boundary"] = {"points": [[20, 0], [100, 0], [100, 100], [20, 100]]}
    err = _raises(bad)
    assert err.field == "start" and "outside the boundary" in str(err)
    bad = copy.deepcopy(valid)
    bad["footprints"] = "boxes"
    assert _raises(bad).field == "footprints"


def test_start_within_the_margin_of_a_polygon_is_named(valid: dict[str, Any]) -> None:
    """The margin is the exact offset: a start 1.9 m off a corner diagonally is inside the
    offset by 2 m of a box but outside the rounded one."""
    valid["obstacles"] = [{"type": "polygon", "points": [[12, 12], [20, 12], [20, 20],
                                                         [12, 20]]}]
    valid["safety_margin"] = 2.0
    valid["start"] = [12 - 1.9 / math.sqrt(2) * 1.06, 12 - 1.9 / math.sqrt(2) * 1.06]
    assert scenario_from_dict(valid).start  # 2.01 m from the corner: outside
    valid["start"] = [10.5, 13.0]
    err = _raises(valid)
    assert err.field == "start" and "obstacles[0]" in str(err) and "2.0 m" in str(err)


def test_cli_bad_zone_exits_2_with_one_line(tmp_path: Path, capsys: Any) -> None:
    from flypath.cli import main

    data = copy.deepcopy(VALID)
    data["zones"] = [{"type": "polygon", "points": [[0, 0], [10, 10], [10, 0], [0, 10]]}]
    (tmp_path / "z.json").write_text(json.dumps(data))
    assert main(["plan", str(tmp_path / "z.json"), "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "zones[0]" in err
