"""Hostile and careless input, across the commands: every case ends with its documented exit
status (2 for bad input), no traceback, at most three lines on stderr, and no output file
corrupted (a good file from before is still there, byte for byte, or replaced by a whole one).

Cases run in process (``main(argv)``): an exception that escapes is a failed test. Cases that
could hang (a FIFO as input) run in a subprocess elsewhere (tests/test_limits_and_files.py).
"""

from __future__ import annotations

import copy
import json

import pytest

from flypath.cli import main
from flypath.world import bundled_scenario

SCENE = bundled_scenario("low").to_dict()
BAD_NUMBERS = ["nan", "inf", "-inf", "abc", "1e400", "", "0x10", "1,2"]


_DROP = object()
"""A change that removes the key."""


def _changed(base, changes):
    """A deep copy of ``base`` with ``changes`` applied (a key set, or dropped with _DROP)."""
    d = copy.deepcopy(base)
    for key, value in changes.items():
        if value is _DROP:
            d.pop(key)
        else:
            d[key] = value
    return d


def _scene(**changes):
    return _changed(SCENE, changes)


def _with_obstacle(obs):
    return _scene(obstacles=[*SCENE["obstacles"], obs])


SCENARIO_TEXTS = {
    "not json": "{",
    "empty file": "",
    "a list": "[]",
    "a number": "3",
    "null": "null",
    "nested 100 000 deep": "[" * 100_000 + "]" * 100_000,
    "object nested deep": '{"a":' * 50_000 + "1" + "}" * 50_000,
    "duplicate keys": '{"name": "a", "name": "b"}',
    "a huge integer": json.dumps(_scene(start=[10**400, 5])),
    "NaN coordinate": json.dumps(_scene(start=[float("nan"), 5])),
    "Infinity bound": json.dumps(_scene(bounds={"min": [0, 0], "max": [float("inf"), 100]})),
    "1e308 coordinates": json.dumps(_scene(bounds={"min": [-1e308, -1e308],
                                                   "max": [1e308, 1e308]})),
    "1e301 polygon": json.dumps(_with_obstacle({"type": "polygon", "points": [
        [1e301, 0], [2e301, 0], [2e301, 1e301]]})),
    "newer format": json.dumps(_scene(format="flypath-scenario/99")),
    "foreign format": json.dumps(_scene(format="flypath-route/1")),
    "garbage format": json.dumps(_scene(format=7)),
}
SCENARIO_DATA = {
    "no name": _scene(name=_DROP),
    "empty name": _scene(name=""),
    "name a number": _scene(name=3),
    "no goal": _scene(goal=_DROP),
    "goal 3-D": _scene(goal=[1, 2, 3]),
    "goal a string": _scene(goal="90,90"),
    "goal booleans": _scene(goal=[True, False]),
    "goal strings": _scene(goal=["9", "9"]),
    "start outside": _scene(start=[-5, 5]),
    "start inside an obstacle": _scene(start=list(map(float, [
        (SCENE["obstacles"][0]["min"][0] + SCENE["obstacles"][0]["max"][0]) / 2,
        (SCENE["obstacles"][0]["min"][1] + SCENE["obstacles"][0]["max"][1]) / 2]))),
    "bounds reversed": _scene(bounds={"min": [100, 100], "max": [0, 0]}),
    "bounds a list": _scene(bounds=[0, 0, 100, 100]),
    "bounds one corner": _scene(bounds={"min": [0, 0]}),
    "obstacles a dict": _scene(obstacles={"a": 1}),
    "obstacles null": _scene(obstacles=None),
    "unknown key": _scene(colour="red"),
    "units feet": _scene(units="ft"),
    "negative margin": _scene(safety_margin=-1),
    "margin a string": _scene(safety_margin="2"),
    "margin covering the start": _scene(safety_margin=40),
    "kappa zero": _scene(kappa_max=0),
    "kappa negative": _scene(kappa_max=-0.5),
    "footprints maybe": _scene(footprints="maybe"),
    "latitude 100": _scene(geo={"origin": [100, 8]}),
    "longitude 200": _scene(geo={"origin": [47, 200]}),
    "geo without origin": _scene(geo={}),
    "circle radius 0": _with_obstacle({"type": "circle", "center": [50, 50], "radius": 0}),
    "circle radius -3": _with_obstacle({"type": "circle", "center": [50, 50], "radius": -3}),
    "circle no center": _with_obstacle({"type": "circle", "radius": 3}),
    "rect inverted": _with_obstacle({"type": "rect", "min": [60, 60], "max": [50, 50]}),
    "rect with radius": _with_obstacle({"type": "rect", "min": [50, 50], "max": [60, 60],
                                        "radius": 2}),
    "type triangle": _with_obstacle({"type": "triangle", "points": [[0, 0], [1, 0], [0, 1]]}),
    "no type": _with_obstacle({"center": [50, 50], "radius": 2}),
    "obstacle a list": _with_obstacle([50, 50, 2]),
    "polygon 2 points": _with_obstacle({"type": "polygon", "points": [[50, 50], [60, 60]]}),
    "polygon collinear": _with_obstacle({"type": "polygon", "points": [[50, 50], [55, 55],
                                                                        [60, 60]]}),
    "polygon bow-tie": _with_obstacle({"type": "polygon", "points": [[50, 50], [60, 60],
                                                                      [60, 50], [50, 60]]}),
    "polygon hole outside": _with_obstacle({"type": "polygon", "points": [
        [50, 50], [60, 50], [60, 60], [50, 60]], "holes": [[[0, 0], [1, 0], [1, 1]]]}),
    "polygon points null": _with_obstacle({"type": "polygon", "points": None}),
    "polygon point 3-D": _with_obstacle({"type": "polygon", "points": [[50, 50, 1], [60, 50],
                                                                        [60, 60]]}),
    "zone radius -1": _scene(zones=[{"type": "circle", "center": [50, 50], "radius": -1}]),
    "zone over the goal": _scene(zones=[{"type": "circle", "center": SCENE["goal"],
                                         "radius": 5}]),
    "zone name a number": _scene(zones=[{"type": "circle", "center": [50, 50], "radius": 2,
                                         "name": 5}]),
    "boundary outside bounds": _scene(boundary={"points": [[-10, -10], [200, -10],
                                                           [200, 200]]}),
    "event of another type": _scene(events=[{"type": "earthquake",
                                             "obstacle": {"type": "circle",
                                                          "center": [50, 50], "radius": 2}}]),
    "event detected outside": _scene(events=[{"type": "obstacle_appears",
                                              "obstacle": {"type": "circle",
                                                           "center": [50, 50], "radius": 2},
                                              "detected_at": [500, 500]}]),
    "start heading a string": _scene(start_heading="north"),
}


@pytest.fixture(scope="module")
def good_route(tmp_path_factory):
    """A route file of the low scene, planned once."""
    out = tmp_path_factory.mktemp("good") / "route.json"
    assert main(["plan", "low", "--out", str(out), "--no-plot"]) == 0
    return out.read_bytes()


@pytest.fixture
def workdir(tmp_path, monkeypatch, good_route):
    """A folder with good outputs of earlier runs in it, to see they survive."""
    monkeypatch.chdir(tmp_path)
    for name in ("route.json", "good_route.json", "flight.json"):
        (tmp_path / name).write_bytes(good_route)
    return tmp_path


@pytest.fixture
def check(workdir, capsys, exit_status):
    """Run ``argv`` in ``workdir``: its exit status is one of ``codes``, no traceback, at most
    three lines on stderr, nothing from before corrupted. Returns (status, captured output)."""

    def run(argv, codes):
        before = {p.name: p.read_bytes() for p in workdir.iterdir() if p.is_file()}
        code = exit_status(argv)
        cap = capsys.readouterr()
        assert code in codes, (argv, code, cap.err)
        assert "Traceback" not in cap.err and len(cap.err.splitlines()) <= 3, cap.err
        for name, data in before.items():  # nothing from before corrupted
            now = (workdir / name).read_bytes()
            if now != data:
                json.loads(now)
        return code, cap

    return run


@pytest.mark.parametrize("case", list(SCENARIO_TEXTS), ids=list(SCENARIO_TEXTS))
@pytest.mark.parametrize("command", ["plan", "shortest"])
def test_scenario_texts(workdir, check, case, command):
    (workdir / "bad.json").write_text(SCENARIO_TEXTS[case])
    argv = [command, "bad.json"] + (["--no-plot"] if command == "plan" else [])
    check(argv, {2})


@pytest.mark.parametrize("case", list(SCENARIO_DATA), ids=list(SCENARIO_DATA))
@pytest.mark.parametrize("command", ["plan", "fly"])
def test_scenario_fields(workdir, check, case, command):
    (workdir / "bad.json").write_text(json.dumps(SCENARIO_DATA[case]))
    check([command, "bad.json", "--no-plot"], {2})


def _route(workdir, **changes):
    return _changed(json.loads((workdir / "good_route.json").read_text()), changes)


ROUTE_CHANGES = {
    "no segments": {"segments": _DROP},
    "segments a string": {"segments": "many"},
    "segment of 3 points": {"segments": [[[0, 0], [1, 1], [2, 2]]]},
    "point of 3 numbers": {"segments": [[[0, 0, 0], [1, 1], [2, 2], [3, 3]]]},
    "string coordinate": {"segments": [[[0, 0], [1, 1], [2, 2], ["3", 3]]]},
    "null coordinate": {"segments": [[[0, 0], [1, 1], [2, 2], [None, 3]]]},
    "NaN coordinate": {"segments": [[[0, 0], [1, 1], [2, 2], [float("nan"), 3]]]},
    "broken chain": {"segments": [[[0, 0], [1, 1], [2, 2], [3, 3]],
                                  [[9, 9], [10, 10], [11, 11], [12, 12]]]},
    "no planner": {"planner": _DROP},
    "success a string": {"success": "yes"},
    "metrics a list": {"metrics": [1, 2]},
    "newer format": {"format": "flypath-route/9"},
    "a scenario file": {"format": "flypath-scenario/1"},
    "unknown scenario": {"scenario": "nowhere-at-all"},
    "scenario a number": {"scenario": 3},
}


@pytest.mark.parametrize("case", list(ROUTE_CHANGES), ids=list(ROUTE_CHANGES))
@pytest.mark.parametrize("command", [
    ["export", "bad.json", "--format", "csv", "--origin", "47.3,8.5", "--out", "m.csv"],
    ["export", "bad.json", "--format", "plan", "--origin", "47.3,8.5", "--out", "m.plan"],
    ["simulate", "bad.json", "--no-plot"],
])
def test_route_files(workdir, check, case, command):
    (workdir / "bad.json").write_text(json.dumps(_route(workdir, **ROUTE_CHANGES[case]),
                                                 allow_nan=True))
    code, _ = check(command, {0, 2})
    if case not in ("unknown scenario", "scenario a number") or command[0] == "simulate":
        assert code == 2


@pytest.mark.parametrize("text", ["not json", "[1, 2]", "", '{"segments": ' * 30_000])
def test_route_texts(workdir, check, text):
    (workdir / "bad.json").write_text(text)
    check(["export", "bad.json", "--format", "csv", "--origin", "47,8",
                             "--out", "m.csv"], {2})


FLAGS = {
    "plan": ["--kappa-max", "--safety-margin", "--max-iter", "--time-limit", "--time-budget",
             "--v-max", "--a-lat-max", "--a-long-max", "--cruise-speed", "--seed",
             "--start-heading", "--goal-heading", "--samples", "--step", "--goal-bias"],
    "fly": ["--speed", "--sensor-range", "--replan-iterations", "--replan-time-budget",
            "--replan-latency", "--kappa-max", "--seed"],
    "shortest": ["--safety-margin", "--sides"],
    "generate": ["--size", "--block", "--street", "--angle", "--safety-margin", "--seed"],
}


@pytest.mark.parametrize("value", BAD_NUMBERS)
@pytest.mark.parametrize("command, flag", [(c, f) for c, fs in FLAGS.items() for f in fs])
def test_bad_numbers_on_the_command_line(workdir, check, command, flag, value):
    argv = {"plan": ["plan", "low", "--no-plot"], "fly": ["fly", "popup", "--no-plot"],
            "shortest": ["shortest", "low"], "generate": ["generate", "city"]}[command]
    _, cap = check([*argv, f"{flag}={value}"], {2})
    assert flag in cap.err or flag.lstrip("-").replace("-", "_") in cap.err


@pytest.mark.parametrize("argv", [
    ["plan", "--planner", "no-such-planner", "--no-plot"],
    ["plan", "-o", "nokey", "--no-plot"],
    ["plan", "-o", "samples=", "--no-plot"],
    ["plan", "-o", "unknown_option=3", "--no-plot"],
    ["plan", "--planner", "rrt", "-o", "step=-1", "--no-plot"],
    ["plan", "--footprints", "round", "--no-plot"],
    ["plan", "--plot", "a.xyz"],
    ["plan", "low", "high", "--no-plot"],
    ["plan", "meduim"],
    ["plan", "/", "--no-plot"],
    ["plan", "/dev/null", "--no-plot"],
    ["fly", "popup", "--speed", "0", "--no-plot"],
    ["generate", "--density", "extreme"],
    ["generate", "city", "--density", "low"],
    ["generate"],
    ["export", "good_route.json", "--format", "kml", "--origin", "47,8"],
    ["export", "good_route.json", "--format", "csv", "--origin", "91,8"],
    ["export", "good_route.json", "--format", "csv", "--origin", "47"],
    ["export", "good_route.json", "--format", "csv", "--origin", "north,east"],
    ["export", "good_route.json", "--format", "csv", "--origin", "47,8", "--tolerance", "-1"],
    ["export", "missing.json", "--format", "csv", "--origin", "47,8"],
    ["upload", "good_route.json", "--mavlink", "/dev/ttyS99", "--origin", "47,8"],
    ["upload", "good_route.json", "--mavlink", "udpout:127.0.0.1:14550", "--origin", "47,8",
     "--timeout", "-1"],
    ["simulate", "good_route.json", "--rate", "0.001", "--no-plot"],
    ["simulate", "good_route.json", "--rate", "1e9", "--no-plot"],
    ["simulate", "good_route.json", "--tilt-max", "95", "--no-plot"],
    ["simulate", "good_route.json", "--vehicle", "no-such-drone", "--no-plot"],
    ["bench", "low", "--runs", "0"],
    ["bench", "low", "--planners", "nope", "--runs", "1", "--no-progress"],
    ["bench", "nowhere", "--runs", "1", "--no-progress"],
    ["bench", "low", "--sweep", "samples=", "--runs", "1", "--no-progress"],
    ["planners", "nope"],
    ["formats", "nope"],
    ["nosuchcommand"],
])
def test_bad_commands(workdir, check, argv):
    check(argv, {2})


_SQUARE = [[8.5417, 47.3769], [8.5418, 47.3769], [8.5418, 47.3770], [8.5417, 47.3770],
           [8.5417, 47.3769]]
IMPORTS = {
    "no features": ("m.geojson", '{"type": "FeatureCollection"}'),
    "features a dict": ("m.geojson", '{"type": "FeatureCollection", "features": {}}'),
    "empty coordinates": ("m.geojson", json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": []}}]})),
    "string coordinates": ("m.geojson", json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": "here"}}]})),
    "geojson not json": ("m.geojson", "{"),
    "geojson duplicate keys": ("m.geojson", '{"type": "FeatureCollection", "features": [], '
                                            '"features": []}'),
    "geojson nested deep": ("m.geojson", "[" * 100_000 + "]" * 100_000),
    "movingai height 0": ("m.map", "type octile\nheight 0\nwidth 4\nmap\n"),
    "movingai unknown letter": ("m.map", "type octile\nheight 2\nwidth 4\nmap\n..Z.\n....\n"),
    "movingai short rows": ("m.map", "type octile\nheight 2\nwidth 4\nmap\n..\n....\n"),
    "movingai height text": ("m.map", "type octile\nheight two\nwidth 4\nmap\n"),
    "movingai not octile": ("m.map", "type tile\nheight 1\nwidth 1\nmap\n.\n"),
    "ros resolution text": ("m.yaml", "image: m.pgm\nresolution: abc\norigin: [0, 0, 0]\n"),
    "ros negate text": ("m.yaml", "image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n"
                                  "negate: maybe\n"),
    "ros origin short": ("m.yaml", "image: m.pgm\nresolution: 0.5\norigin: [0]\n"),
    "ros no image": ("m.yaml", "resolution: 0.5\norigin: [0, 0, 0]\n"),
    "ros not yaml": ("m.yaml", "image: [unclosed\n"),
}


@pytest.mark.parametrize("case", list(IMPORTS), ids=list(IMPORTS))
def test_map_imports(workdir, check, case):
    name, text = IMPORTS[case]
    (workdir / name).write_text(text)
    extra = ["--origin", "47.3769,8.5417"] if name.endswith(".geojson") else ["--cell", "1"]
    check(["import", name, "--start", "1,1", "--goal", "3,1", *extra,
                             "--out", "s.json"], {2})
    assert not (workdir / "s.json").exists()


def test_non_utf8_and_bad_origin_imports(workdir, check):
    (workdir / "m.yaml").write_bytes(b"image: m.pgm\nresolution: \xff\xfe\n")
    check(["import", "m.yaml", "--start", "1,1", "--goal", "3,1"], {2})
    (workdir / "m.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [_SQUARE]}}]}))
    for origin in ("47.3769,200", "95,8.5", "nan,8"):
        check(["import", "m.geojson", "--origin", origin, "--start", "1,1",
                                 "--goal", "3,1"], {2})


def test_a_feature_without_geometry_is_legal(workdir, check):
    (workdir / "m.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": None, "properties": {"note": "no location"}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [_SQUARE]}}]}))
    check(["import", "m.geojson", "--origin", "47.3769,8.5417", "--start",
                             "-20,-20", "--goal", "30,30", "--out", "s.json"], {0})
    assert len(json.loads((workdir / "s.json").read_text())["obstacles"]) == 1


def test_a_margin_on_the_command_line_is_checked_as_in_the_file(workdir, check):
    """--safety-margin covering the start is bad input (2), as the same margin in the file."""
    in_file = _scene(safety_margin=40)
    (workdir / "m.json").write_text(json.dumps(in_file))
    check(["plan", "m.json", "--no-plot"], {2})
    for command in (["plan", "low", "--no-plot"], ["fly", "low", "--no-plot"],
                    ["shortest", "low"]):
        _, cap = check([*command, "--safety-margin", "40"], {2})
        assert "start" in cap.err and "safety_margin 40" in cap.err
