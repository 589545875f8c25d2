"""Cutting grown polygons out of a navigation mesh (flypath.spatial.meshcut) against building
the mesh afresh: the same free space, so the same shortest lengths, and polylines that enter
none of the grown polygons."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_navmesh import _END, _SIZE, HI, LO, _assert_clear, _scene  # tests/unit on path

from flypath.city import City
from flypath.planners import flyable as fl
from flypath.spatial import visibility as vis
from flypath.spatial.meshcut import cut
from flypath.spatial.navmesh import MESH_POLYGONS, NavMesh
from flypath.world.generate import generate_city
from flypath.world.shortest import _is_convex, _rings


def _as_polygons(geoms):
    """One search polygon per shapely polygon (overlaps kept, as flyable's are)."""
    rings = [_rings(g) for g in geoms]
    return vis.Polygons.of(rings, [_is_convex(r) for r in rings])


def _grow(rng, parts):
    """Some of ``parts`` grown by 0.5-4 m (each containing the old one), and 0-2 new discs."""
    idx = np.sort(rng.choice(len(parts), size=int(rng.integers(1, len(parts) + 1)),
                             replace=False))
    grown = [shapely.buffer(parts[i], float(rng.uniform(0.5, 4.0)), quad_segs=2)
             for i in idx]
    discs = [shapely.Point(*rng.uniform(0, 100, 2)).buffer(float(rng.uniform(1, 5)),
                                                          quad_segs=2)
             for _ in range(int(rng.integers(0, 3)))]
    return idx, grown, discs


@pytest.mark.parametrize("kind", ["grid", "courtyards", "discs"])
def test_a_cut_mesh_gives_a_fresh_meshs_lengths(kind):
    """Street-grid cells touching at edges and corners (pinches), courtyards (holes, concave
    corners) and discs, some grown and some discs added, a few times over: each query on the
    cut mesh has the length the mesh built from the grown polygons gives."""
    rng = np.random.default_rng({"grid": 11, "courtyards": 12, "discs": 13}[kind])
    found = 0
    for _ in range(25):
        _, parts = _scene(rng, kind)
        mesh = NavMesh.build(_as_polygons(parts), LO, HI)
        now = list(parts)
        for _ in range(2):  # a cut of a cut, as the repair rounds make
            idx, grown, discs = _grow(rng, now)
            for i, g in zip(idx, grown, strict=True):
                now[i] = g
            owners = np.r_[idx, np.arange(len(now), len(now) + len(discs))]
            now += discs
            cut_mesh = cut(mesh, _as_polygons(grown + discs), owners)
            assert cut_mesh is not None
            fresh = NavMesh.build(_as_polygons(now), LO, HI)
            for _ in range(4):
                s, g = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
                a, b = cut_mesh.polyline(s, g), fresh.polyline(s, g)
                assert a.found == b.found
                if a.found:
                    found += 1
                    assert a.length == pytest.approx(b.length, abs=1e-6)
                    _assert_clear(a, _as_polygons(now))
                    # every bend is a vertex of the polygon it names
                    pg = _as_polygons(now)
                    for p, o in zip(a.points[1:-1], a.owner[1:-1], strict=True):
                        v = pg.verts[pg.ring_start[pg.poly_ring[o]]:
                                     pg.ring_start[pg.poly_ring[o + 1]]]
                        assert np.hypot(*(v - p).T).min() < 1e-9
            mesh = cut_mesh
    assert found >= 60


_INNER = st.integers(10, 120).map(lambda v: v / 2.0)  # 5-60 m: grown boxes stay in the map
_LEFT = st.integers(0, 198).map(lambda v: (0.5, v / 2.0 + 0.25))  # west of every grown box


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(_INNER, _INNER, _SIZE, _SIZE), min_size=1, max_size=8),
       st.lists(st.integers(0, 7), min_size=1, max_size=4),
       st.integers(1, 8).map(lambda v: v / 2.0), _LEFT, st.tuples(_END, _END))
def test_property_a_cut_gives_a_fresh_meshs_length(boxes, which, grow, s, g):
    """Boxes on a half-metre lattice (as the mesh's own property test), some of them grown by
    0.5-4 m, inside the map by construction: the cut mesh and a mesh of the grown boxes give
    the same length, from a start west of them all to any free goal."""
    polys = [shapely.box(x, y, x + w, y + h) for x, y, w, h in boxes]
    idx = np.unique([i % len(polys) for i in which])
    grown = [shapely.box(*(np.asarray(polys[i].bounds) + [-grow, -grow, grow, grow]))
             for i in idx]
    now = list(polys)
    for i, q in zip(idx, grown, strict=True):
        now[i] = q
    assume(not any(q.intersects(shapely.Point(*g)) for q in now))
    cut_mesh = cut(NavMesh.build(_as_polygons(polys), LO, HI), _as_polygons(grown), idx)
    assert cut_mesh is not None
    a, b = cut_mesh.polyline(s, g), NavMesh.build(_as_polygons(now), LO, HI).polyline(s, g)
    assert a.found == b.found
    if a.found:
        assert a.length == pytest.approx(b.length, abs=1e-6)
        _assert_clear(a, _as_polygons(now))


_COORD = st.integers(0, 40).map(lambda v: v / 4.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_COORD, _COORD, _COORD, _COORD), min_size=1, max_size=6),
       st.lists(st.lists(st.tuples(_COORD, _COORD), min_size=3, max_size=5, unique=True),
                min_size=1, max_size=4))
def test_property_only_segments_that_cannot_cross_are_left_unnoded(walls, rings):
    """The cut nodes a wall or a grown ring's edge only where it may meet another ring or a
    wall: every wall and ring edge that touches a segment of another ring or a wall (a wall
    that touches a ring) is marked, whatever the rest."""
    from flypath.spatial.meshcut import _to_node

    pts, src, ring = [], [], []
    for x0, y0, x1, y1 in walls:
        pts += [(x0, y0), (x1, y1)]
        src.append((len(pts) - 2, len(pts) - 1))
    for r, vs in enumerate(rings):
        base = len(pts)
        pts += vs
        src += [(base + k, base + (k + 1) % len(vs)) for k in range(len(vs))]
        ring += [r] * len(vs)
    pts_a, src_a = np.array(pts, dtype=float), np.array(src, dtype=np.int64)
    marked = _to_node(pts_a, src_a, np.array(ring, dtype=np.int64), len(walls))
    lines = shapely.linestrings(pts_a[src_a])
    group = np.r_[np.full(len(walls), -1), ring]
    for i in range(len(src)):
        for j in range(len(src)):
            if group[i] != group[j] and shapely.intersects(lines[i], lines[j]):
                assert marked[i] and marked[j]
    # a ring alone, far from every other segment, is left as it is
    far = _to_node(np.array([[0.0, 0], [1, 0], [50, 50], [51, 50], [51, 51]]),
                   np.array([[0, 1], [2, 3], [3, 4], [4, 2]]), np.zeros(3, dtype=np.int64), 1)
    assert not far.any()


def _area(mesh):
    """The area of the mesh's live triangles."""
    v = mesh.verts[mesh.tri[mesh.alive]]
    return float(0.5 * np.abs((v[:, 1, 0] - v[:, 0, 0]) * (v[:, 2, 1] - v[:, 0, 1])
                              - (v[:, 1, 1] - v[:, 0, 1]) * (v[:, 2, 0] - v[:, 0, 0])).sum())


def test_a_cut_leaves_its_mesh_as_it_was_and_tiles_the_fresh_free_space(tmp_path):
    """Cuts of cuts: the mesh cut from is unchanged (its arrays and its answers), the cut's
    live triangles cover the free space a fresh build covers (the same area), no live triangle
    is joined to a dead one, and a cut mesh saved and loaded answers as it did."""
    rng = np.random.default_rng(21)
    _, parts = _scene(rng, "grid")
    mesh = NavMesh.build(_as_polygons(parts), LO, HI)
    now = list(parts)
    for _ in range(3):
        idx, grown, discs = _grow(rng, now)
        for i, q in zip(idx, grown, strict=True):
            now[i] = q
        owners = np.r_[idx, np.arange(len(now), len(now) + len(discs))]
        now += discs
        before = {f: np.copy(getattr(mesh, f)) for f in ("verts", "tri", "adj", "alive",
                                                          "corner", "pinch_at", "pinch_tri")}
        ends = [(rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)) for _ in range(6)]
        answers = [mesh.polyline(s, g).length for s, g in ends]
        cut_mesh = cut(mesh, _as_polygons(grown + discs), owners)
        assert cut_mesh is not None and cut_mesh is not mesh
        for f, a in before.items():
            assert np.array_equal(getattr(mesh, f), a), f
        assert [mesh.polyline(s, g).length for s, g in ends] == answers
        fresh = NavMesh.build(_as_polygons(now), LO, HI)
        assert _area(cut_mesh) == pytest.approx(_area(fresh), rel=1e-9)
        assert cut_mesh.n_triangles == np.count_nonzero(cut_mesh.alive)
        live = cut_mesh.adj[cut_mesh.alive]
        assert cut_mesh.alive[live[live >= 0]].all()
        assert (cut_mesh.adj[~cut_mesh.alive] == -1).all()
        mesh = cut_mesh
    assert not mesh.alive.all()  # dead triangles kept in place
    path = tmp_path / "cut.npz"
    mesh.save(path, "k")
    again = NavMesh.load(path, "k")
    assert again is not None and again.extra_from == mesh.extra_from
    for _ in range(10):
        s, g = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        a, b = again.polyline(s, g), mesh.polyline(s, g)
        assert a.found == b.found and (not a.found or a.length == b.length)


def test_a_cut_keeps_landmarks_admissible_and_changes_nothing_inside_obstacles():
    rng = np.random.default_rng(5)
    _, parts = _scene(rng, "courtyards")
    while len(parts) < 4:
        _, parts = _scene(rng, "courtyards")
    mesh = NavMesh.build(_as_polygons(parts), LO, HI)
    # a polygon wholly inside an obstacle takes nothing away: the same mesh
    inner = shapely.buffer(parts[0], -0.5)
    if not inner.is_empty and inner.geom_type == "Polygon":
        assert cut(mesh, _as_polygons([inner]), np.array([0])) is mesh
    g = rng.uniform(0, 100, 2)
    while shapely.intersects_xy(shapely.union_all(parts), *g):
        g = rng.uniform(0, 100, 2)
    marked = mesh.with_landmark(g)
    assert marked.lm.shape == (1, mesh.verts.shape[0])
    idx, grown, discs = _grow(rng, parts)
    now = list(parts)
    for i, q in zip(idx, grown, strict=True):
        now[i] = q
    now += discs
    owners = np.r_[idx, np.arange(len(parts), len(now))]
    plain = cut(mesh, _as_polygons(grown + discs), owners)
    sharp = cut(marked, _as_polygons(grown + discs), owners)
    assert sharp is not None and plain is not None
    # the landmark's distances are those of the mesh it was swept on: the vertices the cut
    # added have none (and bound nothing)
    assert np.array_equal(sharp.lm, marked.lm) and sharp.verts.shape[0] > mesh.verts.shape[0]
    for _ in range(20):
        s = rng.uniform(0, 100, 2)
        a, b = sharp.polyline(s, g), plain.polyline(s, g)
        # the bounds found on the mesh it was cut from hold in the cut
        c = sharp.polyline(s, g, marked.landmark_bounds(g))
        assert a.found == b.found == c.found
        if a.found:
            assert a.length == pytest.approx(b.length, abs=1e-6)
            assert c.length == pytest.approx(b.length, abs=1e-6)
            assert a.expanded <= b.expanded


def test_flyable_repair_rounds_search_cut_meshes_of_the_fresh_lengths(monkeypatch):
    """On a generated 1 km city (a mesh: MESH_POLYGONS obstacles or more) every round of
    flyable's repair searches a mesh with the length a mesh built afresh for the round's
    polygons gives, the rounds after the first on cut meshes (with the goal's distances as a
    landmark, where the first search was costly: made so here, so that the landmark bounds
    kept from round to round are checked too), and the city's per-query search makes the same
    route."""
    monkeypatch.setattr(fl, "SWEEP_NODES", 0)
    sc = generate_city(size=1000, seed=3)
    assert len(sc.obstacles) >= MESH_POLYGONS
    # the default vehicle: its wide corners need repair rounds; each round searches from
    # start to goal (repair="global"; local repair re-searches stretches: test_stretch)
    opts = fl.FlyableOptions(repair="global")
    city = City(sc, options=opts)
    lengths: list[tuple[float, float]] = []
    built = [0]
    swept: list[bool] = []
    orig_poly, orig_fresh = fl._Search.global_polyline, fl._Search.fresh_mesh

    def checked(self, infl, sides):
        line = orig_poly(self, infl, sides)
        w = self.problem.world
        ref = NavMesh.build(fl._polygons(self.search_shapes, infl, sides), w.lo, w.hi) \
            .polyline(self.problem.start, self.problem.goal)
        lengths.append((line.length, ref.length))
        swept.append(self.swept)
        return line

    def counted(self, infl, sides):
        built[0] += 1
        return orig_fresh(self, infl, sides)

    monkeypatch.setattr(fl._Search, "global_polyline", checked)
    monkeypatch.setattr(fl._Search, "fresh_mesh", counted)
    res = fl.Flyable(opts).solve(city.problem(sc.start, sc.goal), rng=0)
    assert res.success and res.iterations >= 3  # repair rounds happened
    assert len(lengths) == res.iterations
    for a, b in lengths:
        assert (a == b) if math.isinf(b) else a == pytest.approx(b, abs=1e-6)
    assert built[0] < res.iterations  # some rounds were cuts, not builds
    assert swept[-1] is True
    via_city = city.route(sc.start, sc.goal)
    assert via_city.iterations == res.iterations
    assert np.array_equal(via_city.segments, res.segments)
