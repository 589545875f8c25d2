"""flypath.city: the per-city object gives flyable's routes bit for bit, every route certified;
the matrix, its files and the CLI; Dask (a LocalCluster) gives the local results."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from flypath.checking import OK, SegmentChecker, verify_path
from flypath.city import SAME, City, Matrix, read_points
from flypath.errors import ScenarioError
from flypath.geometry import bezier
from flypath.planners import make_planner
from flypath.world.generate import generate_city


@pytest.fixture(scope="module")
def scenario():
    # irregular footprints (not convex: pieces and seams), rectangles and round towers
    return generate_city(400.0, 40.0, 10.0, seed=3)


@pytest.fixture(scope="module")
def city(scenario):
    return City(scenario, None)


def _clearance(city, pts):
    return city.shapes.distances(np.asarray(pts, dtype=float)).min(axis=1)


@pytest.fixture(scope="module")
def points(city):
    """Street points (>= 3 m from buildings) and two within 0.25 m of the margin, where the
    query caps the inflation of the building beside it (its search polygon is not the one the
    city keeps: built afresh and spliced in)."""
    rng = np.random.default_rng(5)
    cand = rng.uniform(15.0, 385.0, size=(3000, 2))
    d = _clearance(city, cand)
    street = cand[d >= 3.0][:5]
    tight = cand[(d > city.world.margin + 0.02) & (d < city.world.margin + 0.25)][:2]
    assert street.shape[0] == 5 and tight.shape[0] == 2
    return np.vstack([street, tight])


def _certified(city, segs):
    check = SegmentChecker(city.world, kappa_max=city.kappa_max, mode="certified")
    return all(check.check(s) == OK for s in segs) and not verify_path(city.world, segs).collides


def test_routes_are_flyables_bit_for_bit(city, points):
    flyable = make_planner("flyable")
    pairs = [(0, 1), (1, 0), (2, 3), (5, 6), (6, 4), (3, 5)]
    for i, j in pairs:
        mine = city.route(points[i], points[j])
        ref = flyable.solve(city.problem(points[i], points[j]), rng=0)
        assert mine.status == ref.status and mine.iterations == ref.iterations
        assert np.array_equal(mine.segments, ref.segments), (i, j)
        assert mine.success and _certified(city, mine.segments)


def test_a_city_searched_on_a_mesh_keeps_no_blocks_and_gives_flyables_routes():
    """From MESH_POLYGONS obstacles on, the city builds no per-obstacle pieces (its polyline
    is flyable's own mesh search) and still gives flyable's routes bit for bit; the mesh of the
    default polygons is built once and searched by every query, and the repair rounds' own
    polygons (the vehicle's corners grow obstacles) get meshes of their own."""
    from flypath.spatial.navmesh import MESH_POLYGONS

    scenario = generate_city(600.0, 40.0, 10.0, seed=3)
    assert len(scenario.obstacles) >= MESH_POLYGONS
    city = City(scenario, None)
    assert city.parts is None
    flyable = make_planner("flyable")
    rng = np.random.default_rng(2)
    cand = rng.uniform(15.0, 585.0, size=(3000, 2))
    street = cand[_clearance(city, cand) >= 3.0][:4]
    kept = []
    for a, b in ((street[0], street[1]), (street[2], street[3])):
        mine = city.route(a, b)
        ref = flyable.solve(city.problem(a, b), rng=0)
        assert mine.success and mine.iterations == ref.iterations
        assert np.array_equal(mine.segments, ref.segments)
        assert city._mesh is not None
        kept.append(city._mesh[1])
    assert kept[0] is kept[1]  # built by the first query, searched by the second
    quad = City(scenario)
    default = None
    for a, b in ((street[0], street[1]), (street[1], street[3])):
        mine = quad.route(a, b)
        ref = flyable.solve(quad.problem(a, b), rng=0)
        assert mine.status == ref.status and mine.iterations == ref.iterations
        assert mine.iterations > 1  # repair rounds ran, on polygons of their own
        assert np.array_equal(mine.segments, ref.segments)
        assert quad._mesh is not None and quad._mesh[1] is (default or quad._mesh[1])
        default = quad._mesh[1]  # the rounds' meshes did not take the default one's place


def test_a_kept_mesh_with_landmarks_is_read_again_and_changes_no_length(tmp_path, capsys):
    """``City.keep_mesh``: built with landmarks and written, read again by the next city of the
    same scene (not by another vehicle's, whose polygons differ), the same lengths as a city
    without it, shipped with the city when pickled; a small city has no mesh to keep."""
    from flypath.cli import main
    from flypath.metrics import path_metrics
    from flypath.planners.flyable import FlyableOptions

    scenario = generate_city(600.0, 40.0, 10.0, seed=3)
    path = tmp_path / "city.npz"
    plain, marked = City(scenario), City(scenario)
    assert marked.keep_mesh(path=path) == "built" and path.is_file()
    mesh = marked._mesh[1]
    assert mesh.landmarks.shape[0] == 4
    again = City(scenario)
    assert again.keep_mesh(path=path) == "read"
    assert np.array_equal(again._mesh[1].lm, mesh.lm)
    assert City(scenario, kappa_max=0.05, options=FlyableOptions(inflation=0.5)).keep_mesh(
        path=tmp_path / "other.npz") == "built"
    rng = np.random.default_rng(4)
    cand = rng.uniform(15.0, 585.0, size=(3000, 2))
    street = cand[_clearance(plain, cand) >= 3.0][:4]
    for a, b in ((street[0], street[1]), (street[2], street[3])):
        x, y = plain.route(a, b), again.route(a, b)
        assert x.success and y.success
        assert path_metrics(y.segments).length_m == pytest.approx(
            path_metrics(x.segments).length_m, rel=1e-9)
    shipped = pickle.loads(pickle.dumps(again))
    assert shipped._mesh is not None and np.array_equal(shipped._mesh[1].lm, mesh.lm)
    assert pickle.loads(pickle.dumps(plain))._mesh is None  # no landmarks: rebuilt there
    assert City(generate_city(200.0, 40.0, 10.0, seed=1)).keep_mesh(path=path) == "none"
    pts = tmp_path / "pts.csv"
    pts.write_text("x,y\n" + "".join(f"{p[0]},{p[1]}\n" for p in street[:2]))
    assert main(["matrix", str(_scene_file(scenario, tmp_path)), "--points", str(pts),
                 "--mesh", str(path), "--out", str(tmp_path / "m.csv")]) == 0
    assert f"mesh: read from {path}" in capsys.readouterr().out


def test_plan_keeps_the_mesh_in_a_file_and_gives_the_same_route(tmp_path, capsys):
    """``flypath plan --mesh FILE``: built and written, then read; the route's length is the
    plain plan's; other planners and headings are refused with one line."""
    from flypath.cli import main

    scene = str(_scene_file(generate_city(400.0, 30.0, 8.0, seed=3), tmp_path))  # 308 >= 300
    mesh = tmp_path / "city.mesh.npz"
    lengths = []
    for extra, said in ((["--mesh", str(mesh)], "mesh: built"),
                        (["--mesh", str(mesh)], f"mesh: read from {mesh}"), ([], None)):
        out = tmp_path / f"r{len(lengths)}.json"
        assert main(["plan", scene, "--no-plot", "--out", str(out), *extra]) == 0
        text = capsys.readouterr().out
        assert said is None and "mesh:" not in text or said in text
        lengths.append(json.loads(out.read_text())["metrics"]["length_m"])
    assert lengths[0] == pytest.approx(lengths[2], rel=1e-9) and lengths[1] == lengths[0]
    for extra, why in ((["--planner", "rrt"], "only the flyable planner"),
                       (["--start-heading", "45"], "heading")):
        assert main(["plan", scene, "--no-plot", "--mesh", str(mesh), *extra]) == 2
        assert why in capsys.readouterr().err


def test_the_vehicle_repair_rounds_give_flyables_routes(scenario, points):
    # the default vehicle's full-speed corners need repair rounds (grown obstacles, bumps)
    city = City(scenario)
    assert city.vehicle is not None and city.turn_jerk is not None
    flyable = make_planner("flyable")
    for i, j in ((0, 2), (5, 1)):
        mine = city.route(points[i], points[j])
        ref = flyable.solve(city.problem(points[i], points[j]), rng=0)
        assert np.array_equal(mine.segments, ref.segments)
        assert mine.iterations == ref.iterations and mine.success
        assert _certified(city, mine.segments)


def test_endpoints_in_a_building_are_statuses(city, points):
    from flypath.world.obstacles import Rect

    rect = next(o for o in city.world.obstacles if isinstance(o, Rect))  # its centre
    c = 0.5 * (np.asarray(rect.min) + np.asarray(rect.max))
    assert city.route(c, points[0]).status.value == "invalid_start"
    assert city.route(points[0], c).status.value == "invalid_goal"
    m = city.matrix(np.vstack([points[:2], c]))
    assert m.status[2, 0] == "invalid_start" and m.status[0, 2] == "invalid_goal"
    assert math.isnan(m.length_m[0, 2]) and math.isnan(m.time_s[2, 1])
    assert m.status[0, 1] == "solved" and m.solved == 2


def test_matrix_cells_are_the_routes(city, points):
    pts = points[:4]
    m = city.matrix(pts, ids=["a", "b", "c", "d"])
    assert m.ids == ("a", "b", "c", "d") and len(m) == 4 and m.solved == 12
    assert (np.diag(m.status) == SAME).all() and not np.diag(m.length_m).any()
    for i, j in ((0, 1), (3, 2)):
        r = city.route(pts[i], pts[j])
        assert m.length_m[i, j] == float(bezier.arc_length(r.segments).sum())
        assert m.time_s[i, j] == city.flight_time(r.segments) > 0
    # a route is never shorter than the straight line; a -> b and b -> a are searched from
    # their own starts and need not be the same length
    direct = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    off = ~np.eye(4, dtype=bool)
    assert (m.length_m[off] >= direct[off] - 1e-9).all()
    assert m.plan_s is not None and (m.plan_s[off] > 0).all()


def test_a_clear_line_is_the_same_both_ways(city):
    # along a street with nothing in the way: one straight segment, each way, the distance
    rng = np.random.default_rng(0)
    for _ in range(200):
        a = rng.uniform(15.0, 385.0, 2)
        b = a + rng.uniform(-25.0, 25.0, 2)
        line = np.linspace(a, b, 50)
        if (_clearance(city, line) > city.world.margin + 1.0).all():
            break
    else:
        pytest.fail("no clear line found")
    m = city.matrix([a, b])
    d = float(np.hypot(*(b - a)))
    assert m.length_m[0, 1] == pytest.approx(d, abs=1e-9)
    assert m.length_m[1, 0] == pytest.approx(d, abs=1e-9)


def test_a_pickled_city_plans_the_same(city, points):
    copy = pickle.loads(pickle.dumps(city))
    a = copy.route(points[2], points[4])
    b = city.route(points[2], points[4])
    assert np.array_equal(a.segments, b.segments)


def test_bad_points_are_refused(city):
    with pytest.raises(ValueError, match="points"):
        city.matrix(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="ids"):
        city.matrix(np.zeros((2, 2)) + 50.0, ids=["a"])


def test_dask_local_cluster_equals_local(city, points):
    distributed = pytest.importorskip("distributed")
    pts = points[:4]
    local = city.matrix(pts, seed=3)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = city.matrix(pts, seed=3, scheduler=cluster.scheduler_address, chunk=3)
    assert remote.where.startswith("Dask") and "2 workers" in remote.where
    assert remote.same_results(local)
    changed = Matrix(local.points, local.ids, local.length_m + np.eye(4), local.time_s,
                     local.status, local.iterations)
    assert not changed.same_results(local)  # the comparison can fail


# -- files and the command line -----------------------------------------------------------


def test_read_points(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("id,x,y\ndepot,1,2\nshop, 3.5 ,-4\n")
    ids, pts = read_points(f)
    assert ids == ("depot", "shop") and pts.tolist() == [[1.0, 2.0], [3.5, -4.0]]
    f.write_text("x,y\n1,2\n3,4\n")
    assert read_points(f)[0] == ("0", "1")
    for text, needle in (("", "empty"), ("a,b\n1,2\n", "header"), ("x,y\n", "no points"),
                         ("x,y\n1,nan\n", "finite"), ("x,y\n1\n", "fields"),
                         ("x,y\n1,two\n", "number"), ("id,x,y\na,1,2\na,3,4\n", "twice"),
                         ("id,x,y\n,1,2\n", "empty id")):
        f.write_text(text)
        with pytest.raises(ScenarioError, match=needle):
            read_points(f)


def _scene_file(scenario, tmp_path):
    path = tmp_path / "city.json"
    path.write_text(json.dumps(scenario.to_dict()))
    return path


def test_cli_matrix_json_and_csv(scenario, city, points, tmp_path, exit_status, capsys):
    scene = _scene_file(scenario, tmp_path)
    pts = tmp_path / "points.csv"
    pts.write_text("id,x,y\n" + "".join(f"s{k},{x!r},{y!r}\n"
                                        for k, (x, y) in enumerate(points[:3].tolist())))
    out = tmp_path / "m.json"
    code = exit_status(["matrix", str(scene), "--points", str(pts), "--vehicle", "point",
                        "--out", str(out)])
    line = capsys.readouterr().out
    assert code == 0 and line.count("\n") == 1 and "6/6 certified routes" in line
    doc = json.loads(out.read_text())
    assert doc["format"] == "flypath-matrix/1" and doc["ids"] == ["s0", "s1", "s2"]
    assert doc["vehicle"] == "point" and doc["status"][1][1] == SAME
    m = city.matrix(points[:3])
    assert np.array_equal(np.array(doc["length_m"]), m.length_m)
    csv_out = tmp_path / "m.csv"
    assert exit_status(["matrix", str(scene), "--points", str(pts), "--vehicle", "point",
                        "--out", str(csv_out)]) == 0
    rows = csv_out.read_text().splitlines()
    assert rows[0] == "from,to,length_m,time_s,status,iterations" and len(rows) == 7
    first = rows[1].split(",")
    assert first[:2] == ["s0", "s1"] and float(first[2]) == m.length_m[0, 1]


def test_cli_matrix_bad_input_and_missing_routes(scenario, points, tmp_path, exit_status,
                                                  capsys):
    scene = _scene_file(scenario, tmp_path)
    bad = tmp_path / "bad.csv"
    bad.write_text("lat,lon\n1,2\n")
    out = tmp_path / "m.csv"
    assert exit_status(["matrix", str(scene), "--points", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "header" in err and not out.exists()
    assert exit_status(["matrix", str(scene), "--points", str(tmp_path / "none.csv")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    # a point in a building: the matrix is written, its routes are missing: exit 1
    from flypath.world.obstacles import Rect

    rect = next(o for o in scenario.world().obstacles if isinstance(o, Rect))
    c = 0.5 * (np.asarray(rect.min) + np.asarray(rect.max))
    pts = tmp_path / "p.csv"
    pts.write_text(f"x,y\n{c[0]},{c[1]}\n{float(points[0][0])!r},{float(points[0][1])!r}\n")
    code = exit_status(["matrix", str(scene), "--points", str(pts), "--vehicle", "point",
                        "--out", str(out)])
    assert code == 1 and "2 without a route" in capsys.readouterr().out
    assert "invalid_start" in out.read_text()


def test_bumps_on_a_large_footprint_give_flyables_routes():
    # an L-shaped block over 100 m across gets room corner by corner (bumps appended to the
    # shapes), which the city builds afresh per query
    from flypath.world.obstacles import Polygon, Rect, World

    block = Polygon(((20.0, 20.0), (180.0, 20.0), (180.0, 60.0), (60.0, 60.0), (60.0, 180.0),
                     (20.0, 180.0)))
    world = World.from_obstacles([0, 0], [200, 200], [block, Rect((100.0, 100.0),
                                                                  (130.0, 130.0))], margin=2.0)
    city = City(world)
    flyable = make_planner("flyable")
    for a, b in (((190.0, 10.0), (70.0, 190.0)), ((10.0, 190.0), (190.0, 70.0))):
        mine = city.route(a, b)
        ref = flyable.solve(city.problem(a, b), rng=0)
        assert mine.iterations == ref.iterations > 1
        assert np.array_equal(mine.segments, ref.segments) and _certified(city, mine.segments)


def test_closest_obstacle_is_the_nearest_of_all(city, points):
    # the lookup through the grid of boxes (all segments' distances at once, or the
    # box-pruned distances to all) gives the obstacle and point that the distances to all
    # shapes give, also with bumps (discs of radius 0,
    # whose box is their centre) appended, near obstacles and far from them
    from flypath.planners.base import Budget
    from flypath.planners.flyable import (
        CLOSEST_REACH_M,
        CLOSEST_SAMPLES,
        FlyableOptions,
        _Search,
    )
    from flypath.planners.search import BudgetClock

    rng = np.random.default_rng(11)
    s = _Search(city.problem(points[0], points[1]), FlyableOptions(), BudgetClock(Budget()),
                None, *city.kernel)
    seen = {True: 0, False: 0}
    for bumped in (False, True):
        if bumped:
            s.bumps = rng.uniform(20.0, 380.0, size=(6, 2))
            s.search_shapes = s.shapes.with_bumps(s.bumps)
        a = rng.uniform(10.0, 390.0, (80, 1, 2))
        segs = a + np.concatenate([np.zeros((80, 1, 2)), rng.normal(0, 8, (80, 2, 2)),
                                   rng.normal(0, 12, (80, 1, 2))], axis=1)
        for seg, (o, at) in zip(segs, s.closest(segs), strict=True):  # all in one call
            pts = bezier.evaluate(seg, CLOSEST_SAMPLES)
            d = s.search_shapes.distances(pts)
            ref = int(np.argmin(d.min(axis=0)))
            assert o == ref and np.allclose(at, pts[int(np.argmin(d[:, ref]))], atol=1e-9)
            seen[bool(d.min() <= city.shapes.margin + CLOSEST_REACH_M)] += 1
    assert min(seen.values()) >= 10  # both ways of the lookup were taken
