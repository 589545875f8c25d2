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
