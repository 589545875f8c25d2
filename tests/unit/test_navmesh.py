"""Polyanya over the navigation mesh (flypath.spatial.navmesh) against the dense visibility
graph: the same shortest lengths, polylines that enter no polygon, honest "not found"."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flypath.geometry.polygons import circle_polygon, rect_polygon
from flypath.spatial import navmesh
from flypath.spatial import visibility as vis
from flypath.spatial.navmesh import NavMesh
from flypath.world.shortest import _is_convex, _rings

LO, HI = [0.0, 0.0], [100.0, 100.0]


def _dense(s, g, polys):
    return vis.shortest_path(vis.visibility_graph(s, g, polys, LO, HI))[0]


def _union_polygons(geoms):
    parts = list(shapely.get_parts(shapely.union_all(geoms)))
    rings = [_rings(p) for p in parts]
    return vis.Polygons.of(rings, [_is_convex(r) for r in rings]), parts


def _assert_clear(line, polys):
    """Every leg of the polyline enters no polygon's interior and stays in the map."""
    pg = vis.as_polygons(polys)
    buf = vis._scratch(pg)
    for (ax, ay), (bx, by) in zip(line.points[:-1], line.points[1:], strict=True):
        for p in range(len(pg)):
            assert not vis._enters(ax, ay, bx, by, pg.args(), p, buf), (p, ax, ay, bx, by)
    assert (line.points >= np.array(LO) - 1e-9).all() and (line.points <= np.array(HI) + 1e-9).all()
    legs = np.hypot(*np.diff(line.points, axis=0).T).sum()
    assert legs == pytest.approx(line.length, abs=1e-9)


def _scene(rng, kind):
    geoms = []
    for _ in range(int(rng.integers(1, 10))):
        c = rng.uniform(0, 100, 2)
        if kind == "grid":  # street-grid cells that touch along edges and at corners
            c = np.floor(c / 10) * 10
            geoms.append(shapely.box(c[0], c[1], c[0] + 10, c[1] + 10))
        elif kind == "courtyards":
            w = rng.uniform(10, 30)
            b = shapely.box(c[0], c[1], c[0] + w, c[1] + w)
            cut = (shapely.box(c[0] + w / 3, c[1] + w / 3, c[0] + 2 * w / 3, c[1] + 2 * w / 3)
                   if rng.random() < 0.5 else
                   shapely.box(c[0] + w / 2, c[1] + w / 2, c[0] + w + 1, c[1] + w + 1))
            geoms.append(b.difference(cut))
        else:
            geoms.append(shapely.Point(*c).buffer(rng.uniform(3, 15), quad_segs=2))
    return _union_polygons(geoms)


@pytest.mark.parametrize("kind", ["grid", "courtyards", "discs"])
def test_the_mesh_search_gives_the_dense_visibility_graphs_length(kind):
    rng = np.random.default_rng({"grid": 1, "courtyards": 2, "discs": 3}[kind])
    found = 0
    for _ in range(40):
        polys, parts = _scene(rng, kind)
        s, g = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        line = NavMesh.build(polys, LO, HI).polyline(s, g)
        ref = _dense(s, g, polys)
        if math.isinf(ref):
            assert not line.found
            continue
        found += 1
        assert line.length == pytest.approx(ref, abs=1e-6)
        assert np.array_equal(line.points[0], s) and np.array_equal(line.points[-1], g)
        _assert_clear(line, polys)
    assert found >= 20


def test_overlapping_convex_polygons_need_no_union_first():
    """The search polygons of ``flyable`` overlap (each obstacle grown on its own)."""
    rng = np.random.default_rng(7)
    for _ in range(40):
        polys = []
        for _ in range(int(rng.integers(2, 14))):
            c = rng.uniform(0, 100, 2)
            if rng.random() < 0.5:
                w = rng.uniform(2, 25, 2)
                polys.append(rect_polygon(c - w / 2, c + w / 2))
            else:
                polys.append(circle_polygon(c, rng.uniform(2, 12), 8, inscribed=True))
        s, g = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        line = NavMesh.build(polys, LO, HI).polyline(s, g)
        ref = _dense(s, g, polys)
        assert (line.length == pytest.approx(ref, abs=1e-6)) if math.isfinite(ref) \
            else not line.found
        if line.found:
            _assert_clear(line, polys)
            # every bend is a vertex of the polygon it names
            for p, o in zip(line.points[1:-1], line.owner[1:-1], strict=True):
                assert o >= 0
                assert np.hypot(*(polys[o] - p).T).min() < 1e-9


_COORD = st.integers(0, 180).map(lambda v: v / 2.0)  # half metres: boxes overlap and come close
_SIZE = st.integers(2, 60).map(lambda v: v / 2.0 - 0.1)  # 0.1 m gaps, never a shared edge line
_END = st.integers(0, 198).map(lambda v: v / 2.0 + 0.25)  # never on a box's or the map's edge


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(_COORD, _COORD, _SIZE, _SIZE), min_size=1, max_size=8),
       st.tuples(_END, _END), st.tuples(_END, _END))
def test_property_same_length_as_the_dense_graph(boxes, s, g):
    """Boxes on a half-metre lattice that overlap or keep 0.1 m apart, off the map's edge,
    ends in the open off the lattice's lines. Boxes that share an edge line, or meet the map's
    edge, make passages of zero width, which the visibility graph allows and the mesh has no
    triangle for (docs/city-scale.md); touching at corners (pinches) is tested on the street
    grid above."""
    polys = [rect_polygon([x, y], [x + w, y + h]) for x, y, w, h in boxes]
    assume(all(0.0 < x and 0.0 < y and x + w < 100.0 and y + h < 100.0 for x, y, w, h in boxes))
    for px, py in (s, g):
        assume(all(not (x <= px <= x + w and y <= py <= y + h) for x, y, w, h in boxes))
    line = NavMesh.build(polys, LO, HI).polyline(s, g)
    ref = _dense(s, g, polys)
    if math.isinf(ref):
        assert not line.found
    else:
        assert line.length == pytest.approx(ref, abs=1e-6)
        _assert_clear(line, polys)


def test_the_same_point_twice_is_a_route_of_length_zero():
    mesh = NavMesh.build([rect_polygon([0, 0], [1, 1])], LO, HI)
    line = mesh.polyline([5.0, 5.0], [5.0, 5.0])
    assert line.found and line.length == 0.0 and line.points.shape == (2, 2)


def test_ends_inside_an_obstacle_or_off_the_map_or_walled_in_are_not_found():
    box = [rect_polygon([40, 40], [60, 60])]
    mesh = NavMesh.build(box, LO, HI)
    assert not mesh.polyline([50, 50], [5, 5]).found
    assert not mesh.polyline([5, 5], [150, 5]).found
    ring = shapely.box(30, 30, 70, 70).difference(shapely.box(40, 40, 60, 60))
    walled, _ = _union_polygons([ring])
    assert not NavMesh.build(walled, LO, HI).polyline([50, 50], [5, 5]).found
    assert NavMesh.build(walled, LO, HI).polyline([50, 50], [55, 45]).length == \
        pytest.approx(math.hypot(5, 5))


def test_a_mesh_answers_many_queries_as_single_ones_do():
    rng = np.random.default_rng(11)
    polys, _ = _scene(rng, "discs")
    mesh = NavMesh.build(polys, LO, HI)
    for _ in range(20):
        s, g = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        a = mesh.polyline(s, g)
        b = NavMesh.build(polys, LO, HI).polyline(s, g)
        assert a.length == b.length or (not a.found and not b.found)
        back = mesh.polyline(g, s)
        assert back.length == pytest.approx(a.length, abs=1e-9) if a.found else not back.found


def test_shortest_polyline_switches_to_the_mesh_for_many_polygons(monkeypatch):
    """Above ``MESH_POLYGONS`` the same call searches the mesh, with the same length as the
    bitangent A* gives for the same polygons."""
    rng = np.random.default_rng(5)
    centres = rng.uniform(5, 95, (60, 2))
    polys = [rect_polygon(c - 1.5, c + 1.5) for c in centres]
    s, g = np.array([1.0, 1.0]), np.array([99.0, 98.0])
    monkeypatch.setattr(navmesh, "MESH_POLYGONS", 10**9)
    monkeypatch.setattr(navmesh, "MESH_VERTICES", 10**9)
    astar = navmesh.shortest_polyline(s, g, polys, LO, HI)
    monkeypatch.setattr(navmesh, "MESH_POLYGONS", 10)
    mesh = navmesh.shortest_polyline(s, g, polys, LO, HI)
    assert astar.found and mesh.found
    assert mesh.length == pytest.approx(astar.length, abs=1e-9)
    assert mesh.nodes != astar.nodes  # the mesh's vertex count, not the graph's: it did switch


def test_few_polygons_with_long_outlines_are_searched_on_the_mesh(monkeypatch):
    """A raster street map's blocks are few polygons of many vertices: from ``MESH_VERTICES``
    vertices on (however few the polygons) the call searches the mesh, with the bitangent
    A*'s length."""
    from flypath.spatial.visibility import as_polygons

    t = np.linspace(0.0, 2.0 * np.pi, 240, endpoint=False)
    ring = np.column_stack([np.cos(t), np.sin(t)])
    polys = [c + r * ring for c, r in (((30.0, 30.0), 12.0), ((70.0, 35.0), 9.0),
                                        ((45.0, 70.0), 14.0), ((80.0, 75.0), 8.0),
                                        ((15.0, 80.0), 6.0))]
    pg = as_polygons(polys)
    assert len(pg) < navmesh.MESH_POLYGONS
    assert pg.verts.shape[0] >= navmesh.MESH_VERTICES and navmesh.meshed(pg)
    s, g = np.array([1.0, 1.0]), np.array([99.0, 98.0])
    mesh = navmesh.shortest_polyline(s, g, polys, LO, HI)
    monkeypatch.setattr(navmesh, "MESH_VERTICES", 10**9)
    assert not navmesh.meshed(pg)
    astar = navmesh.shortest_polyline(s, g, polys, LO, HI)
    assert astar.found and mesh.found
    assert mesh.length == pytest.approx(astar.length, abs=1e-9)
    assert mesh.nodes != astar.nodes


def test_a_start_on_a_vertex_with_a_wide_fan_of_triangles():
    """A map corner seen along many slivers is in dozens of triangles; a start there is in
    all of them (a search that located only some missed the straight line)."""
    polys = [rect_polygon([60.0 + 1.2 * k, 2.0 + 3.0 * k], [60.5 + 1.2 * k, 2.5 + 3.0 * k])
             for k in range(30)]
    mesh = NavMesh.build(polys, LO, HI)
    corner = np.flatnonzero((mesh.verts == [100.0, 0.0]).all(axis=1))[0]
    assert np.count_nonzero((mesh.tri == corner).any(axis=1)) > 8
    for g in ([99.0, 99.0], [40.0, 95.0], [99.9, 60.0]):
        line = mesh.polyline([100.0, 0.0], g)
        assert line.length == pytest.approx(_dense([100.0, 0.0], g, polys), abs=1e-6)


def test_landmarks_sharpen_the_search_and_change_no_length():
    """A street grid (8 m blocks, 2 m streets): routes far longer than the straight line,
    where the straight-line heuristic lets the search spread and the landmarks do not."""
    rng = np.random.default_rng(3)
    polys = [rect_polygon([10.0 * i + 1, 10.0 * j + 1], [10.0 * i + 9, 10.0 * j + 9])
             for i in range(10) for j in range(10) if rng.random() < 0.9]
    mesh = NavMesh.build(polys, LO, HI)
    marked = mesh.with_landmarks(4)
    assert marked.landmarks.shape == (4, 2) and np.isfinite(marked.lm).any(axis=1).all()
    plain = sharp = 0
    for _ in range(25):
        s = np.floor(rng.uniform(0, 10, 2)) * 10 + rng.uniform(0, 1, 2)  # at a crossing
        g = np.floor(rng.uniform(0, 10, 2)) * 10 + rng.uniform(0, 1, 2)
        a, b = mesh.polyline(s, g), marked.polyline(s, g)
        assert a.found and b.found
        assert b.length == pytest.approx(a.length, abs=1e-9)
        assert b.length == pytest.approx(_dense(s, g, polys), abs=1e-6)
        plain += a.expanded
        sharp += b.expanded
    assert sharp < plain  # (22x fewer on a 2 km generated city: docs/city-scale.md)
    # each landmark's distances are the shortest lengths from it (a sweep of the whole mesh)
    used = np.unique(marked.tri)
    for v in rng.choice(used, 10):
        d = mesh.polyline(marked.landmarks[0], mesh.verts[v]).length
        assert marked.lm[0, v] == pytest.approx(d, abs=1e-6)
    # a sweep that drops its expanded nodes as it goes finds the same distances
    small = mesh.with_landmarks(4, keep_nodes=50)
    assert np.array_equal(small.lm, marked.lm)
    with pytest.raises(ValueError, match="count"):
        mesh.with_landmarks(-1)


def test_a_goal_on_a_vertex_takes_its_own_landmark_distances_as_the_sweep_would():
    """A stretch's anchor is a vertex: its landmark bounds are the landmarks' distances to
    it, read off, the same as the least over what it sees (the sweep a point off the vertices
    still gets); a cut's new vertex has none and is swept as before."""
    from flypath.spatial.navmesh import SWEEP_COMPACT_NODES, _search

    rng = np.random.default_rng(5)
    polys = [rect_polygon([10.0 * i + 1, 10.0 * j + 1], [10.0 * i + 9, 10.0 * j + 9])
             for i in range(10) for j in range(10) if rng.random() < 0.8]
    mesh = NavMesh.build(polys, LO, HI).with_landmarks(3)
    nv = mesh.verts.shape[0]

    def swept(g):
        seen = np.full(nv, np.inf)
        _search(g, np.array([np.nan, np.nan]), *mesh._args(), np.zeros((0, nv)), np.zeros(0),
                seen, False, SWEEP_COMPACT_NODES, math.inf)
        w = np.flatnonzero(np.isfinite(seen))
        return (mesh.lm[:, w] + seen[w][None, :]).min(axis=1)

    corners = np.flatnonzero(mesh.corner)
    for v in rng.choice(corners, 25, replace=False):
        lm, ghi = mesh.landmark_bounds(mesh.verts[v])
        assert lm is mesh.lm and np.array_equal(ghi, mesh.lm[:, v])
        assert np.allclose(ghi, swept(mesh.verts[v].copy()), rtol=0, atol=1e-9)
    off = mesh.verts[corners[0]] + [1e-3, 0.0]  # beside a corner, in a street
    _, ghi = mesh.landmark_bounds(off)
    assert np.array_equal(ghi, swept(off))


def test_a_capped_search_finds_the_shortest_within_the_cap_and_gives_up_beyond_it():
    """``cap``: the same polyline where the shortest is no longer than the cap, none where it
    is longer; and a goal walled in is given up on after the nodes within the cap, not after
    the whole mesh (what a repair round's stretch search had to do where grown obstacles
    shut an anchor in)."""
    rng = np.random.default_rng(11)
    for _ in range(40):
        pg, _ = _scene(rng, "grid")
        mesh = NavMesh.build(pg, LO, HI)
        s, g = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        full = mesh.polyline(s, g)
        if not full.found:
            continue
        within = mesh.polyline(s, g, cap=full.length + 1e-6)
        assert within.found and within.length == full.length
        assert np.array_equal(within.points, full.points)
        assert not mesh.polyline(s, g, cap=full.length * (1 - 1e-6) - 1e-9).found
    # a goal in a closed courtyard at one corner of a city of blocks
    blocks = [shapely.box(10.0 * i + 1, 10.0 * j + 1, 10.0 * i + 9, 10.0 * j + 9)
              for i in range(10) for j in range(10) if (i, j) != (9, 9)]
    court = shapely.box(90.5, 90.5, 99.5, 99.5).difference(shapely.box(92, 92, 98, 98))
    mesh = NavMesh.build(_union_polygons([*blocks, court])[0], LO, HI)
    walled = mesh.polyline([0.5, 0.5], [95.0, 95.0])
    capped = mesh.polyline([0.5, 0.5], [95.0, 95.0], cap=1.05 * math.dist([0.5, 0.5], [95, 95]))
    assert not walled.found and not capped.found
    assert 1 < capped.expanded and capped.expanded * 20 < walled.expanded  # 62 against 7 344


def test_shortest_keeps_its_mesh_and_reuses_it_only_for_the_same_scene(tmp_path, capsys):
    from flypath.cli import main

    assert main(["shortest", "medium"]) == 0
    plain = capsys.readouterr().out.strip().splitlines()[-1]
    path = tmp_path / "medium.npz"
    assert main(["shortest", "medium", "--mesh", str(path)]) == 0
    first = capsys.readouterr().out
    assert "built" in first and path.is_file() and first.strip().splitlines()[-1] == plain
    assert main(["shortest", "medium", "--mesh", str(path)]) == 0
    again = capsys.readouterr().out
    assert "read from" in again and again.strip().splitlines()[-1] == plain
    # another margin is another mesh: built again, not the kept one used
    assert main(["shortest", "medium", "--mesh", str(path), "--safety-margin", "1.5"]) == 0
    assert "built" in capsys.readouterr().out
    path.write_bytes(b"not a mesh")
    assert main(["shortest", "medium", "--mesh", str(path)]) == 0
    assert "built" in capsys.readouterr().out


def _brute_pairs(pts, segs, owner):
    p, q = pts[segs[:, 0]], pts[segs[:, 1]]
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    meet = (lo[:, None, :] <= hi[None, :, :]).all(axis=2) \
        & (lo[None, :, :] <= hi[:, None, :]).all(axis=2)
    if owner is not None:
        meet &= owner[:, None] != owner[None, :]
    a, b = np.nonzero(np.triu(meet, 1))
    return np.column_stack([a, b])


_FEW = st.integers(0, 12).map(float)  # a coarse lattice: boxes touch, overlap, degenerate


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_FEW, _FEW, _FEW, _FEW, st.integers(-1, 3)), min_size=1,
                max_size=40), st.booleans())
def test_segment_pairs_whose_boxes_meet_are_all_found_through_the_grid(rows, by_owner):
    """The noding's candidate pairs: every pair of segments whose (closed) boxes meet, of
    different owners where owners are given, each once and in order, as an all-pairs test
    finds them."""
    arr = np.array(rows, dtype=float)
    pts = np.ascontiguousarray(arr[:, :4].reshape(-1, 2))
    segs = np.arange(pts.shape[0], dtype=np.int64).reshape(-1, 2)
    owner = arr[:, 4].astype(np.int64) if by_owner else None
    got = navmesh._meeting_pairs(pts, segs, owner)
    assert np.array_equal(got, _brute_pairs(pts, segs, owner))


def test_a_triangles_wall_edges_are_the_segments_given_to_the_triangulation():
    """``_wall_edges`` against the keys of the segments looked up one by one."""
    import triangle

    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 100, (200, 2))
    segs = np.array([[i, i + 1] for i in range(0, 200, 4)], dtype=np.int64)
    out = triangle.triangulate({"vertices": pts, "segments": segs}, "pQn")
    tri = np.asarray(out["triangles"], dtype=np.int64)
    walls = navmesh._wall_edges(tri, np.asarray(out["segments"], dtype=np.int64),
                                out["vertices"].shape[0])
    keys = {tuple(sorted(s)) for s in np.asarray(out["segments"]).tolist()}
    want = np.array([[tuple(sorted((t[k], t[(k + 1) % 3]))) in keys for k in range(3)]
                     for t in tri.tolist()])
    assert want.any() and np.array_equal(walls, want)


def test_the_maps_edges_go_to_the_noding_in_short_pieces_along_the_same_lines():
    ring = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 120.0], [0.0, 600.0]])
    pieces = navmesh._pieces_of_ring(ring, 50.0)
    nxt = np.roll(pieces, -1, axis=0)
    assert np.hypot(*(nxt - pieces).T).max() <= 50.0 + 1e-9
    # every vertex of the ring is there, in order, and the pieces lie on its edges
    at = [int(np.flatnonzero((pieces == v).all(axis=1))[0]) for v in ring]
    assert at == sorted(at) and at[0] == 0
    poly = shapely.Polygon(ring)
    assert shapely.distance(poly.exterior, shapely.points(pieces)).max() < 1e-9
    assert (pieces[: at[1] + 1, 1] == 0.0).all()  # an edge along an axis keeps it exactly
    assert shapely.Polygon(pieces).area == pytest.approx(poly.area)
