"""The command line, in process (``main(argv)``) and once as the installed console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from flypath.cli import main
from flypath.path import read_path
from flypath.world import load_scenario

SPEC_KEYS = {"scenario", "planner", "seed", "success", "segments", "metrics", "timing_ms", "params"}


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_default_plan_writes_route_and_figure(in_tmp, capsys):
    assert main(["plan"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "route found" in out and "collision-free" in out
    record = json.loads((in_tmp / "route.json").read_text())
    assert SPEC_KEYS <= set(record)
    assert record["scenario"] == "medium" and record["planner"] == "flyable"
    assert record["success"] is True and record["seed"] == 0
    assert set(record["metrics"]) >= {"length_m", "kappa_max", "smoothness_rad", "c1_jump",
                                      "c2_jump"}
    assert set(record["timing_ms"]) == {"total", "tree", "bezier"}
    assert record["params"]["kappa_max"] == 0.5 and record["params"]["max_iter"] == 5000
    assert record["params"]["inflation"] is None  # flyable's default (0.3 m on a scene of 14)
    assert record["metrics"]["kappa_max"] <= 0.5
    segs = read_path(in_tmp / "route.json").segments
    np.testing.assert_allclose(segs[0, 0], [10, 10])
    np.testing.assert_allclose(segs[-1, 3], [90, 90])
    assert 113.2 < record["metrics"]["length_m"] < 1.02 * 116.25  # near the lower bound
    assert record["verification"]["collides"] is False
    png = (in_tmp / "route.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


def test_trajectory_and_flyability(in_tmp):
    assert main(["plan", "--trajectory", "traj.csv", "--v-max", "8", "--a-lat-max", "4",
                 "--a-long-max", "1.5", "--no-plot"]) == 0
    record = json.loads((in_tmp / "route.json").read_text())
    fl = record["flyability"]
    # the paper's check at the cruise speed, which defaults to the vehicle's (here given) v_max
    assert fl["cruise_speed_mps"] == 8.0 and fl["polyline_corners"] is False
    assert fl["a_lat_max_at_cruise_mps2"] == pytest.approx(64 * record["metrics"]["kappa_max"],
                                                           rel=1e-3)
    assert fl["vehicle"]["name"] == "delivery-quad" and fl["vehicle"]["a_lat_max"] == 4.0
    rows = (in_tmp / "traj.csv").read_text().splitlines()
    assert rows[0].startswith("t,s,x,y,vx,vy")
    last = [float(v) for v in rows[-1].split(",")]
    assert last[0] == pytest.approx(fl["flight_time_s"], rel=1e-6)
    cols = rows[0].split(",")
    table = np.array([[float(v) for v in r.split(",")] for r in rows[1:]])
    assert table[:, cols.index("speed")].max() <= 8.0 + 1e-9
    # the vehicle's jerk limit (4 m/s^3) holds along the profile, both ways
    assert np.abs(table[:, cols.index("j_long")]).max() <= 4.0 * (1 + 1e-6)
    assert np.abs(table[:, cols.index("j_lat")]).max() <= 4.0 * 1.05
    assert np.abs(table[:, cols.index("a_lat")]).max() <= 4.0 * (1 + 1e-6)
    assert main(["plan", "--planner", "rrt", "--no-plot"]) == 0
    assert json.loads((in_tmp / "route.json").read_text())["flyability"]["polyline_corners"]


def test_same_seed_same_file(in_tmp):
    assert main(["plan", "low", "--seed", "3", "--out", "a.json", "--no-plot"]) == 0
    assert main(["plan", "low", "--seed", "3", "--out", "b.json", "--no-plot"]) == 0
    a = json.loads((in_tmp / "a.json").read_text())
    b = json.loads((in_tmp / "b.json").read_text())
    assert a["segments"] == b["segments"]


def test_flags_reach_the_planner(in_tmp):
    code = main(["plan", "low", "--planner", "bezier-rrt", "--continuity", "c1", "--samples", "40",
                 "--kappa-max", "0.8", "--step", "15", "--max-iter", "3000", "--no-plot",
                 "--safety-margin", "0.5"])
    assert code in (0, 1)
    params = json.loads((in_tmp / "route.json").read_text())["params"]
    assert params["samples"] == 40 and params["kappa_max"] == 0.8 and params["step"] == 15
    assert params["max_iter"] == 3000 and params["safety_margin"] == 0.5


def test_no_route_exits_1_with_the_reasons(in_tmp, capsys):
    code = main(["plan", "--planner", "bezier-rrt", "--continuity", "c2", "--max-iter", "500",
                 "--plot", "stall.png"])
    assert code == 1
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    assert "no route" in out and "collision" in out and "curvature" in out
    # a failure is written under a name that says so, never in place of a route
    assert "wrote route.failed.json, stall.failed.png" in out
    assert not (in_tmp / "route.json").exists() and not (in_tmp / "stall.png").exists()
    record = json.loads((in_tmp / "route.failed.json").read_text())
    assert record["success"] is False and record["segments"] == []
    assert record["metrics"]["length_m"] is None
    assert (in_tmp / "stall.failed.png").stat().st_size > 10_000


def test_c2_formula_flag(in_tmp):
    assert main(["plan", "--planner", "bezier-rrt", "--c2-formula", "paper", "--max-iter", "200",
                 "--no-plot"]) == 1
    record = json.loads((in_tmp / "route.failed.json").read_text())
    assert record["params"]["c2_formula"] == "paper"



@pytest.mark.parametrize(
    "argv, needle",
    [
        (["plan", "missing.json"], "no such file"),
        (["plan", "--planner", "nope"], "planner"),
        (["plan", "--kappa-max", "-1"], "kappa-max"),
        (["plan", "--max-iter", "0"], "max-iter"),
        (["plan", "--continuity", "c9"], "continuity"),
        (["plan", "--goal-bias", "2"], "goal_bias"),
    ],
)
def test_bad_input_exits_2_with_one_line(exit_status, in_tmp, capsys, argv, needle):
    assert exit_status(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_scenario_names_the_field(in_tmp, capsys):
    data = load_scenario("medium").to_dict()
    data["obstacles"][2]["radius"] = -3
    data["obstacles"][2]["type"] = "circle"
    data["obstacles"][2].pop("min")
    data["obstacles"][2].pop("max")
    data["obstacles"][2]["center"] = [50, 50]
    (in_tmp / "bad.json").write_text(json.dumps(data))
    assert main(["plan", "bad.json"]) == 2
    err = capsys.readouterr().err
    assert "obstacles[2].radius" in err and "-3" in err


def test_not_json(in_tmp, capsys):
    (in_tmp / "x.json").write_text("{")
    assert main(["plan", "x.json"]) == 2
    assert "not valid JSON" in capsys.readouterr().err


def test_planners_lists_the_registry(capsys):
    assert main(["planners"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("bezier-rrt ") for line in lines)


def test_console_script(in_tmp):
    exe = shutil.which("flypath") or sys.executable
    cmd = [exe, "planners"] if exe.endswith("flypath") else [exe, "-m", "flypath", "planners"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    assert "bezier-rrt" in out
    bad = subprocess.run(cmd[:-1] + ["plan", "nowhere.json"], capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_footprints_flag_and_clearance_with_the_margin(in_tmp, capsys):
    """``--footprints`` switches the paper's reduction on and off; the printed and written
    clearance is to the true obstacles, with the margin beside it."""
    import re

    assert main(["shortest", "irregular"]) == 0  # the bundled scene says "paper"
    paper = float(re.search(r"([0-9.]+) m through", capsys.readouterr().out).group(1))
    assert main(["shortest", "irregular", "--footprints", "true"]) == 0
    true = float(re.search(r"([0-9.]+) m through", capsys.readouterr().out).group(1))
    assert true < paper  # the reduced shapes only add room to go round
    assert main(["plan", "irregular", "--footprints", "true", "--safety-margin", "1",
                 "--no-plot", "--out", "t.json"]) == 0
    out = capsys.readouterr().out
    assert "to the obstacles (margin 1 m)" in out
    v = json.loads((in_tmp / "t.json").read_text())["verification"]
    assert v["safety_margin_m"] == 1.0 and v["min_clearance_m"] >= 1.0 - 1e-9
    assert v["min_zone_clearance_m"] is None
    with pytest.raises(SystemExit) as exc:
        main(["plan", "irregular", "--footprints", "boxes"])
    assert exc.value.code == 2


def test_bench_footprints_flag_reaches_the_rows(in_tmp):
    assert main(["bench", "irregular", "--planners", "flyable", "--runs", "1",
                 "--footprints", "true", "--no-figures", "--no-progress", "--out", "b"]) == 0
    import csv

    rows = list(csv.DictReader(open(in_tmp / "b" / "runs.csv")))
    assert len(rows) == 1 and "--footprints true" in rows[0]["command"]


def test_library_plan_is_the_command(in_tmp):
    """``flypath.plan(scene)`` plans what ``flypath plan`` does: the default vehicle's corners
    (and ``vehicle="point"`` what ``--vehicle point`` does)."""
    import flypath

    for extra, vehicle in (([], None), (["--vehicle", "point"], "point"),
                           (["--vehicle", "heavy-lift"], "heavy-lift")):
        assert main(["plan", "low", "--no-plot", *extra]) == 0
        record = json.loads((in_tmp / "route.json").read_text())
        res = flypath.plan("low", vehicle=vehicle)
        assert np.array_equal(np.array(record["segments"]), res.segments), extra
    assert not np.array_equal(flypath.plan("low").segments,
                              flypath.plan("low", vehicle="point").segments)
