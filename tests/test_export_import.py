"""Mission export (plan, WPL, GeoJSON, CSV, MAVLink upload) and map import (GeoJSON, ROS, Moving
AI), with round trips that can fail."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.cli import main
from flypath.errors import ScenarioError
from flypath.export import LocalFrame, read_plan, read_wpl, waypoints
from flypath.geometry import bezier
from flypath.world import Circle, Polygon, Rect, load_scenario, scenario_from_dict
from flypath.world.importers import (
    DEFAULT_MARGIN_M,
    GRID_MARGIN_CELLS,
    grid_outlines,
    grid_rectangles,
    import_map,
)

ORIGIN = "47.3769,8.5417"
FRAME = LocalFrame(47.3769, 8.5417)


@pytest.fixture
def route_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "--out", "route.json", "--no-plot"]) == 0
    return tmp_path / "route.json"


def _segs(path):
    return np.array(json.loads(path.read_text())["segments"], dtype=float)


def _dist_to_polyline(pts, poly):
    a, b = poly[:-1], poly[1:]
    d = b - a
    L2 = np.maximum((d * d).sum(1), 1e-300)
    t = np.clip(((pts[:, None, :] - a) * d).sum(-1) / L2, 0, 1)
    q = a + t[..., None] * d
    return np.hypot(*(pts[:, None, :] - q).transpose(2, 0, 1)).min(axis=1)


@pytest.mark.parametrize("tol", [0.01, 0.05, 0.5])
def test_waypoints_stay_within_tolerance(route_file, tol):
    segs = _segs(route_file)
    poly = waypoints(segs, tol)
    dense = bezier.evaluate(segs, np.linspace(0, 1, 400)).reshape(-1, 2)
    assert _dist_to_polyline(dense, poly).max() <= tol * (1 + 1e-9)
    np.testing.assert_allclose(poly[0], segs[0, 0])
    np.testing.assert_allclose(poly[-1], segs[-1, 3])
    assert len(waypoints(segs, tol / 10)) >= len(poly)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_wpl_and_plan_round_trip(route_file, tmp_path, autopilot):
    """Each file reads back (WPL with pymavlink's MAVWPLoader) as the mission written."""
    from flypath.export import build_mission
    from flypath.mission import mission_difference

    for fmt, name in (("wpl", "m.wpl"), ("plan", "m.plan")):
        assert main(["export", str(route_file), "--format", fmt, "--origin", ORIGIN,
                     "--autopilot", autopilot, "--out", name]) == 0
    from flypath.trajectory import SpeedLimits
    from flypath.vehicle import get_vehicle

    # the command's speed items come from the default vehicle's profile
    mission = build_mission(_segs(route_file), FRAME, alt=30.0, tolerance=0.05,
                            autopilot=autopilot, limits=SpeedLimits.for_vehicle(get_vehicle()))
    wpl = read_wpl(tmp_path / "m.wpl")  # pymavlink's MAVWPLoader
    assert mission_difference(wpl, mission.items) is None
    assert mission_difference(read_plan(tmp_path / "m.plan"), mission.items) is None
    # the waypoints are the route's, at the cruise altitude
    wps = [it for it in wpl[1:] if it.command == 16]
    np.testing.assert_allclose([(it.lon, it.lat) for it in wps],
                               FRAME.to_lonlat(mission.waypoints[1:]), atol=1e-9)
    assert all(it.alt == 30.0 for it in wps)
    # a changed item is seen
    moved = [*wpl[:3], dataclasses.replace(wpl[3], lat=wpl[3].lat + 1e-7), *wpl[4:]]
    assert mission_difference(moved, mission.items) is not None


def test_geojson_reprojects_onto_the_route(route_file, tmp_path):
    assert main(["export", str(route_file), "--format", "geojson", "--origin", ORIGIN,
                 "--out", "m.geojson", "--tolerance", "0.05"]) == 0
    doc = json.loads((tmp_path / "m.geojson").read_text())
    line = doc["features"][0]["geometry"]
    assert line["type"] == "LineString"
    lonlat = np.array(line["coordinates"])[:, :2]
    xy = FRAME.to_xy(lonlat)
    segs = _segs(route_file)
    dense = bezier.evaluate(segs, np.linspace(0, 1, 400)).reshape(-1, 2)
    assert _dist_to_polyline(dense, xy).max() <= 0.05 + 1e-6


def test_csv_export(route_file, tmp_path):
    assert main(["export", str(route_file), "--format", "csv", "--origin", ORIGIN,
                 "--out", "m.csv"]) == 0
    rows = (tmp_path / "m.csv").read_text().splitlines()
    # the mission's waypoints: the line within half the tolerance (the autopilot's corners get
    # the other half)
    assert rows[0] == "seq,x,y,lat,lon,alt"
    assert len(rows) == len(waypoints(_segs(route_file), 0.05 / 2)) + 1


def test_export_needs_an_origin(route_file, capsys):
    assert main(["export", str(route_file)]) == 2
    assert "origin" in capsys.readouterr().err


# ------------------------------------------------------------------ import

def _square(cx, cy, half):
    return [[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half],
            [cx - half, cy + half], [cx - half, cy - half]]


def _ll(ring):  # footprints drawn in metres, written in lon/lat
    return FRAME.to_lonlat(np.array(ring, dtype=float)).tolist()


def test_geojson_import_and_plan(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    lat0, lon0 = 47.3769, 8.5417
    b1 = [_ll(_square(40, 40, 8))]
    court = [_ll(_square(70, 20, 8)), _ll(_square(70, 20, 4))]  # a courtyard
    ell = [_ll([[60, 60], [80, 60], [80, 70], [70, 70], [70, 80], [60, 80], [60, 60]])]
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": b1}},
        {"type": "Feature", "geometry": {"type": "MultiPolygon", "coordinates": [court, ell]}},
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon0, lat0]}}]}
    (tmp_path / "b.geojson").write_text(json.dumps(doc))
    assert main(["import", "b.geojson", "--origin", ORIGIN, "--start", "5,5", "--goal",
                 "95,95", "--out", "s.json"]) == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert len(data["obstacles"]) == 3 and data["geo"]["origin"] == [lat0, lon0]
    assert data["safety_margin"] == DEFAULT_MARGIN_M
    # the first footprint lands where it was drawn (lon/lat and back), the others as they are
    pts = np.array(data["obstacles"][0]["points"])
    np.testing.assert_allclose(pts, np.array(_square(40, 40, 8))[:-1], atol=1e-3)
    scene = load_scenario("s.json")
    court_poly, ell_poly = scene.obstacles[1], scene.obstacles[2]
    assert isinstance(court_poly, Polygon) and len(court_poly.holes) == 1
    assert court_poly.area == pytest.approx(16 * 16 - 8 * 8, rel=1e-6)
    assert isinstance(ell_poly, Polygon) and not ell_poly.convex
    assert main(["plan", "s.json", "--no-plot", "--out", "r.json"]) == 0
    route = json.loads((tmp_path / "r.json").read_text())
    assert route["verification"]["min_clearance_m"] > DEFAULT_MARGIN_M
    assert route["verification"]["safety_margin_m"] == DEFAULT_MARGIN_M


def test_geojson_zones_boundary_simplify_and_repair(tmp_path, monkeypatch):
    """Zones by property and from a second file, a keep-in boundary, outward simplification
    (never smaller than the footprint) and a self-intersecting ring repaired."""
    monkeypatch.chdir(tmp_path)
    wiggly = [[30 + 10 * math.cos(a) + 0.2 * math.cos(7 * a), 50 + 10 * math.sin(a)]
              for a in np.linspace(0, 2 * math.pi, 90)[:-1]]
    bowtie = [[70, 20], [80, 30], [80, 20], [70, 30], [70, 20]]
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [_ll(wiggly)]}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [_ll(bowtie)]}},
        {"type": "Feature", "properties": {"flypath": "zone", "name": "school", "ceiling": 30},
         "geometry": {"type": "Polygon", "coordinates": [_ll(_square(60, 70, 5))]}},
        {"type": "Feature", "properties": {"flypath": "zone", "radius": 6, "floor": 40},
         "geometry": {"type": "Point", "coordinates": _ll([[20, 85]])[0]}},
        {"type": "Feature", "properties": {"flypath": "boundary"},
         "geometry": {"type": "Polygon", "coordinates": [
             _ll([[0, 0], [100, 0], [100, 100], [50, 110], [0, 100], [0, 0]])]}}]}
    zones = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "heliport"},
         "geometry": {"type": "Polygon", "coordinates": [_ll(_square(85, 60, 4))]}}]}
    (tmp_path / "b.geojson").write_text(json.dumps(doc))
    (tmp_path / "z.geojson").write_text(json.dumps(zones))
    assert main(["import", "b.geojson", "--origin", ORIGIN, "--start", "5,5", "--goal",
                 "95,95", "--zones", "z.geojson", "--simplify", "0.5", "--safety-margin", "1",
                 "--out", "s.json"]) == 0
    scene = load_scenario("s.json")
    assert scene.safety_margin == 1.0
    assert [z.name for z in scene.zones] == ["school", "", "heliport"]
    assert isinstance(scene.zones[1].shape, Circle) and scene.zones[1].shape.radius == 6
    # the altitudes a zone restricts (m above the ground)
    assert [(z.floor, z.ceiling) for z in scene.zones] == [(0.0, 30.0), (40.0, None),
                                                           (0.0, None)]
    assert scene.boundary is not None and scene.boundary.area == pytest.approx(10500, rel=1e-6)
    # simplified outwards: fewer vertices, never smaller than the footprint (1 mm rounding)
    simple = scene.obstacles[0].geometry()
    assert len(scene.obstacles[0].exterior) < 60
    assert simple.buffer(1e-3).contains(shapely.Polygon(wiggly))
    assert simple.hausdorff_distance(shapely.Polygon(wiggly)) < 0.75
    # the bow-tie: its two triangles
    assert sum(isinstance(o, Polygon) for o in scene.obstacles) == 3
    assert "1 self-intersecting repaired" in json.loads((tmp_path / "s.json").read_text()
                                                         )["description"]
    assert main(["plan", "s.json", "--no-plot", "--out", "r.json"]) == 0
    v = json.loads((tmp_path / "r.json").read_text())["verification"]
    assert v["min_clearance_m"] > 1.0 and v["min_zone_clearance_m"] > 1.0


def test_geojson_bad_zones_are_one_line_errors(tmp_path, capsys):
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"flypath": "zone"},
         "geometry": {"type": "Point", "coordinates": _ll([[20, 20]])[0]}}]}
    (tmp_path / "b.geojson").write_text(json.dumps(doc))
    assert main(["import", str(tmp_path / "b.geojson"), "--origin", ORIGIN, "--start", "5,5",
                 "--goal", "95,95", "--out", str(tmp_path / "s.json")]) == 2
    assert "radius" in capsys.readouterr().err
    doc["features"][0]["properties"] = {"flypath": "no-fly"}
    (tmp_path / "b.geojson").write_text(json.dumps(doc))
    assert main(["import", str(tmp_path / "b.geojson"), "--origin", ORIGIN, "--start", "5,5",
                 "--goal", "95,95", "--out", str(tmp_path / "s.json")]) == 2
    assert "flypath" in capsys.readouterr().err
    covering = {"type": "Feature", "properties": {"flypath": "zone"},
                "geometry": {"type": "Polygon", "coordinates": [_ll(_square(5, 5, 3))]}}
    (tmp_path / "c.geojson").write_text(json.dumps(covering))
    assert main(["import", str(tmp_path / "c.geojson"), "--origin", ORIGIN, "--start", "5,5",
                 "--goal", "95,95", "--out", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert "start" in err and "zones[0]" in err and len(err.strip().splitlines()) == 1


def test_geojson_bad_input(tmp_path):
    (tmp_path / "x.geojson").write_text("{nope")
    with pytest.raises(ScenarioError, match="not valid JSON"):
        import_map(tmp_path / "x.geojson", origin=(47, 8), start=(0, 0), goal=(1, 1))
    (tmp_path / "y.geojson").write_text(json.dumps({"type": "Topology"}))
    with pytest.raises(ScenarioError, match="not GeoJSON"):
        import_map(tmp_path / "y.geojson", origin=(47, 8), start=(0, 0), goal=(1, 1))
    two = {"type": "Polygon", "coordinates": [[[8.0, 47.0], [8.001, 47.0], [8.0, 47.0]]]}
    (tmp_path / "z.geojson").write_text(json.dumps(two))
    with pytest.raises(ScenarioError, match="at least 3") as err:
        import_map(tmp_path / "z.geojson", origin=(47, 8), start=(0, 0), goal=(1, 1))
    assert "coordinates" in err.value.field


def _grid():
    occ = np.zeros((40, 60), dtype=bool)
    occ[5:15, 10:20] = True
    occ[25:35, 30:50] = True
    occ[10:30, 45:48] = True
    return occ


def test_ros_map_import_and_plan(tmp_path, monkeypatch):
    from PIL import Image

    monkeypatch.chdir(tmp_path)
    occ = _grid()
    img = np.where(occ, 0, 254).astype(np.uint8)
    Image.fromarray(img).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.5\norigin: [-5.0, 2.0, 0.0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    assert main(["import", "m.yaml", "--start=-3,4", "--goal", "24,20", "--out",
                 "s.json"]) == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["bounds"] == {"min": [-5.0, 2.0], "max": [25.0, 22.0]}
    assert data["safety_margin"] == pytest.approx(GRID_MARGIN_CELLS * 0.5)
    # one outline per connected block (the two touching blocks are one), no seams
    scene = scenario_from_dict(data)
    assert len(scene.obstacles) == 2
    assert sum(isinstance(o, Rect) for o in scene.obstacles) == 1  # a rectangle stays one
    geoms = [shapely.box(*o.min, *o.max) if isinstance(o, Rect) else o.geometry()
             for o in scene.obstacles]
    assert sum(g.area for g in geoms) == pytest.approx(occ.sum() * 0.25)
    # the cell at image row 5, column 10 (top-left of the first block) is occupied in metres
    x, y = -5 + 10.25 * 0.5, 2 + (40 - 5 - 0.5) * 0.5
    assert any(g.contains(shapely.Point(x, y)) for g in geoms)
    assert main(["plan", "s.json", "--no-plot"]) == 0


def test_ros_map_bad_input(tmp_path):
    from PIL import Image

    Image.fromarray(np.full((10, 12), 254, np.uint8)).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                                     "width: 20\nheight: 10\n")
    with pytest.raises(ScenarioError, match="12 x 10") as err:
        import_map(tmp_path / "m.yaml", start=(1, 1), goal=(5, 5))
    assert err.value.field == "width"
    raw = (tmp_path / "m.pgm").read_bytes()
    (tmp_path / "t.pgm").write_bytes(raw[: len(raw) // 2])  # truncated data
    (tmp_path / "t.yaml").write_text("image: t.pgm\nresolution: 1\norigin: [0, 0, 0]\n")
    with pytest.raises(ScenarioError, match="cannot read the image"):
        import_map(tmp_path / "t.yaml", start=(1, 1), goal=(5, 5))
    (tmp_path / "n.yaml").write_text("resolution: 1\norigin: [0, 0, 0]\n")
    with pytest.raises(ScenarioError, match="missing") as err:
        import_map(tmp_path / "n.yaml", start=(1, 1), goal=(5, 5))
    assert err.value.field == "image"


def test_movingai_import_and_plan(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    occ = _grid()
    rows = ["".join("@" if c else "." for c in r) for r in occ]
    (tmp_path / "c.map").write_text("type octile\nheight 40\nwidth 60\nmap\n"
                                    + "\n".join(rows) + "\n")
    assert main(["import", "c.map", "--cell", "2", "--start", "2,2", "--goal", "110,70",
                 "--out", "s.json"]) == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["bounds"]["max"] == [120.0, 80.0]
    assert main(["plan", "s.json", "--no-plot"]) == 0
    (tmp_path / "bad.map").write_text("type grid\nheight 1\nwidth 1\nmap\n.\n")
    with pytest.raises(ScenarioError, match="octile"):
        import_map(tmp_path / "bad.map", start=(0, 0), goal=(1, 1))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=7, max_size=7), min_size=1, max_size=9))
def test_grid_rectangles_cover_exactly(cells):
    occ = np.array(cells, dtype=bool)
    cover = np.zeros(occ.shape, dtype=int)
    for r0, c0, r1, c1 in grid_rectangles(occ):
        cover[r0 : r1 + 1, c0 : c1 + 1] += 1
    np.testing.assert_array_equal(cover, occ.astype(int))  # exact, no overlaps


def _components(occ: np.ndarray) -> int:
    """Connected blocks of True cells (4-neighbours), by flood fill."""
    seen = np.zeros_like(occ)
    count = 0
    for start in zip(*np.nonzero(occ), strict=True):
        if seen[start]:
            continue
        count += 1
        stack = [start]
        while stack:
            r, c = stack.pop()
            if not (0 <= r < occ.shape[0] and 0 <= c < occ.shape[1]) or seen[r, c] \
                    or not occ[r, c]:
                continue
            seen[r, c] = True
            stack += [(r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)]
    return count


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=7, max_size=7), min_size=1, max_size=9))
def test_grid_outlines_cover_the_cells_exactly(cells):
    """Each cell centre is inside an outline exactly when the cell is occupied; the outlines'
    area is the cells' area; blocks touching only at a corner may share an outline, blocks
    apart never do; no outline has a collinear vertex."""
    occ = np.array(cells, dtype=bool)
    outlines = grid_outlines(occ, 2.0, (10.0, 20.0))
    rows = occ.shape[0]
    for r in range(rows):
        for c in range(occ.shape[1]):
            p = shapely.Point(10 + 2 * c + 1, 20 + 2 * (rows - 1 - r) + 1)
            assert sum(g.contains(p) for g in outlines) == int(occ[r, c])
    assert sum(g.area for g in outlines) == pytest.approx(4.0 * occ.sum())
    assert len(outlines) <= _components(occ)
    for g in outlines:
        for ring in [g.exterior, *g.interiors]:
            v = np.asarray(ring.coords)[:-1]
            e0, e1 = v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v
            assert np.all(np.abs(e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]) > 0)


def test_grid_outlines_keep_holes():
    occ = np.ones((5, 5), dtype=bool)
    occ[1:4, 1:4] = False
    (g,) = grid_outlines(occ, 1.0, (0.0, 0.0))
    assert len(g.interiors) == 1 and g.area == pytest.approx(16.0)
