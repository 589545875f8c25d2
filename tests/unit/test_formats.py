"""The file formats as shipped JSON Schemas: valid schemas, what flypath writes conforms to
them (also by the reference validator, ``jsonschema``), loaders use them, versions are read."""

from __future__ import annotations

import copy
import csv
import json

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flypath import formats
from flypath.cli import main
from flypath.errors import FlypathError, ScenarioError
from flypath.path import read_path
from flypath.world import bundled_scenario, bundled_scenario_names, load_scenario
from flypath.world.generate import generate_city, generate_scene
from flypath.world.scenario import scenario_from_dict


def _conforms(kind, data):
    """Both validators agree that ``data`` is a ``kind`` file."""
    jsonschema.Draft7Validator(formats.schema(kind)).validate(data)
    assert formats.violation(kind, data) is None


@pytest.mark.parametrize("kind", formats.KINDS)
def test_every_schema_is_a_valid_draft7_schema(kind):
    s = formats.schema(kind)
    jsonschema.Draft7Validator.check_schema(s)
    assert s["$schema"].startswith("http://json-schema.org/draft-07")
    assert formats.format_tag(kind) in s["title"]


@pytest.mark.parametrize("name", bundled_scenario_names())
def test_bundled_scenes_conform(name):
    """The bundled scenes load without the schema check (start-up time): held to it here."""
    with open(_bundled_path(name), encoding="utf-8") as fh:
        _conforms("scenario", json.load(fh))
    _conforms("scenario", bundled_scenario(name).to_dict())


def _bundled_path(name):
    from importlib import resources

    return str(resources.files("flypath") / "data" / "scenarios" / f"{name}.json")


def test_generated_scenes_conform_and_carry_their_format():
    for data in (generate_city(400, 60, 12, seed=1, angle=30).to_dict(),
                 generate_scene("high", seed=2).to_dict()):
        assert data["format"] == "flypath-scenario/1"
        _conforms("scenario", data)


def test_route_flight_and_bench_files_conform(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "high", "--no-plot", "--out", "r.json"]) == 0
    route = json.loads((tmp_path / "r.json").read_text())
    assert route["format"] == "flypath-route/1"
    _conforms("route", route)
    assert main(["plan", "--planner", "bezier-rrt", "--max-iter", "30", "--no-plot"]) == 1
    _conforms("route", json.loads((tmp_path / "route.failed.json").read_text()))
    assert main(["fly", "popup", "--no-plot"]) == 0
    flight = json.loads((tmp_path / "flight.json").read_text())
    assert flight["format"] == "flypath-flight/1"
    _conforms("flight", flight)
    assert main(["bench", "low", "--planners", "flyable", "rrt", "--runs", "2", "--no-figures",
                 "--no-progress", "--out", "b"]) == 0
    with open(tmp_path / "b" / "runs.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4
    for row in rows:
        _conforms("bench-run", row)


def test_bench_run_schema_has_every_column_in_order():
    from flypath.benchmark.runner import CSV_COLUMNS

    s = formats.schema("bench-run")
    assert list(s["properties"]) == list(CSV_COLUMNS) == s["required"]


def test_schema_breaks_are_named_like_the_loaders_errors():
    data = bundled_scenario("medium").to_dict()
    bad = copy.deepcopy(data)
    bad["obstacles"][3] = {"type": "circle", "center": [5, "x"], "radius": 2}
    assert formats.violation("scenario", bad)[:2] == ("obstacles[3].center[1]", "x")
    bad = copy.deepcopy(data)
    bad["obstacles"][0]["colour"] = "red"
    assert formats.violation("scenario", bad)[:2] == ("obstacles[0].colour", "red")
    bad = copy.deepcopy(data)
    del bad["goal"]
    assert formats.violation("scenario", bad) == ("goal", None, "missing required key")


def test_a_newer_or_foreign_format_is_refused_in_one_line(tmp_path, capsys):
    data = bundled_scenario("low").to_dict()
    (tmp_path / "new.json").write_text(json.dumps({**data, "format": "flypath-scenario/2"}))
    assert main(["plan", str(tmp_path / "new.json"), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "flypath-scenario/2" in err and "upgrade flypath" in err
    route_file = tmp_path / "r.json"
    assert main(["plan", "low", "--no-plot", "--out", str(route_file)]) == 0
    capsys.readouterr()
    assert main(["plan", str(route_file), "--no-plot"]) == 2  # a route given as a scenario
    assert "this is a flypath route file, not a scenario file" in capsys.readouterr().err


def test_files_without_a_format_field_still_load(tmp_path):
    data = bundled_scenario("medium").to_dict()
    del data["format"]
    (tmp_path / "old.json").write_text(json.dumps(data))
    assert load_scenario(tmp_path / "old.json").obstacles == bundled_scenario("medium").obstacles


@pytest.mark.parametrize("segments, needle", [
    ([[[0, 0], [1, 1], [2, 2]]], "segments[0]"),            # three control points
    ([[[0, 0], [1, 1], [2, 2], ["a", 3]]], "segments[0][3][0]"),
    ("many", "segments"),
    ([[[0, 0], [1, 1], [2, 2], [3, [4]]]], "segments[0][3][1]"),
])
def test_malformed_route_segments_are_one_line_errors(tmp_path, capsys, segments, needle):
    assert main(["plan", "low", "--no-plot", "--out", str(tmp_path / "r.json")]) == 0
    record = json.loads((tmp_path / "r.json").read_text())
    record["segments"] = segments
    (tmp_path / "bad.json").write_text(json.dumps(record))
    with pytest.raises(FlypathError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        read_path(tmp_path / "bad.json")
    capsys.readouterr()
    assert main(["export", str(tmp_path / "bad.json"), "--format", "csv", "--out",
                 str(tmp_path / "m.csv"), "--origin", "47.3,8.5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and needle in err


_JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False)
    | st.text(max_size=5),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids,
                                                              max_size=4),
    max_leaves=12)


@settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzzed_scenarios_fail_only_as_scenario_errors(data):
    """A bundled scene with one value replaced anywhere by arbitrary JSON: it loads or it is
    one ScenarioError, never another exception."""
    scene = bundled_scenario("irregular").to_dict()
    paths = list(_paths(scene))
    path = data.draw(st.sampled_from(paths))
    target = scene
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = data.draw(_JSON)
    try:
        scenario_from_dict(scene)
    except ScenarioError:
        pass


def _paths(obj, prefix=()):
    items = obj.items() if isinstance(obj, dict) else enumerate(obj)
    for k, v in items:
        yield (*prefix, k)
        if isinstance(v, dict | list):
            yield from _paths(v, (*prefix, k))


def test_formats_command_lists_and_prints_the_schemas(capsys):
    assert main(["formats"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == [formats.format_tag(k) for k in formats.KINDS]
    assert main(["formats", "scenario"]) == 0
    assert json.loads(capsys.readouterr().out) == formats.schema("scenario")


@settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzzed_route_files_fail_only_as_flypath_errors(data, tmp_path_factory):
    """A route file with one value replaced anywhere by arbitrary JSON: read_path gives the
    route or one FlypathError, never another exception."""
    from flypath.path import read_path

    base = tmp_path_factory.getbasetemp() / "fuzz-route"
    base.mkdir(exist_ok=True)
    if not (base / "good.json").exists():
        assert main(["plan", "irregular", "--no-plot", "--out", str(base / "good.json")]) == 0
    rec = json.loads((base / "good.json").read_text())
    path = data.draw(st.sampled_from(list(_paths(rec))))
    target = rec
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = data.draw(_JSON)
    (base / "f.json").write_text(json.dumps(rec))
    try:
        read_path(base / "f.json")
    except FlypathError:
        pass
